// Kernel-level arm evaluation on simulated recordings: what each method must and must not do.
#include <gtest/gtest.h>

#include <cmath>

#include "sim/eval_arm.hpp"
#include "sim/simulator.hpp"

namespace sim = bracelet::hostsim::sim;
namespace hs = bracelet::hostsim;

namespace {

hs::Recording rec_of(const char* profile, int motion, double motion_s) {
  sim::SimProfile p;
  EXPECT_TRUE(sim::profile_by_name(profile, p));
  p.motion.motion_s = motion_s;
  return sim::simulate(p, motion, 1);
}

sim::ArmRmse eval(const hs::Recording& rec, sim::ArmMethod m, bool init_ref = true,
                  sim::UwbSolver solver = sim::UwbSolver::kPaperEkf) {
  sim::EvalOptions o;
  o.method = m;
  o.init_from_reference = init_ref;
  o.uwb_solver = solver;
  sim::ArmEstimate est;
  std::string err;
  EXPECT_TRUE(sim::run_arm_method(rec, o, est, err)) << err;
  EXPECT_EQ(est.t_s.size(), rec.imu_ua.size());
  sim::ArmRmse r;
  EXPECT_TRUE(sim::arm_rmse(rec, est, r, err)) << err;
  return r;
}

double worst(const sim::ArmRmse& r) {
  double w = 0;
  for (int i = 0; i < 3; ++i) w = std::max({w, r.ua_cm[i], r.fa_cm[i]});
  return w;
}

}  // namespace

TEST(EvalArm, IdealSensorsGiveCentimetreOrBetterForImuOnly) {
  const auto rec = rec_of("ideal", 2, 15.0);
  EXPECT_LT(worst(eval(rec, sim::ArmMethod::kImuRk4)), 1.0);
  EXPECT_LT(worst(eval(rec, sim::ArmMethod::kImuEuler)), 1.0);
  // From the still period instead of the reference: still within a few cm.
  EXPECT_LT(worst(eval(rec, sim::ArmMethod::kImuRk4, false)), 3.0);
}

TEST(EvalArm, UwbAloneWithIdealRangesTracksTheTag) {
  // Exact ranges: the EKF's position error is its random-walk lag plus the 3 cm tag lever arm.
  const auto rec = rec_of("ideal", 1, 15.0);
  const auto r = eval(rec, sim::ArmMethod::kUwb);
  EXPECT_LT(worst(r), 8.0);
  EXPECT_GT(worst(r), 0.5);  // the tag is not the unit
  const auto l = eval(rec, sim::ArmMethod::kUwb, true, sim::UwbSolver::kLsq);
  EXPECT_LT(worst(l), 8.0);
}

TEST(EvalArm, PaperFilterAsWrittenRotatesAboutTheOriginAndFails) {
  // eq. 29 as printed turns the unit about the anchor-frame origin, 2.4 m from the shoulder:
  // decimetres of error even with exact sensors. Read as its authors must have run it (about the
  // shoulder and the elbow, imu_uwb) and with every fix (imu_uwb_corrected), a few cm.
  const auto rec = rec_of("ideal", 1, 15.0);
  EXPECT_GT(worst(eval(rec, sim::ArmMethod::kImuUwbLiteral)), 20.0);
  EXPECT_LT(worst(eval(rec, sim::ArmMethod::kImuUwb)), 5.0);
  EXPECT_LT(worst(eval(rec, sim::ArmMethod::kImuUwbCorrected)), 5.0);
}

