// Anchor geometry: whether a set of UWB anchors can fix a tag position in three dimensions.
//
// The figure is the spread of the anchors about their centroid c along the three principal axes:
// spread_m[k] = sqrt(lambda_k), lambda_0 >= lambda_1 >= lambda_2 the eigenvalues of the scatter
// matrix (1/n) sum (a_i - c)(a_i - c)^T. spread_m[0] is the RMS distance of the anchors from their
// centroid along the main axis, spread_m[1] their RMS distance from the best-fit line (in the
// plane), spread_m[2] their RMS distance from the best-fit plane.
//   coincident  spread_m[0] < coincident_m: all anchors at one point, ranges say nothing of
//               direction;
//   collinear   spread_m[1] < collinear_m: any rotation of the tag about the line leaves every
//               range unchanged, the position is ambiguous on a circle;
//   coplanar    spread_m[2] < coplanar_m: the mirror image through the plane fits the ranges as
//               well, the height above the plane is known only up to its sign and is weak near it.
// Coincident and collinear anchors cannot localise a tag; coplanar ones can horizontally.
// Floating point only (the scatter of room-sized coordinates does not fit fixed point). Pure: no
// heap, no I/O, no exceptions.
#pragma once

#include <cmath>
#include <cstdint>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include "bracelet/kernels/scalar.hpp"

namespace bracelet::kernels {

enum class UwbGeometry : std::uint8_t {
  kOk = 0,
  kCoplanar,    ///< spread from the best-fit plane below coplanar_m: height unobservable
  kCollinear,   ///< spread from the best-fit line below collinear_m
  kCoincident,  ///< all anchors within coincident_m of their centroid
  kInvalid,     ///< no anchors, or a non-finite coordinate
};

constexpr const char* to_string(UwbGeometry g) {
  switch (g) {
    case UwbGeometry::kOk:
      return "ok";
    case UwbGeometry::kCoplanar:
      return "coplanar";
    case UwbGeometry::kCollinear:
      return "collinear";
    case UwbGeometry::kCoincident:
      return "coincident";
    case UwbGeometry::kInvalid:
      return "invalid";
  }
  return "unknown";
}

/// What a class means for localisation, for messages ("" for kOk).
constexpr const char* uwb_geometry_meaning(UwbGeometry g) {
  switch (g) {
    case UwbGeometry::kOk:
      return "";
    case UwbGeometry::kCoplanar:
      return "the height above their plane is unobservable (known up to its sign, and weakly near "
             "the plane)";
    case UwbGeometry::kCollinear:
      return "a tag cannot be localised (turning it about their line keeps every range)";
    case UwbGeometry::kCoincident:
      return "a tag cannot be localised (the ranges carry no direction)";
    case UwbGeometry::kInvalid:
      return "no finite anchor positions";
  }
  return "";
}

/// Thresholds on the RMS spreads [m].
template <typename T>
struct UwbGeometryParams {
  /// All anchors within this of one point: coincident. 1 cm, the survey accuracy of a position.
  T coincident_m = T(0.01);
  /// Within this of one line: collinear. 1 cm, the same survey accuracy.
  T collinear_m = T(0.01);
  /// Within this of one plane: coplanar. 0.1 m, the order of a DS-TWR range's noise: a smaller
  /// height spread gives the height little more than the sign ambiguity.
  T coplanar_m = T(0.1);
};

template <typename T>
struct UwbGeometryResult {
  UwbGeometry status = UwbGeometry::kInvalid;
  /// RMS spread along the principal axes, largest first [m] (see the top of the file).
  T spread_m[3] = {T(0), T(0), T(0)};
  /// Unit normal of the best-fit plane (the axis of spread_m[2]), navigation frame.
  Vec3<T> plane_normal_nav = Vec3<T>(T(0), T(0), T(1));
};

/// Classifies `n` anchor positions (navigation frame [m]); the most degenerate class applies.
template <typename T>
UwbGeometryResult<T> uwb_anchor_geometry(const Vec3<T>* anchors_nav_m, int n,
                                         const UwbGeometryParams<T>& p = UwbGeometryParams<T>{}) {
  UwbGeometryResult<T> r;
  if (anchors_nav_m == nullptr || n <= 0) return r;
  Vec3<T> c = Vec3<T>::Zero();
  for (int i = 0; i < n; ++i) {
    if (!all_finite(anchors_nav_m[i])) return r;
    c += anchors_nav_m[i];
  }
  c /= T(n);
  Mat3<T> s = Mat3<T>::Zero();
  for (int i = 0; i < n; ++i) {
    const Vec3<T> d = anchors_nav_m[i] - c;
    s += d * d.transpose();
  }
  s /= T(n);
  // Closed form for 3 x 3 (no iteration, no heap); eigenvalues in increasing order.
  Eigen::SelfAdjointEigenSolver<Mat3<T>> es;
  es.computeDirect(s);
  for (int k = 0; k < 3; ++k) {
    const T lambda = es.eigenvalues()(2 - k);
    r.spread_m[k] = lambda > T(0) ? T(std::sqrt(lambda)) : T(0);
  }
  r.plane_normal_nav = es.eigenvectors().col(0);
  if (r.spread_m[0] < p.coincident_m) {
    r.status = UwbGeometry::kCoincident;
  } else if (r.spread_m[1] < p.collinear_m) {
    r.status = UwbGeometry::kCollinear;
  } else if (r.spread_m[2] < p.coplanar_m) {
    r.status = UwbGeometry::kCoplanar;
  } else {
    r.status = UwbGeometry::kOk;
  }
  return r;
}

}  // namespace bracelet::kernels
