#include "bracelet/app/imu_node.hpp"

namespace bracelet::app {

namespace mpu = drivers::mpu9250;

template <typename T>
ImuNode<T>::ImuNode(mpu::Mpu9250& imu, hal::Gpio& gpio, hal::Clock& clock,
                    const ImuNodeParams& params, const kernels::MadgwickParams<T>& filter_params)
    : imu_(imu), gpio_(gpio), clock_(clock), params_(params), filter_(filter_params) {}

template <typename T>
mpu::Status ImuNode<T>::init() {
  counters_ = ImuNodeCounters{};
  failed_in_a_row_ = 0;
  oriented_ = false;
  last_read_ = imu_.init();
  return last_read_;
}

template <typename T>
void ImuNode<T>::failed_tick() {
  if (++failed_in_a_row_ < params_.recover_after_failed_ticks) return;
  failed_in_a_row_ = 0;
  if (imu_.recover() == mpu::Status::kOk) {
    ++counters_.recoveries;
  } else {
    ++counters_.recovery_failures;
  }
}

template <typename T>
TickResult ImuNode<T>::tick() {
  std::uint64_t t = 0;
  const hal::Status ws =
      gpio_.wait_edge(params_.int_line, hal::Edge::kRising, params_.data_ready_timeout_us, t);
  if (ws == hal::Status::kEndOfTrace || ws == hal::Status::kDiverged) return TickResult::kStopped;
  ++counters_.ticks;
  const bool edge_ok = ws == hal::Status::kOk;
  if (!edge_ok) {
    if (ws == hal::Status::kTimeout) {
      ++counters_.missed_data_ready;
    } else {
      ++counters_.gpio_faults;
    }
    // A missed edge counts towards recovery even when the poll below finds a sample: a chip that
    // reset itself lost its interrupt (and full-scale) configuration but still samples.
    failed_tick();
    t = clock_.now_us();  // poll: INT_STATUS says whether a sample is there
  }
  t_us_ = t;

  last_read_ = imu_.read(sample_);
  switch (last_read_) {
    case mpu::Status::kOk:
      break;
    case mpu::Status::kSaturated:
      ++counters_.saturated;
      break;
    case mpu::Status::kMagOverflow:
      ++counters_.mag_overflow;
      break;
    case mpu::Status::kNoNewData:
      ++counters_.no_new_data;
      failed_tick();
      return TickResult::kNoSample;
    case mpu::Status::kStuckData:
      ++counters_.stuck;
      failed_tick();
      return TickResult::kNoSample;
    default:  // bus faults, not initialised, wrong chip
      ++counters_.bus_faults;
      failed_tick();
      return TickResult::kNoSample;
  }
  if (edge_ok) failed_in_a_row_ = 0;

  using V = kernels::Vec3<T>;
  const V gyr(T(sample_.gyr_rad_s[0]), T(sample_.gyr_rad_s[1]), T(sample_.gyr_rad_s[2]));
  const V acc(T(sample_.acc_m_s2[0]), T(sample_.acc_m_s2[1]), T(sample_.acc_m_s2[2]));
  // An invalid magnetometer sample is a zero vector: the kernel skips the magnetic term.
  const V mag = sample_.mag_valid
                    ? V(T(sample_.mag_uT[0]), T(sample_.mag_uT[1]), T(sample_.mag_uT[2]))
                    : V(T(0), T(0), T(0));
  if (!oriented_) {
    // Initial orientation from the first accelerometer + magnetometer sample (the first usable
    // one), as `host-sim orient` does; the tick that sets it reports it.
    Quat q0 = kernels::quat_identity<T>();
    const bool ok = filter_.params().use_magnetometer ? kernels::quat_from_acc_mag(acc, mag, q0)
                                                      : kernels::quat_from_acc(acc, q0);
    if (!ok) return TickResult::kNoSample;
    filter_.reset(q0);
    oriented_ = true;
  } else {
    filter_.update(gyr, acc, mag);
  }
  ++counters_.samples;
  return TickResult::kSample;
}

template class ImuNode<float>;
template class ImuNode<double>;
template class ImuNode<fx::fixed_t>;

}  // namespace bracelet::app
