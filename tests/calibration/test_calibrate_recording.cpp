// Calibration from recordings (host-sim calibrate-*, calibration/calibrate.hpp) on synthetic
// recordings with known distortions (host-sim synth-orient): the parameters recovered, and what
// the calibration does to the orientation filters' heading on another recording of the same unit.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "bracelet/hosted/calibration_file.hpp"
#include "calibration/calibrate.hpp"
#include "commands.hpp"
#include "imu_node/node_run.hpp"
#include "io/imu_recording.hpp"
#include "orient/broad_error.hpp"
#include "orient/run_orientation.hpp"

namespace {

using namespace bracelet;
using namespace bracelet::hostsim;

int run(int (*cmd)(int, char**), std::vector<std::string> args) {
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  return cmd(static_cast<int>(argv.size()), argv.data());
}

// The unit's distortions (S not of determinant 1, not diagonal).
const char kHardIron[] = "12,-30,7.5";
const char kSoftIron[] = "1.05,0.03,-0.02,0.03,0.97,0.04,-0.02,0.04,1.0";
const char kGyroBias[] = "0.3,-0.25,0.15";  // deg/s
const char kAccOffset[] = "0.15,-0.2,0.3";
const char kAccScale[] = "1.01,0.985,1.02";

ImuRecording synth(const std::string& motion, const std::string& seed, double seconds = 60) {
  const std::string dir = ::testing::TempDir() + "calib_" + motion + "_" + seed;
  EXPECT_EQ(run(cmd_synth_orient,
                {"synth-orient", "--out", dir, "--motion", motion, "--seed", seed, "--seconds",
                 std::to_string(seconds), "--hard-iron", kHardIron, "--soft-iron", kSoftIron,
                 "--gyro-bias", kGyroBias, "--acc-offset", kAccOffset, "--acc-scale", kAccScale}),
            0);
  const std::string name = motion == "smooth"   ? "synthetic_rotation"
                           : motion == "tumble" ? "synthetic_tumble"
                                                : "synthetic_poses";
  ImuRecording rec;
  std::string err;
  EXPECT_TRUE(load_imu_recording(dir + "/" + name + ".mat", rec, err)) << err;
  return rec;
}

TEST(CalibrateRecording, MagRecoversHardAndSoftIronOfATumble) {
  const ImuRecording rec = synth("tumble", "5");
  hosted::CalibrationFile cal;
  std::string line;
  ASSERT_TRUE(calibrate_recording(rec, app::CalibrationMode::kMag, {}, cal, line)) << line;
  // Truth in the fit's convention: W = S^-1 scaled to determinant 1, F = |h| det(S)^(1/3).
  Eigen::Matrix3d s;
  s << 1.05, 0.03, -0.02, 0.03, 0.97, 0.04, -0.02, 0.04, 1.0;
  const double k = std::cbrt(s.determinant());
  const Eigen::Matrix3d w_true = s.inverse() * k;
  const double f_true = Eigen::Vector3d(0, 20, -45).norm() * k;
  const Eigen::Vector3d b_true(12, -30, 7.5);
  const Eigen::Vector3d b(cal.mag.hard_iron_uT[0], cal.mag.hard_iron_uT[1],
                          cal.mag.hard_iron_uT[2]);
  const Eigen::Matrix3d w =
      Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(&cal.mag.soft_iron[0][0]);
  const double b_err = (b - b_true).cwiseAbs().maxCoeff();
  const double w_err = ((w - w_true).array() / w_true.norm() * std::sqrt(3.0)).abs().maxCoeff();
  const double f_err = std::fabs(cal.mag.field_uT - f_true) / f_true;
  std::printf(
      "recovered: hard iron largest error %.3f uT, soft iron largest element error %.3f %% "
      "of the identity's scale, field %.3f uT (truth %.3f, %.3f %%), residual %.3f uT, "
      "coverage %.0f %%\n",
      b_err, 100 * w_err, cal.mag.field_uT, f_true, 100 * f_err, cal.mag.residual_uT,
      100 * cal.mag.coverage);
  EXPECT_LT(b_err, 0.5);
  EXPECT_LT(w_err, 0.01);
  EXPECT_LT(f_err, 0.01);
  EXPECT_NEAR(cal.mag.residual_uT, 0.3, 0.05);  // the magnetometer noise, 0.3 uT
  EXPECT_GT(cal.mag.coverage, 0.7);
}

TEST(CalibrateRecording, GyroAndAccFromSixPoses) {
  const ImuRecording rec = synth("poses", "6", 45);
  hosted::CalibrationFile cal;
  std::string line;
  ASSERT_TRUE(calibrate_recording(rec, app::CalibrationMode::kAcc, {}, cal, line)) << line;
  ASSERT_TRUE(calibrate_recording(rec, app::CalibrationMode::kGyro, {}, cal, line)) << line;
  const double off[3] = {0.15, -0.2, 0.3}, sc[3] = {1.01, 0.985, 1.02};
  const double bias[3] = {0.3, -0.25, 0.15};
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(cal.acc.offset_m_s2[i], off[i], 0.01) << i;
    EXPECT_NEAR(cal.acc.scale[i], sc[i], 0.001) << i;
    EXPECT_NEAR(cal.gyro.bias_rad_s[i] * 180 / M_PI, bias[i], 0.01) << i;
  }
  EXPECT_EQ(cal.acc.poses, 6);
  EXPECT_LT(cal.acc.residual_m_s2, 0.01);
  // The tumble has 3 s at rest only: not enough for the gyro (5 still windows).
  hosted::CalibrationFile none;
  EXPECT_FALSE(
      calibrate_recording(synth("tumble", "7", 20), app::CalibrationMode::kGyro, {}, none, line));
  EXPECT_NE(line.find("not enough still data"), std::string::npos) << line;
}

