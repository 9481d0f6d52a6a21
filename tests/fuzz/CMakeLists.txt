# Fuzzing of the DS-TWR frame parser.
# - test_fuzz_corpus (always): replays corpus/twr_frame through the fuzz entry point.
# - fuzz_twr_frame (clang only): the libFuzzer target; run tests/fuzz/run_fuzz.sh (any compiler).
bracelet_add_test(test_fuzz_corpus
  SOURCES test_fuzz_corpus.cpp
  LIBS bracelet_dw1000)

if(CMAKE_CXX_COMPILER_ID MATCHES "Clang" AND NOT BRACELET_SANITIZE)
  add_executable(fuzz_twr_frame fuzz_twr_frame.cpp)
  target_compile_options(fuzz_twr_frame PRIVATE -fsanitize=fuzzer,address,undefined -g)
  target_link_options(fuzz_twr_frame PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(fuzz_twr_frame PRIVATE bracelet_dw1000 bracelet_warnings)
endif()
