// host-sim eval-broad: the orientation filters on every BROAD trial of a folder, with BROAD's error
// measure; a table per trial and per group of trials.json, and the same as JSON.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "calibration/calibrate.hpp"
#include "commands.hpp"
#include "io/cli.hpp"
#include "io/dir_list.hpp"
#include "io/imu_recording.hpp"
#include "io/json.hpp"
#include "orient/broad_error.hpp"
#include "orient/run_orientation.hpp"

namespace bracelet::hostsim {
namespace {

const char kHelp[] =
    "usage: host-sim eval-broad [DIR] [--json OUT.json] [--filters F1,F2] [--scalars S1,S2]\n"
    "                           [--beta B | --beta-grid B1,B2,...] [--6d] [--rate HZ] "
    "[--best-params P]\n"
    "                           [--calibration CAL.json]\n"
    "\n"
    "Runs the filters on every trial (*.mat) in DIR (default ../shared/data/broad) and prints the\n"
    "total, heading and inclination RMSE [deg] per trial and per group of DIR/trials.json (when\n"
    "present), with BROAD's error measure. Writes the same as JSON (default eval-broad.json).\n"
    "  --filters   default madgwick-euler,madgwick-rk4,best\n"
    "  --scalars   default double (double, float, fixed)\n"
    "  --beta      one gain for all filters [rad/s] (default: the filters' default, 0.08)\n"
    "  --beta-grid several gains: each filter at each gain; prints the mean total RMSE per gain\n"
    "  --6d        no magnetometer (inclination is the measure that matters then)\n"
    "  --rate HZ   resample each trial to HZ first (anti-aliased; 100 = the node's rate; a trial\n"
    "              that would then hold more than 10^7 samples is an error)\n"
    "  --best-params name=value,...  overrides of the best filter's parameters (OrientEskfParams,\n"
    "              SI units); the gains --beta/--beta-grid do not apply to it (run once)\n"
    "  --calibration CAL.json  applied to every trial first (before --rate), as the driver does\n";

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, sep))
    if (!item.empty()) out.push_back(item);
  return out;
}

struct Config {
  OrientOptions opt;
  std::string label() const {
    char buf[96];
    std::snprintf(buf, sizeof buf, "%s/%s/%.3f", to_string(opt.filter), to_string(opt.scalar),
                  opt.beta_rad_s);
    return buf;
  }
};

struct TrialResult {
  std::string name;
  std::vector<std::string> groups;
  std::vector<OrientationError> err;  // one per config
};

Json error_json(const Config& c, const OrientationError& e) {
  Json j = Json::object();
  j.set("filter", Json::string(to_string(c.opt.filter)));
  j.set("scalar", Json::string(to_string(c.opt.scalar)));
  j.set("beta_rad_s", Json::number(c.opt.beta_rad_s));
  j.set("six_d", Json::boolean(!c.opt.use_magnetometer));
  j.set("total_deg", Json::number(e.total_deg));
  j.set("heading_deg", Json::number(e.heading_deg));
  j.set("inclination_deg", Json::number(e.inclination_deg));
  return j;
}

}  // namespace

