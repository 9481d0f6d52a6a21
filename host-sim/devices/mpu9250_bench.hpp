// A bench around the virtual MPU-9250: simulated time, the SPI and I2C buses it sits on, and the
// INT (data-ready) line as a GPIO, fed with a stream of samples at a fixed rate. The firmware under
// test gets these as its hal::Spi / hal::I2c / hal::Gpio / hal::Clock.
//
// Time only moves when the firmware sleeps or waits for an edge. Sample k is latched into the model
// at start_us + k / rate; its data-ready edge comes then, unless the model's interrupt is disabled
// (not configured yet, chip reset) or the sample is in `drop_edge` (the missed data-ready fault).
// After the last sample, wait_edge returns hal::Status::kEndOfTrace: the feed is over.
// For firmware that polls INT_STATUS instead of waiting on the INT line (app/polled_data_ready.hpp)
// latching_clock() is the clock whose sleeps also latch the samples that have come due (without
// edges: nobody waits on the line).
#pragma once

#include <cstddef>
#include <cstdint>
#include <set>
#include <vector>

#include "bracelet/hal/interfaces.hpp"
#include "devices/mpu9250_model.hpp"

namespace bracelet::hostsim::devices {

/// Simulated monotonic clock: sleep_us advances it, nothing else does unless told.
class SimClock : public hal::Clock {
 public:
  std::uint64_t now_us() override { return t_us_; }
  void sleep_us(std::uint32_t us) override { t_us_ += us; }
  void advance_to(std::uint64_t t_us) {
    if (t_us > t_us_) t_us_ = t_us;
  }

 private:
  std::uint64_t t_us_ = 0;
};

class Mpu9250Bench {
 public:
  /// GPIO line index of the MPU-9250 INT pin on the bench, and the SPI chip select.
  static constexpr std::uint32_t kIntLine = 0;
  static constexpr std::uint8_t kSpiCs = 0;

  explicit Mpu9250Bench(const Mpu9250ModelParams& params = Mpu9250ModelParams{});
  Mpu9250Bench(const Mpu9250Bench&) = delete;
  Mpu9250Bench& operator=(const Mpu9250Bench&) = delete;

  hal::Spi& spi() { return spi_; }
  hal::I2c& i2c() { return i2c_; }
  hal::Gpio& gpio() { return gpio_; }
  SimClock& clock() { return clock_; }
  /// clock() whose sleep_us() then latches every sample due by the new time (latch_due()).
  hal::Clock& latching_clock() { return latching_clock_; }
  /// Latches into the model every sample whose time has come; false once the feed is over.
  bool latch_due();
  Mpu9250Model& model() { return model_; }

  /// The samples to deliver, at `rate_hz`, the first one `first_delay_us` after start().
  void set_samples(std::vector<ImuSampleSi> samples, double rate_hz);
  /// Starts the feed at the current time plus `first_delay_us`.
  void start(std::uint64_t first_delay_us);
  /// Time of sample k [us].
  std::uint64_t sample_time_us(std::size_t k) const;
  std::size_t samples_pushed() const { return next_; }
  std::size_t size() const { return samples_.size(); }
  /// Samples whose data-ready edge is not raised (the data is latched all the same).
  std::set<std::size_t> drop_edge;

 private:
  class BenchSpi : public hal::Spi {
   public:
    explicit BenchSpi(Mpu9250Bench& b) : b_(b) {}
    hal::Status transfer(std::uint8_t cs, const std::uint8_t* tx, std::uint8_t* rx, std::size_t len,
                         std::uint32_t clock_hz) override;

   private:
    Mpu9250Bench& b_;
  };
  class BenchI2c : public hal::I2c {
   public:
    explicit BenchI2c(Mpu9250Bench& b) : b_(b) {}
    hal::Status write(std::uint8_t addr7, const std::uint8_t* data, std::size_t len) override;
    hal::Status read(std::uint8_t addr7, std::uint8_t* data, std::size_t len) override;
    hal::Status write_read(std::uint8_t addr7, const std::uint8_t* wdata, std::size_t wlen,
                           std::uint8_t* rdata, std::size_t rlen) override;

   private:
    Mpu9250Bench& b_;
  };
  class LatchingClock : public hal::Clock {
   public:
    explicit LatchingClock(Mpu9250Bench& b) : b_(b) {}
    std::uint64_t now_us() override { return b_.clock_.now_us(); }
    void sleep_us(std::uint32_t us) override {
      b_.clock_.sleep_us(us);
      b_.latch_due();
    }

   private:
    Mpu9250Bench& b_;
  };
  class BenchGpio : public hal::Gpio {
   public:
    explicit BenchGpio(Mpu9250Bench& b) : b_(b) {}
    hal::Status set(std::uint32_t line, bool level) override;
    hal::Status get(std::uint32_t line, bool& level) override;
    hal::Status wait_edge(std::uint32_t line, hal::Edge edge, std::uint32_t timeout_us,
                          std::uint64_t& t_us) override;

   private:
    Mpu9250Bench& b_;
  };

  Mpu9250Model model_;
  SimClock clock_;
  BenchSpi spi_{*this};
  BenchI2c i2c_{*this};
  BenchGpio gpio_{*this};
  LatchingClock latching_clock_{*this};
  std::vector<ImuSampleSi> samples_;
  double rate_hz_ = 100.0;
  std::uint64_t start_us_ = 0;
  bool started_ = false;
  std::size_t next_ = 0;
};

}  // namespace bracelet::hostsim::devices
