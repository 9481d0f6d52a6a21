# Drivers, written only against hal/ interfaces. Every subfolder with a CMakeLists.txt is one driver.
file(GLOB _drivers RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*/CMakeLists.txt)
list(SORT _drivers)
foreach(f ${_drivers})
  get_filename_component(sub ${f} DIRECTORY)
  add_subdirectory(${sub})
endforeach()
