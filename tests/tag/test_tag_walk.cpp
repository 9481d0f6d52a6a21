// The real-data regression of the tag mode on isas_walk/walk1 (../shared/data; skipped when
// absent): each method's RMSE within a tolerance just above what `host-sim eval-tag` measures
// (host-sim/tag/README.md). A bound is a regression guard, not a target.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include "tag/tag_eval.hpp"
#include "tag/tag_recording.hpp"

namespace hs = bracelet::hostsim;

namespace {

const std::string kWalk = std::string(BRACELET_SHARED_DATA) + "/isas_walk/walk1";

bool load(hs::TagRecording& rec) {
  if (!std::filesystem::exists(kWalk + "/uwb_tag.csv")) return false;
  std::string err;
  EXPECT_TRUE(hs::read_tag_recording(kWalk, rec, err)) << err;
  return true;
}

void print(const char* m, const hs::TagRmse& r) {
  std::printf("walk1 %-10s RMSE x %.4f y %.4f z %.4f horizontal %.4f 3D %.4f m (%d rows)\n", m, r.x,
              r.y, r.z, r.horizontal, r.d3, r.n);
}

}  // namespace

TEST(TagWalk1, MethodsWithinTheirMeasuredBounds) {
  hs::TagRecording rec;
  if (!load(rec)) GTEST_SKIP() << kWalk << " is absent";
  ASSERT_TRUE(rec.has_reference);
  const hs::TagRunOptions opt;
  hs::TagRunStats st;
  // Measured (host-sim eval-tag): uwb 0.4827 / 0.3974, uwb_robust 0.2375 / 0.1388,
  // best 0.2093 / 0.1265 (3D / horizontal).
  const hs::TagRmse uwb = hs::tag_rmse(hs::run_tag_uwb_paper(rec, opt, st), rec.reference);
  print("uwb", uwb);
  EXPECT_LT(uwb.d3, 0.495);
  EXPECT_LT(uwb.horizontal, 0.41);
  const hs::TagRmse rob = hs::tag_rmse(hs::run_tag_uwb_robust(rec, opt, st), rec.reference);
  print("uwb_robust", rob);
  EXPECT_LT(rob.d3, 0.245);
  EXPECT_LT(rob.horizontal, 0.145);
  const auto best_rows = hs::run_tag_best(rec, opt, st);
  const hs::TagRmse best = hs::tag_rmse(best_rows, rec.reference);
  print("best", best);
  EXPECT_LT(best.d3, 0.215);
  EXPECT_LT(best.horizontal, 0.13);
  EXPECT_LT(best.d3, rob.d3);
  // walk1's anchor frame is the mirror image of the room for the IMU (host-sim/tag/README.md).
  EXPECT_EQ(st.gravity_sign, -1);
  EXPECT_GT(best.n, 4000);  // one row per IMU sample after the first 5 s
  for (const hs::TagEstimateRow& r : best_rows) {
    ASSERT_TRUE(r.p_nav_m.allFinite() && r.q_nav_body.allFinite());
    ASSERT_NEAR(r.q_nav_body.norm(), 1.0, 1e-6);
  }
}

TEST(TagWalk1, OracleBiasesLowerTheRangeOnlyError) {
  hs::TagRecording rec;
  if (!load(rec)) GTEST_SKIP() << kWalk << " is absent";
  ASSERT_TRUE(rec.has_range_bias);
  hs::TagRunOptions opt;
  opt.oracle_bias = true;
  hs::TagRunStats st;
  // Measured: 0.1912 / 0.1037 (the data README's 0.19 / 0.10 with the true biases).
  const hs::TagRmse rob = hs::tag_rmse(hs::run_tag_uwb_robust(rec, opt, st), rec.reference);
  print("uwb_robust (oracle biases)", rob);
  EXPECT_LT(rob.d3, 0.20);
  EXPECT_LT(rob.horizontal, 0.11);
}
