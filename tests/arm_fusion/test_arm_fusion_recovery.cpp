// Faults injected into simulated trials (paper profile, motion 1, held-out seeds 21-25; the
// supervisor's defaults were looked at on seeds 1-2) at the kernel level, where no driver stands
// between the data and best: a rate beyond any full scale is skipped, and a burst of wrong rates
// within the full scale (a knock, a glitch) is recovered from by the supervisor.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "fusion/run_fusion.hpp"
#include "sim/eval_arm.hpp"
#include "sim/simulator.hpp"

namespace {

using namespace bracelet::hostsim;

// RMS of the upper-arm unit's 3D position error [cm] over [t0_s, t1_s).
double error_cm(const Recording& rec, const sim::ArmEstimate& est, double t0_s, double t1_s) {
  std::size_t r = 0;
  double sum = 0;
  int n = 0;
  for (std::size_t i = 0; i < est.t_s.size(); ++i) {
    if (est.t_s[i] < t0_s || est.t_s[i] >= t1_s) continue;
    while (r + 1 < rec.reference.size() && rec.reference[r].t_s < est.t_s[i] - 1e-9) ++r;
    sum += (est.p_ua_m[i] - rec.reference[r].p_ua_m).squaredNorm();
    ++n;
  }
  return n ? 100 * std::sqrt(sum / n) : NAN;
}

fusion::FusionRunResult run(const Recording& rec, bool supervisor) {
  fusion::FusionRunOptions opt;
  if (!supervisor) opt.params.reset_after_gated_windows = 0;
  fusion::FusionRunResult fr;
  std::string error;
  EXPECT_TRUE(fusion::run_fusion(rec, opt, fr, error)) << error;
  return fr;
}

constexpr int kSeeds[] = {21, 22, 23, 24, 25};

// 100 rad/s (beyond the 34.9 rad/s of the largest full scale) and 1e300 rad/s on one upper-arm
// sample: skipped, the run as without them (before, the first made best lose the arm for tens of
// seconds and the second left its covariance NaN).
TEST(ArmFusionRecovery, RatesBeyondAnyFullScaleAreSkipped) {
  for (int seed : kSeeds) {
    const Recording clean = sim::simulate(sim::paper_profile(), 1, seed);
    const double base = error_cm(clean, run(clean, true).filtered, 5, 60);
    for (double w : {100.0, 1e300}) {
      Recording rec = clean;
      rec.imu_ua[rec.imu_ua.size() / 3].gyr_rad_s = Eigen::Vector3d(w, 0, 0);
      const fusion::FusionRunResult fr = run(rec, true);
      EXPECT_EQ(fr.counters.gyr_skipped, 1u) << seed << " " << w;
      EXPECT_EQ(fr.counters.numerical_faults, 0u) << seed << " " << w;
      EXPECT_LT(error_cm(rec, fr.filtered, 5, 60), base + 0.05) << seed << " " << w;
    }
  }
}

// 25 rad/s about x for 4 samples (1 rad, 57 deg, within the full scale): with the supervisor the
// upper arm is back within 2.5 cm 5 s after (measured on seeds 21-25: 0.22-2.03 cm; without it
// 6.8-7.5 cm) and its error over the 10 s after is below the run without it (3.9-5.7 cm against
// 13.0-13.4).
TEST(ArmFusionRecovery, ABurstOfWrongRatesIsRecoveredFrom) {
  for (int seed : kSeeds) {
    Recording rec = sim::simulate(sim::paper_profile(), 1, seed);
    const std::size_t k = rec.imu_ua.size() / 3;
    const double t_hit = rec.imu_ua[k].t_s;
    for (std::size_t i = k; i < k + 4; ++i) rec.imu_ua[i].gyr_rad_s += Eigen::Vector3d(25, 0, 0);
    const fusion::FusionRunResult with = run(rec, true), without = run(rec, false);
    const double after_with = error_cm(rec, with.filtered, t_hit + 5, t_hit + 6);
    const double ten_with = error_cm(rec, with.filtered, t_hit, t_hit + 10);
    const double ten_without = error_cm(rec, without.filtered, t_hit, t_hit + 10);
    std::printf(
        "seed %d: 5 s after %.2f cm (without the supervisor %.2f); 10 s after %.2f (%.2f); "
        "resets %u\n",
        seed, after_with, error_cm(rec, without.filtered, t_hit + 5, t_hit + 6), ten_with,
        ten_without, with.counters.attitude_resets);
    EXPECT_GE(with.counters.attitude_resets, 1u) << seed;
    EXPECT_EQ(without.counters.attitude_resets, 0u) << seed;
    EXPECT_LT(after_with, 2.5) << seed;
    EXPECT_LT(ten_with, ten_without) << seed;
  }
}

// The supervisor never fires on the clean trials (it would change every result).
TEST(ArmFusionRecovery, NoResetOnCleanTrials) {
  for (const char* profile : {"paper", "worn", "paper-real"}) {
    sim::SimProfile p;
    ASSERT_TRUE(sim::profile_by_name(profile, p));
    for (int seed : kSeeds) {
      const fusion::FusionRunResult fr = run(sim::simulate(p, 2, seed), true);
      EXPECT_EQ(fr.counters.attitude_resets, 0u) << profile << " " << seed;
    }
  }
}

}  // namespace
