#include "adapter.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "bracelet/app/best_settings.hpp"
#include "bracelet/kernels/quaternion.hpp"
#include "fusion/run_fusion.hpp"
#include "io/imu_recording.hpp"
#include "orient/run_orientation.hpp"
#include "sim/eval_arm.hpp"

namespace bracelet::python_api {

namespace k = kernels;

namespace {

[[noreturn]] void bad(const std::string& what) {
  throw std::invalid_argument(what);
}

void check_rows(const Rows& a, const char* name, Eigen::Index cols) {
  if (a.cols() != cols)
    bad(std::string(name) + ": expected " + std::to_string(cols) + " columns, got " +
        std::to_string(a.cols()));
}

void check_same_rows(const Rows& a, const Rows& b, const Rows& c) {
  check_rows(a, "gyr_rad_s", 3);
  check_rows(b, "acc_m_s2", 3);
  check_rows(c, "mag_uT", 3);
  if (a.rows() != b.rows() || a.rows() != c.rows())
    bad("gyr_rad_s, acc_m_s2 and mag_uT must have the same number of rows (" +
        std::to_string(a.rows()) + ", " + std::to_string(b.rows()) + ", " +
        std::to_string(c.rows()) + ")");
}

Vec3 row3(const Rows& a, Eigen::Index i) {
  return Vec3(a(i, 0), a(i, 1), a(i, 2));
}

template <typename Filter>
OrientBatch run_batch(Filter& f, const Rows& g, const Rows& a, const Rows& m) {
  check_same_rows(g, a, m);
  OrientBatch out;
  out.q_nav_body.resize(g.rows(), 4);
  out.flags.reserve(static_cast<std::size_t>(g.rows()));
  for (Eigen::Index i = 0; i < g.rows(); ++i) {
    out.flags.push_back(f.update(row3(g, i), row3(a, i), row3(m, i)));
    out.q_nav_body.row(i) = f.q_nav_body().transpose();
  }
  return out;
}

// "name=value,..." with every value exact (%.17g), for the host-sim parsers that take text.
std::string settings_text(const Settings& s) {
  std::string out;
  for (const auto& [name, value] : s) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.17g", value);
    out += (out.empty() ? "" : ",") + name + "=" + buf;
  }
  return out;
}

k::OrientEskfParams<double> eskf_params(double dt, bool use_mag, const Settings& s) {
  k::OrientEskfParams<double> p;
  std::string error;
  if (!hostsim::apply_best_params(settings_text(s), p, error)) bad(error);
  p.sample_period_s = dt;
  p.use_magnetometer = use_mag;
  return p;
}

void check_period(double dt) {
  if (!(dt > 0) || !std::isfinite(dt)) bad("sample_period_s must be a positive number");
}

RangeDiag range_diag(const k::ScalarUpdateDiag<double>& d) {
  RangeDiag r;
  r.innovation_m = d.innovation;
  r.innovation_var_m2 = d.innovation_var;
  r.test_ratio = d.test_ratio;
  r.weight = d.weight;
  r.rejected = d.rejected;
  switch (d.status) {
    case k::UpdateStatus::kApplied:
      r.status = "applied";
      break;
    case k::UpdateStatus::kRejectedGate:
      r.status = "rejected_gate";
      break;
    case k::UpdateStatus::kInvalidModel:
      r.status = "invalid_model";
      break;
    case k::UpdateStatus::kNumericalFault:
      r.status = "numerical_fault";
      break;
    case k::UpdateStatus::kNotInitialised:
      r.status = "not_initialised";
      break;
  }
  return r;
}

std::vector<k::UwbAnchor<double>> anchors_of(const Rows& a, int min_n, int max_n) {
  check_rows(a, "anchors_nav_m", 3);
  if (a.rows() < min_n || a.rows() > max_n)
    bad("anchors_nav_m: " + std::to_string(a.rows()) + " anchors, this filter takes " +
        std::to_string(min_n) + " to " + std::to_string(max_n));
  std::vector<k::UwbAnchor<double>> out(static_cast<std::size_t>(a.rows()));
  for (Eigen::Index i = 0; i < a.rows(); ++i) {
    out[static_cast<std::size_t>(i)].p_nav_m = row3(a, i);
    if (!out[static_cast<std::size_t>(i)].p_nav_m.allFinite())
      bad("anchors_nav_m[" + std::to_string(i) + "]: not finite");
  }
  return out;
}

k::Segment segment(const std::string& s) {
  if (s == "upper_arm") return k::Segment::kUpperArm;
  if (s == "forearm") return k::Segment::kForearm;
  bad("segment '" + s + "': not upper_arm or forearm");
}

Rows rows_of(const std::vector<Vec3>& v) {
  Rows r(static_cast<Eigen::Index>(v.size()), 3);
  for (std::size_t i = 0; i < v.size(); ++i) r.row(static_cast<Eigen::Index>(i)) = v[i].transpose();
  return r;
}

Rows rows_of(const std::vector<Quat>& v) {
  Rows r(static_cast<Eigen::Index>(v.size()), 4);
  for (std::size_t i = 0; i < v.size(); ++i) r.row(static_cast<Eigen::Index>(i)) = v[i].transpose();
  return r;
}

std::vector<double> vec_of(const Vec3& v) {
  return {v(0), v(1), v(2)};
}

}  // namespace

