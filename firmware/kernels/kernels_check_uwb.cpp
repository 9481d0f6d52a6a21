// Instantiates the UWB kernels for double, float and fixed point, under the same constraints as
// kernels_check.cpp (EIGEN_NO_MALLOC, -fno-exceptions): the proof that they build for each target.
#include "bracelet/kernels/fixed.hpp"
#include "bracelet/kernels/uwb_bias.hpp"
#include "bracelet/kernels/uwb_ekf.hpp"
#include "bracelet/kernels/uwb_geometry.hpp"
#include "bracelet/kernels/uwb_multilateration.hpp"
#include "bracelet/kernels/uwb_range_model.hpp"
#include "bracelet/kernels/uwb_update.hpp"

namespace bracelet::kernels {
template class UwbPaperEkf<double>;
template class UwbPaperEkf<float>;
template class UwbPaperEkf<fx::fixed_t>;
template class UwbRobustEkf<double>;
template class UwbRobustEkf<float>;
template class UwbRobustEkf<fx::fixed_t>;
template struct UwbBiasEstimator<double>;
template struct UwbBiasEstimator<float>;
template struct UwbBiasEstimator<fx::fixed_t>;

template <typename T>
UwbMultilatResult<T> uwb_multilat_check(const Vec3<T>* a, const T* r, int n) {
  return multilaterate<T, kUwbMaxAnchors>(a, r, n, UwbMultilatParams<T>{}, nullptr);
}
template UwbMultilatResult<double> uwb_multilat_check(const Vec3<double>*, const double*, int);
template UwbMultilatResult<float> uwb_multilat_check(const Vec3<float>*, const float*, int);
template UwbMultilatResult<fx::fixed_t> uwb_multilat_check(const Vec3<fx::fixed_t>*,
                                                           const fx::fixed_t*, int);
// The geometry check is floating point only (uwb_geometry.hpp).
template UwbGeometryResult<double> uwb_anchor_geometry(const Vec3<double>*, int,
                                                       const UwbGeometryParams<double>&);
template UwbGeometryResult<float> uwb_anchor_geometry(const Vec3<float>*, int,
                                                      const UwbGeometryParams<float>&);
}  // namespace bracelet::kernels
