// IMU/UWB filter kernel: every Jacobian against central finite differences (at identity, near the
// singular point and at random points), the integration transition, float against double.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "bracelet/kernels/fixed.hpp"
#include "bracelet/kernels/imu_uwb.hpp"

namespace k = bracelet::kernels;
using Q = k::Quat<double>;
using V = Eigen::Vector3d;

namespace {

Q random_quat(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return k::quat_normalized(Q(n(rng), n(rng), n(rng), n(rng)));
}
V random_vec(std::mt19937& rng, double s) {
  std::normal_distribution<double> n(0.0, s);
  return V(n(rng), n(rng), n(rng));
}

// Central differences of f: R^4 -> R^3 at q.
template <typename F>
k::Mat34<double> fd_q(F f, const Q& q, double h = 1e-6) {
  k::Mat34<double> j;
  for (int i = 0; i < 4; ++i) {
    Q a = q, b = q;
    a(i) += h;
    b(i) -= h;
    j.col(i) = (f(a) - f(b)) / (2 * h);
  }
  return j;
}

std::vector<Q> test_points(std::mt19937& rng) {
  std::vector<Q> qs = {k::quat_identity<double>(), k::quat_normalized(Q(1e-8, 1.0, 0.0, 0.0)),
                       k::quat_normalized(Q(1.0, 1e-8, -1e-8, 1e-8))};
  for (int i = 0; i < 20; ++i) qs.push_back(random_quat(rng));
  return qs;
}

}  // namespace

TEST(ImuUwbJacobian, RotHEqualsRotationForUnitQuaternions) {
  std::mt19937 rng(1);
  for (const Q& q : test_points(rng)) {
    const V v = random_vec(rng, 1.0);
    EXPECT_LT((k::rot_h(q, v) - k::quat_rotate(q, v)).norm(), 1e-12);
    EXPECT_LT((k::rot_h_transpose(q, v) - k::quat_to_rotmat(q).transpose() * v).norm(), 1e-12);
  }
}

TEST(ImuUwbJacobian, RotHJacobiansMatchFiniteDifferences) {
  std::mt19937 rng(2);
  for (const Q& q : test_points(rng)) {
    const V v = random_vec(rng, 0.5);
    const auto fd = fd_q([&](const Q& x) { return k::rot_h(x, v); }, q);
    EXPECT_LT((k::rot_h_jacobian(q, v) - fd).cwiseAbs().maxCoeff(), 1e-8);
    const auto fdt = fd_q([&](const Q& x) { return k::rot_h_transpose(x, v); }, q);
    EXPECT_LT((k::rot_h_transpose_jacobian(q, v) - fdt).cwiseAbs().maxCoeff(), 1e-8);
  }
}

TEST(ImuUwbJacobian, IntegrationTransitionIsTheStep) {
  std::mt19937 rng(3);
  for (int i = 0; i < 20; ++i) {
    const Q q = random_quat(rng);
    const V w0 = random_vec(rng, 2.0), w1 = random_vec(rng, 2.0);
    const auto m = k::integration_transition(k::Integration::kRk4, w0, w1, 0.01);
    EXPECT_LT((m * q - k::rk4_step(q, w0, V((w0 + w1) / 2), w1, 0.01)).norm(), 1e-14);
    const auto me = k::integration_transition(k::Integration::kEuler, w0, w1, 0.01);
    EXPECT_LT((me * q - k::euler_step(q, w1, 0.01)).norm(), 1e-14);
  }
}

