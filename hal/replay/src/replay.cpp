#include "bracelet/hal/replay/replay.hpp"

#include <algorithm>
#include <sstream>
#include <utility>

namespace bracelet::hal::replay {

namespace {

// Why `got` does not match `exp`, or empty when it does.
std::string mismatch(const Record& exp, const Record& got) {
  if (exp.kind != got.kind) return "a different kind of call";
  std::ostringstream o;
  switch (exp.kind) {
    case Kind::kSpi:
      if (exp.target != got.target) return "another chip select";
      if (exp.clock_hz != got.clock_hz) return "another SPI clock";
      if (exp.tx.size() != got.tx.size()) return "another transfer length";
      break;
    case Kind::kI2cWrite:
    case Kind::kI2cRead:
    case Kind::kI2cWriteRead:
      if (exp.target != got.target) return "another I2C address";
      if (exp.tx.size() != got.tx.size()) return "another write length";
      if (exp.rx_len != got.rx_len) return "another read length";
      break;
    case Kind::kGpioSet:
      if (exp.target != got.target) return "another GPIO line";
      if (exp.level != got.level) return "another level";
      return "";
    case Kind::kGpioGet:
      if (exp.target != got.target) return "another GPIO line";
      return "";
    case Kind::kGpioWait:
      if (exp.target != got.target) return "another GPIO line";
      if (exp.edge != got.edge) return "another edge";
      if (exp.timeout_us != got.timeout_us) return "another timeout";
      return "";
    case Kind::kClockNow:
      return "";
    case Kind::kClockSleep:
      if (exp.value_us != got.value_us) return "another sleep duration";
      return "";
  }
  for (std::size_t i = 0; i < exp.tx.size(); ++i) {
    if (exp.tx[i] != got.tx[i]) {
      char buf[96];
      std::snprintf(buf, sizeof buf, "written byte %zu is 0x%02x, the trace has 0x%02x", i,
                    static_cast<unsigned>(got.tx[i]), static_cast<unsigned>(exp.tx[i]));
      return buf;
    }
  }
  return "";
}

}  // namespace

Replay::Replay(const Trace& trace, std::string source)
    : trace_(trace), source_(std::move(source)) {}

const Record* Replay::take(const Record& got) {
  if (diverged_) return nullptr;
  if (next_ >= trace_.records.size()) {
    if (!exhausted_) {
      exhausted_ = true;
      std::ostringstream o;
      o << source_ << ": trace ended after " << trace_.records.size()
        << " transactions; the firmware then asked for " << describe(got);
      error_ = o.str();
    }
    return nullptr;
  }
  const Record& exp = trace_.records[next_];
  const std::string why = mismatch(exp, got);
  if (!why.empty()) {
    diverged_ = true;
    std::ostringstream o;
    o << source_ << ":" << exp.line << ": replay diverged at transaction #" << next_ << " (" << why
      << "): expected " << describe(exp) << ", got " << describe(got);
    error_ = o.str();
    return nullptr;
  }
  ++next_;
  last_time_us_ = std::max(last_time_us_, exp.t_us);
  return &exp;
}

std::string Replay::finish_report() const {
  if (diverged_) return error_;
  if (next_ < trace_.records.size()) {
    const Record& r = trace_.records[next_];
    std::ostringstream o;
    o << source_ << ":" << r.line << ": " << (trace_.records.size() - next_)
      << " transactions left over after the firmware stopped, the first: " << describe(r);
    return o.str();
  }
  return "";
}

hal::Status Replay::SpiPort::transfer(std::uint8_t cs, const std::uint8_t* tx, std::uint8_t* rx,
                                      std::size_t len, std::uint32_t clock_hz) {
  Record got;
  got.kind = Kind::kSpi;
  got.target = cs;
  got.clock_hz = clock_hz;
  got.tx = tx ? std::vector<std::uint8_t>(tx, tx + len) : std::vector<std::uint8_t>(len, 0);
  const Record* exp = r_.take(got);
  if (!exp) return r_.failure_status();
  if (exp->status == hal::Status::kOk && !r_.served_data(*exp, len)) return r_.failure_status();
  if (rx && exp->status == hal::Status::kOk) std::copy(exp->rx.begin(), exp->rx.end(), rx);
  return exp->status;
}

bool Replay::served_data(const Record& exp, std::size_t len) {
  if (exp.rx.size() == len) return true;
  // parse_trace() refuses such a record; a trace built in memory may still hold one.
  diverged_ = true;
  std::ostringstream o;
  o << source_ << ":" << exp.line << ": replay diverged at transaction #" << (next_ - 1)
    << " (the trace's read with status ok holds " << exp.rx.size() << " bytes, the firmware read "
    << len << "): " << describe(exp);
  error_ = o.str();
  return false;
}

hal::Status Replay::I2cPort::serve_read(const Record& got, std::uint8_t* data, std::size_t len) {
  const Record* exp = r_.take(got);
  if (!exp) return r_.failure_status();
  if (exp->status == hal::Status::kOk && !r_.served_data(*exp, len)) return r_.failure_status();
  if (data && exp->status == hal::Status::kOk) std::copy(exp->rx.begin(), exp->rx.end(), data);
  return exp->status;
}

hal::Status Replay::I2cPort::write(std::uint8_t addr7, const std::uint8_t* data, std::size_t len) {
  Record got;
  got.kind = Kind::kI2cWrite;
  got.target = addr7;
  got.tx.assign(data, data + len);
  return serve_read(got, nullptr, 0);
}

hal::Status Replay::I2cPort::read(std::uint8_t addr7, std::uint8_t* data, std::size_t len) {
  Record got;
  got.kind = Kind::kI2cRead;
  got.target = addr7;
  got.rx_len = len;
  return serve_read(got, data, len);
}

hal::Status Replay::I2cPort::write_read(std::uint8_t addr7, const std::uint8_t* wdata,
                                        std::size_t wlen, std::uint8_t* rdata, std::size_t rlen) {
  Record got;
  got.kind = Kind::kI2cWriteRead;
  got.target = addr7;
  got.tx.assign(wdata, wdata + wlen);
  got.rx_len = rlen;
  return serve_read(got, rdata, rlen);
}

hal::Status Replay::GpioPort::set(std::uint32_t line, bool level) {
  Record got;
  got.kind = Kind::kGpioSet;
  got.target = line;
  got.level = level;
  const Record* exp = r_.take(got);
  return exp ? exp->status : r_.failure_status();
}

hal::Status Replay::GpioPort::get(std::uint32_t line, bool& level) {
  Record got;
  got.kind = Kind::kGpioGet;
  got.target = line;
  const Record* exp = r_.take(got);
  if (!exp) return r_.failure_status();
  level = exp->level;
  return exp->status;
}

hal::Status Replay::GpioPort::wait_edge(std::uint32_t line, hal::Edge edge,
                                        std::uint32_t timeout_us, std::uint64_t& t_us) {
  Record got;
  got.kind = Kind::kGpioWait;
  got.target = line;
  got.edge = edge;
  got.timeout_us = timeout_us;
  const Record* exp = r_.take(got);
  if (!exp) return r_.failure_status();
  if (exp->status == hal::Status::kOk) t_us = exp->value_us;
  return exp->status;
}

std::uint64_t Replay::ClockPort::now_us() {
  Record got;
  got.kind = Kind::kClockNow;
  const Record* exp = r_.take(got);
  return exp ? exp->value_us : r_.last_time_us_;
}

void Replay::ClockPort::sleep_us(std::uint32_t us) {
  Record got;
  got.kind = Kind::kClockSleep;
  got.value_us = us;
  r_.take(got);
}

}  // namespace bracelet::hal::replay
