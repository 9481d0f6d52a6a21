// The paper's IMU/UWB Kalman filter per segment (Shi et al. 2023, eq. 27-37), three ways:
//
//   `imu_uwb`            ImuUwbFixes::as_run(): eq. 29-30 rotating about the shoulder and the elbow
//                        (the only reading under which the paper's Table 3 is possible), every
//                        other choice as printed;
//   `imu_uwb_literal`    ImuUwbFixes::paper(): the equations as written (every fix off): eq. 29
//                        rotates the unit about the anchor-frame origin, metres off;
//   `imu_uwb_corrected`  ImuUwbFixes::corrected(): what is evidently wrong fixed, each fix one flag
//                        (named at the place it acts, tests/arm/test_imu_uwb.cpp covers each).
//
// State per segment x = [p (3), q (4)] (eq. 27): p the sensor unit's position in the navigation
// (anchor) frame [m], q = q_nav_body. One tick (100 Hz):
//   q_t = Madgwick step of q_{t-1} with the gyro minus bias (eq. 28; RK4 by default);
//   upper arm   p_t = C_t C_{t-1}^T p_{t-1}                                    (eq. 29)
//   forearm     p^f_t = p^u_t + C^f_t C^f_{t-1}^T (p^f_{t-1} - p^u_{t-1})      (eq. 30)
//   P = F P F^T + L Q L^T, F (eq. 31), L (eq. 32), Q = sigma_G^2 I4 (eq. 35)    (eq. 36)
//   with a UWB position z (10 Hz): H = [I 0] (eq. 33-34), R = sigma_P^2 I3 (eq. 35),
//   K = P H^T (H P H^T + R)^-1, x += K (z - h(x)), P = (I - K H) P            (eq. 37)
//
// Choices where the paper is ambiguous (also in host-sim/sim/METHODS.md):
//   - F's quaternion block is the transition matrix of the gyro integration, dq_t/dq_{t-1} of the
//   RK4
//     (or Euler) step with the gradient term and the normalisation left out (the integration is
//     linear in q, so this block is exact for it). F's position block as written is C_{t-1}
//     C_{t-1}^T = I.
//   - L (eq. 32) maps a 4-vector rate noise n [rad/s] into the quaternion as (dt/2) q (x) n, so
//   that
//     Q = sigma_G^2 I4 is 4 x 4 as eq. 35 has it; the position rows of L are zero (as written).
//   - eq. 30's p^u are the upper-arm filter's posterior estimates at t and t-1 (the upper arm is
//   run
//     first each tick); the forearm filter treats them as known inputs (no cross-covariance).
//   - The KF's posterior q is the next Madgwick step's starting point (the two are one state).
//   - eq. 28's gyro bias b is a parameter (the paper gives no way to estimate it); host-sim sets it
//   from
//     the still period that starts each trial.
//   - After an update q is renormalised; the covariance is not projected.
//   - Update in Joseph form, symmetrised; an update whose innovation covariance is not positive
//   definite
//     or non-finite is skipped and flagged.
// Pure: no heap, no I/O, no exceptions. Scalar-templated; see README/METHODS for fixed point
// limits.
#pragma once

#include <cstdint>

#include <Eigen/Core>

#include "bracelet/kernels/arm_imu_only.hpp"
#include "bracelet/kernels/arm_model.hpp"
#include "bracelet/kernels/madgwick.hpp"
#include "bracelet/kernels/quaternion.hpp"
#include "bracelet/kernels/rotation.hpp"
#include "bracelet/kernels/scalar.hpp"

