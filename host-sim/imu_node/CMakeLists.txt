target_sources(bracelet_hostsim PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/node_run.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/cmd_node.cpp)
target_link_libraries(bracelet_hostsim PUBLIC bracelet_app)
