// bracelet: the node on a Linux single-board computer (or a PC with a USB bridge), the loops of
// firmware/app; see bracelet/linux/config.hpp for the file and README.md beside this file for the
// wiring and the modes. node.loop = imu: the MPU-9250 on spidev, i2c-dev, a CP2130 or an MCP2221A,
// its INT line through libgpiod or its status polled (ImuNode). node.loop = arm: one or two units,
// each an MPU-9250 and a DW1000 tag on spidev or a CP2130 (ArmNode). The arm loop's HAL wiring is
// host-sim's ArmBench's (the recorded trace replays there): SPI chip selects 0/1 the MPU-9250 of
// the upper arm/forearm, 2/3 their DW1000; GPIO lines 0/1 the MPU-9250 INT, 2/3 the DW1000 IRQ,
// 4/5 the DW1000 RSTn.
//
//   bracelet --config FILE [--record TRACE | --replay TRACE [--replay-speed X]] [--max-ticks N]
//   bracelet --config FILE --calibrate mag|gyro|acc --out CAL.json [--unit upper_arm|forearm]
//            [--seconds S] [--max-ticks N] [--record TRACE]
//   bracelet --config FILE --check
//   bracelet --config FILE --print-config
//
// --replay runs the same loop, signals and outputs on a recorded trace (hal/replay) instead of the
// devices (spidev, i2c-dev, gpiod or a USB bridge): no device is opened, the configuration's device
// paths and bus.backend are not used (bus.data_ready is: a polled trace replays with poll). The
// trace must match the program's wiring, or the replay diverges (an error naming the trace line).
// SIGINT/SIGTERM (or --max-ticks) end the loop (or the calibration session) after the current
// tick; the output and the trace are then closed (the trace with an end-of-trace wait and its
// `end` line, so a replay stops there). Exit: 0 ok, 1 runtime error (device, init, write, a replay
// that diverged or ran out; --check: a device did not answer; --calibrate: no usable result), 2
// usage or configuration error.
#include <sys/stat.h>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <memory>
#include <string>
#include <vector>

#include "bracelet/app/polled_data_ready.hpp"
#include "bracelet/dw1000/dw1000.hpp"
#include "bracelet/dw1000/twr.hpp"
#include "bracelet/hal/linux/linux_hal.hpp"
#include "bracelet/hal/linux/udp_link.hpp"
#include "bracelet/hal/replay/replay.hpp"
#include "bracelet/hal/text/number.hpp"
#include "bracelet/hosted/calibration_file.hpp"
#include "bracelet/linux/calibrate.hpp"
#include "bracelet/linux/check.hpp"
#include "bracelet/linux/config.hpp"
#include "bracelet/linux/node_runner.hpp"
#include "bracelet/linux/trace_recorder.hpp"
#include "hardware.hpp"

