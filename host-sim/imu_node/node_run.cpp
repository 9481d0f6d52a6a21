#include "imu_node/node_run.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <memory>
#include <sstream>

#include "bracelet/app/polled_data_ready.hpp"
#include "bracelet/drivers/mpu9250/mpu9250.hpp"
#include "bracelet/hosted/calibration_file.hpp"
#include "devices/mpu9250_bench.hpp"
#include "io/cli.hpp"
#include "trace/recording.hpp"
#include "trace/replay.hpp"

namespace bracelet::hostsim {

namespace mpu = drivers::mpu9250;

namespace {

// The wiring the trace header records and the replay rebuilds.
struct Wiring {
  NodeBus bus = NodeBus::kSpi;
  std::uint8_t spi_cs = devices::Mpu9250Bench::kSpiCs;
  std::uint8_t i2c_addr = mpu::kMpuI2cAddr;
  std::uint32_t int_line = devices::Mpu9250Bench::kIntLine;
  std::uint32_t poll_interval_us = 0;  ///< > 0: data-ready polled (no INT line)
};

template <typename T>
bool run_loop(mpu::Mpu9250& drv, hal::Gpio& gpio, hal::Clock& clock, std::uint32_t int_line,
              kernels::OrientFilterKind filter, const std::function<void()>& after_init,
              NodeRunResult& res, std::string& error) {
  app::ImuNodeParams np;
  np.int_line = int_line;
  kernels::OrientFilterParams<T> fp;
  fp.kind = filter;
  app::ImuNode<T> node(drv, gpio, clock, np, fp);
  const mpu::Status st = node.init();
  if (st != mpu::Status::kOk) {
    error = std::string("MPU-9250 init failed: ") + mpu::to_string(st) + " (WHO_AM_I read " +
            std::to_string(drv.who_am_i()) + ", bus status " +
            hal::to_string(drv.last_bus_status()) + ")";
    return false;
  }
  after_init();
  res = NodeRunResult{};
  bool first = true;
  std::uint64_t t0 = 0;
  for (;;) {
    const app::TickResult r = node.tick();
    if (r == app::TickResult::kStopped) break;
    if (first) {
      t0 = node.t_us();
      first = false;
    }
    if (r == app::TickResult::kSample) {
      // Never wraps: ImuUnit holds a time that went back (counted in counters().clock_backwards).
      res.t_s.push_back(static_cast<double>(node.t_us() > t0 ? node.t_us() - t0 : 0) * 1e-6);
      const auto& q = node.q_nav_body();
      res.q_nav_body.emplace_back(static_cast<double>(q(0)), static_cast<double>(q(1)),
                                  static_cast<double>(q(2)), static_cast<double>(q(3)));
    } else {
      ++res.ticks_without_sample;
    }
  }
  res.counters = node.counters();
  return true;
}

bool run_any(ScalarKind scalar, kernels::OrientFilterKind filter, mpu::Mpu9250& drv,
             hal::Gpio& gpio, hal::Clock& clock, std::uint32_t int_line,
             const std::function<void()>& after_init, NodeRunResult& res, std::string& error) {
  switch (scalar) {
    case ScalarKind::kDouble:
      return run_loop<double>(drv, gpio, clock, int_line, filter, after_init, res, error);
    case ScalarKind::kFloat:
      return run_loop<float>(drv, gpio, clock, int_line, filter, after_init, res, error);
    case ScalarKind::kFixed:
      return run_loop<fx::fixed_t>(drv, gpio, clock, int_line, filter, after_init, res, error);
  }
  return false;
}

std::unique_ptr<mpu::Mpu9250> make_driver(const Wiring& w, hal::Spi& spi, hal::I2c& i2c,
                                          hal::Clock& clock) {
  mpu::Config cfg;  // the firmware's configuration: the defaults, INT latched when polled
  cfg.latch_int = w.poll_interval_us > 0;
  if (w.bus == NodeBus::kSpi) return std::make_unique<mpu::Mpu9250>(spi, w.spi_cs, clock, cfg);
  return std::make_unique<mpu::Mpu9250>(i2c, w.i2c_addr, clock, cfg);
}

// The polled loop's SPI while recording: the bench's, until its feed is over and the last sample
// has been taken; then a poll of INT_STATUS answers end-of-trace (recorded), as the bench's own
// data-ready wait does, so the loop stops there and a replay of the trace stops at the same poll.
class UntilEndOfFeed : public hal::Spi {
 public:
  explicit UntilEndOfFeed(devices::Mpu9250Bench& bench) : bench_(bench) {}
  hal::Status transfer(std::uint8_t cs, const std::uint8_t* tx, std::uint8_t* rx, std::size_t len,
                       std::uint32_t clock_hz) override {
    const bool poll = len == 2 && tx && tx[0] == (mpu::reg::kIntStatus | mpu::bits::kSpiRead);
    if (poll && bench_.samples_pushed() >= bench_.size() &&
        !(bench_.model().reg(mpu::reg::kIntStatus) & mpu::bits::kIntStatusRawDataRdy)) {
      return hal::Status::kEndOfTrace;
    }
    return bench_.spi().transfer(cs, tx, rx, len, clock_hz);
  }

