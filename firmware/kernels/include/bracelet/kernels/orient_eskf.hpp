// OrientEskf: the project's own online, causal 9D/6D orientation filter ("best" in host-sim).
// A multiplicative error-state Kalman filter on q_nav_body with gyro-bias states, a structured
// (seven-scalar) covariance, a tilt measurement from the specific force low-passed in the
// navigation frame, a heading-only magnetometer measurement with disturbance rejection, rest
// detection, and (6D) an estimate of the gyro scale factors from the tilt loop. Not in the paper
// (Shi et al. 2023); the paper's filter is madgwick.hpp.
//
// ---- Design note -------------------------------------------------------------------------------
// State. q_nav_body (unit quaternion, ENU, scalar first) and the gyro bias b (body frame). The
//   error state is x = [d_theta (nav frame, 3), d_b (body frame, 3)] with q = Exp(d_theta) (x)
//   q_est, b = b_est + d_b. A nav-frame attitude error makes both measurements axis-aligned: the
//   tilt measures d_theta_x and d_theta_y, the magnetometer measures d_theta_z only, so that the
//   magnetometer can never touch inclination (H = e_z exactly) and every update is a scalar one.
// Covariance. Instead of a 6x6 P (36 numbers, ~1 us per update, and a dynamic range that Q11.20
//   cannot hold), P is kept in the structured form
//     P_tt = diag(p_att),  P_tb = diag(c) C(q)  ,  P_bb = p_bias I
//   (7 scalars). The form is closed under the propagation (F_tb = -C dt: P_tb' = diag(c - dt p_b)
//   C, P_tt' = diag(p - 2 dt c + dt^2 p_b) + Q) and under scalar updates along a nav axis, except
//   for two approximations, both documented where they happen: P_tb is taken to turn with the body
//   (the correlation is dominated by the last seconds), and the bias covariance is kept isotropic
//   by spreading the reduction of a nav-axis update over the three axes (trace-preserving). The
//   cost is ~20 multiplies per update, and each scalar has its own unit (au = 0.03 rad, mrad/s) so
//   that Q11.20 resolves it; the bias itself is kept in mrad/s (a bias correction of 1e-7 rad/s
//   per sample is below the Q11.20 LSB in rad/s but 100 LSB in mrad/s). On BROAD the bias is
//   learnt almost entirely at rest: with the motion part (through c) switched off, the even-trial
//   mean moved by 0.01 deg (2.20 vs 2.20, an earlier parameter set); the moving-bias test shows it
//   working where there is no rest.
// Propagation. q <- q (x) Exp((w - b) dt) with the exact rotation of the sample (series, no
//   transcendental functions). The rate is extrapolated by gyr_delay_s (w + (w - w_prev) delay /
//   dt) to compensate the group delay of the sensor's internal low-pass: on the even trials
//   (fast rotations up to 24 rad/s) a delay of half a sample, 1.75 ms, lowered the mean total RMSE
//   from 2.16 to 2.10 deg and the inclination from 0.92 to 0.85 deg (all 20: 2.01 -> 1.98 deg;
//   gyr_delay_s = 0 turns it off; for the MPU9250 the DLPF's datasheet delay is the value to start
//   from).
// Gyro scale. What was left of the 6D inclination error on BROAD was drift in motion, not noise:
//   integrating the gyro from the reference over 4 s windows leaves a tilt drift that a per-axis
//   scale correction of a few per mille removes (fitted per trial: z +1..+6 per mille on 17 of 20
//   trials, x and y -8..+15), and the low-passed tilt lets such a drift through as a lag (error ~
//   drift x 2 acc_lp_tau_s; trial 08: -2.5 deg about nav y while turning). The scale s (true rate
//   (1 + s) w - b) is learnt from the tilt loop itself, the way VQF learns the bias in motion
//   (Laidig & Seel 2023, motion bias estimation): the loop cancels the drift F_ts s (F_ts = C
//   diag(w) dt, attitude_scale_jacobian), so its corrections measure it, through the loop's own
//   delay; the sensitivity of the corrections to s is run through a copy of the loop (update_scale)
//   and two scalar Kalman updates per sample refine a diagonal scale covariance. A first version
//   made s error states of the main filter with H = e_i: with the 3 s low-pass in between, that
//   model is wrong (it diverged to the clamp on synthetic data), and modelling the lag inside the
//   structured covariance did not converge either. The estimation is on in 6D only by default:
//   in 9D it lowers the inclination the same way (0.74 -> 0.59 deg) but raises the heading error
//   (1.80 -> 1.93, total 1.98 -> 2.05: the stationary-magnet trials 28, 29, 31 lose 0.7-1.4 deg),
//   although the even half alone would have taken it (9D total 2.10 -> 2.06, odd 1.85 -> 2.03);
//   gyr_scale_with_magnetometer turns it on.
// Tilt. The accelerometer senses gravity plus linear acceleration. Rotated into the nav frame with
//   the current estimate and low-passed there (two cascaded first-order stages of acc_lp_tau_s),
//   linear acceleration averages out (its integral, a velocity, is bounded for a hand-held or worn
//   unit) while gravity stays: the idea of VQF's inclination correction (Laidig & Seel 2023,
//   sec. 3.2), here as a Kalman measurement. Attitude corrections are applied to the low-passed
//   vectors too, so they stay expressed in the current nav frame. The noise R is constant: an
//   adaptive R = r_acc (1 + (dev / acc_dev_scale)^2) on the low-passed deviation
//   dev = | |a| - g | and a rejection above a threshold were tried and removed (their tuned
//   values, 100 m/s^2 and 50 m/s^2 low-passed, left them without effect; largest change of any
//   BROAD sample when removed: 0.008 deg): a rejection at 3 m/s^2 cut fast trials off the tilt
//   for tens of seconds (21: 7.9 deg inclination), and the low-pass already averages impacts out.
// Heading. m_nav = C(q) m; the measurement is atan2(m_nav_x, m_nav_y) = d_theta_z (the reference
//   field lies in the y-z plane, paper eq. 15). Disturbance: the field norm and the sine of the dip
//   angle are compared with a reference that is learnt at start and then tracked slowly while the
//   field is clean (mag_ref_tau_s); a sample is rejected when either differs by more than
//   mag_norm_tol (10 %, VQF's magNormTh) or mag_dip_tol (0.087 = sin 5 deg); after a disturbance
//   the field must be clean for mag_clean_min_s before it is used, and an innovation beyond
//   mag_gate_sigma sqrt(S) is rejected (an attached magnet passes the norm and dip tests by chance
//   now and then: trial 33 went to 88 deg heading error without the gate). While rejected the
//   heading runs on the gyro and its variance grows. A field that stays different but steady (a
//   new environment), or a gate that keeps rejecting, is accepted after mag_new_field_s: the time
//   without magnetometer is bounded. The heading noise is large (1 rad): indoor fields differ by
//   several degrees across a room (BROAD: the norm is 41 uT at the rest spot, 44 uT where the
//   motion happens), so the heading must lean on the gyro and average the field over ~10 s, as
//   VQF's tauMag = 9 s does.
// Rest. The gyro and the specific force are low-passed (rest_lp_tau_s); a sample is "still" when
//   both deviate from their low-pass by less than rest_gyr_tol_rad_s and rest_acc_tol_m_s2 (VQF's
//   defaults: 2 deg/s, 0.5 m/s^2) and the bias-corrected low-passed rate is below
//   rest_gyr_tol_rad_s too (a slow steady turn has small deviations and is no bias); after
//   rest_min_s of stillness the low-passed gyro is a direct measurement of the bias (noise
//   rest_bias_noise_rad_s), which is how most of the bias is learnt on BROAD.
// Start. P starts large (p0_*), so the Kalman gains are large for the first seconds and the filter
//   converges from the acc/mag orientation given to reset() without a separate start-up mode.
// Parameters were chosen on the even-indexed BROAD trials (0-based index in name order: 01, 04,
//   08, 11, 15, 21, 26, 29, 32, 35) by one-at-a-time sweeps; the odd-indexed ones were only
//   reported. Mean total RMSE [deg], `host-sim eval-broad --filters best`: even 2.10, odd 1.85,
//   all 20 1.98 (heading 1.80, inclination 0.74); 6D inclination 0.59 (even 0.66, odd 0.52;
//   0.74, 0.85, 0.63 without the scale estimation). The scale parameters were swept on the even
//   half's 6D inclination (rate noise 0.05-0.7 rad/s: 0.74-0.66; walk 1e-5-1e-3; p0 0.003-0.008).
//   A sweep that looked good on the even half and bad on the odd one was not taken (mag_norm_tol
//   0.28: even 1.93, odd 2.44; the scale estimation in 9D, above): those two decisions used the
//   odd half, which is then not untouched for them.
// Cost. Per update one normalisation after the propagation and one after all corrections (the
//   small correction rotations are multiplied on unnormalised: the same unit quaternion), the
//   single-axis corrections without their zero terms, and squared norms against squared
//   tolerances in float/double (fixed point keeps the norms: squares of large vectors overflow
//   Q11.20). These changed no BROAD sample by more than 6e-12 deg.
// Use on the node: the same shape as kernels::Madgwick (Params/State, reset(q), update(gyr, acc,
//   mag) returning flags); the Params' sample_period_s must be the loop's dt, use_magnetometer
//   selects 9D/6D.
// Fallbacks: a non-finite gyro skips the propagation; a zero-norm or non-finite accelerometer or
//   magnetometer skips that measurement; nothing divides by zero. Pure: no heap, no I/O.
#pragma once

