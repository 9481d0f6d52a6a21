# The Linux program's pieces around the loops (firmware/linux): the calibration mode on a replayed
# trace, the USB bridges end to end against the virtual bridges and devices, the live UDP output
# and host-sim monitor on loopback, --check, the example configurations and --print-config.
if(NOT TARGET bracelet_linux_node OR NOT TARGET bracelet_hostsim)
  return()
endif()
set(_sources test_calibrate_session.cpp test_check.cpp test_config_examples.cpp)
set(_libs bracelet_linux_node bracelet_hostsim)
if(TARGET bracelet_hal_udp)
  list(APPEND _sources test_live_udp.cpp)
  list(APPEND _libs bracelet_hal_udp)
endif()
if(TARGET bracelet_hal_usb)
  list(APPEND _sources test_usb_end_to_end.cpp)
  list(APPEND _libs bracelet_hal_usb)
endif()
bracelet_add_test(test_linux_node_eco SOURCES ${_sources} LIBS ${_libs})
