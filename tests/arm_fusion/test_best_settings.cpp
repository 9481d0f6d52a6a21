// The best filter's settings by name (app/best_settings.hpp), as eval-fusion --set, run-bundle
// --best-set and the Linux program's [best] section use them.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include <cstring>
#include <new>
#include <string>
#include <vector>

#include "bracelet/app/best_settings.hpp"
#include "fusion/run_fusion.hpp"

namespace {

namespace app = bracelet::app;
namespace k = bracelet::kernels;

/// Default parameters in zeroed storage, so that memcmp sees the members only (the padding stays
/// zero: set_best_param writes members).
struct ZeroedParams {
  alignas(k::ArmFusionParams<double>) unsigned char buf[sizeof(k::ArmFusionParams<double>)];
  k::ArmFusionParams<double>* p;
  ZeroedParams() {
    std::memset(buf, 0, sizeof buf);
    p = ::new (static_cast<void*>(buf)) k::ArmFusionParams<double>();
  }
  ZeroedParams(const ZeroedParams& o) : p(reinterpret_cast<k::ArmFusionParams<double>*>(buf)) {
    std::memcpy(buf, o.buf, sizeof buf);
  }
  ZeroedParams& operator=(const ZeroedParams&) = delete;
  bool same(const ZeroedParams& o) const { return std::memcmp(buf, o.buf, sizeof buf) == 0; }
};

/// The items of a list separated by `sep`.
std::vector<std::string> split(const std::string& list, const std::string& sep) {
  std::vector<std::string> out;
  std::size_t begin = 0;
  while (begin < list.size()) {
    std::size_t end = list.find(sep, begin);
    if (end == std::string::npos) end = list.size();
    out.push_back(list.substr(begin, end - begin));
    begin = end + sep.size();
  }
  return out;
}

TEST(BestSettings, EveryNameOfTheListSetsAParameter) {
  // Each name in kBestSettingNames (before the switches) is accepted and changes the params.
  const std::string names = app::kBestSettingNames;
  const std::vector<std::string> numbers = split(names.substr(0, names.find(" (integer")), ", ");
  for (const std::string& name : numbers) {
    const ZeroedParams defaults;
    ZeroedParams z;
    app::BestSettingRange r{0, 0};
    ASSERT_TRUE(app::best_param_range(name.c_str(), r)) << name;
    const double v = name == "aux_period" ? 7.0 : r.min + 0.123 * (r.max - r.min);
    EXPECT_EQ(app::set_best_param(*z.p, name.c_str(), v), app::BestSetStatus::kOk) << name;
    EXPECT_FALSE(z.same(defaults)) << name;
  }
  EXPECT_EQ(numbers.size(), 51u);
  k::ArmFusionParams<float> f;
  ASSERT_EQ(app::set_best_param(f, "range_sigma", 0.08), app::BestSetStatus::kOk);
  EXPECT_EQ(f.range_sigma_m, 0.08f);
  ASSERT_EQ(app::set_best_param(f, "aux_period", 4), app::BestSetStatus::kOk);
  EXPECT_EQ(f.aux_period_ticks, 4);
}

TEST(BestSettings, EverySwitchOfTheListTurnsItsStateOnAndOff) {
  const std::string names = app::kBestSettingNames;
  const std::string key = "switches (0/1): ";
  const std::size_t at = names.find(key);
  ASSERT_NE(at, std::string::npos);
  const std::vector<std::string> switches = split(names.substr(at + key.size()), ", ");
  for (const std::string& name : switches) {
    ZeroedParams on, off;
    EXPECT_EQ(app::set_best_param(*on.p, name.c_str(), 1), app::BestSetStatus::kOk) << name;
    EXPECT_EQ(app::set_best_param(*off.p, name.c_str(), 0), app::BestSetStatus::kOk) << name;
    EXPECT_FALSE(on.same(off)) << name;
  }
  EXPECT_EQ(switches.size(), 11u);
}

TEST(BestSettings, SwitchesTakeZeroOrOneAndBadInputChangesNothing) {
  ZeroedParams z;
  k::ArmFusionParams<double>& p = *z.p;
  EXPECT_FALSE(p.estimate_girdle);
  ASSERT_EQ(app::set_best_param(p, "girdle", 1), app::BestSetStatus::kOk);
  EXPECT_TRUE(p.estimate_girdle);
  EXPECT_FALSE(p.estimate_mount);
  ASSERT_EQ(app::set_best_param(p, "mount", 1), app::BestSetStatus::kOk);
  EXPECT_TRUE(p.estimate_mount);
  ASSERT_EQ(app::set_best_param(p, "mag", 0), app::BestSetStatus::kOk);
  EXPECT_FALSE(p.use_magnetometer);
  const ZeroedParams before(z);
  EXPECT_EQ(app::set_best_param(p, "elbow", 2), app::BestSetStatus::kBadValue);
  EXPECT_EQ(app::set_best_param(p, "aux_period", 3.5), app::BestSetStatus::kBadValue);
  EXPECT_EQ(app::set_best_param(p, "aux_period", 0), app::BestSetStatus::kBadValue);
  EXPECT_EQ(app::set_best_param(p, "aux_period", 101), app::BestSetStatus::kBadValue);
  EXPECT_EQ(app::set_best_param(p, "range_sigma_m", 0.1), app::BestSetStatus::kUnknownName);
  EXPECT_TRUE(z.same(before));
}

TEST(BestSettings, HostTextFormNamesTheOptionInItsErrors) {
  using bracelet::hostsim::fusion::apply_best_setting;
  k::ArmFusionParams<double> p;
  std::string error;
  ASSERT_TRUE(apply_best_setting("girdle0=0.02", "--set", p, error)) << error;
  EXPECT_EQ(p.girdle0_sigma_m_per_rad, 0.02);
  EXPECT_FALSE(apply_best_setting("girdle0", "--best-set", p, error));
  EXPECT_EQ(error, "--best-set 'girdle0': expected NAME=NUMBER");
  EXPECT_FALSE(apply_best_setting("girdle0=2cm", "--best-set", p, error));
  EXPECT_EQ(error, "--best-set 'girdle0=2cm': expected NAME=NUMBER");
  EXPECT_FALSE(apply_best_setting("=1", "--set", p, error));
  EXPECT_FALSE(apply_best_setting("girdel=1", "--set", p, error));
  EXPECT_EQ(error.rfind("--set: unknown parameter 'girdel' (known: gyr_noise,", 0), 0u) << error;
  EXPECT_FALSE(apply_best_setting("girdle=3", "--set", p, error));
  EXPECT_EQ(error, "--set girdle=3: a switch takes 0 or 1");
  EXPECT_FALSE(apply_best_setting("range_gate=-9", "--set", p, error));
  EXPECT_EQ(error, "--set range_gate=-9: outside its limits [0.1, 1000]");
  EXPECT_EQ(p.girdle0_sigma_m_per_rad, 0.02);
}

// Every number has declared limits that hold its default (for float, double and fixed point), and
// values outside them, NaN and infinities change nothing: a negative gate (which turned the gate
// off), a zero range sigma (which rejected every range), an initial sigma of 1e300 (inf in its
// square).
TEST(BestSettings, EveryNumberHasLimitsThatHoldItsDefault) {
  const std::string names = app::kBestSettingNames;
  const std::vector<std::string> numbers = split(names.substr(0, names.find(" (integer")), ", ");
  const k::ArmFusionParams<double> d;
  for (const std::string& name : numbers) {
    if (name == "aux_period") continue;
    app::BestSettingRange r{0, 0};
    ASSERT_TRUE(app::best_param_range(name.c_str(), r)) << name;
    EXPECT_LT(r.min, r.max) << name;
    EXPECT_GE(r.min, 0.0) << name;
    EXPECT_LT(r.max, 2048.0) << name;  // the fixed-point scalar's range
    // The default lies within: setting the limits themselves works, beyond them does not.
    ZeroedParams z;
    EXPECT_EQ(app::set_best_param(*z.p, name.c_str(), r.min), app::BestSetStatus::kOk) << name;
    EXPECT_EQ(app::set_best_param(*z.p, name.c_str(), r.max), app::BestSetStatus::kOk) << name;
    const ZeroedParams before(z);
    for (double bad :
         {r.min - 1e-3 - std::abs(r.min) * 0.5, r.max * 1.5 + 1.0, 1e300,
          std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
      EXPECT_EQ(app::set_best_param(*z.p, name.c_str(), bad), app::BestSetStatus::kBadValue)
          << name << " " << bad;
    }
    EXPECT_TRUE(z.same(before)) << name;
  }
  // Every default within its limits.
  using Tb = app::detail::BestTables<double>;
  for (const auto& n : Tb::kNumbers) {
    EXPECT_GE(d.*n.member, n.range.min) << n.name;
    EXPECT_LE(d.*n.member, n.range.max) << n.name;
  }
  for (const auto& n : Tb::kAxesNumbers) {
    EXPECT_GE(d.elbow_axes.*n.member, n.range.min) << n.name;
    EXPECT_LE(d.elbow_axes.*n.member, n.range.max) << n.name;
  }
  k::ArmFusionParams<double> p;
  EXPECT_EQ(app::set_best_param(p, "range_sigma", 0), app::BestSetStatus::kBadValue);
  EXPECT_EQ(app::set_best_param(p, "range_gate", -9), app::BestSetStatus::kBadValue);
  EXPECT_EQ(app::set_best_param(p, "att0", 1e300), app::BestSetStatus::kBadValue);
  char why[80];
  app::best_param_limits_text("range_sigma", why, sizeof why);
  EXPECT_STREQ(why, "outside its limits [0.001, 10]");
}

}  // namespace

// The human-subject settings: every entry is a known name with a valid value, and together they
// set what host-sim/fusion/README.md documents (and nothing else).
TEST(BestSettings, HumanSubjectSettingsSetTheDocumentedParameters) {
  ZeroedParams z, want;
  ASSERT_EQ(app::set_best_human_subject(*z.p), app::BestSetStatus::kOk);
  want.p->estimate_girdle = true;
  want.p->estimate_mount = true;
  want.p->acc_sigma = 0.4;
  want.p->elbow_sigma_rad = 0.05;
  EXPECT_TRUE(z.same(want));
  EXPECT_FALSE(z.same(ZeroedParams()));
}
