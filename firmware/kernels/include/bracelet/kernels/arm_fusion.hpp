// ArmFusion: one tightly coupled error-state Kalman filter over the whole arm (method `best`,
// issue 8). Not in the paper (Shi et al. 2023); the paper's filters are imu_uwb.hpp.
//
// ---- Design note -------------------------------------------------------------------------------
// Why one filter. The paper runs a Madgwick filter and a position KF per segment, with UWB
//   positions as measurements; its position block never corrects orientation (eq. 31 drops dp/dq)
//   and its gain decays to nothing (no position process noise). But on an arm the unit positions
//   are not free: they are the forward kinematics of two orientations and one shoulder position
//   (arm_model.hpp). Estimating exactly those, and nothing else, makes every measurement correct
//   what it physically depends on: a range to the forearm tag corrects the forearm and upper-arm
//   orientations (heading included, which is what keeps heading right indoors when the
//   magnetometer cannot be trusted) and the shoulder.
// State (nominal): q_nav_ua, q_nav_fa (unit -> nav: the sensors' orientations), gyro biases b_ua,
// b_fa (body, rad/s),
//   accelerometer biases ba_ua, ba_fa (body, m/s^2), magnetometer hard-iron residuals bm_ua, bm_fa
//   (body, uT), shoulder position s (nav, m), and per tag and anchor a range bias c (m; residual
//   antenna delay: the simulator has 3 cm per tag and anchor, real DW1000 links 0.2-0.3 m before
//   calibration), per unit the gyro scale-factor errors k (diagonal, w_meas = (1 + k) w + b),
//   and optionally (estimate_girdle, off by default) a shoulder-girdle gain g (nav, m/rad): the
//   glenohumeral centre at s + g e, e the humeral elevation; and optionally (estimate_mount, off
//   by default) each unit's mounting rotation q_m (q_unit = q_seg (x) q_m): the segment, the joint
//   it leads to and the hinge are where q (x) q_m^* puts them.
//   Error state (50): [dth_ua, dth_fa (nav frame, q = Exp(dth) (x) q_est), db_ua,
//   db_fa, dba_ua, dba_fa, dbm_ua, dbm_fa, ds, dc (8), dk_ua, dk_fa, dg, dm_ua, dm_fa (unit frame,
//   q_m = q_m_est (x) Exp(dm))]; with the trailing blocks held the propagation and updates run on
//   the first 41 (girdle and mounting held) or 44 (mounting held) (active_states()), as cheap as
//   before. Why the
//   sensor biases: a 20 mg accelerometer bias is a 1.1 deg tilt error and 1 uT of hard iron a 2 deg
//   heading error, i.e. 1-2 cm at the wrist, the largest errors left once UWB holds the chain; all
//   are body-fixed, so as the arm turns they become visible to the ranges
//   (host-sim/fusion/README.md: the `paper` profile with and without them). Why the gyro scale: the
//   MPU9250's 1 % sensitivity error is a deterministic error of the motion (0.7 deg at the top of
//   every 70 deg raise, same sign each time); treated as angle random walk it biased the upper-arm
//   inclination while raised (host-sim/fusion/README.md, "Why the upper-arm z of motion 1"). A
//   nav-frame attitude error makes the tilt measurement act on dth_x, dth_y and the magnetometer on
//   dth_z only. Segment and lever-arm lengths are not states: they are measured once (arm.json) to
//   a few mm, and as states they would be nearly unobservable from 5 cm ranges. Why the girdle is
//   optional: raising the arm lifts the shoulder by cm (scapulohumeral rhythm), which a fixed
//   shoulder cannot follow (paper-real: 4 cm of vertical error); but where the shoulder does not
//   move, the estimated g takes up the elevation-correlated tilt errors the gyro scale leaves
//   and makes the upper arm worse (host-sim/fusion/README.md, "Shoulder girdle"). Why the
//   mounting is optional: a strap by eye sits degrees off the segment (paper-real: 3 deg per
//   axis, 1-2 cm at the wrist, and a hinge constraint that no longer holds for the units); the
//   ranges see the segments, the IMU the units, and as the arm turns the constant rotation between
//   them becomes visible (the long axes learnt to 1.41 / 2.09 deg from 3.23 / 4.64 in a minute,
//   tests/arm_fusion). Where the units sit true, the six more states only add their estimation
//   noise (host-sim/fusion/README.md, "Mounting").
// Propagation (100 Hz): q <- q (x) Exp((w - b) o (1 - k) dt) with the mid-point rate of two gyro
//   samples; dth' = dth - C(q) (db + diag(w - b) dk) dt (F = I + four 3x3 blocks, applied to P
//   block-wise on the 6 attitude rows, O(N)); Q: angle random walk (gyro noise plus what the model
//   lacks: the cross-axis errors), scale random walk (tiny), bias random walk, shoulder random walk
//   (sway, slow), range-bias random walk (tiny).
// Measurements, each a scalar update through arm_fusion_update() (Joseph form, see below):
//   - Ranges, tightly coupled: r = |tag(s, q_ua, q_fa) - anchor| + c (uwb_range_model.hpp's
//     predict_range for the range and its direction), tag through the arm model and the tag lever
//     arm, at the range's own time stamp: the segment orientations are rotated back by the gyro
//     over the range's age (t_tick - t_range < one tick), so a 1 m/s tag is not 1 cm off.
//     Chi-square gate, Huber down-weighting and an absolute bound (kalman_update.hpp's
//     gate_and_weight): NLOS excesses (0.3-3 m) fail the gate and are counted, never applied.
//   - Accelerometer tilt: u = normalise(C(q) f - a_lin), with a_lin the unit's linear acceleration
//     predicted through the chain from the gyros (shoulder fixed: centripetal w x (w x r) plus
//     tangential dw/dt x r, elbow then forearm). The measurement is u_xy = 0 (H = -[u]x rows x, y).
//     Disturbance handling: R = r_acc (1 + (| |f - C^T a_lin| - g | / acc_dev_scale)^2); rejected
//     beyond acc_reject_m_s2 (impacts).
//   - Magnetometer heading: m_nav = C(q) m, heading atan2(m_nav_x, m_nav_y) = 0 (reference field in
//     the y-z plane, paper eq. 15), H = -e_z on that segment's dth (the magnetometer never touches
//     inclination). Disturbance detection: field norm and sine of the dip against a reference
//     (learnt at reset), rejected beyond mag_norm_tol / mag_dip_tol; and heading consistency: the
//     heading innovation low-passed over mag_innov_tau_s, rejected beyond mag_innov_tol_rad. A
//     disturbance at right angles to the field changes norm and dip only to second order, but the
//     heading it gives drifts away from the one the ranges hold through the chain. Chi-square gate.
//   - Elbow: a hinge (flexion axis j1, fixed in the upper-arm unit) plus pronation (j2, fixed in
//     the forearm unit): j1^T M j2 is constant for M = C_ua^T C_fa. Neither axis is assumed: both
//     are estimated from the motion (joint_axes.hpp, the gyro constraint of a two-axis joint) with
//     their covariance; arm.json's axes are a prior. Applied once per window as h = j1^T (M - M0)
//     j2 = 0, only while j1 is known and the two-axis fit holds, gated on the window's own rates,
//     R grown by the axes' share, and as a consider update on the two attitudes: the model's error
//     (a real elbow is not two fixed axes) must not become bias or scale.
//   - Mountings from the calibration pose (calibration_pose.hpp): the sensor-to-segment rotations
//     found at the still start depend on the accelerometer and magnetometer readings then, so they
//     follow those bias states (FusionMounting: H by the chain rule through the mounting).
// Update. One shared scalar update for all of the above (~8 per tick): P h^T over h's non-zeros
//   (3-25 of 50), the gate, then rank1_update: with the optimal gain the Joseph form
//   (I - k h) P (I - k h)^T + k r k^T is exactly P - k (P h^T)^T, evaluated on the upper triangle
//   and mirrored, the new diagonal checked (finite, non-negative) before anything is written, so
//   a fault changes nothing. O(N nnz + N^2/2) with no N x N temporaries (the earlier evaluation
//   of the Joseph products took 5 N^2 and two 41x41 temporaries: 13 KB of stack in float, which
//   the Cortex-M4F image's 16 KB did not hold); agreement with kalman_update.hpp's joseph_update is
//   tested. The error is injected into the nominal state after every scalar update (so the next
//   is linearised at the corrected state). The propagation keeps P exactly symmetric too (the
//   attitude block symmetrised, the rest mirrored).
// Windows. The tilt, heading and elbow updates are 7 of the ~8 scalar updates of a tick and
//   most of its cost; aux_period_ticks = n runs them once per n ticks on the window's means. The
//   means are taken in the nav frame (C(q_k) (f_k - b_a), C(q_k) (m_k - b_m), C(q_k)): the
//   nav-frame attitude error is the same for every sample of a short window (it changes only by
//   the bias and noise terms), so the mean measurement has the per-sample models' Jacobians at
//   the means. Their variances are divided by n: the defaults describe correlated errors per
//   100 Hz sample, and the window keeps the information per second. The windows end on ticks
//   where the node's ranges do not arrive (the n-th propagation after reset), which spreads the
//   worst tick.
// Fixed point. The class compiles and runs for fx::fixed_t (kernels_check_fusion.cpp,
//   tests/arm_fusion): the per-tick variances of the gyro-bias, shoulder, range-bias and
//   gyro-scale random walks (4e-12, 4e-10, 1e-10, 1e-12) are below Q11.20's 9.5e-7 resolution and
//   round to zero (those states become constants), the attitude noise is one LSB per tick; the gyro
//   scale states are off (estimate_gyr_scale, why there). On the test's 20 s synthetic motion it
//   tracks within a millimetre of double; on the Cortex-M3 image (make targets, the first 5 s of
//   motion 1) within 2.2 cm of the host's double run. Double and float are the evaluated scalars.
// Smoother. arm_fusion_rts() (arm_fusion_smoother.hpp) runs Rauch-Tung-Striebel backwards over the
//   same model from per-tick records.
// Pure: no heap, no I/O, no exceptions.
#pragma once

#include <cstddef>
#include <cstdint>
#include <new>
#include <type_traits>

#include <Eigen/Core>

#include "bracelet/kernels/arm_model.hpp"
#include "bracelet/kernels/calibration_pose.hpp"
#include "bracelet/kernels/joint_axes.hpp"
#include "bracelet/kernels/kalman_update.hpp"
#include "bracelet/kernels/quaternion.hpp"
#include "bracelet/kernels/rotation.hpp"
#include "bracelet/kernels/scalar.hpp"
#include "bracelet/kernels/uwb_range_model.hpp"