#include <cstdint>

#include <Eigen/Core>

#include "bracelet/kernels/orient_eskf_models.hpp"
#include "bracelet/kernels/orient_eskf_params.hpp"
#include "bracelet/kernels/quaternion.hpp"
#include "bracelet/kernels/rotation.hpp"
#include "bracelet/kernels/scalar.hpp"

namespace bracelet::kernels {

/// What one update did (bit flags).
enum OrientEskfFlag : std::uint16_t {
  kEskfAccUsed = 1u << 0,     ///< tilt update applied
  kEskfMagUsed = 1u << 1,     ///< heading update applied
  kEskfAccSkipped = 1u << 2,  ///< accelerometer zero-norm or non-finite
  kEskfMagSkipped = 1u << 3,  ///< magnetometer zero-norm, non-finite, or horizontal part zero
  kEskfGyrSkipped = 1u << 4,  ///< gyro non-finite: orientation not propagated
  // 1u << 5 unused (was an acceleration rejection that the defaults never triggered)
  kEskfMagRejected = 1u << 6,  ///< magnetic disturbance: heading update skipped
  kEskfRest = 1u << 7,         ///< rest detected: bias measured
  kEskfMagNewField = 1u << 8,  ///< a new steady field was adopted as reference this sample
};

template <typename T>
struct OrientEskfState {
  Quat<T> q_nav_body = quat_identity<T>();       ///< orientation estimate, body to nav (ENU)
  Vec3<T> gyr_bias_mrad_s = Vec3<T>::Zero();     ///< gyro bias estimate [mrad/s], body frame
  Vec3<T> gyr_scale_permille = Vec3<T>::Zero();  ///< gyro scale-factor error s [1e-3], body axes
  Vec3<T> gyr_prev_rad_s = Vec3<T>::Zero();      ///< previous finite gyro sample [rad/s]
  bool has_prev_gyr = false;                     ///< false until the first finite gyro sample
  /// Covariance (see the design note): attitude variances per nav axis [au^2], cross terms
  /// P_tb = diag(c) C(q) [au mrad/s], isotropic bias variance [(mrad/s)^2].
  Vec3<T> p_att_au2 = Vec3<T>::Zero();
  Vec3<T> c_att_bias = Vec3<T>::Zero();
  T p_bias_mrad2_s2 = T(0);
  /// Scale-factor variances per body axis [permille^2], and the sensitivities of the tilt loop
  /// to a scale error (rows nav x, y; columns body axes; see update_scale) [au per permille]:
  /// of the attitude error, and of the two low-pass stages' lag.
  Vec3<T> p_scale_permille2 = Vec3<T>::Zero();
  Eigen::Matrix<T, 2, 3> scale_sens_att = Eigen::Matrix<T, 2, 3>::Zero();
  Eigen::Matrix<T, 2, 3> scale_sens_lag_a = Eigen::Matrix<T, 2, 3>::Zero();
  Eigen::Matrix<T, 2, 3> scale_sens_lag_b = Eigen::Matrix<T, 2, 3>::Zero();
  /// Specific force low-passed in the nav frame [m/s^2]: two cascaded first-order stages (the
  /// first is acc_lp1_nav_m_s2, the output acc_lp_nav_m_s2).
  Vec3<T> acc_lp1_nav_m_s2 = Vec3<T>::Zero();
  Vec3<T> acc_lp_nav_m_s2 = Vec3<T>::Zero();
  /// Rest detection: low-passed gyro [rad/s] and specific force [m/s^2] (body), still time [s].
  Vec3<T> rest_gyr_lp_rad_s = Vec3<T>::Zero();
  Vec3<T> rest_acc_lp_m_s2 = Vec3<T>::Zero();
  T rest_time_s = T(0);
  /// Magnetic reference: norm [uT] and sin(dip) (dip positive for a field pointing down).
  T mag_ref_norm_uT = T(0);
  T mag_ref_sin_dip = T(0);
  /// Candidate field (low-passed norm and sin(dip)), and how long it has been steady while the
  /// reference was rejected [s].
  T mag_cand_norm_uT = T(0);
  T mag_cand_sin_dip = T(0);
  T mag_cand_time_s = T(0);
  T mag_clean_time_s = T(0);   ///< how long the field has been clean [s]
  T mag_gate_time_s = T(0);    ///< how long the innovation gate has rejected in a row [s]
  bool mag_ref_valid = false;  ///< false until the first usable magnetometer sample
  bool started = false;        ///< false until the first update after reset()
  /// Diagnostics of the last update: innovations [rad] of the tilt (x, y) and heading updates.
  Vec3<T> innovation_rad = Vec3<T>::Zero();
};

/// Values derived from the params and the sample time once (setup()).
template <typename T>
struct OrientEskfCoefficients {
  T dt = T(0.01);
  T kdt = T(0);      ///< (bias unit / attitude unit) dt: F_tb in the scaled units
  T scale_f = T(0);  ///< (scale unit / attitude unit) dt: F_ts = C diag(w) scale_f [s]
  T inv_dt = T(0);   ///< 1 / dt [1/s]
  T r_scale = T(0);  ///< noise of the tilt correction rate [(au/s)^2]
  T q_scale = T(0);  ///< scale process noise per sample [permille^2]
  T scale_max_permille = T(20);
  T scale_unit = T(kEskfScaleUnit);
  bool scale_on = true;    ///< gyr_scale_p0 > 0
  T gyr_extrap = T(0);     ///< gyr_delay_s / dt [-]
  T q_att = T(0);          ///< attitude process noise per sample [au^2]
  T q_bias = T(0);         ///< bias process noise per sample [(mrad/s)^2]
  T r_acc = T(0);          ///< tilt noise [au^2]
  T r_mag = T(0);          ///< heading noise [au^2]
  T r_rest = T(0);         ///< rest bias noise [(mrad/s)^2]
  T a_acc = T(0);          ///< low-pass coefficient dt / (tau + dt), tilt
  T a_rest = T(0);         ///< rest detection
  T a_mag_ref = T(0);      ///< reference tracking
  T a_mag_cand = T(0);     ///< candidate field
  T rest_gyr_tol2 = T(0);  ///< rest_gyr_tol_rad_s^2 [(rad/s)^2] (float/double: no square root)
  T rest_acc_tol2 = T(0);  ///< rest_acc_tol_m_s2^2 [(m/s^2)^2]
  T mag_gate2 = T(0);      ///< mag_gate_sigma^2 [-]
  T inv_att_unit = T(1.0 / kEskfAttUnitRad);
  T att_unit = T(kEskfAttUnitRad);
  T bias_unit = T(0.001);
  T inv_bias_unit = T(1000);
  T p_att_max = T(900);  ///< clamp of the attitude variances [au^2] ((0.9 rad)^2; p + R < 2048)
  T bias_max_mrad_s = T(100);
};

// ---- The filter ------------------------------------------------------------------------------

template <typename T>
class OrientEskf {
 public:
  using Params = OrientEskfParams<T>;
  using State = OrientEskfState<T>;
  using Coefficients = OrientEskfCoefficients<T>;

