// The arm methods' names (arm_node.hpp), apart from the loop's instantiations so that the readers
// of configurations (firmware/linux/config.cpp, its fuzz target) link without the node's filters.
#include <cstring>

#include "bracelet/app/arm_node.hpp"

namespace bracelet::app {

const char* to_string(ArmMethod m) {
  switch (m) {
    case ArmMethod::kImuEuler:
      return "imu_euler";
    case ArmMethod::kImuRk4:
      return "imu_rk4";
    case ArmMethod::kUwb:
      return "uwb";
    case ArmMethod::kImuUwb:
      return "imu_uwb";
    case ArmMethod::kImuUwbCorrected:
      return "imu_uwb_corrected";
    case ArmMethod::kBest:
      return "best";
    case ArmMethod::kImuUwbLiteral:
      return "imu_uwb_literal";
  }
  return "?";
}

bool parse_arm_method(const char* name, ArmMethod& m) {
  if (name == nullptr) return false;
  for (int i = 0; i < kArmMethodCount; ++i) {
    const auto c = static_cast<ArmMethod>(i);
    if (std::strcmp(name, to_string(c)) == 0) {
      m = c;
      return true;
    }
  }
  return false;
}

}  // namespace bracelet::app
