target_sources(bracelet_hostsim PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/anchor_check.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/rcv_data.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/uwb_run.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/range_source.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/cmd_uwb_rcv.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/cmd_uwb_static.cpp)
