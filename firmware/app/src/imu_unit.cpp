#include "bracelet/app/imu_unit.hpp"

namespace bracelet::app {

namespace mpu = drivers::mpu9250;

mpu::Status ImuUnit::init() {
  failed_in_a_row_ = 0;
  have_time_ = false;
  have_acc_ = false;
  last_read_ = imu_.init();
  return last_read_;
}

void ImuUnit::failed_tick(ImuNodeCounters& c) {
  if (failed_in_a_row_ < 0xFFFF) ++failed_in_a_row_;
  if (failed_in_a_row_ < params_.recover_after_failed_ticks) return;
  failed_in_a_row_ = 0;
  count_saturating(imu_.recover() == mpu::Status::kOk ? c.recoveries : c.recovery_failures);
}

ImuRead ImuUnit::wait_and_read(ImuNodeCounters& c) {
  std::uint64_t t = 0;
  const hal::Status ws =
      gpio_.wait_edge(params_.int_line, hal::Edge::kRising, params_.data_ready_timeout_us, t);
  if (ws == hal::Status::kEndOfTrace || ws == hal::Status::kDiverged) return ImuRead::kStopped;
  count_saturating(c.ticks);
  edge_ok_ = ws == hal::Status::kOk;
  if (!edge_ok_) {
    count_saturating(ws == hal::Status::kTimeout ? c.missed_data_ready : c.gpio_faults);
    // A missed edge counts towards recovery even when the poll below finds a sample: a chip that
    // reset itself lost its interrupt (and full-scale) configuration but still samples.
    failed_tick(c);
    t = clock_.now_us();  // poll: INT_STATUS says whether a sample is there
  }
  time_held_ = have_time_ && t < t_us_;
  if (time_held_) {
    count_saturating(c.clock_backwards);
    t = t_us_;
  }
  t_us_ = t;
  have_time_ = true;

  last_read_ = imu_.read(sample_);
  switch (last_read_) {
    case mpu::Status::kOk:
    case mpu::Status::kSaturated:
      break;
    case mpu::Status::kMagOverflow:
      count_saturating(c.mag_overflow);
      break;
    case mpu::Status::kNoNewData:
      count_saturating(c.no_new_data);
      failed_tick(c);
      return ImuRead::kNoSample;
    case mpu::Status::kStuckData:
      count_saturating(c.stuck);
      failed_tick(c);
      return ImuRead::kNoSample;
    default:  // bus faults, not initialised, wrong chip
      count_saturating(c.bus_faults);
      failed_tick(c);
      return ImuRead::kNoSample;
  }
  // Full scale (the flags, whatever status ranked first): the axis clipped, its value unknown.
  // A clipped rate cannot be integrated: no sample. A clipped accelerometer is replaced by the
  // last one within range (held, as a missed sample is; a zero vector, the kernels' "no
  // measurement", before the first), the flag kept.
  const bool gyr_full = (sample_.flags & mpu::kSampleGyrSaturated) != 0;
  const bool acc_full = (sample_.flags & mpu::kSampleAccSaturated) != 0;
  if (gyr_full || acc_full) count_saturating(c.saturated);
  if (gyr_full) return ImuRead::kNoSample;
  for (int i = 0; i < 3; ++i) {
    if (acc_full) {
      sample_.acc_m_s2[i] = have_acc_ ? acc_in_range_m_s2_[i] : 0.0f;
    } else {
      acc_in_range_m_s2_[i] = sample_.acc_m_s2[i];
    }
  }
  have_acc_ = have_acc_ || !acc_full;
  if (edge_ok_) failed_in_a_row_ = 0;
  return ImuRead::kSample;
}

}  // namespace bracelet::app
