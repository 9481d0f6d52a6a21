// The Linux program's parts on the host: the configuration parser (every error names the file,
// the line and the key), and `--record`: the loop recorded on host-sim's virtual MPU-9250 with
// the program's own trace writer, read back with host-sim's trace parser and replayed, gives the
// same orientations; a stop request ends the loop with the trace complete.
#include <gtest/gtest.h>

#include <cmath>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "bracelet/linux/config.hpp"
#include "bracelet/linux/node_runner.hpp"
#include "bracelet/linux/trace_recorder.hpp"
#include "devices/mpu9250_bench.hpp"
#include "imu_node/node_run.hpp"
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
            "node.conf:14: anchors.01: anchor 1 given twice");
  EXPECT_EQ(error_of(with_line(19, "upper_arm_length_m = 1.5")),
            "node.conf:19: arm.upper_arm_length_m: '1.5' is not a length in (0, 1] m");
  EXPECT_EQ(error_of(with_line(4, "bus = i2c")), "node.conf:4: imu.bus: given twice");
  EXPECT_EQ(error_of(with_line(6, "[gpoi]")),
            "node.conf:6: unknown section [gpoi] (imu, gpio, uwb, anchors, arm, output)");
  EXPECT_EQ(error_of(with_line(7, "chip")), "node.conf:7: 'chip' is not 'key = value'");
  EXPECT_EQ(error_of(with_line(7, "chip =")), "node.conf:7: gpio.chip: no value");
  EXPECT_EQ(error_of(with_line(3, "bus = i2c")),
            "node.conf: missing key imu.i2c_device (needed with imu.bus = i2c)");
  EXPECT_EQ(error_of(with_line(8, "# no INT")),
            "node.conf: missing key gpio.imu_int (the MPU-9250 INT line offset)");
  EXPECT_EQ(error_of(with_line(16, "# three anchors")),
            "node.conf: anchors: 3 given, ranging needs 4 or more (or none for an IMU-only node)");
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

}  // namespace
