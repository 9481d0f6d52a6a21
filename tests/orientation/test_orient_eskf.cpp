// The project's own orientation filter (orient_eskf.hpp): measurement and propagation Jacobians
// against finite differences, each mechanism on synthetic input with a known truth (bias step,
// magnet approach, rest, new field), fallbacks, and float / fixed point against double on a piece
// of a real BROAD trial.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "bracelet/kernels/fixed.hpp"
#include "bracelet/kernels/orient_eskf.hpp"
#include "io/imu_recording.hpp"

namespace {

using namespace bracelet::kernels;
using Q = Quat<double>;
using V = Vec3<double>;
constexpr double kPi = 3.141592653589793;
constexpr double kDeg = kPi / 180.0;

Q exp_q(const V& rot_rad) {
  const double a = rot_rad.norm();
  if (a < 1e-15) return Q(1, 0.5 * rot_rad(0), 0.5 * rot_rad(1), 0.5 * rot_rad(2)).normalized();
  const V u = rot_rad / a;
  return Q(std::cos(a / 2), std::sin(a / 2) * u(0), std::sin(a / 2) * u(1), std::sin(a / 2) * u(2));
}

V log_q(const Q& q_in) {
  const Q q = q_in(0) < 0 ? Q(-q_in) : q_in;
  const V v(q(1), q(2), q(3));
  const double n = v.norm();
  if (n < 1e-15) return 2.0 * v;
  return 2.0 * std::atan2(n, q(0)) * v / n;
}

double angle_between(const Q& a, const Q& b) {
  const double w = std::abs(quat_mul<double>(a, quat_conj<double>(b))(0));
  return 2.0 * std::acos(std::min(1.0, w));
}

// Heading difference (about nav z) between two orientations [rad].
double heading_error(const Q& est, const Q& ref) {
  const Q e = quat_mul<double>(est, quat_conj<double>(ref));
  return 2.0 * std::atan2(std::abs(e(3)), std::abs(e(0)));
}

Q random_quat(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Q(n(rng), n(rng), n(rng), n(rng)).normalized();
}

const V kFieldNav(0.0, 20.0, -44.0);  // uT: north and down (ENU), dip ~65.6 deg
const double kG = 9.81;

// ---- Jacobians against finite differences ----------------------------------------------------

// z_tilt as a function of the nav attitude error d_theta: truth q = Exp(d_theta) (x) q_est, the
// accelerometer sees C(q)^T e_z (no linear acceleration), the filter rotates it with C(q_est).
Eigen::Vector2d tilt_of(const Q& q_est, const V& d_theta) {
  const Q q = quat_mul<double>(exp_q(d_theta), q_est);
  const V a_body = quat_to_rotmat<double>(q).transpose() * V(0, 0, kG);
  const V up = (quat_to_rotmat<double>(q_est) * a_body).normalized();
  return tilt_measurement<double>(up);
}

double heading_of(const Q& q_est, const V& d_theta) {
  const Q q = quat_mul<double>(exp_q(d_theta), q_est);
  const V m_body = quat_to_rotmat<double>(q).transpose() * kFieldNav;
  return heading_measurement<double>(V(quat_to_rotmat<double>(q_est) * m_body));
}

TEST(OrientEskfJacobian, TiltMatchesFiniteDifferences) {
  std::mt19937 rng(7);
  const double eps = 1e-6;
  for (int trial = 0; trial < 20; ++trial) {
    const Q q_est = trial == 0 ? quat_identity<double>() : random_quat(rng);
    // At the linearisation point and 1e-8 away from it.
    for (double off : {0.0, 1e-8}) {
      const V base(off, -off, off);
      Eigen::Matrix<double, 2, 3> fd;
      for (int j = 0; j < 3; ++j) {
        V dp = base, dm = base;
        dp(j) += eps;
        dm(j) -= eps;
        fd.col(j) = (tilt_of(q_est, dp) - tilt_of(q_est, dm)) / (2 * eps);
      }
      EXPECT_LT((fd - tilt_measurement_jacobian<double>()).cwiseAbs().maxCoeff(), 1e-6)
          << "trial " << trial << "\n"
          << fd;
    }
  }
}

TEST(OrientEskfJacobian, HeadingMatchesFiniteDifferences) {
  std::mt19937 rng(11);
  const double eps = 1e-6;
  for (int trial = 0; trial < 20; ++trial) {
    const Q q_est = trial == 0 ? quat_identity<double>() : random_quat(rng);
    for (double off : {0.0, 1e-8}) {
      const V base(off, off, -off);
      Eigen::Matrix<double, 1, 3> fd;
      for (int j = 0; j < 3; ++j) {
        V dp = base, dm = base;
        dp(j) += eps;
        dm(j) -= eps;
        fd(j) = (heading_of(q_est, dp) - heading_of(q_est, dm)) / (2 * eps);
      }
      const Eigen::Matrix<double, 1, 3> h = heading_measurement_jacobian<double>(kFieldNav);
      EXPECT_LT((fd - h).cwiseAbs().maxCoeff(), 1e-5) << "trial " << trial << "\n" << fd;
      // The filter keeps only the e_z part: the heading partial is exactly 1.
      EXPECT_NEAR(fd(2), 1.0, 1e-5);
    }
  }
}

TEST(OrientEskfJacobian, PropagationBiasBlockMatchesFiniteDifferences) {
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  const double dt = 0.01, eps = 1e-6;
  for (int trial = 0; trial < 20; ++trial) {
    const Q q = trial == 0 ? quat_identity<double>() : random_quat(rng);
    const V w = trial == 0 ? V::Zero() : V(n(rng), n(rng), n(rng));
    const Q q_est = quat_mul<double>(q, quat_delta_from_rate<double>(w, dt));
    Mat3<double> fd;
    for (int j = 0; j < 3; ++j) {
      V db = V::Zero();
      db(j) = eps;
      // True bias = estimate + d_b, so the true rate is w - d_b.
      const Q qp = quat_mul<double>(q, quat_delta_from_rate<double>(V(w - db), dt));
      const Q qm = quat_mul<double>(q, quat_delta_from_rate<double>(V(w + db), dt));
      fd.col(j) = (log_q(quat_mul<double>(qp, quat_conj<double>(q_est))) -
                   log_q(quat_mul<double>(qm, quat_conj<double>(q_est)))) /
                  (2 * eps);
    }
    const Mat3<double> f = attitude_bias_jacobian<double>(q_est, dt);
    // Exact to first order in |w| dt (the rotation during the step).
    EXPECT_LT((fd - f).cwiseAbs().maxCoeff(), dt * (1e-6 + 0.6 * w.norm() * dt)) << fd;
  }
}

TEST(OrientEskfJacobian, PropagationScaleBlockMatchesFiniteDifferences) {
  std::mt19937 rng(4);
  std::normal_distribution<double> n(0.0, 1.0);
  const double dt = 0.01, eps = 1e-6;
  for (int trial = 0; trial < 20; ++trial) {
    const Q q = trial == 0 ? quat_identity<double>() : random_quat(rng);
    // trial 1: 1e-8 from a zero rate (the Jacobian's columns vanish with w).
    const V w = trial == 0   ? V(1.0, 0.0, 0.0)
                : trial == 1 ? V(1e-8, -1e-8, 1e-8)
                             : V(V(n(rng), n(rng), n(rng)) * 3.0);
    const Q q_est = quat_mul<double>(q, quat_delta_from_rate<double>(w, dt));
    Mat3<double> fd;
    for (int j = 0; j < 3; ++j) {
      // True scale = estimate + d_s: the true rate is (1 + d_s) w per axis.
      V wp = w, wm = w;
      wp(j) *= 1.0 + eps;
      wm(j) *= 1.0 - eps;
      const Q qp = quat_mul<double>(q, quat_delta_from_rate<double>(wp, dt));
      const Q qm = quat_mul<double>(q, quat_delta_from_rate<double>(wm, dt));
      fd.col(j) = (log_q(quat_mul<double>(qp, quat_conj<double>(q_est))) -
                   log_q(quat_mul<double>(qm, quat_conj<double>(q_est)))) /
                  (2 * eps);
    }
    const Mat3<double> f = attitude_scale_jacobian<double>(q_est, w, dt);
    // Exact to first order in |w| dt, like the bias block (columns scale with |w|); 2e-10 is the
    // rounding floor of the central difference (1e-16 / eps).
    EXPECT_LT((fd - f).cwiseAbs().maxCoeff(), dt * w.norm() * (1e-6 + 0.6 * w.norm() * dt) + 2e-10)
        << fd << "\n"
        << f;
  }
}

TEST(OrientEskfHelpers, Atan2SeriesAndDeltaQuaternion) {
  for (int i = -180; i <= 180; i += 7) {
    const double a = i * kDeg;
    EXPECT_NEAR(atan2_series<double>(std::sin(a) * 3.0, std::cos(a) * 3.0),
                std::atan2(std::sin(a), std::cos(a)), 1.2e-5)
        << i;
  }
  EXPECT_EQ(atan2_series<double>(0.0, 0.0), 0.0);
  const V w(3.0, -7.0, 20.0);
  const double dt = 0.0035;
  EXPECT_LT((quat_delta_from_rate<double>(w, dt) - exp_q(V(w * dt))).norm(), 1e-12);
}

// ---- Synthetic scenes --------------------------------------------------------------------------

struct Scene {
  double dt = 1.0 / 285.714;
  std::vector<V> gyr, acc, mag;
  std::vector<Q> truth;
};

// Integrates a body-rate profile (piecewise constant over a sample), adding a gyro bias and an
// optional nav-frame field disturbance; no noise unless asked for.
template <typename RateFn, typename BiasFn, typename DistFn>
Scene make_scene(double seconds, const Q& q0, RateFn rate, BiasFn bias, DistFn field_dist,
                 double noise = 0.0, unsigned seed = 1) {
  Scene s;
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  const int steps = static_cast<int>(seconds / s.dt);
  Q q = q0;
  for (int i = 0; i < steps; ++i) {
    const double t = i * s.dt;
    const V w = rate(t);
    q = quat_mul<double>(q, exp_q(V(w * s.dt)));
    const Mat3<double> c = quat_to_rotmat<double>(q);
    s.truth.push_back(q);
    s.gyr.push_back(w + bias(t) + noise * 0.003 * V(n(rng), n(rng), n(rng)));
    s.acc.push_back(c.transpose() * V(0, 0, kG) + noise * 0.05 * V(n(rng), n(rng), n(rng)));
    s.mag.push_back(c.transpose() * (kFieldNav + field_dist(t)) +
                    noise * 0.3 * V(n(rng), n(rng), n(rng)));
  }
  return s;
}

OrientEskfParams<double> synth_params(const Scene& s) {
  OrientEskfParams<double> p;
  p.sample_period_s = s.dt;
  p.gyr_delay_s = 0.0;  // the synthetic rates are exact, piecewise constant
  return p;
}

struct RunStats {
  std::vector<std::uint16_t> flags;
  std::vector<Q> est;
  std::vector<V> bias;
};

RunStats run(OrientEskf<double>& f, const Scene& s) {
  RunStats r;
  f.reset(s.truth.front());
  for (std::size_t i = 0; i < s.gyr.size(); ++i) {
    r.flags.push_back(f.update(s.gyr[i], s.acc[i], s.mag[i]));
    r.est.push_back(f.state().q_nav_body);
    r.bias.push_back(f.gyr_bias_rad_s());
  }
  return r;
}

const auto kNoDist = [](double) { return V::Zero(); };
const auto kNoBias = [](double) { return V::Zero(); };

TEST(OrientEskfMechanism, GyroBiasStepIsEstimatedAtRest) {
  const V b1(0.010, -0.006, 0.008);  // rad/s, ~0.6 deg/s
  const Scene s = make_scene(
      40.0, quat_normalized<double>(Q(0.9, 0.2, -0.3, 0.1)), [](double) { return V::Zero(); },
      [&](double t) { return t < 5.0 ? V::Zero() : b1; }, kNoDist, 1.0);
  OrientEskf<double> f(synth_params(s));
  const RunStats r = run(f, s);
  const std::size_t i4 = static_cast<std::size_t>(4.9 / s.dt);
  EXPECT_LT(r.bias[i4].norm(), 1e-3) << r.bias[i4].transpose();
  EXPECT_LT((r.bias.back() - b1).norm(), 5e-4) << r.bias.back().transpose();
  // The orientation stays put (the step is absorbed by the bias, not by a drift).
  EXPECT_LT(angle_between(r.est.back(), s.truth.back()), 0.5 * kDeg);
}

TEST(OrientEskfMechanism, GyroBiasIsLearntWhileMovingThroughTheCrossCovariance) {
  // No rest at all: the bias is observable through tilt and heading as the body turns.
  const V b1(0.008, -0.008, 0.006);
  auto rate = [](double t) {
    return V(0.6 * std::sin(0.9 * t), 0.5 * std::cos(0.7 * t), 0.4 * std::sin(0.5 * t + 1.0));
  };
  const Scene s = make_scene(
      120.0, quat_identity<double>(), rate, [&](double) { return b1; }, kNoDist, 1.0);
  OrientEskfParams<double> p = synth_params(s);
  OrientEskf<double> f(p);
  const RunStats r = run(f, s);
  for (std::uint16_t fl : r.flags) ASSERT_FALSE(fl & kEskfRest);
  EXPECT_LT((r.bias.back() - b1).norm(), 0.3 * b1.norm()) << r.bias.back().transpose();
}

// 6D, the body turns about all axes for 120 s; the gyro reads w / (1 + s) (a scale-factor error s
// per axis). Returns the tilt RMSE over 60-120 s [rad] and the final scale estimate [-].
double tilt_rms_with_scale_error(const V& s_true, bool estimate, V& s_est) {
  auto rate = [](double t) {
    return V(2.0 * std::sin(1.1 * t), 1.5 * std::cos(0.8 * t + 0.5), 2.5 * std::sin(0.6 * t + 1.0));
  };
  Scene s = make_scene(120.0, quat_identity<double>(), rate, kNoBias, kNoDist, 1.0, 7);
  for (V& g : s.gyr) g = g.cwiseQuotient(V(V::Ones() + s_true));
  OrientEskfParams<double> p = synth_params(s);
  p.use_magnetometer = false;
  if (!estimate) p.gyr_scale_p0 = 0.0;
  OrientEskf<double> f(p);
  const RunStats r = run(f, s);
  double s2 = 0.0;
  std::size_t n = 0;
  for (std::size_t i = static_cast<std::size_t>(60.0 / s.dt); i < s.truth.size(); ++i) {
    const Q e = quat_mul<double>(r.est[i], quat_conj<double>(s.truth[i]));
    const double incl = 2.0 * std::acos(std::min(1.0, std::hypot(e(0), e(3))));
    s2 += incl * incl;
    ++n;
  }
  s_est = f.state().gyr_scale_permille * 1e-3;
  return std::sqrt(s2 / static_cast<double>(n));
}

TEST(OrientEskfMechanism, GyroScaleErrorIsLearntWhileTurning) {
  V est, off_est;
  // A common error of +4 per mille: the tilt error is at least halved, the estimate is positive on
  // every axis and right on average.
  const V common(0.004, 0.004, 0.004);
  const double on = tilt_rms_with_scale_error(common, true, est);
  const double off = tilt_rms_with_scale_error(common, false, off_est);
  EXPECT_EQ(off_est, V::Zero());
  EXPECT_LT(on, 0.5 * off) << on / kDeg << " vs " << off / kDeg << " deg";
  for (int j = 0; j < 3; ++j) EXPECT_GT(est(j), 0.0) << est.transpose();
  EXPECT_NEAR(est.mean(), 0.004, 0.0015) << est.transpose();
  // Different errors per axis: each within 2 per mille, the tilt error at least halved.
  const V mixed(0.003, -0.002, 0.004);
  const double on_m = tilt_rms_with_scale_error(mixed, true, est);
  const double off_m = tilt_rms_with_scale_error(mixed, false, off_est);
  EXPECT_LT(on_m, 0.5 * off_m) << on_m / kDeg << " vs " << off_m / kDeg << " deg";
  EXPECT_LT((est - mixed).cwiseAbs().maxCoeff(), 0.002) << est.transpose();
  // No error: no scale is invented, and the tilt is not worse than without the estimation.
  const double on_0 = tilt_rms_with_scale_error(V::Zero(), true, est);
  const double off_0 = tilt_rms_with_scale_error(V::Zero(), false, off_est);
  EXPECT_LT(est.cwiseAbs().maxCoeff(), 0.001) << est.transpose();
  EXPECT_LT(on_0, 1.1 * off_0) << on_0 / kDeg << " vs " << off_0 / kDeg << " deg";
}

TEST(OrientEskfMechanism, GyroScaleEstimationIsOffIn9dByDefault) {
  auto rate = [](double t) { return V(2.0 * std::sin(1.1 * t), 1.5 * std::cos(0.8 * t), 0.0); };
  Scene s = make_scene(20.0, quat_identity<double>(), rate, kNoBias, kNoDist, 1.0);
  for (V& g : s.gyr) g *= 1.0 / 1.004;
  OrientEskfParams<double> p = synth_params(s);
  OrientEskf<double> f(p);
  run(f, s);
  EXPECT_EQ(f.state().gyr_scale_permille, V::Zero());
  p.gyr_scale_with_magnetometer = true;
  OrientEskf<double> g(p);
  run(g, s);
  EXPECT_GT(g.state().gyr_scale_permille.cwiseAbs().maxCoeff(), 0.5);
}

TEST(OrientEskfMechanism, RestIsDetectedAfterTheMinimumTimeAndNotInMotion) {
  auto rate = [](double t) { return t < 10.0 ? V::Zero() : V(0.0, 0.0, 0.8 * std::sin(2.0 * t)); };
  const Scene s = make_scene(20.0, quat_identity<double>(), rate, kNoBias, kNoDist, 1.0);
  OrientEskfParams<double> p = synth_params(s);
  OrientEskf<double> f(p);
  const RunStats r = run(f, s);
  const std::size_t before = static_cast<std::size_t>(0.9 * p.rest_min_s / s.dt);
  const std::size_t after = static_cast<std::size_t>(1.2 * p.rest_min_s / s.dt);
  for (std::size_t i = 0; i < before; ++i) ASSERT_FALSE(r.flags[i] & kEskfRest) << i;
  for (std::size_t i = after; i < static_cast<std::size_t>(9.9 / s.dt); ++i)
    ASSERT_TRUE(r.flags[i] & kEskfRest) << i;
  std::size_t moving_rest = 0;
  for (std::size_t i = static_cast<std::size_t>(10.5 / s.dt); i < r.flags.size(); ++i)
    moving_rest += (r.flags[i] & kEskfRest) ? 1u : 0u;
  EXPECT_EQ(moving_rest, 0u);
}

// A magnet approaches between 20 and 35 s: the field changes in norm and dip (nav frame).
V magnet(double t) {
  if (t < 20.0 || t > 35.0) return V::Zero();
  const double ramp = std::min(1.0, std::min(t - 20.0, 35.0 - t) / 2.0);
  return ramp * V(35.0, -10.0, 25.0);
}

double worst_heading_error(const Scene& s, const RunStats& r, double t0) {
  double worst = 0.0;
  for (std::size_t i = static_cast<std::size_t>(t0 / s.dt); i < s.truth.size(); ++i)
    worst = std::max(worst, heading_error(r.est[i], s.truth[i]));
  return worst;
}

TEST(OrientEskfMechanism, MagnetApproachIsRejectedAndHeadingKept) {
  auto rate = [](double t) {
    return V(0.2 * std::sin(0.5 * t), 0.1 * std::cos(0.3 * t), 0.3 * std::sin(0.2 * t));
  };
  const Scene s = make_scene(50.0, quat_identity<double>(), rate, kNoBias, magnet, 1.0);
  OrientEskf<double> f(synth_params(s));
  const RunStats r = run(f, s);
  std::size_t rejected = 0, used_in_disturbance = 0;
  for (std::size_t i = 0; i < r.flags.size(); ++i) {
    const double t = static_cast<double>(i) * s.dt;
    rejected += (r.flags[i] & kEskfMagRejected) ? 1u : 0u;
    if (t > 22.0 && t < 33.0 && (r.flags[i] & kEskfMagUsed)) ++used_in_disturbance;
  }
  EXPECT_GT(rejected, static_cast<std::size_t>(10.0 / s.dt));
  EXPECT_EQ(used_in_disturbance, 0u);
  EXPECT_LT(worst_heading_error(s, r, 5.0), 1.0 * kDeg);

  // The same scene without the disturbance detection: the heading is pulled away (so the check
  // above can fail).
  OrientEskfParams<double> p = synth_params(s);
  p.mag_norm_tol = 100.0;
  p.mag_dip_tol = 100.0;
  p.mag_gate_sigma = 1e3;
  OrientEskf<double> g(p);
  EXPECT_GT(worst_heading_error(s, run(g, s), 5.0), 5.0 * kDeg);
}

TEST(OrientEskfMechanism, SteadyNewFieldIsAdoptedAfterTheBoundedTime) {
  // From 10 s on the field is different for good (a new room): it must be used again after
  // mag_new_field_s, not rejected for ever.
  auto rate = [](double t) { return V(0.0, 0.0, 0.2 * std::sin(0.3 * t)); };
  const auto new_room = [](double t) { return t < 10.0 ? V::Zero() : V(0.0, 8.0, 12.0); };
  const Scene s = make_scene(45.0, quat_identity<double>(), rate, kNoBias, new_room, 1.0);
  OrientEskfParams<double> p = synth_params(s);
  OrientEskf<double> f(p);
  const RunStats r = run(f, s);
  bool adopted = false;
  std::size_t used_late = 0, used_early = 0;
  for (std::size_t i = 0; i < r.flags.size(); ++i) {
    const double t = static_cast<double>(i) * s.dt;
    if (r.flags[i] & kEskfMagNewField) {
      adopted = true;
      EXPECT_GT(t, 10.0 + p.mag_new_field_s - 1.0);
    }
    if (t > 11.0 && t < 10.0 + p.mag_new_field_s - 1.0 && (r.flags[i] & kEskfMagUsed)) ++used_early;
    if (t > 10.0 + p.mag_new_field_s + 2.0 && (r.flags[i] & kEskfMagUsed)) ++used_late;
  }
  EXPECT_TRUE(adopted);
  EXPECT_EQ(used_early, 0u);
  EXPECT_GT(used_late, static_cast<std::size_t>(5.0 / s.dt));
  EXPECT_LT(worst_heading_error(s, r, 5.0), 2.0 * kDeg);
}

TEST(OrientEskfFallback, NonFiniteAndZeroSamplesAreSkipped) {
  OrientEskfParams<double> p;
  OrientEskf<double> f(p);
  const Q q0 = quat_normalized<double>(Q(0.7, 0.1, 0.2, -0.3));
  f.reset(q0);
  const V a = quat_to_rotmat<double>(q0).transpose() * V(0, 0, kG);
  const V m = quat_to_rotmat<double>(q0).transpose() * kFieldNav;
  const double nan = std::nan("");
  EXPECT_TRUE(f.update(V(nan, 0, 0), a, m) & kEskfGyrSkipped);
  EXPECT_TRUE(f.update(V::Zero(), V::Zero(), m) & kEskfAccSkipped);
  EXPECT_TRUE(f.update(V::Zero(), V(nan, 1, 1), m) & kEskfAccSkipped);
  EXPECT_TRUE(f.update(V::Zero(), a, V::Zero()) & kEskfMagSkipped);
  EXPECT_TRUE(f.update(V::Zero(), a, V(1, nan, 0)) & kEskfMagSkipped);
  EXPECT_TRUE(f.state().q_nav_body.allFinite());
  EXPECT_TRUE(f.state().gyr_bias_mrad_s.allFinite());
  EXPECT_LT(angle_between(f.state().q_nav_body, q0), 0.1 * kDeg);
  // 6D: the magnetometer is never used.
  p.use_magnetometer = false;
  OrientEskf<double> g(p);
  g.reset(q0);
  for (int i = 0; i < 10; ++i)
    EXPECT_FALSE(g.update(V::Zero(), a, m) & (kEskfMagUsed | kEskfMagSkipped));
}

// ---- Float and fixed point against double on real data ------------------------------------------

template <typename T>
std::vector<Q> run_scalar(const bracelet::hostsim::ImuRecording& rec, std::size_t n) {
  OrientEskfParams<T> p;
  p.sample_period_s = T(1.0 / rec.rate_hz);
  OrientEskf<T> f(p);
  Q q0;
  EXPECT_TRUE(quat_from_acc_mag<double>(rec.acc_m_s2[0], rec.mag_uT[0], q0));
  f.reset(Quat<T>(T(q0(0)), T(q0(1)), T(q0(2)), T(q0(3))));
  auto cvt = [](const V& v) { return Vec3<T>(T(v(0)), T(v(1)), T(v(2))); };
  std::vector<Q> out;
  for (std::size_t i = 1; i < n; ++i) {
    f.update(cvt(rec.gyr_rad_s[i]), cvt(rec.acc_m_s2[i]), cvt(rec.mag_uT[i]));
    const Quat<T>& q = f.state().q_nav_body;
    out.emplace_back(double(q(0)), double(q(1)), double(q(2)), double(q(3)));
  }
  return out;
}

TEST(OrientEskfScalars, FloatAndFixedFollowDoubleOnBroad) {
  const std::string path =
      std::string(BRACELET_SHARED_DATA) + "/broad/06_undisturbed_fast_rotation_A.mat";
  if (std::FILE* probe = std::fopen(path.c_str(), "rb")) {
    std::fclose(probe);
  } else {
    GTEST_SKIP() << "BROAD data not found at " << path;
  }
  bracelet::hostsim::ImuRecording rec;
  std::string err;
  ASSERT_TRUE(bracelet::hostsim::load_imu_recording(path, rec, err)) << err;
  // 75 s: rest, then fast rotation (up to ~16 rad/s) with magnetic rejections.
  const std::size_t n =
      std::min<std::size_t>(rec.size(), static_cast<std::size_t>(75.0 * rec.rate_hz));
  for (std::size_t i = 0; i < n; ++i)
    ASSERT_TRUE(rec.gyr_rad_s[i].allFinite() && rec.acc_m_s2[i].allFinite() &&
                rec.mag_uT[i].allFinite())
        << i;
  const std::vector<Q> d = run_scalar<double>(rec, n);
  const std::vector<Q> fl = run_scalar<float>(rec, n);
  const std::vector<Q> fx = run_scalar<bracelet::fx::fixed_t>(rec, n);
  double sf = 0, sx = 0, wf = 0, wx = 0;
  for (std::size_t i = 0; i < d.size(); ++i) {
    const double ef = angle_between(fl[i], d[i]), ex = angle_between(fx[i], d[i]);
    sf += ef * ef;
    sx += ex * ex;
    wf = std::max(wf, ef);
    wx = std::max(wx, ex);
  }
  const double rf = std::sqrt(sf / static_cast<double>(d.size())) / kDeg;
  const double rx = std::sqrt(sx / static_cast<double>(d.size())) / kDeg;
  std::printf(
      "float vs double: rms %.4f deg, max %.4f deg; fixed vs double: rms %.4f deg, max %.4f deg\n",
      rf, wf / kDeg, rx, wx / kDeg);
  EXPECT_LT(rf, 0.05);
  EXPECT_LT(rx, 0.3);
}

}  // namespace
