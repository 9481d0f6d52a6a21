// The state of the arm filter (arm_fusion.hpp): the error-state layout, the nominal state, the
// filter's state and the error injection (+) / (-).
//
// State (nominal): q_nav_ua, q_nav_fa (unit -> nav: the sensors' orientations), gyro biases b_ua,
//   b_fa (body, rad/s), accelerometer biases ba_ua, ba_fa (body, m/s^2), magnetometer hard-iron
//   residuals bm_ua, bm_fa (body, uT), shoulder position s (nav, m), and per tag and anchor a range
//   bias c (m; residual antenna delay), per unit the gyro scale-factor errors k (diagonal, w_meas =
//   (1 + k) w + b), and optionally (estimate_girdle, off by default) a shoulder-girdle gain g (nav,
//   m/rad): the glenohumeral centre at s + g e, e the humeral elevation; and optionally
//   (estimate_mount, off by default) each unit's mounting rotation q_m (q_unit = q_seg (x) q_m):
//   the segment, the joint it leads to and the hinge are where q (x) q_m^* puts them.
// Error state (50): [dth_ua, dth_fa (nav frame, q = Exp(dth) (x) q_est), db_ua, db_fa, dba_ua,
//   dba_fa, dbm_ua, dbm_fa, ds, dc (8), dk_ua, dk_fa, dg, dm_ua, dm_fa (unit frame, q_m = q_m_est
//   (x) Exp(dm))]; with the trailing blocks held the propagation and updates run on the first 41
//   (girdle and mounting held) or 44 (mounting held) (active_states()). A nav-frame attitude error
//   makes the tilt measurement act on dth_x, dth_y and the magnetometer on dth_z only.
// Why the sensor biases: an accelerometer bias tilts and a hard-iron residual turns the estimate
//   by a degree or two, cm at the wrist, the largest errors left once UWB holds the chain; all are
//   body-fixed, so as the arm turns they become visible to the ranges. Why the gyro scale: the
//   MPU9250's sensitivity error is a deterministic error of the motion (the same tilt error at the
//   top of every raise, same sign each time); treated as angle random walk it biased the upper-arm
//   inclination while raised. Segment and lever-arm lengths are not states: they are measured once
//   (arm.json) to a few mm, and as states they would be nearly unobservable from 5 cm ranges.
// Why the girdle is optional: raising the arm lifts the shoulder by cm (scapulohumeral rhythm),
//   which a fixed shoulder cannot follow; but where the shoulder does not move, the estimated g
//   takes up the elevation-correlated tilt errors the gyro scale leaves and makes the upper arm
//   worse. Why the mounting is optional: a strap by eye sits degrees off the segment (cm at the
//   wrist, and a hinge constraint that no longer holds for the units); the ranges see the segments,
//   the IMU the units, and as the arm turns the constant rotation between them becomes visible.
//   Where the units sit true, the six more states only add their estimation noise.
// The numbers behind these: host-sim/fusion/README.md, "Design notes of arm_fusion.hpp".
#pragma once

#include <Eigen/Core>

#include "bracelet/kernels/arm_fusion_params.hpp"
#include "bracelet/kernels/arm_model.hpp"
#include "bracelet/kernels/joint_axes.hpp"
#include "bracelet/kernels/quaternion.hpp"
#include "bracelet/kernels/rotation.hpp"
#include "bracelet/kernels/scalar.hpp"

