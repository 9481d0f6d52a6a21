// host-sim eval-fusion: method `best` (arm_fusion.hpp) against imu_rk4 and uwb at kernel level, on
// recordings or on trials simulated in-process, with NLOS and magnetic perturbations.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "commands.hpp"
#include "fusion/run_fusion.hpp"
#include "io/cli.hpp"
#include "sim/eval_arm.hpp"
#include "sim/recording.hpp"
#include "sim/simulator.hpp"

namespace bracelet::hostsim {

namespace {

/// --sim-set NAME=VALUE: a setting of the simulated profile (units as in simulator.hpp).
bool set_sim(sim::SimProfile& p, const std::string& kv, std::string& error) {
  const auto eq = kv.find('=');
  double v = 0;
  if (eq == std::string::npos || !parse_number(kv.c_str() + eq + 1, v)) {
    error = "--sim-set '" + kv + "': expected NAME=NUMBER";
    return false;
  }
  const std::string name = kv.substr(0, eq);
  struct Knob {
    const char* name;
    double* value;
  };
  const Knob knobs[] = {{"gyro_scale", &p.gyro.scale_sigma},
                        {"gyro_cross", &p.gyro.cross_axis_sigma},
                        {"gyro_bias", &p.gyro.bias_sigma},
                        {"gyro_bias_instability", &p.gyro.bias_instability},
                        {"gyro_noise", &p.gyro.noise_density},
                        {"acc_bias", &p.accel.bias_sigma},
                        {"acc_scale", &p.accel.scale_sigma},
                        {"acc_cross", &p.accel.cross_axis_sigma},
                        {"acc_noise", &p.accel.noise_density},
                        {"hard_iron", &p.mag.hard_iron_sigma_uT},
                        {"soft_iron", &p.mag.soft_iron_sigma},
                        {"range_noise", &p.uwb.noise_sigma_m},
                        {"range_bias", &p.uwb.anchor_bias_sigma_m},
                        {"range_drop", &p.uwb.drop_probability},
                        {"mounting_deg", &p.options.mounting_error_sigma_deg},
                        {"shoulder_sway", &p.options.shoulder_sway_m},
                        {"shoulder_girdle", &p.options.shoulder_girdle_m_per_rad},
                        {"soft_tissue", &p.options.soft_tissue_m},
                        {"soft_tissue_deg", &p.options.soft_tissue_deg},
                        {"mount_tilt_deg", &p.options.mount_tilt_deg},
                        {"carrying_min_deg", &p.options.carrying_angle_min_deg},
                        {"carrying_max_deg", &p.options.carrying_angle_max_deg},
                        {"pronation_deg", &p.options.pronation_deg}};
  for (const Knob& k : knobs) {
    if (name == k.name) {
      *k.value = v;
      return true;
    }
  }
  const struct {
    const char* name;
    bool* value;
  } switches[] = {{"mount_turn", &p.options.mount_turn_random},
                  {"facing_random", &p.options.facing_random},
                  {"write_axes", &p.options.write_axes}};
  for (const auto& k : switches) {
    if (name == k.name) {
      if (v != 0 && v != 1) {
        error = "--sim-set " + kv + ": a switch takes 0 or 1";
        return false;
      }
      *k.value = v != 0;
      return true;
    }
  }
  error = "--sim-set: unknown setting '" + name + "'";
  return false;
}

struct Row {
  std::string method;
  sim::ArmRmse r;
};

void print_rows(const std::vector<Row>& rows) {
  std::printf("  %-10s %-10s %7s %7s %7s %7s\n", "method", "unit", "x [cm]", "y [cm]", "z [cm]",
              "mean");
  for (const char* unit : {"forearm", "upper_arm"}) {
    for (const Row& row : rows) {
      const double* v = std::strcmp(unit, "forearm") == 0 ? row.r.fa_cm : row.r.ua_cm;
      std::printf("  %-10s %-10s %7.2f %7.2f %7.2f %7.2f\n", row.method.c_str(), unit, v[0], v[1],
                  v[2], (v[0] + v[1] + v[2]) / 3.0);
    }
  }
}

/// "  METHOD attitude ...": the attitude error, and for best against its own standard deviations.
void print_attitude(const char* method, const fusion::AttitudeConsistency& a) {
  if (a.samples == 0) return;
  std::printf("  %s attitude, nav x y z [deg]:", method);
  for (int u = 0; u < 2; ++u) {
    std::printf("%s %s error %.2f %.2f %.2f", u == 0 ? "" : ";", u == 0 ? "upper_arm" : "forearm",
                a.rmse_deg[u][0], a.rmse_deg[u][1], a.rmse_deg[u][2]);
    if (a.has_covariance)
      std::printf(" sigma %.2f %.2f %.2f NEES %.1f", a.sigma_deg[u][0], a.sigma_deg[u][1],
                  a.sigma_deg[u][2], a.nees[u]);
  }
  std::printf("\n");
}

/// Adds a trial's attitude figures to a running sum (divided by the count at the end).
void add_attitude(fusion::AttitudeConsistency& sum, const fusion::AttitudeConsistency& a) {
  sum.samples += a.samples;
  sum.has_covariance = a.has_covariance;
  for (int u = 0; u < 2; ++u) {
    sum.nees[u] += a.nees[u];
    for (int k = 0; k < 3; ++k) {
      sum.rmse_deg[u][k] += a.rmse_deg[u][k];
      sum.sigma_deg[u][k] += a.sigma_deg[u][k];
    }
  }
}

void scale_attitude(fusion::AttitudeConsistency& a, double f) {
  for (int u = 0; u < 2; ++u) {
    a.nees[u] *= f;
    for (int k = 0; k < 3; ++k) {
      a.rmse_deg[u][k] *= f;
      a.sigma_deg[u][k] *= f;
    }
  }
}

/// The angle between an estimated axis and the true one [deg] (sign-free: an axis).
double axis_error_deg(const Eigen::Vector3d& est, const Eigen::Vector3d& truth) {
  const double c = std::abs(est.normalized().dot(truth.normalized()));
  return std::acos(std::min(1.0, c)) * 180.0 / M_PI;
}

/// The simulator's axis truth of a recording (arm.json truth.elbow_axis_ua / pronation_axis_fa).
bool truth_axes(const Recording& rec, Eigen::Vector3d& j1, Eigen::Vector3d& j2) {
  const Json* t = rec.arm_extra.is_object() ? rec.arm_extra.find("truth") : nullptr;
  if (t == nullptr || !t->is_object()) return false;
  for (int k = 0; k < 2; ++k) {
    const Json* v = t->find(k == 0 ? "elbow_axis_ua" : "pronation_axis_fa");
    if (v == nullptr || !v->is_array() || v->items().size() != 3) return false;
    for (int i = 0; i < 3; ++i)
      (k == 0 ? j1 : j2)(i) = v->items()[static_cast<std::size_t>(i)].as_number();
  }
  return true;
}

/// best below imu_rk4 and uwb on every axis of both units.
bool best_beats(const std::vector<Row>& rows) {
  const Row* best = nullptr;
  for (const Row& r : rows)
    if (r.method == "best") best = &r;
  if (best == nullptr) return false;
  for (const Row& r : rows) {
    if (r.method != "imu_rk4" && r.method != "uwb") continue;
    for (int c = 0; c < 3; ++c)
      if (!(best->r.fa_cm[c] < r.r.fa_cm[c]) || !(best->r.ua_cm[c] < r.r.ua_cm[c])) return false;
  }
  return true;
}

}  // namespace

int cmd_eval_fusion(int argc, char** argv) {
  const char* usage =
      "usage: host-sim eval-fusion [DIR ...] [--simulate] [--profile "
      "paper|paper-real|worn|worn-real|ideal]\n"
      "       [--motions 1,2,3] [--seeds 11,12,13] [--nlos P] [--nlos-max M] [--mag-disturbance "
      "UT]\n"
      "       [--smooth] [--init-from-reference] [--set NAME=VALUE ...] [--sim-set NAME=VALUE "
      "...]\n"
      "       [--json OUT.json] [--estimate-out PREFIX] [--no-mount-calibration | "
      "--mount-truth]\n"
      "Runs `best` (the tightly coupled arm filter, arm_fusion.hpp), imu_rk4 and uwb at kernel\n"
      "level and prints the per-axis RMSE (cm) of both units. DIR: recording folders; --simulate:\n"
      "trials simulated in-process (host-sim/sim) for every motion and seed. --nlos P: a fraction\n"
      "P of the ranges get an NLOS excess U(0.3, M) m (M = --nlos-max, default 3; simulated\n"
      "trials: the simulator's own NLOS model with these settings; folders: added on reading).\n"
      "--mag-disturbance UT: a field change of UT along east near the forearm, ramped over 60 s\n"
      "from t = 5 s (added to the forearm magnetometer through the reference orientation).\n"
      "--smooth: also the RTS smoother (`best_rts`). --set: a filter parameter, --sim-set: a\n"
      "setting of the simulated profile (both listed in host-sim/fusion/README.md).\n"
      "The still start gives every method its gyro biases and mountings (segment = navigation\n"
      "frame in the hanging pose); --no-mount-calibration: sensor = segment frame (the paper's\n"
      "assumption); --mount-truth: the simulator's own mountings (arm.json truth).\n"
      "--estimate-out PREFIX: best's estimate of trial k to PREFIXk.csv (reference.csv's\n"
      "columns: unit positions and orientations).\n";
  std::vector<std::string> dirs;
  bool simulate = false, smooth = false, init_ref = false;
  std::string profile = "paper", json_out, estimate_out;
  std::vector<long> motions{1, 2, 3}, seeds{11, 12, 13};
  double nlos = -1, nlos_max = 3.0, mag_uT = 0;
  fusion::FusionRunOptions fopt;
  std::vector<std::string> sim_sets;
  std::string error;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has = i + 1 < argc;
    if (a == "--help" || a == "-h") {
      std::fputs(usage, stdout);
      return 0;
    } else if (a == "--simulate") {
      simulate = true;
    } else if (a == "--smooth") {
      smooth = true;
    } else if (a == "--init-from-reference") {
      init_ref = true;
    } else if (a == "--no-mount-calibration") {
      fopt.mount = sim::MountSource::kNone;
    } else if (a == "--mount-truth") {
      fopt.mount = sim::MountSource::kTruth;
    } else if (a == "--profile" && has) {
      profile = argv[++i];
    } else if ((a == "--motions" || a == "--seeds") && has) {
      if (!parse_u64_list(argv[++i], a == "--motions" ? motions : seeds)) {
        std::fprintf(stderr, "eval-fusion: %s '%s': a comma-separated list of integers\n",
                     a.c_str(), argv[i]);
        return 2;
      }
    } else if ((a == "--nlos" || a == "--nlos-max" || a == "--mag-disturbance") && has) {
      double v = 0;
      if (!parse_number(argv[++i], v) || v < 0) {
        std::fprintf(stderr, "eval-fusion: %s '%s': not a non-negative number\n", a.c_str(),
                     argv[i]);
        return 2;
      }
      (a == "--nlos" ? nlos : a == "--nlos-max" ? nlos_max : mag_uT) = v;
    } else if (a == "--set" && has) {
      if (!fusion::apply_best_setting(argv[++i], "--set", fopt.params, error)) {
        std::fprintf(stderr, "eval-fusion: %s\n", error.c_str());
        return 2;
      }
    } else if (a == "--sim-set" && has) {
      sim_sets.push_back(argv[++i]);
    } else if (a == "--json" && has) {
      json_out = argv[++i];
    } else if (a == "--estimate-out" && has) {
      estimate_out = argv[++i];
    } else if (a.rfind("--", 0) != 0) {
      dirs.push_back(a);
    } else {
      std::fprintf(stderr, "eval-fusion: unknown or incomplete argument '%s'\n%s", a.c_str(),
                   usage);
      return 2;
    }
  }
  if (dirs.empty() && !simulate) {
    std::fprintf(stderr, "eval-fusion: give recording folders or --simulate\n%s", usage);
    return 2;
  }
  for (long m : motions) {
    if (m < 1 || m > 3) {
      std::fprintf(stderr, "eval-fusion: --motions: %ld is not 1, 2 or 3\n", m);
      return 2;
    }
  }
  fopt.smooth = smooth;
  fopt.init_from_reference = init_ref;

