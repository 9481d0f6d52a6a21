#include "uwb/anchor_check.hpp"

#include <cstdio>

#include "bracelet/kernels/uwb_geometry.hpp"

namespace bracelet::hostsim {

AnchorVerdict anchor_geometry_verdict(const std::vector<Eigen::Vector3d>& anchors_nav_m,
                                      const std::string& file, std::string& message) {
  const kernels::UwbGeometryParams<double> p;
  const kernels::UwbGeometryResult<double> g = kernels::uwb_anchor_geometry<double>(
      anchors_nav_m.data(), static_cast<int>(anchors_nav_m.size()), p);
  char b[320];
  std::snprintf(b, sizeof b,
                " (RMS spread %.3g m along their main axis, %.3g m off their best line, %.3g m off "
                "their best plane)",
                g.spread_m[0], g.spread_m[1], g.spread_m[2]);
  const std::string spread = b;
  switch (g.status) {
    case kernels::UwbGeometry::kOk:
      message.clear();
      return AnchorVerdict::kOk;
    case kernels::UwbGeometry::kCoplanar:
      std::snprintf(b, sizeof b,
                    ": the height above their plane is unobservable (known up to its sign, and "
                    "weakly near the plane; less than %.3g m off it counts as coplanar)",
                    p.coplanar_m);
      message = file + ": anchors coplanar" + spread + b;
      return AnchorVerdict::kWarning;
    case kernels::UwbGeometry::kCollinear:
      message = file + ": anchors collinear" + spread +
                ": a tag cannot be localised (turning it about their line keeps every range)";
      return AnchorVerdict::kError;
    case kernels::UwbGeometry::kCoincident:
      message = file + ": anchors coincident" + spread +
                ": a tag cannot be localised (the ranges carry no direction)";
      return AnchorVerdict::kError;
    case kernels::UwbGeometry::kInvalid:
      break;
  }
  message = file + ": no finite anchor positions";
  return AnchorVerdict::kError;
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
