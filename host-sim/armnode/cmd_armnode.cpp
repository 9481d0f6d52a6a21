// host-sim commands of the arm node loop:
//   run-recording DIR --method M --out OUTDIR [--init-from-reference] [--trace-out FILE]
//   bundle-motions --out DIR [--profile P] [--seed N] [--motions 1,2,3]
//   run-bundle DIR --out OUTDIR [--methods a,b,...]
// See host-sim/armnode/README.md.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "armnode/node_runner.hpp"
#include "armnode/summary.hpp"
#include "bracelet/hosted/record_json.hpp"
#include "calibration/calibrate.hpp"
#include "commands.hpp"
#include "fusion/run_fusion.hpp"
#include "io/cli.hpp"
#include "io/text_file.hpp"
#include "live/stream.hpp"
#include "sim/simulator.hpp"

namespace bracelet::hostsim {

namespace {

using armnode::NodeRunOptions;
using armnode::NodeRunOutput;

std::vector<std::string> split_commas(const std::string& s) {
  std::vector<std::string> out;
  std::size_t a = 0;
  while (a <= s.size()) {
    const std::size_t b = s.find(',', a);
    out.push_back(s.substr(a, b == std::string::npos ? std::string::npos : b - a));
    if (b == std::string::npos) break;
    a = b + 1;
  }
  return out;
}

bool make_dir(const std::string& dir, std::string& error) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) {
    error = dir + ": cannot create directory: " + ec.message();
    return false;
  }
  return true;
}

int recording_motion(const Recording& rec) {
  if (rec.arm_extra.is_object()) {
    const Json* m = rec.arm_extra.find("motion");
    if (m != nullptr && m->is_number()) return static_cast<int>(m->as_number());
  }
  return 0;
}

void print_counters(const char* what, const app::ArmNodeCounters& c) {
  std::printf(
      "%s: %u ticks (%u without a sample of every unit); IMU missed data-ready %u/%u, bus faults "
      "%u/%u; UWB rounds %u/%u done of %u/%u, over budget %u/%u, skipped %u/%u, ranges %u/%u, gaps "
      "%u/%u, fixes %u/%u; filter faults %u\n",
      what, c.ticks, c.ticks_without_sample, c.imu[0].missed_data_ready, c.imu[1].missed_data_ready,
      c.imu[0].bus_faults, c.imu[1].bus_faults, c.rounds_done[0], c.rounds_done[1],
      c.rounds_started[0], c.rounds_started[1], c.rounds_over_budget[0], c.rounds_over_budget[1],
      c.rounds_skipped[0], c.rounds_skipped[1], c.ranges_ok[0], c.ranges_ok[1], c.range_gaps[0],
      c.range_gaps[1], c.uwb_fixes[0], c.uwb_fixes[1], c.filter_faults);
}

// --best-set NAME=VALUE of `cmd`: applied to `best`, appended to `label` (RmseRow::best_settings).
// False after printing why.
bool take_best_set(const char* cmd, const char* name_value, kernels::ArmFusionParams<double>& best,
                   std::string& label) {
  std::string error;
  if (!fusion::apply_best_setting(name_value, "--best-set", best, error)) {
    std::fprintf(stderr, "%s: %s\n", cmd, error.c_str());
    return false;
  }
  label += (label.empty() ? "" : ",") + std::string(name_value);
  return true;
}

// RmseRow::orient_filter: set where the setting changed what ran.
std::string orient_label(const NodeRunOptions& o) {
  const bool imu = o.method == app::ArmMethod::kImuEuler || o.method == app::ArmMethod::kImuRk4;
  return imu && o.orient_filter != kernels::OrientFilterKind::kMadgwick
             ? kernels::to_string(o.orient_filter)
             : "";
}

}  // namespace

