// UWB localization EKFs: the paper's filter (eq. 22-26) and a robust filter for real ranges.
//
// UwbPaperEkf: the paper as given. State p (3), random-walk model p_k = p_{k-1} + w (eq. 22), the
// ranges to all anchors of one round as one measurement vector (eq. 23), H of unit vectors (eq.
// 24), the standard EKF update (eq. 25) and P_u0 = 0.1 I (eq. 26). The batch update of a round is
// run as sequential scalar updates all linearised at the prior (y_i = z_i - h_i(x0) - H_i (x -
// x0)): for a diagonal R this equals the batch update exactly and needs no matrix inverse. No bias,
// no gating. Q and R are not given by the paper; the defaults below are ours.
//
// UwbRobustEkf: what real ranges need.
//   - state [p (3), v (3), db (kUwbMaxAnchors)], random-walk (v held at 0) or constant-velocity
//     model, predicted to each range's own time (one scalar update per range, at its timestamp);
//   - optional per-anchor bias states db: the deviation of each anchor's range bias from its
//     calibration value, a first-order Gauss-Markov process (steady-state sigma bias_sigma_m,
//     correlation time bias_tau_s) with a zero-mean prior, so the four ranges of a round (one
//     more than the position needs) and the motion model make slow bias changes observable; off
//     (bias_sigma_m = 0) the bias block stays exactly zero;
//   - initialisation and re-initialisation by multilateration (uwb_multilateration.hpp) from the
//     latest range of every anchor, once all are younger than init_window_s and fit within
//     init_max_rms_m; re-initialisation after a gap longer than max_gap_s without an accepted range
//     or after reinit_after_rejections consecutive rejections (the filter lost track);
//   - per-anchor range bias (UwbAnchor::range_bias_m, calibration data; see uwb_bias.hpp);
//   - chi-square gate plus Huber down-weighting and an absolute innovation bound
//     (kalman_update.hpp);
//   - degenerate geometry: the range model is invalid at an anchor (range skipped); with coplanar
//     anchors a state leaving the plausible height band of UwbMultilatParams is mirrored through
//     the anchor plane (the mirror fits the ranges as well), else projected onto the band; with
//     near-collinear anchors a weak height prior holds the unobservable rotation about their line;
//     one anchor rejected recheck_after_anchor_rejections times in a row triggers a
//     multilateration check that replaces the state only if the latest ranges fit together;
//   - every range update through rank1_update() (kalman_update.hpp: the Joseph form with the
//     optimal gain, exactly symmetric, finiteness and sign checked; the height prior keeps
//     joseph_update);
//   - diagnostics of every range returned (innovation, S, test ratio, weight, rejected, status).
// Time never enters as an absolute value (UNIX seconds do not fit float): the caller passes the
// time since the previous range, dt_s. Pure: no heap, no I/O, no exceptions.
#pragma once

#include <cstdint>

#include <Eigen/Core>

#include "bracelet/kernels/scalar.hpp"
#include "bracelet/kernels/uwb_multilateration.hpp"
#include "bracelet/kernels/uwb_range_model.hpp"
#include "bracelet/kernels/uwb_update.hpp"

namespace bracelet::kernels {

/// Most anchors a filter holds.
inline constexpr int kUwbMaxAnchors = 8;
/// Robust filter state size: position (3), velocity (3), one range-bias deviation per anchor.
inline constexpr int kUwbRobustStates = 6 + kUwbMaxAnchors;

// ---- The paper's filter (eq. 22-26)
// ---------------------------------------------------------------

template <typename T>
struct UwbPaperParams {
  /// Initial covariance P_u0 = p0_var_m2 I (eq. 26) [m^2].
  T p0_var_m2 = T(0.1);
  /// Random-walk process noise added per round, Q = process_var_m2 I (eq. 22; not given) [m^2].
  T process_var_m2 = T(0.01);
  /// Range noise sigma, R = sigma^2 I (eq. 25; not given) [m].
  T range_sigma_m = T(0.1);
  /// The range model is invalid closer than this to an anchor [m].
  T min_distance_m = T(1e-3);
};

template <typename T>
struct UwbPaperState {
  Vec3<T> p_nav_m = Vec3<T>::Zero();
  Mat3<T> P_m2 = Mat3<T>::Identity();
};

template <typename T>
class UwbPaperEkf {
 public:
  using Params = UwbPaperParams<T>;
  using State = UwbPaperState<T>;

  explicit UwbPaperEkf(const Params& params = Params{}) : params_(params) {}

  /// Anchors of the system (at most kUwbMaxAnchors). False, and nothing changed, otherwise.
  bool set_anchors(const UwbAnchor<T>* anchors, int n) {
    if (n < 1 || n > kUwbMaxAnchors) return false;
    for (int i = 0; i < n; ++i) anchors_[i] = anchors[i];
    n_anchors_ = n;
    return true;
  }
  int anchor_count() const { return n_anchors_; }

