// Replays the committed fuzz corpus (tests/fuzz/corpus/twr_frame) through the same entry point as
// the libFuzzer target, plus every truncation and single-bit flip of each file, so the regular
// suite (and its ASan/UBSan build) exercises the parser on them. Files named ok_* must be accepted,
// all others rejected.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "twr_frame_fuzz.hpp"

namespace {

namespace fs = std::filesystem;

std::vector<fs::path> corpus() {
  std::vector<fs::path> files;
  const fs::path dir = fs::path(BRACELET_SOURCE_DIR) / "tests/fuzz/corpus/twr_frame";
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.is_regular_file()) files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

std::vector<std::uint8_t> read(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

TEST(FuzzCorpus, VerdictsMatchTheFileNames) {
  const auto files = corpus();
  ASSERT_GE(files.size(), 10u);
  for (const fs::path& p : files) {
    const auto bytes = read(p);
    const auto r = bracelet::fuzz::fuzz_twr_frame(bytes.data(), bytes.size());
    const bool ok_name = p.filename().string().rfind("ok_", 0) == 0;
    EXPECT_EQ(r == bracelet::dw1000::Reject::kNone, ok_name)
        << p.filename() << ": " << bracelet::dw1000::to_string(r);
  }
}

TEST(FuzzCorpus, TruncationsAndBitFlipsNeverCrash) {
  std::size_t accepted = 0, total = 0;
  for (const fs::path& p : corpus()) {
    const auto bytes = read(p);
    for (std::size_t n = 0; n <= bytes.size(); ++n) {
      // A copy of exactly n octets, so ASan sees any read past the end.
      std::vector<std::uint8_t> cut(bytes.begin(), bytes.begin() + static_cast<long>(n));
      accepted +=
          bracelet::fuzz::fuzz_twr_frame(cut.data(), cut.size()) == bracelet::dw1000::Reject::kNone;
      ++total;
    }
    for (std::size_t i = 0; i < bytes.size() * 8; ++i) {
      auto flipped = bytes;
      flipped[i / 8] = static_cast<std::uint8_t>(flipped[i / 8] ^ (1u << (i % 8)));
      accepted += bracelet::fuzz::fuzz_twr_frame(flipped.data(), flipped.size()) ==
                  bracelet::dw1000::Reject::kNone;
      ++total;
    }
  }
  // A truncated frame is never accepted; most flips are rejected (some hit sequence numbers or
  // timestamps and stay valid).
  EXPECT_GT(total, 1000u);
  EXPECT_LT(accepted, total / 4);
}

}  // namespace
