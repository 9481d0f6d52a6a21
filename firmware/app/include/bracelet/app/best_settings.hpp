// The settings of the `best` arm filter (kernels::ArmFusionParams) by name, shared by every front
// end that lets a user change them: host-sim eval-fusion `--set`, run-recording / run-bundle
// `--best-set`, and the Linux program's `best.NAME = VALUE` configuration keys. One table, so the
// names, units and checks are the same everywhere (host-sim/fusion/README.md lists them).
// Pure: no heap, no I/O.
#pragma once

#include <cstring>

#include "bracelet/kernels/arm_fusion.hpp"

namespace bracelet::app {

enum class BestSetStatus {
  kOk,
  kUnknownName,
  kBadValue,  ///< a switch that is not 0 or 1, or aux_period that is not an integer 1..100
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
    "aux_period (integer "
    "1-100); switches (0/1): range_bias, acc_bias, "
    "mag_bias, gyr_scale, girdle, mount, acc_kin, mag, elbow, mount_follow, range_adapt";

/// Sets the parameter `name` (SI units, as the ArmFusionParams member it names) to `value`.
/// Nothing changes unless kOk.
template <typename T>
BestSetStatus set_best_param(kernels::ArmFusionParams<T>& p, const char* name, double value) {
  struct Number {
    const char* name;
    T kernels::ArmFusionParams<T>::*member;
  };
  using P = kernels::ArmFusionParams<T>;
  static constexpr Number kNumbers[] = {{"gyr_noise", &P::gyr_noise_rad_s_rt_hz},
                                        {"gyr_bias_rw", &P::gyr_bias_rw_rad_s2_rt_hz},
                                        {"shoulder_rw", &P::shoulder_rw_m_rt_s},
                                        {"range_bias_rw", &P::range_bias_rw_m_rt_s},
                                        {"att0", &P::att0_sigma_rad},
                                        {"att0_given", &P::att0_given_sigma_rad},
                                        {"bias0", &P::bias0_sigma_rad_s},
                                        {"shoulder0", &P::shoulder0_sigma_m},
                                        {"range_bias0", &P::range_bias0_sigma_m},
                                        {"range_sigma", &P::range_sigma_m},
                                        {"range_memory", &P::range_noise_memory},
                                        {"range_sigma_min", &P::range_sigma_min_m},
                                        {"range_sigma_max", &P::range_sigma_max_m},
                                        {"range_gate", &P::range_gate_chi2},
                                        {"range_max", &P::range_max_innovation_m},
                                        {"acc_sigma", &P::acc_sigma},
                                        {"acc_dev_scale", &P::acc_dev_scale_m_s2},
                                        {"acc_reject", &P::acc_reject_m_s2},
                                        {"acc_gate", &P::acc_gate_chi2},
                                        {"acc_huber", &P::acc_huber_k},
                                        {"acc_bias0", &P::acc_bias0_sigma_m_s2},
                                        {"acc_bias_rw", &P::acc_bias_rw_m_s2_rt_s},
                                        {"mag_sigma", &P::mag_sigma_rad},
                                        {"mag_norm_tol", &P::mag_norm_tol},
                                        {"mag_dip_tol", &P::mag_dip_tol},
                                        {"mag_gate", &P::mag_gate_chi2},
                                        {"mag_huber", &P::mag_huber_k},
                                        {"mag_innov_tau", &P::mag_innov_tau_s},
                                        {"mag_innov_tol", &P::mag_innov_tol_rad},
                                        {"mag_bias0", &P::mag_bias0_sigma_uT},
                                        {"mag_bias_rw", &P::mag_bias_rw_uT_rt_s},
                                        {"elbow_sigma", &P::elbow_sigma_rad},
                                        {"gyr_scale0", &P::gyr_scale0_sigma},
                                        {"gyr_scale_rw", &P::gyr_scale_rw_rt_s},
                                        {"girdle0", &P::girdle0_sigma_m_per_rad},
                                        {"girdle_rw", &P::girdle_rw_m_per_rad_rt_s},
                                        {"mount0", &P::mount0_sigma_rad},
                                        {"mount_rw", &P::mount_rw_rad_rt_s},
                                        {"elbow_gate", &P::elbow_gate_chi2},
                                        {"cal_tilt0", &P::calibration_pose_tilt_sigma_rad}};
  struct AxesNumber {
    const char* name;
    T kernels::ElbowAxesParams<T>::*member;
  };
  using A = kernels::ElbowAxesParams<T>;
  static constexpr AxesNumber kAxesNumbers[] = {{"elbow_memory", &A::memory_s},
                                                {"elbow_known", &A::flexion_known_rad},
                                                {"elbow_confirm", &A::flexion_confirm_rad},
                                                {"elbow_fit_max", &A::fit_rms_max},
                                                {"elbow_axes_sigma", &A::constraint_sigma},
                                                {"elbow_rate_floor", &A::rate_floor_rad_s},
                                                {"elbow_corr", &A::correlation_s}};
  struct Switch {
    const char* name;
    bool kernels::ArmFusionParams<T>::*member;
  };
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
  for (const Number& n : kNumbers) {
    if (std::strcmp(name, n.name) == 0) {
      p.*n.member = T(value);
      return BestSetStatus::kOk;
    }
  }
  for (const AxesNumber& n : kAxesNumbers) {
    if (std::strcmp(name, n.name) == 0) {
      p.elbow_axes.*n.member = T(value);
      return BestSetStatus::kOk;
    }
  }
  for (const Switch& s : kSwitches) {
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