int cmd_eval_broad(int argc, char** argv) {
  std::string dir = "../shared/data/broad", json_out = "eval-broad.json";
  std::vector<std::string> filters = {"madgwick-euler", "madgwick-rk4", "best"},
                           scalars = {"double"};
  std::string best_params, cal_path;
  std::vector<double> betas = {0.08};
  bool six_d = false;
  bool dir_set = false;
  double rate_hz = 0.0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "eval-broad: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--help" || a == "-h") {
      std::fputs(kHelp, stdout);
      return 0;
    } else if (a == "--json") {
      json_out = value();
    } else if (a == "--filters") {
      filters = split(value(), ',');
    } else if (a == "--scalars") {
      scalars = split(value(), ',');
    } else if (a == "--beta" || a == "--beta-grid") {
      betas.clear();
      for (const std::string& b : split(value(), ',')) {
        double v = 0;
        if (!parse_number(b.c_str(), v) || !(v >= 0)) {
          std::fprintf(stderr, "eval-broad: gain '%s' is not a non-negative number\n", b.c_str());
          return 2;
        }
        betas.push_back(v);
      }
    } else if (a == "--6d") {
      six_d = true;
    } else if (a == "--calibration") {
      cal_path = value();
    } else if (a == "--rate") {
      const std::string v = value();
      if (!parse_number(v.c_str(), rate_hz) || !(rate_hz > 0)) {
        std::fprintf(stderr, "eval-broad: --rate '%s' is not a positive number\n", v.c_str());
        return 2;
      }
    } else if (a == "--best-params") {
      best_params = value();
      std::string err;
      if (!check_best_params(best_params, err)) {
        std::fprintf(stderr, "eval-broad: %s\n", err.c_str());
        return 2;
      }
    } else if (!a.empty() && a[0] == '-') {
      std::fprintf(stderr, "eval-broad: unknown option '%s'\n%s", a.c_str(), kHelp);
      return 2;
    } else if (!dir_set) {
      dir = a;
      dir_set = true;
    } else {
      std::fprintf(stderr, "eval-broad: more than one DIR\n");
      return 2;
    }
  }

  std::vector<Config> configs;
  for (const std::string& f : filters) {
    for (const std::string& s : scalars) {
      for (double b : betas) {
        Config c;
        if (!parse_filter(f, c.opt.filter)) {
          std::fprintf(stderr, "eval-broad: unknown filter '%s'\n", f.c_str());
          return 2;
        }
        if (!parse_scalar(s, c.opt.scalar)) {
          std::fprintf(stderr, "eval-broad: unknown scalar '%s'\n", s.c_str());
          return 2;
        }
        c.opt.beta_rad_s = b;
        c.opt.use_magnetometer = !six_d;
        c.opt.best_params = best_params;
        // The gain grid is Madgwick's: the best filter runs once per scalar.
        if (c.opt.filter == FilterKind::kBest && b != betas.front()) continue;
        configs.push_back(c);
      }
    }
  }
  if (configs.empty()) {
    std::fprintf(stderr, "eval-broad: nothing to run (empty --filters or --scalars)\n");
    return 2;
  }

  // Trials: every *.mat in DIR, sorted by name.
  std::vector<std::string> files;
  std::string list_err;
  if (!list_files(dir, ".mat", files, list_err)) {
    std::fprintf(stderr, "eval-broad: %s\n", list_err.c_str());
    return 1;
  }
  if (files.empty()) {
    std::fprintf(stderr, "eval-broad: no .mat trials in %s\n", dir.c_str());
    return 1;
  }

  // Groups from trials.json (optional).
  Json trials_json;
  std::vector<std::string> group_names;
  {
    const std::string tj = dir + "/trials.json";
    std::ifstream probe(tj);
    std::string err;
    if (probe && !Json::parse_file(tj, trials_json, err)) {
      std::fprintf(stderr, "eval-broad: %s\n", err.c_str());
      return 1;
    }
    if (const Json* g = trials_json.find("groups"); g && g->is_array()) {
      for (const Json& item : g->items())
        if (const Json* n = item.find("name"); n && n->is_string())
          group_names.push_back(n->as_string());
    }
  }

  std::vector<TrialResult> results;
  int failures = 0;
  const auto t_start = std::chrono::steady_clock::now();
  for (std::size_t k = 0; k < files.size(); ++k) {
    const std::string path = dir + "/" + files[k];
    std::fprintf(stderr, "[%zu/%zu] %s\n", k + 1, files.size(), files[k].c_str());
    ImuRecording rec;
    std::string err;
    if (!load_imu_recording(path, rec, err) ||
        (!cal_path.empty() && !apply_calibration_file(rec, cal_path, err))) {
      std::fprintf(stderr, "eval-broad: %s\n", err.c_str());
      ++failures;
      continue;
    }
    if (rate_hz > 0) {
      ImuRecording at_rate;
      if (!resample(rec, rate_hz, at_rate, err)) {
        std::fprintf(stderr, "eval-broad: %s\n", err.c_str());
        ++failures;
        continue;
      }
      rec = std::move(at_rate);
    }
    if (!rec.has_reference()) {
      std::fprintf(stderr, "eval-broad: %s: no opt_quat reference, skipped\n", path.c_str());
      ++failures;
      continue;
    }
    if (rec.nonfinite_gyr || rec.nonfinite_acc || rec.nonfinite_mag) {
      std::fprintf(stderr,
                   "eval-broad: %s: non-finite samples skipped: gyro %zu, acc %zu, mag %zu\n",
                   path.c_str(), rec.nonfinite_gyr, rec.nonfinite_acc, rec.nonfinite_mag);
    }
    TrialResult tr;
    tr.name = rec.name;
    if (const Json* t = trials_json.find("trials")) {
      if (const Json* e = t->find(rec.name)) {
        if (const Json* g = e->find("groups"); g && g->is_array())
          for (const Json& s : g->items())
            if (s.is_string()) tr.groups.push_back(s.as_string());
      }
    }
    if (tr.groups.empty()) tr.groups.push_back("all_trials");
    for (const Config& c : configs) {
      const OrientResult r = run_orientation(rec, c.opt);
      OrientationError e = broad_rmse(r.q_nav_body, rec);
      if (!r.initialised) {
        std::fprintf(stderr, "eval-broad: %s: no usable initial sample\n", path.c_str());
        e.total_deg = e.heading_deg = e.inclination_deg = NAN;
      }
      tr.err.push_back(e);
    }
    results.push_back(std::move(tr));
  }
  if (group_names.empty()) group_names.push_back("all_trials");
  const double secs =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();

  // ---- tables ----
  const bool per_trial = configs.size() <= 6;
  if (per_trial) {
    std::printf("%-44s %-15s %-6s %6s %7s %8s %7s\n", "trial", "filter", "scalar", "beta", "total",
                "heading", "incl");
    for (const TrialResult& tr : results) {
      for (std::size_t c = 0; c < configs.size(); ++c) {
        const OrientationError& e = tr.err[c];
        std::printf("%-44s %-15s %-6s %6.3f %7.2f %8.2f %7.2f\n", tr.name.c_str(),
                    to_string(configs[c].opt.filter), to_string(configs[c].opt.scalar),
                    configs[c].opt.beta_rad_s, e.total_deg, e.heading_deg, e.inclination_deg);
      }
    }
    std::printf("\n");
  }

  Json groups_json = Json::array();
  std::printf("%-20s %3s %-15s %-6s %6s %7s %8s %7s\n", "group (mean)", "n", "filter", "scalar",
              "beta", "total", "heading", "incl");
  for (const std::string& g : group_names) {
    std::vector<const TrialResult*> members;
    for (const TrialResult& tr : results)
      if (std::find(tr.groups.begin(), tr.groups.end(), g) != tr.groups.end())
        members.push_back(&tr);
    if (members.empty()) continue;
    Json gj = Json::object();
    gj.set("name", Json::string(g));
    gj.set("trials", Json::number(static_cast<double>(members.size())));
    Json rows = Json::array();
    for (std::size_t c = 0; c < configs.size(); ++c) {
      OrientationError m;
      for (const TrialResult* tr : members) {
        m.total_deg += tr->err[c].total_deg / static_cast<double>(members.size());
        m.heading_deg += tr->err[c].heading_deg / static_cast<double>(members.size());
        m.inclination_deg += tr->err[c].inclination_deg / static_cast<double>(members.size());
      }
      if (per_trial || g == "all_trials")
        std::printf("%-20s %3zu %-15s %-6s %6.3f %7.2f %8.2f %7.2f\n", g.c_str(), members.size(),
                    to_string(configs[c].opt.filter), to_string(configs[c].opt.scalar),
                    configs[c].opt.beta_rad_s, m.total_deg, m.heading_deg, m.inclination_deg);
      rows.push(error_json(configs[c], m));
    }
    gj.set("results", std::move(rows));
    groups_json.push(std::move(gj));
  }

  Json root = Json::object();
  root.set("dir", Json::string(dir));
  root.set("measure",
           Json::string("BROAD: e = q_est (x) q_ref^-1; RMSE over movement samples [deg]"));
  Json trials_out = Json::array();
  for (const TrialResult& tr : results) {
    Json t = Json::object();
    t.set("name", Json::string(tr.name));
    Json gs = Json::array();
    for (const std::string& g : tr.groups) gs.push(Json::string(g));
    t.set("groups", std::move(gs));
    Json rows = Json::array();
    for (std::size_t c = 0; c < configs.size(); ++c) rows.push(error_json(configs[c], tr.err[c]));
    t.set("results", std::move(rows));
    trials_out.push(std::move(t));
  }
  root.set("trials", std::move(trials_out));
  root.set("groups", std::move(groups_json));
  std::ofstream jf(json_out);
  jf << root.dump(1) << "\n";
  if (!jf) {
    std::fprintf(stderr, "eval-broad: cannot write %s\n", json_out.c_str());
    return 1;
  }
  std::fprintf(stderr, "eval-broad: %zu trials x %zu configurations in %.1f s; JSON: %s\n",
               results.size(), configs.size(), secs, json_out.c_str());
  return failures ? 1 : 0;
}

}  // namespace bracelet::hostsim
