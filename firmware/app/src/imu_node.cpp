#include "bracelet/app/imu_node.hpp"

namespace bracelet::app {

namespace mpu = drivers::mpu9250;

template <typename T>
ImuNode<T>::ImuNode(mpu::Mpu9250& imu, hal::Gpio& gpio, hal::Clock& clock,
                    const ImuNodeParams& params, const kernels::MadgwickParams<T>& filter_params)
    : unit_(imu, gpio, clock, params),
      filter_(kernels::OrientFilterParams<T>{kernels::OrientFilterKind::kMadgwick, filter_params,
                                             kernels::OrientEskfParams<T>{}}) {}

template <typename T>
ImuNode<T>::ImuNode(mpu::Mpu9250& imu, hal::Gpio& gpio, hal::Clock& clock,
                    const ImuNodeParams& params,
                    const kernels::OrientFilterParams<T>& filter_params)
    : unit_(imu, gpio, clock, params), filter_(filter_params) {}

template <typename T>
mpu::Status ImuNode<T>::init() {
  counters_ = ImuNodeCounters{};
  oriented_ = false;
  return unit_.init();
}

template <typename T>
TickResult ImuNode<T>::tick() {
  const ImuRead r = unit_.wait_and_read(counters_);
  if (r == ImuRead::kStopped) return TickResult::kStopped;
  t_us_ = unit_.t_us();
  if (r == ImuRead::kNoSample) return TickResult::kNoSample;

  const mpu::Sample& s = unit_.sample();
  using V = kernels::Vec3<T>;
  const V gyr(T(s.gyr_rad_s[0]), T(s.gyr_rad_s[1]), T(s.gyr_rad_s[2]));
  const V acc(T(s.acc_m_s2[0]), T(s.acc_m_s2[1]), T(s.acc_m_s2[2]));
  // An invalid magnetometer sample is a zero vector: the kernel skips the magnetic term.
  const V mag =
      s.mag_valid ? V(T(s.mag_uT[0]), T(s.mag_uT[1]), T(s.mag_uT[2])) : V(T(0), T(0), T(0));
  if (!oriented_) {
    // Initial orientation from the first accelerometer + magnetometer sample (the first usable
    // one), as `host-sim orient` does; the tick that sets it reports it.
    Quat q0 = kernels::quat_identity<T>();
    const bool ok = filter_.use_magnetometer() ? kernels::quat_from_acc_mag(acc, mag, q0)
                                               : kernels::quat_from_acc(acc, q0);
    if (!ok) return TickResult::kNoSample;
    filter_.reset(q0);
    oriented_ = true;
  } else {
    filter_.update(gyr, acc, mag);
  }
  count_saturating(counters_.samples);
  return TickResult::kSample;
}

template class ImuNode<float>;
template class ImuNode<double>;
template class ImuNode<fx::fixed_t>;

}  // namespace bracelet::app
