// Arm kinematic model of the paper (Shi et al. 2023, section 2.1 / Fig. 1): the shoulder a fixed
// point with 3 DoF at a known position in the anchor (= navigation, ENU) frame, the elbow and the
// wrist; two rigid segments, upper arm and forearm. Each segment carries one sensor unit (MPU9250)
// and its UWB tag.
//
// Frames. Each segment has a frame that equals the navigation frame in the neutral pose (arm
// hanging straight down, along -z), as in the paper. q_nav_ua and q_nav_fa are the absolute
// orientations of the upper-arm and forearm segment frames (segment -> navigation). A unit sits on
// its segment as it was strapped on: its mounting q_seg_unit is its orientation in the segment's
// frame (q_nav_unit = q_nav_seg (x) q_seg_unit), found from the calibration pose
// (calibration_pose.hpp); identity is the paper's assumption (sensor frame = segment frame).
//
// Geometry, all in the segment frame of the segment named, metres:
//   elbow  = shoulder + C(q_ua) [0 0 -upper_arm_length_m]
//   wrist  = elbow    + C(q_fa) [0 0 -forearm_length_m]
//   unit_i = proximal joint of segment i + C(q_i) offset_m_i     (proximal: shoulder or elbow)
//   tag_i  = unit_i + C(q_i (x) q_seg_unit_i) tag_offset_m_i      (the tag rides on the unit: its
//                                                                  lever arm in the unit's frame)
// Pure: no heap, no I/O, no exceptions; double, float and fx::fixed_t.
#pragma once

#include <Eigen/Core>

#include "bracelet/kernels/quaternion.hpp"
#include "bracelet/kernels/scalar.hpp"

namespace bracelet::kernels {

enum class Segment : std::uint8_t { kUpperArm = 0, kForearm = 1 };

/// Where a sensor unit and its tag sit on a segment (segment frame, metres).
template <typename T>
struct UnitMount {
  /// The unit's position from the segment's proximal joint (shoulder or elbow) [m]. Default: 25 cm
  /// down the segment, 4 cm lateral (+x): "lateral side above the elbow / above the wrist" (paper).
  Vec3<T> offset_m = Vec3<T>(T(0.04), T(0), T(-0.25));
  /// The UWB tag's position from the unit, unit frame [m]. Default: 3 cm along -y of the unit: on
  /// a bracelet the antenna sits a few centimetres from the IMU (the paper assumes zero, eq. 34).
  Vec3<T> tag_offset_m = Vec3<T>(T(0), T(-0.03), T(0));
  /// The mounting: the unit's orientation in its segment's frame (scalar first). Default identity,
  /// the paper's assumption; a node or an evaluation sets it from the calibration pose.
  Quat<T> q_seg_unit = quat_identity<T>();
};

template <typename T>
struct ArmParams {
  /// Shoulder joint centre in the navigation frame [m]. Default: a subject standing in the middle
  /// of a 3 m anchor cube with the anchor-frame origin at a floor corner (host-sim `paper`
  /// profile).
  Vec3<T> shoulder_nav_m = Vec3<T>(T(1.5), T(1.5), T(1.4));
  /// Shoulder to elbow [m]. Default 0.30 m (adult male, ~0.186 x 1.75 m body height, Winter 2009).
  T upper_arm_length_m = T(0.30);
  /// Elbow to wrist [m]. Default 0.25 m (~0.146 x 1.75 m, Winter 2009).
  T forearm_length_m = T(0.25);
  UnitMount<T> upper_arm{Vec3<T>(T(0.04), T(0), T(-0.24)), Vec3<T>(T(0), T(-0.03), T(0)),
                         quat_identity<T>()};
  UnitMount<T> forearm{Vec3<T>(T(0.03), T(0), T(-0.22)), Vec3<T>(T(0), T(-0.03), T(0)),
                       quat_identity<T>()};

  const UnitMount<T>& mount(Segment s) const {
    return s == Segment::kUpperArm ? upper_arm : forearm;
  }
};

/// Positions of the joints, units and tags for one pose (navigation frame, metres).
template <typename T>
struct ArmPose {
  Vec3<T> shoulder_m, elbow_m, wrist_m;
  Vec3<T> unit_ua_m, unit_fa_m;  ///< sensor units
  Vec3<T> tag_ua_m, tag_fa_m;    ///< UWB tags
};

/// The elbow position for an upper-arm orientation (segment frame = nav frame in the neutral pose).
template <typename T>
inline Vec3<T> arm_elbow(const ArmParams<T>& a, const Quat<T>& q_nav_ua) {
  return a.shoulder_nav_m + quat_rotate(q_nav_ua, Vec3<T>(T(0), T(0), -a.upper_arm_length_m));
}

/// Forward kinematics: every point of the arm from the two absolute segment orientations.
template <typename T>
inline ArmPose<T> arm_forward(const ArmParams<T>& a, const Quat<T>& q_nav_ua,
                              const Quat<T>& q_nav_fa) {
  ArmPose<T> p;
  p.shoulder_m = a.shoulder_nav_m;
  p.elbow_m = arm_elbow(a, q_nav_ua);
  p.wrist_m = p.elbow_m + quat_rotate(q_nav_fa, Vec3<T>(T(0), T(0), -a.forearm_length_m));
  p.unit_ua_m = p.shoulder_m + quat_rotate(q_nav_ua, a.upper_arm.offset_m);
  p.unit_fa_m = p.elbow_m + quat_rotate(q_nav_fa, a.forearm.offset_m);
  p.tag_ua_m = p.unit_ua_m +
               quat_rotate(quat_mul(q_nav_ua, a.upper_arm.q_seg_unit), a.upper_arm.tag_offset_m);
  p.tag_fa_m =
      p.unit_fa_m + quat_rotate(quat_mul(q_nav_fa, a.forearm.q_seg_unit), a.forearm.tag_offset_m);
  return p;
}

/// Forward kinematics from the units' orientations: the segments' are q_nav_unit (x) q_seg_unit^*.
template <typename T>
inline ArmPose<T> arm_forward_units(const ArmParams<T>& a, const Quat<T>& q_nav_unit_ua,
                                    const Quat<T>& q_nav_unit_fa) {
  return arm_forward(a, quat_mul(q_nav_unit_ua, quat_conj(a.upper_arm.q_seg_unit)),
                     quat_mul(q_nav_unit_fa, quat_conj(a.forearm.q_seg_unit)));
}

/// The elbow seen from the upper-arm unit, in the upper-arm segment frame: elbow = unit_ua +
/// C(q_ua) this.
template <typename T>
inline Vec3<T> arm_unit_ua_to_elbow(const ArmParams<T>& a) {
  return Vec3<T>(T(0), T(0), -a.upper_arm_length_m) - a.upper_arm.offset_m;
}

/// The same in the upper-arm unit's frame: elbow = unit_ua + C(q_nav_unit_ua) this.
template <typename T>
inline Vec3<T> arm_unit_ua_to_elbow_unit(const ArmParams<T>& a) {
  return quat_rotate(quat_conj(a.upper_arm.q_seg_unit), arm_unit_ua_to_elbow(a));
}

}  // namespace bracelet::kernels
