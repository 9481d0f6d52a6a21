// host-sim uwb-rcv / eval-uwb-rcv: the UWB filters on the rcv_uwb recordings.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "commands.hpp"
#include "io/cli.hpp"
#include "uwb/range_source.hpp"
#include "uwb/rcv_data.hpp"
#include "uwb/uwb_run.hpp"

namespace bracelet::hostsim {
namespace {

const char kUwbRcvHelp[] =
    "usage: host-sim uwb-rcv SEQDIR --out OUT.csv [--filter robust|paper] [--source "
    "direct|ds-twr]\n"
    "                        [--bias calib|none|METRES] [--motion cv|rw] [--diag DIAG.csv]\n"
    "\n"
    "Plays the ranges of an rcv_uwb sequence (anchor.yaml, anchor_K.csv, gt.csv) through the "
    "range\n"
    "source into a UWB filter and writes OUT.csv: header t_s,x,y,z, one row per filter update\n"
    "(t_s UNIX seconds, the data's date-times read as UTC; x y z in the anchors' frame, m).\n"
    "Prints the RMSE against the optical reference (x, y, z, horizontal, 3D) over the rows after\n"
    "the first 15 s (the calibration segment), and what happened to the ranges (used,\n"
    "down-weighted, rejected). The filters start at the reference position of the first range\n"
    "(the known take-off point). A negative recorded range is a gap (no time of flight is\n"
    "negative). Exit 1 for bad input (the message names file:line), an anchor file without rows,\n"
    "coincident or collinear anchors (coplanar ones: a warning), or no row to evaluate.\n"
    "  --filter  robust (default) or paper (eq. 22-26, no bias, no gating)\n"
    "  --source  ds-twr (default): each range played through the virtual anchors and the tag's\n"
    "            DS-TWR computation on virtual DW1000s (host-sim/radio); direct: recorded range\n"
    "            straight into the filter\n"
    "  --bias    0.25 (default): one value for all anchors [m]; calib: per anchor, mean of\n"
    "            range - |p_ref - a| over the first 15 s of its ranges (residuals > 1 m left "
    "out);\n"
    "            none\n"
    "  --motion  cv (default, constant velocity) or rw (random walk)\n"
    "  --range-sigma M, --acc-psd Q, --pos-psd Q, --gate CHI2, --huber K, --height-sigma M,\n"
    "  --calib-s S: override the robust filter's settings (defaults: see uwb_ekf.hpp, README)\n"
    "  --bias-states none|common|anchor, --bias-sigma M, --bias-tau S: range-bias states\n"
    "            (default none)\n"
    "  --pw-db DB, --pw-ref DBM, --pw-max X: range sigma x clamp(1 + (ref - Rxpower) / DB,\n"
    "            0.7, X) (defaults 8 dB, -70 dBm, 3; --pw-db 0: one sigma for all ranges)\n"
    "  --diag    per-range diagnostics: t_s,anchor,range_m,truth_err_m,innovation_m,S_m2,\n"
    "            test_ratio,weight,status\n"
    "  --anchor-check on|off  the biased-anchor check around the robust filter (default on: a\n"
    "            bank of the filter without and with one bias state per anchor, weighted by\n"
    "            their likelihoods; README \"One anchor biased for minutes\"); prints which\n"
    "            hypothesis was most probable and each one's bias\n"
    "  --check-sigma M, --check-tau S, --check-memory S, --check-penalty NATS: its settings\n"
    "            (defaults 0.5 m, 1000 s, 120 s, 3); --check-force J (analysis): output\n"
    "            hypothesis J alone (0 = no bias state, K = anchor K's)\n"
    "  --inject-bias ANCHOR:METRES[:METRES_AT_END]  TEST CASE: adds METRES to anchor ANCHOR's\n"
    "            (1-based) recorded ranges, growing linearly to METRES_AT_END at the last range\n"
    "            (constant without it); metres in [-5, 5]; may be repeated\n";

const char kEvalHelp[] =
    "usage: host-sim eval-uwb-rcv [DATADIR] [--source direct|ds-twr] [--limit] [--inject-suite]\n"
    "                             [--inject-bias ANCHOR:METRES[:METRES_AT_END]] [uwb-rcv options]\n"
    "\n"
    "Runs the robust and the paper filter on DATADIR/sequence1..3 (default:\n"
    "../shared/data/rcv_uwb) with one set of settings and prints their numbers side by side\n"
    "(no-check: the robust filter without the biased-anchor check). The filter options of\n"
    "uwb-rcv (--bias, --anchor-check, --check-*, --range-sigma, ...) apply to every run.\n"
    "  --inject-bias  as uwb-rcv's, into every sequence (test case)\n"
    "  --inject-suite the robust filter on every sequence clean and with each anchor's ranges\n"
    "           + 0.3 m, + 0.6 m, - 0.4 m and drifting 0 -> + 0.6 m (16 cases per sequence);\n"
    "           horizontal RMSE per case, mean and worst per sequence\n"
    "  --limit  also the accuracy limit analysis (an oracle, uses the reference): the robust\n"
    "           filter with every range corrected by its anchor's true error averaged over a\n"
    "           centred window of 1, 2, 4, 8 s (orac-Ns rows)\n";

const char* status_name(kernels::UpdateStatus s) {
  switch (s) {
    case kernels::UpdateStatus::kApplied:
      return "applied";
    case kernels::UpdateStatus::kRejectedGate:
      return "rejected";
    case kernels::UpdateStatus::kInvalidModel:
      return "invalid";
    case kernels::UpdateStatus::kNumericalFault:
      return "fault";
    case kernels::UpdateStatus::kNotInitialised:
      return "init";
  }
  return "?";
}

bool write_rows(const std::string& path, const UwbRunResult& res) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) {
    std::fprintf(stderr, "uwb-rcv: cannot write %s\n", path.c_str());
    return false;
  }
  std::fprintf(f, "t_s,x,y,z\n");
  for (const UwbRunRow& r : res.rows) {
    std::fprintf(f, "%.6f,%.4f,%.4f,%.4f\n", r.t_s, r.p_m.x(), r.p_m.y(), r.p_m.z());
  }
  const bool ok = std::fclose(f) == 0;
  if (!ok) std::fprintf(stderr, "uwb-rcv: error writing %s\n", path.c_str());
  return ok;
}

