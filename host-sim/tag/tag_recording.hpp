// Tag recording folders (one unit: an IMU and a UWB tag), as the isas_walk data is converted:
//
// anchors.csv   id,x_m,y_m,z_m: 3 to 8 anchors, any 16-bit ids (0..65535, unique), finite
//               positions, anchor frame (z up); coincident or collinear anchors are an error
//               (uwb/anchor_check.hpp), coplanar ones a warning.
// imu_tag.csv   t_s,gx,gy,gz,ax,ay,az[,mx,my,mz]: rad/s, m/s^2 specific force[, uT], sensor frame;
//               the magnetometer columns are all three or none. t_s strictly increasing.
// uwb_tag.csv   t_s,anchor,range_m: t_s never decreasing (the ranges of a burst share a time
//               stamp and each is kept as its own measurement), anchor an id of anchors.csv,
//               0 <= range_m <= 1 km.
// reference.csv (optional) t_s,x_m,y_m,z_m: the tag's position, anchor frame; t_s strictly
//               increasing; an empty x/y/z row is a tracking gap (skipped).
// tag.json      (optional) any JSON object; registration.range_bias_m {"ID": bias_m, ...}, when
//               there, must name anchors of anchors.csv with finite numbers (the oracle biases).
//
// Every header must hold exactly the columns above (no duplicates, no unknown ones, any order).
// The first problem is an error naming file:line and the column. Numbers are io/csv.hpp's (strict).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "io/json.hpp"

namespace bracelet::hostsim {

/// Most anchors a tag recording may have (kernels::kUwbMaxAnchors).
inline constexpr int kTagMaxAnchors = 8;
inline constexpr int kTagMinAnchors = 3;

struct TagAnchor {
  int id = 0;  ///< 16-bit anchor id
  Eigen::Vector3d p_nav_m = Eigen::Vector3d::Zero();
};

struct TagImuRow {
  double t_s = 0;
  Eigen::Vector3d gyr_rad_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d acc_m_s2 = Eigen::Vector3d::Zero();
  Eigen::Vector3d mag_uT = Eigen::Vector3d::Zero();  ///< zero when the recording has none
};

struct TagRange {
  double t_s = 0;
  int anchor = 0;  ///< index into TagRecording::anchors (not the id)
  double range_m = 0;
};

struct TagRefRow {
  double t_s = 0;
  Eigen::Vector3d p_nav_m = Eigen::Vector3d::Zero();
};

struct TagRecording {
  std::vector<TagAnchor> anchors;
  std::vector<TagImuRow> imu;
  bool has_mag = false;
  std::vector<TagRange> uwb;
  std::vector<TagRefRow> reference;  ///< empty without reference.csv (has_reference false)
  bool has_reference = false;
  bool has_tag_json = false;
  Json tag_json;  ///< null without tag.json
  /// tag.json's registration.range_bias_m per anchor (index as anchors), when given.
  bool has_range_bias = false;
  std::vector<double> range_bias_m;
};

/// Reads the folder. False with `error` naming file:line and what is wrong.
bool read_tag_recording(const std::string& dir, TagRecording& rec, std::string& error);

/// The index of anchor `id` in rec.anchors, -1 if none.
int tag_anchor_index(const std::vector<TagAnchor>& anchors, int id);

}  // namespace bracelet::hostsim