namespace bracelet::kernels {

template <typename T>
using Vec7 = Eigen::Matrix<T, 7, 1>;
template <typename T>
using Mat7 = Eigen::Matrix<T, 7, 7>;
template <typename T>
using Mat4 = Eigen::Matrix<T, 4, 4>;
template <typename T>
using Mat34 = Eigen::Matrix<T, 3, 4>;

// ---- Rotation helpers with exact Jacobians
// ---------------------------------------------------------- rot_h(q, v) = (w^2 - u.u) v + 2 (u.v)
// u + 2 w (u x v): equals C(q) v for a unit q and is a quadratic form in q, so its Jacobian is
// exact everywhere (tests compare it with finite differences).

template <typename T>
inline Vec3<T> rot_h(const Quat<T>& q, const Vec3<T>& v) {
  const T w = q(0);
  const Vec3<T> u(q(1), q(2), q(3));
  return v * (w * w - u.dot(u)) + u * (T(2) * u.dot(v)) + u.cross(v) * (T(2) * w);
}

/// d rot_h(q, v) / d q, columns w, x, y, z.
template <typename T>
inline Mat34<T> rot_h_jacobian(const Quat<T>& q, const Vec3<T>& v) {
  const T w = q(0);
  const Vec3<T> u(q(1), q(2), q(3));
  const T two(2);
  const Mat3<T> vx = skew(v);  // [v]x
  Mat34<T> j;
  j.col(0) = (v * w + u.cross(v)) * two;
  j.template rightCols<3>() =
      (Mat3<T>::Identity() * u.dot(v) + u * v.transpose() - v * u.transpose() - vx * w) * two;
  return j;
}

/// rot_h(q*, v) = C(q)^T v and its Jacobian with respect to q.
template <typename T>
inline Vec3<T> rot_h_transpose(const Quat<T>& q, const Vec3<T>& v) {
  return rot_h(quat_conj(q), v);
}
template <typename T>
inline Mat34<T> rot_h_transpose_jacobian(const Quat<T>& q, const Vec3<T>& v) {
  Mat34<T> j = rot_h_jacobian(quat_conj(q), v);
  j.template rightCols<3>() = -j.template rightCols<3>();
  return j;
}

/// Left-multiplication matrix: q (x) n = quat_left_matrix(q) n.
template <typename T>
inline Mat4<T> quat_left_matrix(const Quat<T>& q) {
  Mat4<T> m;
  m << q(0), -q(1), -q(2), -q(3), q(1), q(0), -q(3), q(2), q(2), q(3), q(0), -q(1), q(3), -q(2),
      q(1), q(0);
  return m;
}

/// Transition matrix of one gyro-integration step (eq. 7 or eq. 8; linear in q):
/// q_t = M q_{t-1}, with the same rates the Madgwick step uses.
template <typename T>
inline Mat4<T> integration_transition(Integration integ, const Vec3<T>& w_prev, const Vec3<T>& w,
                                      T dt_s) {
  Mat4<T> m;
  const Vec3<T> w_mid = (w_prev + w) * T(0.5);
  for (int i = 0; i < 4; ++i) {
    Quat<T> e = Quat<T>::Zero();
    e(i) = T(1);
    m.col(i) =
        integ == Integration::kEuler ? euler_step(e, w, dt_s) : rk4_step(e, w_prev, w_mid, w, dt_s);
  }
  return m;
}

/// The position part of the process model about a pivot a (eq. 29/30 and their fixes):
/// p_t = a_t + C(q_t) C(q_{t-1})^T (p_{t-1} - a_{t-1}).
template <typename T>
inline Vec3<T> rotate_about(const Vec3<T>& p_prev, const Quat<T>& q_prev, const Quat<T>& q_t,
                            const Vec3<T>& pivot_prev, const Vec3<T>& pivot_t) {
  return pivot_t + rot_h(q_t, rot_h_transpose(q_prev, Vec3<T>(p_prev - pivot_prev)));
}

/// d n(q) / d q at a unit q for the normalisation n(q) = q / |q|, scaled by 1/|x| for x = q |x|:
/// (I - q q^T) / |x|. The filter normalises every quaternion, so its true Jacobians carry this
/// factor (without it, the radial, unobservable direction of q would leak into position).
template <typename T>
inline Mat4<T> normalisation_jacobian(const Quat<T>& q_unit, T x_norm) {
  return (Mat4<T>::Identity() - q_unit * q_unit.transpose()) / x_norm;
}

/// The position process as the filter runs it, for unit q_{t-1} and q_t = n(M q_{t-1}):
/// p_t = a_t + C(n(M q)) C(q)^T (p - a_{t-1}).
template <typename T>
inline Vec3<T> position_process(const Vec3<T>& p_prev, const Quat<T>& q_prev, const Mat4<T>& m,
                                const Vec3<T>& pivot_prev, const Vec3<T>& pivot_t) {
  return rotate_about(p_prev, q_prev, quat_normalized(Quat<T>(m * q_prev)), pivot_prev, pivot_t);
}

/// d p_t / d q_{t-1} of position_process() at a unit q_prev (the coupling eq. 31 drops):
/// J_rot(q_t, C_{t-1}^T d) N_t M + C_t J_rotT(q_{t-1}, d) N_{t-1}, N the normalisation Jacobians.
template <typename T>
inline Mat34<T> position_process_jacobian_q(const Vec3<T>& p_prev, const Quat<T>& q_prev,
                                            const Mat4<T>& m, const Vec3<T>& pivot_prev) {
  const Quat<T> mq = m * q_prev;
  const T mq_norm = norm(mq);
  const Quat<T> q_t = mq / mq_norm;
  const Vec3<T> d = p_prev - pivot_prev;
  const Vec3<T> b = rot_h_transpose(q_prev, d);
  const Mat3<T> c_t = quat_to_rotmat(q_t);
  return Mat34<T>(rot_h_jacobian(q_t, b) * normalisation_jacobian(q_t, mq_norm) * m +
                  c_t * rot_h_transpose_jacobian(q_prev, d) * normalisation_jacobian(q_prev, T(1)));
}

/// d q_t / d q_{t-1} of q_t = n(M q_{t-1}).
template <typename T>
inline Mat4<T> quat_process_jacobian(const Quat<T>& q_prev, const Mat4<T>& m) {
  const Quat<T> mq = m * q_prev;
  const T mq_norm = norm(mq);
  return Mat4<T>(normalisation_jacobian(Quat<T>(mq / mq_norm), mq_norm) * m);
}

// ---- Filter
// ---------------------------------------------------------------------------------------

/// Each fix of `imu_uwb_corrected` as one switch. paper(): all off = the equations as written.
struct ImuUwbFixes {
  /// FIX rotate-about-shoulder: eq. 29 rotates p about the frame origin; right only if positions
  /// are measured from the shoulder. Fixed: p_t = s + C_t C_{t-1}^T (p_{t-1} - s).
  bool rotate_about_shoulder = false;
  /// FIX forearm-through-elbow: eq. 30 turns the whole upper-arm-unit -> forearm-unit vector with
  /// the forearm's rotation. Fixed: the elbow e follows the upper arm (e = p^u + C^u (elbow - unit
  /// offset)), and the forearm rotates about it: p^f_t = e_t + C^f_t C^f_{t-1}^T (p^f_{t-1} -
  /// e_{t-1}).
  bool forearm_through_elbow = false;
  /// FIX true-jacobian: eq. 31's position block C_{t-1} C_{t-1}^T = I and its zero dp/dq block.
  /// Fixed: F_pp = C_t C_{t-1}^T, F_pq = d p_t / d q_{t-1} (position_process_jacobian_q) and
  /// F_qq = d n(M q) / d q (quat_process_jacobian), the Jacobians of the normalised process.
  bool true_jacobian = false;
  /// FIX position-process-noise: eq. 32/35 put no process noise on p (the gain decays like 1/n).
  /// Fixed: a position random walk, Q_p = sigma_pos_rw^2 dt I3.
  bool position_process_noise = false;
  /// FIX full-rank-p0: "all elements of P_iu0 = 0.1" is rank 1 (and stays rank 1 in p). Fixed: a
  /// diagonal P0 = diag(p0_pos_var I3, p0_quat_var I4).
  bool full_rank_p0 = false;
  /// FIX tag-lever-arm: eq. 34's H = [I 0] puts the tag at the IMU. Fixed: h(x) = p + C(q) t (t the
  /// tag offset from the unit, unit frame), H = [I, d(C(n(q)) t)/dq].
  bool tag_lever_arm = false;

