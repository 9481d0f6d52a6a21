// The calibration pose: every recording and every node start begins with the arm hanging still,
// the segment frames then equal to the navigation frame (ENU). A unit's mounting q_seg_unit (its
// orientation in its segment's frame; q_nav_unit = q_nav_seg (x) q_seg_unit) is then its
// orientation at rest: the tilt from gravity, the rotation about the vertical from the magnetometer
// (or the reference's first pose). Afterwards every method takes q_nav_seg = q_nav_unit (x)
// q_seg_unit^*.
//
// RestDetector finds the rest instead of assuming it: blocks of samples whose gyro and
// accelerometer spread is small, whose means agree with the window's, and whose specific force is
// about g (as VQF's rest detection, on block statistics so that nothing is stored per sample).
// Pure: no heap, no I/O, no exceptions; double, float and fx::fixed_t.
#pragma once

#include <cstdint>

#include "bracelet/kernels/quaternion.hpp"
#include "bracelet/kernels/rotation.hpp"
#include "bracelet/kernels/scalar.hpp"

namespace bracelet::kernels {

template <typename T>
struct RestParams {
  /// Samples per block [-]: rest is judged on block statistics. Default 10 (0.1 s at 100 Hz).
  int block_samples = 10;
  /// Largest per-axis standard deviation of the gyro within a block [rad/s]. Default 0.035 (2
  /// deg/s, VQF's rest threshold): the tremor of a hanging arm is well below, a slow swing above.
  T gyr_std_max_rad_s = T(0.035);
  /// Largest per-axis standard deviation of the accelerometer within a block [m/s^2]. Default 0.3
  /// (VQF's 0.5 m/s^2 on a low-passed norm, here per axis and block).
  T acc_std_max_m_s2 = T(0.3);
  /// Largest difference of a block's mean from the window's mean: gyro [rad/s] (default 0.035) and
  /// accelerometer [m/s^2] (default 0.3); a slow drift of the arm breaks the window.
  T gyr_drift_max_rad_s = T(0.035);
  T acc_drift_max_m_s2 = T(0.3);
  /// Largest per-axis block mean of the gyro [rad/s]: a steady turn has no spread. Default 0.15
  /// (8.6 deg/s, above the MPU-9250's +-5 deg/s zero-rate offset).
  T gyr_mean_max_rad_s = T(0.15);
  /// | |mean specific force| - gravity | beyond this is not rest [m/s^2]. Default 1.5: the
  /// MPU-9250's +-3 % scale and +-60/80 mg offsets stay inside.
  T acc_norm_tol_m_s2 = T(1.5);
  T gravity_m_s2 = T(9.81);  ///< [m/s^2]
};

/// Means of one unit over a rest window: the gyro bias and the calibration pose's specific force
/// and field (sensor frame).
template <typename T>
struct RestMeans {
  Vec3<T> gyr_rad_s = Vec3<T>::Zero();
  Vec3<T> acc_m_s2 = Vec3<T>::Zero();
  Vec3<T> mag_uT = Vec3<T>::Zero();
  int samples = 0;      ///< samples in the window
  int mag_samples = 0;  ///< of which with a magnetometer sample
};

/// Online rest detection of one unit. add() one sample per tick; window_samples() is the length of
/// the current rest window (0 while moving), means() its means.
template <typename T>
class RestDetector {
 public:
  explicit RestDetector(const RestParams<T>& p = RestParams<T>{}) : p_(p) {}

  void reset() {
    blk_ = Block{};
    win_ = RestMeans<T>{};
  }

  /// One sample (mag_valid false: no magnetometer sample this tick). Returns true when the window
  /// grew by a whole block this call.
  bool add(const Vec3<T>& gyr_rad_s, const Vec3<T>& acc_m_s2, const Vec3<T>& mag_uT,
           bool mag_valid) {
    if (!all_finite(gyr_rad_s) || !all_finite(acc_m_s2)) {  // a bad sample breaks rest
      reset();
      return false;
    }
    blk_.gyr += gyr_rad_s;
    blk_.acc += acc_m_s2;
    blk_.gyr2 += Vec3<T>(gyr_rad_s.cwiseProduct(gyr_rad_s));
    blk_.acc2 += Vec3<T>(acc_m_s2.cwiseProduct(acc_m_s2));
    if (mag_valid && all_finite(mag_uT)) {
      blk_.mag += mag_uT;
      ++blk_.n_mag;
    }
    ++blk_.n;
    if (blk_.n < p_.block_samples) return false;
    const Block b = blk_;
    blk_ = Block{};
    if (!quiet(b)) {
      win_ = RestMeans<T>{};
      return false;
    }
    if (win_.samples > 0 && !agrees(b)) win_ = RestMeans<T>{};  // a new rest starts here
    // Running means (sums of a 2 s window would leave Q11.20's range).
    const T ib = T(1) / T(b.n);
    const T w = T(b.n) / T(win_.samples + b.n);
    win_.gyr_rad_s += (b.gyr * ib - win_.gyr_rad_s) * w;
    win_.acc_m_s2 += (b.acc * ib - win_.acc_m_s2) * w;
    win_.samples += b.n;
    if (b.n_mag > 0) {
      const T wm = T(b.n_mag) / T(win_.mag_samples + b.n_mag);
      win_.mag_uT += (b.mag / T(b.n_mag) - win_.mag_uT) * wm;
      win_.mag_samples += b.n_mag;
    }
    return true;
  }

