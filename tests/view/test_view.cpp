// host-sim view's data side: reading the run and recording files (and their errors), the frame
// grid, the RMSE, and the page (self-contained, its data block parseable and complete).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "io/json.hpp"
#include "view/view_data.hpp"
#include "view/view_page.hpp"

namespace {

namespace fs = std::filesystem;
using namespace bracelet::hostsim;
using namespace bracelet::hostsim::view;

class ViewFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("bracelet_view_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
            "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "rec");
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    std::ofstream(p) << text;
    return p.string();
  }
  // A tag estimate 1 s long at 10 Hz: x = t, y = 2 t, z = 1 (t from 100 s).
  std::string tag_estimate(const std::string& extra_row = "") {
    std::string s = "t_s,x,y,z,qw,qx,qy,qz\n";
    for (int k = 0; k <= 10; ++k) {
      const double t = 0.1 * k;
      char row[128];
      std::snprintf(row, sizeof row, "%.1f,%.3f,%.3f,1,1,0,0,0\n", 100 + t, t, 2 * t);
      s += row;
    }
    return write("estimate.csv", s + extra_row);
  }
  fs::path dir_;
};

TEST_F(ViewFiles, EstimateHeaderDecidesTheMode) {
  ViewInput in;
  std::string error;
  ASSERT_TRUE(read_view_estimate(tag_estimate(), in, error)) << error;
  EXPECT_EQ(in.mode, ViewMode::kTag);
  EXPECT_EQ(in.estimate.t_s.size(), 11u);
  EXPECT_DOUBLE_EQ(in.estimate.a[10](1), 2.0);
  EXPECT_TRUE(in.estimate.b.empty());

  const std::string arm = write("arm.csv", "t_s,ua_x,ua_y,ua_z,fa_x,fa_y,fa_z\n0,1,2,3,4,5,6\n");
  ASSERT_TRUE(read_view_estimate(arm, in, error)) << error;
  EXPECT_EQ(in.mode, ViewMode::kArm);
  EXPECT_DOUBLE_EQ(in.estimate.b[0](2), 6.0);
}

TEST_F(ViewFiles, BadEstimatesNameTheFileLineAndColumn) {
  ViewInput in;
  std::string error;
  const std::string other = write("e1.csv", "t_s,a,b\n0,1,2\n");
  EXPECT_FALSE(read_view_estimate(other, in, error));
  EXPECT_NE(error.find(other + ":1: neither an arm estimate"), std::string::npos) << error;

  const std::string word =
      write("e2.csv", "t_s,x,y,z,qw,qx,qy,qz\n0,1,2,3,1,0,0,0\n1,1,abc,3,1,0,0,0\n");
  EXPECT_FALSE(read_view_estimate(word, in, error));
  EXPECT_NE(error.find(word + ":3: column 'y': 'abc' is not a number"), std::string::npos) << error;

  // "inf" is no number to the strict CSV reader (hal/text), refused with the file, line and column
  // before the view's own finiteness check sees it.
  const std::string inf = write("e3.csv", "t_s,x,y,z,qw,qx,qy,qz\n0,1,2,inf,1,0,0,0\n");
  EXPECT_FALSE(read_view_estimate(inf, in, error));
  EXPECT_NE(error.find(inf + ":2: column 'z': 'inf' is not a number"), std::string::npos) << error;

  EXPECT_FALSE(read_view_estimate(tag_estimate("0.5,0,0,0,1,0,0,0\n"), in, error));
  EXPECT_NE(error.find(":13: t_s 0.500000 does not increase"), std::string::npos) << error;

  const std::string empty = write("e4.csv", "t_s,x,y,z,qw,qx,qy,qz\n");
  EXPECT_FALSE(read_view_estimate(empty, in, error));
  EXPECT_NE(error.find(empty + ": no rows"), std::string::npos) << error;

  EXPECT_FALSE(read_view_estimate((dir_ / "missing.csv").string(), in, error));
  EXPECT_NE(error.find("missing.csv"), std::string::npos) << error;
}

