// UWB kernels: range model Jacobian, multilateration, bias. (The shared scalar update and its gate:
// tests/kernels/test_kalman_update.cpp.)
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "bracelet/kernels/uwb_bias.hpp"
#include "bracelet/kernels/uwb_multilateration.hpp"
#include "bracelet/kernels/uwb_range_model.hpp"

namespace bk = bracelet::kernels;
using Eigen::Vector3d;

namespace {

// Central finite-difference Jacobian of the predicted range.
Eigen::RowVector3d fd_jacobian(const Vector3d& p, const bk::UwbAnchor<double>& a) {
  Eigen::RowVector3d j;
  const double h = 1e-6;
  for (int i = 0; i < 3; ++i) {
    Vector3d pp = p, pm = p;
    pp(i) += h;
    pm(i) -= h;
    j(i) =
        (bk::predict_range(pp, a, 0.1, 0.0).range_m - bk::predict_range(pm, a, 0.1, 0.0).range_m) /
        (2 * h);
  }
  return j;
}

// The anchors of rcv_uwb sequence 1: near one horizontal plane.
const Vector3d kCoplanar[4] = {{0.7276, 0.8092, 0.5682},
                               {-0.7303, 0.7695, 0.554},
                               {-0.749, -0.735, 0.5735},
                               {0.8053, -0.667, 0.5773}};
// A regular tetrahedron on alternating corners of a 3 m cube.
const Vector3d kCube[4] = {{0, 0, 0}, {3, 3, 0}, {3, 0, 3}, {0, 3, 3}};

bk::UwbMultilatResult<double> fix(const Vector3d* a, const Vector3d& tag, int n,
                                  const bk::UwbMultilatParams<double>& prm,
                                  const Vector3d* hint = nullptr) {
  double r[8];
  for (int i = 0; i < n; ++i) r[i] = (tag - a[i]).norm();
  return bk::multilaterate<double, 8>(a, r, n, prm, hint);
}

}  // namespace

TEST(UwbRangeModel, JacobianMatchesFiniteDifferences) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-3, 3);
  bk::UwbAnchor<double> a;
  a.p_nav_m = Vector3d(0.5, -0.2, 1.1);
  a.range_bias_m = 0.25;
  for (int k = 0; k < 200; ++k) {
    const Vector3d p(u(rng), u(rng), u(rng));
    const auto m = bk::predict_range(p, a, 0.1, 1e-3);
    ASSERT_TRUE(m.valid);
    EXPECT_NEAR((m.H_range_p - fd_jacobian(p, a)).norm(), 0.0, 1e-7);
    EXPECT_NEAR(m.range_m, (p - a.p_nav_m).norm() + 0.25, 1e-12);
    EXPECT_DOUBLE_EQ(m.variance_m2, 0.01);
  }
  // Close to the singular point (1e-4 m from the anchor): still the unit vector, still FD-exact
  // with a step well below the distance.
  const Vector3d p = a.p_nav_m + Vector3d(1e-4, -2e-4, 5e-5);
  const auto m = bk::predict_range(p, a, 0.1, 1e-8);
  ASSERT_TRUE(m.valid);
  Eigen::RowVector3d j;
  for (int i = 0; i < 3; ++i) {
    Vector3d pp = p, pm = p;
    pp(i) += 1e-9;
    pm(i) -= 1e-9;
    j(i) =
        (bk::predict_range(pp, a, 0.1, 0.0).range_m - bk::predict_range(pm, a, 0.1, 0.0).range_m) /
        2e-9;
  }
  EXPECT_NEAR((m.H_range_p - j).norm(), 0.0, 1e-5);
  EXPECT_NEAR(m.H_range_p.norm(), 1.0, 1e-12);
}

TEST(UwbRangeModel, TagAtAnchorIsInvalidNotNaN) {
  bk::UwbAnchor<double> a;
  a.p_nav_m = Vector3d(1, 2, 3);
  auto m = bk::predict_range(a.p_nav_m, a, 0.1, 0.02);
  EXPECT_FALSE(m.valid);
  EXPECT_TRUE(m.H_range_p.allFinite());
  m = bk::predict_range(Vector3d(a.p_nav_m + Vector3d(0.01, 0, 0)), a, 0.1, 0.02);
  EXPECT_FALSE(m.valid);  // within min_distance_m
  m = bk::predict_range(Vector3d(NAN, 0, 0), a, 0.1, 0.02);
  EXPECT_FALSE(m.valid);
  // float and fixed point: the same guard.
  bk::UwbAnchor<float> af;
  af.p_nav_m = bk::Vec3<float>(1, 2, 3);
  EXPECT_FALSE(bk::predict_range(af.p_nav_m, af, 0.1f, 0.02f).valid);
  bk::UwbAnchor<bracelet::fx::fixed_t> ax;
  ax.p_nav_m = bk::Vec3<bracelet::fx::fixed_t>(1, 2, 3);
  EXPECT_FALSE(
      bk::predict_range(ax.p_nav_m, ax, bracelet::fx::fixed_t(0.1), bracelet::fx::fixed_t(0.02))
          .valid);
}

TEST(UwbMultilateration, RecoversKnownPositionInACube) {
  bk::UwbMultilatParams<double> prm;
  prm.prefer = bk::UwbSide::kLowestResidual;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.2, 2.8);
  for (int k = 0; k < 50; ++k) {
    const Vector3d tag(u(rng), u(rng), u(rng));
    const auto f = fix(kCube, tag, 4, prm);
    ASSERT_TRUE(f.valid);
    EXPECT_LT((f.p_nav_m - tag).norm(), 1e-6) << tag.transpose();
    EXPECT_LT(f.rms_residual_m, 1e-6);
  }
}

