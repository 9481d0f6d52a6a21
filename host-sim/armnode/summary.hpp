// Results of the arm node runs: per-axis RMSE rows (the summary.json schema), the tables
// shaped like the paper's Tables 1 and 3, the reference trajectory CSV and the SVG plots.
#pragma once

#include <string>
#include <vector>

#include "armnode/node_runner.hpp"

namespace bracelet::hostsim::armnode {

/// One row of summary.json: {"motion", "unit", "method", "axis", "rmse_cm"}.
struct RmseRow {
  int motion = 0;      ///< 1-3 (0: not a paper motion)
  std::string unit;    ///< "forearm" | "upper_arm"
  std::string method;  ///< imu_euler, imu_rk4, uwb, imu_uwb, imu_uwb_corrected, best
  char axis = 'x';
  double rmse_cm = 0;
  /// imu_euler/imu_rk4 run with OrientEskf in Madgwick's place: "best" (summary.json key
  /// "orient_filter"); empty for the default, Madgwick (no key).
  std::string orient_filter;
  /// `best` run with settings changed by --best-set: "NAME=VALUE,..." as given (summary.json key
  /// "best_settings"); empty for the defaults (no key).
  std::string best_settings;
};

/// Appends the six rows (2 units x 3 axes) of one run against the recording's reference.
/// `orient_filter`, `best_settings`: RmseRow's of the rows.
bool rmse_rows(const Recording& rec, const NodeRunOutput& out, int motion,
               const std::string& method, std::vector<RmseRow>& rows, std::string& error,
               const std::string& orient_filter = std::string(),
               const std::string& best_settings = std::string());
bool write_summary_json(const std::string& path, const std::vector<RmseRow>& rows,
                        std::string& error);
/// The rows of one run: "unit x y z".
void print_rmse_rows(const std::vector<RmseRow>& rows);
/// Per unit, per motion: the methods as rows, x/y/z RMSE [cm] as columns (Tables 1 and 3), and
/// whether each IMU/UWB method is below both IMU-only methods on every axis (the paper's claim).
void print_paper_tables(const std::vector<RmseRow>& rows);

/// `t_s,ua_x,ua_y,ua_z,fa_x,fa_y,fa_z` of the reference.
bool write_reference_csv(const std::string& path, const Recording& rec, std::string& error);

struct PlotRun {
  std::string method;
  sim::ArmEstimate estimate;
};
/// DIR/forearm.svg and DIR/upper_arm.svg: x, y, z of every run against the reference.
bool write_position_plots(const std::string& dir, int motion, const Recording& rec,
                          const std::vector<PlotRun>& runs, std::string& error);

}  // namespace bracelet::hostsim::armnode
