// Quaternion algebra (eq. 1-6): properties, rotation matrix, construction from acc/mag.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "bracelet/kernels/quaternion.hpp"

namespace {

using namespace bracelet::kernels;
using Q = Quat<double>;
using V = Vec3<double>;

Q random_unit(std::mt19937& rng) {
  std::normal_distribution<double> n;
  return quat_normalized<double>(Q(n(rng), n(rng), n(rng), n(rng)));
}

Q axis_angle(const V& axis, double angle) {
  const V u = axis.normalized();
  return Q(std::cos(angle / 2), std::sin(angle / 2) * u(0), std::sin(angle / 2) * u(1),
           std::sin(angle / 2) * u(2));
}

TEST(Quaternion, ProductWithInverseIsIdentity) {
  std::mt19937 rng(7);
  for (int k = 0; k < 100; ++k) {
    const Q q = random_unit(rng);
    EXPECT_LT((quat_mul<double>(q, quat_conj<double>(q)) - quat_identity<double>()).norm(), 1e-12);
    EXPECT_LT((quat_mul<double>(quat_conj<double>(q), q) - quat_identity<double>()).norm(), 1e-12);
  }
}

TEST(Quaternion, ProductIsAssociativeAndNormMultiplicative) {
  std::mt19937 rng(8);
  for (int k = 0; k < 100; ++k) {
    const Q a = random_unit(rng) * 1.3, b = random_unit(rng) * 0.7, c = random_unit(rng);
    EXPECT_LT(
        (quat_mul<double>(quat_mul<double>(a, b), c) - quat_mul<double>(a, quat_mul<double>(b, c)))
            .norm(),
        1e-12);
    EXPECT_NEAR(quat_mul<double>(a, b).norm(), a.norm() * b.norm(), 1e-12);
  }
}

TEST(Quaternion, RotationMatrixIsOrthonormalAndMatchesRotate) {
  std::mt19937 rng(9);
  for (int k = 0; k < 100; ++k) {
    const Q q = random_unit(rng);
    const Mat3<double> c = quat_to_rotmat<double>(q);
    EXPECT_LT((c * c.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-12);
    EXPECT_NEAR(c.determinant(), 1.0, 1e-12);
    const V v(0.3, -1.2, 2.0);
    EXPECT_LT((c * v - quat_rotate<double>(q, v)).norm(), 1e-12);
    EXPECT_LT((quat_from_rotmat<double>(c) - (q(0) < 0 ? -q : q)).norm(), 1e-9);
  }
}

TEST(Quaternion, RotationAboutZByNinetyDegrees) {
  const Q q = axis_angle(V(0, 0, 1), M_PI / 2);
  EXPECT_LT((quat_rotate<double>(q, V(1, 0, 0)) - V(0, 1, 0)).norm(), 1e-12);
}

TEST(Quaternion, RateIsHalfProductWithPureRate) {  // eq. 6
  std::mt19937 rng(10);
  const Q q = random_unit(rng);
  const V w(0.1, -0.7, 1.9);
  const Q expect = 0.5 * quat_mul<double>(q, Q(0, w(0), w(1), w(2)));
  EXPECT_LT((quat_rate<double>(q, w) - expect).norm(), 1e-15);
}

TEST(Quaternion, FromAccMagGivesTiltAndHeading) {
  // A body rotated by yaw 30 deg then pitch 20 deg: measurements are the ENU references in body.
  const Q q_true = quat_mul<double>(axis_angle(V(0, 0, 1), 30 * M_PI / 180),
                                    axis_angle(V(0, 1, 0), 20 * M_PI / 180));
  const Mat3<double> c = quat_to_rotmat<double>(q_true);
  const V acc = c.transpose() * V(0, 0, 9.81);
  const V mag = c.transpose() * V(0, 22.0, -41.0);
  Q q;
  ASSERT_TRUE(quat_from_acc_mag<double>(acc, mag, q));
  EXPECT_LT((q - (q_true(0) < 0 ? -q_true : q_true)).norm(), 1e-12);
}

TEST(Quaternion, FromAccMagRejectsDegenerateInput) {
  Q q = quat_identity<double>();
  EXPECT_FALSE(quat_from_acc_mag<double>(V::Zero(), V(0, 20, -40), q));
  EXPECT_FALSE(quat_from_acc_mag<double>(V(0, 0, 9.8), V::Zero(), q));
  EXPECT_FALSE(quat_from_acc_mag<double>(V(0, 0, 9.8), V(0, 0, -40), q));  // parallel
  EXPECT_EQ(q, quat_identity<double>());
}

TEST(Quaternion, FromAccAloneLevelsTheBody) {
  const Q q_true = axis_angle(V(1, 2, 0), 0.6);
  const V acc = quat_to_rotmat<double>(q_true).transpose() * V(0, 0, 9.81);
  Q q;
  ASSERT_TRUE(quat_from_acc<double>(acc, q));
  EXPECT_LT((quat_rotate<double>(q, acc.normalized()) - V(0, 0, 1)).norm(), 1e-12);
  ASSERT_TRUE(quat_from_acc<double>(V(0, 0, -9.81), q));  // upside down
  EXPECT_LT((quat_rotate<double>(q, V(0, 0, -1)) - V(0, 0, 1)).norm(), 1e-12);
}

}  // namespace
