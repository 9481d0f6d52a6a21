# MCU backend. Two libraries:
#   bracelet_hal_mcu_replay  the packed-trace replay HAL and the text buffer: plain C++ (no heap, no
#                            I/O), built for every target so the host tests check it against
#                            host-sim's replay;
#   bracelet_hal_mcu         startup, vector table, semihosting, cycle counter, no-heap hooks:
#                            arm-none-eabi only. Linker script: ld/mps2.ld (BRACELET_MCU_LD).
add_library(bracelet_hal_mcu_replay STATIC src/packed_replay.cpp src/text.cpp)
target_include_directories(bracelet_hal_mcu_replay PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(bracelet_hal_mcu_replay PUBLIC bracelet_hal PRIVATE bracelet_warnings)

if(CMAKE_SYSTEM_NAME STREQUAL "Generic")
  add_library(bracelet_hal_mcu STATIC src/startup.cpp src/semihosting.cpp)
  target_include_directories(bracelet_hal_mcu PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(bracelet_hal_mcu PUBLIC bracelet_hal_mcu_replay PRIVATE bracelet_warnings)
endif()
