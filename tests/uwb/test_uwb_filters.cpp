// The UWB filters on simulated ranges (and, when present, on the real rcv_uwb sequence 1).
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Eigenvalues>

#include "bracelet/kernels/uwb_ekf.hpp"
#include "uwb/rcv_data.hpp"
#include "uwb/uwb_run.hpp"

namespace bk = bracelet::kernels;
namespace hs = bracelet::hostsim;
using Eigen::Vector3d;

namespace {

struct SimRange {
  double t_s;
  int anchor;
  double range_m;
  Vector3d truth_m;
  bool outlier;
};

// Anchors of rcv_uwb sequence 3 (near-coplanar, 4 m apart).
const Vector3d kAnchors[4] = {
    {-1.986, 1.9, 1.103}, {-1.929, -2.128, 0.907}, {1.871, -1.963, 0.761}, {1.943, 1.985, 0.586}};
const double kBias[4] = {0.24, 0.22, 0.19, 0.25};

Vector3d circle(double t) {
  return Vector3d(std::cos(0.5 * t), std::sin(0.5 * t), 0.5 + 0.2 * std::sin(0.3 * t));
}

// Ranges every 40 ms cycling through the anchors; every outlier_every-th range 2 m (or 100 m)
// too long.
std::vector<SimRange> simulate(double seconds, double sigma, int outlier_every, unsigned seed,
                               Vector3d (*traj)(double) = circle) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0, sigma);
  std::vector<SimRange> out;
  int k = 0;
  for (double t = 0; t < seconds; t += 0.04, ++k) {
    const int a = k % 4;
    const Vector3d p = traj(t);
    SimRange r{t, a, (p - kAnchors[a]).norm() + kBias[a] + noise(rng), p, false};
    if (outlier_every > 0 && k % outlier_every == outlier_every - 1) {
      r.range_m += (k / outlier_every) % 5 == 4 ? 100.0 : 2.0;
      r.outlier = true;
    }
    out.push_back(r);
  }
  return out;
}

template <typename T>
bk::UwbRobustEkf<T> make_robust(bk::UwbMotionModel model) {
  bk::UwbRobustParams<T> p;
  p.motion = model;
  p.range_sigma_m = T(0.05);  // the simulation's noise (the default is for the real data)
  p.pos_psd_m2_s = T(0.5);    // random walk for a tag at 0.5 m/s
  bk::UwbRobustEkf<T> f(p);
  bk::UwbAnchor<T> a[4];
  for (int i = 0; i < 4; ++i) {
    a[i].p_nav_m = kAnchors[i].cast<T>();
    a[i].range_bias_m = T(kBias[i]);
  }
  f.set_anchors(a, 4);
  return f;
}

template <int N>
void expect_healthy(const Eigen::Matrix<double, N, N>& P, const Eigen::Matrix<double, N, 1>& x) {
  ASSERT_TRUE(P.allFinite());
  ASSERT_TRUE(x.allFinite());
  EXPECT_LT((P - P.transpose()).norm(), 1e-12 * (1 + P.norm()));
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, N, N>> es(P);
  EXPECT_GE(es.eigenvalues().minCoeff(), -1e-12);
}

}  // namespace

class UwbRobustModels : public ::testing::TestWithParam<bk::UwbMotionModel> {};

TEST_P(UwbRobustModels, TracksThroughOutliersWithHealthyCovariance) {
  auto f = make_robust<double>(GetParam());
  const auto ranges = simulate(60, 0.05, 37, 1);
  double prev = 0, se_h = 0;
  int n = 0, outliers = 0, outliers_used = 0;
  for (const SimRange& r : ranges) {
    const auto d = f.step(r.t_s - prev, r.anchor, r.range_m);
    prev = r.t_s;
    if (!f.initialised()) continue;
    expect_healthy(f.state().P, f.state().x);
    EXPECT_TRUE(std::isfinite(d.innovation) && std::isfinite(d.innovation_var));
    if (r.outlier) {
      ++outliers;
      if (d.status == bk::UpdateStatus::kApplied) ++outliers_used;
    }
    if (r.t_s > 5) {
      se_h += (f.position() - r.truth_m).head<2>().squaredNorm();
      ++n;
    }
  }
  ASSERT_GT(n, 1000);
  EXPECT_GT(outliers, 30);
  EXPECT_EQ(outliers_used, 0);  // every 2 m and 100 m outlier rejected
  EXPECT_EQ(f.state().initialisations, 1);
  // 5 cm range noise, 4 anchors at 25 Hz; the random walk lags a tag moving at 0.5 m/s.
  const double tol = GetParam() == bk::UwbMotionModel::kConstantVelocity ? 0.06 : 0.10;
  EXPECT_LT(std::sqrt(se_h / n), tol);
}

INSTANTIATE_TEST_SUITE_P(Models, UwbRobustModels,
                         ::testing::Values(bk::UwbMotionModel::kConstantVelocity,
                                           bk::UwbMotionModel::kRandomWalk));

