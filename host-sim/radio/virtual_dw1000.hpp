// A register-level model of the DW1000, seen by the driver through hal::Spi (register files behind
// the 1-3 octet SPI header) and hal::Gpio (line 0: the IRQ pin, active high).
//
// Modelled: the register files the driver touches, with their lengths (an access beyond a register
// or to a reserved file is an error naming the device and register); DEV_ID; SYS_TIME from the
// device's own clock (low 9 bits zero, as on the chip); SYS_STATUS write-1-to-clear and the IRQ
// line from SYS_STATUS & SYS_MASK; SYS_CTRL TXSTRT / TXDLYS (DX_TIME bits 8..0 ignored, HPDWARN
// when the time is too close or passed) / WAIT4RESP / RXENAB / TRXOFF; the frame wait timeout
// (RX_FWTO, SYS_CFG.RXWTOE) and preamble detection timeout (DRX_PRETOC); TX_TIME and RX_TIME with
// the configured antenna delays (TX_ANTD, LDE_RXANTD) against the unit's physical ones; RX_FINFO
// and RX_BUFFER with the FCS the transmitter computed (a corrupted frame fails the check, RXFCE);
// receiver soft reset; the SPI clock limit (<= 3 MHz until the LDE load sequence has run). Frame
// timing from preamble length, PRF and data rate. Not modelled: double buffering, frame filtering,
// auto-ACK, sleep, OTP contents, collisions.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "bracelet/dw1000/regs.hpp"
#include "bracelet/dw1000/timestamp.hpp"
#include "bracelet/hal/interfaces.hpp"
#include "radio/device_clock.hpp"

namespace bracelet::hostsim::radio {

/// The PHY parameters a frame is sent or received with (transmitter and receiver must agree).
struct PhyMode {
  std::uint8_t channel = 0;
  std::uint8_t prf = 0;  ///< 1 = 16 MHz, 2 = 64 MHz
  std::uint8_t preamble_code = 0;
  std::uint8_t data_rate = 0;  ///< TXBR code
  std::uint16_t preamble_symbols = 0;
  bool operator==(const PhyMode& o) const {
    return channel == o.channel && prf == o.prf && preamble_code == o.preamble_code &&
           data_rate == o.data_rate;
  }
};

/// Durations of a frame on air [s].
struct FrameTiming {
  double shr_s = 0;   ///< preamble + SFD, up to the RMARKER
  double phr_s = 0;   ///< PHY header after the RMARKER
  double data_s = 0;  ///< payload incl. FCS and Reed-Solomon parity
};
FrameTiming frame_timing(const PhyMode& m, std::size_t psdu_octets);

/// A frame leaving a transmitter (true times in seconds).
struct TxFrame {
  std::uint64_t id = 0;
  PhyMode mode;
  std::vector<std::uint8_t> psdu;  ///< frame incl. FCS
  double t_rmarker_s = 0;          ///< RMARKER leaves the antenna
  double t_preamble_start_s = 0;
  double t_end_s = 0;
};

/// What the medium does to one reception.
enum class RxOutcome : std::uint8_t { kGood, kCrcError, kPhyHeaderError, kLost };

class VirtualDw1000;

/// The medium/simulator the model lives in.
class Air {
 public:
  virtual ~Air() = default;
  virtual double now() const = 0;
  /// The frame goes on air; the medium decides who hears it.
  virtual void transmit(VirtualDw1000& from, const TxFrame& frame) = 0;
  /// Asks for fire(kind, gen) on `dev` at true time t.
  virtual void schedule(VirtualDw1000& dev, double t_s, int kind, std::uint64_t gen) = 0;
  /// The IRQ line of `dev` may have changed.
  virtual void irq_changed(VirtualDw1000& dev) = 0;
};

struct VirtualDw1000Params {
  std::string name = "dw1000";
  ClockParams clock;
  /// Physical antenna delays of this unit [ticks]; the driver's TX_ANTD / LDE_RXANTD calibrate
  /// them.
  std::uint16_t true_tx_antenna_delay_ticks = 16436;
  std::uint16_t true_rx_antenna_delay_ticks = 16436;
  /// RX timestamp noise, 1 sigma [m of flight] (leading-edge jitter).
  double rx_timestamp_noise_m = 0.0;
  std::uint32_t dev_id = dw1000::reg::kDevIdExpected;  ///< what DEV_ID reads (tests: wrong chip)
  /// Time from TXSTRT to the start of the preamble [s].
  double tx_startup_s = 10e-6;
};

class VirtualDw1000 : public hal::Spi, public hal::Gpio {
 public:
  enum EventKind : int { kEvTxDone = 1, kEvRxTimeout, kEvPreambleTimeout, kEvPhyHeaderError };