bool write_diag(const std::string& path, const UwbRunResult& res) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) {
    std::fprintf(stderr, "uwb-rcv: cannot write %s\n", path.c_str());
    return false;
  }
  std::fprintf(f, "t_s,anchor,range_m,truth_err_m,innovation_m,S_m2,test_ratio,weight,status\n");
  for (const UwbRangeDiagRow& r : res.diag) {
    std::fprintf(f, "%.6f,%d,%.3f,%.4f,%.4f,%.6f,%.3f,%.3f,%s\n", r.t_s, r.anchor + 1, r.range_m,
                 r.truth_error_m, r.diag.innovation, r.diag.innovation_var, r.diag.test_ratio,
                 r.diag.weight, status_name(r.diag.status));
  }
  const bool ok = std::fclose(f) == 0;
  if (!ok) std::fprintf(stderr, "uwb-rcv: error writing %s\n", path.c_str());
  return ok;
}

void print_stats(const UwbRunStats& s) {
  std::printf("  bias [m]:");
  for (double b : s.bias_m) std::printf(" %.3f", b);
  std::printf(
      "\n  ranges %d: applied %d (down-weighted %d), rejected %d, invalid %d, before init %d",
      s.ranges, s.applied, s.downweighted, s.rejected, s.invalid, s.not_initialised);
  if (s.superseded > 0) std::printf(", superseded %d", s.superseded);
  if (s.invalid_ranges > 0) std::printf(", negative (skipped) %d", s.invalid_ranges);
  if (s.source_gaps > 0) std::printf(", source gaps %d", s.source_gaps);
  if (s.source_max_diff_m > 0) {
    std::printf(", max |source - recorded| %.4f m", s.source_max_diff_m);
  }
  std::printf("; (re)initialisations %d, reflections %d\n", s.initialisations, s.reflections);
  if (!s.hyp_share.empty()) {
    std::printf("  anchor check: most probable hypothesis (share of ranges) none %.2f",
                s.hyp_share[0]);
    for (size_t j = 1; j < s.hyp_share.size(); ++j) {
      std::printf(", anchor %zu %.2f (bias %+.3f m)", j, s.hyp_share[j], s.hyp_bias_m[j]);
    }
    std::printf("\n");
  }
  std::printf("  ranges > 1 m off: %d, used at full weight %d, used down-weighted %d\n", s.off_1m,
              s.off_1m_full_weight, s.off_1m_used - s.off_1m_full_weight);
  std::printf(
      "  RMSE [m] over %d rows: x %.3f  y %.3f  z %.3f  horizontal %.3f  3D %.3f"
      "  (max horizontal error %.3f)%s\n",
      s.n_eval, s.rmse_x, s.rmse_y, s.rmse_z, s.rmse_h, s.rmse_3d, s.max_h_err,
      s.finite ? "" : "  NON-FINITE OUTPUT");
}

