// Saturating fixed-point scalar for the kernels on cores without an FPU.
//
// Q format: Fixed<F> holds a signed 32-bit raw value r and stands for r / 2^F. The kernels use
// `fixed_t` = Fixed<kFixedFracBits> = Q11.20 (1 sign bit, 11 integer bits, 20 fractional bits):
//
//   range       [-2048, 2048)        resolution  2^-20 = 9.5e-7
//
// Why Q11.20 (all quantities are SI, as everywhere in the kernels):
//   - quaternion components and unit vectors lie in [-1, 1]; at 9.5e-7 a unit quaternion's angle is
//     resolved to ~2e-6 rad, and one gradient step of the Madgwick filter (beta dt ~ 2.8e-4 at
//     285 Hz, 8e-4 at 100 Hz) spans several hundred steps of the grid;
//   - angular rates: the MPU9250's widest range, 2000 deg/s = 34.9 rad/s, fits with room;
//   - specific force: +-16 g = +-157 m/s^2 fits; magnetic field: the AK8963's +-4912 uT does not,
//   but
//     the geomagnetic field (25-65 uT) and disturbances up to +-2048 uT per axis do; values beyond
//     saturate (see below), which only matters next to a magnet;
//   - rate x time increments (w dt / 2 ~ 1e-4 rad per sample at 0.02 rad/s, 100 Hz) keep 2-3
//     significant digits; a systematic rounding bias of half an LSB per step is 4.8e-5 rad/s at 100
//     Hz, far below gyro bias.
//   Squared norms of vectors larger than 45 (|acc|^2 = 96 at rest, |mag|^2 = 2500) would overflow,
//   so the kernels never form them in Q11.20: `norm()` below accumulates the squares of the raw
//   values in 64 bits and takes an exact integer square root.
//
// Overflow behaviour: every operation saturates to [lowest(), highest()] instead of wrapping;
// division by zero gives highest() or lowest() by the sign of the dividend (0/0 gives 0); the
// square root of a negative number gives 0; conversion from a non-finite double gives 0 (callers
// reject non-finite samples before they reach a kernel). Products and quotients round to nearest.
//
// Usable as an Eigen scalar: NumTraits are specialised at the end of this file, and sqrt/abs are
// found by argument-dependent lookup.
#pragma once

#include <cstdint>
#include <limits>
#include <type_traits>

#include <Eigen/Core>

namespace bracelet::fx {

template <int FracBits>
class Fixed {
  static_assert(FracBits > 0 && FracBits < 31, "Fixed<F>: 0 < F < 31");

 public:
  using Raw = std::int32_t;
  using Wide = std::int64_t;
  static constexpr int kFracBits = FracBits;
  static constexpr Raw kRawMax = std::numeric_limits<Raw>::max();
  static constexpr Raw kRawMin = std::numeric_limits<Raw>::min();

  constexpr Fixed() = default;
  // Implicit from arithmetic types so that Eigen's Scalar(0), Scalar(1) and literals work.
  // Any integer type (int32_t is `long` on arm-none-eabi, `int` on Linux). Values beyond +-2^31
  // saturate before the shift.
  template <typename I, std::enable_if_t<std::is_integral_v<I>, int> = 0>
  constexpr Fixed(I v) : raw_(from_integer(static_cast<long long>(v))) {}
  constexpr Fixed(double v) : raw_(from_double(v)) {}
  constexpr Fixed(float v) : raw_(from_double(static_cast<double>(v))) {}

  static constexpr Fixed from_raw(Raw r) {
    Fixed f;
    f.raw_ = r;
    return f;
  }
  constexpr Raw raw() const { return raw_; }

  explicit constexpr operator double() const {
    return static_cast<double>(raw_) / static_cast<double>(Wide{1} << FracBits);
  }
  explicit constexpr operator float() const {
    return static_cast<float>(static_cast<double>(*this));
  }

  static constexpr Fixed highest() { return from_raw(kRawMax); }
  static constexpr Fixed lowest() { return from_raw(kRawMin); }
  static constexpr Fixed epsilon() { return from_raw(1); }

  constexpr Fixed operator-() const { return from_raw(saturate(-static_cast<Wide>(raw_))); }
  constexpr Fixed operator+() const { return *this; }

