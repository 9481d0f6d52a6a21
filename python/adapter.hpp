// The Python module's C++ side (python/README.md): what `import bracelet` exposes, in plain C++
// (Eigen and std types, no pybind11), over the kernels and host-sim's whole-recording glue. This
// layer is the one place to update when a kernel's interface changes; module.cpp only converts
// to and from numpy.
//
// Bad input throws std::invalid_argument (Python: ValueError) naming the argument, the row or the
// setting; a file that cannot be read throws std::runtime_error (Python: RuntimeError).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "bracelet/kernels/arm_fusion.hpp"
#include "bracelet/kernels/arm_imu_only.hpp"
#include "bracelet/kernels/imu_uwb.hpp"
#include "bracelet/kernels/madgwick.hpp"
#include "bracelet/kernels/orient_eskf.hpp"
#include "bracelet/kernels/uwb_ekf.hpp"
#include "sim/recording.hpp"

namespace bracelet::python_api {

using Vec3 = Eigen::Vector3d;
using Quat = Eigen::Vector4d;  ///< scalar first
using Mat3 = Eigen::Matrix3d;
/// N x k arrays, one sample per row (numpy's C order).
using Rows = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
/// Settings by name: numbers in SI units, switches 0 or 1.
using Settings = std::map<std::string, double>;

// ---- Orientation --------------------------------------------------------------------------

/// What update_batch() returns: the orientation after each sample and the filter's flags.
struct OrientBatch {
  Rows q_nav_body;  ///< N x 4
  std::vector<std::uint16_t> flags;
};

/// The paper's Madgwick filter (kernels/madgwick.hpp), one sample at a time.
class Madgwick {
 public:
  /// integration: "euler" (eq. 7/20) or "rk4" (eq. 8/21).
  Madgwick(double sample_period_s, double beta_rad_s, const std::string& integration,
           bool use_magnetometer);
  void reset(const Quat& q_nav_body);
  /// One sample: gyro [rad/s], specific force [m/s^2], field [uT]. Returns MadgwickFlag bits.
  std::uint16_t update(const Vec3& gyr_rad_s, const Vec3& acc_m_s2, const Vec3& mag_uT);
  /// Every row of the N x 3 arrays in turn, from the current state.
  OrientBatch update_batch(const Rows& gyr_rad_s, const Rows& acc_m_s2, const Rows& mag_uT);
  Quat q_nav_body() const { return f_.state().q_nav_body; }
  const kernels::MadgwickParams<double>& params() const { return f_.params(); }

 private:
  kernels::Madgwick<double> f_;
};

/// The project's orientation filter `best` (kernels/orient_eskf.hpp), one sample at a time.
class OrientEskf {
 public:
  /// settings: OrientEskfParams members by name (orient_eskf.hpp; host-sim orient --best-params).
  OrientEskf(double sample_period_s, bool use_magnetometer, const Settings& settings);
  void reset(const Quat& q_nav_body);
  std::uint16_t update(const Vec3& gyr_rad_s, const Vec3& acc_m_s2, const Vec3& mag_uT);
  OrientBatch update_batch(const Rows& gyr_rad_s, const Rows& acc_m_s2, const Rows& mag_uT);
  Quat q_nav_body() const { return f_.state().q_nav_body; }
  Vec3 gyr_bias_rad_s() const { return f_.gyr_bias_rad_s(); }
  bool rest() const { return rest_; }

