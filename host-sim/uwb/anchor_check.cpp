#include "uwb/anchor_check.hpp"

#include <cstdio>

#include "bracelet/kernels/uwb_geometry.hpp"

namespace bracelet::hostsim {

AnchorVerdict anchor_geometry_verdict(const std::vector<Eigen::Vector3d>& anchors_nav_m,
                                      const std::string& file, std::string& message) {
  const kernels::UwbGeometryResult<double> g = kernels::uwb_anchor_geometry<double>(
      anchors_nav_m.data(), static_cast<int>(anchors_nav_m.size()));
  message.clear();
  if (g.status == kernels::UwbGeometry::kOk) return AnchorVerdict::kOk;
  char b[200];
  std::snprintf(b, sizeof b,
                " (RMS spread %.3g m along their main axis, %.3g m off their best line, %.3g m off "
                "their best plane): ",
                g.spread_m[0], g.spread_m[1], g.spread_m[2]);
  message = file + ": anchors " + kernels::to_string(g.status) + b +
            kernels::uwb_geometry_meaning(g.status);
  return g.status == kernels::UwbGeometry::kCoplanar ? AnchorVerdict::kWarning
                                                     : AnchorVerdict::kError;
}

bool check_anchor_geometry(const std::vector<Eigen::Vector3d>& anchors_nav_m,
                           const std::string& file, std::string& error) {
  std::string message;
  switch (anchor_geometry_verdict(anchors_nav_m, file, message)) {
    case AnchorVerdict::kOk:
      return true;
    case AnchorVerdict::kWarning:
      std::fprintf(stderr, "warning: %s\n", message.c_str());
      return true;
    case AnchorVerdict::kError:
      break;
  }
  error = message;
  return false;
}

}  // namespace bracelet::hostsim
