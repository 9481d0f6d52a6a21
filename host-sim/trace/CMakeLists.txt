target_sources(bracelet_hostsim PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/trace.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/recording.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/replay.cpp)
