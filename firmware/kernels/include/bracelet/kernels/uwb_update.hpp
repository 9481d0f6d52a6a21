// One shared, hardened scalar Kalman measurement update for the UWB filters (uwb_ekf.hpp).
//
// Every range of every UWB filter goes through joseph_update(): gain, state correction, Joseph-form
// covariance update P+ = (I - K h) P (I - K h)^T + K R K^T, symmetrisation, and a finiteness / sign
// check of the result. If anything is wrong (S <= 0, a non-finite value, a negative variance) the
// state and covariance are left exactly as they were and the caller is told why.
// Gating and robust weighting are decided before the call (gate_and_weight()), so the update itself
// has a single job. Pure: no heap, no I/O, no exceptions; works for double, float and fx::Fixed<F>.
#pragma once

#include <cstdint>

#include <Eigen/Core>

#include "bracelet/kernels/scalar.hpp"

namespace bracelet::kernels {

template <typename T, int N>
using VecN = Eigen::Matrix<T, N, 1>;
template <typename T, int N>
using RowN = Eigen::Matrix<T, 1, N>;
template <typename T, int N>
using MatN = Eigen::Matrix<T, N, N>;

/// Outcome of one scalar measurement (a range).
enum class UwbUpdateStatus : std::uint8_t {
  kApplied,         ///< state and covariance corrected (possibly with a down-weighted R)
  kRejectedGate,    ///< innovation failed the chi-square gate or the absolute bound: not used
  kInvalidModel,    ///< the measurement model was not valid (degenerate geometry, non-finite input)
  kNumericalFault,  ///< S <= 0 or a non-finite / negative-variance result: update rolled back
  kNotInitialised,  ///< the filter had no state yet (range buffered for initialisation)
};

/// Diagnostics of one scalar measurement, as filterpy exposes y, S and the Mahalanobis distance.
template <typename T>
struct UwbUpdateDiag {
  T innovation_m = T(0);       ///< y = z - h(x) [m]
  T innovation_var_m2 = T(0);  ///< S = H P H^T + R (nominal R) [m^2]
  T test_ratio = T(0);         ///< |y| / sqrt(gate_chi2 S): > 1 means outside the gate [-]
  T weight = T(1);             ///< robust weight w in (0, 1]; the update used R / w [-]
  bool rejected = false;       ///< true when the measurement was not used
  UwbUpdateStatus status = UwbUpdateStatus::kInvalidModel;
};

/// Scalar Joseph-form update. h is the 1 x N Jacobian, y the innovation, r the (effective)
/// measurement variance. Returns kApplied or kNumericalFault (then x and P are unchanged).
template <typename T, int N>
inline UwbUpdateStatus joseph_update(VecN<T, N>& x, MatN<T, N>& P, const RowN<T, N>& h, T y, T r) {
  if (!is_finite(y) || !is_finite(r) || !(r > T(0)) || !all_finite(h)) {
    return UwbUpdateStatus::kNumericalFault;
  }
  const VecN<T, N> ph = P * h.transpose();
  const T s = (h * ph)(0) + r;
  if (!(s > T(0)) || !is_finite(s)) return UwbUpdateStatus::kNumericalFault;
  const VecN<T, N> k = ph / s;
  const VecN<T, N> x_new = x + k * y;
  const MatN<T, N> a = MatN<T, N>::Identity() - k * h;
  const MatN<T, N> p_joseph = a * P * a.transpose() + (k * r) * k.transpose();
  const MatN<T, N> p_new = (p_joseph + p_joseph.transpose()) * T(0.5);  // symmetrise (no aliasing)
  if (!all_finite(x_new) || !all_finite(p_new)) return UwbUpdateStatus::kNumericalFault;
  for (int i = 0; i < N; ++i) {
    if (p_new(i, i) < T(0)) return UwbUpdateStatus::kNumericalFault;
  }
  x = x_new;
  P = p_new;
  return UwbUpdateStatus::kApplied;
}

/// Chi-square gate plus Huber-type down-weighting of one scalar innovation.
/// e = |y| / sqrt(S) is the normalised innovation. Rejected when e^2 > gate_chi2 or |y| >
/// max_abs_m. Accepted with weight w = 1 when e <= huber_k, else w = huber_k / e (R is inflated to
/// R / w: the Huber M-estimator's influence, bounded at huber_k sigma). Comparisons are done on |y|
/// and sqrt(.) rather than squares so that fixed point does not overflow on a 100 m outlier.
template <typename T>
inline void gate_and_weight(T y, T s, T gate_chi2, T huber_k, T max_abs_m, UwbUpdateDiag<T>& d) {
  using std::abs;
  d.innovation_m = y;
  d.innovation_var_m2 = s;
  const T ay = abs(y);
  const T sd = sqrt_of(s);
  const T gate = sqrt_of(gate_chi2) * sd;
  d.test_ratio = gate > T(0) ? ay / gate : T(0);
  if (!(s > T(0)) || !is_finite(y) || ay > gate || ay > max_abs_m) {
    d.rejected = true;
    d.weight = T(0);
    d.status = UwbUpdateStatus::kRejectedGate;
    return;
  }
  const T kd = huber_k * sd;
  d.weight = (ay > kd && ay > T(0)) ? kd / ay : T(1);
  d.rejected = false;
}

}  // namespace bracelet::kernels
