// Instantiates every kernel for double, float and fixed point. Built for every target (host,
// aarch64-linux-gnu, arm-none-eabi) with EIGEN_NO_MALLOC and -fno-exceptions: if a kernel needed
// the heap, exceptions or I/O, this would not build.
#include "bracelet/kernels/fixed.hpp"
#include "bracelet/kernels/madgwick.hpp"
#include "bracelet/kernels/quaternion.hpp"

namespace bracelet::kernels {
template class Madgwick<double>;
template class Madgwick<float>;
template class Madgwick<fx::fixed_t>;

template <typename T>
std::uint8_t madgwick_check(Madgwick<T>& f, const Vec3<T>& g, const Vec3<T>& a, const Vec3<T>& m) {
  Quat<T> q;
  if (quat_from_acc_mag(a, m, q)) f.reset(q);
  return f.update(g, a, m);
}
template std::uint8_t madgwick_check(Madgwick<double>&, const Vec3<double>&, const Vec3<double>&,
                                     const Vec3<double>&);
template std::uint8_t madgwick_check(Madgwick<float>&, const Vec3<float>&, const Vec3<float>&,
                                     const Vec3<float>&);
template std::uint8_t madgwick_check(Madgwick<fx::fixed_t>&, const Vec3<fx::fixed_t>&,
                                     const Vec3<fx::fixed_t>&, const Vec3<fx::fixed_t>&);
}  // namespace bracelet::kernels