namespace bracelet::kernels {

/// Error-state layout (indices into the 50-vector).
struct ArmFusionIdx {
  static constexpr int kAttUa = 0;       ///< dth_ua, nav frame [rad]
  static constexpr int kAttFa = 3;       ///< dth_fa, nav frame [rad]
  static constexpr int kBiasUa = 6;      ///< db_ua, gyro bias, body frame [rad/s]
  static constexpr int kBiasFa = 9;      ///< db_fa [rad/s]
  static constexpr int kAccBiasUa = 12;  ///< dba_ua, accelerometer bias, body frame [m/s^2]
  static constexpr int kAccBiasFa = 15;  ///< dba_fa [m/s^2]
  static constexpr int kMagBiasUa = 18;  ///< dbm_ua, magnetometer hard iron, body frame [uT]
  static constexpr int kMagBiasFa = 21;  ///< dbm_fa [uT]
  static constexpr int kShoulder = 24;   ///< ds, nav frame [m]
  static constexpr int kRangeBias = 27;  ///< dc[tag * kAnchors + anchor] [m]
  static constexpr int kAnchors = 4;
  static constexpr int kTags = 2;
  static constexpr int kGyrScaleUa = kRangeBias + kAnchors * kTags;  ///< dk_ua, gyro scale [-]
  static constexpr int kGyrScaleFa = kGyrScaleUa + 3;                ///< dk_fa [-]
  /// dg, shoulder-girdle displacement per radian of humeral elevation, nav frame [m/rad]
  static constexpr int kGirdle = kGyrScaleFa + 3;
  /// dm_ua, dm_fa: sensor-to-segment mounting error, unit frame (q_unit = q_seg (x) q_m,
  /// q_m = q_m_est (x) Exp(dm)) [rad]
  static constexpr int kMountUa = kGirdle + 3;
  static constexpr int kMountFa = kMountUa + 3;
  static constexpr int kN = kMountFa + 3;
  static constexpr int att(Segment s) { return s == Segment::kUpperArm ? kAttUa : kAttFa; }
  static constexpr int bias(Segment s) { return s == Segment::kUpperArm ? kBiasUa : kBiasFa; }
  static constexpr int acc_bias(Segment s) {
    return s == Segment::kUpperArm ? kAccBiasUa : kAccBiasFa;
  }
  static constexpr int mag_bias(Segment s) {
    return s == Segment::kUpperArm ? kMagBiasUa : kMagBiasFa;
  }
  static constexpr int gyr_scale(Segment s) {
    return s == Segment::kUpperArm ? kGyrScaleUa : kGyrScaleFa;
  }
};
inline constexpr int kArmFusionN = ArmFusionIdx::kN;

template <typename T>
using FusionVec = Eigen::Matrix<T, kArmFusionN, 1>;
template <typename T>
using FusionRow = Eigen::Matrix<T, 1, kArmFusionN>;
template <typename T>
using FusionMat = Eigen::Matrix<T, kArmFusionN, kArmFusionN>;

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
  /// Default off for fixed point. With the dense Joseph evaluation it counted 780 numerical faults
  /// in Q11.20 on the 20 s synthetic test of tests/arm_fusion; with rank1_update it counts
  /// none, but on the Cortex-M3 image it costs 11 % more per tick (208 741 against 188 181
  /// instructions) for no gain there: the per-tick scale random walk (1e-12) rounds to zero, and
  /// the image's largest difference to the host's double run is 2.20 cm with it, 2.18 without.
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
  T range_noise_memory = T(500);       ///< [ranges] (about 6 s of two tags at 10 Hz)
  T range_sigma_min_m = T(0.03);       ///< [m]
  T range_sigma_max_m = T(0.3);        ///< [m]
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
  /// window's mean (design note, "Windows"): the tilt and heading models take the mean of the
  /// nav-frame vectors C(q_k) (f_k - b_a) and C(q_k) (m_k - b_m) over the window, their variances
  /// are divided by the window's sample count (the same information per second), a sample that
  /// fails its per-sample check (impact, disturbed field) is left out (acc) or spoils its window
  /// (mag). 1: every tick, on that tick's sample. Default 10 (10 Hz): on the held-out simulated
  /// trials within 0.01 cm of 1 (host-sim/fusion/README.md), at a tenth of those updates' cost.
  int aux_period_ticks = 10;
};

/// Nominal state (the error state is zero between updates).
template <typename T>
struct ArmFusionNominal {
  Quat<T> q_nav_ua = quat_identity<T>();
  Quat<T> q_nav_fa = quat_identity<T>();
  Vec3<T> b_ua_rad_s = Vec3<T>::Zero();
  Vec3<T> b_fa_rad_s = Vec3<T>::Zero();
  Vec3<T> ba_ua_m_s2 = Vec3<T>::Zero();  ///< accelerometer biases [m/s^2]
  Vec3<T> ba_fa_m_s2 = Vec3<T>::Zero();
  Vec3<T> bm_ua_uT = Vec3<T>::Zero();  ///< magnetometer hard-iron offsets [uT]
  Vec3<T> bm_fa_uT = Vec3<T>::Zero();
  Vec3<T> k_ua = Vec3<T>::Zero();  ///< gyro scale-factor errors per axis [-]
  Vec3<T> k_fa = Vec3<T>::Zero();
  Vec3<T> shoulder_nav_m = Vec3<T>::Zero();
  Eigen::Matrix<T, ArmFusionIdx::kAnchors * ArmFusionIdx::kTags, 1> range_bias_m =
      Eigen::Matrix<T, ArmFusionIdx::kAnchors * ArmFusionIdx::kTags, 1>::Zero();
  /// Shoulder-girdle gain g [m/rad]: the glenohumeral centre is at shoulder_nav_m + g e, e the
  /// humeral elevation (fusion_humeral_elevation).
  Vec3<T> girdle_m_per_rad = Vec3<T>::Zero();
  /// Mounting rotations: q_unit = q_seg (x) q_m (the unit's frame seen from its segment's).
  Quat<T> mount_ua = quat_identity<T>();
  Quat<T> mount_fa = quat_identity<T>();

  const Quat<T>& q(Segment s) const { return s == Segment::kUpperArm ? q_nav_ua : q_nav_fa; }
  Quat<T>& q(Segment s) { return s == Segment::kUpperArm ? q_nav_ua : q_nav_fa; }
  const Vec3<T>& b(Segment s) const { return s == Segment::kUpperArm ? b_ua_rad_s : b_fa_rad_s; }
  const Vec3<T>& ba(Segment s) const { return s == Segment::kUpperArm ? ba_ua_m_s2 : ba_fa_m_s2; }
  const Vec3<T>& bm(Segment s) const { return s == Segment::kUpperArm ? bm_ua_uT : bm_fa_uT; }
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
};

/// One segment's sums over the current window of aux_period_ticks (ArmFusionParams).
template <typename T>
struct ArmFusionWindow {
  Vec3<T> acc_w_sum = Vec3<T>::Zero();  ///< sum of C(q_k) (f_k - b_a) [m/s^2]
  Vec3<T> acc_v_sum = Vec3<T>::Zero();  ///< ... minus the chain's a_lin [m/s^2]
  Mat3<T> acc_c_sum = Mat3<T>::Zero();  ///< sum of C(q_k)
  T acc_e2_sum = T(0);                  ///< sum of the squared deviation ratios
  int acc_n = 0;
  Vec3<T> mag_h_sum = Vec3<T>::Zero();  ///< sum of C(q_k) (m_k - b_m) [uT]
  Mat3<T> mag_c_sum = Mat3<T>::Zero();
  int mag_n = 0;
  bool mag_disturbed = false;  ///< a sample of the window failed the norm / dip check
};

