target_sources(bracelet_hostsim PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/run_fusion.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/cmd_eval_fusion.cpp)