TEST_F(ViewFiles, TagRecordingAnchorsAndReferenceWithGaps) {
  ViewInput in;
  std::string error;
  ASSERT_TRUE(read_view_estimate(tag_estimate(), in, error)) << error;
  write("rec/anchors.csv", "id,x_m,y_m,z_m\n7475,0,0,0\n20276,4,0,2.5\n");
  // A tracking gap: the row at 100.5 s has no position.
  write("rec/reference.csv",
        "t_s,x_m,y_m,z_m\n100.0,0,0,1\n100.25,0.25,0.5,1\n100.5,,,\n100.75,0.75,1.5,1\n"
        "101.0,1,2,1\n");
  ASSERT_TRUE(read_view_recording((dir_ / "rec").string(), in, error)) << error;
  ASSERT_EQ(in.anchors.size(), 2u);
  EXPECT_EQ(in.anchors[1].id, 20276);
  EXPECT_DOUBLE_EQ(in.anchors[1].p_nav_m(2), 2.5);
  EXPECT_EQ(in.reference.t_s.size(), 4u);  // the gap row left out

  // Rows 0.25 s apart, but 0.5 s across the gap: with a 0.3 s limit no reference there.
  Eigen::Vector3d a, b;
  EXPECT_TRUE(interpolate_track(in.reference, 100.1, 0.3, a, b));
  EXPECT_NEAR(a(0), 0.1, 1e-12);
  EXPECT_NEAR(a(1), 0.2, 1e-12);
  EXPECT_FALSE(interpolate_track(in.reference, 100.1, 0.2, a, b));
  EXPECT_FALSE(interpolate_track(in.reference, 100.5, 0.3, a, b));
  EXPECT_TRUE(interpolate_track(in.reference, 100.5, 0.6, a, b));
  EXPECT_NEAR(a(0), 0.5, 1e-12);
  EXPECT_FALSE(interpolate_track(in.reference, 99.9, 0.3, a, b));
  EXPECT_FALSE(interpolate_track(in.reference, 101.1, 0.3, a, b));

  write("rec/anchors.csv", "id,x_m,y_m,z_m\n70000,0,0,0\n");
  EXPECT_FALSE(read_view_recording((dir_ / "rec").string(), in, error));
  EXPECT_NE(error.find("anchors.csv:2: column 'id': not a 16-bit anchor id"), std::string::npos)
      << error;
  EXPECT_FALSE(read_view_recording((dir_ / "nothere").string(), in, error));
  EXPECT_NE(error.find("nothere: not a directory"), std::string::npos) << error;
}

TEST_F(ViewFiles, FramesHoldTheEstimateAndInterpolateTheReference) {
  ViewInput in;
  std::string error;
  ASSERT_TRUE(read_view_estimate(tag_estimate(), in, error)) << error;
  in.reference.t_s = {100.0, 101.0};
  in.reference.a = {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 1, 1)};
  ViewOptions opt;
  opt.ref_max_gap_s = 2;  // the two reference rows 1 s apart
  opt.rate_hz = 4;        // frames at 0, 0.25, ..., 1 s
  const ViewFrames f = make_frames(in, opt);
  ASSERT_EQ(f.count, 5u);
  EXPECT_DOUBLE_EQ(f.t0_s, 100.0);
  EXPECT_DOUBLE_EQ(f.dt_s, 0.25);
  // 0.25 s: the estimate's row at 0.2 s held, the reference interpolated at 0.2 s (the same
  // instant), not at the frame's 0.25 s.
  EXPECT_NEAR(f.est_a[1](0), 0.2, 1e-12);
  EXPECT_NEAR(f.ref_a[1](0), 0.2, 1e-12);
  EXPECT_NEAR(f.est_a[4](1), 2.0, 1e-12);

  opt.rate_hz = 100;
  opt.max_frames = 3;  // a long run at a lower rate
  const ViewFrames g = make_frames(in, opt);
  EXPECT_EQ(g.count, 3u);
  EXPECT_DOUBLE_EQ(g.dt_s, 0.5);
}