  explicit OrientEskf(const Params& params = Params{}) : params_(params) {
    setup();
    reset(quat_identity<T>());
  }

  const Params& params() const { return params_; }
  /// Sets the params and recomputes the coefficients; the state is kept.
  void set_params(const Params& p) {
    params_ = p;
    setup();
  }
  const Coefficients& coefficients() const { return coef_; }
  const State& state() const { return state_; }
  State& state() { return state_; }

  /// Gyro bias estimate [rad/s] (the state holds it in mrad/s).
  Vec3<T> gyr_bias_rad_s() const { return state_.gyr_bias_mrad_s * coef_.bias_unit; }

  /// Restarts from a known orientation (e.g. quat_from_acc_mag of the first sample), bias zero and
  /// the initial covariance of the params.
  void reset(const Quat<T>& q_nav_body) {
    state_ = State{};
    state_.q_nav_body = quat_normalized(q_nav_body);
    const T u = coef_.inv_att_unit, ub = coef_.inv_bias_unit;
    const T pt = params_.p0_tilt_rad * u, ph = params_.p0_heading_rad * u;
    state_.p_att_au2 = Vec3<T>(pt * pt, pt * pt, ph * ph);
    const T pb = params_.p0_bias_rad_s * ub;
    state_.p_bias_mrad2_s2 = pb * pb;
    if (coef_.scale_on) {
      const T ps = params_.gyr_scale_p0 * T(1.0 / kEskfScaleUnit);
      state_.p_scale_permille2 = Vec3<T>(ps * ps, ps * ps, ps * ps);
    }
  }

