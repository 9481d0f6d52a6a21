// bracelet: the node on a Linux single-board computer, the loops of firmware/app; see
// bracelet/linux/config.hpp for the file. node.loop = imu: the MPU-9250 on spidev or i2c-dev, its
// INT line through libgpiod (ImuNode). node.loop = arm: one or two units, each an MPU-9250 and a
// DW1000 tag on spidev, their INT/IRQ lines through libgpiod (ArmNode). The arm loop's HAL wiring
// is host-sim's ArmBench's (the recorded trace replays there): SPI chip selects 0/1 the MPU-9250
// of the upper arm/forearm, 2/3 their DW1000; GPIO lines 0/1 the MPU-9250 INT, 2/3 the DW1000 IRQ,
// 4/5 the DW1000 RSTn. The IMU loop's: chip select 0 (or the I2C address), INT on line 0.
//
//   bracelet --config FILE [--record TRACE | --replay TRACE [--replay-speed X]] [--max-ticks N]
//
// --replay runs the same loop, signals and outputs on a recorded trace (hal/replay) instead of
// spidev/i2c-dev/gpiod: no device is opened, the configuration's device paths are not used. The
// trace must match the program's wiring, or the replay diverges (an error naming the trace line).
// SIGINT/SIGTERM (or --max-ticks) end the loop after the current tick; the output and the trace
// are then closed (the trace with an end-of-trace wait and its `end` line, so a replay stops
// there). Exit: 0 ok, 1 runtime error
// (device, init, write, a replay that diverged or ran out), 2 usage or configuration error.
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <memory>
#include <string>

#include "bracelet/dw1000/dw1000.hpp"
#include "bracelet/dw1000/twr.hpp"
#include "bracelet/hal/linux/linux_hal.hpp"
#include "bracelet/hal/replay/replay.hpp"
#include "bracelet/hal/text/number.hpp"
#include "bracelet/linux/config.hpp"
#include "bracelet/linux/node_runner.hpp"
#include "bracelet/linux/trace_recorder.hpp"

