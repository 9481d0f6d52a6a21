#include "trace/recording.hpp"

#include <algorithm>
#include <vector>

namespace bracelet::hostsim::trace {

hal::Status RecordingSpi::transfer(std::uint8_t cs, const std::uint8_t* tx, std::uint8_t* rx,
                                   std::size_t len, std::uint32_t clock_hz) {
  Record r;
  r.kind = Kind::kSpi;
  r.t_us = rec_.now_us();
  r.target = cs;
  r.clock_hz = clock_hz;
  r.tx = tx ? std::vector<std::uint8_t>(tx, tx + len) : std::vector<std::uint8_t>(len, 0);
  // The inner backend always gets a receive buffer so that what came in is recorded.
  std::vector<std::uint8_t> in(len, 0);
  r.status = inner_.transfer(cs, tx, in.data(), len, clock_hz);
  if (r.status == hal::Status::kOk) {
    r.rx = in;
    if (rx) std::copy(in.begin(), in.end(), rx);
  }
  const hal::Status st = r.status;
  rec_.add(std::move(r));
  return st;
}

hal::Status RecordingI2c::write(std::uint8_t addr7, const std::uint8_t* data, std::size_t len) {
  Record r;
  r.kind = Kind::kI2cWrite;
  r.target = addr7;
  r.tx.assign(data, data + len);
  r.t_us = rec_.now_us();
  r.status = inner_.write(addr7, data, len);
  const hal::Status st = r.status;
  rec_.add(std::move(r));
  return st;
}

hal::Status RecordingI2c::read(std::uint8_t addr7, std::uint8_t* data, std::size_t len) {
  Record r;
  r.kind = Kind::kI2cRead;
  r.target = addr7;
  r.rx_len = len;
  r.t_us = rec_.now_us();
  r.status = inner_.read(addr7, data, len);
  if (r.status == hal::Status::kOk) r.rx.assign(data, data + len);
  const hal::Status st = r.status;
  rec_.add(std::move(r));
  return st;
}

hal::Status RecordingI2c::write_read(std::uint8_t addr7, const std::uint8_t* wdata,
                                     std::size_t wlen, std::uint8_t* rdata, std::size_t rlen) {
  Record r;
  r.kind = Kind::kI2cWriteRead;
  r.target = addr7;
  r.tx.assign(wdata, wdata + wlen);
  r.rx_len = rlen;
  r.t_us = rec_.now_us();
  r.status = inner_.write_read(addr7, wdata, wlen, rdata, rlen);
  if (r.status == hal::Status::kOk) r.rx.assign(rdata, rdata + rlen);
  const hal::Status st = r.status;
  rec_.add(std::move(r));
  return st;
}

hal::Status RecordingGpio::set(std::uint32_t line, bool level) {
  Record r;
  r.kind = Kind::kGpioSet;
  r.target = line;
  r.level = level;
  r.t_us = rec_.now_us();
  r.status = inner_.set(line, level);
  const hal::Status st = r.status;
  rec_.add(std::move(r));
  return st;
}

hal::Status RecordingGpio::get(std::uint32_t line, bool& level) {
  Record r;
  r.kind = Kind::kGpioGet;
  r.target = line;
  r.t_us = rec_.now_us();
  r.status = inner_.get(line, level);
  r.level = level;
  const hal::Status st = r.status;
  rec_.add(std::move(r));
  return st;
}

hal::Status RecordingGpio::wait_edge(std::uint32_t line, hal::Edge edge, std::uint32_t timeout_us,
                                     std::uint64_t& t_us) {
  Record r;
  r.kind = Kind::kGpioWait;
  r.target = line;
  r.edge = edge;
  r.timeout_us = timeout_us;
  r.t_us = rec_.now_us();
  r.status = inner_.wait_edge(line, edge, timeout_us, t_us);
  r.value_us = r.status == hal::Status::kOk ? t_us : 0;
  const hal::Status st = r.status;
  rec_.add(std::move(r));
  return st;
}

std::uint64_t RecordingClock::now_us() {
  Record r;
  r.kind = Kind::kClockNow;
  r.value_us = inner_.now_us();
  r.t_us = r.value_us;
  const std::uint64_t v = r.value_us;
  rec_.add(std::move(r));
  return v;
}

void RecordingClock::sleep_us(std::uint32_t us) {
  Record r;
  r.kind = Kind::kClockSleep;
  r.value_us = us;
  r.t_us = rec_.now_us();
  rec_.add(std::move(r));
  inner_.sleep_us(us);
}

}  // namespace bracelet::hostsim::trace
