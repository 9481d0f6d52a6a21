// The measurement models of the arm filter (arm_fusion.hpp): pure functions of the nominal state
// giving the prediction, H on the error state, R and validity (FusionScalarModel); every Jacobian
// is tested against finite differences (tests/arm_fusion). Each is one or more scalar updates.
//
// - Ranges, tightly coupled: r = |tag(s, q_ua, q_fa) - anchor| + c (uwb_range_model.hpp's
//   predict_range for the range and its direction), tag through the arm model and the tag lever
//   arm, at the range's own time stamp: the segment orientations are rotated back by the gyro
//   over the range's age (t_tick - t_range < one tick), so a 1 m/s tag is not 1 cm off.
//   Chi-square gate, Huber down-weighting and an absolute bound (kalman_update.hpp's
//   gate_and_weight): NLOS excesses (0.3-3 m) fail the gate and are counted, never applied.
// - Accelerometer tilt: u = normalise(C(q) f - a_lin), with a_lin the unit's linear acceleration
//   predicted through the chain from the gyros (shoulder fixed: centripetal w x (w x r) plus
//   tangential dw/dt x r, elbow then forearm). The measurement is u_xy = 0 (H = -[u]x rows x, y).
//   Disturbance handling: R = r_acc (1 + (| |f - C^T a_lin| - g | / acc_dev_scale)^2); rejected
//   beyond acc_reject_m_s2 (impacts).
// - Magnetometer heading: m_nav = C(q) m, heading atan2(m_nav_x, m_nav_y) = 0 (reference field in
//   the y-z plane, paper eq. 15), H = -e_z on that segment's dth (the magnetometer never touches
//   inclination). Disturbance detection: field norm and sine of the dip against a reference
//   (learnt at reset), rejected beyond mag_norm_tol / mag_dip_tol; and heading consistency: the
//   heading innovation low-passed over mag_innov_tau_s, rejected beyond mag_innov_tol_rad. A
//   disturbance at right angles to the field changes norm and dip only to second order, but the
//   heading it gives drifts away from the one the ranges hold through the chain. Chi-square gate.
// - Elbow: a hinge (flexion axis j1, fixed in the upper-arm unit) plus pronation (j2, fixed in
//   the forearm unit): j1^T M j2 is constant for M = C_ua^T C_fa. Neither axis is assumed: both
//   are estimated from the motion (joint_axes.hpp, the gyro constraint of a two-axis joint) with
//   their covariance; arm.json's axes are a prior. Applied once per window as h = j1^T (M - M0)
//   j2 = 0, only while j1 is known and the two-axis fit holds, gated on the window's own rates,
//   R grown by the axes' share, and as a consider update on the two attitudes: the model's error
//   (a real elbow is not two fixed axes) must not become bias or scale.
// - Mountings from the calibration pose (calibration_pose.hpp): the sensor-to-segment rotations
//   found at the still start depend on the accelerometer and magnetometer readings then, so they
//   follow those bias states (FusionMounting: H by the chain rule through the mounting).
#pragma once

#include <Eigen/Core>

#include "bracelet/kernels/arm_fusion_state.hpp"
#include "bracelet/kernels/arm_model.hpp"
#include "bracelet/kernels/quaternion.hpp"
#include "bracelet/kernels/rotation.hpp"
#include "bracelet/kernels/scalar.hpp"
#include "bracelet/kernels/uwb_range_model.hpp"

