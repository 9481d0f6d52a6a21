// The Linux program's parts on the host: the configuration parser (every error names the file,
// the line and the key), and `--record`: the loop recorded on host-sim's virtual MPU-9250 with
// the program's own trace writer, read back with host-sim's trace parser and replayed, gives the
// same orientations; a stop request ends the loop with the trace complete.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "armnode/node_runner.hpp"
#include "bracelet/dw1000/dw1000.hpp"
#include "bracelet/dw1000/twr.hpp"
#include "bracelet/linux/config.hpp"
#include "bracelet/linux/node_runner.hpp"
#include "bracelet/linux/trace_recorder.hpp"
#include "devices/mpu9250_bench.hpp"
#include "imu_node/node_run.hpp"
#include "sim/simulator.hpp"
#include "trace/replay.hpp"
#include "trace/trace.hpp"

namespace {

using namespace bracelet;
using linux_node::NodeConfig;

const char kGood[] =
    "# a forearm node\n"
    "[imu]\n"
    "bus = spi\n"
    "spi_device = /dev/spidev0.0\n"
    "spi_mode = 3\n"
    "[gpio]\n"
    "chip = /dev/gpiochip0\n"
    "imu_int = 17\n"
    "uwb_reset = 27\n"
    "[uwb]\n"
    "spi_device = /dev/spidev0.1\n"
    "[anchors]\n"
    "1 = 0 0 2.5\n"
    "2 = 4.0 0 2.5\n"
    "3 = 4.0 3.0 2.5\n"
    "4 = 0 3.0 1.0\n"
    "[arm]\n"
    "segment = upper_arm\n"
    "upper_arm_length_m = 0.31\n"
    "[output]\n"
    "path = /tmp/out.csv\n";

TEST(LinuxConfig, ParsesEveryKey) {
  NodeConfig c;
  std::string err;
  ASSERT_TRUE(linux_node::parse_config(kGood, "node.conf", c, err)) << err;
  EXPECT_EQ(c.imu_bus, linux_node::ImuBus::kSpi);
  EXPECT_EQ(c.imu_spi_device, "/dev/spidev0.0");
  EXPECT_EQ(c.imu_spi_mode, 3);
  EXPECT_EQ(c.gpio_chip, "/dev/gpiochip0");
  EXPECT_EQ(c.imu_int_offset, 17u);
  EXPECT_TRUE(c.has_uwb_reset);
  EXPECT_EQ(c.uwb_reset_offset, 27u);
  EXPECT_FALSE(c.has_uwb_irq);
  EXPECT_EQ(c.uwb_spi_device, "/dev/spidev0.1");
  ASSERT_EQ(c.anchors.size(), 4u);
  EXPECT_EQ(c.anchors[3].id, 4);
  EXPECT_DOUBLE_EQ(c.anchors[1].p_nav_m[0], 4.0);
  EXPECT_DOUBLE_EQ(c.anchors[3].p_nav_m[2], 1.0);
  EXPECT_EQ(c.arm_segment, linux_node::ArmSegment::kUpperArm);
  EXPECT_DOUBLE_EQ(c.upper_arm_length_m, 0.31);
  EXPECT_DOUBLE_EQ(c.forearm_length_m, 0.25);  // default
  EXPECT_EQ(c.output_path, "/tmp/out.csv");
}

// Replaces line `n` (1-based) of kGood, or appends when n is 0.
std::string with_line(int n, const std::string& text) {
  std::istringstream in(kGood);
  std::string l, out;
  int i = 0;
  while (std::getline(in, l)) {
    ++i;
    out += (i == n ? text : l) + "\n";
  }
  if (n == 0) out += text + "\n";
  return out;
}

std::string error_of(const std::string& text) {
  NodeConfig c;
  std::string err;
  EXPECT_FALSE(linux_node::parse_config(text, "node.conf", c, err));
  return err;
}

TEST(LinuxConfig, ErrorsNameFileLineAndKey) {
  EXPECT_EQ(error_of(with_line(3, "bus = usb")), "node.conf:3: imu.bus: 'usb' is not spi or i2c");
  EXPECT_EQ(error_of(with_line(5, "spi_mode = 4")),
            "node.conf:5: imu.spi_mode: '4' is not an SPI mode 0..3");
  EXPECT_EQ(error_of(with_line(8, "imu_int = seventeen")),
            "node.conf:8: gpio.imu_int: 'seventeen' is not a GPIO line offset 0..1023");
  EXPECT_EQ(error_of(with_line(9, "uwb_rest = 27")), "node.conf:9: gpio.uwb_rest: unknown key");
  EXPECT_EQ(error_of(with_line(14, "2 = 4.0 0")),
            "node.conf:14: anchors.2: '4.0 0' is not three coordinates x y z [m]");
  EXPECT_EQ(error_of(with_line(14, "1 = 4.0 0 1")), "node.conf:14: anchors.1: given twice");
  EXPECT_EQ(error_of(with_line(14, "01 = 4.0 0 1")),
            "node.conf:14: anchors.01: an anchor ID is a number 1..65535 (decimal without a "
            "leading zero, or hex with 0x)");
  EXPECT_EQ(error_of(with_line(14, "0x1 = 4.0 0 1")),
            "node.conf:14: anchors.0x1: anchor 1 given twice");
  EXPECT_EQ(error_of(with_line(19, "upper_arm_length_m = 1.5")),
            "node.conf:19: arm.upper_arm_length_m: '1.5' is not a length in (0, 1] m");
  EXPECT_EQ(error_of(with_line(4, "bus = i2c")), "node.conf:4: imu.bus: given twice");
  EXPECT_EQ(error_of(with_line(6, "[gpoi]")),
            "node.conf:6: unknown section [gpoi] (imu, gpio, uwb, anchors, arm, output, node, "
            "upper_arm, forearm, best, bus, calibration)");
  EXPECT_EQ(error_of(with_line(7, "chip")), "node.conf:7: 'chip' is not 'key = value'");
  EXPECT_EQ(error_of(with_line(7, "chip =")), "node.conf:7: gpio.chip: no value");
  EXPECT_EQ(error_of(with_line(3, "bus = i2c")),
            "node.conf: missing key imu.i2c_device (needed with imu.bus = i2c)");
  EXPECT_EQ(error_of(with_line(8, "# no INT")),
            "node.conf: missing key gpio.imu_int (the MPU-9250 INT line offset)");
  EXPECT_EQ(error_of(with_line(16, "# three anchors")),
            "node.conf: anchors: 3 given, ranging needs 4 or more (or none for an IMU-only node)");
}

// Numbers are strict: strtoul's base 0 read `imu_int = 017` as GPIO 15, strtod took hex and inf.
TEST(LinuxConfig, NumbersAreDecimalOrExplicitHex) {
  NodeConfig c;
  std::string err;
  ASSERT_TRUE(linux_node::parse_config(with_line(8, "imu_int = 0x11"), "node.conf", c, err)) << err;
  EXPECT_EQ(c.imu_int_offset, 17u);
  ASSERT_TRUE(linux_node::parse_config(with_line(8, "imu_int = 0"), "node.conf", c, err)) << err;
  EXPECT_EQ(c.imu_int_offset, 0u);
  for (const char* bad : {"017", "00", "0017"}) {
    EXPECT_EQ(error_of(with_line(8, std::string("imu_int = ") + bad)),
              std::string("node.conf:8: gpio.imu_int: '") + bad +
                  "' has a leading zero (octal to C, decimal to people): write it in decimal "
                  "without it, or in hex with 0x");
  }
  EXPECT_EQ(error_of(with_line(8, "imu_int = -1")),
            "node.conf:8: gpio.imu_int: '-1' is not a GPIO line offset 0..1023");
  EXPECT_EQ(error_of(with_line(5, "spi_mode = 0x")),
            "node.conf:5: imu.spi_mode: '0x' is not an SPI mode 0..3");
  for (const char* bad : {"0x0.4p0", "inf", "nan", "0.31m", "1e999"}) {
    EXPECT_EQ(error_of(with_line(19, std::string("upper_arm_length_m = ") + bad)),
              std::string("node.conf:19: arm.upper_arm_length_m: '") + bad +
                  "' is not a length in (0, 1] m");
  }
  EXPECT_EQ(error_of(with_line(13, "1 = 0x10 0 2.5")),
            "node.conf:13: anchors.1: '0x10 0 2.5' is not three coordinates x y z [m]");
  ASSERT_TRUE(
      linux_node::parse_config(with_line(19, "upper_arm_length_m = .3"), "node.conf", c, err))
      << err;
  EXPECT_DOUBLE_EQ(c.upper_arm_length_m, 0.3);
}

// Anchors all at one point or on a line once gave exit 0 and a UWB error of 11-128 cm.
TEST(LinuxConfig, DegenerateAnchorsAreRefusedCoplanarOnesWarned) {
  auto anchors = [](const char* a, const char* b, const char* c, const char* d) {
    std::string t = kGood;
    const std::string from = "[anchors]\n";
    const auto at = t.find(from) + from.size();
    const auto end = t.find("[arm]");
    return t.replace(at, end - at,
                     std::string("1 = ") + a + "\n2 = " + b + "\n3 = " + c + "\n4 = " + d + "\n");
  };
  EXPECT_EQ(error_of(anchors("1 1 1", "1 1 1", "1 1 1", "1 1 1"))
                .rfind("node.conf: [anchors]: anchors coincident (RMS spread 0 m", 0),
            0u);
  const std::string line = error_of(anchors("0 0 1", "1 0 1", "2 0 1", "3 0 1"));
  EXPECT_EQ(line.rfind("node.conf: [anchors]: anchors collinear (RMS spread 1.12 m along their "
                       "main axis, 0 m off their best line",
                       0),
            0u)
      << line;
  EXPECT_NE(line.find("a tag cannot be localised"), std::string::npos) << line;
  NodeConfig c;
  std::string err;
  ASSERT_TRUE(
      linux_node::parse_config(anchors("0 0 1", "3 0 1", "3 3 1", "0 3 1"), "node.conf", c, err))
      << err;
  ASSERT_EQ(c.warnings.size(), 1u);
  EXPECT_EQ(c.warnings[0].rfind("node.conf: [anchors]: anchors coplanar", 0), 0u) << c.warnings[0];
  EXPECT_NE(c.warnings[0].find("the height above their plane is unobservable"), std::string::npos);
  ASSERT_TRUE(linux_node::parse_config(kGood, "node.conf", c, err)) << err;
  EXPECT_TRUE(c.warnings.empty());
}

TEST(LinuxConfig, AFileLargerThanTheLimitIsRefused) {
  NodeConfig c;
  std::string err;
  EXPECT_FALSE(linux_node::load_config("/dev/zero", c, err));
  EXPECT_EQ(err.rfind("/dev/zero: more than 1048576 bytes", 0), 0u) << err;
}

TEST(LinuxConfig, MissingFileNamesThePath) {
  NodeConfig c;
  std::string err;
  EXPECT_FALSE(linux_node::load_config("/nonexistent/node.conf", c, err));
  EXPECT_NE(err.find("/nonexistent/node.conf: cannot open"), std::string::npos) << err;
}

// A few seconds of a slow rotation, as the device bench's feed.
std::vector<hostsim::devices::ImuSampleSi> feed(std::size_t n) {
  std::vector<hostsim::devices::ImuSampleSi> s(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) * 0.01;
    s[i].gyr_rad_s = Eigen::Vector3d(0.3 * std::sin(t), 0.2, -0.1);
    s[i].acc_m_s2 = Eigen::Vector3d(0.5 * std::sin(t), 0.3, 9.7);
    s[i].mag_uT = Eigen::Vector3d(20.0, 5.0 * std::cos(t), -40.0);
  }
  return s;
}

