// The parameters of the orientation filter OrientEskf (orient_eskf.hpp) and the units of its
// covariance scalars. "The design note" below, and how the defaults were chosen: orient_eskf.hpp.
#pragma once

namespace bracelet::kernels {

/// Units of the covariance scalars (see the design note): attitude in "au" = 0.03 rad, bias in
/// mrad/s. With au = 0.03 rad, a heading noise up to 1.35 rad (R = 2025 au^2) and attitude
/// variances up to (0.95 rad)^2 fit Q11.20 (max 2048), and the steady tilt variance (~(3.4 mrad)^2
/// = 0.013 au^2) still spans 13000 LSB.
inline constexpr double kEskfAttUnitRad = 0.03;
inline constexpr double kEskfBiasUnitRadS = 0.001;
/// Unit of the gyro scale-factor states: 1e-3 (per mille).
inline constexpr double kEskfScaleUnit = 0.001;

template <typename T>
struct OrientEskfParams {
  /// Sample period dt [s]. Default 0.01 s: the node's 100 Hz loop.
  T sample_period_s = T(0.01);
  /// false: 6D mode, the magnetometer is ignored (heading is then gyro-only).
  bool use_magnetometer = true;

  /// Group delay of the gyro samples against the true motion [s], compensated by extrapolating the
  /// rate linearly: w(t) ~ w_i + (w_i - w_{i-1}) delay / dt. MEMS gyros low-pass their output
  /// (the MPU9250's DLPF at 184 Hz delays by 2.9 ms); 0 disables it.
  T gyr_delay_s = T(0.00175);
  /// Gyro white noise density [rad/s/sqrt(Hz)] (attitude random walk of the propagation).
  T gyr_noise_rad_s = T(0.004);
  /// Gyro bias random walk [rad/s/sqrt(s)].
  T bias_walk_rad_s2 = T(2e-5);
  /// Initial standard deviations: tilt [rad], heading [rad], gyro bias [rad/s].
  T p0_tilt_rad = T(0.05);
  T p0_heading_rad = T(0.2);
  T p0_bias_rad_s = T(0.01);
  /// Largest bias the filter may hold per axis [rad/s] (a clamp, not a prior).
  T bias_max_rad_s = T(0.1);
  /// Gyro scale-factor estimation (true rate = (1 + s) w_measured - b, s per body axis, learnt
  /// from the tilt corrections while turning; see the design note): initial standard deviation
  /// of s [-] (0 turns it off), random walk of s [1/sqrt(s)], largest |s| held [-] (a clamp),
  /// noise of the tilt correction rate as a measurement of the drift [rad/s], and whether it also
  /// runs in 9D (off: on BROAD it lowers the 9D inclination but costs more heading, see the note).
  T gyr_scale_p0 = T(0.005);
  T gyr_scale_walk_1_sqrt_s = T(3e-4);
  T gyr_scale_max = T(0.02);
  T gyr_scale_rate_noise_rad_s = T(0.2);
  bool gyr_scale_with_magnetometer = false;

  /// Low-pass time constant of the nav-frame specific force used as tilt measurement [s].
  T acc_lp_tau_s = T(1.5);
  /// Tilt measurement noise of the low-passed specific force [rad] (standard deviation).
  T acc_noise_rad = T(0.03);

  /// Heading measurement noise [rad] (standard deviation).
  T mag_noise_rad = T(1.0);
  /// Relative field-norm tolerance [-] and dip-angle tolerance (as a difference of sin(dip)) [-].
  T mag_norm_tol = T(0.1);
  T mag_dip_tol = T(0.087);  // sin(5 deg)
  /// Time constant of the reference field tracking while clean [s].
  T mag_ref_tau_s = T(60.0);
  /// Time constant of the candidate field (low-pass of norm and dip) [s].
  T mag_cand_tau_s = T(1.0);
  /// A different but steady field is adopted after this long [s].
  T mag_new_field_s = T(20.0);
  /// After a disturbance the field must be clean this long before it is used again [s].
  T mag_clean_min_s = T(0.5);
  /// Innovation gate: a heading innovation beyond this many standard deviations sqrt(S) is
  /// rejected [-]; after mag_new_field_s of gate rejections in a row the gate opens.
  T mag_gate_sigma = T(3.0);

  /// Rest detection: low-pass time constant [s], tolerances, minimum duration [s].
  T rest_lp_tau_s = T(0.5);
  T rest_gyr_tol_rad_s = T(0.035);  // 2 deg/s
  T rest_acc_tol_m_s2 = T(0.5);
  T rest_min_s = T(1.5);
  /// Noise of the low-passed gyro as a bias measurement at rest [rad/s] (standard deviation).
  T rest_bias_noise_rad_s = T(0.002);
};

}  // namespace bracelet::kernels