namespace {

using namespace bracelet;
namespace lx = bracelet::hal::linux_backend;
namespace mpu = bracelet::drivers::mpu9250;

volatile std::sig_atomic_t g_stop = 0;
extern "C" void on_signal(int) {
  g_stop = 1;
}

const char kUsage[] =
    "usage: bracelet --config FILE [--record TRACE | --replay TRACE [--replay-speed X]]\n"
    "                [--max-ticks N]\n"
    "  --config        the node's configuration (bracelet/linux/config.hpp documents the keys)\n"
    "  --record        write every HAL call to TRACE (hal/replay/TRACE_FORMAT.md)\n"
    "  --replay        run the loop on a recorded TRACE (.xz/.gz or plain) instead of the\n"
    "                  devices: none is opened; the trace must match this program's wiring\n"
    "  --replay-speed  serve the trace's data-ready edges no faster than its own clock times X\n"
    "                  (1: as recorded; default: as fast as the loop runs)\n"
    "  --max-ticks     stop after N ticks (default: until SIGINT/SIGTERM or the trace's end)\n";

// HAL line indices of this program's GPIO backend.
constexpr std::uint32_t kImuIntLine = 0;
constexpr std::uint32_t kUwbResetLine = 1;
constexpr std::uint8_t kImuCs = 0;

// The arm loop's wiring (index: unit).
constexpr std::uint8_t kArmMpuCs[2] = {0, 1};
constexpr std::uint8_t kArmDwCs[2] = {2, 3};
constexpr std::uint32_t kArmMpuInt[2] = {0, 1};
constexpr std::uint32_t kArmDwIrq[2] = {2, 3};
constexpr std::uint32_t kArmDwReset[2] = {4, 5};
constexpr std::uint16_t kAnchorsMax = 4;

void install_signals() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART: a blocking wait returns, the loop sees the flag
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

/// The output of the records: stdout for output.path = -, else the file, created. Null after
/// printing why (naming the key and the configuration file).
std::FILE* open_output(const linux_node::NodeConfig& cfg, const std::string& config_path,
                       bool binary) {
  if (cfg.output_path == "-") return stdout;
  std::FILE* out = std::fopen(cfg.output_path.c_str(), binary ? "wb" : "w");
  if (!out) {
    std::fprintf(stderr, "bracelet: %s: cannot create (output.path in %s): %s\n",
                 cfg.output_path.c_str(), config_path.c_str(), std::strerror(errno));
  }
  return out;
}

/// --replay-speed: passes the replay's GPIO through, but returns a successful edge only when the
/// monotonic clock has advanced from the first edge by the trace's time difference / speed. The
/// loop then runs at the recorded pace, as on the hardware, and a signal arrives mid-run (the
/// sleep returns early on it).
class PacedGpio : public hal::Gpio {
 public:
  PacedGpio(hal::Gpio& inner, double speed) : inner_(inner), speed_(speed) {}
  hal::Status set(std::uint32_t line, bool level) override { return inner_.set(line, level); }
  hal::Status get(std::uint32_t line, bool& level) override { return inner_.get(line, level); }
  hal::Status wait_edge(std::uint32_t line, hal::Edge edge, std::uint32_t timeout_us,
                        std::uint64_t& t_us) override {
    const hal::Status s = inner_.wait_edge(line, edge, timeout_us, t_us);
    if (s != hal::Status::kOk) return s;
    timespec now{};
    clock_gettime(CLOCK_MONOTONIC, &now);
    const double now_s = static_cast<double>(now.tv_sec) + 1e-9 * static_cast<double>(now.tv_nsec);
    if (!started_) {
      started_ = true;
      wall0_s_ = now_s;
      trace0_us_ = t_us;
      return s;
    }
    const double due_s =
        wall0_s_ + static_cast<double>(t_us > trace0_us_ ? t_us - trace0_us_ : 0) * 1e-6 / speed_;
    if (due_s > now_s && !g_stop) {
      const double wait_s = due_s - now_s;
      timespec d{};
      d.tv_sec = static_cast<time_t>(wait_s);
      d.tv_nsec = static_cast<long>((wait_s - static_cast<double>(d.tv_sec)) * 1e9);
      nanosleep(&d, nullptr);  // EINTR on SIGINT/SIGTERM: the loop then sees the stop flag
    }
    return s;
  }

