// BROAD's orientation error measure (Laidig et al. 2021; ../shared/data/README.md):
// e = q_est (x) q_ref^-1 in the earth frame; total 2 acos|e_w|, heading 2 atan(|e_z| / |e_w|),
// inclination 2 acos(sqrt(e_w^2 + e_z^2)); RMSE over the samples where `movement` is 1 (all samples
// when there is no movement mask), rows with a NaN reference left out.
#pragma once

#include <cstddef>
#include <vector>

#include <Eigen/Core>

#include "io/imu_recording.hpp"

namespace bracelet::hostsim {

struct OrientationError {
  double total_deg = 0.0;
  double heading_deg = 0.0;
  double inclination_deg = 0.0;
  std::size_t samples = 0;  ///< samples that entered the RMSE
};

/// Per-sample errors [rad] of one estimate against one reference (both body-to-ENU, scalar first).
void orientation_error_rad(const Eigen::Vector4d& q_est, const Eigen::Vector4d& q_ref,
                           double& total, double& heading, double& inclination);

/// RMSE of `q_est` (one per sample of `rec`) against rec's reference. Requires rec.has_reference().
OrientationError broad_rmse(const std::vector<Eigen::Vector4d>& q_est, const ImuRecording& rec);

}  // namespace bracelet::hostsim
