// Magnetometer hard- and soft-iron calibration: an ellipsoid fit with residual trimming, from a
// unit turned through all orientations.
//
// Model: m_raw = S m_true + b with |m_true| = F (a constant field while the unit turns), so the raw
// samples lie on the ellipsoid (m - b)^T W^T W (m - b) = F^2 with W = S^-1. The calibration is
//   m_calibrated = W (m_raw - b)          (b: hard iron [uT], W: soft iron, symmetric, det W = 1)
// W is taken symmetric (the rotation part of S cannot be seen from the field alone) and of unit
// determinant (the scale of S cannot either): F is then the field the fit finds.
//
// Fit (algebraic, linear least squares; the trace-normalised quadric of Petrov's ellipsoid fit,
// "ellipsoid_fit", MathWorks File Exchange 24693, 2015): in normalised coordinates u = (m - o) / s
// the quadric u^T A u + 2 g^T u + j = 0 with trace A = 3 is written as
//   a = 1 + p1, b = 1 + p2, c = 1 - p1 - p2 (the diagonal of A), A_xy = p3, A_xz = p4, A_yz = p5,
//   g = (p6, p7, p8), j = p9:   phi(u)^T p = -(x^2 + y^2 + z^2),
//   phi = [x^2 - z^2, y^2 - z^2, 2xy, 2xz, 2yz, 2x, 2y, 2z, 1]
// and p solves the 9 x 9 normal equations. Their sufficient statistics are the 10 x 10 moment
// matrix sum w [phi; t][phi; t]^T (t = -|u|^2), accumulated sample by sample
// (MagEllipsoidAccumulator): the plain fit needs no stored samples. Then the centre
// c = -A^-1 g, k = c^T A c - j; an ellipsoid needs A positive definite and k > 0;
// W0 = V diag(sqrt(lambda / k)) V^T / s (A = V diag(lambda) V^T) maps m - b onto the unit sphere,
// F = det(W0)^(-1/3) and W = F W0 (Mardia & Jupp's symmetric square root of the ellipsoid form).
//
// Hard iron only (MagCalParams::soft_iron = false): the sphere |u|^2 + 2 g^T u + j = 0, least
// squares in (g, j) on a 4 x 4 block of the same moments; W = I, F its radius.
//
// Robust step (residual trimming, an iterated trimmed least squares as in Rousseeuw & Leroy,
// "Robust Regression and Outlier Detection", 1987, ch. 4): each pass computes the radial residual
// r = |W (m - b)| - F of every sample to the last fit, keeps those with |r| <= max(trim_k * rms,
// trim_floor_uT) (rms over the samples kept by the previous pass) and refits them, until the kept
// set stops changing or max_passes. The passes visit the samples again: fit_mag_calibration()
// takes a callable that replays them (a recording in memory, or MagSampleStore, a fixed-capacity
// store that halves its rate when full so that a session of any length fits bounded memory).
//
// Quality: the RMS residual [uT] of the kept samples, the field F [uT], the largest soft-iron axis
// ratio, and the coverage: the fraction of 72 equal-area cells of the sphere (6 bands uniform in z
// times 12 sectors of 30 deg) that hold at least `coverage_min_per_cell` calibrated directions.
//
// Scalar: double or float (fourth moments of the normalised samples; fixed point has neither the
// range nor the resolution). Pure: no heap, no I/O, no exceptions.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include "bracelet/kernels/scalar.hpp"

