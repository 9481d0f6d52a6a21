// ArmFusion: one tightly coupled error-state Kalman filter over the whole arm (method `best`). Not
// in the paper (Shi et al. 2023); the paper's filters are imu_uwb.hpp.
//
// Why one filter. The paper runs a Madgwick filter and a position KF per segment with UWB positions
//   as measurements; its position block never corrects orientation (eq. 31 drops dp/dq) and its
//   gain decays to nothing (no position process noise). But on an arm the unit positions are not
//   free: they are the forward kinematics of two orientations and one shoulder position
//   (arm_model.hpp). Estimating exactly those makes every measurement correct what it physically
//   depends on: a range to the forearm tag corrects the forearm and upper-arm orientations
//   (heading included, which keeps heading right indoors when the magnetometer cannot be trusted)
//   and the shoulder.
// The parts: parameters, counters, the start (arm_fusion_params.hpp); the state, what each state
//   is and why (arm_fusion_state.hpp); the measurements, what each is and why
//   (arm_fusion_models.hpp); the scalar update (kalman_update.hpp); rotation.hpp. Measured numbers,
//   tuning history and costs: host-sim/fusion/README.md, "Design notes of arm_fusion.hpp".
// Propagation (100 Hz): q <- q (x) Exp((w - b) o (1 - k) dt) with the mid-point rate of two gyro
//   samples; dth' = dth - C(q) (db + diag(w - b) dk) dt (F = I + four 3x3 blocks, applied to P
//   block-wise on the 6 attitude rows, O(N)); Q: angle random walk (gyro noise plus what the model
//   lacks: the cross-axis errors), scale random walk (tiny), bias random walk, shoulder random walk
//   (sway, slow), range-bias random walk (tiny). P is kept exactly symmetric.
// Update. One scalar update for every measurement (~8 per tick): P h^T over h's non-zeros (3-25
//   of 50), the gate, then rank1_update (kalman_update.hpp: the Joseph form with the optimal gain,
//   O(N nnz + N^2/2), no N x N temporaries, a fault changes nothing). The error is injected into
//   the nominal state after every scalar update (the next is linearised at the corrected state).
// Windows. The tilt, heading and elbow updates (7 of the ~8 scalar updates of a tick, most of its
//   cost) run once per aux_period_ticks = n ticks on the window's means, taken in the nav frame
//   (C(q_k) (f_k - b_a), C(q_k) (m_k - b_m), C(q_k)): the nav-frame attitude error is the same for
//   every sample of a short window (it changes only by the bias and noise terms), so the mean
//   measurement has the per-sample models' Jacobians at the means. Their variances are divided by
//   n: the defaults describe correlated errors per 100 Hz sample, and the window keeps the
//   information per second. The windows end on ticks where the node's ranges do not arrive (the
//   n-th propagation after reset), which spreads the worst tick.
// Fixed point compiles and runs (kernels_check_fusion.cpp, tests/arm_fusion), but the per-tick
//   variances of the bias, shoulder, range-bias and scale random walks round to zero in Q11.20
//   (those states become constants) and the gyro scale states are off (estimate_gyr_scale).
//   Double and float are the evaluated scalars. Smoother: arm_fusion_smoother.hpp (RTS).
// Pure: no heap, no I/O, no exceptions.
#pragma once

#include <cstddef>
#include <new>
#include <type_traits>

#include <Eigen/Core>

#include "bracelet/kernels/arm_fusion_models.hpp"
#include "bracelet/kernels/arm_fusion_params.hpp"
#include "bracelet/kernels/arm_fusion_state.hpp"
#include "bracelet/kernels/arm_model.hpp"
#include "bracelet/kernels/calibration_pose.hpp"
#include "bracelet/kernels/joint_axes.hpp"
#include "bracelet/kernels/kalman_update.hpp"
#include "bracelet/kernels/quaternion.hpp"
#include "bracelet/kernels/rotation.hpp"
#include "bracelet/kernels/scalar.hpp"
#include "bracelet/kernels/uwb_range_model.hpp"

namespace bracelet::kernels {

template <typename T>
class ArmFusion {
 public:
  using Params = ArmFusionParams<T>;
  using State = ArmFusionState<T>;
  using Idx = ArmFusionIdx;

  ArmFusion(const ArmParams<T>& arm, const Params& params) : arm_(arm), params_(params) {}

  const Params& params() const { return params_; }
  const ArmParams<T>& arm() const { return arm_; }
  const State& state() const { return state_; }
  State& state() { return state_; }

  /// The four anchors (index = anchor id - 1). False, nothing changed, for n != 4.
  bool set_anchors(const UwbAnchor<T>* anchors, int n) {
    if (n != Idx::kAnchors) return false;
    for (int i = 0; i < n; ++i) anchors_[i] = anchors[i];
    return true;
  }

  /// Starts from orientations, gyro biases and the nominal shoulder (arm.shoulder_nav_m), with
  /// the initial covariance of Params, the mountings identity (sensor = segment frame).
  /// mag_ref_uT: a clean field sample in the body frame of q_nav_ua (e.g. the still-period mean)
  /// for the disturbance reference; zero = learn from the first magnetometer sample.
  void reset(const Quat<T>& q_nav_ua, const Quat<T>& q_nav_fa, const Vec3<T>& b_ua_rad_s,
             const Vec3<T>& b_fa_rad_s, const Vec3<T>& mag_ref_uT = Vec3<T>::Zero()) {
    ArmFusionStart<T> s;
    s.q_nav_ua = q_nav_ua;
    s.q_nav_fa = q_nav_fa;
    s.b_ua_rad_s = b_ua_rad_s;
    s.b_fa_rad_s = b_fa_rad_s;
    s.mag_ref_uT = mag_ref_uT;
    reset(s);
  }