namespace bracelet::kernels {

/// Error-state layout (indices into the 50-vector).
struct ArmFusionIdx {
  static constexpr int kAttUa = 0;       ///< dth_ua, nav frame [rad]
  static constexpr int kAttFa = 3;       ///< dth_fa, nav frame [rad]
  static constexpr int kBiasUa = 6;      ///< db_ua, gyro bias, body frame [rad/s]
  static constexpr int kBiasFa = 9;      ///< db_fa [rad/s]
  static constexpr int kAccBiasUa = 12;  ///< dba_ua, accelerometer bias, body frame [m/s^2]
  static constexpr int kAccBiasFa = 15;  ///< dba_fa [m/s^2]
  static constexpr int kMagBiasUa = 18;  ///< dbm_ua, magnetometer hard iron, body frame [uT]
  static constexpr int kMagBiasFa = 21;  ///< dbm_fa [uT]
  static constexpr int kShoulder = 24;   ///< ds, nav frame [m]
  static constexpr int kRangeBias = 27;  ///< dc[tag * kAnchors + anchor] [m]
  static constexpr int kAnchors = 4;
  static constexpr int kTags = 2;
  static constexpr int kGyrScaleUa = kRangeBias + kAnchors * kTags;  ///< dk_ua, gyro scale [-]
  static constexpr int kGyrScaleFa = kGyrScaleUa + 3;                ///< dk_fa [-]
  /// dg, shoulder-girdle displacement per radian of humeral elevation, nav frame [m/rad]
  static constexpr int kGirdle = kGyrScaleFa + 3;
  /// dm_ua, dm_fa: sensor-to-segment mounting error, unit frame (q_unit = q_seg (x) q_m,
  /// q_m = q_m_est (x) Exp(dm)) [rad]
  static constexpr int kMountUa = kGirdle + 3;
  static constexpr int kMountFa = kMountUa + 3;
  static constexpr int kN = kMountFa + 3;
  static constexpr int att(Segment s) { return s == Segment::kUpperArm ? kAttUa : kAttFa; }
  static constexpr int bias(Segment s) { return s == Segment::kUpperArm ? kBiasUa : kBiasFa; }
  static constexpr int acc_bias(Segment s) {
    return s == Segment::kUpperArm ? kAccBiasUa : kAccBiasFa;
  }
  static constexpr int mag_bias(Segment s) {
    return s == Segment::kUpperArm ? kMagBiasUa : kMagBiasFa;
  }
  static constexpr int gyr_scale(Segment s) {
    return s == Segment::kUpperArm ? kGyrScaleUa : kGyrScaleFa;
  }
};
inline constexpr int kArmFusionN = ArmFusionIdx::kN;

template <typename T>
using FusionVec = Eigen::Matrix<T, kArmFusionN, 1>;
template <typename T>
using FusionRow = Eigen::Matrix<T, 1, kArmFusionN>;
template <typename T>
using FusionMat = Eigen::Matrix<T, kArmFusionN, kArmFusionN>;

/// Nominal state (the error state is zero between updates).
template <typename T>
struct ArmFusionNominal {
  Quat<T> q_nav_ua = quat_identity<T>();
  Quat<T> q_nav_fa = quat_identity<T>();
  Vec3<T> b_ua_rad_s = Vec3<T>::Zero();
  Vec3<T> b_fa_rad_s = Vec3<T>::Zero();
  Vec3<T> ba_ua_m_s2 = Vec3<T>::Zero();  ///< accelerometer biases [m/s^2]
  Vec3<T> ba_fa_m_s2 = Vec3<T>::Zero();
  Vec3<T> bm_ua_uT = Vec3<T>::Zero();  ///< magnetometer hard-iron offsets [uT]
  Vec3<T> bm_fa_uT = Vec3<T>::Zero();
  Vec3<T> k_ua = Vec3<T>::Zero();  ///< gyro scale-factor errors per axis [-]
  Vec3<T> k_fa = Vec3<T>::Zero();
  Vec3<T> shoulder_nav_m = Vec3<T>::Zero();
  Eigen::Matrix<T, ArmFusionIdx::kAnchors * ArmFusionIdx::kTags, 1> range_bias_m =
      Eigen::Matrix<T, ArmFusionIdx::kAnchors * ArmFusionIdx::kTags, 1>::Zero();
  /// Shoulder-girdle gain g [m/rad]: the glenohumeral centre is at shoulder_nav_m + g e, e the
  /// humeral elevation (fusion_humeral_elevation).
  Vec3<T> girdle_m_per_rad = Vec3<T>::Zero();
  /// Mounting rotations: q_unit = q_seg (x) q_m (the unit's frame seen from its segment's).
  Quat<T> mount_ua = quat_identity<T>();
  Quat<T> mount_fa = quat_identity<T>();

