// Data-ready without interrupt lines: a hal::Gpio whose input lines are the devices' own status
// registers, read over their bus. For a USB bridge (CP2130, MCP2221A) with no INT/IRQ wire.
//   MPU-9250 line: INT_STATUS.RAW_DATA_RDY (Mpu9250::poll_data_ready(); the driver keeps the
//                  ready it consumed, so its next burst read is not flagged stale);
//   DW1000 line:   SYS_STATUS & the event mask, the level its IRQ pin would have
//                  (Dw1000::irq_pending()).
// wait_edge() polls the line every `poll_interval_us` (sleeping on the HAL clock in between) until
// it is set or the timeout passes: the event time is the poll that saw it, so a sample's time is
// late by up to one interval. Every poll is one bus transaction. get() polls once. Output lines
// (the DW1000 RSTn) are accepted and not driven (no wire). Lines not added are kInvalidArg.
// The polls go through the drivers' own bus and the sleeps through the clock: a loop recorded
// with this Gpio (the bus and clock recorded, this Gpio not) replays with it over the replayed bus
// and clock, call for call. No heap, no exceptions.
#pragma once

#include <cstdint>

#include "bracelet/drivers/mpu9250/mpu9250.hpp"
#include "bracelet/dw1000/dw1000.hpp"
#include "bracelet/hal/interfaces.hpp"

namespace bracelet::app {

class PolledDataReady : public hal::Gpio {
 public:
  static constexpr std::uint32_t kMaxLines = 8;

  PolledDataReady(hal::Clock& clock, std::uint32_t poll_interval_us)
      : clock_(clock), interval_us_(poll_interval_us > 0 ? poll_interval_us : 1) {}

  /// Line `line` reads the MPU-9250's data-ready status.
  void add_mpu9250(std::uint32_t line, drivers::mpu9250::Mpu9250& imu);
  /// Line `line` reads the DW1000's pending events.
  void add_dw1000(std::uint32_t line, dw1000::Dw1000& radio);
  /// Line `line` is an output with no wire (set() succeeds and does nothing).
  void add_output(std::uint32_t line);

  hal::Status set(std::uint32_t line, bool level) override;
  hal::Status get(std::uint32_t line, bool& level) override;
  hal::Status wait_edge(std::uint32_t line, hal::Edge edge, std::uint32_t timeout_us,
                        std::uint64_t& t_us) override;

  /// Status-register reads made so far (each one bus transaction).
  std::uint64_t polls() const { return polls_; }

 private:
  enum class Kind : std::uint8_t { kNone, kMpu, kDw, kOutput };
  struct Line {
    Kind kind = Kind::kNone;
    drivers::mpu9250::Mpu9250* imu = nullptr;
    dw1000::Dw1000* radio = nullptr;
  };
  hal::Status poll(const Line& l, bool& level);

  hal::Clock& clock_;
  std::uint32_t interval_us_;
  Line lines_[kMaxLines];
  std::uint64_t polls_ = 0;
};

}  // namespace bracelet::app
