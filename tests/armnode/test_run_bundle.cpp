// The bundled node traces (host-sim/data/motionN): what the code generates today, replayed
// deterministically, and the summary `make run` prints guarded against unnoticed numerical change
// (tests/data/run_summary.golden.json, regenerated with
//   host-sim run-bundle host-sim/data --out OUT --init-from-reference --no-plots
// and copied from OUT/summary.json when a change is intended).
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "arm_node_fixture.hpp"
#include "armnode/node_runner.hpp"
#include "armnode/summary.hpp"
#include "io/json.hpp"
#include "io/text_file.hpp"

namespace app = bracelet::app;
namespace hs = bracelet::hostsim;

namespace {

const std::string kData = std::string(BRACELET_SOURCE_DIR) + "/host-sim/data";

struct Bundle {
  hs::Recording meta;
  hs::trace::Trace trace;
};

const Bundle& bundle(int motion) {
  static Bundle b[3];
  static bool loaded[3] = {false, false, false};
  Bundle& x = b[motion - 1];
  if (!loaded[motion - 1]) {
    const std::string d = kData + "/motion" + std::to_string(motion);
    std::string error;
    EXPECT_TRUE(hs::read_recording_meta(d, x.meta, error)) << error;
    EXPECT_TRUE(hs::trace::load_trace(d + "/node.trace.xz", x.trace, error)) << error;
    loaded[motion - 1] = true;
  }
  return x;
}

std::vector<hs::armnode::RmseRow> summary_rows(int motion, bool twice = false) {
  std::vector<hs::armnode::RmseRow> rows;
  const Bundle& b = bundle(motion);
  // run-bundle's order (host-sim/armnode: its default --methods), which the golden file has.
  for (const app::ArmMethod m :
       {app::ArmMethod::kImuEuler, app::ArmMethod::kImuRk4, app::ArmMethod::kUwb,
        app::ArmMethod::kImuUwb, app::ArmMethod::kImuUwbLiteral, app::ArmMethod::kImuUwbCorrected,
        app::ArmMethod::kBest}) {
    hs::armnode::NodeRunOptions opt;
    opt.method = m;
    opt.init_from_reference = true;
    hs::armnode::NodeRunOutput out;
    std::string error;
    EXPECT_TRUE(hs::armnode::run_node_replay(b.trace, "node.trace.xz", b.meta, opt, out, error))
        << error;
    EXPECT_EQ(out.records.size(), 6301u);
    EXPECT_TRUE(hs::armnode::rmse_rows(b.meta, out, motion, app::to_string(m), rows, error))
        << error;
    if (twice) {
      hs::armnode::NodeRunOutput again;
      EXPECT_TRUE(
          hs::armnode::run_node_replay(b.trace, "node.trace.xz", b.meta, opt, again, error));
      EXPECT_EQ(again.records.size(), out.records.size());
      std::size_t differ = 0;
      for (std::size_t k = 0; k < out.records.size() && k < again.records.size(); ++k)
        if (!hs::testing::same_record(again.records[k], out.records[k])) ++differ;
      EXPECT_EQ(differ, 0u) << app::to_string(m);
    }
  }
  return rows;
}

}  // namespace

TEST(BundledTraces, AreWhatTheCodeGeneratesToday) {
  // The first 3 s of motion 1, simulated and run live now, give the bundled trace's first records:
  // a change in the simulator, the device models, the drivers or the loop's HAL use shows here
  // (regenerate with `host-sim bundle-motions --out host-sim/data`).
  const hs::Recording rec = hs::testing::cut_recording(1, 3.0);
  hs::trace::Trace now;
  hs::armnode::NodeRunOutput out;
  std::string error;
  hs::armnode::NodeRunOptions opt;
  ASSERT_TRUE(hs::armnode::run_node_live(rec, opt, &now, out, error)) << error;
  const hs::trace::Trace& bundled = bundle(1).trace;
  ASSERT_GT(now.records.size(), 100u);
  ASSERT_GT(bundled.records.size(), now.records.size());
  // The cut recording ends: its last tick's calls differ from the full run's.
  const std::size_t n = now.records.size() - 50;
  for (std::size_t i = 0; i < n; ++i)
    ASSERT_EQ(hs::trace::format_record(now.records[i]),
              hs::trace::format_record(bundled.records[i]))
        << "record " << i;
}

TEST(BundledTraces, ReplayIsDeterministic) {
  summary_rows(1, /*twice=*/true);
}

