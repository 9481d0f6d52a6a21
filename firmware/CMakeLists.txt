add_subdirectory(kernels)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/app/CMakeLists.txt)
  add_subdirectory(app)
endif()
# Code of the hosted targets (the Linux program, host-sim): JSON, the calibration file.
add_subdirectory(hosted)
# Per-target mains: the Linux `bracelet` program and the MCU image (each builds only where it fits).
foreach(_main linux mcu)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${_main}/CMakeLists.txt)
    add_subdirectory(${_main})
  endif()
endforeach()
