// Linux backends of the HAL for a single-board computer: spidev (SPI_IOC_MESSAGE), i2c-dev
// (I2C_RDWR), GPIO through libgpiod (the 1.6 API Debian 12 ships; the version stays behind this
// header) and clock_gettime(CLOCK_MONOTONIC). No hardware is needed to build them; opening an
// absent device gives an error that names the path and the OS reason.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "bracelet/hal/interfaces.hpp"

struct gpiod_chip;
struct gpiod_line;

namespace bracelet::hal::linux_backend {

/// SPI through spidev: one /dev/spidevB.C per chip select index (up to kMaxChipSelects).
class SpidevSpi : public Spi {
 public:
  static constexpr std::size_t kMaxChipSelects = 4;
  SpidevSpi() = default;
  ~SpidevSpi() override;
  SpidevSpi(const SpidevSpi&) = delete;
  SpidevSpi& operator=(const SpidevSpi&) = delete;

  /// Opens `path` as chip select `cs` in SPI mode `mode` (0..3; the MPU-9250 takes 0 or 3), 8-bit
  /// words. False with `error` naming the path when it cannot be opened or is not a spidev device.
  bool open(std::uint8_t cs, const std::string& path, std::uint8_t mode, std::string& error);
  Status transfer(std::uint8_t cs, const std::uint8_t* tx, std::uint8_t* rx, std::size_t len,
                  std::uint32_t clock_hz) override;
  /// errno of the last failed transfer (0 if none).
  int last_errno() const { return last_errno_; }

 private:
  int fd_[kMaxChipSelects] = {-1, -1, -1, -1};
  int last_errno_ = 0;
};

/// I2C through i2c-dev (/dev/i2c-N) with I2C_RDWR, so a write-read is one combined transaction
/// with a repeated start. NACK (ENXIO, EREMOTEIO, EIO from most adapters) -> kNack; ETIMEDOUT ->
/// kTimeout; other errors -> kBusError.
class I2cDev : public I2c {
 public:
  I2cDev() = default;
  ~I2cDev() override;
  I2cDev(const I2cDev&) = delete;
  I2cDev& operator=(const I2cDev&) = delete;

  /// False with `error` naming the path when it cannot be opened or is not an I2C adapter.
  bool open(const std::string& path, std::string& error);
  Status write(std::uint8_t addr7, const std::uint8_t* data, std::size_t len) override;
  Status read(std::uint8_t addr7, std::uint8_t* data, std::size_t len) override;
  Status write_read(std::uint8_t addr7, const std::uint8_t* wdata, std::size_t wlen,
                    std::uint8_t* rdata, std::size_t rlen) override;
  int last_errno() const { return last_errno_; }

 private:
  Status rdwr(void* msgs, unsigned n);
  int fd_ = -1;
  int last_errno_ = 0;
};

/// Maps a failed ioctl's errno onto a HAL status (as I2cDev does).
Status status_from_errno(int err);

/// GPIO lines through libgpiod 1.6: each HAL line index is bound to one offset on one gpiochip,
/// as an output or as an edge-event input.
class GpiodGpio : public Gpio {
 public:
  static constexpr std::size_t kMaxLines = 8;
  GpiodGpio() = default;
  ~GpiodGpio() override;
  GpiodGpio(const GpiodGpio&) = delete;
  GpiodGpio& operator=(const GpiodGpio&) = delete;

  /// Opens the chip (e.g. "/dev/gpiochip0"). False with `error` naming the path.
  bool open_chip(const std::string& path, std::string& error);
  /// Binds HAL line `line` to chip offset `offset` as an output starting at `initial`.
  bool add_output(std::uint32_t line, unsigned offset, bool initial, std::string& error);
  /// Binds HAL line `line` to `offset` as an input that reports `edge` events (wait_edge asks for
  /// this edge or kBoth).
  bool add_edge_input(std::uint32_t line, unsigned offset, Edge edge, std::string& error);

  Status set(std::uint32_t line, bool level) override;
  Status get(std::uint32_t line, bool& level) override;
  /// The event time is libgpiod's timestamp (CLOCK_MONOTONIC on kernels >= 5.7, which is
  /// LinuxClock's clock).
  Status wait_edge(std::uint32_t line, Edge edge, std::uint32_t timeout_us,
                   std::uint64_t& t_us) override;

 private:
  struct Bound {
    gpiod_line* line = nullptr;
    bool output = false;
    Edge edge = Edge::kRising;
  };
  gpiod_chip* chip_ = nullptr;
  std::string chip_path_;
  Bound lines_[kMaxLines];
};

/// CLOCK_MONOTONIC; sleep_us with clock_nanosleep (restarted on signals).
class LinuxClock : public Clock {
 public:
  std::uint64_t now_us() override;
  void sleep_us(std::uint32_t us) override;
};

}  // namespace bracelet::hal::linux_backend
