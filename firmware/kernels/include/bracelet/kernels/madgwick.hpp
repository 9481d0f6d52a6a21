// The paper's Madgwick MARG orientation filter (Shi et al. 2023, section 2, eq. 7-21, Algorithm 1),
// implemented as the paper gives it, with the corrections listed in ../shared/paper.md:
//   - eq. 7 is first-order Euler with w(t) (the paper calls it "second-order");
//   - eq. 8's RK4 stages are taken at q + (dt/2) k (the paper omits dt); k1 uses w(t-1), k2 and k3
//   the
//     mid-point rate (w(t-1) + w(t)) / 2, k4 uses w(t);
//   - Algorithm 1's "b <- h" is replaced by eq. 15, b = [0 0 sqrt(h_x^2 + h_y^2) h_z] (y-z plane,
//   ENU);
//   - the objective, Jacobian and distortion compensation are evaluated at the previous estimate
//     q(t-1) with the current accelerometer and magnetometer samples.
// Fallbacks: a zero-norm (or non-finite) accelerometer or magnetometer sample skips that
// correction; a zero gradient skips the gradient step; a non-finite gyro sample skips the
// propagation. Nothing here divides by zero. Pure: no heap, no I/O, no exceptions.
#pragma once

#include <cstdint>

#include <Eigen/Core>

#include "bracelet/kernels/quaternion.hpp"
#include "bracelet/kernels/scalar.hpp"

