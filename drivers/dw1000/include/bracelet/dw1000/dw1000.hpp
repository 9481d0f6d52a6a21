// DW1000 UWB transceiver driver, written only against hal::Spi, hal::Gpio and hal::Clock.
//
// What it does: the SPI header of 1-3 octets (register file id, sub-index, extended address), the
// DEV_ID check (0xDECA0130, anything else is Error::kBadDevId with the value read), the
// configuration (channel, PRF, preamble length and code, data rate), frame TX (immediate or
// delayed, the 512-tick granularity of DX_TIME accounted for in the predicted TX timestamp), frame
// RX with frame-wait and preamble timeouts, 40-bit timestamps, TX/RX antenna delays as calibration
// data, and SYS_STATUS handling: every receive error or timeout (CRC, PHY header, sync loss, SFD,
// preamble, frame wait, overrun) clears its bits, turns the transceiver off, resets the receiver
// and is counted.
//
// Non-blocking: poll() reads SYS_STATUS only while the IRQ line (hal::Gpio) is asserted, and
// returns one event per call. No heap, no exceptions, no I/O.
#pragma once

#include <cstddef>
#include <cstdint>

#include "bracelet/dw1000/regs.hpp"
#include "bracelet/dw1000/timestamp.hpp"
#include "bracelet/hal/interfaces.hpp"

namespace bracelet::dw1000 {

enum class Prf : std::uint8_t { k16MHz = 1, k64MHz = 2 };  ///< TXPRF/RXPRF codes
enum class DataRate : std::uint8_t { k110kbps = 0, k850kbps = 1, k6M8bps = 2 };  ///< TXBR codes

/// Radio configuration. Tag and anchors must agree on channel, PRF, preamble code and data rate.
struct Config {
  std::uint8_t channel = 5;              ///< UWB channel 1, 2, 3, 4, 5 or 7 (5: 6489.6 MHz)
  Prf prf = Prf::k64MHz;                 ///< pulse repetition frequency
  std::uint16_t preamble_symbols = 128;  ///< 64, 128, 256, 512, 1024, 1536, 2048 or 4096
  std::uint8_t preamble_code = 9;        ///< 1..8 at 16 MHz, 9..12 / 17..20 at 64 MHz (per channel)
  DataRate data_rate = DataRate::k6M8bps;  ///< 6.8 Mbps: short frames, short reply times
  std::uint16_t pan_id = 0xDECA;           ///< IEEE 802.15.4 PAN id (PANADR)
  std::uint16_t short_address = 0x0001;    ///< IEEE 802.15.4 short address (PANADR)
  /// Antenna delays [ticks of 15.65 ps], calibration data of each unit: TX_ANTD is added to the TX
  /// timestamp, LDE_RXANTD subtracted from the RX timestamp. 16436 is Decawave's nominal value
  /// (about 0.5 of the 257 ns total); calibrate per unit.
  std::uint16_t tx_antenna_delay_ticks = 16436;
  std::uint16_t rx_antenna_delay_ticks = 16436;
  std::uint8_t spi_cs = 0;                ///< chip select passed to hal::Spi
  std::uint32_t spi_init_hz = 2'000'000;  ///< SCLK before the PLL is locked (must be <= 3 MHz)
  std::uint32_t spi_hz = 20'000'000;      ///< SCLK after initialisation (<= 20 MHz)
  std::uint32_t irq_line = 0;             ///< hal::Gpio line of the IRQ pin (active high)
};

enum class Error : std::uint8_t {
  kOk = 0,
  kSpi,             ///< hal::Spi transfer failed (see error_detail())
  kGpio,            ///< hal::Gpio read of the IRQ line failed
  kBadDevId,        ///< DEV_ID is not 0xDECA0130
  kBadConfig,       ///< unsupported channel / PRF / preamble / code combination
  kFrameTooLong,    ///< TX frame does not fit (127 octets including the 2-octet FCS)
  kTxLate,          ///< delayed TX time already passed (HPDWARN): transmission cancelled
  kNotInitialised,  ///< init() has not succeeded
};

const char* to_string(Error e);

enum class EventKind : std::uint8_t {
  kNone = 0,
  kTxDone,              ///< frame sent; `timestamp` = TX_STAMP
  kRxGood,              ///< frame with good FCS; `timestamp` = RX_STAMP, data in rx_frame()
  kRxCrcError,          ///< RXFCE (receiver was reset)
  kRxPhyHeaderError,    ///< RXPHE (receiver was reset)
  kRxSyncLoss,          ///< RXRFSL, Reed-Solomon frame sync loss (receiver was reset)
  kRxSfdTimeout,        ///< RXSFDTO (receiver was reset)
  kRxPreambleTimeout,   ///< RXPTO (receiver was reset)
  kRxFrameWaitTimeout,  ///< RXRFTO (receiver was reset)
  kRxOverrun,           ///< RXOVRR (receiver was reset)
  kError,               ///< SPI or GPIO failure while polling
};

const char* to_string(EventKind k);

struct Event {
  EventKind kind = EventKind::kNone;
  std::uint64_t timestamp = 0;  ///< 40-bit TX_STAMP or RX_STAMP (antenna delay applied)
  std::size_t length = 0;       ///< kRxGood: frame length without the FCS
};

/// Everything counted, readable and resettable (tests and replays read it).
struct Counters {
  std::uint32_t tx_frames = 0;
  std::uint32_t tx_late = 0;
  std::uint32_t rx_good = 0;
  std::uint32_t rx_crc_error = 0;
  std::uint32_t rx_phy_header_error = 0;
  std::uint32_t rx_sync_loss = 0;
  std::uint32_t rx_sfd_timeout = 0;
  std::uint32_t rx_preamble_timeout = 0;
  std::uint32_t rx_frame_wait_timeout = 0;
  std::uint32_t rx_overrun = 0;
  std::uint32_t rx_resets = 0;
  std::uint32_t spi_errors = 0;
};

/// Maximum PSDU length in standard PHR mode, including the 2-octet FCS.
constexpr std::size_t kMaxFrameLength = 127;
constexpr std::size_t kFcsLength = 2;

class Dw1000 {
 public:
  Dw1000(hal::Spi& spi, hal::Gpio& gpio, hal::Clock& clock, const Config& config = {});

