// bracelet: the node on a Linux single-board computer (or a PC with a USB bridge), the loops of
// firmware/app; see bracelet/linux/config.hpp for the file and README.md beside this file for the
// wiring and the modes. node.loop = imu: the MPU-9250 on spidev, i2c-dev, a CP2130 or an MCP2221A,
// its INT line through libgpiod or its status polled (ImuNode). node.loop = arm: one or two units,
// each an MPU-9250 and a DW1000 tag on spidev or a CP2130 (ArmNode). The arm loop's HAL wiring is
// host-sim's ArmBench's (the recorded trace replays there): SPI chip selects 0/1 the MPU-9250 of
// the upper arm/forearm, 2/3 their DW1000; GPIO lines 0/1 the MPU-9250 INT, 2/3 the DW1000 IRQ,
// 4/5 the DW1000 RSTn.
//
//   bracelet --config FILE [--record TRACE] [--max-ticks N]
//   bracelet --config FILE --calibrate mag|gyro|acc --out CAL.json [--unit upper_arm|forearm]
//            [--seconds S] [--max-ticks N] [--record TRACE]
//   bracelet --config FILE --check
//   bracelet --config FILE --print-config
//
// SIGINT/SIGTERM end the loop (or the calibration session) after the current tick; the output and
// the trace are then closed (the trace with its `end` line, so host-sim replay accepts it). Exit:
// 0 ok, 1 runtime error (device, init, write; --check: a device did not answer; --calibrate: no
// usable result), 2 usage or configuration error.
#include <sys/stat.h>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "bracelet/app/polled_data_ready.hpp"
#include "bracelet/dw1000/dw1000.hpp"
#include "bracelet/dw1000/twr.hpp"
#include "bracelet/hal/linux/linux_hal.hpp"
#include "bracelet/hal/linux/udp_link.hpp"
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
    "usage: bracelet --config FILE [--record TRACE] [--max-ticks N]\n"
    "       bracelet --config FILE --calibrate mag|gyro|acc --out CAL.json\n"
    "                [--unit upper_arm|forearm] [--seconds S] [--max-ticks N] [--record TRACE]\n"
    "       bracelet --config FILE --check\n"
    "       bracelet --config FILE --print-config\n"
    "  --config        the node's configuration (bracelet/linux/config.hpp documents the keys)\n"
    "  --record        write every HAL call to TRACE (host-sim/trace/TRACE_FORMAT.md)\n"
    "  --max-ticks     stop after N ticks (default: until SIGINT/SIGTERM)\n"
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
  std::string config_path, record_path, out_path;
  std::uint64_t max_ticks = 0;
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

/// What one loop (or mode) runs on: the backends, the recording wrappers when recording, the
/// polled data-ready when configured.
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
  hal::Spi& spi() { return recording ? static_cast<hal::Spi&>(*rspi) : *b.spi; }
  hal::I2c& i2c() { return recording ? static_cast<hal::I2c&>(*ri2c) : *b.i2c; }
  hal::Clock& clock() { return recording ? static_cast<hal::Clock&>(rclock) : b.clock; }
  /// The Gpio of the loop: the polled data-ready (not recorded: its bus reads and sleeps are),
  /// else the gpiochip's lines (recorded).
  hal::Gpio& gpio() {
    if (poll) return *poll;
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
};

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
int run_arm(const NodeConfig& cfg, const std::string& config_path, const std::string& record_path,
            std::uint64_t max_ticks, const hosted::CalibrationFile (&cal)[2],
            const bool (&has_cal)[2]) {
  std::string err;
  app::ArmNodeParams<double> prm;
  if (!arm_node_params(cfg, prm, err)) {
    std::fprintf(stderr, "bracelet: %s (configuration %s)\n", err.c_str(), config_path.c_str());
    return 2;
  }
  Hal h(cfg);
  if (const int rc = h.open(config_path)) return rc;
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
  if (h.recording && sum.stopped_by_request) {
    h.rec.end_of_source(kArmMpuInt[0], app::ImuUnitParams{}.data_ready_timeout_us);
  }
  std::string close_err;
  const bool trace_ok = h.rec.close(close_err);
  const app::ArmNodeCounters& c = sum.counters;
  std::fprintf(stderr,
               "bracelet: %s; %s, %d units; ticks %u (%u without a sample of every unit), "
               "UWB rounds %u/%u, fixes %u/%u, filter faults %u%s%s\n",
               sum.stopped_by_request ? "stopped by signal" : "loop ended", cfg.method.c_str(),
               cfg.units, c.ticks, c.ticks_without_sample, c.rounds_done[0], c.rounds_done[1],
               c.uwb_fixes[0], c.uwb_fixes[1], c.filter_faults, h.recording ? "; trace " : "",
               h.recording ? record_path.c_str() : "");
  print_udp(cfg, o.udp);
  if (!ok) std::fprintf(stderr, "bracelet: %s\n", err.c_str());
  if (!trace_ok) std::fprintf(stderr, "bracelet: %s\n", close_err.c_str());
  return ok && trace_ok ? 0 : 1;
}

