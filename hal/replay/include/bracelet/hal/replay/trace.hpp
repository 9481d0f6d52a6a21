// Bus-traffic traces: the in-memory form, the text writer and the parser (format: TRACE_FORMAT.md).
//
// A trace is a header (producer, devices and their settings, notes) followed by records in the
// order the firmware made the calls: SPI transfers, I2C transactions, GPIO calls (set, get, wait
// for an edge) and clock calls (now, sleep). Replay (replay.hpp) serves them back in that order.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "bracelet/hal/interfaces.hpp"
#include "bracelet/hal/status.hpp"

namespace bracelet::hal::replay {

/// The format version this code writes and the only one it reads.
inline constexpr int kFormatVersion = 1;

/// Longest line the reader takes [bytes]: an SPI line of the longest DW1000 frame is under 700.
inline constexpr std::size_t kMaxTraceLineBytes = 1 << 16;

enum class Kind : std::uint8_t {
  kSpi,           ///< spi CS CLOCK_HZ TX RX STATUS
  kI2cWrite,      ///< i2c-w ADDR DATA STATUS
  kI2cRead,       ///< i2c-r ADDR LEN RX STATUS
  kI2cWriteRead,  ///< i2c-wr ADDR WDATA LEN RX STATUS
  kGpioSet,       ///< gpio-set LINE LEVEL STATUS
  kGpioGet,       ///< gpio-get LINE LEVEL STATUS
  kGpioWait,      ///< gpio-wait LINE EDGE TIMEOUT_US T_EDGE_US STATUS
  kClockNow,      ///< clock-now VALUE_US
  kClockSleep,    ///< clock-sleep US
};

/// The record keyword of a kind ("spi", "i2c-wr", ...).
const char* kind_name(Kind k);

/// One call the firmware made, with what came back. Fields not used by a kind stay at zero/empty.
struct Record {
  std::uint64_t t_us = 0;  ///< recording clock when the call was made
  Kind kind = Kind::kSpi;
  std::uint32_t target = 0;      ///< SPI chip select, I2C 7-bit address or GPIO line
  std::uint32_t clock_hz = 0;    ///< SPI clock of the transfer
  std::vector<std::uint8_t> tx;  ///< bytes written (SPI: clocked out; I2C: written)
  std::vector<std::uint8_t> rx;  ///< bytes read (SPI: clocked in; I2C: read)
  std::size_t rx_len = 0;        ///< I2C read length asked for (== rx.size() when status is ok)
  bool level = false;            ///< GPIO level set or read
  hal::Edge edge = hal::Edge::kRising;
  std::uint32_t timeout_us = 0;  ///< gpio-wait timeout
  std::uint64_t value_us = 0;    ///< gpio-wait edge time, clock-now value, clock-sleep duration
  hal::Status status = hal::Status::kOk;
  std::size_t line = 0;  ///< line number in the trace file (1-based; 0 when not parsed from a file)
};

/// One `device` header line: a model name and its settings, in the order written.
struct DeviceInfo {
  std::string name;
  std::vector<std::pair<std::string, std::string>> settings;
  /// The value of `key`, or `fallback` when absent.
  std::string get(const std::string& key, const std::string& fallback = "") const;
};

struct Header {
  std::string producer;  ///< what made the trace ("host-sim record-broad ...", "node ...")
  std::vector<DeviceInfo> devices;  ///< device models (or real devices) and their settings
  /// `calibration NAME KEY=VALUE...` lines: the calibration each device's driver applied (NAME
  /// the device, e.g. mpu9250, upper_arm, forearm; keys: firmware/hosted calibration_file.hpp).
  std::vector<DeviceInfo> calibrations;
  std::vector<std::string> notes;  ///< free text
};

struct Trace {
  Header header;
  std::vector<Record> records;
};

/// One record as its text line (no newline), e.g. "1234 spi 0 20000000 ba0000 00120a ok".
std::string format_record(const Record& r);

/// The whole trace as text (version line, header, `---`, one line per record, trailing newline).
std::string format_trace(const Trace& t);

/// Parses a trace. On failure returns false and sets `error` to "<source>:<line>: <what is wrong>"
/// (bad version line, unknown keyword, wrong field count, bad hex, a length that does not match, a
/// read with status ok and no data, a status name it does not know, record times, clock-now values
/// or a GPIO line's edge times going backwards, a line longer than kMaxTraceLineBytes, a truncated
/// last line). Never throws on malformed input.
bool parse_trace(const std::string& text, const std::string& source, Trace& out,
                 std::string& error);

/// Reads and parses a trace file; the error names the path.
bool load_trace(const std::string& path, Trace& out, std::string& error);

/// Writes format_trace(t) to `path`.
bool save_trace(const std::string& path, const Trace& t, std::string& error);

/// Lower-case hex of bytes, "-" for none.
std::string to_hex(const std::uint8_t* data, std::size_t len);

/// Parses a status name written by hal::to_string; false if unknown.
bool parse_status(const std::string& s, hal::Status& out);

/// A one-line description of a record for messages: "spi cs=0 clock=20000000 tx=ba00.. rx=00.. ok".
std::string describe(const Record& r);

}  // namespace bracelet::hal::replay
