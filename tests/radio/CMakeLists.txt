bracelet_add_test(test_radio
  SOURCES test_twr_sim.cpp test_range_playback.cpp test_twr_trace.cpp
  LIBS bracelet_hostsim bracelet_dw1000)
target_include_directories(test_radio PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
