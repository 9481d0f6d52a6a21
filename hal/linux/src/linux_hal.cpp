#include "bracelet/hal/linux/linux_hal.hpp"

#include <fcntl.h>
#include <gpiod.h>
#include <linux/i2c-dev.h>
#include <linux/i2c.h>
#include <linux/spi/spidev.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>

namespace bracelet::hal::linux_backend {

namespace {

std::string os_error(const std::string& what, const std::string& path, int err) {
  return what + " " + path + ": " + std::strerror(err);
}

}  // namespace

Status status_from_errno(int err) {
  switch (err) {
    case ENXIO:
    case EREMOTEIO:
    case EIO:
      return Status::kNack;
    case ETIMEDOUT:
      return Status::kTimeout;
    case EINVAL:
      return Status::kInvalidArg;
    default:
      return Status::kBusError;
  }
}

// ---- spidev -------------------------------------------------------------------------------------

SpidevSpi::~SpidevSpi() {
  for (int& fd : fd_) {
    if (fd >= 0) ::close(fd);
    fd = -1;
  }
}

bool SpidevSpi::open(std::uint8_t cs, const std::string& path, std::uint8_t mode,
                     std::string& error) {
  if (cs >= kMaxChipSelects || mode > 3) {
    error = "spidev " + path + ": chip select " + std::to_string(cs) + " or mode " +
            std::to_string(mode) + " out of range";
    return false;
  }
  const int fd = ::open(path.c_str(), O_RDWR | O_CLOEXEC);
  if (fd < 0) {
    error = os_error("cannot open spidev", path, errno);
    return false;
  }
  std::uint8_t m = mode, bits = 8;
  if (::ioctl(fd, SPI_IOC_WR_MODE, &m) < 0 || ::ioctl(fd, SPI_IOC_WR_BITS_PER_WORD, &bits) < 0) {
    const int e = errno;
    ::close(fd);
    error = os_error("not a spidev device (SPI_IOC_WR_MODE failed):", path, e);
    return false;
  }
  if (fd_[cs] >= 0) ::close(fd_[cs]);
  fd_[cs] = fd;
  return true;
}

Status SpidevSpi::transfer(std::uint8_t cs, const std::uint8_t* tx, std::uint8_t* rx,
                           std::size_t len, std::uint32_t clock_hz) {
  if (cs >= kMaxChipSelects) return Status::kInvalidArg;
  if (fd_[cs] < 0) return Status::kNotOpen;
  if (len == 0 || len > 4096) return Status::kInvalidArg;  // spidev's default buffer size
  spi_ioc_transfer tr;
  std::memset(&tr, 0, sizeof tr);
  tr.tx_buf = reinterpret_cast<std::uintptr_t>(tx);  // nullptr: the kernel clocks out zeros
  tr.rx_buf = reinterpret_cast<std::uintptr_t>(rx);
  tr.len = static_cast<std::uint32_t>(len);
  tr.speed_hz = clock_hz;
  tr.bits_per_word = 8;
  if (::ioctl(fd_[cs], SPI_IOC_MESSAGE(1), &tr) < 0) {
    last_errno_ = errno;
    return errno == ETIMEDOUT ? Status::kTimeout : Status::kBusError;
  }
  return Status::kOk;
}

// ---- i2c-dev ------------------------------------------------------------------------------------

I2cDev::~I2cDev() {
  if (fd_ >= 0) ::close(fd_);
}

bool I2cDev::open(const std::string& path, std::string& error) {
  const int fd = ::open(path.c_str(), O_RDWR | O_CLOEXEC);
  if (fd < 0) {
    error = os_error("cannot open i2c-dev", path, errno);
    return false;
  }
  unsigned long funcs = 0;
  if (::ioctl(fd, I2C_FUNCS, &funcs) < 0) {
    const int e = errno;
    ::close(fd);
    error = os_error("not an i2c-dev adapter (I2C_FUNCS failed):", path, e);
    return false;
  }
  if (!(funcs & I2C_FUNC_I2C)) {
    ::close(fd);
    error = "i2c-dev " + path + ": the adapter does not do plain I2C transfers (I2C_RDWR)";
    return false;
  }
  if (fd_ >= 0) ::close(fd_);
  fd_ = fd;
  return true;
}

Status I2cDev::rdwr(void* msgs, unsigned n) {
  if (fd_ < 0) return Status::kNotOpen;
  i2c_rdwr_ioctl_data data;
  data.msgs = static_cast<i2c_msg*>(msgs);
  data.nmsgs = n;
  if (::ioctl(fd_, I2C_RDWR, &data) < 0) {
    last_errno_ = errno;
    return status_from_errno(errno);
  }
  return Status::kOk;
}

Status I2cDev::write(std::uint8_t addr7, const std::uint8_t* data, std::size_t len) {
  if (addr7 > 0x7F || len > 0xFFFF) return Status::kInvalidArg;
  i2c_msg m{addr7, 0, static_cast<std::uint16_t>(len), const_cast<std::uint8_t*>(data)};
  return rdwr(&m, 1);
}

Status I2cDev::read(std::uint8_t addr7, std::uint8_t* data, std::size_t len) {
  if (addr7 > 0x7F || len == 0 || len > 0xFFFF) return Status::kInvalidArg;
  i2c_msg m{addr7, I2C_M_RD, static_cast<std::uint16_t>(len), data};
  return rdwr(&m, 1);
}

Status I2cDev::write_read(std::uint8_t addr7, const std::uint8_t* wdata, std::size_t wlen,
                          std::uint8_t* rdata, std::size_t rlen) {
  if (addr7 > 0x7F || wlen > 0xFFFF || rlen == 0 || rlen > 0xFFFF) return Status::kInvalidArg;
  i2c_msg m[2] = {
      {addr7, 0, static_cast<std::uint16_t>(wlen), const_cast<std::uint8_t*>(wdata)},
      {addr7, I2C_M_RD, static_cast<std::uint16_t>(rlen), rdata},
  };
  return rdwr(m, 2);
}

// ---- libgpiod 1.6 -------------------------------------------------------------------------------

namespace {
constexpr const char* kConsumer = "bracelet";
}

GpiodGpio::~GpiodGpio() {
  for (Bound& b : lines_) {
    if (b.line) gpiod_line_release(b.line);
    b.line = nullptr;
  }
  if (chip_) gpiod_chip_close(chip_);
}

bool GpiodGpio::open_chip(const std::string& path, std::string& error) {
  gpiod_chip* c = gpiod_chip_open(path.c_str());
  if (!c) {
    error = os_error("cannot open gpiochip", path, errno);
    return false;
  }
  if (chip_) gpiod_chip_close(chip_);
  chip_ = c;
  chip_path_ = path;
  return true;
}

bool GpiodGpio::add_output(std::uint32_t line, unsigned offset, bool initial, std::string& error) {
  if (!chip_) {
    error = "gpio: no gpiochip open";
    return false;
  }
  if (line >= kMaxLines) {
    error = "gpio: line index " + std::to_string(line) + " out of range";
    return false;
  }
  gpiod_line* l = gpiod_chip_get_line(chip_, offset);
  if (!l || gpiod_line_request_output(l, kConsumer, initial ? 1 : 0) < 0) {
    error =
        os_error("cannot request output line " + std::to_string(offset) + " of", chip_path_, errno);
    return false;
  }
  lines_[line] = Bound{l, true, Edge::kRising};
  return true;
}

bool GpiodGpio::add_edge_input(std::uint32_t line, unsigned offset, Edge edge, std::string& error) {
  if (!chip_) {
    error = "gpio: no gpiochip open";
    return false;
  }
  if (line >= kMaxLines) {
    error = "gpio: line index " + std::to_string(line) + " out of range";
    return false;
  }
  gpiod_line* l = gpiod_chip_get_line(chip_, offset);
  int rc = -1;
  if (l) {
    rc = edge == Edge::kRising    ? gpiod_line_request_rising_edge_events(l, kConsumer)
         : edge == Edge::kFalling ? gpiod_line_request_falling_edge_events(l, kConsumer)
                                  : gpiod_line_request_both_edges_events(l, kConsumer);
  }
  if (rc < 0) {
    error = os_error("cannot request edge events on line " + std::to_string(offset) + " of",
                     chip_path_, errno);
    return false;
  }
  lines_[line] = Bound{l, false, edge};
  return true;
}

Status GpiodGpio::set(std::uint32_t line, bool level) {
  if (line >= kMaxLines) return Status::kInvalidArg;
  const Bound& b = lines_[line];
  if (!b.line) return Status::kNotOpen;
  if (!b.output) return Status::kInvalidArg;
  return gpiod_line_set_value(b.line, level ? 1 : 0) < 0 ? Status::kBusError : Status::kOk;
}

Status GpiodGpio::get(std::uint32_t line, bool& level) {
  if (line >= kMaxLines) return Status::kInvalidArg;
  const Bound& b = lines_[line];
  if (!b.line) return Status::kNotOpen;
  const int v = gpiod_line_get_value(b.line);
  if (v < 0) return Status::kBusError;
  level = v != 0;
  return Status::kOk;
}

Status GpiodGpio::wait_edge(std::uint32_t line, Edge edge, std::uint32_t timeout_us,
                            std::uint64_t& t_us) {
  if (line >= kMaxLines) return Status::kInvalidArg;
  const Bound& b = lines_[line];
  if (!b.line) return Status::kNotOpen;
  if (b.output || (b.edge != Edge::kBoth && edge != b.edge)) return Status::kInvalidArg;
  LinuxClock clock;
  const std::uint64_t deadline = clock.now_us() + timeout_us;
  for (;;) {
    const std::uint64_t now = clock.now_us();
    if (now >= deadline) return Status::kTimeout;
    const std::uint64_t left = deadline - now;
    timespec ts{static_cast<time_t>(left / 1000000u), static_cast<long>((left % 1000000u) * 1000u)};
    const int rc = gpiod_line_event_wait(b.line, &ts);
    if (rc < 0) return errno == EINTR ? Status::kTimeout : Status::kBusError;
    if (rc == 0) return Status::kTimeout;
    gpiod_line_event ev;
    if (gpiod_line_event_read(b.line, &ev) < 0) return Status::kBusError;
    const bool rising = ev.event_type == GPIOD_LINE_EVENT_RISING_EDGE;
    if (edge == Edge::kBoth || (edge == Edge::kRising) == rising) {
      t_us = static_cast<std::uint64_t>(ev.ts.tv_sec) * 1000000u +
             static_cast<std::uint64_t>(ev.ts.tv_nsec) / 1000u;
      return Status::kOk;
    }
  }
}

// ---- clock --------------------------------------------------------------------------------------

std::uint64_t LinuxClock::now_us() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1000000u +
         static_cast<std::uint64_t>(ts.tv_nsec) / 1000u;
}

void LinuxClock::sleep_us(std::uint32_t us) {
  timespec req{static_cast<time_t>(us / 1000000u), static_cast<long>((us % 1000000u) * 1000u)};
  while (clock_nanosleep(CLOCK_MONOTONIC, 0, &req, &req) == EINTR) {
  }
}

}  // namespace bracelet::hal::linux_backend
