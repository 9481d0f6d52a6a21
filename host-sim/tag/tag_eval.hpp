// The tag mode's methods on a tag recording (tag_recording.hpp), run directly on the kernels at the
// recording's time stamps, and the error measure of the data README.
//
// Methods:
//   uwb         the paper's range EKF (kernels/uwb_ekf.hpp UwbPaperEkf, eq. 22-26): one round per
//               burst (the ranges sharing a time stamp), started at the multilateration of the
//               first complete burst; one row per burst.
//   uwb_robust  UwbRobustEkf (constant velocity, gate, Huber, re-initialisation), each range at its
//               own time; one row per burst once initialised.
//   best        TagIns (kernels/tag_ins.hpp): the tightly coupled error-state INS/UWB filter bank
//               over the unknown yaw; one row per IMU sample once initialised.
// Error measure: position RMSE against reference.csv interpolated linearly at the estimate's
// times; the estimate's first 5 s (from its first row) and the reference's gaps longer than 0.2 s
// left out, as are estimate times outside the reference.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "bracelet/kernels/tag_ins.hpp"
#include "tag/tag_recording.hpp"

namespace bracelet::hostsim {

struct TagEstimateRow {
  double t_s = 0;
  Eigen::Vector3d p_nav_m = Eigen::Vector3d::Zero();
  Eigen::Vector4d q_nav_body = Eigen::Vector4d(1, 0, 0, 0);  ///< sensor to anchor frame
};

struct TagRunStats {
  int ranges = 0;
  int applied = 0;
  int rejected = 0;
  int selected_hypothesis = -1;      ///< best: the yaw hypothesis kept (-1: never decided)
  double selected_at_s = -1;         ///< best: when, from the recording's first time stamp [s]
  int gravity_sign = 0;              ///< best: the kept hypothesis' gravity, -z (+1) or +z (-1)
  std::vector<double> range_bias_m;  ///< best: the estimated range biases at the end
};

struct TagRunOptions {
  /// Use tag.json's registration.range_bias_m as calibration biases (the oracle run).
  bool oracle_bias = false;
  kernels::TagInsParams<double> ins{};
  /// uwb_robust's range sigma [m]: UwbRobustParams' default (the clean spread plus the per-anchor
  /// biases the filter does not estimate; 0.1, the spread alone, gave 0.26 m 3D on walk1).
  double uwb_robust_range_sigma_m = 0.25;
  /// uwb (the paper's filter): Q per round [m^2] and the range sigma [m] (the paper gives neither;
  /// UwbPaperParams' defaults 0.01 and 0.1).
  double uwb_process_var_m2 = 0.01;
  double uwb_range_sigma_m = 0.1;
};

std::vector<TagEstimateRow> run_tag_uwb_paper(const TagRecording& rec, const TagRunOptions& opt,
                                              TagRunStats& stats);
std::vector<TagEstimateRow> run_tag_uwb_robust(const TagRecording& rec, const TagRunOptions& opt,
                                               TagRunStats& stats);
std::vector<TagEstimateRow> run_tag_best(const TagRecording& rec, const TagRunOptions& opt,
                                         TagRunStats& stats);

/// Sets one TagInsParams member by its name (the members of kernels/tag_ins.hpp without the
/// struct: "acc_noise_m_s2_rthz", ...). False for an unknown name.
bool set_tag_ins_param(kernels::TagInsParams<double>& p, const std::string& name, double value);

struct TagRmse {
  double x = 0, y = 0, z = 0, horizontal = 0, d3 = 0;
  int n = 0;  ///< rows compared
};

/// The error measure above; skip_s is the estimate's start left out, max_gap_s the longest
/// reference gap interpolated across.
TagRmse tag_rmse(const std::vector<TagEstimateRow>& est, const std::vector<TagRefRow>& ref,
                 double skip_s = 5.0, double max_gap_s = 0.2);

/// Writes `t_s,x,y,z,qw,qx,qy,qz`. False with `error` on failure.
bool write_tag_estimate(const std::string& path, const std::vector<TagEstimateRow>& rows,
                        std::string& error);

}  // namespace bracelet::hostsim
