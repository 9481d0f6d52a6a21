// The ellipsoid fit (kernels/mag_calibration.hpp): recovery of a known hard and soft iron, the
// trimming of disturbed samples, the degenerate cases, the coverage and the bounded store.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "bracelet/kernels/mag_calibration.hpp"

namespace {

using namespace bracelet::kernels;

struct Truth {
  Eigen::Matrix3d s;  // soft iron applied: m_raw = S m + b
  Eigen::Vector3d b;
  double field_uT;
};

Truth typical_truth() {
  Truth t;
  Eigen::Matrix3d s;
  s << 1.05, 0.03, -0.02, 0.03, 0.97, 0.04, -0.02, 0.04, 1.0;
  t.s = s / std::cbrt(s.determinant());  // det 1: the fit's convention
  t.b = Eigen::Vector3d(12.0, -30.0, 7.5);
  t.field_uT = 48.0;
  return t;
}

// Directions uniform on the sphere (or on the z >= 0 half), a raw sample each, with noise.
std::vector<Eigen::Vector3d> samples(const Truth& t, int n, double noise_uT, unsigned seed,
                                     bool half = false) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<Eigen::Vector3d> out;
  while (static_cast<int>(out.size()) < n) {
    Eigen::Vector3d d(g(rng), g(rng), g(rng));
    d.normalize();
    if (half && d.z() < 0) continue;
    const Eigen::Vector3d m = t.s * (t.field_uT * d) + t.b;
    out.push_back(m + noise_uT * Eigen::Vector3d(g(rng), g(rng), g(rng)));
  }
  return out;
}

template <typename T>
MagCalibration<T> fit(const std::vector<Eigen::Vector3d>& v, const MagCalParams<T>& p = {}) {
  return fit_mag_calibration<T>(
      [&](auto&& f) {
        for (const auto& m : v) f(m.cast<T>().eval());
      },
      p);
}

TEST(MagCalibration, RecoversHardAndSoftIronInDoubleAndFloat) {
  const Truth t = typical_truth();
  const auto v = samples(t, 3000, 0.3, 1);
  const Eigen::Matrix3d w_true = t.s.inverse();
  const auto d = fit<double>(v);
  ASSERT_TRUE(d.ok()) << to_string(d.status);
  EXPECT_LT((d.hard_iron_uT - t.b).norm(), 0.05);
  EXPECT_LT((d.soft_iron - w_true).cwiseAbs().maxCoeff(), 0.002);
  EXPECT_NEAR(d.field_uT, t.field_uT, 0.05);
  EXPECT_NEAR(d.residual_uT, 0.3, 0.05);  // the radial part of the noise: sigma
  EXPECT_NEAR(d.soft_iron.determinant(), 1.0, 1e-9);
  EXPECT_GT(d.coverage, 0.99);
  const auto f = fit<float>(v);
  ASSERT_TRUE(f.ok()) << to_string(f.status);
  EXPECT_LT((f.hard_iron_uT.cast<double>() - t.b).norm(), 0.05);
  EXPECT_LT((f.soft_iron.cast<double>() - w_true).cwiseAbs().maxCoeff(), 0.002);
  EXPECT_NEAR(f.field_uT, t.field_uT, 0.05);
  // The calibrated samples lie on the sphere of the field found.
  for (int i = 0; i < 50; ++i) EXPECT_NEAR(mag_apply(d, v[i]).norm(), d.field_uT, 1.5);
}

TEST(MagCalibration, TrimmingRemovesADisturbance) {
  const Truth t = typical_truth();
  auto v = samples(t, 3000, 0.3, 2);
  // A steel object near the unit for a tenth of the session: 15 uT more along one direction.
  for (int i = 1000; i < 1300; ++i) v[i] += Eigen::Vector3d(15.0, -8.0, 4.0);
  MagCalParams<double> plain;
  plain.max_passes = 1;
  const auto p = fit<double>(v, plain);
  const auto r = fit<double>(v);
  ASSERT_TRUE(p.ok() && r.ok());
  EXPECT_GT((p.hard_iron_uT - t.b).norm(), 1.0);  // the plain fit is pulled away
  EXPECT_LT((r.hard_iron_uT - t.b).norm(), 0.1);
  EXPECT_LT((r.soft_iron - t.s.inverse()).cwiseAbs().maxCoeff(), 0.003);
  EXPECT_GE(r.trimmed(), 290u);
  EXPECT_LE(r.trimmed(), 340u);
  EXPECT_GT(r.passes, 1);
  EXPECT_LT(r.residual_uT, 0.4);
}