// ---- Orientation

Madgwick::Madgwick(double sample_period_s, double beta_rad_s, const std::string& integration,
                   bool use_magnetometer) {
  check_period(sample_period_s);
  if (!(beta_rad_s >= 0) || !std::isfinite(beta_rad_s)) bad("beta_rad_s must be >= 0");
  k::MadgwickParams<double> p;
  p.sample_period_s = sample_period_s;
  p.beta_rad_s = beta_rad_s;
  p.use_magnetometer = use_magnetometer;
  if (integration == "euler") {
    p.integration = k::Integration::kEuler;
  } else if (integration == "rk4") {
    p.integration = k::Integration::kRk4;
  } else {
    bad("integration '" + integration + "': not euler or rk4");
  }
  f_.set_params(p);
}

void Madgwick::reset(const Quat& q) {
  f_.reset(q);
}

std::uint16_t Madgwick::update(const Vec3& g, const Vec3& a, const Vec3& m) {
  return f_.update(g, a, m);
}

OrientBatch Madgwick::update_batch(const Rows& g, const Rows& a, const Rows& m) {
  return run_batch(*this, g, a, m);
}

OrientEskf::OrientEskf(double sample_period_s, bool use_magnetometer, const Settings& settings) {
  check_period(sample_period_s);
  f_.set_params(eskf_params(sample_period_s, use_magnetometer, settings));
}

void OrientEskf::reset(const Quat& q) {
  f_.reset(q);
}

std::uint16_t OrientEskf::update(const Vec3& g, const Vec3& a, const Vec3& m) {
  const std::uint16_t flags = f_.update(g, a, m);
  rest_ = (flags & k::kEskfRest) != 0;
  return flags;
}

OrientBatch OrientEskf::update_batch(const Rows& g, const Rows& a, const Rows& m) {
  return run_batch(*this, g, a, m);
}

bool quat_from_acc_mag(const Vec3& acc, const Vec3& mag, Quat& q) {
  k::Quat<double> out;
  if (!k::quat_from_acc_mag<double>(acc, mag, out)) return false;
  q = out;
  return true;
}

bool quat_from_acc(const Vec3& acc, Quat& q) {
  k::Quat<double> out;
  if (!k::quat_from_acc<double>(acc, out)) return false;
  q = out;
  return true;
}

OrientRun orient(const Rows& g, const Rows& a, const Rows& m, double rate_hz,
                 const std::string& filter, const std::string& scalar, double beta_rad_s,
                 bool use_magnetometer, const Settings& best) {
  check_same_rows(g, a, m);
  if (!(rate_hz > 0) || !std::isfinite(rate_hz)) bad("rate_hz must be a positive number");
  hostsim::OrientOptions opt;
  if (!hostsim::parse_filter(filter, opt.filter))
    bad("filter '" + filter + "': not madgwick-euler, madgwick-rk4 or best");
  if (!hostsim::parse_scalar(scalar, opt.scalar))
    bad("scalar '" + scalar + "': not double, float or fixed");
  opt.beta_rad_s = beta_rad_s;
  opt.use_magnetometer = use_magnetometer;
  opt.best_params = settings_text(best);
  std::string error;
  if (!hostsim::check_best_params(opt.best_params, error)) bad(error);
  hostsim::ImuRecording rec;
  rec.rate_hz = rate_hz;
  for (Eigen::Index i = 0; i < g.rows(); ++i) {
    rec.t_s.push_back(static_cast<double>(i) / rate_hz);
    rec.gyr_rad_s.push_back(row3(g, i));
    rec.acc_m_s2.push_back(row3(a, i));
    rec.mag_uT.push_back(row3(m, i));
  }
  const hostsim::OrientResult r = hostsim::run_orientation(rec, opt);
  if (!r.initialised)
    bad(std::string("no sample with a usable accelerometer") +
        (use_magnetometer ? " and magnetometer" : ""));
  OrientRun out;
  out.q_nav_body = rows_of(r.q_nav_body);
  out.init_sample = r.init_sample;
  out.skipped_gyr = r.skipped_gyr;
  out.skipped_acc = r.skipped_acc;
  out.skipped_mag = r.skipped_mag;
  return out;
}

