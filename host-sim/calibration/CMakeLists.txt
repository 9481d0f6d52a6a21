target_sources(bracelet_hostsim PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/calibrate.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/cmd_calibrate.cpp)