  /// One update with the gyro [rad/s], accelerometer (specific force [m/s^2]) and magnetometer
  /// (any unit, [uT] in the project) samples of time t. Returns OrientEskfFlag bits.
  std::uint16_t update(const Vec3<T>& gyr_rad_s, const Vec3<T>& acc_m_s2, const Vec3<T>& mag) {
    std::uint16_t flags = 0;
    State& s = state_;
    const Coefficients& k = coef_;
    const bool acc_ok = all_finite(acc_m_s2) && norm(acc_m_s2) > T(0);
    const bool gyr_ok = all_finite(gyr_rad_s);

    if (!s.started && acc_ok) {
      s.rest_acc_lp_m_s2 = acc_m_s2;
      s.acc_lp_nav_m_s2 = s.acc_lp1_nav_m_s2 = quat_rotate(s.q_nav_body, acc_m_s2);
      if (gyr_ok) s.rest_gyr_lp_rad_s = gyr_rad_s;
      s.started = true;
    }

    // ---- Propagation: strapdown with the bias-corrected rate, then the covariance.
    Vec3<T> w_meas = Vec3<T>::Zero();  // delay-compensated measured rate [rad/s]
    if (gyr_ok) {
      const Vec3<T> w_prev = s.has_prev_gyr ? s.gyr_prev_rad_s : gyr_rad_s;
      w_meas = gyr_rad_s + (gyr_rad_s - w_prev) * k.gyr_extrap;
      Vec3<T> w = w_meas - s.gyr_bias_mrad_s * k.bias_unit;
      if (k.scale_on) w += w_meas.cwiseProduct(s.gyr_scale_permille) * k.scale_unit;
      s.gyr_prev_rad_s = gyr_rad_s;
      s.has_prev_gyr = true;
      Quat<T> qn;
      if (normalize_into(quat_mul(s.q_nav_body, quat_delta_from_rate(w, k.dt)), qn))
        s.q_nav_body = qn;
    } else {
      flags |= kEskfGyrSkipped;
    }
    const Mat3<T> c_nb = quat_to_rotmat(s.q_nav_body);
    for (int i = 0; i < 3; ++i) {
      // P_tt' = P_tt - dt (P_tb C^T + C P_bt) + dt^2 C P_bb C^T + Q; P_tb' = diag(c - dt p_b) C.
      T p = s.p_att_au2(i) - T(2) * k.kdt * s.c_att_bias(i) + k.kdt * (k.kdt * s.p_bias_mrad2_s2) +
            k.q_att;
      s.p_att_au2(i) = p > k.p_att_max ? k.p_att_max : p;
      s.c_att_bias(i) -= k.kdt * s.p_bias_mrad2_s2;
    }
    s.p_bias_mrad2_s2 += k.q_bias;
    // The corrections below multiply small rotations onto q without normalising each product;
    // q is normalised once at the end (the same unit quaternion: normalising is a scale factor
    // and the product is bilinear). They all use c_nb, the orientation after the propagation.
    const Quat<T> q_propagated = s.q_nav_body;

    // ---- Rest detection and bias measurement.
    if (acc_ok && gyr_ok) {
      s.rest_gyr_lp_rad_s += (gyr_rad_s - s.rest_gyr_lp_rad_s) * k.a_rest;
      s.rest_acc_lp_m_s2 += (acc_m_s2 - s.rest_acc_lp_m_s2) * k.a_rest;
      // Still: small deviations from the low-passes and a small bias-corrected rate (a slow,
      // steady turn has small deviations too, and must not be taken for a bias).
      const bool still = norm_below(Vec3<T>(gyr_rad_s - s.rest_gyr_lp_rad_s),
                                    params_.rest_gyr_tol_rad_s, k.rest_gyr_tol2) &&
                         norm_below(Vec3<T>(s.rest_gyr_lp_rad_s - s.gyr_bias_mrad_s * k.bias_unit),
                                    params_.rest_gyr_tol_rad_s, k.rest_gyr_tol2) &&
                         norm_below(Vec3<T>(acc_m_s2 - s.rest_acc_lp_m_s2),
                                    params_.rest_acc_tol_m_s2, k.rest_acc_tol2);
      s.rest_time_s = still ? s.rest_time_s + k.dt : T(0);
      if (s.rest_time_s >= params_.rest_min_s) {
        flags |= kEskfRest;
        s.rest_time_s = params_.rest_min_s;  // no growth without bound (fixed point)
        update_bias_direct(s.rest_gyr_lp_rad_s * k.inv_bias_unit, c_nb);
      }
    } else {
      s.rest_time_s = T(0);
    }

    // ---- Tilt from the nav-frame low-passed specific force.
    if (acc_ok) {
      const Vec3<T> a_nav = c_nb * acc_m_s2;
      s.acc_lp1_nav_m_s2 += (a_nav - s.acc_lp1_nav_m_s2) * k.a_acc;
      s.acc_lp_nav_m_s2 += (s.acc_lp1_nav_m_s2 - s.acc_lp_nav_m_s2) * k.a_acc;
      Vec3<T> up;
      if (normalize_into(s.acc_lp_nav_m_s2, up)) {
        const Eigen::Matrix<T, 2, 1> z = tilt_measurement(up);
        s.innovation_rad(0) = z(0);
        s.innovation_rad(1) = z(1);
        T kx, ky;
        const T cx = update_axis(0, z(0) * k.inv_att_unit, k.r_acc, c_nb, kx);
        const T cy = update_axis(1, z(1) * k.inv_att_unit, k.r_acc, c_nb, ky);
        if (k.scale_on && gyr_ok) update_scale(cx, cy, kx, ky, w_meas, c_nb);
        flags |= kEskfAccUsed;
      } else {
        flags |= kEskfAccSkipped;
      }
    } else {
      flags |= kEskfAccSkipped;
    }

    // ---- Heading from the magnetometer.
    if (params_.use_magnetometer) flags |= update_mag(mag, c_nb);

    if (flags & (kEskfRest | kEskfAccUsed | kEskfMagUsed)) {
      Quat<T> qn;
      s.q_nav_body = normalize_into(s.q_nav_body, qn) ? qn : q_propagated;
    }
    return flags;
  }

