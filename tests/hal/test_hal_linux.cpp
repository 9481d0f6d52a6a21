// Linux backends without hardware: absent devices give errors naming the path; the clock is
// monotonic and sleeps.
#include <gtest/gtest.h>

#include <string>

#include "bracelet/hal/linux/linux_hal.hpp"

namespace {

using namespace bracelet::hal;
using namespace bracelet::hal::linux_backend;

TEST(LinuxHal, AbsentSpidevNamesThePath) {
  SpidevSpi spi;
  std::string err;
  EXPECT_FALSE(spi.open(0, "/dev/spidev-absent9.9", 3, err));
  EXPECT_NE(err.find("/dev/spidev-absent9.9"), std::string::npos) << err;
  EXPECT_NE(err.find("No such file or directory"), std::string::npos) << err;
  std::uint8_t b[2] = {0x75 | 0x80, 0};
  EXPECT_EQ(spi.transfer(0, b, b, 2, 1000000), Status::kNotOpen);
  EXPECT_EQ(spi.transfer(7, b, b, 2, 1000000), Status::kInvalidArg);
}

TEST(LinuxHal, FileThatIsNotASpidevIsRejected) {
  SpidevSpi spi;
  std::string err;
  EXPECT_FALSE(spi.open(0, "/dev/null", 0, err));
  EXPECT_NE(err.find("not a spidev device"), std::string::npos) << err;
  EXPECT_NE(err.find("/dev/null"), std::string::npos) << err;
}

TEST(LinuxHal, AbsentI2cDevNamesThePath) {
  I2cDev i2c;
  std::string err;
  EXPECT_FALSE(i2c.open("/dev/i2c-absent", err));
  EXPECT_NE(err.find("/dev/i2c-absent"), std::string::npos) << err;
  EXPECT_FALSE(i2c.open("/dev/null", err));
  EXPECT_NE(err.find("not an i2c-dev adapter"), std::string::npos) << err;
  std::uint8_t r = 0x75, v = 0;
  EXPECT_EQ(i2c.write_read(0x68, &r, 1, &v, 1), Status::kNotOpen);
}

TEST(LinuxHal, ErrnoMapping) {
  EXPECT_EQ(status_from_errno(ENXIO), Status::kNack);
  EXPECT_EQ(status_from_errno(EREMOTEIO), Status::kNack);
  EXPECT_EQ(status_from_errno(ETIMEDOUT), Status::kTimeout);
  EXPECT_EQ(status_from_errno(EBUSY), Status::kBusError);
}

TEST(LinuxHal, AbsentGpiochipNamesThePath) {
  GpiodGpio gpio;
  std::string err;
  EXPECT_FALSE(gpio.open_chip("/dev/gpiochip-absent", err));
  EXPECT_NE(err.find("/dev/gpiochip-absent"), std::string::npos) << err;
  EXPECT_FALSE(gpio.add_edge_input(0, 5, Edge::kRising, err));
  EXPECT_NE(err.find("no gpiochip open"), std::string::npos) << err;
  std::uint64_t t = 0;
  EXPECT_EQ(gpio.wait_edge(0, Edge::kRising, 1000, t), Status::kNotOpen);
  EXPECT_EQ(gpio.set(9, true), Status::kInvalidArg);
}

TEST(LinuxHal, ClockIsMonotonicAndSleeps) {
  LinuxClock c;
  const std::uint64_t t0 = c.now_us();
  c.sleep_us(2000);
  const std::uint64_t t1 = c.now_us();
  EXPECT_GE(t1 - t0, 2000u);
  EXPECT_LT(t1 - t0, 2000000u);
}

}  // namespace
