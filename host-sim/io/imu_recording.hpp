// IMU recordings on the PC: BROAD trials (MATLAB 5 .mat) and CSV sample files, loaded into one
// shape.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace bracelet::hostsim {

/// One IMU recording at a constant rate, sensor frame, SI units. The optical reference (if any) is
/// sensor-to-ENU, scalar first, with NaN rows where tracking dropped.
struct ImuRecording {
  std::string name;         ///< file stem, e.g. "01_undisturbed_slow_rotation_A"
  std::string path;         ///< where it was read from
  double rate_hz = 0.0;     ///< sampling rate [Hz]
  std::vector<double> t_s;  ///< sample times [s] from the start (i / rate_hz for BROAD)
  std::vector<Eigen::Vector3d> gyr_rad_s;
  std::vector<Eigen::Vector3d> acc_m_s2;  ///< specific force
  std::vector<Eigen::Vector3d> mag_uT;
  std::vector<Eigen::Vector4d> ref_q_nav_body;  ///< empty when there is no reference
  std::vector<unsigned char> movement;          ///< 1 where in motion; empty = all samples count
  /// Samples with a non-finite gyro, accelerometer or magnetometer component (counted on load; the
  /// values are kept as NaN and the filters skip them, see run_orientation()).
  std::size_t nonfinite_gyr = 0, nonfinite_acc = 0, nonfinite_mag = 0;

  std::size_t size() const { return t_s.size(); }
  bool has_reference() const { return !ref_q_nav_body.empty(); }
};

/// Most samples a recording may hold, read or resampled: 10^7 (27.8 h at 100 Hz, 9.7 h at BROAD's
/// 285.7 Hz; about 2.5 GB in memory). A file or a rate that would give more is an error.
inline constexpr std::size_t kMaxImuSamples = 10000000;

/// Reads a BROAD trial (.mat: imu_gyr, imu_acc, imu_mag N x 3; opt_quat N x 4; movement N x 1;
/// sampling_rate) or a CSV (`t_s,gx,gy,gz,ax,ay,az,mx,my,mz[,qw,qx,qy,qz][,movement]`, header line
/// required). Every .mat field must be a real (not complex), dense, two-dimensional numeric matrix
/// (double, single, 8/16/32-bit integers or logical) of the expected shape, with at most
/// kMaxImuSamples rows; sparse, char, cell, struct, 64-bit integer and N-d arrays are refused by
/// name before their data is read. On failure returns false and sets `error` to a message that
/// names the file and what is wrong (missing field, wrong class or shape, bad line, too many
/// samples).
bool load_imu_recording(const std::string& path, ImuRecording& out, std::string& error);

/// Writes a recording as a BROAD-shaped MATLAB 5 file (used for the synthetic recording of a fresh
/// clone). Returns false with `error` set on failure.
bool write_broad_mat(const std::string& path, const ImuRecording& rec, std::string& error);

/// Resamples to `rate_hz` into `out` (a box filter of one output period of gyro/acc/mag; quaternion
/// slerp for the reference, NaN kept NaN; movement by nearest sample). Used to bring a 285.714 Hz
/// trial to the node's 100 Hz. False with `error` naming the recording when the rate is not
/// positive and finite or the result would hold more than kMaxImuSamples samples.
bool resample(const ImuRecording& in, double rate_hz, ImuRecording& out, std::string& error);

}  // namespace bracelet::hostsim
