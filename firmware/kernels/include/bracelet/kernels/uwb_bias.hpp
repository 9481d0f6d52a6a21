// Per-anchor UWB range bias estimated from a static or reference segment.
//
// Every range of the segment is compared with the distance from the anchor to the known tag
// position (a surveyed static point, or the optical reference at the range's time):
// r = range - |p_ref - a|. Residuals with |r| > max_abs_residual_m are outliers (NLOS, the 100 m
// glitches of real DW1000 logs) and only counted; the bias is the mean of the others. The result is
// calibration data: it goes into UwbAnchor::range_bias_m. Pure: no heap, no I/O, no exceptions.
#pragma once

#include <cstdint>

#include "bracelet/kernels/scalar.hpp"

namespace bracelet::kernels {

template <typename T>
struct UwbBiasEstimator {
  /// Residuals beyond this are not averaged [m]. Default 1 m: the real bias is ~0.2-0.3 m.
  T max_abs_residual_m = T(1);
  T sum_m = T(0);
  std::int32_t used = 0;
  std::int32_t outliers = 0;

  void add(T range_m, const Vec3<T>& p_tag_nav_m, const Vec3<T>& p_anchor_nav_m) {
    using std::abs;
    const T r = range_m - norm(Vec3<T>(p_tag_nav_m - p_anchor_nav_m));
    if (!is_finite(r) || abs(r) > max_abs_residual_m) {
      ++outliers;
      return;
    }
    sum_m += r;
    ++used;
  }
  bool valid() const { return used > 0; }
  /// Mean residual of the accepted ranges [m]; 0 when none was accepted.
  T bias_m() const { return used > 0 ? sum_m / T(used) : T(0); }
};

}  // namespace bracelet::kernels