  /// Starts from the calibration pose (or given poses): orientations, gyro biases, the mountings,
  /// the nominal shoulder (arm.shoulder_nav_m) and the initial covariance of Params. When the
  /// mountings came from the still start's accelerometer (start.from_accelerometer), a bias error
  /// of that accelerometer tilts the mounting and the attitude alike: the initial covariance says
  /// so (dth = C(q) dm, dm = J dba + the pose's own tilt + the heading), and the mounting's tilt
  /// follows the bias state (mount_follows_acc_bias).
  void reset(const ArmFusionStart<T>& start) {
    // Rebuilt in place: `state_ = State{}` made a State temporary (P is 50 x 50: 10 KB in float)
    // on the stack, the deepest frame of the MCU image. State holds no resources (fixed-size Eigen
    // and scalars), so ending its lifetime without a destructor call is well defined.
    static_assert(std::is_trivially_destructible_v<State>, "ArmFusionState must hold no resources");
    ::new (static_cast<void*>(&state_)) State();
    state_.x.q_nav_ua = quat_normalized(start.q_nav_ua);
    state_.x.q_nav_fa = quat_normalized(start.q_nav_fa);
    state_.x.b_ua_rad_s = start.b_ua_rad_s;
    state_.x.b_fa_rad_s = start.b_fa_rad_s;
    state_.x.shoulder_nav_m = arm_.shoulder_nav_m;
    state_.x.mount_ua = quat_normalized(start.mount_ua);
    state_.x.mount_fa = quat_normalized(start.mount_fa);
    state_.range_var_m2 = params_.range_sigma_m * params_.range_sigma_m;
    // A full first window: the samples before the first propagation join it too.
    state_.aux_left = params_.aux_period_ticks > 1 ? params_.aux_period_ticks : 0;
    for (int i = 0; i < Idx::kAnchors * Idx::kTags; ++i) {
      state_.x.range_bias_m(i) = anchors_[i % Idx::kAnchors].range_bias_m;
    }
    FusionVec<T> d = FusionVec<T>::Zero();
    const T a0 = start.pose_given ? params_.att0_given_sigma_rad : params_.att0_sigma_rad;
    const T a2 = a0 * a0;
    const T b2 = params_.bias0_sigma_rad_s * params_.bias0_sigma_rad_s;
    const T s2 = params_.shoulder0_sigma_m * params_.shoulder0_sigma_m;
    const T c2 = params_.estimate_range_bias
                     ? params_.range_bias0_sigma_m * params_.range_bias0_sigma_m
                     : T(0);
    for (int i = 0; i < 6; ++i) d(i) = a2;
    const T ba2 = params_.estimate_acc_bias
                      ? params_.acc_bias0_sigma_m_s2 * params_.acc_bias0_sigma_m_s2
                      : T(0);
    const T bm2 =
        params_.estimate_mag_bias ? params_.mag_bias0_sigma_uT * params_.mag_bias0_sigma_uT : T(0);
    for (int i = Idx::kBiasUa; i < Idx::kAccBiasUa; ++i) d(i) = b2;
    for (int i = Idx::kAccBiasUa; i < Idx::kMagBiasUa; ++i) d(i) = ba2;
    for (int i = Idx::kMagBiasUa; i < Idx::kShoulder; ++i) d(i) = bm2;
    for (int i = Idx::kShoulder; i < Idx::kRangeBias; ++i) d(i) = s2;
    for (int i = Idx::kRangeBias; i < Idx::kGyrScaleUa; ++i) d(i) = c2;
    const T k2 =
        params_.estimate_gyr_scale ? params_.gyr_scale0_sigma * params_.gyr_scale0_sigma : T(0);
    for (int i = Idx::kGyrScaleUa; i < Idx::kGirdle; ++i) d(i) = k2;
    const T g2 = params_.estimate_girdle
                     ? params_.girdle0_sigma_m_per_rad * params_.girdle0_sigma_m_per_rad
                     : T(0);
    for (int i = Idx::kGirdle; i < Idx::kMountUa; ++i) d(i) = g2;
    const T m2 =
        params_.estimate_mount ? params_.mount0_sigma_rad * params_.mount0_sigma_rad : T(0);
    for (int i = Idx::kMountUa; i < kArmFusionN; ++i) d(i) = m2;
    state_.P = d.asDiagonal();
    if (start.from_accelerometer) correlate_start(start, a2, ba2, bm2);
    if (all_finite(start.mag_ref_uT) && norm(start.mag_ref_uT) > T(0))
      set_mag_reference(start.q_nav_ua, start.mag_ref_uT);
    // The elbow's axes: priors from the segments' long axes in the unit frames.
    ElbowAxesParams<T> ep = params_.elbow_axes;
    ep.sample_period_s =
        params_.sample_period_s * T(params_.aux_period_ticks > 1 ? params_.aux_period_ticks : 1);
    state_.elbow_axes = ElbowAxes<T>(ep);
    state_.elbow_axes.reset(fusion_seg_in_unit(state_.x.mount_ua, Vec3<T>(T(0), T(0), T(1))),
                            fusion_seg_in_unit(state_.x.mount_fa, Vec3<T>(T(0), T(0), T(1))),
                            start.elbow_axis_ua, start.pronation_axis_fa);
  }

  /// The current window of the accelerometer / magnetometer / elbow updates ends after n more
  /// propagations (1..aux_period_ticks; reset() starts a full window). The node uses it to end the
  /// windows on ticks without UWB ranges.
  void set_window_end_in(int n) {
    const int p = params_.aux_period_ticks;
    if (p <= 1 || n < 1 || n > p) return;
    state_.aux_left = n;
  }

