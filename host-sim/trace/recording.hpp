// Recording wrappers: put one around any HAL backend (a real node's spidev, a device model, ...)
// and every call, with what came back, is appended to a trace in call order.
#pragma once

#include <cstdint>
#include <utility>

#include "bracelet/hal/interfaces.hpp"
#include "trace/trace.hpp"

namespace bracelet::hostsim::trace {

/// Collects the records of all wrappers that share it, stamped with `time_source` (normally the
/// clock of the backend being recorded; reading it is not itself recorded).
class Recorder {
 public:
  explicit Recorder(hal::Clock& time_source) : time_(time_source) {}
  Trace& trace() { return trace_; }
  const Trace& trace() const { return trace_; }
  /// Appends a record (its t_us set by the caller from now_us() before the call it records).
  void add(Record r) { trace_.records.push_back(std::move(r)); }
  /// The recording time source.
  std::uint64_t now_us() { return time_.now_us(); }

 private:
  hal::Clock& time_;
  Trace trace_;
};

class RecordingSpi : public hal::Spi {
 public:
  RecordingSpi(hal::Spi& inner, Recorder& rec) : inner_(inner), rec_(rec) {}
  hal::Status transfer(std::uint8_t cs, const std::uint8_t* tx, std::uint8_t* rx, std::size_t len,
                       std::uint32_t clock_hz) override;

 private:
  hal::Spi& inner_;
  Recorder& rec_;
};

class RecordingI2c : public hal::I2c {
 public:
  RecordingI2c(hal::I2c& inner, Recorder& rec) : inner_(inner), rec_(rec) {}
  hal::Status write(std::uint8_t addr7, const std::uint8_t* data, std::size_t len) override;
  hal::Status read(std::uint8_t addr7, std::uint8_t* data, std::size_t len) override;
  hal::Status write_read(std::uint8_t addr7, const std::uint8_t* wdata, std::size_t wlen,
                         std::uint8_t* rdata, std::size_t rlen) override;

 private:
  hal::I2c& inner_;
  Recorder& rec_;
};

class RecordingGpio : public hal::Gpio {
 public:
  RecordingGpio(hal::Gpio& inner, Recorder& rec) : inner_(inner), rec_(rec) {}
  hal::Status set(std::uint32_t line, bool level) override;
  hal::Status get(std::uint32_t line, bool& level) override;
  hal::Status wait_edge(std::uint32_t line, hal::Edge edge, std::uint32_t timeout_us,
                        std::uint64_t& t_us) override;

 private:
  hal::Gpio& inner_;
  Recorder& rec_;
};

class RecordingClock : public hal::Clock {
 public:
  RecordingClock(hal::Clock& inner, Recorder& rec) : inner_(inner), rec_(rec) {}
  std::uint64_t now_us() override;
  void sleep_us(std::uint32_t us) override;

 private:
  hal::Clock& inner_;
  Recorder& rec_;
};

}  // namespace bracelet::hostsim::trace
