// Result codes shared by every HAL interface. No exceptions below host-sim: every call returns one.
#pragma once

#include <cstdint>

namespace bracelet::hal {

enum class Status : std::uint8_t {
  kOk = 0,
  kNack,        ///< I2C: address or data byte not acknowledged
  kTimeout,     ///< bus or wait did not complete in time
  kBusError,    ///< transfer failed for another reason (errno from the OS, USB error, ...)
  kInvalidArg,  ///< a length, chip select or line out of range
  kNotOpen,     ///< backend not opened / device absent
  kDiverged,    ///< replay: the firmware did something the trace does not hold
  kEndOfTrace,  ///< replay: nothing left to replay
};

/// Short human-readable name of a status ("ok", "nack", ...).
constexpr const char* to_string(Status s) {
  switch (s) {
    case Status::kOk:
      return "ok";
    case Status::kNack:
      return "nack";
    case Status::kTimeout:
      return "timeout";
    case Status::kBusError:
      return "bus-error";
    case Status::kInvalidArg:
      return "invalid-arg";
    case Status::kNotOpen:
      return "not-open";
    case Status::kDiverged:
      return "diverged";
    case Status::kEndOfTrace:
      return "end-of-trace";
  }
  return "unknown";
}

}  // namespace bracelet::hal
