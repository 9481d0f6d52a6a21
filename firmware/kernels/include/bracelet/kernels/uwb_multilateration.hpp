// Multilateration: a tag position from one set of (near-simultaneous) ranges to n >= 3 anchors,
// used to initialise and re-initialise the robust UWB filter (uwb_ekf.hpp).
//
// 1. Linearised least squares. With the anchors a_i taken relative to their centroid abar,
//    |p - a_i|^2 = d_i^2 minus its mean over i gives  2 (a_i - abar)^T p = |a_i|^2 - mean|a|^2
//    - d_i^2 + mean d^2, solved through its 3 x 3 normal equations. A tiny ridge term along the
//    `up` axis pins the height to the anchors' mean height when the anchors are (near) coplanar:
//    the linear system then carries no height information at all.
// 2. Height candidates. In the (near) coplanar case the height above or below the anchor plane
// comes
//    from the mean of d_i^2 - |p_h - a_ih|^2 (horizontal parts); both signs are candidates, plus
//    the linear solution itself (which is the answer for well-spread anchors, e.g. a cube).
// 3. Gauss-Newton (Levenberg-damped) on the range residuals from each candidate.
// 4. Plausible side (documented guard for near-coplanar anchors, where the mirror image through the
//    anchor plane fits the ranges almost equally well): candidates outside the height band
//    [height_min_m, height_max_m] along `up` are moved onto it and scored there; those within
//    tie_rms_m of the best RMS residual are "tied", and the tie is broken by (a) closeness to a
//    hint (the filter's last estimate when re-initialising, or a known start point; the hint is
//    then also a Gauss-Newton start), else (b) the preferred side (below / above the anchors, or
//    simply the lowest residual).
// Ranges must already have the anchors' biases removed by the caller (see multilaterate()).
// Degenerate inputs: fewer than 3 anchors, a singular normal matrix, non-finite ranges give
// valid = false. A tag at an anchor (d_i = 0) is fine: that anchor's row gets no Jacobian in the
// Gauss-Newton step while |p - a_i| < min_distance_m.
// Fixed point: compiles, but the squared ranges of step 1 (up to d^2 ~ 100 m^2 and beyond for
// outliers) and the normal matrices do not fit Q11.20 with useful precision: use float or double.
// Pure: no heap, no I/O, no exceptions.
#pragma once

#include <cstdint>

#include <Eigen/Core>

#include "bracelet/kernels/scalar.hpp"
#include "bracelet/kernels/uwb_range_model.hpp"