  /// One propagation over sample_period_s with the raw gyro samples of this tick (mid-point rate
  /// with the previous tick's samples). transition (may be null) receives F's blocks.
  void propagate(const Vec3<T>& gyr_ua_rad_s, const Vec3<T>& gyr_fa_rad_s,
                 ArmFusionTransition<T>* transition = nullptr) {
    if (state_.aux_left == 0) state_.aux_left = params_.aux_period_ticks;
    --state_.aux_left;
    if (!all_finite(gyr_ua_rad_s) || !all_finite(gyr_fa_rad_s) ||
        gyr_ua_rad_s.cwiseAbs().maxCoeff() > params_.gyr_max_rad_s ||
        gyr_fa_rad_s.cwiseAbs().maxCoeff() > params_.gyr_max_rad_s) {
      ++state_.counters.gyr_skipped;
      return;
    }
    const T dt = params_.sample_period_s;
    const Vec3<T> prev_ua = state_.has_prev_gyr ? state_.gyr_prev_ua_rad_s : gyr_ua_rad_s;
    const Vec3<T> prev_fa = state_.has_prev_gyr ? state_.gyr_prev_fa_rad_s : gyr_fa_rad_s;
    // w = (w_meas - b) o (1 - k): bias and scale factor removed (first order in k).
    const Vec3<T> wb_ua = (prev_ua + gyr_ua_rad_s) * T(0.5) - state_.x.b_ua_rad_s;
    const Vec3<T> wb_fa = (prev_fa + gyr_fa_rad_s) * T(0.5) - state_.x.b_fa_rad_s;
    const Vec3<T> w_ua = wb_ua - Vec3<T>(wb_ua.cwiseProduct(state_.x.k_ua));
    const Vec3<T> w_fa = wb_fa - Vec3<T>(wb_fa.cwiseProduct(state_.x.k_fa));
    // F blocks at the mid-interval orientation (first order: the start one): d dth / d db =
    // -C dt, d dth / d dk = -C diag(w_meas - b) dt.
    const Mat3<T> G_ua = quat_to_rotmat(state_.x.q_nav_ua) * (-dt);
    const Mat3<T> G_fa = quat_to_rotmat(state_.x.q_nav_fa) * (-dt);
    const Mat3<T> K_ua = G_ua * wb_ua.asDiagonal();
    const Mat3<T> K_fa = G_fa * wb_fa.asDiagonal();
    state_.x.q_nav_ua = quat_normalized(quat_mul(state_.x.q_nav_ua, quat_exp(Vec3<T>(w_ua * dt))));
    state_.x.q_nav_fa = quat_normalized(quat_mul(state_.x.q_nav_fa, quat_exp(Vec3<T>(w_fa * dt))));
    // Nav-frame rates and angular accelerations for the kinematic acceleration model.
    const Vec3<T> gb_ua = gyr_ua_rad_s - state_.x.b_ua_rad_s;
    const Vec3<T> gb_fa = gyr_fa_rad_s - state_.x.b_fa_rad_s;
    const Vec3<T> wn_ua =
        quat_rotate(state_.x.q_nav_ua, Vec3<T>(gb_ua - Vec3<T>(gb_ua.cwiseProduct(state_.x.k_ua))));
    const Vec3<T> wn_fa =
        quat_rotate(state_.x.q_nav_fa, Vec3<T>(gb_fa - Vec3<T>(gb_fa.cwiseProduct(state_.x.k_fa))));
    if (state_.has_prev_gyr) {
      state_.dw_nav_ua_rad_s2 = (wn_ua - state_.w_nav_ua_rad_s) / dt;
      state_.dw_nav_fa_rad_s2 = (wn_fa - state_.w_nav_fa_rad_s) / dt;
    }
    state_.w_nav_ua_rad_s = wn_ua;
    state_.w_nav_fa_rad_s = wn_fa;
    if (params_.use_elbow_constraint) {
      // The elbow's relative rate in the upper-arm unit's frame: C_ua^T (w_fa - w_ua) (nav).
      const Mat3<T> c_ua = quat_to_rotmat(state_.x.q_nav_ua);
      state_.elbow_w_rel_sum += c_ua.transpose() * Vec3<T>(wn_fa - wn_ua);
      state_.elbow_w_fa2_sum += wn_fa.dot(wn_fa);
      ++state_.elbow_n;
      if (state_.aux_left == params_.aux_period_ticks / 2)
        state_.elbow_m_mid = c_ua.transpose() * quat_to_rotmat(state_.x.q_nav_fa);
    }
    state_.gyr_prev_ua_rad_s = gyr_ua_rad_s;
    state_.gyr_prev_fa_rad_s = gyr_fa_rad_s;
    state_.has_prev_gyr = true;

    // P = F P F^T + Q with F = I + E, E's only blocks in the attitude rows (G on the gyro bias
    // columns, K on the scale columns). A = F P changes the 6 attitude rows only; A F^T then
    // changes the attitude columns, and by symmetry those equal the new attitude rows outside the
    // 6x6 attitude block: only that block needs A F^T, the rest is mirrored. The scale rows of P
    // stay zero when the scale is not estimated (zero prior, zero noise), so K is skipped then.
    FusionMat<T>& P = state_.P;
    const bool scale = params_.estimate_gyr_scale;
    // Only the active columns (active_states(): the held trailing blocks' rows and columns of P
    // are zero and stay zero).
    const int n = active_states();
    Eigen::Matrix<T, 6, kArmFusionN> A;
    for (int c = 0; c < n; ++c) {
      for (int r = 0; r < 3; ++r) {
        T a_ua = P(Idx::kAttUa + r, c), a_fa = P(Idx::kAttFa + r, c);
        for (int j = 0; j < 3; ++j) {
          a_ua += G_ua(r, j) * P(Idx::kBiasUa + j, c);
          a_fa += G_fa(r, j) * P(Idx::kBiasFa + j, c);
        }
        if (scale) {
          for (int j = 0; j < 3; ++j) {
            a_ua += K_ua(r, j) * P(Idx::kGyrScaleUa + j, c);
            a_fa += K_fa(r, j) * P(Idx::kGyrScaleFa + j, c);
          }
        }
        A(r, c) = a_ua;
        A(3 + r, c) = a_fa;
      }
    }
    Eigen::Matrix<T, 6, 6> att = A.template leftCols<6>();
    att.template leftCols<3>() += A.template middleCols<3>(Idx::kBiasUa) * G_ua.transpose();
    att.template rightCols<3>() += A.template middleCols<3>(Idx::kBiasFa) * G_fa.transpose();
    if (scale) {
      att.template leftCols<3>() += A.template middleCols<3>(Idx::kGyrScaleUa) * K_ua.transpose();
      att.template rightCols<3>() += A.template middleCols<3>(Idx::kGyrScaleFa) * K_fa.transpose();
    }
    P.template topLeftCorner<6, 6>() = (att + att.transpose()) * T(0.5);
    for (int c = 6; c < n; ++c) {
      for (int r = 0; r < 6; ++r) {
        P(r, c) = A(r, c);
        P(c, r) = A(r, c);
      }
    }
    const T qa = params_.gyr_noise_rad_s_rt_hz * params_.gyr_noise_rad_s_rt_hz * dt;
    const T qb = params_.gyr_bias_rw_rad_s2_rt_hz * params_.gyr_bias_rw_rad_s2_rt_hz * dt;
    const T qs = params_.shoulder_rw_m_rt_s * params_.shoulder_rw_m_rt_s * dt;
    const T qc = params_.estimate_range_bias
                     ? params_.range_bias_rw_m_rt_s * params_.range_bias_rw_m_rt_s * dt
                     : T(0);
    for (int i = 0; i < 6; ++i) P(i, i) += qa;
    const T qba = params_.estimate_acc_bias
                      ? params_.acc_bias_rw_m_s2_rt_s * params_.acc_bias_rw_m_s2_rt_s * dt
                      : T(0);
    const T qbm = params_.estimate_mag_bias
                      ? params_.mag_bias_rw_uT_rt_s * params_.mag_bias_rw_uT_rt_s * dt
                      : T(0);
    for (int i = Idx::kBiasUa; i < Idx::kAccBiasUa; ++i) P(i, i) += qb;
    for (int i = Idx::kAccBiasUa; i < Idx::kMagBiasUa; ++i) P(i, i) += qba;
    for (int i = Idx::kMagBiasUa; i < Idx::kShoulder; ++i) P(i, i) += qbm;
    for (int i = Idx::kShoulder; i < Idx::kRangeBias; ++i) P(i, i) += qs;
    for (int i = Idx::kRangeBias; i < Idx::kGyrScaleUa; ++i) P(i, i) += qc;
    const T qk = params_.estimate_gyr_scale
                     ? params_.gyr_scale_rw_rt_s * params_.gyr_scale_rw_rt_s * dt
                     : T(0);
    for (int i = Idx::kGyrScaleUa; i < Idx::kGirdle; ++i) P(i, i) += qk;
    const T qg = params_.estimate_girdle
                     ? params_.girdle_rw_m_per_rad_rt_s * params_.girdle_rw_m_per_rad_rt_s * dt
                     : T(0);
    for (int i = Idx::kGirdle; i < Idx::kMountUa; ++i) P(i, i) += qg;
    const T qm =
        params_.estimate_mount ? params_.mount_rw_rad_rt_s * params_.mount_rw_rad_rt_s * dt : T(0);
    for (int i = Idx::kMountUa; i < kArmFusionN; ++i) P(i, i) += qm;
    if (transition != nullptr) {
      transition->F_att_bias_ua = G_ua;
      transition->F_att_bias_fa = G_fa;
      transition->F_att_scale_ua = K_ua;
      transition->F_att_scale_fa = K_fa;
    }
  }