ImuRecordingArrays read_imu_recording(const std::string& path) {
  hostsim::ImuRecording rec;
  std::string error;
  if (!hostsim::load_imu_recording(path, rec, error)) throw std::runtime_error(error);
  ImuRecordingArrays out;
  out.name = rec.name;
  out.rate_hz = rec.rate_hz;
  out.t_s = rec.t_s;
  out.gyr_rad_s = rows_of(rec.gyr_rad_s);
  out.acc_m_s2 = rows_of(rec.acc_m_s2);
  out.mag_uT = rows_of(rec.mag_uT);
  out.ref_q_nav_body = rows_of(rec.ref_q_nav_body);
  for (unsigned char mv : rec.movement) out.movement.push_back(mv);
  return out;
}

// ---- UWB

UwbPaperEkf::UwbPaperEkf(const Rows& anchors, const Settings& settings) {
  k::UwbPaperParams<double> p;
  for (const auto& [name, v] : settings) {
    double* f = name == "p0_var_m2"        ? &p.p0_var_m2
                : name == "process_var_m2" ? &p.process_var_m2
                : name == "range_sigma_m"  ? &p.range_sigma_m
                : name == "min_distance_m" ? &p.min_distance_m
                                           : nullptr;
    if (f == nullptr)
      bad("UwbPaperEkf: unknown setting '" + name +
          "' (p0_var_m2, process_var_m2, range_sigma_m, min_distance_m)");
    if (!(v > 0) || !std::isfinite(v)) bad("UwbPaperEkf: " + name + " must be > 0");
    *f = v;
  }
  f_ = k::UwbPaperEkf<double>(p);
  const auto a = anchors_of(anchors, 1, k::kUwbMaxAnchors);
  n_ = static_cast<int>(a.size());
  f_.set_anchors(a.data(), n_);
}

void UwbPaperEkf::reset(const Vec3& p0) {
  f_.reset(p0);
}

int UwbPaperEkf::update_round(const std::vector<double>& ranges, const std::vector<bool>& have) {
  if (ranges.size() != static_cast<std::size_t>(n_) || have.size() != ranges.size())
    bad("update_round: ranges_m and have need one entry per anchor (" + std::to_string(n_) + ")");
  bool h[k::kUwbMaxAnchors] = {};
  for (int i = 0; i < n_; ++i) h[i] = have[static_cast<std::size_t>(i)];
  k::ScalarUpdateDiag<double> d[k::kUwbMaxAnchors];
  const int applied = f_.update_round(ranges.data(), h, d);
  diag_.clear();
  for (int i = 0; i < n_; ++i) diag_.push_back(range_diag(d[i]));
  return applied;
}

UwbRobustEkf::UwbRobustEkf(const Rows& anchors, const std::vector<double>& bias,
                           const Settings& settings) {
  using P = k::UwbRobustParams<double>;
  struct Number {
    const char* name;
    double P::*member;
  };
  static const Number kNumbers[] = {{"range_sigma_m", &P::range_sigma_m},
                                    {"pos_psd_m2_s", &P::pos_psd_m2_s},
                                    {"acc_psd_m2_s3", &P::acc_psd_m2_s3},
                                    {"gate_chi2", &P::gate_chi2},
                                    {"huber_k", &P::huber_k},
                                    {"max_innovation_m", &P::max_innovation_m},
                                    {"min_distance_m", &P::min_distance_m},
                                    {"init_window_s", &P::init_window_s},
                                    {"init_max_rms_m", &P::init_max_rms_m},
                                    {"init_pos_sigma_m", &P::init_pos_sigma_m},
                                    {"init_vel_sigma_m_s", &P::init_vel_sigma_m_s},
                                    {"max_gap_s", &P::max_gap_s},
                                    {"collinear_tol_m", &P::collinear_tol_m},
                                    {"height_prior_sigma_m", &P::height_prior_sigma_m},
                                    {"height_prior_period_s", &P::height_prior_period_s},
                                    {"coplanar_tol_m", &P::coplanar_tol_m},
                                    {"bias_sigma_m", &P::bias_sigma_m},
                                    {"bias_tau_s", &P::bias_tau_s}};
  P p;
  for (const auto& [name, v] : settings) {
    if (!std::isfinite(v)) bad("UwbRobustEkf: " + name + " is not finite");
    const auto whole = [&](int lo, int hi) {
      if (v != std::floor(v) || v < lo || v > hi)
        bad("UwbRobustEkf: " + name + " takes an integer " + std::to_string(lo) + ".." +
            std::to_string(hi));
      return static_cast<int>(v);
    };
    if (name == "motion") {
      p.motion =
          whole(0, 1) == 0 ? k::UwbMotionModel::kRandomWalk : k::UwbMotionModel::kConstantVelocity;
    } else if (name == "bias_states") {
      const int b = whole(0, 2);
      p.bias_states = b == 0   ? k::UwbBiasStates::kNone
                      : b == 1 ? k::UwbBiasStates::kCommon
                               : k::UwbBiasStates::kPerAnchor;
    } else if (name == "reinit_after_rejections") {
      p.reinit_after_rejections = whole(1, 1000000);
    } else if (name == "recheck_after_anchor_rejections") {
      p.recheck_after_anchor_rejections = whole(1, 1000000);
    } else if (name == "height_min_m" || name == "height_max_m") {
      (name == "height_min_m" ? p.multilat.height_min_m : p.multilat.height_max_m) = v;
    } else {
      const Number* n = nullptr;
      for (const Number& c : kNumbers)
        if (name == c.name) n = &c;
      if (n == nullptr) bad("UwbRobustEkf: unknown setting '" + name + "' (python/README.md)");
      if (v < 0) bad("UwbRobustEkf: " + name + " must be >= 0");
      p.*(n->member) = v;
    }
  }
  f_ = k::UwbRobustEkf<double>(p);
  auto a = anchors_of(anchors, 3, k::kUwbMaxAnchors);
  if (!bias.empty() && bias.size() != a.size())
    bad("range_bias_m: one per anchor (" + std::to_string(a.size()) + ") or none");
  for (std::size_t i = 0; i < bias.size(); ++i) a[i].range_bias_m = bias[i];
  n_ = static_cast<int>(a.size());
  f_.set_anchors(a.data(), n_);
}

