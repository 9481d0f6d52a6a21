# USB-to-SPI (CP2130) and USB-to-I2C (MCP2221A) bridges on libusb-1.0 (found with pkg-config).
# A PC or a Linux SBC only (libusb needs an OS).
if(NOT CMAKE_SYSTEM_NAME STREQUAL "Linux")
  return()
endif()
find_package(PkgConfig)
if(PKG_CONFIG_FOUND)
  pkg_check_modules(LIBUSB IMPORTED_TARGET libusb-1.0)
endif()
if(NOT LIBUSB_FOUND)
  message(STATUS "hal/usb: libusb-1.0 not found (pkg-config libusb-1.0): USB bridges not built")
  return()
endif()
add_library(bracelet_hal_usb STATIC src/usb_bridges.cpp)
add_library(bracelet::hal_usb ALIAS bracelet_hal_usb)
target_include_directories(bracelet_hal_usb PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(bracelet_hal_usb PUBLIC bracelet_hal PRIVATE PkgConfig::LIBUSB
                      bracelet_warnings)
