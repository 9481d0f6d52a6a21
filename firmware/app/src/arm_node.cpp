#include "bracelet/app/arm_node.hpp"
#include "bracelet/app/arm_node_impl.hpp"

namespace bracelet::app {

template class ArmNode<double>;
template class ArmNode<float>;

}  // namespace bracelet::app
