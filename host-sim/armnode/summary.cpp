#include "armnode/summary.hpp"

#include <cmath>
#include <cstdio>
#include <map>

#include "io/json.hpp"
#include "io/svg_plot.hpp"
#include "io/text_file.hpp"

namespace bracelet::hostsim::armnode {

bool rmse_rows(const Recording& rec, const NodeRunOutput& out, int motion,
               const std::string& method, std::vector<RmseRow>& rows, std::string& error,
               const std::string& orient_filter, const std::string& best_settings) {
  sim::ArmRmse r;
  if (!sim::arm_rmse(rec, estimate_of(out), r, error)) return false;
  for (int u = 0; u < 2; ++u) {
    for (int c = 0; c < 3; ++c) {
      RmseRow row;
      row.motion = motion;
      row.unit = u == 0 ? "forearm" : "upper_arm";
      row.method = method;
      row.axis = static_cast<char>('x' + c);
      row.rmse_cm = u == 0 ? r.fa_cm[c] : r.ua_cm[c];
      row.orient_filter = orient_filter;
      row.best_settings = best_settings;
      rows.push_back(row);
    }
  }
  return true;
}

bool write_summary_json(const std::string& path, const std::vector<RmseRow>& rows,
                        std::string& error) {
  Json a = Json::array();
  for (const RmseRow& r : rows) {
    Json o = Json::object();
    o.set("motion", Json::number(r.motion));
    o.set("unit", Json::string(r.unit));
    o.set("method", Json::string(r.method));
    o.set("axis", Json::string(std::string(1, r.axis)));
    // 4 decimals (0.1 um): the summary is a golden file, compared exactly.
    o.set("rmse_cm", Json::number(std::round(r.rmse_cm * 1e4) / 1e4));
    if (!r.orient_filter.empty()) o.set("orient_filter", Json::string(r.orient_filter));
    if (!r.best_settings.empty()) o.set("best_settings", Json::string(r.best_settings));
    a.push(o);
  }
  return write_text_file(path, a.dump(1) + "\n", error);
}

void print_rmse_rows(const std::vector<RmseRow>& rows) {
  for (const char* unit : {"forearm", "upper_arm"}) {
    double v[3] = {NAN, NAN, NAN};
    for (const RmseRow& r : rows)
      if (r.unit == unit) v[r.axis - 'x'] = r.rmse_cm;
    std::printf("%-10s %8.2f %8.2f %8.2f   RMSE [cm] x y z\n", unit, v[0], v[1], v[2]);
  }
}

void print_paper_tables(const std::vector<RmseRow>& rows) {
  // (motion, unit, method) -> x, y, z; methods in first-seen order.
  std::map<std::string, std::array<double, 3>> cell;
  std::vector<std::string> methods;
  std::vector<int> motions;
  auto key = [](int m, const std::string& u, const std::string& me) {
    return std::to_string(m) + "|" + u + "|" + me;
  };
  for (const RmseRow& r : rows) {
    auto& c = cell.emplace(key(r.motion, r.unit, r.method), std::array<double, 3>{NAN, NAN, NAN})
                  .first->second;
    c[static_cast<std::size_t>(r.axis - 'x')] = r.rmse_cm;
    bool seen = false;
    for (const auto& m : methods) seen = seen || m == r.method;
    if (!seen) methods.push_back(r.method);
    seen = false;
    for (int m : motions) seen = seen || m == r.motion;
    if (!seen) motions.push_back(r.motion);
  }
  auto print_table = [&](const char* title, const char* unit, std::vector<std::string> want) {
    std::vector<std::string> cols;
    for (const auto& w : want)
      for (const auto& m : methods)
        if (m == w) cols.push_back(w);
    if (cols.empty()) return;
    std::printf("\n%s, %s unit: position RMSE [cm]\n%-8s", title, unit, "motion");
    for (const auto& c : cols) std::printf(" | %-20s", c.c_str());
    std::printf("\n%-8s", "");
    for (std::size_t i = 0; i < cols.size(); ++i) std::printf(" | %6s %6s %6s", "x", "y", "z");
    std::printf("\n");
    for (int m : motions) {
      std::printf("%-8d", m);
      for (const auto& c : cols) {
        const auto it = cell.find(key(m, unit, c));
        if (it == cell.end()) {
          std::printf(" | %20s", "-");
        } else {
          std::printf(" | %6.2f %6.2f %6.2f", it->second[0], it->second[1], it->second[2]);
        }
      }
      std::printf("\n");
    }
  };
  for (const char* unit : {"forearm", "upper_arm"}) {
    print_table("Table 1 (IMU only)", unit, {"imu_euler", "imu_rk4"});
    print_table("Table 3 (IMU, UWB, IMU/UWB; corrected and best beside)", unit,
                {"imu_rk4", "uwb", "imu_uwb", "imu_uwb_literal", "imu_uwb_corrected", "best"});
    // The paper's claim: IMU/UWB below IMU-only on every axis.
    for (const char* fused : {"imu_uwb", "imu_uwb_literal", "imu_uwb_corrected", "best"}) {
      bool have = false, holds = true;
      int below = 0, total = 0;
      for (int m : motions) {
        const auto f = cell.find(key(m, unit, fused));
        if (f == cell.end()) continue;
        for (const char* imu : {"imu_euler", "imu_rk4"}) {
          const auto i = cell.find(key(m, unit, imu));
          if (i == cell.end()) continue;
          have = true;
          for (int c = 0; c < 3; ++c) {
            ++total;
            if (f->second[static_cast<std::size_t>(c)] < i->second[static_cast<std::size_t>(c)]) {
              ++below;
            } else {
              holds = false;
            }
          }
        }
      }
      if (have)
        std::printf("claim \"%s below IMU-only on every axis\": %s (%d of %d comparisons)\n", fused,
                    holds ? "holds" : "does not hold", below, total);
    }
  }
}

bool write_reference_csv(const std::string& path, const Recording& rec, std::string& error) {
  std::string s = "t_s,ua_x,ua_y,ua_z,fa_x,fa_y,fa_z\n";
  char b[160];
  for (const RecRefRow& r : rec.reference) {
    std::snprintf(b, sizeof b, "%.6f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f\n", r.t_s, r.p_ua_m.x(),
                  r.p_ua_m.y(), r.p_ua_m.z(), r.p_fa_m.x(), r.p_fa_m.y(), r.p_fa_m.z());
    s += b;
  }
  return write_text_file(path, s, error);
}

bool write_position_plots(const std::string& dir, int motion, const Recording& rec,
                          const std::vector<PlotRun>& runs, std::string& error) {
  for (int u = 0; u < 2; ++u) {
    const char* unit = u == 0 ? "upper_arm" : "forearm";
    std::vector<PlotPanel> panels;
    for (int c = 0; c < 3; ++c) {
      PlotPanel p;
      p.title = std::string(unit) + " " + static_cast<char>('x' + c);
      p.x_label = "t [s]";
      p.y_label = "position [m]";
      PlotSeries ref;
      ref.label = "reference";
      ref.colour = "#000000";
      for (const RecRefRow& r : rec.reference) {
        ref.x.push_back(r.t_s);
        ref.y.push_back(u == 0 ? r.p_ua_m(c) : r.p_fa_m(c));
      }
      p.series.push_back(ref);
      for (const PlotRun& run : runs) {
        PlotSeries s;
        s.label = run.method;
        s.x = run.estimate.t_s;
        const auto& ps = u == 0 ? run.estimate.p_ua_m : run.estimate.p_fa_m;
        for (const auto& v : ps) s.y.push_back(v(c));
        p.series.push_back(std::move(s));
      }
      panels.push_back(std::move(p));
    }
    PlotOptions opt;
    opt.title = "motion " + std::to_string(motion) + ", " + unit +
                " unit: estimated against reference position";
    if (!write_svg_plot(dir + "/" + unit + ".svg", panels, opt, error)) return false;
  }
  return true;
}

}  // namespace bracelet::hostsim::armnode
