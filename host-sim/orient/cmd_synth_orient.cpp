// host-sim synth-orient: a synthetic BROAD-shaped trial with known truth, so that a fresh clone
// without ../shared/data can still run the orientation evaluation (`make run`), and so that the
// calibrations have a recording whose distortions are known.
//
// Motions (--motion): `smooth` (the default): 3 s at rest, then a smooth rotation whose body rate
// is a sum of sinusoids (0.1-0.9 Hz, up to ~1.5 rad/s per axis); `tumble`: 3 s at rest, then the
// unit turned through all orientations (yaw one turn in 12 s, roll one in 7 s, pitch +-75 deg over
// 17 s, from a 2 s ramp; the body rate from the orientation's derivative); `poses`: six still
// poses of 4 s (z, then -z, x, -x, y, -y up; the first one 3 s longer), joined by 2 s turns, the
// last held to the end. Sensors: MPU9250-like white noise (gyro 0.01 deg/s/sqrt(Hz), accel
// 300 ug/sqrt(Hz), from the datasheet) at the chosen rate, a constant gyro bias (0.2 deg/s per
// axis unless --gyro-bias), magnetometer noise 0.3 uT; geomagnetic field 20 uT north, 45 uT down
// (ENU [0, 20, -45]). Distortions (the calibrations' truth): m_raw = S m + b (--soft-iron S,
// --hard-iron b), a_raw = a ./ scale + offset (--acc-scale, --acc-offset), so that the
// calibration's m = W (m_raw - b) with W = S^-1 and a = (a_raw - offset) .* scale undo them. The
// reference is the true orientation.
#include <sys/stat.h>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "bracelet/kernels/madgwick.hpp"
#include "bracelet/kernels/quaternion.hpp"
#include "commands.hpp"
#include "io/cli.hpp"
#include "io/imu_recording.hpp"

namespace bracelet::hostsim {

namespace {

const char kSynthHelp[] =
    "usage: host-sim synth-orient --out DIR [--seconds S=60] [--rate HZ=100] [--seed N=1]\n"
    "         [--motion smooth|tumble|poses] [--hard-iron X,Y,Z] [--soft-iron S11,...,S33]\n"
    "         [--gyro-bias X,Y,Z] [--acc-offset X,Y,Z] [--acc-scale X,Y,Z]\n"
    "Writes DIR/synthetic_rotation.mat (smooth), synthetic_tumble.mat or synthetic_poses.mat "
    "(BROAD\n"
    "fields, known truth) for eval-broad and the calibrations.\n"
    "  --motion      smooth: a smooth rotation (default); tumble: turned through all\n"
    "                orientations (for calibrate-mag); poses: six still poses (calibrate-acc)\n"
    "  --hard-iron   b [uT] of m_raw = S m + b, default 0,0,0\n"
    "  --soft-iron   S, 9 numbers row by row (or 3: the diagonal), default the identity\n"
    "  --gyro-bias   [deg/s], default 0.2,-0.2,0.2\n"
    "  --acc-offset  offset [m/s^2] of a_raw = a ./ scale + offset, default 0,0,0\n"
    "  --acc-scale   scale of the same, default 1,1,1\n";

// A comma list of exactly n numbers (or `alt` numbers when alt > 0).
bool parse_list(const char* s, std::size_t n, std::size_t alt, std::vector<double>& out) {
  out.clear();
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ',')) {
    double v = 0;
    if (!parse_number(item.c_str(), v)) return false;
    out.push_back(v);
  }
  return out.size() == n || (alt > 0 && out.size() == alt);
}

using Qd = kernels::Quat<double>;

Qd axis_angle(const Eigen::Vector3d& axis, double angle) {
  const Eigen::Vector3d a = axis.normalized() * std::sin(angle / 2);
  return Qd(std::cos(angle / 2), a(0), a(1), a(2));
}

// The tumble and the poses: orientation at time t [s].
Qd tumble_at(double t, const Qd& q0) {
  const double u = t - 3.0;
  if (u <= 0) return q0;
  const double tau = u < 2.0 ? u * u / 4.0 : u - 1.0;  // rates ramp up over 2 s
  const double yaw = 2 * M_PI * tau / 12.0, roll = 2 * M_PI * tau / 7.0;
  const double pitch = 1.3 * std::sin(2 * M_PI * tau / 17.0);
  const Qd q = kernels::quat_mul(
      q0, kernels::quat_mul(
              axis_angle({0, 0, 1}, yaw),
              kernels::quat_mul(axis_angle({0, 1, 0}, pitch), axis_angle({1, 0, 0}, roll))));
  return kernels::quat_normalized(q);
}