 private:
  void setup() {
    // Computed in double and converted once, so that a fixed-point scalar gets the correctly
    // rounded coefficient rather than a chain of rounded products.
    Coefficients& k = coef_;
    const Params& p = params_;
    auto d = [](T v) { return static_cast<double>(v); };
    const double dt = d(p.sample_period_s), au = kEskfAttUnitRad, bu = kEskfBiasUnitRadS;
    k.dt = p.sample_period_s;
    k.att_unit = T(au);
    k.inv_att_unit = T(1.0 / au);
    k.bias_unit = T(bu);
    k.inv_bias_unit = T(1.0 / bu);
    k.kdt = T(bu / au * dt);
    k.gyr_extrap = T(d(p.gyr_delay_s) / dt);
    const double gn = d(p.gyr_noise_rad_s) / au, bw = d(p.bias_walk_rad_s2) / bu;
    k.q_att = T(gn * gn * dt);
    k.q_bias = T(bw * bw * dt);
    const double ra = d(p.acc_noise_rad) / au, rm = d(p.mag_noise_rad) / au;
    k.r_acc = T(ra * ra);
    k.r_mag = T(rm * rm);
    const double rr = d(p.rest_bias_noise_rad_s) / bu;
    k.r_rest = T(rr * rr);
    k.a_acc = T(dt / (d(p.acc_lp_tau_s) + dt));
    k.a_rest = T(dt / (d(p.rest_lp_tau_s) + dt));
    k.a_mag_ref = T(dt / (d(p.mag_ref_tau_s) + dt));
    k.a_mag_cand = T(dt / (d(p.mag_cand_tau_s) + dt));
    if constexpr (!fx::is_fixed_v<T>) {  // squares of tolerances: fixed point keeps the norms
      k.rest_gyr_tol2 = T(d(p.rest_gyr_tol_rad_s) * d(p.rest_gyr_tol_rad_s));
      k.rest_acc_tol2 = T(d(p.rest_acc_tol_m_s2) * d(p.rest_acc_tol_m_s2));
      k.mag_gate2 = T(d(p.mag_gate_sigma) * d(p.mag_gate_sigma));
    }
    k.p_att_max = T(900.0);  // (0.9 rad)^2: beyond that the linearisation means nothing anyway
    k.bias_max_mrad_s = T(d(p.bias_max_rad_s) / bu);
    const double su = kEskfScaleUnit, sw = d(p.gyr_scale_walk_1_sqrt_s) / su;
    k.scale_unit = T(su);
    k.scale_f = T(su / au * dt);
    k.inv_dt = T(1.0 / dt);
    const double rs = d(p.gyr_scale_rate_noise_rad_s) / au;
    k.r_scale = T(rs * rs);
    k.q_scale = T(sw * sw * dt);
    k.scale_max_permille = T(d(p.gyr_scale_max) / su);
    k.scale_on = d(p.gyr_scale_p0) > 0.0 && (!p.use_magnetometer || p.gyr_scale_with_magnetometer);
  }

