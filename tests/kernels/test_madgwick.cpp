// The paper's Madgwick filter (eq. 7-21): integration accuracy, Jacobians, convergence, fallbacks.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "bracelet/kernels/fixed.hpp"
#include "bracelet/kernels/madgwick.hpp"

namespace {

using namespace bracelet::kernels;
using Q = Quat<double>;
using V = Vec3<double>;

Q axis_angle(const V& axis, double angle) {
  const V u = axis.normalized();
  return Q(std::cos(angle / 2), std::sin(angle / 2) * u(0), std::sin(angle / 2) * u(1),
           std::sin(angle / 2) * u(2));
}

double angle_between(const Q& a, const Q& b) {
  const double w = std::abs(quat_mul<double>(a, quat_conj<double>(b))(0));
  return 2.0 * std::acos(std::min(1.0, w));
}

// Closed form for a constant body rate: q(t) = q0 (x) exp([0, w t / 2]).
Q closed_form(const Q& q0, const V& w, double t) {
  return quat_mul<double>(q0, axis_angle(w, w.norm() * t));
}

double integration_error(Integration kind, const V& w, double dt, double t_end) {
  Q q = quat_normalized<double>(Q(0.8, 0.1, -0.3, 0.5));
  const Q q0 = q;
  const int n = static_cast<int>(std::lround(t_end / dt));
  for (int i = 0; i < n; ++i) {
    q = kind == Integration::kEuler ? euler_step<double>(q, w, dt)
                                    : rk4_step<double>(q, w, w, w, dt);
  }
  // Unnormalised on purpose: the test measures the integrator itself.
  return (q - closed_form(q0, w, t_end)).norm();
}

TEST(MadgwickIntegration, Rk4MatchesClosedFormForConstantRate) {
  const V w(0.4, -1.1, 2.3);
  EXPECT_LT(integration_error(Integration::kRk4, w, 0.01, 2.0), 1e-8);
}

TEST(MadgwickIntegration, ErrorOrderRk4FourthEulerFirst) {
  const V w(0.4, -1.1, 2.3);
  const double e_rk4_h = integration_error(Integration::kRk4, w, 0.02, 2.0);
  const double e_rk4_h2 = integration_error(Integration::kRk4, w, 0.01, 2.0);
  const double e_eul_h = integration_error(Integration::kEuler, w, 0.02, 2.0);
  const double e_eul_h2 = integration_error(Integration::kEuler, w, 0.01, 2.0);
  const double order_rk4 = std::log2(e_rk4_h / e_rk4_h2);
  const double order_eul = std::log2(e_eul_h / e_eul_h2);
  EXPECT_NEAR(order_rk4, 4.0, 0.3);
  EXPECT_NEAR(order_eul, 1.0, 0.3);
  EXPECT_LT(e_rk4_h, 1e-3 * e_eul_h);
}

TEST(MadgwickIntegration, Rk4UsesMidpointRate) {
  // A linearly varying rate: the mid-point rate makes RK4 exact to high order, while using w(t) for
  // all stages (no interpolation) does not.
  const V w0(0.0, 0.0, 0.0), w1(0.0, 0.0, 2.0);
  const double dt = 0.05;
  const Q q0 = quat_identity<double>();
  const Q q_mid = rk4_step<double>(q0, w0, 0.5 * (w0 + w1), w1, dt);
  const Q q_end = rk4_step<double>(q0, w1, w1, w1, dt);
  // Exact: rotation about z by the integral of the rate, 0.5 * 2.0 * dt.
  const Q truth = axis_angle(V(0, 0, 1), 0.5 * 2.0 * dt);
  EXPECT_LT((q_mid - truth).norm(), 1e-7);
  EXPECT_GT((q_end - truth).norm(), 1e-2);
}

template <typename F>
Eigen::Matrix<double, 3, 4> numeric_jacobian(F f, const Q& q) {
  Eigen::Matrix<double, 3, 4> j;
  const double h = 1e-6;
  for (int k = 0; k < 4; ++k) {
    Q qp = q, qm = q;
    qp(k) += h;
    qm(k) -= h;
    j.col(k) = (f(qp) - f(qm)) / (2 * h);
  }
  return j;
}

std::vector<Q> jacobian_points() {
  std::vector<Q> pts = {quat_identity<double>(), quat_normalized<double>(Q(1.0, 1e-8, -1e-8, 1e-8)),
                        Q(0, 1, 0, 0), Q(0, 0, 0, 1)};
  std::mt19937 rng(3);
  std::normal_distribution<double> n;
  for (int k = 0; k < 20; ++k)
    pts.push_back(quat_normalized<double>(Q(n(rng), n(rng), n(rng), n(rng))));
  return pts;
}

TEST(MadgwickJacobians, GravityJacobianMatchesFiniteDifferences) {  // eq. 12
  const V a = V(0.1, -0.3, 0.95).normalized();
  for (const Q& q : jacobian_points()) {
    const auto jn =
        numeric_jacobian([&](const Q& x) { return gravity_objective<double>(x, a); }, q);
    EXPECT_LT((gravity_jacobian<double>(q) - jn).norm(), 1e-8) << q.transpose();
  }
}

TEST(MadgwickJacobians, MagneticJacobianMatchesFiniteDifferences) {  // eq. 13
  const V m = V(0.2, 0.4, -0.9).normalized();
  const double by = 0.43, bz = -0.9;
  for (const Q& q : jacobian_points()) {
    const auto jn =
        numeric_jacobian([&](const Q& x) { return objective_yz<double>(x, by, bz, m); }, q);
    EXPECT_LT((objective_yz_jacobian<double>(q, by, bz) - jn).norm(), 1e-8) << q.transpose();
  }
}

TEST(MadgwickObjective, IsReferenceInBodyMinusMeasurement) {  // eq. 11: q* (x) d (x) q - s
  std::mt19937 rng(4);
  std::normal_distribution<double> n;
  for (int k = 0; k < 20; ++k) {
    const Q q = quat_normalized<double>(Q(n(rng), n(rng), n(rng), n(rng)));
    const V s(0.1, 0.2, 0.3);
    const V d(0.0, 0.4, -0.8);
    const V expect = quat_to_rotmat<double>(q).transpose() * d - s;
    EXPECT_LT((objective_yz<double>(q, d(1), d(2), s) - expect).norm(), 1e-12);
    EXPECT_LT(
        (gravity_objective<double>(q, s) - (quat_to_rotmat<double>(q).transpose() * V(0, 0, 1) - s))
            .norm(),
        1e-12);
  }
}

TEST(MadgwickDistortion, ReferenceLiesInTheYZPlane) {  // eq. 14-15
  const Q q = axis_angle(V(0.3, 0.2, 1.0), 1.1);
  const V field(5.0, 19.0, -42.0);  // with an east component: compensation moves it to y
  const V m = quat_to_rotmat<double>(q).transpose() * field;
  double by = 0, bz = 0;
  ASSERT_TRUE(magnetic_reference<double>(q, m, by, bz));
  EXPECT_NEAR(by, std::hypot(5.0, 19.0), 1e-12);
  EXPECT_NEAR(bz, -42.0, 1e-12);
}

// Static input from a known orientation.
struct Static {
  Q q_true;
  V acc, mag;
};
Static static_input(const Q& q_true) {
  const Mat3<double> c = quat_to_rotmat<double>(q_true);
  return {q_true, c.transpose() * V(0, 0, 9.81), c.transpose() * V(0, 20.0, -45.0)};
}

class MadgwickConverges : public ::testing::TestWithParam<Integration> {};

TEST_P(MadgwickConverges, FromAWrongInitialOrientationToTiltAndHeading) {
  const Static s =
      static_input(quat_mul<double>(axis_angle(V(0, 0, 1), 1.0), axis_angle(V(1, 0, 0), 0.4)));
  MadgwickParams<double> p;
  p.integration = GetParam();
  p.beta_rad_s = 0.5;
  p.sample_period_s = 0.01;
  Madgwick<double> f(p);
  f.reset(axis_angle(V(0.2, 1.0, 0.1), 1.5));  // 86 deg off
  const double before = angle_between(f.state().q_nav_body, s.q_true);
  for (int i = 0; i < 3000; ++i) f.update(V::Zero(), s.acc, s.mag);
  EXPECT_GT(before, 1.0);
  // The normalised gradient step leaves a limit cycle of about beta * dt.
  EXPECT_LT(angle_between(f.state().q_nav_body, s.q_true), 2 * p.beta_rad_s * p.sample_period_s);
}

TEST_P(MadgwickConverges, StartedRightStaysRightUnderRotation) {
  // Rotation at a constant rate with consistent acc/mag: the filter tracks it. The paper evaluates
  // the gradient at q(t-1) against the samples of time t, so the correction pulls the estimate one
  // sample ahead: the error settles near |w| dt, bounded by |w| dt + 2 beta dt, and does not grow.
  MadgwickParams<double> p;
  p.integration = GetParam();
  p.beta_rad_s = 0.05;
  Madgwick<double> f(p);
  const V w(0.3, -0.5, 0.8);
  const Q q0 = axis_angle(V(1, 1, 0), 0.3);
  f.reset(q0);
  double worst = 0, last = 0;
  for (int i = 1; i <= 1000; ++i) {
    const Static s = static_input(closed_form(q0, w, i * p.sample_period_s));
    f.update(w, s.acc, s.mag);
    last = angle_between(f.state().q_nav_body, s.q_true);
    worst = std::max(worst, last);
  }
  const double dt = p.sample_period_s;
  EXPECT_LT(worst, w.norm() * dt + 2 * p.beta_rad_s * dt);
  EXPECT_GT(last, 0.5 * w.norm() * dt);  // the one-sample lead is there (paper's formulation)
}

INSTANTIATE_TEST_SUITE_P(Both, MadgwickConverges,
                         ::testing::Values(Integration::kEuler, Integration::kRk4));

TEST(MadgwickFallbacks, ZeroNormSamplesSkipTheirCorrectionOnly) {
  Madgwick<double> f;
  const Static s = static_input(axis_angle(V(0, 0, 1), 0.5));
  f.reset(s.q_true);
  std::uint8_t flags = f.update(V::Zero(), V::Zero(), s.mag);
  EXPECT_TRUE(flags & kMadgwickAccSkipped);
  EXPECT_TRUE(flags & kMadgwickMagUsed);
  flags = f.update(V::Zero(), s.acc, V::Zero());
  EXPECT_TRUE(flags & kMadgwickAccUsed);
  EXPECT_TRUE(flags & kMadgwickMagSkipped);
  flags = f.update(V::Zero(), V::Zero(), V::Zero());
  EXPECT_TRUE((flags & kMadgwickAccSkipped) && (flags & kMadgwickMagSkipped));
  EXPECT_TRUE(f.state().q_nav_body.allFinite());
  EXPECT_NEAR(f.state().q_nav_body.norm(), 1.0, 1e-12);
}

TEST(MadgwickFallbacks, NonFiniteSamplesNeverReachTheState) {
  Madgwick<double> f;
  const Static s = static_input(axis_angle(V(0, 1, 0), 0.2));
  f.reset(s.q_true);
  const double nan = std::nan("");
  std::uint8_t flags = f.update(V(nan, 0, 0), V(0, nan, 9.8), V(nan, nan, nan));
  EXPECT_TRUE(flags & kMadgwickGyrSkipped);
  EXPECT_TRUE(flags & kMadgwickAccSkipped);
  EXPECT_TRUE(flags & kMadgwickMagSkipped);
  EXPECT_TRUE(f.state().q_nav_body.allFinite());
  EXPECT_LT(angle_between(f.state().q_nav_body, s.q_true), 1e-12);
}

TEST(MadgwickFallbacks, GradientZeroAtTheExactSolution) {
  MadgwickParams<double> p;
  p.use_magnetometer = false;
  Madgwick<double> f(p);
  f.reset(quat_identity<double>());
  const std::uint8_t flags = f.update(V::Zero(), V(0, 0, 9.81), V::Zero());
  EXPECT_TRUE(flags & kMadgwickGradientZero);
  EXPECT_EQ(f.state().q_nav_body, quat_identity<double>());
}

TEST(Madgwick6D, IgnoresTheMagnetometer) {
  MadgwickParams<double> p;
  p.use_magnetometer = false;
  p.beta_rad_s = 0.5;
  Madgwick<double> f(p);
  const Q start = axis_angle(V(0, 0, 1), 0.7);  // heading 0.7 rad, level
  f.reset(start);
  for (int i = 0; i < 2000; ++i) {
    const std::uint8_t flags = f.update(V::Zero(), V(0, 0, 9.81), V(40.0, 0.0, 0.0));
    EXPECT_FALSE(flags & (kMadgwickMagUsed | kMadgwickMagSkipped));
  }
  EXPECT_LT(angle_between(f.state().q_nav_body, start), 1e-12);
}

TEST(MadgwickScalars, FloatAndFixedErrorsMatchDouble) {
  // A rotation with a varying rate and noisy acc/mag (seeded): the RMSE against the truth of the
  // float and fixed-point filters stays within a small margin of the double filter's (the figure
  // the BROAD evaluation compares). Sample-by-sample the three differ by up to ~beta dt: near the
  // optimum the direction of the normalised gradient is decided by rounding.
  using X = bracelet::fx::fixed_t;
  Madgwick<double> fd;
  Madgwick<float> ff;
  Madgwick<X> fx;
  Q q_true = axis_angle(V(0.2, -0.4, 1.0), 0.9);
  fd.reset(q_true);
  ff.reset(q_true.cast<float>());
  fx.reset(Quat<X>(X(q_true(0)), X(q_true(1)), X(q_true(2)), X(q_true(3))));
  std::mt19937 rng(11);
  std::normal_distribution<double> n01;
  auto noisy = [&](const V& v, double sigma) {
    return V(v + sigma * V(n01(rng), n01(rng), n01(rng)));
  };
  auto to_x = [](const V& v) { return Vec3<X>(X(v(0)), X(v(1)), X(v(2))); };
  double sd = 0, sf = 0, sx = 0;
  const int n = 6000;
  for (int i = 1; i <= n; ++i) {
    const double t = i * 0.01;
    const V w(0.8 * std::sin(0.7 * t), 0.5 * std::cos(1.3 * t), 1.1 * std::sin(0.4 * t + 1));
    q_true = quat_normalized<double>(rk4_step<double>(q_true, w, w, w, 0.01));
    const Static s = static_input(q_true);
    const V g = noisy(w, 0.002), a = noisy(s.acc, 0.03), m = noisy(s.mag, 0.3);
    fd.update(g, a, m);
    ff.update(g.cast<float>(), a.cast<float>(), m.cast<float>());
    fx.update(to_x(g), to_x(a), to_x(m));
    const Quat<X>& qx = fx.state().q_nav_body;
    const double ed = angle_between(fd.state().q_nav_body, q_true);
    const double ef = angle_between(ff.state().q_nav_body.cast<double>(), q_true);
    const double ex =
        angle_between(Q(double(qx(0)), double(qx(1)), double(qx(2)), double(qx(3))), q_true);
    sd += ed * ed;
    sf += ef * ef;
    sx += ex * ex;
  }
  const double k = 180 / M_PI;
  const double rd = k * std::sqrt(sd / n), rf = k * std::sqrt(sf / n), rx = k * std::sqrt(sx / n);
  EXPECT_LT(rd, 1.5);  // the filter works at all on this input
  EXPECT_NEAR(rf, rd, 0.01);
  EXPECT_NEAR(rx, rd, 0.05);
}

}  // namespace