namespace bracelet::kernels {

enum class Integration : std::uint8_t {
  kEuler,  ///< eq. 7 / eq. 20
  kRk4,    ///< eq. 8 / eq. 21, Algorithm 1
};

template <typename T>
struct MadgwickParams {
  /// Gain of the normalised gradient step, beta [rad/s]. Default: the best value of the BROAD grid
  /// for both integrations (`host-sim eval-broad --beta-grid`, see README "Orientation").
  T beta_rad_s = T(0.08);
  /// Sample period dt [s]. Default 0.01 s: the node's 100 Hz loop.
  T sample_period_s = T(0.01);
  /// Quaternion integration of the gyro rate.
  Integration integration = Integration::kRk4;
  /// false: 6D mode, the magnetometer is ignored (heading is then gyro-only).
  bool use_magnetometer = true;
};

/// What one update did (bit flags).
enum MadgwickFlag : std::uint8_t {
  kMadgwickAccUsed = 1u << 0,       ///< gravity correction applied
  kMadgwickMagUsed = 1u << 1,       ///< magnetic correction applied
  kMadgwickAccSkipped = 1u << 2,    ///< accelerometer zero-norm or non-finite: no gravity term
  kMadgwickMagSkipped = 1u << 3,    ///< magnetometer zero-norm, non-finite or horizontal part zero
  kMadgwickGyrSkipped = 1u << 4,    ///< gyro non-finite: orientation not propagated
  kMadgwickGradientZero = 1u << 5,  ///< |grad f| = 0: no gradient step
};

template <typename T>
struct MadgwickState {
  Quat<T> q_nav_body = quat_identity<T>();   ///< orientation estimate, body to navigation frame
  Vec3<T> gyr_prev_rad_s = Vec3<T>::Zero();  ///< w(t-1) for the RK4 stages
  bool has_prev_gyr = false;                 ///< false until the first gyro sample
};

// ---- Objective functions and Jacobians (eq. 9-13)
// -------------------------------------------------

/// f = q* (x) d (x) q - s for a reference d = [0 0 d_y d_z] and a unit measurement s (eq. 11, 13):
/// the reference rotated into the body frame minus the measurement. d = [0 0 0 1] is gravity (eq.
/// 12).
template <typename T>
inline Vec3<T> objective_yz(const Quat<T>& q, T d_y, T d_z, const Vec3<T>& s) {
  const T w = q(0), x = q(1), y = q(2), z = q(3);
  const T two(2), half(0.5);
  return Vec3<T>(two * d_y * (x * y + w * z) + two * d_z * (x * z - w * y) - s(0),
                 two * d_y * (half - x * x - z * z) + two * d_z * (w * x + y * z) - s(1),
                 two * d_y * (y * z - w * x) + two * d_z * (half - x * x - y * y) - s(2));
}

/// Jacobian d f / d q of objective_yz, columns w, x, y, z (eq. 12 for d = e_z, eq. 13 otherwise).
template <typename T>
inline Eigen::Matrix<T, 3, 4> objective_yz_jacobian(const Quat<T>& q, T d_y, T d_z) {
  const T w = q(0), x = q(1), y = q(2), z = q(3);
  const T two_y = T(2) * d_y, two_z = T(2) * d_z, four_y = T(4) * d_y, four_z = T(4) * d_z;
  Eigen::Matrix<T, 3, 4> j;
  j << two_y * z - two_z * y, two_y * y + two_z * z, two_y * x - two_z * w, two_y * w + two_z * x,
      two_z * x, -four_y * x + two_z * w, two_z * z, -four_y * z + two_z * y, -two_y * x,
      -two_y * w - four_z * x, two_y * z - four_z * y, two_y * y;
  return j;
}

/// Gravity objective f_g (eq. 12), a the unit accelerometer sample.
template <typename T>
inline Vec3<T> gravity_objective(const Quat<T>& q, const Vec3<T>& a) {
  return objective_yz(q, T(0), T(1), a);
}
/// Gravity Jacobian J_g (eq. 12).
template <typename T>
inline Eigen::Matrix<T, 3, 4> gravity_jacobian(const Quat<T>& q) {
  const T two(2), four(4);
  Eigen::Matrix<T, 3, 4> j;
  j << -two * q(2), two * q(3), -two * q(0), two * q(1), two * q(1), two * q(0), two * q(3),
      two * q(2), T(0), -four * q(1), -four * q(2), T(0);
  return j;
}

/// Magnetic reference of the distortion compensation (eq. 14-15): h = q (x) m (x) q*, then
/// b = [0 0 sqrt(h_x^2 + h_y^2) h_z]. Returns false when the horizontal part is zero.
template <typename T>
inline bool magnetic_reference(const Quat<T>& q, const Vec3<T>& m, T& b_y, T& b_z) {
  const Vec3<T> h = quat_rotate(q, m);    // eq. 14
  b_y = norm(Vec3<T>(h(0), h(1), T(0)));  // eq. 15
  b_z = h(2);
  return b_y > T(0);
}

// ---- Integration (eq. 6-8)
// ------------------------------------------------------------------------

/// First-order Euler step q + dt q_dot(q, w(t)) (eq. 7), not normalised.
template <typename T>
inline Quat<T> euler_step(const Quat<T>& q, const Vec3<T>& gyr_rad_s, T dt_s) {
  return q + quat_rate(q, gyr_rad_s) * dt_s;
}

/// Classical RK4 step (eq. 8 with the dt the paper omits): k1 at w(t-1), k2 and k3 at the mid-point
/// rate, k4 at w(t). Not normalised.
template <typename T>
inline Quat<T> rk4_step(const Quat<T>& q, const Vec3<T>& gyr_prev_rad_s,
                        const Vec3<T>& gyr_mid_rad_s, const Vec3<T>& gyr_rad_s, T dt_s) {
  const T half_dt = dt_s * T(0.5);
  const Quat<T> k1 = quat_rate(q, gyr_prev_rad_s);
  const Quat<T> k2 = quat_rate(Quat<T>(q + k1 * half_dt), gyr_mid_rad_s);
  const Quat<T> k3 = quat_rate(Quat<T>(q + k2 * half_dt), gyr_mid_rad_s);
  const Quat<T> k4 = quat_rate(Quat<T>(q + k3 * dt_s), gyr_rad_s);
  // (sum * dt) / 6 rather than sum * (dt / 6): in fixed point dt / 6 would carry a systematic
  // relative rounding error of up to 1e-3 (a gyro scale error); the product first keeps it random.
  return q + (k1 + k2 * T(2) + k3 * T(2) + k4) * dt_s / T(6);
}

// ---- The filter
// -----------------------------------------------------------------------------------

template <typename T>
class Madgwick {
 public:
  using Params = MadgwickParams<T>;
  using State = MadgwickState<T>;

