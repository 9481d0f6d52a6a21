// host-sim uwb-static: the paper's Table 2 kind of result in simulation. A static tag inside a cube
// with 4 anchors on alternating corners ranges at 10 Hz; the per-axis variance of the filters'
// position over each trial, averaged over the trials, in cm^2.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "bracelet/kernels/uwb_ekf.hpp"
#include "commands.hpp"
#include "io/cli.hpp"
#include "uwb/range_source.hpp"
#include "uwb/uwb_run.hpp"

namespace bracelet::hostsim {
namespace {

const char kHelp[] =
    "usage: host-sim uwb-static [--sigma M] [--trials N] [--seconds S] [--cube M] [--seed N]\n"
    "                           [--source direct|ds-twr]\n"
    "\n"
    "A static tag at (0.4, 0.55, 0.35) of a cube of side --cube (default 3 m) with anchors on\n"
    "four alternating corners ranges to them at 10 Hz (the four ranges of a round 25 ms apart),\n"
    "range noise N(0, sigma^2) (default sigma 0.03 m). Prints, per filter, the variance of the\n"
    "estimate per axis over each trial (first 5 s left out), averaged over --trials (default 5)\n"
    "trials of --seconds (default 60), in cm^2, as the paper's Table 2.\n";

struct Var3 {
  double x = 0, y = 0, z = 0;
};

Var3 variance(const std::vector<Eigen::Vector3d>& p) {
  Var3 v;
  if (p.size() < 2) return v;
  Eigen::Vector3d m = Eigen::Vector3d::Zero();
  for (const auto& q : p) m += q;
  m /= static_cast<double>(p.size());
  Eigen::Vector3d s = Eigen::Vector3d::Zero();
  for (const auto& q : p) s += (q - m).cwiseAbs2();
  s /= static_cast<double>(p.size() - 1);
  v.x = s.x();
  v.y = s.y();
  v.z = s.z();
  return v;
}

}  // namespace

int cmd_uwb_static(int argc, char** argv) {
  double sigma = 0.03, seconds = 60.0, cube = 3.0;
  int trials = 5;
  unsigned long seed = 1;
  UwbRangeSourceFn source;
  std::string source_name = "direct";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::fputs(kHelp, stdout);
      return 0;
    }
    if (i + 1 >= argc) {
      std::fprintf(stderr, "uwb-static: unknown option or missing value '%s'\n\n%s", a.c_str(),
                   kHelp);
      return 2;
    }
    const std::string v = argv[++i];
    double d = 0;
    const bool num = parse_number(v.c_str(), d);
    if (a == "--source") {
      if (v == "direct") {
        source = nullptr;
      } else if (v == "ds-twr") {
        std::string why;
        if (!make_ds_twr_source(source, why)) {
          std::fprintf(stderr, "uwb-static: --source ds-twr: %s\n", why.c_str());
          return 2;
        }
      } else {
        std::fprintf(stderr, "uwb-static: unknown source '%s'\n", v.c_str());
        return 2;
      }
      source_name = v;
    } else if (!num) {
      std::fprintf(stderr, "uwb-static: %s: '%s' is not a number\n", a.c_str(), v.c_str());
      return 2;
    } else if (a == "--sigma" && d > 0 && d < 1) {
      sigma = d;
    } else if (a == "--seconds" && d >= 10 && d <= 3600) {
      seconds = d;
    } else if (a == "--cube" && d >= 1 && d <= 50) {
      cube = d;
    } else if (a == "--trials" && d >= 1 && d <= 1000) {
      trials = static_cast<int>(d);
    } else if (a == "--seed" && d >= 0) {
      seed = static_cast<unsigned long>(d);
    } else {
      std::fprintf(stderr, "uwb-static: %s %s: unknown option or value out of range\n", a.c_str(),
                   v.c_str());
      return 2;
    }
  }

  const double c = cube;
  const std::vector<Eigen::Vector3d> anchors_m = {
      {0, 0, 0}, {c, c, 0}, {c, 0, c}, {0, c, c}};  // alternating corners: a regular tetrahedron
  const Eigen::Vector3d tag_m(0.4 * c, 0.55 * c, 0.35 * c);
  std::vector<kernels::UwbAnchor<double>> anchors(4);
  for (size_t i = 0; i < 4; ++i) anchors[i].p_nav_m = anchors_m[i];

  struct FilterCase {
    const char* name;
    int kind;  // 0 paper, 1 robust cv, 2 robust rw
  };
  const FilterCase cases[] = {{"paper", 0}, {"robust-cv", 1}, {"robust-rw", 2}};
  std::printf(
      "uwb-static: cube %.1f m, tag (%.2f %.2f %.2f) m, sigma %.3f m, %d trials x %.0f s, "
      "source %s\n",
      c, tag_m.x(), tag_m.y(), tag_m.z(), sigma, trials, seconds, source_name.c_str());
  std::printf("%-10s %9s %9s %9s %11s\n", "filter", "var x", "var y", "var z", "mean err");
  std::printf("%-10s %9s %9s %9s %11s\n", "", "[cm^2]", "[cm^2]", "[cm^2]", "[cm]");
  for (const FilterCase& fc : cases) {
    Var3 sum;
    double err_sum = 0;
    int gaps = 0;
    for (int tr = 0; tr < trials; ++tr) {
      std::mt19937_64 rng(seed * 1000003ULL + static_cast<unsigned long>(tr));
      std::normal_distribution<double> noise(0.0, sigma);
      kernels::UwbPaperEkf<double> paper;
      kernels::UwbRobustParams<double> rp;
      rp.range_sigma_m = sigma;
      rp.multilat.height_max_m = c;
      if (fc.kind == 2) rp.motion = kernels::UwbMotionModel::kRandomWalk;
      kernels::UwbRobustEkf<double> robust(rp);
      paper.set_anchors(anchors.data(), 4);
      robust.set_anchors(anchors.data(), 4);
      paper.reset(Eigen::Vector3d(c / 2, c / 2, c / 2));  // cube centre: P_u0 = 0.1 I covers it
      std::vector<Eigen::Vector3d> est;
      const int rounds = static_cast<int>(seconds * 10.0);
      for (int k = 0; k < rounds; ++k) {
        double ranges[4];
        bool have[4];
        for (int i = 0; i < 4; ++i) {
          RcvRange r;
          r.t_s = k * 0.1 + i * 0.025;
          r.anchor = i;
          r.p_ref_m = tag_m;
          r.range_m = (tag_m - anchors_m[static_cast<size_t>(i)]).norm() + noise(rng);
          double out = r.range_m;
          have[i] = !source || source(r, out);
          if (!have[i]) ++gaps;
          ranges[i] = out;
          if (fc.kind != 0 && have[i]) robust.step(k == 0 && i == 0 ? 0.0 : 0.025, i, out);
        }
        if (fc.kind == 0) paper.update_round(ranges, have, nullptr);
        if (k < 50) continue;  // the first 5 s: convergence
        est.push_back(fc.kind == 0 ? paper.state().p_nav_m : robust.position());
      }
      const Var3 v = variance(est);
      sum.x += v.x;
      sum.y += v.y;
      sum.z += v.z;
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      for (const auto& q : est) mean += q;
      if (!est.empty()) mean /= static_cast<double>(est.size());
      err_sum += (mean - tag_m).norm();
    }
    const double n = trials;
    std::printf("%-10s %9.3f %9.3f %9.3f %11.3f%s\n", fc.name, 1e4 * sum.x / n, 1e4 * sum.y / n,
                1e4 * sum.z / n, 100.0 * err_sum / n,
                gaps > 0 ? (" (" + std::to_string(gaps) + " source gaps)").c_str() : "");
  }
  std::printf("paper Table 2 (real UWB, mean of 5 trials): var x 0.26, y 0.31, z 0.52 cm^2\n");
  return 0;
}

}  // namespace bracelet::hostsim