int cmd_run_recording(int argc, char** argv) {
  const char* usage =
      "usage: host-sim run-recording DIR --method M --out OUTDIR [--init-from-reference]\n"
      "         [--trace-out FILE] [--orient-filter madgwick|best] [--best-set NAME=VALUE ...]\n"
      "         [--no-mount-calibration]\n"
      "  Turns the sensor-level recording DIR into HAL traffic through the virtual MPU-9250s and\n"
      "  DW1000s, runs the node loop on it and writes OUTDIR/estimate.csv (t_s,ua_x,..,fa_z per\n"
      "  100 Hz tick) and, with a reference, OUTDIR/summary.json. M: imu_euler, imu_rk4, uwb,\n"
      "  imu_uwb, imu_uwb_literal, imu_uwb_corrected, best. --trace-out saves the HAL traffic\n"
      "  (.xz or .gz: compressed).\n"
      "  The node starts once both units have been still for 2 s (the calibration pose: the arm\n"
      "  hanging, segment frames = navigation frame), which gives the gyro biases and each unit's\n"
      "  mounting; --no-mount-calibration takes sensor frame = segment frame (the paper's).\n"
      "  --orient-filter: the segment orientation filter of imu_euler and imu_rk4, madgwick (the\n"
      "  paper's, default) or best (the project's OrientEskf in its place, per unit).\n"
      "  --best-set NAME=VALUE (repeatable): a parameter of the best filter, e.g. girdle=1\n"
      "  (names: host-sim/fusion/README.md, as eval-fusion --set).\n"
      "  --calibration CAL.json | UA.json,FA.json: each unit's IMU samples corrected with its\n"
      "  calibration file before the virtual MPU-9250s (host-sim/calibration/README.md).\n"
      "  --udp HOST:PORT [--udp-format json|binary] [--udp-unpaced]: the records also sent as the\n"
      "  Linux program's live output, after the run, at their own pace "
      "(host-sim/live/README.md).\n";
  std::string dir, out_dir, trace_out, best_label, calibration, calibration_note;
  live::StreamOptions udp;
  NodeRunOptions opt;
  bool have_method = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::fputs(usage, stdout);
      return 0;
    } else if (a == "--method" && i + 1 < argc) {
      if (!app::parse_arm_method(argv[++i], opt.method)) {
        std::fprintf(stderr,
                     "run-recording: --method '%s': not one of imu_euler, imu_rk4, uwb, "
                     "imu_uwb, imu_uwb_literal, imu_uwb_corrected, best\n",
                     argv[i]);
        return 2;
      }
      have_method = true;
    } else if (a == "--out" && i + 1 < argc) {
      out_dir = argv[++i];
    } else if (a == "--trace-out" && i + 1 < argc) {
      trace_out = argv[++i];
    } else if (a == "--calibration" && i + 1 < argc) {
      calibration = argv[++i];
    } else if (a == "--udp" && i + 1 < argc) {
      if (!hosted::parse_host_port(argv[++i], udp.host, udp.port)) {
        std::fprintf(stderr, "run-recording: --udp '%s' is not HOST:PORT\n", argv[i]);
        return 2;
      }
    } else if (a == "--udp-format" && i + 1 < argc &&
               (!std::strcmp(argv[i + 1], "json") || !std::strcmp(argv[i + 1], "binary"))) {
      udp.binary = !std::strcmp(argv[++i], "binary");
    } else if (a == "--udp-unpaced") {
      udp.paced = false;
    } else if (a == "--init-from-reference") {
      opt.init_from_reference = true;
    } else if (a == "--no-mount-calibration") {
      opt.mount_calibration = false;
    } else if (a == "--orient-filter" && i + 1 < argc) {
      if (!kernels::parse_orient_filter(argv[++i], opt.orient_filter)) {
        std::fprintf(stderr, "run-recording: --orient-filter '%s': not madgwick or best\n",
                     argv[i]);
        return 2;
      }
    } else if (a == "--best-set" && i + 1 < argc) {
      if (!take_best_set("run-recording", argv[++i], opt.best, best_label)) return 2;
    } else if (!a.empty() && a[0] != '-' && dir.empty()) {
      dir = a;
    } else {
      std::fprintf(stderr, "run-recording: unknown or incomplete argument '%s'\n%s", a.c_str(),
                   usage);
      return 2;
    }
  }
  if (dir.empty() || out_dir.empty() || !have_method) {
    std::fputs(usage, stderr);
    return 2;
  }
  std::string error;
  Recording rec;
  if (!read_recording(dir, rec, error) ||
      (!calibration.empty() &&
       !apply_calibration_files(rec, calibration, calibration_note, error))) {
    std::fprintf(stderr, "run-recording: %s\n", error.c_str());
    return 1;
  }
  opt.producer = "host-sim run-recording " + dir;
  trace::Trace tr;
  NodeRunOutput out;
  std::fprintf(stderr, "run-recording: %s: %zu ticks of %s through the virtual devices...\n",
               dir.c_str(), rec.imu_ua.size(), app::to_string(opt.method));
  if (!armnode::run_node_live(rec, opt, trace_out.empty() ? nullptr : &tr, out, error)) {
    std::fprintf(stderr, "run-recording: %s\n", error.c_str());
    return 1;
  }
  if (!calibration_note.empty()) tr.header.notes.push_back(calibration_note);
  if (!make_dir(out_dir, error) ||
      !armnode::write_estimate_csv(out_dir + "/estimate.csv", out, error) ||
      (!trace_out.empty() && !trace::save_trace(trace_out, tr, error))) {
    std::fprintf(stderr, "run-recording: %s\n", error.c_str());
    return 1;
  }
  print_counters("node", out.counters);
  std::printf("estimate: %s/estimate.csv (%zu rows)\n", out_dir.c_str(), out.records.size());
  if (!rec.reference.empty()) {
    std::vector<armnode::RmseRow> rows;
    if (!armnode::rmse_rows(rec, out, recording_motion(rec), app::to_string(opt.method), rows,
                            error, orient_label(opt),
                            opt.method == app::ArmMethod::kBest ? best_label : std::string()) ||
        !armnode::write_summary_json(out_dir + "/summary.json", rows, error)) {
      std::fprintf(stderr, "run-recording: %s\n", error.c_str());
      return 1;
    }
    armnode::print_rmse_rows(rows);
    std::printf("summary: %s/summary.json\n", out_dir.c_str());
  }
  hal::linux_backend::UdpCounters sent;
  if (udp.port && !live::stream_records(out.records, udp, sent, error)) {
    std::fprintf(stderr, "run-recording: --udp: %s\n", error.c_str());
    return 1;
  }
  if (udp.port) {
    std::printf("udp %s:%u: %llu sent, %llu dropped, %llu refused\n", udp.host.c_str(),
                static_cast<unsigned>(udp.port), static_cast<unsigned long long>(sent.sent),
                static_cast<unsigned long long>(sent.dropped),
                static_cast<unsigned long long>(sent.refused));
  }
  return 0;
}

