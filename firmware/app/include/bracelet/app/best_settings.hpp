// The settings of the `best` arm filter (kernels::ArmFusionParams) by name, shared by every front
// end that lets a user change them: host-sim eval-fusion `--set`, run-recording / run-bundle
// `--best-set`, and the Linux program's `best.NAME = VALUE` configuration keys. One table, so the
// names, units, limits and checks are the same everywhere (host-sim/fusion/README.md lists them).
// Pure: no heap, no I/O.
#pragma once

#include <cstdio>
#include <cstring>

#include "bracelet/kernels/arm_fusion.hpp"

namespace bracelet::app {

enum class BestSetStatus {
  kOk,
  kUnknownName,
  kBadValue,  ///< outside the setting's limits (best_param_range), a switch not 0 or 1, or
              ///< aux_period not an integer 1..100
};

/// The names set_best_param knows, for help and error texts.
inline constexpr const char* kBestSettingNames =
    "gyr_noise, gyr_bias_rw, shoulder_rw, range_bias_rw, att0, att0_given, bias0, shoulder0, "
    "range_bias0, "
    "range_sigma, range_memory, range_sigma_min, range_sigma_max, range_gate, range_max, "
    "acc_sigma, acc_dev_scale, acc_reject, acc_gate, "
    "acc_huber, acc_bias0, acc_bias_rw, mag_sigma, mag_norm_tol, mag_dip_tol, mag_gate, "
    "mag_huber, mag_innov_tau, mag_innov_tol, mag_bias0, mag_bias_rw, elbow_sigma, gyr_scale0, "
    "gyr_scale_rw, girdle0, girdle_rw, mount0, mount_rw, elbow_gate, elbow_memory, elbow_known, "
    "elbow_confirm, elbow_fit_max, elbow_axes_sigma, elbow_rate_floor, elbow_corr, cal_tilt0, "
    "gyr_max, reset_windows, reset_att, "
    "aux_period (integer "
    "1-100); switches (0/1): range_bias, acc_bias, "
    "mag_bias, gyr_scale, girdle, mount, acc_kin, mag, elbow, mount_follow, range_adapt";

/// Declared limits of a setting, in its unit: set_best_param refuses values outside [min, max] (and
/// NaN), as PX4 declares min and max for each EKF parameter. The limits keep the filter defined
/// (no zero noise that rejects every measurement, no negative gate that turns the gate off, no
/// sigma that overflows its square) and within the fixed-point scalar's range (|x| < 2048).
struct BestSettingRange {
  double min;
  double max;
};

namespace detail {

/// The one table of best's settings: name, member, limits.
template <typename T>
struct BestTables {
  using P = kernels::ArmFusionParams<T>;
  using A = kernels::ElbowAxesParams<T>;
  struct Number {
    const char* name;
    T P::*member;
    BestSettingRange range;
  };
  struct AxesNumber {
    const char* name;
    T A::*member;
    BestSettingRange range;
  };
  struct Switch {
    const char* name;
    bool P::*member;
  };
  // Process noises may be 0 (a constant state); noise levels, initial sigmas, gates and Huber
  // thresholds must be positive (0 rejects or freezes everything).
  static constexpr BestSettingRange kRw{0.0, 1.0};       // random walks, per sqrt(s)
  static constexpr BestSettingRange kGate{0.1, 1e3};     // chi-square gates
  static constexpr BestSettingRange kHuber{0.1, 100.0};  // [sigma]
  static constexpr BestSettingRange kAngle0{1e-4, 3.2};  // initial angle sigmas [rad]
  static constexpr Number kNumbers[] = {
      {"gyr_noise", &P::gyr_noise_rad_s_rt_hz, {1e-5, 1.0}},
      {"gyr_bias_rw", &P::gyr_bias_rw_rad_s2_rt_hz, kRw},
      {"shoulder_rw", &P::shoulder_rw_m_rt_s, kRw},
      {"range_bias_rw", &P::range_bias_rw_m_rt_s, kRw},
      {"att0", &P::att0_sigma_rad, kAngle0},
      {"att0_given", &P::att0_given_sigma_rad, kAngle0},
      {"bias0", &P::bias0_sigma_rad_s, {1e-5, 1.0}},
      {"shoulder0", &P::shoulder0_sigma_m, {1e-5, 1.0}},
      {"range_bias0", &P::range_bias0_sigma_m, {1e-4, 2.0}},
      {"range_sigma", &P::range_sigma_m, {1e-3, 10.0}},
      {"range_memory", &P::range_noise_memory, {1.0, 2000.0}},
      {"range_sigma_min", &P::range_sigma_min_m, {1e-3, 10.0}},
      {"range_sigma_max", &P::range_sigma_max_m, {1e-3, 10.0}},
      {"range_gate", &P::range_gate_chi2, kGate},
      {"range_max", &P::range_max_innovation_m, {1e-3, 100.0}},
      {"acc_sigma", &P::acc_sigma, {1e-4, 10.0}},
      {"acc_dev_scale", &P::acc_dev_scale_m_s2, {1e-3, 100.0}},
      {"acc_reject", &P::acc_reject_m_s2, {1e-3, 100.0}},
      {"acc_gate", &P::acc_gate_chi2, kGate},
      {"acc_huber", &P::acc_huber_k, kHuber},
      {"acc_bias0", &P::acc_bias0_sigma_m_s2, {1e-5, 10.0}},
      {"acc_bias_rw", &P::acc_bias_rw_m_s2_rt_s, kRw},
      {"mag_sigma", &P::mag_sigma_rad, {1e-4, 3.2}},
      {"mag_norm_tol", &P::mag_norm_tol, {1e-3, 10.0}},
      {"mag_dip_tol", &P::mag_dip_tol, {1e-3, 2.0}},
      {"mag_gate", &P::mag_gate_chi2, kGate},
      {"mag_huber", &P::mag_huber_k, kHuber},
      {"mag_innov_tau", &P::mag_innov_tau_s, {1e-3, 1000.0}},
      {"mag_innov_tol", &P::mag_innov_tol_rad, {1e-4, 3.2}},
      {"mag_bias0", &P::mag_bias0_sigma_uT, {1e-3, 200.0}},
      {"mag_bias_rw", &P::mag_bias_rw_uT_rt_s, {0.0, 100.0}},
      {"elbow_sigma", &P::elbow_sigma_rad, {1e-4, 3.2}},
      {"gyr_scale0", &P::gyr_scale0_sigma, {1e-5, 0.5}},
      {"gyr_scale_rw", &P::gyr_scale_rw_rt_s, kRw},
      {"girdle0", &P::girdle0_sigma_m_per_rad, {1e-5, 1.0}},
      {"girdle_rw", &P::girdle_rw_m_per_rad_rt_s, kRw},
      {"mount0", &P::mount0_sigma_rad, kAngle0},
      {"mount_rw", &P::mount_rw_rad_rt_s, kRw},
      {"elbow_gate", &P::elbow_gate_chi2, kGate},
      {"cal_tilt0", &P::calibration_pose_tilt_sigma_rad, kAngle0},
      {"gyr_max", &P::gyr_max_rad_s, {1.0, 1000.0}},
      {"reset_windows", &P::reset_after_gated_windows, {0.0, 1000.0}},
      {"reset_att", &P::reset_att_sigma_rad, kAngle0}};
  static constexpr AxesNumber kAxesNumbers[] = {
      {"elbow_memory", &A::memory_s, {1.0, 2000.0}},
      {"elbow_known", &A::flexion_known_rad, {1e-3, 3.2}},
      {"elbow_confirm", &A::flexion_confirm_rad, {1e-3, 3.2}},
      {"elbow_fit_max", &A::fit_rms_max, {1e-3, 10.0}},
      {"elbow_axes_sigma", &A::constraint_sigma, {1e-4, 10.0}},
      {"elbow_rate_floor", &A::rate_floor_rad_s, {1e-3, 100.0}},
      {"elbow_corr", &A::correlation_s, {1e-2, 1000.0}}};
  static constexpr Switch kSwitches[] = {{"range_bias", &P::estimate_range_bias},
                                         {"acc_bias", &P::estimate_acc_bias},
                                         {"mag_bias", &P::estimate_mag_bias},
                                         {"gyr_scale", &P::estimate_gyr_scale},
                                         {"girdle", &P::estimate_girdle},
                                         {"mount", &P::estimate_mount},
                                         {"acc_kin", &P::acc_compensate_kinematics},
                                         {"mag", &P::use_magnetometer},
                                         {"elbow", &P::use_elbow_constraint},
                                         {"mount_follow", &P::mount_follows_acc_bias},
                                         {"range_adapt", &P::adapt_range_noise}};
};

}  // namespace detail

/// The limits of the setting `name`: [0, 1] for a switch, [1, 100] for aux_period. False for an
/// unknown name.
inline bool best_param_range(const char* name, BestSettingRange& out) {
  using Tb = detail::BestTables<double>;
  for (const auto& n : Tb::kNumbers) {
    if (std::strcmp(name, n.name) == 0) return out = n.range, true;
  }
  for (const auto& n : Tb::kAxesNumbers) {
    if (std::strcmp(name, n.name) == 0) return out = n.range, true;
  }
  for (const auto& n : Tb::kSwitches) {
    if (std::strcmp(name, n.name) == 0) return out = {0.0, 1.0}, true;
  }
  if (std::strcmp(name, "aux_period") == 0) return out = {1.0, 100.0}, true;
  return false;
}

/// Sets the parameter `name` (SI units, as the ArmFusionParams member it names) to `value`.
/// Nothing changes unless kOk.
template <typename T>
BestSetStatus set_best_param(kernels::ArmFusionParams<T>& p, const char* name, double value) {
  using Tb = detail::BestTables<T>;
  auto in = [value](const BestSettingRange& r) { return value >= r.min && value <= r.max; };
  for (const auto& n : Tb::kNumbers) {
    if (std::strcmp(name, n.name) == 0) {
      if (!in(n.range)) return BestSetStatus::kBadValue;
      p.*n.member = T(value);
      return BestSetStatus::kOk;
    }
  }
  for (const auto& n : Tb::kAxesNumbers) {
    if (std::strcmp(name, n.name) == 0) {
      if (!in(n.range)) return BestSetStatus::kBadValue;
      p.elbow_axes.*n.member = T(value);
      return BestSetStatus::kOk;
    }
  }
  for (const auto& s : Tb::kSwitches) {
    if (std::strcmp(name, s.name) == 0) {
      if (value != 0.0 && value != 1.0) return BestSetStatus::kBadValue;
      p.*s.member = value != 0.0;
      return BestSetStatus::kOk;
    }
  }
  if (std::strcmp(name, "aux_period") == 0) {
    if (!(value >= 1 && value <= 100) || value != static_cast<double>(static_cast<int>(value))) {
      return BestSetStatus::kBadValue;
    }
    p.aux_period_ticks = static_cast<int>(value);
    return BestSetStatus::kOk;
  }
  return BestSetStatus::kUnknownName;
}

/// What a kBadValue for `name` violated, for error texts: "a switch takes 0 or 1", "an integer
/// 1..100" (aux_period) or "outside its limits [MIN, MAX]". Writes at most `size` bytes.
inline void best_param_limits_text(const char* name, char* out, std::size_t size) {
  bool is_switch = false;
  for (const auto& s : detail::BestTables<double>::kSwitches)
    is_switch = is_switch || std::strcmp(name, s.name) == 0;
  BestSettingRange r{0, 0};
  if (is_switch) {
    std::snprintf(out, size, "a switch takes 0 or 1");
  } else if (std::strcmp(name, "aux_period") == 0) {
    std::snprintf(out, size, "an integer 1..100");
  } else if (best_param_range(name, r)) {
    std::snprintf(out, size, "outside its limits [%g, %g]", r.min, r.max);
  } else {
    std::snprintf(out, size, "unknown parameter");
  }
}

/// One setting by name (set_best_param's names and units).
struct BestSetting {
  const char* name;
  double value;
};

/// The settings for a human subject (units strapped on by eye, a shoulder that rises with the arm
/// and sways): the girdle and mounting states on, the accelerometer trusted less (soft tissue's
/// unpredicted accelerations; acc_sigma, unit-vector noise [-]) and the hinge loosened
/// (elbow_sigma [rad]). Chosen on paper-real's tuning seeds 1-2 (host-sim/fusion/README.md,
/// "Mounting, and the settings for a human subject"). On the command line the same as
/// --set / --best-set NAME=VALUE each, or `NAME = VALUE` lines in the Linux program's [best].
inline constexpr BestSetting kBestHumanSubject[] = {
    {"girdle", 1.0}, {"mount", 1.0}, {"acc_sigma", 0.4}, {"elbow_sigma", 0.05}};

/// Applies kBestHumanSubject through set_best_param (kOk, or the first entry's failure).
template <typename T>
BestSetStatus set_best_human_subject(kernels::ArmFusionParams<T>& p) {
  for (const BestSetting& s : kBestHumanSubject) {
    const BestSetStatus st = set_best_param(p, s.name, s.value);
    if (st != BestSetStatus::kOk) return st;
  }
  return BestSetStatus::kOk;
}

}  // namespace bracelet::app
