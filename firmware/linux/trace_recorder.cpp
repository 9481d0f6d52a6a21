#include "bracelet/linux/trace_recorder.hpp"

#include <cerrno>
#include <cstring>

namespace bracelet::linux_node {

namespace {
const char* edge_name(hal::Edge e) {
  switch (e) {
    case hal::Edge::kRising:
      return "rising";
    case hal::Edge::kFalling:
      return "falling";
    case hal::Edge::kBoth:
      return "both";
  }
  return "rising";
}
}  // namespace

TraceRecorder::~TraceRecorder() {
  std::string ignored;
  if (f_) close(ignored);
}

bool TraceRecorder::open(const std::string& path, const std::string& producer,
                         const std::vector<std::string>& devices, std::string& error,
                         const std::vector<std::string>& calibrations) {
  f_ = std::fopen(path.c_str(), "w");
  if (!f_) {
    error = path + ": cannot create the trace (" + std::strerror(errno) + ")";
    return false;
  }
  path_ = path;
  std::string h = "bracelet-trace 1\nproducer " + producer + "\n";
  for (const auto& d : devices) h += "device " + d + "\n";
  for (const auto& c : calibrations) h += "calibration " + c + "\n";
  h += "---\n";
  if (std::fputs(h.c_str(), f_) < 0) write_failed_ = true;
  return true;
}

bool TraceRecorder::close(std::string& error) {
  if (!f_) return true;
  std::fprintf(f_, "end %zu\n", records_);
  if (std::fclose(f_) != 0) write_failed_ = true;
  f_ = nullptr;
  if (write_failed_) {
    error = path_ + ": writing the trace failed (disk full?)";
    return false;
  }
  return true;
}

void TraceRecorder::begin(const char* kind) {
  line_ = std::to_string(time_.now_us());
  line_ += ' ';
  line_ += kind;
}

void TraceRecorder::hex(const std::uint8_t* d, std::size_t len, bool zeros_if_null) {
  static const char kDigits[] = "0123456789abcdef";
  line_ += ' ';
  if (len == 0 || (!d && !zeros_if_null)) {
    line_ += '-';
    return;
  }
  for (std::size_t i = 0; i < len; ++i) {
    const std::uint8_t b = d ? d[i] : 0;
    line_ += kDigits[b >> 4];
    line_ += kDigits[b & 0xF];
  }
}

void TraceRecorder::finish_line() {
  if (!f_) return;
  line_ += '\n';
  if (std::fputs(line_.c_str(), f_) < 0) write_failed_ = true;
  ++records_;
}

void TraceRecorder::spi(std::uint8_t cs, std::uint32_t clock_hz, const std::uint8_t* tx,
                        const std::uint8_t* rx, std::size_t len, hal::Status s) {
  begin("spi");
  line_ += ' ' + std::to_string(cs) + ' ' + std::to_string(clock_hz);
  hex(tx, len, true);
  if (s == hal::Status::kOk)
    hex(rx, len, true);
  else
    line_ += " -";
  line_ += ' ';
  line_ += hal::to_string(s);
  finish_line();
}

static std::string addr_text(std::uint8_t a) {
  char b[8];
  std::snprintf(b, sizeof b, "0x%02x", static_cast<unsigned>(a));
  return b;
}

void TraceRecorder::i2c_write(std::uint8_t addr, const std::uint8_t* d, std::size_t len,
                              hal::Status s) {
  begin("i2c-w");
  line_ += ' ' + addr_text(addr);
  hex(d, len, false);
  line_ += ' ';
  line_ += hal::to_string(s);
  finish_line();
}

void TraceRecorder::i2c_read(std::uint8_t addr, const std::uint8_t* rx, std::size_t len,
                             hal::Status s) {
  begin("i2c-r");
  line_ += ' ' + addr_text(addr) + ' ' + std::to_string(len);
  if (s == hal::Status::kOk)
    hex(rx, len, true);
  else
    line_ += " -";
  line_ += ' ';
  line_ += hal::to_string(s);
  finish_line();
}

void TraceRecorder::i2c_write_read(std::uint8_t addr, const std::uint8_t* w, std::size_t wlen,
                                   const std::uint8_t* rx, std::size_t rlen, hal::Status s) {
  begin("i2c-wr");
  line_ += ' ' + addr_text(addr);
  hex(w, wlen, false);
  line_ += ' ' + std::to_string(rlen);
  if (s == hal::Status::kOk)
    hex(rx, rlen, true);
  else
    line_ += " -";
  line_ += ' ';
  line_ += hal::to_string(s);
  finish_line();
}

void TraceRecorder::gpio_set(std::uint32_t line, bool level, hal::Status s) {
  begin("gpio-set");
  line_ += ' ' + std::to_string(line) + (level ? " 1 " : " 0 ") + hal::to_string(s);
  finish_line();
}

void TraceRecorder::gpio_get(std::uint32_t line, bool level, hal::Status s) {
  begin("gpio-get");
  line_ += ' ' + std::to_string(line) + (level ? " 1 " : " 0 ") + hal::to_string(s);
  finish_line();
}

void TraceRecorder::gpio_wait(std::uint32_t line, hal::Edge edge, std::uint32_t timeout_us,
                              std::uint64_t t_edge, hal::Status s) {
  begin("gpio-wait");
  line_ += ' ' + std::to_string(line) + ' ' + edge_name(edge) + ' ' + std::to_string(timeout_us) +
           ' ' + std::to_string(s == hal::Status::kOk ? t_edge : 0) + ' ' + hal::to_string(s);
  finish_line();
}

void TraceRecorder::clock_now(std::uint64_t v) {
  begin("clock-now");
  line_ += ' ' + std::to_string(v);
  finish_line();
}

void TraceRecorder::clock_sleep(std::uint32_t us) {
  begin("clock-sleep");
  line_ += ' ' + std::to_string(us);
  finish_line();
}

hal::Status RecordingSpi::transfer(std::uint8_t cs, const std::uint8_t* tx, std::uint8_t* rx,
                                   std::size_t len, std::uint32_t clock_hz) {
  // The trace holds the bytes clocked in even when the caller discards them.
  std::uint8_t* in = rx;
  if (!in) {
    rx_.assign(len, 0);
    in = rx_.data();
  }
  const hal::Status s = inner_.transfer(cs, tx, in, len, clock_hz);
  rec_.spi(cs, clock_hz, tx, in, len, s);
  return s;
}

hal::Status RecordingI2c::write(std::uint8_t addr7, const std::uint8_t* data, std::size_t len) {
  const hal::Status s = inner_.write(addr7, data, len);
  rec_.i2c_write(addr7, data, len, s);
  return s;
}

hal::Status RecordingI2c::read(std::uint8_t addr7, std::uint8_t* data, std::size_t len) {
  const hal::Status s = inner_.read(addr7, data, len);
  rec_.i2c_read(addr7, data, len, s);
  return s;
}

hal::Status RecordingI2c::write_read(std::uint8_t addr7, const std::uint8_t* wdata,
                                     std::size_t wlen, std::uint8_t* rdata, std::size_t rlen) {
  const hal::Status s = inner_.write_read(addr7, wdata, wlen, rdata, rlen);
  rec_.i2c_write_read(addr7, wdata, wlen, rdata, rlen, s);
  return s;
}

hal::Status RecordingGpio::set(std::uint32_t line, bool level) {
  const hal::Status s = inner_.set(line, level);
  rec_.gpio_set(line, level, s);
  return s;
}

hal::Status RecordingGpio::get(std::uint32_t line, bool& level) {
  const hal::Status s = inner_.get(line, level);
  rec_.gpio_get(line, level, s);
  return s;
}

hal::Status RecordingGpio::wait_edge(std::uint32_t line, hal::Edge edge, std::uint32_t timeout_us,
                                     std::uint64_t& t_us) {
  const hal::Status s = inner_.wait_edge(line, edge, timeout_us, t_us);
  rec_.gpio_wait(line, edge, timeout_us, t_us, s);
  return s;
}

std::uint64_t RecordingClock::now_us() {
  const std::uint64_t v = inner_.now_us();
  rec_.clock_now(v);
  return v;
}

void RecordingClock::sleep_us(std::uint32_t us) {
  rec_.clock_sleep(us);
  inner_.sleep_us(us);
}

}  // namespace bracelet::linux_node
