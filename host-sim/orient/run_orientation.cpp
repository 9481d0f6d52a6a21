#include "orient/run_orientation.hpp"

#include <cstdlib>
#include <sstream>

#include "bracelet/kernels/fixed.hpp"
#include "bracelet/kernels/madgwick.hpp"
#include "bracelet/kernels/orient_eskf.hpp"
#include "bracelet/kernels/quaternion.hpp"

namespace bracelet::hostsim {

bool parse_filter(const std::string& s, FilterKind& out) {
  if (s == "madgwick-euler") {
    out = FilterKind::kMadgwickEuler;
  } else if (s == "madgwick-rk4") {
    out = FilterKind::kMadgwickRk4;
  } else if (s == "best") {
    out = FilterKind::kBest;
  } else {
    return false;
  }
  return true;
}

bool parse_scalar(const std::string& s, ScalarKind& out) {
  if (s == "double") {
    out = ScalarKind::kDouble;
  } else if (s == "float") {
    out = ScalarKind::kFloat;
  } else if (s == "fixed") {
    out = ScalarKind::kFixed;
  } else {
    return false;
  }
  return true;
}

const char* to_string(FilterKind f) {
  switch (f) {
    case FilterKind::kMadgwickEuler:
      return "madgwick-euler";
    case FilterKind::kMadgwickRk4:
      return "madgwick-rk4";
    case FilterKind::kBest:
      return "best";
  }
  return "?";
}

const char* to_string(ScalarKind s) {
  switch (s) {
    case ScalarKind::kDouble:
      return "double";
    case ScalarKind::kFloat:
      return "float";
    case ScalarKind::kFixed:
      return "fixed";
  }
  return "?";
}

namespace {

template <typename T>
kernels::Vec3<T> to_t(const Eigen::Vector3d& v) {
  return kernels::Vec3<T>(T(v(0)), T(v(1)), T(v(2)));
}
template <typename T>
Eigen::Vector4d to_d(const kernels::Quat<T>& q) {
  return Eigen::Vector4d(double(q(0)), double(q(1)), double(q(2)), double(q(3)));
}

}  // namespace

// Applies "name=value,..." to OrientEskfParams<double>; false with `error` on a bad item.
bool apply_best_params(const std::string& spec, kernels::OrientEskfParams<double>& p,
                       std::string& error) {
  std::stringstream ss(spec);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item.empty()) continue;
    const std::size_t eq = item.find('=');
    if (eq == std::string::npos) {
      error = "best params: '" + item + "' is not name=value";
      return false;
    }
    const std::string name = item.substr(0, eq), val = item.substr(eq + 1);
    char* end = nullptr;
    const double v = std::strtod(val.c_str(), &end);
    if (end == val.c_str() || *end) {
      error = "best params: value of '" + name + "' is not a number: '" + val + "'";
      return false;
    }
    if (name == "gyr_scale_with_magnetometer") {  // the one switch: 0 or 1
      if (v != 0.0 && v != 1.0) {
        error = "best params: '" + name + "' must be 0 or 1";
        return false;
      }
      p.gyr_scale_with_magnetometer = v == 1.0;
      continue;
    }
    double* f = nullptr;
#define BRACELET_BEST_PARAM(x) \
  if (name == #x) f = &p.x;
    BRACELET_BEST_PARAM(gyr_delay_s)
    BRACELET_BEST_PARAM(gyr_noise_rad_s)
    BRACELET_BEST_PARAM(bias_walk_rad_s2)
    BRACELET_BEST_PARAM(p0_tilt_rad)
    BRACELET_BEST_PARAM(p0_heading_rad)
    BRACELET_BEST_PARAM(p0_bias_rad_s)
    BRACELET_BEST_PARAM(bias_max_rad_s)
    BRACELET_BEST_PARAM(gyr_scale_p0)
    BRACELET_BEST_PARAM(gyr_scale_walk_1_sqrt_s)
    BRACELET_BEST_PARAM(gyr_scale_max)
    BRACELET_BEST_PARAM(gyr_scale_rate_noise_rad_s)
    BRACELET_BEST_PARAM(acc_lp_tau_s)
    BRACELET_BEST_PARAM(acc_noise_rad)
    BRACELET_BEST_PARAM(mag_noise_rad)
    BRACELET_BEST_PARAM(mag_norm_tol)
    BRACELET_BEST_PARAM(mag_dip_tol)
    BRACELET_BEST_PARAM(mag_ref_tau_s)
    BRACELET_BEST_PARAM(mag_cand_tau_s)
    BRACELET_BEST_PARAM(mag_new_field_s)
    BRACELET_BEST_PARAM(mag_clean_min_s)
    BRACELET_BEST_PARAM(mag_gate_sigma)
    BRACELET_BEST_PARAM(rest_lp_tau_s)
    BRACELET_BEST_PARAM(rest_gyr_tol_rad_s)
    BRACELET_BEST_PARAM(rest_acc_tol_m_s2)
    BRACELET_BEST_PARAM(rest_min_s)
    BRACELET_BEST_PARAM(rest_bias_noise_rad_s)
#undef BRACELET_BEST_PARAM
    if (!f) {
      error = "best params: unknown name '" + name + "'";
      return false;
    }
    // Only the gyro delay and the scale estimation may be 0 (off); everything else is a time,
    // noise or tolerance > 0.
    const bool zero_ok = name == "gyr_delay_s" || name == "gyr_scale_p0";
    if (!(v > 0.0) && !(zero_ok && v == 0.0)) {
      error = "best params: '" + name + "' must be > 0" +
              (zero_ok ? std::string(" or 0") : std::string());
      return false;
    }
    *f = v;
  }
  return true;
}

