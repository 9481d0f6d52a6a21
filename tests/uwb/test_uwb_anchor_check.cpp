// The biased-anchor check (UwbAnchorCheckEkf, uwb_ekf.hpp): one anchor's ranges off by 0.4 m for
// the whole run, on simulated ranges (a static and a moving tag) and on the real rcv_uwb
// sequences with the bias injected (skipped when the data is absent). The bounds are the
// measured values with a margin (the measured numbers are in the comments).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "bracelet/kernels/uwb_ekf.hpp"
#include "uwb/rcv_data.hpp"
#include "uwb/uwb_run.hpp"

namespace bk = bracelet::kernels;
namespace hs = bracelet::hostsim;
using Eigen::Vector3d;

namespace {

// Anchors of rcv_uwb sequence 3 (near-coplanar, 4 m apart) and the bias all of them have.
const Vector3d kAnchors[4] = {
    {-1.986, 1.9, 1.103}, {-1.929, -2.128, 0.907}, {1.871, -1.963, 0.761}, {1.943, 1.985, 0.586}};
constexpr double kCalibBias = 0.25;
constexpr int kN = bk::kUwbRobustStates;

Vector3d circle(double t) {
  return Vector3d(1.2 * std::cos(0.3 * t), 1.2 * std::sin(0.3 * t), 0.4 + 0.2 * std::sin(0.2 * t));
}
Vector3d still(double) {
  return Vector3d(0.4, -0.3, 0.5);
}

bk::UwbRobustParams<double> sim_params() {
  bk::UwbRobustParams<double> p;
  p.range_sigma_m = 0.05;  // the simulation's noise (the default is for the real data)
  p.acc_psd_m2_s3 = 0.3;
  return p;
}

void set_anchors(bk::UwbRobustEkf<double>& f) {
  bk::UwbAnchor<double> a[4];
  for (int i = 0; i < 4; ++i) {
    a[i].p_nav_m = kAnchors[i];
    a[i].range_bias_m = kCalibBias;
  }
  f.set_anchors(a, 4);
}

struct CheckRun {
  double rms_h_check = 0, rms_h_plain = 0;  ///< horizontal RMSE after t_eval_s [m]
  int best = -1;                            ///< most probable hypothesis at the end
  double best_share = 0;                    ///< share of ranges after t_eval_s it was the best
  double bias_est = 0;                      ///< the biased anchor's hypothesis' bias at the end
};

// Ranges every 40 ms cycling through the anchors, noise 5 cm; anchor `biased` + bias_m.
CheckRun run_check(Vector3d (*traj)(double), int biased, double bias_m, double seconds,
                   double t_eval_s, unsigned seed) {
  bk::UwbAnchor<double> a[4];
  for (int i = 0; i < 4; ++i) {
    a[i].p_nav_m = kAnchors[i];
    a[i].range_bias_m = kCalibBias;
  }
  bk::UwbAnchorCheckEkf<double> check(sim_params(), bk::UwbAnchorCheckParams<double>{});
  bk::UwbRobustEkf<double> plain(sim_params());
  EXPECT_TRUE(check.set_anchors(a, 4));
  EXPECT_TRUE(plain.set_anchors(a, 4));
  check.start_at(traj(0));
  plain.start_at(traj(0));
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0, 0.05);
  double se_c = 0, se_p = 0, prev = 0;
  int n = 0, k = 0, best_hits = 0;
  const int want = biased + 1;
  for (double t = 0; t < seconds; t += 0.04, ++k) {
    const int an = k % 4;
    const Vector3d p = traj(t);
    double r = (p - kAnchors[an]).norm() + kCalibBias + noise(rng);
    if (an == biased) r += bias_m;
    check.step(t - prev, an, r);
    plain.step(t - prev, an, r);
    prev = t;
    double wsum = 0;
    for (int j = 0; j < check.hypotheses(); ++j) wsum += check.weight(j);
    EXPECT_NEAR(wsum, 1.0, 1e-9);
    if (t > t_eval_s) {
      se_c += (check.position() - p).head<2>().squaredNorm();
      se_p += (plain.position() - p).head<2>().squaredNorm();
      if (check.best() == want) ++best_hits;
      ++n;
    }
  }
  EXPECT_GT(n, 1000);
  for (int j = 0; j < check.hypotheses(); ++j) {
    EXPECT_TRUE(check.filter(j).state().x.allFinite());
    EXPECT_TRUE(check.filter(j).state().P.allFinite());
    std::printf(" H%d: %d initialisations, weight %.3f;", j,
                check.filter(j).state().initialisations, check.weight(j));
  }
  std::printf(" robust alone: %d initialisations\n", plain.state().initialisations);
  // The most probable hypothesis never lost track.
  EXPECT_EQ(check.filter(check.best()).state().initialisations, 1);
  CheckRun out;
  out.rms_h_check = std::sqrt(se_c / n);
  out.rms_h_plain = std::sqrt(se_p / n);
  out.best = check.best();
  out.best_share = double(best_hits) / n;
  out.bias_est = check.filter(want).bias_deviation_m(biased);
  std::printf(
      "  horizontal RMSE: check %.4f m, robust alone %.4f m; best %d (share %.2f), "
      "bias estimate %.3f m\n",
      out.rms_h_check, out.rms_h_plain, out.best, out.best_share, out.bias_est);
  return out;
}

}  // namespace