 private:
  hal::Gpio& inner_;
  double speed_;
  bool started_ = false;
  double wall0_s_ = 0.0;
  std::uint64_t trace0_us_ = 0;
};

/// The HAL a loop runs on: the Linux devices or a replayed trace.
struct NodeHal {
  hal::Spi& spi;
  hal::I2c& i2c;
  hal::Gpio& gpio;
  hal::Clock& clock;
  /// The replay behind the HAL (nullptr on the devices): checked when the loop ends.
  const hal::replay::Replay* replay = nullptr;
  std::string replay_path;
};

/// A replayed run is good when the trace was followed to its end, or up to a stop (signal or
/// --max-ticks). False with `error` naming the trace line otherwise.
bool replay_finished(const NodeHal& h, bool stopped_early, std::string& error) {
  if (h.replay == nullptr) return true;
  const hal::replay::Replay& r = *h.replay;
  if (r.diverged()) {
    error = r.error();
    return false;
  }
  if (r.exhausted()) {
    error = r.error();
    return false;
  }
  if (!stopped_early && r.remaining() > 0) {
    error = r.finish_report();
    return false;
  }
  return true;
}

std::string replay_note(const NodeHal& h) {
  if (h.replay == nullptr) return "";
  return "; replayed " + std::to_string(h.replay->consumed()) + " of " +
         std::to_string(h.replay->consumed() + h.replay->remaining()) + " records of " +
         h.replay_path;
}

/// What closing a run found: the trace written, the replay followed.
struct RunEnd {
  bool trace_ok = true, replay_ok = true;
  std::string trace_error, replay_error;
};

/// After a loop (ok: it ran without error): a recording stopped early (signal, --max-ticks) gets
/// an end-of-trace wait on `int_line`, so that its replay stops there; the trace is closed; a
/// replay is checked (replay_finished).
RunEnd end_run(bool ok, bool stopped_early, bool recording, linux_node::TraceRecorder& rec,
               std::uint32_t int_line, const NodeHal& h) {
  RunEnd e;
  if (recording && stopped_early) {
    rec.end_of_source(int_line, app::ImuUnitParams{}.data_ready_timeout_us);
  }
  e.trace_ok = rec.close(e.trace_error);
  e.replay_ok = replay_finished(h, stopped_early || !ok, e.replay_error);
  return e;
}

/// Prints what failed; main's exit code.
int exit_code(bool ok, const std::string& error, const RunEnd& e) {
  if (!ok) std::fprintf(stderr, "bracelet: %s\n", error.c_str());
  if (!e.replay_ok) std::fprintf(stderr, "bracelet: %s\n", e.replay_error.c_str());
  if (!e.trace_ok) std::fprintf(stderr, "bracelet: %s\n", e.trace_error.c_str());
  return ok && e.trace_ok && e.replay_ok ? 0 : 1;
}

/// node.loop = imu on `h`. Exit code as main's.
int run_imu(const linux_node::NodeConfig& cfg, const std::string& config_path, const NodeHal& h,
            const std::string& record_path, std::uint64_t max_ticks) {
  std::string err;
  const bool on_spi = cfg.imu_bus == linux_node::ImuBus::kSpi;
  // Optional recording: wrappers between the loop and the backends.
  linux_node::TraceRecorder rec(h.clock);
  linux_node::RecordingSpi rspi(h.spi, rec);
  linux_node::RecordingI2c ri2c(h.i2c, rec);
  linux_node::RecordingGpio rgpio(h.gpio, rec);
  linux_node::RecordingClock rclock(h.clock, rec);
  const bool recording = !record_path.empty();
  if (recording) {
    char dev[160];
    if (on_spi) {
      std::snprintf(dev, sizeof dev, "mpu9250 bus=spi cs=%u int_line=%u device=%s gpio_offset=%u",
                    static_cast<unsigned>(kImuCs), static_cast<unsigned>(kImuIntLine),
                    cfg.imu_spi_device.c_str(), cfg.imu_int_offset);
    } else {
      std::snprintf(dev, sizeof dev,
                    "mpu9250 bus=i2c addr=0x%02x int_line=%u device=%s gpio_offset=%u",
                    static_cast<unsigned>(cfg.imu_i2c_address), static_cast<unsigned>(kImuIntLine),
                    cfg.imu_i2c_device.c_str(), cfg.imu_int_offset);
    }
    if (!rec.open(record_path, "bracelet (Linux) " + config_path, {dev}, err)) {
      std::fprintf(stderr, "bracelet: %s\n", err.c_str());
      return 1;
    }
  }
  hal::Spi& use_spi = recording ? static_cast<hal::Spi&>(rspi) : h.spi;
  hal::I2c& use_i2c = recording ? static_cast<hal::I2c&>(ri2c) : h.i2c;
  hal::Gpio& use_gpio = recording ? static_cast<hal::Gpio&>(rgpio) : h.gpio;
  hal::Clock& use_clock = recording ? static_cast<hal::Clock&>(rclock) : h.clock;
  mpu::Mpu9250 drv = on_spi ? mpu::Mpu9250(use_spi, kImuCs, use_clock)
                            : mpu::Mpu9250(use_i2c, cfg.imu_i2c_address, use_clock);

  std::FILE* out = open_output(cfg, config_path, false);
  if (!out) return 1;

  install_signals();

  linux_node::RunOptions opt;
  opt.out = out;
  opt.stop = &g_stop;
  opt.max_ticks = max_ticks;
  opt.orient_filter = cfg.orient_filter;
  linux_node::RunSummary sum;
  const bool ok = linux_node::run_imu_node(drv, use_gpio, use_clock, kImuIntLine, opt, sum, err);
  if (out != stdout) std::fclose(out);
  const RunEnd end =
      end_run(ok, sum.stopped_by_request || (max_ticks > 0 && sum.counters.ticks >= max_ticks),
              recording, rec, kImuIntLine, h);
  const auto& c = sum.counters;
  std::fprintf(stderr,
               "bracelet: %s; ticks %u, samples %u, missed data-ready %u, bus faults %u, "
               "stuck %u, saturated %u, clock steps back %u, recoveries %u%s%s%s\n",
               sum.stopped_by_request ? "stopped by signal" : "loop ended", c.ticks, c.samples,
               c.missed_data_ready, c.bus_faults, c.stuck, c.saturated, c.clock_backwards,
               c.recoveries, recording ? "; trace " : "", recording ? record_path.c_str() : "",
               replay_note(h).c_str());
  return exit_code(ok, err, end);
}

/// node.loop = arm on `h`. Exit code as main's.
int run_arm(const linux_node::NodeConfig& cfg, const std::string& config_path, const NodeHal& h,
            const std::string& record_path, std::uint64_t max_ticks) {
  std::string err;
  app::ArmNodeParams<double> prm;
  if (!linux_node::arm_node_params(cfg, prm, err)) {
    std::fprintf(stderr, "bracelet: %s (configuration %s)\n", err.c_str(), config_path.c_str());
    return 2;
  }
  linux_node::TraceRecorder rec(h.clock);
  linux_node::RecordingSpi rspi(h.spi, rec);
  linux_node::RecordingGpio rgpio(h.gpio, rec);
  linux_node::RecordingClock rclock(h.clock, rec);
  const bool recording = !record_path.empty();
  if (recording) {
    // host-sim's arm node replay reads this line (wiring, and the time mapping: t_s = t_us 1e-6).
    const std::string dev = std::string("arm-bench units=") + std::to_string(cfg.units) +
                            " mpu_cs=0,1 mpu_int_line=0,1 dw_cs=2,3 dw_irq_line=2,3 start_us=0 "
                            "t0_s=0";
    if (!rec.open(record_path, "bracelet (Linux) " + config_path, {dev}, err)) {
      std::fprintf(stderr, "bracelet: %s\n", err.c_str());
      return 1;
    }
  }
  hal::Spi& use_spi = recording ? static_cast<hal::Spi&>(rspi) : h.spi;
  hal::Gpio& use_gpio = recording ? static_cast<hal::Gpio&>(rgpio) : h.gpio;
  hal::Clock& use_clock = recording ? static_cast<hal::Clock&>(rclock) : h.clock;

  dw1000::TagParams tp;
  tp.n_anchors = kAnchorsMax;
  for (int a = 0; a < kAnchorsMax; ++a) tp.anchors[a] = cfg.anchors[static_cast<std::size_t>(a)].id;
  std::unique_ptr<mpu::Mpu9250> imu[2];
  std::unique_ptr<dw1000::Dw1000> dw[2];
  std::unique_ptr<dw1000::TwrTag> tag[2];
  app::UnitHardware hw[2];
  for (int u = 0; u < cfg.units; ++u) {
    dw1000::Config dc;
    dc.spi_cs = kArmDwCs[u];
    dc.irq_line = kArmDwIrq[u];
    dc.short_address = cfg.unit[u].tag_address;
    imu[u] = std::make_unique<mpu::Mpu9250>(use_spi, kArmMpuCs[u], use_clock);
    dw[u] = std::make_unique<dw1000::Dw1000>(use_spi, use_gpio, use_clock, dc);
    tag[u] = std::make_unique<dw1000::TwrTag>(*dw[u], use_clock, tp);
    hw[u] = {imu[u].get(), kArmMpuInt[u], dw[u].get(), tag[u].get(), kArmDwIrq[u]};
  }

  const bool binary = cfg.output_format == linux_node::OutputFormat::kBinary;
  std::FILE* out = open_output(cfg, config_path, binary);
  if (!out) return 1;
  install_signals();
  linux_node::RunOptions opt;
  opt.out = out;
  opt.stop = &g_stop;
  opt.max_ticks = max_ticks;
  linux_node::ArmRunSummary sum;
  const bool ok = linux_node::run_arm_node(hw, cfg.units, use_gpio, use_clock, prm,
                                           cfg.output_format, opt, sum, err);
  if (out != stdout) std::fclose(out);
  const RunEnd end =
      end_run(ok, sum.stopped_by_request || (max_ticks > 0 && sum.records >= max_ticks), recording,
              rec, kArmMpuInt[0], h);
  const app::ArmNodeCounters& c = sum.counters;
  std::fprintf(stderr,
               "bracelet: %s; %s, %d units; ticks %u (%u without a sample of every unit), "
               "UWB rounds %u/%u, fixes %u/%u, filter faults %u%s%s%s\n",
               sum.stopped_by_request ? "stopped by signal" : "loop ended", cfg.method.c_str(),
               cfg.units, c.ticks, c.ticks_without_sample, c.rounds_done[0], c.rounds_done[1],
               c.uwb_fixes[0], c.uwb_fixes[1], c.filter_faults, recording ? "; trace " : "",
               recording ? record_path.c_str() : "", replay_note(h).c_str());
  return exit_code(ok, err, end);
}

/// Opens the devices of node.loop = imu. False after printing why (the key and the file named).
bool open_imu_devices(const linux_node::NodeConfig& cfg, const std::string& config_path,
                      lx::SpidevSpi& spi, lx::I2cDev& i2c, lx::GpiodGpio& gpio) {
  std::string err;
  const bool on_spi = cfg.imu_bus == linux_node::ImuBus::kSpi;
  if ((on_spi ? !spi.open(kImuCs, cfg.imu_spi_device, cfg.imu_spi_mode, err)
              : !i2c.open(cfg.imu_i2c_device, err)) ||
      !gpio.open_chip(cfg.gpio_chip, err) ||
      !gpio.add_edge_input(kImuIntLine, cfg.imu_int_offset, hal::Edge::kRising, err) ||
      (cfg.has_uwb_reset && !gpio.add_output(kUwbResetLine, cfg.uwb_reset_offset, true, err))) {
    std::fprintf(stderr, "bracelet: %s (configuration %s)\n", err.c_str(), config_path.c_str());
    return false;
  }
  return true;
}

/// Opens the devices of node.loop = arm. False after printing why.
bool open_arm_devices(const linux_node::NodeConfig& cfg, const std::string& config_path,
                      lx::SpidevSpi& spi, lx::GpiodGpio& gpio) {
  std::string err;
  if (!gpio.open_chip(cfg.gpio_chip, err)) {
    std::fprintf(stderr, "bracelet: gpio.chip: %s (configuration %s)\n", err.c_str(),
                 config_path.c_str());
    return false;
  }
  for (int u = 0; u < cfg.units; ++u) {
    const linux_node::UnitConfig& uc = cfg.unit[u];
    const std::string sec = u == 0 ? "upper_arm" : "forearm";
    const char* key = "";
    bool ok = true;
    if (ok && !(ok = spi.open(kArmMpuCs[u], uc.mpu_spi_device, uc.mpu_spi_mode, err)))
      key = "mpu_spi_device";
    if (ok && !(ok = spi.open(kArmDwCs[u], uc.dw_spi_device, 0, err))) key = "dw_spi_device";
    if (ok &&
        !(ok = gpio.add_edge_input(kArmMpuInt[u], uc.mpu_int_offset, hal::Edge::kRising, err)))
      key = "mpu_int";
    if (ok && !(ok = gpio.add_edge_input(kArmDwIrq[u], uc.dw_irq_offset, hal::Edge::kRising, err)))
      key = "dw_irq";
    if (ok && uc.has_dw_reset &&
        !(ok = gpio.add_output(kArmDwReset[u], uc.dw_reset_offset, true, err)))
      key = "dw_reset";
    if (!ok) {
      std::fprintf(stderr, "bracelet: %s.%s: %s (configuration %s)\n", sec.c_str(), key,
                   err.c_str(), config_path.c_str());
      return false;
    }
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  std::string config_path, record_path, replay_path;
  std::uint64_t max_ticks = 0;
  double replay_speed = 0.0;  // 0: as fast as the loop runs
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if ((a == "--config" || a == "--record" || a == "--replay" || a == "--replay-speed" ||
         a == "--max-ticks") &&
        i + 1 < argc) {
      const char* v = argv[++i];
      if (a == "--config") {
        config_path = v;
      } else if (a == "--record") {
        record_path = v;
      } else if (a == "--replay") {
        replay_path = v;
      } else if (a == "--replay-speed") {
        if (!hal::text::parse_number(v, replay_speed) || !(replay_speed > 0.0)) {
          std::fprintf(stderr, "bracelet: --replay-speed '%s' is not a number > 0\n", v);
          return 2;
        }
      } else if (!hal::text::parse_u64(v, max_ticks)) {
        // Digits only: strtoull alone takes "-1" for 2^64 - 1 and " 5" for 5.
        std::fprintf(stderr, "bracelet: --max-ticks '%s' is not a count 0..2^64-1\n", v);
        return 2;
      }
    } else if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    } else {
      std::fprintf(stderr, "bracelet: unknown or incomplete argument '%s'\n%s", a.c_str(), kUsage);
      return 2;
    }
  }
  if (config_path.empty()) {
    std::fputs(kUsage, stderr);
    return 2;
  }
  if (!record_path.empty() && !replay_path.empty()) {
    std::fprintf(stderr,
                 "bracelet: --record and --replay together: the replay is a trace "
                 "already\n");
    return 2;
  }
  if (replay_speed > 0.0 && replay_path.empty()) {
    std::fprintf(stderr, "bracelet: --replay-speed needs --replay\n");
    return 2;
  }
  linux_node::NodeConfig cfg;
  std::string err;
  if (!linux_node::load_config(config_path, cfg, err)) {
    std::fprintf(stderr, "bracelet: %s\n", err.c_str());
    return 2;
  }
  for (const std::string& w : cfg.warnings)
    std::fprintf(stderr, "bracelet: warning: %s\n", w.c_str());
  const bool arm = cfg.loop == linux_node::NodeLoop::kArm;

