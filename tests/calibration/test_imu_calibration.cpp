// Gyro bias at rest and the accelerometer's still-pose fit (kernels/imu_calibration.hpp).
#include <gtest/gtest.h>

#include <random>

#include "bracelet/kernels/imu_calibration.hpp"

namespace {

using namespace bracelet::kernels;
using V = Eigen::Vector3d;

TEST(Moments3, MergeEqualsOneRun) {
  std::mt19937 rng(1);
  std::normal_distribution<double> g(3.0, 2.0);
  Moments3<double> all, a, b;
  for (int i = 0; i < 300; ++i) {
    const V x(g(rng), g(rng), g(rng));
    all.add(x);
    (i < 120 ? a : b).add(x);
  }
  a.merge(b);
  EXPECT_EQ(a.n, all.n);
  EXPECT_LT((a.mean - all.mean).norm(), 1e-12);
  EXPECT_LT((a.stddev() - all.stddev()).norm(), 1e-12);
  EXPECT_NEAR(all.stddev()(1), 2.0, 0.25);
}

TEST(GyroBias, MeanOfTheStillWindowsOnly) {
  std::mt19937 rng(2);
  std::normal_distribution<double> n(0.0, 1.0);
  const V bias(0.004, -0.0035, 0.002);  // 0.23, -0.2, 0.11 deg/s
  GyroBiasCalibrator<double> cal;
  auto feed = [&](int samples, double rate_amp) {
    for (int i = 0; i < samples; ++i) {
      const V w = rate_amp * V(std::sin(0.2 * i), std::cos(0.13 * i), 0.0);
      cal.add(bias + w + 0.0017 * V(n(rng), n(rng), n(rng)),
              V(0, 0, 9.81) + 0.02 * V(n(rng), 0, 0));
    }
  };
  feed(300, 0.0);
  EXPECT_FALSE(cal.enough());
  EXPECT_EQ(cal.result().status, ImuCalStatus::kTooFewStill);
  feed(200, 0.5);  // someone moves it: two windows dropped
  feed(300, 0.0);
  ASSERT_TRUE(cal.enough());
  const auto r = cal.result();
  EXPECT_TRUE(r.ok());
  EXPECT_EQ(r.moving_windows, 2u);
  EXPECT_EQ(r.still_samples, 600u);
  EXPECT_LT((r.bias_rad_s - bias).cwiseAbs().maxCoeff(), 3e-4);
  EXPECT_NEAR(r.std_rad_s(0), 0.0017, 3e-4);
}

// Still poses of a unit whose accelerometer has offset o and scale s: a_raw = a / s + o.
struct AccFeed {
  V o{0.15, -0.2, 0.3};
  V s{1.01, 0.985, 1.02};
  std::mt19937 rng{3};
  std::normal_distribution<double> n{0.0, 1.0};
  template <typename Cal>
  void pose(Cal& cal, const V& up_body, int samples = 300) {
    const V a = 9.80665 * up_body.normalized();
    for (int i = 0; i < samples; ++i) {
      const V raw = a.cwiseQuotient(s) + o + 0.03 * V(n(rng), n(rng), n(rng));
      using S = typename Cal::Scalar;
      cal.add((0.002 * V(n(rng), n(rng), n(rng))).cast<S>().eval(), raw.cast<S>().eval());
    }
  }
  template <typename Cal>
  void turn(Cal& cal) {  // a moving window between poses
    using S = typename Cal::Scalar;
    for (int i = 0; i < 100; ++i) {
      cal.add(V(1.0, 0.0, 0.0).cast<S>().eval(),
              V(0, 9.8 * std::sin(0.1 * i), 9.8).cast<S>().eval());
    }
  }
};

TEST(AccPoses, SixPosesGiveOffsetsAndScales) {
  AccFeed f;
  AccPoseCalibrator<double> cal;
  const V ups[6] = {V(0, 0, 1), V(0, 0, -1), V(1, 0, 0), V(-1, 0, 0), V(0, 1, 0), V(0, -1, 0)};
  for (int i = 0; i < 5; ++i) {
    f.pose(cal, ups[i]);
    f.turn(cal);
  }
  EXPECT_EQ(cal.poses(), 5);
  EXPECT_FALSE(cal.enough());
  EXPECT_EQ(cal.missing_axes(), 0x08);  // bit 2k+1, k = 1: y never pointing down
  EXPECT_EQ(cal.result().status, ImuCalStatus::kTooFewStill);
  f.pose(cal, ups[0]);  // back to the first pose: merged, not a new one
  EXPECT_EQ(cal.poses(), 5);
  f.pose(cal, ups[5]);
  ASSERT_TRUE(cal.enough());
  const auto r = cal.result();
  ASSERT_TRUE(r.ok()) << to_string(r.status);
  EXPECT_EQ(r.poses, 6);
  EXPECT_LT((r.offset_m_s2 - f.o).cwiseAbs().maxCoeff(), 0.01);
  EXPECT_LT((r.scale - f.s).cwiseAbs().maxCoeff(), 0.001);
  EXPECT_LT(r.residual_m_s2, 0.005);
  EXPECT_GT(r.residual_before_m_s2, 0.1);
}

TEST(AccPoses, AnAxisNeverDownIsReported) {
  AccFeed f;
  AccPoseCalibrator<float> cal;
  // Six distinct poses, none with z down.
  const V ups[6] = {V(0, 0, 1),   V(1, 0, 0.2),  V(-1, 0, 0.2),
                    V(0, 1, 0.2), V(0, -1, 0.2), V(1, 1, 1)};
  for (const V& u : ups) {
    f.pose(cal, u);
    f.turn(cal);
  }
  EXPECT_EQ(cal.poses(), 6);
  EXPECT_EQ(cal.missing_axes(), 0x20);
  EXPECT_EQ(cal.result().status, ImuCalStatus::kAxisNotCovered);
}

}  // namespace
