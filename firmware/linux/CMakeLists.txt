# The `bracelet` Linux program (Linux targets only): config parser, trace recorder and the loop
# runner as a library (tests/targets tests them on the host), and the program, built when the
# Linux HAL backends (hal/linux, needs libgpiod) are. hal/ is configured after firmware/, so the
# program is defined at the end of the top-level directory.
if(NOT CMAKE_SYSTEM_NAME STREQUAL "Linux" OR NOT TARGET bracelet_app)
  return()
endif()
add_library(bracelet_linux_node STATIC config.cpp config_print.cpp trace_recorder.cpp node_runner.cpp
            calibrate.cpp check.cpp)
target_include_directories(bracelet_linux_node PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(bracelet_linux_node PUBLIC bracelet_app bracelet_hal bracelet_hal_text
                      bracelet_hosted PRIVATE bracelet_warnings)

# (Arguments of a deferred call are evaluated when it runs, so the folder goes through a property.)
set_property(GLOBAL PROPERTY BRACELET_LINUX_DIR ${CMAKE_CURRENT_SOURCE_DIR})
function(bracelet_linux_program)
  get_property(dir GLOBAL PROPERTY BRACELET_LINUX_DIR)
  if(TARGET bracelet_hal_linux)
    add_executable(bracelet ${dir}/main.cpp ${dir}/hardware.cpp)
    target_link_libraries(bracelet PRIVATE bracelet_linux_node bracelet_hal_linux bracelet_hal_udp
                          bracelet_hal_replay bracelet_warnings)
    # The USB bridges where libusb-1.0 is (hal/usb).
    if(TARGET bracelet_hal_usb)
      target_link_libraries(bracelet PRIVATE bracelet_hal_usb)
      target_compile_definitions(bracelet PRIVATE BRACELET_HAVE_USB)
    endif()
    if(BRACELET_BUILD_TESTS)
      # The command line's own checks (the configuration's are in tests/targets): a count that
      # is not digits stops the program with exit code 2 and names the option.
      foreach(bad "-1" "5x" "")
        add_test(NAME "BraceletCli.MaxTicks[${bad}]"
                 COMMAND bracelet --config /nonexistent --max-ticks "${bad}")
        set_tests_properties("BraceletCli.MaxTicks[${bad}]" PROPERTIES
                             PASS_REGULAR_EXPRESSION "--max-ticks '${bad}' is not a count")
      endforeach()
      # --print-config writes every example out; the modes' usage errors; --check names the
      # bridge it did not find.
      file(GLOB _examples ${dir}/examples/*.conf)
      foreach(ex ${_examples})
        get_filename_component(name ${ex} NAME_WE)
        add_test(NAME "BraceletCli.PrintConfig[${name}]" COMMAND bracelet --config ${ex} --print-config)
        set_tests_properties("BraceletCli.PrintConfig[${name}]" PROPERTIES
                             PASS_REGULAR_EXPRESSION "\\[node\\]\nloop = (imu|arm)\n")
      endforeach()
      add_test(NAME BraceletCli.CalibrateNeedsOut
               COMMAND bracelet --config ${dir}/examples/rpi-imu-i2c.conf --calibrate mag)
      set_tests_properties(BraceletCli.CalibrateNeedsOut PROPERTIES
                           PASS_REGULAR_EXPRESSION "--calibrate and --out CAL.json go together")
      add_test(NAME BraceletCli.CalibrateMode
               COMMAND bracelet --config ${dir}/examples/rpi-imu-i2c.conf --calibrate compass)
      set_tests_properties(BraceletCli.CalibrateMode PROPERTIES
                           PASS_REGULAR_EXPRESSION "--calibrate 'compass' is not mag, gyro or acc")
      add_test(NAME BraceletCli.CheckNamesTheMissingBridge
               COMMAND bracelet --config ${dir}/examples/pc-cp2130-imu.conf --check)
      set_tests_properties(BraceletCli.CheckNamesTheMissingBridge PROPERTIES
                           PASS_REGULAR_EXPRESSION "bus.backend: (USB device 10c4:87a0|this build has no USB)")
      # The program itself on bundled traces (--replay): outputs against host-sim's, --max-ticks,
      # SIGINT mid-run (--replay-speed 1), a USB bridge's polled configuration on a polled trace,
      # and the replay's errors (tests/targets/bracelet_replay.sh).
      set(_host_sim "")
      if(TARGET host-sim)
        set(_host_sim $<TARGET_FILE:host-sim>)
      endif()
      foreach(c imu-golden imu-max-ticks imu-sigint imu-polled-bridge arm-host-sim arm-max-ticks
                arm-sigint replay-errors)
        if((c STREQUAL "arm-host-sim" OR c STREQUAL "imu-polled-bridge") AND NOT TARGET host-sim)
          continue()
        endif()
        add_test(NAME "BraceletReplay.${c}"
                 COMMAND bash ${CMAKE_SOURCE_DIR}/tests/targets/bracelet_replay.sh ${c}
                         $<TARGET_FILE:bracelet> ${CMAKE_SOURCE_DIR}
                         ${CMAKE_BINARY_DIR}/tests/bracelet_replay ${_host_sim})
        set_tests_properties("BraceletReplay.${c}" PROPERTIES TIMEOUT 120)
      endforeach()
    endif()
  else()
    message(STATUS "firmware/linux: no Linux HAL backends (libgpiod): `bracelet` not built")
  endif()
endfunction()
cmake_language(DEFER DIRECTORY ${CMAKE_SOURCE_DIR} CALL bracelet_linux_program)
