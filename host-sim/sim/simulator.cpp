#include "sim/simulator.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include "bracelet/kernels/quaternion.hpp"

namespace bracelet::hostsim::sim {

namespace k = kernels;
using V3 = Eigen::Vector3d;
using Q4 = Eigen::Vector4d;

namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr double kG = 9.80665;  // 1 g, for datasheet figures in g [m/s^2]

// Independent random streams per purpose, so that switching one option on does not shift the
// others.
enum Stream : std::uint64_t {
  kStreamGyrUa = 1,
  kStreamGyrFa,
  kStreamAccUa,
  kStreamAccFa,
  kStreamMagUa,
  kStreamMagFa,
  kStreamUwbUa,
  kStreamUwbFa,
  kStreamMount,
  kStreamTissue,
  kStreamWorn,
};

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

class Rng {
 public:
  Rng(std::uint64_t seed, Stream s) : gen_(splitmix64(seed * 0x100000001B3ull + s)) {}
  double normal() { return n_(gen_); }
  double uniform() { return u_(gen_); }
  V3 normal3(double sigma) { return V3(normal(), normal(), normal()) * sigma; }

 private:
  std::mt19937_64 gen_;
  std::normal_distribution<double> n_{0.0, 1.0};
  std::uniform_real_distribution<double> u_{0.0, 1.0};
};

Q4 quat_from_rotvec(const V3& r) {
  const double a = r.norm();
  if (a < 1e-15) return Q4(1, 0, 0, 0);
  return quat_axis_angle(r / a, a);
}

// A triad's fixed errors drawn once per unit, and its Gauss-Markov bias state.
class Triad {
 public:
  Triad(const TriadErrors& e, double dt, Rng& rng) : e_(e), rng_(rng) {
    m_ = Eigen::Matrix3d::Identity();
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        m_(i, j) += (i == j ? e.scale_sigma : e.cross_axis_sigma) * rng.normal();
    bias_ = rng.normal3(e.bias_sigma);
    gm_ = rng.normal3(e.bias_instability);
    phi_ = e.bias_tau_s > 0 ? std::exp(-dt / e.bias_tau_s) : 0.0;
    noise_ = e.noise_density * std::sqrt(e.bandwidth_hz);
  }
  V3 measure(const V3& x) {
    gm_ = gm_ * phi_ + rng_.normal3(e_.bias_instability * std::sqrt(1.0 - phi_ * phi_));
    V3 y = m_ * x + bias_ + gm_ + rng_.normal3(noise_);
    for (int i = 0; i < 3; ++i) {
      if (e_.lsb > 0) y(i) = std::round(y(i) / e_.lsb) * e_.lsb;
      if (e_.full_scale > 0) y(i) = std::clamp(y(i), -e_.full_scale, e_.full_scale);
    }
    return y;
  }

 private:
  TriadErrors e_;
  Rng& rng_;
  Eigen::Matrix3d m_;
  V3 bias_, gm_;
  double phi_ = 0, noise_ = 0;
};

// True state of the arm at one time.
struct Truth {
  V3 shoulder, elbow;
  Q4 q_unit[2];  // unit (sensor) orientations
  V3 p_unit[2], p_tag[2];
};

class World {
 public:
  World(const SimProfile& p, int motion, std::uint64_t seed) : p_(p) {
    m_ = p.motion;
    m_.motion = motion;
    m_.pronation_deg = p.options.pronation_deg;
    Rng r(seed, kStreamMount);
    for (int i = 0; i < 2; ++i)
      mount_[i] = quat_from_rotvec(r.normal3(p.options.mounting_error_sigma_deg * kDeg));
    Rng t(seed, kStreamTissue);
    for (double& ph : tissue_phase_) ph = 2.0 * M_PI * t.uniform();
    // As worn (body frame: the subject facing +y, right arm, x lateral), then the whole body turned
    // by the facing yaw; the segment frames equal the navigation frame in the hanging pose.
    const SimOptions& o = p.options;
    Rng w(seed, kStreamWorn);
    const double facing = o.facing_random ? 2.0 * M_PI * w.uniform() : 0.0;
    const double carrying = (o.carrying_angle_min_deg +
                             (o.carrying_angle_max_deg - o.carrying_angle_min_deg) * w.uniform()) *
                            kDeg;
    yaw_ = quat_axis_angle(V3::UnitZ(), facing);
    // The forearm's line in extension: -z turned laterally (+x) by the carrying angle about the
    // forward axis; the pronation axis along it, the flexion axis tilted by half of it.
    const Q4 carry = quat_axis_angle(V3::UnitY(), -carrying);
    axes_body_.flexion_ua =
        k::quat_rotate<double>(quat_axis_angle(V3::UnitY(), -carrying / 2.0), V3::UnitX());
    axes_body_.pronation_fa = k::quat_rotate<double>(carry, V3::UnitZ());
    Q4 mount_body[2];
    V3 offset_body[2] = {p.arm.upper_arm.offset_m, p.arm.forearm.offset_m};
    for (int i = 0; i < 2; ++i) {
      const double turn = o.mount_turn_random ? 2.0 * M_PI * w.uniform() : 0.0;
      V3 axis = V3(w.normal(), w.normal(), w.normal());
      if (axis.norm() < 1e-9) axis = V3::UnitX();
      const Q4 tilt = quat_axis_angle(axis.normalized(), o.mount_tilt_deg * kDeg);
      const Q4 line = i == 0 ? Q4(1, 0, 0, 0) : carry;  // the segment's line
      const Q4 turn_q = quat_axis_angle(V3::UnitZ(), turn);
      mount_body[i] = k::quat_mul<double>(k::quat_mul<double>(line, turn_q), tilt);
      offset_body[i] = k::quat_rotate<double>(k::quat_mul<double>(line, turn_q), offset_body[i]);
    }
    for (int i = 0; i < 2; ++i) {
      // q_nav_unit = yaw q_seg_body mount_body = (yaw q_seg_body yaw^*) (yaw mount_body).
      mount_[i] = k::quat_mul<double>(k::quat_mul<double>(yaw_, mount_body[i]), mount_[i]);
      offset_seg_[i] = k::quat_rotate<double>(yaw_, offset_body[i]);
    }
    facing_rad_ = facing;
    carrying_rad_ = carrying;
  }

