target_sources(bracelet_hostsim PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/broad_error.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/run_orientation.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/cmd_orient.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/cmd_eval_broad.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/cmd_synth_orient.cpp)