/// How the units' mountings (ArmFusionNominal::mount_*) are held. Without the mounting states
/// (estimate_mount) they are the calibration's, and when that came from the still start's
/// accelerometer and magnetometer they follow those sensors' bias states: q_m = q_m_cal (x)
/// Exp(J_a (b_a - b_a_cal) + J_m (b_m - b_m_cal)), J_a and J_m of mount_bias_jacobians at the
/// still start's means.
template <typename T>
struct FusionMounting {
  bool follows_acc_bias = false;
  Quat<T> cal_ua = quat_identity<T>(), cal_fa = quat_identity<T>();
  Vec3<T> ba_cal_ua = Vec3<T>::Zero(), ba_cal_fa = Vec3<T>::Zero();
  Vec3<T> bm_cal_ua = Vec3<T>::Zero(), bm_cal_fa = Vec3<T>::Zero();
  Mat3<T> j_ua = Mat3<T>::Zero(), j_fa = Mat3<T>::Zero();    ///< d dm / d b_a [rad / (m/s^2)]
  Mat3<T> jm_ua = Mat3<T>::Zero(), jm_fa = Mat3<T>::Zero();  ///< d dm / d b_m [rad / uT]
  /// The mounting's offset from its calibration: phi = J_a (b_a - b_a_cal) + J_m (b_m - b_m_cal).
  Vec3<T> phi(const ArmFusionNominal<T>& x, Segment s) const {
    return s == Segment::kUpperArm ? Vec3<T>(j_ua * Vec3<T>(x.ba_ua_m_s2 - ba_cal_ua) +
                                             jm_ua * Vec3<T>(x.bm_ua_uT - bm_cal_ua))
                                   : Vec3<T>(j_fa * Vec3<T>(x.ba_fa_m_s2 - ba_cal_fa) +
                                             jm_fa * Vec3<T>(x.bm_fa_uT - bm_cal_fa));
  }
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

template <typename T>
struct ArmFusionState {
  ArmFusionNominal<T> x;
  FusionMat<T> P = FusionMat<T>::Identity();
  Vec3<T> gyr_prev_ua_rad_s = Vec3<T>::Zero();  ///< raw gyro of the previous tick
  Vec3<T> gyr_prev_fa_rad_s = Vec3<T>::Zero();
  Vec3<T> w_nav_ua_rad_s = Vec3<T>::Zero();  ///< latest bias-corrected rate, nav frame
  Vec3<T> w_nav_fa_rad_s = Vec3<T>::Zero();
  Vec3<T> dw_nav_ua_rad_s2 = Vec3<T>::Zero();  ///< latest angular acceleration, nav frame
  Vec3<T> dw_nav_fa_rad_s2 = Vec3<T>::Zero();
  bool has_prev_gyr = false;
  T mag_ref_norm_uT = T(0);      ///< reference field norm [uT]; 0 = learn from the first sample
  T mag_ref_sin_dip = T(0);      ///< reference sine of the dip (positive: field points down) [-]
  T mag_innov_lp_ua_rad = T(0);  ///< low-passed heading innovations [rad]
  T mag_innov_lp_fa_rad = T(0);
  /// The current window of the accelerometer / magnetometer / elbow updates (aux_period_ticks):
  /// propagations left until it ends (0: it ends this tick; the next propagation starts the next
  /// window) and per-segment sums. reset() sets a full window.
  int aux_left = 0;
  ArmFusionWindow<T> window[2];
  ArmFusionCounters counters;
  FusionMounting<T> mounting;  ///< how the mountings are held (reset())
  ElbowAxes<T> elbow_axes;     ///< the elbow's axes from the motion
  bool elbow_active = false;   ///< the last elbow window applied the constraint
  T range_var_m2 = T(0);       ///< the ranges' noise variance in use [m^2] (reset: range_sigma_m^2)
  /// The window's data for the elbow's axes: the sum of the relative rate w_rel = M w_fa - w_ua
  /// (upper-arm unit frame) [rad/s], of |w_fa|^2 [rad^2/s^2], their count, and M at the window's
  /// middle.
  Vec3<T> elbow_w_rel_sum = Vec3<T>::Zero();
  T elbow_w_fa2_sum = T(0);
  int elbow_n = 0;
  Mat3<T> elbow_m_mid = Mat3<T>::Identity();
};

/// The two off-identity blocks of one propagation's F = I + G: d dth / d db = -C(q) dt per
/// segment (kept for the smoother).
template <typename T>
struct ArmFusionTransition {
  Mat3<T> F_att_bias_ua = Mat3<T>::Zero();
  Mat3<T> F_att_bias_fa = Mat3<T>::Zero();
  Mat3<T> F_att_scale_ua = Mat3<T>::Zero();  ///< d dth / d dk = -C(q) diag(w_meas - b) dt
  Mat3<T> F_att_scale_fa = Mat3<T>::Zero();
};

/// A scalar measurement model: prediction, sparse-by-use H, R, validity (STYLE.md).
template <typename T>
struct FusionScalarModel {
  T predicted = T(0);
  FusionRow<T> H = FusionRow<T>::Zero();
  T variance = T(0);
  bool valid = false;
};

/// x (+) dx: the error state injected into the nominal state.
template <typename T>
inline ArmFusionNominal<T> fusion_boxplus(const ArmFusionNominal<T>& x, const FusionVec<T>& dx) {
  using I = ArmFusionIdx;
  ArmFusionNominal<T> o = x;
  o.q_nav_ua =
      quat_normalized(quat_mul(quat_exp(Vec3<T>(dx.template segment<3>(I::kAttUa))), x.q_nav_ua));
  o.q_nav_fa =
      quat_normalized(quat_mul(quat_exp(Vec3<T>(dx.template segment<3>(I::kAttFa))), x.q_nav_fa));
  o.b_ua_rad_s += dx.template segment<3>(I::kBiasUa);
  o.b_fa_rad_s += dx.template segment<3>(I::kBiasFa);
  o.ba_ua_m_s2 += dx.template segment<3>(I::kAccBiasUa);
  o.ba_fa_m_s2 += dx.template segment<3>(I::kAccBiasFa);
  o.bm_ua_uT += dx.template segment<3>(I::kMagBiasUa);
  o.bm_fa_uT += dx.template segment<3>(I::kMagBiasFa);
  o.shoulder_nav_m += dx.template segment<3>(I::kShoulder);
  o.range_bias_m += dx.template segment<I::kAnchors * I::kTags>(I::kRangeBias);
  o.k_ua += dx.template segment<3>(I::kGyrScaleUa);
  o.k_fa += dx.template segment<3>(I::kGyrScaleFa);
  o.girdle_m_per_rad += dx.template segment<3>(I::kGirdle);
  // Held (dm = 0, the filter's every update by default): nothing to rotate.
  const Vec3<T> dm_ua = dx.template segment<3>(I::kMountUa);
  const Vec3<T> dm_fa = dx.template segment<3>(I::kMountFa);
  if (dm_ua(0) != T(0) || dm_ua(1) != T(0) || dm_ua(2) != T(0))
    o.mount_ua = quat_normalized(quat_mul(x.mount_ua, quat_exp(dm_ua)));
  if (dm_fa(0) != T(0) || dm_fa(1) != T(0) || dm_fa(2) != T(0))
    o.mount_fa = quat_normalized(quat_mul(x.mount_fa, quat_exp(dm_fa)));
  return o;
}

/// a (-) b: the error state dx with a = b (+) dx (attitude by the small-angle log, |dth| << 1).
template <typename T>
inline FusionVec<T> fusion_boxminus(const ArmFusionNominal<T>& a, const ArmFusionNominal<T>& b) {
  using I = ArmFusionIdx;
  FusionVec<T> dx;
  auto att = [](const Quat<T>& qa, const Quat<T>& qb) {
    return quat_log(quat_mul(qa, quat_conj(qb)));
  };
  dx.template segment<3>(I::kAttUa) = att(a.q_nav_ua, b.q_nav_ua);
  dx.template segment<3>(I::kAttFa) = att(a.q_nav_fa, b.q_nav_fa);
  dx.template segment<3>(I::kBiasUa) = a.b_ua_rad_s - b.b_ua_rad_s;
  dx.template segment<3>(I::kBiasFa) = a.b_fa_rad_s - b.b_fa_rad_s;
  dx.template segment<3>(I::kAccBiasUa) = a.ba_ua_m_s2 - b.ba_ua_m_s2;
  dx.template segment<3>(I::kAccBiasFa) = a.ba_fa_m_s2 - b.ba_fa_m_s2;
  dx.template segment<3>(I::kMagBiasUa) = a.bm_ua_uT - b.bm_ua_uT;
  dx.template segment<3>(I::kMagBiasFa) = a.bm_fa_uT - b.bm_fa_uT;
  dx.template segment<3>(I::kShoulder) = a.shoulder_nav_m - b.shoulder_nav_m;
  dx.template segment<I::kAnchors * I::kTags>(I::kRangeBias) = a.range_bias_m - b.range_bias_m;
  dx.template segment<3>(I::kGyrScaleUa) = a.k_ua - b.k_ua;
  dx.template segment<3>(I::kGyrScaleFa) = a.k_fa - b.k_fa;
  dx.template segment<3>(I::kGirdle) = a.girdle_m_per_rad - b.girdle_m_per_rad;
  // Mounting errors on the right (q_m = q_m_b (x) Exp(dm)): log(q_m_b^* (x) q_m_a).
  dx.template segment<3>(I::kMountUa) = att(quat_conj(b.mount_ua), quat_conj(a.mount_ua));
  dx.template segment<3>(I::kMountFa) = att(quat_conj(b.mount_fa), quat_conj(a.mount_fa));
  return dx;
}

// ---- Measurement models (pure functions of the nominal state; Jacobians tested by FD) ---------

/// Humeral elevation e [rad]: the angle between the upper arm's long axis h = C_ua a (shoulder to
/// elbow; a its direction in the unit's frame, M^T [0 0 -1] through the mounting) and straight
/// down, e = atan2(|h_xy|, -h_z) (0 hanging, pi/2 horizontal). de_dth: its derivative on dth_ua
/// (h' = h + dth x h); set to zero within 1e-3 rad of hanging, where e, like |x|, has no
/// derivative (the girdle term is g e with |g| of cm/rad there).
/// de_dh (may be null) receives the derivative on the nav-frame axis h itself (zero where de_dth
/// is), for the mounting's share: a' = a + [a]x dm gives de = de_dh C_ua [a]x dm.
template <typename T>
inline T fusion_humeral_elevation(const Quat<T>& q_nav_ua, const Vec3<T>& axis_unit,
                                  Eigen::Matrix<T, 1, 3>& de_dth,
                                  Eigen::Matrix<T, 1, 3>* de_dh = nullptr) {
  const Vec3<T> h = quat_rotate(q_nav_ua, axis_unit);
  const T rho = norm(Vec3<T>(h(0), h(1), T(0)));
  const T c = -h(2);
  de_dth.setZero();
  if (de_dh != nullptr) de_dh->setZero();
  if (rho > T(1e-3)) {
    const T d = rho * rho + c * c;
    const Eigen::Matrix<T, 1, 3> g(c * h(0) / rho / d, c * h(1) / rho / d, rho / d);
    de_dth = -(g * skew(h));
    if (de_dh != nullptr) *de_dh = g;
  }
  return atan2_std_or_poly(rho, c);
}

/// The same with the segment's axis the unit's -z (the mounting identity).
template <typename T>
inline T fusion_humeral_elevation(const Quat<T>& q_nav_ua, Eigen::Matrix<T, 1, 3>& de_dth) {
  return fusion_humeral_elevation(q_nav_ua, Vec3<T>(T(0), T(0), T(-1)), de_dth);
}

/// A segment-frame vector in the unit's frame: C(q_m)^T v (q_unit = q_seg (x) q_m).
template <typename T>
inline Vec3<T> fusion_seg_in_unit(const Quat<T>& q_m, const Vec3<T>& v_seg) {
  return quat_rotate(quat_conj(q_m), v_seg);
}

/// The glenohumeral centre: s + g e (the shoulder girdle lifts and protracts it as the arm is
/// raised; scapulohumeral rhythm), e of the upper-arm segment through the mounting.
template <typename T>
inline Vec3<T> fusion_shoulder_centre(const ArmFusionNominal<T>& x) {
  Eigen::Matrix<T, 1, 3> unused;
  const Vec3<T> axis = fusion_seg_in_unit(x.mount_ua, Vec3<T>(T(0), T(0), T(-1)));
  return Vec3<T>(x.shoulder_nav_m +
                 x.girdle_m_per_rad * fusion_humeral_elevation(x.q_nav_ua, axis, unused));
}

/// Keeps the mountings on the bias states when they follow them (FusionMounting). Called after
/// every injection.
template <typename T>
inline void fusion_sync_mounts(ArmFusionNominal<T>& x, const FusionMounting<T>& m) {
  if (!m.follows_acc_bias) return;
  x.mount_ua = quat_normalized(quat_mul(m.cal_ua, quat_exp(m.phi(x, Segment::kUpperArm))));
  x.mount_fa = quat_normalized(quat_mul(m.cal_fa, quat_exp(m.phi(x, Segment::kForearm))));
}

/// The segment-fixed lever vectors of the chain, in the unit frames: the upper-arm unit's offset
/// from the shoulder, the elbow from the shoulder ([0 0 -L_ua]) and the forearm unit's offset from
/// the elbow, rotated into the units through the mountings (M^T o). The one place the range model,
/// the chain's linear acceleration and the node's position variance take them.
template <typename T>
struct FusionLevers {
  Vec3<T> ua_m, elbow_m, fa_m;
};

template <typename T>
inline FusionLevers<T> fusion_unit_levers(const ArmParams<T>& arm, const ArmFusionNominal<T>& x) {
  return FusionLevers<T>{
      fusion_seg_in_unit(x.mount_ua, arm.upper_arm.offset_m),
      fusion_seg_in_unit(x.mount_ua, Vec3<T>(T(0), T(0), -arm.upper_arm_length_m)),
      fusion_seg_in_unit(x.mount_fa, arm.forearm.offset_m)};
}

/// Range from `tag` to `anchor` (index 0..3) a time `age_s` before the state's time, the unit
/// orientations rotated back by the bias-corrected body rates w = gyr - b over age_s.
/// r = |tag - a| + c[tag][anchor]; tag = s + g e + C_ua' v_ua (upper arm) or
/// s + g e + C_ua' M_ua^T [0 0 -L_ua] + C_fa' v_fa (forearm), C' = C(q (x) Exp(-w age)) the
/// unit orientation, v = M^T (unit offset) + tag lever arm (the offset is along the segment, the
/// tag is on the unit; M = C(q_m), the mounting), g e the girdle term at the state's elevation
/// (not back-rotated: it moves by mm per tick). H: -[C' v]x + g de/dth on dth_ua, -[C' v]x on
/// dth_fa, I on ds, e I on dg, 1 on dc, C' [M^T o]x on dm (M^T o the segment part of v: C_m^T
/// with q_m (x) Exp(dm) is Exp(-dm) M^T), and through the back-rotation on db
/// (d/db (Exp((b - w_raw) age) v) = -age [R' v]x, first order in the back-rotation angle).
/// with_girdle / with_mount false: those columns are skipped (held states); the nominal mountings
/// are always applied. A mounting that follows the accelerometer bias (mounting, may be null) adds
/// C' [M^T o]x J on b_a.
template <typename T>
inline FusionScalarModel<T> fusion_range_model(
    const ArmParams<T>& arm, const ArmFusionNominal<T>& x, Segment tag, int anchor_index,
    const UwbAnchor<T>& anchor, const Vec3<T>& gyr_ua_rad_s, const Vec3<T>& gyr_fa_rad_s, T age_s,
    T sigma_m, T min_distance_m, bool with_girdle = true, bool with_mount = true,
    const FusionMounting<T>* mounting = nullptr) {
  using I = ArmFusionIdx;
  FusionScalarModel<T> m;
  const Vec3<T> w_ua = gyr_ua_rad_s - x.b_ua_rad_s, w_fa = gyr_fa_rad_s - x.b_fa_rad_s;
  const Quat<T> dq_ua = quat_exp(Vec3<T>(w_ua * (-age_s)));
  const Quat<T> dq_fa = quat_exp(Vec3<T>(w_fa * (-age_s)));
  const Mat3<T> R_ua = quat_to_rotmat(dq_ua), R_fa = quat_to_rotmat(dq_fa);
  const Mat3<T> C_ua = quat_to_rotmat(x.q_nav_ua), C_fa = quat_to_rotmat(x.q_nav_fa);
  // Lever vectors in the (back-rotated) unit frames; o_*: their segment-fixed parts.
  const FusionLevers<T> lev = fusion_unit_levers(arm, x);
  // with_girdle false (the girdle held at zero): the girdle term and its columns are skipped.
  Eigen::Matrix<T, 1, 3> de_dth = Eigen::Matrix<T, 1, 3>::Zero(), de_dh = de_dth;
  const Vec3<T> axis_ua = lev.elbow_m / arm.upper_arm_length_m;  // the segment's axis, unit frame
  const T elevation =
      with_girdle ? fusion_humeral_elevation(x.q_nav_ua, axis_ua, de_dth, &de_dh) : T(0);
  Vec3<T> p = x.shoulder_nav_m;
  if (with_girdle) p += x.girdle_m_per_rad * elevation;
  const Vec3<T>& o_ua = tag == Segment::kUpperArm ? lev.ua_m : lev.elbow_m;
  const Vec3<T>& o_fa = lev.fa_m;
  Vec3<T> v_ua, v_fa = Vec3<T>::Zero();
  if (tag == Segment::kUpperArm) {
    v_ua = o_ua + arm.upper_arm.tag_offset_m;
  } else {
    v_ua = o_ua;
    v_fa = o_fa + arm.forearm.tag_offset_m;
  }
  const Vec3<T> rv_ua = R_ua * v_ua, rv_fa = R_fa * v_fa;
  const Vec3<T> n_ua = C_ua * rv_ua, n_fa = C_fa * rv_fa;  // nav-frame lever vectors
  p += n_ua;
  if (tag == Segment::kForearm) p += n_fa;
  UwbAnchor<T> a = anchor;
  a.range_bias_m = x.range_bias_m(static_cast<int>(tag) * I::kAnchors + anchor_index);
  const UwbRangePrediction<T> r = predict_range(p, a, sigma_m, min_distance_m);  // eq. 23-24
  if (!r.valid || !is_finite(age_s)) return m;
  const Eigen::Matrix<T, 1, 3> u = r.H_range_p;
  m.predicted = r.range_m;
  m.variance = r.variance_m2;
  m.H.template segment<3>(I::kAttUa) = -(u * skew(n_ua));
  if (with_girdle) m.H.template segment<3>(I::kAttUa) += (u * x.girdle_m_per_rad) * de_dth;
  m.H.template segment<3>(I::kBiasUa) = -(u * C_ua * skew(rv_ua)) * age_s;
  const bool follow = mounting != nullptr && mounting->follows_acc_bias;
  // A following mounting: d dm / d db = Jr(phi) J (J = J_a on b_a, J_m on b_m), phi its offset
  // from the calibration (FusionMounting::phi) and Jr = I - [phi]x / 2 the right Jacobian of Exp
  // (to first order in phi).
  auto add_follow = [&](const Eigen::Matrix<T, 1, 3>& hm, Segment s) {
    const Mat3<T> jr = right_jacobian_first_order(mounting->phi(x, s));
    const bool ua = s == Segment::kUpperArm;
    m.H.template segment<3>(I::acc_bias(s)) += hm * jr * (ua ? mounting->j_ua : mounting->j_fa);
    m.H.template segment<3>(I::mag_bias(s)) += hm * jr * (ua ? mounting->jm_ua : mounting->jm_fa);
  };
  if (with_mount || follow) {
    Eigen::Matrix<T, 1, 3> hm_ua = u * C_ua * R_ua * skew(o_ua);
    if (with_girdle)  // the girdle's elevation of the segment's axis a: de = de_dh C_ua [a]x dm
      hm_ua += (u * x.girdle_m_per_rad) * (de_dh * C_ua * skew(axis_ua));
    if (with_mount) m.H.template segment<3>(I::kMountUa) = hm_ua;
    if (follow) add_follow(hm_ua, Segment::kUpperArm);
  }
  if (tag == Segment::kForearm) {
    m.H.template segment<3>(I::kAttFa) = -(u * skew(n_fa));
    m.H.template segment<3>(I::kBiasFa) = -(u * C_fa * skew(rv_fa)) * age_s;
    if (with_mount || follow) {
      const Eigen::Matrix<T, 1, 3> hm_fa = u * C_fa * R_fa * skew(o_fa);
      if (with_mount) m.H.template segment<3>(I::kMountFa) = hm_fa;
      if (follow) add_follow(hm_fa, Segment::kForearm);
    }
  }
  m.H.template segment<3>(I::kShoulder) = u;
  if (with_girdle) m.H.template segment<3>(I::kGirdle) = u * elevation;
  m.H(I::kRangeBias + static_cast<int>(tag) * I::kAnchors + anchor_index) = T(1);
  m.valid = true;
  return m;
}

/// Joints, units and tags of a nominal state, by the range model's geometry: arm_forward of the
/// segment orientations q_seg = q (x) q_m^* (the girdle term included when estimated), the tags on
/// the units' lever arms (C(q) tag offset).
template <typename T>
inline ArmPose<T> fusion_pose(const ArmParams<T>& arm, const ArmFusionNominal<T>& x,
                              bool with_girdle) {
  ArmParams<T> a = arm;
  a.shoulder_nav_m = with_girdle ? fusion_shoulder_centre(x) : x.shoulder_nav_m;
  a.upper_arm.q_seg_unit = x.mount_ua;
  a.forearm.q_seg_unit = x.mount_fa;
  return arm_forward_units(a, x.q_nav_ua, x.q_nav_fa);
}

/// Tilt: w = C(q) (f - b_a), v = w - a_lin, u = v / |v| (gravity's direction, up); the model
/// predicts u_x (component 0) or u_y (component 1), the measurement is 0.
/// H = (I - u u^T) / |v| (-[w]x) on dth and (I - u u^T) / |v| (-C) on b_a, row `component`.
/// a_lin_nav_m_s2 is an input (the chain's prediction), not a function of the state here.
/// The same on given nav-frame vectors w = C (f - b_a), v = w - a_lin and C (or a window's means
/// of them: the nav-frame attitude error is the same for every sample of a short window, so the
/// Jacobians hold for the means).
template <typename T>
inline FusionScalarModel<T> fusion_tilt_model_nav(Segment seg, const Vec3<T>& w, const Vec3<T>& v,
                                                  const Mat3<T>& C, int component, T variance) {
  FusionScalarModel<T> m;
  Vec3<T> u;
  if (!normalize_into(v, u)) return m;
  const T vn = norm(v);
  m.predicted = u(component);
  const Mat3<T> D = (Mat3<T>::Identity() - u * u.transpose()) / vn;
  const Eigen::Matrix<T, 1, 3> d = D.row(component);
  m.H.template segment<3>(ArmFusionIdx::att(seg)) = -(d * skew(w));
  m.H.template segment<3>(ArmFusionIdx::acc_bias(seg)) = -(d * C);
  m.variance = variance;
  m.valid = true;
  return m;
}

template <typename T>
inline FusionScalarModel<T> fusion_tilt_model(const ArmFusionNominal<T>& x, Segment seg,
                                              const Vec3<T>& acc_m_s2,
                                              const Vec3<T>& a_lin_nav_m_s2, int component,
                                              T variance) {
  const Mat3<T> C = quat_to_rotmat(x.q(seg));
  const Vec3<T> w = C * Vec3<T>(acc_m_s2 - x.ba(seg));
  return fusion_tilt_model_nav(seg, w, Vec3<T>(w - a_lin_nav_m_s2), C, component, variance);
}

/// Heading of the measured field in the nav frame, atan2(h_x, h_y) of h = C(q) (m - b_m) (0 for
/// the true orientation). H = -e_z on the segment's dth: the x and y columns are left zero on
/// purpose (the magnetometer must not tilt the estimate; the z column is the exact derivative,
/// tested); on b_m, [h_y, -h_x, 0] / (h_x^2 + h_y^2) (-C).
/// The same on a given nav-frame field h = C (m - b_m) and C (or a window's means).
template <typename T>
inline FusionScalarModel<T> fusion_heading_model_nav(Segment seg, const Vec3<T>& h,
                                                     const Mat3<T>& C, T variance) {
  FusionScalarModel<T> m;
  const T hn = norm(Vec3<T>(h(0), h(1), T(0)));
  if (!(hn > T(0)) || !all_finite(h)) return m;
  m.predicted = atan2_std_or_poly(h(0), h(1));
  m.H(ArmFusionIdx::att(seg) + 2) = T(-1);
  const Eigen::Matrix<T, 1, 3> dh(h(1) / hn / hn, -h(0) / hn / hn, T(0));
  m.H.template segment<3>(ArmFusionIdx::mag_bias(seg)) = -(dh * C);
  m.variance = variance;
  m.valid = true;
  return m;
}

template <typename T>
inline FusionScalarModel<T> fusion_heading_model(const ArmFusionNominal<T>& x, Segment seg,
                                                 const Vec3<T>& mag_uT, T variance) {
  const Mat3<T> C = quat_to_rotmat(x.q(seg));
  return fusion_heading_model_nav(seg, Vec3<T>(C * Vec3<T>(mag_uT - x.bm(seg))), C, variance);
}

/// Elbow, two fixed axes (joint_axes.hpp): h = (C_ua j1) . (C_fa j2) - c with j1 the flexion axis
/// in the upper-arm unit's frame, j2 the pronation axis in the forearm unit's, c = j1^T mean(M) j2
/// the constraint's constant; 0 for every flexion and pronation. H = -(b x a) on dth_ua, (b x a)
/// on dth_fa with a = C_ua j1, b = C_fa j2 (q = Exp(dth) q_est). The axes are in the units' frames:
/// the mountings do not enter.
template <typename T>
inline FusionScalarModel<T> fusion_elbow_model(const ArmFusionNominal<T>& x, const Vec3<T>& j1_ua,
                                               const Vec3<T>& j2_fa, T c, T variance) {
  using I = ArmFusionIdx;
  FusionScalarModel<T> m;
  const Vec3<T> a = quat_rotate(x.q_nav_ua, j1_ua);
  const Vec3<T> b = quat_rotate(x.q_nav_fa, j2_fa);
  const Vec3<T> bxa = b.cross(a);
  m.predicted = a.dot(b) - c;
  m.H.template segment<3>(I::kAttUa) = -bxa.transpose();
  m.H.template segment<3>(I::kAttFa) = bxa.transpose();
  m.variance = variance;
  m.valid = all_finite(a) && all_finite(b) && is_finite(c);
  return m;
}

// ---- The filter --------------------------------------------------------------------------------

template <typename T>
class ArmFusion {
 public:
  using Params = ArmFusionParams<T>;
  using State = ArmFusionState<T>;
  using Idx = ArmFusionIdx;

