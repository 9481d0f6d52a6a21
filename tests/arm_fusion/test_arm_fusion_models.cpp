// Measurement models of the tightly coupled arm filter (arm_fusion.hpp): every Jacobian against
// central finite differences through the filter's own error injection (fusion_boxplus), at the
// identity, near the singular point (1e-8 rad) and at random points; boxplus/boxminus as inverses.
// (The filter's scalar updates against the dense Joseph form:
// tests/kernels/test_kalman_update.cpp.)
#include <gtest/gtest.h>

#include <functional>
#include <random>

#include "bracelet/kernels/arm_fusion.hpp"
#include "synthetic_arm.hpp"

namespace {

namespace k = bracelet::kernels;
using V3 = Eigen::Vector3d;
using Q4 = Eigen::Vector4d;
using Nom = k::ArmFusionNominal<double>;
using I = k::ArmFusionIdx;
using bracelet::test::axis_angle;

Q4 random_quat(std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  return Q4(n(rng), n(rng), n(rng), n(rng)).normalized();
}

Nom random_state(std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  Nom x;
  x.q_nav_ua = random_quat(rng);
  x.q_nav_fa = random_quat(rng);
  x.b_ua_rad_s = 0.02 * V3(n(rng), n(rng), n(rng));
  x.b_fa_rad_s = 0.02 * V3(n(rng), n(rng), n(rng));
  x.ba_ua_m_s2 = 0.2 * V3(n(rng), n(rng), n(rng));
  x.ba_fa_m_s2 = 0.2 * V3(n(rng), n(rng), n(rng));
  x.bm_ua_uT = 2.0 * V3(n(rng), n(rng), n(rng));
  x.bm_fa_uT = 2.0 * V3(n(rng), n(rng), n(rng));
  x.shoulder_nav_m = V3(1.5, 1.5, 1.4) + 0.05 * V3(n(rng), n(rng), n(rng));
  for (int i = 0; i < 8; ++i) x.range_bias_m(i) = 0.03 * n(rng);
  x.k_ua = 0.01 * V3(n(rng), n(rng), n(rng));
  x.k_fa = 0.01 * V3(n(rng), n(rng), n(rng));
  x.girdle_m_per_rad = 0.05 * V3(n(rng), n(rng), n(rng));
  x.mount_ua = k::quat_exp<double>(V3(0.05 * V3(n(rng), n(rng), n(rng))));
  x.mount_fa = k::quat_exp<double>(V3(0.05 * V3(n(rng), n(rng), n(rng))));
  return x;
}

/// Central differences of h(x (+) e_i eps) over the error directions.
k::FusionRow<double> numeric_H(const Nom& x, const std::function<double(const Nom&)>& h,
                               double eps = 1e-6) {
  k::FusionRow<double> H;
  for (int i = 0; i < k::kArmFusionN; ++i) {
    k::FusionVec<double> d = k::FusionVec<double>::Zero();
    d(i) = eps;
    H(i) = (h(k::fusion_boxplus(x, d)) - h(k::fusion_boxplus(x, k::FusionVec<double>(-d)))) /
           (2 * eps);
  }
  return H;
}

std::vector<Nom> test_points() {
  std::vector<Nom> pts;
  Nom id;
  id.shoulder_nav_m = V3(1.5, 1.5, 1.4);
  pts.push_back(id);  // identity: arm hanging down
  Nom near = id;      // near the singular point of the rotation parametrisation
  near.q_nav_ua = axis_angle(V3(1, 2, 3), 1e-8);
  near.q_nav_fa = axis_angle(V3(-2, 1, 0.5), 1e-8);
  pts.push_back(near);
  Nom elbow = id;  // forearm axis along the upper arm's x axis (the elbow model's extreme)
  elbow.q_nav_fa = axis_angle(V3::UnitY(), M_PI / 2);
  pts.push_back(elbow);
  std::mt19937 rng(7);
  for (int i = 0; i < 8; ++i) pts.push_back(random_state(rng));
  return pts;
}

TEST(ArmFusionModels, RangeJacobianMatchesFiniteDifferences) {
  const k::ArmParams<double> arm;
  k::UwbAnchor<double> anchor;
  anchor.p_nav_m = V3(3.0, 0.0, 2.5);
  const V3 g_ua(0.4, -1.1, 0.7), g_fa(-0.9, 0.3, 1.6);  // raw gyro, rad/s
  for (const Nom& x : test_points()) {
    for (k::Segment tag : {k::Segment::kUpperArm, k::Segment::kForearm}) {
      for (double age : {0.0, 0.006}) {
        const auto m = k::fusion_range_model(arm, x, tag, 2, anchor, g_ua, g_fa, age, 0.05, 0.05);
        ASSERT_TRUE(m.valid);
        const auto Hn = numeric_H(x, [&](const Nom& xx) {
          return k::fusion_range_model(arm, xx, tag, 2, anchor, g_ua, g_fa, age, 0.05, 0.05)
              .predicted;
        });
        // The bias columns use the first-order Jacobian of the back-rotation (angle ~ |w| age <=
        // 0.012 rad here): relative error ~ angle / 2 on entries of size age * lever (~3e-3).
        for (int i = 0; i < k::kArmFusionN; ++i) {
          const bool bias_col = (i >= I::kBiasUa && i < I::kShoulder);
          EXPECT_NEAR(m.H(i), Hn(i), bias_col ? 5e-5 : 1e-7)
              << "column " << i << " tag " << static_cast<int>(tag) << " age " << age;
        }
      }
    }
  }
}

// A mounting that follows the accelerometer bias (FusionMounting, calibration_pose.hpp): the range
// model's accelerometer-bias columns carry the mounting's share, d h / d dm J, checked against
// central differences through the filter's injection followed by fusion_sync_mounts (what the
// filter does after every update).
TEST(ArmFusionModels, RangeJacobianWithTheMountingOnTheAccelerometerBias) {
  const k::ArmParams<double> arm;
  k::UwbAnchor<double> anchor;
  anchor.p_nav_m = V3(0.0, 3.0, 2.5);
  std::mt19937 rng(21);
  for (int t = 0; t < 6; ++t) {
    Nom x = random_state(rng);
    k::FusionMounting<double> m;
    m.follows_acc_bias = true;
    m.cal_ua = random_quat(rng);
    m.cal_fa = random_quat(rng);
    m.ba_cal_ua = x.ba_ua_m_s2 + V3(0.05, -0.02, 0.03);
    m.ba_cal_fa = x.ba_fa_m_s2 - V3(0.01, 0.04, -0.02);
    m.j_ua = k::mount_tilt_jacobian_acc<double>(V3(1.0, -2.0, 9.5));
    m.j_fa = k::mount_tilt_jacobian_acc<double>(V3(-3.0, 0.5, 9.2));
    k::fusion_sync_mounts(x, m);
    for (k::Segment tag : {k::Segment::kUpperArm, k::Segment::kForearm}) {
      auto h = [&](const Nom& xx) {
        Nom y = xx;
        k::fusion_sync_mounts(y, m);
        return k::fusion_range_model(arm, y, tag, 3, anchor, V3(V3::Zero()), V3(V3::Zero()), 0.0,
                                     0.05, 0.05, false, false, &m)
            .predicted;
      };
      const auto md = k::fusion_range_model(arm, x, tag, 3, anchor, V3(V3::Zero()), V3(V3::Zero()),
                                            0.0, 0.05, 0.05, false, false, &m);
      ASSERT_TRUE(md.valid);
      const auto Hn = numeric_H(x, h);
      for (int i = 0; i < I::kGirdle; ++i)  // the girdle and mounting states are held here
        EXPECT_NEAR(md.H(i), Hn(i), 1e-7) << "column " << i << " tag " << static_cast<int>(tag);
      // The accelerometer-bias columns are not zero: the mounting's share is there.
      EXPECT_GT(md.H.segment<3>(I::kAccBiasUa).norm(), 1e-3);
    }
  }
}

TEST(ArmFusionModels, HumeralElevationAndItsDerivative) {
  Eigen::Matrix<double, 1, 3> d;
  EXPECT_NEAR(k::fusion_humeral_elevation<double>(k::quat_identity<double>(), d), 0.0, 1e-12);
  EXPECT_EQ(d.norm(), 0.0);  // no derivative at the hanging pose (held at zero)
  // Flexion by 70 deg about x, then any rotation about the vertical: elevation 70 deg.
  const Q4 q = k::quat_mul<double>(axis_angle(V3::UnitZ(), 0.9), axis_angle(V3::UnitX(), 1.2217));
  EXPECT_NEAR(k::fusion_humeral_elevation<double>(q, d), 1.2217, 1e-9);
  const double eps = 1e-6;
  for (int i = 0; i < 3; ++i) {
    V3 e = V3::Zero();
    e(i) = eps;
    Eigen::Matrix<double, 1, 3> unused;
    const double hp =
        k::fusion_humeral_elevation<double>(k::quat_mul<double>(k::quat_exp<double>(e), q), unused);
    const double hm = k::fusion_humeral_elevation<double>(
        k::quat_mul<double>(k::quat_exp<double>(V3(-e)), q), unused);
    EXPECT_NEAR(d(i), (hp - hm) / (2 * eps), 1e-7) << i;
  }
  EXPECT_NEAR(d(2), 0.0, 1e-12);  // heading does not change the elevation
  // Through a mounting: the segment's axis a = M^T [0 0 -1] in the unit's frame, so a unit turned
  // on the arm still gives the segment's elevation.
  const Q4 mount = axis_angle(V3(0.2, 1.0, -0.4), 2.1);
  const V3 a = k::quat_rotate<double>(k::quat_conj<double>(mount), V3(0, 0, -1));
  const Q4 q_unit = k::quat_mul<double>(q, mount);
  Eigen::Matrix<double, 1, 3> dm;
  EXPECT_NEAR(k::fusion_humeral_elevation<double>(q_unit, a, dm), 1.2217, 1e-9);
  EXPECT_LT((dm - d).norm(), 1e-9);  // the same nav-frame derivative
}

TEST(ArmFusionModels, RangeModelPredictsTheTagRange) {
  const k::ArmParams<double> arm;
  Nom x;
  x.shoulder_nav_m = arm.shoulder_nav_m;
  x.q_nav_ua = axis_angle(V3::UnitX(), 0.4);
  x.q_nav_fa = axis_angle(V3::UnitX(), 1.2);
  x.range_bias_m(4 + 1) = 0.07;
  k::UwbAnchor<double> anchor;
  anchor.p_nav_m = V3(3.0, 3.0, 0.5);
  const auto pose = k::arm_forward(arm, x.q_nav_ua, x.q_nav_fa);
  const auto m = k::fusion_range_model(arm, x, k::Segment::kForearm, 1, anchor, V3(V3::Zero()),
                                       V3(V3::Zero()), 0.0, 0.05, 0.05);
  ASSERT_TRUE(m.valid);
  EXPECT_NEAR(m.predicted, (pose.tag_fa_m - anchor.p_nav_m).norm() + 0.07, 1e-12);
  EXPECT_DOUBLE_EQ(m.variance, 0.05 * 0.05);
}

// The mounting convention is the simulator's: q_unit = q_seg (x) q_m. With the filter's q the
// unit orientation, fusion_pose puts the joints and units where the segment orientations put them,
// the tags on the units' lever arms, and the range model measures that tag; without mounting and
// girdle it is arm_forward.
TEST(ArmFusionModels, PoseAndRangeModelFollowTheMounting) {
  const k::ArmParams<double> arm;
  std::mt19937 rng(5);
  for (int t = 0; t < 5; ++t) {
    const Q4 q_seg_ua = random_quat(rng), q_seg_fa = random_quat(rng);
    Nom x = random_state(rng);
    x.girdle_m_per_rad.setZero();
    x.q_nav_ua = k::quat_mul<double>(q_seg_ua, x.mount_ua);
    x.q_nav_fa = k::quat_mul<double>(q_seg_fa, x.mount_fa);
    k::ArmParams<double> a = arm;
    a.shoulder_nav_m = x.shoulder_nav_m;
    const auto seg = k::arm_forward(a, q_seg_ua, q_seg_fa);
    const auto p = k::fusion_pose(arm, x, false);
    EXPECT_LT((p.elbow_m - seg.elbow_m).norm(), 1e-12);
    EXPECT_LT((p.wrist_m - seg.wrist_m).norm(), 1e-12);
    EXPECT_LT((p.unit_ua_m - seg.unit_ua_m).norm(), 1e-12);
    EXPECT_LT((p.unit_fa_m - seg.unit_fa_m).norm(), 1e-12);
    const V3 tag_fa = seg.unit_fa_m + k::quat_rotate<double>(x.q_nav_fa, arm.forearm.tag_offset_m);
    EXPECT_LT((p.tag_fa_m - tag_fa).norm(), 1e-12);
    k::UwbAnchor<double> anchor;
    anchor.p_nav_m = V3(0.0, 3.0, 2.5);
    // The mounting is applied whether it is estimated (its columns) or held (none).
    for (bool estimated : {true, false}) {
      const auto m = k::fusion_range_model(arm, x, k::Segment::kForearm, 3, anchor, V3(V3::Zero()),
                                           V3(V3::Zero()), 0.0, 0.05, 0.05, false, estimated);
      ASSERT_TRUE(m.valid);
      EXPECT_NEAR(m.predicted, (tag_fa - anchor.p_nav_m).norm() + x.range_bias_m(4 + 3), 1e-12);
      EXPECT_EQ(m.H.segment<6>(I::kMountUa).norm() > 0, estimated);
    }
    // The identity mounting: arm_forward of the unit orientations.
    Nom y = x;
    y.mount_ua = y.mount_fa = k::quat_identity<double>();
    const auto held = k::fusion_pose(arm, y, false);
    const auto rigid = k::arm_forward(a, x.q_nav_ua, x.q_nav_fa);
    EXPECT_LT((held.tag_fa_m - rigid.tag_fa_m).norm(), 1e-12);
    EXPECT_LT((held.unit_ua_m - rigid.unit_ua_m).norm(), 1e-12);
  }
}

TEST(ArmFusionModels, RangeModelInvalidWithTheTagAtTheAnchor) {
  const k::ArmParams<double> arm;
  Nom x;
  x.shoulder_nav_m = arm.shoulder_nav_m;
  const auto pose = k::arm_forward(arm, x.q_nav_ua, x.q_nav_fa);
  k::UwbAnchor<double> anchor;
  anchor.p_nav_m = pose.tag_ua_m;
  EXPECT_FALSE(k::fusion_range_model(arm, x, k::Segment::kUpperArm, 0, anchor, V3(V3::Zero()),
                                     V3(V3::Zero()), 0.0, 0.05, 0.05)
                   .valid);
}

TEST(ArmFusionModels, TiltJacobianMatchesFiniteDifferences) {
  const V3 f(0.3, -1.2, 9.6), a_lin(0.2, 0.1, -0.3);
  for (const Nom& x : test_points()) {
    for (k::Segment seg : {k::Segment::kUpperArm, k::Segment::kForearm}) {
      for (int c = 0; c < 2; ++c) {
        const auto m = k::fusion_tilt_model(x, seg, f, a_lin, c, 1e-3);
        ASSERT_TRUE(m.valid);
        const auto Hn = numeric_H(x, [&](const Nom& xx) {
          return k::fusion_tilt_model(xx, seg, f, a_lin, c, 1e-3).predicted;
        });
        for (int i = 0; i < k::kArmFusionN; ++i) EXPECT_NEAR(m.H(i), Hn(i), 1e-7) << i;
      }
    }
  }
}

// The windowed updates (aux_period_ticks): the models on the window's nav-frame means, with the
// same nav-frame error applied to every sample of the window, against central differences.
struct WindowSample {
  Q4 q;
  V3 f, a_lin, mag;
};

std::vector<WindowSample> window_samples(unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0, 1);
  std::vector<WindowSample> w;
  Q4 q = random_quat(rng);
  for (int i = 0; i < 5; ++i) {
    q = k::quat_mul<double>(q, axis_angle(V3(n(rng), n(rng), n(rng)), 0.05));  // a moving arm
    WindowSample s;
    s.q = q;
    s.f = k::quat_to_rotmat<double>(q).transpose() * V3(0, 0, 9.81) +
          0.3 * V3(n(rng), n(rng), n(rng));
    s.a_lin = 0.2 * V3(n(rng), n(rng), n(rng));
    s.mag = k::quat_to_rotmat<double>(q).transpose() * V3(0.0, 28.7, -41.0) +
            V3(n(rng), n(rng), n(rng));
    w.push_back(s);
  }
  return w;
}