  /// Scalar update of nav attitude axis i with innovation nu [au] and noise r [au^2].
  /// Returns the attitude correction applied [au].
  T update_axis(int i, T nu, T r, const Mat3<T>& c_nb, T& kp_out) {
    State& s = state_;
    const T p = s.p_att_au2(i), c = s.c_att_bias(i);
    const T sinv = T(1) / (p + r);
    const T kp = p * sinv, kc = c * sinv;  // gains of attitude [-] and bias [mrad/s per au]
    kp_out = kp;
    // Attitude correction along nav axis i [rad]: q <- Exp(d_theta) (x) q; the low-passed nav
    // specific force turns with the nav frame estimate (it is expressed in it).
    const T dth_au = kp * nu;
    rotate_about_nav_axis(i, dth_au * coef_.att_unit);
    // Bias correction: K_b = c C^T e_i / S.
    Vec3<T> b = s.gyr_bias_mrad_s + c_nb.row(i).transpose() * (kc * nu);
    clamp_bias(b);
    s.gyr_bias_mrad_s = b;
    // Covariance: row i of P_tt and P_tb scaled by (1 - kp); bias variance reduced by c^2/S,
    // spread isotropically over the three body axes (the structured form keeps P_bb = p_b I).
    T pb = s.p_bias_mrad2_s2 - kc * c * T(1.0 / 3.0);
    s.p_bias_mrad2_s2 = pb > T(0) ? pb : T(0);
    s.p_att_au2(i) = p - kp * p;
    s.c_att_bias(i) = c - kp * c;
    return dth_au;
  }

  /// Direct bias measurement z [mrad/s] (rest), isotropic noise r_rest: exact in the structured
  /// form.
  void update_bias_direct(const Vec3<T>& z_mrad_s, const Mat3<T>& c_nb) {
    State& s = state_;
    const T pb = s.p_bias_mrad2_s2;
    const T sinv = T(1) / (pb + coef_.r_rest);
    const Vec3<T> nu = z_mrad_s - s.gyr_bias_mrad_s;
    Vec3<T> b = s.gyr_bias_mrad_s + nu * (pb * sinv);
    clamp_bias(b);
    s.gyr_bias_mrad_s = b;
    // Attitude: K_t = diag(c) C / S (nav frame).
    const Vec3<T> nu_nav = c_nb * nu;
    Vec3<T> d;
    for (int i = 0; i < 3; ++i) d(i) = s.c_att_bias(i) * sinv * nu_nav(i) * coef_.att_unit;
    apply_attitude_correction(d);
    for (int i = 0; i < 3; ++i) {
      const T c = s.c_att_bias(i);
      const T p = s.p_att_au2(i) - c * sinv * c;
      s.p_att_au2(i) = p > T(0) ? p : T(0);
      s.c_att_bias(i) = c * coef_.r_rest * sinv;
    }
    s.p_bias_mrad2_s2 = pb * coef_.r_rest * sinv;
  }

