// The simulated paper experiment: true arm motion -> MPU9250/AK8963 samples and DW1000 DS-TWR
// ranges -> a sensor-level recording (recording.hpp). Every setting below has its unit and source;
// `paper` is the profile with the paper's conditions (what it states, and documented choices for
// what it does not). Seeded: the same profile, motion and seed give the same recording, bit for
// bit.
#pragma once

#include <cstdint>
#include <string>

#include <Eigen/Core>

#include "bracelet/kernels/arm_model.hpp"
#include "sim/motion.hpp"
#include "sim/recording.hpp"

namespace bracelet::hostsim::sim {

/// One MEMS axis triple's error model: y = sat(quant((I + S) x + b + b_inst(t) + n)).
struct TriadErrors {
  double noise_density = 0;  ///< white noise [unit/sqrt(Hz)], sigma per sample = nd sqrt(bandwidth)
  double bandwidth_hz = 0;   ///< noise bandwidth [Hz]
  double bias_sigma = 0;     ///< per-axis turn-on bias, N(0, sigma^2) [unit]
  double bias_instability = 0;  ///< Gauss-Markov bias: stationary sigma [unit]
  double bias_tau_s = 100;      ///< ... and its correlation time [s]
  double scale_sigma = 0;       ///< per-axis scale-factor error, N(0, sigma^2) [-]
  double cross_axis_sigma = 0;  ///< off-diagonal (cross-axis) sensitivity, N(0, sigma^2) [-]
  double lsb = 0;               ///< quantisation step [unit]; 0 = none
  double full_scale = 0;        ///< saturation +-full_scale [unit]; 0 = none
};

struct MagErrors {
  double field_uT = 50.0;  ///< geomagnetic field magnitude [uT] (choice: mid-latitude, WMM 40-60)
  double inclination_deg = 55.0;  ///< dip angle below the horizon [deg] (choice: mid-latitude)
  TriadErrors triad;              ///< noise, quantisation (0.15 uT/LSB), saturation (+-4912 uT)
  double hard_iron_sigma_uT = 0;  ///< residual hard-iron offset per axis [uT]
  double soft_iron_sigma = 0;     ///< residual soft-iron matrix, per element N(0, sigma^2) [-]
  /// A local disturbance: a dipole-like extra field, constant in the navigation frame, inside a
  /// sphere.
  double disturbance_uT = 0;                            ///< magnitude [uT]; 0 = off
  Eigen::Vector3d disturbance_centre_m{1.7, 1.8, 1.1};  ///< sphere centre, navigation frame [m]
  double disturbance_radius_m = 0.25;                   ///< sphere radius [m]
};

struct UwbErrors {
  double round_period_s =
      0.1;  ///< one DS-TWR round to the 4 anchors every 10th tick [s] (paper: 10 Hz)
  double anchor_spacing_s =
      0.007;  ///< time between the ranges of a round [s] (choice: ~7 ms per DS-TWR)
  double forearm_offset_s =
      0.05;  ///< the forearm tag's rounds are this much after the upper arm's [s]
  double noise_sigma_m = 0.05;  ///< range noise [m] (choice; DW1000 datasheet +-10 cm accuracy)
  double anchor_bias_sigma_m =
      0.03;  ///< per-anchor, per-tag constant bias (residual antenna delay) [m]
  double nlos_probability = 0.005;  ///< fraction of ranges with an NLOS excess (rcv_uwb: 0.3-0.9 %)
  double nlos_min_m = 0.3, nlos_max_m = 1.5;  ///< NLOS excess, uniform [m]
  double drop_probability = 0.01;             ///< fraction of ranges lost [-] (choice)
  double resolution_m =
      0.001;  ///< range output resolution [m] (choice; DW1000 tick 4.7 mm, averaged)
};

struct SimOptions {
  /// Sensor-to-segment misalignment, per axis N(0, sigma^2) [deg].
  double mounting_error_sigma_deg = 0;
  double soft_tissue_m = 0;     ///< soft-tissue displacement amplitude of each unit [m]
  double soft_tissue_hz = 2.0;  ///< ... its frequency [Hz] (choice: wobbling-mass ~2-8 Hz)
  double soft_tissue_deg = 0;   ///< soft-tissue rotation amplitude [deg]
  double shoulder_sway_m = 0;   ///< shoulder sway amplitude [m] (slow, 0.1-0.3 Hz)
  /// Shoulder-girdle motion: the glenohumeral centre moves up (and 0.3 of that forward) by this
  /// much per radian of arm elevation [m/rad] (choice, of the order of the scapulohumeral rhythm's
  /// several cm at 90 deg elevation). The rigid model's fixed shoulder does not know it.
  double shoulder_girdle_m_per_rad = 0;
  // ---- As worn (the `worn` profile): what a person who straps the units on and stands anywhere
  // in the room does, and what a hinge-and-pronation elbow looks like in the units' frames.
  /// Each unit turned about its segment's long axis by U(0, 360) deg (a bracelet sits however it
  /// sits); its position offset turns with it about the segment's axis.
  bool mount_turn_random = false;
  /// ... and then tilted by this angle about a uniformly random axis [deg].
  double mount_tilt_deg = 0;
  /// The subject faces U(0, 360) deg about the vertical instead of +y (north); every body-fixed
  /// direction (motion, unit offsets, girdle) turns with it. The segment frames still equal the
  /// navigation frame in the hanging pose, as the recording format defines them.
  bool facing_random = false;
  /// The carrying angle: the forearm deviates laterally from the upper arm's line in extension by
  /// U(min, max) [deg] (10-15 deg in adults); the forearm unit and the pronation axis follow the
  /// forearm's line, the flexion axis is tilted by half of it.
  double carrying_angle_min_deg = 0, carrying_angle_max_deg = 0;
  /// Pronation/supination amplitude in motions 2 and 3 [deg] (the paper's motions have none).
  double pronation_deg = 0;
  /// arm.json gives the elbow's true axes (elbow_axis_ua, pronation_axis_fa): a recording whose
  /// author measured them, for the filters' priors.
  bool write_axes = false;
};

struct SimProfile {
  std::string name = "paper";
  double imu_rate_hz = 100.0;  ///< MPU9250 output rate [Hz] (paper: 100 Hz)
  double gravity_m_s2 = 9.81;  ///< [m/s^2]
  TriadErrors gyro;            ///< [rad/s]
  TriadErrors accel;           ///< [m/s^2]
  MagErrors mag;
  UwbErrors uwb;
  SimOptions options;
  kernels::ArmParams<double> arm;  ///< true arm; also written to arm.json as the nominal model
  Eigen::Vector3d anchors_m[4];    ///< anchor positions, navigation frame [m]
  MotionParams motion;
};

/// The `paper` profile (see METHODS.md "Simulation" for every value and its source).
SimProfile paper_profile();
/// Looks a profile up by name ("paper", "paper-real": paper plus mounting error, soft tissue,
/// shoulder-girdle motion and shoulder sway, "ideal": no sensor errors, "worn": paper with the
/// units strapped on as they come (turned about the segment, 5 deg off), the subject facing any
/// way, a 10-15 deg carrying angle and 30 deg of pronation in motions 2 and 3, "worn-real": worn
/// with paper-real's soft tissue, girdle and sway). False for an unknown name.
bool profile_by_name(const std::string& name, SimProfile& out);

/// Simulates one trial. The recording holds the anchors, arm, IMU, UWB and the reference (unit
/// poses); arm.json's extra key "truth" holds what the simulator knows and a filter must not be
/// given: the mountings (q_seg_unit, scalar first), the elbow's flexion axis in the upper-arm
/// unit's frame and the pronation axis in the forearm unit's frame, the facing and the carrying
/// angle.
Recording simulate(const SimProfile& profile, int motion, std::uint64_t seed);

}  // namespace bracelet::hostsim::sim
