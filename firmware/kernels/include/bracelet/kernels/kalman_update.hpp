// The hardened scalar Kalman measurement update shared by every filter that runs one: the UWB
// filters (uwb_ekf.hpp) and the arm filter (arm_fusion.hpp).
//
// Every scalar measurement goes through one of the updates below: gain, state correction, the
// Joseph-form covariance P+ = (I - K h) P (I - K h)^T + K R K^T (or the form it reduces to with the
// optimal gain), symmetrisation, and a finiteness / sign check of the result. If anything is wrong
// (S <= 0, a non-finite value, a negative variance) the state and covariance are left exactly as
// they were and the caller is told why.
// Gating and robust weighting are decided before the call (gate_and_weight()), so the update itself
// has a single job. Pure: no heap, no I/O, no exceptions; works for double, float and fx::Fixed<F>.
#pragma once

#include <cstddef>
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

/// Outcome of one scalar measurement.
enum class UpdateStatus : std::uint8_t {
  kApplied,         ///< state and covariance corrected (possibly with a down-weighted R)
  kRejectedGate,    ///< innovation failed the chi-square gate or the absolute bound: not used
  kInvalidModel,    ///< the measurement model was not valid (degenerate geometry, non-finite input)
  kNumericalFault,  ///< S <= 0 or a non-finite / negative-variance result: update rolled back
  kNotInitialised,  ///< the filter had no state yet (a UWB range buffered for initialisation)
};

/// Diagnostics of one scalar measurement, as filterpy exposes y, S and the Mahalanobis distance.
/// In the measurement's own unit (a range: m and m^2).
template <typename T>
struct ScalarUpdateDiag {
  T innovation = T(0);      ///< y = z - h(x)
  T innovation_var = T(0);  ///< S = H P H^T + R (nominal R)
  T test_ratio = T(0);      ///< |y| / sqrt(gate_chi2 S): > 1 means outside the gate [-]
  T weight = T(1);          ///< robust weight w in (0, 1]; the update used R / w [-]
  bool rejected = false;    ///< true when the measurement was not used
  UpdateStatus status = UpdateStatus::kInvalidModel;
};

/// Scalar Joseph-form update. h is the 1 x N Jacobian, y the innovation, r the (effective)
/// measurement variance. Returns kApplied or kNumericalFault (then x and P are unchanged).
template <typename T, int N>
inline UpdateStatus joseph_update(VecN<T, N>& x, MatN<T, N>& P, const RowN<T, N>& h, T y, T r) {
  if (!is_finite(y) || !is_finite(r) || !(r > T(0)) || !all_finite(h)) {
    return UpdateStatus::kNumericalFault;
  }
  const VecN<T, N> ph = P * h.transpose();
  const T s = (h * ph)(0) + r;
  if (!(s > T(0)) || !is_finite(s)) return UpdateStatus::kNumericalFault;
  const VecN<T, N> k = ph / s;
  const VecN<T, N> x_new = x + k * y;
  const MatN<T, N> a = MatN<T, N>::Identity() - k * h;
  const MatN<T, N> p_joseph = a * P * a.transpose() + (k * r) * k.transpose();
  const MatN<T, N> p_new = (p_joseph + p_joseph.transpose()) * T(0.5);  // symmetrise (no aliasing)
  if (!all_finite(x_new) || !all_finite(p_new)) return UpdateStatus::kNumericalFault;
  for (int i = 0; i < N; ++i) {
    if (p_new(i, i) < T(0)) return UpdateStatus::kNumericalFault;
  }
  x = x_new;
  P = p_new;
  return UpdateStatus::kApplied;
}