  /// q <- [1, d_theta / 2] (x) q (not normalised: update() does that once), and the low-passed
  /// nav vectors a_lp <- Exp(d_theta) a_lp (first order).
  void apply_attitude_correction(const Vec3<T>& d_theta_rad) {
    State& s = state_;
    const Quat<T> dq(T(1), d_theta_rad(0) * T(0.5), d_theta_rad(1) * T(0.5),
                     d_theta_rad(2) * T(0.5));
    s.q_nav_body = quat_mul(dq, s.q_nav_body);
    s.acc_lp1_nav_m_s2 += d_theta_rad.cross(s.acc_lp1_nav_m_s2);
    s.acc_lp_nav_m_s2 += d_theta_rad.cross(s.acc_lp_nav_m_s2);
  }

  /// apply_attitude_correction(d_theta_rad e_i) with the zero terms left out (same result).
  void rotate_about_nav_axis(int i, T d_theta_rad) {
    State& s = state_;
    Quat<T>& q = s.q_nav_body;
    const T h = d_theta_rad * T(0.5);
    const T w = q(0), x = q(1), y = q(2), z = q(3);
    // [1, h e_i] (x) q; e_i x a for the low-passed vectors.
    auto turn = [&](Vec3<T>& a) {
      const T a0 = a(0), a1 = a(1), a2 = a(2);
      if (i == 0) {
        a(1) = a1 + d_theta_rad * -a2;
        a(2) = a2 + d_theta_rad * a1;
      } else if (i == 1) {
        a(0) = a0 + d_theta_rad * a2;
        a(2) = a2 + d_theta_rad * -a0;
      } else {
        a(0) = a0 + d_theta_rad * -a1;
        a(1) = a1 + d_theta_rad * a0;
      }
    };
    if (i == 0) {
      q = Quat<T>(w - h * x, x + h * w, y - h * z, z + h * y);
    } else if (i == 1) {
      q = Quat<T>(w - h * y, x + h * z, y + h * w, z - h * x);
    } else {
      q = Quat<T>(w - h * z, x - h * y, y + h * x, z + h * w);
    }
    turn(s.acc_lp1_nav_m_s2);
    turn(s.acc_lp_nav_m_s2);
  }

  /// Gyro scale factor from the tilt corrections (cf. VQF's motion bias estimation, Laidig &
  /// Seel 2023): while the body turns, a scale error ds makes the attitude drift by
  /// F_ts ds per sample (F_ts = C diag(w) dt, attitude_scale_jacobian), and the tilt loop answers
  /// with corrections [cx, cy]. The answer is delayed by the low-pass (the tilt measures
  /// d_theta minus the drift the low-pass has not yet seen, E ds, E = the drift weighted by
  /// (1 + x / tau) e^(-x / tau) over its age x) and by the gain kp, so the measurement model of the
  /// corrections is their sensitivity to ds, run through the same loop: per sample
  ///   G += F_ts; E_a = (1 - a) E_a + F_ts; E_b += a (E_a - E_b); H = kp (G - E_a - E_b); G -= H,
  /// and [cx, cy] / dt = H ds / dt + noise (gyr_scale_rate_noise_rad_s): two scalar Kalman updates
  /// of the diagonal scale covariance. The noise keeps the adaptation slow against the loop.
  void update_scale(T cx_au, T cy_au, T kx, T ky, const Vec3<T>& w_meas, const Mat3<T>& c_nb) {
    State& s = state_;
    const Coefficients& k = coef_;
    s.p_scale_permille2 += Vec3<T>::Constant(k.q_scale);
    Eigen::Matrix<T, 2, 3> h;  // d(correction) / d(ds) [au per permille], per sample
    for (int i = 0; i < 2; ++i) {
      const T kp = i == 0 ? kx : ky;
      for (int j = 0; j < 3; ++j) {
        const T f = c_nb(i, j) * (w_meas(j) * k.scale_f);
        const T la = s.scale_sens_lag_a(i, j) - s.scale_sens_lag_a(i, j) * k.a_acc + f;
        s.scale_sens_lag_a(i, j) = la;
        s.scale_sens_lag_b(i, j) += (la - s.scale_sens_lag_b(i, j)) * k.a_acc;
        const T g = s.scale_sens_att(i, j) + f;
        const T hij = kp * (g - la - s.scale_sens_lag_b(i, j));
        h(i, j) = hij;
        s.scale_sens_att(i, j) = g - hij;
      }
    }
    for (int i = 0; i < 2; ++i) {
      const T y = (i == 0 ? cx_au : cy_au) * k.inv_dt;  // correction rate [au/s]
      Vec3<T> hr = h.row(i).transpose() * k.inv_dt;     // [au/s per permille]
      T sv = k.r_scale;
      for (int j = 0; j < 3; ++j) sv += hr(j) * hr(j) * s.p_scale_permille2(j);
      const T sinv = T(1) / sv;
      for (int j = 0; j < 3; ++j) {
        const T ph = s.p_scale_permille2(j) * hr(j);
        T v = s.gyr_scale_permille(j) + ph * sinv * y;
        if (v > k.scale_max_permille) v = k.scale_max_permille;
        if (v < -k.scale_max_permille) v = -k.scale_max_permille;
        s.gyr_scale_permille(j) = v;
        s.p_scale_permille2(j) -= ph * sinv * ph;
      }
    }
  }

