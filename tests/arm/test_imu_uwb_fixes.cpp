// Each fix of imu_uwb_corrected, one test: "given the paper's equation, this goes wrong; with the
// fix, it does not". Noise-free synthetic motion from the arm model, so the failures are the
// equations'.
#include <gtest/gtest.h>

#include <cmath>

#include "bracelet/kernels/imu_uwb.hpp"

namespace k = bracelet::kernels;
using Q = k::Quat<double>;
using V = Eigen::Vector3d;

namespace {

Q axis_angle(const V& axis, double angle) {
  const V a = axis.normalized() * std::sin(angle / 2);
  return Q(std::cos(angle / 2), a.x(), a.y(), a.z());
}

struct RunResult {
  double err_ua_m = 0, err_fa_m = 0;  // final unit position errors
  k::Mat7<double> cov_ua;
};

// Upper arm flexes about +x at rate w_ua, forearm (absolute) at w_ua + w_el, from the neutral pose,
// for `ticks` at 100 Hz; gyros exact (body rate = world rate for a fixed axis),
// accelerometer/magnetometer consistent with the true orientation, beta 0 so the orientation is the
// exact gyro integration. UWB every 10th tick at the true tag (with_uwb) or never.
RunResult run(const k::ImuUwbFixes& fixes, double w_ua, double w_el, int ticks, bool with_uwb) {
  k::ArmParams<double> arm;
  k::ImuUwbParams<double> prm;
  prm.fixes = fixes;
  prm.madgwick.beta_rad_s = 0.0;
  k::ImuUwbArm<double> f(arm, prm);
  const auto p0 = k::arm_forward(arm, k::quat_identity<double>(), k::quat_identity<double>());
  f.reset(p0.unit_ua_m, k::quat_identity<double>(), p0.unit_fa_m, k::quat_identity<double>());
  k::ImuSample<double> ua, fa;
  ua.gyr_rad_s = V(w_ua, 0, 0);
  fa.gyr_rad_s = V(w_ua + w_el, 0, 0);
  k::ArmPose<double> truth = p0;
  for (int i = 1; i <= ticks; ++i) {
    const double t = i * 0.01;
    truth = k::arm_forward(arm, axis_angle(V::UnitX(), w_ua * t),
                           axis_angle(V::UnitX(), (w_ua + w_el) * t));
    const bool fix = with_uwb && i % 10 == 0;
    f.step(ua, fa, fix ? &truth.tag_ua_m : nullptr, fix ? &truth.tag_fa_m : nullptr);
  }
  RunResult r;
  r.err_ua_m = (f.upper_arm().state().p_nav_m - truth.unit_ua_m).norm();
  r.err_fa_m = (f.forearm().state().p_nav_m - truth.unit_fa_m).norm();
  r.cov_ua = f.upper_arm().state().cov;
  return r;
}

}  // namespace

TEST(ImuUwbFixes, RotateAboutShoulder) {
  // 60 deg of shoulder flexion in 1 s, IMU only: eq. 29 turns the unit about the anchor-frame
  // origin (2.4 m away), the fix about the shoulder.
  k::ImuUwbFixes paper = k::ImuUwbFixes::paper();
  k::ImuUwbFixes fixed = paper;
  fixed.rotate_about_shoulder = true;
  const double w = (M_PI / 3);
  EXPECT_GT(run(paper, w, 0.0, 100, false).err_ua_m, 1.0);
  EXPECT_LT(run(fixed, w, 0.0, 100, false).err_ua_m, 1e-9);
}

TEST(ImuUwbFixes, ForearmThroughElbow) {
  // Upper arm still, 90 deg of elbow flexion: eq. 30 swings the vector from the upper-arm unit (6
  // cm above the elbow) with the forearm, the fix only the part below the elbow.
  k::ImuUwbFixes base = k::ImuUwbFixes::paper();
  base.rotate_about_shoulder = true;
  k::ImuUwbFixes fixed = base;
  fixed.forearm_through_elbow = true;
  const double w = M_PI / 2;
  const RunResult a = run(base, 0.0, w, 100, false);
  const RunResult b = run(fixed, 0.0, w, 100, false);
  EXPECT_GT(a.err_fa_m, 0.05);
  EXPECT_LT(b.err_fa_m, 1e-9);
  EXPECT_LT(a.err_ua_m, 1e-9);
}