// The Jacobian of the one-anchor bias model (UwbRobustEkf::range_model with kOneAnchor) against
// central finite differences in every state: the line of sight in p, 1 in the bias state of the
// biased anchor, 0 for the others' ranges, 0 in the velocity.
TEST(UwbAnchorCheck, OneAnchorBiasJacobianMatchesFiniteDifferences) {
  for (int biased = 0; biased < 4; ++biased) {
    bk::UwbRobustParams<double> p;
    p.bias_states = bk::UwbBiasStates::kOneAnchor;
    p.bias_anchor = biased;
    p.bias_sigma_m = 0.5;
    bk::UwbRobustEkf<double> f(p);
    set_anchors(f);
    EXPECT_EQ(f.bias_count(), 1);
    Eigen::Matrix<double, kN, 1> x = Eigen::Matrix<double, kN, 1>::Zero();
    x.head<3>() = Vector3d(0.3, -0.7, 0.4);
    x.segment<3>(3) = Vector3d(0.2, 0.1, -0.1);
    x(6) = 0.37;
    for (int k = 0; k < 4; ++k) {
      Eigen::Matrix<double, 1, kN> h;
      double pred = 0, var = 0;
      ASSERT_TRUE(f.range_model(x, k, 1.0, h, pred, var));
      EXPECT_NEAR(pred, (x.head<3>() - kAnchors[k]).norm() + kCalibBias + (k == biased ? 0.37 : 0),
                  1e-12);
      for (int i = 0; i < kN; ++i) {
        const double eps = 1e-6;
        Eigen::Matrix<double, kN, 1> xp = x, xm = x;
        xp(i) += eps;
        xm(i) -= eps;
        Eigen::Matrix<double, 1, kN> hh;
        double up = 0, down = 0, v = 0;
        ASSERT_TRUE(f.range_model(xp, k, 1.0, hh, up, v));
        ASSERT_TRUE(f.range_model(xm, k, 1.0, hh, down, v));
        EXPECT_NEAR(h(i), (up - down) / (2 * eps), 1e-8) << "anchor " << k << " state " << i;
      }
      EXPECT_EQ(h(6), k == biased ? 1.0 : 0.0);
    }
  }
}

