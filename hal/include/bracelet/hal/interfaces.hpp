// HAL interfaces: the only way drivers and the app loop reach hardware. Backends (linux/, usb/,
// mcu/, host-sim's replay and device models) implement them and are chosen at link time.
//
// All buffers are caller-owned spans; no interface allocates. Times are in microseconds of the
// monotonic clock (std::uint64_t, wraps after 584 000 years).
#pragma once

#include <cstddef>
#include <cstdint>

#include "bracelet/hal/status.hpp"

namespace bracelet::hal {

/// Full-duplex SPI: for each transfer, chip select `cs` is asserted, `len` bytes are clocked out of
/// `tx` (nullptr: zeros) while `len` bytes are clocked into `rx` (nullptr: discarded), and chip
/// select is released. `clock_hz` is the SCLK for this transfer (the MPU9250 takes 1 MHz for
/// configuration, up to 20 MHz for sensor registers); a backend uses the nearest rate it supports
/// not above it.
class Spi {
 public:
  virtual ~Spi() = default;
  virtual Status transfer(std::uint8_t cs, const std::uint8_t* tx, std::uint8_t* rx,
                          std::size_t len, std::uint32_t clock_hz) = 0;
};

/// I2C master with 7-bit addresses. `write_read` is a write followed by a read with a repeated
/// start (no stop in between), as register reads need. A missing acknowledge is kNack, a stuck bus
/// kTimeout.
class I2c {
 public:
  virtual ~I2c() = default;
  virtual Status write(std::uint8_t addr7, const std::uint8_t* data, std::size_t len) = 0;
  virtual Status read(std::uint8_t addr7, std::uint8_t* data, std::size_t len) = 0;
  virtual Status write_read(std::uint8_t addr7, const std::uint8_t* wdata, std::size_t wlen,
                            std::uint8_t* rdata, std::size_t rlen) = 0;
};

enum class Edge : std::uint8_t { kRising, kFalling, kBoth };

/// GPIO lines by index within the backend (the backend maps them to chip/line numbers).
class Gpio {
 public:
  virtual ~Gpio() = default;
  virtual Status set(std::uint32_t line, bool level) = 0;
  virtual Status get(std::uint32_t line, bool& level) = 0;
  /// Blocks until `edge` on `line` or `timeout_us` passes (kTimeout). On success `t_us` holds the
  /// monotonic time of the edge.
  virtual Status wait_edge(std::uint32_t line, Edge edge, std::uint32_t timeout_us,
                           std::uint64_t& t_us) = 0;
};

/// Monotonic clock.
class Clock {
 public:
  virtual ~Clock() = default;
  virtual std::uint64_t now_us() = 0;
  /// Busy or sleeping wait; device start-up delays (the MPU9250 needs 100 ms after reset).
  virtual void sleep_us(std::uint32_t us) = 0;
};

/// Output link for records (a UART, a socket, a file, semihosting). Writes whole records or fails.
class Link {
 public:
  virtual ~Link() = default;
  virtual Status write(const std::uint8_t* data, std::size_t len) = 0;
};

}  // namespace bracelet::hal