  /// The arm as the recording's arm.json gives it: the unit offsets in the segment frames.
  kernels::ArmParams<double> arm_nominal() const {
    kernels::ArmParams<double> a = p_.arm;
    a.upper_arm.offset_m = offset_seg_[0];
    a.forearm.offset_m = offset_seg_[1];
    return a;
  }

  /// What the simulator knows and a filter is not given (arm.json "truth").
  Json truth() const {
    auto vec = [](const Eigen::VectorXd& v) {
      Json a = Json::array();
      for (Eigen::Index i = 0; i < v.size(); ++i) a.push(Json::number(v(i)));
      return a;
    };
    Json t = Json::object();
    t.set("mount_ua_q_seg_unit", vec(mount_[0]));
    t.set("mount_fa_q_seg_unit", vec(mount_[1]));
    // The axes in the unit frames: C(q_m)^T (segment-frame axis).
    const V3 j1 = k::quat_rotate<double>(k::quat_conj<double>(mount_[0]),
                                         k::quat_rotate<double>(yaw_, axes_body_.flexion_ua));
    const V3 j2 = k::quat_rotate<double>(k::quat_conj<double>(mount_[1]),
                                         k::quat_rotate<double>(yaw_, axes_body_.pronation_fa));
    t.set("elbow_axis_ua", vec(j1));
    t.set("pronation_axis_fa", vec(j2));
    t.set("facing_deg", Json::number(facing_rad_ / kDeg));
    t.set("carrying_angle_deg", Json::number(carrying_rad_ / kDeg));
    return t;
  }

  double envelope(double t) const {
    if (t <= m_.still_s) return 0.0;
    const double x = std::min(1.0, (t - m_.still_s) / std::max(m_.ramp_s, 1e-9));
    return x * x * x * (10.0 - 15.0 * x + 6.0 * x * x);
  }

