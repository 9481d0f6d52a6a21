// The anchor geometry check (kernels/uwb_geometry.hpp) and host-sim's use of it
// (uwb/anchor_check.hpp): spreads against sets with a known answer, each class, and the three
// rcv_uwb sequences' anchors.
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "bracelet/kernels/uwb_geometry.hpp"
#include "uwb/anchor_check.hpp"

namespace {

using bracelet::kernels::uwb_anchor_geometry;
using bracelet::kernels::UwbGeometry;
using bracelet::kernels::Vec3;

template <typename T>
bracelet::kernels::UwbGeometryResult<T> check(const std::vector<Vec3<T>>& a) {
  return uwb_anchor_geometry<T>(a.data(), static_cast<int>(a.size()));
}

TEST(UwbGeometry, SpreadsOfASquareAndACube) {
  // (+-1, +-1, 0): scatter diag(1, 1, 0), spreads 1, 1, 0, normal +-z.
  const auto sq = check<double>({{1, 1, 0}, {-1, 1, 0}, {-1, -1, 0}, {1, -1, 0}});
  EXPECT_EQ(sq.status, UwbGeometry::kCoplanar);
  EXPECT_NEAR(sq.spread_m[0], 1.0, 1e-12);
  EXPECT_NEAR(sq.spread_m[1], 1.0, 1e-12);
  EXPECT_NEAR(sq.spread_m[2], 0.0, 1e-7);  // the square root of a rounding error
  EXPECT_NEAR(std::abs(sq.plane_normal_nav.z()), 1.0, 1e-12);
  // The bundled motions' anchors: (0,0,.5) (3,3,.5) (3,0,2.5) (0,3,2.5): spreads 1.5, 1.5, 1.
  const auto m = check<double>({{0, 0, 0.5}, {3, 3, 0.5}, {3, 0, 2.5}, {0, 3, 2.5}});
  EXPECT_EQ(m.status, UwbGeometry::kOk);
  EXPECT_NEAR(m.spread_m[0], 1.5, 1e-12);
  EXPECT_NEAR(m.spread_m[1], 1.5, 1e-12);
  EXPECT_NEAR(m.spread_m[2], 1.0, 1e-12);
}

TEST(UwbGeometry, EachDegenerateClassAndTheirThresholds) {
  EXPECT_EQ(check<double>({{1, 1, 1}, {1, 1, 1}, {1, 1, 1}, {1, 1, 1}}).status,
            UwbGeometry::kCoincident);
  EXPECT_EQ(check<double>({{1, 1, 1}, {1.005, 1, 1}, {1, 1.005, 1}, {1, 1, 1.005}}).status,
            UwbGeometry::kCoincident);  // within a centimetre of one point
  EXPECT_EQ(check<double>({{0, 0, 1}, {1, 0, 1}, {2, 0, 1}, {3, 0, 1}}).status,
            UwbGeometry::kCollinear);
  EXPECT_EQ(check<double>({{0, 0, 0}, {3, 0, 0}}).status, UwbGeometry::kCollinear);
  EXPECT_EQ(check<double>({{2, 2, 2}}).status, UwbGeometry::kCoincident);
  EXPECT_EQ(check<double>({{0, 0, 1}, {3, 0, 1}, {3, 3, 1}, {0, 3, 1.15}}).status,
            UwbGeometry::kCoplanar);  // 0.065 m RMS off the plane: under 0.1 m
  EXPECT_EQ(check<double>({{0, 0, 1}, {3, 0, 1}, {3, 3, 1}, {0, 3, 1.5}}).status, UwbGeometry::kOk);
  const double nan = std::nan("");
  EXPECT_EQ(check<double>({{0, 0, 1}, {3, nan, 1}, {3, 3, 1}}).status, UwbGeometry::kInvalid);
  EXPECT_EQ(uwb_anchor_geometry<double>(nullptr, 0).status, UwbGeometry::kInvalid);
}

TEST(UwbGeometry, DoesNotDependOnWhereOrHowTheSetLies) {
  // A line along a random direction, 1 km from the origin, with 2 mm of noise: still collinear;
  // the same turned square: coplanar; float gives the same classes.
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0.0, 0.002);
  const Eigen::Matrix3d r = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).matrix();
  const Eigen::Vector3d o(1000, -400, 30);
  std::vector<Vec3<double>> line, square;
  std::vector<Vec3<float>> square_f;
  for (int k = 0; k < 6; ++k) {
    line.push_back(o + r * Eigen::Vector3d(k, n(rng), n(rng)));
    square.push_back(o + r * Eigen::Vector3d(k % 2 ? 2 : -2, k < 3 ? 2 : -2, n(rng)));
    square_f.push_back((square.back() - o).cast<float>());
  }
  EXPECT_EQ(check<double>(line).status, UwbGeometry::kCollinear);
  const auto sq = check<double>(square);
  EXPECT_EQ(sq.status, UwbGeometry::kCoplanar);
  EXPECT_NEAR(std::abs(sq.plane_normal_nav.dot(r.col(2))), 1.0, 1e-4);
  EXPECT_EQ(check<float>(square_f).status, UwbGeometry::kCoplanar);
}