TEST(ImuUwbJacobian, ProcessJacobiansMatchFiniteDifferences) {
  // p_t = a_t + C(n(M q)) C(n(q))^T (p - a_{t-1}) and q_t = n(M q): d/dq against central
  // differences (the functions differentiated normalise their argument, as the filter does); d/dp =
  // C_t C_{t-1}^T.
  std::mt19937 rng(4);
  for (const Q& q : test_points(rng)) {
    const V w0 = random_vec(rng, 3.0), w1 = random_vec(rng, 3.0);
    const auto m = k::integration_transition(k::Integration::kRk4, w0, w1, 0.01);
    const V p = random_vec(rng, 1.0) + V(1.5, 1.5, 1.2), a0 = V(1.5, 1.5, 1.4),
            a1 = V(1.52, 1.49, 1.41);
    const auto f = [&](const Q& x) {
      return k::position_process(p, k::quat_normalized(x), m, a0, a1);
    };
    const auto j = k::position_process_jacobian_q(p, q, m, a0);
    EXPECT_LT((j - fd_q(f, q)).cwiseAbs().maxCoeff(), 1e-7);
    // The quaternion block, one row block at a time (fd_q is 3-valued).
    const auto jq = k::quat_process_jacobian(q, m);
    const auto fq_head = [&](const Q& x) {
      return V(k::quat_normalized(Q(m * k::quat_normalized(x))).head<3>());
    };
    const auto fq_tail = [&](const Q& x) {
      return V(k::quat_normalized(Q(m * k::quat_normalized(x))).tail<3>());
    };
    EXPECT_LT((jq.topRows<3>() - fd_q(fq_head, q)).cwiseAbs().maxCoeff(), 1e-7);
    EXPECT_LT((jq.bottomRows<3>() - fd_q(fq_tail, q)).cwiseAbs().maxCoeff(), 1e-7);
    // d/dp by finite differences against the F_pp block the filter uses.
    const Eigen::Matrix3d fpp =
        k::quat_to_rotmat(k::quat_normalized(Q(m * q))) * k::quat_to_rotmat(q).transpose();
    for (int c = 0; c < 3; ++c) {
      V dp = V::Zero();
      dp(c) = 1e-6;
      const V g = (k::position_process(V(p + dp), q, m, a0, a1) -
                   k::position_process(V(p - dp), q, m, a0, a1)) /
                  2e-6;
      EXPECT_LT((g - fpp.col(c)).norm(), 1e-8);
    }
  }
}

