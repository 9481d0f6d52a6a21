// Replays the committed fuzz corpora (tests/fuzz/corpus/<target>) through the same entry points as
// the libFuzzer targets, plus truncations and single-bit flips of each file, so the regular suite
// (and its ASan/UBSan build) exercises every parser of outside input on them. Files named ok_*
// must be accepted, all others rejected (the inputs the fuzzers found are kept under their
// verdict's name).
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "parser_fuzz.hpp"
#include "twr_frame_fuzz.hpp"

namespace {

namespace fs = std::filesystem;

std::vector<fs::path> corpus(const char* target = "twr_frame") {
  std::vector<fs::path> files;
  const fs::path dir = fs::path(BRACELET_SOURCE_DIR) / "tests/fuzz/corpus" / target;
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

struct Parser {
  const char* name;
  bool (*entry)(const std::uint8_t*, std::size_t);
};
const Parser kParsers[] = {
    {"trace", bracelet::fuzz::fuzz_trace},
    {"csv", bracelet::fuzz::fuzz_csv},
    {"json", bracelet::fuzz::fuzz_json},
    {"mat", bracelet::fuzz::fuzz_mat},
    {"rcv_uwb", bracelet::fuzz::fuzz_rcv_uwb},
    {"recording", bracelet::fuzz::fuzz_recording},
    {"config", bracelet::fuzz::fuzz_config},
    {"tag_recording", bracelet::fuzz::fuzz_tag_recording},
};

class ParserCorpus : public ::testing::TestWithParam<Parser> {};

TEST_P(ParserCorpus, VerdictsMatchTheFileNames) {
  const auto files = corpus(GetParam().name);
  ASSERT_GE(files.size(), 4u) << GetParam().name;
  int ok = 0;
  for (const fs::path& p : files) {
    const auto bytes = read(p);
    const bool ok_name = p.filename().string().rfind("ok_", 0) == 0;
    ok += ok_name;
    EXPECT_EQ(GetParam().entry(bytes.data(), bytes.size()), ok_name) << p;
  }
  EXPECT_GE(ok, 2) << "accepted seeds, for the fuzzer to start from";
}

// Cuts at up to 64 places and flips of up to 256 single bits per file: never a crash, a hang or a
// refusal without a message (the entries trap on that); some flips still parse.
TEST_P(ParserCorpus, TruncationsAndBitFlipsNeverCrash) {
  std::size_t runs = 0;
  for (const fs::path& p : corpus(GetParam().name)) {
    const auto bytes = read(p);
    const std::size_t cuts = std::min<std::size_t>(bytes.size(), 64);
    for (std::size_t k = 0; k < cuts; ++k) {
      const std::size_t n = bytes.size() * k / cuts;
      std::vector<std::uint8_t> cut(bytes.begin(), bytes.begin() + static_cast<long>(n));
      (void)GetParam().entry(cut.data(), cut.size());
      ++runs;
    }
    const std::size_t bits = bytes.size() * 8, flips = std::min<std::size_t>(bits, 256);
    for (std::size_t k = 0; k < flips; ++k) {
      const std::size_t i = (bits * k / flips + 7 * k) % bits;
      auto flipped = bytes;
      flipped[i / 8] = static_cast<std::uint8_t>(flipped[i / 8] ^ (1u << (i % 8)));
      (void)GetParam().entry(flipped.data(), flipped.size());
      ++runs;
    }
  }
  EXPECT_GT(runs, 500u);
}

INSTANTIATE_TEST_SUITE_P(Parsers, ParserCorpus, ::testing::ValuesIn(kParsers),
                         [](const ::testing::TestParamInfo<Parser>& i) {
                           return std::string(i.param.name);
                         });

}  // namespace