namespace {

template <typename T>
kernels::OrientEskfParams<T> best_params_as(const kernels::OrientEskfParams<double>& d) {
  kernels::OrientEskfParams<T> p;
  p.sample_period_s = T(d.sample_period_s);
  p.use_magnetometer = d.use_magnetometer;
  p.gyr_delay_s = T(d.gyr_delay_s);
  p.gyr_noise_rad_s = T(d.gyr_noise_rad_s);
  p.bias_walk_rad_s2 = T(d.bias_walk_rad_s2);
  p.p0_tilt_rad = T(d.p0_tilt_rad);
  p.p0_heading_rad = T(d.p0_heading_rad);
  p.p0_bias_rad_s = T(d.p0_bias_rad_s);
  p.bias_max_rad_s = T(d.bias_max_rad_s);
  p.gyr_scale_p0 = T(d.gyr_scale_p0);
  p.gyr_scale_walk_1_sqrt_s = T(d.gyr_scale_walk_1_sqrt_s);
  p.gyr_scale_max = T(d.gyr_scale_max);
  p.gyr_scale_rate_noise_rad_s = T(d.gyr_scale_rate_noise_rad_s);
  p.gyr_scale_with_magnetometer = d.gyr_scale_with_magnetometer;
  p.acc_lp_tau_s = T(d.acc_lp_tau_s);
  p.acc_noise_rad = T(d.acc_noise_rad);
  p.mag_noise_rad = T(d.mag_noise_rad);
  p.mag_norm_tol = T(d.mag_norm_tol);
  p.mag_dip_tol = T(d.mag_dip_tol);
  p.mag_ref_tau_s = T(d.mag_ref_tau_s);
  p.mag_cand_tau_s = T(d.mag_cand_tau_s);
  p.mag_new_field_s = T(d.mag_new_field_s);
  p.mag_clean_min_s = T(d.mag_clean_min_s);
  p.mag_gate_sigma = T(d.mag_gate_sigma);
  p.rest_lp_tau_s = T(d.rest_lp_tau_s);
  p.rest_gyr_tol_rad_s = T(d.rest_gyr_tol_rad_s);
  p.rest_acc_tol_m_s2 = T(d.rest_acc_tol_m_s2);
  p.rest_min_s = T(d.rest_min_s);
  p.rest_bias_noise_rad_s = T(d.rest_bias_noise_rad_s);
  return p;
}

// The filter behind one FilterKind, with the flags mapped onto the common skip counters.
template <typename T>
struct MadgwickRunner {
  kernels::Madgwick<T> f;
  static constexpr std::uint16_t kGyrSkipped = kernels::kMadgwickGyrSkipped;
  static constexpr std::uint16_t kAccSkipped = kernels::kMadgwickAccSkipped;
  static constexpr std::uint16_t kMagSkipped = kernels::kMadgwickMagSkipped;
  MadgwickRunner(const ImuRecording& rec, const OrientOptions& opt) {
    kernels::MadgwickParams<T> p;
    p.integration = opt.filter == FilterKind::kMadgwickEuler ? kernels::Integration::kEuler
                                                             : kernels::Integration::kRk4;
    p.sample_period_s = T(1.0 / rec.rate_hz);
    if (opt.beta_rad_s >= 0.0) p.beta_rad_s = T(opt.beta_rad_s);
    p.use_magnetometer = opt.use_magnetometer;
    f.set_params(p);
  }
};

template <typename T>
struct BestRunner {
  kernels::OrientEskf<T> f;
  static constexpr std::uint16_t kGyrSkipped = kernels::kEskfGyrSkipped;
  static constexpr std::uint16_t kAccSkipped = kernels::kEskfAccSkipped;
  static constexpr std::uint16_t kMagSkipped = kernels::kEskfMagSkipped;
  BestRunner(const ImuRecording& rec, const OrientOptions& opt) {
    kernels::OrientEskfParams<double> d;
    std::string err;
    apply_best_params(opt.best_params, d, err);  // checked by the caller (check_best_params)
    d.sample_period_s = 1.0 / rec.rate_hz;
    d.use_magnetometer = opt.use_magnetometer;
    f.set_params(best_params_as<T>(d));
  }
};

template <typename T, typename Runner>
OrientResult run_filter(const ImuRecording& rec, const OrientOptions& opt) {
  using namespace kernels;
  OrientResult res;
  const std::size_t n = rec.size();
  res.q_nav_body.resize(n, Eigen::Vector4d(1, 0, 0, 0));

  Runner runner(rec, opt);
  auto& filter = runner.f;

  // Initial orientation from the first usable accelerometer (+ magnetometer) sample, computed in
  // double so that every scalar starts from the same orientation.
  std::size_t i0 = n;
  Quat<double> q0 = quat_identity<double>();
  for (std::size_t i = 0; i < n; ++i) {
    const bool ok = opt.use_magnetometer ? quat_from_acc_mag(rec.acc_m_s2[i], rec.mag_uT[i], q0)
                                         : quat_from_acc(rec.acc_m_s2[i], q0);
    if (ok) {
      i0 = i;
      break;
    }
  }
  if (i0 == n) return res;
  res.initialised = true;
  res.init_sample = i0;
  filter.reset(Quat<T>(T(q0(0)), T(q0(1)), T(q0(2)), T(q0(3))));
  for (std::size_t i = 0; i <= i0; ++i) res.q_nav_body[i] = to_d(filter.state().q_nav_body);

  for (std::size_t i = i0 + 1; i < n; ++i) {
    // Non-finite components become NaN for float/double (the kernel skips them); fixed point has no
    // NaN, so the sample is marked by a zero vector, which the kernel also skips.
    auto conv = [](const Eigen::Vector3d& v) {
      if constexpr (fx::is_fixed_v<T>) {
        return v.allFinite() ? to_t<T>(v) : Vec3<T>(Vec3<T>::Zero());
      } else {
        return to_t<T>(v);
      }
    };
    const std::uint16_t f = [&]() -> std::uint16_t {
      if constexpr (fx::is_fixed_v<T>) {
        if (!rec.gyr_rad_s[i].allFinite()) {
          // Propagation skipped, corrections still applied (as the float kernel does for NaN).
          return static_cast<std::uint16_t>(
              filter.update(Vec3<T>(T(0), T(0), T(0)), conv(rec.acc_m_s2[i]), conv(rec.mag_uT[i])) |
              Runner::kGyrSkipped);
        }
      }
      return filter.update(conv(rec.gyr_rad_s[i]), conv(rec.acc_m_s2[i]), conv(rec.mag_uT[i]));
    }();
    if (f & Runner::kGyrSkipped) ++res.skipped_gyr;
    if (f & Runner::kAccSkipped) ++res.skipped_acc;
    if (f & Runner::kMagSkipped) ++res.skipped_mag;
    res.q_nav_body[i] = to_d(filter.state().q_nav_body);
  }
  return res;
}

template <typename T>
OrientResult run_any(const ImuRecording& rec, const OrientOptions& opt) {
  if (opt.filter == FilterKind::kBest) return run_filter<T, BestRunner<T>>(rec, opt);
  return run_filter<T, MadgwickRunner<T>>(rec, opt);
}

}  // namespace

bool check_best_params(const std::string& s, std::string& error) {
  kernels::OrientEskfParams<double> p;
  return apply_best_params(s, p, error);
}

OrientResult run_orientation(const ImuRecording& rec, const OrientOptions& opt) {
  switch (opt.scalar) {
    case ScalarKind::kDouble:
      return run_any<double>(rec, opt);
    case ScalarKind::kFloat:
      return run_any<float>(rec, opt);
    case ScalarKind::kFixed:
      return run_any<fx::fixed_t>(rec, opt);
  }
  return {};
}

}  // namespace bracelet::hostsim
