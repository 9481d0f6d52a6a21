#include "radio/virtual_dw1000.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "bracelet/dw1000/dw1000.hpp"
#include "bracelet/dw1000/frame.hpp"

namespace bracelet::hostsim::radio {

namespace reg = dw1000::reg;

namespace {

// Register file lengths (User Manual table 7-1); 0 = reserved.
std::size_t file_length(std::uint8_t id) {
  switch (id) {
    case 0x00:
      return 4;
    case 0x01:
      return 8;
    case 0x03:
      return 4;
    case 0x04:
      return 4;
    case 0x06:
      return 5;
    case 0x08:
      return 5;
    case 0x09:
      return 1024;
    case 0x0A:
      return 5;
    case 0x0C:
      return 2;
    case 0x0D:
      return 4;
    case 0x0E:
      return 4;
    case 0x0F:
      return 5;
    case 0x10:
      return 4;
    case 0x11:
      return 1024;
    case 0x12:
      return 8;
    case 0x13:
      return 4;
    case 0x14:
      return 5;
    case 0x15:
      return 14;
    case 0x17:
      return 10;
    case 0x18:
      return 2;
    case 0x19:
      return 5;
    case 0x1A:
      return 4;
    case 0x1D:
      return 4;
    case 0x1E:
      return 4;
    case 0x1F:
      return 4;
    case 0x21:
      return 41;
    case 0x23:
      return 33;
    case 0x24:
      return 12;
    case 0x25:
      return 4064;
    case 0x26:
      return 44;
    case 0x27:
      return 44;
    case 0x28:
      return 58;
    case 0x2A:
      return 52;
    case 0x2B:
      return 21;
    case 0x2C:
      return 12;
    case 0x2D:
      return 18;
    case 0x2E:
      return 0x2806 + 2;
    case 0x2F:
      return 41;
    case 0x36:
      return 48;
    default:
      return 0;
  }
}

bool read_only(std::uint8_t id) {
  return id == reg::kDevId || id == reg::kSysTime || id == reg::kRxFinfo || id == reg::kRxBuffer ||
         id == reg::kRxFqual || id == reg::kRxTime || id == reg::kTxTime || id == 0x13 ||
         id == 0x14 || id == 0x19;
}

std::uint16_t psr_to_symbols(std::uint32_t psr_pe) {
  switch (psr_pe) {
    case 0x1:
      return 64;
    case 0x5:
      return 128;
    case 0x9:
      return 256;
    case 0xD:
      return 512;
    case 0x2:
      return 1024;
    case 0x6:
      return 1536;
    case 0xA:
      return 2048;
    case 0x3:
      return 4096;
    default:
      return 0;
  }
}

std::string fmt(const char* f, const std::string& name, unsigned a, unsigned b = 0, unsigned c = 0,
                unsigned d = 0) {
  char buf[192];
  std::snprintf(buf, sizeof buf, f, name.c_str(), a, b, c, d);
  return buf;
}

}  // namespace

FrameTiming frame_timing(const PhyMode& m, std::size_t psdu_octets) {
  const double t_psym = m.prf == 1 ? 993.59e-9 : 1017.63e-9;
  const bool r110 = m.data_rate == 0;
  const double sfd = r110 ? 64.0 : 8.0;
  const double bit_s = m.data_rate == 2 ? 128.21e-9 : (m.data_rate == 1 ? 1025.64e-9 : 8205.13e-9);
  const double bits = 8.0 * static_cast<double>(psdu_octets);
  FrameTiming t;
  t.shr_s = (m.preamble_symbols + sfd) * t_psym;
  t.phr_s = 21.0 * (r110 ? 8205.13e-9 : 1025.64e-9);
  t.data_s = (bits + 48.0 * std::ceil(bits / 330.0)) * bit_s;
  return t;
}

VirtualDw1000::VirtualDw1000(Air& air, const VirtualDw1000Params& params)
    : air_(air), p_(params), clock_(params.clock) {
  power_on_reset();
}

void VirtualDw1000::power_on_reset() {
  for (std::size_t i = 0; i < regs_.size(); ++i) {
    regs_[i].assign(file_length(static_cast<std::uint8_t>(i)), 0);
  }
  set_reg_u(reg::kDevId, 0, 4, p_.dev_id);
  set_reg_u(reg::kPanAdr, 0, 4, 0xFFFFFFFFu);
  set_reg_u(reg::kSysCfg, 0, 4, reg::kSysCfgDefault);
  set_reg_u(reg::kTxFctrl, 0, 5, 0x0015400Cu);
  set_reg_u(reg::kChanCtrl, 0, 4, 0x00000055u);
  set_reg_u(reg::kPmsc, 3, 1, reg::kSoftResetClear);
  status_ = 1ull << 1;  // CPLOCK
  fast_spi_ok_ = false;
  tx_active_ = false;
  wait4resp_ = false;
  rx_on_ = false;
  ++gen_;
}

void VirtualDw1000::error(const std::string& msg) {
  errors_.push_back(msg);
}

std::uint64_t VirtualDw1000::reg_u(std::uint8_t file, std::uint16_t sub, std::size_t n) const {
  std::uint64_t v = 0;
  const std::vector<std::uint8_t>& r = regs_[file];
  for (std::size_t i = 0; i < n && sub + i < r.size(); ++i) {
    v |= static_cast<std::uint64_t>(r[sub + i]) << (8 * i);
  }
  return v;
}

void VirtualDw1000::set_reg_u(std::uint8_t file, std::uint16_t sub, std::size_t n,
                              std::uint64_t v) {
  std::vector<std::uint8_t>& r = regs_[file];
  for (std::size_t i = 0; i < n && sub + i < r.size(); ++i) {
    r[sub + i] = static_cast<std::uint8_t>(v >> (8 * i));
  }
}

hal::Status VirtualDw1000::transfer(std::uint8_t /*cs*/, const std::uint8_t* tx, std::uint8_t* rx,
                                    std::size_t len, std::uint32_t clock_hz) {
  if (len == 0) {
    error(p_.name + ": SPI transfer of 0 octets");
    return hal::Status::kInvalidArg;
  }
  if (clock_hz > 3'000'000 && !fast_spi_ok_) {
    error(fmt("%s: SPI at %u Hz before the PLL is locked (max 3 MHz until the LDE load sequence)",
              p_.name, clock_hz));
    return hal::Status::kBusError;
  }
  auto txb = [&](std::size_t i) -> std::uint8_t { return tx ? tx[i] : 0; };
  std::size_t h = 1;
  const std::uint8_t h0 = txb(0);
  const bool write = (h0 & reg::kHeaderWrite) != 0;
  const std::uint8_t file = h0 & reg::kFileIdMask;
  std::uint16_t sub = 0;
  if (h0 & reg::kHeaderSubIndex) {
    if (len < 2) {
      error(fmt("%s: SPI header 0x%02X announces a sub-index but the transfer has 1 octet", p_.name,
                h0));
      return hal::Status::kInvalidArg;
    }
    const std::uint8_t h1 = txb(1);
    sub = h1 & 0x7F;
    h = 2;
    if (h1 & reg::kHeaderExtended) {
      if (len < 3) {
        error(fmt("%s: SPI header announces an extended address but the transfer has 2 octets",
                  p_.name, 0));
        return hal::Status::kInvalidArg;
      }
      sub = static_cast<std::uint16_t>(sub | (static_cast<unsigned>(txb(2)) << 7));
      h = 3;
    }
  }
  if (rx) std::fill(rx, rx + h, std::uint8_t{0});
  const std::size_t n = len - h;
  const std::size_t size = regs_[file].size();
  if (size == 0) {
    error(fmt(write ? "%s: write of reserved register file 0x%02X"
                    : "%s: read of reserved register file 0x%02X",
              p_.name, file));
    return hal::Status::kInvalidArg;
  }
  if (sub + n > size) {
    error(fmt(write ? "%s: write of 0x%02X:0x%04X, %u octets, beyond its %u octets"
                    : "%s: read of 0x%02X:0x%04X, %u octets, beyond its %u octets",
              p_.name, file, sub, static_cast<unsigned>(n), static_cast<unsigned>(size)));
    return hal::Status::kInvalidArg;
  }
  if (write) {
    if (read_only(file)) {
      error(fmt("%s: write to read-only register file 0x%02X", p_.name, file));
      return hal::Status::kInvalidArg;
    }
    on_write(file, sub, tx + h, n);
    return hal::Status::kOk;
  }
  // Read: refresh the live registers first.
  if (file == reg::kSysTime) {
    set_reg_u(reg::kSysTime, 0, 5, clock_.counter(air_.now()) & ~dw1000::kDxTimeIgnoredMask);
  } else if (file == reg::kSysStatus) {
    set_reg_u(reg::kSysStatus, 0, 5, status_ | (irq() ? reg::kStatusIrqs : 0));
  }
  if (rx) std::copy(regs_[file].begin() + sub, regs_[file].begin() + sub + n, rx + h);
  return hal::Status::kOk;
}

void VirtualDw1000::on_write(std::uint8_t file, std::uint16_t sub, const std::uint8_t* d,
                             std::size_t n) {
  if (file == reg::kSysStatus) {  // write 1 to clear
    std::uint64_t bits = 0;
    for (std::size_t i = 0; i < n; ++i) bits |= static_cast<std::uint64_t>(d[i]) << (8 * (sub + i));
    status_ &= ~(bits & ~reg::kStatusIrqs);
    air_.irq_changed(*this);
    return;
  }
  std::copy(d, d + n, regs_[file].begin() + sub);
  if (file == reg::kSysCtrl) {
    const auto v = static_cast<std::uint32_t>(reg_u(reg::kSysCtrl, 0, 4));
    set_reg_u(reg::kSysCtrl, 0, 4, 0);  // self-clearing
    sys_ctrl(v);
  } else if (file == reg::kSysMask || file == reg::kSysCfg) {
    air_.irq_changed(*this);
  } else if (file == reg::kPmsc) {
    if (sub <= reg::kPmscCtrl0SoftReset && sub + n > reg::kPmscCtrl0SoftReset) {
      const std::uint8_t sr = regs_[reg::kPmsc][reg::kPmscCtrl0SoftReset] & 0xF0;
      if (sr == 0x00) {
        power_on_reset();
        set_reg_u(reg::kPmsc, 3, 1, 0x00);
      } else if (sr == reg::kSoftResetRx) {
        rx_off();
      }
    }
    if (sub == reg::kPmscCtrl0 && n >= 2 && reg_u(reg::kPmsc, 0, 2) == 0x0200 &&
        reg_u(reg::kOtpIf, reg::kOtpCtrl, 2) == reg::kOtpCtrlLdeLoad) {
      fast_spi_ok_ = true;  // LDE loaded, clocks back on auto (PLL)
    }
  }
}

void VirtualDw1000::sys_ctrl(std::uint32_t v) {
  if (v & reg::kSysCtrlTrxOff) {
    rx_off();  // records a pending transmission as cancelled
    tx_active_ = false;
  }
  const bool tx_now = (v & reg::kSysCtrlTxStrt) != 0;
  const bool tx_dly = (v & reg::kSysCtrlTxDlys) != 0;
  if (tx_now || tx_dly) start_tx(tx_dly, (v & reg::kSysCtrlWait4Resp) != 0);
  if (v & reg::kSysCtrlRxEnab) {
    if (tx_active_) {
      error(p_.name + ": RXENAB while a transmission is pending (ignored)");
    } else {
      rx_on(air_.now());
    }
  }
}

PhyMode VirtualDw1000::tx_mode() const {
  const auto chan = static_cast<std::uint32_t>(reg_u(reg::kChanCtrl, 0, 4));
  const auto fctrl = static_cast<std::uint32_t>(reg_u(reg::kTxFctrl, 0, 4));
  PhyMode m;
  m.channel = static_cast<std::uint8_t>(chan & 0xF);
  m.preamble_code = static_cast<std::uint8_t>((chan >> reg::kChanCtrlTxPcodeShift) & 0x1F);
  m.prf = static_cast<std::uint8_t>((fctrl >> reg::kTxFctrlTxprfShift) & 0x3);
  m.data_rate = static_cast<std::uint8_t>((fctrl >> reg::kTxFctrlTxbrShift) & 0x3);
  m.preamble_symbols = psr_to_symbols((fctrl >> reg::kTxFctrlTxpsrShift) & 0xF);
  return m;
}

PhyMode VirtualDw1000::rx_mode() const {
  const auto chan = static_cast<std::uint32_t>(reg_u(reg::kChanCtrl, 0, 4));
  const auto cfg = static_cast<std::uint32_t>(reg_u(reg::kSysCfg, 0, 4));
  PhyMode m;
  m.channel = static_cast<std::uint8_t>((chan >> reg::kChanCtrlRxChanShift) & 0xF);
  m.prf = static_cast<std::uint8_t>((chan >> reg::kChanCtrlRxPrfShift) & 0x3);
  m.preamble_code = static_cast<std::uint8_t>((chan >> reg::kChanCtrlRxPcodeShift) & 0x1F);
  m.data_rate = (cfg & (1u << 22)) ? 0 : 2;  // RXM110K; 850k and 6.8M are told apart by the PHR
  return m;
}

bool VirtualDw1000::listening(const PhyMode& mode, double since_s) const {
  if (!rx_on_ || rx_on_since_ > since_s) return false;
  const PhyMode r = rx_mode();
  const bool rate_ok = (r.data_rate == 0) == (mode.data_rate == 0);
  return r.channel == mode.channel && r.prf == mode.prf && r.preamble_code == mode.preamble_code &&
         rate_ok;
}

void VirtualDw1000::start_tx(bool delayed, bool wait4resp) {
  const double now = air_.now();
  const PhyMode mode = tx_mode();
  const std::size_t flen = reg_u(reg::kTxFctrl, 0, 2) & reg::kTxFctrlTflenMask;
  if (flen < dw1000::kFcsLength || flen > dw1000::kMaxFrameLength || mode.preamble_symbols == 0) {
    error(fmt("%s: TX with frame length %u / TX_FCTRL preamble field invalid", p_.name,
              static_cast<unsigned>(flen)));
    set_status(reg::kStatusTxBerr);
    return;
  }
  const FrameTiming ft = frame_timing(mode, flen);
  const double cur = clock_.ticks(now);
  const double cur_floor = std::floor(cur);
  const double lead_ticks = (p_.tx_startup_s + ft.shr_s) * dw1000::kTickHz;
  double raw_unwrapped = 0;
  if (delayed) {
    const std::uint64_t raw = reg_u(reg::kDxTime, 0, 5) & ~dw1000::kDxTimeIgnoredMask;
    const std::uint64_t cur_reg = static_cast<std::uint64_t>(cur_floor) & dw1000::kTsMask;
    const std::uint64_t delta = dw1000::ts_diff(raw, cur_reg);
    if (delta > (1ull << 39) || static_cast<double>(delta) < lead_ticks) {
      set_status(reg::kStatusHpdWarn);  // too late: the chip would send ~17 s later
      return;
    }
    raw_unwrapped = cur_floor + static_cast<double>(delta);
  } else {
    raw_unwrapped = std::floor(cur + lead_ticks);
  }
  const std::uint64_t raw = static_cast<std::uint64_t>(raw_unwrapped) & dw1000::kTsMask;
  const std::uint64_t stamp = dw1000::ts_add(raw, reg_u(reg::kTxAntd, 0, 2));
  set_reg_u(reg::kTxTime, 0, 5, 0);  // valid after TXFRS
  pending_tx_stamp_ = stamp;
  pending_tx_raw_ = raw;

  TxFrame f;
  f.id = ++tx_ids_;
  f.mode = mode;
  f.psdu.assign(regs_[reg::kTxBuffer].begin(),
                regs_[reg::kTxBuffer].begin() + static_cast<long>(flen - dw1000::kFcsLength));
  const std::uint16_t fcs = dw1000::fcs16(f.psdu.data(), f.psdu.size());
  f.psdu.push_back(static_cast<std::uint8_t>(fcs));
  f.psdu.push_back(static_cast<std::uint8_t>(fcs >> 8));
  const double guess = now + (raw_unwrapped - cur) / dw1000::kTickHz;
  f.t_rmarker_s = clock_.time_at(raw_unwrapped + p_.true_tx_antenna_delay_ticks, guess);
  f.t_preamble_start_s = f.t_rmarker_s - ft.shr_s;
  f.t_end_s = f.t_rmarker_s + ft.phr_s + ft.data_s;
  rx_off();
  tx_active_ = true;
  current_tx_id_ = f.id;
  wait4resp_ = wait4resp;
  air_.transmit(*this, f);
  air_.schedule(*this, f.t_end_s, kEvTxDone, gen_);
}

bool VirtualDw1000::tx_cancelled(std::uint64_t id) const {
  return std::find(cancelled_.begin(), cancelled_.end(), id) != cancelled_.end();
}

void VirtualDw1000::rx_on(double t_s) {
  rx_on_ = true;
  rx_on_since_ = t_s;
  ++gen_;
  const auto cfg = static_cast<std::uint32_t>(reg_u(reg::kSysCfg, 0, 4));
  const auto fwto = reg_u(reg::kRxFwto, 0, 2);
  if ((cfg & reg::kSysCfgRxwtoe) && fwto > 0) {
    air_.schedule(*this, t_s + static_cast<double>(fwto) * 512.0 / 499.2e6, kEvRxTimeout, gen_);
  }
  const auto pretoc = reg_u(reg::kDrxConf, reg::kDrxPreToc, 2);
  if (pretoc > 0) {
    const PhyMode m = tx_mode();
    const double pac = m.preamble_symbols <= 128    ? 8
                       : m.preamble_symbols <= 512  ? 16
                       : m.preamble_symbols <= 1024 ? 32
                                                    : 64;
    const double t_psym = m.prf == 1 ? 993.59e-9 : 1017.63e-9;
    air_.schedule(*this, t_s + static_cast<double>(pretoc) * pac * t_psym, kEvPreambleTimeout,
                  gen_);
  }
}

void VirtualDw1000::rx_off() {
  if (tx_active_) {
    // TRXOFF while a frame is pending or on air: the receivers get nothing.
    cancelled_.push_back(current_tx_id_);
    if (cancelled_.size() > 64) cancelled_.erase(cancelled_.begin());
  }
  rx_on_ = false;
  ++gen_;
}

void VirtualDw1000::set_status(std::uint64_t bits) {
  status_ |= bits;
  air_.irq_changed(*this);
}

bool VirtualDw1000::irq() const {
  const auto mask = reg_u(reg::kSysMask, 0, 4);
  const bool active = (status_ & mask & 0xFFFFFFFFull) != 0;
  const bool high_active = (reg_u(reg::kSysCfg, 0, 4) & reg::kSysCfgHirqPol) != 0;
  return high_active ? active : !active;
}

void VirtualDw1000::preamble_incoming(double t_start_s, double t_end_s) {
  incoming_.push_back({t_start_s, t_end_s});
  const double now = air_.now();
  incoming_.erase(std::remove_if(incoming_.begin(), incoming_.end(),
                                 [&](const Window& w) { return w.end_s < now - 1e-3; }),
                  incoming_.end());
}

void VirtualDw1000::fire(int kind, std::uint64_t gen) {
  if (gen != gen_) return;  // cancelled by TRXOFF, reset or a new RX enable
  const double now = air_.now();
  switch (kind) {
    case kEvTxDone: {
      if (!tx_active_) return;
      tx_active_ = false;
      set_reg_u(reg::kTxTime, 0, 5, pending_tx_stamp_);
      set_reg_u(reg::kTxTime, reg::kTxTimeRawOffset, 5, pending_tx_raw_);
      ++frames_sent_;
      if (wait4resp_) rx_on(now);
      set_status(reg::kStatusAllTx);
      break;
    }
    case kEvRxTimeout:
      if (!rx_on_) return;
      rx_off();
      set_status(reg::kStatusRxRfto);
      break;
    case kEvPreambleTimeout: {
      if (!rx_on_) return;
      const double detect_s = 16 * 1017.63e-9;
      for (const Window& w : incoming_) {
        if (w.start_s + detect_s <= now && now <= w.end_s) return;  // preamble being received
      }
      rx_off();
      set_status(reg::kStatusRxPto);
      break;
    }
    default:
      break;
  }
}

void VirtualDw1000::receive(const TxFrame& frame, double t_arrival_s, RxOutcome outcome,
                            double noise_ticks) {
  // The receiver must be on before the last 16 preamble symbols and the SFD (about 24 us).
  const double acquire_s = 24 * 1017.63e-9;
  if (outcome == RxOutcome::kLost || !listening(frame.mode, t_arrival_s - acquire_s)) return;
  if (outcome == RxOutcome::kPhyHeaderError) {
    rx_off();
    set_status(reg::kStatusRxPrd | reg::kStatusRxSfdd | reg::kStatusRxPhe);
    return;
  }
  std::vector<std::uint8_t> psdu = frame.psdu;
  if (outcome == RxOutcome::kCrcError) psdu[psdu.size() / 2] ^= 0x10;
  const std::size_t n = psdu.size();
  const std::uint16_t fcs = dw1000::fcs16(psdu.data(), n - 2);
  const bool good = (psdu[n - 2] | (static_cast<unsigned>(psdu[n - 1]) << 8)) == fcs;
  // Nearest tick (a floor would only add a constant half tick, absorbed by antenna calibration).
  const double raw_d =
      std::round(clock_.ticks(t_arrival_s) + p_.true_rx_antenna_delay_ticks + noise_ticks);
  const std::uint64_t raw = static_cast<std::uint64_t>(raw_d) & dw1000::kTsMask;
  const std::uint64_t stamp = dw1000::ts_diff(raw, reg_u(reg::kLdeIf, reg::kLdeRxAntd, 2));
  std::copy(psdu.begin(), psdu.end(), regs_[reg::kRxBuffer].begin());
  const std::uint32_t psr = static_cast<std::uint32_t>(reg_u(reg::kTxFctrl, 0, 4) >> 18) & 0xF;
  set_reg_u(reg::kRxFinfo, 0, 4,
            n | (static_cast<std::uint32_t>(frame.mode.data_rate) << 13) |
                (static_cast<std::uint32_t>(frame.mode.prf) << 16) | ((psr & 0x3) << 18));
  set_reg_u(reg::kRxTime, 0, 5, stamp);
  set_reg_u(reg::kRxTime, reg::kRxTimeRawOffset, 5, raw);
  ++frames_received_;
  rx_off();
  set_status(reg::kStatusRxPrd | reg::kStatusRxSfdd | reg::kStatusLdeDone | reg::kStatusRxPhd |
             reg::kStatusRxDfr | (good ? reg::kStatusRxFcg : reg::kStatusRxFce));
}

hal::Status VirtualDw1000::set(std::uint32_t /*line*/, bool /*level*/) {
  return hal::Status::kOk;
}

hal::Status VirtualDw1000::get(std::uint32_t line, bool& level) {
  if (line != 0) {
    error(fmt("%s: GPIO line %u does not exist (0 = IRQ)", p_.name, line));
    return hal::Status::kInvalidArg;
  }
  level = irq();
  return hal::Status::kOk;
}

hal::Status VirtualDw1000::wait_edge(std::uint32_t line, hal::Edge /*edge*/,
                                     std::uint32_t /*timeout_us*/, std::uint64_t& /*t_us*/) {
  error(fmt("%s: wait_edge on line %u: the simulated node must not block", p_.name, line));
  return hal::Status::kInvalidArg;
}

}  // namespace bracelet::hostsim::radio
