#include "devices/usb_bridge_models.hpp"

#include <algorithm>
#include <cstdio>
#include <string>

namespace bracelet::hostsim::devices {

namespace {

using hal::usb::Cp2130Spi;
using hal::usb::Mcp2221I2c;

std::string hex2(unsigned v) {
  char b[8];
  std::snprintf(b, sizeof b, "0x%02x", v);
  return b;
}

int libusb_status(hal::Status s) {
  // The bridges report a failed bus transfer in their own data, not as a USB error; a timeout of
  // the bus behind them is a USB timeout (LIBUSB_ERROR_TIMEOUT = -7) as the host would see it.
  return s == hal::Status::kTimeout ? -7 : 0;
}

}  // namespace

// ---- CP2130 -------------------------------------------------------------------------------------

int Cp2130Model::control(std::uint8_t request_type, std::uint8_t request, std::uint16_t,
                         std::uint16_t, std::uint8_t* data, std::uint16_t len, unsigned) {
  ++counters_.control;
  if (request_type != 0x40 || len != 2 || !data) {
    throw ModelError("cp2130: control request " + hex2(request) + " type " + hex2(request_type) +
                     " with " + std::to_string(len) + " bytes: not one it takes");
  }
  const unsigned ch = data[0];
  if (ch > 10) throw ModelError("cp2130: channel " + std::to_string(ch) + " (0..10)");
  if (request == Cp2130Spi::kReqSetSpiWord) {
    word_[ch] = data[1];
    mode_[ch] = ((data[1] >> 4) & 1) << 1 | ((data[1] >> 5) & 1);
  } else if (request == Cp2130Spi::kReqSetGpioChipSelect) {
    if (data[1] != 0x02) {
      throw ModelError("cp2130: Set_GPIO_Chip_Select control " + hex2(data[1]) +
                       " (the model takes 0x02: this channel only)");
    }
    active_ = static_cast<int>(ch);
  } else {
    throw ModelError("cp2130: control request " + hex2(request) + " not modelled");
  }
  return 2;
}

int Cp2130Model::bulk(std::uint8_t endpoint, std::uint8_t* data, int len, int& transferred,
                      unsigned) {
  transferred = 0;
  if (endpoint == Cp2130Spi::kEpOut) {
    ++counters_.bulk_out;
    if (len < 8 || data[2] != Cp2130Spi::kCmdWriteRead) {
      throw ModelError("cp2130: bulk OUT of " + std::to_string(len) +
                       " bytes is not a WriteRead command");
    }
    const std::uint32_t n = static_cast<std::uint32_t>(data[4]) | (data[5] << 8) | (data[6] << 16) |
                            (static_cast<std::uint32_t>(data[7]) << 24);
    if (n != static_cast<std::uint32_t>(len - 8) || n == 0) {
      throw ModelError("cp2130: WriteRead header says " + std::to_string(n) + " bytes, " +
                       std::to_string(len - 8) + " follow");
    }
    if (active_ < 0 || word_[active_] < 0) {
      throw ModelError("cp2130: WriteRead before a chip select and SPI word were set");
    }
    if (!in_.empty()) throw ModelError("cp2130: WriteRead while the last one's data is unread");
    const std::uint32_t clock_hz = 12000000u >> (word_[active_] & 7);
    std::vector<std::uint8_t> rx(n, 0);
    const hal::Status st =
        bus_.transfer(static_cast<std::uint8_t>(active_), data + 8, rx.data(), n, clock_hz);
    if (st == hal::Status::kTimeout) return libusb_status(st);
    in_.assign(rx.begin(), rx.end());
    transferred = len;
    return 0;
  }
  if (endpoint == Cp2130Spi::kEpIn) {
    ++counters_.bulk_in;
    if (in_.empty()) throw ModelError("cp2130: bulk IN with no WriteRead data pending");
    const int k = std::min<int>(len, static_cast<int>(in_.size()));
    for (int i = 0; i < k; ++i) {
      data[i] = in_.front();
      in_.pop_front();
    }
    transferred = k;
    return 0;
  }
  throw ModelError("cp2130: bulk endpoint " + hex2(endpoint) + " (0x01 OUT, 0x82 IN)");
}

int Cp2130Model::interrupt(std::uint8_t endpoint, std::uint8_t*, int, int&, unsigned) {
  throw ModelError("cp2130: interrupt transfer on " + hex2(endpoint) + ": the CP2130 has none");
}

// ---- MCP2221A -----------------------------------------------------------------------------------

int Mcp2221Model::control(std::uint8_t, std::uint8_t request, std::uint16_t, std::uint16_t,
                          std::uint8_t*, std::uint16_t, unsigned) {
  ++counters_.control;
  throw ModelError("mcp2221a: control request " + hex2(request) + ": it speaks HID reports only");
}

int Mcp2221Model::bulk(std::uint8_t endpoint, std::uint8_t*, int, int&, unsigned) {
  throw ModelError("mcp2221a: bulk transfer on " + hex2(endpoint) + ": it has none");
}

void Mcp2221Model::respond(const std::uint8_t* req) {
  std::vector<std::uint8_t> r(Mcp2221I2c::kReport, 0);
  r[0] = req[0];
  const std::size_t len = req[1] | (req[2] << 8);
  const std::uint8_t addr = req[3] >> 1;
  const bool transfer = req[0] == Mcp2221I2c::kCmdWrite || req[0] == Mcp2221I2c::kCmdWriteNoStop ||
                        req[0] == Mcp2221I2c::kCmdRead ||
                        req[0] == Mcp2221I2c::kCmdReadRepeatedStart;
  if (transfer && len > Mcp2221I2c::kMaxData) {
    throw ModelError("mcp2221a: an I2C transfer of " + std::to_string(len) +
                     " bytes in one report (60 at most)");
  }
  switch (req[0]) {
    case Mcp2221I2c::kCmdStatus:
      if (req[2] == 0x10) {  // cancel the current transfer
        pending_write_.clear();
        pending_addr_ = -1;
        last_nack_ = false;
        r[2] = 0x10;
      }
      if (req[3] == 0x20) {  // set the I2C speed: divider = 12 MHz / clock - 3
        speed_hz_ = 12000000u / (static_cast<std::uint32_t>(req[4]) + 3u);
        r[3] = 0x20;
      }
      if (last_nack_) r[20] |= 0x40;
      break;
    case Mcp2221I2c::kCmdWrite: {
      const hal::Status st = bus_.write(addr, req + 4, len);
      last_nack_ = st == hal::Status::kNack;
      break;
    }
    case Mcp2221I2c::kCmdWriteNoStop:
      pending_write_.assign(req + 4, req + 4 + len);
      pending_addr_ = addr;
      last_nack_ = false;
      break;
    case Mcp2221I2c::kCmdRead:
    case Mcp2221I2c::kCmdReadRepeatedStart: {
      read_data_.assign(len, 0);
      hal::Status st;
      if (req[0] == Mcp2221I2c::kCmdReadRepeatedStart) {
        if (pending_addr_ != addr) {
          throw ModelError("mcp2221a: read with repeated start at " + hex2(addr) +
                           " without a write without stop to it");
        }
        st = bus_.write_read(addr, pending_write_.data(), pending_write_.size(), read_data_.data(),
                             len);
        pending_write_.clear();
        pending_addr_ = -1;
      } else {
        st = bus_.read(addr, read_data_.data(), len);
      }
      read_ok_ = st == hal::Status::kOk;
      last_nack_ = st == hal::Status::kNack;
      break;
    }
    case Mcp2221I2c::kCmdGetData:
      if (!read_ok_) {
        r[1] = 0x41;  // the read failed
        r[3] = 127;
      } else {
        r[3] = static_cast<std::uint8_t>(read_data_.size());
        std::copy(read_data_.begin(), read_data_.end(), r.begin() + 4);
      }
      read_ok_ = false;
      break;
    default:
      throw ModelError("mcp2221a: report command " + hex2(req[0]) + " not modelled");
  }
  responses_.push_back(std::move(r));
}

int Mcp2221Model::interrupt(std::uint8_t endpoint, std::uint8_t* data, int len, int& transferred,
                            unsigned) {
  transferred = 0;
  if (static_cast<std::size_t>(len) != Mcp2221I2c::kReport) {
    throw ModelError("mcp2221a: a report of " + std::to_string(len) + " bytes (64)");
  }
  if (endpoint == Mcp2221I2c::kEpOut) {
    ++counters_.interrupt_out;
    respond(data);
    transferred = len;
    return 0;
  }
  if (endpoint == Mcp2221I2c::kEpIn) {
    ++counters_.interrupt_in;
    if (responses_.empty()) throw ModelError("mcp2221a: IN report with no command sent");
    std::copy(responses_.front().begin(), responses_.front().end(), data);
    responses_.pop_front();
    transferred = len;
    return 0;
  }
  throw ModelError("mcp2221a: interrupt endpoint " + hex2(endpoint) + " (0x03 OUT, 0x83 IN)");
}

}  // namespace bracelet::hostsim::devices