  /// Eq. 27-37 as written (`imu_uwb_literal`).
  static constexpr ImuUwbFixes paper() { return ImuUwbFixes{}; }
  /// Eq. 29-30 about the shoulder and the elbow, everything else as written (`imu_uwb`).
  static constexpr ImuUwbFixes as_run() {
    return ImuUwbFixes{true, true, false, false, false, false};
  }
  static constexpr ImuUwbFixes corrected() {
    return ImuUwbFixes{true, true, true, true, true, true};
  }
};

template <typename T>
struct ImuUwbParams {
  /// Orientation step of eq. 28 (RK4 by default, the paper's Algorithm 1).
  MadgwickParams<T> madgwick{};
  /// sigma_G of eq. 35: std of the 4-vector rate noise n in L (eq. 32) [rad/s]. The paper gives no
  /// value; default 0.01 rad/s (about 8x the MPU9250 gyro white noise at 100 Hz, for model error).
  T sigma_g_rad_s = T(0.01);
  /// sigma_P of eq. 35: std of each axis of the UWB position [m]. Default 0.1 m: the paper quotes
  /// the UWB system at 10 cm (x/y).
  T sigma_p_m = T(0.1);
  /// P_iu0 as the paper gives it: every element this value (rank 1) [m^2 and mixed units]. 0.1.
  T p0_all = T(0.1);
  /// Fixed P0 (full_rank_p0): position variance [m^2] (default (0.1 m)^2) and quaternion-component
  /// variance [-] (default (0.02)^2, about 2.3 deg).
  T p0_pos_var_m2 = T(0.01);
  T p0_quat_var = T(4e-4);
  /// Position random walk of position_process_noise [m/sqrt(s)]. Default 0.05 m/sqrt(s): unmodelled
  /// shoulder sway, soft tissue and orientation error moving the unit by a few cm per second.
  T sigma_pos_rw_m_sqrt_s = T(0.05);
  /// eq. 28's gyro bias, subtracted before the step [rad/s].
  Vec3<T> gyr_bias_ua_rad_s = Vec3<T>::Zero();
  Vec3<T> gyr_bias_fa_rad_s = Vec3<T>::Zero();
  ImuUwbFixes fixes{};
};

/// What one segment step did (bit flags).
enum ImuUwbFlag : std::uint8_t {
  kImuUwbUpdated = 1u << 0,        ///< a UWB position was fused
  kImuUwbUpdateSkipped = 1u << 1,  ///< S not positive definite or non-finite: update skipped
  kImuUwbNonFinite = 1u << 2,      ///< the prediction produced a non-finite value: state kept
};

template <typename T>
struct ImuUwbSegmentState {
  Vec3<T> p_nav_m = Vec3<T>::Zero();        ///< unit position, navigation frame
  Quat<T> q_nav_body = quat_identity<T>();  ///< unit orientation
  Mat7<T> cov = Mat7<T>::Zero();            ///< covariance of [p, q]
  // Diagnostics of the last update.
  Vec3<T> innovation_m = Vec3<T>::Zero();
  T nis = T(0);  ///< normalised innovation squared, y^T S^-1 y
};

/// Inverse of a symmetric 3x3 matrix by cofactors. False (out untouched) unless the leading minors
/// are positive (S positive definite) and finite.
template <typename T>
inline bool spd3_inverse(const Mat3<T>& s, Mat3<T>& out) {
  const T m1 = s(0, 0);
  const T m2 = s(0, 0) * s(1, 1) - s(0, 1) * s(1, 0);
  const T c00 = s(1, 1) * s(2, 2) - s(1, 2) * s(2, 1);
  const T c01 = s(1, 2) * s(2, 0) - s(1, 0) * s(2, 2);
  const T c02 = s(1, 0) * s(2, 1) - s(1, 1) * s(2, 0);
  const T det = s(0, 0) * c00 + s(0, 1) * c01 + s(0, 2) * c02;
  if (!(m1 > T(0)) || !(m2 > T(0)) || !(det > T(0)) || !is_finite(det)) return false;
  Mat3<T> adj;
  adj << c00, s(0, 2) * s(2, 1) - s(0, 1) * s(2, 2), s(0, 1) * s(1, 2) - s(0, 2) * s(1, 1), c01,
      s(0, 0) * s(2, 2) - s(0, 2) * s(2, 0), s(0, 2) * s(1, 0) - s(0, 0) * s(1, 2), c02,
      s(0, 1) * s(2, 0) - s(0, 0) * s(2, 1), s(0, 0) * s(1, 1) - s(0, 1) * s(1, 0);
  out = adj / det;
  return all_finite(out);
}

/// One segment's filter. The arm-level ImuUwbArm below runs two of them and supplies the pivots.
template <typename T>
class ImuUwbSegment {
 public:
  using State = ImuUwbSegmentState<T>;

