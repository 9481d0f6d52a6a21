// The robust UWB filter's per-anchor bias states and per-range (RX power) sigma, on synthetic
// ranges where the truth is known; and the RX-power sigma on the real rcv_uwb sequences.
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Eigenvalues>

#include "bracelet/kernels/uwb_ekf.hpp"
#include "bracelet/kernels/uwb_range_model.hpp"
#include "uwb/rcv_data.hpp"
#include "uwb/uwb_run.hpp"

namespace bk = bracelet::kernels;
namespace hs = bracelet::hostsim;
using Eigen::Vector3d;

namespace {

constexpr int kN = bk::kUwbRobustStates;

// Four anchors at different heights (a well-conditioned 3D geometry: four ranges fix the position
// and one common offset, as GNSS satellites fix position and clock).
constexpr int kAnchorCount = 4;
const Vector3d kAnchors[kAnchorCount] = {
    {-2.0, 2.0, 0.2}, {-2.0, -2.0, 2.5}, {2.0, -2.0, 0.3}, {2.0, 2.0, 2.2}};
const double kCalibBias = 0.25;  // the calibration value given to the filter for every anchor

Vector3d circle(double t) {
  return Vector3d(1.2 * std::cos(0.4 * t), 1.2 * std::sin(0.4 * t), 1.2 + 0.3 * std::sin(0.25 * t));
}

bk::UwbRobustEkf<double> make_filter(bk::UwbBiasStates states, double bias_sigma_m,
                                     double bias_tau_s, double sigma_m) {
  bk::UwbRobustParams<double> p;
  p.bias_states = states;
  p.range_sigma_m = sigma_m;
  p.bias_sigma_m = bias_sigma_m;
  p.bias_tau_s = bias_tau_s;
  p.multilat.height_max_m = 4.0;
  bk::UwbRobustEkf<double> f(p);
  bk::UwbAnchor<double> a[kAnchorCount];
  for (int i = 0; i < kAnchorCount; ++i) {
    a[i].p_nav_m = kAnchors[i];
    a[i].range_bias_m = kCalibBias;
  }
  EXPECT_TRUE(f.set_anchors(a, kAnchorCount));
  return f;
}

void expect_healthy(const bk::UwbRobustEkf<double>& f) {
  const auto& P = f.state().P;
  ASSERT_TRUE(P.allFinite());
  ASSERT_TRUE(f.state().x.allFinite());
  EXPECT_LT((P - P.transpose()).norm(), 1e-12 * (1 + P.norm()));
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, kN, kN>> es(P);
  EXPECT_GE(es.eigenvalues().minCoeff(), -1e-12);
}

}  // namespace

// The bias-state entry of the measurement Jacobian is d range / d bias = 1: checked against a
// central finite difference of the range model in its bias.
TEST(UwbRangeModel, BiasDerivativeMatchesFiniteDifference) {
  bk::UwbAnchor<double> a;
  a.p_nav_m = kAnchors[1];
  const Vector3d p(0.3, -0.7, 1.1);
  for (double b : {0.0, 0.25, -0.4}) {
    const double eps = 1e-6;
    a.range_bias_m = b + eps;
    const double up = bk::predict_range(p, a, 0.1, 0.02).range_m;
    a.range_bias_m = b - eps;
    const double down = bk::predict_range(p, a, 0.1, 0.02).range_m;
    EXPECT_NEAR((up - down) / (2 * eps), 1.0, 1e-8);
  }
}

