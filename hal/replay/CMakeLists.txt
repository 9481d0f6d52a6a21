# The bus-traffic trace (TRACE_FORMAT.md): its reader and writer, and the replay backend that serves
# a trace back through the HAL interfaces. Used by host-sim and by `bracelet --replay`. Linux hosts
# only (the MCU has its packed replay, hal/mcu).
if(NOT CMAKE_SYSTEM_NAME STREQUAL "Linux")
  return()
endif()
add_library(bracelet_hal_replay STATIC src/trace.cpp src/replay.cpp)
target_include_directories(bracelet_hal_replay PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(bracelet_hal_replay PUBLIC bracelet_hal bracelet_hal_text PRIVATE bracelet_warnings)