  ImuUwbSegment(const ImuUwbParams<T>& params, Vec3<T> tag_offset_m, Vec3<T> gyr_bias_rad_s)
      : params_(params),
        tag_offset_m_(tag_offset_m),
        gyr_bias_rad_s_(gyr_bias_rad_s),
        mad_(params.madgwick) {}

  void reset(const Vec3<T>& p_nav_m, const Quat<T>& q_nav_body) {
    mad_.reset(q_nav_body);
    state_ = State{};
    state_.p_nav_m = p_nav_m;
    state_.q_nav_body = mad_.state().q_nav_body;
    if (params_.fixes.full_rank_p0) {  // FIX full-rank-p0
      state_.cov.setZero();
      state_.cov.template topLeftCorner<3, 3>() = Mat3<T>::Identity() * params_.p0_pos_var_m2;
      state_.cov.template bottomRightCorner<4, 4>() = Mat4<T>::Identity() * params_.p0_quat_var;
    } else {
      state_.cov.setConstant(params_.p0_all);  // as the paper: all elements of P_iu0 = 0.1
    }
  }

  const State& state() const { return state_; }
  State& state() { return state_; }
  const Madgwick<T>& madgwick() const { return mad_; }

  /// Prediction (eq. 28-32, 36) about the pivot (origin, shoulder, upper-arm unit or elbow; the arm
  /// decides). Returns flags.
  std::uint8_t predict(const ImuSample<T>& imu, const Vec3<T>& pivot_prev, const Vec3<T>& pivot_t) {
    const T dt = params_.madgwick.sample_period_s;
    const Quat<T> q_prev = state_.q_nav_body;
    const Vec3<T> p_prev = state_.p_nav_m;
    const Vec3<T> gyr = imu.gyr_rad_s - gyr_bias_rad_s_;  // eq. 28: w - b
    const Vec3<T> w_prev = mad_.state().has_prev_gyr ? mad_.state().gyr_prev_rad_s : gyr;
    const Mat4<T> m = integration_transition(params_.madgwick.integration, w_prev, gyr, dt);

    mad_.state().q_nav_body = q_prev;
    mad_.update(gyr, imu.acc_m_s2, imu.mag_uT);  // eq. 28
    const Quat<T> q_t = mad_.state().q_nav_body;
    const Vec3<T> p_t = rotate_about(p_prev, q_prev, q_t, pivot_prev, pivot_t);  // eq. 29 / 30

    Mat7<T> f = Mat7<T>::Zero();  // eq. 31
    f.template bottomRightCorner<4, 4>() = m;
    if (params_.fixes.true_jacobian) {  // FIX true-jacobian
      // Of the process as run: q_t = n(M q_{t-1}) (the gradient step is a correction, not
      // dynamics).
      f.template topLeftCorner<3, 3>() = quat_to_rotmat(q_t) * quat_to_rotmat(q_prev).transpose();
      f.template topRightCorner<3, 4>() =
          position_process_jacobian_q(p_prev, q_prev, m, pivot_prev);
      f.template bottomRightCorner<4, 4>() = quat_process_jacobian(q_prev, m);
    } else {
      f.template topLeftCorner<3, 3>() = Mat3<T>::Identity();  // C_{t-1} C_{t-1}^T
    }
    Eigen::Matrix<T, 7, 4> l = Eigen::Matrix<T, 7, 4>::Zero();  // eq. 32
    l.template bottomRows<4>() = quat_left_matrix(q_prev) * (dt * T(0.5));
    const T sg2 = params_.sigma_g_rad_s * params_.sigma_g_rad_s;  // eq. 35, Q = sigma_G^2 I4
    Mat7<T> cov = f * state_.cov * f.transpose() + l * l.transpose() * sg2;  // eq. 36
    if (params_.fixes.position_process_noise) {  // FIX position-process-noise
      const T rw = params_.sigma_pos_rw_m_sqrt_s;
      cov.template topLeftCorner<3, 3>() += Mat3<T>::Identity() * (rw * rw * dt);
    }
    if (!all_finite(p_t) || !all_finite(cov)) {
      mad_.state().q_nav_body = q_prev;
      return kImuUwbNonFinite;
    }
    state_.p_nav_m = p_t;
    state_.q_nav_body = q_t;
    state_.cov = (cov + cov.transpose()) * T(0.5);
    return 0;
  }

