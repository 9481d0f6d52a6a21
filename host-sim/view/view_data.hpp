// What `host-sim view` shows: a run's estimate, the recording's reference, anchors and shoulder,
// read from the files the run commands write, resampled onto the page's frame grid.
//   arm mode  estimate.csv `t_s,ua_x,ua_y,ua_z,fa_x,fa_y,fa_z` (run-recording, run-bundle), the
//             recording folder's anchors.csv, arm.json and reference.csv[.xz] (sim/recording.hpp)
//   tag mode  estimate.csv `t_s,x,y,z,qw,qx,qy,qz` (one free unit), the recording folder's
//             anchors.csv `id,x_m,y_m,z_m` and reference.csv `t_s,x_m,y_m,z_m`
// Positions in the navigation frame [m], quaternions scalar first (unit to navigation frame).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace bracelet::hostsim::view {

enum class ViewMode {
  kArm,  ///< two units: upper arm (point a) and forearm (point b)
  kTag,  ///< one free unit (point a) with its orientation
};
const char* to_string(ViewMode m);

struct ViewAnchor {
  long id = 0;
  Eigen::Vector3d p_nav_m = Eigen::Vector3d::Zero();
};

/// One stream of positions over time: one point (tag) or two (arm) per row. NaN components mark a
/// row without a value (a tag estimate before its filter started).
struct ViewTrack {
  std::vector<double> t_s;
  std::vector<Eigen::Vector3d> a, b;  ///< b empty in tag mode
  std::vector<Eigen::Vector4d> q;     ///< tag estimate only: q_nav_unit per row
};

struct ViewInput {
  ViewMode mode = ViewMode::kArm;
  std::string estimate_path, recording_dir;
  ViewTrack estimate;
  ViewTrack reference;  ///< empty without a recording or without its reference
  std::vector<ViewAnchor> anchors;
  bool has_shoulder = false;  ///< arm mode with arm.json: the nominal shoulder
  Eigen::Vector3d shoulder_nav_m = Eigen::Vector3d::Zero();
};

/// Reads an estimate CSV; its header decides the mode. False with `error` naming file:line and
/// the column on a bad row, an unknown header, non-increasing time or no rows.
bool read_view_estimate(const std::string& path, ViewInput& in, std::string& error);

/// Reads what the page needs from a recording folder, for `in.mode` (set by read_view_estimate):
/// arm mode through sim/recording.hpp's reader (anchors.csv, arm.json, reference.csv[.xz] when
/// there), tag mode anchors.csv and reference.csv (optional). False with `error` naming the file.
bool read_view_recording(const std::string& dir, ViewInput& in, std::string& error);

struct ViewOptions {
  /// Frame rate of the page's grid [Hz]: the estimate held and the reference interpolated at each
  /// frame. 25 Hz plays smoothly and keeps a minute at about 100 kB.
  double rate_hz = 25.0;
  /// At most this many frames: a longer run gets a lower rate (the page stays below ~0.5 MB).
  std::size_t max_frames = 3000;
  /// The reference is interpolated only between rows at most this far apart [s] (a tracking gap
  /// longer than this gives no reference, no error).
  double ref_max_gap_s = 0.2;
  std::string title;
};

/// The page's frames: frame k at t0_s + k dt_s.
struct ViewFrames {
  double t0_s = 0, dt_s = 0;
  std::size_t count = 0;
  /// Per frame the estimate's last row at or before the frame time (held; NaN where that row has
  /// no value), and the reference interpolated at that row's time (NaN where there is none).
  std::vector<Eigen::Vector3d> est_a, est_b, ref_a, ref_b;
  std::vector<Eigen::Vector4d> est_q;
};

ViewFrames make_frames(const ViewInput& in, const ViewOptions& opt);

/// Per-axis RMSE [cm] of the estimate rows (every row, not the frames) against the reference
/// interpolated at their times (ViewOptions::ref_max_gap_s); rows outside the reference's span,
/// across a gap or without a value are left out. samples 0: nothing to compare.
struct ViewRmse {
  double a_cm[3] = {0, 0, 0}, b_cm[3] = {0, 0, 0};
  std::size_t samples = 0;
};
ViewRmse view_rmse(const ViewInput& in, double ref_max_gap_s);

/// Linear interpolation of a reference track at t (false outside its span or across a gap
/// longer than max_gap_s). b is left untouched for a track without b.
bool interpolate_track(const ViewTrack& tr, double t, double max_gap_s, Eigen::Vector3d& a,
                       Eigen::Vector3d& b);

}  // namespace bracelet::hostsim::view