 private:
  kernels::OrientEskf<double> f_;
  bool rest_ = false;
};

/// The initial orientation host-sim uses: up from the accelerometer, east = m x up. False when
/// the samples are unusable (zero, non-finite, parallel).
bool quat_from_acc_mag(const Vec3& acc_m_s2, const Vec3& mag_uT, Quat& q);
bool quat_from_acc(const Vec3& acc_m_s2, Quat& q);

/// A whole recording through host-sim orient's run (orient/run_orientation.hpp): the initial
/// orientation from the first usable sample, then every sample.
struct OrientRun {
  Rows q_nav_body;  ///< N x 4
  std::size_t init_sample = 0, skipped_gyr = 0, skipped_acc = 0, skipped_mag = 0;
};
/// filter: madgwick-euler | madgwick-rk4 | best; scalar: double | float | fixed; beta_rad_s < 0:
/// the default; best: OrientEskfParams by name.
OrientRun orient(const Rows& gyr_rad_s, const Rows& acc_m_s2, const Rows& mag_uT, double rate_hz,
                 const std::string& filter, const std::string& scalar, double beta_rad_s,
                 bool use_magnetometer, const Settings& best);

/// A BROAD trial (.mat) or an IMU CSV as host-sim reads it (io/imu_recording.hpp).
struct ImuRecordingArrays {
  std::string name;
  double rate_hz = 0;
  std::vector<double> t_s;
  Rows gyr_rad_s, acc_m_s2, mag_uT;  ///< N x 3
  Rows ref_q_nav_body;               ///< N x 4, or 0 rows without a reference
  std::vector<double> movement;      ///< empty: every sample counts
};
ImuRecordingArrays read_imu_recording(const std::string& path);

// ---- UWB ----------------------------------------------------------------------------------

/// One range's diagnostics (kernels/kalman_update.hpp ScalarUpdateDiag, in m and m^2).
struct RangeDiag {
  double innovation_m = 0, innovation_var_m2 = 0, test_ratio = 0, weight = 1;
  bool rejected = true;
  std::string status;  ///< applied | rejected_gate | invalid_model | numerical_fault |
                       ///< not_initialised
};

/// The paper's UWB EKF (eq. 22-26, kernels/uwb_ekf.hpp).
class UwbPaperEkf {
 public:
  /// anchors: n x 3 [m] (1..8); settings: p0_var_m2, process_var_m2, range_sigma_m,
  /// min_distance_m.
  UwbPaperEkf(const Rows& anchors_nav_m, const Settings& settings);
  void reset(const Vec3& p0_nav_m);
  /// One round: ranges [m] of the anchors whose `have` is true. Returns how many were applied;
  /// last_diag() has one entry per anchor.
  int update_round(const std::vector<double>& ranges_m, const std::vector<bool>& have);
  Vec3 p_nav_m() const { return f_.state().p_nav_m; }
  Mat3 P_m2() const { return f_.state().P_m2; }
  const std::vector<RangeDiag>& last_diag() const { return diag_; }

 private:
  kernels::UwbPaperEkf<double> f_;
  int n_ = 0;
  std::vector<RangeDiag> diag_;
};

/// The robust UWB EKF for real ranges (kernels/uwb_ekf.hpp UwbRobustEkf).
class UwbRobustEkf {
 public:
  /// anchors: n x 3 [m] (3..8); range_bias_m: n calibration biases or empty (zero);
  /// settings: UwbRobustParams by name (python/README.md), motion 0 = random walk, 1 =
  /// constant velocity; bias_states 0 none, 1 common, 2 per anchor.
  UwbRobustEkf(const Rows& anchors_nav_m, const std::vector<double>& range_bias_m,
               const Settings& settings);
  void start_at(const Vec3& p_nav_m) { f_.start_at(p_nav_m); }
  void reset() { f_.reset(); }
  /// dt_s since the previous range (>= 0), anchor index 0..n-1, range [m], sigma scale (> 0).
  RangeDiag step(double dt_s, int anchor, double range_m, double sigma_scale);
  Vec3 position() const { return f_.position(); }
  Vec3 velocity() const { return f_.state().x.segment<3>(3); }
  bool initialised() const { return f_.initialised(); }
  /// Every range in turn; rows where the filter has no position are NaN.
  struct Batch {
    Rows p_nav_m;  ///< N x 3 after each range
    std::vector<RangeDiag> diag;
  };
  Batch update_batch(const std::vector<double>& dt_s, const std::vector<int>& anchor,
                     const std::vector<double>& range_m, const std::vector<double>& sigma_scale);

