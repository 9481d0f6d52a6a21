# Recording wrappers around any HAL backend. The trace format, its reader and the replay backend are
# hal/replay's (trace/trace.hpp and trace/replay.hpp name them for host-sim).
target_sources(bracelet_hostsim PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/recording.cpp)
target_link_libraries(bracelet_hostsim PUBLIC bracelet_hal_replay)