namespace bracelet::kernels {

template <typename T>
struct MagCalParams {
  /// false: hard iron only (a sphere: W = I, the fit of the same moments' 4 x 4 block); for
  /// sessions that pin the centre but not the shape, or a magnetometer already corrected for its
  /// soft iron.
  bool soft_iron = true;
  /// Normalisation of the moments [uT]: samples enter as (m - origin) / scale_uT. About the field
  /// (Earth: 25-65 uT) keeps the moments near 1.
  T scale_uT = T(50);
  /// Trimming: a sample whose radial residual exceeds trim_k times the RMS residual is left out.
  T trim_k = T(3);
  /// ... but the threshold is never below this [uT] (a noiseless recording trims nothing).
  T trim_floor_uT = T(0.5);
  /// Passes: 1 is the plain least-squares fit; each further pass trims and refits.
  int max_passes = 8;
  /// Fewest samples for a fit.
  std::uint32_t min_samples = 100;
  /// A normal matrix whose smallest LDLT pivot (with full diagonal pivoting) is below this times
  /// its largest is singular: the samples do not pin an ellipsoid (a unit turned about one axis).
  T min_rcond = T(1e-7);
  /// Largest ratio of the ellipsoid's axes taken as a soft iron (a magnetometer's is below 1.2; a
  /// degenerate fit gives far more).
  T max_axis_ratio = T(2);
  /// A coverage cell counts when it holds this many samples.
  std::uint16_t coverage_min_per_cell = 2;
  /// Coverage taken as enough for a calibration (fraction of the 72 cells).
  T coverage_enough = T(0.7);
};

enum class MagFitStatus : std::uint8_t {
  kOk = 0,
  kTooFewSamples,  ///< fewer than min_samples (finite) samples
  kSingular,       ///< the normal equations are singular: the samples do not span an ellipsoid
  kNotEllipsoid,   ///< the quadric found is not an ellipsoid (A not positive definite, k <= 0)
  kImplausible,    ///< an ellipsoid, but with an axis ratio above max_axis_ratio
};

constexpr const char* to_string(MagFitStatus s) {
  switch (s) {
    case MagFitStatus::kOk:
      return "ok";
    case MagFitStatus::kTooFewSamples:
      return "too few samples";
    case MagFitStatus::kSingular:
      return "singular (the samples do not span an ellipsoid: turn the unit about every axis)";
    case MagFitStatus::kNotEllipsoid:
      return "not an ellipsoid";
    case MagFitStatus::kImplausible:
      return "implausible soft iron (axis ratio above the limit)";
  }
  return "unknown";
}

/// A magnetometer calibration and its quality.
template <typename T>
struct MagCalibration {
  Vec3<T> hard_iron_uT = Vec3<T>::Zero();   ///< b
  Mat3<T> soft_iron = Mat3<T>::Identity();  ///< W, symmetric, det 1
  T field_uT = T(0);                        ///< F, the field norm found
  /// RMS of |W (m - b)| - F over the samples within the final trimming threshold [uT].
  T residual_uT = T(0);
  T axis_ratio = T(1);        ///< largest over smallest axis of the ellipsoid
  T coverage = T(0);          ///< fraction of the 72 cells covered
  std::uint32_t samples = 0;  ///< finite samples seen
  std::uint32_t used = 0;     ///< samples the final fit used
  int passes = 0;             ///< fits made
  MagFitStatus status = MagFitStatus::kTooFewSamples;
  bool ok() const { return status == MagFitStatus::kOk; }
  /// The trimmed samples.
  std::uint32_t trimmed() const { return samples - used; }
};

/// W (m - b): a sample calibrated.
template <typename T>
inline Vec3<T> mag_apply(const MagCalibration<T>& c, const Vec3<T>& m_uT) {
  return c.soft_iron * (m_uT - c.hard_iron_uT);
}

/// The radial residual |W (m - b)| - F [uT].
template <typename T>
inline T mag_residual_uT(const MagCalibration<T>& c, const Vec3<T>& m_uT) {
  return mag_apply(c, m_uT).norm() - c.field_uT;
}

/// Coverage of the sphere of directions: 72 equal-area cells (6 bands of equal height in z, 12
/// sectors of 30 deg in azimuth), each counting the directions that fall in it.
class MagCoverage {
 public:
  static constexpr int kBands = 6;
  static constexpr int kSectors = 12;
  static constexpr int kCells = kBands * kSectors;

