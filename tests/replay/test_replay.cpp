// Replay regressions: the bundled traces (tests/data/imu_node_traces.md) through the node's driver
// and IMU loop, and what a changed driver sees.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "bracelet/drivers/mpu9250/mpu9250.hpp"
#include "imu_node/node_run.hpp"
#include "orient/broad_error.hpp"
#include "trace/replay.hpp"
#include "trace/trace.hpp"

namespace {

using namespace bracelet;
using namespace bracelet::hostsim;
namespace mpu = bracelet::drivers::mpu9250;

std::string data_path(const std::string& name) {
  return std::string(BRACELET_SOURCE_DIR) + "/tests/data/" + name;
}

trace::Trace load(const std::string& name) {
  trace::Trace t;
  std::string err;
  EXPECT_TRUE(trace::load_trace(data_path(name), t, err)) << err;
  return t;
}

struct GoldenRow {
  double t_s;
  Eigen::Vector4d q;
};

std::vector<GoldenRow> load_golden() {
  std::ifstream in(data_path("imu_node_synthetic_4s.golden.csv"));
  std::vector<GoldenRow> rows;
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "t_s,qw,qx,qy,qz");
  while (std::getline(in, line)) {
    GoldenRow r;
    char c;
    std::istringstream ss(line);
    ss >> r.t_s >> c >> r.q(0) >> c >> r.q(1) >> c >> r.q(2) >> c >> r.q(3);
    EXPECT_FALSE(ss.fail()) << line;
    rows.push_back(r);
  }
  return rows;
}

class BundledTrace : public ::testing::TestWithParam<const char*> {};

