// The tag-mode INS/UWB filter (kernels/tag_ins.hpp, tag_ins_models.hpp): every Jacobian against
// central finite differences, and the heading found from the motion on a simulated walk when the
// filter starts 180 deg (and 200 deg) off.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "bracelet/kernels/tag_ins.hpp"

namespace kn = bracelet::kernels;
using V3 = kn::Vec3<double>;
using Q = kn::Quat<double>;

namespace {

constexpr double kPi = 3.141592653589793;

kn::TagInsNominal<double> some_nominal() {
  kn::TagInsNominal<double> x;
  x.p_nav_m = V3(1.2, -0.4, 1.7);
  x.v_nav_m_s = V3(0.6, -0.3, 0.1);
  x.q_nav_body = kn::quat_exp(V3(0.3, -0.5, 2.1));
  x.bg_rad_s = V3(0.01, -0.02, 0.005);
  x.ba_m_s2 = V3(0.1, -0.05, 0.2);
  x.lever_body_m = V3(0.05, -0.12, 0.2);
  return x;
}

using E18 = Eigen::Matrix<double, kn::kTagInsCoreStates, 1>;

// The error between two nominal states, as the error state: [dp, dv, dtheta (nav), dbg, dba, dl].
E18 difference(const kn::TagInsNominal<double>& a, const kn::TagInsNominal<double>& b) {
  E18 d;
  d.segment<3>(0) = a.p_nav_m - b.p_nav_m;
  d.segment<3>(3) = a.v_nav_m_s - b.v_nav_m_s;
  d.segment<3>(6) = kn::quat_log(kn::quat_mul(a.q_nav_body, kn::quat_conj(b.q_nav_body)));
  d.segment<3>(9) = a.bg_rad_s - b.bg_rad_s;
  d.segment<3>(12) = a.ba_m_s2 - b.ba_m_s2;
  d.segment<3>(15) = a.lever_body_m - b.lever_body_m;
  return d;
}

double heading_error_rad(const Q& q_est, const Q& q_true) {
  const Q e = kn::quat_mul(q_est, kn::quat_conj(q_true));
  return 2.0 * std::atan(std::abs(e(3)) / std::abs(e(0)));
}

}  // namespace

TEST(TagInsModels, ErrorTransitionMatchesFiniteDifferences) {
  const V3 gyr(0.4, -1.1, 0.7), acc(1.5, -0.8, 9.3);
  for (double dt : {0.0122, 0.05}) {
    const kn::TagInsNominal<double> x = some_nominal();
    const auto f = kn::tag_ins_error_transition(x, gyr, acc, dt);
    const auto y0 = kn::tag_ins_propagate_nominal(x, gyr, acc, dt, 9.81);
    const double eps = 1e-6;
    for (int i = 0; i < kn::kTagInsCoreStates; ++i) {
      E18 dx = E18::Zero();
      dx(i) = eps;
      kn::TagInsNominal<double> xp = x, xm = x;
      kn::tag_ins_inject(xp, dx);
      kn::tag_ins_inject(xm, E18(-dx));
      const E18 dp = difference(kn::tag_ins_propagate_nominal(xp, gyr, acc, dt, 9.81), y0);
      const E18 dm = difference(kn::tag_ins_propagate_nominal(xm, gyr, acc, dt, 9.81), y0);
      const E18 col = (dp - dm) / (2 * eps);
      for (int r = 0; r < kn::kTagInsCoreStates; ++r) {
        // The strapdown block is F; the lever arm's is the identity (a constant).
        const bool nav = r < kn::kTagInsNavStates && i < kn::kTagInsNavStates;
        const double fri = nav ? f(r, i) : (r == i ? 1.0 : 0.0);
        // The attitude-bias block is first order in (w - b) dt (right Jacobian to first order).
        const double tol = (r >= 6 && r < 9 && i >= 9 && i < 12) ? 2e-3 * dt : 1e-7;
        EXPECT_NEAR(fri, col(r), tol) << "dt " << dt << " row " << r << " col " << i;
      }
    }
  }
}