std::vector<std::string> lines_of(const std::string& path) {
  std::ifstream f(path);
  std::vector<std::string> v;
  std::string l;
  while (std::getline(f, l)) v.push_back(l);
  return v;
}

TEST(LinuxRecord, RecordedTraceReplaysToTheSameOrientations) {
  hostsim::devices::Mpu9250Bench bench;
  bench.set_samples(feed(150), 100.0);
  linux_node::TraceRecorder rec(bench.clock());
  linux_node::RecordingSpi spi(bench.spi(), rec);
  linux_node::RecordingGpio gpio(bench.gpio(), rec);
  linux_node::RecordingClock clock(bench.clock(), rec);
  const std::string trace_path = testing::TempDir() + "targets_linux_record.trace";
  const std::string out_path = testing::TempDir() + "targets_linux_record.csv";
  std::string err;
  ASSERT_TRUE(rec.open(trace_path, "test", {"mpu9250 bus=spi cs=0 int_line=0"}, err)) << err;
  drivers::mpu9250::Mpu9250 drv(spi, 0, clock);
  std::FILE* out = std::fopen(out_path.c_str(), "w");
  ASSERT_NE(out, nullptr);
  linux_node::RunOptions opt;
  opt.out = out;
  opt.after_init = [&] { bench.start(10000); };
  linux_node::RunSummary sum;
  ASSERT_TRUE(linux_node::run_imu_node(drv, gpio, clock, 0, opt, sum, err)) << err;
  std::fclose(out);
  ASSERT_TRUE(rec.close(err)) << err;
  EXPECT_EQ(sum.counters.samples, 150u);
  EXPECT_EQ(sum.rows, 150u);
  EXPECT_FALSE(sum.stopped_by_request);

  hostsim::trace::Trace t;
  ASSERT_TRUE(hostsim::trace::load_trace(trace_path, t, err)) << err;
  EXPECT_EQ(t.records.size(), rec.records());
  hostsim::NodeRunResult replayed;
  ASSERT_TRUE(hostsim::replay_node(t, trace_path, hostsim::ScalarKind::kFloat, replayed, err))
      << err;
  const std::string replay_csv = testing::TempDir() + "targets_linux_replay.csv";
  ASSERT_TRUE(hostsim::write_quaternion_csv(replay_csv, replayed, err)) << err;
  const auto a = lines_of(out_path), b = lines_of(replay_csv);
  ASSERT_EQ(a.size(), 151u);
  EXPECT_EQ(a, b);
}