  /// Starts at p0 with P = P_u0 (eq. 26).
  void reset(const Vec3<T>& p0_nav_m) {
    state_.p_nav_m = p0_nav_m;
    state_.P_m2 = Mat3<T>::Identity() * params_.p0_var_m2;
  }

  /// One round: predict (eq. 22) then update with the ranges of the anchors whose have[i] is true
  /// (eq. 23-25). diag (may be null) receives one entry per anchor. Returns how many were applied.
  int update_round(const T* ranges_m, const bool* have, ScalarUpdateDiag<T>* diag) {
    state_.P_m2 += Mat3<T>::Identity() * params_.process_var_m2;  // eq. 22: random walk
    const Vec3<T> x0 = state_.p_nav_m;
    int applied = 0;
    for (int i = 0; i < n_anchors_; ++i) {
      ScalarUpdateDiag<T> d;
      if (have[i]) {
        UwbAnchor<T> a = anchors_[i];
        a.range_bias_m = T(0);  // the paper has no bias
        const UwbRangePrediction<T> m =
            predict_range(x0, a, params_.range_sigma_m, params_.min_distance_m);
        if (m.valid && is_finite(ranges_m[i])) {
          // Batch update linearised at x0 (eq. 25), run sequentially.
          const T y = ranges_m[i] - m.range_m - (m.H_range_p * (state_.p_nav_m - x0))(0);
          d.innovation = y;
          d.innovation_var =
              (m.H_range_p * state_.P_m2 * m.H_range_p.transpose())(0) + m.variance_m2;
          d.status =
              joseph_update<T, 3>(state_.p_nav_m, state_.P_m2, m.H_range_p, y, m.variance_m2);
          d.rejected = d.status != UpdateStatus::kApplied;
          if (!d.rejected) ++applied;
        } else {
          d.rejected = true;
          d.status = UpdateStatus::kInvalidModel;
        }
      } else {
        d.rejected = true;
      }
      if (diag != nullptr) diag[i] = d;
    }
    return applied;
  }

  const State& state() const { return state_; }
  State& state() { return state_; }
  const Params& params() const { return params_; }

