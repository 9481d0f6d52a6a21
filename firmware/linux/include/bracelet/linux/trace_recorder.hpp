// `bracelet --record TRACE`: wrappers around the node's HAL that pass every call through and write
// it as a bus-traffic trace, text format version 1 (hal/replay/TRACE_FORMAT.md), so that
// `host-sim replay TRACE` runs the same loop on a PC. The firmware may not include host-sim, so
// this is its own small writer of that format; tests/targets parse and replay its output with
// host-sim's reader. Lines are flushed in blocks; close() writes the `end N` line. A recording the
// node stopped (SIGINT/SIGTERM) gets end_of_source() first: a data-ready wait with status
// end-of-trace, as host-sim's device bench ends its traces, so a replay stops where the node did.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "bracelet/hal/interfaces.hpp"

namespace bracelet::linux_node {

class TraceRecorder {
 public:
  /// `time` stamps each record (the unwrapped clock, so stamping is not itself recorded).
  explicit TraceRecorder(hal::Clock& time) : time_(time) {}
  ~TraceRecorder();
  TraceRecorder(const TraceRecorder&) = delete;
  TraceRecorder& operator=(const TraceRecorder&) = delete;

  /// Creates `path` and writes the header: producer, the `device` lines given (without the
  /// word "device"), the `calibration` lines given (without the word; hosted's
  /// calibration_trace_text() after the device's name), `---`. False with `error` naming the path.
  bool open(const std::string& path, const std::string& producer,
            const std::vector<std::string>& devices, std::string& error,
            const std::vector<std::string>& calibrations = {});
  bool is_open() const { return f_ != nullptr; }
  /// Writes `end N` and closes. False (with `error`) when a write failed at any time.
  bool close(std::string& error);
  std::size_t records() const { return records_; }

  void spi(std::uint8_t cs, std::uint32_t clock_hz, const std::uint8_t* tx, const std::uint8_t* rx,
           std::size_t len, hal::Status s);
  void i2c_write(std::uint8_t addr, const std::uint8_t* d, std::size_t len, hal::Status s);
  void i2c_read(std::uint8_t addr, const std::uint8_t* rx, std::size_t len, hal::Status s);
  void i2c_write_read(std::uint8_t addr, const std::uint8_t* w, std::size_t wlen,
                      const std::uint8_t* rx, std::size_t rlen, hal::Status s);
  void gpio_set(std::uint32_t line, bool level, hal::Status s);
  void gpio_get(std::uint32_t line, bool level, hal::Status s);
  void gpio_wait(std::uint32_t line, hal::Edge edge, std::uint32_t timeout_us, std::uint64_t t_edge,
                 hal::Status s);
  void clock_now(std::uint64_t v);
  void clock_sleep(std::uint32_t us);
  /// The wait the loop would have made next, answered end-of-trace (see the top of this file).
  void end_of_source(std::uint32_t int_line, std::uint32_t timeout_us) {
    gpio_wait(int_line, hal::Edge::kRising, timeout_us, 0, hal::Status::kEndOfTrace);
  }

 private:
  void begin(const char* kind);
  void hex(const std::uint8_t* d, std::size_t len, bool zeros_if_null);
  void finish_line();

  hal::Clock& time_;
  std::FILE* f_ = nullptr;
  std::string path_;
  std::string line_;
  std::size_t records_ = 0;
  bool write_failed_ = false;
};

class RecordingSpi : public hal::Spi {
 public:
  RecordingSpi(hal::Spi& inner, TraceRecorder& rec) : inner_(inner), rec_(rec) {}
  hal::Status transfer(std::uint8_t cs, const std::uint8_t* tx, std::uint8_t* rx, std::size_t len,
                       std::uint32_t clock_hz) override;

 private:
  hal::Spi& inner_;
  TraceRecorder& rec_;
  std::vector<std::uint8_t> rx_;
};

class RecordingI2c : public hal::I2c {
 public:
  RecordingI2c(hal::I2c& inner, TraceRecorder& rec) : inner_(inner), rec_(rec) {}
  hal::Status write(std::uint8_t addr7, const std::uint8_t* data, std::size_t len) override;
  hal::Status read(std::uint8_t addr7, std::uint8_t* data, std::size_t len) override;
  hal::Status write_read(std::uint8_t addr7, const std::uint8_t* wdata, std::size_t wlen,
                         std::uint8_t* rdata, std::size_t rlen) override;

 private:
  hal::I2c& inner_;
  TraceRecorder& rec_;
};

class RecordingGpio : public hal::Gpio {
 public:
  RecordingGpio(hal::Gpio& inner, TraceRecorder& rec) : inner_(inner), rec_(rec) {}
  hal::Status set(std::uint32_t line, bool level) override;
  hal::Status get(std::uint32_t line, bool& level) override;
  hal::Status wait_edge(std::uint32_t line, hal::Edge edge, std::uint32_t timeout_us,
                        std::uint64_t& t_us) override;

 private:
  hal::Gpio& inner_;
  TraceRecorder& rec_;
};

class RecordingClock : public hal::Clock {
 public:
  RecordingClock(hal::Clock& inner, TraceRecorder& rec) : inner_(inner), rec_(rec) {}
  std::uint64_t now_us() override;
  void sleep_us(std::uint32_t us) override;

 private:
  hal::Clock& inner_;
  TraceRecorder& rec_;
};

}  // namespace bracelet::linux_node
