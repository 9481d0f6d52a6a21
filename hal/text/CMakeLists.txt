# Text support for what reads files on a Linux host: strict numbers and bounded whole-file reads,
# transparent to compression (zlib, liblzma). Used by the trace replay backend (hal/replay), the
# `bracelet` program's configuration and host-sim. Not built for the MCU.
if(NOT CMAKE_SYSTEM_NAME STREQUAL "Linux")
  return()
endif()
find_package(ZLIB REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LZMA REQUIRED IMPORTED_TARGET liblzma)
add_library(bracelet_hal_text STATIC src/number.cpp src/text_file.cpp)
target_include_directories(bracelet_hal_text PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(bracelet_hal_text PRIVATE ZLIB::ZLIB PkgConfig::LZMA bracelet_warnings)