TEST(LinuxRecord, StopRequestEndsTheLoopAndTheTraceIsComplete) {
  hostsim::devices::Mpu9250Bench bench;
  bench.set_samples(feed(100), 100.0);
  linux_node::TraceRecorder rec(bench.clock());
  linux_node::RecordingSpi spi(bench.spi(), rec);
  linux_node::RecordingGpio gpio(bench.gpio(), rec);
  linux_node::RecordingClock clock(bench.clock(), rec);
  const std::string trace_path = testing::TempDir() + "targets_linux_stop.trace";
  std::string err;
  ASSERT_TRUE(rec.open(trace_path, "test", {"mpu9250 bus=spi cs=0 int_line=0"}, err)) << err;
  drivers::mpu9250::Mpu9250 drv(spi, 0, clock);
  volatile std::sig_atomic_t stop = 0;
  linux_node::RunOptions opt;
  opt.stop = &stop;
  int ticks = 0;
  // The stop flag is raised during the 25th data-ready wait (as a signal would).
  opt.after_init = [&] { bench.start(10000); };
  opt.max_ticks = 40;  // a bound in case the flag were ignored
  struct StopAfter : hal::Gpio {
    hal::Gpio& in;
    volatile std::sig_atomic_t& flag;
    int& n;
    StopAfter(hal::Gpio& g, volatile std::sig_atomic_t& f, int& c) : in(g), flag(f), n(c) {}
    hal::Status set(std::uint32_t l, bool v) override { return in.set(l, v); }
    hal::Status get(std::uint32_t l, bool& v) override { return in.get(l, v); }
    hal::Status wait_edge(std::uint32_t l, hal::Edge e, std::uint32_t to,
                          std::uint64_t& t) override {
      if (++n == 25) flag = 1;
      return in.wait_edge(l, e, to, t);
    }
  } stopper(gpio, stop, ticks);
  linux_node::RunSummary sum;
  ASSERT_TRUE(linux_node::run_imu_node(drv, stopper, clock, 0, opt, sum, err)) << err;
  rec.end_of_source(0, app::ImuNodeParams{}.data_ready_timeout_us);  // as main() does
  ASSERT_TRUE(rec.close(err)) << err;
  EXPECT_TRUE(sum.stopped_by_request);
  EXPECT_EQ(sum.counters.ticks, 25u);
  hostsim::trace::Trace t;
  ASSERT_TRUE(hostsim::trace::load_trace(trace_path, t, err)) << err;  // has its `end` line
  hostsim::NodeRunResult replayed;
  ASSERT_TRUE(hostsim::replay_node(t, trace_path, hostsim::ScalarKind::kFloat, replayed, err))
      << "a trace stopped by a signal replays up to its end: " << err;
  EXPECT_EQ(replayed.counters.ticks, 25u);
}

