// USB bridges on libusb-1.0, so a PC drives a sensor breakout directly (the paper's bench set-up):
//   - Cp2130Spi: Silicon Labs CP2130 USB-to-SPI bridge (AN792 "CP2130 Interface Specification"),
//   - Mcp2221I2c: Microchip MCP2221A USB-to-I2C bridge (HID reports, datasheet DS20005565 sec. 3).
// Both speak through a UsbTransport, so their command encoding is tested against a fake one;
// LibusbTransport is the real one.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "bracelet/hal/interfaces.hpp"

struct libusb_context;
struct libusb_device_handle;

namespace bracelet::hal::usb {

/// The USB transfers the bridges need. Return values follow libusb: >= 0 success (control: bytes
/// transferred), < 0 a libusb error code.
class UsbTransport {
 public:
  virtual ~UsbTransport() = default;
  virtual int control(std::uint8_t request_type, std::uint8_t request, std::uint16_t value,
                      std::uint16_t index, std::uint8_t* data, std::uint16_t len,
                      unsigned timeout_ms) = 0;
  virtual int bulk(std::uint8_t endpoint, std::uint8_t* data, int len, int& transferred,
                   unsigned timeout_ms) = 0;
  virtual int interrupt(std::uint8_t endpoint, std::uint8_t* data, int len, int& transferred,
                        unsigned timeout_ms) = 0;
};

/// libusb error code -> HAL status (timeout -> kTimeout, no device -> kNotOpen, else kBusError).
Status status_from_libusb(int rc);

/// A device opened by VID:PID with one interface claimed (the kernel driver detached if needed).
class LibusbTransport : public UsbTransport {
 public:
  /// nullptr with `error` naming the VID:PID when libusb cannot start, no such device is present,
  /// it cannot be opened (permissions) or the interface cannot be claimed.
  static std::unique_ptr<LibusbTransport> open(std::uint16_t vid, std::uint16_t pid, int interface,
                                               std::string& error);
  /// The same, choosing among the devices with this VID:PID the one whose serial number string
  /// (iSerialNumber) is `serial`; an empty `serial` takes the only one, and is an error (listing
  /// the serials found) when there are several.
  static std::unique_ptr<LibusbTransport> open(std::uint16_t vid, std::uint16_t pid,
                                               const std::string& serial, int interface,
                                               std::string& error);
  ~LibusbTransport() override;
  LibusbTransport(const LibusbTransport&) = delete;
  LibusbTransport& operator=(const LibusbTransport&) = delete;

  int control(std::uint8_t request_type, std::uint8_t request, std::uint16_t value,
              std::uint16_t index, std::uint8_t* data, std::uint16_t len,
              unsigned timeout_ms) override;
  int bulk(std::uint8_t endpoint, std::uint8_t* data, int len, int& transferred,
           unsigned timeout_ms) override;
  int interrupt(std::uint8_t endpoint, std::uint8_t* data, int len, int& transferred,
                unsigned timeout_ms) override;

 private:
  LibusbTransport() = default;
  libusb_context* ctx_ = nullptr;
  libusb_device_handle* handle_ = nullptr;
  int interface_ = -1;
};

/// CP2130 (AN792): vendor control requests Set_SPI_Word (0x31: channel, word) and
/// Set_GPIO_Chip_Select (0x25: channel, 0x02 = this one active, the others idle) when the chip
/// select or clock changes, then one WriteRead command (8-byte header 00 00 02 00 + length LE32,
/// then the bytes) on bulk OUT 0x01 and the same number of bytes back from bulk IN 0x82.
/// The CP2130 clocks are 12, 6, 3, 1.5 MHz, 750, 375, 187.5, 93.75 kHz: the nearest not above the
/// asked clock is used (20 MHz -> 12 MHz, 1 MHz -> 750 kHz).
class Cp2130Spi : public Spi {
 public:
  static constexpr std::uint16_t kVid = 0x10C4;
  static constexpr std::uint16_t kPid = 0x87A0;
  static constexpr int kInterface = 0;
  static constexpr std::uint8_t kEpOut = 0x01;
  static constexpr std::uint8_t kEpIn = 0x82;
  static constexpr std::uint8_t kReqSetGpioChipSelect = 0x25;
  static constexpr std::uint8_t kReqSetSpiWord = 0x31;
  static constexpr std::uint8_t kCmdWriteRead = 0x02;
  static constexpr std::size_t kMaxTransfer = 4096;
  static constexpr unsigned kTimeoutMs = 500;