/// node.loop = imu.
int run_imu(const NodeConfig& cfg, const std::string& config_path, const std::string& record_path,
            std::uint64_t max_ticks, const hosted::CalibrationFile* cal) {
  std::string err;
  Hal h(cfg);
  if (const int rc = h.open(config_path)) return rc;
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
  if (h.recording && sum.stopped_by_request) {
    h.rec.end_of_source(kImuIntLine, app::ImuNodeParams{}.data_ready_timeout_us);
  }
  std::string close_err;
  const bool trace_ok = h.rec.close(close_err);
  const auto& c = sum.counters;
  std::fprintf(stderr,
               "bracelet: %s; ticks %u, samples %u, missed data-ready %u, bus faults %u, "
               "recoveries %u%s%s\n",
               sum.stopped_by_request ? "stopped by signal" : "loop ended", c.ticks, c.samples,
               c.missed_data_ready, c.bus_faults, c.recoveries, h.recording ? "; trace " : "",
               h.recording ? record_path.c_str() : "");
  print_udp(cfg, o.udp);
  if (!ok) std::fprintf(stderr, "bracelet: %s\n", err.c_str());
  if (!trace_ok) std::fprintf(stderr, "bracelet: %s\n", close_err.c_str());
  return ok && trace_ok ? 0 : 1;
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
  if (h.recording && res.stopped_by_request) {
    h.rec.end_of_source(int_line, app::ImuUnitParams{}.data_ready_timeout_us);
  }
  std::string close_err;
  if (!h.rec.close(close_err)) std::fprintf(stderr, "bracelet: %s\n", close_err.c_str());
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
                       s == "--calibrate" || s == "--out" || s == "--unit" || s == "--seconds";
    if (takes && i + 1 < argc) {
      const char* v = argv[++i];
      if (s == "--config") {
        a.config_path = v;
      } else if (s == "--record") {
        a.record_path = v;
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
        char* end = nullptr;
        a.seconds = std::strtod(v, &end);
        if (*v == '\0' || *end != '\0' || !(a.seconds > 0 && a.seconds < 1e6)) {
          std::fprintf(stderr, "bracelet: --seconds '%s' is not a duration in (0, 1e6) s\n", v);
          return 2;
        }
      } else {
        // Digits only: strtoull alone takes "-1" for 2^64 - 1 and " 5" for 5.
        bool digits = *v != '\0';
        for (const char* c = v; *c != '\0'; ++c) digits = digits && *c >= '0' && *c <= '9';
        errno = 0;
        if (digits) a.max_ticks = std::strtoull(v, nullptr, 10);
        if (!digits || errno == ERANGE) {
          std::fprintf(stderr, "bracelet: --max-ticks '%s' is not a count 0..2^64-1\n", v);
          return 2;
        }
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
  if (cfg.loop == NodeLoop::kArm) {
    return run_arm(cfg, a.config_path, a.record_path, a.max_ticks, cal, has_cal);
  }
  return run_imu(cfg, a.config_path, a.record_path, a.max_ticks, has_cal[0] ? &cal[0] : nullptr);
}
