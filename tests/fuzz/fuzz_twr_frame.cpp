// libFuzzer target for the DS-TWR frame parser (clang: -fsanitize=fuzzer,address,undefined).
// Built by tests/fuzz/CMakeLists.txt when the compiler is clang, or by tests/fuzz/run_fuzz.sh.
#include <cstddef>
#include <cstdint>

#include "twr_frame_fuzz.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  (void)bracelet::fuzz::fuzz_twr_frame(data, size);
  return 0;
}
