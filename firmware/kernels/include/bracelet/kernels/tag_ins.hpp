// The tag mode's tightly coupled INS/UWB filter: one unit (an IMU and a UWB tag), no magnetometer.
//
// TagInsEkf: an error-state EKF (models and error state in tag_ins_models.hpp: position, velocity,
//   nav-frame attitude error, gyro bias, accelerometer bias, one range bias per anchor). Every IMU
//   sample propagates the nominal state and P = F P F^T + Q over the time since the previous event
//   (variable dt from the time stamps; the latest sample is held, so a range between two samples
//   is fused at its own time: propagate to the range's time stamp, then one scalar update). Every
//   range is its own scalar update through kalman_update.hpp: the chi-square gate and the absolute
//   innovation bound (ranges meters off are rejected), Huber down-weighting (R / w), then
//   rank1_update (Joseph form with the optimal gain, checked, rolled back on a fault) on the
//   active states (15 + the anchor count; the unused bias slots are held at zero variance), and
//   the error injected into the nominal state. The range biases are random walks with a
//   zero-mean prior (per-anchor offsets are only weakly observable: they mimic a position shift,
//   so only the prior and the change of geometry with the walk separate them).
//   The lever arm from the IMU to the antenna is a constant state (zero prior): a unit turned
//   about moves its antenna about the IMU, which the ranges see and the IMU does not.
//   Q (per step dt): velocity sigma_a^2 dt, attitude sigma_g^2 dt, biases their random walks x dt.
//   The attitude covariance is not rotated at the error reset (first order, small corrections).
//
// TagIns: what runs it on a recording without a heading reference. Initialisation: position by
//   multilateration (uwb_multilateration.hpp) of the latest range of every anchor once all are
//   younger than init_window_s and fit within init_max_rms_m; tilt from the low-passed
//   accelerometer; yaw unknown. The yaw is observable only from the motion (the UWB-derived
//   accelerations against the IMU's specific force rotated to the nav frame: a yaw error turns
//   the horizontal acceleration, dv = -[C f]x dtheta), and an EKF linearised about a yaw 180 deg
//   off does not find it (the linearisation holds to a few tens of degrees), so TagIns runs
//   kTagInsYawHypotheses filters whose yaws are spread over the circle, each with a yaw sigma of
//   half the spacing (large yaw variance, still in the linear range). By default the bank holds
//   each yaw twice, with gravity along -z and along +z of the anchor frame: ranges cannot tell an
//   anchor frame from its mirror image, and a recording's may be one (host-sim/tag/README.md);
//   the ranges' likelihood picks the sign with the yaw (TagInsParams::gravity_sign fixes it
//   instead). Each accumulates the negative log-likelihood of its range innovations (y^2 / S + ln
//   S; a gated range counts gate_chi2 + ln S); once one leads all others by select_margin for
//   select_hold_s in a row, the others are dropped and that one runs alone (hypotheses whose
//   heading has converged to within 10 deg of the leader's are not rivals). Until then the output
//   is the current leader (all agree in position while the tag stands still and the yaw is
//   unobservable).
// Time never enters as an absolute value: the caller passes the time since the previous call.
// Pure: no heap, no I/O, no exceptions; templated on the scalar (double, float).
#pragma once

#include <cstdint>

#include <Eigen/Core>

#include "bracelet/kernels/kalman_update.hpp"
#include "bracelet/kernels/quaternion.hpp"
#include "bracelet/kernels/rotation.hpp"
#include "bracelet/kernels/scalar.hpp"
#include "bracelet/kernels/tag_ins_models.hpp"
#include "bracelet/kernels/uwb_multilateration.hpp"
#include "bracelet/kernels/uwb_range_model.hpp"