int cmd_bundle_motions(int argc, char** argv) {
  const char* usage =
      "usage: host-sim bundle-motions --out DIR [--profile paper] [--seed 1] [--motions 1,2,3]\n"
      "  Simulates the paper's motions, runs the node loop live on the virtual devices and writes\n"
      "  DIR/motionN/{anchors.csv, arm.json, reference.csv.xz, node.trace.xz}: the bundled traces\n"
      "  that `run-bundle` (make run) replays.\n";
  std::string out_dir, profile_name = "paper", motions = "1,2,3";
  std::uint64_t seed = 1;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::fputs(usage, stdout);
      return 0;
    } else if (a == "--out" && i + 1 < argc) {
      out_dir = argv[++i];
    } else if (a == "--profile" && i + 1 < argc) {
      profile_name = argv[++i];
    } else if (a == "--seed" && i + 1 < argc) {
      if (!parse_u64(argv[++i], seed)) {
        std::fprintf(stderr, "bundle-motions: --seed '%s': not a non-negative integer\n", argv[i]);
        return 2;
      }
    } else if (a == "--motions" && i + 1 < argc) {
      motions = argv[++i];
    } else {
      std::fprintf(stderr, "bundle-motions: unknown or incomplete argument '%s'\n%s", a.c_str(),
                   usage);
      return 2;
    }
  }
  if (out_dir.empty()) {
    std::fputs(usage, stderr);
    return 2;
  }
  sim::SimProfile profile;
  if (!sim::profile_by_name(profile_name, profile)) {
    std::fprintf(stderr, "bundle-motions: --profile '%s': unknown\n", profile_name.c_str());
    return 2;
  }
  for (const std::string& ms : split_commas(motions)) {
    long motion = 0;
    if (!parse_integer(ms.c_str(), motion) || motion < 1 || motion > 3) {
      std::fprintf(stderr, "bundle-motions: --motions: '%s' is not 1, 2 or 3\n", ms.c_str());
      return 2;
    }
    const int m = static_cast<int>(motion);
    Recording rec = sim::simulate(profile, m, seed);
    const std::string d = out_dir + "/motion" + std::to_string(m);
    std::string error;
    NodeRunOptions opt;
    opt.producer = "host-sim bundle-motions --profile " + profile_name + " --seed " +
                   std::to_string(seed) + " (motion " + std::to_string(m) + ")";
    trace::Trace tr;
    NodeRunOutput out;
    std::fprintf(stderr, "bundle-motions: motion %d (%zu ticks)...\n", m, rec.imu_ua.size());
    Recording meta = rec;
    meta.imu_ua.clear();
    meta.imu_fa.clear();
    meta.uwb_ua.clear();
    meta.uwb_fa.clear();
    if (!armnode::run_node_live(rec, opt, &tr, out, error) || !make_dir(d, error) ||
        !write_recording_meta(d, meta, error) ||
        !trace::save_trace(d + "/node.trace.xz", tr, error)) {
      std::fprintf(stderr, "bundle-motions: motion %d: %s\n", m, error.c_str());
      return 1;
    }
    std::printf("motion %d: %s (%zu HAL records, %zu ticks)\n", m, d.c_str(), tr.records.size(),
                out.records.size());
  }
  return 0;
}

