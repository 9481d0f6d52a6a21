// One sensor unit's IMU side of a tick: wait for the MPU-9250 data-ready edge, read the sample,
// count what went wrong, and re-initialise the driver after too many failed ticks in a row. Shared
// by the IMU-only loop (imu_node.hpp) and the arm node loop (arm_node.hpp). No heap, no
// exceptions.
//
// Faults are counted, never fatal: a data-ready edge that does not come within the timeout is a
// missed data-ready, and the tick then polls the chip (INT_STATUS tells whether a sample is there);
// a read that fails (bus error, NACK, timeout, stuck data) gives no sample; after
// `recover_after_failed_ticks` failed ticks in a row (a missed edge counts as failed even when the
// poll found a sample: a chip that reset itself still samples, with its configuration lost) the
// driver is re-initialised (the driver keeps a stuck chip flagged through that, until its data
// changes). An axis at full scale clipped, its true value is unknown (counted; not a chip fault, so
// no recovery): a gyro axis makes the tick give no sample (a clipped rate cannot be integrated);
// an accelerometer axis makes the sample carry the last accelerometer vector within range instead
// (held, as a missed sample is; flags keep kSampleAccSaturated). Holding rather than zeroing (the
// kernels' "no measurement"): on BROAD trial 18 (58 samples past 8 g) best's error was 1.35 deg
// held, 3.41 zeroed, since leaving out only the high side of a fast back-and-forth biases its
// low-passed specific force. A magnetometer overflow makes the magnetometer invalid for that
// sample only. The tick time never goes back: an
// edge or poll time before the previous tick's is held at that (counted), so a stepping clock never
// makes a time difference wrap. Counters saturate instead of wrapping.
#pragma once

#include <cstdint>

#include "bracelet/drivers/mpu9250/mpu9250.hpp"
#include "bracelet/hal/interfaces.hpp"

namespace bracelet::app {

struct ImuUnitParams {
  /// GPIO line (backend index) of the MPU-9250 INT pin.
  std::uint32_t int_line = 0;
  /// Longest wait for a data-ready edge [us]: 1.5 sample periods at 100 Hz.
  std::uint32_t data_ready_timeout_us = 15000;
  /// Failed ticks in a row (no usable sample) before the driver is re-initialised.
  std::uint16_t recover_after_failed_ticks = 10;
};

/// Adds one, holding at the largest value instead of wrapping to zero.
inline void count_saturating(std::uint32_t& n) {
  if (n != 0xFFFFFFFFu) ++n;
}

/// What a loop counted since init (all monotonic, saturating).
struct ImuNodeCounters {
  std::uint32_t ticks = 0;              ///< ticks that did not stop
  std::uint32_t samples = 0;            ///< samples that reached the filter (or initialised it)
  std::uint32_t missed_data_ready = 0;  ///< waits that timed out
  std::uint32_t gpio_faults = 0;        ///< waits that failed otherwise
  std::uint32_t no_new_data = 0;        ///< reads with no new sample (after a missed edge)
  std::uint32_t bus_faults = 0;         ///< reads failed: NACK, timeout, bus error
  std::uint32_t stuck = 0;              ///< reads flagged stuck
  std::uint32_t saturated = 0;          ///< samples with an axis at full scale (see the top)
  std::uint32_t mag_overflow = 0;       ///< samples with a magnetometer overflow (mag not used)
  std::uint32_t recoveries = 0;         ///< driver re-initialisations that succeeded
  std::uint32_t recovery_failures = 0;  ///< ... that failed
  std::uint32_t clock_backwards = 0;    ///< edge or poll times before the previous tick's (held)
};

enum class ImuRead : std::uint8_t {
  kSample,    ///< a usable sample (sample()), taken at t_us()
  kNoSample,  ///< none this tick (counted)
  kStopped,   ///< the HAL has nothing more (end of a replayed trace or device feed, divergence)
};

class ImuUnit {
 public:
  ImuUnit(drivers::mpu9250::Mpu9250& imu, hal::Gpio& gpio, hal::Clock& clock,
          const ImuUnitParams& params = ImuUnitParams{})
      : imu_(imu), gpio_(gpio), clock_(clock), params_(params) {}

  /// Initialises the driver; clears the failure run.
  drivers::mpu9250::Status init();
  /// Wait for data-ready (or poll after a timeout) and read. Counts into `c` (ticks included;
  /// `samples` is the caller's to count).
  ImuRead wait_and_read(ImuNodeCounters& c);

  const drivers::mpu9250::Sample& sample() const { return sample_; }
  /// Time of the last wait [us of the HAL clock]: its data-ready edge, or the poll after a miss.
  std::uint64_t t_us() const { return t_us_; }
  /// True when the last wait saw its edge (false: timed out and polled).
  bool edge_ok() const { return edge_ok_; }
  /// True when the last wait's time was before the previous tick's and t_us() holds that instead.
  bool time_held() const { return time_held_; }
  drivers::mpu9250::Status last_read_status() const { return last_read_; }
  const ImuUnitParams& params() const { return params_; }

 private:
  void failed_tick(ImuNodeCounters& c);

  drivers::mpu9250::Mpu9250& imu_;
  hal::Gpio& gpio_;
  hal::Clock& clock_;
  ImuUnitParams params_;
  drivers::mpu9250::Sample sample_;
  drivers::mpu9250::Status last_read_ = drivers::mpu9250::Status::kNotInitialised;
  std::uint16_t failed_in_a_row_ = 0;
  std::uint64_t t_us_ = 0;
  bool have_time_ = false;  ///< t_us_ holds a tick's time (the hold of a clock step needs one)
  bool time_held_ = false;
  float acc_in_range_m_s2_[3] = {0.0f, 0.0f, 0.0f};  ///< the last accelerometer within range
  bool have_acc_ = false;
  bool edge_ok_ = false;
};

}  // namespace bracelet::app