namespace bracelet::kernels {

/// Most anchors of the tag filter (compile-time maximum; the anchor count is set at run time).
inline constexpr int kTagInsMaxAnchors = 8;
inline constexpr int kTagInsStates = kTagInsCoreStates + kTagInsMaxAnchors;
/// Yaw hypotheses of TagIns (spacing 360 / 6 = 60 deg, each with a yaw sigma of 30 deg) ...
inline constexpr int kTagInsYawHypotheses = 6;
/// ... for each sign of gravity along the anchor frame's z (see TagInsParams::gravity_sign).
inline constexpr int kTagInsHypotheses = 2 * kTagInsYawHypotheses;

template <typename T>
struct TagInsParams {
  /// Gravity [m/s^2].
  T gravity_m_s2 = T(9.81);
  /// Gravity along the anchor frame's -z (+1), +z (-1), or either (0: both are hypotheses of the
  /// bank and the ranges decide). A recording's anchor frame may be a mirror image of the room
  /// (ranges do not tell a frame from its mirror image: host-sim/tag/README.md); the INS then
  /// needs gravity along +z. Default 0.
  int gravity_sign = 0;
  /// Gyro white noise [rad/s/sqrt(Hz)]: the ICM-20948's 0.015 dps/sqrt(Hz) is 2.6e-4; taken x4
  /// (1e-3) for the time-stamp jitter of the samples (12.1-12.4 ms, up to 21 ms).
  T gyr_noise_rad_s_rthz = T(1e-3);
  /// Accelerometer white noise [m/s^2/sqrt(Hz)]: the ICM-20948's 230 ug/sqrt(Hz) is 2.3e-3; taken
  /// x20 (0.05) for what the model leaves out on a hand-held stick (the hand's shake, the IMU not
  /// at the antenna, the sensor's scale errors; the values tried: host-sim/tag/README.md).
  T acc_noise_m_s2_rthz = T(0.05);
  /// Bias random walks [rad/s^2/sqrt(Hz)], [m/s^3/sqrt(Hz)], range bias [m/sqrt(s)].
  T gyr_bias_rw = T(2e-5);
  T acc_bias_rw = T(5e-4);
  T range_bias_rw_m_rts = T(0.003);
  /// Range noise sigma [m]: the 7-13 cm spread of the ranges plus the pose-dependent part of the
  /// range errors that the bias states do not take; 0.25 as UwbRobustParams.
  T range_sigma_m = T(0.25);
  /// Gate (chi-square, 1 dof), Huber threshold [sigma], absolute innovation bound [m].
  T gate_chi2 = T(9);
  T huber_k = T(2);
  T max_innovation_m = T(1);
  T min_distance_m = T(0.02);
  /// Initial sigmas.
  T init_pos_sigma_m = T(0.3);
  T init_vel_sigma_m_s = T(0.5);
  T init_tilt_sigma_rad = T(0.05);
  T init_gyr_bias_sigma_rad_s = T(0.02);
  T init_acc_bias_sigma_m_s2 = T(0.2);
  /// Range bias prior [m]: half the spread of a real walk's biases (-0.18 to +0.12 m); at rest
  /// the biases and the position cannot be told apart, and the full spread (0.1) let the biases
  /// take part of a position error at the start.
  T init_range_bias_sigma_m = T(0.05);
  /// Lever arm IMU -> antenna, prior zero with this sigma per axis [m] (0: not estimated, the
  /// default). The parts of a hand-held unit lie within some 20 cm of each other, but estimating
  /// it made best worse on the real walk, so it is off.
  T init_lever_sigma_m = T(0);
  /// Initialisation from the ranges (see the file comment).
  T init_window_s = T(0.3);
  T init_max_rms_m = T(0.3);
  /// Low-pass of the accelerometer for the initial tilt [s].
  T acc_lp_tau_s = T(0.2);
  /// Hypothesis selection: lead in negative log-likelihood [-] held for select_hold_s [s].
  T select_margin = T(30);
  T select_hold_s = T(2);
  /// Hypotheses within this heading of the leader count as the same answer: tan(10 deg / 2).
  T select_same_heading_tan_half = T(0.0875);
  UwbMultilatParams<T> multilat{};
};

/// One INS/UWB error-state EKF (see the file comment).
template <typename T>
class TagInsEkf {
 public:
  static constexpr int kN = kTagInsStates;
  using Params = TagInsParams<T>;

  void configure(const Params& params, const UwbAnchor<T>* anchors, int n) {
    params_ = params;
    n_anchors_ = n < 0 ? 0 : (n > kTagInsMaxAnchors ? kTagInsMaxAnchors : n);
    for (int i = 0; i < n_anchors_; ++i) anchors_[i] = anchors[i];
  }