TEST(UwbRobustEkf, ReinitialisesAfterAGapAndAfterLosingTrack) {
  auto f = make_robust<double>(bk::UwbMotionModel::kConstantVelocity);
  auto ranges = simulate(40, 0.05, 0, 2);
  double prev = 0;
  for (const SimRange& r : ranges) {
    if (r.t_s > 15 && r.t_s < 20) continue;  // 5 s without ranges
    f.step(r.t_s - prev, r.anchor, r.range_m);
    prev = r.t_s;
  }
  EXPECT_EQ(f.state().initialisations, 2);
  // Horizontal: the height is weakly observable with these near-coplanar anchors.
  EXPECT_LT((f.position() - circle(ranges.back().t_s)).head<2>().norm(), 0.15);
  // A filter pushed 3 m off: every range fails the absolute bound, it re-initialises.
  f.state().x.head<3>() += Vector3d(3, 0, 0);
  prev = ranges.back().t_s;
  const auto more = simulate(50, 0.05, 0, 3);
  for (const SimRange& r : more) {
    if (r.t_s < 40) continue;
    f.step(r.t_s - prev, r.anchor, r.range_m);
    prev = r.t_s;
  }
  EXPECT_EQ(f.state().initialisations, 3);
  EXPECT_LT((f.position() - circle(more.back().t_s)).head<2>().norm(), 0.15);
}

Vector3d through_anchor(double t) {
  // A straight line through anchor 4 (at t = 5 s).
  return kAnchors[3] + Vector3d(-0.3, -0.3, 0) * (t - 5.0);
}

TEST(UwbRobustEkf, TagPassingThroughAnAnchorStaysFinite) {
  auto f = make_robust<double>(bk::UwbMotionModel::kConstantVelocity);
  // Zero-noise ranges so that the range to anchor 4 really goes to (the bias plus) zero.
  const auto ranges = simulate(10, 0.0, 0, 4, through_anchor);
  double prev = 0;
  int invalid = 0;
  for (const SimRange& r : ranges) {
    const auto d = f.step(r.t_s - prev, r.anchor, r.range_m);
    prev = r.t_s;
    if (d.status == bk::UpdateStatus::kInvalidModel) ++invalid;
    if (f.initialised()) expect_healthy(f.state().P, f.state().x);
  }
  EXPECT_TRUE(f.initialised());
  EXPECT_LT((f.position() - through_anchor(ranges.back().t_s)).norm(), 0.1);
  (void)invalid;  // whether a range lands within 2 cm of the anchor depends on the sampling
}

TEST(UwbRobustEkf, RejectsBadArguments) {
  auto f = make_robust<double>(bk::UwbMotionModel::kConstantVelocity);
  EXPECT_EQ(f.step(0.1, 7, 1.0).status, bk::UpdateStatus::kInvalidModel);
  EXPECT_EQ(f.step(-0.1, 0, 1.0).status, bk::UpdateStatus::kInvalidModel);
  EXPECT_EQ(f.step(0.1, 0, NAN).status, bk::UpdateStatus::kInvalidModel);
  bk::UwbAnchor<double> two[2];
  EXPECT_FALSE(f.set_anchors(two, 2));
}

TEST(UwbPaperEkf, ConvergesOnAStaticTagAndIsNotGated) {
  bk::UwbPaperEkf<double> f;
  bk::UwbAnchor<double> a[4];
  for (int i = 0; i < 4; ++i) a[i].p_nav_m = kAnchors[i];
  ASSERT_TRUE(f.set_anchors(a, 4));
  const Vector3d tag(0.3, -0.4, 0.2);
  f.reset(Vector3d(0, 0, 0.3));
  EXPECT_EQ(f.state().P_m2, Eigen::Matrix3d::Identity() * 0.1);  // eq. 26
  std::mt19937 rng(9);
  std::normal_distribution<double> noise(0, 0.03);
  bool have[4] = {true, true, true, true};
  double r[4];
  for (int k = 0; k < 300; ++k) {
    for (int i = 0; i < 4; ++i) r[i] = (tag - kAnchors[i]).norm() + noise(rng);
    EXPECT_EQ(f.update_round(r, have, nullptr), 4);
    ASSERT_TRUE(f.state().P_m2.allFinite());
    EXPECT_EQ((f.state().P_m2 - f.state().P_m2.transpose()).norm(), 0.0);
  }
  EXPECT_LT((f.state().p_nav_m.head<2>() - tag.head<2>()).norm(), 0.05);
  // The paper's filter takes a 2 m outlier (it has no gate): the estimate jumps.
  const Vector3d before = f.state().p_nav_m;
  for (int i = 0; i < 4; ++i) r[i] = (tag - kAnchors[i]).norm();
  r[0] += 2.0;
  bk::ScalarUpdateDiag<double> d[bk::kUwbMaxAnchors];
  f.update_round(r, have, d);
  EXPECT_FALSE(d[0].rejected);
  EXPECT_GT((f.state().p_nav_m - before).norm(), 0.2);
}