  /// The chain's prediction of a unit's linear acceleration (nav frame), from the latest rates and
  /// angular accelerations, the shoulder taken as fixed (the levers through the mounting when it is
  /// estimated).
  Vec3<T> predicted_linear_acc(Segment seg) const {
    const State& s = state_;
    // The levers in the unit frames, through the mountings.
    const FusionLevers<T> lev = fusion_unit_levers(arm_, s.x);
    const Vec3<T> r_ua = quat_rotate(s.x.q_nav_ua, lev.ua_m);
    auto point_acc = [](const Vec3<T>& w, const Vec3<T>& dw, const Vec3<T>& r) {
      return Vec3<T>(dw.cross(r) + w.cross(Vec3<T>(w.cross(r))));
    };
    if (seg == Segment::kUpperArm) return point_acc(s.w_nav_ua_rad_s, s.dw_nav_ua_rad_s2, r_ua);
    const Vec3<T> r_e = quat_rotate(s.x.q_nav_ua, lev.elbow_m);
    const Vec3<T> r_fa = quat_rotate(s.x.q_nav_fa, lev.fa_m);
    return Vec3<T>(point_acc(s.w_nav_ua_rad_s, s.dw_nav_ua_rad_s2, r_e) +
                   point_acc(s.w_nav_fa_rad_s, s.dw_nav_fa_rad_s2, r_fa));
  }