  /// Starts at p0 with attitude q0; yaw_sigma_rad the initial yaw (nav z) sigma; gravity along
  /// -z (gravity_sign +1) or +z (-1).
  void start(const Vec3<T>& p0_nav_m, const Quat<T>& q0_nav_body, T yaw_sigma_rad,
             int gravity_sign = 1) {
    g_signed_ = gravity_sign < 0 ? -params_.gravity_m_s2 : params_.gravity_m_s2;
    x_ = TagInsNominal<T>{};
    x_.p_nav_m = p0_nav_m;
    x_.q_nav_body = q0_nav_body;
    for (int i = 0; i < kTagInsMaxAnchors; ++i) br_[i] = T(0);
    P_.setZero();
    const Params& p = params_;
    for (int i = 0; i < 3; ++i) {
      P_(kTagInsP + i, kTagInsP + i) = p.init_pos_sigma_m * p.init_pos_sigma_m;
      P_(kTagInsV + i, kTagInsV + i) = p.init_vel_sigma_m_s * p.init_vel_sigma_m_s;
      P_(kTagInsBg + i, kTagInsBg + i) = p.init_gyr_bias_sigma_rad_s * p.init_gyr_bias_sigma_rad_s;
      P_(kTagInsBa + i, kTagInsBa + i) = p.init_acc_bias_sigma_m_s2 * p.init_acc_bias_sigma_m_s2;
      P_(kTagInsL + i, kTagInsL + i) = p.init_lever_sigma_m * p.init_lever_sigma_m;
    }
    P_(kTagInsTheta, kTagInsTheta) = p.init_tilt_sigma_rad * p.init_tilt_sigma_rad;
    P_(kTagInsTheta + 1, kTagInsTheta + 1) = p.init_tilt_sigma_rad * p.init_tilt_sigma_rad;
    P_(kTagInsTheta + 2, kTagInsTheta + 2) = yaw_sigma_rad * yaw_sigma_rad;
    for (int i = 0; i < n_anchors_; ++i) {
      P_(kTagInsBr + i, kTagInsBr + i) = p.init_range_bias_sigma_m * p.init_range_bias_sigma_m;
    }
    nll_ = T(0);
    started_ = true;
  }

  /// The IMU sample held from now on (rad/s, m/s^2 specific force, body frame).
  void set_imu(const Vec3<T>& gyr_rad_s, const Vec3<T>& acc_m_s2) {
    gyr_ = gyr_rad_s;
    acc_ = acc_m_s2;
  }

  /// Propagates by dt_s (>= 0) with the held IMU sample.
  void propagate(T dt_s) {
    if (!started_ || !(dt_s > T(0)) || !is_finite(dt_s)) return;
    using M15 = Eigen::Matrix<T, kTagInsNavStates, kTagInsNavStates>;
    const M15 f = tag_ins_error_transition(x_, gyr_, acc_, dt_s);
    x_ = tag_ins_propagate_nominal(x_, gyr_, acc_, dt_s, g_signed_);
    // P = F P F^T with F = blockdiag(F15, I): the strapdown block and its cross terms with the
    // lever arm and the range biases.
    const int nb = n_anchors_;
    const int n_all = kTagInsCoreStates + nb;
    const M15 pnn = P_.template block<kTagInsNavStates, kTagInsNavStates>(0, 0);
    P_.template block<kTagInsNavStates, kTagInsNavStates>(0, 0) = f * pnn * f.transpose();
    for (int j = kTagInsNavStates; j < n_all; ++j) {
      const Eigen::Matrix<T, kTagInsNavStates, 1> col =
          P_.template block<kTagInsNavStates, 1>(0, j);
      const Eigen::Matrix<T, kTagInsNavStates, 1> fc = f * col;
      P_.template block<kTagInsNavStates, 1>(0, j) = fc;
      P_.template block<1, kTagInsNavStates>(j, 0) = fc.transpose();
    }
    const Params& p = params_;
    const T qv = p.acc_noise_m_s2_rthz * p.acc_noise_m_s2_rthz * dt_s;
    const T qt = p.gyr_noise_rad_s_rthz * p.gyr_noise_rad_s_rthz * dt_s;
    const T qbg = p.gyr_bias_rw * p.gyr_bias_rw * dt_s;
    const T qba = p.acc_bias_rw * p.acc_bias_rw * dt_s;
    for (int i = 0; i < 3; ++i) {
      P_(kTagInsP + i, kTagInsP + i) += qv * dt_s * dt_s / T(3);
      P_(kTagInsP + i, kTagInsV + i) += qv * dt_s / T(2);
      P_(kTagInsV + i, kTagInsP + i) += qv * dt_s / T(2);
      P_(kTagInsV + i, kTagInsV + i) += qv;
      P_(kTagInsTheta + i, kTagInsTheta + i) += qt;
      P_(kTagInsBg + i, kTagInsBg + i) += qbg;
      P_(kTagInsBa + i, kTagInsBa + i) += qba;
    }
    const T qbr = p.range_bias_rw_m_rts * p.range_bias_rw_m_rts * dt_s;
    for (int i = 0; i < nb; ++i) P_(kTagInsBr + i, kTagInsBr + i) += qbr;
    const int n = kTagInsCoreStates + nb;
    for (int c = 0; c < n; ++c) {
      for (int r = 0; r < c; ++r) {
        const T m = (P_(r, c) + P_(c, r)) * T(0.5);
        P_(r, c) = m;
        P_(c, r) = m;
      }
    }
  }

