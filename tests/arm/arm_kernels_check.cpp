// Instantiates the arm kernels (arm_model, arm_imu_only, imu_uwb) for double, float and fixed point
// with Eigen forbidden to allocate (EIGEN_NO_MALLOC) and without exceptions: if one needed the heap
// or exceptions this would not build. (Built as a library beside test_arm; nothing runs.)
#include "bracelet/kernels/arm_imu_only.hpp"
#include "bracelet/kernels/arm_model.hpp"
#include "bracelet/kernels/fixed.hpp"
#include "bracelet/kernels/imu_uwb.hpp"

namespace bracelet::kernels {
template class ArmImuOnly<double>;
template class ArmImuOnly<float>;
template class ArmImuOnly<fx::fixed_t>;
template class ImuUwbSegment<double>;
template class ImuUwbSegment<float>;
template class ImuUwbSegment<fx::fixed_t>;
template class ImuUwbArm<double>;
template class ImuUwbArm<float>;
template class ImuUwbArm<fx::fixed_t>;
template ArmPose<double> arm_forward(const ArmParams<double>&, const Quat<double>&,
                                     const Quat<double>&);
template ArmPose<float> arm_forward(const ArmParams<float>&, const Quat<float>&,
                                    const Quat<float>&);
template ArmPose<fx::fixed_t> arm_forward(const ArmParams<fx::fixed_t>&, const Quat<fx::fixed_t>&,
                                          const Quat<fx::fixed_t>&);
}  // namespace bracelet::kernels
