// The orientation filter setting (orient_filter.hpp): names, each kind steps exactly the filter it
// names, and ArmImuOnly (imu_euler / imu_rk4 of the node loop) with OrientEskf in Madgwick's place.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "bracelet/kernels/arm_imu_only.hpp"
#include "bracelet/kernels/fixed.hpp"
#include "bracelet/kernels/orient_filter.hpp"

namespace {

using namespace bracelet::kernels;
using V = Vec3<double>;
namespace fx = bracelet::fx;

struct Sample {
  V gyr, acc, mag;
};

// A slowly turning, slightly shaken unit: gyro, specific force and field in the body frame.
std::vector<Sample> synthetic(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<Sample> out;
  Quat<double> q = quat_identity<double>();
  const V field_nav(0.0, 20.0, -44.0), up(0.0, 0.0, 9.81);
  for (int i = 0; i < n; ++i) {
    const double t = 0.01 * i;
    const V w(0.6 * std::sin(0.7 * t), 0.4 * std::cos(0.5 * t), 0.8 * std::sin(0.3 * t + 1.0));
    q = quat_normalized(quat_mul(q, quat_delta_from_rate(w, 0.01)));
    const Quat<double> qc = quat_conj(q);
    Sample s;
    s.gyr = w + V(0.01, -0.02, 0.015) + 0.004 * V(g(rng), g(rng), g(rng));
    s.acc = quat_rotate(qc, up) + 0.05 * V(g(rng), g(rng), g(rng));
    s.mag = quat_rotate(qc, field_nav) + 0.3 * V(g(rng), g(rng), g(rng));
    out.push_back(s);
  }
  return out;
}

}  // namespace

TEST(OrientFilterSetting, ParsesWhatToStringPrintsAndRejectsTheRest) {
  for (OrientFilterKind k : {OrientFilterKind::kMadgwick, OrientFilterKind::kBest}) {
    OrientFilterKind back =
        k == OrientFilterKind::kBest ? OrientFilterKind::kMadgwick : OrientFilterKind::kBest;
    ASSERT_TRUE(parse_orient_filter(to_string(k), back));
    EXPECT_EQ(back, k);
  }
  OrientFilterKind k = OrientFilterKind::kBest;
  const char* const bads[] = {"", "Best", "madgwick-rk4", "bestx", "mad", nullptr};
  for (const char* bad : bads) {
    EXPECT_FALSE(parse_orient_filter(bad, k)) << (bad ? bad : "null");
    EXPECT_EQ(k, OrientFilterKind::kBest);
  }
}

TEST(OrientFilterSetting, EachKindStepsExactlyTheFilterItNames) {
  const auto s = synthetic(1500, 3);
  OrientFilterParams<double> p;
  p.madgwick.beta_rad_s = 0.05;
  p.best.acc_lp_tau_s = 1.0;
  Quat<double> q0;
  ASSERT_TRUE(quat_from_acc_mag(s[0].acc, s[0].mag, q0));
  for (OrientFilterKind kind : {OrientFilterKind::kMadgwick, OrientFilterKind::kBest}) {
    p.kind = kind;
    OrientFilter<double> f(p);
    Madgwick<double> m(p.madgwick);
    OrientEskf<double> e(p.best);
    f.reset(q0);
    m.reset(q0);
    e.reset(q0);
    for (const Sample& x : s) {
      const std::uint16_t ff = f.update(x.gyr, x.acc, x.mag);
      const std::uint16_t fm = m.update(x.gyr, x.acc, x.mag);
      const std::uint16_t fe = e.update(x.gyr, x.acc, x.mag);
      ASSERT_EQ(ff, kind == OrientFilterKind::kBest ? fe : fm);
    }
    const Quat<double>& want =
        kind == OrientFilterKind::kBest ? e.state().q_nav_body : m.state().q_nav_body;
    EXPECT_EQ(f.q_nav_body(), want) << to_string(kind);
    EXPECT_NE(f.q_nav_body(),
              kind == OrientFilterKind::kBest ? m.state().q_nav_body : e.state().q_nav_body);
  }
}

