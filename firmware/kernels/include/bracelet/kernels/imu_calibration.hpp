// Gyro bias at rest and accelerometer offsets and scales from still poses, accumulated sample by
// sample in bounded memory.
//
// Stillness: samples are taken in windows of `window_samples`; a window is still when the standard
// deviation of every gyro axis and of every accelerometer axis is below its limit (the moments by
// Welford's update, combined across windows with Chan, Golub & LeVeque's pairwise formula,
// "Updating formulae and a pairwise algorithm for computing sample variances", 1979). Moving
// windows are counted and dropped.
//
// Gyro: bias = the mean gyro over the still windows; its quality the per-axis standard deviation.
//
// Accelerometer: model a = (a_raw - o) .* s (per axis, as the driver applies it; o offset [m/s^2],
// s scale). Each still window's mean specific force joins a pose: the pose it points within
// pose_merge_deg of (a running mean), or a new one (at most kMaxPoses). With poses a_i the six
// parameters minimise sum_i (|(a_i - o) .* s| - g)^2 by Gauss-Newton (the six-position method's
// least-squares form, Skog & Haendel, "Calibration of a MEMS inertial measurement unit", IMEKO
// XVIII, 2006): six poses, each axis once up and once down, determine it exactly; more poses
// average. An axis that no pose points up (or down) along, within 45 deg, leaves it undetermined.
//
// Pure: no heap, no I/O, no exceptions; double or float.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "bracelet/kernels/scalar.hpp"

namespace bracelet::kernels {

/// Mean and sum of squared deviations per axis (Welford), mergeable (Chan et al.).
template <typename T>
struct Moments3 {
  std::uint32_t n = 0;
  Vec3<T> mean = Vec3<T>::Zero();
  Vec3<T> m2 = Vec3<T>::Zero();

  void add(const Vec3<T>& x) {
    ++n;
    const Vec3<T> d = x - mean;
    mean += d / T(n);
    m2 += d.cwiseProduct(x - mean);
  }
  void merge(const Moments3& o) {
    if (o.n == 0) return;
    if (n == 0) {
      *this = o;
      return;
    }
    const T na = T(n), nb = T(o.n), nt = T(n + o.n);
    const Vec3<T> d = o.mean - mean;
    mean += d * (nb / nt);
    m2 += o.m2 + d.cwiseProduct(d) * (na * nb / nt);
    n += o.n;
  }
  /// Population standard deviation per axis (0 for fewer than 2 samples).
  Vec3<T> stddev() const {
    if (n < 2) return Vec3<T>::Zero();
    return (m2 / T(n)).cwiseMax(T(0)).cwiseSqrt();
  }
};

template <typename T>
struct StillParams {
  /// Samples per window (100 at 100 Hz: 1 s).
  std::uint16_t window_samples = 100;
  /// A window is still when every gyro axis' standard deviation is below this [rad/s] (0.6 deg/s;
  /// the MPU-9250's noise at 100 Hz is about 0.1 deg/s) ...
  T max_gyr_std_rad_s = T(0.01);
  /// ... and every accelerometer axis' is below this [m/s^2] (noise about 0.03 m/s^2).
  T max_acc_std_m_s2 = T(0.1);
};

/// One window of gyro and accelerometer moments.
template <typename T>
class StillWindow {
 public:
  /// Adds a sample; true when it completed the window (then still(), gyr(), acc() describe it and
  /// the next add() starts a new one).
  bool add(const Vec3<T>& gyr_rad_s, const Vec3<T>& acc_m_s2, const StillParams<T>& p) {
    if (done_) {
      gyr_ = Moments3<T>{};
      acc_ = Moments3<T>{};
      done_ = false;
    }
    if (!all_finite(gyr_rad_s) || !all_finite(acc_m_s2)) return false;
    gyr_.add(gyr_rad_s);
    acc_.add(acc_m_s2);
    if (gyr_.n < p.window_samples) return false;
    done_ = true;
    still_ = gyr_.stddev().maxCoeff() < p.max_gyr_std_rad_s &&
             acc_.stddev().maxCoeff() < p.max_acc_std_m_s2;
    return true;
  }
  bool still() const { return still_; }
  const Moments3<T>& gyr() const { return gyr_; }
  const Moments3<T>& acc() const { return acc_; }

