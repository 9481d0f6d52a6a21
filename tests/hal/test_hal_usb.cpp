// USB bridges: command encoding against a fake transport; opening by VID:PID without a device.
#include <gtest/gtest.h>

#include <deque>
#include <string>
#include <vector>

#include "bracelet/hal/usb/usb_bridges.hpp"

namespace {

using namespace bracelet::hal;
using namespace bracelet::hal::usb;
using Bytes = std::vector<std::uint8_t>;

// Records every transfer; IN transfers are answered from a queue of scripted responses.
struct FakeTransport : UsbTransport {
  struct Call {
    std::string kind;
    std::uint8_t a = 0, b = 0;  // control: request type, request; bulk/interrupt: endpoint
    Bytes data;
  };
  std::vector<Call> calls;
  std::deque<Bytes> responses;
  int fail_with = 0;

  int control(std::uint8_t rt, std::uint8_t req, std::uint16_t, std::uint16_t, std::uint8_t* d,
              std::uint16_t len, unsigned) override {
    calls.push_back({"control", rt, req, Bytes(d, d + len)});
    return fail_with ? fail_with : len;
  }
  int xfer(const char* kind, std::uint8_t ep, std::uint8_t* d, int len, int& done) {
    if (fail_with) return fail_with;
    if (ep & 0x80) {
      Bytes r = responses.empty() ? Bytes{} : responses.front();
      if (!responses.empty()) responses.pop_front();
      const int n = std::min<int>(len, static_cast<int>(r.size()));
      std::copy(r.begin(), r.begin() + n, d);
      done = n;
      calls.push_back({kind, ep, 0, r});
    } else {
      calls.push_back({kind, ep, 0, Bytes(d, d + len)});
      done = len;
    }
    return 0;
  }
  int bulk(std::uint8_t ep, std::uint8_t* d, int len, int& done, unsigned) override {
    return xfer("bulk", ep, d, len, done);
  }
  int interrupt(std::uint8_t ep, std::uint8_t* d, int len, int& done, unsigned) override {
    return xfer("interrupt", ep, d, len, done);
  }
};

TEST(Cp2130, ClockCodes) {
  EXPECT_EQ(Cp2130Spi::clock_code(20000000), 0);  // 12 MHz
  EXPECT_EQ(Cp2130Spi::clock_code(12000000), 0);
  EXPECT_EQ(Cp2130Spi::clock_code(6000000), 1);
  EXPECT_EQ(Cp2130Spi::clock_code(1000000), 4);  // 750 kHz
  EXPECT_EQ(Cp2130Spi::clock_code(1000), 7);     // slowest, 93.75 kHz
}

TEST(Cp2130, WriteReadEncoding) {
  FakeTransport t;
  Cp2130Spi spi(t, 3);
  t.responses.push_back({0x00, 0x71});
  std::uint8_t tx[2] = {0xF5, 0x00}, rx[2] = {};
  ASSERT_EQ(spi.transfer(1, tx, rx, 2, 1000000), Status::kOk);
  ASSERT_EQ(t.calls.size(), 4u);
  EXPECT_EQ(t.calls[0].kind, "control");
  EXPECT_EQ(t.calls[0].a, 0x40);
  EXPECT_EQ(t.calls[0].b, 0x31);                    // Set_SPI_Word
  EXPECT_EQ(t.calls[0].data, (Bytes{0x01, 0x3C}));  // CPHA|CPOL|push-pull|750 kHz
  EXPECT_EQ(t.calls[1].b, 0x25);                    // Set_GPIO_Chip_Select
  EXPECT_EQ(t.calls[1].data, (Bytes{0x01, 0x02}));
  EXPECT_EQ(t.calls[2].kind, "bulk");
  EXPECT_EQ(t.calls[2].a, 0x01);
  EXPECT_EQ(t.calls[2].data, (Bytes{0x00, 0x00, 0x02, 0x00, 0x02, 0x00, 0x00, 0x00, 0xF5, 0x00}));
  EXPECT_EQ(t.calls[3].a, 0x82);
  EXPECT_EQ(rx[1], 0x71);
  // Same chip select, faster clock: only the SPI word changes.
  t.calls.clear();
  t.responses.push_back(Bytes(24, 0xAB));
  std::uint8_t big[24] = {0xBA};
  ASSERT_EQ(spi.transfer(1, big, big, 24, 20000000), Status::kOk);
  ASSERT_EQ(t.calls.size(), 3u);
  EXPECT_EQ(t.calls[0].data, (Bytes{0x01, 0x38}));  // 12 MHz
  EXPECT_EQ(t.calls[1].data.size(), 32u);
  EXPECT_EQ(t.calls[1].data[4], 24);
  EXPECT_EQ(big[23], 0xAB);
  // Nothing changes: the transfer alone.
  t.calls.clear();
  t.responses.push_back(Bytes(24, 0));
  ASSERT_EQ(spi.transfer(1, big, big, 24, 20000000), Status::kOk);
  EXPECT_EQ(t.calls.size(), 2u);
}

TEST(Cp2130, UsbErrorsBecomeStatuses) {
  FakeTransport t;
  Cp2130Spi spi(t);
  std::uint8_t b[2] = {};
  t.fail_with = -7;  // LIBUSB_ERROR_TIMEOUT
  EXPECT_EQ(spi.transfer(0, b, b, 2, 1000000), Status::kTimeout);
  t.fail_with = -4;  // LIBUSB_ERROR_NO_DEVICE
  EXPECT_EQ(spi.transfer(0, b, b, 2, 1000000), Status::kNotOpen);
  t.fail_with = 0;
  t.responses.push_back({0x00});  // short read, then nothing
  EXPECT_EQ(spi.transfer(0, b, b, 2, 1000000), Status::kBusError);
  EXPECT_EQ(spi.transfer(0, b, b, 0, 1000000), Status::kInvalidArg);
}

Bytes report(std::initializer_list<std::uint8_t> head) {
  Bytes r(64, 0);
  std::copy(head.begin(), head.end(), r.begin());
  return r;
}

TEST(Mcp2221, WriteReadEncoding) {
  FakeTransport t;
  Mcp2221I2c i2c(t);
  t.responses.push_back(report({0x94, 0x00}));                       // write no stop accepted
  t.responses.push_back(report({0x10, 0x00}));                       // status: ACK
  t.responses.push_back(report({0x93, 0x00}));                       // read repeated start accepted
  t.responses.push_back(report({0x40, 0x00, 0x00, 2, 0x12, 0x34}));  // the data
  const std::uint8_t reg = 0x3B;
  std::uint8_t out[2] = {};
  ASSERT_EQ(i2c.write_read(0x68, &reg, 1, out, 2), Status::kOk);
  EXPECT_EQ(out[0], 0x12);
  EXPECT_EQ(out[1], 0x34);
  std::vector<Bytes> sent;
  for (const auto& c : t.calls) {
    if (c.a == Mcp2221I2c::kEpOut) sent.push_back(c.data);
  }
  ASSERT_EQ(sent.size(), 4u);
  for (const Bytes& s : sent) EXPECT_EQ(s.size(), 64u);
  EXPECT_EQ(Bytes(sent[0].begin(), sent[0].begin() + 5), (Bytes{0x94, 1, 0, 0xD0, 0x3B}));
  EXPECT_EQ(sent[1][0], 0x10);
  EXPECT_EQ(Bytes(sent[2].begin(), sent[2].begin() + 4), (Bytes{0x93, 2, 0, 0xD1}));
  EXPECT_EQ(sent[3][0], 0x40);
}

TEST(Mcp2221, NackIsReportedAndTheTransferCancelled) {
  FakeTransport t;
  Mcp2221I2c i2c(t);
  Bytes st = report({0x10, 0x00});
  st[20] = 0x40;  // address not acknowledged
  t.responses.push_back(report({0x90, 0x00}));
  t.responses.push_back(st);
  t.responses.push_back(report({0x10, 0x00}));  // cancel answered
  const std::uint8_t d[2] = {0x6B, 0x80};
  EXPECT_EQ(i2c.write(0x69, d, 2), Status::kNack);
  const auto& cancel = t.calls[t.calls.size() - 2];
  EXPECT_EQ(cancel.data[0], 0x10);
  EXPECT_EQ(cancel.data[2], 0x10);
  // A failed read.
  t.responses.push_back(report({0x91, 0x00}));
  t.responses.push_back(report({0x40, 0x41, 0x00, 127}));
  std::uint8_t r[1];
  EXPECT_EQ(i2c.read(0x69, r, 1), Status::kNack);
}

TEST(Mcp2221, SpeedDivider) {
  FakeTransport t;
  Mcp2221I2c i2c(t);
  t.responses.push_back(report({0x10, 0x00, 0x00, 0x20}));
  ASSERT_EQ(i2c.set_speed(400000), Status::kOk);
  EXPECT_EQ(t.calls[0].data[3], 0x20);
  EXPECT_EQ(t.calls[0].data[4], 27);  // 12 MHz / 400 kHz - 3
  EXPECT_EQ(i2c.set_speed(1000000), Status::kInvalidArg);
}

TEST(LibusbTransport, NoDeviceGivesClearError) {
  std::string err;
  auto t = LibusbTransport::open(Cp2130Spi::kVid, Cp2130Spi::kPid, Cp2130Spi::kInterface, err);
  if (t) GTEST_SKIP() << "a CP2130 is attached to this machine";
  EXPECT_NE(err.find("USB device 10c4:87a0"), std::string::npos) << err;
  auto m = LibusbTransport::open(Mcp2221I2c::kVid, Mcp2221I2c::kPid, Mcp2221I2c::kInterface, err);
  if (m) GTEST_SKIP() << "an MCP2221A is attached to this machine";
  EXPECT_NE(err.find("USB device 04d8:00dd"), std::string::npos) << err;
  // By serial number: the one asked for is named.
  auto s = LibusbTransport::open(Cp2130Spi::kVid, Cp2130Spi::kPid, "0042XYZ", Cp2130Spi::kInterface,
                                 err);
  EXPECT_FALSE(s);
  EXPECT_NE(err.find("USB device 10c4:87a0 with serial 0042XYZ not found"), std::string::npos)
      << err;
}

}  // namespace