RangeDiag UwbRobustEkf::step(double dt_s, int anchor, double range_m, double sigma_scale) {
  if (anchor < 0 || anchor >= n_)
    bad("anchor " + std::to_string(anchor) + ": not an index 0.." + std::to_string(n_ - 1));
  return range_diag(f_.step(dt_s, anchor, range_m, sigma_scale));
}

UwbRobustEkf::Batch UwbRobustEkf::update_batch(const std::vector<double>& dt_s,
                                               const std::vector<int>& anchor,
                                               const std::vector<double>& range_m,
                                               const std::vector<double>& sigma_scale) {
  const std::size_t n = dt_s.size();
  if (anchor.size() != n || range_m.size() != n ||
      (!sigma_scale.empty() && sigma_scale.size() != n))
    bad("update_batch: dt_s, anchor, range_m (and sigma_scale) must have the same length");
  Batch out;
  out.p_nav_m.resize(static_cast<Eigen::Index>(n), 3);
  for (std::size_t i = 0; i < n; ++i) {
    out.diag.push_back(
        step(dt_s[i], anchor[i], range_m[i], sigma_scale.empty() ? 1.0 : sigma_scale[i]));
    const Vec3 p = f_.initialised() ? position() : Vec3::Constant(NAN);
    out.p_nav_m.row(static_cast<Eigen::Index>(i)) = p.transpose();
  }
  return out;
}

// ---- Arm

kernels::ArmParams<double> arm_params(const ArmGeometry& g) {
  k::ArmParams<double> a;
  static const char* const kKeys[] = {
      "shoulder_nominal_m",     "upper_arm_length_m", "forearm_length_m",    "upper_arm.offset_m",
      "upper_arm.tag_offset_m", "forearm.offset_m",   "forearm.tag_offset_m"};
  for (const auto& [key, v] : g) {
    if (key == "still_s") continue;  // the recording's, not the geometry's (still_of)
    if (std::find(std::begin(kKeys), std::end(kKeys), key) == std::end(kKeys))
      bad("arm: unknown key '" + key +
          "' (shoulder_nominal_m, upper_arm_length_m, forearm_length_m, upper_arm.offset_m, "
          "upper_arm.tag_offset_m, forearm.offset_m, forearm.tag_offset_m, still_s)");
    const bool scalar = key == "upper_arm_length_m" || key == "forearm_length_m";
    if (v.size() != (scalar ? 1u : 3u))
      bad("arm: '" + key + "' takes " + (scalar ? "one number" : "3 numbers"));
    for (double x : v)
      if (!std::isfinite(x)) bad("arm: '" + key + "' is not finite");
    if (scalar && !(v[0] > 0)) bad("arm: '" + key + "' must be > 0");
    const Vec3 p = scalar ? Vec3::Zero() : Vec3(v[0], v[1], v[2]);
    if (key == "shoulder_nominal_m") {
      a.shoulder_nav_m = p;
    } else if (key == "upper_arm_length_m") {
      a.upper_arm_length_m = v[0];
    } else if (key == "forearm_length_m") {
      a.forearm_length_m = v[0];
    } else if (key == "upper_arm.offset_m") {
      a.upper_arm.offset_m = p;
    } else if (key == "upper_arm.tag_offset_m") {
      a.upper_arm.tag_offset_m = p;
    } else if (key == "forearm.offset_m") {
      a.forearm.offset_m = p;
    } else {
      a.forearm.tag_offset_m = p;
    }
  }
  return a;
}

