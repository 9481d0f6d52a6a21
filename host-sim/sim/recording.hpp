// Sensor-level recordings: one folder with these files.
//
// anchors.csv: id,x_m,y_m,z_m (ids 1..4; anchor frame = navigation frame, ENU).
//
// arm.json: shoulder_nominal_m [x,y,z], upper_arm_length_m, forearm_length_m,
// units.{upper_arm,forearm}.{offset_m,tag_offset_m} (other keys ignored); optional still_s (the
// still start's length [s]) and elbow_axis_ua / pronation_axis_fa (the elbow's axes in the unit
// frames, priors).
//
// imu_upper_arm.csv, imu_forearm.csv: t_s,gx,gy,gz,ax,ay,az,mx,my,mz (rad/s, m/s^2 specific
// force, uT; sensor frame).
//
// uwb_upper_arm.csv, uwb_forearm.csv: t_s,anchor,range_m (time order).
//
// reference.csv (optional): t_s, ua_x..ua_z, ua_qw..ua_qz, fa_x..fa_z, fa_qw..fa_qz (more columns
// ignored).
//
// The reader checks every row and names file:line and column on the first problem.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "bracelet/kernels/arm_model.hpp"
#include "io/json.hpp"

namespace bracelet::hostsim {

struct RecAnchor {
  int id = 0;
  Eigen::Vector3d p_nav_m = Eigen::Vector3d::Zero();
};

struct RecImuRow {
  double t_s = 0;
  Eigen::Vector3d gyr_rad_s, acc_m_s2, mag_uT;
};

struct RecRangeRow {
  double t_s = 0;
  int anchor = 0;  ///< anchor id (1..4)
  double range_m = 0;
};

struct RecRefRow {
  double t_s = 0;
  Eigen::Vector3d p_ua_m, p_fa_m;      ///< unit positions, navigation frame
  Eigen::Vector4d q_nav_ua, q_nav_fa;  ///< unit orientations, scalar first
};

struct Recording {
  std::vector<RecAnchor> anchors;
  kernels::ArmParams<double> arm;  ///< shoulder_nav_m = shoulder_nominal_m
  std::vector<RecImuRow> imu_ua, imu_fa;
  std::vector<RecRangeRow> uwb_ua, uwb_fa;
  std::vector<RecRefRow> reference;  ///< empty without reference.csv
  /// arm.json's optional elbow axes (unit vectors in the unit frames: the flexion axis in the
  /// upper-arm unit's, the pronation axis in the forearm unit's): priors for the filters that
  /// estimate them, not a truth. has_axes false when arm.json gives none.
  bool has_axes = false;
  Eigen::Vector3d elbow_axis_ua = Eigen::Vector3d::UnitX();
  Eigen::Vector3d pronation_axis_fa = Eigen::Vector3d::UnitZ();
  /// Extra arm.json members (the simulator writes profile, seed, motion, settings); an object or
  /// null.
  Json arm_extra;
};

/// Writes the folder (created if missing). False with `error` set on failure.
bool write_recording(const std::string& dir, const Recording& rec, std::string& error);
/// Writes anchors.csv, arm.json and (if any) reference.csv.xz only: a bundled node trace's folder
/// (the IMU and UWB streams are in the trace).
bool write_recording_meta(const std::string& dir, const Recording& rec, std::string& error);

/// Reads the folder. False with `error` naming file:line and what is wrong. reference.csv may also
/// be xz-compressed as reference.csv.xz (io/text_file.hpp).
bool read_recording(const std::string& dir, Recording& rec, std::string& error);
/// Only anchors.csv, arm.json and the reference if there (a bundled node trace's folder).
bool read_recording_meta(const std::string& dir, Recording& rec, std::string& error);
/// Reads reference.csv or reference.csv.xz into rec.reference when one is there.
bool read_reference_if_there(const std::string& dir, Recording& rec, std::string& error);

/// The two IMU streams must have the same, non-zero number of rows at the same times (within 1 us),
/// as the arm methods step both units per tick. False with `error` naming the first bad row.
bool check_imu_streams_paired(const Recording& rec, std::string& error);

enum class ImuField { kGyr, kAcc, kMag };

/// Mean of one IMU field over the first `window_s` seconds of `rows` (at least the first row): the
/// still start used for the initial orientation and the gyro bias. Zero for no rows.
Eigen::Vector3d imu_start_mean(const std::vector<RecImuRow>& rows, double window_s, ImuField field);

}  // namespace bracelet::hostsim