TEST(TagInsModels, RangeJacobianMatchesFiniteDifferences) {
  const V3 a(5.52, 0.05, 1.86);
  for (const V3& p : {V3(1.2, -0.4, 1.7), V3(5.0, 0.3, 1.0), V3(-2, 3, 0.2)}) {
    kn::TagInsNominal<double> x = some_nominal();
    x.p_nav_m = p;
    const double bias = 0.07;
    const auto m = kn::tag_range_model(x, a, bias, 0.02);
    ASSERT_TRUE(m.valid);
    const V3 antenna = p + kn::quat_rotate(x.q_nav_body, x.lever_body_m);
    EXPECT_NEAR(m.range_m, (antenna - a).norm() + bias, 1e-12);
    Eigen::Matrix<double, 1, kn::kTagInsCoreStates> h =
        Eigen::Matrix<double, 1, kn::kTagInsCoreStates>::Zero();
    h.segment<3>(kn::kTagInsP) = m.H_p;
    h.segment<3>(kn::kTagInsTheta) = m.H_theta;
    h.segment<3>(kn::kTagInsL) = m.H_l;
    const double eps = 1e-6;
    for (int i = 0; i < kn::kTagInsCoreStates; ++i) {
      E18 dx = E18::Zero();
      dx(i) = eps;
      kn::TagInsNominal<double> xp = x, xm = x;
      kn::tag_ins_inject(xp, dx);
      kn::tag_ins_inject(xm, E18(-dx));
      const double fd = (kn::tag_range_model(xp, a, bias, 0.02).range_m -
                         kn::tag_range_model(xm, a, bias, 0.02).range_m) /
                        (2 * eps);
      EXPECT_NEAR(h(i), fd, 1e-8) << "state " << i;
    }
    const double fdb = (kn::tag_range_model(x, a, bias + eps, 0.02).range_m -
                        kn::tag_range_model(x, a, bias - eps, 0.02).range_m) /
                       (2 * eps);
    EXPECT_NEAR(fdb, 1.0, 1e-8);  // the filter's H at the bias state
  }
  kn::TagInsNominal<double> at;
  at.p_nav_m = a;
  EXPECT_FALSE(kn::tag_range_model(at, a, 0.0, 0.02).valid);
}

