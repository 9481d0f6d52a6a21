// `bracelet --calibrate` (firmware/linux calibrate.hpp) replayed from traces of a unit being
// turned and held in six poses: the traces are made as the node would record them (host-sim's
// record_node: the virtual MPU-9250 fed with a synthetic recording of known distortions, the
// driver and the same waits and reads), then the calibration mode runs on their replay and its
// CAL.json section must hold the distortions.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "bracelet/app/polled_data_ready.hpp"
#include "bracelet/hosted/calibration_file.hpp"
#include "bracelet/linux/calibrate.hpp"
#include "commands.hpp"
#include "imu_node/node_run.hpp"
#include "io/imu_recording.hpp"
#include "trace/replay.hpp"

namespace {

using namespace bracelet;
using namespace bracelet::hostsim;
namespace mpu = drivers::mpu9250;

int run(int (*cmd)(int, char**), std::vector<std::string> args) {
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  return cmd(static_cast<int>(argv.size()), argv.data());
}

// A recording of the unit (synth-orient) as the text of a node trace (record-broad). Each test
// writes into a folder of its own: ctest runs these tests in parallel, and a recording another test
// is rewriting reads as a truncated file.
std::string node_trace(const std::string& motion, const std::string& seconds,
                       std::uint32_t poll_us = 0) {
  const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::string dir = ::testing::TempDir() + "calsession_" + info->test_suite_name() + "_" +
                          info->name() + "_" + motion + "_" + std::to_string(poll_us);
  EXPECT_EQ(run(cmd_synth_orient,
                {"synth-orient", "--out", dir, "--motion", motion, "--seed", "11", "--seconds",
                 seconds, "--hard-iron", "12,-30,7.5", "--soft-iron",
                 "1.05,0.03,-0.02,0.03,0.97,0.04,-0.02,0.04,1.0", "--gyro-bias", "0.3,-0.25,0.15",
                 "--acc-offset", "0.15,-0.2,0.3", "--acc-scale", "1.01,0.985,1.02"}),
            0);
  ImuRecording rec;
  std::string err;
  EXPECT_TRUE(load_imu_recording(dir + "/synthetic_" + motion + ".mat", rec, err)) << err;
  NodeRecordOptions opt;
  opt.poll_interval_us = poll_us;
  trace::Trace t;
  NodeRunResult res;
  EXPECT_TRUE(record_node(rec, opt, t, res, err)) << err;
  return trace::format_trace(t);
}

linux_node::CalibrateResult calibrate(const std::string& text, app::CalibrationMode mode) {
  trace::Trace t;
  std::string err;
  EXPECT_TRUE(trace::parse_trace(text, "unit.trace", t, err)) << err;
  trace::Replay rp(t, "unit.trace");
  mpu::Mpu9250 drv(rp.spi(), 0, rp.clock());
  linux_node::CalibrateOptions opt;
  opt.mode = mode;
  linux_node::CalibrateResult r;
  EXPECT_TRUE(linux_node::run_calibration(drv, rp.gpio(), rp.clock(), opt, r, err)) << err;
  EXPECT_FALSE(rp.diverged()) << rp.error();
  return r;
}

TEST(CalibrateSession, MagFromTheTraceOfATumble) {
  const auto r = calibrate(node_trace("tumble", "60"), app::CalibrationMode::kMag);
  ASSERT_TRUE(r.usable) << r.line;
  EXPECT_TRUE(r.enough);
  // It stopped once the coverage was enough, before the trace's end (6000 samples).
  EXPECT_LT(r.ticks, 6000u);
  const hosted::MagCalibrationEntry& m = r.section.mag;
  Eigen::Matrix3d s;
  s << 1.05, 0.03, -0.02, 0.03, 0.97, 0.04, -0.02, 0.04, 1.0;
  const double k = std::cbrt(s.determinant());
  const Eigen::Matrix3d w_true = s.inverse() * k;
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(m.hard_iron_uT[i], (Eigen::Vector3d(12, -30, 7.5))(i), 0.5) << i;
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(m.soft_iron[i][j], w_true(i, j), 0.01) << i << j;
  }
  EXPECT_NEAR(m.field_uT, Eigen::Vector3d(0, 20, -45).norm() * k, 0.01 * 49.5);
  EXPECT_GE(m.coverage, 0.7);
  EXPECT_EQ(r.section.sensor, "mpu9250-asa-b0b1a5");  // the virtual chip's fuse bytes
  std::printf("%s (after %llu ticks)\n", r.line.c_str(), static_cast<unsigned long long>(r.ticks));
}