/// The scalar update as the filters run it (O(N nnz + N^2 / 2) with the caller's part): with the
/// optimal gain k = P h^T / s the Joseph form reduces exactly to P+ = P - k (P h^T)^T, because
/// (I - k h) P h^T = k r, so the Joseph form's last two terms cancel. `ph` = P h^T and `s` =
/// h P h^T + r are the caller's (computed once for the gate, over h's non-zeros). P+ is evaluated
/// on the upper triangle and mirrored (exactly symmetric); every new diagonal element is checked
/// (finite, non-negative) before anything is written, so a fault leaves dx and P untouched.
/// Agrees with joseph_update to rounding (tests/kernels/test_kalman_update.cpp).
/// n_active < N: the states from n_active on are held (their rows and columns of P are zero, so
/// their gain is zero) and the update runs on the leading n_active x n_active block only; a
/// non-zero ph there is a fault.
template <typename T, int N>
inline UpdateStatus rank1_update(VecN<T, N>& dx, MatN<T, N>& P, const VecN<T, N>& ph, T s, T y,
                                 int n_active = N) {
  if (!is_finite(y) || !is_finite(s) || !(s > T(0))) return UpdateStatus::kNumericalFault;
  const int n = n_active < 0 ? 0 : (n_active > N ? N : n_active);
  for (int i = n; i < N; ++i) {
    if (ph(i) != T(0)) return UpdateStatus::kNumericalFault;  // a held state (also not NaN)
  }
  // The gain and the new dx over the active states only (held: zero gain, dx unchanged).
  VecN<T, N> k;
  VecN<T, N> dx_new = dx;
  for (int i = 0; i < n; ++i) {
    k(i) = ph(i) / s;
    dx_new(i) += k(i) * y;
    const T d = P(i, i) - k(i) * ph(i);
    if (!is_finite(k(i)) || !is_finite(dx_new(i)) || !is_finite(d) || d < T(0)) {
      return UpdateStatus::kNumericalFault;
    }
  }
  // Column j of the upper triangle, then its mirror into row j; unrolled by four (the MCU's
  // loop overhead was a third of the update), the arithmetic unchanged.
  T* const p0 = P.data();  // column-major
  const T* const kd = k.data();
  for (int j = 0; j < n; ++j) {
    const T phj = ph(j);
    T* const col = p0 + static_cast<std::ptrdiff_t>(j) * N;
    int i = 0;
    for (; i + 4 <= j + 1; i += 4) {
      col[i] -= kd[i] * phj;
      col[i + 1] -= kd[i + 1] * phj;
      col[i + 2] -= kd[i + 2] * phj;
      col[i + 3] -= kd[i + 3] * phj;
    }
    for (; i <= j; ++i) col[i] -= kd[i] * phj;
    T* const row = p0 + j;  // P(j, i) = row[i * N]
    i = 0;
    for (; i + 4 <= j; i += 4) {
      row[static_cast<std::ptrdiff_t>(i) * N] = col[i];
      row[static_cast<std::ptrdiff_t>(i + 1) * N] = col[i + 1];
      row[static_cast<std::ptrdiff_t>(i + 2) * N] = col[i + 2];
      row[static_cast<std::ptrdiff_t>(i + 3) * N] = col[i + 3];
    }
    for (; i < j; ++i) row[static_cast<std::ptrdiff_t>(i) * N] = col[i];
  }
  dx = dx_new;
  return UpdateStatus::kApplied;
}

/// The Schmidt (consider) scalar update: only the leading m states are corrected; the others are
/// "considered" (their gain is held at zero: a pseudo-measurement whose own model error must not
/// reach them, such as a joint constraint and the gyro biases). With the gain k = P h^T / s on
/// the first m states and 0 beyond, the Joseph form (I - k h) P (I - k h)^T + k r k^T, exact for
/// any gain, is P - k ph^T - ph k^T + s k k^T: the leading block becomes P - ph ph^T / s, the
/// rows 0..m-1 outside it P - k ph^T (and the columns mirrored), the rest is unchanged. O(m N).
/// New diagonal elements are checked first (finite, non-negative): a fault changes nothing.
template <typename T, int N>
inline UpdateStatus consider_update(VecN<T, N>& dx, MatN<T, N>& P, const VecN<T, N>& ph, T s, T y,
                                    int m, int n_active = N) {
  if (!is_finite(y) || !is_finite(s) || !(s > T(0))) return UpdateStatus::kNumericalFault;
  const int n = n_active < 0 ? 0 : (n_active > N ? N : n_active);
  const int mm = m < 0 ? 0 : (m > n ? n : m);
  T k[N > 0 ? N : 1];
  for (int i = 0; i < mm; ++i) {
    k[i] = ph(i) / s;
    const T d = P(i, i) - k[i] * ph(i);
    if (!is_finite(k[i]) || !is_finite(T(dx(i) + k[i] * y)) || !is_finite(d) || d < T(0))
      return UpdateStatus::kNumericalFault;
  }
  for (int i = 0; i < mm; ++i) dx(i) += k[i] * y;
  // Leading block (upper triangle, mirrored): P - k ph^T, symmetric as ph ph^T / s.
  for (int j = 0; j < mm; ++j) {
    for (int i = 0; i <= j; ++i) {
      P(i, j) -= k[i] * ph(j);
      P(j, i) = P(i, j);
    }
  }
  // The rows 0..m-1 against the considered states, and their mirror.
  for (int j = mm; j < n; ++j) {
    for (int i = 0; i < mm; ++i) {
      P(i, j) -= k[i] * ph(j);
      P(j, i) = P(i, j);
    }
  }
  return UpdateStatus::kApplied;
}

