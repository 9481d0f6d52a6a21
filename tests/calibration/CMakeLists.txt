bracelet_add_test(test_calibration_kernels
  SOURCES test_mag_calibration.cpp test_imu_calibration.cpp
  LIBS bracelet_kernels)
bracelet_add_test(test_calibration_host
  SOURCES test_calibration_file.cpp test_calibrate_recording.cpp
  LIBS bracelet_hostsim)

# The MCU image's compiled-in calibration (toolchain/calibration_header.py) holds what the C++
# reader reads from the same file.
find_program(BRACELET_PYTHON3 NAMES python3 HINTS /usr/bin REQUIRED)
set(_cal_json ${CMAKE_SOURCE_DIR}/tests/data/calibration_example.json)
set(_cal_hpp ${CMAKE_CURRENT_BINARY_DIR}/gen/mcu_calibration.hpp)
add_custom_command(
  OUTPUT ${_cal_hpp}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_CURRENT_BINARY_DIR}/gen
  COMMAND ${BRACELET_PYTHON3} ${CMAKE_SOURCE_DIR}/toolchain/calibration_header.py
          --upper-arm ${_cal_json} ${_cal_hpp}
  DEPENDS ${_cal_json} ${CMAKE_SOURCE_DIR}/toolchain/calibration_header.py)
bracelet_add_test(test_calibration_mcu_header SOURCES test_mcu_header.cpp ${_cal_hpp}
                  LIBS bracelet_hosted)
target_include_directories(test_calibration_mcu_header PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/gen)
# Its refusals name the file and the field.
add_test(NAME CalibrationHeader.RefusesABadFile
         COMMAND ${BRACELET_PYTHON3} ${CMAKE_SOURCE_DIR}/toolchain/calibration_header.py
                 --upper-arm ${CMAKE_SOURCE_DIR}/tests/data/imu_node_traces.md out.hpp)
set_tests_properties(CalibrationHeader.RefusesABadFile PROPERTIES
                     PASS_REGULAR_EXPRESSION "calibration_header: .*imu_node_traces.md: ")