namespace bracelet::kernels {

/// Which side of a near-coplanar anchor set the tag is assumed to be on when both fit.
enum class UwbSide : std::uint8_t {
  kBelowAnchors,    ///< e.g. anchors on stands or the ceiling, tag lower (the rcv_uwb take-off)
  kAboveAnchors,    ///< anchors on the floor
  kLowestResidual,  ///< no preference: the smaller residual wins even when tied
};

template <typename T>
struct UwbMultilatParams {
  /// Up axis of the navigation frame (unit vector). Heights below are measured along it.
  Vec3<T> up_nav = Vec3<T>(T(0), T(0), T(1));
  /// Physically plausible height band of the tag along `up` [m]. Default: the floor (z = 0) to 3 m.
  T height_min_m = T(0);
  T height_max_m = T(3);
  /// Tie-break of the mirror ambiguity.
  UwbSide prefer = UwbSide::kBelowAnchors;
  /// Candidates whose RMS residual is within this of the best are tied [m] ...
  T tie_rms_m = T(0.03);
  /// ... or within this when a hint is given (the hint is trusted more than a few cm of fit) [m].
  T tie_rms_hint_m = T(0.1);
  /// Gauss-Newton iterations per candidate.
  int gn_iterations = 10;
  /// Levenberg damping added to J^T J [m^0, relative to unit-vector rows].
  T gn_damping = T(1e-4);
  /// Rows of anchors closer than this to the current iterate get no Jacobian [m].
  T min_distance_m = T(1e-3);
};

template <typename T>
struct UwbMultilatResult {
  Vec3<T> p_nav_m = Vec3<T>::Zero();
  T rms_residual_m = T(0);  ///< RMS of |p - a_i| - d_i at the solution [m]
  bool valid = false;
  bool tied = false;  ///< the mirror (or another candidate) fitted as well: side chosen by the rule
};

/// Solves M x = b for a symmetric positive definite 3 x 3 M by Cholesky. False if not SPD.
template <typename T>
inline bool solve3_spd(const Mat3<T>& M, const Vec3<T>& b, Vec3<T>& x) {
  Mat3<T> L = Mat3<T>::Zero();
  for (int j = 0; j < 3; ++j) {
    T s = M(j, j);
    for (int k = 0; k < j; ++k) s -= L(j, k) * L(j, k);
    if (!(s > T(0)) || !is_finite(s)) return false;
    L(j, j) = sqrt_of(s);
    for (int i = j + 1; i < 3; ++i) {
      T t = M(i, j);
      for (int k = 0; k < j; ++k) t -= L(i, k) * L(j, k);
      L(i, j) = t / L(j, j);
    }
  }
  Vec3<T> y;
  for (int i = 0; i < 3; ++i) {
    T t = b(i);
    for (int k = 0; k < i; ++k) t -= L(i, k) * y(k);
    y(i) = t / L(i, i);
  }
  for (int i = 2; i >= 0; --i) {
    T t = y(i);
    for (int k = i + 1; k < 3; ++k) t -= L(k, i) * x(k);
    x(i) = t / L(i, i);
  }
  return all_finite(x);
}

namespace uwb_detail {

/// RMS range residual of p against anchors a (centroid frame) and ranges d.
template <typename T>
inline T rms_residual(const Vec3<T>& p, const Vec3<T>* a, const T* d, int n) {
  T sse(0);
  for (int i = 0; i < n; ++i) {
    const T r = norm(Vec3<T>(p - a[i])) - d[i];
    sse += r * r;
  }
  return sqrt_of(sse / T(n));
}

/// Levenberg-damped Gauss-Newton on sum (|p - a_i| - d_i)^2 from p.
template <typename T>
inline Vec3<T> gauss_newton(Vec3<T> p, const Vec3<T>* a, const T* d, int n,
                            const UwbMultilatParams<T>& prm) {
  for (int it = 0; it < prm.gn_iterations; ++it) {
    Mat3<T> jtj = Mat3<T>::Identity() * prm.gn_damping;
    Vec3<T> jtr = Vec3<T>::Zero();
    for (int i = 0; i < n; ++i) {
      const Vec3<T> v = p - a[i];
      const T dist = norm(v);
      if (!(dist > prm.min_distance_m)) continue;  // tag at this anchor: no direction
      const Vec3<T> u = v / dist;
      jtj += u * u.transpose();
      jtr += u * (dist - d[i]);
    }
    Vec3<T> step;
    if (!solve3_spd(jtj, Vec3<T>(-jtr), step)) break;
    p += step;
    if (norm(step) < T(1e-6)) break;
  }
  return p;
}

}  // namespace uwb_detail

/// Multilateration from n ranges (each already bias-free) to n anchors, 3 <= n <= MaxN.
/// hint (may be null): a previous estimate that breaks a tie (re-initialisation).
template <typename T, int MaxN>
inline UwbMultilatResult<T> multilaterate(const Vec3<T>* anchors_nav_m, const T* ranges_m, int n,
                                          const UwbMultilatParams<T>& prm,
                                          const Vec3<T>* hint_nav_m) {
  UwbMultilatResult<T> res;
  if (n < 3 || n > MaxN) return res;
  Vec3<T> centroid = Vec3<T>::Zero();
  for (int i = 0; i < n; ++i) {
    if (!all_finite(anchors_nav_m[i]) || !is_finite(ranges_m[i]) || ranges_m[i] < T(0)) return res;
    centroid += anchors_nav_m[i];
  }
  centroid /= T(n);
  Vec3<T> a[MaxN];
  T d[MaxN];
  T mean_a2(0), mean_d2(0);
  for (int i = 0; i < n; ++i) {
    a[i] = anchors_nav_m[i] - centroid;
    d[i] = ranges_m[i];
    mean_a2 += a[i].squaredNorm();
    mean_d2 += d[i] * d[i];
  }
  mean_a2 /= T(n);
  mean_d2 /= T(n);
  const Vec3<T> up = prm.up_nav;

  // Step 1: linearised least squares (normal equations) with a ridge along `up`.
  Mat3<T> M = Mat3<T>::Zero();
  Vec3<T> rhs = Vec3<T>::Zero();
  for (int i = 0; i < n; ++i) {
    const Vec3<T> g = a[i] * T(2);
    const T c = a[i].squaredNorm() - mean_a2 - d[i] * d[i] + mean_d2;
    M += g * g.transpose();
    rhs += g * c;
  }
  const T ridge = (M.trace() + T(1)) * T(1e-6);
  M += (up * up.transpose()) * ridge;  // height prior: the anchors' mean height (0 here)
  Vec3<T> p_lin;
  if (!solve3_spd(M, rhs, p_lin)) return res;

  // Step 2: height candidates on both sides of the anchor plane.
  const Vec3<T> p_h = p_lin - up * up.dot(p_lin);
  T h2(0);
  for (int i = 0; i < n; ++i) {
    const Vec3<T> ah = a[i] - up * up.dot(a[i]);
    h2 += d[i] * d[i] - (p_h - ah).squaredNorm();
  }
  h2 /= T(n);
  const T h = h2 > T(0) ? sqrt_of(h2) : T(0);
  // The hint, when given, is a candidate too (Gauss-Newton from it finds the nearest solution: the
  // right one when the anchors leave a whole circle of solutions, as collinear anchors do).
  constexpr int kCand = 4;
  const int n_cand = hint_nav_m != nullptr ? 4 : 3;
  Vec3<T> cand[kCand] = {p_lin, Vec3<T>(p_h + up * h), Vec3<T>(p_h - up * h), Vec3<T>::Zero()};
  if (hint_nav_m != nullptr) cand[3] = *hint_nav_m - centroid;

  // Step 3: Gauss-Newton from each; step 4: plausible side.
  T rms[kCand] = {};
  bool ok[kCand] = {};
  int best = -1;
  const T centroid_h = up.dot(centroid);
  for (int c = 0; c < n_cand; ++c) {
    cand[c] = uwb_detail::gauss_newton(cand[c], a, d, n, prm);
    // Outside the band: moved onto its edge (a solution 4 cm below the floor from noisy ranges
    // is the floor), and scored there; a mirror image far outside then fits badly and loses.
    const T height = up.dot(cand[c]) + centroid_h;
    if (height < prm.height_min_m) cand[c] += up * (prm.height_min_m - height);
    if (height > prm.height_max_m) cand[c] += up * (prm.height_max_m - height);
    rms[c] = uwb_detail::rms_residual(cand[c], a, d, n);
    ok[c] = all_finite(cand[c]) && is_finite(rms[c]);
    if (ok[c] && (best < 0 || rms[c] < rms[best])) best = c;
  }
  if (best < 0) return res;
  int chosen = best;
  int n_tied = 0;
  for (int c = 0; c < n_cand; ++c) {
    const T tie = hint_nav_m != nullptr ? prm.tie_rms_hint_m : prm.tie_rms_m;
    if (!ok[c] || rms[c] > rms[best] + tie) continue;
    if (norm(Vec3<T>(cand[c] - cand[best])) > T(0.05)) ++n_tied;  // a distinct solution
    if (hint_nav_m != nullptr) {
      const Vec3<T> hint = *hint_nav_m - centroid;
      if (norm(Vec3<T>(cand[c] - hint)) < norm(Vec3<T>(cand[chosen] - hint))) chosen = c;
    } else if (prm.prefer == UwbSide::kBelowAnchors) {
      if (up.dot(cand[c]) < up.dot(cand[chosen])) chosen = c;
    } else if (prm.prefer == UwbSide::kAboveAnchors) {
      if (up.dot(cand[c]) > up.dot(cand[chosen])) chosen = c;
    }
  }
  res.p_nav_m = cand[chosen] + centroid;
  res.rms_residual_m = rms[chosen];
  res.tied = n_tied > 0;
  res.valid = true;
  return res;
}

}  // namespace bracelet::kernels