  Truth at(double t) const {
    Truth s;
    const auto& arm = p_.arm;
    const double sw = p_.options.shoulder_sway_m;
    s.shoulder = arm.shoulder_nav_m + sw * V3(std::sin(2 * M_PI * 0.23 * t),
                                              0.8 * std::sin(2 * M_PI * 0.17 * t + 1.0),
                                              0.3 * std::sin(2 * M_PI * 0.31 * t + 2.0));
    Q4 q_seg[2];
    joint_orientations(motion_angles(m_, t), q_seg[0], q_seg[1], axes_body_);
    for (Q4& q : q_seg)
      q = k::quat_mul<double>(k::quat_mul<double>(yaw_, q), k::quat_conj<double>(yaw_));
    if (p_.options.shoulder_girdle_m_per_rad > 0) {
      const V3 humerus = k::quat_rotate<double>(q_seg[0], V3(0, 0, -1));
      const double elevation = std::acos(std::clamp(-humerus.z(), -1.0, 1.0));
      s.shoulder += p_.options.shoulder_girdle_m_per_rad * elevation *
                    k::quat_rotate<double>(yaw_, V3(0, 0.3, 1.0).normalized());
    }
    s.elbow = s.shoulder + k::quat_rotate<double>(q_seg[0], V3(0, 0, -arm.upper_arm_length_m));
    const double e = envelope(t);
    for (int i = 0; i < 2; ++i) {
      const auto& mount = i == 0 ? arm.upper_arm : arm.forearm;
      const double w = 2 * M_PI * p_.options.soft_tissue_hz * t;
      const double* ph = &tissue_phase_[4 * i];
      const V3 d =
          e * p_.options.soft_tissue_m *
          V3(std::sin(w + ph[0]), std::sin(1.3 * w + ph[1]), 0.3 * std::sin(0.7 * w + ph[2]));
      const Q4 wob =
          quat_axis_angle(V3::UnitZ(), e * p_.options.soft_tissue_deg * kDeg * std::sin(w + ph[3]));
      const V3 joint = i == 0 ? s.shoulder : s.elbow;
      s.p_unit[i] = joint + k::quat_rotate<double>(q_seg[i], V3(offset_seg_[i] + d));
      s.q_unit[i] = k::quat_mul<double>(k::quat_mul<double>(q_seg[i], mount_[i]), wob);
      s.p_tag[i] = s.p_unit[i] + k::quat_rotate<double>(s.q_unit[i], mount.tag_offset_m);
    }
    return s;
  }

  // Body rate of unit i [rad/s] (central difference of the orientation) and specific force [m/s^2].
  void kinematics(double t, int i, V3& gyr, V3& acc, Q4& q) const {
    const double hq = 1e-4, hp = 1e-3;
    const Truth a = at(t - hq), b = at(t + hq), c = at(t), pa = at(t - hp), pb = at(t + hp);
    q = c.q_unit[i];
    Q4 qb = b.q_unit[i], qa = a.q_unit[i];
    if (qb.dot(q) < 0) qb = -qb;
    if (qa.dot(q) < 0) qa = -qa;
    const Q4 qdot = (qb - qa) / (2 * hq);
    const Q4 w = k::quat_mul<double>(k::quat_conj<double>(q), qdot) * 2.0;
    gyr = V3(w(1), w(2), w(3));
    const V3 a_nav = (pb.p_unit[i] - 2.0 * c.p_unit[i] + pa.p_unit[i]) / (hp * hp);
    acc = k::quat_to_rotmat<double>(q).transpose() * (a_nav + V3(0, 0, p_.gravity_m_s2));
  }

  const MotionParams& motion() const { return m_; }

 private:
  SimProfile p_;
  MotionParams m_;
  Q4 mount_[2];  ///< q_seg_unit: the units' orientations in their segments' frames
  double tissue_phase_[8] = {};
  Q4 yaw_ = Q4(1, 0, 0, 0);  ///< the subject's facing (body -> navigation)
  ElbowAxes axes_body_;      ///< the elbow's axes, body frame
  V3 offset_seg_[2];         ///< unit offsets, segment frames
  double facing_rad_ = 0, carrying_rad_ = 0;
};

double fmt_round(double v, double res) {
  return res > 0 ? std::round(v / res) * res : v;
}

}  // namespace