  /// DEV_ID check, soft reset, LDE microcode load, configure(), event mask. Blocks ~1 ms (clock
  /// sleeps); call once at start-up, never from the loop.
  Error init();
  /// Validates and applies `config` (radio parameters, addresses, antenna delays).
  Error configure(const Config& config);
  const Config& config() const { return config_; }

  /// Writes a frame (`len` octets without the FCS, which the chip appends) and its TX_FCTRL.
  Error load_tx_frame(const std::uint8_t* data, std::size_t len);
  /// Sends the loaded frame now. `then_rx`: the receiver turns on after the frame (WAIT4RESP).
  Error start_tx(bool then_rx);
  /// Sends the loaded frame with its RMARKER at `dx_time` (40 bit; the chip ignores bits 8..0).
  /// `tx_stamp` receives the TX timestamp the frame will carry (delayed_tx_stamp()). A time already
  /// passed gives kTxLate and the transmission is cancelled.
  Error start_tx_delayed(std::uint64_t dx_time, bool then_rx, std::uint64_t& tx_stamp);
  /// Turns the receiver on now.
  Error start_rx();
  /// Frame wait timeout for the next receptions [us, units of 1.026 us], 0 = off.
  Error set_rx_timeout_us(std::uint16_t timeout_us);
  /// Preamble detection timeout [PAC chunks], 0 = off.
  Error set_preamble_timeout_pacs(std::uint16_t pacs);
  /// Transceiver off (aborts TX or RX).
  Error idle();

  /// Non-blocking: one pending event, or kNone when the IRQ line is low.
  Event poll();
  /// The level the IRQ pin has: SYS_STATUS & the event mask init() set (one register read), for
  /// a host with no IRQ wire (a USB bridge), where the line is this poll.
  Error irq_pending(bool& pending);
  /// The last good frame (without FCS), valid after a kRxGood event until the next poll().
  const std::uint8_t* rx_frame() const { return rx_buf_; }

  /// Current 40-bit system time.
  Error read_sys_time(std::uint64_t& ticks);

  const Counters& counters() const { return counters_; }
  void reset_counters() { counters_ = Counters{}; }
  /// Human-readable detail of the last error ("DEV_ID read 0x..., expected 0xDECA0130").
  const char* error_detail() const { return detail_; }

  // Register access (public for tests and bring-up tools).
  Error read(std::uint8_t file, std::uint16_t sub, std::uint8_t* data, std::size_t len);
  Error write(std::uint8_t file, std::uint16_t sub, const std::uint8_t* data, std::size_t len);
  Error read_u32(std::uint8_t file, std::uint16_t sub, std::uint32_t& v);
  Error write_u8(std::uint8_t file, std::uint16_t sub, std::uint8_t v);
  Error write_u16(std::uint8_t file, std::uint16_t sub, std::uint16_t v);
  Error write_u32(std::uint8_t file, std::uint16_t sub, std::uint32_t v);
  Error read_u40(std::uint8_t file, std::uint16_t sub, std::uint64_t& v);
  Error write_u40(std::uint8_t file, std::uint16_t sub, std::uint64_t v);

  /// Encodes the SPI header for (write, file, sub) into `hdr` (3 octets room); returns its length.
  static std::size_t encode_header(bool write, std::uint8_t file, std::uint16_t sub,
                                   std::uint8_t* hdr);

 private:
  Error rx_reset();
  Error clear_status(std::uint64_t bits);
  Event rx_error(std::uint64_t bits, EventKind kind, std::uint32_t& counter);
  void set_detail(const char* fmt, unsigned a = 0, unsigned b = 0, unsigned c = 0);

  hal::Spi& spi_;
  hal::Gpio& gpio_;
  hal::Clock& clock_;
  Config config_;
  std::uint32_t spi_hz_;
  std::uint32_t tx_fctrl_base_ = 0;  ///< TX_FCTRL without the length field
  std::uint32_t sys_cfg_ = reg::kSysCfgDefault;
  bool initialised_ = false;
  Counters counters_;
  std::uint8_t rx_buf_[kMaxFrameLength] = {};
  char detail_[112] = {};
};

}  // namespace bracelet::dw1000
