# The tag mode: one unit (IMU + UWB tag) recordings, their filters and `host-sim eval-tag`.
target_sources(bracelet_hostsim PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/tag_recording.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/tag_eval.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/cmd_eval_tag.cpp)