TEST(BundledTraces, SummaryMatchesTheGoldenFile) {
  std::string text, error;
  ASSERT_TRUE(hs::read_text_file(
      std::string(BRACELET_SOURCE_DIR) + "/tests/data/run_summary.golden.json", text, error))
      << error;
  hs::Json golden;
  ASSERT_TRUE(hs::Json::parse(text, "run_summary.golden.json", golden, error)) << error;
  ASSERT_TRUE(golden.is_array());
  std::vector<hs::armnode::RmseRow> rows;
  for (int m = 1; m <= 3; ++m) {
    const auto r = summary_rows(m);
    rows.insert(rows.end(), r.begin(), r.end());
  }
  ASSERT_EQ(golden.items().size(), rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const hs::Json& g = golden.items()[i];
    EXPECT_EQ(static_cast<int>(g.find("motion")->as_number()), rows[i].motion) << i;
    EXPECT_EQ(g.find("unit")->as_string(), rows[i].unit) << i;
    EXPECT_EQ(g.find("method")->as_string(), rows[i].method) << i;
    EXPECT_EQ(g.find("axis")->as_string(), std::string(1, rows[i].axis)) << i;
    // The golden values are rounded to 1e-4 cm; 1e-3 cm (10 um) leaves room for a compiler's
    // different rounding, nothing more.
    EXPECT_NEAR(g.find("rmse_cm")->as_number(), rows[i].rmse_cm, 1e-3)
        << rows[i].motion << " " << rows[i].unit << " " << rows[i].method << " " << rows[i].axis;
  }
}

// ArmNodeParams::orient_filter: imu_euler and imu_rk4 run OrientEskf per unit in Madgwick's place
// (the node loop's orientation-filter setting); the other methods are not touched by it.
TEST(BundledTraces, TheImuMethodsRunOrientEskfInMadgwicksPlace) {
  const Bundle& b = bundle(1);
  auto run = [&](app::ArmMethod m, bracelet::kernels::OrientFilterKind f) {
    hs::armnode::NodeRunOptions opt;
    opt.method = m;
    opt.init_from_reference = true;
    opt.orient_filter = f;
    hs::armnode::NodeRunOutput out;
    std::string error;
    EXPECT_TRUE(hs::armnode::run_node_replay(b.trace, "node.trace.xz", b.meta, opt, out, error))
        << error;
    return out;
  };
  using K = bracelet::kernels::OrientFilterKind;
  const auto mad = run(app::ArmMethod::kImuRk4, K::kMadgwick);
  const auto best = run(app::ArmMethod::kImuRk4, K::kBest);
  ASSERT_EQ(best.records.size(), 6301u);
  ASSERT_EQ(mad.records.size(), best.records.size());
  EXPECT_EQ(best.counters.filter_faults, 0u);
  std::size_t flagged = 0, differ = 0;
  for (std::size_t k = 0; k < best.records.size(); ++k) {
    if (best.records[k].flags & app::kNodeOrientBest) ++flagged;
    EXPECT_FALSE(mad.records[k].flags & app::kNodeOrientBest);
    const auto& pm = mad.records[k].unit[1].p_nav_m;
    const auto& pb = best.records[k].unit[1].p_nav_m;
    if (pm[0] != pb[0] || pm[1] != pb[1] || pm[2] != pb[2]) ++differ;
  }
  EXPECT_EQ(flagged, best.records.size());
  EXPECT_GT(differ, 6000u);  // the forearm position: all but the alignment's 200 ticks
  std::vector<hs::armnode::RmseRow> rows;
  std::string error;
  ASSERT_TRUE(hs::armnode::rmse_rows(b.meta, best, 1, "imu_rk4", rows, error, "best")) << error;
  for (const auto& r : rows) {
    EXPECT_EQ(r.orient_filter, "best");
    // Measured (run-bundle --orient-filter best, motion 1): forearm 1.24 1.29 1.12, upper arm
    // 0.30 0.49 0.47 cm; Madgwick's imu_rk4 has 2.02 on the forearm's y.
    EXPECT_LT(r.rmse_cm, 2.0) << r.unit << " " << r.axis;
  }
  // A method without a Madgwick segment filter of its own is not changed by the setting.
  const auto c_mad = run(app::ArmMethod::kImuUwbCorrected, K::kMadgwick);
  const auto c_best = run(app::ArmMethod::kImuUwbCorrected, K::kBest);
  ASSERT_EQ(c_mad.records.size(), c_best.records.size());
  for (std::size_t k = 0; k < c_mad.records.size(); ++k)
    ASSERT_TRUE(hs::testing::same_record(c_mad.records[k], c_best.records[k])) << k;
}

namespace {

/// `best` through the node on a bundled trace, from the reference's first pose (opt's best
/// parameters as given).
hs::armnode::NodeRunOutput run_best_node(const Bundle& b, hs::armnode::NodeRunOptions opt) {
  opt.method = app::ArmMethod::kBest;
  opt.init_from_reference = true;
  hs::armnode::NodeRunOutput out;
  std::string error;
  EXPECT_TRUE(hs::armnode::run_node_replay(b.trace, "node.trace.xz", b.meta, opt, out, error))
      << error;
  return out;
}

}  // namespace

