// The paper's Madgwick on the real BROAD trials (read in place from ../shared/data/broad).
// Reference figures: a double-precision version written from the paper's equations gives
// 4.90 deg (Euler) and 4.95 deg (RK4) mean total RMSE at beta 0.08 over the 20 trials; a correct
// implementation lands within 0.25 deg. float and fixed point stay within 0.2 deg of double per
// trial.
#include <gtest/gtest.h>

#include <dirent.h>

#include <algorithm>
#include <string>
#include <vector>

#include "io/imu_recording.hpp"
#include "orient/broad_error.hpp"
#include "orient/run_orientation.hpp"

namespace {

using namespace bracelet::hostsim;

std::vector<std::string> broad_trials() {
  std::vector<std::string> out;
  const std::string dir = std::string(BRACELET_SHARED_DATA) + "/broad";
  if (DIR* d = opendir(dir.c_str())) {
    while (dirent* e = readdir(d)) {
      const std::string n = e->d_name;
      if (n.size() > 4 && n.compare(n.size() - 4, 4, ".mat") == 0) out.push_back(dir + "/" + n);
    }
    closedir(d);
  }
  std::sort(out.begin(), out.end());
  return out;
}

double total_rmse(const ImuRecording& rec, FilterKind f, ScalarKind s, double beta) {
  OrientOptions o;
  o.filter = f;
  o.scalar = s;
  o.beta_rad_s = beta;
  const OrientResult r = run_orientation(rec, o);
  EXPECT_TRUE(r.initialised);
  for (const auto& q : r.q_nav_body) {
    if (!q.allFinite()) {
      ADD_FAILURE() << rec.name << ": NaN in the " << to_string(s) << " estimate";
      break;
    }
  }
  return broad_rmse(r.q_nav_body, rec).total_deg;
}

TEST(BroadMadgwick, MeanTotalRmseMatchesThePaperFaithfulReference) {
  const std::vector<std::string> trials = broad_trials();
  if (trials.empty()) GTEST_SKIP() << "no BROAD data at " << BRACELET_SHARED_DATA;
  ASSERT_EQ(trials.size(), 20u);
  double euler = 0, rk4 = 0;
  for (const std::string& p : trials) {
    ImuRecording rec;
    std::string err;
    ASSERT_TRUE(load_imu_recording(p, rec, err)) << err;
    ASSERT_TRUE(rec.has_reference());
    const double ed = total_rmse(rec, FilterKind::kMadgwickEuler, ScalarKind::kDouble, 0.08);
    const double rd = total_rmse(rec, FilterKind::kMadgwickRk4, ScalarKind::kDouble, 0.08);
    euler += ed / 20;
    rk4 += rd / 20;
    // Float and fixed point on every trial, both integrations.
    EXPECT_NEAR(total_rmse(rec, FilterKind::kMadgwickEuler, ScalarKind::kFloat, 0.08), ed, 0.2)
        << p;
    EXPECT_NEAR(total_rmse(rec, FilterKind::kMadgwickEuler, ScalarKind::kFixed, 0.08), ed, 0.2)
        << p;
    EXPECT_NEAR(total_rmse(rec, FilterKind::kMadgwickRk4, ScalarKind::kFloat, 0.08), rd, 0.2) << p;
    EXPECT_NEAR(total_rmse(rec, FilterKind::kMadgwickRk4, ScalarKind::kFixed, 0.08), rd, 0.2) << p;
  }
  EXPECT_NEAR(euler, 4.90, 0.25);
  EXPECT_NEAR(rk4, 4.95, 0.25);
}

}  // namespace