namespace {

// A simulated walk: 3 s still, then a loop of radius 1.5 m at up to 0.8 m/s around the walk1
// anchors' middle; the sensor turned yaw0 from the walking direction plus a sway.
struct Truth {
  double yaw0 = 0;
  V3 p(double t) const {
    const double th = phase(t);
    return V3(2.8 + 1.5 * std::cos(th), 0.2 + 1.5 * std::sin(th),
              1.0 + 0.03 * std::sin(2 * kPi * 1.8 * t) * ramp(t));
  }
  double ramp(double t) const {
    const double s = std::clamp((t - 3.0) / 2.0, 0.0, 1.0);
    return s * s * (3 - 2 * s);
  }
  double phase(double t) const {  // integral of 0.53 rad/s * ramp, by a fine sum
    double th = 0;
    const double h = 0.001;
    for (double u = 0; u < t; u += h) th += 0.53 * ramp(u + h / 2) * h;
    return th;
  }
  Q q(double t) const {
    const double th = phase(t);
    const double yaw = th + yaw0 + 0.15 * std::sin(2 * kPi * 0.9 * t) * ramp(t);
    const Q qz = kn::quat_exp(V3(0, 0, yaw));
    const Q qy = kn::quat_exp(V3(0, 0.1 * std::sin(2 * kPi * 0.7 * t) * ramp(t) + 0.05, 0));
    const Q qx = kn::quat_exp(V3(0.08 * std::sin(2 * kPi * 1.1 * t + 1) * ramp(t) - 0.03, 0, 0));
    return kn::quat_mul(qz, kn::quat_mul(qy, qx));
  }
};

struct SimResult {
  double heading_err_end_deg = 0;
  double pos_rmse_after_m = 0;
  int selected = -1;
  int gravity_sign = 0;
};

// gravity_z: gravity along -z (-1, a z-up anchor frame) or +z (+1, a mirror-image anchor frame).
SimResult simulate(double yaw0, unsigned seed, int gravity_sign = 0, double gravity_z = -1) {
  Truth tr;
  tr.yaw0 = yaw0;
  std::mt19937 rng(seed);
  std::normal_distribution<double> n01(0, 1);
  const V3 anchors[5] = {V3(0, 0, 0), V3(2.61, 2.67, 0), V3(5.52, 0.05, 1.86),
                         V3(3.12, -2.59, 1.85), V3(5.5, 0, 0)};
  const double bias[5] = {-0.01, -0.1, 0.12, -0.18, 0.0};
  kn::UwbAnchor<double> an[5];
  for (int i = 0; i < 5; ++i) an[i].p_nav_m = anchors[i];
  kn::TagInsParams<double> prm;
  prm.gravity_sign = gravity_sign;
  kn::TagIns<double> ins(prm);
  EXPECT_TRUE(ins.set_anchors(an, 5));
  const V3 bg(0.006, -0.004, 0.005), ba(0.05, -0.08, 0.1);
  const double t_end = 40.0;
  double t = 0, t_prev = 0, next_burst = 0.03;
  SimResult res;
  double sse = 0;
  int n = 0;
  // Finite-difference truths.
  auto acc_nav = [&](double u) {
    const double h = 1e-3;
    return V3((tr.p(u + h) - 2 * tr.p(u) + tr.p(u - h)) / (h * h));
  };
  auto rate_body = [&](double u) {
    const double h = 1e-4;
    return V3(kn::quat_log(kn::quat_mul(kn::quat_conj(tr.q(u - h)), tr.q(u + h))) / (2 * h));
  };
  while (t < t_end) {
    t += 0.0122 + 0.0003 * n01(rng);
    while (next_burst < t) {  // a burst of 5 ranges at one time stamp
      const V3 p = tr.p(next_burst);
      for (int k = 0; k < 5; ++k) {
        double r = (p - anchors[k]).norm() + bias[k] + 0.08 * n01(rng);
        if ((rng() % 200) == 0) r += 3.0;  // meters off
        ins.range(next_burst - t_prev, k, r);
        t_prev = next_burst;
      }
      next_burst += 1.0 / 16.0;
    }
    const Q q = tr.q(t);
    const V3 f = kn::quat_rotate(kn::quat_conj(q), V3(acc_nav(t) - V3(0, 0, 9.81 * gravity_z)));
    const V3 gyr = rate_body(t) + bg + V3(n01(rng), n01(rng), n01(rng)) * 2.6e-4 * std::sqrt(82.0);
    const V3 acc = f + ba + V3(n01(rng), n01(rng), n01(rng)) * 2.3e-3 * std::sqrt(82.0);
    ins.imu(t - t_prev, gyr, acc);
    t_prev = t;
    if (ins.initialised() && t > 25.0) {
      sse += (ins.best().nominal().p_nav_m - tr.p(t)).squaredNorm();
      ++n;
    }
  }
  res.heading_err_end_deg = heading_error_rad(ins.best().nominal().q_nav_body, tr.q(t)) * 180 / kPi;
  res.pos_rmse_after_m = n > 0 ? std::sqrt(sse / n) : 1e9;
  res.selected = ins.selected();
  res.gravity_sign = ins.best().gravity_sign();
  return res;
}

}  // namespace

