# The MCU image (arm-none-eabi only): firmware/app's loop + hal/mcu (startup, semihosting, packed
# replay of an embedded trace). Board and scalar follow the core of the toolchain file:
#   cortex-m4 (FPU)  -> mps2-an386, float        cortex-m3 (no FPU) -> mps2-an385, fixed point
# The embedded trace: BRACELET_MCU_TRACE (a text trace, packed at build time by
# toolchain/trace_pack.py). Output: bin/bracelet-mcu-<board>-<scalar>.elf
if(NOT CMAKE_SYSTEM_NAME STREQUAL "Generic" OR NOT TARGET bracelet_app)
  return()
endif()

set(BRACELET_MCU_TRACE "${CMAKE_SOURCE_DIR}/tests/data/imu_node_synthetic_4s_spi.trace"
    CACHE FILEPATH "Text trace embedded in the MCU image")
if(NOT EXISTS "${BRACELET_MCU_TRACE}")
  message(STATUS "MCU image not built: no trace at ${BRACELET_MCU_TRACE}")
  return()
endif()
# The system python3 first (a pyenv shim costs a second per call).
find_program(BRACELET_PYTHON3 NAMES python3 HINTS /usr/bin REQUIRED)

if(CMAKE_SYSTEM_PROCESSOR STREQUAL "cortex-m4")
  set(_board mps2-an386)
  set(_scalar float)
elseif(CMAKE_SYSTEM_PROCESSOR STREQUAL "cortex-m3")
  set(_board mps2-an385)
  set(_scalar fixed)
else()
  message(STATUS "MCU image not built: no board for ${CMAKE_SYSTEM_PROCESSOR}")
  return()
endif()

set(_ld ${CMAKE_SOURCE_DIR}/hal/mcu/ld/mps2.ld)
set(_packed ${CMAKE_CURRENT_BINARY_DIR}/embedded_trace.bin)
set(_asm ${CMAKE_CURRENT_BINARY_DIR}/embedded_trace.S)
add_custom_command(
  OUTPUT ${_packed} ${_asm}
  COMMAND ${BRACELET_PYTHON3} ${CMAKE_SOURCE_DIR}/toolchain/trace_pack.py ${BRACELET_MCU_TRACE}
          ${_packed} --asm ${_asm} bracelet_trace
  DEPENDS ${BRACELET_MCU_TRACE} ${CMAKE_SOURCE_DIR}/toolchain/trace_pack.py
  COMMENT "Packing ${BRACELET_MCU_TRACE} for the MCU image")
enable_language(ASM)
set_source_files_properties(${_asm} PROPERTIES OBJECT_DEPENDS ${_packed})

set(_name bracelet-mcu-${_board}-${_scalar})
add_executable(bracelet_mcu main.cpp ${_asm})
set_target_properties(bracelet_mcu PROPERTIES OUTPUT_NAME ${_name} SUFFIX .elf)
target_link_libraries(bracelet_mcu PRIVATE bracelet_app bracelet_hal_mcu bracelet_warnings)
target_compile_definitions(bracelet_mcu PRIVATE BRACELET_MCU_BOARD="${_board}" EIGEN_NO_MALLOC
                                                EIGEN_NO_IO)
if(_scalar STREQUAL "fixed")
  target_compile_definitions(bracelet_mcu PRIVATE BRACELET_MCU_FIXED=1)
endif()
target_link_options(bracelet_mcu PRIVATE -nostartfiles -T${_ld}
                    -Wl,-Map=${CMAKE_BINARY_DIR}/bin/${_name}.map)
set_property(TARGET bracelet_mcu APPEND PROPERTY LINK_DEPENDS ${_ld})
