# host-sim: a library with all PC-side logic (so tests link it) and the host-sim executable.
# Each subfolder adds its sources with target_sources(bracelet_hostsim PRIVATE ...).
find_package(PkgConfig REQUIRED)
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio)
# zlib for the .mat layout check (io/imu_recording.cpp inflates compressed elements itself).
find_package(ZLIB REQUIRED)

add_library(bracelet_hostsim STATIC)
target_include_directories(bracelet_hostsim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(bracelet_hostsim PUBLIC bracelet_kernels bracelet_hal bracelet_hosted PkgConfig::MATIO ZLIB::ZLIB
                      PRIVATE bracelet_warnings)

# Every subfolder with a CMakeLists.txt adds its sources (io, orient, trace, devices, uwb, sim, ...).
file(GLOB _parts RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*/CMakeLists.txt)
list(SORT _parts)
foreach(f ${_parts})
  get_filename_component(sub ${f} DIRECTORY)
  add_subdirectory(${sub})
endforeach()

add_executable(host-sim main.cpp)
target_link_libraries(host-sim PRIVATE bracelet_hostsim bracelet_warnings)
