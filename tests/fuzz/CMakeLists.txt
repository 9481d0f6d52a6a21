# Fuzzing of every parser of outside input (tests/fuzz/README.md).
# - test_fuzz_corpus (always, any compiler): replays every committed corpus (corpus/<target>/)
#   through the entry points the libFuzzer targets call (parser_fuzz.hpp, twr_frame_fuzz.hpp).
# - fuzz_<target> (BRACELET_FUZZ=ON, clang): the libFuzzer binaries, built from the parsers'
#   sources only (no host-sim library, no node loop); tests/fuzz/run_fuzz.sh configures such a
#   build in its own directory and runs each target for a bounded time.
set(_parser_sources
  ${CMAKE_SOURCE_DIR}/host-sim/io/csv.cpp
  ${CMAKE_SOURCE_DIR}/host-sim/io/imu_recording.cpp
  ${CMAKE_SOURCE_DIR}/host-sim/uwb/rcv_data.cpp
  ${CMAKE_SOURCE_DIR}/host-sim/uwb/anchor_check.cpp
  ${CMAKE_SOURCE_DIR}/host-sim/sim/recording.cpp
  ${CMAKE_SOURCE_DIR}/host-sim/tag/tag_recording.cpp
  ${CMAKE_SOURCE_DIR}/firmware/hosted/json.cpp
  ${CMAKE_SOURCE_DIR}/firmware/hosted/record_json.cpp
  ${CMAKE_SOURCE_DIR}/firmware/linux/config.cpp
  ${CMAKE_SOURCE_DIR}/firmware/app/src/arm_method.cpp)

if(NOT TARGET bracelet_hostsim OR NOT TARGET bracelet_linux_node)
  message(STATUS "tests/fuzz: needs host-sim and the Linux program's library; not built")
  return()
endif()
bracelet_add_test(test_fuzz_corpus
  SOURCES test_fuzz_corpus.cpp parser_fuzz.cpp
  LIBS bracelet_dw1000 bracelet_hostsim bracelet_linux_node)

option(BRACELET_FUZZ "Build the libFuzzer targets (clang; tests/fuzz/run_fuzz.sh)" OFF)
if(BRACELET_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "BRACELET_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++-14")
  endif()
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(FUZZ_MATIO REQUIRED IMPORTED_TARGET matio)
  # The parsers, compiled once; every fuzz binary links them and its own entry.
  add_library(bracelet_fuzz_parsers STATIC ${_parser_sources} parser_fuzz.cpp)
  target_include_directories(bracelet_fuzz_parsers PUBLIC
    ${CMAKE_SOURCE_DIR}/host-sim ${CMAKE_SOURCE_DIR}/firmware/linux/include
    ${CMAKE_SOURCE_DIR}/firmware/app/include ${CMAKE_SOURCE_DIR}/firmware/hosted/include)
  target_link_libraries(bracelet_fuzz_parsers PUBLIC bracelet_hal_replay bracelet_hal_text
                        bracelet_mpu9250 bracelet_dw1000 bracelet_kernels PkgConfig::FUZZ_MATIO)
  add_custom_target(fuzz_all)
  foreach(t trace csv json mat rcv_uwb recording config tag_recording)
    add_executable(fuzz_${t} fuzz_main.cpp)
    target_compile_definitions(fuzz_${t} PRIVATE FUZZ_ENTRY=fuzz_${t})
    target_link_libraries(fuzz_${t} PRIVATE bracelet_fuzz_parsers)
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
    add_dependencies(fuzz_all fuzz_${t})
  endforeach()
  add_executable(fuzz_twr_frame fuzz_twr_frame.cpp)
  target_link_libraries(fuzz_twr_frame PRIVATE bracelet_dw1000)
  target_link_options(fuzz_twr_frame PRIVATE -fsanitize=fuzzer)
  add_dependencies(fuzz_all fuzz_twr_frame)
endif()