  /// Accelerometer tilt of one segment (specific force, sensor = segment frame). Returns the
  /// number of components applied (0-2).
  /// With aux_period_ticks > 1 the sample joins the window and the update runs on the window's
  /// last tick (0 returned before).
  int update_accelerometer(Segment seg, const Vec3<T>& acc_m_s2) {
    using std::abs;
    ArmFusionWindow<T>& win = state_.window[static_cast<int>(seg)];
    if (!all_finite(acc_m_s2) || !(norm(acc_m_s2) > T(0))) {
      ++state_.counters.acc_rejected;
    } else {
      const Vec3<T> a_lin =
          params_.acc_compensate_kinematics ? predicted_linear_acc(seg) : Vec3<T>(Vec3<T>::Zero());
      const Mat3<T> C = quat_to_rotmat(state_.x.q(seg));
      const Vec3<T> w = C * Vec3<T>(acc_m_s2 - state_.x.ba(seg));
      const Vec3<T> v = w - a_lin;
      const T dev = abs(norm(v) - params_.gravity_m_s2);
      if (dev > params_.acc_reject_m_s2) {
        ++state_.counters.acc_rejected;
      } else {
        const T e = dev / params_.acc_dev_scale_m_s2;
        win.acc_w_sum += w;
        win.acc_v_sum += v;
        win.acc_c_sum += C;
        win.acc_e2_sum += e * e;
        ++win.acc_n;
      }
    }
    if (!window_ends() || win.acc_n == 0) return 0;
    // The window's means (one sample: the sample itself, exactly).
    const int n = win.acc_n;
    const T inv_n = T(1) / T(n);
    const Vec3<T> w = n == 1 ? win.acc_w_sum : Vec3<T>(win.acc_w_sum * inv_n);
    const Vec3<T> v = n == 1 ? win.acc_v_sum : Vec3<T>(win.acc_v_sum * inv_n);
    const Mat3<T> C = n == 1 ? win.acc_c_sum : Mat3<T>(win.acc_c_sum * inv_n);
    const T e2 = n == 1 ? win.acc_e2_sum : win.acc_e2_sum * inv_n;
    win.acc_w_sum.setZero();
    win.acc_v_sum.setZero();
    win.acc_c_sum.setZero();
    win.acc_e2_sum = T(0);
    win.acc_n = 0;
    T r = params_.acc_sigma * params_.acc_sigma * (T(1) + e2);
    if (n > 1) r = r * inv_n;
    int applied = 0, gated = 0;
    for (int c = 0; c < 2; ++c) {
      const FusionScalarModel<T> m = fusion_tilt_model_nav(seg, w, v, C, c, r);
      if (!m.valid) continue;
      ScalarUpdateDiag<T> d;
      if (apply(m, T(0) - m.predicted, params_.acc_gate_chi2, T(100), params_.acc_huber_k, &d)) {
        ++applied;
      } else {
        ++state_.counters.acc_rejected;
        if (d.status == UpdateStatus::kRejectedGate) ++gated;
      }
    }
    if (applied > 0) ++state_.counters.acc_applied;
    if (applied > 0 || gated > 0) supervise_attitude(seg, gated > 0);
    return applied;
  }

  /// Magnetometer heading of one segment. True when applied; false when the field is disturbed
  /// (norm or dip off the reference), gated, or unusable.
  /// With aux_period_ticks > 1 the sample joins the window and the update runs on the window's
  /// last tick on the mean field, unless a sample of the window was disturbed (counted once).
  bool update_magnetometer(Segment seg, const Vec3<T>& mag_uT) {
    using std::abs;
    if (!params_.use_magnetometer) return false;
    ArmFusionWindow<T>& win = state_.window[static_cast<int>(seg)];
    if (all_finite(mag_uT)) {
      const Vec3<T> mc = mag_uT - state_.x.bm(seg);  // hard iron removed
      const T n = norm(mc);
      if (n > T(0)) {
        if (!(state_.mag_ref_norm_uT > T(0))) set_mag_reference(state_.x.q(seg), mc);
        // One rotation of the field serves the dip check and the window's sum.
        const Mat3<T> C = quat_to_rotmat(state_.x.q(seg));
        const Vec3<T> h = C * mc;
        const T sin_dip = -h(2) / n;
        if (abs(n / state_.mag_ref_norm_uT - T(1)) > params_.mag_norm_tol ||
            abs(sin_dip - state_.mag_ref_sin_dip) > params_.mag_dip_tol) {
          win.mag_disturbed = true;
        }
        win.mag_h_sum += h;
        win.mag_c_sum += C;
        ++win.mag_n;
      }
    }
    if (!window_ends() || win.mag_n == 0) return false;
    const int nw = win.mag_n;
    const bool disturbed = win.mag_disturbed;
    const T inv_n = T(1) / T(nw);
    const Vec3<T> h = nw == 1 ? win.mag_h_sum : Vec3<T>(win.mag_h_sum * inv_n);
    const Mat3<T> C = nw == 1 ? win.mag_c_sum : Mat3<T>(win.mag_c_sum * inv_n);
    win.mag_h_sum.setZero();
    win.mag_c_sum.setZero();
    win.mag_n = 0;
    win.mag_disturbed = false;
    if (disturbed) {
      ++state_.counters.mag_disturbed;
      return false;
    }
    T var = params_.mag_sigma_rad * params_.mag_sigma_rad;
    if (nw > 1) var = var * inv_n;
    const FusionScalarModel<T> m = fusion_heading_model_nav(seg, h, C, var);
    if (!m.valid) return false;
    T& lp = seg == Segment::kUpperArm ? state_.mag_innov_lp_ua_rad : state_.mag_innov_lp_fa_rad;
    const T dt_w = params_.aux_period_ticks > 1
                       ? params_.sample_period_s * T(params_.aux_period_ticks)
                       : params_.sample_period_s;
    const T alpha = dt_w / (params_.mag_innov_tau_s + dt_w);
    lp += (T(0) - m.predicted - lp) * alpha;
    if (abs(lp) > params_.mag_innov_tol_rad) {
      ++state_.counters.mag_disturbed;
      return false;
    }
    if (!apply(m, T(0) - m.predicted, params_.mag_gate_chi2, T(100), params_.mag_huber_k,
               nullptr)) {
      ++state_.counters.mag_gated;
      return false;
    }
    ++state_.counters.mag_applied;
    return true;
  }