TEST(ArmFusionModels, WindowMeanModelsMatchFiniteDifferences) {
  const V3 ba(0.05, -0.1, 0.08), bm(1.0, -2.0, 0.5);
  for (unsigned seed : {1u, 2u, 3u}) {
    const auto win = window_samples(seed);
    // Means at the error e = (dth, db): dth on every sample's orientation, db on the bias.
    auto means = [&](const V3& dth, const V3& db, bool mag, V3& w, V3& v, Eigen::Matrix3d& C) {
      w.setZero();
      v.setZero();
      C.setZero();
      for (const WindowSample& s : win) {
        const Eigen::Matrix3d Ck =
            k::quat_to_rotmat<double>(k::quat_mul<double>(k::quat_exp<double>(dth), s.q));
        const V3 wk = Ck * (mag ? V3(s.mag - bm - db) : V3(s.f - ba - db));
        w += wk;
        v += mag ? wk : V3(wk - s.a_lin);
        C += Ck;
      }
      w /= static_cast<double>(win.size());
      v /= static_cast<double>(win.size());
      C /= static_cast<double>(win.size());
    };
    V3 w, v;
    Eigen::Matrix3d C;
    const double eps = 1e-6;
    for (k::Segment seg : {k::Segment::kUpperArm, k::Segment::kForearm}) {
      for (int c = 0; c < 3; ++c) {  // 0, 1: tilt components; 2: heading
        const bool mag = c == 2;
        means(V3::Zero(), V3::Zero(), mag, w, v, C);
        const auto m = mag ? k::fusion_heading_model_nav(seg, w, C, 1e-2)
                           : k::fusion_tilt_model_nav(seg, w, v, C, c, 1e-3);
        ASSERT_TRUE(m.valid);
        auto pred = [&](const V3& dth, const V3& db) {
          V3 ww, vv;
          Eigen::Matrix3d CC;
          means(dth, db, mag, ww, vv, CC);
          return mag ? k::fusion_heading_model_nav(seg, ww, CC, 1e-2).predicted
                     : k::fusion_tilt_model_nav(seg, ww, vv, CC, c, 1e-3).predicted;
        };
        const int a = I::att(seg), b = mag ? I::mag_bias(seg) : I::acc_bias(seg);
        for (int i = 0; i < 3; ++i) {
          const V3 d = V3::Unit(i) * eps;
          const double dn_att = (pred(d, V3::Zero()) - pred(-d, V3::Zero())) / (2 * eps);
          const double dn_b = (pred(V3::Zero(), d) - pred(V3::Zero(), -d)) / (2 * eps);
          // Heading: only the z attitude column is the model's (x and y left zero on purpose).
          if (!mag || i == 2) {
            EXPECT_NEAR(m.H(a + i), dn_att, 1e-7) << c << " att " << i;
          }
          EXPECT_NEAR(m.H(b + i), dn_b, 1e-7) << c << " bias " << i;
        }
      }
    }
  }
}