TEST(TagIns, HeadingConvergesFrom180DegreesOff) {
  // Hypothesis 0 (the tilt-only start) is yaw0 off the truth: 180 deg, and 200 deg (between two
  // hypotheses of the bank, 20 and 40 deg from the nearest), and 75 deg. The bank also holds the
  // mirror-image gravity (+z); the ranges must reject it.
  for (double yaw0_deg : {180.0, 200.0, 75.0}) {
    const SimResult r = simulate(yaw0_deg * kPi / 180, 7);
    EXPECT_GE(r.selected, 0) << yaw0_deg;
    EXPECT_EQ(r.gravity_sign, 1) << yaw0_deg;
    EXPECT_LT(r.heading_err_end_deg, 5.0) << yaw0_deg;
    EXPECT_LT(r.pos_rmse_after_m, 0.08) << yaw0_deg;
    std::printf(
        "yaw0 %.0f deg: hypothesis %d, heading error at 40 s %.2f deg, position RMSE "
        "after 25 s %.3f m\n",
        yaw0_deg, r.selected, r.heading_err_end_deg, r.pos_rmse_after_m);
  }
}

TEST(TagIns, MirrorImageAnchorFrameIsFound) {
  // The same walk in an anchor frame whose z points down (gravity along +z): the bank keeps a
  // hypothesis with gravity along +z and tracks as well.
  const SimResult r = simulate(180.0 * kPi / 180, 7, 0, +1);
  EXPECT_GE(r.selected, 0);
  EXPECT_EQ(r.gravity_sign, -1);
  EXPECT_LT(r.pos_rmse_after_m, 0.08);
  std::printf("mirror frame: hypothesis %d, position RMSE after 25 s %.3f m\n", r.selected,
              r.pos_rmse_after_m);
}

TEST(TagIns, SingleFilterConvergesFromLargeYawError) {
  // The EKF alone, started 25 deg off in yaw with a 30 deg sigma, finds the heading from the walk.
  Truth tr;
  const V3 anchors[5] = {V3(0, 0, 0), V3(2.61, 2.67, 0), V3(5.52, 0.05, 1.86),
                         V3(3.12, -2.59, 1.85), V3(5.5, 0, 0)};
  kn::UwbAnchor<double> an[5];
  for (int i = 0; i < 5; ++i) an[i].p_nav_m = anchors[i];
  kn::TagInsEkf<double> ekf;
  ekf.configure(kn::TagInsParams<double>{}, an, 5);
  ekf.start(tr.p(0), kn::quat_mul(kn::quat_exp(V3(0, 0, 25 * kPi / 180)), tr.q(0)), 30 * kPi / 180);
  std::mt19937 rng(3);
  std::normal_distribution<double> n01(0, 1);
  double t = 0, next = 0.03;
  auto acc_nav = [&](double u) {
    const double h = 1e-3;
    return V3((tr.p(u + h) - 2 * tr.p(u) + tr.p(u - h)) / (h * h));
  };
  auto rate_body = [&](double u) {
    const double h = 1e-4;
    return V3(kn::quat_log(kn::quat_mul(kn::quat_conj(tr.q(u - h)), tr.q(u + h))) / (2 * h));
  };
  double t_prev = 0;
  while (t < 30) {
    t += 0.0122;
    const Q q = tr.q(t_prev);
    ekf.set_imu(rate_body(t_prev),
                kn::quat_rotate(kn::quat_conj(q), V3(acc_nav(t_prev) + V3(0, 0, 9.81))));
    while (next < t) {
      ekf.propagate(next - t_prev);
      t_prev = next;
      for (int k = 0; k < 5; ++k)
        ekf.update_range(k, (tr.p(next) - anchors[k]).norm() + 0.05 * n01(rng));
      next += 1.0 / 16.0;
    }
    ekf.propagate(t - t_prev);
    t_prev = t;
  }
  EXPECT_LT(heading_error_rad(ekf.nominal().q_nav_body, tr.q(t)) * 180 / kPi, 3.0);
}
