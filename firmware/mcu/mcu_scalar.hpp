// The scalar of the MCU image's loop: float on the Cortex-M4F (its FPU), fixed point (Q11.20,
// kernels/fixed.hpp) on the Cortex-M3 without FPU (BRACELET_MCU_FIXED), or float in software
// (BRACELET_MCU_SOFT_FLOAT). firmware/app instantiates ArmNode for double and float; the
// fixed-point instantiation is this folder's (arm_node_fixed.cpp).
#pragma once

#if defined(BRACELET_MCU_FIXED)
#include "bracelet/app/arm_node.hpp"
#include "bracelet/kernels/fixed.hpp"
namespace bracelet::app {
extern template class ArmNode<fx::fixed_t>;
}
namespace bracelet_mcu {
using Scalar = bracelet::fx::fixed_t;
inline constexpr const char* kScalarName = "fixed";
}  // namespace bracelet_mcu
#elif defined(BRACELET_MCU_SOFT_FLOAT)
namespace bracelet_mcu {
using Scalar = float;
inline constexpr const char* kScalarName = "float (software)";
}  // namespace bracelet_mcu
#else
namespace bracelet_mcu {
using Scalar = float;
inline constexpr const char* kScalarName = "float";
}  // namespace bracelet_mcu
#endif