TEST(ArmFusionModels, TiltModelIsZeroForTheTrueOrientation) {
  const Q4 q = axis_angle(V3(1, 2, -1), 0.9);
  Nom x;
  x.q_nav_fa = q;
  const V3 f = k::quat_to_rotmat<double>(q).transpose() * V3(0, 0, 9.81);
  for (int c = 0; c < 2; ++c)
    EXPECT_NEAR(k::fusion_tilt_model(x, k::Segment::kForearm, f, V3(V3::Zero()), c, 1.0).predicted,
                0.0, 1e-12);
}

TEST(ArmFusionModels, HeadingJacobianMatchesFiniteDifferences) {
  // The attitude part is the z column only (the magnetometer must not tilt the estimate): that
  // column and the hard-iron columns must be exact, the attitude x and y columns are zero.
  const V3 m_nav(0.0, 28.7, -41.0);
  for (const Nom& x : test_points()) {
    for (k::Segment seg : {k::Segment::kUpperArm, k::Segment::kForearm}) {
      // A field sample consistent with a heading error of 0.1 rad, plus the state's hard iron.
      const V3 mag = k::quat_to_rotmat<double>(x.q(seg)).transpose() *
                         (k::quat_to_rotmat<double>(axis_angle(V3::UnitZ(), 0.1)) * m_nav) +
                     x.bm(seg);
      const auto m = k::fusion_heading_model(x, seg, mag, 1e-2);
      ASSERT_TRUE(m.valid);
      EXPECT_NEAR(m.predicted, -0.1, 1e-12);
      const auto Hn = numeric_H(
          x, [&](const Nom& xx) { return k::fusion_heading_model(xx, seg, mag, 1e-2).predicted; });
      const int a = I::att(seg), b = I::mag_bias(seg);
      EXPECT_NEAR(m.H(a + 2), Hn(a + 2), 1e-7);
      for (int i = 0; i < 3; ++i) EXPECT_NEAR(m.H(b + i), Hn(b + i), 1e-7) << i;
      for (int i = 0; i < k::kArmFusionN; ++i) {
        if (i != a + 2 && (i < b || i >= b + 3)) {
          EXPECT_EQ(m.H(i), 0.0) << i;
        }
      }
    }
  }
}