TEST(AnchorCheck, MessagesNameTheFileAndTheClass) {
  std::string msg;
  using bracelet::hostsim::AnchorVerdict;
  EXPECT_EQ(bracelet::hostsim::anchor_geometry_verdict({{0, 0, 1}, {1, 0, 1}, {2, 0, 1}, {3, 0, 1}},
                                                       "a/anchors.csv", msg),
            AnchorVerdict::kError);
  EXPECT_EQ(msg.rfind("a/anchors.csv: anchors collinear (RMS spread 1.12 m along their main "
                      "axis, 0 m off their best line, 0 m off their best plane): a tag cannot be "
                      "localised",
                      0),
            0u)
      << msg;
  EXPECT_EQ(bracelet::hostsim::anchor_geometry_verdict({{0, 0, 1}, {3, 0, 1}, {3, 3, 1}, {0, 3, 1}},
                                                       "b/anchors.csv", msg),
            AnchorVerdict::kWarning);
  EXPECT_EQ(msg.rfind("b/anchors.csv: anchors coplanar", 0), 0u) << msg;
  EXPECT_NE(msg.find("the height above their plane is unobservable"), std::string::npos) << msg;
  std::string err;
  ::testing::internal::CaptureStderr();
  EXPECT_TRUE(bracelet::hostsim::check_anchor_geometry({{0, 0, 1}, {3, 0, 1}, {3, 3, 1}, {0, 3, 1}},
                                                       "b/anchors.csv", err));
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "warning: " + msg + "\n");
  EXPECT_FALSE(bracelet::hostsim::check_anchor_geometry({{1, 1, 1}, {1, 1, 1}}, "c.yaml", err));
  EXPECT_EQ(err.rfind("c.yaml: anchors coincident", 0), 0u) << err;
}

// The real rcv_uwb anchors (anchor.yaml of sequences 1-3): all three within 0.1 m of a plane
// (0.0027, 0.012, 0.090 m); sequence 2 is also only 0.014 m off a line, just above the 0.01 m of
// collinear: warnings, not errors.
TEST(AnchorCheck, TheRcvUwbSequencesAreCoplanarNotCollinear) {
  const std::vector<std::vector<Eigen::Vector3d>> seq = {
      {{0.7276, 0.8092, 0.5682},
       {-0.7303, 0.7695, 0.554},
       {-0.749, -0.735, 0.5735},
       {0.8053, -0.667, 0.5773}},
      {{0.941, 2.334, 1.092}, {0.997, 1.032, 1.064}, {1.072, -0.835, 1.099}, {1.089, -2.51, 1.098}},
      {{-1.986, 1.9, 1.103},
       {-1.929, -2.128, 0.907},
       {1.871, -1.963, 0.761},
       {1.943, 1.985, 0.586}}};
  // (Spreads computed apart, by Jacobi rotations of the same scatter matrices.)
  const double off_line[3] = {0.742221, 0.0142464, 1.92466};
  const double off_plane[3] = {0.00268352, 0.0122735, 0.0895703};
  for (int k = 0; k < 3; ++k) {
    const auto g = uwb_anchor_geometry<double>(seq[k].data(), 4);
    EXPECT_EQ(g.status, UwbGeometry::kCoplanar) << k + 1;
    EXPECT_NEAR(g.spread_m[1], off_line[k], 1e-5 * off_line[k]) << k + 1;
    EXPECT_NEAR(g.spread_m[2], off_plane[k], 1e-5 * off_plane[k]) << k + 1;
  }
}

}  // namespace
