bracelet_add_test(test_calibration_kernels
  SOURCES test_mag_calibration.cpp test_imu_calibration.cpp
  LIBS bracelet_kernels)