  /// The elbow's two-axis constraint (pseudo-measurement h = 0), once per window: the window's
  /// relative orientation joins the axes' data (joint_axes.hpp); the constraint is applied while
  /// the flexion axis is known and the two-axis fit holds, with its variance grown by the axes'
  /// share, and gated (a window whose data contradict it is not applied).
  bool update_elbow() {
    if (!params_.use_elbow_constraint || !window_ends()) return false;
    const Mat3<T> m_rel =
        quat_to_rotmat(state_.x.q_nav_ua).transpose() * quat_to_rotmat(state_.x.q_nav_fa);
    ElbowAxes<T>& axes = state_.elbow_axes;
    T rate_ratio = T(0);
    if (state_.elbow_n > 0) {
      const T inv = T(1) / T(state_.elbow_n);
      // One tick (aux_period 1): M of this tick; else the window's middle one.
      rate_ratio = axes.add(params_.aux_period_ticks > 1 ? state_.elbow_m_mid : m_rel,
                            Vec3<T>(state_.elbow_w_rel_sum * inv), state_.elbow_w_fa2_sum * inv);
    }
    state_.elbow_w_rel_sum.setZero();
    state_.elbow_w_fa2_sum = T(0);
    state_.elbow_n = 0;
    state_.elbow_active = false;
    if (!axes.status().known || !axes.status().fits) {
      ++state_.counters.elbow_suspended;
      return false;
    }
    // The window's own rates against the axes (the newest data, before the fit sees them).
    if (rate_ratio * rate_ratio > params_.elbow_gate_chi2) {
      ++state_.counters.elbow_gated;
      return false;
    }
    T var = params_.elbow_sigma_rad * params_.elbow_sigma_rad;
    if (params_.aux_period_ticks > 1) var = var / T(params_.aux_period_ticks);
    var += axes.axes_variance(m_rel);
    const FusionScalarModel<T> m = fusion_elbow_model(
        state_.x, axes.flexion_axis_ua(), axes.pronation_axis_fa(), axes.constant(), var);
    if (!m.valid) return false;
    // A consider update: the constraint corrects the two attitudes only. Its own model error (a
    // real elbow's departure from two fixed axes, the axes' error) must not become gyro bias or
    // scale, which would outlast it.
    if (!apply(m, T(0) - m.predicted, params_.elbow_gate_chi2, T(1000), T(1000), nullptr,
               Idx::kBiasUa)) {
      ++state_.counters.elbow_gated;
      return false;
    }
    ++state_.counters.elbow_applied;
    state_.elbow_active = true;
    return true;
  }

  /// One UWB range of `tag` to anchor `anchor_index` (0..3) taken age_s before this tick
  /// (0 <= age_s, less than a tick). diag (may be null) receives y, S, test ratio, weight, status.
  bool update_range(Segment tag, int anchor_index, T range_m, T age_s,
                    ScalarUpdateDiag<T>* diag = nullptr) {
    ScalarUpdateDiag<T> d;
    bool ok = false;
    if (anchor_index >= 0 && anchor_index < Idx::kAnchors && is_finite(range_m)) {
      const T sigma =
          params_.adapt_range_noise ? sqrt_of(state_.range_var_m2) : params_.range_sigma_m;
      const FusionScalarModel<T> m = fusion_range_model(
          arm_, state_.x, tag, anchor_index, anchors_[anchor_index], state_.gyr_prev_ua_rad_s,
          state_.gyr_prev_fa_rad_s, age_s, sigma, params_.min_distance_m, params_.estimate_girdle,
          params_.estimate_mount, &state_.mounting);
      if (m.valid) {
        ok = apply(m, range_m - m.predicted, params_.range_gate_chi2,
                   params_.range_max_innovation_m, params_.range_huber_k, &d);
        if (ok) {
          ++state_.counters.ranges_applied;
          if (params_.adapt_range_noise) {
            // y^2 - h P h^T estimates R (the prior's h P h^T = S - R of the gate).
            const T hph = d.innovation_var - m.variance;
            const T sample = d.innovation * d.innovation - hph;
            T v = state_.range_var_m2 + (sample - state_.range_var_m2) / params_.range_noise_memory;
            const T lo = params_.range_sigma_min_m * params_.range_sigma_min_m;
            const T hi = params_.range_sigma_max_m * params_.range_sigma_max_m;
            state_.range_var_m2 = v < lo ? lo : (v > hi ? hi : v);
          }
        } else {
          ++state_.counters.ranges_rejected;
        }
      } else {
        d.status = UpdateStatus::kInvalidModel;
        d.rejected = true;
        ++state_.counters.ranges_invalid;
      }
    } else {
      d.status = UpdateStatus::kInvalidModel;
      d.rejected = true;
      ++state_.counters.ranges_invalid;
    }
    if (diag != nullptr) *diag = d;
    return ok;
  }

