bracelet_add_test(test_orientation
  SOURCES test_orient_eskf.cpp test_orient_filter.cpp
  LIBS bracelet_kernels bracelet_hostsim)