 private:
  Params params_;
  State state_;
  UwbAnchor<T> anchors_[kUwbMaxAnchors];
  int n_anchors_ = 0;
};

// ---- The robust filter
// ----------------------------------------------------------------------------

/// Range-bias states of the robust filter (deviations from the calibration biases).
enum class UwbBiasStates : std::uint8_t {
  kNone,       ///< the calibration biases as given
  kCommon,     ///< one deviation shared by every link (the tag's own antenna delay drifting)
  kPerAnchor,  ///< one per anchor; only the zero-mean prior makes them observable (see below)
  kOneAnchor,  ///< one, for anchor bias_anchor only (a hypothesis of UwbAnchorCheckEkf)
};

enum class UwbMotionModel : std::uint8_t {
  kRandomWalk,        ///< p_k = p_{k-1} + w, velocity held at zero
  kConstantVelocity,  ///< white-noise acceleration
};

template <typename T>
struct UwbRobustParams {
  UwbMotionModel motion = UwbMotionModel::kConstantVelocity;
  /// Range noise sigma, R = sigma^2 [m]. Default 0.25 m: the clean-link spread of rcv_uwb is
  /// 5-15 cm, plus a pose-dependent bias of +-0.15 m that is correlated over seconds; 0.25 m was
  /// the best of 0.08-0.3 on rcv_uwb sequence 1 (host-sim/uwb/README.md).
  T range_sigma_m = T(0.25);
  /// Random walk: position PSD, Q = q dt I [m^2/s].
  T pos_psd_m2_s = T(0.05);
  /// Constant velocity: acceleration PSD q, Q = q [dt^3/3, dt^2/2; dt^2/2, dt] [m^2/s^3].
  /// Default 0.3: the best of 0.03-30 on rcv_uwb sequence 1 (a drone at ~0.5 m/s).
  T acc_psd_m2_s3 = T(0.3);
  /// Chi-square gate of the normalised innovation, 1 degree of freedom. 9 = 3 sigma (99.7 %).
  T gate_chi2 = T(9);
  /// Huber threshold on the normalised innovation [sigma]; beyond it R is inflated.
  T huber_k = T(2);
  /// Innovations beyond this are rejected whatever S is [m].
  T max_innovation_m = T(1);
  /// The range model is invalid closer than this to an anchor (tag at the anchor) [m].
  T min_distance_m = T(0.02);
  /// Initialisation: latest ranges of all anchors younger than this [s] ...
  T init_window_s = T(0.5);
  /// ... fitting the multilateration with at most this RMS residual [m].
  T init_max_rms_m = T(0.25);
  /// Initial standard deviations after (re-)initialisation [m], [m/s].
  T init_pos_sigma_m = T(0.3);
  T init_vel_sigma_m_s = T(0.5);
  /// No accepted range for longer than this: re-initialise [s].
  T max_gap_s = T(2);
  /// This many consecutive rejected ranges: the filter lost track, re-initialise.
  int reinit_after_rejections = 12;
  /// This many consecutive rejections of one anchor while others are still accepted (the filter
  /// may be sliding along a direction the remaining anchors do not see): try a multilateration
  /// from the latest ranges; it replaces the state if it fits within init_max_rms_m, otherwise
  /// tracking goes on as before.
  int recheck_after_anchor_rejections = 5;
  /// Weak-geometry guard for near-collinear anchors (all within collinear_tol_m of the line through
  /// the two farthest apart): the tag may then rotate about that line without changing any range.
  /// Every height_prior_period_s a pseudo-measurement "height along up = the anchors' mean height"
  /// with sigma height_prior_sigma_m keeps the estimate at the anchors' height instead of letting
  /// it drift along the unobservable direction (0 = off). Not applied for other geometries.
  T collinear_tol_m = T(0.3);
  T height_prior_sigma_m = T(0.5);
  T height_prior_period_s = T(1);
  /// Anchors within this of their plane count as coplanar: a state that leaves the height band is
  /// then reflected through that plane (the mirror solution fits the ranges as well) instead of
  /// being clamped [m].
  T coplanar_tol_m = T(0.1);
  /// Bias states (see the file comment). kCommon: observable whenever four or more anchors fix
  /// the position in 3D (as a GNSS clock offset). kPerAnchor: NOT observable from the ranges -
  /// per-anchor offsets b_i = u_i . dp mimic any position shift dp (u_i the lines of sight) - so
  /// only the zero-mean prior bias_sigma_m and the change of geometry with motion constrain them.
  UwbBiasStates bias_states = UwbBiasStates::kNone;
  /// Steady-state sigma of a bias deviation [m] (0 = no bias states) and its correlation time
  /// [s]. The Gauss-Markov transition exp(-dt / tau) is taken to first order, 1 - dt / tau (dt of
  /// a range, ~0.05 s, against tau of seconds), with Q = sigma^2 (1 - phi^2) so that the variance
  /// stays at sigma^2.
  T bias_sigma_m = T(0.1);
  T bias_tau_s = T(5);
  /// kOneAnchor: the anchor (0-based) that carries the bias state.
  int bias_anchor = 0;
  /// Multilateration and the plausible-side / height band rules (see uwb_multilateration.hpp).
  UwbMultilatParams<T> multilat{};
};

template <typename T>
struct UwbRobustState {
  /// [p_nav_m (3), v_nav_m_s (3), db_m (kUwbMaxAnchors): bias deviation from calibration]
  VecN<T, kUwbRobustStates> x = VecN<T, kUwbRobustStates>::Zero();
  MatN<T, kUwbRobustStates> P = MatN<T, kUwbRobustStates>::Zero();
  bool initialised = false;
  bool ever_initialised = false;
  T since_accept_s = T(0);        ///< time since the last applied range [s]
  T since_height_prior_s = T(0);  ///< time since the last height pseudo-measurement [s]
  int reflections = 0;            ///< times the state was mirrored back into the height band
  int consecutive_rejections = 0;
  int initialisations = 0;                     ///< how many times (re-)initialised
  int rejections_in_row[kUwbMaxAnchors] = {};  ///< per anchor, consecutive rejections
  // Initialisation buffer: the latest range of every anchor and its age.
  T last_range_m[kUwbMaxAnchors] = {};
  T range_age_s[kUwbMaxAnchors] = {};
  bool have_range[kUwbMaxAnchors] = {};
};

template <typename T>
class UwbRobustEkf {
 public:
  using Params = UwbRobustParams<T>;
  using State = UwbRobustState<T>;
  static constexpr int kN = kUwbRobustStates;

  explicit UwbRobustEkf(const Params& params = Params{}) : params_(params) {}

  bool set_anchors(const UwbAnchor<T>* anchors, int n) {
    if (n < 3 || n > kUwbMaxAnchors) return false;
    for (int i = 0; i < n; ++i) anchors_[i] = anchors[i];
    n_anchors_ = n;
    state_ = State{};
    fit_anchor_plane();
    return true;
  }
  int anchor_count() const { return n_anchors_; }
  const UwbAnchor<T>& anchor(int i) const { return anchors_[i]; }
  /// The anchors' plane (through their centroid, normal oriented along up) and whether they are
  /// coplanar within coplanar_tol_m.
  const Vec3<T>& anchor_centroid() const { return centroid_; }
  const Vec3<T>& anchor_plane_normal() const { return plane_normal_; }
  bool anchors_coplanar() const { return coplanar_; }
  bool anchors_collinear() const { return collinear_; }

  /// Starts at a known position (e.g. a surveyed take-off point) with the initial covariance
  /// instead of waiting for a multilateration; later re-initialisations use the last estimate to
  /// break the mirror tie.
  void start_at(const Vec3<T>& p_nav_m) {
    reset();
    initialise_at(p_nav_m);
  }

