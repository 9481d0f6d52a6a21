// The calibration pose of a recording (kernels/calibration_pose.hpp): the still start of both
// units, the gyro biases and the mountings, for every kernel-level arm method (eval-arm,
// eval-fusion).
#pragma once

#include <string>

#include "bracelet/kernels/calibration_pose.hpp"
#include "sim/recording.hpp"

namespace bracelet::hostsim::sim {

enum class MountSource {
  kCalibrate,  ///< from the still start (the reference's first pose with init_from_reference)
  kNone,       ///< identity: the paper's assumption, sensor frame = segment frame
  kTruth,  ///< arm.json "truth" (a simulated recording's own mountings): the known-mounting oracle
};

struct StartOptions {
  MountSource mount = MountSource::kCalibrate;
  /// The mountings from the reference's first pose (the units' orientations in the hanging pose)
  /// instead of the accelerometer and magnetometer.
  bool init_from_reference = false;
  /// The still start's length [s]: > 0 as given; 0: arm.json's `still_s` where given, else
  /// detected (at least min_rest_s of rest from the first sample, both units).
  double still_s = 0;
  double min_rest_s = 1.0;  ///< shortest still start accepted [s]
};

/// What a recording's still start gives.
struct StartCalibration {
  kernels::RestMeans<double> ua, fa;  ///< means over the still start
  double window_s = 0;                ///< its length [s]
  /// The mountings (q_seg_unit) as chosen by StartOptions::mount.
  kernels::Quat<double> mount_ua = kernels::quat_identity<double>();
  kernels::Quat<double> mount_fa = kernels::quat_identity<double>();
  /// True when the mountings came from the still start's accelerometer (their tilt then moves with
  /// an accelerometer bias: kernels::mount_tilt_jacobian_acc).
  bool mount_from_accelerometer = false;
  const char* window_source = "";  ///< "--still", "arm.json still_s" or "detected"
};

/// The still start of both units and what follows from it. False with `error` naming the unit
/// (imu_upper_arm.csv / imu_forearm.csv) when the recording does not begin with the arm still, or
/// when a requested source (reference, truth) is missing.
bool calibrate_start(const Recording& rec, const StartOptions& opt, StartCalibration& out,
                     std::string& error);

/// arm.json's elbow axes (priors) when it gives them.
bool given_axes(const Recording& rec, Eigen::Vector3d& j1_ua, Eigen::Vector3d& j2_fa);

/// The ArmParams of the recording with the calibration's mountings.
kernels::ArmParams<double> arm_with_mounts(const Recording& rec, const StartCalibration& cal);

}  // namespace bracelet::hostsim::sim