  ArmFusion(const ArmParams<T>& arm, const Params& params) : arm_(arm), params_(params) {}

  const Params& params() const { return params_; }
  const ArmParams<T>& arm() const { return arm_; }
  const State& state() const { return state_; }
  State& state() { return state_; }

  /// The four anchors (index = anchor id - 1). False, nothing changed, for n != 4.
  bool set_anchors(const UwbAnchor<T>* anchors, int n) {
    if (n != Idx::kAnchors) return false;
    for (int i = 0; i < n; ++i) anchors_[i] = anchors[i];
    return true;
  }

  /// Starts from orientations, gyro biases and the nominal shoulder (arm.shoulder_nav_m), with
  /// the initial covariance of Params, the mountings identity (sensor = segment frame).
  /// mag_ref_uT: a clean field sample in the body frame of q_nav_ua (e.g. the still-period mean)
  /// for the disturbance reference; zero = learn from the first magnetometer sample.
  void reset(const Quat<T>& q_nav_ua, const Quat<T>& q_nav_fa, const Vec3<T>& b_ua_rad_s,
             const Vec3<T>& b_fa_rad_s, const Vec3<T>& mag_ref_uT = Vec3<T>::Zero()) {
    ArmFusionStart<T> s;
    s.q_nav_ua = q_nav_ua;
    s.q_nav_fa = q_nav_fa;
    s.b_ua_rad_s = b_ua_rad_s;
    s.b_fa_rad_s = b_fa_rad_s;
    s.mag_ref_uT = mag_ref_uT;
    reset(s);
  }

