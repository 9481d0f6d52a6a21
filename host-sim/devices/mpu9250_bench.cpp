#include "devices/mpu9250_bench.hpp"

#include <cmath>
#include <string>
#include <utility>

namespace bracelet::hostsim::devices {

Mpu9250Bench::Mpu9250Bench(const Mpu9250ModelParams& params) : model_(params) {}

void Mpu9250Bench::set_samples(std::vector<ImuSampleSi> samples, double rate_hz) {
  if (!(rate_hz > 0.0)) throw ModelError("mpu9250 bench: sample rate must be positive");
  samples_ = std::move(samples);
  rate_hz_ = rate_hz;
  next_ = 0;
  started_ = false;
}

void Mpu9250Bench::start(std::uint64_t first_delay_us) {
  start_us_ = clock_.now_us() + first_delay_us;
  started_ = true;
  next_ = 0;
}

std::uint64_t Mpu9250Bench::sample_time_us(std::size_t k) const {
  return start_us_ +
         static_cast<std::uint64_t>(std::llround(static_cast<double>(k) * 1e6 / rate_hz_));
}

bool Mpu9250Bench::latch_due() {
  if (!started_) return true;
  while (next_ < samples_.size() && sample_time_us(next_) <= clock_.now_us()) {
    model_.push_sample(samples_[next_++]);
  }
  return next_ < samples_.size();
}

hal::Status Mpu9250Bench::BenchSpi::transfer(std::uint8_t cs, const std::uint8_t* tx,
                                             std::uint8_t* rx, std::size_t len,
                                             std::uint32_t clock_hz) {
  if (cs != kSpiCs) {
    throw ModelError("mpu9250 bench: SPI transfer on chip select " + std::to_string(cs) +
                     ": no device there (the MPU-9250 is on " + std::to_string(kSpiCs) + ")");
  }
  return b_.model_.spi_transfer(tx, rx, len, clock_hz);
}

hal::Status Mpu9250Bench::BenchI2c::write(std::uint8_t addr7, const std::uint8_t* data,
                                          std::size_t len) {
  return b_.model_.i2c_write(addr7, data, len);
}
hal::Status Mpu9250Bench::BenchI2c::read(std::uint8_t addr7, std::uint8_t* data, std::size_t len) {
  return b_.model_.i2c_read(addr7, data, len);
}
hal::Status Mpu9250Bench::BenchI2c::write_read(std::uint8_t addr7, const std::uint8_t* wdata,
                                               std::size_t wlen, std::uint8_t* rdata,
                                               std::size_t rlen) {
  return b_.model_.i2c_write_read(addr7, wdata, wlen, rdata, rlen);
}

hal::Status Mpu9250Bench::BenchGpio::set(std::uint32_t line, bool) {
  throw ModelError("mpu9250 bench: GPIO line " + std::to_string(line) +
                   " is not an output (the bench has only the INT input, line 0)");
}

hal::Status Mpu9250Bench::BenchGpio::get(std::uint32_t line, bool& level) {
  if (line != kIntLine) return hal::Status::kInvalidArg;
  level = false;  // INT is a 50 us pulse: low whenever the firmware looks
  return hal::Status::kOk;
}

hal::Status Mpu9250Bench::BenchGpio::wait_edge(std::uint32_t line, hal::Edge edge,
                                               std::uint32_t timeout_us, std::uint64_t& t_us) {
  if (line != kIntLine || edge == hal::Edge::kFalling) return hal::Status::kInvalidArg;
  if (!b_.started_) throw ModelError("mpu9250 bench: wait for data-ready before start()");
  const std::uint64_t deadline = b_.clock_.now_us() + timeout_us;
  while (b_.next_ < b_.samples_.size()) {
    const std::uint64_t t = b_.sample_time_us(b_.next_);
    if (t > deadline) break;
    b_.clock_.advance_to(t);
    const std::size_t k = b_.next_++;
    b_.model_.push_sample(b_.samples_[k]);
    if (b_.model_.data_ready_interrupt_enabled() && !b_.drop_edge.count(k)) {
      t_us = b_.clock_.now_us();
      return hal::Status::kOk;
    }
  }
  if (b_.next_ >= b_.samples_.size()) return hal::Status::kEndOfTrace;
  b_.clock_.advance_to(deadline);
  return hal::Status::kTimeout;
}

}  // namespace bracelet::hostsim::devices