namespace bracelet::kernels {

/// A scalar measurement model: prediction, sparse-by-use H, R, validity.
template <typename T>
struct FusionScalarModel {
  T predicted = T(0);
  FusionRow<T> H = FusionRow<T>::Zero();
  T variance = T(0);
  bool valid = false;
};

/// Humeral elevation e [rad]: the angle between the upper arm's long axis h = C_ua a (shoulder to
/// elbow; a its direction in the unit's frame, M^T [0 0 -1] through the mounting) and straight
/// down, e = atan2(|h_xy|, -h_z) (0 hanging, pi/2 horizontal). de_dth: its derivative on dth_ua
/// (h' = h + dth x h); set to zero within 1e-3 rad of hanging, where e, like |x|, has no
/// derivative (the girdle term is g e with |g| of cm/rad there).
/// de_dh (may be null) receives the derivative on the nav-frame axis h itself (zero where de_dth
/// is), for the mounting's share: a' = a + [a]x dm gives de = de_dh C_ua [a]x dm.
template <typename T>
inline T fusion_humeral_elevation(const Quat<T>& q_nav_ua, const Vec3<T>& axis_unit,
                                  Eigen::Matrix<T, 1, 3>& de_dth,
                                  Eigen::Matrix<T, 1, 3>* de_dh = nullptr) {
  const Vec3<T> h = quat_rotate(q_nav_ua, axis_unit);
  const T rho = norm(Vec3<T>(h(0), h(1), T(0)));
  const T c = -h(2);
  de_dth.setZero();
  if (de_dh != nullptr) de_dh->setZero();
  if (rho > T(1e-3)) {
    const T d = rho * rho + c * c;
    const Eigen::Matrix<T, 1, 3> g(c * h(0) / rho / d, c * h(1) / rho / d, rho / d);
    de_dth = -(g * skew(h));
    if (de_dh != nullptr) *de_dh = g;
  }
  return atan2_std_or_poly(rho, c);
}

/// The same with the segment's axis the unit's -z (the mounting identity).
template <typename T>
inline T fusion_humeral_elevation(const Quat<T>& q_nav_ua, Eigen::Matrix<T, 1, 3>& de_dth) {
  return fusion_humeral_elevation(q_nav_ua, Vec3<T>(T(0), T(0), T(-1)), de_dth);
}

/// A segment-frame vector in the unit's frame: C(q_m)^T v (q_unit = q_seg (x) q_m).
template <typename T>
inline Vec3<T> fusion_seg_in_unit(const Quat<T>& q_m, const Vec3<T>& v_seg) {
  return quat_rotate(quat_conj(q_m), v_seg);
}

/// The glenohumeral centre: s + g e (the shoulder girdle lifts and protracts it as the arm is
/// raised; scapulohumeral rhythm), e of the upper-arm segment through the mounting.
template <typename T>
inline Vec3<T> fusion_shoulder_centre(const ArmFusionNominal<T>& x) {
  Eigen::Matrix<T, 1, 3> unused;
  const Vec3<T> axis = fusion_seg_in_unit(x.mount_ua, Vec3<T>(T(0), T(0), T(-1)));
  return Vec3<T>(x.shoulder_nav_m +
                 x.girdle_m_per_rad * fusion_humeral_elevation(x.q_nav_ua, axis, unused));
}

/// Keeps the mountings on the bias states when they follow them (FusionMounting). Called after
/// every injection.
template <typename T>
inline void fusion_sync_mounts(ArmFusionNominal<T>& x, const FusionMounting<T>& m) {
  if (!m.follows_acc_bias) return;
  x.mount_ua = quat_normalized(quat_mul(m.cal_ua, quat_exp(m.phi(x, Segment::kUpperArm))));
  x.mount_fa = quat_normalized(quat_mul(m.cal_fa, quat_exp(m.phi(x, Segment::kForearm))));
}

/// The segment-fixed lever vectors of the chain, in the unit frames: the upper-arm unit's offset
/// from the shoulder, the elbow from the shoulder ([0 0 -L_ua]) and the forearm unit's offset from
/// the elbow, rotated into the units through the mountings (M^T o). The one place the range model,
/// the chain's linear acceleration and the node's position variance take them.
template <typename T>
struct FusionLevers {
  Vec3<T> ua_m, elbow_m, fa_m;
};

template <typename T>
inline FusionLevers<T> fusion_unit_levers(const ArmParams<T>& arm, const ArmFusionNominal<T>& x) {
  return FusionLevers<T>{
      fusion_seg_in_unit(x.mount_ua, arm.upper_arm.offset_m),
      fusion_seg_in_unit(x.mount_ua, Vec3<T>(T(0), T(0), -arm.upper_arm_length_m)),
      fusion_seg_in_unit(x.mount_fa, arm.forearm.offset_m)};
}

/// Range from `tag` to `anchor` (index 0..3) a time `age_s` before the state's time, the unit
/// orientations rotated back by the bias-corrected body rates w = gyr - b over age_s.
/// r = |tag - a| + c[tag][anchor]; tag = s + g e + C_ua' v_ua (upper arm) or
/// s + g e + C_ua' M_ua^T [0 0 -L_ua] + C_fa' v_fa (forearm), C' = C(q (x) Exp(-w age)) the
/// unit orientation, v = M^T (unit offset) + tag lever arm (the offset is along the segment, the
/// tag is on the unit; M = C(q_m), the mounting), g e the girdle term at the state's elevation
/// (not back-rotated: it moves by mm per tick). H: -[C' v]x + g de/dth on dth_ua, -[C' v]x on
/// dth_fa, I on ds, e I on dg, 1 on dc, C' [M^T o]x on dm (M^T o the segment part of v: C_m^T
/// with q_m (x) Exp(dm) is Exp(-dm) M^T), and through the back-rotation on db
/// (d/db (Exp((b - w_raw) age) v) = -age [R' v]x, first order in the back-rotation angle).
/// with_girdle / with_mount false: those columns are skipped (held states); the nominal mountings
/// are always applied. A mounting that follows the accelerometer bias (mounting, may be null) adds
/// C' [M^T o]x J on b_a.
template <typename T>
inline FusionScalarModel<T> fusion_range_model(
    const ArmParams<T>& arm, const ArmFusionNominal<T>& x, Segment tag, int anchor_index,
    const UwbAnchor<T>& anchor, const Vec3<T>& gyr_ua_rad_s, const Vec3<T>& gyr_fa_rad_s, T age_s,
    T sigma_m, T min_distance_m, bool with_girdle = true, bool with_mount = true,
    const FusionMounting<T>* mounting = nullptr) {
  using I = ArmFusionIdx;
  FusionScalarModel<T> m;
  const Vec3<T> w_ua = gyr_ua_rad_s - x.b_ua_rad_s, w_fa = gyr_fa_rad_s - x.b_fa_rad_s;
  const Quat<T> dq_ua = quat_exp(Vec3<T>(w_ua * (-age_s)));
  const Quat<T> dq_fa = quat_exp(Vec3<T>(w_fa * (-age_s)));
  const Mat3<T> R_ua = quat_to_rotmat(dq_ua), R_fa = quat_to_rotmat(dq_fa);
  const Mat3<T> C_ua = quat_to_rotmat(x.q_nav_ua), C_fa = quat_to_rotmat(x.q_nav_fa);
  // Lever vectors in the (back-rotated) unit frames; o_*: their segment-fixed parts.
  const FusionLevers<T> lev = fusion_unit_levers(arm, x);
  // with_girdle false (the girdle held at zero): the girdle term and its columns are skipped.
  Eigen::Matrix<T, 1, 3> de_dth = Eigen::Matrix<T, 1, 3>::Zero(), de_dh = de_dth;
  const Vec3<T> axis_ua = lev.elbow_m / arm.upper_arm_length_m;  // the segment's axis, unit frame
  const T elevation =
      with_girdle ? fusion_humeral_elevation(x.q_nav_ua, axis_ua, de_dth, &de_dh) : T(0);
  Vec3<T> p = x.shoulder_nav_m;
  if (with_girdle) p += x.girdle_m_per_rad * elevation;
  const Vec3<T>& o_ua = tag == Segment::kUpperArm ? lev.ua_m : lev.elbow_m;
  const Vec3<T>& o_fa = lev.fa_m;
  Vec3<T> v_ua, v_fa = Vec3<T>::Zero();
  if (tag == Segment::kUpperArm) {
    v_ua = o_ua + arm.upper_arm.tag_offset_m;
  } else {
    v_ua = o_ua;
    v_fa = o_fa + arm.forearm.tag_offset_m;
  }
  const Vec3<T> rv_ua = R_ua * v_ua, rv_fa = R_fa * v_fa;
  const Vec3<T> n_ua = C_ua * rv_ua, n_fa = C_fa * rv_fa;  // nav-frame lever vectors
  p += n_ua;
  if (tag == Segment::kForearm) p += n_fa;
  UwbAnchor<T> a = anchor;
  a.range_bias_m = x.range_bias_m(static_cast<int>(tag) * I::kAnchors + anchor_index);
  const UwbRangePrediction<T> r = predict_range(p, a, sigma_m, min_distance_m);  // eq. 23-24
  if (!r.valid || !is_finite(age_s)) return m;
  const Eigen::Matrix<T, 1, 3> u = r.H_range_p;
  m.predicted = r.range_m;
  m.variance = r.variance_m2;
  m.H.template segment<3>(I::kAttUa) = -(u * skew(n_ua));
  if (with_girdle) m.H.template segment<3>(I::kAttUa) += (u * x.girdle_m_per_rad) * de_dth;
  m.H.template segment<3>(I::kBiasUa) = -(u * C_ua * skew(rv_ua)) * age_s;
  const bool follow = mounting != nullptr && mounting->follows_acc_bias;
  // A following mounting: d dm / d db = Jr(phi) J (J = J_a on b_a, J_m on b_m), phi its offset
  // from the calibration (FusionMounting::phi) and Jr = I - [phi]x / 2 the right Jacobian of Exp
  // (to first order in phi).
  auto add_follow = [&](const Eigen::Matrix<T, 1, 3>& hm, Segment s) {
    const Mat3<T> jr = right_jacobian_first_order(mounting->phi(x, s));
    const bool ua = s == Segment::kUpperArm;
    m.H.template segment<3>(I::acc_bias(s)) += hm * jr * (ua ? mounting->j_ua : mounting->j_fa);
    m.H.template segment<3>(I::mag_bias(s)) += hm * jr * (ua ? mounting->jm_ua : mounting->jm_fa);
  };
  if (with_mount || follow) {
    Eigen::Matrix<T, 1, 3> hm_ua = u * C_ua * R_ua * skew(o_ua);
    if (with_girdle)  // the girdle's elevation of the segment's axis a: de = de_dh C_ua [a]x dm
      hm_ua += (u * x.girdle_m_per_rad) * (de_dh * C_ua * skew(axis_ua));
    if (with_mount) m.H.template segment<3>(I::kMountUa) = hm_ua;
    if (follow) add_follow(hm_ua, Segment::kUpperArm);
  }
  if (tag == Segment::kForearm) {
    m.H.template segment<3>(I::kAttFa) = -(u * skew(n_fa));
    m.H.template segment<3>(I::kBiasFa) = -(u * C_fa * skew(rv_fa)) * age_s;
    if (with_mount || follow) {
      const Eigen::Matrix<T, 1, 3> hm_fa = u * C_fa * R_fa * skew(o_fa);
      if (with_mount) m.H.template segment<3>(I::kMountFa) = hm_fa;
      if (follow) add_follow(hm_fa, Segment::kForearm);
    }
  }
  m.H.template segment<3>(I::kShoulder) = u;
  if (with_girdle) m.H.template segment<3>(I::kGirdle) = u * elevation;
  m.H(I::kRangeBias + static_cast<int>(tag) * I::kAnchors + anchor_index) = T(1);
  m.valid = true;
  return m;
}

/// Joints, units and tags of a nominal state, by the range model's geometry: arm_forward of the
/// segment orientations q_seg = q (x) q_m^* (the girdle term included when estimated), the tags on
/// the units' lever arms (C(q) tag offset).
template <typename T>
inline ArmPose<T> fusion_pose(const ArmParams<T>& arm, const ArmFusionNominal<T>& x,
                              bool with_girdle) {
  ArmParams<T> a = arm;
  a.shoulder_nav_m = with_girdle ? fusion_shoulder_centre(x) : x.shoulder_nav_m;
  a.upper_arm.q_seg_unit = x.mount_ua;
  a.forearm.q_seg_unit = x.mount_fa;
  return arm_forward_units(a, x.q_nav_ua, x.q_nav_fa);
}

/// Tilt: w = C(q) (f - b_a), v = w - a_lin, u = v / |v| (gravity's direction, up); the model
/// predicts u_x (component 0) or u_y (component 1), the measurement is 0.
/// H = (I - u u^T) / |v| (-[w]x) on dth and (I - u u^T) / |v| (-C) on b_a, row `component`.
/// a_lin_nav_m_s2 is an input (the chain's prediction), not a function of the state here.
/// The same on given nav-frame vectors w = C (f - b_a), v = w - a_lin and C (or a window's means
/// of them: the nav-frame attitude error is the same for every sample of a short window, so the
/// Jacobians hold for the means).
template <typename T>
inline FusionScalarModel<T> fusion_tilt_model_nav(Segment seg, const Vec3<T>& w, const Vec3<T>& v,
                                                  const Mat3<T>& C, int component, T variance) {
  FusionScalarModel<T> m;
  Vec3<T> u;
  if (!normalize_into(v, u)) return m;
  const T vn = norm(v);
  m.predicted = u(component);
  const Mat3<T> D = (Mat3<T>::Identity() - u * u.transpose()) / vn;
  const Eigen::Matrix<T, 1, 3> d = D.row(component);
  m.H.template segment<3>(ArmFusionIdx::att(seg)) = -(d * skew(w));
  m.H.template segment<3>(ArmFusionIdx::acc_bias(seg)) = -(d * C);
  m.variance = variance;
  m.valid = true;
  return m;
}

template <typename T>
inline FusionScalarModel<T> fusion_tilt_model(const ArmFusionNominal<T>& x, Segment seg,
                                              const Vec3<T>& acc_m_s2,
                                              const Vec3<T>& a_lin_nav_m_s2, int component,
                                              T variance) {
  const Mat3<T> C = quat_to_rotmat(x.q(seg));
  const Vec3<T> w = C * Vec3<T>(acc_m_s2 - x.ba(seg));
  return fusion_tilt_model_nav(seg, w, Vec3<T>(w - a_lin_nav_m_s2), C, component, variance);
}

/// Heading of the measured field in the nav frame, atan2(h_x, h_y) of h = C(q) (m - b_m) (0 for
/// the true orientation). H = -e_z on the segment's dth: the x and y columns are left zero on
/// purpose (the magnetometer must not tilt the estimate; the z column is the exact derivative,
/// tested); on b_m, [h_y, -h_x, 0] / (h_x^2 + h_y^2) (-C).
/// The same on a given nav-frame field h = C (m - b_m) and C (or a window's means).
template <typename T>
inline FusionScalarModel<T> fusion_heading_model_nav(Segment seg, const Vec3<T>& h,
                                                     const Mat3<T>& C, T variance) {
  FusionScalarModel<T> m;
  const T hn = norm(Vec3<T>(h(0), h(1), T(0)));
  if (!(hn > T(0)) || !all_finite(h)) return m;
  m.predicted = atan2_std_or_poly(h(0), h(1));
  m.H(ArmFusionIdx::att(seg) + 2) = T(-1);
  const Eigen::Matrix<T, 1, 3> dh(h(1) / hn / hn, -h(0) / hn / hn, T(0));
  m.H.template segment<3>(ArmFusionIdx::mag_bias(seg)) = -(dh * C);
  m.variance = variance;
  m.valid = true;
  return m;
}

template <typename T>
inline FusionScalarModel<T> fusion_heading_model(const ArmFusionNominal<T>& x, Segment seg,
                                                 const Vec3<T>& mag_uT, T variance) {
  const Mat3<T> C = quat_to_rotmat(x.q(seg));
  return fusion_heading_model_nav(seg, Vec3<T>(C * Vec3<T>(mag_uT - x.bm(seg))), C, variance);
}

/// Elbow, two fixed axes (joint_axes.hpp): h = (C_ua j1) . (C_fa j2) - c with j1 the flexion axis
/// in the upper-arm unit's frame, j2 the pronation axis in the forearm unit's, c = j1^T mean(M) j2
/// the constraint's constant; 0 for every flexion and pronation. H = -(b x a) on dth_ua, (b x a)
/// on dth_fa with a = C_ua j1, b = C_fa j2 (q = Exp(dth) q_est). The axes are in the units' frames:
/// the mountings do not enter.
template <typename T>
inline FusionScalarModel<T> fusion_elbow_model(const ArmFusionNominal<T>& x, const Vec3<T>& j1_ua,
                                               const Vec3<T>& j2_fa, T c, T variance) {
  using I = ArmFusionIdx;
  FusionScalarModel<T> m;
  const Vec3<T> a = quat_rotate(x.q_nav_ua, j1_ua);
  const Vec3<T> b = quat_rotate(x.q_nav_fa, j2_fa);
  const Vec3<T> bxa = b.cross(a);
  m.predicted = a.dot(b) - c;
  m.H.template segment<3>(I::kAttUa) = -bxa.transpose();
  m.H.template segment<3>(I::kAttFa) = bxa.transpose();
  m.variance = variance;
  m.valid = all_finite(a) && all_finite(b) && is_finite(c);
  return m;
}

}  // namespace bracelet::kernels