  /// `spi_mode` 0..3 (CPOL = bit 1, CPHA = bit 0; the MPU-9250 takes mode 3 or 0) for every
  /// channel; set_mode() changes one.
  explicit Cp2130Spi(UsbTransport& t, std::uint8_t spi_mode = 3) : t_(t) {
    for (auto& m : mode_) m = static_cast<std::uint8_t>(spi_mode & 3u);
  }
  /// The SPI mode of channel `cs` (0..10), e.g. 0 for a DW1000 beside an MPU-9250 in mode 3.
  void set_mode(std::uint8_t cs, std::uint8_t spi_mode) {
    if (cs <= 10) mode_[cs] = static_cast<std::uint8_t>(spi_mode & 3u);
  }
  Status transfer(std::uint8_t cs, const std::uint8_t* tx, std::uint8_t* rx, std::size_t len,
                  std::uint32_t clock_hz) override;
  /// SPI word byte for a clock: bits 2:0 the clock code, bit 3 push-pull chip select, bit 4 CPOL,
  /// bit 5 CPHA.
  std::uint8_t spi_word(std::uint32_t clock_hz, std::uint8_t cs = 0) const;
  /// Clock code (0 = 12 MHz ... 7 = 93.75 kHz) of the fastest clock not above `clock_hz`.
  static std::uint8_t clock_code(std::uint32_t clock_hz);

 private:
  UsbTransport& t_;
  std::uint8_t mode_[11];
  int active_cs_ = -1;
  int word_[11] = {-1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1};
};

/// MCP2221A (datasheet sec. 3.1): 64-byte HID reports on interrupt OUT 0x03 / IN 0x83 of
/// interface 2. Write: 0x90 (or 0x94 without STOP before a repeated start) len_lo len_hi addr<<1
/// data...; then Status (0x10) to see whether the address was acknowledged (byte 20 bit 6 set =
/// NACK; the transfer is then cancelled). Read: 0x91 (0x93 with repeated start) len_lo len_hi
/// addr<<1|1, then Get I2C Data (0x40): byte 1 0x00 = ok, byte 3 the count, data from byte 4.
/// Transfers are limited to 60 bytes (one report), enough for every sensor register read.
class Mcp2221I2c : public I2c {
 public:
  static constexpr std::uint16_t kVid = 0x04D8;
  static constexpr std::uint16_t kPid = 0x00DD;
  static constexpr int kInterface = 2;
  static constexpr std::uint8_t kEpOut = 0x03;
  static constexpr std::uint8_t kEpIn = 0x83;
  static constexpr std::uint8_t kCmdStatus = 0x10;
  static constexpr std::uint8_t kCmdWrite = 0x90;
  static constexpr std::uint8_t kCmdWriteNoStop = 0x94;
  static constexpr std::uint8_t kCmdRead = 0x91;
  static constexpr std::uint8_t kCmdReadRepeatedStart = 0x93;
  static constexpr std::uint8_t kCmdGetData = 0x40;
  static constexpr std::size_t kReport = 64;
  static constexpr std::size_t kMaxData = 60;
  static constexpr unsigned kTimeoutMs = 500;

  explicit Mcp2221I2c(UsbTransport& t) : t_(t) {}
  /// Status/Set Parameters with "set speed": divider = 12 MHz / clock - 3 (400 kHz -> 27).
  Status set_speed(std::uint32_t clock_hz);
  Status write(std::uint8_t addr7, const std::uint8_t* data, std::size_t len) override;
  Status read(std::uint8_t addr7, std::uint8_t* data, std::size_t len) override;
  Status write_read(std::uint8_t addr7, const std::uint8_t* wdata, std::size_t wlen,
                    std::uint8_t* rdata, std::size_t rlen) override;

 private:
  Status command(std::uint8_t* report, std::uint8_t* response);
  Status write_cmd(std::uint8_t cmd, std::uint8_t addr7, const std::uint8_t* data, std::size_t len);
  Status read_cmd(std::uint8_t cmd, std::uint8_t addr7, std::uint8_t* data, std::size_t len);
  Status check_ack();
  UsbTransport& t_;
};

}  // namespace bracelet::hal::usb
