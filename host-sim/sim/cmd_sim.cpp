// host-sim simulate / eval-arm: the simulated paper experiment and the kernel-level arm evaluation.
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "commands.hpp"
#include "io/cli.hpp"
#include "sim/eval_arm.hpp"
#include "sim/recording.hpp"
#include "sim/simulator.hpp"

namespace bracelet::hostsim {

namespace {}  // namespace

int cmd_simulate(int argc, char** argv) {
  const char* usage =
      "usage: host-sim simulate --motion 1|2|3 --profile paper|paper-real|worn|worn-real|ideal "
      "[--seed N] --out "
      "DIR\n"
      "Simulates one trial of the paper's experiment (host-sim/sim/METHODS.md) and writes a\n"
      "sensor-level recording folder (anchors.csv, arm.json, imu_*.csv, uwb_*.csv, "
      "reference.csv).\n";
  int motion = 0;
  std::string profile = "paper", out;
  std::uint64_t seed = 1;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has = i + 1 < argc;
    if (a == "--help" || a == "-h") {
      std::fputs(usage, stdout);
      return 0;
    } else if (a == "--motion" && has) {
      const std::string m = argv[++i];
      motion = m == "1" ? 1 : m == "2" ? 2 : m == "3" ? 3 : -1;
      if (motion < 0) {
        std::fprintf(stderr, "simulate: --motion '%s': must be 1, 2 or 3\n", m.c_str());
        return 2;
      }
    } else if (a == "--profile" && has) {
      profile = argv[++i];
    } else if (a == "--seed" && has) {
      if (!parse_u64(argv[++i], seed)) {
        std::fprintf(stderr, "simulate: --seed '%s': not a non-negative integer\n", argv[i]);
        return 2;
      }
    } else if (a == "--out" && has) {
      out = argv[++i];
    } else {
      std::fprintf(stderr, "simulate: unknown or incomplete argument '%s'\n%s", a.c_str(), usage);
      return 2;
    }
  }
  if (motion == 0 || out.empty()) {
    std::fprintf(stderr, "simulate: --motion and --out are required\n%s", usage);
    return 2;
  }
  sim::SimProfile p;
  if (!sim::profile_by_name(profile, p)) {
    std::fprintf(stderr, "simulate: unknown profile '%s' (paper, paper-real, ideal)\n",
                 profile.c_str());
    return 2;
  }
  const Recording rec = sim::simulate(p, motion, seed);
  std::string error;
  if (!write_recording(out, rec, error)) {
    std::fprintf(stderr, "simulate: %s\n", error.c_str());
    return 1;
  }
  std::printf(
      "simulate: motion %d, profile %s, seed %llu: %zu IMU samples per unit, %zu + %zu ranges -> "
      "%s\n",
      motion, p.name.c_str(), static_cast<unsigned long long>(seed), rec.imu_ua.size(),
      rec.uwb_ua.size(), rec.uwb_fa.size(), out.c_str());
  return 0;
}

