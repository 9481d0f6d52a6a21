// Instantiates the tightly coupled arm filter (arm_fusion.hpp) for double, float and fixed point,
// and its RTS smoother for double and float, under the constraints of kernels_check.cpp
// (EIGEN_NO_MALLOC, -fno-exceptions): the proof that they build for each target. Fixed point
// compiles but is not usable (see arm_fusion.hpp, "Fixed point").
#include "bracelet/kernels/arm_fusion.hpp"
#include "bracelet/kernels/arm_fusion_smoother.hpp"
#include "bracelet/kernels/fixed.hpp"

namespace bracelet::kernels {
template class ArmFusion<double>;
template class ArmFusion<float>;
template class ArmFusion<fx::fixed_t>;

template <typename T>
bool arm_fusion_rts_check(const ArmFusionRecord<T>* rec, int n, ArmFusionNominal<T>* xs) {
  return arm_fusion_rts(rec, n, xs);
}
template bool arm_fusion_rts_check(const ArmFusionRecord<double>*, int, ArmFusionNominal<double>*);
template bool arm_fusion_rts_check(const ArmFusionRecord<float>*, int, ArmFusionNominal<float>*);
}  // namespace bracelet::kernels