// Moving tag (a 1.2 m circle in 21 s), anchor 2 + 0.4 m for 180 s: the motion turns the parity
// direction and the check finds the anchor, estimates its bias and keeps the track. Measured:
// 0.118 m horizontal (the robust filter alone 0.325 m: with 5 cm sigma it rejects anchor 2 and
// re-initialises 58 times), H2 most probable on every range after 60 s, bias 0.445 m. (With the
// bias tau at 3000 s instead of 1000 s: 0.062 m; the real data chose 1000 s, see the README.)
TEST(UwbAnchorCheck, FindsAnAnchorBiasedByFortyCentimetresOnAMovingTag) {
  const CheckRun r = run_check(circle, 1, 0.4, 180, 60, 3);
  EXPECT_EQ(r.best, 2);
  EXPECT_GT(r.best_share, 0.95);
  EXPECT_NEAR(r.bias_est, 0.4, 0.06);
  EXPECT_LT(r.rms_h_check, 0.13);
  EXPECT_LT(r.rms_h_check, 0.4 * r.rms_h_plain);
}

// Static tag, anchor 2 + 0.4 m: one geometry, four ranges, and each H_i has four unknowns, so every
// H_i fits the ranges exactly (n n_i b is the same direction whichever anchor); only the zero-mean
// prior of the bias tells them apart (it favours the smallest bias that explains the ranges, here
// the right anchor's: not guaranteed in general). H0 cannot fit and re-initialises. Measured:
// 0.077 m horizontal against 0.284 m for the robust filter alone.
TEST(UwbAnchorCheck, StaticTagWithABiasedAnchor) {
  const CheckRun r = run_check(still, 1, 0.4, 120, 30, 4);
  EXPECT_LT(r.rms_h_check, 0.1);
  EXPECT_LT(r.rms_h_check, 0.5 * r.rms_h_plain);
}

// No biased anchor. In this simulation the bias hypotheses take the weight from H0 (their slow
// bias state also absorbs some of the constant-velocity model's error on the circle) and the
// track is better, not worse: measured 0.061 m against 0.070 m for the robust filter alone.
// (On the real clean sequences H0 keeps the weight on every range: host-sim/uwb/README.md.)
TEST(UwbAnchorCheck, CleanRangesNotWorseThanWithoutTheCheck) {
  const CheckRun r = run_check(circle, 1, 0.0, 120, 30, 5);
  EXPECT_LT(r.rms_h_check, r.rms_h_plain + 0.002);
  EXPECT_LT(r.rms_h_check, 0.07);
}

// The bank is templated on the scalar: in float it follows double within a centimetre on the
// moving case with a biased anchor (the same ranges into both).
TEST(UwbAnchorCheck, FloatFollowsDouble) {
  bk::UwbAnchor<double> ad[4];
  bk::UwbAnchor<float> af[4];
  for (int i = 0; i < 4; ++i) {
    ad[i].p_nav_m = kAnchors[i];
    ad[i].range_bias_m = kCalibBias;
    af[i].p_nav_m = kAnchors[i].cast<float>();
    af[i].range_bias_m = float(kCalibBias);
  }
  bk::UwbRobustParams<float> pf;
  pf.range_sigma_m = 0.05f;
  bk::UwbAnchorCheckEkf<double> d(sim_params(), bk::UwbAnchorCheckParams<double>{});
  bk::UwbAnchorCheckEkf<float> f(pf, bk::UwbAnchorCheckParams<float>{});
  ASSERT_TRUE(d.set_anchors(ad, 4));
  ASSERT_TRUE(f.set_anchors(af, 4));
  d.start_at(circle(0));
  f.start_at(circle(0).cast<float>());
  std::mt19937 rng(6);
  std::normal_distribution<double> noise(0, 0.05);
  double prev = 0, worst = 0;
  int k = 0;
  for (double t = 0; t < 120; t += 0.04, ++k) {
    const int an = k % 4;
    const double r =
        (circle(t) - kAnchors[an]).norm() + kCalibBias + noise(rng) + (an == 2 ? 0.4 : 0.0);
    d.step(t - prev, an, r);
    f.step(float(t - prev), an, float(r));
    prev = t;
    if (t > 30) worst = std::max(worst, (d.position() - f.position().cast<double>()).norm());
  }
  EXPECT_EQ(f.best(), d.best());
  EXPECT_LT(worst, 0.01);
}

