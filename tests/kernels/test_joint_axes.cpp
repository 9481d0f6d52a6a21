// The elbow's axes from the motion (joint_axes.hpp): a synthetic two-axis joint with its axes in
// any direction of the unit frames, the relative orientation given with a slowly varying 1 deg
// error and the rates with gyro noise, as the arm filter gives them.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <Eigen/Dense>

#include "bracelet/kernels/joint_axes.hpp"
#include "bracelet/kernels/quaternion.hpp"

namespace {

namespace k = bracelet::kernels;
using V3 = Eigen::Vector3d;
using M3 = Eigen::Matrix3d;

M3 rot(const V3& axis, double a) {
  return Eigen::AngleAxisd(a, axis.normalized()).toRotationMatrix();
}

double axis_err_deg(const V3& a, const V3& b) {
  return std::acos(std::min(1.0, std::abs(a.normalized().dot(b.normalized())))) * 180 / M_PI;
}

struct Joint {
  V3 j1 = V3(0.3, -0.9, 0.2).normalized();  // flexion, upper-arm unit frame
  V3 j2 = V3(0.1, 0.25, 1.0).normalized();  // pronation, forearm unit frame
  M3 m0 = rot(V3(0.2, 1, -0.4), 0.7);       // relative orientation at zero angles
  double flex_amp = 0.8, pron_amp = 0.5, valgus_amp = 0.0;
  V3 l1 = V3(0.25, -0.15, 0.95).normalized();  // upper arm's long axis (unit frame)
  V3 l2 = V3(0.1, 0.2, 1.0).normalized();      // forearm's long axis
  double flex(double t) const { return flex_amp * (0.9 + std::sin(2 * M_PI * t / 5.0)); }
  double pron(double t) const { return pron_amp * std::sin(2 * M_PI * t / 5.0 + 1.0); }
  double valgus(double t) const { return valgus_amp * std::sin(2 * M_PI * t / 2.3); }
  M3 rel(double t) const {  // M = C_ua^T C_fa
    return rot(j1, flex(t)) * m0 * rot(j2, pron(t)) * rot(V3::UnitY(), valgus(t));
  }
  M3 c_ua(double t) const {  // the shoulder moves the whole arm
    return rot(V3(1, 0.3, 0), 0.6 * std::sin(2 * M_PI * t / 4.0)) *
           rot(V3(0, 0, 1), 0.4 * std::sin(2 * M_PI * t / 7.0));
  }
  V3 body_rate(const M3& a, const M3& b, double h) const {  // C(t+h) = C(t) Exp(w h)
    const M3 d = a.transpose() * b;
    const Eigen::AngleAxisd aa(d);
    return aa.axis() * aa.angle() / h;
  }
};

struct Fed {
  k::ElbowAxes<double> axes;
  std::vector<double> t_s, err1, err2;
  std::vector<bool> known;
};

/// Feeds `seconds` of the joint at 10 Hz (the filter's windows) into an estimator.
Fed feed(const Joint& j, double seconds, const V3* j1_given = nullptr, const V3* j2_given = nullptr,
         unsigned seed = 1) {
  Fed f;
  f.axes.reset(j.l1, j.l2, j1_given, j2_given);
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0, 1);
  V3 drift = V3::Zero();  // the relative orientation's slowly varying error (about 1 deg)
  const double dt = 0.1, h = 1e-4;
  for (double t = 0; t < seconds; t += dt) {
    drift = 0.95 * drift + 0.31 * (M_PI / 180) * V3(n(rng), n(rng), n(rng));
    const M3 ca = j.c_ua(t), cf = ca * j.rel(t);
    const M3 ca2 = j.c_ua(t + h), cf2 = ca2 * j.rel(t + h);
    const V3 w_ua = j.body_rate(ca, ca2, h) + 2e-3 * V3(n(rng), n(rng), n(rng));
    const V3 w_fa = j.body_rate(cf, cf2, h) + 2e-3 * V3(n(rng), n(rng), n(rng));
    const M3 m_est = j.rel(t) * rot(drift.norm() > 0 ? drift : V3::UnitX(), drift.norm());
    f.axes.add(m_est, V3(m_est * w_fa - w_ua), w_fa.squaredNorm());
    f.t_s.push_back(t);
    f.err1.push_back(axis_err_deg(f.axes.flexion_axis_ua(), j.j1));
    f.err2.push_back(axis_err_deg(f.axes.pronation_axis_fa(), j.j2));
    f.known.push_back(f.axes.status().known);
  }
  return f;
}

double at(const Fed& f, const std::vector<double>& v, double t) {
  std::size_t i = 0;
  while (i + 1 < f.t_s.size() && f.t_s[i] < t) ++i;
  return v[i];
}

