// libFuzzer target of one parser (clang: -fsanitize=fuzzer,address,undefined): FUZZ_ENTRY names
// the entry of parser_fuzz.hpp, set per binary by tests/fuzz/CMakeLists.txt (BRACELET_FUZZ).
#include <cstddef>
#include <cstdint>

#include "parser_fuzz.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  (void)bracelet::fuzz::FUZZ_ENTRY(data, size);
  return 0;
}
