// bracelet: the node on a Linux single-board computer, the loops of firmware/app; see
// bracelet/linux/config.hpp for the file. node.loop = imu: the MPU-9250 on spidev or i2c-dev, its
// INT line through libgpiod (ImuNode). node.loop = arm: one or two units, each an MPU-9250 and a
// DW1000 tag on spidev, their INT/IRQ lines through libgpiod (ArmNode). The arm loop's HAL wiring
// is host-sim's ArmBench's (the recorded trace replays there): SPI chip selects 0/1 the MPU-9250
// of the upper arm/forearm, 2/3 their DW1000; GPIO lines 0/1 the MPU-9250 INT, 2/3 the DW1000 IRQ,
// 4/5 the DW1000 RSTn.
//
//   bracelet --config FILE [--record TRACE] [--max-ticks N]
//
// SIGINT/SIGTERM end the loop after the current tick; the output and the trace are then closed
// (the trace with its `end` line, so host-sim replay accepts it). Exit: 0 ok, 1 runtime error
// (device, init, write), 2 usage or configuration error.
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>

#include "bracelet/dw1000/dw1000.hpp"
#include "bracelet/dw1000/twr.hpp"
#include "bracelet/hal/linux/linux_hal.hpp"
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
    "usage: bracelet --config FILE [--record TRACE] [--max-ticks N]\n"
    "  --config     the node's configuration (bracelet/linux/config.hpp documents the keys)\n"
    "  --record     write every HAL call to TRACE (hal/replay/TRACE_FORMAT.md)\n"
    "  --max-ticks  stop after N ticks (default: until SIGINT/SIGTERM)\n";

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