  /// One range to anchor k at the current time (propagate to its time stamp first).
  ScalarUpdateDiag<T> update_range(int k, T range_m) {
    ScalarUpdateDiag<T> d;
    d.rejected = true;
    if (!started_ || k < 0 || k >= n_anchors_ || !is_finite(range_m)) {
      d.status = UpdateStatus::kInvalidModel;
      return d;
    }
    const TagRangeModel<T> m = tag_range_model(
        x_, anchors_[k].p_nav_m, T(anchors_[k].range_bias_m + br_[k]), params_.min_distance_m);
    if (!m.valid) {
      d.status = UpdateStatus::kInvalidModel;
      return d;
    }
    RowN<T, kN> h = RowN<T, kN>::Zero();
    h.template segment<3>(kTagInsP) = m.H_p;
    h.template segment<3>(kTagInsTheta) = m.H_theta;
    h.template segment<3>(kTagInsL) = m.H_l;
    h(kTagInsBr + k) = T(1);
    const T r = params_.range_sigma_m * params_.range_sigma_m;
    const T y = range_m - m.range_m;
    const VecN<T, kN> ph = P_ * h.transpose();
    const T hph = h.dot(ph.transpose());
    const T s = hph + r;
    gate_and_weight(y, s, params_.gate_chi2, params_.huber_k, params_.max_innovation_m, d);
    using std::log;
    if (d.rejected) {
      nll_ += params_.gate_chi2 + log(s);
      return d;
    }
    nll_ += y * y / s + log(s);
    VecN<T, kN> dx = VecN<T, kN>::Zero();
    d.status =
        rank1_update<T, kN>(dx, P_, ph, T(hph + r / d.weight), y, kTagInsCoreStates + n_anchors_);
    d.rejected = d.status != UpdateStatus::kApplied;
    if (!d.rejected) {
      tag_ins_inject(x_, dx);
      for (int i = 0; i < n_anchors_; ++i) br_[i] += dx(kTagInsBr + i);
    }
    return d;
  }

  const TagInsNominal<T>& nominal() const { return x_; }
  TagInsNominal<T>& nominal() { return x_; }
  const MatN<T, kN>& covariance() const { return P_; }
  /// Anchor k's estimated range bias beyond its calibration value [m].
  T range_bias_m(int k) const { return br_[k]; }
  /// The accumulated negative log-likelihood of the ranges since start().
  T nll() const { return nll_; }
  /// Gravity along -z (+1) or +z (-1) in this filter.
  int gravity_sign() const { return g_signed_ < T(0) ? -1 : 1; }
  bool started() const { return started_; }
  int anchor_count() const { return n_anchors_; }