ArmGeometry arm_geometry(const kernels::ArmParams<double>& a) {
  return {{"shoulder_nominal_m", vec_of(a.shoulder_nav_m)},
          {"upper_arm_length_m", {a.upper_arm_length_m}},
          {"forearm_length_m", {a.forearm_length_m}},
          {"upper_arm.offset_m", vec_of(a.upper_arm.offset_m)},
          {"upper_arm.tag_offset_m", vec_of(a.upper_arm.tag_offset_m)},
          {"forearm.offset_m", vec_of(a.forearm.offset_m)},
          {"forearm.tag_offset_m", vec_of(a.forearm.tag_offset_m)}};
}

std::map<std::string, Vec3> pose_points(const kernels::ArmPose<double>& p) {
  return {{"shoulder", p.shoulder_m}, {"elbow", p.elbow_m},     {"wrist", p.wrist_m},
          {"unit_ua", p.unit_ua_m},   {"unit_fa", p.unit_fa_m}, {"tag_ua", p.tag_ua_m},
          {"tag_fa", p.tag_fa_m}};
}

std::map<std::string, Vec3> arm_forward(const ArmGeometry& g, const Quat& q_ua, const Quat& q_fa) {
  return pose_points(k::arm_forward(arm_params(g), k::Quat<double>(q_ua), k::Quat<double>(q_fa)));
}

kernels::ImuSample<double> imu_sample(const Eigen::Matrix<double, 9, 1>& r) {
  k::ImuSample<double> s;
  s.gyr_rad_s = r.segment<3>(0);
  s.acc_m_s2 = r.segment<3>(3);
  s.mag_uT = r.segment<3>(6);
  return s;
}

namespace {

k::MadgwickParams<double> madgwick_params(double dt, double beta, const std::string& integration) {
  check_period(dt);
  k::MadgwickParams<double> m;
  m.sample_period_s = dt;
  if (beta >= 0) m.beta_rad_s = beta;
  if (integration == "euler") {
    m.integration = k::Integration::kEuler;
  } else if (integration != "rk4") {
    bad("integration '" + integration + "': not euler or rk4");
  }
  return m;
}

k::ArmImuOnlyParams<double> imu_only_params(double dt, double beta, const std::string& integration,
                                            const std::string& orient_filter, const Vec3& b_ua,
                                            const Vec3& b_fa) {
  k::ArmImuOnlyParams<double> p;
  p.madgwick = madgwick_params(dt, beta, integration);
  if (!k::parse_orient_filter(orient_filter.c_str(), p.filter))
    bad("orient_filter '" + orient_filter + "': not madgwick or best");
  p.gyr_bias_ua_rad_s = b_ua;
  p.gyr_bias_fa_rad_s = b_fa;
  return p;
}

k::ImuUwbParams<double> imu_uwb_params(double dt, double beta, const std::string& fixes,
                                       const Vec3& b_ua, const Vec3& b_fa) {
  k::ImuUwbParams<double> p;
  p.madgwick = madgwick_params(dt, beta, "rk4");
  p.gyr_bias_ua_rad_s = b_ua;
  p.gyr_bias_fa_rad_s = b_fa;
  std::string error;
  if (fixes == "paper") {  // as the paper's authors ran it (host-sim's imu_uwb)
    p.fixes = k::ImuUwbFixes::as_run();
  } else if (fixes == "literal") {  // as printed (imu_uwb_literal)
    p.fixes = k::ImuUwbFixes::paper();
  } else if (fixes == "corrected") {
    p.fixes = k::ImuUwbFixes::corrected();
  } else if (!hostsim::sim::parse_fixes(fixes, p.fixes, error)) {
    bad("fixes: " + error);
  }
  return p;
}

k::ArmFusionParams<double> fusion_params(double dt, const Settings& settings) {
  check_period(dt);
  k::ArmFusionParams<double> p;
  for (const auto& [name, v] : settings) {
    switch (app::set_best_param(p, name.c_str(), v)) {
      case app::BestSetStatus::kOk:
        break;
      case app::BestSetStatus::kUnknownName:
        bad("ArmFusion: unknown setting '" + name + "' (known: " + app::kBestSettingNames + ")");
      case app::BestSetStatus::kBadValue: {
        char why[80];
        app::best_param_limits_text(name.c_str(), why, sizeof why);
        bad("ArmFusion: " + name + ": " + why);
      }
    }
  }
  p.sample_period_s = dt;
  return p;
}

}  // namespace

ArmImuOnly::ArmImuOnly(const ArmGeometry& arm, double dt, double beta,
                       const std::string& integration, const std::string& orient_filter,
                       const Vec3& b_ua, const Vec3& b_fa)
    : f_(arm_params(arm), imu_only_params(dt, beta, integration, orient_filter, b_ua, b_fa)) {}

std::uint16_t ArmImuOnly::step(const Eigen::Matrix<double, 9, 1>& ua,
                               const Eigen::Matrix<double, 9, 1>& fa) {
  return f_.step(imu_sample(ua), imu_sample(fa));
}