  struct Trial {
    std::string name;
    Recording rec;
  };
  std::vector<Trial> trials;
  for (const std::string& d : dirs) {
    Trial t;
    t.name = d;
    if (!read_recording(d, t.rec, error)) {
      std::fprintf(stderr, "eval-fusion: %s\n", error.c_str());
      return 1;
    }
    if (nlos > 0) fusion::add_nlos_outliers(t.rec, nlos, 0.3, nlos_max, 1);
    trials.push_back(std::move(t));
  }
  if (simulate) {
    sim::SimProfile p;
    if (!sim::profile_by_name(profile, p)) {
      std::fprintf(
          stderr, "eval-fusion: unknown profile '%s' (paper, paper-real, ideal, worn, worn-real)\n",
          profile.c_str());
      return 2;
    }
    for (const std::string& kv : sim_sets) {
      if (!set_sim(p, kv, error)) {
        std::fprintf(stderr, "eval-fusion: %s\n", error.c_str());
        return 2;
      }
    }
    if (nlos >= 0) {
      p.uwb.nlos_probability = nlos;
      p.uwb.nlos_min_m = 0.3;
      p.uwb.nlos_max_m = nlos_max;
    }
    for (long m : motions) {
      for (long s : seeds) {
        Trial t;
        t.name =
            "motion " + std::to_string(m) + " profile " + profile + " seed " + std::to_string(s);
        t.rec = sim::simulate(p, static_cast<int>(m), static_cast<std::uint64_t>(s));
        trials.push_back(std::move(t));
      }
    }
  }