 private:
  Moments3<T> gyr_, acc_;
  bool done_ = false;
  bool still_ = false;
};

enum class ImuCalStatus : std::uint8_t {
  kOk = 0,
  kTooFewStill,     ///< not enough still windows yet (gyro), or fewer than 6 poses (acc)
  kAxisNotCovered,  ///< acc: some axis never pointed up or down (missing_axes() says which)
  kNoConvergence,   ///< acc: Gauss-Newton did not converge or gave an implausible scale
};

constexpr const char* to_string(ImuCalStatus s) {
  switch (s) {
    case ImuCalStatus::kOk:
      return "ok";
    case ImuCalStatus::kTooFewStill:
      return "not enough still data";
    case ImuCalStatus::kAxisNotCovered:
      return "an axis was never held up or down";
    case ImuCalStatus::kNoConvergence:
      return "the fit did not converge";
  }
  return "unknown";
}

template <typename T>
struct GyroBiasParams {
  StillParams<T> still{};
  /// Still windows needed (5 s at the default window).
  std::uint16_t min_still_windows = 5;
};

template <typename T>
struct GyroBiasResult {
  Vec3<T> bias_rad_s = Vec3<T>::Zero();
  Vec3<T> std_rad_s = Vec3<T>::Zero();  ///< per-axis standard deviation at rest
  std::uint32_t still_samples = 0;
  std::uint32_t moving_windows = 0;
  ImuCalStatus status = ImuCalStatus::kTooFewStill;
  bool ok() const { return status == ImuCalStatus::kOk; }
};

/// Gyro bias: the mean of the still windows.
template <typename T>
class GyroBiasCalibrator {
 public:
  using Scalar = T;
  explicit GyroBiasCalibrator(const GyroBiasParams<T>& p = GyroBiasParams<T>{}) : p_(p) {}
  void reset() { *this = GyroBiasCalibrator(p_); }
  void add(const Vec3<T>& gyr_rad_s, const Vec3<T>& acc_m_s2) {
    if (!window_.add(gyr_rad_s, acc_m_s2, p_.still)) return;
    if (window_.still()) {
      total_.merge(window_.gyr());
      ++still_windows_;
    } else {
      ++moving_windows_;
    }
  }
  std::uint16_t still_windows() const { return still_windows_; }
  bool enough() const { return still_windows_ >= p_.min_still_windows; }
  GyroBiasResult<T> result() const {
    GyroBiasResult<T> r;
    r.bias_rad_s = total_.mean;
    r.std_rad_s = total_.stddev();
    r.still_samples = total_.n;
    r.moving_windows = moving_windows_;
    r.status = enough() ? ImuCalStatus::kOk : ImuCalStatus::kTooFewStill;
    return r;
  }
  const GyroBiasParams<T>& params() const { return p_; }

 private:
  GyroBiasParams<T> p_;
  StillWindow<T> window_;
  Moments3<T> total_;
  std::uint16_t still_windows_ = 0;
  std::uint16_t moving_windows_ = 0;
};

template <typename T>
struct AccCalParams {
  StillParams<T> still{};
  /// The specific force at rest [m/s^2]: standard gravity, as the driver scales (a local value,
  /// 9.78-9.83, calibrates to local gravity instead).
  T gravity_m_s2 = T(9.80665);
  /// A still window within this of a pose joins it [deg]; else it starts a new pose.
  T pose_merge_deg = T(10);
  /// Gauss-Newton iterations at most, and the step [m/s^2 or 1] below which it has converged
  /// (1000 rounding units of T: 2e-13 in double, 1e-4 in float).
  int max_iterations = 30;
  T converged_step = T(1000) * std::numeric_limits<T>::epsilon();
  /// A scale outside [1 - this, 1 + this] or an offset above max_offset_m_s2 is implausible.
  T max_scale_error = T(0.2);
  T max_offset_m_s2 = T(3);
};

template <typename T>
struct AccCalResult {
  Vec3<T> offset_m_s2 = Vec3<T>::Zero();
  Vec3<T> scale = Vec3<T>::Ones();
  T residual_m_s2 = T(0);         ///< RMS of |a| - g over the poses after calibration
  T residual_before_m_s2 = T(0);  ///< the same before
  int poses = 0;
  std::uint8_t missing_axes = 0;  ///< bit 2k: +axis k never up, bit 2k+1: never down
  int iterations = 0;
  ImuCalStatus status = ImuCalStatus::kTooFewStill;
  bool ok() const { return status == ImuCalStatus::kOk; }
};

/// Accelerometer offsets and scales from still poses (at most kMaxPoses).
template <typename T, int kMaxPoses = 12>
class AccPoseCalibrator {
 public:
  using Scalar = T;
  struct Pose {
    Vec3<T> mean_m_s2 = Vec3<T>::Zero();
    std::uint32_t samples = 0;
  };

  explicit AccPoseCalibrator(const AccCalParams<T>& p = AccCalParams<T>{}) : p_(p) {}
  void reset() { *this = AccPoseCalibrator(p_); }