TEST(ArmFusionModels, ElbowJacobianMatchesFiniteDifferences) {
  const V3 j1 = V3(0.9, -0.3, 0.2).normalized(), j2 = V3(0.1, 0.2, 1.0).normalized();
  for (const Nom& x : test_points()) {
    const auto m = k::fusion_elbow_model(x, j1, j2, 0.13, 1e-3);
    ASSERT_TRUE(m.valid);
    const auto Hn = numeric_H(
        x, [&](const Nom& xx) { return k::fusion_elbow_model(xx, j1, j2, 0.13, 1e-3).predicted; });
    for (int i = 0; i < k::kArmFusionN; ++i) EXPECT_NEAR(m.H(i), Hn(i), 1e-7) << i;
  }
}

// Two axes in any direction of the unit frames (the units turned on the arm, a carrying angle):
// j1^T M j2 stays at its value in the neutral pose for every flexion about j1 and pronation about
// j2, and a rotation about neither is seen.
TEST(ArmFusionModels, ElbowConstraintHoldsForHingeAndPronationOnly) {
  std::mt19937 rng(3);
  for (int t = 0; t < 4; ++t) {
    const V3 j1 = random_quat(rng).head<3>().normalized();
    const V3 j2 = random_quat(rng).head<3>().normalized();
    const Q4 m0 = random_quat(rng);  // the units' relative orientation in the neutral pose
    const double c = j1.dot(k::quat_rotate<double>(m0, j2));
    const Q4 q_ua = random_quat(rng);
    Nom x;
    x.q_nav_ua = q_ua;
    for (double flex : {0.0, 0.7, 2.2}) {
      for (double pron : {-1.0, 0.0, 1.3}) {
        x.q_nav_fa = k::quat_mul(k::quat_mul(k::quat_mul(q_ua, axis_angle(j1, flex)), m0),
                                 axis_angle(j2, pron));
        EXPECT_NEAR(k::fusion_elbow_model(x, j1, j2, c, 1.0).predicted, 0.0, 1e-12);
      }
    }
    // A bend about j1 x j2' (the third direction, varus/valgus), which the elbow cannot do.
    const V3 n = j1.cross(k::quat_rotate<double>(m0, j2)).normalized();
    x.q_nav_fa = k::quat_mul(k::quat_mul(q_ua, axis_angle(n, 0.2)), m0);
    EXPECT_GT(std::abs(k::fusion_elbow_model(x, j1, j2, c, 1.0).predicted), 0.05);
  }
}

