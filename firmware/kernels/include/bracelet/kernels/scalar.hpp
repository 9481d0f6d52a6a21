// Scalar-generic helpers the kernels share: vector types, finiteness, overflow-safe norms.
// Everything here works for double, float and fx::Fixed<F>.
#pragma once

#include <cmath>
#include <cstdint>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "bracelet/kernels/fixed.hpp"

namespace bracelet::kernels {

template <typename T>
using Vec3 = Eigen::Matrix<T, 3, 1>;
template <typename T>
using Vec4 = Eigen::Matrix<T, 4, 1>;
template <typename T>
using Mat3 = Eigen::Matrix<T, 3, 3>;

/// True for a finite value; always true for fixed point (it has no NaN or infinity).
template <typename T>
inline bool is_finite(T v) {
  if constexpr (fx::is_fixed_v<T>) {
    (void)v;
    return true;
  } else {
    return std::isfinite(v);
  }
}

template <typename Derived>
inline bool all_finite(const Eigen::MatrixBase<Derived>& v) {
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (!is_finite(v(i))) return false;
  }
  return true;
}

template <typename T>
inline T sqrt_of(T v) {
  using std::sqrt;
  return sqrt(v);
}

/// Euclidean norm of a fixed-size vector of at most four elements. For fixed point the squares of
/// the raw values are summed in 64 bits (no intermediate overflow, exact) before the square root.
template <typename Derived>
inline typename Derived::Scalar norm(const Eigen::MatrixBase<Derived>& v) {
  using T = typename Derived::Scalar;
  static_assert(Derived::SizeAtCompileTime > 0 && Derived::SizeAtCompileTime <= 4,
                "norm(): fixed-size vectors of 1-4 elements");
  if constexpr (fx::is_fixed_v<T>) {
    std::uint64_t acc = 0;
    for (Eigen::Index i = 0; i < v.size(); ++i) {
      // |raw| <= 2^31 - 1 after clamping, so each square < 2^62 and four of them < 2^64.
      std::int64_t r = v(i).raw();
      if (r < -T::kRawMax) r = -T::kRawMax;
      const std::uint64_t a = static_cast<std::uint64_t>(r < 0 ? -r : r);
      acc += a * a;
    }
    const std::uint64_t n = T::isqrt64(acc);
    return T::from_raw(T::saturate(static_cast<std::int64_t>(n)));
  } else {
    return v.norm();
  }
}

/// v / |v| when |v| > 0. Returns false (and leaves `out` untouched) for a zero-norm or non-finite
/// v: the caller then skips whatever needed the direction, it never divides by zero.
template <typename Derived, typename Out>
inline bool normalize_into(const Eigen::MatrixBase<Derived>& v, Out& out) {
  using T = typename Derived::Scalar;
  if (!all_finite(v)) return false;
  const T n = norm(v);
  if (!(n > T(0)) || !is_finite(n)) return false;
  if constexpr (fx::is_fixed_v<T>) {
    // One 64-bit division instead of one per element; all elements share the reciprocal, so the
    // direction is kept and only the length carries its rounding (relative 1e-5 at |v| = 10).
    out = v * (T(1) / n);
  } else {
    out = v / n;
  }
  return true;
}

}  // namespace bracelet::kernels