Qd slerp(const Qd& a, Qd b, double e) {
  double d = a.dot(b);
  if (d < 0) {
    b = -b;
    d = -d;
  }
  if (d > 0.9995) return kernels::quat_normalized<double>(a + e * (b - a));
  const double th = std::acos(d);
  return (std::sin((1 - e) * th) * a + std::sin(e * th) * b) / std::sin(th);
}

Qd poses_at(double t, const Qd& yaw0) {
  // Body axis up in turn: z, -z, x, -x, y, -y (R e_axis = e_z).
  static const Qd kPose[6] = {
      Qd(1, 0, 0, 0),
      axis_angle({1, 0, 0}, M_PI),
      axis_angle({0, 1, 0}, -M_PI / 2),
      axis_angle({0, 1, 0}, M_PI / 2),
      axis_angle({1, 0, 0}, M_PI / 2),
      axis_angle({1, 0, 0}, -M_PI / 2),
  };
  const double hold = 4.0, turn = 2.0;
  double u = t - (3.0 + hold);  // after the first hold
  if (u < 0) return kernels::quat_mul(yaw0, kPose[0]);
  for (int k = 0; k < 5; ++k) {
    if (u < turn) {
      const double x = u / turn;
      return kernels::quat_mul(yaw0, slerp(kPose[k], kPose[k + 1], x * x * (3 - 2 * x)));
    }
    u -= turn;
    if (u < hold || k == 4) return kernels::quat_mul(yaw0, kPose[k + 1]);
    u -= hold;
  }
  return kernels::quat_mul(yaw0, kPose[5]);
}

}  // namespace

