// Instantiates the project's own orientation filter (orient_eskf.hpp) for double, float and fixed
// point, with EIGEN_NO_MALLOC and -fno-exceptions like kernels_check.cpp.
#include "bracelet/kernels/fixed.hpp"
#include "bracelet/kernels/orient_eskf.hpp"
#include "bracelet/kernels/quaternion.hpp"

namespace bracelet::kernels {
template class OrientEskf<double>;
template class OrientEskf<float>;
template class OrientEskf<fx::fixed_t>;

template <typename T>
std::uint16_t orient_eskf_check(OrientEskf<T>& f, const Vec3<T>& g, const Vec3<T>& a,
                                const Vec3<T>& m) {
  Quat<T> q;
  if (quat_from_acc_mag(a, m, q)) f.reset(q);
  return f.update(g, a, m);
}
template std::uint16_t orient_eskf_check(OrientEskf<double>&, const Vec3<double>&,
                                         const Vec3<double>&, const Vec3<double>&);
template std::uint16_t orient_eskf_check(OrientEskf<float>&, const Vec3<float>&, const Vec3<float>&,
                                         const Vec3<float>&);
template std::uint16_t orient_eskf_check(OrientEskf<fx::fixed_t>&, const Vec3<fx::fixed_t>&,
                                         const Vec3<fx::fixed_t>&, const Vec3<fx::fixed_t>&);
}  // namespace bracelet::kernels
