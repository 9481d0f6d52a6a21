# HAL interfaces (header-only) and their backends. Backends are separate libraries chosen at link time.
add_library(bracelet_hal INTERFACE)
add_library(bracelet::hal ALIAS bracelet_hal)
target_include_directories(bracelet_hal INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)

# Backends: linux/ (spidev, i2c-dev, libgpiod), usb/ (libusb bridges), mcu/ ... each a library.
file(GLOB _backends RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*/CMakeLists.txt)
list(SORT _backends)
foreach(f ${_backends})
  get_filename_component(sub ${f} DIRECTORY)
  add_subdirectory(${sub})
endforeach()