TEST(CalibrateRecording, HeadingOfAnotherSessionBeforeAndAfter) {
  // Calibrated on a tumble and on six poses; evaluated on a smooth rotation of the same unit.
  hosted::CalibrationFile cal;
  std::string line;
  ASSERT_TRUE(calibrate_recording(synth("tumble", "8"), app::CalibrationMode::kMag, {}, cal, line));
  const ImuRecording poses = synth("poses", "9", 45);
  ASSERT_TRUE(calibrate_recording(poses, app::CalibrationMode::kGyro, {}, cal, line));
  ASSERT_TRUE(calibrate_recording(poses, app::CalibrationMode::kAcc, {}, cal, line));
  const ImuRecording raw = synth("smooth", "10");
  ImuRecording fixed = raw;
  apply_calibration(fixed, cal);
  for (FilterKind f : {FilterKind::kMadgwickRk4, FilterKind::kBest}) {
    OrientOptions o;
    o.filter = f;
    const double before = broad_rmse(run_orientation(raw, o).q_nav_body, raw).heading_deg;
    const double after = broad_rmse(run_orientation(fixed, o).q_nav_body, fixed).heading_deg;
    std::printf("%s heading RMSE: %.2f deg uncalibrated, %.2f deg calibrated\n", to_string(f),
                before, after);
    EXPECT_GT(before, 5.0);
    EXPECT_LT(after, 1.5);
  }
}

