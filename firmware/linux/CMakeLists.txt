# The `bracelet` Linux program (Linux targets only): config parser, trace recorder and the loop
# runner as a library (tests/targets tests them on the host), and the program, built when the
# Linux HAL backends (hal/linux, needs libgpiod) are. hal/ is configured after firmware/, so the
# program is defined at the end of the top-level directory.
if(NOT CMAKE_SYSTEM_NAME STREQUAL "Linux" OR NOT TARGET bracelet_app)
  return()
endif()
add_library(bracelet_linux_node STATIC config.cpp trace_recorder.cpp node_runner.cpp)
target_include_directories(bracelet_linux_node PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(bracelet_linux_node PUBLIC bracelet_app bracelet_hal bracelet_hal_text
                      PRIVATE bracelet_warnings)

# (Arguments of a deferred call are evaluated when it runs, so the folder goes through a property.)
set_property(GLOBAL PROPERTY BRACELET_LINUX_DIR ${CMAKE_CURRENT_SOURCE_DIR})
function(bracelet_linux_program)
  get_property(dir GLOBAL PROPERTY BRACELET_LINUX_DIR)
  if(TARGET bracelet_hal_linux)
    add_executable(bracelet ${dir}/main.cpp)
    target_link_libraries(bracelet PRIVATE bracelet_linux_node bracelet_hal_linux bracelet_hal_replay
                                           bracelet_warnings)
    if(BRACELET_BUILD_TESTS)
      # The command line's own checks (the configuration's are in tests/targets): a count that
      # is not digits stops the program with exit code 2 and names the option.
      foreach(bad "-1" "5x" "")
        add_test(NAME "BraceletCli.MaxTicks[${bad}]"
                 COMMAND bracelet --config /nonexistent --max-ticks "${bad}")
        set_tests_properties("BraceletCli.MaxTicks[${bad}]" PROPERTIES
                             PASS_REGULAR_EXPRESSION "--max-ticks '${bad}' is not a count")
      endforeach()
      # The program itself on bundled traces (--replay): outputs against host-sim's, --max-ticks,
      # SIGINT mid-run (--replay-speed 1), and the replay's errors (tests/targets/bracelet_replay.sh).
      set(_host_sim "")
      if(TARGET host-sim)
        set(_host_sim $<TARGET_FILE:host-sim>)
      endif()
      foreach(c imu-golden imu-max-ticks imu-sigint arm-host-sim arm-max-ticks arm-sigint
                replay-errors)
        if(c STREQUAL "arm-host-sim" AND NOT TARGET host-sim)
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
