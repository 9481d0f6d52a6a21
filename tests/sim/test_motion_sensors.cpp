// The simulated paper experiment: motions within human ranges, stillness first, periodic; sensor
// models consistent with the truth (ideal profile) and with their datasheet noise (paper profile);
// reproducible by seed.
#include <gtest/gtest.h>

#include <cmath>

#include "bracelet/kernels/madgwick.hpp"
#include "bracelet/kernels/quaternion.hpp"
#include "sim/motion.hpp"
#include "sim/simulator.hpp"

namespace sim = bracelet::hostsim::sim;
namespace k = bracelet::kernels;
using V3 = Eigen::Vector3d;

namespace {
sim::SimProfile short_profile(const char* name, double motion_s) {
  sim::SimProfile p;
  EXPECT_TRUE(sim::profile_by_name(name, p));
  p.motion.motion_s = motion_s;
  return p;
}
double angle_between(const Eigen::Vector4d& a, const Eigen::Vector4d& b) {
  return 2.0 * std::acos(std::min(1.0, std::abs(a.dot(b))));
}
}  // namespace

TEST(SimMotion, StillFirstThenHumanRangesAndPeriodic) {
  for (int m = 1; m <= 3; ++m) {
    sim::MotionParams mp;
    mp.motion = m;
    const auto a0 = sim::motion_angles(mp, 1.0);
    EXPECT_EQ(a0.sh_flex_rad, 0.0);
    EXPECT_EQ(a0.el_flex_rad, 0.0);
    double max_rate = 0, prev_flex = 0, prev_el = 0;
    for (double t = 0; t <= mp.total_s(); t += 0.01) {
      const auto a = sim::motion_angles(mp, t);
      EXPECT_GE(a.sh_flex_rad, -0.01);
      EXPECT_LE(a.sh_flex_rad, 90 * M_PI / 180);
      EXPECT_LE(std::abs(a.sh_abd_rad), 90 * M_PI / 180);
      EXPECT_LE(std::abs(a.sh_rot_rad), 45 * M_PI / 180);
      EXPECT_GE(a.el_flex_rad, -0.01);
      EXPECT_LE(a.el_flex_rad, 145 * M_PI / 180);
      if (t > 0) {
        max_rate = std::max({max_rate, std::abs(a.sh_flex_rad - prev_flex) / 0.01,
                             std::abs(a.el_flex_rad - prev_el) / 0.01});
      }
      prev_flex = a.sh_flex_rad;
      prev_el = a.el_flex_rad;
    }
    EXPECT_GT(max_rate, 20 * M_PI / 180);   // it moves
    EXPECT_LT(max_rate, 200 * M_PI / 180);  // at human speed
    const double period = m == 1 ? 4.0 : 5.0;
    const auto a1 = sim::motion_angles(mp, 20.0), a2 = sim::motion_angles(mp, 20.0 + period);
    EXPECT_NEAR(a1.sh_flex_rad, a2.sh_flex_rad, 1e-9);
    EXPECT_NEAR(a1.sh_abd_rad, a2.sh_abd_rad, 1e-9);
    EXPECT_NEAR(a1.el_flex_rad, a2.el_flex_rad, 1e-9);
  }
}

TEST(SimSensors, IdealGyroIntegratesToTheReferenceAndRangesMatchTheTag) {
  // Simulated at 200 Hz: RK4 over 10 ms steps with the odd samples as the exact mid-point rates
  // reproduces the reference orientation (the simulator's gyro is the true body rate at its time).
  sim::SimProfile p = short_profile("ideal", 10.0);
  p.imu_rate_hz = 200.0;
  const auto rec = sim::simulate(p, 3, 1);
  ASSERT_EQ(rec.imu_fa.size(), rec.reference.size());
  k::Quat<double> q = rec.reference.front().q_nav_fa;
  double worst = 0;
  for (std::size_t i = 2; i < rec.imu_fa.size(); i += 2) {
    q = k::quat_normalized<double>(k::rk4_step<double>(q, rec.imu_fa[i - 2].gyr_rad_s,
                                                       rec.imu_fa[i - 1].gyr_rad_s,
                                                       rec.imu_fa[i].gyr_rad_s, 0.01));
    worst = std::max(worst, angle_between(q, rec.reference[i].q_nav_fa));
  }
  EXPECT_LT(worst, 0.01 * M_PI / 180);  // measured 0.0012 deg over 13 s
  // At rest the specific force is +g along the body z (arm hanging, segment = nav frame).
  EXPECT_NEAR(rec.imu_ua.front().acc_m_s2.z(), 9.81, 1e-6);
  // Ranges are distances from the tag (unit + C(q) tag offset) to the anchor.
  for (std::size_t j = 0; j < rec.uwb_fa.size(); j += 37) {
    const auto& r = rec.uwb_fa[j];
    const auto idx = static_cast<std::size_t>(std::lround(r.t_s * 200.0));
    if (std::abs(static_cast<double>(idx) * 0.005 - r.t_s) > 1e-9)
      continue;  // only ranges on a tick
    const auto& ref = rec.reference[idx];
    const V3 tag = ref.p_fa_m + k::quat_rotate<double>(ref.q_nav_fa, rec.arm.forearm.tag_offset_m);
    EXPECT_NEAR(r.range_m,
                (tag - rec.anchors[static_cast<std::size_t>(r.anchor - 1)].p_nav_m).norm(), 1e-9);
  }
}

