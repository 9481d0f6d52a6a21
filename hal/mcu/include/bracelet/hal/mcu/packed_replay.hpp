// Replay HAL for the MCU: serves a packed trace (format BTP1, below) back to the firmware, as
// hal/replay's Replay does with the text trace (hal/replay/TRACE_FORMAT.md), without heap,
// exceptions or I/O. Every call must match the next record (kind, chip select or address or line,
// SPI clock, every byte written, read length, edge and timeout, sleep duration); reads get the
// recorded bytes and status. The first call that does not match stops the replay: it and every
// later call return kDiverged and error() names the record (index and text-trace line) and what
// differed; so does a clock-now value or a line's edge time that goes back (the text reader's
// rule). Calls after the last record return kEndOfTrace. One difference from the host replay:
// now_us() after the end returns the last time served (the packed form keeps no record times).
//
// Packed trace BTP1 (made by toolchain/trace_pack.py from a text trace). Little endian.
//   header, 16 bytes: "BTP1", u8 bus (0 SPI, 1 I2C, 2 arm node), u8 cs or 7-bit address (arm
//                     node: units, 1 or 2), u8 INT line (arm node: 0), u8 0, u32 record count,
//                     u32 text line of the first record (0: unknown, records not on consecutive
//                     lines)
//   arm node only, 8 more bytes: u8 mpu_cs[2], mpu_int_line[2], dw_cs[2], dw_irq_line[2]
//                     (upper arm, forearm; the trace's `device arm-bench` line)
//   records: byte 0 = kind (bits 0-3) | hal::Status (bits 4-6) | bit 7 "TX as the previous record
//            of this kind" (then the TX bytes are not repeated); then per kind (v = LEB128 varint,
//            z = zigzag varint of the difference to the last time served by clock-now/gpio-wait):
//     1 spi        u8 cs, v clock_hz, v len, [len TX], [len RX if status ok]
//     2 i2c-w      u8 addr, v len, [len data]
//     3 i2c-r      u8 addr, v len, [len RX if ok]
//     4 i2c-wr     u8 addr, v wlen, [wlen data], v rlen, [rlen RX if ok]
//     5 gpio-set   v line, u8 level
//     6 gpio-get   v line, u8 level
//     7 gpio-wait  v line, u8 edge (0 rising, 1 falling, 2 both), v timeout_us, [z t_edge if ok]
//     8 clock-now  z value_us
//     9 clock-sleep v us
#pragma once

#include <cstddef>
#include <cstdint>

#include "bracelet/hal/interfaces.hpp"

namespace bracelet::hal::mcu {

/// kArmNode: the arm node's wiring (two MPU-9250 and two DW1000 on one SPI bus, see ArmWiring).
enum class PackedBus : std::uint8_t { kSpi = 0, kI2c = 1, kArmNode = 2 };

/// Chip selects and GPIO lines of the arm node's units (index 0 upper arm, 1 forearm).
struct ArmWiring {
  std::uint8_t units = 0;
  std::uint8_t mpu_cs[2] = {0, 0};
  std::uint8_t mpu_int_line[2] = {0, 0};
  std::uint8_t dw_cs[2] = {0, 0};
  std::uint8_t dw_irq_line[2] = {0, 0};
};

struct PackedTraceInfo {
  PackedBus bus = PackedBus::kSpi;
  std::uint8_t target = 0;  ///< SPI chip select or I2C 7-bit address of the MPU-9250
  std::uint8_t int_line = 0;
  ArmWiring arm{};  ///< bus kArmNode only
  std::uint32_t records = 0;
  std::uint32_t first_line = 0;  ///< text-trace line of record 0 (0: unknown)
};

class PackedReplay {
 public:
  /// `data` must outlive the replay. Check valid() before use.
  PackedReplay(const std::uint8_t* data, std::size_t size);
  PackedReplay(const PackedReplay&) = delete;
  PackedReplay& operator=(const PackedReplay&) = delete;

  /// False when the header is not a BTP1 header (error() says why).
  bool valid() const { return valid_; }
  const PackedTraceInfo& info() const { return info_; }

  hal::Spi& spi() { return spi_; }
  hal::I2c& i2c() { return i2c_; }
  hal::Gpio& gpio() { return gpio_; }
  hal::Clock& clock() { return clock_; }

  bool diverged() const { return diverged_; }
  bool exhausted() const { return exhausted_; }
  std::uint32_t consumed() const { return next_; }
  std::uint32_t remaining() const { return info_.records - next_; }
  /// Empty while the replay follows the trace; otherwise what went wrong.
  const char* error() const { return error_; }
  /// True when every record was consumed without divergence and nothing was asked beyond
  /// the trace except by the final end-of-trace record.
  bool finished_cleanly() const { return valid_ && !diverged_ && next_ == info_.records; }

