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
  /// false for a negative recorded range: no time of flight is negative, the radio erred (the
  /// DS-TWR tag marks such a range implausible); the runs take it as a gap.
  bool valid = true;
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
  std::size_t negative_ranges = 0;         ///< ranges with valid = false
  std::string first_negative;              ///< "file:line" of the first of them
};

/// Parses "YYYY-MM-DD HH:MM:SS[.ffffff]" (or with 'T') as UTC, from 1970 on. False on a malformed
/// string: a field that is not all digits, a day the month does not have (2024-02-31), 24:00,
/// a leap second.
bool parse_iso_utc(const std::string& s, double& unix_s);

/// Reads dir/anchor.yaml, dir/anchor_K.csv (K = 1..number of anchors) and dir/gt.csv (each read
/// bounded, io/text_file.hpp; numbers strict decimal, io/cli.hpp). On failure returns false and
/// sets `error` to "file:line: what was wrong"; an anchor file without rows and coincident or
/// collinear anchors (uwb/anchor_check.hpp) are errors, coplanar anchors a warning on stderr.
bool load_rcv_sequence(const std::string& dir, RcvSequence& out, std::string& error);

/// Reference position at t by linear interpolation between the two bracketing poses, if they are
/// at most max_gap_s apart. False outside the stream or across a longer gap.
bool reference_at(const std::vector<RcvPose>& gt, double t_s, double max_gap_s, Eigen::Vector3d& p);

}  // namespace bracelet::hostsim