TEST(SimSensors, PaperProfileNoiseMatchesTheDatasheetFigures) {
  const sim::SimProfile p = short_profile("paper", 1.0);
  const auto rec = sim::simulate(p, 1, 5);
  // Still period (3 s): sample std of the gyro = 0.01 dps/sqrt(Hz) * sqrt(41 Hz) = 1.12e-3 rad/s.
  V3 mean = V3::Zero(), sq = V3::Zero();
  int n = 0;
  for (const auto& r : rec.imu_ua) {
    if (r.t_s > 2.9) break;
    mean += r.gyr_rad_s;
    sq += r.gyr_rad_s.cwiseProduct(r.gyr_rad_s);
    ++n;
  }
  mean /= n;
  const V3 sd = (sq / n - mean.cwiseProduct(mean)).cwiseSqrt();
  const double expect = 0.01 * M_PI / 180 * std::sqrt(41.0);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(sd(i), expect, 0.25 * expect);
  // The turn-on bias is there (sigma 5/3 dps): not all three axes within 0.05 dps of zero.
  EXPECT_GT(mean.cwiseAbs().maxCoeff(), 0.05 * M_PI / 180);
  // Quantisation: gyro on the 1/65.5 dps grid, magnetometer on the 0.15 uT grid.
  const double lsb = M_PI / 180 / 65.5;
  EXPECT_NEAR(rec.imu_ua[10].gyr_rad_s.x() / lsb, std::round(rec.imu_ua[10].gyr_rad_s.x() / lsb),
              1e-6);
  EXPECT_NEAR(rec.imu_ua[10].mag_uT.y() / 0.15, std::round(rec.imu_ua[10].mag_uT.y() / 0.15), 1e-6);
}

TEST(SimSensors, SaturationClampsAtFullScale) {
  sim::SimProfile p = short_profile("ideal", 10.0);
  p.gyro.full_scale = 0.2;  // rad/s, far below the motion's rates
  const auto rec = sim::simulate(p, 2, 1);
  double mx = 0;
  for (const auto& r : rec.imu_fa) mx = std::max(mx, r.gyr_rad_s.cwiseAbs().maxCoeff());
  EXPECT_DOUBLE_EQ(mx, 0.2);
}

TEST(SimSensors, SeededAndReproducible) {
  const sim::SimProfile p = short_profile("paper", 2.0);
  const auto a = sim::simulate(p, 2, 7), b = sim::simulate(p, 2, 7), c = sim::simulate(p, 2, 8);
  ASSERT_EQ(a.imu_ua.size(), b.imu_ua.size());
  ASSERT_EQ(a.uwb_fa.size(), b.uwb_fa.size());
  for (std::size_t i = 0; i < a.imu_ua.size(); ++i) {
    EXPECT_EQ(a.imu_ua[i].gyr_rad_s, b.imu_ua[i].gyr_rad_s);
    EXPECT_EQ(a.imu_fa[i].mag_uT, b.imu_fa[i].mag_uT);
  }
  for (std::size_t i = 0; i < a.uwb_fa.size(); ++i)
    EXPECT_EQ(a.uwb_fa[i].range_m, b.uwb_fa[i].range_m);
  EXPECT_NE(a.imu_ua[5].gyr_rad_s, c.imu_ua[5].gyr_rad_s);
}

TEST(SimSensors, OptionsMoveTheUnitsOffTheRigidModel) {
  // paper-real: mounting error, soft tissue and shoulder sway; the reference units then leave the
  // rigid arm's spheres, which the ideal profile keeps exactly.
  const sim::SimProfile ideal = short_profile("ideal", 10.0),
                        real = short_profile("paper-real", 10.0);
  const auto ri = sim::simulate(ideal, 1, 3), rr = sim::simulate(real, 1, 3);
  const double r0 = ideal.arm.upper_arm.offset_m.norm();
  double dev_i = 0, dev_r = 0;
  for (std::size_t i = 0; i < ri.reference.size(); ++i) {
    dev_i =
        std::max(dev_i, std::abs((ri.reference[i].p_ua_m - ideal.arm.shoulder_nav_m).norm() - r0));
    dev_r =
        std::max(dev_r, std::abs((rr.reference[i].p_ua_m - real.arm.shoulder_nav_m).norm() - r0));
  }
  EXPECT_LT(dev_i, 1e-12);
  EXPECT_GT(dev_r, 0.005);
}

TEST(SimSensors, ShoulderGirdleRaisesTheShoulderWithElevation) {
  sim::SimProfile rigid = short_profile("ideal", 10.0);
  sim::SimProfile girdle = rigid;
  girdle.options.shoulder_girdle_m_per_rad = 0.05;
  const auto a = sim::simulate(rigid, 1, 1), b = sim::simulate(girdle, 1, 1);
  // Still (no elevation): identical; in motion the upper-arm unit is higher by up to ~5 cm.
  EXPECT_NEAR((a.reference[100].p_ua_m - b.reference[100].p_ua_m).norm(), 0.0, 1e-12);
  double max_dz = 0;
  for (std::size_t i = 0; i < a.reference.size(); ++i)
    max_dz = std::max(max_dz, b.reference[i].p_ua_m.z() - a.reference[i].p_ua_m.z());
  EXPECT_GT(max_dz, 0.03);
  EXPECT_LT(max_dz, 0.07);
}
