# Linux SBC backends: spidev, i2c-dev, libgpiod (1.6 API, found with pkg-config), clock_gettime;
# the UDP output link.
if(NOT CMAKE_SYSTEM_NAME STREQUAL "Linux")
  return()
endif()
# The UDP output link needs nothing but the C library: built on every Linux.
add_library(bracelet_hal_udp STATIC src/udp_link.cpp)
target_include_directories(bracelet_hal_udp PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(bracelet_hal_udp PUBLIC bracelet_hal PRIVATE bracelet_warnings)
find_package(PkgConfig)
if(PKG_CONFIG_FOUND)
  pkg_check_modules(LIBGPIOD IMPORTED_TARGET libgpiod)
endif()
if(NOT LIBGPIOD_FOUND)
  message(STATUS "hal/linux: libgpiod not found (pkg-config libgpiod): Linux backends not built")
  return()
endif()
add_library(bracelet_hal_linux STATIC src/linux_hal.cpp)
add_library(bracelet::hal_linux ALIAS bracelet_hal_linux)
target_include_directories(bracelet_hal_linux PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(bracelet_hal_linux PUBLIC bracelet_hal PRIVATE PkgConfig::LIBGPIOD
                      bracelet_warnings)