TEST(LinuxRecord, UnwritablePathIsAnError) {
  hostsim::devices::Mpu9250Bench bench;
  linux_node::TraceRecorder rec(bench.clock());
  std::string err;
  EXPECT_FALSE(rec.open("/nonexistent/dir/x.trace", "test", {}, err));
  EXPECT_NE(err.find("/nonexistent/dir/x.trace: cannot create the trace"), std::string::npos);
}

// --- the arm loop (node.loop = arm) ---------------------------------------------------------

const char kArmGood[] =
    "[node]\n"
    "loop = arm\n"
    "units = 2\n"
    "method = best\n"
    "[gpio]\n"
    "chip = /dev/gpiochip0\n"
    "[upper_arm]\n"
    "mpu_spi_device = /dev/spidev0.0\n"
    "mpu_int = 17\n"
    "dw_spi_device = /dev/spidev1.0\n"
    "dw_irq = 22\n"
    "dw_reset = 27\n"
    "[forearm]\n"
    "mpu_spi_device = /dev/spidev0.1\n"
    "mpu_spi_mode = 3\n"
    "mpu_int = 18\n"
    "dw_spi_device = /dev/spidev1.1\n"
    "dw_irq = 23\n"
    "tag_address = 0x0B07\n"
    "[anchors]\n"
    "0x0A01 = 0 0 0.5\n"
    "0x0A02 = 3 3 0.5\n"
    "0x0A03 = 3 0 2.5\n"
    "0x0A04 = 0 3 2.5\n"
    "[arm]\n"
    "shoulder_nominal_m = 1.5 1.4 1.3\n"
    "upper_arm_length_m = 0.31\n"
    "forearm_length_m = 0.26\n"
    "upper_arm.offset_m = 0.04 0 -0.24\n"
    "upper_arm.tag_offset_m = 0 -0.03 0\n"
    "forearm.offset_m = 0.03 0 -0.22\n"
    "forearm.tag_offset_m = 0 -0.02 0.01\n"
    "[output]\n"
    "path = -\n"
    "format = binary\n"
    "[best]\n"
    "girdle = 1\n"
    "range_sigma = 0.08\n";

