#include "bracelet/hal/mcu/packed_replay.hpp"

#include "bracelet/hal/mcu/text.hpp"

#include <cstring>

namespace bracelet::hal::mcu {

namespace {

const char* kind_name(std::uint8_t k) {
  static const char* const kNames[] = {"?",         "spi",        "i2c-w",    "i2c-r",
                                       "i2c-wr",    "gpio-set",   "gpio-get", "gpio-wait",
                                       "clock-now", "clock-sleep"};
  return k < 10 ? kNames[k] : "?";
}

std::uint32_t rd32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | static_cast<std::uint32_t>(p[1]) << 8 |
         static_cast<std::uint32_t>(p[2]) << 16 | static_cast<std::uint32_t>(p[3]) << 24;
}

}  // namespace

PackedReplay::PackedReplay(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {
  TextBuf e(error_, sizeof error_);
  if (!data || size < 16 || data[0] != 'B' || data[1] != 'T' || data[2] != 'P' || data[3] != '1') {
    e.put("packed trace: no BTP1 header (make it with toolchain/trace_pack.py)");
    return;
  }
  if (data[4] > 2) {
    e.put("packed trace: bus byte ").dec(data[4]).put(" (0 SPI, 1 I2C, 2 arm node)");
    return;
  }
  info_.bus = static_cast<PackedBus>(data[4]);
  if (info_.bus == PackedBus::kArmNode) {
    if (size < 24 || data[5] < 1 || data[5] > 2) {
      e.put("packed trace: arm node header: ")
          .put(size < 24 ? "no wiring block" : "units byte not 1 or 2");
      return;
    }
    ArmWiring& w = info_.arm;
    w.units = data[5];
    for (int u = 0; u < 2; ++u) {
      w.mpu_cs[u] = data[16 + u];
      w.mpu_int_line[u] = data[18 + u];
      w.dw_cs[u] = data[20 + u];
      w.dw_irq_line[u] = data[22 + u];
    }
    pos_ = 24;
  }
  info_.target = data[5];
  info_.int_line = data[6];
  info_.records = rd32(data + 8);
  info_.first_line = rd32(data + 12);
  valid_ = true;
}

bool PackedReplay::get_u8(std::uint8_t& v) {
  if (pos_ >= size_) return false;
  v = data_[pos_++];
  return true;
}

bool PackedReplay::get_varint(std::uint64_t& v) {
  v = 0;
  for (unsigned shift = 0; shift < 64; shift += 7) {
    std::uint8_t b = 0;
    if (!get_u8(b)) return false;
    v |= static_cast<std::uint64_t>(b & 0x7Fu) << shift;
    if (!(b & 0x80u)) return true;
  }
  return false;
}

bool PackedReplay::get_bytes(std::uint32_t n, const std::uint8_t*& p) {
  if (n > size_ - pos_) return false;
  p = data_ + pos_;
  pos_ += n;
  return true;
}

bool PackedReplay::decode(Rec& r) {
  std::uint8_t b0 = 0, u = 0;
  std::uint64_t v = 0;
  if (!get_u8(b0)) return false;
  r = Rec{};
  r.kind = b0 & 0x0Fu;
  r.status = static_cast<hal::Status>((b0 >> 4) & 0x07u);
  const bool repeat = (b0 & 0x80u) != 0;
  const bool ok = r.status == hal::Status::kOk;
  auto writes = [&](std::uint32_t n) {
    r.wlen = n;
    if (repeat) {
      if (last_wlen_[r.kind] != n) return false;
      r.w = last_w_[r.kind];
    } else if (!get_bytes(n, r.w)) {
      return false;
    }
    last_w_[r.kind] = r.w;
    last_wlen_[r.kind] = n;
    return true;
  };
  auto zig = [&](std::uint64_t& out) {
    if (!get_varint(v)) return false;
    const std::int64_t d =
        (v & 1u) ? -static_cast<std::int64_t>(v >> 1) - 1 : static_cast<std::int64_t>(v >> 1);
    out = static_cast<std::uint64_t>(static_cast<std::int64_t>(last_us_) + d);
    last_us_ = out;
    return true;
  };
  switch (r.kind) {
    case kSpi:
      if (!get_u8(u)) return false;
      r.target = u;
      if (!get_varint(v)) return false;
      r.clock_hz = static_cast<std::uint32_t>(v);
      if (!get_varint(v) || !writes(static_cast<std::uint32_t>(v))) return false;
      r.rlen = r.wlen;
      return !ok || get_bytes(r.rlen, r.r);
    case kI2cW:
    case kI2cR:
    case kI2cWr:
      if (!get_u8(u)) return false;
      r.target = u;
      if (r.kind != kI2cR) {
        if (!get_varint(v) || !writes(static_cast<std::uint32_t>(v))) return false;
      }
      if (r.kind == kI2cW) return true;
      if (!get_varint(v)) return false;
      r.rlen = static_cast<std::uint32_t>(v);
      return !ok || get_bytes(r.rlen, r.r);
    case kGpioSet:
    case kGpioGet:
      if (!get_varint(v) || !get_u8(r.level)) return false;
      r.target = static_cast<std::uint32_t>(v);
      return true;
    case kGpioWait:
      if (!get_varint(v) || !get_u8(r.edge)) return false;
      r.target = static_cast<std::uint32_t>(v);
      if (!get_varint(v)) return false;
      r.timeout_us = static_cast<std::uint32_t>(v);
      return !ok || zig(r.value_us);
    case kClockNow:
      return zig(r.value_us);
    case kClockSleep:
      if (!get_varint(v)) return false;
      r.value_us = v;
      return true;
    default:
      return false;
  }
}

void PackedReplay::fail(const char* why, const Call& c, const Rec* r, std::uint32_t byte_index) {
  diverged_ = true;
  TextBuf e(error_, sizeof error_);
  e.put("trace record #").dec(next_);
  if (info_.first_line) e.put(" (line ").dec(info_.first_line + next_).put(")");
  e.put(": replay diverged: ").put(why);
  if (r && r->w && c.w && byte_index < r->wlen) {
    e.put(" ").dec(byte_index).put(" is 0x").hex8(c.w[byte_index]).put(", the trace has 0x");
    e.hex8(r->w[byte_index]);
  }
  e.put("; expected ").put(r ? kind_name(r->kind) : "a valid record");
  if (r) e.put(" target ").dec(r->target);
  e.put(", got ").put(kind_name(c.kind)).put(" target ").dec(c.target);
}

const PackedReplay::Rec* PackedReplay::take(const Call& c) {
  if (!valid_ || diverged_) return nullptr;
  if (next_ >= info_.records) {
    if (!exhausted_) {
      exhausted_ = true;
      TextBuf e(error_, sizeof error_);
      e.put("trace ended after ").dec(info_.records).put(" records; the firmware then asked for ");
      e.put(kind_name(c.kind));
    }
    return nullptr;
  }
  Rec& r = rec_;
  if (!decode(r)) {
    fail("packed record cut short or of unknown kind", c, nullptr);
    return nullptr;
  }
  if (r.kind != c.kind) {
    fail("a different kind of call", c, &r);
    return nullptr;
  }
  switch (c.kind) {
    case kSpi:
      if (r.target != c.target) return fail("another chip select", c, &r), nullptr;
      if (r.clock_hz != c.clock_hz) return fail("another SPI clock", c, &r), nullptr;
      if (r.wlen != c.wlen) return fail("another transfer length", c, &r), nullptr;
      break;
    case kI2cW:
    case kI2cR:
    case kI2cWr:
      if (r.target != c.target) return fail("another I2C address", c, &r), nullptr;
      if (r.wlen != c.wlen) return fail("another write length", c, &r), nullptr;
      if (r.rlen != c.rlen) return fail("another read length", c, &r), nullptr;
      break;
    case kGpioSet:
      if (r.target != c.target) return fail("another GPIO line", c, &r), nullptr;
      if (r.level != c.level) return fail("another level", c, &r), nullptr;
      break;
    case kGpioGet:
      if (r.target != c.target) return fail("another GPIO line", c, &r), nullptr;
      break;
    case kGpioWait:
      if (r.target != c.target) return fail("another GPIO line", c, &r), nullptr;
      if (r.edge != c.edge) return fail("another edge", c, &r), nullptr;
      if (r.timeout_us != c.timeout_us) return fail("another timeout", c, &r), nullptr;
      break;
    case kClockSleep:
      if (r.value_us != c.sleep_us) return fail("another sleep duration", c, &r), nullptr;
      break;
    default:
      break;
  }
  // The written bytes: one memcmp on the common path, the byte that differs found only on failure
  // (the replay's decoding counts in the MCU image's tick cost, where the SPI peripheral would be).
  if (c.wlen != 0 && (c.w == nullptr || std::memcmp(c.w, r.w, c.wlen) != 0)) {
    for (std::uint32_t i = 0; i < c.wlen; ++i) {
      if ((c.w ? c.w[i] : 0) != r.w[i]) {
        fail("written byte", c, &r, i);
        return nullptr;
      }
    }
  }
  // Only the two kinds that carry a time pay for the check (the tick's cost is measured with it).
  if ((r.kind == kGpioWait || r.kind == kClockNow) && !time_in_order(r)) {
    fail(r.kind == kClockNow ? "clock-now value before the previous one (the clock goes back)"
                             : "edge time before the line's previous edge (the clock goes back)",
         c, &r);
    return nullptr;
  }
  ++next_;
  return &r;
}

bool PackedReplay::time_in_order(const Rec& r) {
  if (r.kind == kClockNow) {
    if (have_now_ && r.value_us < last_now_us_) return false;
    have_now_ = true;
    last_now_us_ = last_good_us_ = r.value_us;
    return true;
  }
  if (r.status != hal::Status::kOk) return true;  // a timed-out wait carries no time
  for (std::uint8_t i = 0; i < edge_lines_; ++i) {
    if (last_edge_[i].line != r.target) continue;
    if (r.value_us < last_edge_[i].t_us) return false;
    last_edge_[i].t_us = last_good_us_ = r.value_us;
    return true;
  }
  if (edge_lines_ < kEdgeLines) last_edge_[edge_lines_++] = {r.target, r.value_us};
  last_good_us_ = r.value_us;
  return true;
}

hal::Status PackedReplay::SpiPort::transfer(std::uint8_t cs, const std::uint8_t* tx,
                                            std::uint8_t* rx, std::size_t len,
                                            std::uint32_t clock_hz) {
  const Call c{kSpi, cs, clock_hz, tx, static_cast<std::uint32_t>(len), 0, 0, 0, 0, 0};
  const Rec* r = r_.take(c);
  if (!r) return r_.failure_status();
  if (rx && r->r) std::memcpy(rx, r->r, len);
  return r->status;
}

hal::Status PackedReplay::I2cPort::serve(const Call& c, std::uint8_t* data, std::size_t len) {
  const Rec* r = r_.take(c);
  if (!r) return r_.failure_status();
  if (data && r->r) std::memcpy(data, r->r, len);
  return r->status;
}

hal::Status PackedReplay::I2cPort::write(std::uint8_t addr7, const std::uint8_t* data,
                                         std::size_t len) {
  return serve({kI2cW, addr7, 0, data, static_cast<std::uint32_t>(len), 0, 0, 0, 0, 0}, nullptr, 0);
}

hal::Status PackedReplay::I2cPort::read(std::uint8_t addr7, std::uint8_t* data, std::size_t len) {
  return serve({kI2cR, addr7, 0, nullptr, 0, static_cast<std::uint32_t>(len), 0, 0, 0, 0}, data,
               len);
}

hal::Status PackedReplay::I2cPort::write_read(std::uint8_t addr7, const std::uint8_t* wdata,
                                              std::size_t wlen, std::uint8_t* rdata,
                                              std::size_t rlen) {
  return serve({kI2cWr, addr7, 0, wdata, static_cast<std::uint32_t>(wlen),
                static_cast<std::uint32_t>(rlen), 0, 0, 0, 0},
               rdata, rlen);
}

hal::Status PackedReplay::GpioPort::set(std::uint32_t line, bool level) {
  const Rec* r =
      r_.take({kGpioSet, line, 0, nullptr, 0, 0, static_cast<std::uint8_t>(level), 0, 0, 0});
  return r ? r->status : r_.failure_status();
}

hal::Status PackedReplay::GpioPort::get(std::uint32_t line, bool& level) {
  const Rec* r = r_.take({kGpioGet, line, 0, nullptr, 0, 0, 0, 0, 0, 0});
  if (!r) return r_.failure_status();
  level = r->level != 0;
  return r->status;
}

hal::Status PackedReplay::GpioPort::wait_edge(std::uint32_t line, hal::Edge edge,
                                              std::uint32_t timeout_us, std::uint64_t& t_us) {
  const Rec* r = r_.take(
      {kGpioWait, line, 0, nullptr, 0, 0, 0, static_cast<std::uint8_t>(edge), timeout_us, 0});
  if (!r) return r_.failure_status();
  if (r->status == hal::Status::kOk) t_us = r->value_us;
  return r->status;
}

std::uint64_t PackedReplay::ClockPort::now_us() {
  const Rec* r = r_.take({kClockNow, 0, 0, nullptr, 0, 0, 0, 0, 0, 0});
  return r ? r->value_us : r_.last_good_us_;
}

void PackedReplay::ClockPort::sleep_us(std::uint32_t us) {
  r_.take({kClockSleep, 0, 0, nullptr, 0, 0, 0, 0, 0, us});
}

}  // namespace bracelet::hal::mcu