  /// Starts from the calibration pose (or given poses): orientations, gyro biases, the mountings,
  /// the nominal shoulder (arm.shoulder_nav_m) and the initial covariance of Params. When the
  /// mountings came from the still start's accelerometer (start.from_accelerometer), a bias error
  /// of that accelerometer tilts the mounting and the attitude alike: the initial covariance says
  /// so (dth = C(q) dm, dm = J dba + the pose's own tilt + the heading), and the mounting's tilt
  /// follows the bias state (mount_follows_acc_bias).
  void reset(const ArmFusionStart<T>& start) {
    // Rebuilt in place: `state_ = State{}` made a State temporary (P is 50 x 50: 10 KB in float)
    // on the stack, the deepest frame of the MCU image. State holds no resources (fixed-size Eigen
    // and scalars), so ending its lifetime without a destructor call is well defined.
    static_assert(std::is_trivially_destructible_v<State>, "ArmFusionState must hold no resources");
    ::new (static_cast<void*>(&state_)) State();
    state_.x.q_nav_ua = quat_normalized(start.q_nav_ua);
    state_.x.q_nav_fa = quat_normalized(start.q_nav_fa);
    state_.x.b_ua_rad_s = start.b_ua_rad_s;
    state_.x.b_fa_rad_s = start.b_fa_rad_s;
    state_.x.shoulder_nav_m = arm_.shoulder_nav_m;
    state_.x.mount_ua = quat_normalized(start.mount_ua);
    state_.x.mount_fa = quat_normalized(start.mount_fa);
    state_.range_var_m2 = params_.range_sigma_m * params_.range_sigma_m;
    // A full first window: the samples before the first propagation join it too.
    state_.aux_left = params_.aux_period_ticks > 1 ? params_.aux_period_ticks : 0;
    for (int i = 0; i < Idx::kAnchors * Idx::kTags; ++i) {
      state_.x.range_bias_m(i) = anchors_[i % Idx::kAnchors].range_bias_m;
    }
    FusionVec<T> d = FusionVec<T>::Zero();
    const T a0 = start.pose_given ? params_.att0_given_sigma_rad : params_.att0_sigma_rad;
    const T a2 = a0 * a0;
    const T b2 = params_.bias0_sigma_rad_s * params_.bias0_sigma_rad_s;
    const T s2 = params_.shoulder0_sigma_m * params_.shoulder0_sigma_m;
    const T c2 = params_.estimate_range_bias
                     ? params_.range_bias0_sigma_m * params_.range_bias0_sigma_m
                     : T(0);
    for (int i = 0; i < 6; ++i) d(i) = a2;
    const T ba2 = params_.estimate_acc_bias
                      ? params_.acc_bias0_sigma_m_s2 * params_.acc_bias0_sigma_m_s2
                      : T(0);
    const T bm2 =
        params_.estimate_mag_bias ? params_.mag_bias0_sigma_uT * params_.mag_bias0_sigma_uT : T(0);
    for (int i = Idx::kBiasUa; i < Idx::kAccBiasUa; ++i) d(i) = b2;
    for (int i = Idx::kAccBiasUa; i < Idx::kMagBiasUa; ++i) d(i) = ba2;
    for (int i = Idx::kMagBiasUa; i < Idx::kShoulder; ++i) d(i) = bm2;
    for (int i = Idx::kShoulder; i < Idx::kRangeBias; ++i) d(i) = s2;
    for (int i = Idx::kRangeBias; i < Idx::kGyrScaleUa; ++i) d(i) = c2;
    const T k2 =
        params_.estimate_gyr_scale ? params_.gyr_scale0_sigma * params_.gyr_scale0_sigma : T(0);
    for (int i = Idx::kGyrScaleUa; i < Idx::kGirdle; ++i) d(i) = k2;
    const T g2 = params_.estimate_girdle
                     ? params_.girdle0_sigma_m_per_rad * params_.girdle0_sigma_m_per_rad
                     : T(0);
    for (int i = Idx::kGirdle; i < Idx::kMountUa; ++i) d(i) = g2;
    const T m2 =
        params_.estimate_mount ? params_.mount0_sigma_rad * params_.mount0_sigma_rad : T(0);
    for (int i = Idx::kMountUa; i < kArmFusionN; ++i) d(i) = m2;
    state_.P = d.asDiagonal();
    if (start.from_accelerometer) correlate_start(start, a2, ba2, bm2);
    if (all_finite(start.mag_ref_uT) && norm(start.mag_ref_uT) > T(0))
      set_mag_reference(start.q_nav_ua, start.mag_ref_uT);
    // The elbow's axes: priors from the segments' long axes in the unit frames.
    ElbowAxesParams<T> ep = params_.elbow_axes;
    ep.sample_period_s =
        params_.sample_period_s * T(params_.aux_period_ticks > 1 ? params_.aux_period_ticks : 1);
    state_.elbow_axes = ElbowAxes<T>(ep);
    state_.elbow_axes.reset(fusion_seg_in_unit(state_.x.mount_ua, Vec3<T>(T(0), T(0), T(1))),
                            fusion_seg_in_unit(state_.x.mount_fa, Vec3<T>(T(0), T(0), T(1))),
                            start.elbow_axis_ua, start.pronation_axis_fa);
  }

  /// The current window of the accelerometer / magnetometer / elbow updates ends after n more
  /// propagations (1..aux_period_ticks; reset() starts a full window). The node uses it to end the
  /// windows on ticks without UWB ranges.
  void set_window_end_in(int n) {
    const int p = params_.aux_period_ticks;
    if (p <= 1 || n < 1 || n > p) return;
    state_.aux_left = n;
  }