  /// Forgets the track (the next complete set of ranges initialises again).
  void reset() { state_ = State{}; }

  /// Advances by dt_s (time since the previous range, >= 0) and processes range_m from anchor k.
  /// sigma_scale (> 0) multiplies range_sigma_m for this range (a per-range quality, e.g.
  /// uwb_sigma_scale_from_rx_power() in uwb_range_model.hpp); 1 = the nominal sigma.
  ScalarUpdateDiag<T> step(T dt_s, int k, T range_m, T sigma_scale = T(1)) {
    ScalarUpdateDiag<T> d;
    d.rejected = true;
    if (k < 0 || k >= n_anchors_ || !is_finite(dt_s) || dt_s < T(0) || !is_finite(range_m) ||
        !is_finite(sigma_scale) || !(sigma_scale > T(0))) {
      d.status = UpdateStatus::kInvalidModel;
      return d;
    }
    for (int i = 0; i < n_anchors_; ++i) state_.range_age_s[i] += dt_s;
    state_.last_range_m[k] = range_m;
    state_.range_age_s[k] = T(0);
    state_.have_range[k] = true;

    if (state_.initialised) {
      predict(dt_s);
      state_.since_accept_s += dt_s;
      if (state_.since_accept_s > params_.max_gap_s) state_.initialised = false;  // lost: gap
    }
    if (!state_.initialised) {
      try_initialise();
      d.status = UpdateStatus::kNotInitialised;
      d.rejected = !state_.initialised;
      if (state_.initialised) d.status = UpdateStatus::kApplied;
      return d;
    }

    RowN<T, kN> h;
    T predicted(0), variance(0);
    if (!range_model(state_.x, k, sigma_scale, h, predicted, variance)) {
      d.status = UpdateStatus::kInvalidModel;
      return d;
    }
    const T y = range_m - predicted;
    // P h^T once, for the gate and the update (rank1_update: the Joseph form with the optimal
    // gain, exactly symmetric, O(N^2) instead of joseph_update's O(N^3)).
    const VecN<T, kN> ph = state_.P * h.transpose();
    const T hph = h.dot(ph.transpose());
    const T s = hph + variance;
    gate_and_weight(y, s, params_.gate_chi2, params_.huber_k, params_.max_innovation_m, d);
    if (d.rejected) {
      if (++state_.consecutive_rejections >= params_.reinit_after_rejections) {
        state_.initialised = false;
      } else if (++state_.rejections_in_row[k] >= params_.recheck_after_anchor_rejections) {
        for (int i = 0; i < n_anchors_; ++i) state_.rejections_in_row[i] = 0;
        try_initialise();  // replaces the state only if the ranges fit together
      }
      return d;
    }
    state_.rejections_in_row[k] = 0;
    d.status = rank1_update<T, kN>(state_.x, state_.P, ph, hph + variance / d.weight, y);
    d.rejected = d.status != UpdateStatus::kApplied;
    if (!d.rejected) {
      state_.consecutive_rejections = 0;
      state_.since_accept_s = T(0);
      apply_height_prior(dt_s);
      apply_height_band();
    }
    return d;
  }

  /// The range model of anchor k at state x: predicted = |p - a_k| + b_calib,k (+ db, when
  /// anchor k carries a bias state), its 1 x N Jacobian h (unit line of sight in p, eq. 24; 1 in
  /// that bias state, 0 elsewhere) and the range variance (range_sigma_m sigma_scale)^2. False
  /// where the model is invalid (the tag at the anchor).
  bool range_model(const VecN<T, kN>& x, int k, T sigma_scale, RowN<T, kN>& h, T& predicted,
                   T& variance) const {
    const Vec3<T> p = x.template head<3>();
    const UwbRangePrediction<T> m =
        predict_range(p, anchors_[k], params_.range_sigma_m * sigma_scale, params_.min_distance_m);
    if (!m.valid) return false;
    h = RowN<T, kN>::Zero();
    h.template head<3>() = m.H_range_p;
    predicted = m.range_m;
    if (anchor_has_bias(k)) {
      const int j = bias_index(k);
      h(j) = T(1);  // z = |p - a| + b_calib + db
      predicted += x(j);
    }
    variance = m.variance_m2;
    return true;
  }

