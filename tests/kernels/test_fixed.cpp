// Fixed-point scalar: arithmetic, rounding, saturation, and use as an Eigen scalar.
#include <gtest/gtest.h>

#include <cmath>

#include "bracelet/kernels/fixed.hpp"
#include "bracelet/kernels/scalar.hpp"

namespace {

using bracelet::fx::fixed_t;
constexpr double kLsb = 1.0 / (1 << bracelet::fx::kFixedFracBits);

double d(fixed_t v) {
  return static_cast<double>(v);
}

TEST(Fixed, ConversionRoundsToNearest) {
  EXPECT_EQ(fixed_t(1.0).raw(), 1 << 20);
  EXPECT_EQ(fixed_t(0.4 * kLsb).raw(), 0);
  EXPECT_EQ(fixed_t(0.6 * kLsb).raw(), 1);
  EXPECT_EQ(fixed_t(-0.6 * kLsb).raw(), -1);
  EXPECT_NEAR(d(fixed_t(3.14159265)), 3.14159265, kLsb / 2);
}

TEST(Fixed, ArithmeticMatchesDoubleWithinOneLsb) {
  const double vals[] = {0.0, 1e-4, -0.37, 0.999, 1.5, -12.25, 34.9, -157.0, 600.0};
  for (double a : vals) {
    for (double b : vals) {
      EXPECT_NEAR(d(fixed_t(a) + fixed_t(b)), a + b, 1.01 * kLsb) << a << " + " << b;
      EXPECT_NEAR(d(fixed_t(a) - fixed_t(b)), a - b, 1.01 * kLsb) << a << " - " << b;
      if (std::abs(a * b) < 2000) {
        // The inputs carry up to 1/2 LSB each: |a| + |b| LSB/2 of propagated error plus one
        // rounding.
        EXPECT_NEAR(d(fixed_t(a) * fixed_t(b)), a * b,
                    (1 + 0.5 * (std::abs(a) + std::abs(b))) * kLsb)
            << a << " * " << b;
      }
      if (std::abs(b) > 0.1 && std::abs(a / b) < 2000) {
        const double tol = (1 + 0.5 / std::abs(b) + 0.5 * std::abs(a) / (b * b)) * kLsb;
        EXPECT_NEAR(d(fixed_t(a) / fixed_t(b)), a / b, tol) << a << " / " << b;
      }
    }
  }
}

TEST(Fixed, SaturatesInsteadOfWrapping) {
  const fixed_t big(2000.0);
  EXPECT_EQ(big + big, fixed_t::highest());
  EXPECT_EQ(-big - big, fixed_t::lowest());
  EXPECT_EQ(big * big, fixed_t::highest());
  EXPECT_EQ(big * -big, fixed_t::lowest());
  EXPECT_EQ(fixed_t(1e9), fixed_t::highest());
  EXPECT_EQ(fixed_t(-1e9), fixed_t::lowest());
  EXPECT_EQ(-fixed_t::lowest(), fixed_t::highest());  // -(-2048) does not fit: saturates
  EXPECT_EQ(fixed_t(1000.0) / fixed_t(0.001), fixed_t::highest());
}

TEST(Fixed, DivisionByZeroAndSqrtOfNegativeAreDefined) {
  EXPECT_EQ(fixed_t(1.0) / fixed_t(0.0), fixed_t::highest());
  EXPECT_EQ(fixed_t(-1.0) / fixed_t(0.0), fixed_t::lowest());
  EXPECT_EQ(fixed_t(0.0) / fixed_t(0.0), fixed_t(0.0));
  EXPECT_EQ(sqrt(fixed_t(-4.0)), fixed_t(0.0));
  EXPECT_EQ(fixed_t(std::nan("")), fixed_t(0.0));
}

TEST(Fixed, SqrtIsExactToOneLsb) {
  for (double v : {1e-5, 0.01, 0.5, 1.0, 2.0, 96.2, 2047.0}) {
    EXPECT_NEAR(d(sqrt(fixed_t(v))), std::sqrt(d(fixed_t(v))), kLsb) << v;
  }
}

TEST(Fixed, NormDoesNotOverflowForLargeVectors) {
  // |m|^2 of an 1800 uT field is far above the Q11.20 range; norm() must still be right.
  bracelet::kernels::Vec3<fixed_t> m(fixed_t(1200.0), fixed_t(-900.0), fixed_t(1000.0));
  const double expect = std::sqrt(1200.0 * 1200 + 900.0 * 900 + 1000.0 * 1000);
  EXPECT_NEAR(d(bracelet::kernels::norm(m)), expect, kLsb);
  // The naive squared norm saturates: this is what norm() avoids.
  EXPECT_EQ(m.squaredNorm(), fixed_t::highest());
}

TEST(Fixed, WorksAsEigenScalar) {
  Eigen::Matrix<fixed_t, 3, 3> a;
  a << fixed_t(1.0), fixed_t(2.0), fixed_t(0.5), fixed_t(0.0), fixed_t(1.0), fixed_t(-1.0),
      fixed_t(0.25), fixed_t(0.0), fixed_t(2.0);
  const Eigen::Matrix<fixed_t, 3, 1> v(fixed_t(1.0), fixed_t(-2.0), fixed_t(0.5));
  const Eigen::Matrix<fixed_t, 3, 1> r = a * v;
  Eigen::Matrix3d ad;
  Eigen::Vector3d vd;
  for (int i = 0; i < 3; ++i) {
    vd(i) = d(v(i));
    for (int j = 0; j < 3; ++j) ad(i, j) = d(a(i, j));
  }
  const Eigen::Vector3d rd = ad * vd;
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(d(r(i)), rd(i), 3 * kLsb);
  EXPECT_NEAR(d(v.dot(v)), vd.dot(vd), 3 * kLsb);
}

}  // namespace
