// DW1000 driver. Register facts and recommended values: DW1000 User Manual v2.x, section 7
// (register map) and tables 4.1 (configuration per channel/PRF/data rate); see regs.hpp.
#include "bracelet/dw1000/dw1000.hpp"

#include <cstdio>
#include <cstring>

namespace bracelet::dw1000 {

namespace {

constexpr std::size_t kMaxHeader = 3;
constexpr std::size_t kMaxXfer = kMaxHeader + kMaxFrameLength + 1;

struct ChannelTuning {
  std::uint8_t channel;
  std::uint32_t rf_txctrl;
  std::uint8_t rf_rxctrlh;
  std::uint8_t tc_pgdelay;
  std::uint32_t fs_pllcfg;
  std::uint8_t fs_plltune;
  std::uint8_t code16_lo, code16_hi;     ///< valid preamble codes at 16 MHz PRF
  std::uint8_t code64_lo, code64_hi;     ///< valid preamble codes at 64 MHz PRF
  std::uint32_t tx_power16, tx_power64;  ///< smart TX power (User Manual table 20)
};

// User Manual tables 35-44 (RF_TXCTRL, RF_RXCTRLH, TC_PGDELAY, FS_PLLCFG, FS_PLLTUNE), 61 (codes).
constexpr ChannelTuning kChannels[] = {
    {1, 0x00005C40u, 0xD8, 0xC9, 0x09000407u, 0x1E, 1, 2, 9, 12, 0x15355575u, 0x07274767u},
    {2, 0x00045CA0u, 0xD8, 0xC2, 0x08400508u, 0x26, 3, 4, 9, 12, 0x15355575u, 0x07274767u},
    {3, 0x00086CC0u, 0xD8, 0xC5, 0x08401009u, 0x56, 5, 6, 9, 12, 0x0F2F4F6Fu, 0x2B4B6B8Bu},
    {4, 0x00045C80u, 0xBC, 0x95, 0x08400508u, 0x26, 7, 8, 17, 20, 0x1F1F3F5Fu, 0x3A5A7A9Au},
    {5, 0x001E3FE0u, 0xD8, 0xC0, 0x0800041Du, 0xBE, 3, 4, 9, 12, 0x0E082848u, 0x25456585u},
    {7, 0x001E7DE0u, 0xBC, 0x93, 0x0800041Du, 0xBE, 7, 8, 17, 20, 0x32527292u, 0x5171B1D1u},
};

// LDE_REPC per preamble code 1..24 (User Manual table 49); divided by 8 at 110 kbps.
constexpr std::uint16_t kLdeRepc[24] = {
    0x5998, 0x5998, 0x51EA, 0x428E, 0x451E, 0x2E14, 0x8000, 0x51EA, 0x28F4, 0x3332, 0x3AE0, 0x3D70,
    0x3AE0, 0x35C2, 0x2B84, 0x35C2, 0x3332, 0x35C2, 0x35C2, 0x47AE, 0x3AE0, 0x3850, 0x30A2, 0x3850};

/// TXPSR | PE << 2 for a preamble length, 0 if unsupported (User Manual table 16).
std::uint32_t psr_pe(std::uint16_t symbols) {
  switch (symbols) {
    case 64:
      return 0x1;
    case 128:
      return 0x5;
    case 256:
      return 0x9;
    case 512:
      return 0xD;
    case 1024:
      return 0x2;
    case 1536:
      return 0x6;
    case 2048:
      return 0xA;
    case 4096:
      return 0x3;
    default:
      return 0;
  }
}

/// Preamble acquisition chunk size [symbols] recommended for a preamble length (table 6).
std::uint16_t pac_symbols(std::uint16_t preamble) {
  if (preamble <= 128) return 8;
  if (preamble <= 512) return 16;
  if (preamble <= 1024) return 32;
  return 64;
}

void put_le(std::uint8_t* p, std::uint64_t v, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
std::uint64_t get_le(const std::uint8_t* p, std::size_t n) {
  std::uint64_t v = 0;
  for (std::size_t i = 0; i < n; ++i) v |= static_cast<std::uint64_t>(p[i]) << (8 * i);
  return v;
}

}  // namespace

const char* to_string(Error e) {
  switch (e) {
    case Error::kOk:
      return "ok";
    case Error::kSpi:
      return "spi";
    case Error::kGpio:
      return "gpio";
    case Error::kBadDevId:
      return "bad-dev-id";
    case Error::kBadConfig:
      return "bad-config";
    case Error::kFrameTooLong:
      return "frame-too-long";
    case Error::kTxLate:
      return "tx-late";
    case Error::kNotInitialised:
      return "not-initialised";
  }
  return "unknown";
}

const char* to_string(EventKind k) {
  switch (k) {
    case EventKind::kNone:
      return "none";
    case EventKind::kTxDone:
      return "tx-done";
    case EventKind::kRxGood:
      return "rx-good";
    case EventKind::kRxCrcError:
      return "rx-crc-error";
    case EventKind::kRxPhyHeaderError:
      return "rx-phy-header-error";
    case EventKind::kRxSyncLoss:
      return "rx-sync-loss";
    case EventKind::kRxSfdTimeout:
      return "rx-sfd-timeout";
    case EventKind::kRxPreambleTimeout:
      return "rx-preamble-timeout";
    case EventKind::kRxFrameWaitTimeout:
      return "rx-frame-wait-timeout";
    case EventKind::kRxOverrun:
      return "rx-overrun";
    case EventKind::kError:
      return "error";
  }
  return "unknown";
}

Dw1000::Dw1000(hal::Spi& spi, hal::Gpio& gpio, hal::Clock& clock, const Config& config)
    : spi_(spi), gpio_(gpio), clock_(clock), config_(config), spi_hz_(config.spi_init_hz) {}

void Dw1000::set_detail(const char* fmt, unsigned a, unsigned b, unsigned c) {
  std::snprintf(detail_, sizeof detail_, fmt, a, b, c);
}

std::size_t Dw1000::encode_header(bool write, std::uint8_t file, std::uint16_t sub,
                                  std::uint8_t* hdr) {
  hdr[0] = static_cast<std::uint8_t>((write ? reg::kHeaderWrite : 0) | (file & reg::kFileIdMask));
  if (sub == 0) return 1;
  hdr[0] = static_cast<std::uint8_t>(hdr[0] | reg::kHeaderSubIndex);
  hdr[1] = static_cast<std::uint8_t>(sub & 0x7F);
  if (sub < 0x80) return 2;
  hdr[1] = static_cast<std::uint8_t>(hdr[1] | reg::kHeaderExtended);
  hdr[2] = static_cast<std::uint8_t>((sub >> 7) & 0xFF);
  return 3;
}

Error Dw1000::read(std::uint8_t file, std::uint16_t sub, std::uint8_t* data, std::size_t len) {
  // Only the h + len bytes sent are set (zeros after the header): clearing both full-size
  // buffers on every register access was a measurable part of a tick on a Cortex-M.
  std::uint8_t tx[kMaxXfer];
  std::uint8_t rx[kMaxXfer];
  const std::size_t h = encode_header(false, file, sub, tx);
  if (file > reg::kFileIdMask || sub > reg::kMaxSubAddress || len + h > kMaxXfer) {
    set_detail("DW1000: read of register 0x%02X:0x%04X, %u octets, out of range", file, sub,
               static_cast<unsigned>(len));
    ++counters_.spi_errors;
    return Error::kSpi;
  }
  std::memset(tx + h, 0, len);
  const hal::Status s = spi_.transfer(config_.spi_cs, tx, rx, h + len, spi_hz_);
  if (s != hal::Status::kOk) {
    set_detail("DW1000: SPI read of register 0x%02X:0x%04X failed (status %u)", file, sub,
               static_cast<unsigned>(s));
    ++counters_.spi_errors;
    return Error::kSpi;
  }
  std::memcpy(data, rx + h, len);
  return Error::kOk;
}

Error Dw1000::write(std::uint8_t file, std::uint16_t sub, const std::uint8_t* data,
                    std::size_t len) {
  std::uint8_t tx[kMaxXfer];  // header and data fill the h + len bytes sent
  const std::size_t h = encode_header(true, file, sub, tx);
  if (file > reg::kFileIdMask || sub > reg::kMaxSubAddress || len + h > kMaxXfer) {
    set_detail("DW1000: write of register 0x%02X:0x%04X, %u octets, out of range", file, sub,
               static_cast<unsigned>(len));
    ++counters_.spi_errors;
    return Error::kSpi;
  }
  std::memcpy(tx + h, data, len);
  const hal::Status s = spi_.transfer(config_.spi_cs, tx, nullptr, h + len, spi_hz_);
  if (s != hal::Status::kOk) {
    set_detail("DW1000: SPI write of register 0x%02X:0x%04X failed (status %u)", file, sub,
               static_cast<unsigned>(s));
    ++counters_.spi_errors;
    return Error::kSpi;
  }
  return Error::kOk;
}

Error Dw1000::read_u32(std::uint8_t file, std::uint16_t sub, std::uint32_t& v) {
  std::uint8_t b[4];
  const Error e = read(file, sub, b, 4);
  v = static_cast<std::uint32_t>(get_le(b, 4));
  return e;
}
Error Dw1000::read_u40(std::uint8_t file, std::uint16_t sub, std::uint64_t& v) {
  std::uint8_t b[5];
  const Error e = read(file, sub, b, 5);
  v = get_le(b, 5);
  return e;
}
Error Dw1000::write_u8(std::uint8_t file, std::uint16_t sub, std::uint8_t v) {
  return write(file, sub, &v, 1);
}
Error Dw1000::write_u16(std::uint8_t file, std::uint16_t sub, std::uint16_t v) {
  std::uint8_t b[2];
  put_le(b, v, 2);
  return write(file, sub, b, 2);
}
Error Dw1000::write_u32(std::uint8_t file, std::uint16_t sub, std::uint32_t v) {
  std::uint8_t b[4];
  put_le(b, v, 4);
  return write(file, sub, b, 4);
}
Error Dw1000::write_u40(std::uint8_t file, std::uint16_t sub, std::uint64_t v) {
  std::uint8_t b[5];
  put_le(b, v & kTsMask, 5);
  return write(file, sub, b, 5);
}

// The events that raise the IRQ pin (SYS_MASK): TX done, good frame, every RX error and timeout.
constexpr std::uint32_t kEventMask = static_cast<std::uint32_t>(
    (reg::kStatusTxFrs | reg::kStatusRxFcg | reg::kStatusAllRxErr | reg::kStatusAllRxTo) &
    ~reg::kStatusLdeErr);

#define BRACELET_DW_TRY(expr)        \
  do {                               \
    const Error e_ = (expr);         \
    if (e_ != Error::kOk) return e_; \
  } while (0)

Error Dw1000::init() {
  initialised_ = false;
  spi_hz_ = config_.spi_init_hz;
  std::uint32_t id = 0;
  BRACELET_DW_TRY(read_u32(reg::kDevId, 0, id));
  if (id != reg::kDevIdExpected) {
    set_detail(
        "DW1000: DEV_ID register 0x00 read 0x%08X, expected 0x%08X (wrong chip, SPI mode "
        "or wiring)",
        id, reg::kDevIdExpected);
    return Error::kBadDevId;
  }
  // Soft reset on the crystal clock (PMSC_CTRL0.SYSCLKS = 01), then out of reset.
  BRACELET_DW_TRY(write_u8(reg::kPmsc, reg::kPmscCtrl0, 0x01));
  BRACELET_DW_TRY(write_u8(reg::kPmsc, reg::kPmscCtrl0SoftReset, reg::kSoftResetAll));
  clock_.sleep_us(10);
  BRACELET_DW_TRY(write_u8(reg::kPmsc, reg::kPmscCtrl0SoftReset, reg::kSoftResetClear));
  // LDE microcode load (User Manual 2.5.5.10): PMSC_CTRL0 = 0x0301, OTP_CTRL.LDELOAD, 150 us.
  BRACELET_DW_TRY(write_u16(reg::kPmsc, reg::kPmscCtrl0, 0x0301));
  BRACELET_DW_TRY(write_u16(reg::kOtpIf, reg::kOtpCtrl, reg::kOtpCtrlLdeLoad));
  clock_.sleep_us(150);
  BRACELET_DW_TRY(write_u16(reg::kPmsc, reg::kPmscCtrl0, 0x0200));
  spi_hz_ = config_.spi_hz;
  BRACELET_DW_TRY(configure(config_));
  BRACELET_DW_TRY(write_u32(reg::kSysMask, 0, kEventMask));
  BRACELET_DW_TRY(clear_status(0xFFFFFFFFFull));
  initialised_ = true;
  return Error::kOk;
}

Error Dw1000::configure(const Config& c) {
  const ChannelTuning* ch = nullptr;
  for (const ChannelTuning& t : kChannels) {
    if (t.channel == c.channel) ch = &t;
  }
  if (!ch) {
    set_detail("DW1000: channel %u not supported (1, 2, 3, 4, 5, 7)", c.channel);
    return Error::kBadConfig;
  }
  const bool p64 = c.prf == Prf::k64MHz;
  if (c.prf != Prf::k16MHz && !p64) {
    set_detail("DW1000: PRF code %u not supported", static_cast<unsigned>(c.prf));
    return Error::kBadConfig;
  }
  const std::uint8_t lo = p64 ? ch->code64_lo : ch->code16_lo;
  const std::uint8_t hi = p64 ? ch->code64_hi : ch->code16_hi;
  if (c.preamble_code < lo || c.preamble_code > hi) {
    set_detail("DW1000: preamble code %u not valid on channel %u at this PRF (%u..)",
               c.preamble_code, c.channel, lo);
    return Error::kBadConfig;
  }
  const std::uint32_t psr = psr_pe(c.preamble_symbols);
  if (psr == 0) {
    set_detail("DW1000: preamble length %u not supported", c.preamble_symbols);
    return Error::kBadConfig;
  }
  if (c.data_rate != DataRate::k110kbps && c.data_rate != DataRate::k850kbps &&
      c.data_rate != DataRate::k6M8bps) {
    set_detail("DW1000: data rate code %u not supported", static_cast<unsigned>(c.data_rate));
    return Error::kBadConfig;
  }
  config_ = c;
  const bool r110 = c.data_rate == DataRate::k110kbps;
  const bool r6m8 = c.data_rate == DataRate::k6M8bps;
  const std::uint16_t pac = pac_symbols(c.preamble_symbols);

  sys_cfg_ = reg::kSysCfgDefault | (r110 ? (1u << 22) : 0u);
  BRACELET_DW_TRY(write_u32(reg::kSysCfg, 0, sys_cfg_));
  BRACELET_DW_TRY(
      write_u32(reg::kPanAdr, 0, static_cast<std::uint32_t>(c.pan_id) << 16 | c.short_address));
  const std::uint32_t prf_code = static_cast<std::uint32_t>(c.prf);
  const std::uint32_t chan_ctrl =
      c.channel | (static_cast<std::uint32_t>(c.channel) << reg::kChanCtrlRxChanShift) |
      (prf_code << reg::kChanCtrlRxPrfShift) |
      (static_cast<std::uint32_t>(c.preamble_code) << reg::kChanCtrlTxPcodeShift) |
      (static_cast<std::uint32_t>(c.preamble_code) << reg::kChanCtrlRxPcodeShift);
  BRACELET_DW_TRY(write_u32(reg::kChanCtrl, 0, chan_ctrl));
  tx_fctrl_base_ = (static_cast<std::uint32_t>(c.data_rate) << reg::kTxFctrlTxbrShift) |
                   reg::kTxFctrlTr | (prf_code << reg::kTxFctrlTxprfShift) |
                   (psr << reg::kTxFctrlTxpsrShift);
  BRACELET_DW_TRY(write_u32(reg::kTxFctrl, 0, tx_fctrl_base_));
  // Analog and synthesiser per channel.
  BRACELET_DW_TRY(write_u32(reg::kRfConf, reg::kRfTxCtrl, ch->rf_txctrl));
  BRACELET_DW_TRY(write_u8(reg::kRfConf, reg::kRfRxCtrlH, ch->rf_rxctrlh));
  BRACELET_DW_TRY(write_u8(reg::kTxCal, reg::kTcPgDelay, ch->tc_pgdelay));
  BRACELET_DW_TRY(write_u32(reg::kFsCtrl, reg::kFsPllCfg, ch->fs_pllcfg));
  BRACELET_DW_TRY(write_u8(reg::kFsCtrl, reg::kFsPllTune, ch->fs_plltune));
  BRACELET_DW_TRY(write_u32(reg::kTxPower, 0, p64 ? ch->tx_power64 : ch->tx_power16));
  // AGC and digital receiver per PRF, PAC and data rate (User Manual 7.2.36, 7.2.40).
  BRACELET_DW_TRY(write_u16(reg::kAgcCtrl, reg::kAgcTune1, p64 ? 0x889B : 0x8870));
  BRACELET_DW_TRY(write_u32(reg::kAgcCtrl, reg::kAgcTune2, 0x2502A907u));
  BRACELET_DW_TRY(write_u16(reg::kAgcCtrl, reg::kAgcTune3, 0x0035));
  BRACELET_DW_TRY(write_u16(reg::kDrxConf, reg::kDrxTune0b, r110 ? 0x000A : 0x0001));
  BRACELET_DW_TRY(write_u16(reg::kDrxConf, reg::kDrxTune1a, p64 ? 0x008D : 0x0087));
  BRACELET_DW_TRY(write_u16(reg::kDrxConf, reg::kDrxTune1b,
                            r110 ? 0x0064 : (r6m8 && c.preamble_symbols == 64 ? 0x0010 : 0x0020)));
  static constexpr std::uint32_t kTune2[4][2] = {{0x311A002Du, 0x313B006Bu},
                                                 {0x331A0052u, 0x333B00BEu},
                                                 {0x351A009Au, 0x353B015Eu},
                                                 {0x371A011Du, 0x373B0296u}};
  const int pac_idx = pac == 8 ? 0 : pac == 16 ? 1 : pac == 32 ? 2 : 3;
  BRACELET_DW_TRY(write_u32(reg::kDrxConf, reg::kDrxTune2, kTune2[pac_idx][p64 ? 1 : 0]));
  BRACELET_DW_TRY(
      write_u16(reg::kDrxConf, reg::kDrxTune4h, c.preamble_symbols == 64 ? 0x0010 : 0x0028));
  BRACELET_DW_TRY(write_u16(reg::kDrxConf, reg::kDrxSfdToc,
                            static_cast<std::uint16_t>(c.preamble_symbols + 1 + 8 - pac)));
  // Leading edge detection.
  BRACELET_DW_TRY(write_u8(reg::kLdeIf, reg::kLdeCfg1, 0x6D));
  BRACELET_DW_TRY(write_u16(reg::kLdeIf, reg::kLdeCfg2, p64 ? 0x0607 : 0x1607));
  const std::uint16_t repc = kLdeRepc[c.preamble_code - 1];
  BRACELET_DW_TRY(
      write_u16(reg::kLdeIf, reg::kLdeRepc, static_cast<std::uint16_t>(r110 ? repc / 8 : repc)));
  // Antenna delays: calibration data.
  BRACELET_DW_TRY(write_u16(reg::kTxAntd, 0, c.tx_antenna_delay_ticks));
  BRACELET_DW_TRY(write_u16(reg::kLdeIf, reg::kLdeRxAntd, c.rx_antenna_delay_ticks));
  return Error::kOk;
}

Error Dw1000::load_tx_frame(const std::uint8_t* data, std::size_t len) {
  if (!initialised_) return Error::kNotInitialised;
  if (len + kFcsLength > kMaxFrameLength) {
    set_detail("DW1000: TX frame of %u octets (+2 FCS) exceeds %u", static_cast<unsigned>(len),
               static_cast<unsigned>(kMaxFrameLength));
    return Error::kFrameTooLong;
  }
  BRACELET_DW_TRY(write(reg::kTxBuffer, 0, data, len));
  return write_u32(reg::kTxFctrl, 0, tx_fctrl_base_ | static_cast<std::uint32_t>(len + kFcsLength));
}

Error Dw1000::start_tx(bool then_rx) {
  if (!initialised_) return Error::kNotInitialised;
  return write_u32(reg::kSysCtrl, 0, reg::kSysCtrlTxStrt | (then_rx ? reg::kSysCtrlWait4Resp : 0u));
}

Error Dw1000::start_tx_delayed(std::uint64_t dx_time, bool then_rx, std::uint64_t& tx_stamp) {
  if (!initialised_) return Error::kNotInitialised;
  BRACELET_DW_TRY(write_u40(reg::kDxTime, 0, dx_time));
  BRACELET_DW_TRY(
      write_u32(reg::kSysCtrl, 0, reg::kSysCtrlTxDlys | (then_rx ? reg::kSysCtrlWait4Resp : 0u)));
  std::uint64_t status = 0;
  BRACELET_DW_TRY(read_u40(reg::kSysStatus, 0, status));
  if (status & reg::kStatusHpdWarn) {
    BRACELET_DW_TRY(idle());
    BRACELET_DW_TRY(clear_status(reg::kStatusHpdWarn));
    ++counters_.tx_late;
    set_detail("DW1000: delayed TX at 0x%08X%02X already passed (HPDWARN), cancelled",
               static_cast<unsigned>(dx_time >> 8), static_cast<unsigned>(dx_time & 0xFF));
    return Error::kTxLate;
  }
  tx_stamp = delayed_tx_stamp(dx_time, config_.tx_antenna_delay_ticks);
  return Error::kOk;
}

Error Dw1000::start_rx() {
  if (!initialised_) return Error::kNotInitialised;
  return write_u32(reg::kSysCtrl, 0, reg::kSysCtrlRxEnab);
}

Error Dw1000::set_rx_timeout_us(std::uint16_t timeout_us) {
  if (!initialised_) return Error::kNotInitialised;
  if (timeout_us > 0) BRACELET_DW_TRY(write_u16(reg::kRxFwto, 0, timeout_us));
  sys_cfg_ = timeout_us > 0 ? (sys_cfg_ | reg::kSysCfgRxwtoe) : (sys_cfg_ & ~reg::kSysCfgRxwtoe);
  return write_u32(reg::kSysCfg, 0, sys_cfg_);
}

Error Dw1000::set_preamble_timeout_pacs(std::uint16_t pacs) {
  if (!initialised_) return Error::kNotInitialised;
  return write_u16(reg::kDrxConf, reg::kDrxPreToc, pacs);
}

Error Dw1000::idle() {
  return write_u32(reg::kSysCtrl, 0, reg::kSysCtrlTrxOff);
}

Error Dw1000::read_sys_time(std::uint64_t& ticks) {
  return read_u40(reg::kSysTime, 0, ticks);
}

Error Dw1000::clear_status(std::uint64_t bits) {
  std::uint8_t b[5];
  put_le(b, bits, 5);
  return write(reg::kSysStatus, 0, b, 5);
}

Error Dw1000::rx_reset() {
  ++counters_.rx_resets;
  BRACELET_DW_TRY(write_u8(reg::kPmsc, reg::kPmscCtrl0SoftReset, reg::kSoftResetRx));
  return write_u8(reg::kPmsc, reg::kPmscCtrl0SoftReset, reg::kSoftResetClear);
}

Event Dw1000::rx_error(std::uint64_t /*bits*/, EventKind kind, std::uint32_t& counter) {
  Event ev;
  ev.kind = kind;
  ++counter;
  if (idle() != Error::kOk ||
      clear_status(reg::kStatusAllRxErr | reg::kStatusAllRxTo | reg::kStatusAllRxGood) !=
          Error::kOk ||
      rx_reset() != Error::kOk) {
    ev.kind = EventKind::kError;
  }
  return ev;
}

Error Dw1000::irq_pending(bool& pending) {
  pending = false;
  std::uint32_t st = 0;
  BRACELET_DW_TRY(read_u32(reg::kSysStatus, 0, st));
  pending = (st & kEventMask) != 0;
  return Error::kOk;
}

Event Dw1000::poll() {
  Event ev;
  if (!initialised_) {
    ev.kind = EventKind::kError;
    return ev;
  }
  bool irq = false;
  if (gpio_.get(config_.irq_line, irq) != hal::Status::kOk) {
    set_detail("DW1000: reading the IRQ line %u failed", config_.irq_line);
    ev.kind = EventKind::kError;
    return ev;
  }
  if (!irq) return ev;
  std::uint64_t st = 0;
  if (read_u40(reg::kSysStatus, 0, st) != Error::kOk) {
    ev.kind = EventKind::kError;
    return ev;
  }
  if (st & reg::kStatusTxFrs) {
    ev.kind = EventKind::kTxDone;
    if (clear_status(reg::kStatusAllTx) != Error::kOk ||
        read_u40(reg::kTxTime, 0, ev.timestamp) != Error::kOk) {
      ev.kind = EventKind::kError;
      return ev;
    }
    ++counters_.tx_frames;
    return ev;
  }
  if (st & reg::kStatusRxFcg) {
    std::uint32_t finfo = 0;
    if (read_u32(reg::kRxFinfo, 0, finfo) != Error::kOk) {
      ev.kind = EventKind::kError;
      return ev;
    }
    const std::size_t flen = finfo & reg::kRxFinfoLenMask;
    if (flen < kFcsLength || flen > kMaxFrameLength) {
      // A length the standard PHR cannot carry: treat it as a PHY header error.
      return rx_error(st, EventKind::kRxPhyHeaderError, counters_.rx_phy_header_error);
    }
    ev.length = flen - kFcsLength;
    if ((ev.length > 0 && read(reg::kRxBuffer, 0, rx_buf_, ev.length) != Error::kOk) ||
        read_u40(reg::kRxTime, 0, ev.timestamp) != Error::kOk ||
        clear_status(reg::kStatusAllRxGood) != Error::kOk) {
      ev.kind = EventKind::kError;
      return ev;
    }
    ev.kind = EventKind::kRxGood;
    ++counters_.rx_good;
    return ev;
  }
  if (st & reg::kStatusRxPhe)
    return rx_error(st, EventKind::kRxPhyHeaderError, counters_.rx_phy_header_error);
  if (st & reg::kStatusRxFce) return rx_error(st, EventKind::kRxCrcError, counters_.rx_crc_error);
  if (st & reg::kStatusRxRfsl) return rx_error(st, EventKind::kRxSyncLoss, counters_.rx_sync_loss);
  if (st & reg::kStatusRxSfdTo)
    return rx_error(st, EventKind::kRxSfdTimeout, counters_.rx_sfd_timeout);
  if (st & reg::kStatusRxOvrr) return rx_error(st, EventKind::kRxOverrun, counters_.rx_overrun);
  if (st & reg::kStatusRxPto)
    return rx_error(st, EventKind::kRxPreambleTimeout, counters_.rx_preamble_timeout);
  if (st & reg::kStatusRxRfto)
    return rx_error(st, EventKind::kRxFrameWaitTimeout, counters_.rx_frame_wait_timeout);
  return ev;  // IRQ asserted by a bit this driver does not unmask: nothing to do
}

#undef BRACELET_DW_TRY

}  // namespace bracelet::dw1000