// --best-set reaches the node: NodeRunOptions::best is the node's ArmFusionParams, and the
// summary rows carry the settings as given.
TEST(BundledTraces, BestSettingsReachTheNodeLoopAndTheSummary) {
  const Bundle& b = bundle(1);
  auto run = [&](bool girdle) {
    hs::armnode::NodeRunOptions opt;
    opt.best.estimate_girdle = girdle;
    return run_best_node(b, opt);
  };
  const auto rigid = run(false), girdle = run(true);
  ASSERT_EQ(girdle.records.size(), 6301u);
  ASSERT_EQ(rigid.records.size(), girdle.records.size());
  EXPECT_EQ(girdle.counters.filter_faults, 0u);
  std::size_t differ = 0;
  for (std::size_t k = 0; k < rigid.records.size(); ++k) {
    if (!hs::testing::same_record(rigid.records[k], girdle.records[k])) ++differ;
  }
  EXPECT_GT(differ, 6000u);  // every tick after the alignment
  std::vector<hs::armnode::RmseRow> rows;
  std::string error;
  ASSERT_TRUE(hs::armnode::rmse_rows(b.meta, girdle, 1, "best", rows, error, "", "girdle=1"))
      << error;
  const std::string path = ::testing::TempDir() + "best_settings_summary.json";
  ASSERT_TRUE(hs::armnode::write_summary_json(path, rows, error)) << error;
  std::string text;
  ASSERT_TRUE(hs::read_text_file(path, text, error)) << error;
  EXPECT_NE(text.find("\"best_settings\": \"girdle=1\""), std::string::npos) << text;
  EXPECT_EQ(text.find("orient_filter"), std::string::npos);
}

// The mounting states in the node (--best-set mount=1): the record's position variances take their
// columns (J P J^T through C [M^T o]x): finite and positive on every tick, and at the first
// aligned tick larger than the rigid model's across the long axes (the 3 deg prior on a
// 0.2-0.5 m lever), not along them (the arm hangs: z).
TEST(BundledTraces, MountingStatesWidenTheRecordedVariances) {
  const Bundle& b = bundle(1);
  auto run = [&](bool mount) {
    hs::armnode::NodeRunOptions opt;
    opt.best.estimate_mount = mount;
    return run_best_node(b, opt);
  };
  const auto rigid = run(false), mount = run(true);
  ASSERT_EQ(mount.records.size(), rigid.records.size());
  EXPECT_EQ(mount.counters.filter_faults, 0u);
  std::size_t first = mount.records.size();
  for (std::size_t k = 0; k < mount.records.size(); ++k) {
    for (int u = 0; u < 2; ++u) {
      const auto& r = mount.records[k].unit[u];
      if (r.flags & app::kUnitAligning) continue;
      if (first == mount.records.size()) first = k;
      for (int a = 0; a < 3; ++a) {
        ASSERT_TRUE(std::isfinite(r.p_var_m2[a])) << k;
        ASSERT_GT(r.p_var_m2[a], 0.0f) << k;
      }
    }
  }
  ASSERT_LT(first, mount.records.size());
  for (int u = 0; u < 2; ++u) {
    const auto& m = mount.records[first].unit[u];
    const auto& r = rigid.records[first].unit[u];
    EXPECT_GT(m.p_var_m2[0], 1.5f * r.p_var_m2[0]) << u;
    EXPECT_GT(m.p_var_m2[1], 1.5f * r.p_var_m2[1]) << u;
  }
}

// The header's time mapping is read strictly: t0_s=nan once gave NaN times and RMSE over them.
TEST(BundledTraces, ATimeMappingThatIsNotANumberIsAnError) {
  for (const auto& [key, value] : {std::pair<std::string, std::string>{"t0_s", "nan"},
                                   {"t0_s", "0x10"},
                                   {"t0_s", "inf"},
                                   {"start_us", "-5"},
                                   {"start_us", "1e6"}}) {
    hs::trace::Trace t;
    t.header = bundle(1).trace.header;
    for (hs::trace::DeviceInfo& d : t.header.devices)
      for (auto& kv : d.settings)
        if (kv.first == key) kv.second = value;
    hs::armnode::NodeRunOutput out;
    std::string error;
    EXPECT_FALSE(hs::armnode::run_node_replay(t, "node.trace", bundle(1).meta,
                                              hs::armnode::NodeRunOptions{}, out, error));
    EXPECT_EQ(error.rfind("node.trace: device arm-bench: " + key + " '" + value + "' is not a", 0),
              0u)
        << error;
  }
}
