#include "hardware.hpp"

namespace bracelet::linux_node {

namespace {

bool open_usb(const NodeConfig& cfg, Backends& b, std::string& key, std::string& error) {
#ifdef BRACELET_HAVE_USB
  namespace usb = hal::usb;
  const bool cp = cfg.bus.backend == BusBackend::kCp2130;
  const std::uint16_t vid =
      cfg.bus.usb_vid ? cfg.bus.usb_vid : (cp ? usb::Cp2130Spi::kVid : usb::Mcp2221I2c::kVid);
  const std::uint16_t pid =
      cfg.bus.usb_pid ? cfg.bus.usb_pid : (cp ? usb::Cp2130Spi::kPid : usb::Mcp2221I2c::kPid);
  b.usb = usb::LibusbTransport::open(vid, pid, cfg.bus.usb_serial,
                                     cp ? usb::Cp2130Spi::kInterface : usb::Mcp2221I2c::kInterface,
                                     error);
  if (!b.usb) {
    key = "bus.backend";
    return false;
  }
  if (cp) {
    b.cp2130 = std::make_unique<usb::Cp2130Spi>(*b.usb, 0);
    if (cfg.loop == NodeLoop::kArm) {
      for (int u = 0; u < cfg.units; ++u) {
        b.cp2130->set_mode(kArmMpuCs[u], cfg.unit[u].mpu_spi_mode);
        b.cp2130->set_mode(kArmDwCs[u], 0);
      }
    } else {
      b.cp2130->set_mode(kImuCs, cfg.imu_spi_mode);
    }
    b.spi = b.cp2130.get();
  } else {
    b.mcp2221a = std::make_unique<usb::Mcp2221I2c>(*b.usb);
    const hal::Status st = b.mcp2221a->set_speed(cfg.bus.i2c_clock_hz);
    if (st != hal::Status::kOk) {
      key = "bus.i2c_clock_hz";
      error = std::string("the MCP2221A did not take the I2C clock (") + hal::to_string(st) + ")";
      return false;
    }
    b.i2c = b.mcp2221a.get();
  }
  return true;
#else
  (void)cfg;
  (void)b;
  key = "bus.backend";
  error = "this build has no USB bridges (libusb-1.0 was not found when it was built)";
  return false;
#endif
}

}  // namespace

bool open_backends(const NodeConfig& cfg, Backends& b, std::string& key, std::string& error) {
  const bool arm = cfg.loop == NodeLoop::kArm;
  const bool lines = cfg.bus.data_ready == DataReadyMode::kGpio;
  if (cfg.bus.backend != BusBackend::kSpidev) {
    if (!open_usb(cfg, b, key, error)) return false;
  } else if (arm) {
    for (int u = 0; u < cfg.units; ++u) {
      const UnitConfig& uc = cfg.unit[u];
      const std::string sec = u == 0 ? "upper_arm." : "forearm.";
      if (!b.spidev.open(kArmMpuCs[u], uc.mpu_spi_device, uc.mpu_spi_mode, error)) {
        key = sec + "mpu_spi_device";
        return false;
      }
      if (!b.spidev.open(kArmDwCs[u], uc.dw_spi_device, 0, error)) {
        key = sec + "dw_spi_device";
        return false;
      }
    }
    b.spi = &b.spidev;
  } else if (cfg.imu_bus == ImuBus::kSpi) {
    if (!b.spidev.open(kImuCs, cfg.imu_spi_device, cfg.imu_spi_mode, error)) {
      key = "imu.spi_device";
      return false;
    }
    b.spi = &b.spidev;
  } else {
    if (!b.i2cdev.open(cfg.imu_i2c_device, error)) {
      key = "imu.i2c_device";
      return false;
    }
    b.i2c = &b.i2cdev;
  }
  if (cfg.gpio_chip.empty()) return true;
  if (!b.gpiod.open_chip(cfg.gpio_chip, error)) {
    key = "gpio.chip";
    return false;
  }
  b.gpio = &b.gpiod;
  if (arm) {
    for (int u = 0; u < cfg.units; ++u) {
      const UnitConfig& uc = cfg.unit[u];
      const std::string sec = u == 0 ? "upper_arm." : "forearm.";
      if (lines &&
          !b.gpiod.add_edge_input(kArmMpuInt[u], uc.mpu_int_offset, hal::Edge::kRising, error)) {
        key = sec + "mpu_int";
        return false;
      }
      if (lines &&
          !b.gpiod.add_edge_input(kArmDwIrq[u], uc.dw_irq_offset, hal::Edge::kRising, error)) {
        key = sec + "dw_irq";
        return false;
      }
      if (uc.has_dw_reset && !b.gpiod.add_output(kArmDwReset[u], uc.dw_reset_offset, true, error)) {
        key = sec + "dw_reset";
        return false;
      }
    }
    return true;
  }
  if (lines &&
      !b.gpiod.add_edge_input(kImuIntLine, cfg.imu_int_offset, hal::Edge::kRising, error)) {
    key = "gpio.imu_int";
    return false;
  }
  if (cfg.has_uwb_reset && !b.gpiod.add_output(kUwbResetLine, cfg.uwb_reset_offset, true, error)) {
    key = "gpio.uwb_reset";
    return false;
  }
  return true;
}

}  // namespace bracelet::linux_node
