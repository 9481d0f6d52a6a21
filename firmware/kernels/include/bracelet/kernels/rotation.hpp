// Rotation helpers shared by the filters: the skew matrix, the quaternion exponential of a rotation
// vector (and of a body rate over a step), the quaternion logarithm, two atan2 functions and the
// first-order right Jacobian of Exp. Scalar-first quaternions as in quaternion.hpp; no
// transcendental functions where a fixed-point scalar has none.
//
// Two of them exist twice on purpose, because the filters' numbers depend on their rounding:
// - atan2_std_or_poly and atan2_series are different approximations (the arm filter's and the
//   orientation filter's), see their comments;
// - quat_exp and quat_delta_from_rate share one series (quat_exp_half_series) but not its inputs:
//   quat_exp halves the rotation vector, sums |h|^2 with Eigen's dot and normalises the result;
//   quat_delta_from_rate halves dt, sums |h|^2 left to right and leaves the normalisation to the
//   caller. Eigen's dot of a 3-vector adds in another order for float (and without SIMD for
//   double), so the two are kept apart to keep every filter's result to the last bit.
#pragma once

#include <Eigen/Core>

#include "bracelet/kernels/fixed.hpp"
#include "bracelet/kernels/quaternion.hpp"
#include "bracelet/kernels/scalar.hpp"

namespace bracelet::kernels {

/// [v]x: the cross-product matrix, [v]x w = v x w.
template <typename T>
inline Mat3<T> skew(const Vec3<T>& v) {
  Mat3<T> m;
  m << T(0), -v(2), v(1), v(2), T(0), -v(0), -v(1), v(0), T(0);
  return m;
}

/// [cos |h|, sin |h| h / |h|] for a half rotation vector h with h2 = |h|^2, by the series to h^6
/// (cos) and h^7 (sin); not normalised. Error < 1e-8 for |h| <= 0.5 rad.
template <typename T>
inline Quat<T> quat_exp_half_series(const Vec3<T>& h, T h2) {
  const T c = T(1) - h2 * (T(0.5) - h2 * (T(1.0 / 24.0) - h2 * T(1.0 / 720.0)));
  const T s = T(1) - h2 * (T(1.0 / 6.0) - h2 * (T(1.0 / 120.0) - h2 * T(1.0 / 5040.0)));
  return Quat<T>(c, s * h(0), s * h(1), s * h(2));
}

/// Exp of a rotation vector as a unit quaternion, by series (|phi| <= 1 rad: error < 1e-8), no
/// transcendental functions (usable for every scalar). The arm filter's.
template <typename T>
inline Quat<T> quat_exp(const Vec3<T>& phi_rad) {
  const Vec3<T> h = phi_rad * T(0.5);
  return quat_normalized(quat_exp_half_series(h, T(h.dot(h))));
}

/// Exact rotation quaternion of a body rate over dt as a series (|w dt| <= 0.5 rad: error < 1e-8):
/// [cos(h), sin(h) w/|w|], h = |w| dt / 2, no transcendental functions (fixed point). Not
/// normalised (the caller normalises the product). The orientation filter's.
template <typename T>
inline Quat<T> quat_delta_from_rate(const Vec3<T>& w_rad_s, T dt_s) {
  const Vec3<T> h = w_rad_s * (dt_s * T(0.5));  // half rotation vector [rad]
  const T h2 = h(0) * h(0) + h(1) * h(1) + h(2) * h(2);
  return quat_exp_half_series(h, h2);
}

/// atan2(y, x): std::atan2 for double and float; for fixed point a polynomial, |error| < 1.1e-5
/// rad (Abramowitz & Stegun 4.4.49 on the octant). The arm filter's (quat_log, the heading and the
/// humeral elevation).
template <typename T>
inline T atan2_std_or_poly(T y, T x) {
  if constexpr (!fx::is_fixed_v<T>) {
    using std::atan2;
    return atan2(y, x);
  }
  const T ay = y < T(0) ? -y : y, ax = x < T(0) ? -x : x;
  if (ay == T(0) && ax == T(0)) return T(0);
  const bool swap = ay > ax;
  const T t = swap ? ax / ay : ay / ax;
  const T t2 = t * t;
  T a = t * (T(0.9998660) +
             t2 * (T(-0.3302995) + t2 * (T(0.1801410) + t2 * (T(-0.0851330) + t2 * T(0.0208351)))));
  if (swap) a = T(1.5707963267948966) - a;
  if (x < T(0)) a = T(3.141592653589793) - a;
  return y < T(0) ? -a : a;
}

/// atan2(y, x) by the same series for every scalar, |error| < 3e-7 rad, exact slope 1 at 0
/// (heading innovations are small: their gain must not be scaled). Octant reduction to t in [0, 1],
/// half-angle reduction u = t / (1 + sqrt(1 + t^2)) <= tan(pi/8), then the odd series of atan to
/// u^13. atan2(0, 0) = 0. The orientation filter's heading.
template <typename T>
inline T atan2_series(T y, T x) {
  const T ay = y < T(0) ? -y : y, ax = x < T(0) ? -x : x;
  if (ay == T(0) && ax == T(0)) return T(0);
  const bool swap = ay > ax;
  const T t = swap ? ax / ay : ay / ax;  // in [0, 1]
  const T u = t / (T(1) + sqrt_of(T(1) + t * t));
  const T u2 = u * u;
  const T series =
      T(1) - u2 * (T(1.0 / 3.0) -
                   u2 * (T(1.0 / 5.0) -
                         u2 * (T(1.0 / 7.0) -
                               u2 * (T(1.0 / 9.0) - u2 * (T(1.0 / 11.0) - u2 * T(1.0 / 13.0))))));
  T a = T(2) * u * series;
  const T half_pi = T(1.5707963267948966), pi = T(3.141592653589793);
  if (swap) a = half_pi - a;
  if (x < T(0)) a = pi - a;
  return y < T(0) ? -a : a;
}

/// Log of a unit quaternion as a rotation vector [rad], the inverse of quat_exp: the shorter way
/// round (q and -q give the same vector), by atan2 of |v| and w (exact for any angle below pi).
template <typename T>
inline Vec3<T> quat_log(const Quat<T>& q) {
  const T sign = q(0) < T(0) ? T(-1) : T(1);
  const Vec3<T> v(q(1) * sign, q(2) * sign, q(3) * sign);
  const T n = norm(v);
  if (!(n > T(0))) return Vec3<T>(Vec3<T>::Zero());
  return Vec3<T>(v * (T(2) * atan2_std_or_poly(n, T(q(0) * sign)) / n));
}

/// The right Jacobian of Exp to first order in phi: Jr(phi) = I - [phi]x / 2, with
/// Exp(phi + d) = Exp(phi) (x) Exp(Jr(phi) d) for small d.
template <typename T>
inline Mat3<T> right_jacobian_first_order(const Vec3<T>& phi_rad) {
  return Mat3<T>::Identity() - skew(phi_rad) * T(0.5);
}

}  // namespace bracelet::kernels
