#include "sim/motion.hpp"

#include <algorithm>
#include <cmath>

#include "bracelet/kernels/quaternion.hpp"

namespace bracelet::hostsim::sim {

namespace {
constexpr double kDeg = M_PI / 180.0;

// 0 before the ramp, smooth (C2, quintic smoothstep) to 1 over ramp_s.
double envelope(const MotionParams& m, double t) {
  if (t <= m.still_s) return 0.0;
  if (m.ramp_s <= 0.0) return 1.0;
  const double x = std::min(1.0, (t - m.still_s) / m.ramp_s);
  return x * x * x * (10.0 - 15.0 * x + 6.0 * x * x);
}
}  // namespace

Eigen::Vector4d quat_axis_angle(const Eigen::Vector3d& axis, double angle_rad) {
  const Eigen::Vector3d a = axis.normalized() * std::sin(angle_rad / 2.0);
  return Eigen::Vector4d(std::cos(angle_rad / 2.0), a.x(), a.y(), a.z());
}

JointAngles motion_angles(const MotionParams& m, double t_s) {
  const double t =
      std::max(t_s, 0.0);  // no clamp at the end: the recording stops, the motion does not
  const double e = envelope(m, t) * m.amplitude_scale;
  const double tm = std::max(0.0, t - m.still_s);
  double period = m.period_s;
  if (period <= 0) period = m.motion == 1 ? 4.0 : 5.0;
  const double ph = 2.0 * M_PI * tm / period;
  JointAngles a;
  // Ranges and speeds: flexion 0-80 deg, abduction 0-70 deg, rotation +-35 deg, elbow 10-110 deg;
  // peak joint rates 40-110 deg/s, within daily-living arm motion (e.g. Rosen et al. 2005: up to
  // ~200 deg/s).
  switch (m.motion) {
    case 1:  // shoulder flexion/extension + abduction/adduction: the arm's tip on a circle (a cone)
      a.sh_flex_rad = e * (35.0 + 30.0 * std::sin(ph)) * kDeg;
      a.sh_abd_rad = e * (30.0 + 30.0 * std::cos(ph)) * kDeg;
      a.el_flex_rad = e * 10.0 * kDeg;  // nearly straight
      break;
    case 2:  // shoulder abduction/adduction, internal/external rotation, elbow flexion/extension
      a.sh_abd_rad = e * (35.0 + 30.0 * std::sin(ph)) * kDeg;
      a.sh_rot_rad = e * (30.0 * std::sin(ph + M_PI / 3.0)) * kDeg;
      a.el_flex_rad = e * (55.0 + 45.0 * std::sin(ph - M_PI / 4.0)) * kDeg;
      a.sh_flex_rad = e * 10.0 * kDeg;
      a.el_pron_rad = e * m.pronation_deg * std::sin(ph + M_PI / 6.0) * kDeg;
      break;
    default:  // 3: shoulder flexion/extension, internal/external rotation, elbow flexion/extension
      a.sh_flex_rad = e * (40.0 + 35.0 * std::sin(ph)) * kDeg;
      a.sh_rot_rad = e * (25.0 * std::sin(ph + M_PI / 2.0)) * kDeg;
      a.el_flex_rad = e * (60.0 + 45.0 * std::sin(ph + M_PI / 4.0)) * kDeg;
      a.sh_abd_rad = e * 10.0 * kDeg;
      a.el_pron_rad = e * m.pronation_deg * std::sin(ph - M_PI / 3.0) * kDeg;
      break;
  }
  return a;
}

void joint_orientations(const JointAngles& a, Eigen::Vector4d& q_nav_ua, Eigen::Vector4d& q_nav_fa,
                        const ElbowAxes& axes) {
  namespace k = kernels;
  const Eigen::Vector3d ex = Eigen::Vector3d::UnitX(), ey = Eigen::Vector3d::UnitY(),
                        ez = Eigen::Vector3d::UnitZ();
  const k::Quat<double> qf = quat_axis_angle(ex, a.sh_flex_rad),
                        qa = quat_axis_angle(-ey, a.sh_abd_rad),
                        qr = quat_axis_angle(ez, a.sh_rot_rad),
                        qe = quat_axis_angle(axes.flexion_ua, a.el_flex_rad),
                        qp = quat_axis_angle(axes.pronation_fa, a.el_pron_rad);
  q_nav_ua = k::quat_mul(k::quat_mul(qf, qa), qr);
  q_nav_fa = k::quat_mul(k::quat_mul(q_nav_ua, qe), qp);
}

}  // namespace bracelet::hostsim::sim