  int window_samples() const { return win_.samples; }
  const RestMeans<T>& means() const { return win_; }

 private:
  /// Sums over one block (at most block_samples samples: they stay in Q11.20's range).
  struct Block {
    Vec3<T> gyr = Vec3<T>::Zero(), acc = Vec3<T>::Zero(), mag = Vec3<T>::Zero();
    Vec3<T> gyr2 = Vec3<T>::Zero(), acc2 = Vec3<T>::Zero();  ///< sums of squares
    int n = 0, n_mag = 0;
  };

  /// Small spread and rate within the block and a specific force of about g.
  bool quiet(const Block& b) const {
    using std::abs;
    const T inv = T(1) / T(b.n);
    const Vec3<T> mg = b.gyr * inv, ma = b.acc * inv;
    for (int i = 0; i < 3; ++i) {
      const T vg = b.gyr2(i) * inv - mg(i) * mg(i);
      const T va = b.acc2(i) * inv - ma(i) * ma(i);
      if (vg > p_.gyr_std_max_rad_s * p_.gyr_std_max_rad_s) return false;
      if (abs(mg(i)) > p_.gyr_mean_max_rad_s) return false;
      if (va > p_.acc_std_max_m_s2 * p_.acc_std_max_m_s2) return false;
    }
    return abs(norm(ma) - p_.gravity_m_s2) <= p_.acc_norm_tol_m_s2;
  }

  /// The block's means agree with the window's.
  bool agrees(const Block& b) const {
    using std::abs;
    const T ib = T(1) / T(b.n);
    for (int i = 0; i < 3; ++i) {
      if (abs(b.gyr(i) * ib - win_.gyr_rad_s(i)) > p_.gyr_drift_max_rad_s) return false;
      if (abs(b.acc(i) * ib - win_.acc_m_s2(i)) > p_.acc_drift_max_m_s2) return false;
    }
    return true;
  }

  RestParams<T> p_;
  Block blk_;
  RestMeans<T> win_;
};

/// A unit's mounting from the calibration pose's means (segment = navigation frame then): its
/// orientation from the specific force and the field (ENU, quat_from_acc_mag), or without a
/// magnetometer from the specific force alone (the rotation about the vertical, which is the
/// segment's long axis in the hanging pose, is then left at zero). False, q untouched, for an
/// unusable mean.
template <typename T>
inline bool mount_from_rest(const RestMeans<T>& m, Quat<T>& q_seg_unit) {
  if (m.samples <= 0) return false;
  if (m.mag_samples > 0) return quat_from_acc_mag(m.acc_m_s2, m.mag_uT, q_seg_unit);
  return quat_from_acc(m.acc_m_s2, q_seg_unit);
}

/// How a mounting from the still start (mount_from_rest) follows the accelerometer and
/// magnetometer biases it was computed with. With the mean specific force f and field m, u = f /
/// |f| the unit's up and e = (m x u) / |m x u|, n = u x e its east and north (unit frame), and the
/// bias errors d_a, d_m (true minus assumed), the true mounting is q_m (x) Exp(J_a d_a + J_m d_m):
///   J_a = [u]x / |f| + u (n x m)^T / (|f| |m x u|)      (tilt; and the heading through east)
///   J_m = -u e^T / |m x u|                               (heading)
/// from u' = u - d_a_perp / |f|, m' = m - d_m and the error of each axis v' = v - dm x v. Without a
/// field (mag_valid false) the heading is not the magnetometer's: J_m = 0 and J_a the tilt alone.
/// Zero matrices for an unusable f or m.
template <typename T>
inline void mount_bias_jacobians(const Vec3<T>& acc_mean_m_s2, const Vec3<T>& mag_mean_uT,
                                 bool mag_valid, Mat3<T>& j_acc, Mat3<T>& j_mag) {
  j_acc.setZero();
  j_mag.setZero();
  Vec3<T> u;
  if (!normalize_into(acc_mean_m_s2, u)) return;
  const T inv_g = T(1) / norm(acc_mean_m_s2);
  const Mat3<T> ux = skew(u);
  j_acc = ux * inv_g;
  if (!mag_valid) return;
  const Vec3<T> mxu = mag_mean_uT.cross(u);
  const T h = norm(mxu);
  if (!(h > T(0))) return;
  const Vec3<T> e = mxu / h;
  const Vec3<T> n = u.cross(e);
  j_acc += u * Vec3<T>(n.cross(mag_mean_uT)).transpose() * (inv_g / h);
  j_mag = -(u * e.transpose()) / h;
}

/// The tilt part alone (the accelerometer's, without a magnetometer): J = [u]x / |f|.
template <typename T>
inline Mat3<T> mount_tilt_jacobian_acc(const Vec3<T>& acc_mean_m_s2) {
  Mat3<T> ja, jm;
  mount_bias_jacobians(acc_mean_m_s2, Vec3<T>(Vec3<T>::Zero()), false, ja, jm);
  return ja;
}

/// The segment's orientation from the unit's: q_nav_seg = q_nav_unit (x) q_seg_unit^*.
template <typename T>
inline Quat<T> seg_from_unit(const Quat<T>& q_nav_unit, const Quat<T>& q_seg_unit) {
  return quat_mul(q_nav_unit, quat_conj(q_seg_unit));
}

}  // namespace bracelet::kernels