ImuUwbArm::ImuUwbArm(const ArmGeometry& arm, double dt, double beta, const std::string& fixes,
                     const Vec3& b_ua, const Vec3& b_fa)
    : f_(arm_params(arm), imu_uwb_params(dt, beta, fixes, b_ua, b_fa)) {}

std::uint16_t ImuUwbArm::step(const Eigen::Matrix<double, 9, 1>& ua,
                              const Eigen::Matrix<double, 9, 1>& fa, const Vec3* uwb_ua,
                              const Vec3* uwb_fa) {
  return f_.step(imu_sample(ua), imu_sample(fa), uwb_ua, uwb_fa);
}

ArmFusion::ArmFusion(const ArmGeometry& arm, const Rows& anchors, double dt,
                     const Settings& settings)
    : f_(arm_params(arm), fusion_params(dt, settings)) {
  const auto a = anchors_of(anchors, k::ArmFusionIdx::kAnchors, k::ArmFusionIdx::kAnchors);
  f_.set_anchors(a.data(), k::ArmFusionIdx::kAnchors);
}

void ArmFusion::reset(const Quat& q_ua, const Quat& q_fa, const Vec3& b_ua, const Vec3& b_fa,
                      const Vec3& mag_ref_uT, const Vec3* gyr_ua, const Vec3* gyr_fa) {
  f_.reset(q_ua, q_fa, b_ua, b_fa, mag_ref_uT);
  if ((gyr_ua == nullptr) != (gyr_fa == nullptr))
    bad("reset: give both first gyro samples or neither");
  if (gyr_ua != nullptr) {
    f_.state().gyr_prev_ua_rad_s = *gyr_ua;
    f_.state().gyr_prev_fa_rad_s = *gyr_fa;
    f_.state().has_prev_gyr = true;
  }
}

int ArmFusion::update_accelerometer(const std::string& seg, const Vec3& acc) {
  return f_.update_accelerometer(segment(seg), acc);
}

bool ArmFusion::update_magnetometer(const std::string& seg, const Vec3& mag) {
  return f_.update_magnetometer(segment(seg), mag);
}

RangeDiag ArmFusion::update_range(const std::string& tag, int anchor, double range_m,
                                  double age_s) {
  if (anchor < 0 || anchor >= k::ArmFusionIdx::kAnchors)
    bad("anchor " + std::to_string(anchor) + ": not an index 0..3");
  k::ScalarUpdateDiag<double> d;
  f_.update_range(segment(tag), anchor, range_m, age_s, &d);
  return range_diag(d);
}

std::map<std::string, std::vector<double>> ArmFusion::state() const {
  const k::ArmFusionNominal<double>& x = f_.state().x;
  const auto q = [](const k::Quat<double>& v) {
    return std::vector<double>{v(0), v(1), v(2), v(3)};
  };
  std::vector<double> rb(x.range_bias_m.data(), x.range_bias_m.data() + x.range_bias_m.size());
  return {{"q_nav_ua", q(x.q_nav_ua)},
          {"q_nav_fa", q(x.q_nav_fa)},
          {"gyr_bias_ua_rad_s", vec_of(x.b_ua_rad_s)},
          {"gyr_bias_fa_rad_s", vec_of(x.b_fa_rad_s)},
          {"acc_bias_ua_m_s2", vec_of(x.ba_ua_m_s2)},
          {"acc_bias_fa_m_s2", vec_of(x.ba_fa_m_s2)},
          {"mag_bias_ua_uT", vec_of(x.bm_ua_uT)},
          {"mag_bias_fa_uT", vec_of(x.bm_fa_uT)},
          {"gyr_scale_ua", vec_of(x.k_ua)},
          {"gyr_scale_fa", vec_of(x.k_fa)},
          {"shoulder_nav_m", vec_of(x.shoulder_nav_m)},
          {"range_bias_m", rb},
          {"girdle_m_per_rad", vec_of(x.girdle_m_per_rad)},
          {"mount_ua", q(x.mount_ua)},
          {"mount_fa", q(x.mount_fa)}};
}

std::map<std::string, std::uint32_t> ArmFusion::counters() const {
  const k::ArmFusionCounters& c = f_.state().counters;
  return {{"ranges_applied", c.ranges_applied}, {"ranges_rejected", c.ranges_rejected},
          {"ranges_invalid", c.ranges_invalid}, {"acc_applied", c.acc_applied},
          {"acc_rejected", c.acc_rejected},     {"mag_applied", c.mag_applied},
          {"mag_disturbed", c.mag_disturbed},   {"mag_gated", c.mag_gated},
          {"elbow_applied", c.elbow_applied},   {"numerical_faults", c.numerical_faults},
          {"gyr_skipped", c.gyr_skipped}};
}

// ---- Recordings