  /// One propagation over sample_period_s with the raw gyro samples of this tick (mid-point rate
  /// with the previous tick's samples). transition (may be null) receives F's blocks.
  void propagate(const Vec3<T>& gyr_ua_rad_s, const Vec3<T>& gyr_fa_rad_s,
                 ArmFusionTransition<T>* transition = nullptr) {
    if (state_.aux_left == 0) state_.aux_left = params_.aux_period_ticks;
    --state_.aux_left;
    if (!all_finite(gyr_ua_rad_s) || !all_finite(gyr_fa_rad_s)) {
      ++state_.counters.gyr_skipped;
      return;
    }
    const T dt = params_.sample_period_s;
    const Vec3<T> prev_ua = state_.has_prev_gyr ? state_.gyr_prev_ua_rad_s : gyr_ua_rad_s;
    const Vec3<T> prev_fa = state_.has_prev_gyr ? state_.gyr_prev_fa_rad_s : gyr_fa_rad_s;
    // w = (w_meas - b) o (1 - k): bias and scale factor removed (first order in k).
    const Vec3<T> wb_ua = (prev_ua + gyr_ua_rad_s) * T(0.5) - state_.x.b_ua_rad_s;
    const Vec3<T> wb_fa = (prev_fa + gyr_fa_rad_s) * T(0.5) - state_.x.b_fa_rad_s;
    const Vec3<T> w_ua = wb_ua - Vec3<T>(wb_ua.cwiseProduct(state_.x.k_ua));
    const Vec3<T> w_fa = wb_fa - Vec3<T>(wb_fa.cwiseProduct(state_.x.k_fa));
    // F blocks at the mid-interval orientation (first order: the start one): d dth / d db =
    // -C dt, d dth / d dk = -C diag(w_meas - b) dt.
    const Mat3<T> G_ua = quat_to_rotmat(state_.x.q_nav_ua) * (-dt);
    const Mat3<T> G_fa = quat_to_rotmat(state_.x.q_nav_fa) * (-dt);
    const Mat3<T> K_ua = G_ua * wb_ua.asDiagonal();
    const Mat3<T> K_fa = G_fa * wb_fa.asDiagonal();
    state_.x.q_nav_ua = quat_normalized(quat_mul(state_.x.q_nav_ua, quat_exp(Vec3<T>(w_ua * dt))));
    state_.x.q_nav_fa = quat_normalized(quat_mul(state_.x.q_nav_fa, quat_exp(Vec3<T>(w_fa * dt))));
    // Nav-frame rates and angular accelerations for the kinematic acceleration model.
    const Vec3<T> gb_ua = gyr_ua_rad_s - state_.x.b_ua_rad_s;
    const Vec3<T> gb_fa = gyr_fa_rad_s - state_.x.b_fa_rad_s;
    const Vec3<T> wn_ua =
        quat_rotate(state_.x.q_nav_ua, Vec3<T>(gb_ua - Vec3<T>(gb_ua.cwiseProduct(state_.x.k_ua))));
    const Vec3<T> wn_fa =
        quat_rotate(state_.x.q_nav_fa, Vec3<T>(gb_fa - Vec3<T>(gb_fa.cwiseProduct(state_.x.k_fa))));
    if (state_.has_prev_gyr) {
      state_.dw_nav_ua_rad_s2 = (wn_ua - state_.w_nav_ua_rad_s) / dt;
      state_.dw_nav_fa_rad_s2 = (wn_fa - state_.w_nav_fa_rad_s) / dt;
    }
    state_.w_nav_ua_rad_s = wn_ua;
    state_.w_nav_fa_rad_s = wn_fa;
    if (params_.use_elbow_constraint) {
      // The elbow's relative rate in the upper-arm unit's frame: C_ua^T (w_fa - w_ua) (nav).
      const Mat3<T> c_ua = quat_to_rotmat(state_.x.q_nav_ua);
      state_.elbow_w_rel_sum += c_ua.transpose() * Vec3<T>(wn_fa - wn_ua);
      state_.elbow_w_fa2_sum += wn_fa.dot(wn_fa);
      ++state_.elbow_n;
      if (state_.aux_left == params_.aux_period_ticks / 2)
        state_.elbow_m_mid = c_ua.transpose() * quat_to_rotmat(state_.x.q_nav_fa);
    }
    state_.gyr_prev_ua_rad_s = gyr_ua_rad_s;
    state_.gyr_prev_fa_rad_s = gyr_fa_rad_s;
    state_.has_prev_gyr = true;

    // P = F P F^T + Q with F = I + E, E's only blocks in the attitude rows (G on the gyro bias
    // columns, K on the scale columns). A = F P changes the 6 attitude rows only; A F^T then
    // changes the attitude columns, and by symmetry those equal the new attitude rows outside the
    // 6x6 attitude block: only that block needs A F^T, the rest is mirrored. The scale rows of P
    // stay zero when the scale is not estimated (zero prior, zero noise), so K is skipped then.
    FusionMat<T>& P = state_.P;
    const bool scale = params_.estimate_gyr_scale;
    // Only the active columns (active_states(): the held trailing blocks' rows and columns of P
    // are zero and stay zero).
    const int n = active_states();
    Eigen::Matrix<T, 6, kArmFusionN> A;
    for (int c = 0; c < n; ++c) {
      for (int r = 0; r < 3; ++r) {
        T a_ua = P(Idx::kAttUa + r, c), a_fa = P(Idx::kAttFa + r, c);
        for (int j = 0; j < 3; ++j) {
          a_ua += G_ua(r, j) * P(Idx::kBiasUa + j, c);
          a_fa += G_fa(r, j) * P(Idx::kBiasFa + j, c);
        }
        if (scale) {
          for (int j = 0; j < 3; ++j) {
            a_ua += K_ua(r, j) * P(Idx::kGyrScaleUa + j, c);
            a_fa += K_fa(r, j) * P(Idx::kGyrScaleFa + j, c);
          }
        }
        A(r, c) = a_ua;
        A(3 + r, c) = a_fa;
      }
    }
    Eigen::Matrix<T, 6, 6> att = A.template leftCols<6>();
    att.template leftCols<3>() += A.template middleCols<3>(Idx::kBiasUa) * G_ua.transpose();
    att.template rightCols<3>() += A.template middleCols<3>(Idx::kBiasFa) * G_fa.transpose();
    if (scale) {
      att.template leftCols<3>() += A.template middleCols<3>(Idx::kGyrScaleUa) * K_ua.transpose();
      att.template rightCols<3>() += A.template middleCols<3>(Idx::kGyrScaleFa) * K_fa.transpose();
    }
    P.template topLeftCorner<6, 6>() = (att + att.transpose()) * T(0.5);
    for (int c = 6; c < n; ++c) {
      for (int r = 0; r < 6; ++r) {
        P(r, c) = A(r, c);
        P(c, r) = A(r, c);
      }
    }
    const T qa = params_.gyr_noise_rad_s_rt_hz * params_.gyr_noise_rad_s_rt_hz * dt;
    const T qb = params_.gyr_bias_rw_rad_s2_rt_hz * params_.gyr_bias_rw_rad_s2_rt_hz * dt;
    const T qs = params_.shoulder_rw_m_rt_s * params_.shoulder_rw_m_rt_s * dt;
    const T qc = params_.estimate_range_bias
                     ? params_.range_bias_rw_m_rt_s * params_.range_bias_rw_m_rt_s * dt
                     : T(0);
    for (int i = 0; i < 6; ++i) P(i, i) += qa;
    const T qba = params_.estimate_acc_bias
                      ? params_.acc_bias_rw_m_s2_rt_s * params_.acc_bias_rw_m_s2_rt_s * dt
                      : T(0);
    const T qbm = params_.estimate_mag_bias
                      ? params_.mag_bias_rw_uT_rt_s * params_.mag_bias_rw_uT_rt_s * dt
                      : T(0);
    for (int i = Idx::kBiasUa; i < Idx::kAccBiasUa; ++i) P(i, i) += qb;
    for (int i = Idx::kAccBiasUa; i < Idx::kMagBiasUa; ++i) P(i, i) += qba;
    for (int i = Idx::kMagBiasUa; i < Idx::kShoulder; ++i) P(i, i) += qbm;
    for (int i = Idx::kShoulder; i < Idx::kRangeBias; ++i) P(i, i) += qs;
    for (int i = Idx::kRangeBias; i < Idx::kGyrScaleUa; ++i) P(i, i) += qc;
    const T qk = params_.estimate_gyr_scale
                     ? params_.gyr_scale_rw_rt_s * params_.gyr_scale_rw_rt_s * dt
                     : T(0);
    for (int i = Idx::kGyrScaleUa; i < Idx::kGirdle; ++i) P(i, i) += qk;
    const T qg = params_.estimate_girdle
                     ? params_.girdle_rw_m_per_rad_rt_s * params_.girdle_rw_m_per_rad_rt_s * dt
                     : T(0);
    for (int i = Idx::kGirdle; i < Idx::kMountUa; ++i) P(i, i) += qg;
    const T qm =
        params_.estimate_mount ? params_.mount_rw_rad_rt_s * params_.mount_rw_rad_rt_s * dt : T(0);
    for (int i = Idx::kMountUa; i < kArmFusionN; ++i) P(i, i) += qm;
    if (transition != nullptr) {
      transition->F_att_bias_ua = G_ua;
      transition->F_att_bias_fa = G_fa;
      transition->F_att_scale_ua = K_ua;
      transition->F_att_scale_fa = K_fa;
    }
  }

  /// The chain's prediction of a unit's linear acceleration (nav frame), from the latest rates and
  /// angular accelerations, the shoulder taken as fixed (the levers through the mounting when it is
  /// estimated).
  Vec3<T> predicted_linear_acc(Segment seg) const {
    const State& s = state_;
    // The levers in the unit frames, through the mountings.
    const FusionLevers<T> lev = fusion_unit_levers(arm_, s.x);
    const Vec3<T> r_ua = quat_rotate(s.x.q_nav_ua, lev.ua_m);
    auto point_acc = [](const Vec3<T>& w, const Vec3<T>& dw, const Vec3<T>& r) {
      return Vec3<T>(dw.cross(r) + w.cross(Vec3<T>(w.cross(r))));
    };
    if (seg == Segment::kUpperArm) return point_acc(s.w_nav_ua_rad_s, s.dw_nav_ua_rad_s2, r_ua);
    const Vec3<T> r_e = quat_rotate(s.x.q_nav_ua, lev.elbow_m);
    const Vec3<T> r_fa = quat_rotate(s.x.q_nav_fa, lev.fa_m);
    return Vec3<T>(point_acc(s.w_nav_ua_rad_s, s.dw_nav_ua_rad_s2, r_e) +
                   point_acc(s.w_nav_fa_rad_s, s.dw_nav_fa_rad_s2, r_fa));
  }

