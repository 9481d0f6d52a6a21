bracelet_add_test(test_dw1000
  SOURCES test_frame.cpp test_driver.cpp
  LIBS bracelet_dw1000 bracelet_hostsim)
