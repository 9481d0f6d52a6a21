// The installed kernels from a separate project: the paper's Madgwick filter (RK4) on a unit
// lying still and tilted 30 deg about x, started level. Prints the estimated tilt after 20 s at
// 100 Hz; exit 1 unless it converged to within 0.5 deg of the true tilt.
#include <cmath>
#include <cstdio>

#include "bracelet/kernels/madgwick.hpp"
#include "bracelet/kernels/quaternion.hpp"

int main() {
  namespace k = bracelet::kernels;
  const double tilt_rad = 30.0 * M_PI / 180.0;
  // Gravity's reaction (specific force) and a field with north +y, 55 deg down, in the body frame
  // of a unit rolled by tilt_rad about x.
  const double c = std::cos(tilt_rad), s = std::sin(tilt_rad);
  const k::Vec3<double> f_nav(0, 0, 9.81), m_nav(0, 28.7, -41.0);
  auto to_body = [&](const k::Vec3<double>& v) {
    return k::Vec3<double>(v(0), c * v(1) + s * v(2), -s * v(1) + c * v(2));
  };
  k::Madgwick<double> filter;
  filter.reset(k::quat_identity<double>());
  for (int i = 0; i < 2000; ++i)
    filter.update(k::Vec3<double>::Zero(), to_body(f_nav), to_body(m_nav));
  const k::Quat<double>& q = filter.state().q_nav_body;
  const double est_rad = 2.0 * std::atan2(q(1), q(0));
  const double err_deg = std::abs(est_rad - tilt_rad) * 180.0 / M_PI;
  std::printf("tilt about x: %.3f deg (true 30), error %.3f deg\n", est_rad * 180.0 / M_PI,
              err_deg);
  return err_deg < 0.5 ? 0 : 1;
}
