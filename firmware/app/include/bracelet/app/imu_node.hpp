// The node's IMU loop, one tick per MPU-9250 sample (100 Hz):
//   wait for the data-ready edge on the HAL GPIO -> driver burst read -> Madgwick (RK4, the
//   kernel's default MadgwickParams, as `host-sim orient` without --filter) -> q_nav_body.
// The arm/node-loop issue grows this into the full scheduler (a UWB round every 10th tick, output
// records on the link); tick() is the unit it calls. No heap, no exceptions, no host headers: it
// builds for the kernels' cross targets.
//
// Faults are counted, never fatal: a data-ready edge that does not come within the timeout is a
// missed data-ready, and the tick then polls the chip (INT_STATUS tells whether a sample is there);
// a read that fails (bus error, NACK, timeout, stuck data) skips the filter step; after
// `recover_after_failed_ticks` failed ticks in a row (a missed edge counts as failed even when the
// poll found a sample: a chip that reset itself still samples, with its configuration lost) the
// driver is re-initialised. Saturated samples
// are used (counted); a magnetometer overflow drops the magnetometer term for that tick only.
#pragma once

#include <cstdint>

#include "bracelet/drivers/mpu9250/mpu9250.hpp"
#include "bracelet/hal/interfaces.hpp"
#include "bracelet/kernels/madgwick.hpp"
#include "bracelet/kernels/quaternion.hpp"

namespace bracelet::app {

struct ImuNodeParams {
  /// GPIO line (backend index) of the MPU-9250 INT pin.
  std::uint32_t int_line = 0;
  /// Longest wait for a data-ready edge [us]: 1.5 sample periods at 100 Hz.
  std::uint32_t data_ready_timeout_us = 15000;
  /// Failed ticks in a row (no usable sample) before the driver is re-initialised.
  std::uint16_t recover_after_failed_ticks = 10;
};

/// What the loop counted since init (all monotonic).
struct ImuNodeCounters {
  std::uint32_t ticks = 0;              ///< tick() calls that did not stop
  std::uint32_t samples = 0;            ///< samples that reached the filter (or initialised it)
  std::uint32_t missed_data_ready = 0;  ///< waits that timed out
  std::uint32_t gpio_faults = 0;        ///< waits that failed otherwise
  std::uint32_t no_new_data = 0;        ///< reads with no new sample (after a missed edge)
  std::uint32_t bus_faults = 0;         ///< reads failed: NACK, timeout, bus error
  std::uint32_t stuck = 0;              ///< reads flagged stuck
  std::uint32_t saturated = 0;          ///< samples with an axis at full scale (used)
  std::uint32_t mag_overflow = 0;       ///< samples with a magnetometer overflow (mag not used)
  std::uint32_t recoveries = 0;         ///< driver re-initialisations that succeeded
  std::uint32_t recovery_failures = 0;  ///< ... that failed
};

enum class TickResult : std::uint8_t {
  kSample,    ///< a new orientation for sample time t_us()
  kNoSample,  ///< this tick gave no sample (counted in counters())
  kStopped,   ///< the HAL has nothing more (end of a replayed trace or of a device feed, or a
              ///< replay divergence): the loop ends
};

template <typename T>
class ImuNode {
 public:
  using Quat = kernels::Quat<T>;

  ImuNode(drivers::mpu9250::Mpu9250& imu, hal::Gpio& gpio, hal::Clock& clock,
          const ImuNodeParams& params = ImuNodeParams{},
          const kernels::MadgwickParams<T>& filter_params = kernels::MadgwickParams<T>{});

  /// Initialises the driver (the IMU); the orientation is set from the first sample.
  drivers::mpu9250::Status init();
  /// One tick: wait, read, filter.
  TickResult tick();

  /// Orientation after the last kSample tick (identity before the first).
  const Quat& q_nav_body() const { return filter_.state().q_nav_body; }
  bool orientation_initialised() const { return oriented_; }
  /// Time of the last tick [us of the HAL clock]: its data-ready edge, or the poll after a missed
  /// one. After a kSample tick, the time of that sample.
  std::uint64_t t_us() const { return t_us_; }
  const ImuNodeCounters& counters() const { return counters_; }
  const drivers::mpu9250::Sample& last_sample() const { return sample_; }
  /// Status of the last driver read.
  drivers::mpu9250::Status last_read_status() const { return last_read_; }
  const kernels::Madgwick<T>& filter() const { return filter_; }

 private:
  void failed_tick();

  drivers::mpu9250::Mpu9250& imu_;
  hal::Gpio& gpio_;
  hal::Clock& clock_;
  ImuNodeParams params_;
  kernels::Madgwick<T> filter_;
  drivers::mpu9250::Sample sample_;
  drivers::mpu9250::Status last_read_ = drivers::mpu9250::Status::kNotInitialised;
  ImuNodeCounters counters_;
  std::uint16_t failed_in_a_row_ = 0;
  std::uint64_t t_us_ = 0;
  bool oriented_ = false;
};

extern template class ImuNode<float>;
extern template class ImuNode<double>;
extern template class ImuNode<fx::fixed_t>;

}  // namespace bracelet::app
