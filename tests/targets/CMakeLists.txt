# Host-side tests of the target code: the MCU packed-trace replay (against host-sim's replay of the
# same bundled traces, packed here at build time), the MCU text formatting, and the Linux program's
# configuration parser and trace recorder.
if(NOT TARGET bracelet_app OR NOT TARGET bracelet_hostsim
   OR NOT EXISTS ${CMAKE_SOURCE_DIR}/host-sim/imu_node/node_run.hpp OR NOT EXISTS
   ${CMAKE_SOURCE_DIR}/tests/data/imu_node_synthetic_4s_spi.trace)
  message(STATUS "tests/targets: needs firmware/app, host-sim and tests/data; not built")
  return()
endif()
# The system python3 first (a pyenv shim costs a second per call).
find_program(BRACELET_PYTHON3 NAMES python3 HINTS /usr/bin REQUIRED)

set(_packed)
foreach(_t imu_node_synthetic_4s_spi imu_node_synthetic_4s_i2c)
  set(_out ${CMAKE_CURRENT_BINARY_DIR}/${_t}.btp)
  add_custom_command(
    OUTPUT ${_out}
    COMMAND ${BRACELET_PYTHON3} ${CMAKE_SOURCE_DIR}/toolchain/trace_pack.py
            ${CMAKE_SOURCE_DIR}/tests/data/${_t}.trace ${_out}
    DEPENDS ${CMAKE_SOURCE_DIR}/tests/data/${_t}.trace ${CMAKE_SOURCE_DIR}/toolchain/trace_pack.py)
  list(APPEND _packed ${_out})
endforeach()
add_custom_target(targets_packed_traces DEPENDS ${_packed})

bracelet_add_test(test_targets SOURCES test_packed_replay.cpp
                  LIBS bracelet_hal_mcu_replay bracelet_hostsim bracelet_app)
add_dependencies(test_targets targets_packed_traces)
target_compile_definitions(test_targets PRIVATE BRACELET_PACKED_DIR="${CMAKE_CURRENT_BINARY_DIR}")

# The packer's errors name the file and line.
add_test(NAME targets_trace_pack_rejects_bad_hex
         COMMAND ${CMAKE_COMMAND} -DPYTHON=${BRACELET_PYTHON3}
                 -DSCRIPT=${CMAKE_SOURCE_DIR}/toolchain/trace_pack.py
                 -DWORK=${CMAKE_CURRENT_BINARY_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/pack_errors.cmake)

if(TARGET bracelet_linux_node)
  bracelet_add_test(test_targets_linux SOURCES test_linux_node.cpp
                    LIBS bracelet_linux_node bracelet_hostsim bracelet_app)
endif()
