// ArmNode<fx::fixed_t> for the Cortex-M3 image (firmware/app instantiates double and float only;
// the template's definitions are in bracelet/app/arm_node_impl.hpp).
#include "bracelet/app/arm_node_impl.hpp"
#include "bracelet/kernels/fixed.hpp"

namespace bracelet::app {
template class ArmNode<fx::fixed_t>;
}  // namespace bracelet::app
