# HAL interfaces (header-only) and their backends. Backends are separate libraries chosen at link time.
add_library(bracelet_hal INTERFACE)
add_library(bracelet::hal ALIAS bracelet_hal)
target_include_directories(bracelet_hal INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
