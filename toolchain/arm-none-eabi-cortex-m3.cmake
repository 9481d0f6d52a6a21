# Bare-metal Cortex-M3 (no FPU, soft float), Debian's gcc-arm-none-eabi + newlib. The MCU image
# built with it uses the fixed-point loop (firmware/mcu; QEMU board mps2-an385).
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR cortex-m3)
set(CMAKE_C_COMPILER arm-none-eabi-gcc)
set(CMAKE_CXX_COMPILER arm-none-eabi-g++)
set(CMAKE_ASM_COMPILER arm-none-eabi-gcc)
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)
set(BRACELET_MCU_FLAGS "-mcpu=cortex-m3 -mthumb -mfloat-abi=soft")
set(CMAKE_ASM_FLAGS_INIT "${BRACELET_MCU_FLAGS}")
# -DBRACELET_STACK_USAGE=ON: per-function stack frames (.su) and call graphs (.ci) beside the
# objects, for toolchain/footprint.py.
if(BRACELET_STACK_USAGE)
  string(APPEND BRACELET_MCU_FLAGS " -fstack-usage -fcallgraph-info=su")
endif()
set(CMAKE_C_FLAGS_INIT "${BRACELET_MCU_FLAGS} -ffunction-sections -fdata-sections")
set(CMAKE_CXX_FLAGS_INIT
    "${BRACELET_MCU_FLAGS} -ffunction-sections -fdata-sections -fno-exceptions -fno-rtti")
set(CMAKE_EXE_LINKER_FLAGS_INIT "-Wl,--gc-sections --specs=nano.specs")
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)