// The real sequences with anchor 2 (and 4) + 0.4 m injected for the whole sequence (direct
// source). Measured: check 0.195 / 0.223, 0.116 / 0.116, 0.129 / 0.129 m on sequences 1-3
// (anchor 2 / 4) against 0.430 / 0.459, 0.323 / 0.283, 0.270 / 0.253 m for the filter alone.
TEST(UwbRcv, AnchorCheckOnInjectedBias) {
  for (int s = 1; s <= 3; ++s) {
    const std::string dir =
        std::string(BRACELET_SHARED_DATA) + "/rcv_uwb/sequence" + std::to_string(s);
    hs::RcvSequence seq;
    std::string err;
    if (!hs::load_rcv_sequence(dir, seq, err)) GTEST_SKIP() << err;
    for (int anchor : {1, 3}) {
      hs::UwbRunOptions on;  // direct source: the DS-TWR path is within 3 mm (its own test)
      on.inject.push_back({anchor, 0.4, 0.4});
      hs::UwbRunOptions off = on;
      off.anchor_check = false;
      const hs::UwbRunStats a = hs::run_uwb_rcv(seq, on).stats;
      const hs::UwbRunStats b = hs::run_uwb_rcv(seq, off).stats;
      std::printf("  sequence %d anchor %d + 0.4 m: check %.3f m, robust alone %.3f m\n", s,
                  anchor + 1, a.rmse_h, b.rmse_h);
      EXPECT_TRUE(a.finite);
      EXPECT_LT(a.rmse_h, 0.25) << s << " " << anchor;
      EXPECT_LT(a.rmse_h, 0.75 * b.rmse_h) << s << " " << anchor;
    }
  }
}

// Clean sequences: the check changes the robust filter's numbers by noise only (measured: 0.192,
// 0.115, 0.122 m with and without).
TEST(UwbRcv, AnchorCheckKeepsTheCleanSequences) {
  for (int s = 1; s <= 3; ++s) {
    const std::string dir =
        std::string(BRACELET_SHARED_DATA) + "/rcv_uwb/sequence" + std::to_string(s);
    hs::RcvSequence seq;
    std::string err;
    if (!hs::load_rcv_sequence(dir, seq, err)) GTEST_SKIP() << err;
    hs::UwbRunOptions on;
    hs::UwbRunOptions off = on;
    off.anchor_check = false;
    const double a = hs::run_uwb_rcv(seq, on).stats.rmse_h;
    const double b = hs::run_uwb_rcv(seq, off).stats.rmse_h;
    std::printf("  sequence %d clean: check %.3f m, robust alone %.3f m\n", s, a, b);
    EXPECT_LT(a, b + 0.005) << s;
  }
}

// --inject-bias ANCHOR:METRES[:METRES_AT_END]: strict numbers (io/cli.hpp), anchor 1..n.
TEST(UwbRcv, InjectedBiasSpecIsParsedStrictly) {
  hs::UwbInjectedBias b;
  std::string why;
  ASSERT_TRUE(hs::parse_injected_bias("2:0.4", 4, b, why)) << why;
  EXPECT_EQ(b.anchor, 1);
  EXPECT_EQ(b.start_m, 0.4);
  EXPECT_EQ(b.end_m, 0.4);
  ASSERT_TRUE(hs::parse_injected_bias("4:-0.4:0.6", 4, b, why)) << why;
  EXPECT_EQ(b.anchor, 3);
  EXPECT_EQ(b.start_m, -0.4);
  EXPECT_EQ(b.end_m, 0.6);
  for (const char* bad : {"0:0.4", "5:0.4", "2", "2:", "2:0x1", "2:inf", "2:nan", "2:0.4:", "2:6",
                          "2:-5.5", "a:0.4", "02x:1", " 2:0.4", "2:0.4:0.5:1", "2:0.4abc"}) {
    EXPECT_FALSE(hs::parse_injected_bias(bad, 4, b, why)) << bad;
    EXPECT_FALSE(why.empty()) << bad;
  }
}
