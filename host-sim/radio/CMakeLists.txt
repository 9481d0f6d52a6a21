# Virtual DW1000 (register-level model), the radio medium with simulated anchors, and the playback of
# recorded ranges through the firmware's DS-TWR path.
target_sources(bracelet_hostsim PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/virtual_dw1000.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/radio_sim.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/range_playback.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/cmd_uwb_sim.cpp)
target_link_libraries(bracelet_hostsim PUBLIC bracelet_dw1000)
