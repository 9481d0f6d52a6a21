// The tightly coupled arm filter (arm_fusion.hpp) and its RTS smoother on a tiny synthetic arm
// motion (synthetic_arm.hpp): convergence, heading through UWB without a magnetometer, NLOS
// robustness, magnetic disturbance rejection, smoother below filter, float against double, and
// what fixed point does.
#include <gtest/gtest.h>

#include <vector>

#include "bracelet/kernels/arm_fusion.hpp"
#include "bracelet/kernels/arm_fusion_smoother.hpp"
#include "synthetic_arm.hpp"

namespace {

namespace k = bracelet::kernels;
using bracelet::test::axis_angle;
using bracelet::test::synth_data;
using bracelet::test::SynthArm;
using bracelet::test::SynthData;
using V3 = Eigen::Vector3d;
using Q4 = Eigen::Vector4d;

template <typename T>
k::Vec3<T> cast3(const V3& v) {
  return k::Vec3<T>(T(v(0)), T(v(1)), T(v(2)));
}
template <typename T>
k::Quat<T> cast4(const Q4& v) {
  return k::Quat<T>(T(v(0)), T(v(1)), T(v(2)), T(v(3)));
}
template <typename T>
V3 back3(const k::Vec3<T>& v) {
  return V3(static_cast<double>(v(0)), static_cast<double>(v(1)), static_cast<double>(v(2)));
}

struct RunOut {
  std::vector<V3> p_fa, p_ua;          ///< filtered unit positions
  std::vector<V3> p_fa_s;              ///< smoothed forearm unit positions
  std::vector<double> heading_err_fa;  ///< |heading error| of the forearm [rad]
  k::ArmFusionCounters counters;
  double range_sigma_m = 0;         ///< the ranges' noise the filter ended with [m]
  double P_att_min = 0;             ///< smallest attitude variance at the end
  double axis_err_deg[2] = {0, 0};  ///< the elbow's axes at the end against x / z [deg]
};

/// axes_given: the synthetic arm's elbow axes (x of the upper arm, z of the forearm) as the
/// recording's priors (ArmFusionStart); otherwise the filter learns them from the motion.
template <typename T>
RunOut run(const SynthArm& s, const SynthData& d, const k::ArmFusionParams<T>& prm,
           double heading_err0, bool smooth, const std::vector<V3>* mag_extra_fa = nullptr,
           bool axes_given = true) {
  k::ArmParams<T> arm;
  // The nominal shoulder (arm.json's measurement) 3 mm off the truth.
  arm.shoulder_nav_m = cast3<T>(s.arm.shoulder_nav_m + V3(0.002, -0.0015, 0.001));
  k::ArmFusion<T> f(arm, prm);
  k::UwbAnchor<T> anchors[4];
  for (int a = 0; a < 4; ++a) anchors[a].p_nav_m = cast3<T>(s.anchors[a]);
  f.set_anchors(anchors, 4);
  const Q4 dq = axis_angle(V3::UnitZ(), heading_err0);
  // Gyro biases from the 1 s still start, as host-sim does from its still period.
  V3 b0[2] = {V3::Zero(), V3::Zero()};
  int n0 = 0;
  for (std::size_t i = 0; i < d.t.size() && d.t[i] < 0.9; ++i, ++n0)
    for (int seg = 0; seg < 2; ++seg) b0[seg] += d.gyr[seg][i];
  k::ArmFusionStart<T> st;
  st.q_nav_ua = cast4<T>(k::quat_mul(dq, s.q(0, 0)));
  st.q_nav_fa = cast4<T>(k::quat_mul(dq, s.q(0, 1)));
  st.b_ua_rad_s = cast3<T>(b0[0] / n0);
  st.b_fa_rad_s = cast3<T>(b0[1] / n0);
  st.mag_ref_uT = cast3<T>(s.mag_true(0, 0));
  const k::Vec3<T> j1(T(1), T(0), T(0)), j2(T(0), T(0), T(1));
  if (axes_given) {
    st.elbow_axis_ua = &j1;
    st.pronation_axis_fa = &j2;
  }
  f.reset(st);
  f.state().gyr_prev_ua_rad_s = cast3<T>(d.gyr[0][0]);
  f.state().gyr_prev_fa_rad_s = cast3<T>(d.gyr[1][0]);
  f.state().has_prev_gyr = true;
  RunOut out;
  std::vector<k::ArmFusionRecord<T>> recs(smooth ? d.t.size() : 0);
  std::size_t j = 0;
  for (std::size_t i = 0; i < d.t.size(); ++i) {
    k::ArmFusionTransition<T> F;
    if (i > 0) f.propagate(cast3<T>(d.gyr[0][i]), cast3<T>(d.gyr[1][i]), &F);
    if (smooth) {
      recs[i].x_prior = f.state().x;
      recs[i].P_prior = f.state().P;
      recs[i].F = F;
    }
    f.update_accelerometer(k::Segment::kUpperArm, cast3<T>(d.acc[0][i]));
    f.update_accelerometer(k::Segment::kForearm, cast3<T>(d.acc[1][i]));
    f.update_magnetometer(k::Segment::kUpperArm, cast3<T>(d.mag[0][i]));
    const V3 mfa = d.mag[1][i] + (mag_extra_fa ? (*mag_extra_fa)[i] : V3::Zero());
    f.update_magnetometer(k::Segment::kForearm, cast3<T>(mfa));
    f.update_elbow();
    while (j < d.ranges.size() && d.ranges[j].t_s <= d.t[i] + 1e-9) {
      const auto& r = d.ranges[j++];
      f.update_range(r.tag == 0 ? k::Segment::kUpperArm : k::Segment::kForearm, r.anchor,
                     T(r.range_m), T(d.t[i] - r.t_s));
    }
    if (smooth) {
      recs[i].x_post = f.state().x;
      recs[i].P_post = f.state().P;
    }
    const auto pose = f.pose();
    out.p_fa.push_back(back3<T>(pose.unit_fa_m));
    out.p_ua.push_back(back3<T>(pose.unit_ua_m));
    // Heading error of the forearm: the angle about z of q_true q_est^*.
    Q4 qe(
        static_cast<double>(f.state().x.q_nav_fa(0)), static_cast<double>(f.state().x.q_nav_fa(1)),
        static_cast<double>(f.state().x.q_nav_fa(2)), static_cast<double>(f.state().x.q_nav_fa(3)));
    const Q4 e = k::quat_mul(s.q(d.t[i], 1), k::quat_conj(qe));
    out.heading_err_fa.push_back(std::abs(2 * std::atan2(e(3), e(0))));
  }
  out.counters = f.state().counters;
  out.range_sigma_m = std::sqrt(static_cast<double>(f.state().range_var_m2));
  out.P_att_min = static_cast<double>(f.state().P.diagonal().template head<6>().minCoeff());
  const V3 a1 = back3<T>(f.state().elbow_axes.flexion_axis_ua()),
           a2 = back3<T>(f.state().elbow_axes.pronation_axis_fa());
  out.axis_err_deg[0] = std::acos(std::min(1.0, std::abs(a1.normalized().x()))) * 180 / M_PI;
  out.axis_err_deg[1] = std::acos(std::min(1.0, std::abs(a2.normalized().z()))) * 180 / M_PI;
  if constexpr (!bracelet::fx::is_fixed_v<T>) {
    if (smooth) {
      std::vector<k::ArmFusionNominal<T>> xs(d.t.size());
      EXPECT_TRUE(k::arm_fusion_rts(recs.data(), static_cast<int>(recs.size()), xs.data()));
      for (const auto& x : xs) {
        k::ArmParams<T> a = arm;
        a.shoulder_nav_m = x.shoulder_nav_m;
        out.p_fa_s.push_back(back3<T>(k::arm_forward(a, x.q_nav_ua, x.q_nav_fa).unit_fa_m));
      }
    }
  }
  return out;
}

/// RMS of |error| over [from_s, end).
double rms_err(const SynthArm& s, const SynthData& d, const std::vector<V3>& p, int seg,
               double from_s) {
  double acc = 0;
  int n = 0;
  for (std::size_t i = 0; i < d.t.size(); ++i) {
    if (d.t[i] < from_s) continue;
    const auto pose = s.pose(d.t[i]);
    acc += (p[i] - (seg == 0 ? pose.unit_ua_m : pose.unit_fa_m)).squaredNorm();
    ++n;
  }
  return std::sqrt(acc / n);
}

/// The defaults (chosen on host-sim's simulated seeds 1-2, not on this motion).
template <typename T>
k::ArmFusionParams<T> params() {
  return k::ArmFusionParams<T>{};
}

class ArmFusionFilter : public ::testing::Test {
 protected:
  SynthArm s;
  SynthData clean = synth_data(s, 20.0, 1, 2e-3, 0.03, 0.05, 0.0);
};

TEST_F(ArmFusionFilter, TracksTheSyntheticArmToAboutACentimetre) {
  const RunOut o = run<double>(s, clean, params<double>(), 0.0, false);
  const double e_fa = rms_err(s, clean, o.p_fa, 1, 5.0), e_ua = rms_err(s, clean, o.p_ua, 0, 5.0);
  EXPECT_LT(e_fa, 0.02);
  EXPECT_LT(e_ua, 0.015);
  EXPECT_EQ(o.counters.numerical_faults, 0u);
  EXPECT_GT(o.counters.ranges_applied, 0.95 * static_cast<double>(clean.ranges.size()));
}

TEST_F(ArmFusionFilter, UwbThroughTheChainCorrectsHeadingWithoutMagnetometer) {
  k::ArmFusionParams<double> p = params<double>();
  p.use_magnetometer = false;
  const RunOut o = run<double>(s, clean, p, 0.25, false);  // 14 deg initial heading error
  EXPECT_GT(o.heading_err_fa[1], 0.2);
  EXPECT_LT(o.heading_err_fa.back(), 0.05);
  EXPECT_LT(rms_err(s, clean, o.p_fa, 1, 10.0), 0.03);
}

// Without the axes given, the filter learns them from the motion (joint_axes.hpp) and then
// applies the constraint: it tracks as it does with them given, and the axes it found are the
// synthetic arm's (x of the upper arm, z of the forearm).
TEST_F(ArmFusionFilter, LearnsTheElbowAxesFromTheMotion) {
  const RunOut given = run<double>(s, clean, params<double>(), 0.0, false, nullptr, true);
  const RunOut learnt = run<double>(s, clean, params<double>(), 0.0, false, nullptr, false);
  EXPECT_GT(learnt.counters.elbow_applied, 100u);
  EXPECT_GT(learnt.counters.elbow_suspended, 0u);  // until the axes are known
  EXPECT_LT(rms_err(s, clean, learnt.p_fa, 1, 5.0), rms_err(s, clean, given.p_fa, 1, 5.0) + 0.003);
  EXPECT_LT(learnt.axis_err_deg[0], 3.0);
  EXPECT_LT(learnt.axis_err_deg[1], 6.0);
}

// An elbow that bends where the two-axis model says it cannot (a third degree of freedom, 0.25
// rad of varus/valgus): the fit's residual and the windows' own rate test show it and the
// constraint is suspended, so it does not bend the estimate. Measured: 5 of the 200 windows
// applied with the axes learnt, 4 with them given (at 6-7 s, before the fit has seen enough of the
// motion); the error from 10 s on within 0.1 mm of the run without the constraint. Given axes
// confirmed by the data to 0.5 rad instead of 0.3 (flexion_confirm_rad) applied windows at 2.7 s
// too, which cost 3 mm to the end of the run.
TEST_F(ArmFusionFilter, ConstraintSuspendedWhenTheDataContradictIt) {
  SynthArm bent = s;
  bent.valgus_rad = 0.25;
  const SynthData d = synth_data(bent, 20.0, 1, 2e-3, 0.03, 0.05, 0.0);
  auto p_off = params<double>();
  p_off.use_elbow_constraint = false;
  const RunOut off = run<double>(bent, d, p_off, 0.0, false, nullptr, true);
  for (bool given : {false, true}) {
    const RunOut o = run<double>(bent, d, params<double>(), 0.0, false, nullptr, given);
    const auto& c = o.counters;
    EXPECT_LE(c.elbow_applied, 10u) << given;  // of 200 windows
    EXPECT_GT(c.elbow_suspended + c.elbow_gated, 180u) << given;
    EXPECT_LT(rms_err(bent, d, o.p_fa, 1, 10.0), rms_err(bent, d, off.p_fa, 1, 10.0) + 5e-4)
        << given;
  }
}

// The range noise learnt from the ranges (adaptive R, off by default): started at the default 6 cm,
// it ends near the data's own noise for a noisier and a cleaner system; on the noisier one the
// forearm tracks better than with the fixed 6 cm.
TEST_F(ArmFusionFilter, RangeNoiseLearntFromTheRanges) {
  for (double sigma : {0.10, 0.05}) {
    const SynthData d = synth_data(s, 20.0, 3, 2e-3, 0.03, sigma, 0.0);
    auto adaptive = params<double>();
    adaptive.adapt_range_noise = true;
    const RunOut o = run<double>(s, d, adaptive, 0.0, false);
    EXPECT_NEAR(o.range_sigma_m, sigma, 0.25 * sigma) << sigma;
    const RunOut f = run<double>(s, d, params<double>(), 0.0, false);
    EXPECT_DOUBLE_EQ(f.range_sigma_m, 0.06);
    if (sigma > 0.06) {
      EXPECT_LT(rms_err(s, d, o.p_fa, 1, 5.0), rms_err(s, d, f.p_fa, 1, 5.0));
    }
    std::printf("range noise %.2f m: learnt %.3f m; forearm RMS %.4f m (fixed 0.06 m: %.4f m)\n",
                sigma, o.range_sigma_m, rms_err(s, d, o.p_fa, 1, 5.0),
                rms_err(s, d, f.p_fa, 1, 5.0));
  }
}

TEST_F(ArmFusionFilter, NlosOutliersAreRejectedWithoutDivergence) {
  const SynthData nlos = synth_data(s, 20.0, 1, 2e-3, 0.03, 0.05, 0.05);  // 5 % outliers
  const RunOut o0 = run<double>(s, clean, params<double>(), 0.0, false);
  const RunOut o1 = run<double>(s, nlos, params<double>(), 0.0, false);
  const double e0 = rms_err(s, clean, o0.p_fa, 1, 5.0), e1 = rms_err(s, nlos, o1.p_fa, 1, 5.0);
  EXPECT_LT(e1, 1.2 * e0 + 0.002);
  EXPECT_GT(o1.counters.ranges_rejected, o0.counters.ranges_rejected + 50);
}

TEST_F(ArmFusionFilter, MagneticDisturbanceIsDetectedAndHeadingHeld) {
  // 20 uT east near the forearm from t = 5 s, ramped over 10 s.
  std::vector<V3> extra;
  for (double t : clean.t)
    extra.push_back(k::quat_to_rotmat<double>(s.q(t, 1)).transpose() *
                    V3(20.0 * std::clamp((t - 5.0) / 10.0, 0.0, 1.0), 0, 0));
  const RunOut o = run<double>(s, clean, params<double>(), 0.0, false, &extra);
  // Counted per update window (aux_period_ticks samples): more than 5 s of the 15 s disturbed.
  EXPECT_GT((o.counters.mag_disturbed + o.counters.mag_gated) *
                static_cast<unsigned>(params<double>().aux_period_ticks),
            500u);
  EXPECT_LT(o.heading_err_fa.back(), 0.05);
  EXPECT_LT(rms_err(s, clean, o.p_fa, 1, 5.0), 0.025);
}

TEST_F(ArmFusionFilter, SmootherErrorBelowFilterError) {
  const SynthData d = synth_data(s, 8.0, 2, 2e-3, 0.03, 0.05, 0.0);
  const RunOut o = run<double>(s, d, params<double>(), 0.1, true);
  const double ef = rms_err(s, d, o.p_fa, 1, 0.0), es = rms_err(s, d, o.p_fa_s, 1, 0.0);
  EXPECT_LT(es, 0.9 * ef) << "filtered " << ef << " smoothed " << es;
}

TEST_F(ArmFusionFilter, FloatStaysWithinAMillimetreOfDouble) {
  const SynthData d = synth_data(s, 6.0, 3, 2e-3, 0.03, 0.05, 0.0);
  const RunOut od = run<double>(s, d, params<double>(), 0.0, false);
  const RunOut of = run<float>(s, d, params<float>(), 0.0, false);
  double worst = 0;
  for (std::size_t i = 0; i < d.t.size(); ++i)
    worst = std::max(worst, (od.p_fa[i] - of.p_fa[i]).norm());
  EXPECT_LT(worst, 1e-3);
}

TEST_F(ArmFusionFilter, FixedPointRunsButItsSmallProcessNoisesRoundToZero) {
  // Stated behaviour (arm_fusion.hpp, "Fixed point"): in Q11.20 the per-tick variances of the
  // gyro-bias, shoulder and range-bias random walks (4e-12, 4e-10, 1e-10) are below the 9.5e-7
  // resolution and round to zero, so those states become constants; the attitude noise (1e-6 per
  // tick) is one LSB. On this 20 s motion the positions still track within a few mm of double.
  using F = bracelet::fx::fixed_t;
  k::ArmFusion<F> f(k::ArmParams<F>{}, params<F>());
  f.reset(k::quat_identity<F>(), k::quat_identity<F>(), k::Vec3<F>::Zero(), k::Vec3<F>::Zero());
  const auto P0 = f.state().P;
  f.propagate(k::Vec3<F>::Zero(), k::Vec3<F>::Zero());
  using I = k::ArmFusionIdx;
  EXPECT_EQ(f.state().P(I::kBiasUa, I::kBiasUa), P0(I::kBiasUa, I::kBiasUa));
  EXPECT_EQ(f.state().P(I::kShoulder, I::kShoulder), P0(I::kShoulder, I::kShoulder));
  EXPECT_GT(f.state().P(I::kAttUa, I::kAttUa), P0(I::kAttUa, I::kAttUa));
  k::ArmFusion<double> g(k::ArmParams<double>{}, params<double>());
  g.reset(k::quat_identity<double>(), k::quat_identity<double>(), V3::Zero(), V3::Zero());
  const double pb = g.state().P(I::kBiasUa, I::kBiasUa);
  g.propagate(V3::Zero(), V3::Zero());
  EXPECT_GT(g.state().P(I::kBiasUa, I::kBiasUa), pb);

  const RunOut o = run<F>(s, clean, params<F>(), 0.0, false);
  const RunOut od = run<double>(s, clean, params<double>(), 0.0, false);
  const double ef = rms_err(s, clean, o.p_fa, 1, 0.0), ed = rms_err(s, clean, od.p_fa, 1, 0.0);
  std::printf("forearm RMS error over 20 s: fixed %.4f m, double %.4f m\n", ef, ed);
  EXPECT_LT(ef, ed + 0.005);
  EXPECT_EQ(o.counters.numerical_faults, 0u);
}

TEST_F(ArmFusionFilter, NonFiniteGyroSkipsThePropagation) {
  k::ArmFusion<double> f(k::ArmParams<double>{}, params<double>());
  f.reset(k::quat_identity<double>(), k::quat_identity<double>(), V3::Zero(), V3::Zero());
  const auto P0 = f.state().P;
  f.propagate(V3(std::nan(""), 0, 0), V3::Zero());
  EXPECT_EQ(f.state().counters.gyr_skipped, 1u);
  EXPECT_EQ(f.state().P, P0);
  EXPECT_FALSE(f.update_range(k::Segment::kForearm, 7, 1.0, 0.0));  // no such anchor
  EXPECT_EQ(f.state().counters.ranges_invalid, 1u);
}

TEST_F(ArmFusionFilter, WindowedUpdatesRunOncePerWindowOnItsLastTick) {
  auto prm = params<double>();
  prm.aux_period_ticks = 5;
  k::ArmFusion<double> f(k::ArmParams<double>{}, prm);
  f.reset(k::quat_identity<double>(), k::quat_identity<double>(), V3::Zero(), V3::Zero(),
          V3(0.0, 20.0, -44.0));
  f.set_window_end_in(3);  // the first window: 3 propagations
  const V3 acc(0.0, 0.0, 9.81), mag(0.0, 20.0, -44.0);
  int applied_at[12] = {};
  for (int t = 1; t <= 12; ++t) {
    f.propagate(V3::Zero(), V3::Zero());
    const int a = f.update_accelerometer(k::Segment::kUpperArm, acc);
    const bool m = f.update_magnetometer(k::Segment::kUpperArm, mag);
    const auto& c = f.state().counters;
    const std::uint32_t before = c.elbow_applied + c.elbow_suspended + c.elbow_gated;
    f.update_elbow();
    const bool e = c.elbow_applied + c.elbow_suspended + c.elbow_gated != before;  // it ran
    EXPECT_EQ(a > 0, m) << t;
    EXPECT_EQ(m, e) << t;
    applied_at[t - 1] = a;
  }
  for (int t = 1; t <= 12; ++t)
    EXPECT_EQ(applied_at[t - 1] > 0, t == 3 || t == 8) << t;  // windows end at 3, then every 5
  EXPECT_EQ(f.state().counters.acc_applied, 2u);
  EXPECT_EQ(f.state().counters.mag_applied, 2u);
  // No motion: nothing confirms the given axes, the constraint waits.
  EXPECT_EQ(f.state().counters.elbow_suspended, 2u);
  // A disturbed sample spoils its window's heading update (counted once), not the tilt update.
  for (int t = 13; t <= 18; ++t) {
    f.propagate(V3::Zero(), V3::Zero());
    f.update_accelerometer(k::Segment::kUpperArm, acc);
    f.update_magnetometer(k::Segment::kUpperArm, t == 14 ? V3(mag * 1.5) : mag);
  }
  // Windows 9-13 (clean) and 14-18 (sample 14 disturbed).
  EXPECT_EQ(f.state().counters.acc_applied, 4u);
  EXPECT_EQ(f.state().counters.mag_applied, 3u);
  EXPECT_EQ(f.state().counters.mag_disturbed, 1u);
}

TEST_F(ArmFusionFilter, DefaultWindowsTrackAsWellAsPerSampleUpdates) {
  auto p1 = params<double>();
  p1.aux_period_ticks = 1;
  const auto pw = params<double>();  // the default windows (10 ticks)
  ASSERT_GT(pw.aux_period_ticks, 1);
  const RunOut o1 = run<double>(s, clean, p1, 0.0, false);
  const RunOut ow = run<double>(s, clean, pw, 0.0, false);
  const double e1 = rms_err(s, clean, o1.p_fa, 1, 5.0), ew = rms_err(s, clean, ow.p_fa, 1, 5.0);
  // At most 20 % and 1 mm [m] worse than per-sample updates.
  EXPECT_LT(ew, 1.2 * e1 + 0.001) << "per sample " << e1 << ", windows " << ew;
  EXPECT_LT(rms_err(s, clean, ow.p_ua, 0, 5.0), 1.2 * rms_err(s, clean, o1.p_ua, 0, 5.0) + 0.001);
  EXPECT_EQ(ow.counters.numerical_faults, 0u);
  // One tilt update per segment per window instead of one per tick (2 %: the partial last window).
  EXPECT_NEAR(static_cast<double>(ow.counters.acc_applied) * pw.aux_period_ticks,
              static_cast<double>(o1.counters.acc_applied),
              0.02 * static_cast<double>(o1.counters.acc_applied));
}

}  // namespace
