// The models of the tag-mode INS/UWB filter (tag_ins.hpp): the nominal strapdown propagation of
// one IMU sample, its error-state transition F, and the range model with a per-anchor bias. Each is
// tested against finite differences (tests/tag/test_tag_ins.cpp).
//
// Error state (nav frame = anchor frame, ENU, z up):
//   x = [dp (3), dv (3), dtheta (3), dbg (3), dba (3), dl (3), dbr (n_anchors)]
// with p = p^ + dp, v = v^ + dv, q_nav_body = Exp(dtheta) (x) q^ (a nav-frame attitude error, as
// OrientEskf's), gyro bias bg = bg^ + dbg, accelerometer bias ba = ba^ + dba (body frame), range
// bias br_i = br_i^ + dbr_i, and the lever arm l (body frame) from the IMU to the UWB antenna,
// l = l^ + dl (constant). SI units.
//
// Nominal propagation over dt with the body rate w and the specific force f (zero-order hold):
//   a = C(q) (f - ba) + g,  p' = p + v dt + a dt^2 / 2,  v' = v + a dt,  q' = q (x) Exp((w - bg)
//   dt).
// Its first-order error transition (exact derivatives of the above at the nominal, tested):
//   dp' = dp + dv dt + (dt^2 / 2) (-[C(f - ba)]x dtheta - C dba)
//   dv' = dv + dt (-[C(f - ba)]x dtheta - C dba)
//   dtheta' = dtheta - C(q') Jr((w - bg) dt) dt dbg
// Range: the antenna at p_a = p + C(q) l, z_i = |p_a - a_i| + b_calib_i + br_i, with u the unit
// vector (p_a - a_i) / |p_a - a_i|: H = [u^T (dp), -u^T [C l]x (dtheta), u^T C (dl), 1 (br_i)].
// Pure: no heap, no I/O, no exceptions; templated on the scalar (double, float).
#pragma once

#include <Eigen/Core>

#include "bracelet/kernels/quaternion.hpp"
#include "bracelet/kernels/rotation.hpp"
#include "bracelet/kernels/scalar.hpp"

