// The shared rotation helpers of rotation.hpp: skew against the cross product, both quaternion
// exponentials against the closed form, the logarithm as their inverse, the two atan2
// approximations against std::atan2 (within their stated errors), and the first-order right
// Jacobian of Exp against the exact composition.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "bracelet/kernels/fixed.hpp"
#include "bracelet/kernels/rotation.hpp"

namespace {

namespace k = bracelet::kernels;
using V3 = Eigen::Vector3d;
using Q4 = Eigen::Vector4d;

Q4 closed_form_exp(const V3& phi) {
  const double a = phi.norm();
  if (a == 0.0) return Q4(1, 0, 0, 0);
  const V3 u = phi / a;
  return Q4(std::cos(a / 2), std::sin(a / 2) * u(0), std::sin(a / 2) * u(1),
            std::sin(a / 2) * u(2));
}

TEST(Rotation, SkewIsTheCrossProduct) {
  std::mt19937 rng(1);
  std::normal_distribution<double> n(0, 1);
  for (int t = 0; t < 100; ++t) {
    const V3 v(n(rng), n(rng), n(rng)), w(n(rng), n(rng), n(rng));
    EXPECT_LT((k::skew<double>(v) * w - v.cross(w)).norm(), 1e-14);
    EXPECT_EQ((k::skew<double>(v) + k::skew<double>(v).transpose()).norm(), 0.0);
  }
}

TEST(Rotation, BothExponentialsMatchTheClosedForm) {
  std::mt19937 rng(2);
  std::normal_distribution<double> n(0, 1);
  for (int t = 0; t < 100; ++t) {
    V3 phi(n(rng), n(rng), n(rng));
    phi *= (t % 10 + 1) * 0.1 / phi.norm();  // 0.1 to 1 rad
    const Q4 q = k::quat_exp<double>(phi);
    EXPECT_LT((q - closed_form_exp(phi)).norm(), 1e-7) << phi.norm();  // series to h^7, h <= 0.5
    EXPECT_NEAR(q.norm(), 1.0, 1e-15);
    EXPECT_LT((k::quat_log<double>(q) - phi).norm(), 2e-7);
    // The rate form over a step: the same rotation, not normalised (|w dt| <= 0.5 rad).
    const double dt = 0.01;
    const V3 w = phi * (0.5 / dt);
    const Q4 d = k::quat_delta_from_rate<double>(w, dt);
    EXPECT_LT((d - closed_form_exp(V3(w * dt))).norm(), 1e-8);
  }
  EXPECT_EQ(k::quat_exp<double>(V3::Zero()), Q4(1, 0, 0, 0));
}

TEST(Rotation, BothAtan2WithinTheirErrors) {
  using F = bracelet::fx::fixed_t;
  for (int i = -177; i <= 180; i += 3) {  // not -180: its sin(-pi) rounds to +0 in fixed point
    const double a = i * M_PI / 180.0, y = 2.0 * std::sin(a), x = 2.0 * std::cos(a);
    const double ref = std::atan2(y, x);
    EXPECT_EQ(k::atan2_std_or_poly<double>(y, x), ref);  // the library function for double
    EXPECT_NEAR(static_cast<double>(k::atan2_std_or_poly<F>(F(y), F(x))), ref, 2e-5) << i;
    EXPECT_NEAR(k::atan2_series<double>(y, x), ref, 3e-7) << i;
  }
  EXPECT_EQ(k::atan2_std_or_poly<F>(F(0.0), F(0.0)), F(0.0));
  EXPECT_EQ(k::atan2_series<double>(0.0, 0.0), 0.0);
  // atan2_series: slope exactly 1 at 0 (the orientation filter's heading gain).
  EXPECT_NEAR(k::atan2_series<double>(1e-7, 1.0), 1e-7, 1e-20);
}

TEST(Rotation, RightJacobianToFirstOrder) {
  // Exp(phi + d) = Exp(phi) (x) Exp(Jr(phi) d) + O(|phi|^2 |d|) with the first-order Jr.
  const V3 phi(0.03, -0.04, 0.02), d(1e-4, 2e-4, -1e-4);
  const Q4 lhs = k::quat_exp<double>(V3(phi + d));
  const Q4 rhs = k::quat_mul<double>(
      k::quat_exp<double>(phi), k::quat_exp<double>(V3(k::right_jacobian_first_order(phi) * d)));
  const V3 err = k::quat_log<double>(k::quat_mul<double>(k::quat_conj<double>(rhs), lhs));
  EXPECT_LT(err.norm(), phi.squaredNorm() * d.norm());
  // Without it (Jr = I) the error is first order in |phi|.
  const Q4 rhs_i = k::quat_mul<double>(k::quat_exp<double>(phi), k::quat_exp<double>(d));
  EXPECT_GT(k::quat_log<double>(k::quat_mul<double>(k::quat_conj<double>(rhs_i), lhs)).norm(),
            10 * err.norm());
}

}  // namespace
