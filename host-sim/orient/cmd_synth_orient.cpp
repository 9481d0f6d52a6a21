// host-sim synth-orient: a synthetic BROAD-shaped trial with known truth, so that a fresh clone
// without ../shared/data can still run the orientation evaluation (`make run`).
//
// Motion: 3 s at rest, then a smooth rotation whose body rate is a sum of sinusoids (0.1-0.9 Hz,
// up to ~1.5 rad/s per axis). Sensors: MPU9250-like white noise (gyro 0.01 deg/s/sqrt(Hz),
// accel 300 ug/sqrt(Hz), from the datasheet) at the chosen rate, a constant gyro bias of
// 0.2 deg/s per axis, magnetometer noise 0.3 uT; geomagnetic field 20 uT north, 45 uT down (ENU
// [0, 20, -45]). The reference is the true orientation.
#include <sys/stat.h>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>

#include "bracelet/kernels/madgwick.hpp"
#include "bracelet/kernels/quaternion.hpp"
#include "commands.hpp"
#include "io/cli.hpp"
#include "io/imu_recording.hpp"

namespace bracelet::hostsim {

int cmd_synth_orient(int argc, char** argv) {
  std::string out;
  double seconds = 60.0, rate = 100.0;
  unsigned seed = 1;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has = i + 1 < argc;
    if ((a == "--seconds" || a == "--rate" || a == "--seed") && !has) {
      std::fprintf(stderr, "synth-orient: %s needs a value\n", a.c_str());
      return 2;
    }
    if (a == "--out" && has) {
      out = argv[++i];
    } else if (a == "--seconds" || a == "--rate") {
      if (!parse_number(argv[++i], a == "--seconds" ? seconds : rate)) {
        std::fprintf(stderr, "synth-orient: %s '%s' is not a number\n", a.c_str(), argv[i]);
        return 2;
      }
    } else if (a == "--seed") {
      std::uint64_t v = 0;
      if (!parse_u64(argv[++i], v) || v > 0xffffffffu) {
        std::fprintf(stderr, "synth-orient: --seed '%s' is not an integer in 0..4294967295\n",
                     argv[i]);
        return 2;
      }
      seed = static_cast<unsigned>(v);
    } else if (a == "--help" || a == "-h") {
      std::printf(
          "usage: host-sim synth-orient --out DIR [--seconds S=60] [--rate HZ=100] [--seed N=1]\n"
          "Writes DIR/synthetic_rotation.mat (BROAD fields, known truth) for eval-broad.\n");
      return 0;
    } else {
      std::fprintf(stderr, "synth-orient: unknown argument '%s'\n", a.c_str());
      return 2;
    }
  }
  if (out.empty() || !(seconds > 5) || !(rate > 10)) {
    std::fprintf(stderr, "synth-orient: --out DIR required; --seconds > 5, --rate > 10\n");
    return 2;
  }
  if (!(seconds * rate <= static_cast<double>(kMaxImuSamples))) {
    std::fprintf(stderr,
                 "synth-orient: --seconds %g at --rate %g is %.6g samples, more than the limit of "
                 "%zu samples\n",
                 seconds, rate, seconds * rate, kMaxImuSamples);
    return 1;
  }
  mkdir(out.c_str(), 0755);

  using kernels::Quat;
  std::mt19937 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  const double dt = 1.0 / rate, g = 9.81;
  const double gyr_sigma = 0.01 * M_PI / 180.0 * std::sqrt(rate);  // rad/s per sample
  const double acc_sigma = 300e-6 * g * std::sqrt(rate);           // m/s^2 per sample
  const double mag_sigma = 0.3;                                    // uT
  const Eigen::Vector3d bias(0.2, -0.2, 0.2), field(0.0, 20.0, -45.0);
  const Eigen::Vector3d bias_rad = bias * M_PI / 180.0;
  const double f[3] = {0.13, 0.37, 0.71}, ph[3] = {0.3, 1.9, 4.1};

  ImuRecording rec;
  rec.name = "synthetic_rotation";
  rec.rate_hz = rate;
  Quat<double> q = kernels::quat_normalized<double>(Quat<double>(0.9, 0.1, -0.2, 0.3));
  const std::size_t n = static_cast<std::size_t>(seconds * rate);
  auto rate_at = [&](double t) {
    Eigen::Vector3d w = Eigen::Vector3d::Zero();
    if (t < 3.0) return w;
    const double ramp = std::min(1.0, (t - 3.0) / 2.0);
    for (int k = 0; k < 3; ++k)
      w(k) = ramp * (1.2 * std::sin(2 * M_PI * f[k] * t + ph[k]) +
                     0.4 * std::sin(2 * M_PI * 2.1 * f[(k + 1) % 3] * t));
    return w;
  };
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) * dt;
    if (i > 0) {  // integrate the truth with 20 RK4 sub-steps
      const int sub = 20;
      for (int s = 0; s < sub; ++s) {
        const double ta = t - dt + s * dt / sub, h = dt / sub;
        q = kernels::quat_normalized<double>(
            kernels::rk4_step<double>(q, rate_at(ta), rate_at(ta + h / 2), rate_at(ta + h), h));
      }
    }
    const Eigen::Matrix3d c = kernels::quat_to_rotmat(q);
    const Eigen::Vector3d w = rate_at(t);
    rec.t_s.push_back(t);
    rec.gyr_rad_s.push_back(w + bias_rad +
                            gyr_sigma * Eigen::Vector3d(n01(rng), n01(rng), n01(rng)));
    rec.acc_m_s2.push_back(c.transpose() * Eigen::Vector3d(0, 0, g) +
                           acc_sigma * Eigen::Vector3d(n01(rng), n01(rng), n01(rng)));
    rec.mag_uT.push_back(c.transpose() * field +
                         mag_sigma * Eigen::Vector3d(n01(rng), n01(rng), n01(rng)));
    rec.ref_q_nav_body.push_back(q);
    rec.movement.push_back(t >= 3.0 ? 1 : 0);
  }
  const std::string path = out + "/synthetic_rotation.mat";
  std::string err;
  if (!write_broad_mat(path, rec, err)) {
    std::fprintf(stderr, "synth-orient: %s\n", err.c_str());
    return 1;
  }
  std::fprintf(stderr, "synth-orient: %zu samples at %.1f Hz -> %s\n", n, rate, path.c_str());
  return 0;
}

}  // namespace bracelet::hostsim
