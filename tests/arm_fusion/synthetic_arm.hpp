// A tiny synthetic arm motion for the arm_fusion tests (independent of host-sim's simulator):
// smooth joint angles, exact gyro (body rate by central difference of the orientation), specific
// force (second difference of the unit position), magnetometer, and UWB ranges with per-anchor
// bias, noise and optional NLOS outliers, each range at its own time.
#pragma once

#include <cmath>
#include <random>
#include <vector>

#include "bracelet/kernels/arm_model.hpp"
#include "bracelet/kernels/quaternion.hpp"

namespace bracelet::test {

namespace k = kernels;
using V3 = Eigen::Vector3d;
using Q4 = Eigen::Vector4d;

inline Q4 axis_angle(const V3& axis, double a) {
  const V3 u = axis.normalized() * std::sin(a / 2);
  return Q4(std::cos(a / 2), u(0), u(1), u(2));
}

struct SynthArm {
  k::ArmParams<double> arm;
  V3 anchors[4] = {V3(0, 0, 0.5), V3(3, 3, 0.5), V3(3, 0, 2.5), V3(0, 3, 2.5)};
  double range_bias[2][4] = {{0.02, -0.03, 0.01, 0.04}, {-0.02, 0.03, 0.0, -0.01}};
  double g = 9.81;
  V3 b_nav = 50.0 * V3(0, std::cos(55 * M_PI / 180), -std::sin(55 * M_PI / 180));
  V3 gyr_bias[2] = {V3(0.01, -0.02, 0.015), V3(-0.01, 0.005, 0.02)};
  /// A third degree of freedom the elbow does not have (varus/valgus about the forearm's y axis,
  /// [rad] amplitude): a joint that contradicts the two-axis model, or a strap that slips. 0: none.
  double valgus_rad = 0.0;

  void orient(double t, Q4& q_ua, Q4& q_fa) const {
    const double s = t < 1.0 ? 0.0 : t - 1.0;  // 1 s still, then the motion
    const double ramp = std::min(1.0, s / 1.0);
    const double flex = ramp * 0.6 * std::sin(2 * M_PI * s / 4.0) + 0.5 * ramp;
    const double abd = ramp * 0.4 * std::cos(2 * M_PI * s / 4.0);
    const double rot = ramp * 0.3 * std::sin(2 * M_PI * s / 5.0);
    const double elbow = ramp * (0.8 + 0.6 * std::sin(2 * M_PI * s / 3.0));
    const double pron = ramp * 0.5 * std::sin(2 * M_PI * s / 6.0);
    q_ua = k::quat_mul(k::quat_mul(axis_angle(V3::UnitX(), flex), axis_angle(V3::UnitY(), -abd)),
                       axis_angle(V3::UnitZ(), rot));
    q_fa = k::quat_mul(k::quat_mul(q_ua, axis_angle(V3::UnitX(), elbow)),
                       axis_angle(V3::UnitZ(), pron));
    if (valgus_rad != 0.0)
      q_fa = k::quat_mul(q_fa,
                         axis_angle(V3::UnitY(), ramp * valgus_rad * std::sin(2 * M_PI * s / 2.3)));
  }
  k::ArmPose<double> pose(double t) const {
    Q4 a, b;
    orient(t, a, b);
    return k::arm_forward(arm, a, b);
  }
  Q4 q(double t, int seg) const {
    Q4 a, b;
    orient(t, a, b);
    return seg == 0 ? a : b;
  }
  V3 gyr_true(double t, int seg) const {
    const double h = 1e-5;
    const Q4 dq = k::quat_mul(k::quat_conj(q(t - h, seg)), q(t + h, seg));
    return 2.0 * V3(dq(1), dq(2), dq(3)) / (2 * h);
  }
  V3 acc_true(double t, int seg) const {
    const double h = 1e-3;
    auto p = [&](double tt) { return seg == 0 ? pose(tt).unit_ua_m : pose(tt).unit_fa_m; };
    const V3 a = (p(t + h) - 2 * p(t) + p(t - h)) / (h * h);
    return k::quat_to_rotmat<double>(q(t, seg)).transpose() * (a + V3(0, 0, g));
  }
  V3 mag_true(double t, int seg) const {
    return k::quat_to_rotmat<double>(q(t, seg)).transpose() * b_nav;
  }
  V3 tag(double t, int seg) const { return seg == 0 ? pose(t).tag_ua_m : pose(t).tag_fa_m; }
};

struct SynthRange {
  double t_s;
  int tag, anchor;
  double range_m;
};

struct SynthData {
  std::vector<double> t;
  std::vector<V3> gyr[2], acc[2], mag[2];
  std::vector<SynthRange> ranges;
};

/// seconds at 100 Hz; noise: gyro white noise sigma [rad/s], acc [m/s^2], range [m]; nlos_p:
/// fraction of ranges with a U(0.3, 3) m excess.
inline SynthData synth_data(const SynthArm& s, double seconds, unsigned seed, double gyr_sigma,
                            double acc_sigma, double range_sigma, double nlos_p) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  SynthData d;
  const int n = static_cast<int>(seconds * 100) + 1;
  for (int i = 0; i < n; ++i) {
    const double t = i * 0.01;
    d.t.push_back(t);
    for (int seg = 0; seg < 2; ++seg) {
      d.gyr[seg].push_back(s.gyr_true(t, seg) + s.gyr_bias[seg] +
                           gyr_sigma * V3(n01(rng), n01(rng), n01(rng)));
      d.acc[seg].push_back(s.acc_true(t, seg) + acc_sigma * V3(n01(rng), n01(rng), n01(rng)));
      d.mag[seg].push_back(s.mag_true(t, seg) + 0.3 * V3(n01(rng), n01(rng), n01(rng)));
    }
  }
  // DS-TWR rounds at 10 Hz, anchors 7 ms apart, forearm 50 ms after the upper arm.
  for (double tr = 0.1; tr + 0.03 < seconds; tr += 0.1) {
    for (int tag = 0; tag < 2; ++tag) {
      for (int a = 0; a < 4; ++a) {
        const double t = tr + tag * 0.05 + a * 0.007;
        double r =
            (s.tag(t, tag) - s.anchors[a]).norm() + s.range_bias[tag][a] + range_sigma * n01(rng);
        if (u01(rng) < nlos_p) r += 0.3 + 2.7 * u01(rng);
        d.ranges.push_back(SynthRange{t, tag, a, r});
      }
    }
  }
  std::sort(d.ranges.begin(), d.ranges.end(),
            [](const SynthRange& a, const SynthRange& b) { return a.t_s < b.t_s; });
  return d;
}

}  // namespace bracelet::test