TEST(OrientFilterSetting, ArmImuOnlyRunsOrientEskfPerSegmentWithItsBiasRemoved) {
  const auto ua = synthetic(1200, 5), fa = synthetic(1200, 6);
  ArmParams<double> arm;
  ArmImuOnlyParams<double> p;
  p.filter = OrientFilterKind::kBest;
  p.madgwick.sample_period_s = 0.01;
  p.gyr_bias_ua_rad_s = V(0.01, -0.02, 0.015);
  p.gyr_bias_fa_rad_s = V(0.005, 0.0, -0.01);
  ArmImuOnly<double> a(arm, p);
  OrientEskf<double> eu(p.eskf), ef(p.eskf);
  Quat<double> qu, qf;
  ASSERT_TRUE(quat_from_acc_mag(ua[0].acc, ua[0].mag, qu));
  ASSERT_TRUE(quat_from_acc_mag(fa[0].acc, fa[0].mag, qf));
  a.reset(qu, qf);
  eu.reset(qu);
  ef.reset(qf);
  for (std::size_t i = 0; i < ua.size(); ++i) {
    ImuSample<double> su{ua[i].gyr, ua[i].acc, ua[i].mag}, sf{fa[i].gyr, fa[i].acc, fa[i].mag};
    const std::uint16_t flags = a.step(su, sf);
    const std::uint16_t fu = eu.update(V(ua[i].gyr - p.gyr_bias_ua_rad_s), ua[i].acc, ua[i].mag);
    const std::uint16_t ff = ef.update(V(fa[i].gyr - p.gyr_bias_fa_rad_s), fa[i].acc, fa[i].mag);
    ASSERT_EQ(flags, static_cast<std::uint16_t>((fu & 0xffu) | ((ff & 0xffu) << 8)));
  }
  EXPECT_EQ(a.q_nav_ua(), eu.state().q_nav_body);
  EXPECT_EQ(a.q_nav_fa(), ef.state().q_nav_body);
  EXPECT_EQ(a.filter_ua().kind(), OrientFilterKind::kBest);
  // The segment positions come from these orientations through the arm model.
  const ArmPose<double> want = arm_forward(arm, eu.state().q_nav_body, ef.state().q_nav_body);
  EXPECT_EQ(a.pose().unit_fa_m, want.unit_fa_m);
}

TEST(OrientFilterSetting, SixDModeFollowsMadgwicksSetting) {
  ArmImuOnlyParams<float> p;
  p.filter = OrientFilterKind::kBest;
  p.madgwick.use_magnetometer = false;
  ArmImuOnly<float> a(ArmParams<float>{}, p);
  EXPECT_FALSE(a.filter_ua().use_magnetometer());
  EXPECT_FALSE(a.filter_ua().best().params().use_magnetometer);
  p.madgwick.use_magnetometer = true;
  ArmImuOnly<float> b(ArmParams<float>{}, p);
  EXPECT_TRUE(b.filter_fa().use_magnetometer());
}

TEST(OrientFilterSetting, FixedPointBuildsAndStaysNearDouble) {
  const auto s = synthetic(1000, 9);
  OrientFilterParams<double> pd;
  pd.kind = OrientFilterKind::kBest;
  OrientFilterParams<fx::fixed_t> px;
  px.kind = OrientFilterKind::kBest;
  OrientFilter<double> d(pd);
  OrientFilter<fx::fixed_t> x(px);
  Quat<double> q0;
  ASSERT_TRUE(quat_from_acc_mag(s[0].acc, s[0].mag, q0));
  d.reset(q0);
  x.reset(Quat<fx::fixed_t>(fx::fixed_t(q0(0)), fx::fixed_t(q0(1)), fx::fixed_t(q0(2)),
                            fx::fixed_t(q0(3))));
  auto fxv = [](const V& v) {
    return Vec3<fx::fixed_t>(fx::fixed_t(v(0)), fx::fixed_t(v(1)), fx::fixed_t(v(2)));
  };
  for (const Sample& e : s) {
    d.update(e.gyr, e.acc, e.mag);
    x.update(fxv(e.gyr), fxv(e.acc), fxv(e.mag));
  }
  const Quat<fx::fixed_t>& qx = x.q_nav_body();
  const Quat<double> qxd(static_cast<double>(qx(0)), static_cast<double>(qx(1)),
                         static_cast<double>(qx(2)), static_cast<double>(qx(3)));
  const double w = std::abs(quat_mul<double>(d.q_nav_body(), quat_conj<double>(qxd))(0));
  const double angle_deg = 2.0 * std::acos(std::min(1.0, w)) * 180.0 / 3.141592653589793;
  // The bound for the fixed-point filter against double.
  EXPECT_LT(angle_deg, 0.3);
}