TEST(UwbRobustEkf, FloatStaysWithinOneCentimetreOfDouble) {
  auto fd = make_robust<double>(bk::UwbMotionModel::kConstantVelocity);
  auto ff = make_robust<float>(bk::UwbMotionModel::kConstantVelocity);
  const auto ranges = simulate(60, 0.05, 37, 6);
  double prev = 0, worst = 0;
  for (const SimRange& r : ranges) {
    const double dt = r.t_s - prev;
    prev = r.t_s;
    fd.step(dt, r.anchor, r.range_m);
    ff.step(static_cast<float>(dt), r.anchor, static_cast<float>(r.range_m));
    ASSERT_EQ(fd.initialised(), ff.initialised());
    if (fd.initialised()) {
      worst = std::max(worst, (fd.position() - ff.position().cast<double>()).norm());
    }
  }
  EXPECT_LT(worst, 0.01);
}

// Fixed point (Q11.20): the paper's filter only. Covariances of ~1e-4 m^2 are resolved to ~1 % and
// the gain's P h / S to a few LSB, so the estimate follows double within centimetres, not better.
// The robust filter instantiates in fixed point but its multilateration does not fit Q11.20 (see
// uwb_multilateration.hpp): float is the MCU path for it.
TEST(UwbPaperEkf, FixedPointFollowsDoubleWithinFiveCentimetres) {
  using F = bracelet::fx::fixed_t;
  bk::UwbPaperEkf<double> fd;
  bk::UwbPaperEkf<F> fx;
  bk::UwbAnchor<double> ad[4];
  bk::UwbAnchor<F> ax[4];
  for (int i = 0; i < 4; ++i) {
    ad[i].p_nav_m = kAnchors[i];
    ax[i].p_nav_m = kAnchors[i].cast<F>();
  }
  fd.set_anchors(ad, 4);
  fx.set_anchors(ax, 4);
  fd.reset(circle(0));
  fx.reset(circle(0).cast<F>());
  std::mt19937 rng(8);
  std::normal_distribution<double> noise(0, 0.05);
  bool have[4] = {true, true, true, true};
  double worst = 0;
  for (int k = 0; k < 600; ++k) {
    const Vector3d p = circle(0.1 * k);
    double rd[4];
    F rx[4];
    for (int i = 0; i < 4; ++i) {
      rd[i] = (p - kAnchors[i]).norm() + noise(rng);
      rx[i] = F(rd[i]);
    }
    fd.update_round(rd, have, nullptr);
    fx.update_round(rx, have, nullptr);
    const Vector3d px(static_cast<double>(fx.state().p_nav_m(0)),
                      static_cast<double>(fx.state().p_nav_m(1)),
                      static_cast<double>(fx.state().p_nav_m(2)));
    worst = std::max(worst, (px - fd.state().p_nav_m).norm());
  }
  EXPECT_LT(worst, 0.05);
}

// Real data, sequence 1 (the sequence the settings were chosen on). The target of 0.12 m
// horizontal is NOT met there (0.19 m; the ranges' pose-dependent bias limits any filter that does
// not know it to within its 2 s average, see host-sim/uwb/README.md): this guards against
// regressions beyond 0.21 m and checks the hard requirements (finite, no range > 1 m off at full
// weight).
TEST(UwbRcv, RobustFilterOnSequence1) {
  const std::string dir = std::string(BRACELET_SHARED_DATA) + "/rcv_uwb/sequence1";
  hs::RcvSequence seq;
  std::string err;
  if (!hs::load_rcv_sequence(dir, seq, err)) GTEST_SKIP() << err;
  const hs::UwbRunResult res = hs::run_uwb_rcv(seq, hs::default_uwb_rcv_options());
  const hs::UwbRunStats& s = res.stats;
  EXPECT_TRUE(s.finite);
  EXPECT_GT(s.n_eval, 2000);
  EXPECT_LT(s.rmse_h, 0.21);
  EXPECT_GT(s.off_1m, 0);
  EXPECT_EQ(s.off_1m_full_weight, 0);
  EXPECT_GT(s.rejected, 0);
}

// The DS-TWR source (virtual anchors, the tag's driver) reproduces the recorded ranges: the filter
// output stays within a millimetre of the direct path.
TEST(UwbRcv, DsTwrSourceMatchesDirect) {
  const std::string dir = std::string(BRACELET_SHARED_DATA) + "/rcv_uwb/sequence2";
  hs::RcvSequence seq;
  std::string err;
  if (!hs::load_rcv_sequence(dir, seq, err)) GTEST_SKIP() << err;
  hs::UwbRunOptions tw = hs::default_uwb_rcv_options();
  if (tw.source_name != "ds-twr") GTEST_SKIP() << "no virtual radio in this build";
  hs::UwbRunOptions direct = tw;
  direct.source = nullptr;
  const hs::UwbRunResult a = hs::run_uwb_rcv(seq, tw);
  const hs::UwbRunResult b = hs::run_uwb_rcv(seq, direct);
  EXPECT_EQ(a.stats.source_gaps, 0);
  EXPECT_LT(a.stats.source_max_diff_m, 0.005);
  EXPECT_GT(a.stats.source_max_diff_m, 0.0);  // really went through the timestamps
  ASSERT_EQ(a.rows.size(), b.rows.size());
  EXPECT_NEAR(a.stats.rmse_h, b.stats.rmse_h, 1e-3);
}
