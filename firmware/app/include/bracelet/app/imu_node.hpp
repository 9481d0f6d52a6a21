// The node's IMU loop, one tick per MPU-9250 sample (100 Hz):
//   wait for the data-ready edge on the HAL GPIO -> driver burst read -> orientation filter ->
// q_nav_body. The filter is a setting (kernels/orient_filter.hpp): Madgwick (RK4, the kernel's
// default MadgwickParams, as `host-sim orient` without --filter; the default) or the project's
// OrientEskf (`host-sim orient --filter best`).
// The arm node (arm_node.hpp) is the full scheduler with UWB; this is the IMU-only loop of one
// unit, which the MCU and Linux images also run. The wait, the read and the fault handling are
// ImuUnit's (imu_unit.hpp). No heap, no exceptions, no host headers: it builds for the kernels'
// cross targets.
#pragma once

#include <cstdint>

#include "bracelet/app/imu_unit.hpp"
#include "bracelet/drivers/mpu9250/mpu9250.hpp"
#include "bracelet/hal/interfaces.hpp"
#include "bracelet/kernels/madgwick.hpp"
#include "bracelet/kernels/orient_filter.hpp"
#include "bracelet/kernels/quaternion.hpp"

namespace bracelet::app {

/// The IMU-only loop's settings are one unit's (imu_unit.hpp).
using ImuNodeParams = ImuUnitParams;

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
  /// The filter chosen by `filter_params.kind`.
  ImuNode(drivers::mpu9250::Mpu9250& imu, hal::Gpio& gpio, hal::Clock& clock,
          const ImuNodeParams& params, const kernels::OrientFilterParams<T>& filter_params);

  /// Initialises the driver (the IMU); the orientation is set from the first sample.
  drivers::mpu9250::Status init();
  /// One tick: wait, read, filter.
  TickResult tick();

  /// Orientation after the last kSample tick (identity before the first).
  const Quat& q_nav_body() const { return filter_.q_nav_body(); }
  bool orientation_initialised() const { return oriented_; }
  /// Time of the last tick [us of the HAL clock]: its data-ready edge, or the poll after a missed
  /// one. After a kSample tick, the time of that sample.
  std::uint64_t t_us() const { return t_us_; }
  const ImuNodeCounters& counters() const { return counters_; }
  const drivers::mpu9250::Sample& last_sample() const { return unit_.sample(); }
  /// Status of the last driver read.
  drivers::mpu9250::Status last_read_status() const { return unit_.last_read_status(); }
  const kernels::OrientFilter<T>& filter() const { return filter_; }

 private:
  ImuUnit unit_;
  kernels::OrientFilter<T> filter_;
  ImuNodeCounters counters_;
  std::uint64_t t_us_ = 0;
  bool oriented_ = false;
};

extern template class ImuNode<float>;
extern template class ImuNode<double>;
extern template class ImuNode<fx::fixed_t>;

}  // namespace bracelet::app