namespace {

using namespace bracelet;
using namespace bracelet::linux_node;
namespace lx = bracelet::hal::linux_backend;
namespace mpu = bracelet::drivers::mpu9250;

volatile std::sig_atomic_t g_stop = 0;
extern "C" void on_signal(int) {
  g_stop = 1;
}

const char kUsage[] =
    "usage: bracelet --config FILE [--record TRACE | --replay TRACE [--replay-speed X]]\n"
    "                [--max-ticks N]\n"
    "       bracelet --config FILE --calibrate mag|gyro|acc --out CAL.json\n"
    "                [--unit upper_arm|forearm] [--seconds S] [--max-ticks N] [--record TRACE]\n"
    "       bracelet --config FILE --check\n"
    "       bracelet --config FILE --print-config\n"
    "  --config        the node's configuration (bracelet/linux/config.hpp documents the keys)\n"
    "  --record        write every HAL call to TRACE (hal/replay/TRACE_FORMAT.md)\n"
    "  --replay        run the loop on a recorded TRACE (.xz/.gz or plain) instead of the\n"
    "                  devices: none is opened; the trace must match this program's wiring\n"
    "  --replay-speed  serve the trace's data-ready edges no faster than its own clock times X\n"
    "                  (1: as recorded; default: as fast as the loop runs)\n"
    "  --max-ticks     stop after N ticks (default: until SIGINT/SIGTERM or the trace's end)\n"
    "  --calibrate     a calibration session of one MPU-9250 instead of the loop: mag (turn it\n"
    "                  through all orientations), gyro (keep it still), acc (hold it still with\n"
    "                  each axis up and down); says how far it is every second and stops when it\n"
    "                  has enough; writes its section of CAL.json (the other sections of an\n"
    "                  existing file are kept)\n"
    "  --out           the calibration file (--calibrate)\n"
    "  --unit          node.loop = arm: whose MPU-9250 to calibrate, default upper_arm\n"
    "  --seconds       --calibrate: give up after S seconds (default: until enough or a signal)\n"
    "  --check         probe the devices (MPU-9250 WHO_AM_I and AK8963, one data-ready sample,\n"
    "                  DW1000 DEV_ID and init), say what answered, do not start the loop\n"
    "  --print-config  the effective configuration, every default written out\n"
    "firmware/linux/README.md: wiring, example configurations, the live output.\n";

struct Args {
  std::string config_path, record_path, out_path, replay_path;
  std::uint64_t max_ticks = 0;
  double replay_speed = 0.0;  // 0: as fast as the loop runs
  bool calibrate = false, check = false, print_config = false;
  app::CalibrationMode mode = app::CalibrationMode::kMag;
  int unit = 0;
  bool unit_given = false;
  double seconds = 0.0;
};

void install_signals() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART: a blocking wait returns, the loop sees the flag
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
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

/// The output of the records: stdout for output.path = -, else the file, created. Null after
/// printing why (naming the key and the configuration file).
std::FILE* open_output(const NodeConfig& cfg, const std::string& config_path, bool binary) {
  if (cfg.output_path == "-") return stdout;
  std::FILE* out = std::fopen(cfg.output_path.c_str(), binary ? "wb" : "w");
  if (!out) {
    std::fprintf(stderr, "bracelet: %s: cannot create (output.path in %s): %s\n",
                 cfg.output_path.c_str(), config_path.c_str(), std::strerror(errno));
  }
  return out;
}

/// [calibration]'s files (the IMU loop's in out[0]; the arm loop's per unit). False after
/// printing the file's error and the key.
bool load_calibrations(const NodeConfig& cfg, const std::string& config_path,
                       hosted::CalibrationFile (&out)[2], bool (&given)[2]) {
  const std::string paths[2] = {
      cfg.loop == NodeLoop::kArm ? cfg.calibration.unit_file[0] : cfg.calibration.file,
      cfg.calibration.unit_file[1]};
  const char* keys[2] = {cfg.loop == NodeLoop::kArm ? "calibration.upper_arm" : "calibration.file",
                         "calibration.forearm"};
  for (int i = 0; i < 2; ++i) {
    given[i] = !paths[i].empty();
    std::string err;
    if (given[i] && !hosted::load_calibration(paths[i], out[i], err)) {
      std::fprintf(stderr, "bracelet: %s (%s in %s)\n", err.c_str(), keys[i], config_path.c_str());
      return false;
    }
  }
  return true;
}

/// output.udp, opened. False after printing why.
bool open_udp(const NodeConfig& cfg, const std::string& config_path, lx::UdpLink& udp) {
  if (!cfg.udp.enabled()) return true;
  std::string err;
  if (udp.open(cfg.udp.host, cfg.udp.port, err)) return true;
  std::fprintf(stderr, "bracelet: output.udp: %s (configuration %s)\n", err.c_str(),
               config_path.c_str());
  return false;
}

void print_udp(const NodeConfig& cfg, const lx::UdpLink& udp) {
  if (!cfg.udp.enabled()) return;
  const auto& c = udp.counters();
  std::fprintf(stderr,
               "bracelet: UDP %s:%u: %llu sent, %llu dropped (send buffer full), %llu refused "
               "(nobody listening), %llu failed\n",
               cfg.udp.host.c_str(), static_cast<unsigned>(cfg.udp.port),
               static_cast<unsigned long long>(c.sent), static_cast<unsigned long long>(c.dropped),
               static_cast<unsigned long long>(c.refused),
               static_cast<unsigned long long>(c.failed));
}

/// The trace's `device` words for the data-ready of the configuration.
std::string data_ready_words(const NodeConfig& cfg) {
  if (cfg.bus.data_ready == DataReadyMode::kGpio) return "";
  return " data_ready=poll poll_interval_us=" + std::to_string(cfg.bus.poll_interval_us);
}

/// What one loop (or mode) runs on: the backends (the devices, or with --replay a recorded trace),
/// the recording wrappers when recording, the polled data-ready when configured.
struct Hal {
  explicit Hal(const NodeConfig& c) : cfg(c), rec(b.clock), rclock(b.clock, rec) {}
  // Opens the backends and the recording wrappers around them (exit code; 0 = ok).
  int open(const std::string& config_path) {
    std::string key, err;
    if (!open_backends(cfg, b, key, err)) {
      std::fprintf(stderr, "bracelet: %s: %s (configuration %s)\n", key.c_str(), err.c_str(),
                   config_path.c_str());
      return 1;
    }
    rspi = std::make_unique<RecordingSpi>(b.spi ? *b.spi : b.spidev, rec);
    ri2c = std::make_unique<RecordingI2c>(b.i2c ? *b.i2c : b.i2cdev, rec);
    rgpio = std::make_unique<RecordingGpio>(b.gpio ? *b.gpio : b.gpiod, rec);
    return 0;
  }
  // --replay: the trace at `path` instead of the devices, none opened (exit code; 0 = ok).
  // `speed` > 0 paces the data-ready edges (PacedGpio). Not recorded (main refuses --record).
  int open_replay(const std::string& path, double speed) {
    std::string err;
    if (!hal::replay::load_trace(path, trace, err)) {
      std::fprintf(stderr, "bracelet: %s\n", err.c_str());
      return 1;
    }
    replay = std::make_unique<hal::replay::Replay>(trace, path);
    replay_path = path;
    if (speed > 0.0) paced = std::make_unique<PacedGpio>(replay->gpio(), speed);
    return 0;
  }
  hal::Spi& spi() {
    if (replay) return replay->spi();
    return recording ? static_cast<hal::Spi&>(*rspi) : *b.spi;
  }
  hal::I2c& i2c() {
    if (replay) return replay->i2c();
    return recording ? static_cast<hal::I2c&>(*ri2c) : *b.i2c;
  }
  hal::Clock& clock() {
    if (replay) return replay->clock();
    return recording ? static_cast<hal::Clock&>(rclock) : b.clock;
  }
  /// The Gpio of the loop: the polled data-ready (not recorded: its bus reads and sleeps are),
  /// else the gpiochip's lines (recorded) or the replay's (paced with --replay-speed).
  hal::Gpio& gpio() {
    if (poll) return *poll;
    if (replay) return paced ? static_cast<hal::Gpio&>(*paced) : replay->gpio();
    return recording ? static_cast<hal::Gpio&>(*rgpio) : *b.gpio;
  }
  void make_poll() {
    if (cfg.bus.data_ready == DataReadyMode::kPoll) {
      poll = std::make_unique<app::PolledDataReady>(clock(), cfg.bus.poll_interval_us);
    }
  }