  void add(const Vec3<T>& gyr_rad_s, const Vec3<T>& acc_m_s2) {
    if (!window_.add(gyr_rad_s, acc_m_s2, p_.still)) return;
    if (!window_.still()) {
      ++moving_windows_;
      return;
    }
    using std::cos;
    const Moments3<T>& w = window_.acc();
    const T n = w.mean.norm();
    if (!(n > T(0))) return;
    const T cos_merge = cos(p_.pose_merge_deg * T(0.017453292519943295));
    for (int i = 0; i < n_; ++i) {
      const T ni = poses_[i].mean_m_s2.norm();
      if (poses_[i].mean_m_s2.dot(w.mean) >= cos_merge * n * ni) {
        const T a = T(poses_[i].samples), b = T(w.n);
        poses_[i].mean_m_s2 = (poses_[i].mean_m_s2 * a + w.mean * b) / (a + b);
        poses_[i].samples += w.n;
        return;
      }
    }
    if (n_ == kMaxPoses) {
      ++dropped_;
      return;
    }
    poses_[n_].mean_m_s2 = w.mean;
    poses_[n_].samples = w.n;
    ++n_;
  }
  int poses() const { return n_; }
  const Pose& pose(int i) const { return poses_[i]; }
  std::uint16_t moving_windows() const { return moving_windows_; }
  /// Still windows that found no room (more than kMaxPoses distinct poses).
  std::uint16_t dropped_windows() const { return dropped_; }
  /// Bit 2k: no pose with axis k up (within 45 deg); bit 2k+1: none with it down.
  std::uint8_t missing_axes() const {
    std::uint8_t seen = 0;
    const T c45 = T(0.70710678118654752);
    for (int i = 0; i < n_; ++i) {
      const Vec3<T>& a = poses_[i].mean_m_s2;
      const T nrm = a.norm();
      for (int k = 0; k < 3; ++k) {
        if (a(k) >= c45 * nrm) seen |= static_cast<std::uint8_t>(1u << (2 * k));
        if (a(k) <= -c45 * nrm) seen |= static_cast<std::uint8_t>(1u << (2 * k + 1));
      }
    }
    return static_cast<std::uint8_t>(~seen & 0x3Fu);
  }
  bool enough() const { return n_ >= 6 && missing_axes() == 0; }

  /// Gauss-Newton on the poses (top of this file).
  AccCalResult<T> result() const {
    AccCalResult<T> r;
    r.poses = n_;
    r.missing_axes = missing_axes();
    if (n_ < 6) return r;
    if (r.missing_axes != 0) {
      r.status = ImuCalStatus::kAxisNotCovered;
      return r;
    }
    using std::abs;
    using std::sqrt;
    const T g = p_.gravity_m_s2;
    Vec3<T> o = Vec3<T>::Zero(), s = Vec3<T>::Ones();
    auto rms = [&](const Vec3<T>& oo, const Vec3<T>& ss) {
      T sum = T(0);
      for (int i = 0; i < n_; ++i) {
        const T e = (poses_[i].mean_m_s2 - oo).cwiseProduct(ss).norm() - g;
        sum += e * e;
      }
      return sqrt(sum / T(n_));
    };
    r.residual_before_m_s2 = rms(o, s);
    bool converged = false;
    for (int it = 0; it < p_.max_iterations && !converged; ++it) {
      Eigen::Matrix<T, 6, 6> jtj = Eigen::Matrix<T, 6, 6>::Zero();
      Eigen::Matrix<T, 6, 1> jtr = Eigen::Matrix<T, 6, 1>::Zero();
      for (int i = 0; i < n_; ++i) {
        const Vec3<T> d = poses_[i].mean_m_s2 - o;
        const Vec3<T> v = d.cwiseProduct(s);
        const T nv = v.norm();
        if (!(nv > T(0))) continue;
        const T e = nv - g;
        Eigen::Matrix<T, 6, 1> j;
        // d|v|/do_k = -v_k s_k / |v|, d|v|/ds_k = v_k d_k / |v|.
        for (int k = 0; k < 3; ++k) {
          j(k) = -v(k) * s(k) / nv;
          j(3 + k) = v(k) * d(k) / nv;
        }
        jtj += j * j.transpose();
        jtr += j * e;
      }
      const Eigen::LDLT<Eigen::Matrix<T, 6, 6>> ldlt(jtj);
      if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) break;
      const Eigen::Matrix<T, 6, 1> step = ldlt.solve(-jtr);
      if (!all_finite(step)) break;
      o += step.template head<3>();
      s += step.template tail<3>();
      r.iterations = it + 1;
      converged = step.template lpNorm<Eigen::Infinity>() < p_.converged_step;
    }
    r.offset_m_s2 = o;
    r.scale = s;
    r.residual_m_s2 = rms(o, s);
    const bool plausible = (s.array() - T(1)).abs().maxCoeff() <= p_.max_scale_error &&
                           o.cwiseAbs().maxCoeff() <= p_.max_offset_m_s2;
    r.status = converged && plausible ? ImuCalStatus::kOk : ImuCalStatus::kNoConvergence;
    return r;
  }
  const AccCalParams<T>& params() const { return p_; }

 private:
  AccCalParams<T> p_;
  StillWindow<T> window_;
  Pose poses_[kMaxPoses];
  int n_ = 0;
  std::uint16_t moving_windows_ = 0;
  std::uint16_t dropped_ = 0;
};

}  // namespace bracelet::kernels