TEST(ImuUwbJacobian, FilterTransitionUsesTheseBlocks) {
  // One corrected predict with beta = 0 and no accelerometer/magnetometer (pure gyro step): the
  // covariance must equal F P F^T + L Q L^T + Qp with F built from the checked blocks above.
  k::ImuUwbParams<double> prm;
  prm.fixes = k::ImuUwbFixes::corrected();
  prm.madgwick.beta_rad_s = 0.0;
  std::mt19937 rng(5);
  const Q q0 = random_quat(rng);
  k::ImuUwbSegment<double> seg(prm, V(0, -0.03, 0), V::Zero());
  const V p0(1.6, 1.4, 1.1), s(1.5, 1.5, 1.4);
  seg.reset(p0, q0);
  k::ImuSample<double> imu;
  imu.gyr_rad_s = V(0.3, -1.2, 0.7);
  const Eigen::Matrix<double, 7, 7> p_before = seg.state().cov;
  seg.predict(imu, s, s);
  const auto m =
      k::integration_transition(k::Integration::kRk4, imu.gyr_rad_s, imu.gyr_rad_s, 0.01);
  const Q q1 = seg.state().q_nav_body;
  EXPECT_LT((q1 - k::quat_normalized(Q(m * q0))).norm(), 1e-12);
  k::Mat7<double> f = k::Mat7<double>::Zero();
  f.topLeftCorner<3, 3>() = k::quat_to_rotmat(q1) * k::quat_to_rotmat(q0).transpose();
  f.topRightCorner<3, 4>() = k::position_process_jacobian_q(p0, q0, m, s);
  f.bottomRightCorner<4, 4>() = k::quat_process_jacobian(q0, m);
  Eigen::Matrix<double, 7, 4> l = Eigen::Matrix<double, 7, 4>::Zero();
  l.bottomRows<4>() = k::quat_left_matrix(q0) * 0.005;
  k::Mat7<double> expect = f * p_before * f.transpose() + l * l.transpose() * 1e-4;
  expect.topLeftCorner<3, 3>() += Eigen::Matrix3d::Identity() * (0.05 * 0.05 * 0.01);
  EXPECT_LT((seg.state().cov - expect).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((seg.state().p_nav_m - (s + f.topLeftCorner<3, 3>() * (p0 - s))).norm(), 1e-12);
}

TEST(ImuUwbJacobian, MeasurementJacobianWithLeverArmMatchesFiniteDifferences) {
  k::ImuUwbParams<double> prm;
  prm.fixes.tag_lever_arm = true;
  std::mt19937 rng(6);
  for (const Q& q : test_points(rng)) {
    const V t = random_vec(rng, 0.05);
    k::ImuUwbSegment<double> seg(prm, t, V::Zero());
    seg.reset(V(1, 2, 1), q);
    V h;
    Eigen::Matrix<double, 3, 7> hj;
    seg.measurement(h, hj);
    EXPECT_LT((h - (V(1, 2, 1) + k::quat_rotate(q, t))).norm(), 1e-12);
    EXPECT_TRUE(hj.leftCols<3>().isIdentity(0.0));
    const auto fd = fd_q([&](const Q& x) { return k::rot_h(k::quat_normalized(x), t); }, q);
    EXPECT_LT((hj.rightCols<4>() - fd).cwiseAbs().maxCoeff(), 1e-8);
  }
}

TEST(ImuUwbJacobian, Spd3InverseRejectsIndefinite) {
  Eigen::Matrix3d s;
  s << 2, 0.1, 0, 0.1, 1, 0.2, 0, 0.2, 3;
  Eigen::Matrix3d inv;
  ASSERT_TRUE(k::spd3_inverse(s, inv));
  EXPECT_LT((inv * s - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  Eigen::Matrix3d bad = s;
  bad(2, 2) = -1;
  EXPECT_FALSE(k::spd3_inverse(bad, inv));
  EXPECT_FALSE(k::spd3_inverse(Eigen::Matrix3d::Zero().eval(), inv));
}

namespace {
// A short run of the arm filter in a given scalar: constant-rate motion, UWB at the true tag
// positions.
template <typename T>
void run_arm(int ticks, k::ImuUwbFixes fixes, Eigen::Vector3d& p_ua, Eigen::Vector3d& p_fa) {
  k::ArmParams<T> arm;
  k::ImuUwbParams<T> prm;
  prm.fixes = fixes;
  k::ImuUwbArm<T> f(arm, prm);
  const auto pose = k::arm_forward(arm, k::quat_identity<T>(), k::quat_identity<T>());
  f.reset(pose.unit_ua_m, k::quat_identity<T>(), pose.unit_fa_m, k::quat_identity<T>());
  k::ImuSample<T> ua, fa;
  ua.gyr_rad_s = k::Vec3<T>(T(0.5), T(0), T(0));
  fa.gyr_rad_s = k::Vec3<T>(T(1.0), T(0), T(0));
  ua.acc_m_s2 = fa.acc_m_s2 = k::Vec3<T>(T(0), T(0), T(9.81));
  ua.mag_uT = fa.mag_uT = k::Vec3<T>(T(0), T(28), T(-41));
  for (int i = 0; i < ticks; ++i) {
    const k::Vec3<T> z_ua = f.upper_arm().state().p_nav_m + k::Vec3<T>(T(0.01), T(0), T(0));
    const k::Vec3<T> z_fa = f.forearm().state().p_nav_m + k::Vec3<T>(T(0), T(0.01), T(0));
    f.step(ua, fa, i % 10 == 9 ? &z_ua : nullptr, i % 10 == 9 ? &z_fa : nullptr);
  }
  p_ua = f.upper_arm().state().p_nav_m.template cast<double>();
  p_fa = f.forearm().state().p_nav_m.template cast<double>();
}
}  // namespace

TEST(ImuUwbScalar, FloatStaysNearDouble) {
  for (const auto fixes : {k::ImuUwbFixes::paper(), k::ImuUwbFixes::corrected()}) {
    V ud, fd, uf, ff;
    run_arm<double>(200, fixes, ud, fd);
    run_arm<float>(200, fixes, uf, ff);
    EXPECT_LT((ud - uf).norm(), 1e-3);
    EXPECT_LT((fd - ff).norm(), 1e-3);
  }
}

TEST(ImuUwbScalar, FixedPointBuildsAndRunsButLosesTheQuaternionProcessNoise) {
  // Q11.20 compiles and runs the filter; its limits, stated here: one tick of quaternion process
  // noise
  // ((dt/2) sigma_G)^2 = 2.5e-9 is below the 9.5e-7 resolution, so it rounds to zero; over 0.5 s
  // the unit positions stay within 2 mm of double (measured 0.7 mm; they part by ~1.4 cm after 2 s
  // and ~10 cm after 10 s, see host-sim/sim/METHODS.md "Scalars").
  using Fx = bracelet::fx::fixed_t;
  V u, f, ud, fd;
  run_arm<Fx>(50, k::ImuUwbFixes::corrected(), u, f);
  run_arm<double>(50, k::ImuUwbFixes::corrected(), ud, fd);
  EXPECT_TRUE(u.allFinite() && f.allFinite());
  EXPECT_LT((u - ud).norm(), 2e-3);
  EXPECT_LT((f - fd).norm(), 2e-3);
  const Fx step = Fx(0.005) * Fx(0.01);
  EXPECT_EQ((step * step).raw(), 0);
}
