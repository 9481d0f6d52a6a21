// The example configurations (firmware/linux/examples) parse; --print-config's text
// (format_config) parses back to itself and writes every default; the new sections' errors name
// the key.
#include <gtest/gtest.h>

#include <dirent.h>

#include <algorithm>
#include <string>
#include <vector>

#include "bracelet/linux/config.hpp"

namespace {

using namespace bracelet::linux_node;

std::vector<std::string> examples() {
  const std::string dir = std::string(BRACELET_SOURCE_DIR) + "/firmware/linux/examples";
  std::vector<std::string> out;
  if (DIR* d = opendir(dir.c_str())) {
    while (dirent* e = readdir(d)) {
      const std::string n = e->d_name;
      if (n.size() > 5 && n.compare(n.size() - 5, 5, ".conf") == 0) out.push_back(dir + "/" + n);
    }
    closedir(d);
  }
  std::sort(out.begin(), out.end());
  return out;
}

TEST(ConfigExamples, EachParsesAndPrintsBackToItself) {
  const auto files = examples();
  ASSERT_GE(files.size(), 5u);
  for (const std::string& f : files) {
    SCOPED_TRACE(f);
    NodeConfig c;
    std::string err;
    ASSERT_TRUE(load_config(f, c, err)) << err;
    const std::string printed = format_config(c);
    NodeConfig back;
    ASSERT_TRUE(parse_config(printed, "printed", back, err)) << err << "\n" << printed;
    EXPECT_EQ(format_config(back), printed);
  }
}

std::string example(const char* name) {
  return std::string(BRACELET_SOURCE_DIR) + "/firmware/linux/examples/" + name;
}

TEST(ConfigExamples, WhatEachOneSets) {
  NodeConfig c;
  std::string err;
  ASSERT_TRUE(load_config(example("pc-cp2130-imu.conf"), c, err)) << err;
  EXPECT_EQ(c.bus.backend, BusBackend::kCp2130);
  EXPECT_EQ(c.bus.data_ready, DataReadyMode::kPoll);
  EXPECT_EQ(c.bus.poll_interval_us, 1000u);
  EXPECT_EQ(c.udp.host, "127.0.0.1");
  EXPECT_EQ(c.udp.port, 9750);
  ASSERT_TRUE(load_config(example("pc-mcp2221a-imu.conf"), c, err)) << err;
  EXPECT_EQ(c.bus.backend, BusBackend::kMcp2221a);
  EXPECT_EQ(c.bus.data_ready, DataReadyMode::kPoll);  // the default with a bridge
  EXPECT_EQ(c.bus.usb_serial, "0001234567");
  ASSERT_TRUE(load_config(example("rpi-arm-two-units.conf"), c, err)) << err;
  EXPECT_EQ(c.loop, NodeLoop::kArm);
  EXPECT_EQ(c.units, 2);
  EXPECT_EQ(c.calibration.unit_file[1], "/etc/bracelet/forearm.cal.json");
  EXPECT_EQ(c.bus.data_ready, DataReadyMode::kGpio);
  EXPECT_EQ(c.udp.format, UdpFormat::kJson);
  ASSERT_TRUE(load_config(example("rpi-one-unit-spi.conf"), c, err)) << err;
  EXPECT_EQ(c.units, 1);
  EXPECT_TRUE(c.unit[0].has_dw_reset);
  ASSERT_TRUE(load_config(example("rpi-imu-i2c.conf"), c, err)) << err;
  EXPECT_EQ(c.imu_bus, ImuBus::kI2c);
  EXPECT_EQ(c.calibration.file, "/etc/bracelet/imu.cal.json");
}

TEST(PrintConfig, WritesTheDefaults) {
  NodeConfig c;
  std::string err;
  ASSERT_TRUE(
      parse_config("[imu]\nbus = spi\nspi_device = /dev/spidev0.0\n[gpio]\nchip = c\n"
                   "imu_int = 5\n",
                   "min.conf", c, err))
      << err;
  const std::string p = format_config(c);
  for (const char* expect : {"[node]\nloop = imu\norient_filter = madgwick\n",
                             "[bus]\nbackend = spidev\ndata_ready = gpio\n", "spi_mode = 0\n",
                             "imu_int = 5\n", "segment = forearm\n", "upper_arm_length_m = 0.3\n",
                             "forearm_length_m = 0.25\n", "# file: not given (uncalibrated)\n",
                             "path = -\n", "# udp: not given (no live output)\n"}) {
    EXPECT_NE(p.find(expect), std::string::npos) << expect << "\n" << p;
  }
  ASSERT_TRUE(parse_config("[node]\nloop = imu\n[bus]\nbackend = mcp2221a\n[imu]\nbus = i2c\n",
                           "usb.conf", c, err))
      << err;
  const std::string u = format_config(c);
  for (const char* expect :
       {"usb_vid = 0x04d8\n", "usb_pid = 0x00dd\n", "i2c_clock_hz = 400000\n",
        "data_ready = poll\n", "poll_interval_us = 1000\n", "i2c_address = 0x68\n"}) {
    EXPECT_NE(u.find(expect), std::string::npos) << expect << "\n" << u;
  }
  EXPECT_EQ(u.find("i2c_device"), std::string::npos) << u;  // the bridge replaces the node
}

TEST(ConfigNewSections, ErrorsNameTheKey) {
  const std::string imu_spi =
      "[imu]\nbus = spi\nspi_device = /dev/spidev0.0\n[gpio]\nchip = c\n"
      "imu_int = 5\n";
  auto error_of = [](const std::string& text) {
    NodeConfig c;
    std::string err;
    EXPECT_FALSE(parse_config(text, "n.conf", c, err)) << text;
    return err;
  };
  EXPECT_EQ(error_of("[bus]\nbackend = ftdi\n"),
            "n.conf:2: bus.backend: 'ftdi' is not spidev, cp2130 or mcp2221a");
  EXPECT_EQ(error_of("[bus]\nusb_vid = 0x1ffff\n"),
            "n.conf:2: bus.usb_vid: '0x1ffff' is not a 16-bit USB id 0x0001-0xffff");
  EXPECT_EQ(error_of("[bus]\npoll_interval_us = 50\n"),
            "n.conf:2: bus.poll_interval_us: '50' is not an interval 100..10000 us");
  EXPECT_EQ(error_of("[bus]\ndata_ready = irq\n"),
            "n.conf:2: bus.data_ready: 'irq' is not gpio or poll");
  EXPECT_EQ(error_of("[calibration]\nfiles = a.json\n"),
            "n.conf:2: calibration.files: unknown key");
  EXPECT_EQ(error_of("[output]\nudp = 127.0.0.1\n"),
            "n.conf:2: output.udp: '127.0.0.1' is not HOST:PORT (a host name or address and a "
            "port 1..65535)");
  EXPECT_EQ(error_of("[output]\nudp = host:70000\n"),
            "n.conf:2: output.udp: 'host:70000' is not HOST:PORT (a host name or address and a "
            "port 1..65535)");
  EXPECT_EQ(error_of(imu_spi + "[bus]\nusb_serial = 12\n"),
            "n.conf: bus.usb_serial: needs bus.backend cp2130 or mcp2221a");
  EXPECT_EQ(error_of("[imu]\nbus = spi\n[gpio]\nchip = c\nimu_int = 5\n[bus]\nbackend = cp2130\n"),
            "n.conf: gpio.imu_int: not used with bus.backend = cp2130, bus.data_ready = poll");
  EXPECT_EQ(error_of("[bus]\nbackend = cp2130\n[imu]\nbus = spi\nspi_device = /dev/spidev0.0\n"),
            "n.conf: imu.spi_device: not used with bus.backend = cp2130, bus.data_ready = poll");
  EXPECT_EQ(
      error_of("[bus]\nbackend = mcp2221a\n[imu]\nbus = spi\n"),
      "n.conf: bus.backend = mcp2221a: an I2C bridge carries the IMU loop with imu.bus = i2c");
  EXPECT_EQ(error_of(imu_spi + "[bus]\npoll_interval_us = 500\n"),
            "n.conf: bus.poll_interval_us: needs bus.data_ready = poll");
  EXPECT_EQ(error_of(imu_spi + "[calibration]\nupper_arm = a.json\n"),
            "n.conf: calibration.upper_arm/forearm: node.loop = imu takes calibration.file");
  EXPECT_EQ(error_of(imu_spi + "[output]\nudp = h:1\nudp_format = binary\n"),
            "n.conf: output.udp_format: binary is the arm loop's NodeRecord; the IMU loop sends "
            "json");
  EXPECT_EQ(error_of(imu_spi + "[output]\nudp_format = json\n"),
            "n.conf: output.udp_format: needs output.udp");
  // Polled data-ready needs no gpiochip and no INT line.
  NodeConfig c;
  std::string err;
  EXPECT_TRUE(parse_config("[bus]\ndata_ready = poll\n[imu]\nbus = spi\nspi_device = /dev/x\n",
                           "p.conf", c, err))
      << err;
}

}  // namespace