int cmd_run_bundle(int argc, char** argv) {
  const char* usage =
      "usage: host-sim run-bundle DIR --out OUTDIR [--methods imu_euler,imu_rk4,uwb,imu_uwb,\n"
      "         imu_uwb_literal,imu_uwb_corrected,best] [--init-from-reference] [--no-plots]\n"
      "         [--orient-filter madgwick|best] [--best-set NAME=VALUE ...]\n"
      "         [--no-mount-calibration]\n"
      "  Replays DIR/motionN/node.trace.xz through the node loop with each method; prints the\n"
      "  paper's Tables 1 and 3 shape (per-axis RMSE [cm]) and writes OUTDIR/summary.json,\n"
      "  OUTDIR/motionN/<method>.csv, OUTDIR/motionN/reference.csv and SVG plots.\n"
      "  --orient-filter best: imu_euler and imu_rk4 run OrientEskf in Madgwick's place (their\n"
      "  summary rows carry \"orient_filter\": \"best\"); default madgwick.\n"
      "  --best-set NAME=VALUE (repeatable): a parameter of the best filter, e.g. girdle=1 (its\n"
      "  summary rows carry \"best_settings\"; names: host-sim/fusion/README.md).\n";
  std::string dir, out_dir;
  std::string methods = "imu_euler,imu_rk4,uwb,imu_uwb,imu_uwb_literal,imu_uwb_corrected,best";
  bool init_ref = false, plots = true, mount_calibration = true;
  kernels::OrientFilterKind orient_filter = kernels::OrientFilterKind::kMadgwick;
  kernels::ArmFusionParams<double> best_params{};
  std::string best_label;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::fputs(usage, stdout);
      return 0;
    } else if (a == "--out" && i + 1 < argc) {
      out_dir = argv[++i];
    } else if (a == "--methods" && i + 1 < argc) {
      methods = argv[++i];
    } else if (a == "--init-from-reference") {
      init_ref = true;
    } else if (a == "--no-plots") {
      plots = false;
    } else if (a == "--no-mount-calibration") {
      mount_calibration = false;
    } else if (a == "--orient-filter" && i + 1 < argc) {
      if (!kernels::parse_orient_filter(argv[++i], orient_filter)) {
        std::fprintf(stderr, "run-bundle: --orient-filter '%s': not madgwick or best\n", argv[i]);
        return 2;
      }
    } else if (a == "--best-set" && i + 1 < argc) {
      if (!take_best_set("run-bundle", argv[++i], best_params, best_label)) return 2;
    } else if (!a.empty() && a[0] != '-' && dir.empty()) {
      dir = a;
    } else {
      std::fprintf(stderr, "run-bundle: unknown or incomplete argument '%s'\n%s", a.c_str(), usage);
      return 2;
    }
  }
  if (dir.empty() || out_dir.empty()) {
    std::fputs(usage, stderr);
    return 2;
  }
  std::vector<app::ArmMethod> ms;
  for (const std::string& s : split_commas(methods)) {
    app::ArmMethod m;
    if (!app::parse_arm_method(s.c_str(), m)) {
      std::fprintf(stderr, "run-bundle: --methods: '%s' is not a method\n", s.c_str());
      return 2;
    }
    ms.push_back(m);
  }
  std::string error;
  std::vector<armnode::RmseRow> rows;
  int bundles = 0;
  for (int motion = 1; motion <= 3; ++motion) {
    const std::string d = dir + "/motion" + std::to_string(motion);
    if (!std::filesystem::exists(d + "/node.trace.xz")) continue;
    ++bundles;
    Recording meta;
    trace::Trace tr;
    if (!read_recording_meta(d, meta, error) ||
        !trace::load_trace(d + "/node.trace.xz", tr, error)) {
      std::fprintf(stderr, "run-bundle: %s\n", error.c_str());
      return 1;
    }
    const std::string od = out_dir + "/motion" + std::to_string(motion);
    if (!make_dir(od, error) || !armnode::write_reference_csv(od + "/reference.csv", meta, error)) {
      std::fprintf(stderr, "run-bundle: %s\n", error.c_str());
      return 1;
    }
    std::vector<armnode::PlotRun> runs;
    for (app::ArmMethod m : ms) {
      NodeRunOptions opt;
      opt.method = m;
      opt.init_from_reference = init_ref;
      opt.orient_filter = orient_filter;
      opt.best = best_params;
      opt.mount_calibration = mount_calibration;
      NodeRunOutput out;
      std::fprintf(stderr, "run-bundle: motion %d, %s...\n", motion, app::to_string(m));
      if (!armnode::run_node_replay(tr, d + "/node.trace.xz", meta, opt, out, error) ||
          !armnode::rmse_rows(meta, out, motion, app::to_string(m), rows, error, orient_label(opt),
                              m == app::ArmMethod::kBest ? best_label : std::string()) ||
          !armnode::write_estimate_csv(od + "/" + app::to_string(m) + ".csv", out, error)) {
        std::fprintf(stderr, "run-bundle: motion %d, %s: %s\n", motion, app::to_string(m),
                     error.c_str());
        return 1;
      }
      runs.push_back(armnode::PlotRun{app::to_string(m), armnode::estimate_of(out)});
    }
    if (plots && !armnode::write_position_plots(od, motion, meta, runs, error)) {
      std::fprintf(stderr, "run-bundle: %s\n", error.c_str());
      return 1;
    }
  }
  if (bundles == 0) {
    std::fprintf(stderr, "run-bundle: %s: no motionN/node.trace.xz found\n", dir.c_str());
    return 1;
  }
  if (orient_filter != kernels::OrientFilterKind::kMadgwick)
    std::printf("orientation filter of imu_euler and imu_rk4: %s (OrientEskf per unit)\n",
                kernels::to_string(orient_filter));
  armnode::print_paper_tables(rows);
  if (!armnode::write_summary_json(out_dir + "/summary.json", rows, error)) {
    std::fprintf(stderr, "run-bundle: %s\n", error.c_str());
    return 1;
  }
  std::printf("summary: %s/summary.json; trajectories and plots: %s/motionN/\n", out_dir.c_str(),
              out_dir.c_str());
  return 0;
}

}  // namespace bracelet::hostsim