  /// Accelerometer tilt of one segment (specific force, sensor = segment frame). Returns the
  /// number of components applied (0-2).
  /// With aux_period_ticks > 1 the sample joins the window and the update runs on the window's
  /// last tick (0 returned before).
  int update_accelerometer(Segment seg, const Vec3<T>& acc_m_s2) {
    using std::abs;
    ArmFusionWindow<T>& win = state_.window[static_cast<int>(seg)];
    if (!all_finite(acc_m_s2) || !(norm(acc_m_s2) > T(0))) {
      ++state_.counters.acc_rejected;
    } else {
      const Vec3<T> a_lin =
          params_.acc_compensate_kinematics ? predicted_linear_acc(seg) : Vec3<T>(Vec3<T>::Zero());
      const Mat3<T> C = quat_to_rotmat(state_.x.q(seg));
      const Vec3<T> w = C * Vec3<T>(acc_m_s2 - state_.x.ba(seg));
      const Vec3<T> v = w - a_lin;
      const T dev = abs(norm(v) - params_.gravity_m_s2);
      if (dev > params_.acc_reject_m_s2) {
        ++state_.counters.acc_rejected;
      } else {
        const T e = dev / params_.acc_dev_scale_m_s2;
        win.acc_w_sum += w;
        win.acc_v_sum += v;
        win.acc_c_sum += C;
        win.acc_e2_sum += e * e;
        ++win.acc_n;
      }
    }
    if (!window_ends() || win.acc_n == 0) return 0;
    // The window's means (one sample: the sample itself, exactly).
    const int n = win.acc_n;
    const T inv_n = T(1) / T(n);
    const Vec3<T> w = n == 1 ? win.acc_w_sum : Vec3<T>(win.acc_w_sum * inv_n);
    const Vec3<T> v = n == 1 ? win.acc_v_sum : Vec3<T>(win.acc_v_sum * inv_n);
    const Mat3<T> C = n == 1 ? win.acc_c_sum : Mat3<T>(win.acc_c_sum * inv_n);
    const T e2 = n == 1 ? win.acc_e2_sum : win.acc_e2_sum * inv_n;
    win.acc_w_sum.setZero();
    win.acc_v_sum.setZero();
    win.acc_c_sum.setZero();
    win.acc_e2_sum = T(0);
    win.acc_n = 0;
    T r = params_.acc_sigma * params_.acc_sigma * (T(1) + e2);
    if (n > 1) r = r * inv_n;
    int applied = 0;
    for (int c = 0; c < 2; ++c) {
      const FusionScalarModel<T> m = fusion_tilt_model_nav(seg, w, v, C, c, r);
      if (!m.valid) continue;
      if (apply(m, T(0) - m.predicted, params_.acc_gate_chi2, T(100), params_.acc_huber_k,
                nullptr)) {
        ++applied;
      } else {
        ++state_.counters.acc_rejected;
      }
    }
    if (applied > 0) ++state_.counters.acc_applied;
    return applied;
  }

  /// Magnetometer heading of one segment. True when applied; false when the field is disturbed
  /// (norm or dip off the reference), gated, or unusable.
  /// With aux_period_ticks > 1 the sample joins the window and the update runs on the window's
  /// last tick on the mean field, unless a sample of the window was disturbed (counted once).
  bool update_magnetometer(Segment seg, const Vec3<T>& mag_uT) {
    using std::abs;
    if (!params_.use_magnetometer) return false;
    ArmFusionWindow<T>& win = state_.window[static_cast<int>(seg)];
    if (all_finite(mag_uT)) {
      const Vec3<T> mc = mag_uT - state_.x.bm(seg);  // hard iron removed
      const T n = norm(mc);
      if (n > T(0)) {
        if (!(state_.mag_ref_norm_uT > T(0))) set_mag_reference(state_.x.q(seg), mc);
        // One rotation of the field serves the dip check and the window's sum.
        const Mat3<T> C = quat_to_rotmat(state_.x.q(seg));
        const Vec3<T> h = C * mc;
        const T sin_dip = -h(2) / n;
        if (abs(n / state_.mag_ref_norm_uT - T(1)) > params_.mag_norm_tol ||
            abs(sin_dip - state_.mag_ref_sin_dip) > params_.mag_dip_tol) {
          win.mag_disturbed = true;
        }
        win.mag_h_sum += h;
        win.mag_c_sum += C;
        ++win.mag_n;
      }
    }
    if (!window_ends() || win.mag_n == 0) return false;
    const int nw = win.mag_n;
    const bool disturbed = win.mag_disturbed;
    const T inv_n = T(1) / T(nw);
    const Vec3<T> h = nw == 1 ? win.mag_h_sum : Vec3<T>(win.mag_h_sum * inv_n);
    const Mat3<T> C = nw == 1 ? win.mag_c_sum : Mat3<T>(win.mag_c_sum * inv_n);
    win.mag_h_sum.setZero();
    win.mag_c_sum.setZero();
    win.mag_n = 0;
    win.mag_disturbed = false;
    if (disturbed) {
      ++state_.counters.mag_disturbed;
      return false;
    }
    T var = params_.mag_sigma_rad * params_.mag_sigma_rad;
    if (nw > 1) var = var * inv_n;
    const FusionScalarModel<T> m = fusion_heading_model_nav(seg, h, C, var);
    if (!m.valid) return false;
    T& lp = seg == Segment::kUpperArm ? state_.mag_innov_lp_ua_rad : state_.mag_innov_lp_fa_rad;
    const T dt_w = params_.aux_period_ticks > 1
                       ? params_.sample_period_s * T(params_.aux_period_ticks)
                       : params_.sample_period_s;
    const T alpha = dt_w / (params_.mag_innov_tau_s + dt_w);
    lp += (T(0) - m.predicted - lp) * alpha;
    if (abs(lp) > params_.mag_innov_tol_rad) {
      ++state_.counters.mag_disturbed;
      return false;
    }
    if (!apply(m, T(0) - m.predicted, params_.mag_gate_chi2, T(100), params_.mag_huber_k,
               nullptr)) {
      ++state_.counters.mag_gated;
      return false;
    }
    ++state_.counters.mag_applied;
    return true;
  }

  /// The elbow's two-axis constraint (pseudo-measurement h = 0), once per window: the window's
  /// relative orientation joins the axes' data (joint_axes.hpp); the constraint is applied while
  /// the flexion axis is known and the two-axis fit holds, with its variance grown by the axes'
  /// share, and gated (a window whose data contradict it is not applied).
  bool update_elbow() {
    if (!params_.use_elbow_constraint || !window_ends()) return false;
    const Mat3<T> m_rel =
        quat_to_rotmat(state_.x.q_nav_ua).transpose() * quat_to_rotmat(state_.x.q_nav_fa);
    ElbowAxes<T>& axes = state_.elbow_axes;
    T rate_ratio = T(0);
    if (state_.elbow_n > 0) {
      const T inv = T(1) / T(state_.elbow_n);
      // One tick (aux_period 1): M of this tick; else the window's middle one.
      rate_ratio = axes.add(params_.aux_period_ticks > 1 ? state_.elbow_m_mid : m_rel,
                            Vec3<T>(state_.elbow_w_rel_sum * inv), state_.elbow_w_fa2_sum * inv);
    }
    state_.elbow_w_rel_sum.setZero();
    state_.elbow_w_fa2_sum = T(0);
    state_.elbow_n = 0;
    state_.elbow_active = false;
    if (!axes.status().known || !axes.status().fits) {
      ++state_.counters.elbow_suspended;
      return false;
    }
    // The window's own rates against the axes (the newest data, before the fit sees them).
    if (rate_ratio * rate_ratio > params_.elbow_gate_chi2) {
      ++state_.counters.elbow_gated;
      return false;
    }
    T var = params_.elbow_sigma_rad * params_.elbow_sigma_rad;
    if (params_.aux_period_ticks > 1) var = var / T(params_.aux_period_ticks);
    var += axes.axes_variance(m_rel);
    const FusionScalarModel<T> m = fusion_elbow_model(
        state_.x, axes.flexion_axis_ua(), axes.pronation_axis_fa(), axes.constant(), var);
    if (!m.valid) return false;
    // A consider update: the constraint corrects the two attitudes only. Its own model error (a
    // real elbow's departure from two fixed axes, the axes' error) must not become gyro bias or
    // scale, which would outlast it.
    if (!apply(m, T(0) - m.predicted, params_.elbow_gate_chi2, T(1000), T(1000), nullptr,
               Idx::kBiasUa)) {
      ++state_.counters.elbow_gated;
      return false;
    }
    ++state_.counters.elbow_applied;
    state_.elbow_active = true;
    return true;
  }

  /// One UWB range of `tag` to anchor `anchor_index` (0..3) taken age_s before this tick
  /// (0 <= age_s, less than a tick). diag (may be null) receives y, S, test ratio, weight, status.
  bool update_range(Segment tag, int anchor_index, T range_m, T age_s,
                    ScalarUpdateDiag<T>* diag = nullptr) {
    ScalarUpdateDiag<T> d;
    bool ok = false;
    if (anchor_index >= 0 && anchor_index < Idx::kAnchors && is_finite(range_m)) {
      const T sigma =
          params_.adapt_range_noise ? sqrt_of(state_.range_var_m2) : params_.range_sigma_m;
      const FusionScalarModel<T> m = fusion_range_model(
          arm_, state_.x, tag, anchor_index, anchors_[anchor_index], state_.gyr_prev_ua_rad_s,
          state_.gyr_prev_fa_rad_s, age_s, sigma, params_.min_distance_m, params_.estimate_girdle,
          params_.estimate_mount, &state_.mounting);
      if (m.valid) {
        ok = apply(m, range_m - m.predicted, params_.range_gate_chi2,
                   params_.range_max_innovation_m, params_.range_huber_k, &d);
        if (ok) {
          ++state_.counters.ranges_applied;
          if (params_.adapt_range_noise) {
            // y^2 - h P h^T estimates R (the prior's h P h^T = S - R of the gate).
            const T hph = d.innovation_var - m.variance;
            const T sample = d.innovation * d.innovation - hph;
            T v = state_.range_var_m2 + (sample - state_.range_var_m2) / params_.range_noise_memory;
            const T lo = params_.range_sigma_min_m * params_.range_sigma_min_m;
            const T hi = params_.range_sigma_max_m * params_.range_sigma_max_m;
            state_.range_var_m2 = v < lo ? lo : (v > hi ? hi : v);
          }
        } else {
          ++state_.counters.ranges_rejected;
        }
      } else {
        d.status = UpdateStatus::kInvalidModel;
        d.rejected = true;
        ++state_.counters.ranges_invalid;
      }
    } else {
      d.status = UpdateStatus::kInvalidModel;
      d.rejected = true;
      ++state_.counters.ranges_invalid;
    }
    if (diag != nullptr) *diag = d;
    return ok;
  }

