// ArmNode<T>'s template definitions (arm_node.hpp). Included by arm_node.cpp, which instantiates
// double and float, and by any target that needs another scalar (the Cortex-M3 image instantiates
// fx::fixed_t in firmware/mcu/arm_node_fixed.cpp).
#pragma once

#include "bracelet/app/arm_node.hpp"
#include "bracelet/kernels/rotation.hpp"

namespace bracelet::app {

namespace arm_node_detail {

namespace k = kernels;

template <typename T>
ImuUnitParams unit_params(const ArmNodeParams<T>& p, const UnitHardware& hw, bool second = false) {
  ImuUnitParams u = p.imu;
  u.int_line = hw.imu_int_line;
  if (second) u.data_ready_timeout_us = p.unit_sync_window_us;
  return u;
}

template <typename T>
k::MadgwickParams<T> madgwick_for(const ArmNodeParams<T>& p) {
  k::MadgwickParams<T> m = p.madgwick;
  m.sample_period_s = p.sample_period_s;
  m.integration = p.method == ArmMethod::kImuEuler ? k::Integration::kEuler : k::Integration::kRk4;
  return m;
}

template <typename T>
k::ArmImuOnlyParams<T> imu_only_params(const ArmNodeParams<T>& p, const k::Vec3<T>& b_ua,
                                       const k::Vec3<T>& b_fa) {
  k::ArmImuOnlyParams<T> q;
  q.madgwick = madgwick_for(p);
  q.filter = p.orient_filter;
  q.eskf = p.orient_best;
  q.gyr_bias_ua_rad_s = b_ua;
  q.gyr_bias_fa_rad_s = b_fa;
  return q;
}

template <typename T>
k::ImuUwbParams<T> imu_uwb_params(const ArmNodeParams<T>& p, const k::Vec3<T>& b_ua,
                                  const k::Vec3<T>& b_fa) {
  k::ImuUwbParams<T> q = p.imu_uwb;
  q.madgwick = madgwick_for(p);
  q.gyr_bias_ua_rad_s = b_ua;
  q.gyr_bias_fa_rad_s = b_fa;
  q.fixes = p.method == ArmMethod::kImuUwb          ? k::ImuUwbFixes::as_run()
            : p.method == ArmMethod::kImuUwbLiteral ? k::ImuUwbFixes::paper()
                                                    : k::ImuUwbFixes::corrected();
  return q;
}

/// The paper's IMU/UWB filter in one of its three readings.
inline bool is_imu_uwb(ArmMethod m) {
  return m == ArmMethod::kImuUwb || m == ArmMethod::kImuUwbLiteral ||
         m == ArmMethod::kImuUwbCorrected;
}

/// The methods that take the UWB EKF's fixes (uwb and the imu_uwb methods).
inline bool uses_uwb_ekf(ArmMethod m) {
  return m == ArmMethod::kUwb || is_imu_uwb(m);
}

template <typename T>
k::ArmFusionParams<T> best_params(const ArmNodeParams<T>& p) {
  k::ArmFusionParams<T> q = p.best;
  q.sample_period_s = p.sample_period_s;
  return q;
}

template <typename T>
k::Vec3<T> to_vec(const float (&v)[3]) {
  return k::Vec3<T>(T(v[0]), T(v[1]), T(v[2]));
}

template <typename T>
void put(float (&out)[3], const k::Vec3<T>& v) {
  for (int i = 0; i < 3; ++i) out[i] = static_cast<float>(v(i));
}

template <typename T>
void put_q(float (&out)[4], const k::Quat<T>& q) {
  for (int i = 0; i < 4; ++i) out[i] = static_cast<float>(q(i));
}

/// The diagonal of J P J^T over the first nj columns of J (3 x NJ), J's column c the state
/// idx[c]: a unit's position variances through the chain.
template <typename T, int NJ, typename Cov>
k::Vec3<T> chain_variance(const Cov& P, const Eigen::Matrix<T, 3, NJ>& j, const int (&idx)[NJ],
                          int nj) {
  k::Vec3<T> var;
  for (int r = 0; r < 3; ++r) {
    T acc = T(0);
    for (int a = 0; a < nj; ++a) {
      T row = T(0);
      for (int c = 0; c < nj; ++c) row += P(idx[a], idx[c]) * j(r, c);
      acc += j(r, a) * row;
    }
    var(r) = acc;
  }
  return var;
}

}  // namespace arm_node_detail

template <typename T>
ArmNode<T>::ArmNode(const UnitHardware* units, int n_units, hal::Gpio& gpio, hal::Clock& clock,
                    hal::Link* link, const ArmNodeParams<T>& params)
    : hw_{units[0], n_units > 1 ? units[1] : units[0]},
      n_units_(n_units > 1 ? 2 : 1),
      gpio_(gpio),
      clock_(clock),
      link_(link),
      params_(params),
      imu0_(*hw_[0].imu, gpio, clock, arm_node_detail::unit_params(params, hw_[0])),
      imu1_(*hw_[1].imu, gpio, clock, arm_node_detail::unit_params(params, hw_[1], true)),
      imu_{&imu0_, &imu1_},
      rest_{kernels::RestDetector<T>(params.rest), kernels::RestDetector<T>(params.rest)},
      ekf_{kernels::UwbPaperEkf<T>(params.uwb), kernels::UwbPaperEkf<T>(params.uwb)},
      imu_only_(params.arm,
                arm_node_detail::imu_only_params(params, V3(V3::Zero()), V3(V3::Zero()))),
      imu_uwb_(params.arm, arm_node_detail::imu_uwb_params(params, V3(V3::Zero()), V3(V3::Zero()))),
      best_(params.arm, arm_node_detail::best_params(params)) {
  if (n_units_ == 1) hw_[1] = UnitHardware{};  // the forearm has no hardware
  // The sample period in whole microseconds, once (not per tick: double arithmetic is software on
  // the Cortex-M4F).
  period_us_ = static_cast<std::uint64_t>(static_cast<double>(params_.sample_period_s) * 1e6 + 0.5);
  kernels::UwbAnchor<T> anchors[kNodeAnchors];
  for (int a = 0; a < kNodeAnchors; ++a) anchors[a].p_nav_m = params_.anchors_nav_m[a];
  for (auto& e : ekf_) e.set_anchors(anchors, kNodeAnchors);
  best_.set_anchors(anchors, kNodeAnchors);
  q_align_[0] = q_align_[1] = kernels::quat_identity<T>();
  mount_[0] = mount_[1] = kernels::quat_identity<T>();
}

template <typename T>
bool ArmNode<T>::init(int& failed_unit, bool& failed_radio) {
  counters_ = ArmNodeCounters{};
  tick_ = 0;
  have_prev_tick_ = false;
  aligned_ = false;
  ekf_started_ = false;
  for (int u = 0; u < 2; ++u) {
    rest_[u].reset();
    mount_[u] = kernels::quat_identity<T>();
    round_running_[u] = false;
    ekf_has_fix_[u] = false;
  }
  for (int u = 0; u < n_units_; ++u) {
    failed_unit = u;
    failed_radio = false;
    if (imu_[u]->init() != drivers::mpu9250::Status::kOk) return false;
    if (hw_[u].radio != nullptr) {
      failed_radio = true;
      if (hw_[u].radio->init() != dw1000::Error::kOk) return false;
    }
  }
  failed_unit = -1;
  failed_radio = false;
  return true;
}

template <typename T>
typename ArmNode<T>::V3 ArmNode<T>::tag_from_orientation(int u, const Quat& q) const {
  const kernels::UnitMount<T>& m = u == 0 ? params_.arm.upper_arm : params_.arm.forearm;
  return kernels::quat_rotate(q, m.tag_offset_m);
}

template <typename T>
kernels::ArmParams<T> ArmNode<T>::arm_mounted() const {
  kernels::ArmParams<T> a = params_.arm;
  // While aligning the hanging pose defines the segments: the units' orientations are the
  // mountings (when they are calibrated).
  const bool calibrating = !aligned_ && params_.mount_calibration;
  a.upper_arm.q_seg_unit = calibrating ? q_align_[0] : mount_[0];
  a.forearm.q_seg_unit = calibrating ? q_align_[1] : mount_[1];
  return a;
}

template <typename T>
void ArmNode<T>::finish_round(int u, std::uint16_t& unit_flags) {
  dw1000::TwrTag& tag = *hw_[u].tag;
  round_running_[u] = false;
  if (!tag.take_round(round_[u])) return;
  ++counters_.rounds_done[u];
  unit_flags |= kUnitUwbRound;
  T ranges[kernels::kUwbMaxAnchors] = {};
  bool have[kernels::kUwbMaxAnchors] = {};
  for (int a = 0; a < kNodeAnchors; ++a) {
    const dw1000::AnchorRange& r = round_[u].anchors[a];
    if (r.valid && static_cast<std::size_t>(a) < round_[u].n_anchors) {
      have[a] = true;
      ranges[a] = T(r.range_m);
      ++counters_.ranges_ok[u];
    } else {
      ++counters_.range_gaps[u];
      unit_flags |= kUnitUwbGap;
    }
  }
  // The UWB EKF runs for the methods that use its fixes; best fuses the round's ranges itself
  // (filter_step), imu_euler / imu_rk4 use none: no fix and no rejection is flagged for them here.
  if (!arm_node_detail::uses_uwb_ekf(params_.method)) return;
  if (ekf_started_ && ekf_[u].update_round(ranges, have, nullptr) > 0) {
    fix_[u] = ekf_[u].state().p_nav_m;
    ekf_has_fix_[u] = true;
    ++counters_.uwb_fixes[u];
    unit_flags |= kUnitUwbFix;
  } else {
    unit_flags |= kUnitUwbRejected;
  }
}

template <typename T>
void ArmNode<T>::service_radio(int u, std::uint32_t tick_in_period, std::uint64_t t_tick_us,
                               std::uint16_t& unit_flags) {
  if (hw_[u].tag == nullptr) return;
  dw1000::TwrTag& tag = *hw_[u].tag;
  if (round_running_[u]) {  // a round over its slot: one step per tick until it ends
    tag.step();
    if (tag.round_ready()) finish_round(u, unit_flags);
  }
  if (tick_in_period != params_.uwb_phase_ticks[u]) return;
  if (round_running_[u]) {
    ++counters_.rounds_skipped[u];
    record_.flags |= kNodeRoundSkipped;
    return;
  }
  if (!tag.start_round()) {
    ++counters_.rounds_skipped[u];
    record_.flags |= kNodeRoundSkipped;
    return;
  }
  ++counters_.rounds_started[u];
  round_running_[u] = true;
  const std::uint64_t deadline = t_tick_us + params_.round_budget_us;
  // A stuck IRQ line (high whatever the tag does) must not spin here forever: 16 events make a
  // round of four exchanges; 8 times that is a fault.
  for (int guard = 0; guard < 128 && tag.busy(); ++guard) {
    const std::uint64_t now = clock_.now_us();
    if (now >= deadline) break;
    const std::uint64_t left = deadline - now;
    const auto wait =
        static_cast<std::uint32_t>(left < params_.radio_wait_us ? left : params_.radio_wait_us);
    std::uint64_t t_edge = 0;
    const hal::Status st = gpio_.wait_edge(hw_[u].radio_irq_line, hal::Edge::kRising, wait, t_edge);
    if (st == hal::Status::kEndOfTrace || st == hal::Status::kDiverged) return;
    if (st != hal::Status::kOk && st != hal::Status::kTimeout) ++counters_.radio_faults[u];
    tag.step();  // also on a timeout: the tag's watchdog ends a dead exchange
  }
  if (tag.round_ready()) {
    finish_round(u, unit_flags);
  } else {
    ++counters_.rounds_over_budget[u];
    record_.flags |= kNodeRoundOverBudget;
  }
}

template <typename T>
void ArmNode<T>::align_step() {
  for (int u = 0; u < n_units_; ++u) {
    kernels::RestDetector<T>& r = rest_[u];
    r.add(sample_[u].gyr_rad_s, sample_[u].acc_m_s2, sample_[u].mag_uT, mag_valid_[u]);
    if (params_.initial_pose_given) {
      q_align_[u] = u == 0 ? params_.q0_nav_ua : params_.q0_nav_fa;
    } else if (r.window_samples() > 0) {
      Quat q = q_align_[u];
      if (kernels::mount_from_rest(r.means(), q)) q_align_[u] = q;
    }
  }
  if (n_units_ == 1) q_align_[1] = q_align_[0];
}

template <typename T>
void ArmNode<T>::start_filters() {
  for (int u = 0; u < n_units_; ++u) bias_[u] = rest_[u].means().gyr_rad_s;
  if (n_units_ == 1) bias_[1] = bias_[0];
  const Quat q_ua = q_align_[0], q_fa = q_align_[1];
  // The mountings: the units' orientations in the hanging pose (calibration_pose.hpp).
  for (int u = 0; u < 2; ++u)
    mount_[u] = params_.mount_calibration ? q_align_[u] : kernels::quat_identity<T>();
  aligned_ = true;
  const kernels::ArmParams<T> arm = arm_mounted();
  const kernels::ArmPose<T> pose = kernels::arm_forward_units(arm, q_ua, q_fa);
  V3 p_ua = pose.unit_ua_m, p_fa = pose.unit_fa_m;
  if (params_.initial_position_given && kernels::all_finite(params_.p0_ua_nav_m) &&
      kernels::all_finite(params_.p0_fa_nav_m)) {
    p_ua = params_.p0_ua_nav_m;
    p_fa = params_.p0_fa_nav_m;
  }
  switch (params_.method) {
    case ArmMethod::kImuEuler:
    case ArmMethod::kImuRk4:
      imu_only_ = kernels::ArmImuOnly<T>(
          arm, arm_node_detail::imu_only_params(params_, bias_[0], bias_[1]));
      imu_only_.reset(q_ua, q_fa);
      break;
    case ArmMethod::kImuUwb:
    case ArmMethod::kImuUwbLiteral:
    case ArmMethod::kImuUwbCorrected:
      imu_uwb_ =
          kernels::ImuUwbArm<T>(arm, arm_node_detail::imu_uwb_params(params_, bias_[0], bias_[1]));
      imu_uwb_.reset(p_ua, q_ua, p_fa, q_fa);
      break;
    case ArmMethod::kBest: {
      kernels::ArmFusionStart<T> st;
      st.q_nav_ua = q_ua;
      st.q_nav_fa = q_fa;
      st.b_ua_rad_s = bias_[0];
      st.b_fa_rad_s = bias_[1];
      st.mag_ref_uT = rest_[0].means().mag_samples > 0 ? rest_[0].means().mag_uT : V3(V3::Zero());
      st.mount_ua = mount_[0];
      st.mount_fa = mount_[1];
      // Mountings from the accelerometer (not from a given pose): their tilt shares its bias.
      st.from_accelerometer = params_.mount_calibration && !params_.initial_pose_given;
      st.pose_given = params_.initial_pose_given;
      st.acc_rest_ua_m_s2 = rest_[0].means().acc_m_s2;
      st.acc_rest_fa_m_s2 = rest_[n_units_ > 1 ? 1 : 0].means().acc_m_s2;
      st.mag_rest_ua_uT = rest_[0].means().mag_uT;
      st.mag_rest_fa_uT = rest_[n_units_ > 1 ? 1 : 0].means().mag_uT;
      st.mag_rest_valid =
          rest_[0].means().mag_samples > 0 && rest_[n_units_ > 1 ? 1 : 0].means().mag_samples > 0;
      if (params_.elbow_axes_given) {
        st.elbow_axis_ua = &params_.elbow_axis_ua;
        st.pronation_axis_fa = &params_.pronation_axis_fa;
      }
      best_.reset(st);
      best_.state().gyr_prev_ua_rad_s = sample_[0].gyr_rad_s;
      best_.state().gyr_prev_fa_rad_s = sample_[1].gyr_rad_s;
      best_.state().has_prev_gyr = true;
      {
        // End the filter's accelerometer / magnetometer / elbow windows (aux_period_ticks) two
        // ticks after a round slot, never in one: the worst tick then carries either ranges or
        // the window's updates. The first propagation comes with the next tick.
        const std::int64_t p = params_.best.aux_period_ticks;
        if (p > 1) {
          const std::int64_t end_phase = (params_.uwb_phase_ticks[0] + 2) % p;
          const std::int64_t next = static_cast<std::int64_t>(tick_) + 1;
          const std::int64_t n = ((end_phase - next) % p + p) % p + 1;
          best_.set_window_end_in(static_cast<int>(n));
        }
      }
      break;
    }
    case ArmMethod::kUwb:
      break;
  }
}

template <typename T>
void ArmNode<T>::filter_step(const bool fresh_fix[2], std::uint16_t unit_flags[2]) {
  const V3* z_ua = fresh_fix[0] ? &fix_[0] : nullptr;
  const V3* z_fa = fresh_fix[1] && n_units_ > 1 ? &fix_[1] : nullptr;
  switch (params_.method) {
    case ArmMethod::kImuEuler:
    case ArmMethod::kImuRk4:
      imu_only_.step(sample_[0], sample_[1]);
      break;
    case ArmMethod::kImuUwb:
    case ArmMethod::kImuUwbLiteral:
    case ArmMethod::kImuUwbCorrected: {
      const std::uint16_t f = imu_uwb_.step(sample_[0], sample_[1], z_ua, z_fa);
      const std::uint16_t bad = kernels::kImuUwbUpdateSkipped | kernels::kImuUwbNonFinite;
      if (f & bad) {
        unit_flags[0] |= kUnitFilterFault;
        ++counters_.filter_faults;
      }
      if ((f >> 8) & bad) {
        unit_flags[1] |= kUnitFilterFault;
        ++counters_.filter_faults;
      }
      break;
    }
    case ArmMethod::kBest: {
      const std::uint32_t faults0 = best_.state().counters.numerical_faults;
      best_.propagate(sample_[0].gyr_rad_s, sample_[1].gyr_rad_s);
      const kernels::Segment seg[2] = {kernels::Segment::kUpperArm, kernels::Segment::kForearm};
      for (int u = 0; u < 2; ++u) {
        best_.update_accelerometer(seg[u], sample_[u].acc_m_s2);
        if (mag_valid_[u]) best_.update_magnetometer(seg[u], sample_[u].mag_uT);
      }
      best_.update_elbow();
      if (best_.state().elbow_active) unit_flags[1] |= kUnitElbowActive;
      // The ranges of a round that ended this tick, each at its own time: the exchange started
      // after this tick's data-ready edge, so its age is negative (a few ms).
      for (int u = 0; u < n_units_; ++u) {
        if (!(unit_flags[u] & kUnitUwbRound)) continue;
        bool fused = false;
        for (int a = 0; a < kNodeAnchors; ++a) {
          const dw1000::AnchorRange& r = round_[u].anchors[a];
          if (!r.valid) continue;
          // Integer microseconds first: a 64-bit clock value does not fit a float's 24-bit
          // mantissa or Q11.20's range; the age does (a few ms).
          const auto age_us = static_cast<std::int32_t>(static_cast<std::int64_t>(t_tick_us_) -
                                                        static_cast<std::int64_t>(r.t_poll_tx_us));
          const T age_s = T(age_us) * T(1e-3) * T(1e-3);
          if (best_.update_range(seg[u], a, T(r.range_m), age_s)) fused = true;
        }
        if (fused) {
          unit_flags[u] |= kUnitUwbFix;
          ++counters_.uwb_fixes[u];
        } else {
          unit_flags[u] |= kUnitUwbRejected;
        }
      }
      if (best_.state().counters.numerical_faults != faults0) {
        unit_flags[0] |= kUnitFilterFault;
        ++counters_.filter_faults;
      }
      break;
    }
    case ArmMethod::kUwb:
      break;
  }
}

template <typename T>
void ArmNode<T>::fill_record(std::uint64_t t_us, const std::uint16_t unit_flags[2]) {
  record_.tick = tick_;
  record_.t_us = t_us;
  record_.method = static_cast<std::uint8_t>(params_.method);
  record_.units = static_cast<std::uint8_t>(n_units_);
  const bool orient_best =
      params_.orient_filter == kernels::OrientFilterKind::kBest &&
      (params_.method == ArmMethod::kImuEuler || params_.method == ArmMethod::kImuRk4);
  if (orient_best) record_.flags |= kNodeOrientBest;
  Quat q[2] = {q_align_[0], q_align_[1]};
  V3 p[2] = {V3::Zero(), V3::Zero()}, var[2] = {V3::Zero(), V3::Zero()};
  bool has_cov = false;
  if (!aligned_ && params_.method != ArmMethod::kUwb) {
    // Still aligning: the pose of the running means.
    const kernels::ArmPose<T> align_pose =
        kernels::arm_forward_units(arm_mounted(), q_align_[0], q_align_[1]);
    p[0] = align_pose.unit_ua_m;
    p[1] = align_pose.unit_fa_m;
  }
  if (params_.method == ArmMethod::kUwb) {
    for (int u = 0; u < 2; ++u) {
      p[u] = ekf_[u].state().p_nav_m;  // the tag's position, held between rounds
      var[u] = ekf_[u].state().P_m2.diagonal();
    }
    has_cov = true;
  } else if (aligned_) {
    switch (params_.method) {
      case ArmMethod::kImuEuler:
      case ArmMethod::kImuRk4: {
        const kernels::ArmPose<T> pose = imu_only_.pose();
        p[0] = pose.unit_ua_m;
        p[1] = pose.unit_fa_m;
        q[0] = imu_only_.q_nav_ua();
        q[1] = imu_only_.q_nav_fa();
        break;
      }
      case ArmMethod::kImuUwb:
      case ArmMethod::kImuUwbLiteral:
      case ArmMethod::kImuUwbCorrected: {
        const kernels::ImuUwbSegment<T>* s[2] = {&imu_uwb_.upper_arm(), &imu_uwb_.forearm()};
        for (int u = 0; u < 2; ++u) {
          p[u] = s[u]->state().p_nav_m;
          q[u] = s[u]->state().q_nav_body;
          var[u] = s[u]->state().cov.template block<3, 3>(0, 0).diagonal();
        }
        has_cov = true;
        break;
      }
      case ArmMethod::kBest: {
        using Idx = kernels::ArmFusionIdx;
        const kernels::ArmPose<T> pose = best_.pose();
        p[0] = pose.unit_ua_m;
        p[1] = pose.unit_fa_m;
        q[0] = best_.state().x.q_nav_ua;
        q[1] = best_.state().x.q_nav_fa;
        // Position covariance through the chain: p = s + g e + C_ua M_ua^T o_ua (+ C_ua M_ua^T l_ua
        // + C_fa M_fa^T o_fa); with q = Exp(dth) q_est and q_m = q_m_est Exp(dm), dp = ds + e dg
        // + (g de/dth_ua - [C M^T o]x) dth + C [M^T o]x dm.
        const auto& xb = best_.state().x;
        const bool girdle_on = best_.params().estimate_girdle;
        const bool mount_on = best_.params().estimate_mount;
        const kernels::Mat3<T> c_ua = kernels::quat_to_rotmat(q[0]),
                               c_fa = kernels::quat_to_rotmat(q[1]);
        const kernels::FusionLevers<T> lev = kernels::fusion_unit_levers(params_.arm, xb);
        const V3& o_ua = lev.ua_m;
        const V3& o_el = lev.elbow_m;
        const V3& o_fa = lev.fa_m;
        const V3 r_ua = c_ua * o_ua;
        const V3 r_el = c_ua * o_el;
        const V3 r_fa = c_fa * o_fa;
        // Columns: attitudes, shoulder, then the girdle and the mountings only when estimated
        // (held, their P rows are zero; with the mounting estimated and the girdle held, the
        // girdle's zero columns are carried along). The rigid case keeps its 3 x 12 J: a 3 x 18
        // for every case cost the Cortex-M4F 3 400 instructions a tick.
        Eigen::Matrix<T, 1, 3> de_dth = Eigen::Matrix<T, 1, 3>::Zero();
        const T e = girdle_on ? kernels::fusion_humeral_elevation(
                                    q[0], V3(o_el / params_.arm.upper_arm_length_m), de_dth)
                              : T(0);
        const kernels::Mat3<T> girdle = xb.girdle_m_per_rad * de_dth;
        Eigen::Matrix<T, 3, 12> j[2];
        j[0].setZero();
        j[1].setZero();
        j[0].template block<3, 3>(0, 0) = girdle - kernels::skew(r_ua);
        j[1].template block<3, 3>(0, 0) = girdle - kernels::skew(r_el);
        j[1].template block<3, 3>(0, 3) = -kernels::skew(r_fa);
        for (int u = 0; u < 2; ++u) {
          j[u].template block<3, 3>(0, 6).setIdentity();
          j[u].template block<3, 3>(0, 9) = kernels::Mat3<T>::Identity() * e;
        }
        const int idx[12] = {Idx::kAttUa,    Idx::kAttUa + 1,    Idx::kAttUa + 2,
                             Idx::kAttFa,    Idx::kAttFa + 1,    Idx::kAttFa + 2,
                             Idx::kShoulder, Idx::kShoulder + 1, Idx::kShoulder + 2,
                             Idx::kGirdle,   Idx::kGirdle + 1,   Idx::kGirdle + 2};
        const auto& P = best_.state().P;
        if (!mount_on) {
          for (int u = 0; u < 2; ++u)
            var[u] = arm_node_detail::chain_variance(P, j[u], idx, girdle_on ? 12 : 9);
        } else {
          int idx_m[18];
          for (int c = 0; c < 12; ++c) idx_m[c] = idx[c];
          for (int c = 0; c < 6; ++c) idx_m[12 + c] = Idx::kMountUa + c;
          Eigen::Matrix<T, 3, 18> jm[2];
          for (int u = 0; u < 2; ++u) {
            jm[u].setZero();
            jm[u].template leftCols<12>() = j[u];
          }
          jm[0].template block<3, 3>(0, 12) = c_ua * kernels::skew(o_ua);
          jm[1].template block<3, 3>(0, 12) = c_ua * kernels::skew(o_el);
          jm[1].template block<3, 3>(0, 15) = c_fa * kernels::skew(o_fa);
          for (int u = 0; u < 2; ++u) var[u] = arm_node_detail::chain_variance(P, jm[u], idx_m, 18);
        }
        has_cov = true;
        break;
      }
      case ArmMethod::kUwb:
        break;
    }
  }
  for (int u = 0; u < 2; ++u) {
    UnitRecord& r = record_.unit[u];
    if (u >= n_units_) {
      r = UnitRecord{};
      r.q_nav_body[0] = 0.0f;
      continue;
    }
    arm_node_detail::put_q(r.q_nav_body, q[u]);
    arm_node_detail::put(r.p_nav_m, p[u]);
    arm_node_detail::put(r.p_var_m2, var[u]);
    r.flags = unit_flags[u];
    if (!has_cov) r.flags |= kUnitNoCovariance;
    if (!aligned_) r.flags |= kUnitAligning;
    if (!aligned_ && rest_[u].window_samples() == 0) r.flags |= kUnitWaitingStill;
  }
}

template <typename T>
ArmTick ArmNode<T>::tick() {
  std::uint16_t uf[2] = {0, 0};
  bool all_samples = true;
  record_.flags = 0;
  for (int u = 0; u < n_units_; ++u) {
    const ImuRead r = imu_[u]->wait_and_read(counters_.imu[u]);
    if (r == ImuRead::kStopped) return ArmTick::kStopped;
    if (r == ImuRead::kSample) {
      const drivers::mpu9250::Sample& s = imu_[u]->sample();
      sample_[u].gyr_rad_s = arm_node_detail::to_vec<T>(s.gyr_rad_s);
      sample_[u].acc_m_s2 = arm_node_detail::to_vec<T>(s.acc_m_s2);
      mag_valid_[u] = s.mag_valid;
      // An invalid magnetometer sample is a zero vector: the kernels skip the magnetic term.
      sample_[u].mag_uT = s.mag_valid ? arm_node_detail::to_vec<T>(s.mag_uT) : V3::Zero();
      ++counters_.imu[u].samples;
      uf[u] |= kUnitImuSample;
      if (!s.mag_valid) uf[u] |= kUnitMagInvalid;
    } else {
      // No sample: the previous one is held (zero-order hold keeps the filters' time right).
      uf[u] |= kUnitImuMissed;
      all_samples = false;
    }
  }
  if (n_units_ == 1) {
    sample_[1] = sample_[0];
    mag_valid_[1] = mag_valid_[0];
  }
  ++counters_.ticks;
  if (!all_samples) ++counters_.ticks_without_sample;
  // The tick's time: its data-ready edge; after a missed edge the poll found the sample expected
  // one period after the previous one.
  const std::uint64_t period_us = period_us_;
  std::uint64_t t_tick = imu_[0]->t_us();
  if (!imu_[0]->edge_ok() && have_prev_tick_ && t_tick > t_prev_tick_)
    t_tick = t_prev_tick_ + period_us;
  if (have_prev_tick_ && period_us > 0 && t_tick > t_prev_tick_) {
    // Samples the chip overwrote (a missed edge, then the next one): keep the schedule and the
    // filters' time, stepping once per lost sample with the sample held.
    std::uint64_t lost = (t_tick - t_prev_tick_ + period_us / 2) / period_us;
    lost = lost > 0 ? lost - 1 : 0;
    if (lost > params_.max_lost_samples) lost = params_.max_lost_samples;
    counters_.samples_lost += static_cast<std::uint32_t>(lost);
    tick_ += static_cast<std::uint32_t>(lost);
    if (aligned_) {
      const bool none[2] = {false, false};
      std::uint16_t ignore[2] = {0, 0};
      for (std::uint64_t j = 0; j < lost; ++j) filter_step(none, ignore);
    }
  }
  t_prev_tick_ = t_tick;
  t_tick_us_ = t_tick;
  have_prev_tick_ = true;

  if (!ekf_started_ && all_samples) {
    // The UWB EKFs start at the tags' positions in the first sample's pose (the paper starts its
    // filters from the motion-capture pose; so does initial_pose_given).
    align_step();
    if (!params_.initial_pose_given) {  // the first sample's orientation, rest or not
      for (int u = 0; u < n_units_; ++u) {
        Quat q = q_align_[u];
        const bool ok =
            mag_valid_[u] ? kernels::quat_from_acc_mag<T>(sample_[u].acc_m_s2, sample_[u].mag_uT, q)
                          : kernels::quat_from_acc<T>(sample_[u].acc_m_s2, q);
        if (ok && rest_[u].window_samples() == 0) q_align_[u] = q;
      }
      if (n_units_ == 1) q_align_[1] = q_align_[0];
    }
    const kernels::ArmPose<T> pose =
        kernels::arm_forward_units(arm_mounted(), q_align_[0], q_align_[1]);
    V3 tag[2] = {pose.tag_ua_m, pose.tag_fa_m};
    if (params_.initial_position_given) {
      tag[0] = params_.p0_ua_nav_m + tag_from_orientation(0, q_align_[0]);
      tag[1] = params_.p0_fa_nav_m + tag_from_orientation(1, q_align_[1]);
    }
    for (int u = 0; u < 2; ++u) {
      ekf_[u].reset(tag[u]);
      fix_[u] = tag[u];
    }
    ekf_started_ = true;
  } else if (!aligned_ && all_samples) {
    align_step();
  }

  const std::uint32_t phase =
      params_.uwb_period_ticks > 0 ? tick_ % params_.uwb_period_ticks : 0xffffffffu;
  for (int u = 0; u < n_units_; ++u) service_radio(u, phase, t_tick, uf[u]);

  bool fresh[2] = {false, false};
  for (int u = 0; u < 2; ++u) fresh[u] = (uf[u] & kUnitUwbFix) != 0;
  if (aligned_) {
    filter_step(fresh, uf);
  } else {
    bool rest = true, waiting = false;
    for (int u = 0; u < n_units_; ++u) {
      rest = rest && rest_[u].window_samples() >= params_.align_ticks;
      waiting = waiting || rest_[u].window_samples() == 0;
    }
    if (waiting) ++counters_.ticks_waiting_still;
    if (rest) start_filters();
  }

  fill_record(t_tick, uf);
  if (link_ != nullptr) {
    std::uint8_t bytes[kNodeRecordBytes];
    encode_node_record(record_, bytes);
    if (link_->write(bytes, sizeof bytes) != hal::Status::kOk) ++counters_.link_faults;
  }
  ++tick_;
  return ArmTick::kRecord;
}

}  // namespace bracelet::app