bool parse_source(const std::string& v, UwbRunOptions& opt) {
  if (v == "direct") {
    opt.source = nullptr;
    opt.source_name = "direct";
    return true;
  }
  if (v == "ds-twr") {
    std::string why;
    if (!make_ds_twr_source(opt.source, why)) {
      std::fprintf(stderr, "--source ds-twr: %s\n", why.c_str());
      return false;
    }
    opt.source_name = "ds-twr";
    return true;
  }
  std::fprintf(stderr, "unknown source '%s' (direct, ds-twr)\n", v.c_str());
  return false;
}

/// The run options both commands take (filter, source, bias, the robust filter's settings).
/// Returns 1 when argv[i] was one (i advanced past its value), 0 when it is not, 2 on a usage
/// error (message printed).
int parse_run_option(const char* cmd, int argc, char** argv, int& i, UwbRunOptions& opt) {
  const std::string a = argv[i];
  static const char* const kValued[] = {
      "--filter",       "--source",        "--bias",         "--motion",      "--bias-states",
      "--range-sigma",  "--acc-psd",       "--pos-psd",      "--gate",        "--huber",
      "--calib-s",      "--height-sigma",  "--bias-sigma",   "--bias-tau",    "--pw-db",
      "--pw-ref",       "--pw-max",        "--anchor-check", "--check-sigma", "--check-tau",
      "--check-memory", "--check-penalty", "--check-force"};
  bool known = false;
  for (const char* k : kValued) known = known || a == k;
  if (!known) return 0;
  if (i + 1 >= argc) {
    std::fprintf(stderr, "%s: %s needs a value\n", cmd, a.c_str());
    return 2;
  }
  const std::string v = argv[++i];
  if (a == "--filter") {
    if (v == "robust") {
      opt.filter = UwbFilterKind::kRobust;
    } else if (v == "paper") {
      opt.filter = UwbFilterKind::kPaper;
    } else {
      std::fprintf(stderr, "%s: unknown filter '%s' (robust, paper)\n", cmd, v.c_str());
      return 2;
    }
  } else if (a == "--source") {
    if (!parse_source(v, opt)) return 2;
  } else if (a == "--bias-states") {
    if (v == "none") {
      opt.robust.bias_states = kernels::UwbBiasStates::kNone;
    } else if (v == "common") {
      opt.robust.bias_states = kernels::UwbBiasStates::kCommon;
    } else if (v == "anchor") {
      opt.robust.bias_states = kernels::UwbBiasStates::kPerAnchor;
    } else {
      std::fprintf(stderr, "%s: unknown bias states '%s' (none, common, anchor)\n", cmd, v.c_str());
      return 2;
    }
  } else if (a == "--motion") {
    if (v == "cv") {
      opt.robust.motion = kernels::UwbMotionModel::kConstantVelocity;
    } else if (v == "rw") {
      opt.robust.motion = kernels::UwbMotionModel::kRandomWalk;
    } else {
      std::fprintf(stderr, "%s: unknown motion model '%s' (cv, rw)\n", cmd, v.c_str());
      return 2;
    }
  } else if (a == "--anchor-check") {
    if (v == "on" || v == "off") {
      opt.anchor_check = v == "on";
    } else {
      std::fprintf(stderr, "%s: --anchor-check: '%s' is not on or off\n", cmd, v.c_str());
      return 2;
    }
  } else if (a == "--bias") {
    if (v == "calib") {
      opt.bias = UwbBiasMode::kCalibrate;
    } else if (v == "none") {
      opt.bias = UwbBiasMode::kNone;
    } else {
      double b = 0;
      if (!parse_number(v.c_str(), b) || !(b > -5.0 && b < 5.0)) {
        std::fprintf(stderr, "%s: --bias: '%s' is not calib, none or metres in (-5, 5)\n", cmd,
                     v.c_str());
        return 2;
      }
      opt.bias = UwbBiasMode::kFixed;
      opt.bias_fixed_m = b;
    }
  } else {
    double x = 0;
    // Times constants of the anchor check may be long (a bias constant for a whole sequence).
    const double top = a == "--check-tau" || a == "--check-memory" ? 1e5 : 1e3;
    if (!parse_number(v.c_str(), x) || !(std::abs(x) < top) || (x < 0.0 && a != "--pw-ref")) {
      std::fprintf(stderr, "%s: %s: '%s' is not a number in [0, %g)\n", cmd, a.c_str(), v.c_str(),
                   top);
      return 2;
    }
    if (a == "--range-sigma") opt.robust.range_sigma_m = x;
    if (a == "--acc-psd") opt.robust.acc_psd_m2_s3 = x;
    if (a == "--pos-psd") opt.robust.pos_psd_m2_s = x;
    if (a == "--gate") opt.robust.gate_chi2 = x;
    if (a == "--huber") opt.robust.huber_k = x;
    if (a == "--calib-s") opt.calib_s = x;
    if (a == "--height-sigma") opt.robust.height_prior_sigma_m = x;
    if (a == "--bias-sigma") opt.robust.bias_sigma_m = x;
    if (a == "--bias-tau") opt.robust.bias_tau_s = x;
    if (a == "--pw-db") opt.rx_power_sigma.db_per_sigma = x;
    if (a == "--pw-ref") opt.rx_power_sigma.ref_dbm = x;
    if (a == "--pw-max") opt.rx_power_sigma.max_scale = x;
    if (a == "--check-sigma") opt.check.bias_sigma_m = x;
    if (a == "--check-tau") opt.check.bias_tau_s = x;
    if (a == "--check-memory") opt.check.memory_s = x;
    if (a == "--check-penalty") opt.check.hypothesis_penalty = x;
    if (a == "--check-force") opt.check_force_hypothesis = static_cast<int>(x);
  }
  return 1;
}

}  // namespace

