// Kernel-level evaluation of the arm methods on a sensor-level recording (no node loop, no device
// models): IMU samples straight into the kernels, ranges into the UWB EKF (uwb_ekf.hpp, the uwbekf
// engineer's UwbPaperEkf, eq. 22-26) or, with UwbSolver::kLsq, into this file's own minimal
// per-round multilateration (marked as such), and per-axis RMSE against the reference.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "bracelet/kernels/imu_uwb.hpp"
#include "sim/calibration.hpp"
#include "sim/recording.hpp"

namespace bracelet::hostsim::sim {

enum class ArmMethod { kImuEuler, kImuRk4, kImuUwb, kImuUwbCorrected, kUwb, kImuUwbLiteral };

/// "none", "all" or a comma list of rotate_about_shoulder, forearm_through_elbow, true_jacobian,
/// position_process_noise, full_rank_p0, tag_lever_arm. False (error set) for an unknown name.
bool parse_fixes(const std::string& list, kernels::ImuUwbFixes& fixes, std::string& error);

/// True when kernels/uwb_ekf.hpp was there at build time; otherwise UwbSolver::kPaperEkf falls back
/// to kLsq (own minimal multilateration).
bool uwb_ekf_available();

/// "imu_euler", "imu_rk4", "imu_uwb", "imu_uwb_literal", "imu_uwb_corrected", "uwb".
bool parse_arm_method(const std::string& s, ArmMethod& m);
const char* arm_method_name(ArmMethod m);

enum class UwbSolver {
  kPaperEkf,  ///< kernels::UwbPaperEkf (eq. 22-26), one round of 4 ranges as one measurement
  kLsq,  ///< OWN MINIMAL FALLBACK: Gauss-Newton multilateration of each complete round, no filter
};

struct EvalOptions {
  ArmMethod method = ArmMethod::kImuRk4;
  /// Initial orientations and positions from the reference's first row (as the paper does from
  /// motion capture); otherwise orientation from the mean accelerometer/magnetometer of the still
  /// period and positions from the arm model.
  bool init_from_reference = false;
  /// The still start (calibration.hpp): its length [s] (0: arm.json's still_s, else detected),
  /// and where the mountings come from. Gyro bias (eq. 28's b) = its mean gyro, for every IMU
  /// method.
  double still_s = 0;
  MountSource mount = MountSource::kCalibrate;
  /// Madgwick beta [rad/s] for every IMU method (kernel default when < 0).
  double beta_rad_s = -1.0;
  UwbSolver uwb_solver = UwbSolver::kPaperEkf;
  /// imu_uwb* with exactly these fixes instead of the method's own set (for the
  /// fix-by-fix analysis); see parse_fixes().
  bool fixes_override = false;
  kernels::ImuUwbFixes fixes{};
  /// A DS-TWR round: ranges within this time of the round's first range [s].
  double round_window_s = 0.05;
};

/// One tag position from the UWB solver.
struct UwbFix {
  double t_s = 0;
  Eigen::Vector3d p_nav_m = Eigen::Vector3d::Zero();
};

struct ArmEstimate {
  std::vector<double> t_s;
  std::vector<Eigen::Vector3d> p_ua_m, p_fa_m;  ///< unit positions, navigation frame
  /// Unit orientations, scalar first (the IMU methods; empty for uwb).
  std::vector<Eigen::Vector4d> q_nav_ua, q_nav_fa;
  std::vector<UwbFix> uwb_ua, uwb_fa;  ///< the UWB tag fixes used
  StartCalibration start;              ///< the still start and the mountings used
};

/// Tag positions from the ranges of one tag (time order). p0: the start of the EKF.
std::vector<UwbFix> uwb_fixes(const Recording& rec, const std::vector<RecRangeRow>& ranges,
                              const Eigen::Vector3d& p0, const EvalOptions& opt);

/// Gauss-Newton multilateration (own minimal fallback): the position whose distances to the anchors
/// best fit the ranges, from p0; false when it does not converge or the geometry is degenerate.
bool multilaterate(const std::vector<Eigen::Vector3d>& anchors, const std::vector<double>& ranges,
                   Eigen::Vector3d& p, int iterations = 10);

/// Runs one method over the recording (one estimate per IMU sample). False with error on bad input.
bool run_arm_method(const Recording& rec, const EvalOptions& opt, ArmEstimate& out,
                    std::string& error);

struct ArmRmse {
  double ua_cm[3] = {0, 0, 0}, fa_cm[3] = {0, 0, 0};
  std::size_t samples = 0;
};

/// Per-axis RMSE (cm) of both units against the reference (linear interpolation in time; samples
/// outside the reference's span are left out). False when there is no reference or no overlap.
bool arm_rmse(const Recording& rec, const ArmEstimate& est, ArmRmse& out, std::string& error);

}  // namespace bracelet::hostsim::sim
