#include "orient/broad_error.hpp"

#include <algorithm>
#include <cmath>

#include "bracelet/kernels/quaternion.hpp"

namespace bracelet::hostsim {

void orientation_error_rad(const Eigen::Vector4d& q_est, const Eigen::Vector4d& q_ref,
                           double& total, double& heading, double& inclination) {
  using kernels::quat_conj;
  using kernels::quat_mul;
  const Eigen::Vector4d e =
      quat_mul<double>(q_est.normalized(), quat_conj<double>(q_ref.normalized()));
  const double w = std::abs(e(0)), z = std::abs(e(3));
  total = 2.0 * std::acos(std::min(1.0, w));
  heading = 2.0 * std::atan2(z, w);
  inclination = 2.0 * std::acos(std::min(1.0, std::sqrt(w * w + z * z)));
}

OrientationError broad_rmse(const std::vector<Eigen::Vector4d>& q_est, const ImuRecording& rec) {
  OrientationError r;
  double st = 0, sh = 0, si = 0;
  const std::size_t n = std::min(q_est.size(), rec.ref_q_nav_body.size());
  for (std::size_t i = 0; i < n; ++i) {
    if (!rec.movement.empty() && !rec.movement[i]) continue;
    const Eigen::Vector4d& ref = rec.ref_q_nav_body[i];
    if (!ref.allFinite() || !q_est[i].allFinite()) continue;
    double t, h, inc;
    orientation_error_rad(q_est[i], ref, t, h, inc);
    st += t * t;
    sh += h * h;
    si += inc * inc;
    ++r.samples;
  }
  if (r.samples) {
    const double k = 180.0 / M_PI, m = static_cast<double>(r.samples);
    r.total_deg = k * std::sqrt(st / m);
    r.heading_deg = k * std::sqrt(sh / m);
    r.inclination_deg = k * std::sqrt(si / m);
  }
  return r;
}

}  // namespace bracelet::hostsim