  /// Joints, units and tags of the current estimate.
  /// Held, the girdle and mounting terms are skipped (no elevation to compute on every tick).
  ArmPose<T> pose() const { return fusion_pose(arm_, state_.x, params_.estimate_girdle); }

 private:
  /// The supervisor (Params::reset_after_gated_windows): a window of a segment's tilt or heading
  /// update that was computed but gated counts; reset_after_gated_windows of them in a row take
  /// the attitude to be lost and re-open its covariance. The attitude block's rows and columns are
  /// cleared and its diagonal set to at least reset_att_sigma_rad^2: P stays symmetric positive
  /// semi-definite (a principal block of P beside a positive diagonal).
  void supervise_attitude(Segment seg, bool gated) {
    std::uint16_t& n = state_.aiding_gated_in_a_row[static_cast<int>(seg)];
    if (!gated) {
      n = 0;
      return;
    }
    if (n < 0xFFFF) ++n;
    if (!(params_.reset_after_gated_windows > T(0)) || T(n) < params_.reset_after_gated_windows)
      return;
    n = 0;
    const int a0 = seg == Segment::kUpperArm ? Idx::kAttUa : Idx::kAttFa;
    const T v = params_.reset_att_sigma_rad * params_.reset_att_sigma_rad;
    FusionMat<T>& P = state_.P;
    for (int i = a0; i < a0 + 3; ++i) {
      const T keep = P(i, i) > v ? P(i, i) : v;
      P.row(i).setZero();
      P.col(i).setZero();
      P(i, i) = keep;
    }
    ++state_.counters.attitude_resets;
  }

  /// The leading states the propagation and the updates touch: all, or without the trailing
  /// blocks that are held (mounting; then girdle): their rows and columns of P are zero then.
  /// With the mounting estimated and the girdle held, the girdle block is inside and stays zero
  /// (zero prior, zero noise, zero H, its dx masked).
  int active_states() const {
    if (params_.estimate_mount) return kArmFusionN;
    return params_.estimate_girdle ? Idx::kMountUa : Idx::kGirdle;
  }

  /// True on the last tick of a window of the accelerometer / magnetometer / elbow updates.
  bool window_ends() const { return params_.aux_period_ticks <= 1 || state_.aux_left == 0; }

  /// The initial covariance of a start from the still start's means (segment = navigation frame
  /// in the hanging pose, so q = q_m there). Per unit, the bias errors dba, dbm of those sensors
  /// turn the orientation and the mounting alike, J_a dba + J_m dbm (mount_bias_jacobians), and so
  /// does the field's own heading error (att0_sigma_rad about the unit's up u): the attitude dth =
  /// C(q) (J_a dba + J_m dbm + u dpsi), its cross-covariances with the biases C J P_b. With the
  /// mounting states their block and cross terms too, plus the pose's own tilt
  /// (calibration_pose_tilt_sigma_rad: the hanging arm a little off the vertical, which the
  /// accelerometer cannot tell from the mounting). Without them the mounting follows the biases
  /// (mount_follows_acc_bias).
  void correlate_start(const ArmFusionStart<T>& start, T a2, T ba2, T bm2) {
    FusionMat<T>& P = state_.P;
    for (int seg = 0; seg < 2; ++seg) {
      const Vec3<T>& f = seg == 0 ? start.acc_rest_ua_m_s2 : start.acc_rest_fa_m_s2;
      const Vec3<T>& mf = seg == 0 ? start.mag_rest_ua_uT : start.mag_rest_fa_uT;
      const Quat<T>& q = seg == 0 ? state_.x.q_nav_ua : state_.x.q_nav_fa;
      Vec3<T> u;
      if (!normalize_into(f, u)) continue;
      Mat3<T> Ja, Jm;
      mount_bias_jacobians(f, mf, start.mag_rest_valid, Ja, Jm);
      const Mat3<T> C = quat_to_rotmat(q);
      const Mat3<T> uu = u * u.transpose();
      // The mounting's error, unit frame, shared with the attitude: the biases' share and the
      // heading's own (the field's direction, att0).
      const Mat3<T> Pq = Ja * Ja.transpose() * ba2 + Jm * Jm.transpose() * bm2 + uu * a2;
      const int ia = seg == 0 ? Idx::kAttUa : Idx::kAttFa;
      const int ib = seg == 0 ? Idx::kAccBiasUa : Idx::kAccBiasFa;
      const int ig = seg == 0 ? Idx::kMagBiasUa : Idx::kMagBiasFa;
      const int im = seg == 0 ? Idx::kMountUa : Idx::kMountFa;
      const Mat3<T> P_th = C * Pq * C.transpose();
      const Mat3<T> P_th_ba = C * Ja * ba2, P_th_bm = C * Jm * bm2;
      P.template block<3, 3>(ia, ia) = (P_th + P_th.transpose()) * T(0.5);
      P.template block<3, 3>(ia, ib) = P_th_ba;
      P.template block<3, 3>(ib, ia) = P_th_ba.transpose();
      P.template block<3, 3>(ia, ig) = P_th_bm;
      P.template block<3, 3>(ig, ia) = P_th_bm.transpose();
      if (params_.estimate_mount) {
        const T t2 =
            params_.calibration_pose_tilt_sigma_rad * params_.calibration_pose_tilt_sigma_rad;
        const Mat3<T> P_m = Pq + (Mat3<T>::Identity() - uu) * t2;
        P.template block<3, 3>(im, im) = P_m;
        P.template block<3, 3>(im, ib) = Ja * ba2;
        P.template block<3, 3>(ib, im) = (Ja * ba2).transpose();
        P.template block<3, 3>(im, ig) = Jm * bm2;
        P.template block<3, 3>(ig, im) = (Jm * bm2).transpose();
        P.template block<3, 3>(ia, im) = C * Pq;
        P.template block<3, 3>(im, ia) = (C * Pq).transpose();
      } else if (params_.mount_follows_acc_bias) {
        FusionMounting<T>& m = state_.mounting;
        m.follows_acc_bias = true;
        const bool ua = seg == 0;
        (ua ? m.cal_ua : m.cal_fa) = ua ? state_.x.mount_ua : state_.x.mount_fa;
        (ua ? m.ba_cal_ua : m.ba_cal_fa) = ua ? state_.x.ba_ua_m_s2 : state_.x.ba_fa_m_s2;
        (ua ? m.bm_cal_ua : m.bm_cal_fa) = ua ? state_.x.bm_ua_uT : state_.x.bm_fa_uT;
        (ua ? m.j_ua : m.j_fa) = params_.estimate_acc_bias ? Ja : Mat3<T>(Mat3<T>::Zero());
        (ua ? m.jm_ua : m.jm_fa) = params_.estimate_mag_bias ? Jm : Mat3<T>(Mat3<T>::Zero());
      }
    }
  }