TEST(CalibrateCommand, SectionsMergeIntoOneFileAndErrorsAreNamed) {
  const std::string dir = ::testing::TempDir() + "calib_cmd";
  ASSERT_EQ(run(cmd_synth_orient, {"synth-orient", "--out", dir, "--motion", "poses", "--seconds",
                                   "45", "--gyro-bias", kGyroBias}),
            0);
  const std::string mat = dir + "/synthetic_poses.mat", out = dir + "/cal.json";
  std::remove(out.c_str());
  EXPECT_EQ(run(cmd_calibrate_gyro, {"calibrate-gyro", mat, "--out", out}), 0);
  EXPECT_EQ(run(cmd_calibrate_acc, {"calibrate-acc", mat, "--out", out, "--sensor", "unit-7"}), 0);
  hosted::CalibrationFile c;
  std::string err;
  ASSERT_TRUE(hosted::load_calibration(out, c, err)) << err;
  EXPECT_TRUE(c.has_gyro && c.has_acc && !c.has_mag);
  EXPECT_EQ(c.sensor, "unit-7");
  // Six poses and the turns between them cover 43 % of the sphere: below the 70 % taken as
  // enough, so nothing is written; with --coverage 0.4 it is.
  EXPECT_EQ(run(cmd_calibrate_mag, {"calibrate-mag", mat, "--out", out}), 1);
  ASSERT_TRUE(hosted::load_calibration(out, c, err)) << err;
  EXPECT_FALSE(c.has_mag);
  EXPECT_EQ(run(cmd_calibrate_mag, {"calibrate-mag", mat, "--out", out, "--coverage", "0.4"}), 0);
  ASSERT_TRUE(hosted::load_calibration(out, c, err)) << err;
  EXPECT_TRUE(c.has_mag && c.has_gyro && c.has_acc);
  EXPECT_LT(c.mag.coverage, 0.5);
  // Usage errors.
  EXPECT_EQ(run(cmd_calibrate_mag, {"calibrate-mag", mat}), 2);
  EXPECT_EQ(run(cmd_calibrate_mag, {"calibrate-mag", mat, "--out", out, "--coverage", "1.5"}), 2);
  EXPECT_EQ(run(cmd_calibrate_mag, {"calibrate-mag", mat, "--out", out, "--bogus"}), 2);
  EXPECT_EQ(run(cmd_calibrate_mag, {"calibrate-mag", dir + "/missing.mat", "--out", out}), 1);
}

TEST(CalibrationInTraces, RecordBroadWritesTheLineAndReplayAppliesIt) {
  ImuRecording rec = synth("tumble", "12", 6);
  hosted::CalibrationFile cal;
  std::string line, err;
  cal.has_mag = true;
  cal.mag.hard_iron_uT[0] = 12;
  cal.mag.hard_iron_uT[1] = -30;
  cal.mag.hard_iron_uT[2] = 7.5;
  cal.mag.field_uT = 49;
  cal.sensor = "unit-3";
  NodeRecordOptions opt;
  opt.calibrated = true;
  opt.calibration = hosted::to_driver(cal);
  opt.calibration_sensor = cal.sensor;
  trace::Trace t;
  NodeRunResult live;
  ASSERT_TRUE(record_node(rec, opt, t, live, err)) << err;
  ASSERT_EQ(t.header.calibrations.size(), 1u);
  EXPECT_EQ(t.header.calibrations[0].name, "mpu9250");
  EXPECT_EQ(t.header.calibrations[0].get("sensor"), "unit-3");
  EXPECT_EQ(t.header.calibrations[0].get("mag_hard_iron_uT"), "12,-30,7.5");
  trace::Trace back;
  ASSERT_TRUE(trace::parse_trace(trace::format_trace(t), "c.trace", back, err)) << err;
  // The replay applies the trace's calibration: the same orientations as the node had.
  NodeRunResult replayed;
  ASSERT_TRUE(replay_node(back, "c.trace", ScalarKind::kFloat, replayed, err)) << err;
  EXPECT_EQ(replayed.q_nav_body, live.q_nav_body);
  // --calibration overrides it: with the identity the magnetometer is off by the hard iron.
  const drivers::mpu9250::Calibration identity;
  NodeRunResult raw;
  ASSERT_TRUE(replay_node(back, "c.trace", ScalarKind::kFloat, raw, err,
                          kernels::OrientFilterKind::kMadgwick, &identity))
      << err;
  ASSERT_EQ(raw.q_nav_body.size(), live.q_nav_body.size());
  EXPECT_NE(raw.q_nav_body, live.q_nav_body);
  // A malformed line is named.
  back.header.calibrations[0].settings.pop_back();
  EXPECT_FALSE(replay_node(back, "c.trace", ScalarKind::kFloat, raw, err));
  EXPECT_NE(err.find("c.trace: calibration mpu9250: calibration line without mag_soft_iron"),
            std::string::npos)
      << err;
}

}  // namespace