int cmd_uwb_rcv(int argc, char** argv) {
  UwbRunOptions opt = default_uwb_rcv_options();
  std::string seq_dir, out, diag;
  std::vector<std::string> inject;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::fputs(kUwbRcvHelp, stdout);
      return 0;
    }
    const int r = parse_run_option("uwb-rcv", argc, argv, i, opt);
    if (r == 2) return 2;
    if (r == 1) continue;
    if ((a == "--out" || a == "--diag" || a == "--inject-bias") && i + 1 >= argc) {
      std::fprintf(stderr, "uwb-rcv: %s needs a value\n", a.c_str());
      return 2;
    }
    if (a == "--out") {
      out = argv[++i];
    } else if (a == "--diag") {
      diag = argv[++i];
    } else if (a == "--inject-bias") {
      inject.push_back(argv[++i]);
    } else if (!a.empty() && a[0] == '-') {
      std::fprintf(stderr, "uwb-rcv: unknown option '%s'\n\n%s", a.c_str(), kUwbRcvHelp);
      return 2;
    } else if (seq_dir.empty()) {
      seq_dir = a;
    } else {
      std::fprintf(stderr, "uwb-rcv: more than one SEQDIR ('%s')\n", a.c_str());
      return 2;
    }
  }
  if (seq_dir.empty() || out.empty()) {
    std::fputs(kUwbRcvHelp, stderr);
    return 2;
  }
  RcvSequence seq;
  std::string err;
  if (!load_rcv_sequence(seq_dir, seq, err)) {
    std::fprintf(stderr, "uwb-rcv: %s\n", err.c_str());
    return 1;
  }
  for (const std::string& spec : inject) {
    UwbInjectedBias b;
    std::string why;
    if (!parse_injected_bias(spec, static_cast<int>(seq.anchors_m.size()), b, why)) {
      std::fprintf(stderr, "uwb-rcv: --inject-bias: %s\n", why.c_str());
      return 2;
    }
    opt.inject.push_back(b);
    std::printf("injected: anchor %d ranges + %.3f m at the start to %.3f m at the end\n",
                b.anchor + 1, b.start_m, b.end_m);
  }
  const UwbRunResult res = run_uwb_rcv(seq, opt);
  std::printf("uwb-rcv %s: filter %s, source %s, %zu anchors, %zu ranges\n", seq_dir.c_str(),
              opt.filter == UwbFilterKind::kRobust ? "robust" : "paper", opt.source_name.c_str(),
              seq.anchors_m.size(), seq.ranges.size());
  print_stats(res.stats);
  if (seq.negative_ranges > 0) {
    std::printf("  %zu negative recorded ranges taken as gaps (the first at %s)\n",
                seq.negative_ranges, seq.first_negative.c_str());
  }
  if (!write_rows(out, res)) return 1;
  if (!diag.empty() && !write_diag(diag, res)) return 1;
  std::printf("  wrote %zu rows to %s\n", res.rows.size(), out.c_str());
  if (res.stats.n_eval == 0) {
    std::fprintf(stderr,
                 "uwb-rcv: %s: no estimate to compare with the reference (no position after the "
                 "first %.0f s within a pose gap of %.2f s): no RMSE\n",
                 seq_dir.c_str(), opt.calib_s, opt.ref_max_gap_s);
    return 1;
  }
  return res.stats.finite ? 0 : 1;
}