  const NodeConfig& cfg;
  Backends b;
  TraceRecorder rec;
  RecordingClock rclock;
  std::unique_ptr<RecordingSpi> rspi;
  std::unique_ptr<RecordingI2c> ri2c;
  std::unique_ptr<RecordingGpio> rgpio;
  std::unique_ptr<app::PolledDataReady> poll;
  bool recording = false;
  // --replay: the trace, the replay serving it (nullptr on the devices) and its pacing.
  hal::replay::Trace trace;
  std::unique_ptr<hal::replay::Replay> replay;
  std::unique_ptr<PacedGpio> paced;
  std::string replay_path;
};

/// Opens `h` on the devices, or on the trace of --replay. Exit code; 0 = ok.
int open_hal(Hal& h, const std::string& config_path, const std::string& replay_path,
             double replay_speed) {
  return replay_path.empty() ? h.open(config_path) : h.open_replay(replay_path, replay_speed);
}

/// A replayed run is good when the trace was followed to its end, or up to a stop (signal or
/// --max-ticks). False with `error` naming the trace line otherwise.
bool replay_finished(const Hal& h, bool stopped_early, std::string& error) {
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

std::string replay_note(const Hal& h) {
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
RunEnd end_run(bool ok, bool stopped_early, Hal& h, std::uint32_t int_line) {
  RunEnd e;
  if (h.recording && stopped_early) {
    h.rec.end_of_source(int_line, app::ImuUnitParams{}.data_ready_timeout_us);
  }
  e.trace_ok = h.rec.close(e.trace_error);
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

/// The MPU-9250 at HAL chip select `cs` (the arm loop's units, or imu.bus = spi) or at
/// imu.i2c_address (imu.bus = i2c), its INT latched when data-ready is polled.
mpu::Mpu9250 imu_driver(const NodeConfig& cfg, Hal& h, std::uint8_t cs) {
  mpu::Config mc;
  mc.latch_int = cfg.bus.data_ready == DataReadyMode::kPoll;
  if (cfg.loop == NodeLoop::kArm || cfg.imu_bus == ImuBus::kSpi) {
    return mpu::Mpu9250(h.spi(), cs, h.clock(), mc);
  }
  return mpu::Mpu9250(h.i2c(), cfg.imu_i2c_address, h.clock(), mc);
}

/// The records' outputs of a loop: output.path (stdout for -) and output.udp, with the signals
/// installed. open() is false after printing why.
struct Outputs {
  std::FILE* out = nullptr;
  lx::UdpLink udp;
  Outputs() = default;
  Outputs(const Outputs&) = delete;
  Outputs& operator=(const Outputs&) = delete;
  ~Outputs() { close(); }
  bool open(const NodeConfig& cfg, const std::string& config_path, bool binary, RunOptions& opt) {
    out = open_output(cfg, config_path, binary);
    if (!out || !open_udp(cfg, config_path, udp)) return false;
    install_signals();
    opt.out = out;
    opt.stop = &g_stop;
    opt.udp = cfg.udp.enabled() ? &udp : nullptr;
    opt.udp_format = cfg.udp.format;
    return true;
  }
  void close() {
    if (out && out != stdout) std::fclose(out);
    out = nullptr;
  }
};

/// After init: a warning when the calibration file `key` names holds another sensor's calibration.
void warn_other_sensor(const mpu::Mpu9250& drv, const hosted::CalibrationFile& cal,
                       const char* key) {
  const std::string id = hosted::sensor_id_from_chip(drv.who_am_i(), drv.mag_asa_raw());
  if (!cal.sensor.empty() && cal.sensor != id) {
    std::fprintf(stderr,
                 "bracelet: warning: %s is sensor %s's calibration, the MPU-9250 found is %s\n",
                 key, cal.sensor.c_str(), id.c_str());
  }
}

/// The IMU loop's device line for the trace.
std::string imu_device_line(const NodeConfig& cfg) {
  char dev[200];
  const bool on_spi = cfg.imu_bus == ImuBus::kSpi;
  const std::string where = cfg.bus.backend == BusBackend::kSpidev
                                ? (on_spi ? cfg.imu_spi_device : cfg.imu_i2c_device)
                                : std::string(to_string(cfg.bus.backend));
  if (on_spi) {
    std::snprintf(dev, sizeof dev, "mpu9250 bus=spi cs=%u int_line=%u device=%s gpio_offset=%u",
                  static_cast<unsigned>(kImuCs), static_cast<unsigned>(kImuIntLine), where.c_str(),
                  cfg.imu_int_offset);
  } else {
    std::snprintf(dev, sizeof dev,
                  "mpu9250 bus=i2c addr=0x%02x int_line=%u device=%s gpio_offset=%u",
                  static_cast<unsigned>(cfg.imu_i2c_address), static_cast<unsigned>(kImuIntLine),
                  where.c_str(), cfg.imu_int_offset);
  }
  return dev + data_ready_words(cfg);
}

/// node.loop = arm. Exit code as main's.
int run_arm(const NodeConfig& cfg, const Args& args, const hosted::CalibrationFile (&cal)[2],
            const bool (&has_cal)[2]) {
  const std::string& config_path = args.config_path;
  const std::string& record_path = args.record_path;
  const std::uint64_t max_ticks = args.max_ticks;
  std::string err;
  app::ArmNodeParams<double> prm;
  if (!arm_node_params(cfg, prm, err)) {
    std::fprintf(stderr, "bracelet: %s (configuration %s)\n", err.c_str(), config_path.c_str());
    return 2;
  }
  Hal h(cfg);
  if (const int rc = open_hal(h, config_path, args.replay_path, args.replay_speed)) return rc;
  h.recording = !record_path.empty();
  std::vector<std::string> cal_lines;
  for (int u = 0; u < cfg.units; ++u) {
    if (has_cal[u]) {
      cal_lines.push_back(std::string(u == 0 ? "upper_arm " : "forearm ") +
                          hosted::calibration_trace_text(hosted::to_driver(cal[u]), cal[u].sensor));
    }
  }
  if (h.recording) {
    // host-sim's arm node replay reads this line (wiring, and the time mapping: t_s = t_us 1e-6).
    const std::string dev = std::string("arm-bench units=") + std::to_string(cfg.units) +
                            " mpu_cs=0,1 mpu_int_line=0,1 dw_cs=2,3 dw_irq_line=2,3 start_us=0 "
                            "t0_s=0" +
                            data_ready_words(cfg);
    if (!h.rec.open(record_path, "bracelet (Linux) " + config_path, {dev}, err, cal_lines)) {
      std::fprintf(stderr, "bracelet: %s\n", err.c_str());
      return 1;
    }
  }
  h.make_poll();

  dw1000::TagParams tp;
  tp.n_anchors = app::kNodeAnchors;
  for (int a = 0; a < app::kNodeAnchors; ++a) {
    tp.anchors[a] = cfg.anchors[static_cast<std::size_t>(a)].id;
  }
  std::unique_ptr<mpu::Mpu9250> imu[2];
  std::unique_ptr<dw1000::Dw1000> dw[2];
  std::unique_ptr<dw1000::TwrTag> tag[2];
  app::UnitHardware hw[2];
  for (int u = 0; u < cfg.units; ++u) {
    dw1000::Config dc;
    dc.spi_cs = kArmDwCs[u];
    dc.irq_line = kArmDwIrq[u];
    dc.short_address = cfg.unit[u].tag_address;
    imu[u] = std::make_unique<mpu::Mpu9250>(imu_driver(cfg, h, kArmMpuCs[u]));
    if (has_cal[u]) imu[u]->set_calibration(hosted::to_driver(cal[u]));
    dw[u] = std::make_unique<dw1000::Dw1000>(h.spi(), h.gpio(), h.clock(), dc);
    tag[u] = std::make_unique<dw1000::TwrTag>(*dw[u], h.clock(), tp);
    hw[u] = {imu[u].get(), kArmMpuInt[u], dw[u].get(), tag[u].get(), kArmDwIrq[u]};
    if (h.poll) {
      h.poll->add_mpu9250(kArmMpuInt[u], *imu[u]);
      h.poll->add_dw1000(kArmDwIrq[u], *dw[u]);
    }
  }

  RunOptions opt;
  Outputs o;
  if (!o.open(cfg, config_path, cfg.output_format == OutputFormat::kBinary, opt)) return 1;
  opt.max_ticks = max_ticks;
  opt.after_init = [&] {
    for (int u = 0; u < cfg.units; ++u) {
      if (has_cal[u]) {
        warn_other_sensor(*imu[u], cal[u],
                          u == 0 ? "calibration.upper_arm" : "calibration.forearm");
      }
    }
  };
  ArmRunSummary sum;
  const bool ok =
      run_arm_node(hw, cfg.units, h.gpio(), h.clock(), prm, cfg.output_format, opt, sum, err);
  o.close();
  const RunEnd end = end_run(
      ok, sum.stopped_by_request || (max_ticks > 0 && sum.records >= max_ticks), h, kArmMpuInt[0]);
  const app::ArmNodeCounters& c = sum.counters;
  std::fprintf(stderr,
               "bracelet: %s; %s, %d units; ticks %u (%u without a sample of every unit), "
               "UWB rounds %u/%u, fixes %u/%u, filter faults %u%s%s%s\n",
               sum.stopped_by_request ? "stopped by signal" : "loop ended", cfg.method.c_str(),
               cfg.units, c.ticks, c.ticks_without_sample, c.rounds_done[0], c.rounds_done[1],
               c.uwb_fixes[0], c.uwb_fixes[1], c.filter_faults, h.recording ? "; trace " : "",
               h.recording ? record_path.c_str() : "", replay_note(h).c_str());
  print_udp(cfg, o.udp);
  return exit_code(ok, err, end);
}

/// node.loop = imu.
int run_imu(const NodeConfig& cfg, const Args& args, const hosted::CalibrationFile* cal) {
  const std::string& config_path = args.config_path;
  const std::string& record_path = args.record_path;
  const std::uint64_t max_ticks = args.max_ticks;
  std::string err;
  Hal h(cfg);
  if (const int rc = open_hal(h, config_path, args.replay_path, args.replay_speed)) return rc;
  h.recording = !record_path.empty();
  if (h.recording) {
    std::vector<std::string> cal_lines;
    if (cal) {
      cal_lines.push_back("mpu9250 " +
                          hosted::calibration_trace_text(hosted::to_driver(*cal), cal->sensor));
    }
    if (!h.rec.open(record_path, "bracelet (Linux) " + config_path, {imu_device_line(cfg)}, err,
                    cal_lines)) {
      std::fprintf(stderr, "bracelet: %s\n", err.c_str());
      return 1;
    }
  }
  h.make_poll();
  mpu::Mpu9250 drv = imu_driver(cfg, h, kImuCs);
  if (cal) drv.set_calibration(hosted::to_driver(*cal));
  if (h.poll) h.poll->add_mpu9250(kImuIntLine, drv);

  RunOptions opt;
  Outputs o;
  if (!o.open(cfg, config_path, false, opt)) return 1;
  opt.max_ticks = max_ticks;
  opt.orient_filter = cfg.orient_filter;
  opt.after_init = [&] {
    if (cal) warn_other_sensor(drv, *cal, "calibration.file");
  };
  RunSummary sum;
  const bool ok = run_imu_node(drv, h.gpio(), h.clock(), kImuIntLine, opt, sum, err);
  o.close();
  const RunEnd end =
      end_run(ok, sum.stopped_by_request || (max_ticks > 0 && sum.counters.ticks >= max_ticks), h,
              kImuIntLine);
  const auto& c = sum.counters;
  std::fprintf(stderr,
               "bracelet: %s; ticks %u, samples %u, missed data-ready %u, bus faults %u, "
               "stuck %u, saturated %u, clock steps back %u, recoveries %u%s%s%s\n",
               sum.stopped_by_request ? "stopped by signal" : "loop ended", c.ticks, c.samples,
               c.missed_data_ready, c.bus_faults, c.stuck, c.saturated, c.clock_backwards,
               c.recoveries, h.recording ? "; trace " : "", h.recording ? record_path.c_str() : "",
               replay_note(h).c_str());
  print_udp(cfg, o.udp);
  return exit_code(ok, err, end);
}

/// --calibrate: the session on one MPU-9250 (the IMU loop's, or the arm loop's unit --unit).
int run_calibrate(const NodeConfig& cfg, const Args& a) {
  std::string err;
  Hal h(cfg);
  if (const int rc = h.open(a.config_path)) return rc;
  h.recording = !a.record_path.empty();
  const bool arm = cfg.loop == NodeLoop::kArm;
  if (arm && a.unit >= cfg.units) {
    std::fprintf(stderr, "bracelet: --unit forearm: the configuration has node.units = 1\n");
    return 2;
  }
  const std::uint32_t int_line = arm ? kArmMpuInt[a.unit] : kImuIntLine;
  if (h.recording) {
    // The trace of a calibration session replays like an IMU loop's (the same waits and reads).
    std::string dev = imu_device_line(cfg);
    if (arm) {
      dev = "mpu9250 bus=spi cs=" + std::to_string(kArmMpuCs[a.unit]) +
            " int_line=" + std::to_string(int_line) + data_ready_words(cfg);
    }
    if (!h.rec.open(a.record_path,
                    std::string("bracelet (Linux) --calibrate ") + app::to_string(a.mode) + " " +
                        a.config_path,
                    {dev}, err)) {
      std::fprintf(stderr, "bracelet: %s\n", err.c_str());
      return 1;
    }
  }
  h.make_poll();
  mpu::Mpu9250 drv = imu_driver(cfg, h, arm ? kArmMpuCs[a.unit] : kImuCs);
  if (h.poll) h.poll->add_mpu9250(int_line, drv);
  install_signals();
  CalibrateOptions opt;
  opt.mode = a.mode;
  opt.int_line = int_line;
  opt.progress = stderr;
  opt.stop = &g_stop;
  opt.max_ticks = a.max_ticks;
  opt.max_seconds = a.seconds;
  CalibrateResult res;
  const bool ran = run_calibration(drv, h.gpio(), h.clock(), opt, res, err);
  const RunEnd end = end_run(
      ran, res.stopped_by_request || (a.max_ticks > 0 && res.ticks >= a.max_ticks), h, int_line);
  if (!end.trace_ok) std::fprintf(stderr, "bracelet: %s\n", end.trace_error.c_str());
  if (!ran) {
    std::fprintf(stderr, "bracelet: %s\n", err.c_str());
    return 1;
  }
  std::fprintf(stderr, "bracelet: calibrate %s: %s\n", app::to_string(a.mode), res.line.c_str());
  if (!res.usable) {
    std::fprintf(stderr, "bracelet: calibrate %s: not enough after %llu ticks%s; %s not written\n",
                 app::to_string(a.mode), static_cast<unsigned long long>(res.ticks),
                 res.stopped_by_request ? " (stopped by signal)" : "", a.out_path.c_str());
    return 1;
  }
  hosted::CalibrationFile base;
  struct stat st {};
  if (stat(a.out_path.c_str(), &st) == 0 && !hosted::load_calibration(a.out_path, base, err)) {
    std::fprintf(stderr, "bracelet: %s (the existing --out file is kept as it is)\n", err.c_str());
    return 1;
  }
  hosted::CalibrationFile found = res.section;
  found.date = hosted::utc_now_iso8601();
  found.source = std::string("bracelet --calibrate ") + app::to_string(a.mode) +
                 " (configuration " + a.config_path + ")";
  if (!base.sensor.empty() && base.sensor != found.sensor) {
    std::fprintf(stderr,
                 "bracelet: warning: %s held sensor %s's calibration; this is sensor %s (its "
                 "other sections are kept)\n",
                 a.out_path.c_str(), base.sensor.c_str(), found.sensor.c_str());
  }
  if (!hosted::save_calibration(a.out_path, hosted::merge_calibration(base, found), err)) {
    std::fprintf(stderr, "bracelet: %s\n", err.c_str());
    return 1;
  }
  std::fprintf(stderr, "bracelet: calibrate %s: wrote %s (sensor %s)\n", app::to_string(a.mode),
               a.out_path.c_str(), found.sensor.c_str());
  return 0;
}

/// --check.
int run_check(const NodeConfig& cfg, const std::string& config_path,
              const hosted::CalibrationFile (&cal)[2], const bool (&has_cal)[2]) {
  Hal h(cfg);
  if (const int rc = h.open(config_path)) return rc;
  h.make_poll();
  std::printf("bracelet --check %s: bus %s, data-ready %s\n", config_path.c_str(),
              to_string(cfg.bus.backend), to_string(cfg.bus.data_ready));
  bool all = true;
  if (cfg.loop == NodeLoop::kImu) {
    mpu::Mpu9250 drv = imu_driver(cfg, h, kImuCs);
    if (h.poll) h.poll->add_mpu9250(kImuIntLine, drv);
    std::string line;
    all =
        check_mpu9250(drv, h.gpio(), h.clock(), kImuIntLine, has_cal[0] ? &cal[0] : nullptr, line);
    std::printf("  imu: %s\n", line.c_str());
  } else {
    for (int u = 0; u < cfg.units; ++u) {
      mpu::Mpu9250 drv = imu_driver(cfg, h, kArmMpuCs[u]);
      dw1000::Config dc;
      dc.spi_cs = kArmDwCs[u];
      dc.irq_line = kArmDwIrq[u];
      dw1000::Dw1000 dw(h.spi(), h.gpio(), h.clock(), dc);
      if (h.poll) {
        h.poll->add_mpu9250(kArmMpuInt[u], drv);
        h.poll->add_dw1000(kArmDwIrq[u], dw);
      }
      std::string a, b;
      const bool ok_imu =
          check_mpu9250(drv, h.gpio(), h.clock(), kArmMpuInt[u], has_cal[u] ? &cal[u] : nullptr, a);
      const bool ok_dw = check_dw1000(dw, b);
      std::printf("  %s: %s\n  %s: %s\n", u == 0 ? "upper_arm" : "forearm", a.c_str(),
                  u == 0 ? "upper_arm" : "forearm", b.c_str());
      all = all && ok_imu && ok_dw;
    }
  }
  std::printf("bracelet --check: %s\n", all ? "every device answered" : "a device did not answer");
  return all ? 0 : 1;
}

int parse_args(int argc, char** argv, Args& a) {
  for (int i = 1; i < argc; ++i) {
    const std::string s = argv[i];
    const bool takes = s == "--config" || s == "--record" || s == "--max-ticks" ||
                       s == "--calibrate" || s == "--out" || s == "--unit" || s == "--seconds" ||
                       s == "--replay" || s == "--replay-speed";
    if (takes && i + 1 < argc) {
      const char* v = argv[++i];
      if (s == "--config") {
        a.config_path = v;
      } else if (s == "--record") {
        a.record_path = v;
      } else if (s == "--replay") {
        a.replay_path = v;
      } else if (s == "--replay-speed") {
        if (!hal::text::parse_number(v, a.replay_speed) || !(a.replay_speed > 0.0)) {
          std::fprintf(stderr, "bracelet: --replay-speed '%s' is not a number > 0\n", v);
          return 2;
        }
      } else if (s == "--out") {
        a.out_path = v;
      } else if (s == "--calibrate") {
        a.calibrate = true;
        if (!app::parse_calibration_mode(v, a.mode)) {
          std::fprintf(stderr, "bracelet: --calibrate '%s' is not mag, gyro or acc\n", v);
          return 2;
        }
      } else if (s == "--unit") {
        if (!std::strcmp(v, "upper_arm") || !std::strcmp(v, "forearm")) {
          a.unit = std::strcmp(v, "forearm") == 0 ? 1 : 0;
          a.unit_given = true;
        } else {
          std::fprintf(stderr, "bracelet: --unit '%s' is not upper_arm or forearm\n", v);
          return 2;
        }
      } else if (s == "--seconds") {
        if (!hal::text::parse_number(v, a.seconds) || !(a.seconds > 0 && a.seconds < 1e6)) {
          std::fprintf(stderr, "bracelet: --seconds '%s' is not a duration in (0, 1e6) s\n", v);
          return 2;
        }
      } else if (!hal::text::parse_u64(v, a.max_ticks)) {
        // Digits only: strtoull alone takes "-1" for 2^64 - 1 and " 5" for 5.
        std::fprintf(stderr, "bracelet: --max-ticks '%s' is not a count 0..2^64-1\n", v);
        return 2;
      }
    } else if (s == "--check") {
      a.check = true;
    } else if (s == "--print-config") {
      a.print_config = true;
    } else if (s == "--help" || s == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    } else {
      std::fprintf(stderr, "bracelet: unknown or incomplete argument '%s'\n%s", s.c_str(), kUsage);
      return 2;
    }
  }
  if (a.config_path.empty()) {
    std::fputs(kUsage, stderr);
    return 2;
  }
  const int modes = (a.calibrate ? 1 : 0) + (a.check ? 1 : 0) + (a.print_config ? 1 : 0);
  if (modes > 1) {
    std::fprintf(stderr, "bracelet: --calibrate, --check and --print-config exclude each other\n");
    return 2;
  }
  if (a.calibrate != !a.out_path.empty()) {
    std::fprintf(stderr, "bracelet: --calibrate and --out CAL.json go together\n");
    return 2;
  }
  if (!a.calibrate && (a.seconds > 0 || a.unit_given)) {
    std::fprintf(stderr, "bracelet: --seconds and --unit go with --calibrate\n");
    return 2;
  }
  if (!a.record_path.empty() && !a.replay_path.empty()) {
    std::fprintf(stderr,
                 "bracelet: --record and --replay together: the replay is a trace "
                 "already\n");
    return 2;
  }
  if (a.replay_speed > 0.0 && a.replay_path.empty()) {
    std::fprintf(stderr, "bracelet: --replay-speed needs --replay\n");
    return 2;
  }
  if (!a.replay_path.empty() && (a.check || a.calibrate)) {
    std::fprintf(stderr, "bracelet: --replay runs the loop: not with --calibrate or --check\n");
    return 2;
  }
  return -1;
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  if (const int rc = parse_args(argc, argv, a); rc >= 0) return rc;
  NodeConfig cfg;
  std::string err;
  if (!load_config(a.config_path, cfg, err)) {
    std::fprintf(stderr, "bracelet: %s\n", err.c_str());
    return 2;
  }
  for (const std::string& w : cfg.warnings) {
    std::fprintf(stderr, "bracelet: warning: %s\n", w.c_str());
  }
  if (a.print_config) {
    std::printf("# bracelet --print-config %s: the effective configuration, defaults included\n%s",
                a.config_path.c_str(), format_config(cfg).c_str());
    return 0;
  }
  if (a.calibrate) return run_calibrate(cfg, a);
  hosted::CalibrationFile cal[2];
  bool has_cal[2] = {false, false};
  if (!load_calibrations(cfg, a.config_path, cal, has_cal)) return 2;
  if (a.check) return run_check(cfg, a.config_path, cal, has_cal);
  if (cfg.loop == NodeLoop::kArm) return run_arm(cfg, a, cal, has_cal);
  return run_imu(cfg, a, has_cal[0] ? &cal[0] : nullptr);
}