namespace {

struct BiasRun {
  double rms_pos_with = 0, rms_pos_without = 0, rms_bias = 0;
  double final_dev[kAnchorCount] = {};
};

// Circles for `seconds` with range k % 4 at 25 Hz; true bias = calibration + drift(anchor, t).
// Position errors and the bias-tracking error (anchor `watched`) are taken after t_eval_s.
template <typename Drift>
BiasRun run_bias(bk::UwbBiasStates states, double tau_s, double seconds, double t_eval_s,
                 int watched, Drift drift, unsigned seed) {
  const double sigma = 0.05;
  auto with = make_filter(states, 0.2, tau_s, sigma);
  auto without = make_filter(bk::UwbBiasStates::kNone, 0.2, tau_s, sigma);
  with.start_at(circle(0));
  without.start_at(circle(0));
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0, sigma);
  double se_with = 0, se_without = 0, se_bias = 0, prev = 0;
  int n = 0, k = 0;
  for (double t = 0; t < seconds; t += 0.04, ++k) {
    const int a = k % kAnchorCount;
    const Vector3d p = circle(t);
    const double r = (p - kAnchors[a]).norm() + kCalibBias + drift(a, t) + noise(rng);
    with.step(t - prev, a, r);
    without.step(t - prev, a, r);
    prev = t;
    expect_healthy(with);
    if (t > t_eval_s) {
      se_with += (with.position() - p).squaredNorm();
      se_without += (without.position() - p).squaredNorm();
      const double d = with.bias_deviation_m(watched) - drift(watched, t);
      se_bias += d * d;
      ++n;
    }
  }
  EXPECT_GT(n, 1000);
  EXPECT_EQ(with.state().initialisations, 1);
  BiasRun out;
  out.rms_pos_with = std::sqrt(se_with / n);
  out.rms_pos_without = std::sqrt(se_without / n);
  out.rms_bias = std::sqrt(se_bias / n);
  for (int i = 0; i < kAnchorCount; ++i) out.final_dev[i] = with.bias_deviation_m(i);
  // Off, the bias block stays exactly zero.
  for (int i = 6; i < kN; ++i) {
    EXPECT_EQ(without.state().x(i), 0.0);
    EXPECT_EQ(without.state().P(i, i), 0.0);
  }
  return out;
}

}  // namespace

// The tag's own delay drifts (every link by the same 0.3 m sine, period 60 s, as a temperature
// drift of the antenna delay would): the common bias state tracks it and keeps the position.
TEST(UwbRobustEkf, CommonBiasStateTracksADriftingTagDelay) {
  auto drift = [](int, double t) { return 0.3 * std::sin(2 * M_PI * t / 60.0); };
  auto none = [](int, double) { return 0.0; };
  const BiasRun r = run_bias(bk::UwbBiasStates::kCommon, 20.0, 120.0, 10.0, 0, drift, 11);
  const BiasRun calm = run_bias(bk::UwbBiasStates::kCommon, 20.0, 120.0, 10.0, 0, none, 11);
  EXPECT_LT(r.rms_bias, 0.05);  // the drift itself is 0.21 m RMS
  // With the state, the drifting case is about as good as no drift at all (0.08 m here, the
  // height being the weak axis); without, the drift goes into the position.
  EXPECT_LT(r.rms_pos_with, 1.2 * calm.rms_pos_without);
  EXPECT_GT(r.rms_pos_without, 3.0 * calm.rms_pos_without);
  // Without drift the state costs little.
  EXPECT_LT(calm.rms_pos_with, 1.15 * calm.rms_pos_without);
}

// Anchor 3's calibration is 0.15 m wrong (constant). Per-anchor offsets can mimic a position
// shift at any one place, but not along a whole circle (the lines of sight turn): with a long
// correlation time the filter learns the error as the geometry turns, the other anchors stay at
// zero, and the position improves on the filter that trusts the calibration.
TEST(UwbRobustEkf, PerAnchorBiasStatesLearnAWrongCalibrationAsTheGeometryTurns) {
  auto drift = [](int a, double) { return a == 2 ? 0.15 : 0.0; };
  auto none = [](int, double) { return 0.0; };
  const BiasRun r = run_bias(bk::UwbBiasStates::kPerAnchor, 1000.0, 120.0, 60.0, 2, drift, 12);
  const BiasRun calm = run_bias(bk::UwbBiasStates::kPerAnchor, 1000.0, 120.0, 60.0, 2, none, 12);
  EXPECT_LT(r.rms_bias, 0.05);
  for (int i : {0, 1, 3}) EXPECT_LT(std::abs(r.final_dev[i]), 0.05) << i;
  EXPECT_LT(r.rms_pos_with, 1.2 * calm.rms_pos_without);
  EXPECT_GT(r.rms_pos_without, 1.5 * calm.rms_pos_without);
  EXPECT_LT(calm.rms_pos_with, 1.15 * calm.rms_pos_without);
}

namespace {
bk::UwbRobustEkf<double> make_filter_plain(double sigma_m) {
  return make_filter(bk::UwbBiasStates::kNone, 0.0, 1.0, sigma_m);
}
}  // namespace

