// UWB range measurement model: one anchor, one range (paper eq. 23-24).
//
//   z = |p - a| + b + v,   v ~ N(0, sigma_r^2)
//   H = d z / d p = (p - a)^T / |p - a|           (eq. 24: the unit vector from the anchor to the
//   tag)
//
// a: anchor position in the navigation frame [m]; b: the anchor's range bias [m] (calibration data,
// 0 in the paper's filter). The model returns prediction, H, R and validity (one
// measurement model per small unit). Degenerate case: a tag at (or within min_distance_m of) the
// anchor has no defined direction, so the model is declared invalid and the range is not used; it
// never divides by zero. Pure: no heap, no I/O, no exceptions.
#pragma once

#include <Eigen/Core>

#include "bracelet/kernels/scalar.hpp"

namespace bracelet::kernels {

/// One UWB anchor as calibration data.
template <typename T>
struct UwbAnchor {
  Vec3<T> p_nav_m = Vec3<T>::Zero();  ///< anchor antenna position, navigation frame [m]
  T range_bias_m = T(0);              ///< additive range bias b of this anchor's link [m]
};

template <typename T>
struct UwbRangePrediction {
  T range_m = T(0);                  ///< predicted range |p - a| + b [m]
  Eigen::Matrix<T, 1, 3> H_range_p;  ///< d range / d p [-] (unit vector, eq. 24)
  T variance_m2 = T(0);              ///< R = sigma_r^2 [m^2]
  bool valid = false;                ///< false: degenerate geometry or non-finite input, do not use
};

/// The range model of eq. 23-24 at position p_nav_m.
template <typename T>
inline UwbRangePrediction<T> predict_range(const Vec3<T>& p_nav_m, const UwbAnchor<T>& anchor,
                                           T sigma_range_m, T min_distance_m) {
  UwbRangePrediction<T> out;
  out.H_range_p.setZero();
  const Vec3<T> d = p_nav_m - anchor.p_nav_m;
  if (!all_finite(d) || !is_finite(anchor.range_bias_m)) return out;
  const T dist = norm(d);
  if (!(dist > min_distance_m) || !(dist > T(0))) return out;  // tag at the anchor
  out.range_m = dist + anchor.range_bias_m;                    // eq. 23
  out.H_range_p = (d / dist).transpose();                      // eq. 24
  out.variance_m2 = sigma_range_m * sigma_range_m;
  out.valid = true;
  return out;
}

/// Received-power dependence of the range noise (a per-range sigma): weak links are noisier.
/// scale = 1 + (ref_dbm - rx_power_dbm) / db_per_sigma, clamped to [min_scale, max_scale]; the
/// filter then uses sigma * scale. Linear in dB (no exp: fixed point friendly). db_per_sigma <= 0
/// turns it off (scale 1). On rcv_uwb the range spread about each anchor's mean grows from
/// ~0.04-0.11 m at -68 dBm to ~0.10-0.19 m at -84 dBm in all three sequences
/// (host-sim/uwb/README.md).
template <typename T>
struct UwbRxPowerSigmaParams {
  T ref_dbm = T(-70);     ///< power at which the scale is 1 [dBm]
  T db_per_sigma = T(0);  ///< dB of power loss per +1 of scale [dB]; <= 0: off
  T min_scale = T(0.7);   ///< [-]
  T max_scale = T(3);     ///< [-]
};

template <typename T>
inline T uwb_sigma_scale_from_rx_power(T rx_power_dbm, const UwbRxPowerSigmaParams<T>& p) {
  if (!(p.db_per_sigma > T(0)) || !is_finite(rx_power_dbm)) return T(1);
  T s = T(1) + (p.ref_dbm - rx_power_dbm) / p.db_per_sigma;
  if (s < p.min_scale) s = p.min_scale;
  if (s > p.max_scale) s = p.max_scale;
  return s;
}

}  // namespace bracelet::kernels