// Propagation: F = I + G with d dth / d db = -C dt and d dth / d dk = -C diag(w - b) dt, against
// central differences of one propagation through boxplus/boxminus. The blocks are taken at the
// start orientation (first order), so they differ from the exact ones by O(|w| dt) relative:
// 2e-4 absolute at |w| <= 2 rad/s and dt = 0.01 s, against entries of 1e-2 (a missing or wrong-sign
// block fails by 50x).
TEST(ArmFusionModels, PropagationTransitionMatchesFiniteDifferences) {
  std::mt19937 rng(11);
  std::normal_distribution<double> n(0, 1);
  const k::ArmParams<double> arm{};
  const k::ArmFusionParams<double> prm{};
  for (int t = 0; t < 6; ++t) {
    const Nom x = random_state(rng);
    const V3 g_ua = V3(n(rng), n(rng), n(rng)).normalized() * 2.0;
    const V3 g_fa = V3(n(rng), n(rng), n(rng)).normalized() * 1.5;
    auto step = [&](const Nom& x0, k::ArmFusionTransition<double>* F) {
      k::ArmFusion<double> f(arm, prm);
      f.state().x = x0;
      f.state().gyr_prev_ua_rad_s = g_ua;
      f.state().gyr_prev_fa_rad_s = g_fa;
      f.state().has_prev_gyr = true;
      f.propagate(g_ua, g_fa, F);
      return f.state().x;
    };
    k::ArmFusionTransition<double> F;
    const Nom x1 = step(x, &F);
    k::FusionMat<double> Fa = k::FusionMat<double>::Identity();
    Fa.block<3, 3>(I::kAttUa, I::kBiasUa) = F.F_att_bias_ua;
    Fa.block<3, 3>(I::kAttFa, I::kBiasFa) = F.F_att_bias_fa;
    Fa.block<3, 3>(I::kAttUa, I::kGyrScaleUa) = F.F_att_scale_ua;
    Fa.block<3, 3>(I::kAttFa, I::kGyrScaleFa) = F.F_att_scale_fa;
    EXPECT_GT(F.F_att_scale_ua.norm(), 1e-2);
    const double eps = 1e-6;
    for (int i = 0; i < k::kArmFusionN; ++i) {
      k::FusionVec<double> d = k::FusionVec<double>::Zero();
      d(i) = eps;
      const k::FusionVec<double> col =
          (k::fusion_boxminus(step(k::fusion_boxplus(x, d), nullptr), x1) -
           k::fusion_boxminus(step(k::fusion_boxplus(x, k::FusionVec<double>(-d)), nullptr), x1)) /
          (2 * eps);
      for (int r = 0; r < k::kArmFusionN; ++r) EXPECT_NEAR(col(r), Fa(r, i), 2e-4) << r << "," << i;
    }
  }
}