// The calibration pose: units turned any way on the segments, the subject facing anywhere. With
// the mountings from the still start every IMU method gives what it gives with the mountings
// known (the reference's first pose is the mounting: equal), and without them (the paper's sensor
// = segment frame) it is centimetres off.
TEST(EvalArm, MountingFromTheCalibrationPose) {
  for (int motion : {1, 2}) {
    const auto rec = rec_of("worn", motion, 15.0);
    for (sim::ArmMethod m :
         {sim::ArmMethod::kImuRk4, sim::ArmMethod::kImuUwb, sim::ArmMethod::kImuUwbCorrected}) {
      sim::EvalOptions o;
      o.method = m;
      auto run = [&](sim::MountSource src, bool ref) {
        o.mount = src;
        o.init_from_reference = ref;
        sim::ArmEstimate est;
        std::string err;
        EXPECT_TRUE(sim::run_arm_method(rec, o, est, err)) << err;
        sim::ArmRmse r;
        EXPECT_TRUE(sim::arm_rmse(rec, est, r, err)) << err;
        return r;
      };
      const sim::ArmRmse truth = run(sim::MountSource::kTruth, true);
      const sim::ArmRmse ref = run(sim::MountSource::kCalibrate, true);
      const sim::ArmRmse truth_still = run(sim::MountSource::kTruth, false);
      const sim::ArmRmse still = run(sim::MountSource::kCalibrate, false);
      const sim::ArmRmse none = run(sim::MountSource::kNone, true);
      for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(ref.fa_cm[c], truth.fa_cm[c], 0.01) << sim::arm_method_name(m) << c;
        EXPECT_NEAR(ref.ua_cm[c], truth.ua_cm[c], 0.01) << sim::arm_method_name(m) << c;
        // From the still start's accelerometer and magnetometer: within a centimetre.
        EXPECT_LT(std::abs(still.fa_cm[c] - truth_still.fa_cm[c]), 1.0)
            << sim::arm_method_name(m) << c;
        EXPECT_LT(std::abs(still.ua_cm[c] - truth_still.ua_cm[c]), 1.0)
            << sim::arm_method_name(m) << c;
      }
      if (m == sim::ArmMethod::kImuRk4) {
        EXPECT_GT(worst(none), worst(truth) + 1.0);
      }
    }
  }
}

TEST(EvalArm, RecordingThatDoesNotStartStillIsAnErrorNamingTheUnit) {
  auto rec = rec_of("paper", 1, 2.0);
  rec.arm_extra = bracelet::hostsim::Json::object();  // no still_s: detected
  for (std::size_t i = 0; i < rec.imu_fa.size(); ++i)
    rec.imu_fa[i].gyr_rad_s.x() += 0.5 * std::sin(6.0 * rec.imu_fa[i].t_s);  // the forearm swings
  sim::EvalOptions o;
  o.method = sim::ArmMethod::kImuRk4;
  sim::ArmEstimate est;
  std::string err;
  EXPECT_FALSE(sim::run_arm_method(rec, o, est, err));
  EXPECT_NE(err.find("imu_forearm.csv"), std::string::npos) << err;
  EXPECT_NE(err.find("still"), std::string::npos) << err;
  // The paper's assumption needs no calibration pose.
  o.mount = sim::MountSource::kNone;
  EXPECT_TRUE(sim::run_arm_method(rec, o, est, err)) << err;
}

TEST(EvalArm, MultilaterationRecoversAPoint) {
  const std::vector<Eigen::Vector3d> a = {{0, 0, 0.5}, {3, 3, 0.5}, {3, 0, 2.5}, {0, 3, 2.5}};
  const Eigen::Vector3d truth(1.6, 1.4, 1.1);
  std::vector<double> r;
  for (const auto& x : a) r.push_back((truth - x).norm());
  Eigen::Vector3d p(1.5, 1.5, 1.4);
  ASSERT_TRUE(sim::multilaterate(a, r, p));
  EXPECT_LT((p - truth).norm(), 1e-6);
  // Degenerate: a start at an anchor.
  Eigen::Vector3d q = a[0];
  EXPECT_FALSE(sim::multilaterate(a, r, q));
}

TEST(EvalArm, RejectsMismatchedInput) {
  auto rec = rec_of("ideal", 1, 1.0);
  rec.imu_fa.pop_back();
  sim::EvalOptions o;
  sim::ArmEstimate est;
  std::string err;
  EXPECT_FALSE(sim::run_arm_method(rec, o, est, err));
  EXPECT_NE(err.find("imu_forearm.csv"), std::string::npos);
  auto rec2 = rec_of("ideal", 1, 1.0);
  rec2.reference.clear();
  o.init_from_reference = true;
  EXPECT_FALSE(sim::run_arm_method(rec2, o, est, err));
}

TEST(EvalArm, ParseFixes) {
  bracelet::kernels::ImuUwbFixes f;
  std::string err;
  ASSERT_TRUE(sim::parse_fixes("rotate_about_shoulder,tag_lever_arm", f, err));
  EXPECT_TRUE(f.rotate_about_shoulder && f.tag_lever_arm);
  EXPECT_FALSE(f.forearm_through_elbow || f.true_jacobian || f.position_process_noise ||
               f.full_rank_p0);
  ASSERT_TRUE(sim::parse_fixes("all", f, err));
  EXPECT_TRUE(f.full_rank_p0 && f.true_jacobian);
  EXPECT_FALSE(sim::parse_fixes("rotate_about_shoulder,bogus", f, err));
  EXPECT_NE(err.find("bogus"), std::string::npos);
}
