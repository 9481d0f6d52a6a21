target_sources(bracelet_hostsim PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/cli.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/csv.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/dir_list.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/imu_recording.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/text_file.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/svg_plot.cpp)
