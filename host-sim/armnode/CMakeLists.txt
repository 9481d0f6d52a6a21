target_sources(bracelet_hostsim PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/node_runner.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/summary.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/cmd_armnode.cpp)
