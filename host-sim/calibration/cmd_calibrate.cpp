// host-sim calibrate-mag | calibrate-gyro | calibrate-acc RECORDING --out CAL.json, and
// host-sim eval-mag-cal [DIR]: the magnetometer fit on every BROAD trial, with the heading of the
// orientation filters before and after each trial's own calibration.
// host-sim/calibration/README.md.
#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "bracelet/hosted/calibration_file.hpp"
#include "bracelet/kernels/quaternion.hpp"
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

const char kCalibrateHelp[] =
    "usage: host-sim calibrate-mag|calibrate-gyro|calibrate-acc RECORDING --out CAL.json\n"
    "                 [--sensor ID] [--coverage F] [--trim K] [--passes N] [--hard-iron-only]\n"
    "\n"
    "Runs the node's calibration session (app/calibration_session.hpp) over every sample of\n"
    "RECORDING (a BROAD trial .mat or a CSV t_s,gx,gy,gz,ax,ay,az,mx,my,mz, as host-sim orient\n"
    "reads) and writes the result as a section of CAL.json (firmware/hosted/README.md); an\n"
    "existing CAL.json keeps its other sections.\n"
    "  calibrate-mag   the unit turned through all orientations: hard and soft iron (ellipsoid\n"
    "                  fit with residual trimming), field norm, residual, coverage\n"
    "  calibrate-gyro  the unit at rest (still windows of 1 s): the gyro bias\n"
    "  calibrate-acc   the unit held still in six poses or more, each axis up and down once:\n"
    "                  accelerometer offsets and scales\n"
    "  --sensor    the file's sensor id, default recording:NAME (NAME: the file's stem)\n"
    "  --coverage  mag: coverage taken as enough, 0..1, default 0.7 (below it: not written)\n"
    "  --trim      mag: trimming threshold in RMS residuals, default 3\n"
    "  --passes    mag: fits at most (1: plain least squares), default 8\n"
    "  --hard-iron-only  mag: fit a sphere (soft iron the identity)\n"
    "Exit: 0 written, 1 bad input or no usable result, 2 usage.\n";

const char kEvalHelp[] =
    "usage: host-sim eval-mag-cal [DIR] [--json OUT.json]\n"
    "\n"
    "For every *.mat trial in DIR (default ../shared/data/broad): the magnetometer fit of\n"
    "calibrate-mag on the trial (field norm, residual, coverage, trimmed share, hard iron, axis\n"
    "ratio; beside them the spread of the raw field norm), and the heading RMSE [deg] of\n"
    "madgwick-rk4 and best (host-sim orient's filters, double) without the trial's own\n"
    "calibration (raw), with it (cal), and with its hard iron only (b: calibrate-mag\n"
    "--hard-iron-only); then the same with the mean heading error of each run taken off\n"
    "(what remains when the reference's heading alignment is not trusted).\n"
    "Writes the same as JSON (default eval-mag-cal.json).\n";

std::string stem(const std::string& path) {
  std::string n = path.substr(path.find_last_of('/') + 1);
  const auto dot = n.find_last_of('.');
  return dot == std::string::npos ? n : n.substr(0, dot);
}

bool file_exists(const std::string& p) {
  struct stat st {};
  return stat(p.c_str(), &st) == 0;
}