 private:
  devices::Mpu9250Bench& bench_;
};

std::string join3(const std::array<std::uint8_t, 3>& a) {
  return std::to_string(a[0]) + "," + std::to_string(a[1]) + "," + std::to_string(a[2]);
}

}  // namespace

bool record_node(const ImuRecording& rec, const NodeRecordOptions& opt, trace::Trace& out,
                 NodeRunResult& result, std::string& error) {
  if (std::fabs(rec.rate_hz - 100.0) > 1e-6) {
    error = rec.path + ": the node runs at 100 Hz, the recording is at " +
            std::to_string(rec.rate_hz) + " Hz (resample it first)";
    return false;
  }
  if (rec.size() == 0) {
    error = rec.path + ": no samples";
    return false;
  }
  const devices::Mpu9250ModelParams mp;
  devices::Mpu9250Bench bench(mp);
  std::vector<devices::ImuSampleSi> feed(rec.size());
  for (std::size_t i = 0; i < rec.size(); ++i) {
    feed[i].gyr_rad_s = rec.gyr_rad_s[i];
    feed[i].acc_m_s2 = rec.acc_m_s2[i];
    feed[i].mag_uT = rec.mag_uT[i];
  }
  bench.set_samples(std::move(feed), rec.rate_hz);

  trace::Recorder recorder(bench.clock());
  UntilEndOfFeed until_end(bench);
  trace::RecordingSpi rspi(opt.poll_interval_us ? static_cast<hal::Spi&>(until_end) : bench.spi(),
                           recorder);
  trace::RecordingI2c ri2c(bench.i2c(), recorder);
  trace::RecordingGpio rgpio(bench.gpio(), recorder);
  trace::RecordingClock rclock(bench.clock(), recorder);
  Wiring w;
  w.bus = opt.bus;
  w.poll_interval_us = opt.poll_interval_us;
  // Polled: the sleeps between the polls latch the samples (latching_clock), recorded.
  trace::RecordingClock rlclock(bench.latching_clock(), recorder);
  hal::Clock& clock = w.poll_interval_us ? static_cast<hal::Clock&>(rlclock) : rclock;
  auto drv = make_driver(w, rspi, ri2c, clock);
  drv->set_calibration(opt.calibration);
  app::PolledDataReady poll(clock, w.poll_interval_us);
  poll.add_mpu9250(w.int_line, *drv);
  hal::Gpio& gpio = w.poll_interval_us ? static_cast<hal::Gpio&>(poll) : rgpio;
  try {
    if (!run_any(
            opt.scalar, opt.filter, *drv, gpio, clock, w.int_line, [&] { bench.start(10000); },
            result, error)) {
      return false;
    }
  } catch (const devices::ModelError& e) {
    error = e.what();
    return false;
  }
  out = std::move(recorder.trace());
  out.header.producer = opt.producer.empty() ? "host-sim record-broad " + rec.path : opt.producer;
  trace::DeviceInfo dev;
  dev.name = "mpu9250";
  dev.settings = {{"model", "host-sim/devices/mpu9250_model"},
                  {"bus", opt.bus == NodeBus::kSpi ? "spi" : "i2c"}};
  if (opt.bus == NodeBus::kSpi) {
    dev.settings.emplace_back("cs", std::to_string(w.spi_cs));
  } else {
    char a[8];
    std::snprintf(a, sizeof a, "0x%02x", static_cast<unsigned>(w.i2c_addr));
    dev.settings.emplace_back("addr", a);
  }
  dev.settings.emplace_back("int_line", std::to_string(w.int_line));
  if (w.poll_interval_us) {
    dev.settings.emplace_back("data_ready", "poll");
    dev.settings.emplace_back("poll_interval_us", std::to_string(w.poll_interval_us));
  }
  char who[8];
  std::snprintf(who, sizeof who, "0x%02x", static_cast<unsigned>(mp.who_am_i));
  dev.settings.emplace_back("who_am_i", who);
  dev.settings.emplace_back("ak8963_asa", join3(mp.asa));
  dev.settings.emplace_back("temp_c", std::to_string(mp.temp_c));
  dev.settings.emplace_back("dlpf", "not-simulated");
  out.header.devices.push_back(dev);
  trace::DeviceInfo fd;
  fd.name = "feed";
  fd.settings = {{"source", rec.name},
                 {"rate_hz", "100"},
                 {"samples", std::to_string(rec.size())},
                 {"first_sample_us", std::to_string(bench.sample_time_us(0))}};
  out.header.devices.push_back(fd);
  if (opt.calibrated) {
    trace::DeviceInfo cal;
    cal.name = "mpu9250";
    cal.settings = hosted::calibration_trace_settings(opt.calibration, opt.calibration_sensor);
    out.header.calibrations.push_back(cal);
  }
  out.header.notes.push_back(
      "firmware: drivers/mpu9250 default Config (accel +-8 g, gyro +-2000 dps, DLPF 3, 100 Hz), "
      "firmware/app ImuNode");
  return true;
}

bool replay_node(const trace::Trace& t, const std::string& source, ScalarKind scalar,
                 NodeRunResult& result, std::string& error, kernels::OrientFilterKind filter,
                 const drivers::mpu9250::Calibration* calibration) {
  const trace::DeviceInfo* dev = nullptr;
  for (const auto& d : t.header.devices) {
    if (d.name == "mpu9250") dev = &d;
  }
  if (!dev) {
    error = source + ": no \"device mpu9250\" line in the header";
    return false;
  }
  Wiring w;
  const std::string bus = dev->get("bus");
  // Decimal, or hex with 0x (the I2C address): "017" is neither octal nor 17.
  auto num = [&](const std::string& key, const std::string& v, std::uint64_t max,
                 std::uint64_t& outv) {
    if (!parse_uint_dec_or_hex(v.c_str(), max, outv)) {
      error = source + ": device mpu9250: bad " + key + "=\"" + v + "\"";
      return false;
    }
    return true;
  };
  std::uint64_t x = 0;
  if (bus == "spi") {
    w.bus = NodeBus::kSpi;
    if (!num("cs", dev->get("cs", "0"), 255, x)) return false;
    w.spi_cs = static_cast<std::uint8_t>(x);
  } else if (bus == "i2c") {
    w.bus = NodeBus::kI2c;
    if (!num("addr", dev->get("addr", "0x68"), 0x7F, x)) return false;
    w.i2c_addr = static_cast<std::uint8_t>(x);
  } else {
    error = source + ": device mpu9250: bus=\"" + bus + "\" (spi or i2c)";
    return false;
  }
  if (!num("int_line", dev->get("int_line", "0"), 0xFFFFFFFFu, x)) return false;
  w.int_line = static_cast<std::uint32_t>(x);
  const std::string ready = dev->get("data_ready", "gpio");
  if (ready == "poll") {
    if (!num("poll_interval_us", dev->get("poll_interval_us"), 0xFFFFFFFFul, x) || x == 0) {
      if (x == 0) error = source + ": device mpu9250: data_ready=poll needs poll_interval_us > 0";
      return false;
    }
    w.poll_interval_us = static_cast<std::uint32_t>(x);
  } else if (ready != "gpio") {
    error = source + ": device mpu9250: data_ready=\"" + ready + "\" (gpio or poll)";
    return false;
  }

  mpu::Calibration cal;
  for (const auto& c : t.header.calibrations) {
    std::string sensor;
    if (c.name == "mpu9250" &&
        !hosted::parse_calibration_trace_settings(c.settings, source + ": calibration mpu9250", cal,
                                                  sensor, error)) {
      return false;
    }
  }
  if (calibration) cal = *calibration;
  trace::Replay replay(t, source);
  auto drv = make_driver(w, replay.spi(), replay.i2c(), replay.clock());
  drv->set_calibration(cal);
  app::PolledDataReady poll(replay.clock(), w.poll_interval_us);
  poll.add_mpu9250(w.int_line, *drv);
  hal::Gpio& gpio = w.poll_interval_us ? static_cast<hal::Gpio&>(poll) : replay.gpio();
  const bool ok = run_any(
      scalar, filter, *drv, gpio, replay.clock(), w.int_line, [] {}, result, error);
  const std::string report = replay.finish_report();
  if (!report.empty()) {
    error = report;
    return false;
  }
  if (replay.exhausted()) {
    error = replay.error();
    return false;
  }
  return ok;
}

std::vector<Eigen::Vector4d> per_sample(const NodeRunResult& r, std::size_t n, double rate_hz) {
  std::vector<Eigen::Vector4d> q(n, Eigen::Vector4d(1, 0, 0, 0));
  if (r.q_nav_body.empty()) return q;
  std::vector<char> set(n, 0);
  for (std::size_t i = 0; i < r.t_s.size(); ++i) {
    const long k = std::lround(r.t_s[i] * rate_hz);
    if (k >= 0 && static_cast<std::size_t>(k) < n) {
      q[static_cast<std::size_t>(k)] = r.q_nav_body[i];
      set[static_cast<std::size_t>(k)] = 1;
    }
  }
  Eigen::Vector4d last = r.q_nav_body.front();
  for (std::size_t k = 0; k < n; ++k) {
    if (set[k])
      last = q[k];
    else
      q[k] = last;
  }
  return q;
}

bool write_quaternion_csv(const std::string& path, const NodeRunResult& r, std::string& error) {
  std::ofstream o(path);
  if (!o) {
    error = path + ": cannot create";
    return false;
  }
  o << "t_s,qw,qx,qy,qz\n";
  char line[160];
  for (std::size_t i = 0; i < r.t_s.size(); ++i) {
    const auto& q = r.q_nav_body[i];
    std::snprintf(line, sizeof line, "%.2f,%.9f,%.9f,%.9f,%.9f\n", r.t_s[i], q(0), q(1), q(2),
                  q(3));
    o << line;
  }
  o.close();
  if (!o) {
    error = path + ": write failed";
    return false;
  }
  return true;
}

}  // namespace bracelet::hostsim