TEST(LinuxArmConfig, ParsesEveryKey) {
  NodeConfig c;
  std::string err;
  ASSERT_TRUE(linux_node::parse_config(kArmGood, "arm.conf", c, err)) << err;
  EXPECT_EQ(c.loop, linux_node::NodeLoop::kArm);
  EXPECT_EQ(c.units, 2);
  EXPECT_EQ(c.method, "best");
  EXPECT_EQ(c.unit[0].mpu_spi_device, "/dev/spidev0.0");
  EXPECT_EQ(c.unit[0].mpu_int_offset, 17u);
  EXPECT_EQ(c.unit[0].dw_spi_device, "/dev/spidev1.0");
  EXPECT_EQ(c.unit[0].dw_irq_offset, 22u);
  EXPECT_TRUE(c.unit[0].has_dw_reset);
  EXPECT_EQ(c.unit[0].dw_reset_offset, 27u);
  EXPECT_EQ(c.unit[0].tag_address, 0x0B01);  // the default
  EXPECT_EQ(c.unit[1].mpu_spi_mode, 3);
  EXPECT_EQ(c.unit[1].mpu_int_offset, 18u);
  EXPECT_FALSE(c.unit[1].has_dw_reset);
  EXPECT_EQ(c.unit[1].tag_address, 0x0B07);
  ASSERT_EQ(c.anchors.size(), 4u);
  EXPECT_EQ(c.anchors[2].id, 0x0A03);
  EXPECT_EQ(c.anchors[2].p_nav_m[2], 2.5);
  EXPECT_EQ(c.shoulder_nominal_m[1], 1.4);
  EXPECT_EQ(c.forearm_length_m, 0.26);
  EXPECT_EQ(c.fa_tag_offset_m[2], 0.01);
  EXPECT_EQ(c.output_format, linux_node::OutputFormat::kBinary);
  app::ArmNodeParams<double> p;
  ASSERT_TRUE(linux_node::arm_node_params(c, p, err)) << err;
  EXPECT_EQ(p.method, app::ArmMethod::kBest);
  EXPECT_EQ(p.arm.shoulder_nav_m.z(), 1.3);
  EXPECT_EQ(p.arm.upper_arm_length_m, 0.31);
  EXPECT_EQ(p.arm.forearm.tag_offset_m.y(), -0.02);
  EXPECT_EQ(p.anchors_nav_m[1].x(), 3.0);
  EXPECT_EQ(p.orient_filter, bracelet::kernels::OrientFilterKind::kMadgwick);  // the default
  EXPECT_TRUE(p.best.estimate_girdle);  // [best], off by default
  EXPECT_EQ(p.best.range_sigma_m, 0.08);
  EXPECT_EQ(p.best.acc_sigma, bracelet::kernels::ArmFusionParams<double>{}.acc_sigma);
  std::string t = kArmGood;
  const std::string units = "units = 2\n";
  t.replace(t.find(units), units.size(), units + "orient_filter = best\n");
  ASSERT_TRUE(linux_node::parse_config(t, "arm.conf", c, err)) << err;
  EXPECT_EQ(c.orient_filter, bracelet::kernels::OrientFilterKind::kBest);
  ASSERT_TRUE(linux_node::arm_node_params(c, p, err)) << err;
  EXPECT_EQ(p.orient_filter, bracelet::kernels::OrientFilterKind::kBest);
}

