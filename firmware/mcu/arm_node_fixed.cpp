// ArmNode<fx::fixed_t> for the Cortex-M3 image (firmware/app instantiates double and float only).
// The template's definitions are in firmware/app/src/arm_node.cpp, which also instantiates double
// and float; this translation unit includes it, so the image links this object instead of the
// library's (same definitions, one more instantiation).
#include "../app/src/arm_node.cpp"  // NOLINT(bugprone-suspicious-include)
#include "bracelet/kernels/fixed.hpp"

namespace bracelet::app {
template class ArmNode<fx::fixed_t>;
}  // namespace bracelet::app
