// Quaternion algebra of the paper (Shi et al. 2023, eq. 1-6). Scalar first: q = [w x y z].
//
// Convention: q_nav_body rotates body-frame vectors into the navigation frame,
//   v_nav = q (x) [0 v_body] (x) q* = C(q) v_body.
// The navigation frame is the paper's: z up, magnetic reference in the y-z plane (eq. 12-15),
// i.e. ENU with y towards magnetic north (the `NavFrame::kEnu` convention below).
#pragma once

#include <Eigen/Core>

#include "bracelet/kernels/scalar.hpp"

namespace bracelet::kernels {

/// Navigation-frame conventions. Only ENU is used by the paper and this project; the enum makes the
/// choice explicit where a frame is set (as Fusion's FusionConvention does).
enum class NavFrame : std::uint8_t {
  kEnu,  ///< x east, y north (magnetic), z up: gravity reference [0 0 1], field in the y-z plane
};

/// A quaternion as a 4-vector [w x y z] so that RK4 and gradient steps are plain vector arithmetic.
template <typename T>
using Quat = Vec4<T>;

template <typename T>
inline Quat<T> quat_identity() {
  return Quat<T>(T(1), T(0), T(0), T(0));
}

/// Hamilton product a (x) b (eq. 2).
template <typename T>
inline Quat<T> quat_mul(const Quat<T>& a, const Quat<T>& b) {
  return Quat<T>(a(0) * b(0) - a(1) * b(1) - a(2) * b(2) - a(3) * b(3),
                 a(0) * b(1) + a(1) * b(0) + a(2) * b(3) - a(3) * b(2),
                 a(0) * b(2) - a(1) * b(3) + a(2) * b(0) + a(3) * b(1),
                 a(0) * b(3) + a(1) * b(2) - a(2) * b(1) + a(3) * b(0));
}

/// Conjugate q* (eq. 3); the inverse of a unit quaternion.
template <typename T>
inline Quat<T> quat_conj(const Quat<T>& q) {
  return Quat<T>(q(0), -q(1), -q(2), -q(3));
}

/// Unit quaternion q/|q| (eq. 4). A zero or non-finite q gives the identity.
template <typename T>
inline Quat<T> quat_normalized(const Quat<T>& q) {
  Quat<T> out = quat_identity<T>();
  normalize_into(q, out);
  return out;
}

/// Rotation matrix C(q) with v_nav = C v_body (eq. 5).
template <typename T>
inline Mat3<T> quat_to_rotmat(const Quat<T>& q) {
  const T w = q(0), x = q(1), y = q(2), z = q(3);
  const T one(1), two(2);
  Mat3<T> c;
  c << one - two * (y * y + z * z), two * (x * y - w * z), two * (x * z + w * y),
      two * (x * y + w * z), one - two * (x * x + z * z), two * (y * z - w * x),
      two * (x * z - w * y), two * (y * z + w * x), one - two * (x * x + y * y);
  return c;
}

/// Rotates a body vector into the navigation frame: C(q) v (eq. 5), without forming C.
template <typename T>
inline Vec3<T> quat_rotate(const Quat<T>& q, const Vec3<T>& v) {
  const Quat<T> p(T(0), v(0), v(1), v(2));
  const Quat<T> r = quat_mul(quat_mul(q, p), quat_conj(q));
  return Vec3<T>(r(1), r(2), r(3));
}

/// Quaternion rate q_dot = 1/2 q (x) [0 w] for a body rate w (eq. 6).
template <typename T>
inline Quat<T> quat_rate(const Quat<T>& q, const Vec3<T>& gyr_rad_s) {
  const T h(0.5);
  const T wx = gyr_rad_s(0), wy = gyr_rad_s(1), wz = gyr_rad_s(2);
  return Quat<T>(h * (-q(1) * wx - q(2) * wy - q(3) * wz), h * (q(0) * wx + q(2) * wz - q(3) * wy),
                 h * (q(0) * wy - q(1) * wz + q(3) * wx), h * (q(0) * wz + q(1) * wy - q(2) * wx));
}

/// Quaternion of a rotation matrix (Shepperd's method: the largest of the four candidates is taken,
/// so no division by a small number). Returns a unit quaternion with w >= 0.
template <typename T>
inline Quat<T> quat_from_rotmat(const Mat3<T>& c) {
  const T one(1), quarter(0.25);
  const T tr = c(0, 0) + c(1, 1) + c(2, 2);
  Quat<T> q;
  if (tr >= c(0, 0) && tr >= c(1, 1) && tr >= c(2, 2)) {
    const T s = sqrt_of(one + tr) * T(2);  // s = 4w
    q << quarter * s, (c(2, 1) - c(1, 2)) / s, (c(0, 2) - c(2, 0)) / s, (c(1, 0) - c(0, 1)) / s;
  } else if (c(0, 0) >= c(1, 1) && c(0, 0) >= c(2, 2)) {
    const T s = sqrt_of(one + c(0, 0) - c(1, 1) - c(2, 2)) * T(2);  // s = 4x
    q << (c(2, 1) - c(1, 2)) / s, quarter * s, (c(0, 1) + c(1, 0)) / s, (c(0, 2) + c(2, 0)) / s;
  } else if (c(1, 1) >= c(2, 2)) {
    const T s = sqrt_of(one + c(1, 1) - c(0, 0) - c(2, 2)) * T(2);  // s = 4y
    q << (c(0, 2) - c(2, 0)) / s, (c(0, 1) + c(1, 0)) / s, quarter * s, (c(1, 2) + c(2, 1)) / s;
  } else {
    const T s = sqrt_of(one + c(2, 2) - c(0, 0) - c(1, 1)) * T(2);  // s = 4z
    q << (c(1, 0) - c(0, 1)) / s, (c(0, 2) + c(2, 0)) / s, (c(1, 2) + c(2, 1)) / s, quarter * s;
  }
  if (q(0) < T(0)) q = -q;
  return quat_normalized(q);
}

/// Orientation q_nav_body from one accelerometer (specific force, points up at rest) and one
/// magnetometer sample, ENU: up = a/|a|, east = m x up, north = up x east. Returns false, leaving q
/// untouched, when either vector has zero norm or they are parallel.
template <typename T>
inline bool quat_from_acc_mag(const Vec3<T>& acc, const Vec3<T>& mag, Quat<T>& q_nav_body) {
  Vec3<T> up, m;
  if (!normalize_into(acc, up) || !normalize_into(mag, m)) return false;
  Vec3<T> east;
  if (!normalize_into(Vec3<T>(m.cross(up)), east)) return false;
  const Vec3<T> north = up.cross(east);
  Mat3<T> c;  // rows: navigation axes expressed in the body frame
  c.row(0) = east.transpose();
  c.row(1) = north.transpose();
  c.row(2) = up.transpose();
  q_nav_body = quat_from_rotmat(c);
  return true;
}

/// Orientation from the accelerometer alone (6D): the smallest rotation taking the measured up
/// direction to the navigation z axis; heading is left at zero in that sense. Returns false for a
/// zero-norm accelerometer.
template <typename T>
inline bool quat_from_acc(const Vec3<T>& acc, Quat<T>& q_nav_body) {
  Vec3<T> up;
  if (!normalize_into(acc, up)) return false;
  // q rotates up (body) onto e_z: q = [1 + up_z, up_y, -up_x, 0] normalised (up x e_z = [up_y,
  // -up_x, 0]).
  const T w = T(1) + up(2);
  if (!(w > T(1e-6))) {  // upside down: rotate by pi about x
    q_nav_body = Quat<T>(T(0), T(1), T(0), T(0));
    return true;
  }
  q_nav_body = quat_normalized(Quat<T>(w, up(1), -up(0), T(0)));
  return true;
}

}  // namespace bracelet::kernels
