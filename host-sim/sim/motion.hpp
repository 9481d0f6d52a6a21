// The paper's motions 1-3 as joint-angle trajectories, and the true poses they give through the arm
// model (host-sim only: uses sin/cos and double).
//
// Joint angles (rad), subject facing +y (north), right arm, lateral = +x:
//   shoulder flexion   rotation about +x (the arm swings forward, +y)
//   shoulder abduction rotation about -y (the arm swings out, +x)
//   shoulder rotation  internal(+)/external rotation about the upper arm's long axis (segment z)
//   elbow flexion      rotation about the flexion axis j1 of the upper arm (default its x axis:
//                      the forearm swings forward/up)
//   pronation          rotation about the forearm's pronation axis j2 (default its z axis)
//   q_nav_ua = Rx(flex) Ry(-abd) Rz(rot),   q_nav_fa = q_nav_ua R(j1, elbow) R(j2, pronation)
// Each motion: `still_s` of stillness in the neutral pose, then a smooth `ramp_s` blend into a
// periodic motion (sums of sinusoids of one period), `motion_s` long.
#pragma once

#include <Eigen/Core>

namespace bracelet::hostsim::sim {

struct JointAngles {
  double sh_flex_rad = 0, sh_abd_rad = 0, sh_rot_rad = 0, el_flex_rad = 0, el_pron_rad = 0;
};

struct MotionParams {
  int motion = 1;          ///< 1, 2 or 3 (the paper's motions)
  double still_s = 3.0;    ///< stillness before the motion [s] ("a few seconds", paper)
  double ramp_s = 1.5;     ///< smooth blend from rest into the motion [s] (choice)
  double motion_s = 60.0;  ///< motion duration [s] ("about one minute", paper)
  double period_s = 0.0;   ///< one cycle [s]; 0 = the motion's default (4 s / 5 s / 5 s, choice)
  double amplitude_scale = 1.0;  ///< multiplies every joint amplitude [-]
  /// Pronation/supination amplitude of motions 2 and 3 [deg] (0: the paper's motions).
  double pronation_deg = 0.0;
  double total_s() const { return still_s + motion_s; }
};

/// Joint angles at time t (the neutral pose for t < still_s; the periodic motion goes on past
/// total_s()).
JointAngles motion_angles(const MotionParams& m, double t_s);

/// The elbow's two axes in the segment frames (unit vectors): flexion j1 fixed in the upper arm,
/// pronation j2 fixed in the forearm.
struct ElbowAxes {
  Eigen::Vector3d flexion_ua = Eigen::Vector3d::UnitX();
  Eigen::Vector3d pronation_fa = Eigen::Vector3d::UnitZ();
};

/// Segment orientations (segment -> navigation) of a set of joint angles.
void joint_orientations(const JointAngles& a, Eigen::Vector4d& q_nav_ua, Eigen::Vector4d& q_nav_fa,
                        const ElbowAxes& axes = ElbowAxes{});

/// Unit quaternion of a rotation of `angle_rad` about `axis` (scalar first).
Eigen::Vector4d quat_axis_angle(const Eigen::Vector3d& axis, double angle_rad);

}  // namespace bracelet::hostsim::sim
