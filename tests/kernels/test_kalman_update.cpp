// The hardened scalar Kalman updates of kalman_update.hpp: joseph_update against the standard form
// and its rollback, the gate and Huber weight, and the two O(N^2) / O(m N) evaluations the filters
// run (rank1_update, consider_update) and the test-only joseph_update_rank1 against the dense
// Joseph form, on the arm filter's size (50 states, the leading 41 active when the girdle and the
// mountings are held).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <Eigen/Eigenvalues>

#include "bracelet/kernels/fixed.hpp"
#include "bracelet/kernels/kalman_update.hpp"

namespace {

namespace k = bracelet::kernels;

constexpr int kN = 50;     ///< the arm filter's error state (arm_fusion_state.hpp)
constexpr int kLead = 41;  ///< its active states with the girdle and the mountings held
using Mat = Eigen::Matrix<double, kN, kN>;
using Row = Eigen::Matrix<double, 1, kN>;

TEST(KalmanUpdate, JosephKeepsCovarianceSymmetricPositiveAndMatchesStandardForm) {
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
    ASSERT_EQ((k::joseph_update<double, 6>(x, P, h, y, r)), k::UpdateStatus::kApplied);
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

TEST(KalmanUpdate, JosephRollsBackOnBadInput) {
  Eigen::Matrix<double, 3, 1> x(1, 2, 3);
  Eigen::Matrix3d P = Eigen::Matrix3d::Identity();
  const Eigen::RowVector3d h(1, 0, 0);
  EXPECT_EQ((k::joseph_update<double, 3>(x, P, h, NAN, 0.01)), k::UpdateStatus::kNumericalFault);
  EXPECT_EQ((k::joseph_update<double, 3>(x, P, h, 0.5, 0.0)), k::UpdateStatus::kNumericalFault);
  EXPECT_EQ((k::joseph_update<double, 3>(x, P, h, 0.5, -1.0)), k::UpdateStatus::kNumericalFault);
  Eigen::Matrix3d Pbad = Eigen::Matrix3d::Identity();
  Pbad(0, 0) = NAN;
  EXPECT_EQ((k::joseph_update<double, 3>(x, Pbad, h, 0.5, 0.01)), k::UpdateStatus::kNumericalFault);
  EXPECT_EQ(x, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(P, Eigen::Matrix3d::Identity());
}

TEST(KalmanUpdate, GateRejectsTwoMetreOutlierAndDownWeightsModerateOnes) {
  const double s = 0.1 * 0.1 + 0.05 * 0.05;  // R plus a converged position variance
  k::ScalarUpdateDiag<double> d;
  k::gate_and_weight(2.0, s, 9.0, 2.0, 1.0, d);
  EXPECT_TRUE(d.rejected);
  EXPECT_EQ(d.status, k::UpdateStatus::kRejectedGate);
  EXPECT_GT(d.test_ratio, 1.0);
  // Inside the gate, beyond huber_k sigma: accepted with weight k / e < 1.
  const double e = 2.5;
  d = {};
  k::gate_and_weight(e * std::sqrt(s), s, 9.0, 2.0, 1.0, d);
  EXPECT_FALSE(d.rejected);
  EXPECT_NEAR(d.weight, 2.0 / e, 1e-12);
  // Small innovation: full weight.
  d = {};
  k::gate_and_weight(0.05, s, 9.0, 2.0, 1.0, d);
  EXPECT_FALSE(d.rejected);
  EXPECT_EQ(d.weight, 1.0);
  // A huge S (lost filter) cannot let a 1.5 m innovation in: the absolute bound.
  d = {};
  k::gate_and_weight(1.5, 100.0, 9.0, 2.0, 1.0, d);
  EXPECT_TRUE(d.rejected);
  // Fixed point: a 100 m outlier saturates nothing that matters, it is rejected.
  using F = bracelet::fx::fixed_t;
  k::ScalarUpdateDiag<F> df;
  k::gate_and_weight(F(100.0), F(s), F(9.0), F(2.0), F(1.0), df);
  EXPECT_TRUE(df.rejected);
}

/// A random scalar update: a well-conditioned covariance, a measurement row with up to 6 non-zeros,
/// an innovation and a variance.
struct UpdateCase {
  Mat P;
  Row h;
  double y = 0, r = 0;
};

UpdateCase random_update_case(std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  constexpr int N = kN;
  Mat A;
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j) A(i, j) = n(rng);
  UpdateCase c;
  c.P = A * A.transpose() * 0.01 + Mat::Identity() * 1e-4;
  c.h = Row::Zero();
  for (int i = 0; i < 6; ++i) c.h(static_cast<int>(rng() % N)) = n(rng);
  c.y = n(rng);
  c.r = 0.01 + 0.01 * std::abs(n(rng));
  return c;
}

TEST(KalmanUpdate, BothRankOneUpdatesEqualTheSharedJosephUpdate) {
  // joseph_update_rank1 (the Joseph products in O(N^2)) and rank1_update (the filter's:
  // sparse P h', upper triangle mirrored) against joseph_update.
  std::mt19937 rng(11);
  constexpr int N = kN;
  using Vec = Eigen::Matrix<double, N, 1>;
  for (int t = 0; t < 20; ++t) {
    const UpdateCase c = random_update_case(rng);
    Vec x_ref = Vec::Zero(), x_j = x_ref, x_s = x_ref;
    Mat P_ref = c.P, P_j = c.P, P_s = c.P;
    ASSERT_EQ((k::joseph_update<double, N>(x_ref, P_ref, c.h, c.y, c.r)),
              k::UpdateStatus::kApplied);
    ASSERT_EQ((k::joseph_update_rank1<double, N>(x_j, P_j, c.h, c.y, c.r)),
              k::UpdateStatus::kApplied);
    const Vec ph = c.P * c.h.transpose();
    ASSERT_EQ((k::rank1_update<double, N>(x_s, P_s, ph, c.h.dot(ph.transpose()) + c.r, c.y)),
              k::UpdateStatus::kApplied);
    for (const auto* pair : {&x_j, &x_s}) EXPECT_LT((*pair - x_ref).norm(), 1e-12);
    EXPECT_LT((P_j - P_ref).norm(), 1e-12 * c.P.norm());
    EXPECT_LT((P_s - P_ref).norm(), 1e-12 * c.P.norm());
    EXPECT_LT((P_j - P_j.transpose()).norm(), 1e-15);
    EXPECT_EQ((P_s - P_s.transpose()).norm(), 0.0);  // mirrored: exactly symmetric
  }
}

// The consider (Schmidt) update: the Joseph form with the gain zeroed beyond the leading m
// states, (I - k h) P (I - k h)^T + k r k^T evaluated densely, against consider_update's O(m N)
// evaluation; the considered states' dx and their block of P unchanged.
TEST(KalmanUpdate, ConsiderUpdateIsTheJosephFormOfTheMaskedGain) {
  std::mt19937 rng(23);
  constexpr int N = kN;
  using Vec = Eigen::Matrix<double, N, 1>;
  for (const int m : {6, 12, 30}) {
    for (int t = 0; t < 5; ++t) {
      UpdateCase c = random_update_case(rng);
      c.P = (c.P + c.P.transpose()).eval() * 0.5;  // exactly symmetric, as the filter keeps P
      const Vec ph = c.P * c.h.transpose();
      const double s = c.h.dot(ph.transpose()) + c.r;
      Vec kg = ph / s;
      kg.tail(N - m).setZero();
      const Mat a = Mat::Identity() - kg * c.h;
      const Mat P_ref = a * c.P * a.transpose() + kg * c.r * kg.transpose();
      const Vec x_ref = kg * c.y;
      Vec x = Vec::Zero();
      Mat P = c.P;
      ASSERT_EQ((k::consider_update<double, N>(x, P, ph, s, c.y, m)), k::UpdateStatus::kApplied);
      EXPECT_LT((x - x_ref).norm(), 1e-12);
      EXPECT_LT((P - P_ref).norm(), 1e-12 * c.P.norm());
      EXPECT_EQ((P - P.transpose()).norm(), 0.0);
      EXPECT_EQ(x.tail(N - m).norm(), 0.0);
      EXPECT_EQ((P.bottomRightCorner(N - m, N - m) - c.P.bottomRightCorner(N - m, N - m)).norm(),
                0.0);
    }
  }
}

TEST(KalmanUpdate, TheSparseUpdateOnTheLeadingBlockEqualsTheFullOne) {
  // Held trailing states (zero rows and columns, as the filter's girdle and mounting blocks when
  // held):
  // n_active leaves them out and gives the full update's result; a non-zero ph there is a fault.
  std::mt19937 rng(17);
  constexpr int N = kN;
  constexpr int kHeld = N - kLead;
  using Vec = Eigen::Matrix<double, N, 1>;
  for (int t = 0; t < 10; ++t) {
    UpdateCase c = random_update_case(rng);
    c.P.bottomRows<kHeld>().setZero();
    c.P.rightCols<kHeld>().setZero();
    c.h(0) = 0.5;  // at least one active column
    const Vec ph = c.P * c.h.transpose();
    ASSERT_EQ(ph.tail<kHeld>().norm(), 0.0);
    Vec x_full = Vec::Zero(), x_lead = Vec::Zero();
    Mat P_full = c.P, P_lead = c.P;
    const double s = c.h.dot(ph.transpose()) + c.r;
    ASSERT_EQ((k::rank1_update<double, N>(x_full, P_full, ph, s, c.y)), k::UpdateStatus::kApplied);
    ASSERT_EQ((k::rank1_update<double, N>(x_lead, P_lead, ph, s, c.y, kLead)),
              k::UpdateStatus::kApplied);
    EXPECT_EQ(x_lead, x_full);
    EXPECT_EQ(P_lead, P_full);
    Vec ph_bad = ph;
    ph_bad(N - 1) = 1e-3;
    const Mat P0 = P_lead;
    EXPECT_EQ((k::rank1_update<double, N>(x_lead, P_lead, ph_bad, s, c.y, kLead)),
              k::UpdateStatus::kNumericalFault);
    EXPECT_EQ(P_lead, P0);
  }
}

TEST(KalmanUpdate, TheSparseUpdateRejectsBadInputAndLeavesStateUntouched) {
  constexpr int N = kN;
  Eigen::Matrix<double, N, 1> x = Eigen::Matrix<double, N, 1>::Zero();
  Eigen::Matrix<double, N, N> P = Eigen::Matrix<double, N, N>::Identity();
  Eigen::Matrix<double, N, 1> ph = Eigen::Matrix<double, N, 1>::Zero();
  ph(0) = 1;
  const auto P0 = P;
  EXPECT_EQ((k::rank1_update<double, N>(x, P, ph, 2.0, std::nan(""))),
            k::UpdateStatus::kNumericalFault);
  EXPECT_EQ((k::rank1_update<double, N>(x, P, ph, 0.0, 1.0)), k::UpdateStatus::kNumericalFault);
  EXPECT_EQ((k::rank1_update<double, N>(x, P, ph, -1.0, 1.0)), k::UpdateStatus::kNumericalFault);
  // s smaller than h P h^T (a negative r): the new P(0,0) = 1 - 1/0.5 < 0, rejected before writing.
  EXPECT_EQ((k::rank1_update<double, N>(x, P, ph, 0.5, 1.0)), k::UpdateStatus::kNumericalFault);
  EXPECT_EQ(P, P0);
  EXPECT_EQ(x.norm(), 0.0);
  EXPECT_EQ((k::rank1_update<double, N>(x, P, ph, 2.0, 1.0)), k::UpdateStatus::kApplied);
  EXPECT_DOUBLE_EQ(P(0, 0), 0.5);
  EXPECT_DOUBLE_EQ(x(0), 0.5);
}

TEST(KalmanUpdate, RankOneJosephRejectsBadInputAndLeavesStateUntouched) {
  constexpr int N = kN;
  Eigen::Matrix<double, N, 1> x = Eigen::Matrix<double, N, 1>::Zero();
  Eigen::Matrix<double, N, N> P = Eigen::Matrix<double, N, N>::Identity();
  Eigen::Matrix<double, 1, N> h = Eigen::Matrix<double, 1, N>::Zero();
  h(0) = 1;
  const auto P0 = P;
  EXPECT_EQ((k::joseph_update_rank1<double, N>(x, P, h, std::nan(""), 1.0)),
            k::UpdateStatus::kNumericalFault);
  EXPECT_EQ((k::joseph_update_rank1<double, N>(x, P, h, 1.0, 0.0)),
            k::UpdateStatus::kNumericalFault);
  Eigen::Matrix<double, N, N> Pneg = -P;
  EXPECT_EQ((k::joseph_update_rank1<double, N>(x, Pneg, h, 1.0, 0.5)),
            k::UpdateStatus::kNumericalFault);  // S = -1 + 0.5 < 0
  EXPECT_EQ(P, P0);
  EXPECT_EQ(x.norm(), 0.0);
}

}  // namespace
