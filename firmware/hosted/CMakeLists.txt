# Code for the hosted targets (an OS with files and a heap): the JSON value and the calibration
# file, shared by the Linux program (firmware/linux) and host-sim. Not for the MCU images.
if(CMAKE_SYSTEM_NAME STREQUAL "Generic")
  return()
endif()
add_library(bracelet_hosted STATIC json.cpp calibration_file.cpp record_json.cpp)
add_library(bracelet::hosted ALIAS bracelet_hosted)
target_include_directories(bracelet_hosted PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(bracelet_hosted PUBLIC bracelet_app bracelet_mpu9250 PRIVATE bracelet_hal_text bracelet_warnings)
