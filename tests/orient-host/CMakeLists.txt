bracelet_add_test(test_orient_host
  SOURCES test_recording_io.cpp test_broad_eval.cpp
  LIBS bracelet_hostsim)