TEST(LinuxArmConfig, ErrorsNameFileAndKey) {
  auto fails = [](std::string text, const std::string& needle) {
    NodeConfig c;
    std::string err;
    EXPECT_FALSE(linux_node::parse_config(text, "arm.conf", c, err)) << needle;
    EXPECT_NE(err.find(needle), std::string::npos) << "'" << err << "' lacks '" << needle << "'";
  };
  auto edit = [](const std::string& from, const std::string& to) {
    std::string t = kArmGood;
    const auto at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return t.replace(at, from.size(), to);
  };
  fails(edit("method = best", "method = kalman"),
        "arm.conf:4: node.method: 'kalman' is not imu_euler");
  fails(edit("units = 2", "units = 3"), "arm.conf:3: node.units: '3' is not 1 or 2");
  fails(edit("units = 2\n", "units = 2\norient_filter = vqf\n"),
        "arm.conf:4: node.orient_filter: 'vqf' is not madgwick or best");
  fails(edit("dw_irq = 23\n", ""), "arm.conf: missing key forearm.dw_irq");
  fails(edit("mpu_int = 17", "mpu_int = 2000"), "upper_arm.mpu_int: '2000' is not a GPIO line");
  fails(edit("0x0A04 = 0 3 2.5\n", ""),
        "arm.conf: anchors: 3 given, node.loop = arm ranges to exactly 4");
  fails(edit("forearm.offset_m = 0.03 0 -0.22", "forearm.offset_m = 0.03 0"),
        "arm.forearm.offset_m: '0.03 0' is not three coordinates");
  fails(edit("upper_arm.tag_offset_m = 0 -0.03 0", "upper_arm.tag_offset_m = 0 -3 0"),
        "arm.upper_arm.tag_offset_m: '0 -3 0' is not three coordinates x y z [m], each within");
  fails(edit("format = binary", "format = json"), "output.format: 'json' is not csv or binary");
  fails(edit("tag_address = 0x0B07", "tag_addr = 0x0B07"),
        "arm.conf:19: forearm.tag_addr: unknown key");
  fails(edit("units = 2", "units = 1"), "[forearm] forearm.");
  fails(edit("loop = arm", "loop = imu"), "this section needs node.loop = arm");
  fails(edit("girdle = 1", "girdle = 2"), "arm.conf:37: best.girdle: '2': a switch takes 0 or 1");
  fails(edit("girdle = 1", "range_gate = -9"),
        "arm.conf:37: best.range_gate: '-9': outside its limits [0.1, 1000]");
  fails(edit("girdle = 1", "girdel = 1"), "arm.conf:37: best.girdel: unknown parameter (known: ");
  fails(edit("range_sigma = 0.08", "range_sigma = 8 cm"),
        "arm.conf:38: best.range_sigma: '8 cm' is not a number");
  fails(edit("method = best", "method = imu_rk4"),
        "best.girdle: [best] is used with node.method = best only");
}

