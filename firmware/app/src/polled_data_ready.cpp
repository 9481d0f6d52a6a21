#include "bracelet/app/polled_data_ready.hpp"

namespace bracelet::app {

void PolledDataReady::add_mpu9250(std::uint32_t line, drivers::mpu9250::Mpu9250& imu) {
  if (line < kMaxLines) lines_[line] = {Kind::kMpu, &imu, nullptr};
}

void PolledDataReady::add_dw1000(std::uint32_t line, dw1000::Dw1000& radio) {
  if (line < kMaxLines) lines_[line] = {Kind::kDw, nullptr, &radio};
}

void PolledDataReady::add_output(std::uint32_t line) {
  if (line < kMaxLines) lines_[line] = {Kind::kOutput, nullptr, nullptr};
}

hal::Status PolledDataReady::poll(const Line& l, bool& level) {
  ++polls_;
  if (l.kind == Kind::kMpu) {
    const drivers::mpu9250::Status st = l.imu->poll_data_ready(level);
    if (st == drivers::mpu9250::Status::kOk) return hal::Status::kOk;
    return l.imu->last_bus_status() == hal::Status::kOk ? hal::Status::kBusError
                                                        : l.imu->last_bus_status();
  }
  return l.radio->irq_pending(level) == dw1000::Error::kOk ? hal::Status::kOk
                                                           : hal::Status::kBusError;
}

hal::Status PolledDataReady::set(std::uint32_t line, bool) {
  if (line >= kMaxLines || lines_[line].kind != Kind::kOutput) return hal::Status::kInvalidArg;
  return hal::Status::kOk;
}

hal::Status PolledDataReady::get(std::uint32_t line, bool& level) {
  if (line >= kMaxLines) return hal::Status::kInvalidArg;
  const Line& l = lines_[line];
  if (l.kind == Kind::kOutput) {
    level = false;
    return hal::Status::kOk;
  }
  if (l.kind == Kind::kNone) return hal::Status::kInvalidArg;
  return poll(l, level);
}

hal::Status PolledDataReady::wait_edge(std::uint32_t line, hal::Edge edge, std::uint32_t timeout_us,
                                       std::uint64_t& t_us) {
  if (line >= kMaxLines || edge == hal::Edge::kFalling) return hal::Status::kInvalidArg;
  const Line& l = lines_[line];
  if (l.kind != Kind::kMpu && l.kind != Kind::kDw) return hal::Status::kInvalidArg;
  // The first poll before the clock is read: a replay whose trace is over stops at it.
  bool level = false;
  hal::Status st = poll(l, level);
  if (st != hal::Status::kOk) return st;
  const std::uint64_t start = clock_.now_us();
  if (level) {
    t_us = start;
    return hal::Status::kOk;
  }
  for (std::uint64_t waited = 0; waited < timeout_us;) {
    const std::uint64_t left = timeout_us - waited;
    clock_.sleep_us(static_cast<std::uint32_t>(left < interval_us_ ? left : interval_us_));
    st = poll(l, level);
    if (st != hal::Status::kOk) return st;
    const std::uint64_t now = clock_.now_us();
    if (level) {
      t_us = now;
      return hal::Status::kOk;
    }
    waited = now - start;
  }
  return hal::Status::kTimeout;
}

}  // namespace bracelet::app