  /// Time update by dt_s (CV: F = [I dt I; 0 I], white-noise acceleration; RW: P_pp += q dt;
  /// bias states: first-order Gauss-Markov, see UwbRobustParams::bias_sigma_m).
  void predict(T dt_s) {
    // F P F^T as row then column operations on the used block (n = 6 + bias_count(); the rest of
    // P is zero): F = I except p += dt v (constant velocity) and b *= phi. O(n^2), where the dense
    // product was 2 * 14^3 multiply-adds per range (the same result, tested against it).
    const bool cv = params_.motion == UwbMotionModel::kConstantVelocity;
    const int nb = bias_count();
    const int n = 6 + nb;
    T phi = T(1);
    if (nb > 0) {
      phi = T(1) - dt_s / params_.bias_tau_s;
      if (phi < T(0)) phi = T(0);
    }
    MatN<T, kN>& P = state_.P;
    if (cv) state_.x.template head<3>() += state_.x.template segment<3>(3) * dt_s;
    for (int i = 0; i < nb; ++i) state_.x(6 + i) *= phi;
    for (int c = 0; c < n; ++c) {  // rows: F P
      if (cv) {
        for (int r = 0; r < 3; ++r) P(r, c) += P(3 + r, c) * dt_s;
      }
      for (int i = 0; i < nb; ++i) P(6 + i, c) *= phi;
    }
    for (int r = 0; r < n; ++r) {  // columns: (F P) F^T
      if (cv) {
        for (int c = 0; c < 3; ++c) P(r, c) += P(r, 3 + c) * dt_s;
      }
      for (int i = 0; i < nb; ++i) P(r, 6 + i) *= phi;
    }
    if (cv) {
      const T q = params_.acc_psd_m2_s3;
      const T dt2 = dt_s * dt_s;
      for (int i = 0; i < 3; ++i) {
        P(i, i) += q * dt2 * dt_s / T(3);
        P(i, 3 + i) += q * dt2 / T(2);
        P(3 + i, i) += q * dt2 / T(2);
        P(3 + i, 3 + i) += q * dt_s;
      }
    } else {
      for (int i = 0; i < 3; ++i) P(i, i) += params_.pos_psd_m2_s * dt_s;
    }
    if (nb > 0) {
      const T sb = params_.bias_sigma_m;
      const T qb = sb * sb * (T(1) - phi * phi);
      for (int i = 0; i < nb; ++i) P(6 + i, 6 + i) += qb;
    }
    for (int c = 0; c < n; ++c) {  // exactly symmetric
      for (int r = 0; r < c; ++r) {
        const T m = (P(r, c) + P(c, r)) * T(0.5);
        P(r, c) = m;
        P(c, r) = m;
      }
    }
  }

  /// (M + M^T) / 2 through a temporary (assigning it to M directly would alias).
  static MatN<T, kN> symmetric(const MatN<T, kN>& m) {
    const MatN<T, kN> t = m.transpose();
    return (m + t) * T(0.5);
  }

  /// Whether the filter carries bias states (a kind chosen, bias_sigma_m and bias_tau_s > 0).
  bool bias_states() const {
    return params_.bias_states != UwbBiasStates::kNone && params_.bias_sigma_m > T(0) &&
           params_.bias_tau_s > T(0);
  }
  /// How many bias states are in use (0, 1 or the number of anchors).
  int bias_count() const {
    if (!bias_states()) return 0;
    return params_.bias_states == UwbBiasStates::kPerAnchor ? n_anchors_ : 1;
  }
  /// Whether anchor k's range carries a bias state.
  bool anchor_has_bias(int k) const {
    return bias_states() &&
           (params_.bias_states != UwbBiasStates::kOneAnchor || k == params_.bias_anchor);
  }
  /// The state index of anchor k's bias deviation (when anchor_has_bias(k)).
  int bias_index(int k) const {
    return params_.bias_states == UwbBiasStates::kPerAnchor ? 6 + k : 6;
  }
  Vec3<T> position() const { return state_.x.template head<3>(); }
  Vec3<T> velocity() const { return state_.x.template segment<3>(3); }
  /// Anchor k's current bias deviation from its calibration value [m] (0 without bias states).
  T bias_deviation_m(int k) const { return anchor_has_bias(k) ? state_.x(bias_index(k)) : T(0); }
  bool initialised() const { return state_.initialised; }
  const State& state() const { return state_; }
  State& state() { return state_; }
  const Params& params() const { return params_; }

 private:
  void try_initialise() {
    Vec3<T> a[kUwbMaxAnchors];
    T r[kUwbMaxAnchors];
    for (int i = 0; i < n_anchors_; ++i) {
      if (!state_.have_range[i] || state_.range_age_s[i] > params_.init_window_s) return;
      a[i] = anchors_[i].p_nav_m;
      r[i] = state_.last_range_m[i] - anchors_[i].range_bias_m;
      if (r[i] < T(0)) r[i] = T(0);
    }
    const Vec3<T> hint = position();
    const UwbMultilatResult<T> fix = multilaterate<T, kUwbMaxAnchors>(
        a, r, n_anchors_, params_.multilat, state_.ever_initialised ? &hint : nullptr);
    if (!fix.valid || fix.rms_residual_m > params_.init_max_rms_m) return;
    initialise_at(fix.p_nav_m);
  }

