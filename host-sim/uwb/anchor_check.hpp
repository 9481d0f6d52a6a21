// The anchor geometry check (kernels/uwb_geometry.hpp) for host-sim's readers of anchor positions
// (recording folders' anchors.csv, rcv_uwb's anchor.yaml): coincident or collinear anchors cannot
// localise a tag (an error naming the file), coplanar ones leave the height unobservable (a
// warning naming the file; the run goes on).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

namespace bracelet::hostsim {

enum class AnchorVerdict { kOk, kWarning, kError };

/// The verdict on anchor positions read from `file`; `message` (for a warning or an error) names
/// the file, the class and the spreads: "FILE: anchors collinear (RMS spread ...): ...".
AnchorVerdict anchor_geometry_verdict(const std::vector<Eigen::Vector3d>& anchors_nav_m,
                                      const std::string& file, std::string& message);

/// What the readers call: false with `error` for coincident or collinear anchors; a coplanar set
/// is printed as "warning: MESSAGE" on stderr and passes.
bool check_anchor_geometry(const std::vector<Eigen::Vector3d>& anchors_nav_m,
                           const std::string& file, std::string& error);

}  // namespace bracelet::hostsim
