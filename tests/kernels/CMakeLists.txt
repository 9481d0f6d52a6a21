bracelet_add_test(test_kernels
  SOURCES test_fixed.cpp test_quaternion.cpp test_madgwick.cpp test_calibration_pose.cpp
          test_joint_axes.cpp test_kalman_update.cpp test_rotation.cpp
  LIBS bracelet_kernels)
