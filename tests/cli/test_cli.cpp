// The strict number parsing of host-sim's options (io/cli.hpp), and commands that once took
// "60abc" for 60, "" for 0 or "-1" for a huge seed: they now stop with exit code 2 before any work.
#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

#include "commands.hpp"
#include "io/cli.hpp"

namespace {

using namespace bracelet::hostsim;

TEST(Cli, NumbersAreTheWholeText) {
  double v = 0;
  EXPECT_TRUE(parse_number("1", v));
  EXPECT_EQ(v, 1.0);
  EXPECT_TRUE(parse_number("-2.5e-3", v));
  EXPECT_EQ(v, -2.5e-3);
  for (const char* bad : {"", " 1", "1 ", "1x", "60abc", "nan", "inf", "1e999", ","}) {
    v = 7.0;
    EXPECT_FALSE(parse_number(bad, v)) << "'" << bad << "'";
    EXPECT_EQ(v, 7.0) << "unchanged on failure: '" << bad << "'";
  }
  EXPECT_FALSE(parse_number(nullptr, v));
}

TEST(Cli, IntegersAndSeeds) {
  long l = 0;
  EXPECT_TRUE(parse_integer("-3", l));
  EXPECT_EQ(l, -3);
  for (const char* bad : {"", "3.0", "1x", " 2", "99999999999999999999"})
    EXPECT_FALSE(parse_integer(bad, l)) << "'" << bad << "'";
  std::uint64_t u = 0;
  EXPECT_TRUE(parse_u64("18446744073709551615", u));
  EXPECT_EQ(u, UINT64_MAX);
  EXPECT_TRUE(parse_u64("0", u));
  EXPECT_EQ(u, 0u);
  for (const char* bad : {"", "-1", "+1", "1.0", " 1", "18446744073709551616"})
    EXPECT_FALSE(parse_u64(bad, u)) << "'" << bad << "'";
}

TEST(Cli, Lists) {
  std::vector<long> out;
  EXPECT_TRUE(parse_u64_list("1,2,13", out));
  EXPECT_EQ(out, (std::vector<long>{1, 2, 13}));
  for (const char* bad : {"", "1,,2", "1,", ",1", "1,-2", "1, 2", "a"})
    EXPECT_FALSE(parse_u64_list(bad, out)) << "'" << bad << "'";
}

int run(int (*cmd)(int, char**), std::vector<std::string> args) {
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  return cmd(static_cast<int>(argv.size()), argv.data());
}

TEST(Cli, CommandsStopOnABadNumber) {
  const std::string out = ::testing::TempDir() + "cli_never_written";
  EXPECT_EQ(run(cmd_synth_orient, {"synth-orient", "--out", out, "--seconds", "60abc"}), 2);
  EXPECT_EQ(run(cmd_synth_orient, {"synth-orient", "--out", out, "--seed", "-1"}), 2);
  EXPECT_EQ(run(cmd_synth_orient, {"synth-orient", "--out", out, "--rate"}), 2);
  EXPECT_EQ(run(cmd_bundle_motions, {"bundle-motions", "--out", out, "--seed", ""}), 2);
  EXPECT_EQ(run(cmd_bundle_motions, {"bundle-motions", "--out", out, "--motions", "1x"}), 2);
  EXPECT_EQ(run(cmd_eval_broad, {"eval-broad", "--rate", "100abc"}), 2);
  EXPECT_EQ(run(cmd_uwb_sim, {"uwb-sim", "--noise", ""}), 2);
  EXPECT_EQ(run(cmd_uwb_sim, {"uwb-sim", "--seed", "-1"}), 2);
  EXPECT_EQ(run(cmd_uwb_sim, {"uwb-sim", "--rounds", "1e12"}), 2);
  EXPECT_EQ(run(cmd_simulate, {"simulate", "--motion", "1", "--seed", "1.5", "--out", out}), 2);
  EXPECT_EQ(run(cmd_eval_fusion, {"eval-fusion", "--simulate", "--seeds", "1,,2"}), 2);
  EXPECT_EQ(run(cmd_eval_fusion, {"eval-fusion", "--simulate", "--set", "acc_sigma=0.1x"}), 2);
}

}  // namespace