int cmd_synth_orient(int argc, char** argv) {
  std::string out, motion = "smooth";
  double seconds = 60.0, rate = 100.0;
  unsigned seed = 1;
  Eigen::Vector3d hard_iron = Eigen::Vector3d::Zero(), acc_offset = Eigen::Vector3d::Zero(),
                  acc_scale = Eigen::Vector3d::Ones(), bias(0.2, -0.2, 0.2);
  Eigen::Matrix3d soft_iron = Eigen::Matrix3d::Identity();
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has = i + 1 < argc;
    const bool takes_value = a == "--out" || a == "--seconds" || a == "--rate" || a == "--seed" ||
                             a == "--motion" || a == "--hard-iron" || a == "--soft-iron" ||
                             a == "--gyro-bias" || a == "--acc-offset" || a == "--acc-scale";
    if (takes_value && !has) {
      std::fprintf(stderr, "synth-orient: %s needs a value\n", a.c_str());
      return 2;
    }
    std::vector<double> v;
    auto vec3 = [&](Eigen::Vector3d& dst) {
      if (!parse_list(argv[++i], 3, 0, v)) {
        std::fprintf(stderr, "synth-orient: %s '%s' is not three numbers X,Y,Z\n", a.c_str(),
                     argv[i]);
        return false;
      }
      dst = Eigen::Vector3d(v[0], v[1], v[2]);
      return true;
    };
    if (a == "--out") {
      out = argv[++i];
    } else if (a == "--seconds" || a == "--rate") {
      if (!parse_number(argv[++i], a == "--seconds" ? seconds : rate)) {
        std::fprintf(stderr, "synth-orient: %s '%s' is not a number\n", a.c_str(), argv[i]);
        return 2;
      }
    } else if (a == "--seed") {
      std::uint64_t sv = 0;
      if (!parse_u64(argv[++i], sv) || sv > 0xffffffffu) {
        std::fprintf(stderr, "synth-orient: --seed '%s' is not an integer in 0..4294967295\n",
                     argv[i]);
        return 2;
      }
      seed = static_cast<unsigned>(sv);
    } else if (a == "--motion") {
      motion = argv[++i];
      if (motion != "smooth" && motion != "tumble" && motion != "poses") {
        std::fprintf(stderr, "synth-orient: --motion '%s' (smooth, tumble or poses)\n",
                     motion.c_str());
        return 2;
      }
    } else if (a == "--hard-iron" || a == "--gyro-bias" || a == "--acc-offset" ||
               a == "--acc-scale") {
      Eigen::Vector3d& dst = a == "--hard-iron"    ? hard_iron
                             : a == "--gyro-bias"  ? bias
                             : a == "--acc-offset" ? acc_offset
                                                   : acc_scale;
      if (!vec3(dst)) return 2;
      if (a == "--acc-scale" && !(acc_scale.minCoeff() > 0)) {
        std::fprintf(stderr, "synth-orient: --acc-scale must be positive\n");
        return 2;
      }
    } else if (a == "--soft-iron") {
      if (!parse_list(argv[++i], 9, 3, v)) {
        std::fprintf(stderr,
                     "synth-orient: --soft-iron '%s' is not 9 numbers (row by row) or 3 (the "
                     "diagonal)\n",
                     argv[i]);
        return 2;
      }
      if (v.size() == 3) {
        soft_iron = Eigen::Vector3d(v[0], v[1], v[2]).asDiagonal();
      } else {
        soft_iron = Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(v.data());
      }
      if (!(soft_iron.determinant() > 1e-6)) {
        std::fprintf(stderr, "synth-orient: --soft-iron has a determinant <= 0\n");
        return 2;
      }
    } else if (a == "--help" || a == "-h") {
      std::fputs(kSynthHelp, stdout);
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
  const Eigen::Vector3d field(0.0, 20.0, -45.0);
  const Eigen::Vector3d bias_rad = bias * M_PI / 180.0;
  const double f[3] = {0.13, 0.37, 0.71}, ph[3] = {0.3, 1.9, 4.1};

  const std::string name = motion == "smooth"   ? "synthetic_rotation"
                           : motion == "tumble" ? "synthetic_tumble"
                                                : "synthetic_poses";
  ImuRecording rec;
  rec.name = name;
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
  // The tumble and the poses: the orientation in closed form, the body rate from its derivative
  // (w = 2 Im(q^* dq/dt), central difference of 1e-5 s).
  const Qd q_start = q;
  std::function<Qd(double)> q_at;
  if (motion == "tumble") q_at = [&](double t) { return tumble_at(t, q_start); };
  if (motion == "poses") q_at = [&](double t) { return poses_at(t, axis_angle({0, 0, 1}, 0.7)); };
  auto rate_of = [&](double t) {
    const double h = 1e-5;
    const Qd dq = (q_at(t + h) - q_at(t - h)) / (2 * h);
    return Eigen::Vector3d(2 * kernels::quat_mul(kernels::quat_conj(q_at(t)), dq).tail<3>());
  };
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) * dt;
    if (q_at) {
      q = q_at(t);
    } else if (i > 0) {  // integrate the truth with 20 RK4 sub-steps
      const int sub = 20;
      for (int s = 0; s < sub; ++s) {
        const double ta = t - dt + s * dt / sub, h = dt / sub;
        q = kernels::quat_normalized<double>(
            kernels::rk4_step<double>(q, rate_at(ta), rate_at(ta + h / 2), rate_at(ta + h), h));
      }
    }
    const Eigen::Matrix3d c = kernels::quat_to_rotmat(q);
    const Eigen::Vector3d w = q_at ? rate_of(t) : rate_at(t);
    rec.t_s.push_back(t);
    rec.gyr_rad_s.push_back(w + bias_rad +
                            gyr_sigma * Eigen::Vector3d(n01(rng), n01(rng), n01(rng)));
    rec.acc_m_s2.push_back((c.transpose() * Eigen::Vector3d(0, 0, g)).cwiseQuotient(acc_scale) +
                           acc_offset + acc_sigma * Eigen::Vector3d(n01(rng), n01(rng), n01(rng)));
    rec.mag_uT.push_back(soft_iron * (c.transpose() * field) + hard_iron +
                         mag_sigma * Eigen::Vector3d(n01(rng), n01(rng), n01(rng)));
    rec.ref_q_nav_body.push_back(q);
    rec.movement.push_back(t >= 3.0 ? 1 : 0);
  }
  const std::string path = out + "/" + name + ".mat";
  std::string err;
  if (!write_broad_mat(path, rec, err)) {
    std::fprintf(stderr, "synth-orient: %s\n", err.c_str());
    return 1;
  }
  std::fprintf(stderr, "synth-orient: %zu samples at %.1f Hz -> %s\n", n, rate, path.c_str());
  return 0;
}

}  // namespace bracelet::hostsim