  void set_mag_reference(const Quat<T>& q, const Vec3<T>& mag_uT) {
    const T n = norm(mag_uT);
    if (!(n > T(0))) return;
    state_.mag_ref_norm_uT = n;
    state_.mag_ref_sin_dip = -quat_rotate(q, mag_uT)(2) / n;
  }

  /// Gate (kalman_update.hpp's gate_and_weight), update (rank1_update), inject. P h^T and
  /// h P h^T are formed once, over h's non-zeros (3 to 25 of the 50; the girdle and mounting
  /// columns only when estimated).
  /// update_states < N: a consider update (consider_update), the states from there on not
  /// corrected.
  bool apply(const FusionScalarModel<T>& m, T y, T gate_chi2, T max_abs, T huber_k,
             ScalarUpdateDiag<T>* diag, int update_states = kArmFusionN) {
    const FusionMat<T>& P = state_.P;
    FusionVec<T> ph = FusionVec<T>::Zero();
    // The girdle and mounting states are the last blocks: held, they are left out of the update
    // entirely (active_states()).
    const int n_active = active_states();
    int nz[kArmFusionN];
    int nnz = 0;
    for (int j = 0; j < n_active; ++j) {
      if (m.H(j) != T(0)) nz[nnz++] = j;
    }
    for (int n = 0; n < nnz; ++n) {  // ph += P.col(j) h_j, unrolled by four (as the update)
      const T hj = m.H(nz[n]);
      const T* const col = P.data() + static_cast<std::ptrdiff_t>(nz[n]) * kArmFusionN;
      T* const o = ph.data();
      int i = 0;
      for (; i + 4 <= n_active; i += 4) {
        o[i] += col[i] * hj;
        o[i + 1] += col[i + 1] * hj;
        o[i + 2] += col[i + 2] * hj;
        o[i + 3] += col[i + 3] * hj;
      }
      for (; i < n_active; ++i) o[i] += col[i] * hj;
    }
    T hph = T(0);
    for (int n = 0; n < nnz; ++n) hph += m.H(nz[n]) * ph(nz[n]);
    const T s = hph + m.variance;
    ScalarUpdateDiag<T> d;
    if (!all_finite(m.H) || !is_finite(m.variance) || !(m.variance > T(0))) {
      ++state_.counters.numerical_faults;
      d.status = UpdateStatus::kNumericalFault;
      d.rejected = true;
      if (diag != nullptr) *diag = d;
      return false;
    }
    gate_and_weight(y, s, gate_chi2, huber_k, max_abs, d);
    if (d.rejected) {
      if (diag != nullptr) *diag = d;
      return false;
    }
    FusionVec<T> dx = FusionVec<T>::Zero();
    const T r_eff = m.variance / d.weight;
    d.status = update_states < n_active
                   ? consider_update<T, kArmFusionN>(dx, state_.P, ph, hph + r_eff, y,
                                                     update_states, n_active)
                   : rank1_update<T, kArmFusionN>(dx, state_.P, ph, hph + r_eff, y, n_active);
    if (d.status != UpdateStatus::kApplied) {
      ++state_.counters.numerical_faults;
      d.rejected = true;
      if (diag != nullptr) *diag = d;
      return false;
    }
    if (!params_.estimate_range_bias) {
      dx.template segment<Idx::kAnchors * Idx::kTags>(Idx::kRangeBias).setZero();
    }
    if (!params_.estimate_gyr_scale) dx.template segment<6>(Idx::kGyrScaleUa).setZero();
    if (!params_.estimate_girdle) dx.template segment<3>(Idx::kGirdle).setZero();
    if (!params_.estimate_mount) dx.template segment<6>(Idx::kMountUa).setZero();
    if (!params_.estimate_acc_bias) dx.template segment<6>(Idx::kAccBiasUa).setZero();
    if (!params_.estimate_mag_bias) dx.template segment<6>(Idx::kMagBiasUa).setZero();
    state_.x = fusion_boxplus(state_.x, dx);  // injection; the reset Jacobian I - [dth/2]x ~ I
    fusion_sync_mounts(state_.x, state_.mounting);
    if (diag != nullptr) *diag = d;
    return true;
  }

  ArmParams<T> arm_;
  Params params_;
  State state_;
  UwbAnchor<T> anchors_[ArmFusionIdx::kAnchors];
};

}  // namespace bracelet::kernels
