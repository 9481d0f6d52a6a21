// Virtual USB bridges: a hal::usb::UsbTransport that speaks a bridge's USB protocol (as the real
// chip does on the other end of libusb) in front of a host-sim bus, so hal/usb's Cp2130Spi and
// Mcp2221I2c run end to end against the device models, with the node loop on top.
//
//   Cp2130Model (AN792): vendor control requests Set_SPI_Word (0x31: channel, word) and
//     Set_GPIO_Chip_Select (0x25: channel, 0x02), bulk OUT 0x01 commands with the 8-byte header
//     (WriteRead 0x02: the bytes follow; the transfer runs on the hal::Spi behind it, chip select
//     = the active channel, clock = 12 MHz >> the word's clock code) and bulk IN 0x82 returning
//     the bytes read, in as many reads as the host makes.
//   Mcp2221Model (DS20005565 sec. 3.1): 64-byte reports on interrupt OUT 0x03 / IN 0x83: Status /
//     Set Parameters 0x10 (cancel, I2C speed divider; byte 20 bit 6 the last address NACK), I2C
//     write 0x90, write without stop 0x94, read 0x91, read with repeated start 0x93 and Get I2C
//     Data 0x40, on the hal::I2c behind it. A write without stop is held and run with the read
//     that follows as one write_read (so its NACK shows in that read's Get I2C Data, byte 1 0x41).
//
// Anything the chip would not accept (an unknown request, endpoint or command, a WriteRead with
// no chip select chosen or whose length disagrees with its header, a read of data never asked
// for) throws ModelError naming it: the model is loud rather than plausible. Counters say how
// many USB transfers the host made.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <vector>

#include "bracelet/hal/interfaces.hpp"
#include "bracelet/hal/usb/usb_bridges.hpp"
#include "devices/mpu9250_model.hpp"

namespace bracelet::hostsim::devices {

struct UsbCounters {
  std::uint64_t control = 0, bulk_out = 0, bulk_in = 0, interrupt_out = 0, interrupt_in = 0;
  std::uint64_t total() const {
    return control + bulk_out + bulk_in + interrupt_out + interrupt_in;
  }
};

class Cp2130Model : public hal::usb::UsbTransport {
 public:
  explicit Cp2130Model(hal::Spi& bus) : bus_(bus) {}
  int control(std::uint8_t request_type, std::uint8_t request, std::uint16_t value,
              std::uint16_t index, std::uint8_t* data, std::uint16_t len,
              unsigned timeout_ms) override;
  int bulk(std::uint8_t endpoint, std::uint8_t* data, int len, int& transferred,
           unsigned timeout_ms) override;
  int interrupt(std::uint8_t endpoint, std::uint8_t* data, int len, int& transferred,
                unsigned timeout_ms) override;

  const UsbCounters& counters() const { return counters_; }
  /// The SPI mode (CPOL << 1 | CPHA) last set for channel `cs` (-1: never).
  int mode(std::uint8_t cs) const { return cs <= 10 ? mode_[cs] : -1; }

 private:
  hal::Spi& bus_;
  int active_ = -1;
  int word_[11] = {-1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1};
  int mode_[11] = {-1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1};
  std::deque<std::uint8_t> in_;
  UsbCounters counters_;
};

class Mcp2221Model : public hal::usb::UsbTransport {
 public:
  explicit Mcp2221Model(hal::I2c& bus) : bus_(bus) {}
  int control(std::uint8_t request_type, std::uint8_t request, std::uint16_t value,
              std::uint16_t index, std::uint8_t* data, std::uint16_t len,
              unsigned timeout_ms) override;
  int bulk(std::uint8_t endpoint, std::uint8_t* data, int len, int& transferred,
           unsigned timeout_ms) override;
  int interrupt(std::uint8_t endpoint, std::uint8_t* data, int len, int& transferred,
                unsigned timeout_ms) override;

  const UsbCounters& counters() const { return counters_; }
  /// The I2C clock the host set [Hz] (0: never set).
  std::uint32_t speed_hz() const { return speed_hz_; }

 private:
  void respond(const std::uint8_t* report);
  hal::I2c& bus_;
  std::vector<std::uint8_t> pending_write_;  ///< a write without stop, waiting for its read
  int pending_addr_ = -1;
  std::vector<std::uint8_t> read_data_;
  bool read_ok_ = false;
  bool last_nack_ = false;
  std::uint32_t speed_hz_ = 0;
  std::deque<std::vector<std::uint8_t>> responses_;
  UsbCounters counters_;
};

}  // namespace bracelet::hostsim::devices
