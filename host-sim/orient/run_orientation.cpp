#include "orient/run_orientation.hpp"

#include "bracelet/kernels/fixed.hpp"
#include "bracelet/kernels/madgwick.hpp"
#include "bracelet/kernels/quaternion.hpp"

namespace bracelet::hostsim {

bool parse_filter(const std::string& s, FilterKind& out) {
  if (s == "madgwick-euler") {
    out = FilterKind::kMadgwickEuler;
  } else if (s == "madgwick-rk4") {
    out = FilterKind::kMadgwickRk4;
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

template <typename T>
OrientResult run_madgwick(const ImuRecording& rec, const OrientOptions& opt) {
  using namespace kernels;
  OrientResult res;
  const std::size_t n = rec.size();
  res.q_nav_body.resize(n, Eigen::Vector4d(1, 0, 0, 0));

  MadgwickParams<T> p;
  p.integration =
      opt.filter == FilterKind::kMadgwickEuler ? Integration::kEuler : Integration::kRk4;
  p.sample_period_s = T(1.0 / rec.rate_hz);
  if (opt.beta_rad_s >= 0.0) p.beta_rad_s = T(opt.beta_rad_s);
  p.use_magnetometer = opt.use_magnetometer;
  Madgwick<T> filter(p);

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
    const std::uint8_t f = [&] {
      if constexpr (fx::is_fixed_v<T>) {
        if (!rec.gyr_rad_s[i].allFinite()) {
          // Propagation skipped, corrections still applied (as the float kernel does for NaN).
          return static_cast<std::uint8_t>(
              filter.update(Vec3<T>(T(0), T(0), T(0)), conv(rec.acc_m_s2[i]), conv(rec.mag_uT[i])) |
              kMadgwickGyrSkipped);
        }
      }
      return filter.update(conv(rec.gyr_rad_s[i]), conv(rec.acc_m_s2[i]), conv(rec.mag_uT[i]));
    }();
    if (f & kMadgwickGyrSkipped) ++res.skipped_gyr;
    if (f & kMadgwickAccSkipped) ++res.skipped_acc;
    if (f & kMadgwickMagSkipped) ++res.skipped_mag;
    res.q_nav_body[i] = to_d(filter.state().q_nav_body);
  }
  return res;
}

}  // namespace

OrientResult run_orientation(const ImuRecording& rec, const OrientOptions& opt) {
  switch (opt.scalar) {
    case ScalarKind::kDouble:
      return run_madgwick<double>(rec, opt);
    case ScalarKind::kFloat:
      return run_madgwick<float>(rec, opt);
    case ScalarKind::kFixed:
      return run_madgwick<fx::fixed_t>(rec, opt);
  }
  return {};
}

}  // namespace bracelet::hostsim