namespace bracelet::kernels {

/// The core error states before the range biases (the strapdown 15 and the lever arm).
inline constexpr int kTagInsCoreStates = 18;
/// The strapdown block of the transition (the lever arm's block is the identity).
inline constexpr int kTagInsNavStates = 15;
/// Indices into the error state.
inline constexpr int kTagInsP = 0, kTagInsV = 3, kTagInsTheta = 6, kTagInsBg = 9, kTagInsBa = 12,
                     kTagInsL = 15, kTagInsBr = 18;

template <typename T>
struct TagInsNominal {
  Vec3<T> p_nav_m = Vec3<T>::Zero();
  Vec3<T> v_nav_m_s = Vec3<T>::Zero();
  Quat<T> q_nav_body = Quat<T>(T(1), T(0), T(0), T(0));
  Vec3<T> bg_rad_s = Vec3<T>::Zero();      ///< gyro bias, body frame
  Vec3<T> ba_m_s2 = Vec3<T>::Zero();       ///< accelerometer bias, body frame
  Vec3<T> lever_body_m = Vec3<T>::Zero();  ///< IMU to UWB antenna, body frame
};

/// Gravity in the nav frame (ENU): [0, 0, -g].
template <typename T>
inline Vec3<T> tag_ins_gravity(T g_m_s2) {
  return Vec3<T>(T(0), T(0), -g_m_s2);
}

/// One strapdown step of the nominal state over dt (see the file comment).
template <typename T>
inline TagInsNominal<T> tag_ins_propagate_nominal(const TagInsNominal<T>& x,
                                                  const Vec3<T>& gyr_rad_s, const Vec3<T>& acc_m_s2,
                                                  T dt_s, T g_m_s2) {
  TagInsNominal<T> y = x;
  const Mat3<T> c = quat_to_rotmat(x.q_nav_body);
  const Vec3<T> a = c * Vec3<T>(acc_m_s2 - x.ba_m_s2) + tag_ins_gravity(g_m_s2);
  y.p_nav_m = x.p_nav_m + x.v_nav_m_s * dt_s + a * (dt_s * dt_s * T(0.5));
  y.v_nav_m_s = x.v_nav_m_s + a * dt_s;
  const Vec3<T> phi = Vec3<T>(gyr_rad_s - x.bg_rad_s) * dt_s;
  y.q_nav_body = quat_normalized(quat_mul(x.q_nav_body, quat_exp(phi)));
  return y;
}

/// The 15 x 15 error-state transition of that step at the nominal x (see the file comment); the
/// lever arm's and the range biases' blocks are the identity.
template <typename T>
inline Eigen::Matrix<T, kTagInsNavStates, kTagInsNavStates> tag_ins_error_transition(
    const TagInsNominal<T>& x, const Vec3<T>& gyr_rad_s, const Vec3<T>& acc_m_s2, T dt_s) {
  using M15 = Eigen::Matrix<T, kTagInsNavStates, kTagInsNavStates>;
  M15 f = M15::Identity();
  const Mat3<T> c = quat_to_rotmat(x.q_nav_body);
  const Mat3<T> fa = -skew(Vec3<T>(c * Vec3<T>(acc_m_s2 - x.ba_m_s2)));  // d a / d dtheta
  const Mat3<T> i3 = Mat3<T>::Identity();
  const T h2 = dt_s * dt_s * T(0.5);
  f.template block<3, 3>(kTagInsP, kTagInsV) = i3 * dt_s;
  f.template block<3, 3>(kTagInsP, kTagInsTheta) = fa * h2;
  f.template block<3, 3>(kTagInsP, kTagInsBa) = -c * h2;
  f.template block<3, 3>(kTagInsV, kTagInsTheta) = fa * dt_s;
  f.template block<3, 3>(kTagInsV, kTagInsBa) = -c * dt_s;
  const Vec3<T> phi = Vec3<T>(gyr_rad_s - x.bg_rad_s) * dt_s;
  const Mat3<T> c_new = quat_to_rotmat(quat_normalized(quat_mul(x.q_nav_body, quat_exp(phi))));
  f.template block<3, 3>(kTagInsTheta, kTagInsBg) = -c_new * right_jacobian_first_order(phi) * dt_s;
  return f;
}

/// Applies an error state to the nominal (p, v, bg, ba added; q <- Exp(dtheta) (x) q).
template <typename T, typename Derived>
inline void tag_ins_inject(TagInsNominal<T>& x, const Eigen::MatrixBase<Derived>& dx) {
  x.p_nav_m += dx.template segment<3>(kTagInsP);
  x.v_nav_m_s += dx.template segment<3>(kTagInsV);
  x.q_nav_body = quat_normalized(
      quat_mul(quat_exp(Vec3<T>(dx.template segment<3>(kTagInsTheta))), x.q_nav_body));
  x.bg_rad_s += dx.template segment<3>(kTagInsBg);
  x.ba_m_s2 += dx.template segment<3>(kTagInsBa);
  x.lever_body_m += dx.template segment<3>(kTagInsL);
}

template <typename T>
struct TagRangeModel {
  T range_m = T(0);                                                 ///< predicted range [m]
  Eigen::Matrix<T, 1, 3> H_p = Eigen::Matrix<T, 1, 3>::Zero();      ///< d range / d dp
  Eigen::Matrix<T, 1, 3> H_theta = Eigen::Matrix<T, 1, 3>::Zero();  ///< d range / d dtheta
  Eigen::Matrix<T, 1, 3> H_l = Eigen::Matrix<T, 1, 3>::Zero();      ///< d range / d dl
  bool valid = false;  ///< false closer than min_distance_m to the anchor; d / d bias = 1
};

/// The range from the antenna of the nominal x to an anchor at a_nav_m with the total bias bias_m
/// (calibration + state).
template <typename T>
inline TagRangeModel<T> tag_range_model(const TagInsNominal<T>& x, const Vec3<T>& a_nav_m, T bias_m,
                                        T min_distance_m) {
  TagRangeModel<T> m;
  const Mat3<T> c = quat_to_rotmat(x.q_nav_body);
  const Vec3<T> cl = c * x.lever_body_m;
  const Vec3<T> d = x.p_nav_m + cl - a_nav_m;
  const T dist = norm(d);
  if (!(dist > min_distance_m) || !is_finite(dist)) return m;
  m.range_m = dist + bias_m;
  const Eigen::Matrix<T, 1, 3> u = (d / dist).transpose();
  m.H_p = u;
  m.H_theta = -u * skew(cl);
  m.H_l = u * c;
  m.valid = true;
  return m;
}

}  // namespace bracelet::kernels