  /// Predicted measurement h(x) and its Jacobian H (eq. 33-34, or with the tag lever arm).
  void measurement(Vec3<T>& h, Eigen::Matrix<T, 3, 7>& jac) const {
    jac.setZero();
    jac.template leftCols<3>() = Mat3<T>::Identity();  // eq. 34, H = [I 0]
    h = state_.p_nav_m;
    if (params_.fixes.tag_lever_arm) {  // FIX tag-lever-arm
      h += rot_h(state_.q_nav_body, tag_offset_m_);
      const Quat<T>& q = state_.q_nav_body;  // unit: d/dq of p + C(n(q)) t
      jac.template rightCols<4>() =
          rot_h_jacobian(q, tag_offset_m_) * normalisation_jacobian(q, T(1));
    }
  }

  /// Update with one UWB tag position z [m] (eq. 37).
  std::uint8_t update(const Vec3<T>& z_nav_m) {
    Vec3<T> h;
    Eigen::Matrix<T, 3, 7> hj;
    measurement(h, hj);
    const T sp2 = params_.sigma_p_m * params_.sigma_p_m;
    const Mat3<T> r = Mat3<T>::Identity() * sp2;  // eq. 35
    const Eigen::Matrix<T, 7, 3> pht = state_.cov * hj.transpose();
    const Mat3<T> s = hj * pht + r;
    Mat3<T> s_inv;
    if (!all_finite(z_nav_m) || !spd3_inverse(Mat3<T>((s + s.transpose()) * T(0.5)), s_inv)) {
      return kImuUwbUpdateSkipped;
    }
    const Eigen::Matrix<T, 7, 3> k = pht * s_inv;
    const Vec3<T> y = z_nav_m - h;
    Vec7<T> x;
    x << state_.p_nav_m, state_.q_nav_body;
    x += k * y;
    const Mat7<T> ikh = Mat7<T>::Identity() - k * hj;
    Mat7<T> cov = ikh * state_.cov * ikh.transpose() + k * r * k.transpose();  // Joseph form
    if (!all_finite(x) || !all_finite(cov)) return kImuUwbUpdateSkipped;
    state_.p_nav_m = x.template head<3>();
    state_.q_nav_body = quat_normalized(Quat<T>(x.template tail<4>()));
    state_.cov = (cov + cov.transpose()) * T(0.5);
    state_.innovation_m = y;
    state_.nis = y.dot(s_inv * y);
    mad_.state().q_nav_body =
        state_.q_nav_body;  // the next Madgwick step starts from the posterior
    return kImuUwbUpdated;
  }