  void reset() {
    for (auto& c : count_) c = 0;
  }
  /// Counts the direction of v (any length > 0; a zero or non-finite v is ignored).
  template <typename T>
  void add(const Vec3<T>& v) {
    using std::atan2;
    using std::floor;
    const T n = v.norm();
    if (!(n > T(0)) || !is_finite(n)) return;
    const T z = v(2) / n;
    int band = static_cast<int>(floor((z + T(1)) * T(kBands) / T(2)));
    band = band < 0 ? 0 : band >= kBands ? kBands - 1 : band;
    constexpr double kPi = 3.14159265358979323846;
    const T az = atan2(v(1), v(0));  // (-pi, pi]
    int sector = static_cast<int>(floor((az + T(kPi)) * T(kSectors) / T(2 * kPi)));
    sector = sector < 0 ? 0 : sector >= kSectors ? kSectors - 1 : sector;
    std::uint16_t& c = count_[band * kSectors + sector];
    if (c < 0xFFFF) ++c;
  }
  /// Fraction of the cells holding at least `min_per_cell` directions.
  template <typename T>
  T fraction(std::uint16_t min_per_cell) const {
    int hit = 0;
    for (auto c : count_) hit += c >= min_per_cell ? 1 : 0;
    return T(hit) / T(kCells);
  }
  std::uint16_t cell(int i) const { return count_[i]; }

 private:
  std::uint16_t count_[kCells] = {};
};

/// The sufficient statistics of the ellipsoid fit: sum w z z^T, z = [phi(u); -|u|^2], u = (m - o)
/// / s, upper triangle. O(1) memory; add() is 55 multiply-adds.
template <typename T>
class MagEllipsoidAccumulator {
 public:
  using Mat10 = Eigen::Matrix<T, 10, 10>;

  /// Starts over with the normalisation origin `origin_uT` and scale `scale_uT`.
  void reset(const Vec3<T>& origin_uT, T scale_uT) {
    m_.setZero();
    origin_ = origin_uT;
    scale_ = scale_uT;
    has_origin_ = true;
    n_ = 0;
  }
  /// Starts over; the first sample added becomes the origin.
  void reset(T scale_uT) {
    reset(Vec3<T>::Zero(), scale_uT);
    has_origin_ = false;
  }
  /// Adds one sample with weight w (non-finite samples are ignored).
  void add(const Vec3<T>& m_uT, T w = T(1)) {
    if (!all_finite(m_uT) || !(w > T(0))) return;
    if (!has_origin_) {
      origin_ = m_uT;
      has_origin_ = true;
    }
    const Vec3<T> u = (m_uT - origin_) / scale_;
    const T x = u(0), y = u(1), z = u(2);
    T d[10] = {x * x - z * z, y * y - z * z, T(2) * x * y, T(2) * x * z, T(2) * y * z,
               T(2) * x,      T(2) * y,      T(2) * z,     T(1),         -(x * x + y * y + z * z)};
    for (int i = 0; i < 10; ++i) {
      const T wi = w * d[i];
      for (int j = i; j < 10; ++j) m_(i, j) += wi * d[j];
    }
    ++n_;
  }
  std::uint32_t count() const { return n_; }
  const Vec3<T>& origin() const { return origin_; }
  T scale() const { return scale_; }
  /// The moment matrix (upper triangle holds the sums).
  const Mat10& moments() const { return m_; }

