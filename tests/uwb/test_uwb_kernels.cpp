// UWB kernels: range model Jacobian, shared Joseph update, gating, multilateration, bias.
#include <cmath>
#include <random>

#include <gtest/gtest.h>
#include <Eigen/Eigenvalues>

#include "bracelet/kernels/uwb_bias.hpp"
#include "bracelet/kernels/uwb_multilateration.hpp"
#include "bracelet/kernels/uwb_range_model.hpp"
#include "bracelet/kernels/uwb_update.hpp"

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

TEST(UwbJosephUpdate, KeepsCovarianceSymmetricPositiveAndMatchesStandardForm) {
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0, 1);
  for (int trial = 0; trial < 100; ++trial) {
    Eigen::Matrix<double, 6, 6> a;
    for (int i = 0; i < 36; ++i) a(i) = n(rng);
    Eigen::Matrix<double, 6, 6> P =
        a * a.transpose() * 0.1 + Eigen::Matrix<double, 6, 6>::Identity() * 1e-6;
    Eigen::Matrix<double, 6, 1> x;
    Eigen::Matrix<double, 1, 6> h;
    for (int i = 0; i < 6; ++i) {
      x(i) = n(rng);
      h(i) = n(rng);
    }
    const double r = 0.01, y = n(rng);
    const auto P0 = P;
    const auto x0 = x;
    ASSERT_EQ((bk::joseph_update<double, 6>(x, P, h, y, r)), bk::UwbUpdateStatus::kApplied);
    EXPECT_EQ((P - P.transpose()).norm(), 0.0);
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> es(P);
    EXPECT_GT(es.eigenvalues().minCoeff(), 0.0);
    // Standard form with the optimal gain: the same result in exact arithmetic.
    const double s = (h * P0 * h.transpose())(0) + r;
    const Eigen::Matrix<double, 6, 1> k = P0 * h.transpose() / s;
    const Eigen::Matrix<double, 6, 6> Ps = P0 - k * h * P0;
    EXPECT_LT((P - Ps).norm(), 1e-9 * (1 + P0.norm()));
    EXPECT_LT((x - (x0 + k * y)).norm(), 1e-12 * (1 + x0.norm()));
    // The posterior variance along h is below the prior one.
    EXPECT_LT((h * P * h.transpose())(0), (h * P0 * h.transpose())(0));
  }
}

TEST(UwbJosephUpdate, RollsBackOnBadInput) {
  Eigen::Matrix<double, 3, 1> x(1, 2, 3);
  Eigen::Matrix3d P = Eigen::Matrix3d::Identity();
  const Eigen::RowVector3d h(1, 0, 0);
  EXPECT_EQ((bk::joseph_update<double, 3>(x, P, h, NAN, 0.01)),
            bk::UwbUpdateStatus::kNumericalFault);
  EXPECT_EQ((bk::joseph_update<double, 3>(x, P, h, 0.5, 0.0)),
            bk::UwbUpdateStatus::kNumericalFault);
  EXPECT_EQ((bk::joseph_update<double, 3>(x, P, h, 0.5, -1.0)),
            bk::UwbUpdateStatus::kNumericalFault);
  Eigen::Matrix3d Pbad = Eigen::Matrix3d::Identity();
  Pbad(0, 0) = NAN;
  EXPECT_EQ((bk::joseph_update<double, 3>(x, Pbad, h, 0.5, 0.01)),
            bk::UwbUpdateStatus::kNumericalFault);
  EXPECT_EQ(x, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(P, Eigen::Matrix3d::Identity());
}

TEST(UwbGate, RejectsTwoMetreOutlierAndDownWeightsModerateOnes) {
  const double s = 0.1 * 0.1 + 0.05 * 0.05;  // R plus a converged position variance
  bk::UwbUpdateDiag<double> d;
  bk::gate_and_weight(2.0, s, 9.0, 2.0, 1.0, d);
  EXPECT_TRUE(d.rejected);
  EXPECT_EQ(d.status, bk::UwbUpdateStatus::kRejectedGate);
  EXPECT_GT(d.test_ratio, 1.0);
  // Inside the gate, beyond huber_k sigma: accepted with weight k / e < 1.
  const double e = 2.5;
  d = {};
  bk::gate_and_weight(e * std::sqrt(s), s, 9.0, 2.0, 1.0, d);
  EXPECT_FALSE(d.rejected);
  EXPECT_NEAR(d.weight, 2.0 / e, 1e-12);
  // Small innovation: full weight.
  d = {};
  bk::gate_and_weight(0.05, s, 9.0, 2.0, 1.0, d);
  EXPECT_FALSE(d.rejected);
  EXPECT_EQ(d.weight, 1.0);
  // A huge S (lost filter) cannot let a 1.5 m innovation in: the absolute bound.
  d = {};
  bk::gate_and_weight(1.5, 100.0, 9.0, 2.0, 1.0, d);
  EXPECT_TRUE(d.rejected);
  // Fixed point: a 100 m outlier saturates nothing that matters, it is rejected.
  using F = bracelet::fx::fixed_t;
  bk::UwbUpdateDiag<F> df;
  bk::gate_and_weight(F(100.0), F(s), F(9.0), F(2.0), F(1.0), df);
  EXPECT_TRUE(df.rejected);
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
