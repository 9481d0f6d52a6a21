// The calibration pose (calibration_pose.hpp): rest found, not assumed; the mounting recovered
// from a still start; its bias Jacobians against finite differences of mount_from_rest itself.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "bracelet/kernels/calibration_pose.hpp"

namespace {

namespace k = bracelet::kernels;
using V3 = Eigen::Vector3d;
using Q4 = Eigen::Vector4d;

Q4 random_quat(std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  return Q4(n(rng), n(rng), n(rng), n(rng)).normalized();
}

const V3 kGravity(0, 0, 9.81);
const V3 kField = 50.0 * V3(0, std::cos(55 * M_PI / 180), -std::sin(55 * M_PI / 180));  // ENU

// The rotation vector e with b = a (x) Exp(e) (a, b unit quaternions).
V3 right_error(const Q4& a, const Q4& b) {
  Q4 d = k::quat_mul<double>(k::quat_conj<double>(a), b);
  if (d(0) < 0) d = -d;
  return 2.0 * d.tail<3>();
}

double tilt_deg(const Q4& a, const Q4& b) {  // angle between the two frames' vertical [deg]
  const V3 ua = k::quat_rotate<double>(k::quat_conj<double>(a), V3::UnitZ());
  const V3 ub = k::quat_rotate<double>(k::quat_conj<double>(b), V3::UnitZ());
  return std::acos(std::min(1.0, ua.dot(ub))) * 180 / M_PI;
}

TEST(CalibrationPose, RestFoundFromTheStartAndBrokenByMotion) {
  std::mt19937 rng(1);
  std::normal_distribution<double> n(0, 1);
  k::RestDetector<double> det;
  const V3 bias(0.02, -0.03, 0.01);  // a gyro bias does not break rest
  int grown = 0;
  for (int i = 0; i < 150; ++i) {  // 1.5 s still with MPU-9250-like noise and a little tremor
    const V3 g = bias + 0.002 * V3(n(rng), n(rng), n(rng));
    const V3 a = kGravity + 0.03 * V3(n(rng), n(rng), n(rng));
    if (det.add(g, a, kField, true)) ++grown;
  }
  EXPECT_EQ(grown, 15);
  EXPECT_EQ(det.window_samples(), 150);
  EXPECT_LT((det.means().gyr_rad_s - bias).norm(), 1e-3);
  EXPECT_LT((det.means().acc_m_s2 - kGravity).norm(), 0.02);
  EXPECT_EQ(det.means().mag_samples, 150);
  // A swing (0.5 rad/s) ends it; stillness afterwards starts a new window.
  for (int i = 0; i < 10; ++i) det.add(V3(0.5, 0, 0), kGravity, kField, true);
  EXPECT_EQ(det.window_samples(), 0);
  for (int i = 0; i < 20; ++i) det.add(bias, kGravity, kField, true);
  EXPECT_EQ(det.window_samples(), 20);
  // A slow drift of the arm (0.05 rad/s more than the window's mean) breaks the window too.
  for (int i = 0; i < 10; ++i) det.add(V3(bias + V3(0, 0, 0.05)), kGravity, kField, true);
  EXPECT_EQ(det.window_samples(), 10);
  // Not about g (a free fall, a bad scale) is not rest; nor is a non-finite sample.
  for (int i = 0; i < 10; ++i) det.add(bias, V3(0, 0, 7.0), kField, true);
  EXPECT_EQ(det.window_samples(), 0);
  for (int i = 0; i < 20; ++i) det.add(bias, kGravity, kField, true);
  det.add(V3(NAN, 0, 0), kGravity, kField, true);
  EXPECT_EQ(det.window_samples(), 0);
}

// Any mounting, the segment = navigation frame: the still start's means give it, within 1 deg of
// tilt (the accelerometer noise only here) and of heading.
TEST(CalibrationPose, MountingRecoveredFromAStillStart) {
  std::mt19937 rng(2);
  std::normal_distribution<double> n(0, 1);
  for (int t = 0; t < 20; ++t) {
    const Q4 mount = random_quat(rng);  // the unit turned any way on the hanging segment
    const Eigen::Matrix3d ct = k::quat_to_rotmat<double>(mount).transpose();
    k::RestDetector<double> det;
    for (int i = 0; i < 200; ++i) {
      det.add(0.002 * V3(n(rng), n(rng), n(rng)), ct * kGravity + 0.03 * V3(n(rng), n(rng), n(rng)),
              ct * kField + 0.3 * V3(n(rng), n(rng), n(rng)), true);
    }
    ASSERT_EQ(det.window_samples(), 200);
    Q4 q = k::quat_identity<double>();
    ASSERT_TRUE(k::mount_from_rest(det.means(), q));
    EXPECT_LT(tilt_deg(q, mount), 1.0) << t;
    EXPECT_LT(right_error(mount, q).norm() * 180 / M_PI, 1.0) << t;
    // The segment's orientation through the mounting is the identity there.
    const Q4 seg = k::seg_from_unit<double>(mount, q);
    EXPECT_GT(std::abs(seg(0)), std::cos(0.5 * M_PI / 180)) << t;
  }
}

// J_a and J_m: the mounting computed with a bias removed equals q_m (x) Exp(J_a d_a + J_m d_m),
// against central differences of mount_from_rest.
TEST(CalibrationPose, BiasJacobiansMatchFiniteDifferences) {
  std::mt19937 rng(3);
  for (int t = 0; t < 10; ++t) {
    const Q4 mount = random_quat(rng);
    const Eigen::Matrix3d ct = k::quat_to_rotmat<double>(mount).transpose();
    k::RestMeans<double> m;
    m.acc_m_s2 = ct * kGravity + V3(0.1, -0.2, 0.15);
    m.mag_uT = ct * kField + V3(1.0, -0.5, 0.7);
    m.samples = m.mag_samples = 100;
    Q4 q0 = k::quat_identity<double>();
    ASSERT_TRUE(k::mount_from_rest(m, q0));
    Eigen::Matrix3d ja, jm;
    k::mount_bias_jacobians<double>(m.acc_m_s2, m.mag_uT, true, ja, jm);
    const double eps = 1e-5;
    for (int i = 0; i < 3; ++i) {
      for (int which = 0; which < 2; ++which) {
        auto at = [&](double s) {
          k::RestMeans<double> p = m;  // the bias d removed: f - d (accelerometer), m - d (field)
          (which == 0 ? p.acc_m_s2 : p.mag_uT)(i) -= s * eps;
          Q4 q = q0;
          EXPECT_TRUE(k::mount_from_rest(p, q));
          return right_error(q0, q);
        };
        const V3 num = (at(1) - at(-1)) / (2 * eps);
        const V3 ana = (which == 0 ? ja : jm).col(i);
        EXPECT_LT((num - ana).norm(), 1e-6) << t << " " << which << " " << i;
      }
    }
    // Without a magnetometer the heading is not the field's: J_m = 0, J_a the tilt part.
    k::mount_bias_jacobians<double>(m.acc_m_s2, m.mag_uT, false, ja, jm);
    EXPECT_EQ(jm.norm(), 0.0);
    EXPECT_LT((ja - k::mount_tilt_jacobian_acc<double>(m.acc_m_s2)).norm(), 1e-15);
    const V3 u = m.acc_m_s2.normalized();
    EXPECT_LT((u.transpose() * ja).norm(), 1e-12);  // tilt only: no component about the up axis
  }
}

TEST(CalibrationPose, FixedPointDetectsRestAndCalibrates) {
  using F = bracelet::fx::fixed_t;
  k::RestDetector<F> det;
  const Q4 mount = Q4(0.9, 0.1, -0.3, 0.2).normalized();
  const Eigen::Matrix3d ct = k::quat_to_rotmat<double>(mount).transpose();
  const V3 a = ct * kGravity, m = ct * kField;
  for (int i = 0; i < 300; ++i)
    det.add(k::Vec3<F>(F(0.01), F(-0.02), F(0.0)), a.cast<F>(), m.cast<F>(), true);
  EXPECT_EQ(det.window_samples(), 300);  // 3 s of running means: no overflow of Q11.20
  k::Quat<F> q = k::quat_identity<F>();
  ASSERT_TRUE(k::mount_from_rest(det.means(), q));
  const Q4 qd(static_cast<double>(q(0)), static_cast<double>(q(1)), static_cast<double>(q(2)),
              static_cast<double>(q(3)));
  EXPECT_LT(right_error(mount, qd).norm() * 180 / M_PI, 0.05);
}

}  // namespace