 private:
  Params params_{};
  UwbAnchor<T> anchors_[kTagInsMaxAnchors];
  int n_anchors_ = 0;
  TagInsNominal<T> x_{};
  T br_[kTagInsMaxAnchors] = {};
  MatN<T, kN> P_ = MatN<T, kN>::Zero();
  Vec3<T> gyr_ = Vec3<T>::Zero(), acc_ = Vec3<T>::Zero();
  T nll_ = T(0);
  T g_signed_ = T(9.81);
  bool started_ = false;
};

/// The filter bank over the unknown yaw, with its initialisation (see the file comment).
template <typename T>
class TagIns {
 public:
  using Params = TagInsParams<T>;
  static constexpr int kH = kTagInsHypotheses;

  explicit TagIns(const Params& params = Params{}) : params_(params) {}

  /// 3 to kTagInsMaxAnchors anchors (range_bias_m: calibration biases). False otherwise.
  bool set_anchors(const UwbAnchor<T>* anchors, int n) {
    if (n < 3 || n > kTagInsMaxAnchors) return false;
    n_anchors_ = n;
    for (int i = 0; i < n; ++i) anchors_[i] = anchors[i];
    for (int h = 0; h < kH; ++h) bank_[h].configure(params_, anchors_, n_anchors_);
    n_active_ = params_.gravity_sign == 0 ? kH : kTagInsYawHypotheses;
    reset();
    return true;
  }

  void reset() {
    initialised_ = false;
    selected_ = -1;
    leader_ = 0;
    lead_s_ = T(0);
    have_acc_ = false;
    for (int i = 0; i < kTagInsMaxAnchors; ++i) {
      have_range_[i] = false;
      range_age_s_[i] = T(0);
    }
  }

  /// An IMU sample dt_s after the previous call (of either kind).
  void imu(T dt_s, const Vec3<T>& gyr_rad_s, const Vec3<T>& acc_m_s2) {
    advance(dt_s);
    if (!all_finite(gyr_rad_s) || !all_finite(acc_m_s2)) return;  // the previous sample is held
    if (!have_acc_) {
      acc_lp_ = acc_m_s2;
      have_acc_ = true;
    } else if (!initialised_ && dt_s > T(0)) {
      T a = dt_s / params_.acc_lp_tau_s;
      if (a > T(1)) a = T(1);
      acc_lp_ += (acc_m_s2 - acc_lp_) * a;
    }
    for (int h = 0; h < kH; ++h) bank_[h].set_imu(gyr_rad_s, acc_m_s2);
  }

  /// A range to anchor k dt_s after the previous call.
  ScalarUpdateDiag<T> range(T dt_s, int k, T range_m) {
    advance(dt_s);
    ScalarUpdateDiag<T> d;
    d.rejected = true;
    d.status = UpdateStatus::kInvalidModel;
    if (k < 0 || k >= n_anchors_ || !is_finite(range_m)) return d;
    last_range_m_[k] = range_m;
    range_age_s_[k] = T(0);
    have_range_[k] = true;
    if (!initialised_) {
      try_initialise();
      d.status = UpdateStatus::kNotInitialised;
      d.rejected = !initialised_;
      if (initialised_) d.status = UpdateStatus::kApplied;
      return d;
    }
    if (selected_ >= 0) return bank_[selected_].update_range(k, range_m);
    for (int h = 0; h < n_active_; ++h) {
      const ScalarUpdateDiag<T> dh = bank_[h].update_range(k, range_m);
      if (h == leader_) d = dh;
    }
    return d;
  }

  bool initialised() const { return initialised_; }
  /// The hypothesis running alone, -1 while the bank still runs.
  int selected() const { return selected_; }
  /// Hypotheses in use (12, or 6 with a known gravity sign).
  int hypothesis_count() const { return n_active_; }
  /// The filter whose state is the output (the selected one, else the current leader).
  const TagInsEkf<T>& best() const { return bank_[selected_ >= 0 ? selected_ : leader_]; }
  const TagInsEkf<T>& hypothesis(int h) const { return bank_[h]; }