TEST(MagCalibration, ResultDoesNotDependOnTheOrigin) {
  const Truth t = typical_truth();
  const auto v = samples(t, 500, 0.3, 3);
  MagCalParams<double> p;
  MagCalibration<double> a, b;
  MagEllipsoidAccumulator<double> acc;
  acc.reset(Eigen::Vector3d(0, 0, 0), 50.0);
  for (const auto& m : v) acc.add(m);
  ASSERT_EQ(acc.solve(p, a), MagFitStatus::kOk);
  acc.reset(Eigen::Vector3d(-80, 40, 100), 30.0);
  for (const auto& m : v) acc.add(m);
  ASSERT_EQ(acc.solve(p, b), MagFitStatus::kOk);
  EXPECT_LT((a.hard_iron_uT - b.hard_iron_uT).norm(), 1e-8);
  EXPECT_LT((a.soft_iron - b.soft_iron).cwiseAbs().maxCoeff(), 1e-10);
  EXPECT_NEAR(a.field_uT, b.field_uT, 1e-8);
}

TEST(MagCalibration, DegenerateSessionsAreRefused) {
  const Truth t = typical_truth();
  // Turned about z only: the samples lie on one ellipse.
  std::vector<Eigen::Vector3d> ring;
  for (int i = 0; i < 1000; ++i) {
    const double a = 2 * M_PI * i / 1000.0;
    const Eigen::Vector3d m(20 * std::cos(a), 20 * std::sin(a), -44);
    ring.push_back(t.s * m + t.b);
  }
  const auto r = fit<double>(ring);
  EXPECT_FALSE(r.ok());
  EXPECT_NE(r.status, MagFitStatus::kTooFewSamples);
  const auto few = fit<double>(samples(t, 50, 0.3, 4));
  EXPECT_EQ(few.status, MagFitStatus::kTooFewSamples);
  // A non-finite sample is ignored, not counted.
  auto v = samples(t, 400, 0.3, 5);
  v[10] = Eigen::Vector3d(NAN, 0, 0);
  const auto with_nan = fit<double>(v);
  EXPECT_TRUE(with_nan.ok());
  EXPECT_EQ(with_nan.samples, 399u);
}

TEST(MagCalibration, CoverageCountsTheCellsReached) {
  const Truth t = typical_truth();
  const auto half = fit<double>(samples(t, 4000, 0.1, 6, true));
  ASSERT_TRUE(half.ok());
  EXPECT_NEAR(half.coverage, 0.5, 0.03);  // z >= 0: the upper three bands
  MagCoverage c;
  c.add(Eigen::Vector3d(0, 0, 1));
  c.add(Eigen::Vector3d(0, 0, 2));
  c.add(Eigen::Vector3d(0, 0, 0));  // ignored
  EXPECT_DOUBLE_EQ(c.fraction<double>(1), 1.0 / 72.0);
  EXPECT_DOUBLE_EQ(c.fraction<double>(3), 0.0);
}

TEST(MagSampleStore, HalvesItsRateWhenFull) {
  MagSampleStore<double, 16> s;
  for (int i = 0; i < 100; ++i) s.add(Eigen::Vector3d(i, 0, 0));
  EXPECT_EQ(s.seen(), 100u);
  EXPECT_LE(s.size(), 16u);
  EXPECT_GE(s.size(), 8u);
  EXPECT_EQ(s.stride(), 8u);
  // Evenly spaced over the whole session: consecutive stored samples differ by a constant
  // (one stride) once the stride is 8.
  std::vector<double> x;
  s.for_each([&](const Eigen::Vector3d& m) { x.push_back(m.x()); });
  EXPECT_LT(x.front(), 16.0);
  EXPECT_GE(x.back(), 90.0);
  for (std::size_t i = 1; i < x.size(); ++i) EXPECT_EQ(x[i] - x[i - 1], 8.0) << i;
  s.add(Eigen::Vector3d(NAN, 0, 0));
  EXPECT_EQ(s.seen(), 100u);
}

}  // namespace