TEST(LinuxArmConfig, CollinearAnchorsAreRefused) {
  std::string arm = kArmGood;
  arm.replace(arm.find("0x0A03 = 3 0 2.5"), 16, "0x0A03 = 1 1 0.5");
  arm.replace(arm.find("0x0A04 = 0 3 2.5"), 16, "0x0A04 = 2 2 0.5");
  NodeConfig c;
  std::string err;
  EXPECT_FALSE(linux_node::parse_config(arm, "arm.conf", c, err));
  EXPECT_EQ(err.rfind("arm.conf: [anchors]: anchors collinear", 0), 0u) << err;
}

/// The first `seconds` of a simulated trial (every stream cut at the same time).
hostsim::Recording first_seconds(hostsim::Recording rec, double seconds) {
  const double t_end = rec.imu_ua.front().t_s + seconds;
  auto cut = [&](auto& rows) {
    while (!rows.empty() && rows.back().t_s >= t_end) rows.pop_back();
  };
  cut(rec.imu_ua);
  cut(rec.imu_fa);
  cut(rec.uwb_ua);
  cut(rec.uwb_fa);
  cut(rec.reference);
  return rec;
}

/// A configuration of the arm loop with the recording's anchors and arm.
std::string arm_config_for(const hostsim::Recording& rec, const char* method, const char* fmt) {
  std::ostringstream s;
  s.precision(17);
  s << "[node]\nloop = arm\nmethod = " << method << "\n[gpio]\nchip = /dev/gpiochip0\n";
  for (const char* u : {"upper_arm", "forearm"})
    s << "[" << u << "]\nmpu_spi_device = a\nmpu_int = 1\ndw_spi_device = b\ndw_irq = 2\n";
  s << "[anchors]\n";
  for (std::size_t a = 0; a < rec.anchors.size(); ++a) {
    const auto& p = rec.anchors[a].p_nav_m;
    s << (0x0A01 + a) << " = " << p.x() << " " << p.y() << " " << p.z() << "\n";
  }
  const auto& m = rec.arm;
  auto v = [&](const Eigen::Vector3d& x) {
    std::ostringstream o;
    o.precision(17);
    o << x.x() << " " << x.y() << " " << x.z();
    return o.str();
  };
  s << "[arm]\nshoulder_nominal_m = " << v(m.shoulder_nav_m)
    << "\nupper_arm_length_m = " << m.upper_arm_length_m
    << "\nforearm_length_m = " << m.forearm_length_m
    << "\nupper_arm.offset_m = " << v(m.upper_arm.offset_m)
    << "\nupper_arm.tag_offset_m = " << v(m.upper_arm.tag_offset_m)
    << "\nforearm.offset_m = " << v(m.forearm.offset_m)
    << "\nforearm.tag_offset_m = " << v(m.forearm.tag_offset_m) << "\n[output]\nformat = " << fmt
    << "\n";
  return s.str();
}

