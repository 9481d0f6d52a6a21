// Replay HAL: serves a recorded trace back to the firmware. Every call must match the next record
// (same kind, target, clock, bytes written, lengths, GPIO edge and timeout, sleep duration); reads
// are answered with the recorded bytes and the recorded status. The first call that does not match
// stops the replay: it and every later call return hal::Status::kDiverged, and error() names the
// transaction index, the trace line, what the trace expected and what the firmware did; so does a
// read whose record has status ok but not the bytes asked for (never a buffer left unwritten).
// Calls after the last record return kEndOfTrace. finish_report() lists records left over.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "bracelet/hal/interfaces.hpp"
#include "bracelet/hal/replay/trace.hpp"

namespace bracelet::hal::replay {

class Replay {
 public:
  /// `source` names the trace in messages (normally its path). The trace must outlive the Replay.
  explicit Replay(const Trace& trace, std::string source = "trace");
  Replay(const Replay&) = delete;
  Replay& operator=(const Replay&) = delete;

  hal::Spi& spi() { return spi_; }
  hal::I2c& i2c() { return i2c_; }
  hal::Gpio& gpio() { return gpio_; }
  hal::Clock& clock() { return clock_; }

  bool diverged() const { return diverged_; }
  /// True once the firmware asked for more than the trace holds.
  bool exhausted() const { return exhausted_; }
  /// The divergence message (empty while the replay follows the trace).
  const std::string& error() const { return error_; }
  /// Records served so far.
  std::size_t consumed() const { return next_; }
  std::size_t remaining() const { return trace_.records.size() - next_; }
  /// Empty when the firmware consumed every record without diverging; otherwise what went wrong
  /// (the divergence, or how many records were left over and the first of them).
  std::string finish_report() const;

  /// Matches `got` against the next record. Returns it on a match, nullptr (and sets the error)
  /// otherwise. Used by the four interface adapters; public for tests.
  const Record* take(const Record& got);

 private:
  class SpiPort : public hal::Spi {
   public:
    explicit SpiPort(Replay& r) : r_(r) {}
    hal::Status transfer(std::uint8_t cs, const std::uint8_t* tx, std::uint8_t* rx, std::size_t len,
                         std::uint32_t clock_hz) override;

   private:
    Replay& r_;
  };
  class I2cPort : public hal::I2c {
   public:
    explicit I2cPort(Replay& r) : r_(r) {}
    hal::Status write(std::uint8_t addr7, const std::uint8_t* data, std::size_t len) override;
    hal::Status read(std::uint8_t addr7, std::uint8_t* data, std::size_t len) override;
    hal::Status write_read(std::uint8_t addr7, const std::uint8_t* wdata, std::size_t wlen,
                           std::uint8_t* rdata, std::size_t rlen) override;

   private:
    hal::Status serve_read(const Record& got, std::uint8_t* data, std::size_t len);
    Replay& r_;
  };
  class GpioPort : public hal::Gpio {
   public:
    explicit GpioPort(Replay& r) : r_(r) {}
    hal::Status set(std::uint32_t line, bool level) override;
    hal::Status get(std::uint32_t line, bool& level) override;
    hal::Status wait_edge(std::uint32_t line, hal::Edge edge, std::uint32_t timeout_us,
                          std::uint64_t& t_us) override;

   private:
    Replay& r_;
  };
  class ClockPort : public hal::Clock {
   public:
    explicit ClockPort(Replay& r) : r_(r) {}
    std::uint64_t now_us() override;
    void sleep_us(std::uint32_t us) override;

   private:
    Replay& r_;
  };

  /// A record with status ok must hold the `len` bytes read; otherwise the replay diverges.
  bool served_data(const Record& exp, std::size_t len);
  hal::Status failure_status() const {
    return diverged_ ? hal::Status::kDiverged : hal::Status::kEndOfTrace;
  }

  const Trace& trace_;
  std::string source_;
  std::size_t next_ = 0;
  bool diverged_ = false;
  bool exhausted_ = false;
  std::string error_;
  std::uint64_t last_time_us_ = 0;
  SpiPort spi_{*this};
  I2cPort i2c_{*this};
  GpioPort gpio_{*this};
  ClockPort clock_{*this};
};

}  // namespace bracelet::hal::replay
