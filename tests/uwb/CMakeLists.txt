bracelet_add_test(test_uwb
  SOURCES test_uwb_kernels.cpp test_uwb_filters.cpp test_rcv_data.cpp test_uwb_robust_extras.cpp
          test_uwb_geometry.cpp test_uwb_anchor_check.cpp
  LIBS bracelet_hostsim bracelet_kernels)
