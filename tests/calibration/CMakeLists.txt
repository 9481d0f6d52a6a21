bracelet_add_test(test_calibration_kernels
  SOURCES test_mag_calibration.cpp test_imu_calibration.cpp
  LIBS bracelet_kernels)
bracelet_add_test(test_calibration_host
  SOURCES test_calibration_file.cpp test_calibrate_recording.cpp
  LIBS bracelet_hostsim)