TEST(ArmFusionModels, BlockwiseCovariancePropagationIsFPFtPlusQ) {
  std::mt19937 rng(13);
  std::normal_distribution<double> n(0, 1);
  const k::ArmParams<double> arm{};
  constexpr int N = k::kArmFusionN;
  // scale, girdle and mounting; scale and girdle; scale only; neither; scale and mounting (the
  // held girdle inside the active block)
  for (const int variant : {0, 1, 2, 3, 4}) {
    const bool scale = variant != 3, girdle = variant <= 1, mount = variant == 0 || variant == 4;
    k::ArmFusionParams<double> prm{};
    prm.estimate_gyr_scale = scale;
    prm.estimate_girdle = girdle;
    prm.estimate_mount = mount;
    k::ArmFusion<double> f(arm, prm);
    f.state().x = random_state(rng);
    f.state().gyr_prev_ua_rad_s = V3(0.3, -1.0, 0.5);
    f.state().gyr_prev_fa_rad_s = V3(-0.2, 0.4, 1.1);
    f.state().has_prev_gyr = true;
    Eigen::Matrix<double, N, N> A;
    for (int i = 0; i < N; ++i)
      for (int j = 0; j < N; ++j) A(i, j) = n(rng);
    k::FusionMat<double> P0 = A * A.transpose() * 0.01;
    P0 = (P0 + P0.transpose()).eval() * 0.5;  // exactly symmetric, as the filter keeps P
    if (!scale) {  // what the filter holds without scale estimation: zero scale rows and columns
      P0.middleRows<6>(I::kGyrScaleUa).setZero();
      P0.middleCols<6>(I::kGyrScaleUa).setZero();
    }
    if (!girdle) {  // held: zero rows and columns, which the propagation leaves out
      P0.middleRows<3>(I::kGirdle).setZero();
      P0.middleCols<3>(I::kGirdle).setZero();
    }
    if (!mount) {
      P0.middleRows<6>(I::kMountUa).setZero();
      P0.middleCols<6>(I::kMountUa).setZero();
    }
    f.state().P = P0;
    // Q: the diagonal the propagation adds, measured on a zero P.
    k::ArmFusion<double> fq(arm, prm);
    fq.state() = f.state();
    fq.state().P.setZero();
    fq.propagate(V3(0.5, 0.2, -0.7), V3(1.0, -0.3, 0.2));
    k::ArmFusionTransition<double> F;
    f.propagate(V3(0.5, 0.2, -0.7), V3(1.0, -0.3, 0.2), &F);
    k::FusionMat<double> Fa = k::FusionMat<double>::Identity();
    Fa.block<3, 3>(I::kAttUa, I::kBiasUa) = F.F_att_bias_ua;
    Fa.block<3, 3>(I::kAttFa, I::kBiasFa) = F.F_att_bias_fa;
    Fa.block<3, 3>(I::kAttUa, I::kGyrScaleUa) = F.F_att_scale_ua;
    Fa.block<3, 3>(I::kAttFa, I::kGyrScaleFa) = F.F_att_scale_fa;
    const k::FusionMat<double> want = Fa * P0 * Fa.transpose() + fq.state().P;
    EXPECT_LT((f.state().P - want).norm(), 1e-14 * want.norm()) << variant;
    EXPECT_EQ((f.state().P - f.state().P.transpose()).norm(), 0.0) << variant;
    // Q itself: diagonal, the attitude's angle random walk positive.
    const k::FusionMat<double>& Q = fq.state().P;
    EXPECT_EQ((Q - k::FusionMat<double>(Q.diagonal().asDiagonal())).norm(), 0.0);
    EXPECT_GT(Q(I::kAttUa, I::kAttUa), 0.0);
    EXPECT_EQ(Q(I::kMountUa, I::kMountUa) > 0.0, mount) << variant;  // held: no noise either
  }
}