int calibrate(app::CalibrationMode mode, const char* cmd, int argc, char** argv) {
  std::string in, out, sensor;
  app::CalibrationSessionParams<double> p;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> const char* {
      if (i + 1 >= argc) return nullptr;
      return argv[++i];
    };
    auto number = [&](double& dst, double lo, double hi) {
      const char* v = value();
      if (!v || !parse_number(v, dst) || !(dst >= lo && dst <= hi)) {
        std::fprintf(stderr, "%s: %s '%s' is not a number in [%g, %g]\n", cmd, a.c_str(),
                     v ? v : "", lo, hi);
        return false;
      }
      return true;
    };
    if (a == "--help" || a == "-h") {
      std::fputs(kCalibrateHelp, stdout);
      return 0;
    } else if (a == "--out" || a == "--sensor") {
      const char* v = value();
      if (!v) {
        std::fprintf(stderr, "%s: %s needs a value\n", cmd, a.c_str());
        return 2;
      }
      (a == "--out" ? out : sensor) = v;
    } else if (a == "--hard-iron-only") {
      p.mag.soft_iron = false;
    } else if (a == "--coverage") {
      if (!number(p.mag.coverage_enough, 0.0, 1.0)) return 2;
    } else if (a == "--trim") {
      if (!number(p.mag.trim_k, 1.0, 100.0)) return 2;
    } else if (a == "--passes") {
      double n = 0;
      if (!number(n, 1, 100) || n != std::floor(n)) {
        if (n != std::floor(n)) std::fprintf(stderr, "%s: --passes takes a whole number\n", cmd);
        return 2;
      }
      p.mag.max_passes = static_cast<int>(n);
    } else if (!a.empty() && a[0] == '-') {
      std::fprintf(stderr, "%s: unknown option '%s'\n%s", cmd, a.c_str(), kCalibrateHelp);
      return 2;
    } else if (in.empty()) {
      in = a;
    } else {
      std::fprintf(stderr, "%s: more than one RECORDING\n", cmd);
      return 2;
    }
  }
  if (in.empty() || out.empty()) {
    std::fprintf(stderr, "%s: RECORDING and --out CAL.json are required\n%s", cmd, kCalibrateHelp);
    return 2;
  }
  ImuRecording rec;
  std::string err;
  if (!load_imu_recording(in, rec, err)) {
    std::fprintf(stderr, "%s: %s\n", cmd, err.c_str());
    return 1;
  }
  hosted::CalibrationFile base;
  if (file_exists(out) && !hosted::load_calibration(out, base, err)) {
    std::fprintf(stderr, "%s: %s (the existing --out file is kept as it is)\n", cmd, err.c_str());
    return 1;
  }
  hosted::CalibrationFile found;
  std::string line;
  const bool ok = calibrate_recording(rec, mode, p, found, line);
  std::printf("%s: %s: %s\n", cmd, in.c_str(), line.c_str());
  if (!ok) {
    std::fprintf(stderr, "%s: %s: no usable calibration, %s not written\n", cmd, in.c_str(),
                 out.c_str());
    return 1;
  }
  if (mode == app::CalibrationMode::kMag && found.mag.coverage < p.mag.coverage_enough) {
    std::fprintf(stderr,
                 "%s: %s: coverage %.0f %% is below the %.0f %% taken as enough (the fit is not "
                 "determined along the directions never reached): %s not written; turn the unit "
                 "through more orientations, or accept less with --coverage\n",
                 cmd, in.c_str(), 100 * found.mag.coverage, 100 * p.mag.coverage_enough,
                 out.c_str());
    return 1;
  }
  found.sensor = sensor.empty() ? "recording:" + stem(in) : sensor;
  found.date = hosted::utc_now_iso8601();
  found.source = std::string("host-sim ") + cmd + " " + in;
  if (!hosted::save_calibration(out, hosted::merge_calibration(base, found), err)) {
    std::fprintf(stderr, "%s: %s\n", cmd, err.c_str());
    return 1;
  }
  std::printf("%s: wrote %s\n", cmd, out.c_str());
  return 0;
}

// Heading RMSE [deg] of filter f on rec; `offset_removed` receives the same after the mean signed
// heading error (2 atan2(e_z, e_w) of e = q_est (x) q_ref^-1, over the samples broad_rmse uses)
// is taken off every estimate: what is left when the reference's heading alignment is not trusted.
double heading_rmse(const ImuRecording& rec, FilterKind f, double& offset_removed) {
  OrientOptions o;
  o.filter = f;
  std::vector<Eigen::Vector4d> q = run_orientation(rec, o).q_nav_body;
  const double plain = broad_rmse(q, rec).heading_deg;
  double sum = 0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < q.size() && i < rec.ref_q_nav_body.size(); ++i) {
    if (!rec.movement.empty() && !rec.movement[i]) continue;
    if (!rec.ref_q_nav_body[i].allFinite() || !q[i].allFinite()) continue;
    kernels::Quat<double> e =
        kernels::quat_mul<double>(q[i], kernels::quat_conj<double>(rec.ref_q_nav_body[i]));
    if (e(0) < 0) e = -e;
    sum += 2 * std::atan2(e(3), e(0));
    ++n;
  }
  const double mean = n ? sum / static_cast<double>(n) : 0.0;
  const kernels::Quat<double> undo(std::cos(-mean / 2), 0, 0, std::sin(-mean / 2));
  for (auto& qi : q) qi = kernels::quat_mul<double>(undo, qi);
  offset_removed = broad_rmse(q, rec).heading_deg;
  return plain;
}

}  // namespace

