// host-sim eval-tag DIR: the tag mode's methods on a tag recording folder (host-sim/tag/README.md).
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "commands.hpp"
#include "io/cli.hpp"
#include "io/json.hpp"
#include "io/text_file.hpp"
#include "tag/tag_eval.hpp"
#include "tag/tag_recording.hpp"

namespace bracelet::hostsim {

namespace {

const char kUsage[] =
    "usage: host-sim eval-tag DIR [--method uwb|uwb_robust|best|all] [--out OUTDIR]\n"
    "                         [--oracle-bias] [--set NAME=VALUE ...]\n"
    "  Runs the tag mode's methods on a tag recording folder DIR (anchors.csv, imu_tag.csv,\n"
    "  uwb_tag.csv, optional reference.csv and tag.json; host-sim/tag/README.md) directly on the\n"
    "  kernels at the recording's time stamps:\n"
    "    uwb         the paper's range EKF (eq. 22-26), one round per burst\n"
    "    uwb_robust  the robust range EKF (constant velocity, gate, Huber), range by range\n"
    "    best        the tightly coupled INS/UWB error-state filter (yaw from the motion)\n"
    "    all         the three (default)\n"
    "  --out OUTDIR (default eval-tag): OUTDIR/<method>.csv per method and OUTDIR/estimate.csv\n"
    "    (best's, or the one method's), t_s,x,y,z,qw,qx,qy,qz (recording clock, anchor frame,\n"
    "    sensor to anchor frame; the uwb methods carry 1,0,0,0); with reference.csv\n"
    "    OUTDIR/summary.json and a table of the position RMSE x, y, z, horizontal, 3D [m]\n"
    "    (the estimate's first 5 s and the reference's gaps > 0.2 s left out).\n"
    "  --oracle-bias: tag.json's registration.range_bias_m taken as the anchors' calibration\n"
    "    biases (an analysis of what limits the accuracy, not a method).\n"
    "  --set NAME=VALUE: one setting (repeatable): a member of best's TagInsParams\n"
    "    (kernels/tag_ins.hpp, e.g. acc_noise_m_s2_rthz=0.1), uwb.process_var_m2,\n"
    "    uwb.range_sigma_m, uwb_robust.range_sigma_m.\n";

}  // namespace

int cmd_eval_tag(int argc, char** argv) {
  std::string dir, out_dir = "eval-tag", method = "all";
  bool oracle = false;
  TagRunOptions opt;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has = i + 1 < argc;
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    } else if (a == "--method" && has) {
      method = argv[++i];
      if (method != "uwb" && method != "uwb_robust" && method != "best" && method != "all") {
        std::fprintf(stderr, "eval-tag: --method '%s': not uwb, uwb_robust, best or all\n",
                     method.c_str());
        return 2;
      }
    } else if (a == "--out" && has) {
      out_dir = argv[++i];
    } else if (a == "--set" && has) {
      const std::string kv = argv[++i];
      const auto eq = kv.find('=');
      double v = 0;
      const std::string name = eq == std::string::npos ? kv : kv.substr(0, eq);
      bool ok = eq != std::string::npos && parse_number(kv.c_str() + eq + 1, v);
      if (ok && name == "uwb.process_var_m2" && v > 0) {
        opt.uwb_process_var_m2 = v;
      } else if (ok && name == "uwb.range_sigma_m" && v > 0) {
        opt.uwb_range_sigma_m = v;
      } else if (ok && name == "uwb_robust.range_sigma_m" && v > 0) {
        opt.uwb_robust_range_sigma_m = v;
      } else {
        ok = ok && set_tag_ins_param(opt.ins, name, v);
      }
      if (!ok) {
        std::fprintf(stderr,
                     "eval-tag: --set '%s': not NAME=NUMBER of a TagInsParams member, "
                     "uwb.process_var_m2, uwb.range_sigma_m or uwb_robust.range_sigma_m\n",
                     kv.c_str());
        return 2;
      }
    } else if (a == "--oracle-bias") {
      oracle = true;
    } else if (!a.empty() && a[0] != '-' && dir.empty()) {
      dir = a;
    } else {
      std::fprintf(stderr, "eval-tag: unknown or incomplete argument '%s'\n%s", a.c_str(), kUsage);
      return 2;
    }
  }
  if (dir.empty()) {
    std::fputs(kUsage, stderr);
    return 2;
  }
  TagRecording rec;
  std::string error;
  if (!read_tag_recording(dir, rec, error)) {
    std::fprintf(stderr, "eval-tag: %s\n", error.c_str());
    return 1;
  }
  if (oracle && !rec.has_range_bias) {
    std::fprintf(stderr, "eval-tag: --oracle-bias: %s has no tag.json registration.range_bias_m\n",
                 dir.c_str());
    return 1;
  }
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec) {
    std::fprintf(stderr, "eval-tag: %s: cannot create: %s\n", out_dir.c_str(),
                 ec.message().c_str());
    return 1;
  }
  std::vector<std::string> methods;
  if (method == "all")
    methods = {"uwb", "uwb_robust", "best"};
  else
    methods = {method};
  opt.oracle_bias = oracle;
  std::printf("eval-tag: %s: %zu anchors, %zu IMU samples%s, %zu ranges%s%s\n", dir.c_str(),
              rec.anchors.size(), rec.imu.size(), rec.has_mag ? " (with magnetometer)" : "",
              rec.uwb.size(), rec.has_reference ? ", reference" : ", no reference",
              oracle ? ", oracle biases" : "");
  Json summary = Json::object();
  summary.set("recording", Json::string(dir));
  summary.set("oracle_bias", Json::boolean(oracle));
  Json rows = Json::array();
  if (rec.has_reference)
    std::printf("  %-11s %8s %8s %8s %8s %8s   %s\n", "method", "x", "y", "z", "horiz", "3D",
                "RMSE [m]");
  for (const std::string& m : methods) {
    TagRunStats st;
    const std::vector<TagEstimateRow> est = m == "uwb"          ? run_tag_uwb_paper(rec, opt, st)
                                            : m == "uwb_robust" ? run_tag_uwb_robust(rec, opt, st)
                                                                : run_tag_best(rec, opt, st);
    if (!write_tag_estimate(out_dir + "/" + m + ".csv", est, error) ||
        ((m == "best" || methods.size() == 1) &&
         !write_tag_estimate(out_dir + "/estimate.csv", est, error))) {
      std::fprintf(stderr, "eval-tag: %s\n", error.c_str());
      return 1;
    }
    Json row = Json::object();
    row.set("method", Json::string(m));
    row.set("rows", Json::number(static_cast<double>(est.size())));
    row.set("ranges", Json::number(st.ranges));
    row.set("ranges_applied", Json::number(st.applied));
    row.set("ranges_gated", Json::number(st.rejected));
    if (m == "best") {
      row.set("yaw_hypothesis", Json::number(st.selected_hypothesis));
      row.set("yaw_selected_at_s", Json::number(st.selected_at_s));
      row.set("gravity_along", Json::string(st.gravity_sign < 0   ? "+z"
                                            : st.gravity_sign > 0 ? "-z"
                                                                  : "undecided"));
      Json b = Json::object();
      for (std::size_t k = 0; k < st.range_bias_m.size(); ++k)
        b.set(std::to_string(rec.anchors[k].id), Json::number(st.range_bias_m[k]));
      row.set("range_bias_m", b);
    }
    if (rec.has_reference) {
      const TagRmse r = tag_rmse(est, rec.reference);
      Json e = Json::object();
      e.set("x", Json::number(r.x));
      e.set("y", Json::number(r.y));
      e.set("z", Json::number(r.z));
      e.set("horizontal", Json::number(r.horizontal));
      e.set("3d", Json::number(r.d3));
      e.set("rows", Json::number(r.n));
      row.set("rmse_m", e);
      std::printf(
          "  %-11s %8.4f %8.4f %8.4f %8.4f %8.4f   (%d rows; ranges %d, applied %d, "
          "gated %d)\n",
          m.c_str(), r.x, r.y, r.z, r.horizontal, r.d3, r.n, st.ranges, st.applied, st.rejected);
    } else {
      std::printf("  %-11s %zu rows (ranges %d, applied %d, gated %d)\n", m.c_str(), est.size(),
                  st.ranges, st.applied, st.rejected);
    }
    if (m == "best")
      std::printf(
          "  best: hypothesis %d kept after %.2f s (gravity along %s of the anchor frame)\n",
          st.selected_hypothesis, st.selected_at_s,
          st.gravity_sign < 0   ? "+z"
          : st.gravity_sign > 0 ? "-z"
                                : "?");
    rows.push(row);
  }
  summary.set("methods", rows);
  if (rec.has_reference &&
      !write_text_file(out_dir + "/summary.json", summary.dump(1) + "\n", error)) {
    std::fprintf(stderr, "eval-tag: %s\n", error.c_str());
    return 1;
  }
  return 0;
}

}  // namespace bracelet::hostsim