  explicit Madgwick(const Params& params = Params{}) : params_(params) {}

  const Params& params() const { return params_; }
  void set_params(const Params& p) { params_ = p; }
  const State& state() const { return state_; }
  State& state() { return state_; }

  /// Restarts from a known orientation (e.g. quat_from_acc_mag of the first sample).
  void reset(const Quat<T>& q_nav_body) {
    state_ = State{};
    state_.q_nav_body = quat_normalized(q_nav_body);
  }

  /// Gradient of the stacked objective, J^T f (eq. 16-17), at q for the unit measurements that are
  /// valid. `flags` receives kMadgwickAccUsed / kMadgwickMagUsed / *Skipped.
  Quat<T> gradient(const Quat<T>& q, const Vec3<T>& acc, const Vec3<T>& mag,
                   std::uint8_t& flags) const {
    Quat<T> grad = Quat<T>::Zero();
    Vec3<T> a;
    if (normalize_into(acc, a)) {
      grad += gravity_jacobian(q).transpose() * gravity_objective(q, a);  // eq. 12
      flags |= kMadgwickAccUsed;
    } else {
      flags |= kMadgwickAccSkipped;
    }
    if (params_.use_magnetometer) {
      Vec3<T> m;
      T b_y(0), b_z(0);
      if (normalize_into(mag, m) && magnetic_reference(q, m, b_y, b_z)) {  // eq. 14-15
        grad += objective_yz_jacobian(q, b_y, b_z).transpose() *
                objective_yz(q, b_y, b_z, m);  // eq. 13
        flags |= kMadgwickMagUsed;
      } else {
        flags |= kMadgwickMagSkipped;
      }
    }
    return grad;
  }

  /// One filter update with the gyro (rad/s), accelerometer (specific force, any unit: only its
  /// direction is used) and magnetometer (any unit, direction only) samples of time t.
  /// Returns MadgwickFlag bits.
  std::uint8_t update(const Vec3<T>& gyr_rad_s, const Vec3<T>& acc, const Vec3<T>& mag) {
    std::uint8_t flags = 0;
    const T dt = params_.sample_period_s;
    const Quat<T>& q = state_.q_nav_body;

    // Gradient at the previous estimate (eq. 16-17), normalised.
    const Quat<T> grad = gradient(q, acc, mag, flags);
    Quat<T> step = Quat<T>::Zero();
    if (flags & (kMadgwickAccUsed | kMadgwickMagUsed)) {
      const T grad_norm = norm(grad);
      if (grad_norm > T(0)) {
        step = grad * (params_.beta_rad_s / grad_norm);
      } else {
        flags |= kMadgwickGradientZero;
      }
    }

    Quat<T> q_new;
    if (!all_finite(gyr_rad_s)) {
      flags |= kMadgwickGyrSkipped;
      q_new = q - step * dt;
    } else {
      if (params_.integration == Integration::kEuler) {
        q_new = q + (quat_rate(q, gyr_rad_s) - step) * dt;  // eq. 7, 20
      } else {
        const Vec3<T> w_prev = state_.has_prev_gyr ? state_.gyr_prev_rad_s : gyr_rad_s;
        const Vec3<T> w_mid = (w_prev + gyr_rad_s) * T(0.5);
        q_new = rk4_step(q, w_prev, w_mid, gyr_rad_s, dt) - step * dt;  // eq. 8, 21, Algorithm 1
      }
      state_.gyr_prev_rad_s = gyr_rad_s;
      state_.has_prev_gyr = true;
    }
    Quat<T> q_unit;
    if (normalize_into(q_new, q_unit)) state_.q_nav_body = q_unit;
    return flags;
  }

 private:
  Params params_;
  State state_;
};

}  // namespace bracelet::kernels
