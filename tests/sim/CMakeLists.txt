bracelet_add_test(test_sim
  SOURCES test_motion_sensors.cpp test_recording.cpp test_eval_arm.cpp test_recording_checks.cpp
  LIBS bracelet_hostsim bracelet_kernels)