TEST_F(ViewFiles, RmseOfAKnownOffset) {
  ViewInput in;
  in.mode = ViewMode::kArm;
  for (int k = 0; k < 50; ++k) {
    const double t = 0.02 * k;
    in.reference.t_s.push_back(t);
    in.reference.a.emplace_back(t, 0, 1);
    in.reference.b.emplace_back(0, t, 1);
    in.estimate.t_s.push_back(t + 0.01);  // between reference rows
    in.estimate.a.emplace_back(t + 0.01 + 0.01, -0.02, 1.03);
    in.estimate.b.emplace_back(0.05, t + 0.01, 1);
  }
  const ViewRmse r = view_rmse(in, 0.2);
  EXPECT_EQ(r.samples, 49u);  // the last estimate row is after the reference's end
  EXPECT_NEAR(r.a_cm[0], 1.0, 1e-9);
  EXPECT_NEAR(r.a_cm[1], 2.0, 1e-9);
  EXPECT_NEAR(r.a_cm[2], 3.0, 1e-9);
  EXPECT_NEAR(r.b_cm[0], 5.0, 1e-9);
  EXPECT_NEAR(r.b_cm[1], 0.0, 1e-9);
}

TEST_F(ViewFiles, PageIsSelfContainedAndItsDataComplete) {
  ViewInput in;
  std::string error;
  ASSERT_TRUE(read_view_estimate(tag_estimate(), in, error)) << error;
  in.anchors.push_back(ViewAnchor{7475, Eigen::Vector3d(0, 0, 2)});
  ViewOptions opt;
  opt.title = "</script><b>x";
  opt.rate_hz = 10;
  const ViewFrames f = make_frames(in, opt);
  const std::string html = view_page_html(in, f, view_rmse(in, 0.2), opt);
  EXPECT_EQ(html.find("http"), std::string::npos);
  EXPECT_EQ(html.find("<script src"), std::string::npos);
  EXPECT_NE(html.find(viewer_js()), std::string::npos);
  EXPECT_NE(html.find("&lt;/script&gt;&lt;b&gt;x"), std::string::npos);  // the title escaped

  const std::string data = view_data_json(in, f, view_rmse(in, 0.2), opt);
  EXPECT_EQ(data.find('<'), std::string::npos);
  Json j;
  ASSERT_TRUE(Json::parse(data, "data", j, error)) << error;
  EXPECT_EQ(j.find("mode")->as_string(), "tag");
  EXPECT_DOUBLE_EQ(j.find("frames")->as_number(), 11);
  EXPECT_DOUBLE_EQ(j.find("t0_s")->as_number(), 100.0);
  ASSERT_EQ(j.find("est")->items().size(), 33u);                    // x y z per frame, 0.1 mm
  EXPECT_DOUBLE_EQ(j.find("est")->items()[31].as_number(), 20000);  // y at 1 s: 2 m
  EXPECT_TRUE(j.find("ref")->is_null());
  EXPECT_EQ(j.find("q")->items().size(), 44u);
  EXPECT_DOUBLE_EQ(j.find("q")->items()[0].as_number(), 1000);
  EXPECT_EQ(j.find("rmse_cm"), nullptr);  // no reference, no RMSE
  ASSERT_EQ(j.find("anchors")->items().size(), 1u);
  EXPECT_DOUBLE_EQ(j.find("anchors")->items()[0].find("id")->as_number(), 7475);
}

TEST_F(ViewFiles, FramesWithoutAValueAreNull) {
  ViewInput in;
  std::string error;
  ASSERT_TRUE(read_view_estimate(
      write("e.csv", "t_s,x,y,z,qw,qx,qy,qz\n0,,,,,,,\n1,1,2,3,1,0,0,0\n"), in, error))
      << error;
  ViewOptions opt;
  opt.rate_hz = 1;
  const ViewFrames f = make_frames(in, opt);
  const std::string data = view_data_json(in, f, view_rmse(in, 0.2), opt);
  EXPECT_NE(data.find("\"est\":[null,null,null,10000,20000,30000]"), std::string::npos) << data;
}

}  // namespace
