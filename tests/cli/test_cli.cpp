// Commands that once took "60abc" for 60, "" for 0 or "-1" for a huge seed: they stop with exit
// code 2 before any work. The parsers themselves (io/cli.hpp names hal/text's) are tested in
// tests/hal/test_hal_text.cpp.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "commands.hpp"
#include "io/cli.hpp"

namespace {

using namespace bracelet::hostsim;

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
  EXPECT_EQ(run(cmd_synth_orient, {"synth-orient", "--out", out, "--rate", "0x64"}), 2);
}

// Sizes that come from the command line are bounded: an error (exit 1) before the allocation.
TEST(Cli, SampleCountsAreBounded) {
  const std::string out = ::testing::TempDir() + "cli_never_written";
  EXPECT_EQ(run(cmd_synth_orient, {"synth-orient", "--out", out, "--seconds", "1e9"}), 1);
  EXPECT_EQ(run(cmd_synth_orient, {"synth-orient", "--out", out, "--rate", "1e12"}), 1);
  EXPECT_EQ(run(cmd_uwb_sim, {"uwb-sim", "--rounds", "200000", "--trace", out}), 1);
}

}  // namespace