TEST(UwbMultilateration, NearCoplanarAnchorsKeepThePlausibleSide) {
  bk::UwbMultilatParams<double> prm;  // floor at 0, prefer below the anchors
  // Below the anchor plane, on the take-off pad: recovered.
  Vector3d tag(0.05, -0.004, 0.077);
  auto f = fix(kCoplanar, tag, 4, prm);
  ASSERT_TRUE(f.valid);
  EXPECT_LT((f.p_nav_m - tag).norm(), 1e-4);
  // 1.5 m above the anchors: the mirror (below the floor) is excluded by the height band.
  tag = Vector3d(0.3, 0.2, 2.0);
  f = fix(kCoplanar, tag, 4, prm);
  ASSERT_TRUE(f.valid);
  EXPECT_LT((f.p_nav_m - tag).norm(), 1e-4);
  EXPECT_GE(f.p_nav_m.z(), prm.height_min_m);
  // With a hint near the true side the tie breaks towards it.
  tag = Vector3d(-0.2, 0.4, 0.95);
  const Vector3d hint(-0.2, 0.4, 1.0);
  f = fix(kCoplanar, tag, 4, prm, &hint);
  ASSERT_TRUE(f.valid);
  EXPECT_LT((f.p_nav_m - tag).norm(), 1e-3);
  // Noisy ranges, tag below: never the mirror side.
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0, 0.05);
  for (int k = 0; k < 50; ++k) {
    tag = Vector3d(0.1 * k / 50.0, -0.3, 0.1);
    double r[4];
    for (int i = 0; i < 4; ++i) r[i] = (tag - kCoplanar[i]).norm() + noise(rng);
    f = bk::multilaterate<double, 8>(kCoplanar, r, 4, prm, nullptr);
    ASSERT_TRUE(f.valid);
    EXPECT_LT(f.p_nav_m.z(), 0.56);
    EXPECT_LT((f.p_nav_m.head<2>() - tag.head<2>()).norm(), 0.2);
  }
}

TEST(UwbMultilateration, DegenerateInputs) {
  bk::UwbMultilatParams<double> prm;
  prm.prefer = bk::UwbSide::kLowestResidual;
  prm.height_min_m = -1;
  prm.height_max_m = 4;
  // Tag exactly at an anchor: a zero range, still solved, no NaN.
  auto f = fix(kCube, kCube[2], 4, prm);
  ASSERT_TRUE(f.valid);
  EXPECT_TRUE(f.p_nav_m.allFinite());
  EXPECT_LT((f.p_nav_m - kCube[2]).norm(), 1e-3);
  // Two anchors: not enough.
  EXPECT_FALSE(fix(kCube, Vector3d(1, 1, 1), 2, prm).valid);
  // All anchors at one point: singular.
  const Vector3d same[4] = {{1, 1, 1}, {1, 1, 1}, {1, 1, 1}, {1, 1, 1}};
  double r[4] = {1, 1, 1, 1};
  EXPECT_FALSE((bk::multilaterate<double, 8>(same, r, 4, prm, nullptr).valid));
  // Non-finite or negative range.
  double rb[4] = {1, NAN, 1, 1};
  EXPECT_FALSE((bk::multilaterate<double, 8>(kCube, rb, 4, prm, nullptr).valid));
  rb[1] = -1;
  EXPECT_FALSE((bk::multilaterate<double, 8>(kCube, rb, 4, prm, nullptr).valid));
  // Three anchors: two mirror solutions; the height band picks the right one.
  bk::UwbMultilatParams<double> p3;  // band [0, 3] m: the mirror at z = 3.5 is out
  const Vector3d three[3] = {{0, 0, 2}, {3, 0, 2}, {0, 3, 2}};
  f = fix(three, Vector3d(1, 1, 0.5), 3, p3);
  ASSERT_TRUE(f.valid);
  EXPECT_LT((f.p_nav_m - Vector3d(1, 1, 0.5)).norm(), 1e-4);
  EXPECT_FALSE(f.tied);
  p3.height_max_m = 4;  // both in the band: tied, the preferred side (below) wins
  f = fix(three, Vector3d(1, 1, 0.5), 3, p3);
  ASSERT_TRUE(f.valid);
  EXPECT_TRUE(f.tied);
  EXPECT_LT((f.p_nav_m - Vector3d(1, 1, 0.5)).norm(), 1e-4);
  p3.prefer = bk::UwbSide::kAboveAnchors;
  f = fix(three, Vector3d(1, 1, 0.5), 3, p3);
  ASSERT_TRUE(f.valid);
  EXPECT_LT((f.p_nav_m - Vector3d(1, 1, 3.5)).norm(), 1e-4);
}

TEST(UwbBias, EstimatesBiasAndIgnoresOutliers) {
  bk::UwbBiasEstimator<double> est;
  const Vector3d a(1, 1, 1), p(0, 0, 0);
  std::mt19937 rng(2);
  std::normal_distribution<double> noise(0, 0.08);
  for (int i = 0; i < 500; ++i) est.add(std::sqrt(3.0) + 0.25 + noise(rng), p, a);
  est.add(150.0, p, a);
  est.add(-20.0, p, a);
  EXPECT_EQ(est.outliers, 2);
  EXPECT_EQ(est.used, 500);
  EXPECT_NEAR(est.bias_m(), 0.25, 0.015);  // 4.5 sigma of the mean of 500 samples
  bk::UwbBiasEstimator<double> empty;
  EXPECT_FALSE(empty.valid());
  EXPECT_EQ(empty.bias_m(), 0.0);
}