  VirtualDw1000(Air& air, const VirtualDw1000Params& params);

  // hal::Spi
  hal::Status transfer(std::uint8_t cs, const std::uint8_t* tx, std::uint8_t* rx, std::size_t len,
                       std::uint32_t clock_hz) override;
  // hal::Gpio: line 0 = IRQ (read only); set() on any line is accepted (RSTn, WAKEUP) and ignored.
  hal::Status set(std::uint32_t line, bool level) override;
  hal::Status get(std::uint32_t line, bool& level) override;
  hal::Status wait_edge(std::uint32_t line, hal::Edge edge, std::uint32_t timeout_us,
                        std::uint64_t& t_us) override;

  // Medium side.
  void fire(int kind, std::uint64_t gen);
  /// A frame reaches this antenna: RMARKER at true time t_arrival_s; called at the frame's end (or
  /// at its PHY header for kPhyHeaderError). `extra_ticks` adds timestamp noise.
  void receive(const TxFrame& frame, double t_arrival_s, RxOutcome outcome, double noise_ticks);
  /// Receiver on and listening for this mode since at most `since_s`.
  bool listening(const PhyMode& mode, double since_s) const;
  /// The medium announces a frame whose preamble reaches this antenna in [start, end] (for the
  /// preamble detection timeout).
  void preamble_incoming(double t_start_s, double t_end_s);
  /// The transmission `id` was aborted (TRXOFF) before or while on air: nobody receives it.
  bool tx_cancelled(std::uint64_t id) const;
  bool irq() const;
  PhyMode rx_mode() const;
  double rx_on_since() const { return rx_on_since_; }

  const std::string& name() const { return p_.name; }
  const DeviceClock& clock() const { return clock_; }
  const VirtualDw1000Params& params() const { return p_; }
  /// Every model error ("anchor2: write of 0x0F:0x0003, 4 octets, beyond its 5 octets"), in order.
  const std::vector<std::string>& errors() const { return errors_; }
  std::uint64_t status() const { return status_; }
  std::uint32_t frames_sent() const { return frames_sent_; }
  std::uint32_t frames_received() const { return frames_received_; }

 private:
  void power_on_reset();
  void error(const std::string& msg);
  std::uint64_t reg_u(std::uint8_t file, std::uint16_t sub, std::size_t n) const;
  void set_reg_u(std::uint8_t file, std::uint16_t sub, std::size_t n, std::uint64_t v);
  void on_write(std::uint8_t file, std::uint16_t sub, const std::uint8_t* d, std::size_t n);
  void sys_ctrl(std::uint32_t v);
  void start_tx(bool delayed, bool wait4resp);
  void rx_on(double t_s);
  void rx_off();
  void set_status(std::uint64_t bits);
  PhyMode tx_mode() const;

  Air& air_;
  VirtualDw1000Params p_;
  DeviceClock clock_;
  std::array<std::vector<std::uint8_t>, 64> regs_;
  std::uint64_t status_ = 0;
  bool fast_spi_ok_ = false;
  bool tx_active_ = false;
  bool wait4resp_ = false;
  bool rx_on_ = false;
  double rx_on_since_ = 0;
  std::uint64_t gen_ = 0;  ///< bumps on TRXOFF / reset / new RX: stale events are ignored
  std::uint64_t tx_ids_ = 0;
  std::uint64_t current_tx_id_ = 0;
  std::uint64_t pending_tx_stamp_ = 0;
  std::uint64_t pending_tx_raw_ = 0;
  std::vector<std::uint64_t> cancelled_;
  struct Window {
    double start_s;
    double end_s;
  };
  std::vector<Window> incoming_;
  std::uint32_t frames_sent_ = 0;
  std::uint32_t frames_received_ = 0;
  std::vector<std::string> errors_;
};

}  // namespace bracelet::hostsim::radio