TEST(CalibrateSession, GyroAndAccFromTheTraceOfSixPoses) {
  const std::string text = node_trace("poses", "45");
  const auto g = calibrate(text, app::CalibrationMode::kGyro);
  ASSERT_TRUE(g.usable) << g.line;
  const double bias_deg_s[3] = {0.3, -0.25, 0.15};
  // The driver's counts quantise the gyro at 1/16.4 deg/s: the mean of 500 samples resolves far
  // below it, given the sensor noise.
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(g.section.gyro.bias_rad_s[i] * 180 / M_PI, bias_deg_s[i], 0.02) << i;
  }
  const auto a = calibrate(text, app::CalibrationMode::kAcc);
  ASSERT_TRUE(a.usable) << a.line;
  const double off[3] = {0.15, -0.2, 0.3}, sc[3] = {1.01, 0.985, 1.02};
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(a.section.acc.offset_m_s2[i], off[i], 0.01) << i;
    EXPECT_NEAR(a.section.acc.scale[i], sc[i], 0.001) << i;
  }
  // A session that never gets enough (the magnetometer from six poses) is not usable.
  const auto m = calibrate(text, app::CalibrationMode::kMag);
  EXPECT_FALSE(m.usable) << m.line;
  EXPECT_FALSE(m.enough);
}

TEST(CalibrateSession, PolledDataReadyGivesTheSameCalibration) {
  const auto edge = calibrate(node_trace("tumble", "60"), app::CalibrationMode::kMag);
  trace::Trace t;
  std::string err;
  ASSERT_TRUE(trace::parse_trace(node_trace("tumble", "60", 1000), "poll.trace", t, err)) << err;
  trace::Replay rp(t, "poll.trace");
  mpu::Config mc;
  mc.latch_int = true;
  mpu::Mpu9250 drv(rp.spi(), 0, rp.clock(), mc);
  app::PolledDataReady poll(rp.clock(), 1000);
  poll.add_mpu9250(0, drv);
  linux_node::CalibrateOptions opt;
  linux_node::CalibrateResult r;
  ASSERT_TRUE(linux_node::run_calibration(drv, poll, rp.clock(), opt, r, err)) << err;
  EXPECT_FALSE(rp.diverged()) << rp.error();
  ASSERT_TRUE(r.usable) << r.line;
  EXPECT_EQ(r.ticks, edge.ticks);
  for (int i = 0; i < 3; ++i)
    EXPECT_EQ(r.section.mag.hard_iron_uT[i], edge.section.mag.hard_iron_uT[i]);
}

// host-sim's replay of a trace recorded with polled data-ready (record-broad --poll-us) polls the
// same way, call for call, and the loop's orientations equal those of the INT-line trace.
TEST(PolledTrace, ReplaysToTheOrientationsOfTheIntLine) {
  trace::Trace edge, polled;
  std::string err;
  ASSERT_TRUE(trace::parse_trace(node_trace("tumble", "20"), "edge.trace", edge, err)) << err;
  ASSERT_TRUE(trace::parse_trace(node_trace("tumble", "20", 2000), "poll.trace", polled, err))
      << err;
  ASSERT_FALSE(polled.header.devices.empty());
  EXPECT_EQ(polled.header.devices[0].get("data_ready"), "poll");
  EXPECT_EQ(polled.header.devices[0].get("poll_interval_us"), "2000");
  EXPECT_GT(polled.records.size(), 3 * edge.records.size());  // the polls and sleeps
  NodeRunResult a, b;
  ASSERT_TRUE(replay_node(edge, "edge.trace", ScalarKind::kFloat, a, err)) << err;
  ASSERT_TRUE(replay_node(polled, "poll.trace", ScalarKind::kFloat, b, err)) << err;
  EXPECT_EQ(a.q_nav_body.size(), 2000u);
  EXPECT_EQ(b.q_nav_body, a.q_nav_body);
  EXPECT_EQ(b.counters.missed_data_ready, 0u);
}

}  // namespace