TEST_P(BundledTrace, ReplaysCompletelyAndMatchesTheGoldenOutput) {
  const std::string name = GetParam();
  const trace::Trace t = load(name);
  ASSERT_FALSE(t.records.empty());
  NodeRunResult res;
  std::string err;
  ASSERT_TRUE(replay_node(t, name, ScalarKind::kFloat, res, err)) << err;
  EXPECT_EQ(res.counters.samples, 400u);
  EXPECT_EQ(res.counters.missed_data_ready, 0u);
  EXPECT_EQ(res.counters.bus_faults, 0u);
  const auto golden = load_golden();
  ASSERT_EQ(res.t_s.size(), golden.size());
  for (std::size_t i = 0; i < golden.size(); ++i) {
    ASSERT_NEAR(res.t_s[i], golden[i].t_s, 1e-9) << i;
    for (int k = 0; k < 4; ++k) {
      ASSERT_NEAR(res.q_nav_body[i](k), golden[i].q(k), 2e-6) << "row " << i << " component " << k;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Buses, BundledTrace,
                         ::testing::Values("imu_node_synthetic_4s_spi.trace",
                                           "imu_node_synthetic_4s_i2c.trace"),
                         [](const ::testing::TestParamInfo<const char*>& i) {
                           return std::string(i.index == 0 ? "Spi" : "I2c");
                         });

// A driver that reads the same registers in another order (accel..gyro first, INT_STATUS after)
// parts from the trace at its first burst, and the message says where and how.
TEST(Replay, DriverReadingInAnotherOrderFailsReadably) {
  const std::string name = "imu_node_synthetic_4s_spi.trace";
  const trace::Trace t = load(name);
  trace::Replay rp(t, name);
  mpu::Mpu9250 drv(rp.spi(), 0, rp.clock());
  ASSERT_EQ(drv.init(), mpu::Status::kOk) << rp.error();
  std::uint64_t t_edge = 0;
  ASSERT_EQ(rp.gpio().wait_edge(0, hal::Edge::kRising, 15000, t_edge), hal::Status::kOk)
      << rp.error();
  const std::size_t burst_index = rp.consumed();
  const std::size_t burst_line = t.records[burst_index].line;
  // The reordered read: ACCEL_XOUT_H .. EXT_SENS_DATA_07 in one burst of the same length.
  std::uint8_t tx[24] = {static_cast<std::uint8_t>(mpu::reg::kAccelXoutH | 0x80)}, rx[24];
  EXPECT_EQ(rp.spi().transfer(0, tx, rx, 24, 20000000), hal::Status::kDiverged);
  ASSERT_TRUE(rp.diverged());
  const std::string want = name + ":" + std::to_string(burst_line) +
                           ": replay diverged at transaction #" + std::to_string(burst_index) +
                           " (written byte 0 is 0xbb, the trace has 0xba): expected spi cs=0 "
                           "clock=20000000 tx=ba00";
  EXPECT_EQ(rp.error().rfind(want, 0), 0u) << rp.error() << "\nwant: " << want;
  EXPECT_NE(rp.error().find(", got spi cs=0 clock=20000000 tx=bb00"), std::string::npos)
      << rp.error();
  EXPECT_EQ(rp.finish_report(), rp.error());
}

// A driver with another configuration (gyro +-1000 deg/s) parts from the trace during init, and
// replay_node reports it as the run's error.
TEST(Replay, ChangedDriverConfigurationDivergesAtInit) {
  const std::string name = "imu_node_synthetic_4s_i2c.trace";
  const trace::Trace t = load(name);
  trace::Replay rp(t, name);
  mpu::Config cfg;
  cfg.gyro_range = mpu::GyroRange::k1000dps;
  mpu::Mpu9250 drv(rp.i2c(), mpu::kMpuI2cAddr, rp.clock(), cfg);
  EXPECT_EQ(drv.init(), mpu::Status::kBusError);
  ASSERT_TRUE(rp.diverged());
  EXPECT_NE(rp.error().find("(written byte 1 is 0x10, the trace has 0x18): expected i2c-w "
                            "addr=0x68 data=1b18, got i2c-w addr=0x68 data=1b10"),
            std::string::npos)
      << rp.error();
}

TEST(Replay, TraceCutShortOrWithLeftOversIsAnError) {
  const std::string name = "imu_node_synthetic_4s_spi.trace";
  trace::Trace t = load(name);
  ASSERT_GT(t.records.size(), 100u);
  {
    // The last 50 records gone (and the end count fixed): the loop asks for more than there is.
    trace::Trace cut = t;
    cut.records.resize(cut.records.size() - 50);
    NodeRunResult res;
    std::string err;
    EXPECT_FALSE(replay_node(cut, "cut.trace", ScalarKind::kFloat, res, err));
    EXPECT_NE(err.find("cut.trace: trace ended after " + std::to_string(cut.records.size()) +
                       " transactions; the firmware then asked for"),
              std::string::npos)
        << err;
  }
  {
    // Records after the end of the feed: left over.
    trace::Trace more = t;
    more.records.push_back(t.records[t.records.size() - 3]);
    more.records.back().line = 99999;
    more.records.back().t_us = t.records.back().t_us;
    NodeRunResult res;
    std::string err;
    EXPECT_FALSE(replay_node(more, "more.trace", ScalarKind::kFloat, res, err));
    EXPECT_NE(err.find("more.trace:99999: 1 transactions left over"), std::string::npos) << err;
  }
  {
    // A file cut in the middle of a line: the reader names the line.
    std::ifstream in(data_path(name));
    std::stringstream ss;
    ss << in.rdbuf();
    const std::string text = ss.str().substr(0, ss.str().size() / 2);
    trace::Trace p;
    std::string err;
    EXPECT_FALSE(trace::parse_trace(text, name, p, err));
    EXPECT_NE(err.find("truncated"), std::string::npos) << err;
  }
}

// Record and replay on the same recording give the same orientation, and the kernel-level filter
// on the same data agrees to well within a degree (quantisation of the counts only).
TEST(Replay, RecordThenReplayMatchesTheRecordingRun) {
  ImuRecording rec;
  rec.name = "synthetic";
  rec.path = "synthetic";
  rec.rate_hz = 100.0;
  for (int i = 0; i < 300; ++i) {
    const double t = i * 0.01;
    rec.t_s.push_back(t);
    rec.gyr_rad_s.emplace_back(0.4 * std::sin(t), 0.3 * std::cos(0.7 * t),
                               0.2 + 1e-3 * std::sin(13 * t));
    rec.acc_m_s2.emplace_back(0.3 + 1e-3 * std::sin(17 * t), -0.2, 9.79 + 2e-3 * std::cos(11 * t));
    rec.mag_uT.emplace_back(5.0 + 0.05 * std::sin(19 * t), 20.0, -42.0);
  }
  for (const NodeBus bus : {NodeBus::kSpi, NodeBus::kI2c}) {
    NodeRecordOptions opt;
    opt.bus = bus;
    trace::Trace t, back;
    NodeRunResult recorded, replayed;
    std::string err;
    ASSERT_TRUE(record_node(rec, opt, t, recorded, err)) << err;
    ASSERT_TRUE(trace::parse_trace(trace::format_trace(t), "mem", back, err)) << err;
    ASSERT_TRUE(replay_node(back, "mem", ScalarKind::kFloat, replayed, err)) << err;
    ASSERT_EQ(replayed.q_nav_body.size(), 300u);
    EXPECT_EQ(replayed.q_nav_body, recorded.q_nav_body);
    EXPECT_EQ(replayed.t_s, recorded.t_s);
    const OrientResult ko = run_orientation(rec, OrientOptions{});
    double max_deg = 0;
    for (std::size_t i = 0; i < rec.size(); ++i) {
      const double d = std::fabs(ko.q_nav_body[i].dot(replayed.q_nav_body[i]));
      max_deg = std::max(max_deg, 2.0 * std::acos(std::min(1.0, d)) * 180.0 / M_PI);
    }
    EXPECT_LT(max_deg, 0.2);
  }
}

// Real data: a few BROAD trials through the virtual MPU-9250, recorded and replayed, stay within
// 0.5 deg total RMSE of the kernel-level filter on the same 100 Hz data (the issue's criterion;
// `host-sim eval-replay` runs all 20).
TEST(Replay, BroadTrialsStayWithinHalfADegreeOfTheKernelRun) {
  const std::string dir = std::string(BRACELET_SHARED_DATA) + "/broad/";
  for (const char* name : {"02_undisturbed_slow_rotation_B", "24_disturbed_tapping_A",
                           "36_disturbed_attached_magnet_5cm"}) {
    ImuRecording raw;
    std::string err;
    if (!load_imu_recording(dir + name + ".mat", raw, err)) GTEST_SKIP() << err;
    ImuRecording rec;
    ASSERT_TRUE(resample(raw, 100.0, rec, err)) << err;
    const OrientationError eo = broad_rmse(run_orientation(rec, OrientOptions{}).q_nav_body, rec);
    NodeRecordOptions opt;
    trace::Trace t, back;
    NodeRunResult recorded, replayed;
    ASSERT_TRUE(record_node(rec, opt, t, recorded, err)) << err;
    ASSERT_TRUE(trace::parse_trace(trace::format_trace(t), name, back, err)) << err;
    ASSERT_TRUE(replay_node(back, name, ScalarKind::kFloat, replayed, err)) << err;
    EXPECT_EQ(replayed.q_nav_body, recorded.q_nav_body) << name;
    const OrientationError er = broad_rmse(per_sample(replayed, rec.size(), 100.0), rec);
    EXPECT_GT(er.samples, 1000u) << name;
    EXPECT_NEAR(er.total_deg, eo.total_deg, 0.5) << name;
  }
}

}  // namespace
