// Kernel-level arm evaluation on simulated recordings: what each method must and must not do.
#include <gtest/gtest.h>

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
  // eq. 29 turns the unit about the anchor-frame origin, 2.4 m from the shoulder: decimetres of
  // error even with exact sensors; the corrected filter stays within a few cm.
  const auto rec = rec_of("ideal", 1, 15.0);
  EXPECT_GT(worst(eval(rec, sim::ArmMethod::kImuUwb)), 20.0);
  EXPECT_LT(worst(eval(rec, sim::ArmMethod::kImuUwbCorrected)), 5.0);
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