  std::FILE* js = nullptr;
  if (!json_out.empty()) {
    js = std::fopen(json_out.c_str(), "w");
    if (js == nullptr) {
      std::fprintf(stderr, "eval-fusion: cannot write %s\n", json_out.c_str());
      return 1;
    }
    std::fprintf(js, "[\n");
  }
  bool first_json = true;
  int wins = 0;
  std::vector<Row> sums;
  // The elbow's axis errors after 10, 30 and 60 s of motion [deg], summed over the trials with a
  // truth: flexion, pronation; and the share of suspended windows.
  double axes_sum[3][2] = {}, suspended_sum = 0;
  int axes_n = 0;
  fusion::AttitudeConsistency att_sum, rk4_att_sum;
  std::size_t att_trials = 0;
  for (Trial& t : trials) {
    if (mag_uT > 0 && !fusion::add_forearm_mag_ramp(t.rec, mag_uT, 5.0, 60.0, error)) {
      std::fprintf(stderr, "eval-fusion: %s: %s\n", t.name.c_str(), error.c_str());
      return 1;
    }
    std::vector<Row> rows;
    fusion::AttitudeConsistency rk4_att;
    for (sim::ArmMethod m : {sim::ArmMethod::kImuRk4, sim::ArmMethod::kUwb}) {
      sim::EvalOptions eo;
      eo.method = m;
      eo.init_from_reference = init_ref;
      eo.still_s = fopt.still_s;
      eo.mount = fopt.mount;
      sim::ArmEstimate est;
      Row row{sim::arm_method_name(m), {}};
      if (!sim::run_arm_method(t.rec, eo, est, error) || !sim::arm_rmse(t.rec, est, row.r, error)) {
        std::fprintf(stderr, "eval-fusion: %s: %s\n", t.name.c_str(), error.c_str());
        return 1;
      }
      if (m == sim::ArmMethod::kImuRk4) rk4_att = fusion::attitude_error(t.rec, est);
      rows.push_back(row);
    }
    fusion::FusionRunResult fr;
    if (!fusion::run_fusion(t.rec, fopt, fr, error)) {
      std::fprintf(stderr, "eval-fusion: %s: %s\n", t.name.c_str(), error.c_str());
      return 1;
    }
    if (!estimate_out.empty()) {
      const std::string path = estimate_out + std::to_string(&t - trials.data() + 1) + ".csv";
      std::FILE* f = std::fopen(path.c_str(), "w");
      if (f == nullptr) {
        std::fprintf(stderr, "eval-fusion: cannot write %s\n", path.c_str());
        return 1;
      }
      std::fprintf(
          f, "t_s,ua_x,ua_y,ua_z,ua_qw,ua_qx,ua_qy,ua_qz,fa_x,fa_y,fa_z,fa_qw,fa_qx,fa_qy,fa_qz\n");
      const sim::ArmEstimate& e = fr.filtered;
      for (std::size_t i = 0; i < e.t_s.size(); ++i) {
        std::fprintf(f, "%.4f", e.t_s[i]);
        for (const Eigen::VectorXd& v :
             {Eigen::VectorXd(e.p_ua_m[i]), Eigen::VectorXd(e.q_nav_ua[i]),
              Eigen::VectorXd(e.p_fa_m[i]), Eigen::VectorXd(e.q_nav_fa[i])})
          for (Eigen::Index k = 0; k < v.size(); ++k) std::fprintf(f, ",%.9g", v(k));
        std::fprintf(f, "\n");
      }
      std::fclose(f);
    }
    Row best{"best", {}};
    if (!sim::arm_rmse(t.rec, fr.filtered, best.r, error)) {
      std::fprintf(stderr, "eval-fusion: %s: %s\n", t.name.c_str(), error.c_str());
      return 1;
    }
    rows.push_back(best);
    if (smooth) {
      Row rts{"best_rts", {}};
      if (!sim::arm_rmse(t.rec, fr.smoothed, rts.r, error)) {
        std::fprintf(stderr, "eval-fusion: %s: %s\n", t.name.c_str(), error.c_str());
        return 1;
      }
      rows.push_back(rts);
    }
    const bool beat = best_beats(rows);
    wins += beat ? 1 : 0;
    const auto& c = fr.counters;
    std::printf("%s%s%s: best below imu_rk4 and uwb on every axis: %s\n", t.name.c_str(),
                nlos > 0 ? " +nlos" : "", mag_uT > 0 ? " +mag" : "", beat ? "yes" : "NO");
    std::printf(
        "  ranges applied %u rejected %u invalid %u; mag applied %u disturbed %u gated %u; acc "
        "applied %u rejected %u; faults %u\n",
        c.ranges_applied, c.ranges_rejected, c.ranges_invalid, c.mag_applied, c.mag_disturbed,
        c.mag_gated, c.acc_applied, c.acc_rejected, c.numerical_faults);
    std::printf("  elbow windows applied %u suspended %u gated %u\n", c.elbow_applied,
                c.elbow_suspended, c.elbow_gated);
    Eigen::Vector3d tj1, tj2;
    if (truth_axes(t.rec, tj1, tj2) && !fr.axes.empty()) {
      std::printf("  elbow axes error [deg] (flexion / pronation) after");
      int k = 0;
      for (double after : {10.0, 30.0, 60.0}) {
        const double t_at = t.rec.imu_ua.front().t_s + fr.start.window_s + after;
        const auto* best_s = &fr.axes.front();
        for (const auto& a : fr.axes)
          if (std::abs(a.t_s - t_at) < std::abs(best_s->t_s - t_at)) best_s = &a;
        const double e1 = axis_error_deg(best_s->j1, tj1), e2 = axis_error_deg(best_s->j2, tj2);
        std::printf(" %g s: %.1f / %.1f (sigma %.1f / %.1f)", after, e1, e2,
                    best_s->j1_sigma_rad * 180.0 / M_PI, best_s->j2_sigma_rad * 180.0 / M_PI);
        axes_sum[k][0] += e1;
        axes_sum[k][1] += e2;
        ++k;
      }
      ++axes_n;
      const double windows = c.elbow_applied + c.elbow_suspended + c.elbow_gated;
      suspended_sum += windows > 0 ? c.elbow_suspended / windows : 0.0;
      std::printf("\n");
    }
    print_attitude("imu_rk4", rk4_att);
    print_attitude("best", fr.attitude);
    if (fr.attitude.samples > 0 && rk4_att.samples > 0) {
      ++att_trials;
      add_attitude(att_sum, fr.attitude);
      add_attitude(rk4_att_sum, rk4_att);
    }
    print_rows(rows);
    if (sums.empty()) {
      sums = rows;
    } else {
      for (std::size_t i = 0; i < rows.size(); ++i)
        for (int k = 0; k < 3; ++k) {
          sums[i].r.fa_cm[k] += rows[i].r.fa_cm[k];
          sums[i].r.ua_cm[k] += rows[i].r.ua_cm[k];
        }
    }
    if (js != nullptr) {
      for (const Row& row : rows) {
        for (int u = 0; u < 2; ++u) {
          for (int k = 0; k < 3; ++k) {
            std::fprintf(js,
                         "%s  {\"trial\": \"%s\", \"unit\": \"%s\", \"method\": \"%s\", \"axis\": "
                         "\"%c\", \"rmse_cm\": %.4f}",
                         first_json ? "" : ",\n", t.name.c_str(), u == 0 ? "forearm" : "upper_arm",
                         row.method.c_str(), "xyz"[k], u == 0 ? row.r.fa_cm[k] : row.r.ua_cm[k]);
            first_json = false;
          }
        }
      }
    }
  }
  if (js != nullptr) {
    std::fprintf(js, "\n]\n");
    std::fclose(js);
  }
  if (trials.size() > 1) {
    for (Row& r : sums)
      for (int k = 0; k < 3; ++k) {
        r.r.fa_cm[k] /= static_cast<double>(trials.size());
        r.r.ua_cm[k] /= static_cast<double>(trials.size());
      }
    std::printf("mean over %zu trials (best below both on every axis in %d of them):\n",
                trials.size(), wins);
    print_rows(sums);
    if (axes_n > 0) {
      std::printf(
          "  elbow axes error [deg] (flexion / pronation), mean of %d trials: after 10 s %.1f / "
          "%.1f, 30 s %.1f / %.1f, 60 s %.1f / %.1f; windows suspended %.0f %%\n",
          axes_n, axes_sum[0][0] / axes_n, axes_sum[0][1] / axes_n, axes_sum[1][0] / axes_n,
          axes_sum[1][1] / axes_n, axes_sum[2][0] / axes_n, axes_sum[2][1] / axes_n,
          100.0 * suspended_sum / axes_n);
    }
    if (att_trials == trials.size()) {
      scale_attitude(att_sum, 1.0 / static_cast<double>(att_trials));
      scale_attitude(rk4_att_sum, 1.0 / static_cast<double>(att_trials));
      print_attitude("imu_rk4", rk4_att_sum);
      print_attitude("best", att_sum);
    }
  }
  return 0;
}

}  // namespace bracelet::hostsim