namespace {

/// The injected-bias cases of `eval-uwb-rcv --inject-suite`, per anchor.
struct InjectCase {
  const char* name;
  double start_m, end_m;
};
const InjectCase kInjectCases[] = {
    {"+0.3", 0.3, 0.3}, {"+0.6", 0.6, 0.6}, {"-0.4", -0.4, -0.4}, {"0>+0.6", 0.0, 0.6}};

/// Runs the robust filter of `base` on every sequence clean and with each injected case on each
/// anchor; prints one row per run and a summary per sequence. False on a load failure or a run
/// without rows.
bool run_inject_suite(const std::string& data_dir, const UwbRunOptions& base) {
  std::printf("%-10s %-10s %5s %6s %6s %6s %6s %7s %5s %5s\n", "sequence", "case", "rows", "x", "y",
              "z", "horiz", "maxhor", "rej", "dwt");
  bool ok = true;
  double sum_all = 0.0, worst_all = 0.0;
  int n_all = 0;
  for (int k = 1; k <= 3; ++k) {
    const std::string dir = data_dir + "/sequence" + std::to_string(k);
    RcvSequence seq;
    std::string err;
    if (!load_rcv_sequence(dir, seq, err)) {
      std::fprintf(stderr, "eval-uwb-rcv: %s\n", err.c_str());
      return false;
    }
    double clean = 0.0, sum = 0.0, worst = 0.0;
    int n = 0;
    const int na = static_cast<int>(seq.anchors_m.size());
    for (int c = -1; c < na * 4; ++c) {
      UwbRunOptions o = base;
      o.filter = UwbFilterKind::kRobust;
      std::string name = "clean";
      if (c >= 0) {
        const InjectCase& ic = kInjectCases[c % 4];
        o.inject.push_back({c / 4, ic.start_m, ic.end_m});
        name = "a" + std::to_string(c / 4 + 1) + " " + ic.name;
      }
      if (o.source_name == "ds-twr" && !parse_source("ds-twr", o)) return false;
      const UwbRunResult res = run_uwb_rcv(seq, o);
      const UwbRunStats& s = res.stats;
      std::printf("%-10s %-10s %5d %6.3f %6.3f %6.3f %6.3f %7.3f %5d %5d%s\n",
                  ("sequence" + std::to_string(k)).c_str(), name.c_str(), s.n_eval, s.rmse_x,
                  s.rmse_y, s.rmse_z, s.rmse_h, s.max_h_err, s.rejected, s.downweighted,
                  s.finite ? "" : " NON-FINITE");
      ok = ok && s.finite && s.n_eval > 0;
      if (c < 0) {
        clean = s.rmse_h;
      } else {
        sum += s.rmse_h;
        worst = std::max(worst, s.rmse_h);
        ++n;
      }
    }
    std::printf("sequence%d: clean %.3f, injected mean %.3f, worst %.3f (%d cases)\n", k, clean,
                n > 0 ? sum / n : 0.0, worst, n);
    sum_all += sum;
    n_all += n;
    worst_all = std::max(worst_all, worst);
  }
  std::printf("all injected: mean %.3f, worst %.3f (%d cases)\n", n_all > 0 ? sum_all / n_all : 0.0,
              worst_all, n_all);
  std::printf(
      "Horizontal RMSE in m over the rows after the first 15 s, robust filter. Cases: anchor K's\n"
      "ranges + 0.3 m, + 0.6 m, - 0.4 m for the whole sequence, and a drift from 0 to + 0.6 m.\n");
  return ok;
}

}  // namespace

