// `best` on a trial simulated by host-sim/sim (paper profile, a seed not used for tuning): below
// imu_rk4 and uwb, forearm mean per axis <= 1.2 cm, and 2 % NLOS outliers (0.3-3 m) within 20 % of
// the outlier-free run (issue 8).
#include <gtest/gtest.h>

#include "fusion/run_fusion.hpp"
#include "sim/eval_arm.hpp"
#include "sim/simulator.hpp"

namespace {

using namespace bracelet::hostsim;

sim::ArmRmse rmse_of(const Recording& rec, const sim::ArmEstimate& est) {
  sim::ArmRmse r;
  std::string error;
  EXPECT_TRUE(sim::arm_rmse(rec, est, r, error)) << error;
  return r;
}

sim::ArmRmse run_best(const Recording& rec, const fusion::FusionRunOptions& opt = {}) {
  fusion::FusionRunResult fr;
  std::string error;
  EXPECT_TRUE(fusion::run_fusion(rec, opt, fr, error)) << error;
  EXPECT_EQ(fr.counters.numerical_faults, 0u);
  return rmse_of(rec, fr.filtered);
}

sim::ArmRmse run_method(const Recording& rec, sim::ArmMethod m) {
  sim::EvalOptions eo;
  eo.method = m;
  sim::ArmEstimate est;
  std::string error;
  EXPECT_TRUE(sim::run_arm_method(rec, eo, est, error)) << error;
  return rmse_of(rec, est);
}

double mean3(const double* v) {
  return (v[0] + v[1] + v[2]) / 3.0;
}

TEST(ArmFusionEval, BestBelowImuAndUwbOnASimulatedTrial) {
  const Recording rec = sim::simulate(sim::paper_profile(), 2, 21);
  const sim::ArmRmse best = run_best(rec);
  const sim::ArmRmse rk4 = run_method(rec, sim::ArmMethod::kImuRk4);
  const sim::ArmRmse uwb = run_method(rec, sim::ArmMethod::kUwb);
  for (int c = 0; c < 3; ++c) {
    EXPECT_LT(best.fa_cm[c], rk4.fa_cm[c]) << "forearm axis " << c;
    EXPECT_LT(best.fa_cm[c], uwb.fa_cm[c]) << "forearm axis " << c;
    EXPECT_LT(best.ua_cm[c], rk4.ua_cm[c]) << "upper arm axis " << c;
    EXPECT_LT(best.ua_cm[c], uwb.ua_cm[c]) << "upper arm axis " << c;
  }
  EXPECT_LE(mean3(best.fa_cm), 1.2);

  sim::SimProfile p = sim::paper_profile();
  p.uwb.nlos_probability = 0.02;
  p.uwb.nlos_min_m = 0.3;
  p.uwb.nlos_max_m = 3.0;
  const Recording rec_nlos = sim::simulate(p, 2, 21);
  const sim::ArmRmse best_nlos = run_best(rec_nlos);
  EXPECT_LE(mean3(best_nlos.fa_cm), 1.2 * mean3(best.fa_cm));
  EXPECT_LE(mean3(best_nlos.ua_cm), 1.2 * mean3(best.ua_cm));
}

// The paper-real profile lifts the shoulder 5 cm per radian of elevation (shoulder girdle), which
// the rigid model cannot follow: the girdle states (off by default) take most of the vertical
// error away. Measured on this trial (held out): z 4.40 / 4.10 cm without, 1.96 / 1.55 with.
TEST(ArmFusionEval, GirdleStatesFollowTheRisingShoulder) {
  sim::SimProfile p;
  ASSERT_TRUE(sim::profile_by_name("paper-real", p));
  const Recording rec = sim::simulate(p, 1, 21);
  const sim::ArmRmse rigid = run_best(rec);
  fusion::FusionRunOptions opt;
  opt.params.estimate_girdle = true;
  const sim::ArmRmse girdle = run_best(rec, opt);
  EXPECT_LT(girdle.fa_cm[2], 0.6 * rigid.fa_cm[2]);
  EXPECT_LT(girdle.ua_cm[2], 0.6 * rigid.ua_cm[2]);
  EXPECT_LT(mean3(girdle.fa_cm), mean3(rigid.fa_cm));
  EXPECT_LT(mean3(girdle.ua_cm), mean3(rigid.ua_cm));
}

TEST(ArmFusionEval, MagneticRampNeedsAReferenceAndNlosCountsItsOutliers) {
  Recording rec = sim::simulate(sim::paper_profile(), 1, 22);
  const std::size_t n = rec.uwb_ua.size() + rec.uwb_fa.size();
  const std::size_t k = fusion::add_nlos_outliers(rec, 0.02, 0.3, 3.0, 5);
  EXPECT_GT(k, n / 100);
  EXPECT_LT(k, n / 25);
  std::string error;
  rec.reference.clear();
  EXPECT_FALSE(fusion::add_forearm_mag_ramp(rec, 20.0, 5.0, 60.0, error));
  EXPECT_NE(error.find("reference"), std::string::npos);
}

}  // namespace