TEST(ArmFusionModels, QuatLogInvertsExpForEitherSign) {
  // Against axis_angle (not quat_exp alone): 0.9 rad about (1, 2, -1) is that vector.
  const V3 axis = V3(1, 2, -1).normalized();
  const Q4 q = axis_angle(V3(1, 2, -1), 0.9);
  EXPECT_LT((k::quat_log<double>(q) - 0.9 * axis).norm(), 1e-12);
  EXPECT_LT((k::quat_log<double>(Q4(-q)) - 0.9 * axis).norm(), 1e-12);
  // Past pi the shorter way: 2 pi - 3.5 rad about -axis.
  const Q4 far = axis_angle(V3(1, 2, -1), 3.5);
  EXPECT_LT((k::quat_log<double>(far) + (2 * M_PI - 3.5) * axis).norm(), 1e-12);
  const V3 phi(0.3, -0.2, 0.5);
  EXPECT_LT((k::quat_log<double>(k::quat_exp<double>(phi)) - phi).norm(), 1e-8);
  EXPECT_EQ(k::quat_log<double>(Q4(1, 0, 0, 0)), V3::Zero());
}

TEST(ArmFusionModels, BoxplusAndBoxminusAreInverses) {
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0, 1);
  for (int t = 0; t < 20; ++t) {
    const Nom x = random_state(rng);
    k::FusionVec<double> d;
    for (int i = 0; i < k::kArmFusionN; ++i) d(i) = 0.1 * n(rng);
    const k::FusionVec<double> back = k::fusion_boxminus(k::fusion_boxplus(x, d), x);
    EXPECT_LT((back - d).norm(), 1e-6);  // the series Exp: < 1e-8 per component at 0.3 rad
  }
}

}  // namespace