/// Scalar Joseph-form update P+ = (I - k h) P (I - k h)^T + k r k^T, evaluated as products in
/// O(N^2): P1 = P - k (h P), P+ = P1 - (P1 h^T) k^T + r k k^T; symmetrised, checked (finite,
/// non-negative diagonal), rolled back on a fault. dx receives k y. Same result as joseph_update
/// (tested). Used by the tests only: the filters run rank1_update.
template <typename T, int N>
inline UpdateStatus joseph_update_rank1(VecN<T, N>& dx, MatN<T, N>& P, const RowN<T, N>& h, T y,
                                        T r) {
  if (!is_finite(y) || !is_finite(r) || !(r > T(0)) || !all_finite(h)) {
    return UpdateStatus::kNumericalFault;
  }
  const VecN<T, N> ph = P * h.transpose();
  const T s = h.dot(ph.transpose()) + r;
  if (!(s > T(0)) || !is_finite(s)) return UpdateStatus::kNumericalFault;
  const VecN<T, N> k = ph / s;
  const RowN<T, N> hp = ph.transpose();  // h P (P symmetric)
  MatN<T, N> p1 = P - k * hp;
  const VecN<T, N> p1h = p1 * h.transpose();
  MatN<T, N> p_new = p1 - p1h * k.transpose() + (k * r) * k.transpose();
  p_new = (p_new + p_new.transpose()) * T(0.5);
  const VecN<T, N> dx_new = dx + k * y;
  if (!all_finite(dx_new) || !all_finite(p_new)) return UpdateStatus::kNumericalFault;
  for (int i = 0; i < N; ++i) {
    if (p_new(i, i) < T(0)) return UpdateStatus::kNumericalFault;
  }
  dx = dx_new;
  P = p_new;
  return UpdateStatus::kApplied;
}

/// Chi-square gate plus Huber-type down-weighting of one scalar innovation.
/// e = |y| / sqrt(S) is the normalised innovation. Rejected when e^2 > gate_chi2 or |y| >
/// max_abs. Accepted with weight w = 1 when e <= huber_k, else w = huber_k / e (R is inflated to
/// R / w: the Huber M-estimator's influence, bounded at huber_k sigma). Comparisons are done on |y|
/// and sqrt(.) rather than squares so that fixed point does not overflow on a 100 m outlier.
template <typename T>
inline void gate_and_weight(T y, T s, T gate_chi2, T huber_k, T max_abs, ScalarUpdateDiag<T>& d) {
  using std::abs;
  d.innovation = y;
  d.innovation_var = s;
  const T ay = abs(y);
  const T sd = sqrt_of(s);
  const T gate = sqrt_of(gate_chi2) * sd;
  d.test_ratio = gate > T(0) ? ay / gate : T(0);
  if (!(s > T(0)) || !is_finite(y) || ay > gate || ay > max_abs) {
    d.rejected = true;
    d.weight = T(0);
    d.status = UpdateStatus::kRejectedGate;
    return;
  }
  const T kd = huber_k * sd;
  d.weight = (ay > kd && ay > T(0)) ? kd / ay : T(1);
  d.rejected = false;
}

}  // namespace bracelet::kernels