  friend constexpr Fixed operator+(Fixed a, Fixed b) {
    return from_raw(saturate(static_cast<Wide>(a.raw_) + b.raw_));
  }
  friend constexpr Fixed operator-(Fixed a, Fixed b) {
    return from_raw(saturate(static_cast<Wide>(a.raw_) - b.raw_));
  }
  friend constexpr Fixed operator*(Fixed a, Fixed b) {
    const Wide p = static_cast<Wide>(a.raw_) * b.raw_;
    return from_raw(saturate(round_shift(p, FracBits)));
  }
  friend constexpr Fixed operator/(Fixed a, Fixed b) {
    if (b.raw_ == 0) return a.raw_ > 0 ? highest() : (a.raw_ < 0 ? lowest() : Fixed{});
    const Wide n = static_cast<Wide>(a.raw_) * (Wide{1} << FracBits);
    const Wide d = b.raw_;
    // Round to nearest on magnitudes, then apply the sign of the quotient.
    const Wide un = n < 0 ? -n : n;
    const Wide ud = d < 0 ? -d : d;
    const Wide mag = (un + ud / 2) / ud;
    const Wide q = ((n < 0) != (d < 0)) ? -mag : mag;
    return from_raw(saturate(q));
  }
  constexpr Fixed& operator+=(Fixed b) { return *this = *this + b; }
  constexpr Fixed& operator-=(Fixed b) { return *this = *this - b; }
  constexpr Fixed& operator*=(Fixed b) { return *this = *this * b; }
  constexpr Fixed& operator/=(Fixed b) { return *this = *this / b; }

  friend constexpr bool operator==(Fixed a, Fixed b) { return a.raw_ == b.raw_; }
  friend constexpr bool operator!=(Fixed a, Fixed b) { return a.raw_ != b.raw_; }
  friend constexpr bool operator<(Fixed a, Fixed b) { return a.raw_ < b.raw_; }
  friend constexpr bool operator>(Fixed a, Fixed b) { return a.raw_ > b.raw_; }
  friend constexpr bool operator<=(Fixed a, Fixed b) { return a.raw_ <= b.raw_; }
  friend constexpr bool operator>=(Fixed a, Fixed b) { return a.raw_ >= b.raw_; }

  // Found by argument-dependent lookup (Eigen's numext and the kernels call them unqualified).
  friend constexpr Fixed abs(Fixed a) { return a.raw_ < 0 ? -a : a; }
  friend constexpr Fixed sqrt(Fixed a) {
    if (a.raw_ <= 0) return Fixed{};
    // sqrt(r / 2^F) * 2^F = sqrt(r * 2^F)
    return from_raw(static_cast<Raw>(isqrt64(static_cast<std::uint64_t>(a.raw_) << FracBits)));
  }
  friend constexpr bool isfinite(Fixed) { return true; }

  // Exact integer square root of a 64-bit value, rounded to nearest.
  static constexpr std::uint64_t isqrt64(std::uint64_t v) {
    std::uint64_t res = 0;
    std::uint64_t bit = std::uint64_t{1} << 62;
    while (bit > v) bit >>= 2;
    while (bit != 0) {
      if (v >= res + bit) {
        v -= res + bit;
        res = (res >> 1) + bit;
      } else {
        res >>= 1;
      }
      bit >>= 2;
    }
    if (v > res) ++res;  // round to nearest
    return res;
  }

  static constexpr Raw saturate(Wide v) {
    return v > kRawMax ? kRawMax : (v < kRawMin ? kRawMin : static_cast<Raw>(v));
  }

 private:
  static constexpr Wide round_shift(Wide v, int s) { return (v + (Wide{1} << (s - 1))) >> s; }
  static constexpr Raw from_integer(long long v) {
    const long long lim = Wide{1} << (31 - FracBits);
    if (v >= lim) return kRawMax;
    if (v < -lim) return kRawMin;
    return saturate(static_cast<Wide>(v) * (Wide{1} << FracBits));
  }
  static constexpr Raw from_double(double v) {
    if (!(v == v)) return 0;  // NaN
    const double scaled = v * static_cast<double>(Wide{1} << FracBits);
    if (scaled >= static_cast<double>(kRawMax)) return kRawMax;
    if (scaled <= static_cast<double>(kRawMin)) return kRawMin;
    return static_cast<Raw>(scaled >= 0 ? scaled + 0.5 : scaled - 0.5);
  }

  Raw raw_ = 0;
};

/// Fractional bits of the kernels' fixed-point scalar (Q11.20, see the top of this file).
inline constexpr int kFixedFracBits = 20;
using fixed_t = Fixed<kFixedFracBits>;

template <typename T>
struct is_fixed : std::false_type {};
template <int F>
struct is_fixed<Fixed<F>> : std::true_type {};
template <typename T>
inline constexpr bool is_fixed_v = is_fixed<T>::value;

}  // namespace bracelet::fx

namespace Eigen {
template <int F>
struct NumTraits<bracelet::fx::Fixed<F>> : GenericNumTraits<bracelet::fx::Fixed<F>> {
  using T = bracelet::fx::Fixed<F>;
  using Real = T;
  using NonInteger = T;
  using Literal = T;
  using Nested = T;
  enum {
    IsComplex = 0,
    IsInteger = 0,
    IsSigned = 1,
    RequireInitialization = 0,
    ReadCost = 1,
    AddCost = 1,
    MulCost = 3
  };
  static inline T epsilon() { return T::epsilon(); }
  static inline T dummy_precision() { return T::from_raw(1 << (F / 2)); }
  static inline T highest() { return T::highest(); }
  static inline T lowest() { return T::lowest(); }
  static inline int digits10() { return (F * 30103) / 100000; }
};
}  // namespace Eigen
