// `imu_uwb` (ImuUwbFixes::as_run: eq. 29-30 about the shoulder and the elbow, every other choice
// as printed) against a slow textbook reference of the same reading, written here from the
// equations: dense 7-state matrices, the RK4 transition built from the rate matrices, the
// standard (I - K H) P update. The orientation step of eq. 28 is the Madgwick kernel in both
// (tested on its own in tests/kernels).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <Eigen/Dense>

#include "bracelet/kernels/imu_uwb.hpp"

namespace {

namespace k = bracelet::kernels;
using V = Eigen::Vector3d;
using Q = Eigen::Vector4d;
using M7 = Eigen::Matrix<double, 7, 7>;

Eigen::Matrix4d omega(const V& w) {  // q_dot = 1/2 Omega(w) q for q (x) [0 w]
  Eigen::Matrix4d o;
  o << 0, -w(0), -w(1), -w(2), w(0), 0, w(2), -w(1), w(1), -w(2), 0, w(0), w(2), w(1), -w(0), 0;
  return o;
}

// RK4 of q_dot = 1/2 Omega q with k1 at w(t-1), k2 and k3 at the mid-point rate, k4 at w(t)
// (eq. 8 with the corrections of the paper's summary), as a matrix: q_t = M q_{t-1}.
Eigen::Matrix4d rk4_matrix(const V& w_prev, const V& w, double dt) {
  const V w_mid = 0.5 * (w_prev + w);
  const Eigen::Matrix4d I = Eigen::Matrix4d::Identity();
  const Eigen::Matrix4d a1 = 0.5 * omega(w_prev), a2 = 0.5 * omega(w_mid), a4 = 0.5 * omega(w);
  const Eigen::Matrix4d k1 = a1, k2 = a2 * (I + 0.5 * dt * k1), k3 = a2 * (I + 0.5 * dt * k2),
                        k4 = a4 * (I + dt * k3);
  return I + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
}

Eigen::Matrix4d left_matrix(const Q& q) {  // q (x) n = left_matrix(q) n
  Eigen::Matrix4d m;
  m << q(0), -q(1), -q(2), -q(3), q(1), q(0), -q(3), q(2), q(2), q(3), q(0), -q(1), q(3), -q(2),
      q(1), q(0);
  return m;
}

struct RefSegment {
  V p;
  Q q;
  M7 P;
  k::Madgwick<double> mad;
  V bias;
  explicit RefSegment(const k::MadgwickParams<double>& mp) : mad(mp) {}
};

struct Ref {
  double dt, sigma_g, sigma_p;
  V shoulder, to_elbow_unit;
  RefSegment ua, fa;
  Ref(const k::ImuUwbParams<double>& prm, const k::ArmParams<double>& arm)
      : dt(prm.madgwick.sample_period_s),
        sigma_g(prm.sigma_g_rad_s),
        sigma_p(prm.sigma_p_m),
        shoulder(arm.shoulder_nav_m),
        to_elbow_unit(k::quat_rotate<double>(k::quat_conj<double>(arm.upper_arm.q_seg_unit),
                                             k::arm_unit_ua_to_elbow(arm))),
        ua(prm.madgwick),
        fa(prm.madgwick) {
    ua.bias = prm.gyr_bias_ua_rad_s;
    fa.bias = prm.gyr_bias_fa_rad_s;
  }
  void reset(RefSegment& s, const V& p, const Q& q) {
    s.p = p;
    s.q = q;
    s.P.setConstant(0.1);  // P_iu0: every element 0.1
    s.mad.reset(q);
  }
  void predict(RefSegment& s, const k::ImuSample<double>& imu, const V& a_prev, const V& a_t) {
    const V w = imu.gyr_rad_s - s.bias;  // eq. 28
    const V w_prev = s.mad.state().has_prev_gyr ? V(s.mad.state().gyr_prev_rad_s) : w;
    const Eigen::Matrix4d M = rk4_matrix(w_prev, w, dt);
    const Q q_prev = s.q;
    s.mad.state().q_nav_body = q_prev;
    s.mad.update(w, imu.acc_m_s2, imu.mag_uT);
    s.q = s.mad.state().q_nav_body;
    // eq. 29 / 30 about the pivot (the shoulder; the elbow for the forearm).
    s.p = a_t + k::quat_to_rotmat<double>(s.q) * k::quat_to_rotmat<double>(q_prev).transpose() *
                    (s.p - a_prev);
    M7 F = M7::Zero();  // eq. 31 as printed: I on position, the integration on q
    F.topLeftCorner<3, 3>().setIdentity();
    F.bottomRightCorner<4, 4>() = M;
    Eigen::Matrix<double, 7, 4> L = Eigen::Matrix<double, 7, 4>::Zero();  // eq. 32
    L.bottomRows<4>() = 0.5 * dt * left_matrix(q_prev);
    s.P = F * s.P * F.transpose() + sigma_g * sigma_g * L * L.transpose();  // eq. 35-36
  }
  void update(RefSegment& s, const V& z) {  // eq. 33-34, 37
    Eigen::Matrix<double, 3, 7> H = Eigen::Matrix<double, 3, 7>::Zero();
    H.leftCols<3>().setIdentity();
    const Eigen::Matrix3d S =
        H * s.P * H.transpose() + sigma_p * sigma_p * Eigen::Matrix3d::Identity();
    const Eigen::Matrix<double, 7, 3> K = s.P * H.transpose() * S.inverse();
    Eigen::Matrix<double, 7, 1> x;
    x << s.p, s.q;
    x += K * (z - s.p);
    s.P = (M7::Identity() - K * H) * s.P;
    s.p = x.head<3>();
    s.q = x.tail<4>().normalized();
    s.mad.state().q_nav_body = s.q;
  }
  void step(const k::ImuSample<double>& iu, const k::ImuSample<double>& ifa, const V* zu,
            const V* zf) {
    const V pu_prev = ua.p;
    const Q qu_prev = ua.q;
    predict(ua, iu, shoulder, shoulder);
    if (zu) update(ua, *zu);
    const V e_prev = pu_prev + k::quat_rotate<double>(qu_prev, to_elbow_unit);
    const V e_t = ua.p + k::quat_rotate<double>(ua.q, to_elbow_unit);
    predict(fa, ifa, e_prev, e_t);
    if (zf) update(fa, *zf);
  }
};

Q axis_angle(const V& a, double ang) {
  const V u = a.normalized() * std::sin(ang / 2);
  return Q(std::cos(ang / 2), u(0), u(1), u(2));
}

TEST(ImuUwbAsRun, EqualsTheSlowReferenceOfTheShoulderPivotReading) {
  k::ArmParams<double> arm;
  arm.upper_arm.q_seg_unit = axis_angle(V(0.2, 0.1, 1.0), 2.0);  // units turned on the arm
  arm.forearm.q_seg_unit = axis_angle(V(-0.1, 0.3, 1.0), -1.1);
  k::ImuUwbParams<double> prm;
  prm.fixes = k::ImuUwbFixes::as_run();
  prm.gyr_bias_ua_rad_s = V(0.01, -0.02, 0.005);
  prm.gyr_bias_fa_rad_s = V(-0.01, 0.0, 0.015);
  k::ImuUwbArm<double> f(arm, prm);
  Ref ref(prm, arm);
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0, 1);
  const V g(0, 0, 9.81), b(0, 20, -40);
  Q q_ua = arm.upper_arm.q_seg_unit, q_fa = arm.forearm.q_seg_unit;  // the hanging pose
  const auto pose0 = k::arm_forward_units(arm, q_ua, q_fa);
  f.reset(pose0.unit_ua_m, q_ua, pose0.unit_fa_m, q_fa);
  ref.reset(ref.ua, pose0.unit_ua_m, q_ua);
  ref.reset(ref.fa, pose0.unit_fa_m, q_fa);
  double worst_p = 0, worst_q = 0;
  for (int i = 1; i <= 300; ++i) {
    const double t = i * 0.01;
    const V w_ua = V(0.8 * std::sin(t), 0.5, -0.3 * std::cos(2 * t)) + prm.gyr_bias_ua_rad_s;
    const V w_fa = V(1.2 * std::cos(t), 0.2, 0.6 * std::sin(3 * t)) + prm.gyr_bias_fa_rad_s;
    q_ua = k::quat_normalized(k::quat_mul(
        q_ua,
        axis_angle(w_ua - prm.gyr_bias_ua_rad_s, 0.01 * (w_ua - prm.gyr_bias_ua_rad_s).norm())));
    q_fa = k::quat_normalized(k::quat_mul(
        q_fa,
        axis_angle(w_fa - prm.gyr_bias_fa_rad_s, 0.01 * (w_fa - prm.gyr_bias_fa_rad_s).norm())));
    k::ImuSample<double> su, sf;
    su.gyr_rad_s = w_ua;
    sf.gyr_rad_s = w_fa;
    su.acc_m_s2 =
        k::quat_to_rotmat<double>(q_ua).transpose() * g + 0.05 * V(n(rng), n(rng), n(rng));
    sf.acc_m_s2 =
        k::quat_to_rotmat<double>(q_fa).transpose() * g + 0.05 * V(n(rng), n(rng), n(rng));
    su.mag_uT = k::quat_to_rotmat<double>(q_ua).transpose() * b;
    sf.mag_uT = k::quat_to_rotmat<double>(q_fa).transpose() * b;
    const auto pose = k::arm_forward_units(arm, q_ua, q_fa);
    const V zu = pose.tag_ua_m + 0.05 * V(n(rng), n(rng), n(rng));
    const V zf = pose.tag_fa_m + 0.05 * V(n(rng), n(rng), n(rng));
    const bool fix_u = i % 10 == 0, fix_f = i % 10 == 5;
    f.step(su, sf, fix_u ? &zu : nullptr, fix_f ? &zf : nullptr);
    ref.step(su, sf, fix_u ? &zu : nullptr, fix_f ? &zf : nullptr);
    worst_p = std::max({worst_p, (f.upper_arm().state().p_nav_m - ref.ua.p).norm(),
                        (f.forearm().state().p_nav_m - ref.fa.p).norm()});
    worst_q = std::max({worst_q, (f.upper_arm().state().q_nav_body - ref.ua.q).norm(),
                        (f.forearm().state().q_nav_body - ref.fa.q).norm()});
  }
  EXPECT_LT(worst_p, 1e-9);
  EXPECT_LT(worst_q, 1e-9);
  EXPECT_GT((f.forearm().state().p_nav_m - pose0.unit_fa_m).norm(), 0.05);  // the arm moved
}

}  // namespace
