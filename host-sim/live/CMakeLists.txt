# The live output's PC side: host-sim monitor, and run-recording --udp's sender (hal/linux's UDP
# link: any Linux).
if(TARGET bracelet_hal_udp)
  target_sources(bracelet_hostsim PRIVATE
    ${CMAKE_CURRENT_SOURCE_DIR}/monitor.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/stream.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/cmd_monitor.cpp)
  target_link_libraries(bracelet_hostsim PUBLIC bracelet_hal_udp)
endif()
