# Recordings, CSV and JSON readers, plots. Strict numbers and bounded whole-file reads are hal/text's
# (io/cli.hpp and io/text_file.hpp name them for host-sim); the JSON value is firmware/hosted's
# (io/json.hpp names it).
target_sources(bracelet_hostsim PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/csv.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/dir_list.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/imu_recording.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/svg_plot.cpp)
target_link_libraries(bracelet_hostsim PUBLIC bracelet_hal_text)
