// hal/text: strict numbers (the whole text, decimal, finite; no hex, no octal, no words) and
// bounded whole-file reads (a file or what it decompresses to past the limit is an error naming
// the path, plain, gzip and xz alike).
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "bracelet/hal/text/number.hpp"
#include "bracelet/hal/text/text_file.hpp"

namespace {

using namespace bracelet::hal::text;

TEST(TextNumber, DecimalNumbersAreTheWholeText) {
  double v = 0;
  const std::pair<const char*, double> good[] = {
      {"1", 1.0},   {"-2.5e-3", -2.5e-3}, {"+0.25", 0.25}, {".5", 0.5},   {"5.", 5.0},
      {"007", 7.0}, {"1E3", 1000.0},      {"-0", -0.0},    {"1e+2", 100}, {"0.000", 0.0}};
  for (const auto& [s, want] : good) {
    ASSERT_TRUE(parse_number(s, v)) << "'" << s << "'";
    EXPECT_EQ(v, want) << "'" << s << "'";
  }
  for (const char* bad : {"",          " 1",    "1 ", "1x",   "60abc",  "nan",   "NaN", "inf",
                          "-infinity", "1e999", ",",  "0x10", "0x1p-6", "-0x1",  "1e",  "1e+",
                          ".",         "-",     "+",  "1..2", "--1",    "1e5.5", "1,5", "\t1"}) {
    v = 7.0;
    EXPECT_FALSE(parse_number(bad, v)) << "'" << bad << "'";
    EXPECT_EQ(v, 7.0) << "unchanged on failure: '" << bad << "'";
  }
  EXPECT_FALSE(parse_number(nullptr, v));
}

TEST(TextNumber, IntegersSeedsAndLists) {
  long l = 0;
  EXPECT_TRUE(parse_integer("-3", l));
  EXPECT_EQ(l, -3);
  EXPECT_TRUE(parse_integer("+4", l));
  EXPECT_EQ(l, 4);
  for (const char* bad : {"", "3.0", "1x", " 2", "99999999999999999999", "0x10", "-", "+"})
    EXPECT_FALSE(parse_integer(bad, l)) << "'" << bad << "'";
  std::uint64_t u = 0;
  EXPECT_TRUE(parse_u64("18446744073709551615", u));
  EXPECT_EQ(u, UINT64_MAX);
  for (const char* bad : {"", "-1", "+1", "1.0", " 1", "18446744073709551616", "0x1"})
    EXPECT_FALSE(parse_u64(bad, u)) << "'" << bad << "'";
  std::vector<long> list;
  EXPECT_TRUE(parse_u64_list("1,2,13", list));
  EXPECT_EQ(list, (std::vector<long>{1, 2, 13}));
  for (const char* bad : {"", "1,,2", "1,", ",1", "1,-2", "1, 2", "a"})
    EXPECT_FALSE(parse_u64_list(bad, list)) << "'" << bad << "'";
}

TEST(TextNumber, DecimalOrHexWithoutLeadingZeros) {
  std::uint64_t u = 0;
  const std::pair<const char*, std::uint64_t> good[] = {
      {"0", 0}, {"17", 17}, {"0x11", 17}, {"0X0A01", 0x0A01}, {"0xffff", 0xffff}, {"1023", 1023}};
  for (const auto& [s, want] : good) {
    ASSERT_TRUE(parse_uint_dec_or_hex(s, 0xffff, u)) << "'" << s << "'";
    EXPECT_EQ(u, want) << "'" << s << "'";
  }
  // "017" is 15 to strtoul(base 0) and 17 to a reader: neither is assumed.
  for (const char* bad :
       {"017", "00", "0x", "0x1g", "-1", "+1", "1.0", " 1", "0x10000", "65536", "0b1", "0x1 "}) {
    u = 9;
    EXPECT_FALSE(parse_uint_dec_or_hex(bad, 0xffff, u)) << "'" << bad << "'";
    EXPECT_EQ(u, 9u);
  }
}

std::string temp(const std::string& name) {
  return ::testing::TempDir() + "hal_text_" + name;
}

TEST(TextFile, ReadsUpToTheLimitAndRefusesMore) {
  const std::string text(10000, 'x');
  for (const char* ext : {".txt", ".gz", ".xz"}) {
    SCOPED_TRACE(ext);
    const std::string path = temp(std::string("limit") + ext);
    std::string err, back;
    ASSERT_TRUE(write_text_file(path, text, err)) << err;
    ASSERT_TRUE(read_text_file(path, back, err, text.size())) << err;
    EXPECT_EQ(back, text);
    EXPECT_FALSE(read_text_file(path, back, err, text.size() - 1));
    EXPECT_NE(err.find(path + ": more than 9999 bytes"), std::string::npos) << err;
    EXPECT_EQ(std::string(ext) == ".txt", err.find("after decompression") == std::string::npos)
        << err;
    EXPECT_TRUE(back.empty());
  }
}

TEST(TextFile, AnEndlessDeviceStopsAtTheLimit) {
  std::string out, err;
  EXPECT_FALSE(read_text_file("/dev/zero", out, err, 1 << 20));
  EXPECT_NE(err.find("/dev/zero: more than 1048576 bytes"), std::string::npos) << err;
}

TEST(TextFile, MissingAndCorruptFilesNameThePath) {
  std::string out, err;
  EXPECT_FALSE(read_text_file("/nonexistent/x.csv", out, err));
  EXPECT_NE(err.find("/nonexistent/x.csv: cannot open"), std::string::npos) << err;
  const std::string path = temp("corrupt.xz");
  std::FILE* f = std::fopen(path.c_str(), "wb");
  ASSERT_NE(f, nullptr);
  std::fputs("not xz at all", f);
  std::fclose(f);
  EXPECT_FALSE(read_text_file(path, out, err));
  EXPECT_NE(err.find(path + ": not a valid .xz file"), std::string::npos) << err;
}

}  // namespace
