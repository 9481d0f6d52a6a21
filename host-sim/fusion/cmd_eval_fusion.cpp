// host-sim eval-fusion: method `best` (arm_fusion.hpp) against imu_rk4 and uwb at kernel level, on
// recordings or on trials simulated in-process, with the perturbations of issue 8.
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
                        {"soft_tissue_deg", &p.options.soft_tissue_deg}};
  for (const Knob& k : knobs) {
    if (name == k.name) {
      *k.value = v;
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
      "usage: host-sim eval-fusion [DIR ...] [--simulate] [--profile paper|paper-real|ideal]\n"
      "       [--motions 1,2,3] [--seeds 11,12,13] [--nlos P] [--nlos-max M] [--mag-disturbance "
      "UT]\n"
      "       [--smooth] [--init-from-reference] [--set NAME=VALUE ...] [--sim-set NAME=VALUE "
      "...]\n"
      "       [--json OUT.json]\n"
      "Runs `best` (the tightly coupled arm filter, arm_fusion.hpp), imu_rk4 and uwb at kernel\n"
      "level and prints the per-axis RMSE (cm) of both units. DIR: recording folders; --simulate:\n"
      "trials simulated in-process (host-sim/sim) for every motion and seed. --nlos P: a fraction\n"
      "P of the ranges get an NLOS excess U(0.3, M) m (M = --nlos-max, default 3; simulated\n"
      "trials: the simulator's own NLOS model with these settings; folders: added on reading).\n"
      "--mag-disturbance UT: a field change of UT along east near the forearm, ramped over 60 s\n"
      "from t = 5 s (added to the forearm magnetometer through the reference orientation).\n"
      "--smooth: also the RTS smoother (`best_rts`). --set: a filter parameter, --sim-set: a\n"
      "setting of the simulated profile (both listed in host-sim/fusion/README.md).\n";
  std::vector<std::string> dirs;
  bool simulate = false, smooth = false, init_ref = false;
  std::string profile = "paper", json_out;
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
      std::fprintf(stderr, "eval-fusion: unknown profile '%s' (paper, paper-real, ideal)\n",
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