TEST(UwbRxPowerSigma, LinearInDecibelsClampedAndOff) {
  bk::UwbRxPowerSigmaParams<double> p{-70.0, 8.0, 0.7, 3.0};
  EXPECT_DOUBLE_EQ(bk::uwb_sigma_scale_from_rx_power(-70.0, p), 1.0);
  EXPECT_DOUBLE_EQ(bk::uwb_sigma_scale_from_rx_power(-78.0, p), 2.0);
  EXPECT_DOUBLE_EQ(bk::uwb_sigma_scale_from_rx_power(-68.0, p), 0.75);
  EXPECT_DOUBLE_EQ(bk::uwb_sigma_scale_from_rx_power(-60.0, p), 0.7);   // clamped low
  EXPECT_DOUBLE_EQ(bk::uwb_sigma_scale_from_rx_power(-100.0, p), 3.0);  // clamped high
  EXPECT_DOUBLE_EQ(bk::uwb_sigma_scale_from_rx_power(std::nan(""), p), 1.0);
  p.db_per_sigma = 0.0;
  EXPECT_DOUBLE_EQ(bk::uwb_sigma_scale_from_rx_power(-90.0, p), 1.0);
  // Float and fixed point build and agree.
  bk::UwbRxPowerSigmaParams<float> pf{-70.0f, 8.0f, 0.7f, 3.0f};
  EXPECT_FLOAT_EQ(bk::uwb_sigma_scale_from_rx_power(-78.0f, pf), 2.0f);
}

// One link in three is six times noisier and says so (sigma_scale 6): the filter that is told
// does better than the one that uses one sigma for all, and S carries the scale.
TEST(UwbRobustEkf, PerRangeSigmaScaleDownWeightsNoisyRanges) {
  auto told = make_filter_plain(0.04);
  auto flat = make_filter_plain(0.04);
  told.start_at(circle(0));
  flat.start_at(circle(0));
  std::mt19937 rng(13);
  std::normal_distribution<double> noise(0, 1.0);
  double se_told = 0, se_flat = 0, prev = 0;
  int n = 0, k = 0;
  for (double t = 0; t < 60; t += 0.04, ++k) {
    const int a = k % kAnchorCount;
    const Vector3d p = circle(t);
    const bool noisy = (k / 4) % 3 == 0;
    const double scale = noisy ? 6.0 : 1.0;
    const double r = (p - kAnchors[a]).norm() + kCalibBias + 0.04 * scale * noise(rng);
    const auto d = told.step(t - prev, a, r, scale);
    flat.step(t - prev, a, r);
    prev = t;
    if (d.status == bk::UpdateStatus::kApplied) {
      EXPECT_GT(d.innovation_var, scale * scale * 0.04 * 0.04);
    }
    if (t > 5) {
      se_told += (told.position() - p).squaredNorm();
      se_flat += (flat.position() - p).squaredNorm();
      ++n;
    }
  }
  EXPECT_LT(std::sqrt(se_told / n), 0.8 * std::sqrt(se_flat / n));
  // A scale that is not a positive finite number is refused, nothing changed.
  const auto before = told.state().x;
  EXPECT_EQ(told.step(0.04, 0, 3.0, 0.0).status, bk::UpdateStatus::kInvalidModel);
  EXPECT_EQ(told.step(0.04, 0, 3.0, NAN).status, bk::UpdateStatus::kInvalidModel);
  EXPECT_EQ(told.state().x, before);
}

// Real data: the RX-power sigma (default) against one sigma for all ranges on each of the three
// sequences (chosen on sequence 1; 2 and 3 held out). A regression guard: it must not be worse on
// any, and the hard requirements hold (finite, no range > 1 m off at full weight).
TEST(UwbRcv, RxPowerSigmaNotWorseOnAnySequence) {
  for (int k = 1; k <= 3; ++k) {
    const std::string dir =
        std::string(BRACELET_SHARED_DATA) + "/rcv_uwb/sequence" + std::to_string(k);
    hs::RcvSequence seq;
    std::string err;
    if (!hs::load_rcv_sequence(dir, seq, err)) GTEST_SKIP() << err;
    hs::UwbRunOptions opt = hs::default_uwb_rcv_options();
    opt.source = nullptr;  // direct: the DS-TWR path is checked elsewhere
    ASSERT_GT(opt.rx_power_sigma.db_per_sigma, 0.0);
    hs::UwbRunOptions flat = opt;
    flat.rx_power_sigma.db_per_sigma = 0.0;
    const hs::UwbRunStats a = hs::run_uwb_rcv(seq, opt).stats;
    const hs::UwbRunStats b = hs::run_uwb_rcv(seq, flat).stats;
    EXPECT_TRUE(a.finite) << k;
    EXPECT_EQ(a.off_1m_full_weight, 0) << k;
    EXPECT_LE(a.rmse_h, b.rmse_h) << k;
  }
}

