// Kernel-level evaluation glue of the tightly coupled arm filter (method `best`,
// firmware/kernels/include/bracelet/kernels/arm_fusion.hpp) and its RTS smoother on a sensor-level
// recording, plus the two perturbations (NLOS ranges, a magnetic ramp) that the simulator has no
// option for.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "bracelet/kernels/arm_fusion.hpp"
#include "sim/eval_arm.hpp"
#include "sim/recording.hpp"

namespace bracelet::hostsim::fusion {

struct FusionRunOptions {
  /// Initial pose from the reference's first row (as eval-arm --init-from-reference).
  bool init_from_reference = false;
  /// The still start (sim/calibration.hpp): its length [s] (0: arm.json's still_s, else
  /// detected) and where the mountings come from; gyro biases and the magnetic reference are its
  /// means.
  double still_s = 0;
  sim::MountSource mount = sim::MountSource::kCalibrate;
  /// The elbow's axes of arm.json (elbow_axis_ua, pronation_axis_fa) as priors when given.
  bool use_given_axes = true;
  /// Also run the RTS smoother (arm_fusion_smoother.hpp) and return its estimate.
  bool smooth = false;
  kernels::ArmFusionParams<double> params{};
};

/// How well the filter knows its own attitude error: per unit (0 = upper arm, 1 = forearm) the RMS
/// of the nav-frame attitude error against the reference, the RMS of the filter's standard
/// deviations of that error (the attitude blocks of P), and the mean normalised estimation error
/// squared e^T P^-1 e (3 dof: about 3 for a consistent filter; larger: it is overconfident).
struct AttitudeConsistency {
  double rmse_deg[2][3] = {};
  double sigma_deg[2][3] = {};
  double nees[2] = {};
  std::size_t samples = 0;      ///< 0: no reference to compare with
  bool has_covariance = false;  ///< sigma_deg and nees hold values
};

/// Accumulates AttitudeConsistency sample by sample. Error convention as the filter's:
/// q_true = Exp(e) (x) q_est, e in the nav frame.
class AttitudeConsistencyAcc {
 public:
  /// One sample of one unit (0 = upper arm, 1 = forearm); P_att: the 3 x 3 covariance of e [rad^2],
  /// or null for an estimator without one (RMS error only; sigma and NEES stay 0). A P that is not
  /// positive definite adds to the RMS but not to the NEES (and is counted).
  void add(int unit, const kernels::Quat<double>& q_true, const kernels::Quat<double>& q_est,
           const Eigen::Matrix3d* P_att);
  AttitudeConsistency result() const;
  std::size_t singular() const { return singular_; }

 private:
  double e2_[2][3] = {}, var_[2][3] = {}, nees_[2] = {};
  std::size_t n_[2] = {}, n_nees_[2] = {}, n_cov_ = 0, singular_ = 0;
};

/// The attitude error of an estimate with orientations (ArmEstimate::q_nav_*) against the
/// reference: RMS only. samples 0 when either is missing or their lengths differ.
AttitudeConsistency attitude_error(const Recording& rec, const sim::ArmEstimate& est);

struct FusionRunResult {
  sim::ArmEstimate filtered, smoothed;  ///< smoothed empty unless FusionRunOptions::smooth
  /// The filtered attitude against reference.csv (samples 0 without one). The filter's q is the
  /// unit's orientation (the gyro's; the segment's is q (x) q_m^*), as the reference's is.
  AttitudeConsistency attitude;
  kernels::ArmFusionCounters counters;
  kernels::ArmFusionNominal<double> final_state;  ///< the filter's state after the last sample
  sim::StartCalibration start;                    ///< the still start and the mountings used
  /// The elbow's axes over time: (t_s, j1 in the upper-arm unit's frame, j2 in the forearm
  /// unit's, whether the constraint was applied), once per second.
  struct AxesSample {
    double t_s = 0;
    Eigen::Vector3d j1 = Eigen::Vector3d::Zero(), j2 = Eigen::Vector3d::Zero();
    double j1_sigma_rad = 0, j2_sigma_rad = 0;
    bool active = false;
  };
  std::vector<AxesSample> axes;
};

/// Runs ArmFusion<double> over the recording (one estimate per IMU sample). Every range enters at
/// the first tick at or after its time stamp, with its age. False with error on bad input.
bool run_fusion(const Recording& rec, const FusionRunOptions& opt, FusionRunResult& out,
                std::string& error);

/// One `NAME=VALUE` setting of ArmFusionParams (app/best_settings.hpp's names; `option` names the
/// command-line option or configuration key in the error). False with error, nothing changed, on
/// a malformed text, an unknown name or a bad value.
bool apply_best_setting(const std::string& name_value, const char* option,
                        kernels::ArmFusionParams<double>& params, std::string& error);

/// Magnetic disturbance near the forearm: a nav-frame field of `uT` along +x (east, the
/// worst direction for heading) ramped linearly from t_start_s over ramp_s and then held, added to
/// the forearm magnetometer through the reference orientation (sensor = segment frame). Needs
/// reference.csv. False with error otherwise.
bool add_forearm_mag_ramp(Recording& rec, double uT, double t_start_s, double ramp_s,
                          std::string& error);

/// NLOS outliers on a recording's ranges: each range, with probability p, gets a uniform excess in
/// [min_m, max_m] (seeded). Returns how many were perturbed. (The simulator's own NLOS option,
/// SimProfile::uwb.nlos_*, is used for simulated trials; this is for recordings read from disk.)
std::size_t add_nlos_outliers(Recording& rec, double p, double min_m, double max_m,
                              std::uint64_t seed);

}  // namespace bracelet::hostsim::fusion