  void initialise_at(const Vec3<T>& p_nav_m) {
    state_.x.setZero();
    state_.x.template head<3>() = p_nav_m;
    state_.P.setZero();
    const T ps = params_.init_pos_sigma_m, vs = params_.init_vel_sigma_m_s;
    state_.P.template block<3, 3>(0, 0) = Mat3<T>::Identity() * (ps * ps);
    if (params_.motion == UwbMotionModel::kConstantVelocity) {
      state_.P.template block<3, 3>(3, 3) = Mat3<T>::Identity() * (vs * vs);
    }
    if (bias_states()) {
      const T sb = params_.bias_sigma_m;
      for (int i = 0; i < bias_count(); ++i) state_.P(6 + i, 6 + i) = sb * sb;  // zero-mean prior
    }
    state_.initialised = true;
    state_.ever_initialised = true;
    state_.since_accept_s = T(0);
    state_.consecutive_rejections = 0;
    for (int i = 0; i < n_anchors_; ++i) state_.rejections_in_row[i] = 0;
    ++state_.initialisations;
  }

  /// The anchors' plane: through the centroid, normal of the largest-area anchor triangle.
  void fit_anchor_plane() {
    const Vec3<T> up = params_.multilat.up_nav;
    centroid_ = Vec3<T>::Zero();
    for (int i = 0; i < n_anchors_; ++i) centroid_ += anchors_[i].p_nav_m;
    centroid_ /= T(n_anchors_);
    plane_normal_ = up;
    T best(0);
    for (int i = 0; i < n_anchors_; ++i) {
      for (int j = i + 1; j < n_anchors_; ++j) {
        for (int k = j + 1; k < n_anchors_; ++k) {
          const Vec3<T> c = (anchors_[j].p_nav_m - anchors_[i].p_nav_m)
                                .cross(Vec3<T>(anchors_[k].p_nav_m - anchors_[i].p_nav_m));
          const T area = norm(c);
          if (area > best) {
            best = area;
            plane_normal_ = c / area;
          }
        }
      }
    }
    if (plane_normal_.dot(up) < T(0)) plane_normal_ = -plane_normal_;
    // Collinearity: distances from the line through the two farthest-apart anchors.
    int ia = 0, ib = 0;
    T far(0);
    for (int i = 0; i < n_anchors_; ++i) {
      for (int j = i + 1; j < n_anchors_; ++j) {
        const T dij = norm(Vec3<T>(anchors_[j].p_nav_m - anchors_[i].p_nav_m));
        if (dij > far) {
          far = dij;
          ia = i;
          ib = j;
        }
      }
    }
    collinear_ = true;
    if (far > T(0)) {
      const Vec3<T> dir = (anchors_[ib].p_nav_m - anchors_[ia].p_nav_m) / far;
      for (int i = 0; i < n_anchors_; ++i) {
        const Vec3<T> v = anchors_[i].p_nav_m - anchors_[ia].p_nav_m;
        if (norm(Vec3<T>(v - dir * dir.dot(v))) > params_.collinear_tol_m) collinear_ = false;
      }
    }
    coplanar_ = best > T(0);
    for (int i = 0; i < n_anchors_; ++i) {
      using std::abs;
      if (abs(plane_normal_.dot(Vec3<T>(anchors_[i].p_nav_m - centroid_))) >
          params_.coplanar_tol_m) {
        coplanar_ = false;
      }
    }
  }

  /// The weak height prior (see UwbRobustParams::height_prior_sigma_m).
  void apply_height_prior(T dt_s) {
    state_.since_height_prior_s += dt_s;
    if (!collinear_ || !(params_.height_prior_sigma_m > T(0)) ||
        state_.since_height_prior_s < params_.height_prior_period_s) {
      return;
    }
    state_.since_height_prior_s = T(0);
    const Vec3<T> up = params_.multilat.up_nav;
    RowN<T, kN> h = RowN<T, kN>::Zero();
    h.template head<3>() = up.transpose();
    const T y = up.dot(centroid_) - up.dot(position());
    joseph_update<T, kN>(state_.x, state_.P, h, y,
                         params_.height_prior_sigma_m * params_.height_prior_sigma_m);
  }