/// node.loop = arm. Exit code as main's.
int run_arm(const linux_node::NodeConfig& cfg, const std::string& config_path,
            const std::string& record_path, std::uint64_t max_ticks) {
  std::string err;
  app::ArmNodeParams<double> prm;
  if (!linux_node::arm_node_params(cfg, prm, err)) {
    std::fprintf(stderr, "bracelet: %s (configuration %s)\n", err.c_str(), config_path.c_str());
    return 2;
  }
  lx::SpidevSpi spi;
  lx::GpiodGpio gpio;
  lx::LinuxClock clock;
  if (!gpio.open_chip(cfg.gpio_chip, err)) {
    std::fprintf(stderr, "bracelet: gpio.chip: %s (configuration %s)\n", err.c_str(),
                 config_path.c_str());
    return 1;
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
      return 1;
    }
  }

  linux_node::TraceRecorder rec(clock);
  linux_node::RecordingSpi rspi(spi, rec);
  linux_node::RecordingGpio rgpio(gpio, rec);
  linux_node::RecordingClock rclock(clock, rec);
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
  hal::Spi& use_spi = recording ? static_cast<hal::Spi&>(rspi) : spi;
  hal::Gpio& use_gpio = recording ? static_cast<hal::Gpio&>(rgpio) : gpio;
  hal::Clock& use_clock = recording ? static_cast<hal::Clock&>(rclock) : clock;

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
  if (recording && sum.stopped_by_request) {
    rec.end_of_source(kArmMpuInt[0], app::ImuUnitParams{}.data_ready_timeout_us);
  }
  std::string close_err;
  const bool trace_ok = rec.close(close_err);
  const app::ArmNodeCounters& c = sum.counters;
  std::fprintf(stderr,
               "bracelet: %s; %s, %d units; ticks %u (%u without a sample of every unit), "
               "UWB rounds %u/%u, fixes %u/%u, filter faults %u%s%s\n",
               sum.stopped_by_request ? "stopped by signal" : "loop ended", cfg.method.c_str(),
               cfg.units, c.ticks, c.ticks_without_sample, c.rounds_done[0], c.rounds_done[1],
               c.uwb_fixes[0], c.uwb_fixes[1], c.filter_faults, recording ? "; trace " : "",
               recording ? record_path.c_str() : "");
  if (!ok) std::fprintf(stderr, "bracelet: %s\n", err.c_str());
  if (!trace_ok) std::fprintf(stderr, "bracelet: %s\n", close_err.c_str());
  return ok && trace_ok ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  std::string config_path, record_path;
  std::uint64_t max_ticks = 0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if ((a == "--config" || a == "--record" || a == "--max-ticks") && i + 1 < argc) {
      const char* v = argv[++i];
      if (a == "--config")
        config_path = v;
      else if (a == "--record")
        record_path = v;
      else {
        // Digits only: strtoull alone takes "-1" for 2^64 - 1 and " 5" for 5.
        bool digits = *v != '\0';
        for (const char* c = v; *c != '\0'; ++c) digits = digits && *c >= '0' && *c <= '9';
        errno = 0;
        if (digits) max_ticks = std::strtoull(v, nullptr, 10);
        if (!digits || errno == ERANGE) {
          std::fprintf(stderr, "bracelet: --max-ticks '%s' is not a count 0..2^64-1\n", v);
          return 2;
        }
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
  linux_node::NodeConfig cfg;
  std::string err;
  if (!linux_node::load_config(config_path, cfg, err)) {
    std::fprintf(stderr, "bracelet: %s\n", err.c_str());
    return 2;
  }
  for (const std::string& w : cfg.warnings)
    std::fprintf(stderr, "bracelet: warning: %s\n", w.c_str());
  if (cfg.loop == linux_node::NodeLoop::kArm)
    return run_arm(cfg, config_path, record_path, max_ticks);

  lx::SpidevSpi spi;
  lx::I2cDev i2c;
  lx::GpiodGpio gpio;
  lx::LinuxClock clock;
  const bool on_spi = cfg.imu_bus == linux_node::ImuBus::kSpi;
  if ((on_spi ? !spi.open(kImuCs, cfg.imu_spi_device, cfg.imu_spi_mode, err)
              : !i2c.open(cfg.imu_i2c_device, err)) ||
      !gpio.open_chip(cfg.gpio_chip, err) ||
      !gpio.add_edge_input(kImuIntLine, cfg.imu_int_offset, hal::Edge::kRising, err) ||
      (cfg.has_uwb_reset && !gpio.add_output(kUwbResetLine, cfg.uwb_reset_offset, true, err))) {
    std::fprintf(stderr, "bracelet: %s (configuration %s)\n", err.c_str(), config_path.c_str());
    return 1;
  }

  // Optional recording: wrappers between the loop and the backends.
  linux_node::TraceRecorder rec(clock);
  linux_node::RecordingSpi rspi(spi, rec);
  linux_node::RecordingI2c ri2c(i2c, rec);
  linux_node::RecordingGpio rgpio(gpio, rec);
  linux_node::RecordingClock rclock(clock, rec);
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
  hal::Spi& use_spi = recording ? static_cast<hal::Spi&>(rspi) : spi;
  hal::I2c& use_i2c = recording ? static_cast<hal::I2c&>(ri2c) : i2c;
  hal::Gpio& use_gpio = recording ? static_cast<hal::Gpio&>(rgpio) : gpio;
  hal::Clock& use_clock = recording ? static_cast<hal::Clock&>(rclock) : clock;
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
  if (recording && sum.stopped_by_request) {
    rec.end_of_source(kImuIntLine, app::ImuNodeParams{}.data_ready_timeout_us);
  }
  std::string close_err;
  const bool trace_ok = rec.close(close_err);
  const auto& c = sum.counters;
  std::fprintf(stderr,
               "bracelet: %s; ticks %u, samples %u, missed data-ready %u, bus faults %u, "
               "stuck %u, saturated %u, clock steps back %u, recoveries %u%s%s\n",
               sum.stopped_by_request ? "stopped by signal" : "loop ended", c.ticks, c.samples,
               c.missed_data_ready, c.bus_faults, c.stuck, c.saturated, c.clock_backwards,
               c.recoveries, recording ? "; trace " : "", recording ? record_path.c_str() : "");
  if (!ok) std::fprintf(stderr, "bracelet: %s\n", err.c_str());
  if (!trace_ok) std::fprintf(stderr, "bracelet: %s\n", close_err.c_str());
  return ok && trace_ok ? 0 : 1;
}