int cmd_eval_arm(int argc, char** argv) {
  const char* usage =
      "usage: host-sim eval-arm DIR --method "
      "imu_euler|imu_rk4|imu_uwb|imu_uwb_literal|imu_uwb_corrected|uwb\n"
      "       [--init-from-reference] [--uwb-solver ekf|lsq] [--still S] [--beta B] [--fixes "
      "LIST]\n"
      "       [--no-mount-calibration | --mount-truth]\n"
      "Runs one arm method at kernel level on a recording folder and prints the per-axis position\n"
      "RMSE (cm) of both units against reference.csv. --uwb-solver lsq: own minimal "
      "multilateration\n"
      "instead of the UWB EKF. The still start (arm hanging, segment frames = navigation frame)\n"
      "gives the gyro biases and the mountings: --still S its length (default: arm.json's\n"
      "still_s, else detected, at least 1 s). --no-mount-calibration: sensor frame = segment\n"
      "frame (the paper's assumption); --mount-truth: the simulator's own mountings (arm.json\n"
      "truth), the known-mounting comparison.\n";
  std::string dir;
  sim::EvalOptions opt;
  bool have_method = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has = i + 1 < argc;
    if (a == "--help" || a == "-h") {
      std::fputs(usage, stdout);
      return 0;
    } else if (a == "--method" && has) {
      if (!sim::parse_arm_method(argv[++i], opt.method)) {
        std::fprintf(stderr, "eval-arm: unknown method '%s'\n%s", argv[i], usage);
        return 2;
      }
      have_method = true;
    } else if (a == "--fixes" && has) {
      std::string err;
      if (!sim::parse_fixes(argv[++i], opt.fixes, err)) {
        std::fprintf(stderr, "eval-arm: --fixes: %s\n", err.c_str());
        return 2;
      }
      opt.fixes_override = true;
    } else if (a == "--init-from-reference") {
      opt.init_from_reference = true;
    } else if (a == "--no-mount-calibration") {
      opt.mount = sim::MountSource::kNone;
    } else if (a == "--mount-truth") {
      opt.mount = sim::MountSource::kTruth;
    } else if (a == "--uwb-solver" && has) {
      const std::string s = argv[++i];
      if (s == "ekf") {
        opt.uwb_solver = sim::UwbSolver::kPaperEkf;
      } else if (s == "lsq") {
        opt.uwb_solver = sim::UwbSolver::kLsq;
      } else {
        std::fprintf(stderr, "eval-arm: --uwb-solver '%s': ekf or lsq\n", s.c_str());
        return 2;
      }
    } else if ((a == "--still" || a == "--beta") && has) {
      double v = 0;
      if (!parse_number(argv[++i], v) || !(v >= 0)) {
        std::fprintf(stderr, "eval-arm: %s '%s': not a non-negative number\n", a.c_str(), argv[i]);
        return 2;
      }
      (a == "--still" ? opt.still_s : opt.beta_rad_s) = v;
    } else if (a.rfind("--", 0) != 0 && dir.empty()) {
      dir = a;
    } else {
      std::fprintf(stderr, "eval-arm: unknown or incomplete argument '%s'\n%s", a.c_str(), usage);
      return 2;
    }
  }
  if (dir.empty() || !have_method) {
    std::fprintf(stderr, "eval-arm: DIR and --method are required\n%s", usage);
    return 2;
  }
  Recording rec;
  std::string error;
  if (!read_recording(dir, rec, error)) {
    std::fprintf(stderr, "eval-arm: %s\n", error.c_str());
    return 1;
  }
  sim::ArmEstimate est;
  if (!sim::run_arm_method(rec, opt, est, error)) {
    std::fprintf(stderr, "eval-arm: %s: %s\n", dir.c_str(), error.c_str());
    return 1;
  }
  sim::ArmRmse r;
  if (!sim::arm_rmse(rec, est, r, error)) {
    std::fprintf(stderr, "eval-arm: %s: %s\n", dir.c_str(), error.c_str());
    return 1;
  }
  std::printf(
      "eval-arm %s: method %s%s, uwb %s, %zu samples, still start %.2f s (%s), mounting %s\n",
      dir.c_str(), sim::arm_method_name(opt.method),
      opt.init_from_reference ? " (init from reference)" : "",
      opt.uwb_solver == sim::UwbSolver::kLsq || !sim::uwb_ekf_available() ? "lsq (own fallback)"
                                                                          : "UwbPaperEkf",
      r.samples, est.start.window_s, est.start.window_source,
      opt.mount == sim::MountSource::kNone    ? "none (sensor = segment)"
      : opt.mount == sim::MountSource::kTruth ? "known (truth)"
      : opt.init_from_reference               ? "from the reference's first pose"
                                              : "from the still start");
  std::printf("  unit       RMSE x [cm]  y [cm]  z [cm]\n");
  std::printf("  forearm    %9.2f %7.2f %7.2f\n", r.fa_cm[0], r.fa_cm[1], r.fa_cm[2]);
  std::printf("  upper_arm  %9.2f %7.2f %7.2f\n", r.ua_cm[0], r.ua_cm[1], r.ua_cm[2]);
  return 0;
}

}  // namespace bracelet::hostsim