 private:
  ImuUwbParams<T> params_;
  Vec3<T> tag_offset_m_;
  Vec3<T> gyr_bias_rad_s_;
  Madgwick<T> mad_;
  State state_{};
};

/// The two segment filters of one arm: the upper arm first, then the forearm with the upper arm's
/// fresh posterior (eq. 30).
template <typename T>
class ImuUwbArm {
 public:
  ImuUwbArm(const ArmParams<T>& arm, const ImuUwbParams<T>& params)
      : arm_(arm),
        params_(params),
        ua_(params, arm.upper_arm.tag_offset_m, params.gyr_bias_ua_rad_s),
        fa_(params, arm.forearm.tag_offset_m, params.gyr_bias_fa_rad_s),
        to_elbow_unit_(arm_unit_ua_to_elbow_unit(arm)) {}

  /// Starts from unit positions and orientations (e.g. the reference's first row, or the arm model
  /// with the first accelerometer/magnetometer orientation).
  void reset(const Vec3<T>& p_ua_m, const Quat<T>& q_ua, const Vec3<T>& p_fa_m,
             const Quat<T>& q_fa) {
    ua_.reset(p_ua_m, q_ua);
    fa_.reset(p_fa_m, q_fa);
  }

  /// One tick. uwb_ua / uwb_fa: the tag positions of a fresh UWB fix, or nullptr.
  /// Returns the flags, upper arm in the low byte, forearm in the high byte.
  std::uint16_t step(const ImuSample<T>& imu_ua, const ImuSample<T>& imu_fa, const Vec3<T>* uwb_ua,
                     const Vec3<T>* uwb_fa) {
    const ImuUwbFixes& fx = params_.fixes;
    // Upper arm: pivot the frame origin (eq. 29 as written) or the shoulder (FIX
    // rotate-about-shoulder).
    const Vec3<T> pivot_ua = fx.rotate_about_shoulder ? arm_.shoulder_nav_m : Vec3<T>::Zero();
    const Vec3<T> pu_prev = ua_.state().p_nav_m;
    const Quat<T> qu_prev = ua_.state().q_nav_body;
    std::uint8_t f_ua = ua_.predict(imu_ua, pivot_ua, pivot_ua);
    if (uwb_ua) f_ua |= ua_.update(*uwb_ua);
    const Vec3<T> pu_t = ua_.state().p_nav_m;
    const Quat<T> qu_t = ua_.state().q_nav_body;

    // Forearm: pivot the upper-arm unit (eq. 30 as written) or the elbow (FIX
    // forearm-through-elbow; the unit's orientation turns the lever in its own frame, i.e.
    // through the mounting).
    Vec3<T> pivot_prev = pu_prev, pivot_t = pu_t;
    if (fx.forearm_through_elbow) {
      pivot_prev = pu_prev + quat_rotate(qu_prev, to_elbow_unit_);
      pivot_t = pu_t + quat_rotate(qu_t, to_elbow_unit_);
    }
    std::uint8_t f_fa = fa_.predict(imu_fa, pivot_prev, pivot_t);
    if (uwb_fa) f_fa |= fa_.update(*uwb_fa);
    return static_cast<std::uint16_t>(f_ua | (f_fa << 8));
  }

  const ImuUwbSegment<T>& upper_arm() const { return ua_; }
  const ImuUwbSegment<T>& forearm() const { return fa_; }
  ImuUwbSegment<T>& upper_arm() { return ua_; }
  ImuUwbSegment<T>& forearm() { return fa_; }
  const ArmParams<T>& arm() const { return arm_; }

 private:
  ArmParams<T> arm_;
  ImuUwbParams<T> params_;
  ImuUwbSegment<T> ua_, fa_;
  Vec3<T> to_elbow_unit_;  ///< the elbow from the upper-arm unit, unit frame
};

}  // namespace bracelet::kernels
