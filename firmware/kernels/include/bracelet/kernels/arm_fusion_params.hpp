// The parameters of the arm filter (arm_fusion.hpp), its counters and where it starts (the still
// start's result or given poses). Every default was chosen on simulated tuning seeds and evaluated
// on others (host-sim/fusion/README.md, "Tuning and evaluation sets").
#pragma once

#include <cstdint>

#include "bracelet/kernels/fixed.hpp"
#include "bracelet/kernels/joint_axes.hpp"
#include "bracelet/kernels/quaternion.hpp"
#include "bracelet/kernels/scalar.hpp"

namespace bracelet::kernels {

template <typename T>
struct ArmFusionParams {
  /// Sample period of the propagation [s]. Default 0.01 s: the node's 100 Hz loop.
  T sample_period_s = T(0.01);
  // ---- process noise
  /// Angle random walk [rad/s/sqrt(Hz)]. Default 1e-2: the MPU9250's 1.7e-4 plus the unmodelled
  /// 0.7 % cross-axis errors at ~1 rad/s (chosen when the 1 % scale error was unmodelled too). All
  /// defaults of this struct were chosen on simulated seeds 1-2 of the `paper` profile
  /// (host-sim/fusion/README.md) and evaluated on others.
  T gyr_noise_rad_s_rt_hz = T(1e-2);
  /// A gyro sample whose rate exceeds this on any axis is a fault, not a rotation: the tick is not
  /// propagated (counted in gyr_skipped). Default 50 rad/s, above the MPU-9250's largest full
  /// scale (2000 deg/s = 34.9 rad/s): the driver flags clipped samples; this catches what reaches
  /// the filter without a driver (recorded data, a corrupt bus).
  T gyr_max_rad_s = T(50);
  /// Gyro bias random walk [rad/s^2/sqrt(Hz)]. Default 2e-5 (Gauss-Markov 0.005 dps, tau 100 s).
  T gyr_bias_rw_rad_s2_rt_hz = T(2e-5);
  /// Shoulder random walk [m/sqrt(s)]. Default 2e-4: the shoulder of a standing subject moves by
  /// mm over a minute (the `paper` profile has none); larger sway needs a larger value.
  T shoulder_rw_m_rt_s = T(2e-4);
  /// Range-bias random walk [m/sqrt(s)]. Default 1e-4 (antenna delay drifts with temperature).
  T range_bias_rw_m_rt_s = T(1e-4);
  // ---- initial standard deviations (reset())
  T att0_sigma_rad = T(0.05);  ///< [rad], about 3 deg (the still start's acc/mag pose)
  /// [rad] of a given start pose (motion capture, ArmFusionStart::pose_given). Default 0.01 (0.6
  /// deg): the reference's own accuracy; with 3 deg the still start's accelerometer, bias and
  /// all, would tilt a pose that was right.
  T att0_given_sigma_rad = T(0.01);
  T bias0_sigma_rad_s = T(0.003);  ///< [rad/s], after the still-period mean
  /// [m] around arm.json's shoulder_nominal_m: the nominal is a measurement (3 mm: a marker or a
  /// calibration pose); the range biases are not separable from a free shoulder at 5 cm ranges.
  T shoulder0_sigma_m = T(0.003);
  T range_bias0_sigma_m = T(0.05);  ///< [m] residual bias after the antenna-delay calibration
  /// false: the range biases are held at their reset value (their covariance stays 0).
  bool estimate_range_bias = true;
  /// Accelerometer bias: initial sigma [m/s^2] (MPU9250 zero-g offset +-60 mg as 3 sigma) and
  /// random walk [m/s^2/sqrt(s)]; false: held at zero.
  T acc_bias0_sigma_m_s2 = T(0.2);
  T acc_bias_rw_m_s2_rt_s = T(1e-4);
  bool estimate_acc_bias = true;
  /// Magnetometer hard-iron residual: initial sigma [uT] and random walk [uT/sqrt(s)]; false:
  /// held at zero.
  T mag_bias0_sigma_uT = T(2);
  T mag_bias_rw_uT_rt_s = T(0.01);
  bool estimate_mag_bias = true;
  /// Gyro scale-factor error per axis (w_meas = (1 + k) w + b, diagonal k): initial sigma [-]
  /// (MPU9250 sensitivity tolerance +-3 % as 3 sigma) and random walk [1/sqrt(s)]; false: held at
  /// zero. Why a state and not more angle random walk: a scale error is a deterministic error of
  /// the motion (1 % of a 70 deg raise is 0.7 deg at the top, every repetition, same sign), not
  /// white noise; treated as white it biases the inclination while the arm is raised.
  T gyr_scale0_sigma = T(0.01);
  T gyr_scale_rw_rt_s = T(1e-5);
  /// Default off for fixed point: there the per-tick scale random walk (1e-12) rounds to zero, so
  /// the states cost time on the Cortex-M3 image for no gain (host-sim/fusion/README.md, "Design
  /// notes of arm_fusion.hpp").
  bool estimate_gyr_scale = !fx::is_fixed_v<T>;
  /// Shoulder girdle: the glenohumeral centre rises and moves forward as the arm is raised
  /// (scapulohumeral rhythm: several cm at 90 deg of elevation), which the fixed shoulder above
  /// cannot follow (its random walk is mm per minute). Modelled as s + g e with e the humeral
  /// elevation and g a constant nav-frame gain per subject [m/rad], estimated from the ranges.
  /// Initial sigma per axis [m/rad] (default 0.01, chosen on paper-real seeds 1-2 among 0.01,
  /// 0.02, 0.03 and 0.05; host-sim/fusion/README.md) and random walk [m/rad/sqrt(s)] (default
  /// 1e-4, not tuned: 0.8 mm/rad over a minute, a subject's rhythm barely changes in a session);
  /// false (default): held at zero, the rigid model, and left out of every update.
  T girdle0_sigma_m_per_rad = T(0.01);
  T girdle_rw_m_per_rad_rt_s = T(1e-4);
  bool estimate_girdle = false;
  /// Mounting error: a unit strapped to the arm sits a few degrees off its segment's axes, so the
  /// segment (and with it the elbow, the other unit and the hinge) is where the unit's orientation
  /// rotated back by q_m puts it. Estimated from the ranges as the arm turns (a constant rotation
  /// of the lever arms, unlike the nav-fixed shoulder and range biases). Initial sigma per axis
  /// [rad] (default 0.05, about 3 deg: a strap by eye) and random walk [rad/sqrt(s)] (default 1e-4:
  /// 0.05 deg over a minute, a strap that does not slip); false: held at identity.
  T mount0_sigma_rad = T(0.05);
  T mount_rw_rad_rt_s = T(1e-4);
  bool estimate_mount = false;
  // ---- UWB ranges
  T range_sigma_m = T(0.06);  ///< range noise [m] (DW1000 5-10 cm); the start of the adaptation
  /// The range noise learnt from the ranges themselves (adaptive R, Sage-Husa): every accepted
  /// range moves the variance towards y^2 - h P h^T with weight 1 / range_noise_memory, kept within
  /// [range_sigma_min_m^2, range_sigma_max_m^2]; a system noisier or cleaner than the default
  /// then gets the weight it deserves. Default false (range_sigma_m throughout): where the
  /// default fits the radio it costs a little; for a radio of unknown noise turn it on.
  bool adapt_range_noise = false;
  T range_noise_memory = T(500);  ///< [ranges] (about 6 s of two tags at 10 Hz)
  /// [m]: below the DW1000's line-of-sight noise (5-10 cm), so a run of lucky ranges cannot make
  /// the filter overconfident.
  T range_sigma_min_m = T(0.03);
  /// [m]: NLOS excesses beyond this fail the gate anyway; a larger R would only let them in.
  T range_sigma_max_m = T(0.3);
  T range_gate_chi2 = T(9);            ///< chi-square gate, 1 dof (3 sigma)
  T range_huber_k = T(2);              ///< Huber threshold [sigma]
  T range_max_innovation_m = T(0.25);  ///< innovations beyond this are rejected [m]
  T min_distance_m = T(0.05);          ///< range model invalid this close to an anchor [m]
  // ---- accelerometer tilt
  T gravity_m_s2 = T(9.81);  ///< [m/s^2]
  /// Direction noise of the unit up vector [-]. Default 0.1: not the sensor's white noise (1e-3)
  /// but what makes 100 correlated samples a second (scale, cross-axis, unmodelled acceleration)
  /// count as little as they are worth.
  T acc_sigma = T(0.1);
  T acc_dev_scale_m_s2 = T(0.3);          ///< R grows with (| |a| - g | / this)^2 [m/s^2]
  T acc_reject_m_s2 = T(3);               ///< | |a| - g | beyond this: not used [m/s^2]
  T acc_gate_chi2 = T(16);                ///< chi-square gate per component
  T acc_huber_k = T(2);                   ///< Huber threshold [sigma]
  bool acc_compensate_kinematics = true;  ///< subtract the chain's predicted linear acceleration
  // ---- magnetometer heading
  bool use_magnetometer = true;
  /// Heading noise [rad]. Default 0.3: per sample, at 100 Hz, for errors that are correlated
  /// (soft iron 1 %, the residual of the hard-iron state), so that the ranges hold heading.
  T mag_sigma_rad = T(0.3);
  T mag_norm_tol = T(0.08);  ///< | |m| / |m_ref| - 1 | beyond this: disturbed [-]
  T mag_dip_tol = T(0.06);   ///< |sin dip - sin dip_ref| beyond this: disturbed [-]
  T mag_gate_chi2 = T(9);    ///< chi-square gate on the heading innovation
  T mag_huber_k = T(2);      ///< Huber threshold [sigma]
  /// Heading consistency: the heading innovation low-passed with this time constant [s] ...
  T mag_innov_tau_s = T(2);
  /// ... beyond this the field is taken as disturbed [rad]. A disturbance at right angles to the
  /// field barely changes its norm and dip (second order), but the heading it gives drifts away
  /// from the one the ranges hold through the chain.
  T mag_innov_tol_rad = T(0.03);
  // ---- elbow constraint
  bool use_elbow_constraint = true;
  /// Noise of the constraint j1^T (M - mean M) j2 per 100 Hz sample [rad]: the relative
  /// orientation's error and a real elbow's departure from two fixed axes.
  T elbow_sigma_rad = T(0.03);
  /// The elbow's axes, estimated from the motion (joint_axes.hpp); their sample period is the
  /// window's (aux_period_ticks * sample_period_s, set at reset).
  ElbowAxesParams<T> elbow_axes{};
  /// Chi-square gate on the constraint's innovation (its variance with the axes' share): a window
  /// whose data contradict the constraint is not applied (counted in elbow_gated).
  T elbow_gate_chi2 = T(9);
  // ---- mounting (the calibration pose, calibration_pose.hpp)
  /// When the mountings came from the still start's accelerometer and magnetometer, they follow
  /// those sensors' bias states (FusionMounting), so that what the ranges learn of a bias corrects
  /// the mounting too. false: held at the calibration's.
  bool mount_follows_acc_bias = true;
  /// How well the hanging pose puts the segments' frames on the navigation frame: tilt [rad].
  /// Default 0.02 (about 1 deg).
  T calibration_pose_tilt_sigma_rad = T(0.02);
  // ---- update rate of the accelerometer, magnetometer and elbow updates
  /// One tilt, heading and elbow update per segment every aux_period_ticks propagations, on the
  /// window's mean (arm_fusion.hpp, "Windows"): the tilt and heading models take the mean of the
  /// nav-frame vectors C(q_k) (f_k - b_a) and C(q_k) (m_k - b_m) over the window, their variances
  /// are divided by the window's sample count (the same information per second), a sample that
  /// fails its per-sample check (impact, disturbed field) is left out (acc) or spoils its window
  /// (mag). 1: every tick, on that tick's sample. Default 10 (10 Hz): on the held-out simulated
  /// trials within 0.01 cm of 1 (host-sim/fusion/README.md), at a tenth of those updates' cost.
  int aux_period_ticks = 10;