RecordingArrays read_recording(const std::string& dir) {
  hostsim::Recording rec;
  std::string error;
  if (!hostsim::read_recording(dir, rec, error)) throw std::runtime_error(error);
  RecordingArrays a;
  a.anchors.resize(static_cast<Eigen::Index>(rec.anchors.size()), 4);
  for (std::size_t i = 0; i < rec.anchors.size(); ++i) {
    const auto r = static_cast<Eigen::Index>(i);
    a.anchors(r, 0) = rec.anchors[i].id;
    a.anchors.block<1, 3>(r, 1) = rec.anchors[i].p_nav_m.transpose();
  }
  a.arm = arm_geometry(rec.arm);
  const hostsim::Json* still = rec.arm_extra.is_object() ? rec.arm_extra.find("still_s") : nullptr;
  if (still != nullptr && still->is_number()) a.arm["still_s"] = {still->as_number()};
  for (auto [rows, out] :
       {std::pair{&rec.imu_ua, &a.imu_upper_arm}, {&rec.imu_fa, &a.imu_forearm}}) {
    out->resize(static_cast<Eigen::Index>(rows->size()), 10);
    for (std::size_t i = 0; i < rows->size(); ++i) {
      const auto r = static_cast<Eigen::Index>(i);
      const hostsim::RecImuRow& s = (*rows)[i];
      (*out)(r, 0) = s.t_s;
      out->block<1, 3>(r, 1) = s.gyr_rad_s.transpose();
      out->block<1, 3>(r, 4) = s.acc_m_s2.transpose();
      out->block<1, 3>(r, 7) = s.mag_uT.transpose();
    }
  }
  for (auto [rows, out] :
       {std::pair{&rec.uwb_ua, &a.uwb_upper_arm}, {&rec.uwb_fa, &a.uwb_forearm}}) {
    out->resize(static_cast<Eigen::Index>(rows->size()), 3);
    for (std::size_t i = 0; i < rows->size(); ++i) {
      const auto r = static_cast<Eigen::Index>(i);
      (*out)(r, 0) = (*rows)[i].t_s;
      (*out)(r, 1) = (*rows)[i].anchor;
      (*out)(r, 2) = (*rows)[i].range_m;
    }
  }
  a.reference.resize(static_cast<Eigen::Index>(rec.reference.size()), 15);
  for (std::size_t i = 0; i < rec.reference.size(); ++i) {
    const auto r = static_cast<Eigen::Index>(i);
    const hostsim::RecRefRow& s = rec.reference[i];
    a.reference(r, 0) = s.t_s;
    a.reference.block<1, 3>(r, 1) = s.p_ua_m.transpose();
    a.reference.block<1, 4>(r, 4) = s.q_nav_ua.transpose();
    a.reference.block<1, 3>(r, 8) = s.p_fa_m.transpose();
    a.reference.block<1, 4>(r, 11) = s.q_nav_fa.transpose();
  }
  return a;
}