  /// |v| < tol: compared as |v|^2 < tol^2 in float/double (no square root); fixed point compares
  /// the norm (the square of a large vector does not fit Q11.20).
  static bool norm_below(const Vec3<T>& v, T tol, T tol2) {
    if constexpr (fx::is_fixed_v<T>) {
      (void)tol2;
      return norm(v) < tol;
    } else {
      (void)tol;
      return v.squaredNorm() < tol2;
    }
  }

  void clamp_bias(Vec3<T>& b) const {
    for (int i = 0; i < 3; ++i) {
      if (b(i) > coef_.bias_max_mrad_s) b(i) = coef_.bias_max_mrad_s;
      if (b(i) < -coef_.bias_max_mrad_s) b(i) = -coef_.bias_max_mrad_s;
    }
  }

  std::uint16_t update_mag(const Vec3<T>& mag, const Mat3<T>& c_nb) {
    State& s = state_;
    const Coefficients& k = coef_;
    if (!all_finite(mag)) return kEskfMagSkipped;
    const T n = norm(mag);
    if (!(n > T(0))) return kEskfMagSkipped;
    const Vec3<T> m_nav = c_nb * mag;
    const T sin_dip = -m_nav(2) / n;
    if (!s.mag_ref_valid) {
      s.mag_ref_norm_uT = s.mag_cand_norm_uT = n;
      s.mag_ref_sin_dip = s.mag_cand_sin_dip = sin_dip;
      s.mag_clean_time_s = params_.mag_clean_min_s;
      s.mag_ref_valid = true;
    }
    std::uint16_t flags = 0;
    s.mag_cand_norm_uT += (n - s.mag_cand_norm_uT) * k.a_mag_cand;
    s.mag_cand_sin_dip += (sin_dip - s.mag_cand_sin_dip) * k.a_mag_cand;
    const T dn = n - s.mag_ref_norm_uT, dd = sin_dip - s.mag_ref_sin_dip;
    const T tol_n = params_.mag_norm_tol * s.mag_ref_norm_uT;
    const bool clean =
        (dn < T(0) ? -dn : dn) < tol_n && (dd < T(0) ? -dd : dd) < params_.mag_dip_tol;
    if (!clean) {
      // Steady new field? Sample close to the candidate.
      const T cn = n - s.mag_cand_norm_uT, cd = sin_dip - s.mag_cand_sin_dip;
      const bool steady = (cn < T(0) ? -cn : cn) < params_.mag_norm_tol * s.mag_cand_norm_uT &&
                          (cd < T(0) ? -cd : cd) < params_.mag_dip_tol;
      s.mag_cand_time_s = steady ? s.mag_cand_time_s + k.dt : T(0);
      if (s.mag_cand_time_s >= params_.mag_new_field_s) {
        s.mag_ref_norm_uT = s.mag_cand_norm_uT;
        s.mag_ref_sin_dip = s.mag_cand_sin_dip;
        s.mag_cand_time_s = T(0);
        s.mag_clean_time_s = params_.mag_clean_min_s;
        flags |= kEskfMagNewField;
      } else {
        s.mag_clean_time_s = T(0);
        return flags | kEskfMagRejected;
      }
    } else {
      s.mag_cand_time_s = T(0);
      if (s.mag_clean_time_s < params_.mag_clean_min_s) {
        s.mag_clean_time_s += k.dt;
        return flags | kEskfMagRejected;
      }
      s.mag_ref_norm_uT += dn * k.a_mag_ref;
      s.mag_ref_sin_dip += dd * k.a_mag_ref;
    }
    if (m_nav(0) == T(0) && m_nav(1) == T(0)) return flags | kEskfMagSkipped;
    const T z = heading_measurement(m_nav);
    s.innovation_rad(2) = z;
    const T nu = z * k.inv_att_unit;
    // Gate: nu^2 > g^2 S; fixed point compares |nu| > g sqrt(S) (no square of a large number).
    bool outside;
    if constexpr (fx::is_fixed_v<T>) {
      outside = (nu < T(0) ? -nu : nu) > params_.mag_gate_sigma * sqrt_of(s.p_att_au2(2) + k.r_mag);
    } else {
      outside = nu * nu > k.mag_gate2 * (s.p_att_au2(2) + k.r_mag);
    }
    if (outside && s.mag_gate_time_s < params_.mag_new_field_s) {
      s.mag_gate_time_s += k.dt;
      return flags | kEskfMagRejected;
    }
    s.mag_gate_time_s = T(0);
    T kz;
    update_axis(2, nu, k.r_mag, c_nb, kz);
    return flags | kEskfMagUsed;
  }

  Params params_;
  Coefficients coef_;
  State state_;
};

}  // namespace bracelet::kernels
