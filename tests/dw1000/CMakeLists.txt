bracelet_add_test(test_dw1000
  SOURCES test_frame.cpp test_driver.cpp test_tag_replay.cpp
  LIBS bracelet_dw1000 bracelet_hostsim)
