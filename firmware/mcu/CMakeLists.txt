# The MCU image (arm-none-eabi only): firmware/app's arm node loop (ArmNode, two units) + hal/mcu
# (startup, semihosting, packed replay of an embedded trace). Board and scalar follow the core of
# the toolchain file:
#   cortex-m4 (FPU)  -> mps2-an386, float
#   cortex-m3 (no FPU) -> mps2-an385, BRACELET_MCU_M3_SCALAR: fixed (ArmNode<fx::fixed_t>, default)
#                         or soft-float
# The embedded trace: the first BRACELET_MCU_TICKS ticks of BRACELET_MCU_ARM_DIR/node.trace.xz (a
# bundle of host-sim bundle-motions: node.trace.xz, arm.json, anchors.csv), cut
# (arm_trace_cut.trace in the build dir, for the host comparison) and packed at build time by
# toolchain/trace_pack.py; the arm configuration and anchors of the same folder are compiled in.
# Output: bin/bracelet-mcu-<board>-<scalar>.elf
if(NOT CMAKE_SYSTEM_NAME STREQUAL "Generic" OR NOT TARGET bracelet_app)
  return()
endif()

set(BRACELET_MCU_ARM_DIR "${CMAKE_SOURCE_DIR}/host-sim/data/motion1"
    CACHE PATH "Bundle folder (node.trace.xz, arm.json, anchors.csv) whose trace the MCU image embeds")
set(BRACELET_MCU_TICKS 500 CACHE STRING "Ticks of the bundled trace embedded in the MCU image")
set(BRACELET_MCU_M3_SCALAR fixed CACHE STRING "Scalar of the Cortex-M3 image: fixed or soft-float")
set(_trace ${BRACELET_MCU_ARM_DIR}/node.trace.xz)
if(NOT EXISTS "${_trace}" OR NOT EXISTS "${BRACELET_MCU_ARM_DIR}/arm.json")
  message(STATUS "MCU image not built: no bundle at ${BRACELET_MCU_ARM_DIR} (node.trace.xz, arm.json)")
  return()
endif()
# The system python3 first (a pyenv shim costs a second per call).
find_program(BRACELET_PYTHON3 NAMES python3 HINTS /usr/bin REQUIRED)

if(CMAKE_SYSTEM_PROCESSOR STREQUAL "cortex-m4")
  set(_board mps2-an386)
  set(_scalar float)
elseif(CMAKE_SYSTEM_PROCESSOR STREQUAL "cortex-m3")
  set(_board mps2-an385)
  set(_scalar ${BRACELET_MCU_M3_SCALAR})
else()
  message(STATUS "MCU image not built: no board for ${CMAKE_SYSTEM_PROCESSOR}")
  return()
endif()

set(_ld ${CMAKE_SOURCE_DIR}/hal/mcu/ld/mps2.ld)
set(_pack ${CMAKE_SOURCE_DIR}/toolchain/trace_pack.py)
set(_cut ${CMAKE_CURRENT_BINARY_DIR}/arm_trace_cut.trace)
set(_packed ${CMAKE_CURRENT_BINARY_DIR}/embedded_trace.bin)
set(_asm ${CMAKE_CURRENT_BINARY_DIR}/embedded_trace.S)
set(_cfg ${CMAKE_CURRENT_BINARY_DIR}/gen/mcu_node_config.hpp)
add_custom_command(
  OUTPUT ${_cut} ${_packed} ${_asm}
  COMMAND ${BRACELET_PYTHON3} ${_pack} --cut ${_trace} ${_cut} --ticks ${BRACELET_MCU_TICKS}
  COMMAND ${BRACELET_PYTHON3} ${_pack} ${_cut} ${_packed} --asm ${_asm} bracelet_trace
  DEPENDS ${_trace} ${_pack}
  COMMENT "Cutting ${BRACELET_MCU_TICKS} ticks of ${_trace} and packing them for the MCU image")
