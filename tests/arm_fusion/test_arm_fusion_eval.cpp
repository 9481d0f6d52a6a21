// `best` on a trial simulated by host-sim/sim (paper profile, a seed not used for tuning): below
// imu_rk4 and uwb, forearm mean per axis <= 1.2 cm, and 2 % NLOS outliers (0.3-3 m) within 20 % of
// the outlier-free run.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "bracelet/app/best_settings.hpp"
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

// Held-out seed 21 (the defaults were chosen on seeds 1-2): over motions 1-3 of the `paper` and
// `worn` profiles (units turned on the arm, any facing, a carrying angle, pronation), best's mean
// per axis is below imu_rk4's and uwb's on every axis of both units, the forearm's at most 1.2
// cm; 2 % NLOS outliers (0.3-3 m) cost at most 20 %. (Per trial it is not below on every axis in
// every trial: host-sim/fusion/README.md.)
TEST(ArmFusionEval, BestBelowImuAndUwbOnHeldOutTrials) {
  for (const char* profile : {"paper", "worn"}) {
    sim::SimProfile p;
    ASSERT_TRUE(sim::profile_by_name(profile, p));
    sim::ArmRmse best, rk4, uwb;
    double best_nlos[2] = {0, 0};
    for (int motion = 1; motion <= 3; ++motion) {
      const Recording rec = sim::simulate(p, motion, 21);
      const sim::ArmRmse b = run_best(rec), r = run_method(rec, sim::ArmMethod::kImuRk4),
                         u = run_method(rec, sim::ArmMethod::kUwb);
      for (int c = 0; c < 3; ++c) {
        best.fa_cm[c] += b.fa_cm[c] / 3;
        best.ua_cm[c] += b.ua_cm[c] / 3;
        rk4.fa_cm[c] += r.fa_cm[c] / 3;
        rk4.ua_cm[c] += r.ua_cm[c] / 3;
        uwb.fa_cm[c] += u.fa_cm[c] / 3;
        uwb.ua_cm[c] += u.ua_cm[c] / 3;
      }
      sim::SimProfile pn = p;
      pn.uwb.nlos_probability = 0.02;
      pn.uwb.nlos_min_m = 0.3;
      pn.uwb.nlos_max_m = 3.0;
      const sim::ArmRmse bn = run_best(sim::simulate(pn, motion, 21));
      best_nlos[0] += mean3(bn.fa_cm) / 3;
      best_nlos[1] += mean3(bn.ua_cm) / 3;
    }
    for (int c = 0; c < 3; ++c) {
      EXPECT_LT(best.fa_cm[c], rk4.fa_cm[c]) << profile << " forearm axis " << c;
      EXPECT_LT(best.fa_cm[c], uwb.fa_cm[c]) << profile << " forearm axis " << c;
      EXPECT_LT(best.ua_cm[c], rk4.ua_cm[c]) << profile << " upper arm axis " << c;
      EXPECT_LT(best.ua_cm[c], uwb.ua_cm[c]) << profile << " upper arm axis " << c;
    }
    EXPECT_LE(mean3(best.fa_cm), 1.2) << profile;
    EXPECT_LE(best_nlos[0], 1.2 * mean3(best.fa_cm)) << profile;
    EXPECT_LE(best_nlos[1], 1.2 * mean3(best.ua_cm)) << profile;
  }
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

// paper-real straps each unit on 3 deg (per axis) off its segment. The mounting states (off by
// default) learn that rotation from the ranges as the arm turns. Over the 9 held-out trials of
// seeds 11-13 with the settings for a human subject (kBestHumanSubject): the
// misalignment of each unit's long axis at the end of the trial (the part of the mounting the
// positions depend on), and the horizontal errors against the same settings without the mounting
// states. The true mounting is the unit orientation of the same trial simulated without mounting
// error, seen from the one with (at t = 0, before the soft-tissue motion starts: q_unit = q_seg (x)
// q_m).
// paper-real's units sit 3 deg off their segments (per axis): the calibration pose finds the
// mounting (the long axis left within the still start's accelerometer bias), and the positions
// are better than with the paper's sensor = segment frame. The optional mounting states then add
// little (measured on these held-out trials and printed).
TEST(ArmFusionEval, MountingFromTheCalibrationPoseAndTheMountingStates) {
  namespace k = bracelet::kernels;
  auto axis_deg = [](const k::Quat<double>& a, const k::Quat<double>& b) {
    const Eigen::Vector3d ua =
        k::quat_rotate<double>(k::quat_conj<double>(a), Eigen::Vector3d::UnitZ());
    const Eigen::Vector3d ub =
        k::quat_rotate<double>(k::quat_conj<double>(b), Eigen::Vector3d::UnitZ());
    return std::acos(std::min(1.0, ua.dot(ub))) * 180.0 / M_PI;
  };
  double before[2] = {0, 0}, after[2] = {0, 0}, xy_none = 0, xy_cal = 0, xy_states = 0;
  int n = 0;
  for (int seed : {11, 12, 13}) {
    for (int motion = 1; motion <= 3; ++motion) {
      sim::SimProfile p;
      ASSERT_TRUE(sim::profile_by_name("paper-real", p));
      const Recording rec = sim::simulate(p, motion, seed);
      sim::SimProfile p0 = p;
      p0.options.mounting_error_sigma_deg = 0.0;
      const Recording rec0 = sim::simulate(p0, motion, seed);
      const k::Quat<double> m_true[2] = {
          k::quat_mul<double>(k::quat_conj<double>(rec0.reference[0].q_nav_ua),
                              rec.reference[0].q_nav_ua),
          k::quat_mul<double>(k::quat_conj<double>(rec0.reference[0].q_nav_fa),
                              rec.reference[0].q_nav_fa)};
      fusion::FusionRunOptions opt;  // started as the node is: from the still period
      ASSERT_EQ(bracelet::app::set_best_human_subject(opt.params),
                bracelet::app::BestSetStatus::kOk);
      opt.params.estimate_mount = false;
      opt.mount = sim::MountSource::kNone;
      const sim::ArmRmse none = run_best(rec, opt);
      opt.mount = sim::MountSource::kCalibrate;
      fusion::FusionRunResult fr;
      std::string error;
      ASSERT_TRUE(fusion::run_fusion(rec, opt, fr, error)) << error;
      EXPECT_EQ(fr.counters.numerical_faults, 0u);
      const sim::ArmRmse cal = rmse_of(rec, fr.filtered);
      const k::Quat<double> m_est[2] = {fr.final_state.mount_ua, fr.final_state.mount_fa};
      for (int u = 0; u < 2; ++u) {
        before[u] += axis_deg(m_true[u], k::quat_identity<double>());
        after[u] += axis_deg(m_true[u], m_est[u]);
      }
      opt.params.estimate_mount = true;
      const sim::ArmRmse states = run_best(rec, opt);
      xy_none += none.fa_cm[0] + none.fa_cm[1] + none.ua_cm[0] + none.ua_cm[1];
      xy_cal += cal.fa_cm[0] + cal.fa_cm[1] + cal.ua_cm[0] + cal.ua_cm[1];
      xy_states += states.fa_cm[0] + states.fa_cm[1] + states.ua_cm[0] + states.ua_cm[1];
      ++n;
    }
  }
  for (int u = 0; u < 2; ++u) {
    std::printf("unit %d: long-axis misalignment %.2f deg, left %.2f deg (mean of %d)\n", u,
                before[u] / n, after[u] / n, n);
    EXPECT_GT(before[u] / n, 2.0) << u;  // a misalignment worth finding
    EXPECT_LT(after[u], 0.5 * before[u]) << u;
  }
  std::printf(
      "x + y of both units, mean: %.2f cm sensor = segment, %.2f cm calibrated, %.2f cm with the "
      "mounting states too\n",
      xy_none / n, xy_cal / n, xy_states / n);
  EXPECT_LT(xy_cal, 0.95 * xy_none);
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

TEST(ArmFusionEval, AttitudeConsistencyOfAKnownError) {
  namespace k = bracelet::kernels;
  // q_true = Exp(e) (x) q_est with e = (0.01, -0.02, 0.005) rad, P = diag(s^2): the RMS is |e_i|,
  // sigma s_i, NEES sum (e_i / s_i)^2 = 1 + 4 + 1 = 6.
  const Eigen::Vector3d e(0.01, -0.02, 0.005), s(0.01, 0.01, 0.005);
  const k::Quat<double> q_true = k::quat_normalized(k::Quat<double>(0.9, 0.1, -0.3, 0.2));
  const double a = e.norm();
  const k::Quat<double> exp_minus_e(std::cos(a / 2), -e.x() / a * std::sin(a / 2),
                                    -e.y() / a * std::sin(a / 2), -e.z() / a * std::sin(a / 2));
  const k::Quat<double> q_est = k::quat_mul(exp_minus_e, q_true);
  fusion::AttitudeConsistencyAcc acc;
  const Eigen::Matrix3d P = s.cwiseProduct(s).asDiagonal();
  for (int i = 0; i < 10; ++i) {
    acc.add(0, q_true, q_est, &P);
    acc.add(1, q_true, -q_true, &P);  // the same rotation: no error
  }
  const Eigen::Matrix3d zero = Eigen::Matrix3d::Zero();
  acc.add(1, q_true, q_true, &zero);  // not positive definite: RMS only
  const fusion::AttitudeConsistency r = acc.result();
  constexpr double kDeg = 180.0 / M_PI;
  EXPECT_EQ(r.samples, 10u);
  EXPECT_EQ(acc.singular(), 1u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(r.rmse_deg[0][i], std::abs(e(i)) * kDeg, 1e-9);
    EXPECT_NEAR(r.sigma_deg[0][i], s(i) * kDeg, 1e-9);
    EXPECT_NEAR(r.rmse_deg[1][i], 0.0, 1e-9);
  }
  EXPECT_NEAR(r.nees[0], 6.0, 1e-6);
  EXPECT_NEAR(r.nees[1], 0.0, 1e-9);
  EXPECT_TRUE(r.has_covariance);

  // Without a covariance: the RMS only.
  fusion::AttitudeConsistencyAcc plain;
  for (int u = 0; u < 2; ++u) plain.add(u, q_true, q_est, nullptr);
  const fusion::AttitudeConsistency p = plain.result();
  EXPECT_FALSE(p.has_covariance);
  EXPECT_NEAR(p.rmse_deg[1][1], std::abs(e(1)) * kDeg, 1e-9);
  EXPECT_EQ(p.sigma_deg[1][1], 0.0);
  EXPECT_EQ(p.nees[1], 0.0);
}

// The filter's attitude covariance is honest on held-out trials: the mean NEES (3 dof, 3 expected)
// stays at most 6 per unit over motions 1-3 of seed 21 (printed: 1.3 and 2.1). An overconfident
// tuning fails this: mag_sigma = 0.03 with gyr_noise = 1e-3 prints 19.1 and 20.7.
TEST(ArmFusionEval, AttitudeCovarianceIsNotOverconfident) {
  for (const bool overconfident : {false, true}) {
    double nees[2] = {};
    for (int motion = 1; motion <= 3; ++motion) {
      const Recording rec = sim::simulate(sim::paper_profile(), motion, 21);
      fusion::FusionRunOptions opt;
      if (overconfident) {
        opt.params.mag_sigma_rad = 0.03;
        opt.params.gyr_noise_rad_s_rt_hz = 1e-3;
      }
      fusion::FusionRunResult fr;
      std::string error;
      ASSERT_TRUE(fusion::run_fusion(rec, opt, fr, error)) << error;
      EXPECT_EQ(fr.attitude.samples, rec.imu_ua.size());
      for (int u = 0; u < 2; ++u) nees[u] += fr.attitude.nees[u] / 3.0;
    }
    for (int u = 0; u < 2; ++u) {
      if (overconfident) {
        EXPECT_GT(nees[u], 6.0) << "unit " << u;
      } else {
        EXPECT_LE(nees[u], 6.0) << "unit " << u;
      }
    }
  }
}

// With the mounting estimated (paper-real, the human-subject settings) the filter's q is still the
// unit's orientation: mean NEES over motions 1-3 of seed 21 printed 3.2 and 5.4; compared as
// q (x) q_m (the segment's rotated on by the mounting once more) it was 10.4 and 17.5.
TEST(ArmFusionEval, AttitudeCheckWithTheMountingEstimated) {
  sim::SimProfile p;
  ASSERT_TRUE(sim::profile_by_name("paper-real", p));
  double nees[2] = {};
  for (int motion = 1; motion <= 3; ++motion) {
    const Recording rec = sim::simulate(p, motion, 21);
    fusion::FusionRunOptions opt;
    ASSERT_EQ(bracelet::app::set_best_human_subject(opt.params), bracelet::app::BestSetStatus::kOk);
    ASSERT_TRUE(opt.params.estimate_mount);
    fusion::FusionRunResult fr;
    std::string error;
    ASSERT_TRUE(fusion::run_fusion(rec, opt, fr, error)) << error;
    for (int u = 0; u < 2; ++u) nees[u] += fr.attitude.nees[u] / 3.0;
  }
  for (int u = 0; u < 2; ++u) EXPECT_LE(nees[u], 8.0) << "unit " << u;
}

}  // namespace