  /// Keeps the position in the plausible height band (degenerate-geometry guard): with coplanar
  /// anchors a state outside the band is mirrored through the anchor plane when the mirror image
  /// lies in the band (it explains the ranges as well); otherwise it is projected onto the band.
  void apply_height_band() {
    const Vec3<T> up = params_.multilat.up_nav;
    const T hgt = up.dot(position());
    T target = hgt;
    if (hgt < params_.multilat.height_min_m) target = params_.multilat.height_min_m;
    if (hgt > params_.multilat.height_max_m) target = params_.multilat.height_max_m;
    if (target == hgt) return;
    if (coplanar_) {
      const Mat3<T> m = Mat3<T>::Identity() - (plane_normal_ * plane_normal_.transpose()) * T(2);
      const Vec3<T> p_m = centroid_ + m * Vec3<T>(position() - centroid_);
      const T hm = up.dot(p_m);
      if (hm >= params_.multilat.height_min_m && hm <= params_.multilat.height_max_m) {
        MatN<T, kN> mm = MatN<T, kN>::Identity();  // the bias states are not mirrored
        mm.template block<3, 3>(0, 0) = m;
        mm.template block<3, 3>(3, 3) = m;
        state_.x.template head<3>() = p_m;
        state_.x.template segment<3>(3) = m * velocity();
        state_.P = mm * state_.P * mm.transpose();
        state_.P = symmetric(state_.P);
        ++state_.reflections;
        return;
      }
    }
    state_.x.template head<3>() += up * (target - hgt);
    const T vu = up.dot(velocity());
    if ((target > hgt && vu < T(0)) || (target < hgt && vu > T(0))) {
      state_.x.template segment<3>(3) -= up * vu;
    }
  }

  Params params_;
  State state_;
  UwbAnchor<T> anchors_[kUwbMaxAnchors];
  int n_anchors_ = 0;
  Vec3<T> centroid_ = Vec3<T>::Zero();
  Vec3<T> plane_normal_ = Vec3<T>(T(0), T(0), T(1));
  bool coplanar_ = false;
  bool collinear_ = false;
};

// ---- The biased-anchor check: a bank of one-anchor bias hypotheses
// ---------------------------------------------------------------------------------------------
//
// One anchor biased for minutes (a wrong antenna delay, a persistent reflection, a moved anchor)
// shifts the whole track by an offset. With four anchors and three position states one round has
// a single redundant range, and its residual looks the same whichever anchor is biased: with n the
// unit parity vector of the 4 x 3 range Jacobian (n^T H = 0), a bias b on anchor i leaves the
// least-squares residual n n_i b, so one round cannot tell the anchors apart. As the tag moves, n
// turns, and only the right hypothesis explains minutes of residuals with one slowly varying
// constant. UwbAnchorCheckEkf tests that as a generalised likelihood ratio over a bank of robust
// filters: H0, the robust filter as configured, and H_i (i = 1..n), the same filter with one bias
// state on anchor i only (UwbBiasStates::kOneAnchor: Gauss-Markov, sigma bias_sigma_m, tau
// bias_tau_s, zero-mean prior). Every filter takes every range; each accumulates the robust
// log-likelihood of its own innovations, l = -(rho(|y| / sqrt(S)) + ln S) / 2, rho the Huber loss
// at huber_k (a gated-out range counts as rho at the gate), with an exponential memory of
// memory_s. The output is the mean of the filters' positions weighted by exp(L_j) and the prior
// odds exp(-hypothesis_penalty) of each H_i against H0; ln S is the Occam factor of the extra state
// while its bias is uncertain. Where the bias is not observable (a static tag, collinear anchors)
// H_i's bias stays near its prior, its S on anchor i is larger, and H0 keeps the weight; a biased
// anchor moves the weight to its hypothesis, which estimates the bias and weights that anchor's
// ranges by how uncertain its bias still is (var S_i = h P h^T + R includes the bias variance).
// Pure, no heap; float and double (ln and exp of the likelihoods). Memory: 1 + n robust filters.

template <typename T>
struct UwbAnchorCheckParams {
  /// Steady-state sigma [m] and correlation time [s] of the one-anchor bias state of H_i: the
  /// faults to catch are 0.3-0.6 m for whole sequences, constant or drifting by 0.6 m in 5 min
  /// (random-walk intensity 2 sigma^2 / tau: 0.39 m in 5 min). Chosen on rcv_uwb sequence 1 and
  /// its injected variants (the sweep is in host-sim/uwb/README.md).
  T bias_sigma_m = T(0.5);
  T bias_tau_s = T(1000);
  /// Memory of the log-likelihood sums [s] (forgetting factor 1 - dt / memory_s per range).
  T memory_s = T(120);
  /// Prior odds of each H_i against H0: exp(-hypothesis_penalty) [nats].
  T hypothesis_penalty = T(3);
};

template <typename T>
class UwbAnchorCheckEkf {
 public:
  using Filter = UwbRobustEkf<T>;
  static constexpr int kMaxHypotheses = 1 + kUwbMaxAnchors;

  UwbAnchorCheckEkf(const UwbRobustParams<T>& base, const UwbAnchorCheckParams<T>& check)
      : check_(check) {
    for (int j = 0; j < kMaxHypotheses; ++j) {
      UwbRobustParams<T> p = base;
      if (j > 0) {
        p.bias_states = UwbBiasStates::kOneAnchor;
        p.bias_anchor = j - 1;
        p.bias_sigma_m = check.bias_sigma_m;
        p.bias_tau_s = check.bias_tau_s;
      }
      filters_[j] = Filter(p);
    }
  }