  /// Joints, units and tags of the current estimate.
  /// Held, the girdle and mounting terms are skipped (no elevation to compute on every tick).
  ArmPose<T> pose() const { return fusion_pose(arm_, state_.x, params_.estimate_girdle); }

 private:
  /// The leading states the propagation and the updates touch: all, or without the trailing
  /// blocks that are held (mounting; then girdle): their rows and columns of P are zero then.
  /// With the mounting estimated and the girdle held, the girdle block is inside and stays zero
  /// (zero prior, zero noise, zero H, its dx masked).
  int active_states() const {
    if (params_.estimate_mount) return kArmFusionN;
    return params_.estimate_girdle ? Idx::kMountUa : Idx::kGirdle;
  }

  /// True on the last tick of a window of the accelerometer / magnetometer / elbow updates.
  bool window_ends() const { return params_.aux_period_ticks <= 1 || state_.aux_left == 0; }

  /// The initial covariance of a start from the still start's means (segment = navigation frame
  /// in the hanging pose, so q = q_m there). Per unit, the bias errors dba, dbm of those sensors
  /// turn the orientation and the mounting alike, J_a dba + J_m dbm (mount_bias_jacobians), and so
  /// does the field's own heading error (att0_sigma_rad about the unit's up u): the attitude dth =
  /// C(q) (J_a dba + J_m dbm + u dpsi), its cross-covariances with the biases C J P_b. With the
  /// mounting states their block and cross terms too, plus the pose's own tilt
  /// (calibration_pose_tilt_sigma_rad: the hanging arm a little off the vertical, which the
  /// accelerometer cannot tell from the mounting). Without them the mounting follows the biases
  /// (mount_follows_acc_bias).
  void correlate_start(const ArmFusionStart<T>& start, T a2, T ba2, T bm2) {
    FusionMat<T>& P = state_.P;
    for (int seg = 0; seg < 2; ++seg) {
      const Vec3<T>& f = seg == 0 ? start.acc_rest_ua_m_s2 : start.acc_rest_fa_m_s2;
      const Vec3<T>& mf = seg == 0 ? start.mag_rest_ua_uT : start.mag_rest_fa_uT;
      const Quat<T>& q = seg == 0 ? state_.x.q_nav_ua : state_.x.q_nav_fa;
      Vec3<T> u;
      if (!normalize_into(f, u)) continue;
      Mat3<T> Ja, Jm;
      mount_bias_jacobians(f, mf, start.mag_rest_valid, Ja, Jm);
      const Mat3<T> C = quat_to_rotmat(q);
      const Mat3<T> uu = u * u.transpose();
      // The mounting's error, unit frame, shared with the attitude: the biases' share and the
      // heading's own (the field's direction, att0).
      const Mat3<T> Pq = Ja * Ja.transpose() * ba2 + Jm * Jm.transpose() * bm2 + uu * a2;
      const int ia = seg == 0 ? Idx::kAttUa : Idx::kAttFa;
      const int ib = seg == 0 ? Idx::kAccBiasUa : Idx::kAccBiasFa;
      const int ig = seg == 0 ? Idx::kMagBiasUa : Idx::kMagBiasFa;
      const int im = seg == 0 ? Idx::kMountUa : Idx::kMountFa;
      const Mat3<T> P_th = C * Pq * C.transpose();
      const Mat3<T> P_th_ba = C * Ja * ba2, P_th_bm = C * Jm * bm2;
      P.template block<3, 3>(ia, ia) = (P_th + P_th.transpose()) * T(0.5);
      P.template block<3, 3>(ia, ib) = P_th_ba;
      P.template block<3, 3>(ib, ia) = P_th_ba.transpose();
      P.template block<3, 3>(ia, ig) = P_th_bm;
      P.template block<3, 3>(ig, ia) = P_th_bm.transpose();
      if (params_.estimate_mount) {
        const T t2 =
            params_.calibration_pose_tilt_sigma_rad * params_.calibration_pose_tilt_sigma_rad;
        const Mat3<T> P_m = Pq + (Mat3<T>::Identity() - uu) * t2;
        P.template block<3, 3>(im, im) = P_m;
        P.template block<3, 3>(im, ib) = Ja * ba2;
        P.template block<3, 3>(ib, im) = (Ja * ba2).transpose();
        P.template block<3, 3>(im, ig) = Jm * bm2;
        P.template block<3, 3>(ig, im) = (Jm * bm2).transpose();
        P.template block<3, 3>(ia, im) = C * Pq;
        P.template block<3, 3>(im, ia) = (C * Pq).transpose();
      } else if (params_.mount_follows_acc_bias) {
        FusionMounting<T>& m = state_.mounting;
        m.follows_acc_bias = true;
        const bool ua = seg == 0;
        (ua ? m.cal_ua : m.cal_fa) = ua ? state_.x.mount_ua : state_.x.mount_fa;
        (ua ? m.ba_cal_ua : m.ba_cal_fa) = ua ? state_.x.ba_ua_m_s2 : state_.x.ba_fa_m_s2;
        (ua ? m.bm_cal_ua : m.bm_cal_fa) = ua ? state_.x.bm_ua_uT : state_.x.bm_fa_uT;
        (ua ? m.j_ua : m.j_fa) = params_.estimate_acc_bias ? Ja : Mat3<T>(Mat3<T>::Zero());
        (ua ? m.jm_ua : m.jm_fa) = params_.estimate_mag_bias ? Jm : Mat3<T>(Mat3<T>::Zero());
      }
    }
  }

  void set_mag_reference(const Quat<T>& q, const Vec3<T>& mag_uT) {
    const T n = norm(mag_uT);
    if (!(n > T(0))) return;
    state_.mag_ref_norm_uT = n;
    state_.mag_ref_sin_dip = -quat_rotate(q, mag_uT)(2) / n;
  }

  /// Gate (kalman_update.hpp's gate_and_weight), update (rank1_update), inject. P h^T and
  /// h P h^T are formed once, over h's non-zeros (3 to 25 of the 50; the girdle and mounting
  /// columns only when estimated).
  /// update_states < N: a consider update (consider_update), the states from there on not
  /// corrected.
  bool apply(const FusionScalarModel<T>& m, T y, T gate_chi2, T max_abs, T huber_k,
             ScalarUpdateDiag<T>* diag, int update_states = kArmFusionN) {
    const FusionMat<T>& P = state_.P;
    FusionVec<T> ph = FusionVec<T>::Zero();
    // The girdle and mounting states are the last blocks: held, they are left out of the update
    // entirely (active_states()).
    const int n_active = active_states();
    int nz[kArmFusionN];
    int nnz = 0;
    for (int j = 0; j < n_active; ++j) {
      if (m.H(j) != T(0)) nz[nnz++] = j;
    }
    for (int n = 0; n < nnz; ++n) {  // ph += P.col(j) h_j, unrolled by four (as the update)
      const T hj = m.H(nz[n]);
      const T* const col = P.data() + static_cast<std::ptrdiff_t>(nz[n]) * kArmFusionN;
      T* const o = ph.data();
      int i = 0;
      for (; i + 4 <= n_active; i += 4) {
        o[i] += col[i] * hj;
        o[i + 1] += col[i + 1] * hj;
        o[i + 2] += col[i + 2] * hj;
        o[i + 3] += col[i + 3] * hj;
      }
      for (; i < n_active; ++i) o[i] += col[i] * hj;
    }
    T hph = T(0);
    for (int n = 0; n < nnz; ++n) hph += m.H(nz[n]) * ph(nz[n]);
    const T s = hph + m.variance;
    ScalarUpdateDiag<T> d;
    if (!all_finite(m.H) || !is_finite(m.variance) || !(m.variance > T(0))) {
      ++state_.counters.numerical_faults;
      d.status = UpdateStatus::kNumericalFault;
      d.rejected = true;
      if (diag != nullptr) *diag = d;
      return false;
    }
    gate_and_weight(y, s, gate_chi2, huber_k, max_abs, d);
    if (d.rejected) {
      if (diag != nullptr) *diag = d;
      return false;
    }
    FusionVec<T> dx = FusionVec<T>::Zero();
    const T r_eff = m.variance / d.weight;
    d.status = update_states < n_active
                   ? consider_update<T, kArmFusionN>(dx, state_.P, ph, hph + r_eff, y,
                                                     update_states, n_active)
                   : rank1_update<T, kArmFusionN>(dx, state_.P, ph, hph + r_eff, y, n_active);
    if (d.status != UpdateStatus::kApplied) {
      ++state_.counters.numerical_faults;
      d.rejected = true;
      if (diag != nullptr) *diag = d;
      return false;
    }
    if (!params_.estimate_range_bias) {
      dx.template segment<Idx::kAnchors * Idx::kTags>(Idx::kRangeBias).setZero();
    }
    if (!params_.estimate_gyr_scale) dx.template segment<6>(Idx::kGyrScaleUa).setZero();
    if (!params_.estimate_girdle) dx.template segment<3>(Idx::kGirdle).setZero();
    if (!params_.estimate_mount) dx.template segment<6>(Idx::kMountUa).setZero();
    if (!params_.estimate_acc_bias) dx.template segment<6>(Idx::kAccBiasUa).setZero();
    if (!params_.estimate_mag_bias) dx.template segment<6>(Idx::kMagBiasUa).setZero();
    state_.x = fusion_boxplus(state_.x, dx);  // injection; the reset Jacobian I - [dth/2]x ~ I
    fusion_sync_mounts(state_.x, state_.mounting);
    if (diag != nullptr) *diag = d;
    return true;
  }

  ArmParams<T> arm_;
  Params params_;
  State state_;
  UwbAnchor<T> anchors_[ArmFusionIdx::kAnchors];
};

}  // namespace bracelet::kernels