TEST(ImuUwbFixes, TrueJacobianCouplesPositionAndOrientation) {
  // With the paper's F (position block I, no dp/dq) and a diagonal P0, orientation and position
  // never acquire a cross-covariance while rotating; with the true Jacobian they do.
  k::ImuUwbFixes base = k::ImuUwbFixes::corrected();
  base.true_jacobian = false;
  base.tag_lever_arm = false;  // the lever arm would couple them in the update too
  k::ImuUwbFixes fixed = base;
  fixed.true_jacobian = true;
  const RunResult a = run(base, 1.0, 0.0, 50, false);
  const RunResult b = run(fixed, 1.0, 0.0, 50, false);
  EXPECT_EQ((a.cov_ua.topRightCorner<3, 4>().cwiseAbs().maxCoeff()), 0.0);
  EXPECT_GT((b.cov_ua.topRightCorner<3, 4>().cwiseAbs().maxCoeff()), 1e-6);
}

TEST(ImuUwbFixes, PositionProcessNoiseKeepsTheGainUp) {
  // Static arm, 100 s of UWB fixes: without position process noise the position variance (and so
  // the gain) decays like 1/n; with the random walk it settles.
  k::ImuUwbFixes base = k::ImuUwbFixes::corrected();
  base.position_process_noise = false;
  k::ImuUwbFixes fixed = base;
  fixed.position_process_noise = true;
  const RunResult a = run(base, 0.0, 0.0, 10000, true);
  const RunResult b = run(fixed, 0.0, 0.0, 10000, true);
  // 1000 fixes of sigma_P = 0.1 m: variance about 0.01 / 1000 = 1e-5 m^2 without the random walk.
  EXPECT_LT(a.cov_ua(0, 0), 2e-5);
  EXPECT_GT(b.cov_ua(0, 0), 1e-3);
}

TEST(ImuUwbFixes, FullRankInitialCovariance) {
  // P_iu0 with every element 0.1 is rank 1 and, with no position process noise, the position block
  // stays rank 1 after updates: the UWB can correct position along one direction only.
  const RunResult a = run(k::ImuUwbFixes::paper(), 0.0, 0.0, 200, true);
  k::ImuUwbFixes fixed = k::ImuUwbFixes::paper();
  fixed.full_rank_p0 = true;
  const RunResult b = run(fixed, 0.0, 0.0, 200, true);
  const Eigen::JacobiSVD<Eigen::Matrix3d> sa(a.cov_ua.topLeftCorner<3, 3>());
  const Eigen::JacobiSVD<Eigen::Matrix3d> sb(b.cov_ua.topLeftCorner<3, 3>());
  EXPECT_LT(sa.singularValues()(1), 1e-12 * sa.singularValues()(0) + 1e-15);
  EXPECT_GT(sb.singularValues()(2), 1e-5);
  // And P_iu0 itself.
  k::ImuUwbParams<double> prm;
  k::ImuUwbSegment<double> seg(prm, V::Zero(), V::Zero());
  seg.reset(V::Zero(), k::quat_identity<double>());
  const Eigen::JacobiSVD<k::Mat7<double>> s0(seg.state().cov);
  EXPECT_NEAR(s0.singularValues()(0), 0.7, 1e-12);
  EXPECT_LT(s0.singularValues()(1), 1e-12);
}

TEST(ImuUwbFixes, TagLeverArm) {
  // Static arm, UWB at the true tag (3 cm from the unit): H = [I 0] converges the unit position
  // onto the tag (3 cm off); with h = p + C(q) t it converges onto the unit.
  k::ImuUwbFixes base = k::ImuUwbFixes::corrected();
  base.tag_lever_arm = false;
  k::ImuUwbFixes fixed = base;
  fixed.tag_lever_arm = true;
  const RunResult a = run(base, 0.0, 0.0, 3000, true);
  const RunResult b = run(fixed, 0.0, 0.0, 3000, true);
  EXPECT_NEAR(a.err_ua_m, 0.03, 0.005);
  EXPECT_LT(b.err_ua_m, 0.002);
}