/// The program's arm loop (run_arm_node, configuration, wiring of main.cpp) on a replay of an
/// ArmBench trace gives the records host-sim's node runner made live, byte for byte.
TEST(LinuxArmNode, ReplayOfAnArmBenchTraceGivesTheLiveRecords) {
  const hostsim::Recording rec =
      first_seconds(hostsim::sim::simulate(hostsim::sim::paper_profile(), 1, 3), 2.6);
  hostsim::armnode::NodeRunOptions ho;
  ho.method = app::ArmMethod::kImuUwbCorrected;
  hostsim::trace::Trace tr;
  hostsim::armnode::NodeRunOutput live;
  std::string err;
  ASSERT_TRUE(hostsim::armnode::run_node_live(rec, ho, &tr, live, err)) << err;
  ASSERT_GT(live.records.size(), 250u);

  for (const char* fmt : {"binary", "csv"}) {
    SCOPED_TRACE(fmt);
    NodeConfig cfg;
    ASSERT_TRUE(linux_node::parse_config(arm_config_for(rec, "imu_uwb_corrected", fmt), "gen.conf",
                                         cfg, err))
        << err;
    app::ArmNodeParams<double> prm;
    ASSERT_TRUE(linux_node::arm_node_params(cfg, prm, err)) << err;
    hostsim::trace::Replay rp(tr, "live trace");
    dw1000::TagParams tp;
    for (int a = 0; a < 4; ++a) tp.anchors[a] = cfg.anchors[static_cast<std::size_t>(a)].id;
    std::unique_ptr<drivers::mpu9250::Mpu9250> imu[2];
    std::unique_ptr<dw1000::Dw1000> dw[2];
    std::unique_ptr<dw1000::TwrTag> tag[2];
    app::UnitHardware hw[2];
    for (int u = 0; u < 2; ++u) {
      dw1000::Config dc;
      dc.spi_cs = static_cast<std::uint8_t>(2 + u);
      dc.irq_line = static_cast<std::uint32_t>(2 + u);
      dc.short_address = cfg.unit[u].tag_address;
      imu[u] = std::make_unique<drivers::mpu9250::Mpu9250>(rp.spi(), static_cast<std::uint8_t>(u),
                                                           rp.clock());
      dw[u] = std::make_unique<dw1000::Dw1000>(rp.spi(), rp.gpio(), rp.clock(), dc);
      tag[u] = std::make_unique<dw1000::TwrTag>(*dw[u], rp.clock(), tp);
      hw[u] = {imu[u].get(), static_cast<std::uint32_t>(u), dw[u].get(), tag[u].get(),
               static_cast<std::uint32_t>(2 + u)};
    }
    std::FILE* f = std::tmpfile();
    ASSERT_NE(f, nullptr);
    linux_node::RunOptions opt;
    opt.out = f;
    linux_node::ArmRunSummary sum;
    ASSERT_TRUE(linux_node::run_arm_node(hw, 2, rp.gpio(), rp.clock(), prm, cfg.output_format, opt,
                                         sum, err))
        << err;
    EXPECT_FALSE(rp.diverged()) << rp.error();
    EXPECT_EQ(rp.remaining(), 0u);
    EXPECT_EQ(sum.records, live.records.size());
    std::rewind(f);
    std::string bytes;
    char buf[4096];
    for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, f)) > 0;) bytes.append(buf, n);
    std::fclose(f);
    if (std::string(fmt) == "binary") {
      ASSERT_EQ(bytes.size(), live.records.size() * app::kNodeRecordBytes);
      for (std::size_t i = 0; i < live.records.size(); ++i) {
        app::NodeRecord r;
        ASSERT_EQ(app::decode_node_record(reinterpret_cast<const std::uint8_t*>(bytes.data()) +
                                              i * app::kNodeRecordBytes,
                                          app::kNodeRecordBytes, r),
                  app::RecordError::kOk);
        std::uint8_t a[app::kNodeRecordBytes], b[app::kNodeRecordBytes];
        app::encode_node_record(r, a);
        app::encode_node_record(live.records[i], b);
        ASSERT_EQ(0, std::memcmp(a, b, sizeof a)) << "record " << i;
      }
    } else {
      std::string expect = linux_node::arm_csv_header(), line;
      for (const app::NodeRecord& r : live.records) {
        linux_node::format_arm_csv(r, line);
        expect += line;
      }
      EXPECT_EQ(bytes, expect);
      EXPECT_EQ(std::count(bytes.begin(), bytes.end(), '\n'),
                static_cast<long>(live.records.size() + 1));
    }
  }
}

}  // namespace