int cmd_calibrate_mag(int argc, char** argv) {
  return calibrate(app::CalibrationMode::kMag, "calibrate-mag", argc, argv);
}
int cmd_calibrate_gyro(int argc, char** argv) {
  return calibrate(app::CalibrationMode::kGyro, "calibrate-gyro", argc, argv);
}
int cmd_calibrate_acc(int argc, char** argv) {
  return calibrate(app::CalibrationMode::kAcc, "calibrate-acc", argc, argv);
}

int cmd_eval_mag_cal(int argc, char** argv) {
  std::string dir = "../shared/data/broad", json_out = "eval-mag-cal.json";
  bool dir_set = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::fputs(kEvalHelp, stdout);
      return 0;
    } else if (a == "--json" && i + 1 < argc) {
      json_out = argv[++i];
    } else if (!a.empty() && a[0] == '-') {
      std::fprintf(stderr, "eval-mag-cal: unknown or incomplete option '%s'\n%s", a.c_str(),
                   kEvalHelp);
      return 2;
    } else if (!dir_set) {
      dir = a;
      dir_set = true;
    } else {
      std::fprintf(stderr, "eval-mag-cal: more than one DIR\n");
      return 2;
    }
  }
  std::vector<std::string> files;
  std::string list_err;
  if (!list_files(dir, ".mat", files, list_err)) {
    std::fprintf(stderr, "eval-mag-cal: %s\n", list_err.c_str());
    return 1;
  }
  if (files.empty()) {
    std::fprintf(stderr, "eval-mag-cal: no .mat trials in %s\n", dir.c_str());
    return 1;
  }
  std::printf("%-44s %6s %12s %7s %7s %5s %5s %6s %6s | %-17s | %-17s\n", "trial", "n", "raw|m| uT",
              "F uT", "res uT", "cov", "trim", "|b| uT", "ratio", "rk4 hdg raw/cal/b",
              "best hdg raw/cal/b");
  Json rows = Json::array();
  const app::CalibrationSessionParams<double> params;
  app::CalibrationSessionParams<double> sphere;
  sphere.mag.soft_iron = false;
  double sum[12] = {};
  std::vector<std::string> heading_lines;
  int n_fit = 0, failures = 0;
  for (std::size_t k = 0; k < files.size(); ++k) {
    std::fprintf(stderr, "[%zu/%zu] %s\n", k + 1, files.size(), files[k].c_str());
    ImuRecording rec;
    std::string err;
    if (!load_imu_recording(dir + "/" + files[k], rec, err)) {
      std::printf("%-44s error: %s\n", stem(files[k]).c_str(), err.c_str());
      ++failures;
      continue;
    }
    // Spread of the raw field norm: what an uncalibrated magnetometer shows.
    double s = 0, s2 = 0;
    std::size_t n = 0;
    for (const auto& m : rec.mag_uT) {
      if (!m.allFinite()) continue;
      s += m.norm();
      s2 += m.squaredNorm();
      ++n;
    }
    const double mean = n ? s / static_cast<double>(n) : 0.0;
    const double sd = n ? std::sqrt(std::max(0.0, s2 / static_cast<double>(n) - mean * mean)) : 0.0;
    hosted::CalibrationFile cal;
    std::string line;
    const bool ok = calibrate_recording(rec, app::CalibrationMode::kMag, params, cal, line);
    Json row = Json::object();
    row.set("trial", Json::string(rec.name));
    row.set("samples", Json::number(static_cast<double>(n)));
    row.set("raw_norm_mean_uT", Json::number(mean));
    row.set("raw_norm_std_uT", Json::number(sd));
    if (!ok) {
      std::printf("%-44s %6zu %5.1f+-%5.2f  no fit: %s\n", rec.name.c_str(), n, mean, sd,
                  line.c_str());
      row.set("fit", Json::string(line));
      rows.push(std::move(row));
      continue;
    }
    const hosted::MagCalibrationEntry& e = cal.mag;
    const double b =
        std::sqrt(e.hard_iron_uT[0] * e.hard_iron_uT[0] + e.hard_iron_uT[1] * e.hard_iron_uT[1] +
                  e.hard_iron_uT[2] * e.hard_iron_uT[2]);
    const Eigen::Matrix3d w =
        Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(&e.soft_iron[0][0]);
    const Eigen::Vector3d ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(w).eigenvalues();
    const double ratio = ev.maxCoeff() / ev.minCoeff();
    // The hard iron alone (a sphere fit), for comparison.
    hosted::CalibrationFile hard;
    std::string hard_line;
    const bool hard_ok =
        calibrate_recording(rec, app::CalibrationMode::kMag, sphere, hard, hard_line);
    double hdg[12];
    for (double& h : hdg) h = NAN;
    if (rec.has_reference()) {
      ImuRecording calibrated = rec, hard_only = rec;
      apply_calibration(calibrated, cal);
      if (hard_ok) apply_calibration(hard_only, hard);
      const FilterKind kinds[2] = {FilterKind::kMadgwickRk4, FilterKind::kBest};
      for (int f = 0; f < 2; ++f) {
        hdg[3 * f] = heading_rmse(rec, kinds[f], hdg[6 + 3 * f]);
        hdg[3 * f + 1] = heading_rmse(calibrated, kinds[f], hdg[7 + 3 * f]);
        if (hard_ok) hdg[3 * f + 2] = heading_rmse(hard_only, kinds[f], hdg[8 + 3 * f]);
      }
      for (int j = 0; j < 12; ++j) sum[j] += hdg[j];
      char hl[200];
      std::snprintf(hl, sizeof hl, "%-44s | %5.2f %5.2f %5.2f | %5.2f %5.2f %5.2f",
                    rec.name.c_str(), hdg[6], hdg[7], hdg[8], hdg[9], hdg[10], hdg[11]);
      heading_lines.push_back(hl);
      ++n_fit;
    }
    const double trimmed =
        e.samples ? 100.0 * static_cast<double>(e.samples - e.used) / static_cast<double>(e.samples)
                  : 0.0;
    std::printf(
        "%-44s %6zu %5.1f+-%5.2f %7.2f %7.3f %4.0f%% %4.1f%% %6.2f %6.4f | %5.2f %5.2f %5.2f "
        "| %5.2f %5.2f %5.2f\n",
        rec.name.c_str(), n, mean, sd, e.field_uT, e.residual_uT, 100 * e.coverage, trimmed, b,
        ratio, hdg[0], hdg[1], hdg[2], hdg[3], hdg[4], hdg[5]);
    row.set("field_uT", Json::number(e.field_uT));
    row.set("residual_uT", Json::number(e.residual_uT));
    row.set("coverage", Json::number(e.coverage));
    row.set("trimmed_percent", Json::number(trimmed));
    row.set("hard_iron_norm_uT", Json::number(b));
    row.set("axis_ratio", Json::number(ratio));
    if (hard_ok) row.set("hard_iron_only_residual_uT", Json::number(hard.mag.residual_uT));
    const char* keys[6] = {"rk4_raw", "rk4_cal", "rk4_hard", "best_raw", "best_cal", "best_hard"};
    for (int j = 0; j < 6; ++j) {
      row.set(std::string("heading_") + keys[j] + "_deg", Json::number(hdg[j]));
      row.set(std::string("heading_offset_removed_") + keys[j] + "_deg", Json::number(hdg[6 + j]));
    }
    rows.push(std::move(row));
  }
  if (n_fit > 0) {
    std::printf("%-44s %66s | %5.2f %5.2f %5.2f | %5.2f %5.2f %5.2f\n", "mean heading RMSE [deg]",
                "", sum[0] / n_fit, sum[1] / n_fit, sum[2] / n_fit, sum[3] / n_fit, sum[4] / n_fit,
                sum[5] / n_fit);
    std::printf(
        "\nheading RMSE [deg] with each run's mean heading error taken off\n%-44s | %-17s "
        "| %-17s\n",
        "trial", "rk4 raw/cal/b", "best raw/cal/b");
    for (const std::string& l : heading_lines) std::printf("%s\n", l.c_str());
    std::printf("%-44s | %5.2f %5.2f %5.2f | %5.2f %5.2f %5.2f\n", "mean", sum[6] / n_fit,
                sum[7] / n_fit, sum[8] / n_fit, sum[9] / n_fit, sum[10] / n_fit, sum[11] / n_fit);
  }
  Json root = Json::object();
  root.set("dir", Json::string(dir));
  root.set("trials", std::move(rows));
  std::FILE* f = std::fopen(json_out.c_str(), "w");
  if (!f || std::fputs((root.dump(2) + "\n").c_str(), f) < 0 || std::fclose(f) != 0) {
    std::fprintf(stderr, "eval-mag-cal: cannot write %s\n", json_out.c_str());
    return 1;
  }
  std::printf("eval-mag-cal: %zu trials, %d fitted with a reference, %d unreadable; JSON %s\n",
              files.size(), n_fit, failures, json_out.c_str());
  return failures ? 1 : 0;
}

}  // namespace bracelet::hostsim