SimProfile paper_profile() {
  SimProfile p;
  p.name = "paper";
  // MPU9250 gyro (datasheet PS-MPU-9250A-01 rev 1.1): noise 0.01 dps/sqrt(Hz); DLPF 41 Hz (choice);
  // ZRO tolerance +-5 dps -> sigma 5/3 dps; sensitivity tolerance +-3 % -> sigma 1 %; cross-axis
  // +-2 %
  // -> sigma 0.67 %; +-500 dps range (choice) = 65.5 LSB/dps. Bias instability: not in the
  // datasheet, 0.005 dps (18 deg/h) with tau 100 s (choice, typical Allan minimum reported for the
  // part).
  p.gyro.noise_density = 0.01 * kDeg;
  p.gyro.bandwidth_hz = 41.0;
  p.gyro.bias_sigma = 5.0 / 3.0 * kDeg;
  p.gyro.bias_instability = 0.005 * kDeg;
  p.gyro.bias_tau_s = 100.0;
  p.gyro.scale_sigma = 0.01;
  p.gyro.cross_axis_sigma = 0.02 / 3.0;
  p.gyro.lsb = kDeg / 65.5;
  p.gyro.full_scale = 500.0 * kDeg;
  // MPU9250 accelerometer: noise 300 ug/sqrt(Hz), DLPF 44.8 Hz (choice); zero-g offset +-60 mg (x,
  // y)
  // -> sigma 20 mg; sensitivity +-3 % -> 1 %; cross-axis +-2 % -> 0.67 %; +-4 g range (choice) =
  // 8192 LSB/g.
  p.accel.noise_density = 300e-6 * kG;
  p.accel.bandwidth_hz = 44.8;
  p.accel.bias_sigma = 0.020 * kG;
  p.accel.bias_instability = 0.0;
  p.accel.scale_sigma = 0.01;
  p.accel.cross_axis_sigma = 0.02 / 3.0;
  p.accel.lsb = kG / 8192.0;
  p.accel.full_scale = 4.0 * kG;
  // AK8963: 0.15 uT/LSB (16 bit), +-4912 uT. Noise: per-sample sigma 0.3 uT (choice; the datasheet
  // gives no density: noise_density is the per-sample sigma with bandwidth 1). Residual hard iron 1
  // uT and soft iron 1 % after a calibration (choice: the paper does not say); no disturbance.
  p.mag.triad.noise_density = 0.3;
  p.mag.triad.bandwidth_hz = 1.0;
  p.mag.triad.lsb = 0.15;
  p.mag.triad.full_scale = 4912.0;
  p.mag.hard_iron_sigma_uT = 1.0;
  p.mag.soft_iron_sigma = 0.01;
  // Anchors: 4 in a "cube distribution" around the subject: alternate corners of a 3 x 3 x 2 m box
  // (a tetrahedron, no three coplanar with the subject), origin at a floor corner (choice).
  p.anchors_m[0] = V3(0.0, 0.0, 0.5);
  p.anchors_m[1] = V3(3.0, 3.0, 0.5);
  p.anchors_m[2] = V3(3.0, 0.0, 2.5);
  p.anchors_m[3] = V3(0.0, 3.0, 2.5);
  return p;
}

bool profile_by_name(const std::string& name, SimProfile& out) {
  out = paper_profile();
  if (name == "paper") return true;
  if (name == "paper-real") {
    out.name = name;
    out.options.mounting_error_sigma_deg = 3.0;
    out.options.soft_tissue_m = 0.005;
    out.options.soft_tissue_deg = 1.0;
    out.options.shoulder_sway_m = 0.02;
    out.options.shoulder_girdle_m_per_rad = 0.05;
    return true;
  }
  if (name == "worn" || name == "worn-real") {
    if (name == "worn-real") profile_by_name("paper-real", out);
    out.name = name;
    out.options.mount_turn_random = true;
    out.options.mount_tilt_deg = 5.0;
    out.options.facing_random = true;
    out.options.carrying_angle_min_deg = 10.0;
    out.options.carrying_angle_max_deg = 15.0;
    out.options.pronation_deg = 30.0;
    return true;
  }
  if (name == "ideal") {
    out.name = name;
    out.gyro = TriadErrors{};
    out.accel = TriadErrors{};
    out.mag.triad = TriadErrors{};
    out.mag.hard_iron_sigma_uT = out.mag.soft_iron_sigma = 0.0;
    out.uwb.noise_sigma_m = out.uwb.anchor_bias_sigma_m = 0.0;
    out.uwb.nlos_probability = out.uwb.drop_probability = 0.0;
    out.uwb.resolution_m = 0.0;
    return true;
  }
  return false;
}

