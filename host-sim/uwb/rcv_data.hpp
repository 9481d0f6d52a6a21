// The rcv_uwb recordings (../shared/data/rcv_uwb/sequenceK): anchors, TWR ranges with the tag's
// reference position at each range, and the optical reference pose stream.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

namespace bracelet::hostsim {

/// One TWR range as recorded.
struct RcvRange {
  double t_s = 0.0;           ///< UNIX time [s]; the file's ISO date-time read as UTC
  int anchor = 0;             ///< 0-based anchor index (file anchor_{anchor+1}.csv)
  int address = 0;            ///< the anchor's radio address in the file
  double range_m = 0.0;       ///< recorded range [m]
  double rx_power_dbm = 0.0;  ///< receive power [dBm]
  Eigen::Vector3d p_ref_m{};  ///< the tag's reference position at this range [m]
  std::string where;          ///< "file:line" of the row, for messages
};

/// One pose of the optical reference stream.
struct RcvPose {
  double t_s = 0.0;          ///< UNIX time [s]
  Eigen::Vector3d p_m{};     ///< position [m]
  Eigen::Vector4d q_xyzw{};  ///< orientation as in the file, x y z w
};

struct RcvSequence {
  std::string dir;
  std::vector<Eigen::Vector3d> anchors_m;  ///< anchor positions, anchor.yaml order (anchor1, ...)
  std::vector<RcvRange> ranges;            ///< all anchors, merged, sorted by time (stable)
  std::vector<RcvPose> gt;                 ///< sorted by time
};

/// Parses "YYYY-MM-DD HH:MM:SS[.ffffff]" (or with 'T') as UTC. False on a malformed string.
bool parse_iso_utc(const std::string& s, double& unix_s);

/// Reads dir/anchor.yaml, dir/anchor_K.csv (K = 1..number of anchors) and dir/gt.csv.
/// On failure returns false and sets `error` to "file:line: what was wrong".
bool load_rcv_sequence(const std::string& dir, RcvSequence& out, std::string& error);

/// Reference position at t by linear interpolation between the two bracketing poses, if they are
/// at most max_gap_s apart. False outside the stream or across a longer gap.
bool reference_at(const std::vector<RcvPose>& gt, double t_s, double max_gap_s, Eigen::Vector3d& p);

}  // namespace bracelet::hostsim
