// The `bracelet` program's backends for a configuration: the buses (spidev and i2c-dev nodes, or
// a CP2130 / MCP2221A USB bridge chosen by VID:PID and serial), the GPIO lines (libgpiod) and the
// clock, opened. The drivers are made on top (through the recording wrappers when recording),
// and with bus.data_ready = poll the loop's Gpio is an app::PolledDataReady over them.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "bracelet/hal/interfaces.hpp"
#include "bracelet/hal/linux/linux_hal.hpp"
#include "bracelet/linux/config.hpp"

#ifdef BRACELET_HAVE_USB
#include "bracelet/hal/usb/usb_bridges.hpp"
#endif

namespace bracelet::linux_node {

// The HAL wiring of the program (README.md, "Wiring").
inline constexpr std::uint8_t kImuCs = 0;
inline constexpr std::uint32_t kImuIntLine = 0;
inline constexpr std::uint32_t kUwbResetLine = 1;
inline constexpr std::uint8_t kArmMpuCs[2] = {0, 1};
inline constexpr std::uint8_t kArmDwCs[2] = {2, 3};
inline constexpr std::uint32_t kArmMpuInt[2] = {0, 1};
inline constexpr std::uint32_t kArmDwIrq[2] = {2, 3};
inline constexpr std::uint32_t kArmDwReset[2] = {4, 5};

struct Backends {
  hal::linux_backend::LinuxClock clock;
  hal::linux_backend::SpidevSpi spidev;
  hal::linux_backend::I2cDev i2cdev;
  hal::linux_backend::GpiodGpio gpiod;
#ifdef BRACELET_HAVE_USB
  std::unique_ptr<hal::usb::LibusbTransport> usb;
  std::unique_ptr<hal::usb::Cp2130Spi> cp2130;
  std::unique_ptr<hal::usb::Mcp2221I2c> mcp2221a;
#endif
  hal::Spi* spi = nullptr;    ///< the SPI the devices are on (nullptr: none)
  hal::I2c* i2c = nullptr;    ///< the I2C the MPU-9250 is on (nullptr: none)
  hal::Gpio* gpio = nullptr;  ///< the gpiochip's lines (nullptr: no gpiochip opened)
};

/// Opens what `cfg` (loop imu or arm) needs. False with `key` the configuration key at fault and
/// `error` the reason (the OS's or libusb's).
bool open_backends(const NodeConfig& cfg, Backends& b, std::string& key, std::string& error);

}  // namespace bracelet::linux_node