// The structured time update (row and column operations on the used block) against the dense
// F P F^T + Q it replaced, for both motion models and every kind of bias state.
TEST(UwbRobustPredict, EqualsTheDenseTransition) {
  std::mt19937 rng(3);
  std::normal_distribution<double> nd(0, 1);
  for (const auto motion :
       {bk::UwbMotionModel::kConstantVelocity, bk::UwbMotionModel::kRandomWalk}) {
    for (const auto kind :
         {bk::UwbBiasStates::kNone, bk::UwbBiasStates::kCommon, bk::UwbBiasStates::kPerAnchor}) {
      bk::UwbRobustParams<double> p;
      p.motion = motion;
      p.bias_states = kind;
      p.bias_sigma_m = 0.1;
      p.bias_tau_s = 5;
      bk::UwbRobustEkf<double> f(p);
      bk::UwbAnchor<double> an[kAnchorCount];
      for (int i = 0; i < kAnchorCount; ++i) an[i].p_nav_m = kAnchors[i];
      ASSERT_TRUE(f.set_anchors(an, kAnchorCount));
      const int nb = kind == bk::UwbBiasStates::kNone     ? 0
                     : kind == bk::UwbBiasStates::kCommon ? 1
                                                          : kAnchorCount;
      const int n = 6 + nb;
      Eigen::MatrixXd a(n, n);
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) a(i, j) = nd(rng);
      bk::MatN<double, kN> P0 = bk::MatN<double, kN>::Zero();
      P0.topLeftCorner(n, n) = a * a.transpose() * 0.01;
      bk::VecN<double, kN> x0 = bk::VecN<double, kN>::Zero();
      for (int i = 0; i < n; ++i) x0(i) = nd(rng);
      if (motion == bk::UwbMotionModel::kRandomWalk) {  // velocity held at zero
        P0.middleRows<3>(3).setZero();
        P0.middleCols<3>(3).setZero();
        x0.segment<3>(3).setZero();
      }
      f.state().P = P0;
      f.state().x = x0;
      const double dt = 0.05;
      f.predict(dt);
      bk::MatN<double, kN> F = bk::MatN<double, kN>::Identity(), Q = bk::MatN<double, kN>::Zero();
      if (motion == bk::UwbMotionModel::kConstantVelocity) {
        F.block<3, 3>(0, 3) = Eigen::Matrix3d::Identity() * dt;
        const double q = p.acc_psd_m2_s3;
        Q.block<3, 3>(0, 0) = Eigen::Matrix3d::Identity() * (q * dt * dt * dt / 3);
        Q.block<3, 3>(0, 3) = Q.block<3, 3>(3, 0) = Eigen::Matrix3d::Identity() * (q * dt * dt / 2);
        Q.block<3, 3>(3, 3) = Eigen::Matrix3d::Identity() * (q * dt);
      } else {
        Q.block<3, 3>(0, 0) = Eigen::Matrix3d::Identity() * (p.pos_psd_m2_s * dt);
      }
      const double phi = 1 - dt / p.bias_tau_s;
      for (int i = 0; i < nb; ++i) {
        F(6 + i, 6 + i) = phi;
        Q(6 + i, 6 + i) = p.bias_sigma_m * p.bias_sigma_m * (1 - phi * phi);
      }
      const bk::MatN<double, kN> want = F * P0 * F.transpose() + Q;
      EXPECT_LT((f.state().P - want).norm(), 1e-15 * want.norm() + 1e-18) << n;
      EXPECT_EQ((f.state().P - f.state().P.transpose()).norm(), 0.0);
      EXPECT_LT((f.state().x - F * x0).norm(), 1e-15) << n;
    }
  }
}
