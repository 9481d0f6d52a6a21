#include "bracelet/app/imu_unit.hpp"

namespace bracelet::app {

namespace mpu = drivers::mpu9250;

mpu::Status ImuUnit::init() {
  failed_in_a_row_ = 0;
  have_time_ = false;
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
      break;
    case mpu::Status::kSaturated:
      count_saturating(c.saturated);
      return ImuRead::kNoSample;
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
  if (edge_ok_) failed_in_a_row_ = 0;
  return ImuRead::kSample;
}

}  // namespace bracelet::app