TEST(ElbowAxes, LearnsBothAxesOfATwoAxisJoint) {
  const Joint j;
  const Fed f = feed(j, 60.0);
  for (double t : {10.0, 30.0, 60.0})
    std::printf("after %2.0f s: flexion %.2f deg, pronation %.2f deg\n", t, at(f, f.err1, t),
                at(f, f.err2, t));
  EXPECT_LT(at(f, f.err1, 10.0), 3.0);
  EXPECT_LT(f.err1.back(), 1.5);
  EXPECT_LT(f.err2.back(), 3.0);
  EXPECT_TRUE(f.axes.status().known);
  EXPECT_TRUE(f.axes.status().fits);
  // The axes' covariance is honest: the errors within 3 sigma.
  EXPECT_LT(f.err1.back() * M_PI / 180, 3 * f.axes.status().flexion_sigma_rad);
  EXPECT_LT(f.err2.back() * M_PI / 180, 3 * f.axes.status().pronation_sigma_rad);
  // The constraint's constant is the axes' angle in the neutral pose, j1^T M0 j2.
  const double sign = (f.axes.flexion_axis_ua().dot(j.j1) > 0 ? 1.0 : -1.0) *
                      (f.axes.pronation_axis_fa().dot(j.j2) > 0 ? 1.0 : -1.0);
  EXPECT_NEAR(f.axes.constant(), sign * j.j1.dot(j.m0 * j.j2), 0.02);
}

TEST(ElbowAxes, ConvergesFromAWrongPrior) {
  const Joint j;
  // Given axes 30 deg off (a wrong arm.json): the motion overrules them.
  const V3 j1_wrong = rot(V3(1, 1, 0), 30 * M_PI / 180) * j.j1;
  const V3 j2_wrong = rot(V3(0, 1, 1), 30 * M_PI / 180) * j.j2;
  const Fed f = feed(j, 60.0, &j1_wrong, &j2_wrong);
  for (double t : {10.0, 30.0, 60.0})
    std::printf("after %2.0f s: flexion %.2f deg, pronation %.2f deg\n", t, at(f, f.err1, t),
                at(f, f.err2, t));
  EXPECT_GT(f.err1.front(), 25.0);
  EXPECT_LT(at(f, f.err1, 30.0), 3.0);
  EXPECT_LT(f.err1.back(), 2.0);
  EXPECT_LT(f.err2.back(), 4.0);
}

TEST(ElbowAxes, HingeOnlyLeavesThePronationAxisAtItsPrior) {
  Joint j;
  j.pron_amp = 0.0;
  const Fed f = feed(j, 60.0);
  EXPECT_LT(f.err1.back(), 1.5);
  EXPECT_TRUE(f.axes.status().known);
  // j2 is not identifiable (any forearm-fixed vector keeps its angle to j1): its sigma stays the
  // prior's, and the constraint's dependence on it vanishes for a pure hinge (j1^T A = 0).
  EXPECT_GT(f.axes.status().pronation_sigma_rad,
            0.8 * k::ElbowAxesParams<double>{}.pronation_sigma_rad);
  EXPECT_LT(f.axes.axes_variance(j.rel(12.3)), 1e-4);
}

// A shoulder-only motion (the elbow held): nothing tells the axes, the constraint stays suspended
// (not known) for the whole minute.
TEST(ElbowAxes, ShoulderOnlyMotionKeepsItSuspended) {
  Joint j;
  j.flex_amp = 0.0;
  j.pron_amp = 0.0;
  const Fed f = feed(j, 60.0);
  for (bool k : f.known) EXPECT_FALSE(k);
  EXPECT_GT(f.axes.status().flexion_sigma_rad, 0.3);
  // Then the elbow moves: known within a few seconds.
  Joint moving;
  const Fed g = feed(moving, 10.0);
  std::size_t first = g.known.size();
  for (std::size_t i = 0; i < g.known.size(); ++i)
    if (g.known[i]) {
      first = i;
      break;
    }
  ASSERT_LT(first, g.known.size());
  std::printf("the elbow moving: known after %.1f s\n", g.t_s[first]);
  EXPECT_LT(g.t_s[first], 5.0);
}

// A third degree of freedom (a loose strap, a joint the model does not describe): the fit's RMS
// says so.
TEST(ElbowAxes, ThirdDegreeOfFreedomFailsTheFit) {
  Joint j;
  j.valgus_amp = 0.25;
  const Fed f = feed(j, 30.0);
  EXPECT_FALSE(f.axes.status().fits);
  EXPECT_GT(f.axes.status().fit_rms, f.axes.params().fit_rms_max);
  const Fed ok = feed(Joint{}, 30.0);
  EXPECT_LT(ok.axes.status().fit_rms, 0.5 * ok.axes.params().fit_rms_max);
}

TEST(ElbowAxes, SpdInverseAndTangentBasis) {
  std::mt19937 rng(4);
  std::normal_distribution<double> n(0, 1);
  Eigen::Matrix4d a;
  for (int i = 0; i < 16; ++i) a(i) = n(rng);
  const Eigen::Matrix4d s = a * a.transpose() + Eigen::Matrix4d::Identity() * 0.1;
  Eigen::Matrix4d inv;
  ASSERT_TRUE((k::spd_inverse<double, 4>(s, inv)));
  EXPECT_LT((inv * s - Eigen::Matrix4d::Identity()).norm(), 1e-10);
  Eigen::Matrix4d bad = s;
  bad(2, 2) = -1;
  EXPECT_FALSE((k::spd_inverse<double, 4>(bad, inv)));
  for (int t = 0; t < 10; ++t) {
    const V3 v = V3(n(rng), n(rng), n(rng)).normalized();
    const Eigen::Matrix<double, 3, 2> b = k::tangent_basis<double>(v);
    EXPECT_LT((b.transpose() * b - Eigen::Matrix2d::Identity()).norm(), 1e-12);
    EXPECT_LT((b.transpose() * v).norm(), 1e-12);
  }
}

}  // namespace
