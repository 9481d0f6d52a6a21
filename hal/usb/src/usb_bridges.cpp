#include "bracelet/hal/usb/usb_bridges.hpp"

#include <libusb.h>

#include <cstdio>
#include <cstring>
#include <vector>

namespace bracelet::hal::usb {

namespace {

std::string vid_pid(std::uint16_t vid, std::uint16_t pid) {
  char b[16];
  std::snprintf(b, sizeof b, "%04x:%04x", static_cast<unsigned>(vid), static_cast<unsigned>(pid));
  return b;
}

constexpr std::uint8_t kVendorOut = 0x40;  // host to device, vendor, device recipient

}  // namespace

Status status_from_libusb(int rc) {
  if (rc >= 0) return Status::kOk;
  switch (rc) {
    case LIBUSB_ERROR_TIMEOUT:
      return Status::kTimeout;
    case LIBUSB_ERROR_NO_DEVICE:
    case LIBUSB_ERROR_NOT_FOUND:
      return Status::kNotOpen;
    case LIBUSB_ERROR_INVALID_PARAM:
      return Status::kInvalidArg;
    default:
      return Status::kBusError;
  }
}

// ---- libusb -------------------------------------------------------------------------------------

std::unique_ptr<LibusbTransport> LibusbTransport::open(std::uint16_t vid, std::uint16_t pid,
                                                       int interface, std::string& error) {
  return open(vid, pid, std::string(), interface, error);
}

std::unique_ptr<LibusbTransport> LibusbTransport::open(std::uint16_t vid, std::uint16_t pid,
                                                       const std::string& serial, int interface,
                                                       std::string& error) {
  std::unique_ptr<LibusbTransport> t(new LibusbTransport());
  const std::string id = vid_pid(vid, pid);
  int rc = libusb_init(&t->ctx_);
  if (rc < 0) {
    t->ctx_ = nullptr;
    error = "USB device " + id + ": libusb cannot start (" + libusb_strerror(rc) + ")";
    return nullptr;
  }
  // Every device with the VID:PID, opened to read its serial number (those that cannot be
  // opened are listed as such).
  libusb_device** list = nullptr;
  const ssize_t n = libusb_get_device_list(t->ctx_, &list);
  std::string serials;
  int matches = 0;
  for (ssize_t i = 0; i < n; ++i) {
    libusb_device_descriptor d{};
    if (libusb_get_device_descriptor(list[i], &d) != 0 || d.idVendor != vid || d.idProduct != pid) {
      continue;
    }
    libusb_device_handle* h = nullptr;
    if (libusb_open(list[i], &h) != 0) {
      serials += std::string(serials.empty() ? "" : ", ") + "(one that cannot be opened)";
      continue;
    }
    unsigned char sn[128] = {};
    const int len =
        d.iSerialNumber ? libusb_get_string_descriptor_ascii(h, d.iSerialNumber, sn, sizeof sn) : 0;
    const std::string s =
        len > 0 ? std::string(reinterpret_cast<char*>(sn), static_cast<std::size_t>(len))
                : std::string();
    serials += std::string(serials.empty() ? "" : ", ") + (s.empty() ? "(no serial)" : s);
    ++matches;
    if ((serial.empty() || s == serial) && !t->handle_) {
      t->handle_ = h;
    } else {
      libusb_close(h);
    }
  }
  if (list) libusb_free_device_list(list, 1);
  if (!t->handle_) {
    error = "USB device " + id +
            (serial.empty() ? std::string(" not found") : " with serial " + serial + " not found") +
            (serials.empty() ? " (not plugged in, or no permission to open it)"
                             : " (found: " + serials + ")");
    return nullptr;
  }
  if (serial.empty() && matches > 1) {
    error = "USB device " + id + ": " + std::to_string(matches) +
            " are plugged in, say which by its serial (" + serials + ")";
    return nullptr;
  }
  libusb_set_auto_detach_kernel_driver(t->handle_, 1);
  rc = libusb_claim_interface(t->handle_, interface);
  if (rc < 0) {
    error = "USB device " + id + ": cannot claim interface " + std::to_string(interface) + " (" +
            libusb_strerror(rc) + ")";
    return nullptr;
  }
  t->interface_ = interface;
  return t;
}

LibusbTransport::~LibusbTransport() {
  if (handle_) {
    if (interface_ >= 0) libusb_release_interface(handle_, interface_);
    libusb_close(handle_);
  }
  if (ctx_) libusb_exit(ctx_);
}

int LibusbTransport::control(std::uint8_t request_type, std::uint8_t request, std::uint16_t value,
                             std::uint16_t index, std::uint8_t* data, std::uint16_t len,
                             unsigned timeout_ms) {
  return libusb_control_transfer(handle_, request_type, request, value, index, data, len,
                                 timeout_ms);
}

int LibusbTransport::bulk(std::uint8_t endpoint, std::uint8_t* data, int len, int& transferred,
                          unsigned timeout_ms) {
  return libusb_bulk_transfer(handle_, endpoint, data, len, &transferred, timeout_ms);
}

int LibusbTransport::interrupt(std::uint8_t endpoint, std::uint8_t* data, int len, int& transferred,
                               unsigned timeout_ms) {
  return libusb_interrupt_transfer(handle_, endpoint, data, len, &transferred, timeout_ms);
}

// ---- CP2130 -------------------------------------------------------------------------------------

std::uint8_t Cp2130Spi::clock_code(std::uint32_t clock_hz) {
  // 12 MHz / 2^code, code 0..7.
  std::uint8_t code = 0;
  std::uint32_t f = 12000000;
  while (code < 7 && f > clock_hz) {
    f /= 2;
    ++code;
  }
  return code;
}

std::uint8_t Cp2130Spi::spi_word(std::uint32_t clock_hz, std::uint8_t cs) const {
  const std::uint8_t mode = mode_[cs <= 10 ? cs : 0];
  const std::uint8_t cpol = (mode >> 1) & 1u, cpha = mode & 1u;
  return static_cast<std::uint8_t>((cpha << 5) | (cpol << 4) | 0x08u | clock_code(clock_hz));
}

Status Cp2130Spi::transfer(std::uint8_t cs, const std::uint8_t* tx, std::uint8_t* rx,
                           std::size_t len, std::uint32_t clock_hz) {
  if (cs > 10 || len == 0 || len > kMaxTransfer) return Status::kInvalidArg;
  const std::uint8_t word = spi_word(clock_hz, cs);
  if (word_[cs] != word) {
    std::uint8_t d[2] = {cs, word};
    const int rc = t_.control(kVendorOut, kReqSetSpiWord, 0, 0, d, 2, kTimeoutMs);
    if (rc < 0) return status_from_libusb(rc);
    word_[cs] = word;
  }
  if (active_cs_ != cs) {
    std::uint8_t d[2] = {cs, 0x02};
    const int rc = t_.control(kVendorOut, kReqSetGpioChipSelect, 0, 0, d, 2, kTimeoutMs);
    if (rc < 0) return status_from_libusb(rc);
    active_cs_ = cs;
  }
  std::vector<std::uint8_t> out(8 + len, 0);
  out[2] = kCmdWriteRead;
  const auto n = static_cast<std::uint32_t>(len);
  for (int i = 0; i < 4; ++i) out[4 + i] = static_cast<std::uint8_t>(n >> (8 * i));
  if (tx) std::memcpy(out.data() + 8, tx, len);
  int done = 0;
  int rc = t_.bulk(kEpOut, out.data(), static_cast<int>(out.size()), done, kTimeoutMs);
  if (rc < 0) return status_from_libusb(rc);
  if (done != static_cast<int>(out.size())) return Status::kBusError;
  std::vector<std::uint8_t> in(len, 0);
  std::size_t got = 0;
  while (got < len) {
    int part = 0;
    rc = t_.bulk(kEpIn, in.data() + got, static_cast<int>(len - got), part, kTimeoutMs);
    if (rc < 0) return status_from_libusb(rc);
    if (part <= 0) return Status::kBusError;
    got += static_cast<std::size_t>(part);
  }
  if (rx) std::memcpy(rx, in.data(), len);
  return Status::kOk;
}

// ---- MCP2221A -----------------------------------------------------------------------------------

Status Mcp2221I2c::command(std::uint8_t* report, std::uint8_t* response) {
  int done = 0;
  int rc = t_.interrupt(kEpOut, report, static_cast<int>(kReport), done, kTimeoutMs);
  if (rc < 0) return status_from_libusb(rc);
  std::memset(response, 0, kReport);
  rc = t_.interrupt(kEpIn, response, static_cast<int>(kReport), done, kTimeoutMs);
  if (rc < 0) return status_from_libusb(rc);
  if (done != static_cast<int>(kReport) || response[0] != report[0]) return Status::kBusError;
  return Status::kOk;
}

Status Mcp2221I2c::set_speed(std::uint32_t clock_hz) {
  if (clock_hz < 50000 || clock_hz > 400000) return Status::kInvalidArg;
  std::uint8_t req[kReport] = {kCmdStatus, 0x00, 0x00, 0x20,
                               static_cast<std::uint8_t>(12000000u / clock_hz - 3u)};
  std::uint8_t resp[kReport];
  const Status st = command(req, resp);
  if (st != Status::kOk) return st;
  return resp[3] == 0x20 ? Status::kOk : Status::kBusError;  // 0x20: new speed accepted
}

Status Mcp2221I2c::check_ack() {
  std::uint8_t req[kReport] = {kCmdStatus};
  std::uint8_t resp[kReport];
  Status st = command(req, resp);
  if (st != Status::kOk) return st;
  if (resp[20] & 0x40) {
    std::uint8_t cancel[kReport] = {kCmdStatus, 0x00, 0x10};  // cancel the transfer, free the bus
    command(cancel, resp);
    return Status::kNack;
  }
  return Status::kOk;
}

Status Mcp2221I2c::write_cmd(std::uint8_t cmd, std::uint8_t addr7, const std::uint8_t* data,
                             std::size_t len) {
  if (addr7 > 0x7F || len > kMaxData) return Status::kInvalidArg;
  std::uint8_t req[kReport] = {cmd, static_cast<std::uint8_t>(len & 0xFF),
                               static_cast<std::uint8_t>(len >> 8),
                               static_cast<std::uint8_t>(addr7 << 1)};
  if (len) std::memcpy(req + 4, data, len);
  std::uint8_t resp[kReport];
  const Status st = command(req, resp);
  if (st != Status::kOk) return st;
  if (resp[1] != 0x00) return Status::kBusError;  // the bridge is busy with another transfer
  return check_ack();
}

Status Mcp2221I2c::read_cmd(std::uint8_t cmd, std::uint8_t addr7, std::uint8_t* data,
                            std::size_t len) {
  if (addr7 > 0x7F || len == 0 || len > kMaxData) return Status::kInvalidArg;
  std::uint8_t req[kReport] = {cmd, static_cast<std::uint8_t>(len & 0xFF),
                               static_cast<std::uint8_t>(len >> 8),
                               static_cast<std::uint8_t>((addr7 << 1) | 1u)};
  std::uint8_t resp[kReport];
  Status st = command(req, resp);
  if (st != Status::kOk) return st;
  if (resp[1] != 0x00) return Status::kBusError;
  std::uint8_t get[kReport] = {kCmdGetData};
  st = command(get, resp);
  if (st != Status::kOk) return st;
  if (resp[1] != 0x00 || resp[3] == 127) return Status::kNack;  // 0x41 / 127: read failed
  if (resp[3] != len) return Status::kBusError;
  std::memcpy(data, resp + 4, len);
  return Status::kOk;
}

Status Mcp2221I2c::write(std::uint8_t addr7, const std::uint8_t* data, std::size_t len) {
  return write_cmd(kCmdWrite, addr7, data, len);
}

Status Mcp2221I2c::read(std::uint8_t addr7, std::uint8_t* data, std::size_t len) {
  return read_cmd(kCmdRead, addr7, data, len);
}

Status Mcp2221I2c::write_read(std::uint8_t addr7, const std::uint8_t* wdata, std::size_t wlen,
                              std::uint8_t* rdata, std::size_t rlen) {
  const Status st = write_cmd(kCmdWriteNoStop, addr7, wdata, wlen);
  if (st != Status::kOk) return st;
  return read_cmd(kCmdReadRepeatedStart, addr7, rdata, rlen);
}

}  // namespace bracelet::hal::usb
