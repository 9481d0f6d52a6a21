bracelet_add_test(test_arm
  SOURCES test_arm_model.cpp test_imu_uwb.cpp test_imu_uwb_fixes.cpp
  LIBS bracelet_kernels)