Recording simulate(const SimProfile& p, int motion, std::uint64_t seed) {
  const World world(p, motion, seed);
  Recording rec;
  for (int i = 0; i < 4; ++i) rec.anchors.push_back(RecAnchor{i + 1, p.anchors_m[i]});
  rec.arm = world.arm_nominal();

  const double dt = 1.0 / p.imu_rate_hz;
  const auto n =
      static_cast<std::size_t>(std::llround(world.motion().total_s() * p.imu_rate_hz)) + 1;
  Rng rg[2] = {Rng(seed, kStreamGyrUa), Rng(seed, kStreamGyrFa)};
  Rng ra[2] = {Rng(seed, kStreamAccUa), Rng(seed, kStreamAccFa)};
  Rng rm[2] = {Rng(seed, kStreamMagUa), Rng(seed, kStreamMagFa)};
  Triad gyro[2] = {Triad(p.gyro, dt, rg[0]), Triad(p.gyro, dt, rg[1])};
  Triad accel[2] = {Triad(p.accel, dt, ra[0]), Triad(p.accel, dt, ra[1])};
  Triad magt[2] = {Triad(p.mag.triad, dt, rm[0]), Triad(p.mag.triad, dt, rm[1])};
  V3 hard[2];
  Eigen::Matrix3d soft[2];
  for (int i = 0; i < 2; ++i) {
    hard[i] = rm[i].normal3(p.mag.hard_iron_sigma_uT);
    soft[i] = Eigen::Matrix3d::Identity();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) soft[i](r, c) += p.mag.soft_iron_sigma * rm[i].normal();
  }
  const double inc = p.mag.inclination_deg * kDeg;
  const V3 b_nav = p.mag.field_uT * V3(0.0, std::cos(inc), -std::sin(inc));  // ENU, north = +y

  rec.imu_ua.reserve(n);
  rec.imu_fa.reserve(n);
  rec.reference.reserve(n);
  for (std::size_t j = 0; j < n; ++j) {
    const double t = static_cast<double>(j) * dt;
    RecRefRow ref;
    ref.t_s = t;
    for (int i = 0; i < 2; ++i) {
      V3 gyr, acc;
      Q4 q;
      world.kinematics(t, i, gyr, acc, q);
      const Truth tr = world.at(t);
      V3 b = b_nav;
      if (p.mag.disturbance_uT > 0 &&
          (tr.p_unit[i] - p.mag.disturbance_centre_m).norm() < p.mag.disturbance_radius_m)
        b += p.mag.disturbance_uT * V3(1, 0, 0);
      RecImuRow row;
      row.t_s = t;
      row.gyr_rad_s = gyro[i].measure(gyr);
      row.acc_m_s2 = accel[i].measure(acc);
      row.mag_uT =
          magt[i].measure(V3(soft[i] * (k::quat_to_rotmat<double>(q).transpose() * b) + hard[i]));
      (i == 0 ? rec.imu_ua : rec.imu_fa).push_back(row);
      (i == 0 ? ref.p_ua_m : ref.p_fa_m) = tr.p_unit[i];
      (i == 0 ? ref.q_nav_ua : ref.q_nav_fa) = q;
    }
    rec.reference.push_back(ref);
  }

  // DS-TWR rounds: anchors 1..4 in turn, one round per round_period_s, each tag its own schedule.
  const UwbErrors& u = p.uwb;
  for (int i = 0; i < 2; ++i) {
    Rng r(seed, i == 0 ? kStreamUwbUa : kStreamUwbFa);
    double bias[4];
    for (double& b : bias) b = u.anchor_bias_sigma_m * r.normal();
    auto& out = i == 0 ? rec.uwb_ua : rec.uwb_fa;
    const double t0 = u.round_period_s + (i == 0 ? 0.0 : u.forearm_offset_s);
    for (double tr = t0; tr + 3 * u.anchor_spacing_s <= world.motion().total_s();
         tr += u.round_period_s) {
      for (int a = 0; a < 4; ++a) {
        const double t = tr + a * u.anchor_spacing_s;
        const double noise = u.noise_sigma_m * r.normal();
        const bool nlos = r.uniform() < u.nlos_probability;
        const double excess = u.nlos_min_m + (u.nlos_max_m - u.nlos_min_m) * r.uniform();
        const bool drop = r.uniform() < u.drop_probability;
        if (drop) continue;
        double range = (world.at(t).p_tag[i] - p.anchors_m[a]).norm() + bias[a] + noise +
                       (nlos ? excess : 0.0);
        range = std::max(0.0, fmt_round(range, u.resolution_m));
        out.push_back(RecRangeRow{t, a + 1, range});
      }
    }
  }

  rec.arm_extra = Json::object();
  rec.arm_extra.set("source", Json::string("host-sim simulate"));
  rec.arm_extra.set("profile", Json::string(p.name));
  rec.arm_extra.set("motion", Json::number(motion));
  rec.arm_extra.set("seed", Json::number(static_cast<double>(seed)));
  rec.arm_extra.set("still_s", Json::number(world.motion().still_s));
  rec.arm_extra.set("truth", world.truth());
  if (p.options.write_axes) {
    const Json t = world.truth();
    for (int k = 0; k < 2; ++k) {
      const Json* v = t.find(k == 0 ? "elbow_axis_ua" : "pronation_axis_fa");
      Eigen::Vector3d a;
      for (int i = 0; i < 3; ++i) a(i) = v->items()[static_cast<std::size_t>(i)].as_number();
      (k == 0 ? rec.elbow_axis_ua : rec.pronation_axis_fa) = a.normalized();
    }
    rec.has_axes = true;
  }
  return rec;
}

}  // namespace bracelet::hostsim::sim
