// Arm kinematic model: segment lengths kept, known poses.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "bracelet/kernels/arm_model.hpp"

namespace k = bracelet::kernels;

namespace {

k::Quat<double> axis_angle(const Eigen::Vector3d& axis, double angle_rad) {
  const Eigen::Vector3d a = axis.normalized() * std::sin(angle_rad / 2.0);
  return k::Quat<double>(std::cos(angle_rad / 2.0), a.x(), a.y(), a.z());
}

k::Quat<double> random_quat(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return k::quat_normalized(k::Quat<double>(n(rng), n(rng), n(rng), n(rng)));
}

}  // namespace

TEST(ArmModel, NeutralPoseHangsDown) {
  const k::ArmParams<double> a;
  const auto p = k::arm_forward(a, k::quat_identity<double>(), k::quat_identity<double>());
  EXPECT_NEAR((p.elbow_m - (a.shoulder_nav_m + Eigen::Vector3d(0, 0, -0.30))).norm(), 0.0, 1e-12);
  EXPECT_NEAR((p.wrist_m - (a.shoulder_nav_m + Eigen::Vector3d(0, 0, -0.55))).norm(), 0.0, 1e-12);
  EXPECT_NEAR((p.unit_ua_m - (a.shoulder_nav_m + a.upper_arm.offset_m)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((p.unit_fa_m - (p.elbow_m + a.forearm.offset_m)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((p.tag_fa_m - (p.unit_fa_m + a.forearm.tag_offset_m)).norm(), 0.0, 1e-12);
}

TEST(ArmModel, KnownPoseShoulderFlexionAndElbowFlexion) {
  const k::ArmParams<double> a;
  // Upper arm flexed 90 deg about +x (points forward, +y); forearm flexed a further 90 deg (points
  // up).
  const auto q_ua = axis_angle(Eigen::Vector3d::UnitX(), M_PI / 2);
  const auto q_fa = axis_angle(Eigen::Vector3d::UnitX(), M_PI);
  const auto p = k::arm_forward(a, q_ua, q_fa);
  EXPECT_NEAR((p.elbow_m - (a.shoulder_nav_m + Eigen::Vector3d(0, 0.30, 0))).norm(), 0.0, 1e-12);
  EXPECT_NEAR((p.wrist_m - (p.elbow_m + Eigen::Vector3d(0, 0, 0.25))).norm(), 0.0, 1e-12);
  // The lateral offset (+x) of the units does not move under a rotation about x.
  EXPECT_NEAR(p.unit_ua_m.x() - a.shoulder_nav_m.x(), a.upper_arm.offset_m.x(), 1e-12);
  // Abduction 90 deg (rotation about -y): the arm points laterally, +x.
  const auto q_abd = axis_angle(-Eigen::Vector3d::UnitY(), M_PI / 2);
  const auto p2 = k::arm_forward(a, q_abd, q_abd);
  EXPECT_NEAR((p2.wrist_m - (a.shoulder_nav_m + Eigen::Vector3d(0.55, 0, 0))).norm(), 0.0, 1e-12);
}

TEST(ArmModel, SegmentLengthsKeptForRandomPoses) {
  std::mt19937 rng(7);
  const k::ArmParams<double> a;
  for (int i = 0; i < 200; ++i) {
    const auto q_ua = random_quat(rng), q_fa = random_quat(rng);
    const auto p = k::arm_forward(a, q_ua, q_fa);
    EXPECT_NEAR((p.elbow_m - p.shoulder_m).norm(), a.upper_arm_length_m, 1e-12);
    EXPECT_NEAR((p.wrist_m - p.elbow_m).norm(), a.forearm_length_m, 1e-12);
    EXPECT_NEAR((p.unit_ua_m - p.shoulder_m).norm(), a.upper_arm.offset_m.norm(), 1e-12);
    EXPECT_NEAR((p.unit_fa_m - p.elbow_m).norm(), a.forearm.offset_m.norm(), 1e-12);
    EXPECT_NEAR((p.tag_ua_m - p.unit_ua_m).norm(), a.upper_arm.tag_offset_m.norm(), 1e-12);
    // The elbow seen from the upper-arm unit.
    const Eigen::Vector3d e = p.unit_ua_m + k::quat_rotate(q_ua, k::arm_unit_ua_to_elbow(a));
    EXPECT_NEAR((e - p.elbow_m).norm(), 0.0, 1e-12);
  }
}

TEST(ArmModel, FloatAgreesWithDouble) {
  std::mt19937 rng(3);
  const k::ArmParams<double> ad;
  const k::ArmParams<float> af;
  for (int i = 0; i < 20; ++i) {
    const auto q_ua = random_quat(rng), q_fa = random_quat(rng);
    const auto pd = k::arm_forward(ad, q_ua, q_fa);
    const auto pf =
        k::arm_forward(af, k::Quat<float>(q_ua.cast<float>()), k::Quat<float>(q_fa.cast<float>()));
    EXPECT_LT((pd.unit_fa_m - pf.unit_fa_m.cast<double>()).norm(), 1e-5);
  }
}
