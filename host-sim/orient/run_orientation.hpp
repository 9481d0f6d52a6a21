// Runs an orientation filter over a whole recording, in double, float or fixed point.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "bracelet/kernels/orient_eskf.hpp"
#include "io/imu_recording.hpp"

namespace bracelet::hostsim {

enum class FilterKind {
  kMadgwickEuler,
  kMadgwickRk4,
  kBest,  ///< the project's own filter, kernels::OrientEskf (orient_eskf.hpp)
};
enum class ScalarKind { kDouble, kFloat, kFixed };

/// Parses "madgwick-euler" / "madgwick-rk4" / "best" and "double" / "float" / "fixed"; false if
/// unknown.
bool parse_filter(const std::string& s, FilterKind& out);
bool parse_scalar(const std::string& s, ScalarKind& out);
const char* to_string(FilterKind f);
const char* to_string(ScalarKind s);

struct OrientOptions {
  FilterKind filter = FilterKind::kMadgwickRk4;
  ScalarKind scalar = ScalarKind::kDouble;
  double beta_rad_s = -1.0;  ///< < 0: the filter's default (MadgwickParams)
  bool use_magnetometer = true;
  /// FilterKind::kBest only: overrides of OrientEskfParams as "name=value,name=value" (names as in
  /// orient_eskf.hpp, SI units). Empty: the defaults.
  std::string best_params;
};

/// Checks a best_params string; false with `error` naming the bad item.
bool check_best_params(const std::string& s, std::string& error);
/// Applies a best_params string to `p` (the Python module's OrientEskf takes its settings so);
/// false with `error` naming the bad item.
bool apply_best_params(const std::string& s, kernels::OrientEskfParams<double>& p,
                       std::string& error);

struct OrientResult {
  std::vector<Eigen::Vector4d> q_nav_body;  ///< one per input sample
  std::size_t init_sample = 0;              ///< sample whose acc/mag gave the initial orientation
  std::size_t skipped_gyr = 0;              ///< samples with a non-finite gyro (not propagated)
  std::size_t skipped_acc = 0;              ///< samples whose gravity correction was skipped
  std::size_t skipped_mag = 0;              ///< samples whose magnetic correction was skipped
  bool initialised = false;                 ///< false: no sample had a usable acc (and mag)
};

/// Runs the filter at the recording's own rate. The initial orientation comes from the first sample
/// with a finite, non-zero accelerometer (and magnetometer, 9D); samples before it get that
/// orientation too. Non-finite samples never reach the filter state (the kernel skips the affected
/// step).
OrientResult run_orientation(const ImuRecording& rec, const OrientOptions& opt);

}  // namespace bracelet::hostsim