 private:
  void advance(T dt_s) {
    if (!(dt_s > T(0)) || !is_finite(dt_s)) return;
    for (int i = 0; i < n_anchors_; ++i) range_age_s_[i] += dt_s;
    if (!initialised_) return;
    if (selected_ >= 0) {
      bank_[selected_].propagate(dt_s);
      return;
    }
    for (int h = 0; h < n_active_; ++h) bank_[h].propagate(dt_s);
    // The leader and how long it has led by the margin.
    int lead = 0;
    for (int h = 1; h < n_active_; ++h)
      if (bank_[h].nll() < bank_[lead].nll()) lead = h;
    // The best of the hypotheses that disagree with the leader's heading (neighbours that
    // converged to the same heading are the same answer, not a rival).
    T second = T(0);
    bool any = false;
    const Quat<T>& ql = bank_[lead].nominal().q_nav_body;
    for (int h = 0; h < n_active_; ++h) {
      if (h == lead) continue;
      const Quat<T> e = quat_mul(bank_[h].nominal().q_nav_body, quat_conj(ql));
      using std::abs;
      if (bank_[h].gravity_sign() == bank_[lead].gravity_sign() &&
          abs(e(3)) <= params_.select_same_heading_tan_half * abs(e(0)))
        continue;
      if (!any || bank_[h].nll() < second) second = bank_[h].nll();
      any = true;
    }
    if (lead != leader_) lead_s_ = T(0);
    leader_ = lead;
    if (!any || second - bank_[lead].nll() >= params_.select_margin) {
      lead_s_ += dt_s;
      if (lead_s_ >= params_.select_hold_s) selected_ = lead;
    } else {
      lead_s_ = T(0);
    }
  }

  void try_initialise() {
    Vec3<T> a[kTagInsMaxAnchors];
    T r[kTagInsMaxAnchors];
    for (int i = 0; i < n_anchors_; ++i) {
      if (!have_range_[i] || range_age_s_[i] > params_.init_window_s) return;
      a[i] = anchors_[i].p_nav_m;
      r[i] = last_range_m_[i] - anchors_[i].range_bias_m;
      if (r[i] < T(0)) r[i] = T(0);
    }
    if (!have_acc_) return;
    const UwbMultilatResult<T> fix =
        multilaterate<T, kTagInsMaxAnchors>(a, r, n_anchors_, params_.multilat, nullptr);
    if (!fix.valid || fix.rms_residual_m > params_.init_max_rms_m) return;
    // The still specific force points against gravity: along +z, or along -z when gravity is
    // along +z (hypotheses kTagInsYawHypotheses.. of the bank, or gravity_sign -1).
    Quat<T> q_tilt, q_flip;
    if (!quat_from_acc(acc_lp_, q_tilt) || !quat_from_acc(Vec3<T>(-acc_lp_), q_flip)) return;
    const T pi = T(3.141592653589793);
    const T spacing = T(2) * pi / T(kTagInsYawHypotheses);
    for (int h = 0; h < n_active_; ++h) {
      const bool flipped = params_.gravity_sign < 0 || h >= kTagInsYawHypotheses;
      const Vec3<T> yaw(T(0), T(0), spacing * T(h % kTagInsYawHypotheses));
      const Quat<T> q0 = quat_normalized(quat_mul(quat_exp(yaw), flipped ? q_flip : q_tilt));
      bank_[h].start(fix.p_nav_m, q0, spacing * T(0.5), flipped ? -1 : 1);
    }
    initialised_ = true;
    selected_ = -1;
    leader_ = 0;
    lead_s_ = T(0);
  }

  Params params_;
  UwbAnchor<T> anchors_[kTagInsMaxAnchors];
  int n_anchors_ = 0;
  TagInsEkf<T> bank_[kH];
  int n_active_ = kH;  ///< hypotheses in use (6 with a known gravity sign)
  bool initialised_ = false;
  int selected_ = -1;
  int leader_ = 0;
  T lead_s_ = T(0);
  Vec3<T> acc_lp_ = Vec3<T>::Zero();
  bool have_acc_ = false;
  T last_range_m_[kTagInsMaxAnchors] = {};
  T range_age_s_[kTagInsMaxAnchors] = {};
  bool have_range_[kTagInsMaxAnchors] = {};
};

}  // namespace bracelet::kernels