  bool set_anchors(const UwbAnchor<T>* anchors, int n) {
    if (n < 3 || n > kUwbMaxAnchors) return false;
    for (int j = 0; j <= n; ++j) filters_[j].set_anchors(anchors, n);
    n_hyp_ = 1 + n;
    clear_scores();
    return true;
  }
  void start_at(const Vec3<T>& p_nav_m) {
    for (int j = 0; j < n_hyp_; ++j) filters_[j].start_at(p_nav_m);
    clear_scores();
  }
  void reset() {
    for (int j = 0; j < n_hyp_; ++j) filters_[j].reset();
    clear_scores();
  }

  /// One range into every hypothesis (UwbRobustEkf::step), then the likelihoods and weights.
  /// Returns the diagnostics of the most probable hypothesis.
  ScalarUpdateDiag<T> step(T dt_s, int k, T range_m, T sigma_scale = T(1)) {
    ScalarUpdateDiag<T> d[kMaxHypotheses];
    T ell[kMaxHypotheses];
    bool scored[kMaxHypotheses] = {};
    T worst(0);
    bool any = false;
    for (int j = 0; j < n_hyp_; ++j) {
      d[j] = filters_[j].step(dt_s, k, range_m, sigma_scale);
      if (d[j].status == UpdateStatus::kApplied || d[j].status == UpdateStatus::kRejectedGate) {
        if (!(d[j].innovation_var > T(0)) || !is_finite(d[j].innovation)) continue;
        ell[j] = log_likelihood(d[j], filters_[j].params());
        scored[j] = true;
        if (!any || ell[j] < worst) worst = ell[j];
        any = true;
      }
    }
    if (!any || !is_finite(dt_s) || dt_s < T(0)) return d[best_];
    T decay = T(1) - dt_s / check_.memory_s;
    if (!(decay > T(0))) decay = T(0);
    for (int j = 0; j < n_hyp_; ++j) {
      // A filter that could not score this range (not initialised) scores as the worst one.
      score_[j] = score_[j] * decay + (scored[j] ? ell[j] : worst);
    }
    update_weights();
    return d[best_];
  }

  /// The likelihood-weighted position of the initialised hypotheses.
  Vec3<T> position() const {
    Vec3<T> p = Vec3<T>::Zero();
    T wsum(0);
    for (int j = 0; j < n_hyp_; ++j) {
      if (!filters_[j].initialised()) continue;
      p += filters_[j].position() * weight_[j];
      wsum += weight_[j];
    }
    if (!(wsum > T(0))) return filters_[best_].position();
    return p / wsum;
  }
  bool initialised() const {
    for (int j = 0; j < n_hyp_; ++j) {
      if (filters_[j].initialised()) return true;
    }
    return false;
  }
  /// Hypotheses: 0 = no bias state, i = anchor i - 1 biased.
  int hypotheses() const { return n_hyp_; }
  int best() const { return best_; }
  T weight(int j) const { return weight_[j]; }
  T log_likelihood_sum(int j) const { return score_[j]; }
  const Filter& filter(int j) const { return filters_[j]; }
  const UwbAnchorCheckParams<T>& check_params() const { return check_; }

  /// The robust log-likelihood of one innovation (see the comment above the class).
  static T log_likelihood(const ScalarUpdateDiag<T>& d, const UwbRobustParams<T>& p) {
    using std::abs;
    using std::log;
    const T sd = sqrt_of(d.innovation_var);
    T e = abs(d.innovation) / sd;
    const T e_gate = sqrt_of(p.gate_chi2);
    if (d.status == UpdateStatus::kRejectedGate || e > e_gate) e = e_gate;
    const T kh = p.huber_k;
    const T rho = e <= kh ? e * e : T(2) * kh * e - kh * kh;
    return -T(0.5) * (rho + log(d.innovation_var));
  }

 private:
  void clear_scores() {
    for (int j = 0; j < kMaxHypotheses; ++j) {
      score_[j] = T(0);
      weight_[j] = j == 0 ? T(1) : T(0);
    }
    best_ = 0;
  }

  void update_weights() {
    using std::exp;
    T top(0);
    for (int j = 0; j < n_hyp_; ++j) {
      const T v = score_[j] - (j == 0 ? T(0) : check_.hypothesis_penalty);
      if (j == 0 || v > top) {
        top = v;
        best_ = j;
      }
    }
    T sum(0);
    for (int j = 0; j < n_hyp_; ++j) {
      const T v = score_[j] - (j == 0 ? T(0) : check_.hypothesis_penalty) - top;
      weight_[j] = exp(v);
      sum += weight_[j];
    }
    for (int j = 0; j < n_hyp_; ++j) weight_[j] /= sum;
  }

  UwbAnchorCheckParams<T> check_;
  Filter filters_[kMaxHypotheses];
  T score_[kMaxHypotheses] = {};
  T weight_[kMaxHypotheses] = {};
  int n_hyp_ = 1;
  int best_ = 0;
};

}  // namespace bracelet::kernels