 private:
  kernels::UwbRobustEkf<double> f_;
  int n_ = 0;
};

// ---- Arm ----------------------------------------------------------------------------------

/// arm.json's geometry (kernels/arm_model.hpp ArmParams), by arm.json's key names:
/// shoulder_nominal_m, upper_arm_length_m, forearm_length_m, upper_arm.offset_m,
/// upper_arm.tag_offset_m, forearm.offset_m, forearm.tag_offset_m. Missing keys keep the
/// defaults.
using ArmGeometry = std::map<std::string, std::vector<double>>;
kernels::ArmParams<double> arm_params(const ArmGeometry& g);
ArmGeometry arm_geometry(const kernels::ArmParams<double>& a);

/// Every point of the arm for one pose (kernels/arm_model.hpp ArmPose), by name: shoulder,
/// elbow, wrist, unit_ua, unit_fa, tag_ua, tag_fa.
std::map<std::string, Vec3> pose_points(const kernels::ArmPose<double>& p);
std::map<std::string, Vec3> arm_forward(const ArmGeometry& g, const Quat& q_nav_ua,
                                        const Quat& q_nav_fa);

/// One unit's IMU sample as a row: gx gy gz [rad/s] ax ay az [m/s^2] mx my mz [uT].
kernels::ImuSample<double> imu_sample(const Eigen::Matrix<double, 9, 1>& row);

/// The paper's IMU-only arm methods (kernels/arm_imu_only.hpp).
class ArmImuOnly {
 public:
  /// integration euler | rk4; orient_filter madgwick | best.
  ArmImuOnly(const ArmGeometry& arm, double sample_period_s, double beta_rad_s,
             const std::string& integration, const std::string& orient_filter,
             const Vec3& gyr_bias_ua_rad_s, const Vec3& gyr_bias_fa_rad_s);
  void reset(const Quat& q_nav_ua, const Quat& q_nav_fa) { f_.reset(q_nav_ua, q_nav_fa); }
  std::uint16_t step(const Eigen::Matrix<double, 9, 1>& imu_ua,
                     const Eigen::Matrix<double, 9, 1>& imu_fa);
  Quat q_nav_ua() const { return f_.q_nav_ua(); }
  Quat q_nav_fa() const { return f_.q_nav_fa(); }
  std::map<std::string, Vec3> pose() const { return pose_points(f_.pose()); }

 private:
  kernels::ArmImuOnly<double> f_;
};

/// The paper's IMU/UWB Kalman filter (kernels/imu_uwb.hpp), as written or corrected.
class ImuUwbArm {
 public:
  /// fixes: "paper", "corrected" or a comma list (host-sim eval-arm --fixes).
  ImuUwbArm(const ArmGeometry& arm, double sample_period_s, double beta_rad_s,
            const std::string& fixes, const Vec3& gyr_bias_ua_rad_s, const Vec3& gyr_bias_fa_rad_s);
  void reset(const Vec3& p_ua_m, const Quat& q_nav_ua, const Vec3& p_fa_m, const Quat& q_nav_fa) {
    f_.reset(p_ua_m, q_nav_ua, p_fa_m, q_nav_fa);
  }
  /// One tick; uwb_*: a fresh UWB tag position or null.
  std::uint16_t step(const Eigen::Matrix<double, 9, 1>& imu_ua,
                     const Eigen::Matrix<double, 9, 1>& imu_fa, const Vec3* uwb_ua,
                     const Vec3* uwb_fa);
  Vec3 p_ua_m() const { return f_.upper_arm().state().p_nav_m; }
  Vec3 p_fa_m() const { return f_.forearm().state().p_nav_m; }
  Quat q_nav_ua() const { return f_.upper_arm().state().q_nav_body; }
  Quat q_nav_fa() const { return f_.forearm().state().q_nav_body; }