  const Quat<T>& q(Segment s) const { return s == Segment::kUpperArm ? q_nav_ua : q_nav_fa; }
  Quat<T>& q(Segment s) { return s == Segment::kUpperArm ? q_nav_ua : q_nav_fa; }
  const Vec3<T>& b(Segment s) const { return s == Segment::kUpperArm ? b_ua_rad_s : b_fa_rad_s; }
  const Vec3<T>& ba(Segment s) const { return s == Segment::kUpperArm ? ba_ua_m_s2 : ba_fa_m_s2; }
  const Vec3<T>& bm(Segment s) const { return s == Segment::kUpperArm ? bm_ua_uT : bm_fa_uT; }
};

/// One segment's sums over the current window of aux_period_ticks (ArmFusionParams).
template <typename T>
struct ArmFusionWindow {
  Vec3<T> acc_w_sum = Vec3<T>::Zero();  ///< sum of C(q_k) (f_k - b_a) [m/s^2]
  Vec3<T> acc_v_sum = Vec3<T>::Zero();  ///< ... minus the chain's a_lin [m/s^2]
  Mat3<T> acc_c_sum = Mat3<T>::Zero();  ///< sum of C(q_k)
  T acc_e2_sum = T(0);                  ///< sum of the squared deviation ratios
  int acc_n = 0;
  Vec3<T> mag_h_sum = Vec3<T>::Zero();  ///< sum of C(q_k) (m_k - b_m) [uT]
  Mat3<T> mag_c_sum = Mat3<T>::Zero();
  int mag_n = 0;
  bool mag_disturbed = false;  ///< a sample of the window failed the norm / dip check
};

/// How the units' mountings (ArmFusionNominal::mount_*) are held. Without the mounting states
/// (estimate_mount) they are the calibration's, and when that came from the still start's
/// accelerometer and magnetometer they follow those sensors' bias states: q_m = q_m_cal (x)
/// Exp(J_a (b_a - b_a_cal) + J_m (b_m - b_m_cal)), J_a and J_m of mount_bias_jacobians at the
/// still start's means.
template <typename T>
struct FusionMounting {
  bool follows_acc_bias = false;
  Quat<T> cal_ua = quat_identity<T>(), cal_fa = quat_identity<T>();
  Vec3<T> ba_cal_ua = Vec3<T>::Zero(), ba_cal_fa = Vec3<T>::Zero();
  Vec3<T> bm_cal_ua = Vec3<T>::Zero(), bm_cal_fa = Vec3<T>::Zero();
  Mat3<T> j_ua = Mat3<T>::Zero(), j_fa = Mat3<T>::Zero();    ///< d dm / d b_a [rad / (m/s^2)]
  Mat3<T> jm_ua = Mat3<T>::Zero(), jm_fa = Mat3<T>::Zero();  ///< d dm / d b_m [rad / uT]
  /// The mounting's offset from its calibration: phi = J_a (b_a - b_a_cal) + J_m (b_m - b_m_cal).
  Vec3<T> phi(const ArmFusionNominal<T>& x, Segment s) const {
    return s == Segment::kUpperArm ? Vec3<T>(j_ua * Vec3<T>(x.ba_ua_m_s2 - ba_cal_ua) +
                                             jm_ua * Vec3<T>(x.bm_ua_uT - bm_cal_ua))
                                   : Vec3<T>(j_fa * Vec3<T>(x.ba_fa_m_s2 - ba_cal_fa) +
                                             jm_fa * Vec3<T>(x.bm_fa_uT - bm_cal_fa));
  }
};

template <typename T>
struct ArmFusionState {
  ArmFusionNominal<T> x;
  FusionMat<T> P = FusionMat<T>::Identity();
  Vec3<T> gyr_prev_ua_rad_s = Vec3<T>::Zero();  ///< raw gyro of the previous tick
  Vec3<T> gyr_prev_fa_rad_s = Vec3<T>::Zero();
  Vec3<T> w_nav_ua_rad_s = Vec3<T>::Zero();  ///< latest bias-corrected rate, nav frame
  Vec3<T> w_nav_fa_rad_s = Vec3<T>::Zero();
  Vec3<T> dw_nav_ua_rad_s2 = Vec3<T>::Zero();  ///< latest angular acceleration, nav frame
  Vec3<T> dw_nav_fa_rad_s2 = Vec3<T>::Zero();
  bool has_prev_gyr = false;
  T mag_ref_norm_uT = T(0);      ///< reference field norm [uT]; 0 = learn from the first sample
  T mag_ref_sin_dip = T(0);      ///< reference sine of the dip (positive: field points down) [-]
  T mag_innov_lp_ua_rad = T(0);  ///< low-passed heading innovations [rad]
  T mag_innov_lp_fa_rad = T(0);
  /// The current window of the accelerometer / magnetometer / elbow updates (aux_period_ticks):
  /// propagations left until it ends (0: it ends this tick; the next propagation starts the next
  /// window) and per-segment sums. reset() sets a full window.
  int aux_left = 0;
  ArmFusionWindow<T> window[2];
  ArmFusionCounters counters;
  FusionMounting<T> mounting;  ///< how the mountings are held (reset())
  ElbowAxes<T> elbow_axes;     ///< the elbow's axes from the motion
  bool elbow_active = false;   ///< the last elbow window applied the constraint
  /// Per segment: tilt windows gated in a row (the supervisor's count).
  std::uint16_t aiding_gated_in_a_row[2] = {0, 0};
  T range_var_m2 = T(0);  ///< the ranges' noise variance in use [m^2] (reset: range_sigma_m^2)
  /// The window's data for the elbow's axes: the sum of the relative rate w_rel = M w_fa - w_ua
  /// (upper-arm unit frame) [rad/s], of |w_fa|^2 [rad^2/s^2], their count, and M at the window's
  /// middle.
  Vec3<T> elbow_w_rel_sum = Vec3<T>::Zero();
  T elbow_w_fa2_sum = T(0);
  int elbow_n = 0;
  Mat3<T> elbow_m_mid = Mat3<T>::Identity();
};

/// The two off-identity blocks of one propagation's F = I + G: d dth / d db = -C(q) dt per
/// segment (kept for the smoother).
template <typename T>
struct ArmFusionTransition {
  Mat3<T> F_att_bias_ua = Mat3<T>::Zero();
  Mat3<T> F_att_bias_fa = Mat3<T>::Zero();
  Mat3<T> F_att_scale_ua = Mat3<T>::Zero();  ///< d dth / d dk = -C(q) diag(w_meas - b) dt
  Mat3<T> F_att_scale_fa = Mat3<T>::Zero();
};

/// x (+) dx: the error state injected into the nominal state.
template <typename T>
inline ArmFusionNominal<T> fusion_boxplus(const ArmFusionNominal<T>& x, const FusionVec<T>& dx) {
  using I = ArmFusionIdx;
  ArmFusionNominal<T> o = x;
  o.q_nav_ua =
      quat_normalized(quat_mul(quat_exp(Vec3<T>(dx.template segment<3>(I::kAttUa))), x.q_nav_ua));
  o.q_nav_fa =
      quat_normalized(quat_mul(quat_exp(Vec3<T>(dx.template segment<3>(I::kAttFa))), x.q_nav_fa));
  o.b_ua_rad_s += dx.template segment<3>(I::kBiasUa);
  o.b_fa_rad_s += dx.template segment<3>(I::kBiasFa);
  o.ba_ua_m_s2 += dx.template segment<3>(I::kAccBiasUa);
  o.ba_fa_m_s2 += dx.template segment<3>(I::kAccBiasFa);
  o.bm_ua_uT += dx.template segment<3>(I::kMagBiasUa);
  o.bm_fa_uT += dx.template segment<3>(I::kMagBiasFa);
  o.shoulder_nav_m += dx.template segment<3>(I::kShoulder);
  o.range_bias_m += dx.template segment<I::kAnchors * I::kTags>(I::kRangeBias);
  o.k_ua += dx.template segment<3>(I::kGyrScaleUa);
  o.k_fa += dx.template segment<3>(I::kGyrScaleFa);
  o.girdle_m_per_rad += dx.template segment<3>(I::kGirdle);
  // Held (dm = 0, the filter's every update by default): nothing to rotate.
  const Vec3<T> dm_ua = dx.template segment<3>(I::kMountUa);
  const Vec3<T> dm_fa = dx.template segment<3>(I::kMountFa);
  if (dm_ua(0) != T(0) || dm_ua(1) != T(0) || dm_ua(2) != T(0))
    o.mount_ua = quat_normalized(quat_mul(x.mount_ua, quat_exp(dm_ua)));
  if (dm_fa(0) != T(0) || dm_fa(1) != T(0) || dm_fa(2) != T(0))
    o.mount_fa = quat_normalized(quat_mul(x.mount_fa, quat_exp(dm_fa)));
  return o;
}

/// a (-) b: the error state dx with a = b (+) dx (attitude by the small-angle log, |dth| << 1).
template <typename T>
inline FusionVec<T> fusion_boxminus(const ArmFusionNominal<T>& a, const ArmFusionNominal<T>& b) {
  using I = ArmFusionIdx;
  FusionVec<T> dx;
  auto att = [](const Quat<T>& qa, const Quat<T>& qb) {
    return quat_log(quat_mul(qa, quat_conj(qb)));
  };
  dx.template segment<3>(I::kAttUa) = att(a.q_nav_ua, b.q_nav_ua);
  dx.template segment<3>(I::kAttFa) = att(a.q_nav_fa, b.q_nav_fa);
  dx.template segment<3>(I::kBiasUa) = a.b_ua_rad_s - b.b_ua_rad_s;
  dx.template segment<3>(I::kBiasFa) = a.b_fa_rad_s - b.b_fa_rad_s;
  dx.template segment<3>(I::kAccBiasUa) = a.ba_ua_m_s2 - b.ba_ua_m_s2;
  dx.template segment<3>(I::kAccBiasFa) = a.ba_fa_m_s2 - b.ba_fa_m_s2;
  dx.template segment<3>(I::kMagBiasUa) = a.bm_ua_uT - b.bm_ua_uT;
  dx.template segment<3>(I::kMagBiasFa) = a.bm_fa_uT - b.bm_fa_uT;
  dx.template segment<3>(I::kShoulder) = a.shoulder_nav_m - b.shoulder_nav_m;
  dx.template segment<I::kAnchors * I::kTags>(I::kRangeBias) = a.range_bias_m - b.range_bias_m;
  dx.template segment<3>(I::kGyrScaleUa) = a.k_ua - b.k_ua;
  dx.template segment<3>(I::kGyrScaleFa) = a.k_fa - b.k_fa;
  dx.template segment<3>(I::kGirdle) = a.girdle_m_per_rad - b.girdle_m_per_rad;
  // Mounting errors on the right (q_m = q_m_b (x) Exp(dm)): log(q_m_b^* (x) q_m_a).
  dx.template segment<3>(I::kMountUa) = att(quat_conj(b.mount_ua), quat_conj(a.mount_ua));
  dx.template segment<3>(I::kMountFa) = att(quat_conj(b.mount_fa), quat_conj(a.mount_fa));
  return dx;
}

}  // namespace bracelet::kernels
