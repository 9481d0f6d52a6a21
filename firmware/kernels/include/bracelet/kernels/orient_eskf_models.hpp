// The measurement models of the orientation filter OrientEskf (orient_eskf.hpp) and the blocks of
// its propagation Jacobian, each tested against finite differences (tests/orientation). The error
// state is [d_theta (nav frame), d_b (body frame)] with q = Exp(d_theta) (x) q_est; "the design
// note" below is orient_eskf.hpp's.
#pragma once

#include <Eigen/Core>

#include "bracelet/kernels/quaternion.hpp"
#include "bracelet/kernels/rotation.hpp"
#include "bracelet/kernels/scalar.hpp"

namespace bracelet::kernels {

/// Tilt measurement model: for a nav-frame unit up vector u = C(q_est) a/|a| the nav attitude error
/// is measured as z = [u_y, -u_x] (d_theta_x, d_theta_y); exact to first order, H = [I2 0].
template <typename T>
inline Eigen::Matrix<T, 2, 1> tilt_measurement(const Vec3<T>& up_nav) {
  return Eigen::Matrix<T, 2, 1>(up_nav(1), -up_nav(0));
}

/// d z_tilt / d [d_theta] at the estimate: [I2 0] (constant; the filter's H).
template <typename T>
inline Eigen::Matrix<T, 2, 3> tilt_measurement_jacobian() {
  Eigen::Matrix<T, 2, 3> h = Eigen::Matrix<T, 2, 3>::Zero();
  h(0, 0) = T(1);
  h(1, 1) = T(1);
  return h;
}

/// Heading measurement model: for m_nav = C(q_est) m the nav heading error d_theta_z is
/// atan2(m_nav_x, m_nav_y) (reference field in the y-z plane, paper eq. 15); H = e_z.
template <typename T>
inline T heading_measurement(const Vec3<T>& m_nav) {
  return atan2_series(m_nav(0), m_nav(1));
}

/// Full d z_heading / d [d_theta] at the estimate for a predicted nav field m_nav in the y-z
/// plane: [0, -m_z / m_y, 1]. The filter uses H = e_z only (heading-only by design: the
/// magnetometer must not touch inclination); the dropped term is the dip coupling of a tilt error.
template <typename T>
inline Eigen::Matrix<T, 1, 3> heading_measurement_jacobian(const Vec3<T>& m_nav) {
  Eigen::Matrix<T, 1, 3> h;
  h << T(0), -m_nav(2) / m_nav(1), T(1);
  return h;
}

/// Propagation Jacobian of the nav attitude error w.r.t. the gyro scale-factor error s (true rate
/// (1 + s) w - b) over one step dt: d(d_theta) / d(s) = C(q) diag(w) dt (rad per unit scale).
template <typename T>
inline Mat3<T> attitude_scale_jacobian(const Quat<T>& q_nav_body, const Vec3<T>& w_rad_s, T dt_s) {
  return quat_to_rotmat(q_nav_body) * Vec3<T>(w_rad_s * dt_s).asDiagonal();
}

/// Propagation Jacobian of the nav attitude error w.r.t. the body gyro-bias error over one step
/// dt: d(d_theta) / d(d_b) = -C(q) dt (rad per rad/s), the F_tb block of the design note.
template <typename T>
inline Mat3<T> attitude_bias_jacobian(const Quat<T>& q_nav_body, T dt_s) {
  return quat_to_rotmat(q_nav_body) * (-dt_s);
}

}  // namespace bracelet::kernels