 private:
  enum Kind : std::uint8_t {
    kSpi = 1,
    kI2cW,
    kI2cR,
    kI2cWr,
    kGpioSet,
    kGpioGet,
    kGpioWait,
    kClockNow,
    kClockSleep
  };
  struct Rec {
    std::uint8_t kind = 0;
    hal::Status status = hal::Status::kOk;
    std::uint32_t target = 0;  // cs, addr, line
    std::uint32_t clock_hz = 0;
    std::uint32_t wlen = 0;
    const std::uint8_t* w = nullptr;
    std::uint32_t rlen = 0;
    const std::uint8_t* r = nullptr;  // nullptr when the status is not ok
    std::uint8_t level = 0;
    std::uint8_t edge = 0;
    std::uint32_t timeout_us = 0;
    std::uint64_t value_us = 0;
  };
  // What the firmware asked for, to compare with the next record.
  struct Call {
    std::uint8_t kind;
    std::uint32_t target;
    std::uint32_t clock_hz;
    const std::uint8_t* w;  // nullptr: zeros
    std::uint32_t wlen;
    std::uint32_t rlen;
    std::uint8_t level;
    std::uint8_t edge;
    std::uint32_t timeout_us;
    std::uint32_t sleep_us;
  };

  /// Decodes the next record and matches it; nullptr (error set) on a mismatch or at the end.
  const Rec* take(const Call& c);
  /// The text reader's rule for a gpio-wait or clock-now record: clock-now values, and each
  /// line's successful edge times, never go back (the first kEdgeLines lines are tracked; the arm
  /// node uses 4). Keeps last_good_us_.
  bool time_in_order(const Rec& r);
  bool decode(Rec& r);
  bool get_u8(std::uint8_t& v);
  bool get_varint(std::uint64_t& v);
  bool get_bytes(std::uint32_t n, const std::uint8_t*& p);
  void fail(const char* why, const Call& c, const Rec* r, std::uint32_t byte_index = 0);
  hal::Status failure_status() const {
    return diverged_ ? hal::Status::kDiverged : hal::Status::kEndOfTrace;
  }

  class SpiPort : public hal::Spi {
   public:
    explicit SpiPort(PackedReplay& r) : r_(r) {}
    hal::Status transfer(std::uint8_t cs, const std::uint8_t* tx, std::uint8_t* rx, std::size_t len,
                         std::uint32_t clock_hz) override;

   private:
    PackedReplay& r_;
  };
  class I2cPort : public hal::I2c {
   public:
    explicit I2cPort(PackedReplay& r) : r_(r) {}
    hal::Status write(std::uint8_t addr7, const std::uint8_t* data, std::size_t len) override;
    hal::Status read(std::uint8_t addr7, std::uint8_t* data, std::size_t len) override;
    hal::Status write_read(std::uint8_t addr7, const std::uint8_t* wdata, std::size_t wlen,
                           std::uint8_t* rdata, std::size_t rlen) override;

   private:
    hal::Status serve(const Call& c, std::uint8_t* data, std::size_t len);
    PackedReplay& r_;
  };
  class GpioPort : public hal::Gpio {
   public:
    explicit GpioPort(PackedReplay& r) : r_(r) {}
    hal::Status set(std::uint32_t line, bool level) override;
    hal::Status get(std::uint32_t line, bool& level) override;
    hal::Status wait_edge(std::uint32_t line, hal::Edge edge, std::uint32_t timeout_us,
                          std::uint64_t& t_us) override;

   private:
    PackedReplay& r_;
  };
  class ClockPort : public hal::Clock {
   public:
    explicit ClockPort(PackedReplay& r) : r_(r) {}
    std::uint64_t now_us() override;
    void sleep_us(std::uint32_t us) override;

   private:
    PackedReplay& r_;
  };

  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 16;
  PackedTraceInfo info_;
  bool valid_ = false;
  bool diverged_ = false;
  bool exhausted_ = false;
  std::uint32_t next_ = 0;
  std::uint64_t last_us_ = 0;       // the time base of the zigzag differences
  std::uint64_t last_good_us_ = 0;  // the last time served: now_us() after a failure
  bool have_now_ = false;
  std::uint64_t last_now_us_ = 0;
  struct LineTime {
    std::uint32_t line;
    std::uint64_t t_us;
  };
  static constexpr std::uint8_t kEdgeLines = 8;
  LineTime last_edge_[kEdgeLines] = {};
  std::uint8_t edge_lines_ = 0;
  // TX of the last record of each kind (for the repeat bit), indexed by kind.
  const std::uint8_t* last_w_[10] = {};
  std::uint32_t last_wlen_[10] = {};
  Rec rec_;
  char error_[200] = {};
  SpiPort spi_{*this};
  I2cPort i2c_{*this};
  GpioPort gpio_{*this};
  ClockPort clock_{*this};
};

}  // namespace bracelet::hal::mcu