 private:
  kernels::ImuUwbArm<double> f_;
};

/// The tightly coupled arm filter `best` (kernels/arm_fusion.hpp), one measurement at a time.
class ArmFusion {
 public:
  /// anchors: 4 x 3 [m]; settings: app/best_settings.hpp's names (host-sim eval-fusion --set).
  ArmFusion(const ArmGeometry& arm, const Rows& anchors_nav_m, double sample_period_s,
            const Settings& settings);
  /// Orientations, gyro biases, a clean field sample of the upper arm (zero: learnt) and,
  /// optional, the first gyro samples (the previous samples of the first propagation).
  void reset(const Quat& q_nav_ua, const Quat& q_nav_fa, const Vec3& b_ua_rad_s,
             const Vec3& b_fa_rad_s, const Vec3& mag_ref_uT, const Vec3* gyr_ua_rad_s,
             const Vec3* gyr_fa_rad_s);
  void propagate(const Vec3& gyr_ua_rad_s, const Vec3& gyr_fa_rad_s) {
    f_.propagate(gyr_ua_rad_s, gyr_fa_rad_s);
  }
  /// segment: "upper_arm" | "forearm".
  int update_accelerometer(const std::string& segment, const Vec3& acc_m_s2);
  bool update_magnetometer(const std::string& segment, const Vec3& mag_uT);
  bool update_elbow() { return f_.update_elbow(); }
  /// tag: "upper_arm" | "forearm"; anchor index 0..3; age_s: how long before this tick.
  RangeDiag update_range(const std::string& tag, int anchor, double range_m, double age_s);
  std::map<std::string, Vec3> pose() const { return pose_points(f_.pose()); }
  /// The nominal state by name (q_nav_ua, q_nav_fa: 4; biases, shoulder: 3; range_bias_m: 8).
  std::map<std::string, std::vector<double>> state() const;
  /// The error-state covariance (kernels::ArmFusionIdx::kN square).
  Rows covariance() const { return f_.state().P; }
  std::map<std::string, std::uint32_t> counters() const;

 private:
  kernels::ArmFusion<double> f_;
};

/// A recording folder (sim/recording.hpp) as arrays, by its file names:
struct RecordingArrays {
  Rows anchors;                     ///< n x 4: id, x_m, y_m, z_m
  ArmGeometry arm;                  ///< arm.json
  Rows imu_upper_arm, imu_forearm;  ///< N x 10: t_s, gx gy gz, ax ay az, mx my mz
  Rows uwb_upper_arm, uwb_forearm;  ///< M x 3: t_s, anchor id, range_m
  /// R x 15: t_s, ua_x ua_y ua_z, ua_qw..ua_qz, fa_x fa_y fa_z, fa_qw..fa_qz; 0 rows: none.
  Rows reference;
};
RecordingArrays read_recording(const std::string& dir);
/// Checks the arrays as the folder reader checks its files and builds the recording; throws
/// std::invalid_argument naming the array and the row.
hostsim::Recording to_recording(const RecordingArrays& a);

/// A whole recording through one arm method, as host-sim eval-arm (sim/eval_arm.hpp) and, for
/// `best`, eval-fusion (fusion/run_fusion.hpp) run it.
struct ArmRun {
  std::vector<double> t_s;
  Rows p_ua_m, p_fa_m;      ///< N x 3 unit positions
  Rows q_nav_ua, q_nav_fa;  ///< N x 4 (0 rows for uwb and best)
};
/// method: imu_euler | imu_rk4 | uwb | imu_uwb | imu_uwb_literal | imu_uwb_corrected | best.
/// still_s: the still start [s] (gyro bias, initial orientation, mountings; 0: the recording's
/// arm still_s, else detected); beta_rad_s < 0: default; best: settings by name;
/// mount_calibration false: sensor = segment frame (the paper's assumption).
ArmRun run_arm(const RecordingArrays& rec, const std::string& method, bool init_from_reference,
               double still_s, double beta_rad_s, const Settings& best, bool mount_calibration);

}  // namespace bracelet::python_api