add_custom_command(
  OUTPUT ${_cfg}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_CURRENT_BINARY_DIR}/gen
  COMMAND ${BRACELET_PYTHON3} ${_pack} --node-config ${BRACELET_MCU_ARM_DIR} ${_cfg}
  DEPENDS ${BRACELET_MCU_ARM_DIR}/arm.json ${BRACELET_MCU_ARM_DIR}/anchors.csv ${_pack}
  COMMENT "Arm configuration and anchors of ${BRACELET_MCU_ARM_DIR} for the MCU image")
# The units' calibration files compiled in (toolchain/calibration_header.py; none: the identity,
# which leaves the embedded trace's host comparison as it is).
set(BRACELET_MCU_CALIBRATION_UPPER_ARM "" CACHE FILEPATH
    "Calibration file (firmware/hosted/README.md) of the upper arm's MPU-9250, compiled in")
set(BRACELET_MCU_CALIBRATION_FOREARM "" CACHE FILEPATH
    "Calibration file of the forearm's MPU-9250, compiled in")
set(_cal ${CMAKE_CURRENT_BINARY_DIR}/gen/mcu_calibration.hpp)
set(_cal_deps ${CMAKE_SOURCE_DIR}/toolchain/calibration_header.py)
foreach(f ${BRACELET_MCU_CALIBRATION_UPPER_ARM} ${BRACELET_MCU_CALIBRATION_FOREARM})
  list(APPEND _cal_deps ${f})
endforeach()
add_custom_command(
  OUTPUT ${_cal}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_CURRENT_BINARY_DIR}/gen
  COMMAND ${BRACELET_PYTHON3} ${CMAKE_SOURCE_DIR}/toolchain/calibration_header.py
          --upper-arm "${BRACELET_MCU_CALIBRATION_UPPER_ARM}"
          --forearm "${BRACELET_MCU_CALIBRATION_FOREARM}" ${_cal}
  DEPENDS ${_cal_deps}
  COMMENT "The MPU-9250 calibrations for the MCU image"
  VERBATIM)  # keeps an empty file name as an argument (no calibration: the identity)
enable_language(ASM)
set_source_files_properties(${_asm} PROPERTIES OBJECT_DEPENDS ${_packed})

set(_name bracelet-mcu-${_board}-${_scalar})
set(_sources main.cpp ${_asm} ${_cfg} ${_cal})
if(_scalar STREQUAL "fixed")
  list(APPEND _sources arm_node_fixed.cpp)
endif()
add_executable(bracelet_mcu ${_sources})
set_target_properties(bracelet_mcu PROPERTIES OUTPUT_NAME ${_name} SUFFIX .elf)
target_include_directories(bracelet_mcu PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
                                                ${CMAKE_CURRENT_BINARY_DIR}/gen)
target_link_libraries(bracelet_mcu PRIVATE bracelet_app bracelet_hal_mcu bracelet_warnings)
target_compile_definitions(bracelet_mcu PRIVATE BRACELET_MCU_BOARD="${_board}" EIGEN_NO_MALLOC
                                                EIGEN_NO_IO)
if(_scalar STREQUAL "fixed")
  target_compile_definitions(bracelet_mcu PRIVATE BRACELET_MCU_FIXED=1)
elseif(_scalar STREQUAL "soft-float")
  target_compile_definitions(bracelet_mcu PRIVATE BRACELET_MCU_SOFT_FLOAT=1)
elseif(NOT _scalar STREQUAL "float")
  message(FATAL_ERROR "BRACELET_MCU_M3_SCALAR='${_scalar}': fixed or soft-float")
endif()
target_link_options(bracelet_mcu PRIVATE -nostartfiles -T${_ld}
                    -Wl,-Map=${CMAKE_BINARY_DIR}/bin/${_name}.map)
set_property(TARGET bracelet_mcu APPEND PROPERTY LINK_DEPENDS ${_ld})
