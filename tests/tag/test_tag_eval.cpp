// host-sim eval-tag's parts: the error measure (first 5 s and reference gaps > 0.2 s left out),
// the command's usage errors, and its outputs on a small synthetic folder.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "commands.hpp"
#include "tag/tag_eval.hpp"
#include "tag/tag_recording.hpp"

namespace hs = bracelet::hostsim;
namespace fs = std::filesystem;

namespace {

int run(std::vector<std::string> args) {
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  return hs::cmd_eval_tag(static_cast<int>(argv.size()), argv.data());
}

fs::path tmp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() /
                     ("bracelet_test_tag_eval_" + name + "_" +
                      std::to_string(::testing::UnitTest::GetInstance()->random_seed()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

}  // namespace

TEST(TagEval, RmseLeavesOutTheStartAndTheReferenceGaps) {
  std::vector<hs::TagRefRow> ref;
  for (int i = 0; i <= 200; ++i) {
    if (i > 150 && i < 160) continue;  // a 0.5 s gap from 7.5 s to 8.0 s (0.05 s steps)
    hs::TagRefRow r;
    r.t_s = 100.0 + 0.05 * i;
    r.p_nav_m = Eigen::Vector3d(0.1 * i * 0.05, 0, 1);
    ref.push_back(r);
  }
  std::vector<hs::TagEstimateRow> est;
  for (int i = 0; i < 100; ++i) {
    hs::TagEstimateRow e;
    e.t_s = 100.0 + 0.1 * i;
    const double truth_x = 0.1 * (e.t_s - 100.0);
    // 1 m off during the first 5 s (left out), 3 m in the gap (left out), else 0.3 / 0.4 off.
    const bool gap = e.t_s > 107.5 && e.t_s < 108.0;
    const double off = e.t_s < 105.0 ? 1.0 : (gap ? 3.0 : 0.3);
    e.p_nav_m = Eigen::Vector3d(truth_x + off, 0.0, 1.0 + (gap ? 3.0 : 0.4));
    est.push_back(e);
  }
  const hs::TagRmse r = hs::tag_rmse(est, ref);
  EXPECT_GT(r.n, 40);
  EXPECT_NEAR(r.x, 0.3, 1e-9);
  EXPECT_NEAR(r.y, 0.0, 1e-9);
  EXPECT_NEAR(r.z, 0.4, 1e-9);
  EXPECT_NEAR(r.horizontal, 0.3, 1e-9);
  EXPECT_NEAR(r.d3, 0.5, 1e-9);
}

TEST(TagEval, UsageErrorsAreExitTwo) {
  EXPECT_EQ(run({"eval-tag"}), 2);
  EXPECT_EQ(run({"eval-tag", "dir", "--method", "kalman"}), 2);
  EXPECT_EQ(run({"eval-tag", "dir", "--set", "no_such_param=1"}), 2);
  EXPECT_EQ(run({"eval-tag", "dir", "--set", "acc_noise_m_s2_rthz=0x10"}), 2);
  EXPECT_EQ(run({"eval-tag", "dir", "--out"}), 2);
  EXPECT_EQ(run({"eval-tag", "dir", "--bogus"}), 2);
  EXPECT_EQ(run({"eval-tag", "--help"}), 0);
  EXPECT_EQ(run({"eval-tag", (tmp_dir("missing") / "nothing").string()}), 1);
}

TEST(TagEval, WritesEstimatesAndSummaryOnASyntheticFolder) {
  // A still tag at (2, 1, 1) in the walk1 anchor layout, 10 s of IMU at 80 Hz and bursts at 16 Hz.
  const fs::path d = tmp_dir("synthetic");
  const Eigen::Vector3d a[5] = {
      {0, 0, 0}, {2.61, 2.67, 0}, {5.52, 0.05, 1.86}, {3.12, -2.59, 1.85}, {5.5, 0, 0}};
  const Eigen::Vector3d p(2, 1, 1);
  std::ofstream(d / "anchors.csv")
      << "id,x_m,y_m,z_m\n7475,0,0,0\n9524,2.61,2.67,0\n"
         "10548,5.52,0.05,1.86\n15155,3.12,-2.59,1.85\n20276,5.5,0,0\n";
  {
    std::ofstream f(d / "imu_tag.csv");
    f.precision(12);
    f << "t_s,gx,gy,gz,ax,ay,az\n";
    for (int i = 0; i < 800; ++i) f << 1000.0 + i / 80.0 << ",0,0,0,0,0,9.81\n";
  }
  {
    std::ofstream f(d / "uwb_tag.csv");
    f.precision(12);
    f << "t_s,anchor,range_m\n";
    const int ids[5] = {7475, 9524, 10548, 15155, 20276};
    for (int b = 0; b < 160; ++b)
      for (int k = 0; k < 5; ++k)
        f << 1000.01 + b / 16.0 << "," << ids[k] << "," << (p - a[k]).norm() + (b == 50 ? 4.0 : 0.0)
          << "\n";
  }
  {
    std::ofstream f(d / "reference.csv");
    f.precision(12);
    f << "t_s,x_m,y_m,z_m\n";
    for (int i = 0; i < 500; ++i) f << 1000.0 + i * 0.02 << ",2,1,1\n";
  }
  const fs::path out = d / "out";
  ASSERT_EQ(run({"eval-tag", d.string(), "--out", out.string()}), 0);
  for (const char* f : {"estimate.csv", "uwb.csv", "uwb_robust.csv", "best.csv", "summary.json"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  hs::Json j;
  std::string err;
  ASSERT_TRUE(hs::Json::parse_file((out / "summary.json").string(), j, err)) << err;
  const hs::Json* methods = j.find("methods");
  ASSERT_TRUE(methods != nullptr && methods->is_array());
  ASSERT_EQ(methods->items().size(), 3u);
  for (const hs::Json& m : methods->items()) {
    const hs::Json* r = m.find("rmse_m");
    ASSERT_TRUE(r != nullptr) << m.dump();
    // uwb (no gate) takes the 4 m burst; the others gate it.
    const double bound = m.find("method")->as_string() == "uwb" ? 0.2 : 0.02;
    EXPECT_LT(r->find("3d")->as_number(), bound) << m.dump();
  }
  std::ifstream e(out / "estimate.csv");
  std::string header;
  std::getline(e, header);
  EXPECT_EQ(header, "t_s,x,y,z,qw,qx,qy,qz");
}