  /// Supervisor: after this many tilt windows of a segment in a row whose update was computed
  /// but gated (the accelerometer's gravity direction far outside the attitude's covariance) the
  /// filter takes the segment's attitude to be lost (a gyro spike, a knock, a bad start rotated
  /// it further than its covariance says) and re-opens that attitude's covariance to
  /// reset_att_sigma_rad, uncorrelated, so that the tilt, heading and range updates can pull it
  /// back: otherwise the gates keep out the very data that would. Windows left out for motion
  /// (acc_reject) do not count. 0: never. Default 3 (0.3 s at the default window).
  T reset_after_gated_windows = T(3);
  T reset_att_sigma_rad = T(0.5);  ///< [rad] the re-opened attitude sigma
};

/// Counters and the latest diagnostics (Fusion's flags, filterpy's y/S).
struct ArmFusionCounters {
  std::uint32_t ranges_applied = 0, ranges_rejected = 0, ranges_invalid = 0;
  std::uint32_t acc_applied = 0, acc_rejected = 0;
  std::uint32_t mag_applied = 0, mag_disturbed = 0, mag_gated = 0;
  /// Elbow windows: applied; suspended (the axes not known well enough, or the two-axis fit off);
  /// gated (the window's data contradicted the constraint).
  std::uint32_t elbow_applied = 0, elbow_suspended = 0, elbow_gated = 0;
  std::uint32_t numerical_faults = 0, gyr_skipped = 0;
  /// Supervisor resets of a segment's attitude covariance (reset_after_gated_windows).
  std::uint32_t attitude_resets = 0;
};

/// Where the filter starts: the still start's result (calibration_pose.hpp) or given poses.
template <typename T>
struct ArmFusionStart {
  Quat<T> q_nav_ua = quat_identity<T>(), q_nav_fa = quat_identity<T>();  ///< unit orientations
  Vec3<T> b_ua_rad_s = Vec3<T>::Zero(), b_fa_rad_s = Vec3<T>::Zero();    ///< gyro biases
  /// A clean field sample in the upper-arm unit's frame (zero: learn from the first sample).
  Vec3<T> mag_ref_uT = Vec3<T>::Zero();
  /// The mountings (q_seg_unit); identity: the paper's sensor = segment frame.
  Quat<T> mount_ua = quat_identity<T>(), mount_fa = quat_identity<T>();
  /// True when the mountings and the orientations came from the still start's means acc_rest_*
  /// and mag_rest_* (mag_rest_valid: with a field): the mounting and the attitude then share those
  /// sensors' bias errors.
  bool from_accelerometer = false;
  Vec3<T> acc_rest_ua_m_s2 = Vec3<T>::Zero(), acc_rest_fa_m_s2 = Vec3<T>::Zero();
  Vec3<T> mag_rest_ua_uT = Vec3<T>::Zero(), mag_rest_fa_uT = Vec3<T>::Zero();
  bool mag_rest_valid = false;
  /// True when the orientations are given (a motion-capture start, as the paper's): their
  /// initial sigma is att0_given_sigma_rad instead of att0_sigma_rad.
  bool pose_given = false;
  /// Axes the recording gives (unit frames) or null: priors of the elbow's axes.
  const Vec3<T>* elbow_axis_ua = nullptr;
  const Vec3<T>* pronation_axis_fa = nullptr;
};

}  // namespace bracelet::kernels