hostsim::Recording to_recording(const RecordingArrays& a) {
  hostsim::Recording rec;
  check_rows(a.anchors, "anchors", 4);
  check_rows(a.imu_upper_arm, "imu_upper_arm", 10);
  check_rows(a.imu_forearm, "imu_forearm", 10);
  check_rows(a.uwb_upper_arm, "uwb_upper_arm", 3);
  check_rows(a.uwb_forearm, "uwb_forearm", 3);
  if (a.reference.rows() > 0) check_rows(a.reference, "reference", 15);
  const auto finite_rows = [](const Rows& m, const char* name) {
    for (Eigen::Index i = 0; i < m.rows(); ++i)
      if (!m.row(i).allFinite()) bad(std::string(name) + "[" + std::to_string(i) + "]: not finite");
  };
  finite_rows(a.anchors, "anchors");
  for (Eigen::Index i = 0; i < a.anchors.rows(); ++i) {
    hostsim::RecAnchor an;
    an.id = static_cast<int>(std::lround(a.anchors(i, 0)));
    if (an.id < 1 || an.id != a.anchors(i, 0))
      bad("anchors[" + std::to_string(i) + "]: id is not a positive integer");
    for (const hostsim::RecAnchor& b : rec.anchors)
      if (b.id == an.id) bad("anchors[" + std::to_string(i) + "]: id appears twice");
    an.p_nav_m = a.anchors.block<1, 3>(i, 1).transpose();
    rec.anchors.push_back(an);
  }
  rec.arm = arm_params(a.arm);
  const auto still = a.arm.find("still_s");
  if (still != a.arm.end()) {
    if (still->second.size() != 1 || !(still->second[0] >= 0 && still->second[0] < 3600))
      bad("arm: 'still_s' takes one number of seconds in [0, 3600)");
    rec.arm_extra = hostsim::Json::object();
    rec.arm_extra.set("still_s", hostsim::Json::number(still->second[0]));
  }
  for (auto [m, out, name] : {std::tuple{&a.imu_upper_arm, &rec.imu_ua, "imu_upper_arm"},
                              {&a.imu_forearm, &rec.imu_fa, "imu_forearm"}}) {
    finite_rows(*m, name);
    for (Eigen::Index i = 0; i < m->rows(); ++i) {
      hostsim::RecImuRow s;
      s.t_s = (*m)(i, 0);
      if (i > 0 && !(s.t_s > (*m)(i - 1, 0)))
        bad(std::string(name) + "[" + std::to_string(i) + "]: t_s does not increase");
      s.gyr_rad_s = m->block<1, 3>(i, 1).transpose();
      s.acc_m_s2 = m->block<1, 3>(i, 4).transpose();
      s.mag_uT = m->block<1, 3>(i, 7).transpose();
      out->push_back(s);
    }
  }
  for (auto [m, out, name] : {std::tuple{&a.uwb_upper_arm, &rec.uwb_ua, "uwb_upper_arm"},
                              {&a.uwb_forearm, &rec.uwb_fa, "uwb_forearm"}}) {
    finite_rows(*m, name);
    for (Eigen::Index i = 0; i < m->rows(); ++i) {
      hostsim::RecRangeRow r;
      r.t_s = (*m)(i, 0);
      if (i > 0 && r.t_s < (*m)(i - 1, 0))
        bad(std::string(name) + "[" + std::to_string(i) + "]: t_s goes back");
      r.anchor = static_cast<int>(std::lround((*m)(i, 1)));
      bool known = false;
      for (const hostsim::RecAnchor& an : rec.anchors) known = known || an.id == r.anchor;
      if (!known || r.anchor != (*m)(i, 1))
        bad(std::string(name) + "[" + std::to_string(i) + "]: anchor is not an id of anchors");
      r.range_m = (*m)(i, 2);
      out->push_back(r);
    }
  }
  finite_rows(a.reference, "reference");
  for (Eigen::Index i = 0; i < a.reference.rows(); ++i) {
    hostsim::RecRefRow r;
    r.t_s = a.reference(i, 0);
    r.p_ua_m = a.reference.block<1, 3>(i, 1).transpose();
    r.q_nav_ua = a.reference.block<1, 4>(i, 4).transpose();
    r.p_fa_m = a.reference.block<1, 3>(i, 8).transpose();
    r.q_nav_fa = a.reference.block<1, 4>(i, 11).transpose();
    if (std::abs(r.q_nav_ua.norm() - 1) > 1e-3 || std::abs(r.q_nav_fa.norm() - 1) > 1e-3)
      bad("reference[" + std::to_string(i) + "]: a quaternion norm is not 1");
    rec.reference.push_back(r);
  }
  return rec;
}

ArmRun run_arm(const RecordingArrays& arrays, const std::string& method, bool init_from_reference,
               double still_s, double beta_rad_s, const Settings& best, bool mount_calibration) {
  const hostsim::Recording rec = to_recording(arrays);
  if (!(still_s >= 0) || !std::isfinite(still_s)) bad("still_s must be >= 0");
  hostsim::sim::ArmEstimate est;
  std::string error;
  if (method == "best") {
    if (beta_rad_s >= 0) bad("beta_rad_s: best has no Madgwick gain");
    hostsim::fusion::FusionRunOptions opt;
    opt.init_from_reference = init_from_reference;
    opt.still_s = still_s;
    opt.mount = mount_calibration ? hostsim::sim::MountSource::kCalibrate
                                  : hostsim::sim::MountSource::kNone;
    opt.params = fusion_params(0.01, best);  // run_fusion sets the period from the recording
    hostsim::fusion::FusionRunResult r;
    if (!hostsim::fusion::run_fusion(rec, opt, r, error)) bad(error);
    est = r.filtered;
  } else {
    hostsim::sim::EvalOptions opt;
    if (!hostsim::sim::parse_arm_method(method, opt.method))
      bad("method '" + method +
          "': not imu_euler, imu_rk4, uwb, imu_uwb, imu_uwb_literal, imu_uwb_corrected or best");
    if (!best.empty()) bad("settings: only best takes them");
    opt.init_from_reference = init_from_reference;
    opt.still_s = still_s;
    opt.mount = mount_calibration ? hostsim::sim::MountSource::kCalibrate
                                  : hostsim::sim::MountSource::kNone;
    opt.beta_rad_s = beta_rad_s;
    if (!hostsim::sim::run_arm_method(rec, opt, est, error)) bad(error);
  }
  ArmRun out;
  out.t_s = est.t_s;
  out.p_ua_m = rows_of(est.p_ua_m);
  out.p_fa_m = rows_of(est.p_fa_m);
  out.q_nav_ua = rows_of(est.q_nav_ua);
  out.q_nav_fa = rows_of(est.q_nav_fa);
  return out;
}

}  // namespace bracelet::python_api