  if (!replay_path.empty()) {
    hal::replay::Trace trace;
    if (!hal::replay::load_trace(replay_path, trace, err)) {
      std::fprintf(stderr, "bracelet: %s\n", err.c_str());
      return 1;
    }
    hal::replay::Replay replay(trace, replay_path);
    PacedGpio paced(replay.gpio(), replay_speed > 0.0 ? replay_speed : 1.0);
    hal::Gpio& gpio = replay_speed > 0.0 ? static_cast<hal::Gpio&>(paced) : replay.gpio();
    const NodeHal h{replay.spi(), replay.i2c(), gpio, replay.clock(), &replay, replay_path};
    return arm ? run_arm(cfg, config_path, h, record_path, max_ticks)
               : run_imu(cfg, config_path, h, record_path, max_ticks);
  }

  lx::SpidevSpi spi;
  lx::I2cDev i2c;
  lx::GpiodGpio gpio;
  lx::LinuxClock clock;
  if (arm ? !open_arm_devices(cfg, config_path, spi, gpio)
          : !open_imu_devices(cfg, config_path, spi, i2c, gpio)) {
    return 1;
  }
  const NodeHal h{spi, i2c, gpio, clock, nullptr, ""};
  return arm ? run_arm(cfg, config_path, h, record_path, max_ticks)
             : run_imu(cfg, config_path, h, record_path, max_ticks);
}