  /// Solves for hard and soft iron and the field; fills those, axis_ratio and status of `out`
  /// (the quality figures are fit_mag_calibration()'s).
  MagFitStatus solve(const MagCalParams<T>& p, MagCalibration<T>& out) const {
    using std::cbrt;
    using std::sqrt;
    if (n_ < p.min_samples) return out.status = MagFitStatus::kTooFewSamples;
    if (!p.soft_iron) return solve_sphere(p, out);
    Eigen::Matrix<T, 9, 9> nm;
    Eigen::Matrix<T, 9, 1> rhs;
    for (int i = 0; i < 9; ++i) {
      for (int j = 0; j < 9; ++j) nm(i, j) = i <= j ? m_(i, j) : m_(j, i);
      rhs(i) = m_(i, 9);
    }
    const Eigen::LDLT<Eigen::Matrix<T, 9, 9>> ldlt(nm);
    if (ldlt.info() != Eigen::Success) return out.status = MagFitStatus::kSingular;
    const Eigen::Matrix<T, 9, 1> piv = ldlt.vectorD();
    if (!(piv.minCoeff() > p.min_rcond * piv.maxCoeff())) {
      return out.status = MagFitStatus::kSingular;
    }
    const Eigen::Matrix<T, 9, 1> q = ldlt.solve(rhs);
    if (!all_finite(q)) return out.status = MagFitStatus::kSingular;
    Mat3<T> a;
    a << T(1) + q(0), q(2), q(3), q(2), T(1) + q(1), q(4), q(3), q(4), T(1) - q(0) - q(1);
    const Vec3<T> g(q(5), q(6), q(7));
    Eigen::SelfAdjointEigenSolver<Mat3<T>> es;
    es.computeDirect(a);
    const Vec3<T> lam = es.eigenvalues();  // ascending
    if (!(lam(0) > T(0))) return out.status = MagFitStatus::kNotEllipsoid;
    const Mat3<T>& v = es.eigenvectors();
    const Vec3<T> c = -(v * lam.cwiseInverse().asDiagonal() * v.transpose() * g);
    const T k = c.dot(a * c) - q(8);
    if (!(k > T(0)) || !is_finite(k)) return out.status = MagFitStatus::kNotEllipsoid;
    const Vec3<T> axis_inv = (lam / k).cwiseSqrt() / scale_;  // 1 / semi-axis [1/uT]
    const T w_det = axis_inv(0) * axis_inv(1) * axis_inv(2);
    const T f = T(1) / cbrt(w_det);
    out.hard_iron_uT = origin_ + scale_ * c;
    out.soft_iron = v * (f * axis_inv).asDiagonal() * v.transpose();
    out.field_uT = f;
    out.axis_ratio = sqrt(lam(2) / lam(0));
    if (!(out.axis_ratio <= p.max_axis_ratio)) return out.status = MagFitStatus::kImplausible;
    return out.status = MagFitStatus::kOk;
  }

 private:
  // The sphere |u|^2 + 2 g^T u + j = 0: least squares in (g, j) on the rows and columns 5..8 of
  // the moments (phi's 2x, 2y, 2z, 1) with the same target; centre -g, radius^2 |g|^2 - j.
  MagFitStatus solve_sphere(const MagCalParams<T>& p, MagCalibration<T>& out) const {
    using std::sqrt;
    Eigen::Matrix<T, 4, 4> nm;
    Eigen::Matrix<T, 4, 1> rhs;
    for (int i = 0; i < 4; ++i) {
      for (int j = 0; j < 4; ++j) nm(i, j) = i <= j ? m_(5 + i, 5 + j) : m_(5 + j, 5 + i);
      rhs(i) = m_(5 + i, 9);
    }
    const Eigen::LDLT<Eigen::Matrix<T, 4, 4>> ldlt(nm);
    if (ldlt.info() != Eigen::Success) return out.status = MagFitStatus::kSingular;
    const Eigen::Matrix<T, 4, 1> piv = ldlt.vectorD();
    if (!(piv.minCoeff() > p.min_rcond * piv.maxCoeff())) {
      return out.status = MagFitStatus::kSingular;
    }
    const Eigen::Matrix<T, 4, 1> q = ldlt.solve(rhs);
    const Vec3<T> c = -q.template head<3>();
    const T r2 = c.squaredNorm() - q(3);
    if (!(r2 > T(0)) || !all_finite(q)) return out.status = MagFitStatus::kNotEllipsoid;
    out.hard_iron_uT = origin_ + scale_ * c;
    out.soft_iron = Mat3<T>::Identity();
    out.field_uT = scale_ * sqrt(r2);
    out.axis_ratio = T(1);
    return out.status = MagFitStatus::kOk;
  }

  Mat10 m_ = Mat10::Zero();
  Vec3<T> origin_ = Vec3<T>::Zero();
  T scale_ = T(50);
  bool has_origin_ = false;
  std::uint32_t n_ = 0;
};

/// A fixed-capacity store of magnetometer samples for the robust passes: when full it keeps every
/// other sample and from then on stores one in two (then four, ...), so it always holds the whole
/// session at an even rate. `kCapacity` samples of three T.
template <typename T, std::size_t kCapacity>
class MagSampleStore {
  static_assert(kCapacity >= 16 && kCapacity % 2 == 0, "an even capacity of at least 16");

