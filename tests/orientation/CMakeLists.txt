bracelet_add_test(test_orientation
  SOURCES test_orient_eskf.cpp
  LIBS bracelet_kernels bracelet_hostsim)