int cmd_eval_uwb_rcv(int argc, char** argv) {
  std::string data_dir = "../shared/data/rcv_uwb";
  UwbRunOptions base = default_uwb_rcv_options();
  bool limit = false, suite = false;
  std::vector<std::string> inject;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::fputs(kEvalHelp, stdout);
      return 0;
    }
    const int r = parse_run_option("eval-uwb-rcv", argc, argv, i, base);
    if (r == 2) return 2;
    if (r == 1) continue;
    if (a == "--limit") {
      limit = true;
    } else if (a == "--inject-suite") {
      suite = true;
    } else if (a == "--inject-bias") {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "eval-uwb-rcv: --inject-bias needs a value\n");
        return 2;
      }
      inject.push_back(argv[++i]);
    } else if (!a.empty() && a[0] == '-') {
      std::fprintf(stderr, "eval-uwb-rcv: unknown option '%s'\n\n%s", a.c_str(), kEvalHelp);
      return 2;
    } else {
      data_dir = a;
    }
  }
  for (const std::string& spec : inject) {
    UwbInjectedBias b;
    std::string why;
    // rcv_uwb has four anchors in every sequence; a sequence with fewer fails below by name.
    if (!parse_injected_bias(spec, kernels::kUwbMaxAnchors, b, why)) {
      std::fprintf(stderr, "eval-uwb-rcv: --inject-bias: %s\n", why.c_str());
      return 2;
    }
    base.inject.push_back(b);
  }
  if (suite) {
    std::printf("eval-uwb-rcv %s --inject-suite (source %s)\n", data_dir.c_str(),
                base.source_name.c_str());
    return run_inject_suite(data_dir, base) ? 0 : 1;
  }
  std::printf("eval-uwb-rcv %s (source %s; settings chosen on sequence1, sequences 2-3 held out)\n",
              data_dir.c_str(), base.source_name.c_str());
  std::printf("%-10s %-8s %5s %6s %6s %6s %6s %6s %7s %5s %5s %5s %6s\n", "sequence", "filter",
              "rows", "x", "y", "z", "horiz", "3D", "maxhor", "rej", "dwt", ">1m", ">1mfw");
  bool all_ok = true;
  for (int k = 1; k <= 3; ++k) {
    const std::string dir = data_dir + "/sequence" + std::to_string(k);
    RcvSequence seq;
    std::string err;
    if (!load_rcv_sequence(dir, seq, err)) {
      std::fprintf(stderr, "eval-uwb-rcv: %s\n", err.c_str());
      return 1;
    }
    for (const UwbInjectedBias& b : base.inject) {
      if (b.anchor >= static_cast<int>(seq.anchors_m.size())) {
        std::fprintf(stderr, "eval-uwb-rcv: --inject-bias: %s has no anchor %d\n", dir.c_str(),
                     b.anchor + 1);
        return 2;
      }
    }
    struct Variant {
      const char* name;
      UwbRunOptions opt;
    };
    std::vector<Variant> variants;
    variants.push_back({"robust", base});
    variants.push_back({"no-check", base});
    variants.back().opt.anchor_check = false;  // the robust filter alone, as before
    variants.push_back({"rob-flat", base});
    variants.back().opt.rx_power_sigma.db_per_sigma = 0.0;  // one sigma for every range
    variants.push_back({"rob-cal", base});
    variants.back().opt.bias = UwbBiasMode::kCalibrate;
    variants.push_back({"paper", base});
    variants.back().opt.filter = UwbFilterKind::kPaper;
    if (limit) {
      static const char* const kNames[] = {"orac-1s", "orac-2s", "orac-4s", "orac-8s"};
      static const double kWindows[] = {1.0, 2.0, 4.0, 8.0};
      for (int w = 0; w < 4; ++w) {
        variants.push_back({kNames[w], base});
        variants.back().opt.oracle_bias_window_s = kWindows[w];
      }
    }
    for (Variant& v : variants) {
      const char* name = v.name;
      // A fresh virtual radio for every run: its clocks and sequence numbers carry state, and
      // each variant must see the same ranges as `uwb-rcv` alone would.
      if (v.opt.source_name == "ds-twr" && !parse_source("ds-twr", v.opt)) return 1;
      const UwbRunResult res = run_uwb_rcv(seq, v.opt);
      const UwbRunStats& s = res.stats;
      std::printf("%-10s %-8s %5d %6.3f %6.3f %6.3f %6.3f %6.3f %7.3f %5d %5d %5d %6d%s\n",
                  ("sequence" + std::to_string(k)).c_str(), name, s.n_eval, s.rmse_x, s.rmse_y,
                  s.rmse_z, s.rmse_h, s.rmse_3d, s.max_h_err, s.rejected, s.downweighted, s.off_1m,
                  s.off_1m_full_weight, s.finite ? "" : " NON-FINITE");
      if (s.n_eval == 0) {
        std::fprintf(stderr, "eval-uwb-rcv: %s, %s: no estimate to compare with the reference\n",
                     dir.c_str(), name);
      }
      all_ok = all_ok && s.finite && s.n_eval > 0;
    }
  }
  std::printf(
      "RMSE in m over the rows after the first 15 s. robust: the robust filter, one bias 0.25 m,\n"
      "range sigma scaled by RX power, with the biased-anchor check; no-check: the same without\n"
      "the check; rob-flat: the same with one sigma for all ranges; rob-cal:\n"
      "per-anchor biases from the first 15 s and the reference; paper: eq. 22-26, no bias, no\n"
      "gate. rej = ranges gated out, dwt = used down-weighted, >1m = ranges more than 1 m off\n"
      "the truth (after bias), >1mfw = of these used at full weight.%s\n",
      limit ? "\norac-Ns (ORACLE, analysis only): robust with each range corrected by its anchor's"
              " true\nerror averaged over a centred N s window."
            : "");
  return all_ok ? 0 : 1;
}

}  // namespace bracelet::hostsim