 public:
  void reset() {
    size_ = 0;
    stride_ = 1;
    seen_ = 0;
  }
  /// Offers one sample (non-finite ones are not stored). The k-th finite sample (k from 1) is
  /// stored when stride divides k.
  void add(const Vec3<T>& m_uT) {
    if (!all_finite(m_uT)) return;
    const std::uint32_t k = ++seen_;
    if (k % stride_ != 0) return;
    if (size_ == kCapacity) {
      // Keep the samples with 2 * stride dividing k: the odd positions.
      for (std::size_t i = 0; i < kCapacity / 2; ++i) s_[i] = s_[2 * i + 1];
      size_ = kCapacity / 2;
      stride_ *= 2;
      if (k % stride_ != 0) return;
    }
    s_[size_++] = m_uT;
  }
  /// Calls f(const Vec3<T>&) for every stored sample, oldest first.
  template <typename F>
  void for_each(F&& f) const {
    for (std::size_t i = 0; i < size_; ++i) f(s_[i]);
  }
  std::size_t size() const { return size_; }
  /// Samples offered (finite) since reset.
  std::uint32_t seen() const { return seen_; }
  /// One stored per this many offered.
  std::uint32_t stride() const { return stride_; }

 private:
  Vec3<T> s_[kCapacity];
  std::size_t size_ = 0;
  std::uint32_t stride_ = 1;
  std::uint32_t seen_ = 0;
};

/// The robust fit (top of this file). `for_each_sample(f)` must call f(const Vec3<T>& m_uT) for
/// every sample, the same samples in the same order on every call (it is called 2 passes + 1
/// times at most: 2 * max_passes + 1). `coverage_out`, when given, receives the coverage cells.
template <typename T, typename ForEach>
MagCalibration<T> fit_mag_calibration(ForEach&& for_each_sample, const MagCalParams<T>& p,
                                      MagCoverage* coverage_out = nullptr) {
  MagCalibration<T> fit;
  MagEllipsoidAccumulator<T> acc;
  acc.reset(p.scale_uT);
  for_each_sample([&](const Vec3<T>& m) { acc.add(m); });
  fit.samples = acc.count();
  fit.used = acc.count();
  fit.passes = 1;
  if (acc.solve(p, fit) != MagFitStatus::kOk) return fit;

  T threshold = T(-1);  // < 0: no trimming yet (every sample kept)
  std::uint32_t kept_before = fit.used;
  for (int pass = 1; pass < p.max_passes; ++pass) {
    // RMS residual of the current fit over the samples the last threshold kept.
    T sum2 = T(0);
    std::uint32_t n = 0;
    for_each_sample([&](const Vec3<T>& m) {
      const T r = mag_residual_uT(fit, m);
      if (is_finite(r) && (threshold < T(0) || std::abs(r) <= threshold)) {
        sum2 += r * r;
        ++n;
      }
    });
    if (n == 0) break;
    using std::sqrt;
    const T rms = sqrt(sum2 / T(n));
    const T next = p.trim_k * rms > p.trim_floor_uT ? p.trim_k * rms : p.trim_floor_uT;
    MagCalibration<T> prev = fit;
    acc.reset(fit.hard_iron_uT, p.scale_uT);
    for_each_sample([&](const Vec3<T>& m) {
      const T r = mag_residual_uT(prev, m);
      if (is_finite(r) && std::abs(r) <= next) acc.add(m);
    });
    MagCalibration<T> refit = prev;
    refit.passes = pass + 1;
    if (acc.solve(p, refit) != MagFitStatus::kOk) break;  // keep the last good fit
    refit.used = acc.count();
    fit = refit;
    threshold = next;
    if (fit.used == kept_before) break;
    kept_before = fit.used;
  }

  // Quality over the kept samples of the final fit.
  MagCoverage cov;
  T sum2 = T(0);
  std::uint32_t n = 0;
  for_each_sample([&](const Vec3<T>& m) {
    const T r = mag_residual_uT(fit, m);
    if (!is_finite(r) || (threshold >= T(0) && std::abs(r) > threshold)) return;
    sum2 += r * r;
    ++n;
    cov.add(mag_apply(fit, m));
  });
  using std::sqrt;
  fit.residual_uT = n > 0 ? sqrt(sum2 / T(n)) : T(0);
  fit.coverage = cov.template fraction<T>(p.coverage_min_per_cell);
  if (coverage_out) *coverage_out = cov;
  return fit;
}

}  // namespace bracelet::kernels
