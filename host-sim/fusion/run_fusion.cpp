#include "fusion/run_fusion.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <random>
#include <vector>

#include <Eigen/Cholesky>

#include "bracelet/app/best_settings.hpp"
#include "bracelet/kernels/arm_fusion_smoother.hpp"
#include "bracelet/kernels/quaternion.hpp"
#include "io/cli.hpp"

namespace bracelet::hostsim::fusion {

namespace k = kernels;
using V3 = Eigen::Vector3d;

namespace {

struct RangeEvent {
  double t_s;
  k::Segment tag;
  int anchor_index;
  double range_m;
};

}  // namespace

bool apply_best_setting(const std::string& name_value, const char* option,
                        kernels::ArmFusionParams<double>& params, std::string& error) {
  const auto eq = name_value.find('=');
  const std::string name = name_value.substr(0, eq == std::string::npos ? 0 : eq);
  double v = 0;
  if (eq == std::string::npos || name.empty() || !parse_number(name_value.c_str() + eq + 1, v)) {
    error = std::string(option) + " '" + name_value + "': expected NAME=NUMBER";
    return false;
  }
  switch (app::set_best_param(params, name.c_str(), v)) {
    case app::BestSetStatus::kOk:
      return true;
    case app::BestSetStatus::kUnknownName:
      error = std::string(option) + ": unknown parameter '" + name +
              "' (known: " + app::kBestSettingNames + ")";
      return false;
    case app::BestSetStatus::kBadValue:
      break;
  }
  char why[80];
  app::best_param_limits_text(name.c_str(), why, sizeof why);
  error = std::string(option) + " " + name_value + ": " + why;
  return false;
}

void AttitudeConsistencyAcc::add(int unit, const kernels::Quat<double>& q_true,
                                 const kernels::Quat<double>& q_est, const Eigen::Matrix3d* P_att) {
  const V3 e = k::quat_log(k::quat_mul(q_true, k::quat_conj(q_est)));  // the filter's (-)
  for (int a = 0; a < 3; ++a) e2_[unit][a] += e(a) * e(a);
  ++n_[unit];
  if (P_att == nullptr) return;
  ++n_cov_;
  for (int a = 0; a < 3; ++a) var_[unit][a] += (*P_att)(a, a);
  const Eigen::LLT<Eigen::Matrix3d> llt(*P_att);
  if (llt.info() == Eigen::Success) {
    nees_[unit] += e.dot(llt.solve(e));
    ++n_nees_[unit];
  } else {
    ++singular_;
  }
}

AttitudeConsistency AttitudeConsistencyAcc::result() const {
  constexpr double kDeg = 180.0 / M_PI;
  AttitudeConsistency r;
  r.samples = std::min(n_[0], n_[1]);
  r.has_covariance = n_cov_ > 0;
  for (int u = 0; u < 2; ++u) {
    if (n_[u] == 0) continue;
    for (int a = 0; a < 3; ++a) {
      r.rmse_deg[u][a] = kDeg * std::sqrt(e2_[u][a] / static_cast<double>(n_[u]));
      if (r.has_covariance)
        r.sigma_deg[u][a] = kDeg * std::sqrt(var_[u][a] / static_cast<double>(n_[u]));
    }
    r.nees[u] = n_nees_[u] > 0 ? nees_[u] / static_cast<double>(n_nees_[u]) : 0.0;
  }
  return r;
}

AttitudeConsistency attitude_error(const Recording& rec, const sim::ArmEstimate& est) {
  const std::size_t n = est.q_nav_ua.size();
  if (n == 0 || est.q_nav_fa.size() != n || rec.reference.size() != n) return {};
  AttitudeConsistencyAcc acc;
  for (std::size_t i = 0; i < n; ++i) {
    acc.add(0, rec.reference[i].q_nav_ua, est.q_nav_ua[i], nullptr);
    acc.add(1, rec.reference[i].q_nav_fa, est.q_nav_fa[i], nullptr);
  }
  return acc.result();
}

bool run_fusion(const Recording& rec, const FusionRunOptions& opt, FusionRunResult& out,
                std::string& error) {
  out = FusionRunResult{};
  if (!check_imu_streams_paired(rec, error)) return false;
  if (rec.anchors.size() != static_cast<std::size_t>(k::ArmFusionIdx::kAnchors)) {
    error = "anchors.csv: best needs exactly 4 anchors, the recording has " +
            std::to_string(rec.anchors.size());
    return false;
  }
  if (opt.init_from_reference && rec.reference.empty()) {
    error = "--init-from-reference: the recording has no reference.csv";
    return false;
  }
  const double dt = rec.imu_ua.size() > 1 ? rec.imu_ua[1].t_s - rec.imu_ua[0].t_s : 0.01;
  if (!(dt > 0)) {
    error = "imu_upper_arm.csv:3: t_s does not increase";
    return false;
  }

  // Ranges of both tags as one time-ordered event list, anchor ids mapped to indices.
  std::vector<RangeEvent> events;
  for (int tag = 0; tag < 2; ++tag) {
    const auto& rows = tag == 0 ? rec.uwb_ua : rec.uwb_fa;
    const char* file = tag == 0 ? "uwb_upper_arm.csv" : "uwb_forearm.csv";
    for (std::size_t i = 0; i < rows.size(); ++i) {
      int idx = -1;
      for (std::size_t a = 0; a < rec.anchors.size(); ++a)
        if (rec.anchors[a].id == rows[i].anchor) idx = static_cast<int>(a);
      if (idx < 0) {
        error = std::string(file) + ":" + std::to_string(i + 2) + ": anchor " +
                std::to_string(rows[i].anchor) + " is not in anchors.csv";
        return false;
      }
      events.push_back(RangeEvent{rows[i].t_s,
                                  tag == 0 ? k::Segment::kUpperArm : k::Segment::kForearm, idx,
                                  rows[i].range_m});
    }
  }
  std::stable_sort(events.begin(), events.end(),
                   [](const RangeEvent& a, const RangeEvent& b) { return a.t_s < b.t_s; });

  // The still start and the initial pose: as eval-arm does for every other method.
  sim::StartOptions so;
  so.mount = opt.mount;
  so.init_from_reference = opt.init_from_reference;
  so.still_s = opt.still_s;
  if (!sim::calibrate_start(rec, so, out.start, error)) return false;
  const sim::StartCalibration& cal = out.start;
  k::ArmFusionStart<double> start;
  if (opt.init_from_reference) {
    start.q_nav_ua = rec.reference.front().q_nav_ua;
    start.q_nav_fa = rec.reference.front().q_nav_fa;
    start.pose_given = true;
  } else {
    k::quat_from_acc_mag<double>(cal.ua.acc_m_s2, cal.ua.mag_uT, start.q_nav_ua);
    k::quat_from_acc_mag<double>(cal.fa.acc_m_s2, cal.fa.mag_uT, start.q_nav_fa);
  }
  start.b_ua_rad_s = cal.ua.gyr_rad_s;
  start.b_fa_rad_s = cal.fa.gyr_rad_s;
  start.mag_ref_uT = cal.ua.mag_uT;
  start.mount_ua = cal.mount_ua;
  start.mount_fa = cal.mount_fa;
  start.from_accelerometer = cal.mount_from_accelerometer;
  start.acc_rest_ua_m_s2 = cal.ua.acc_m_s2;
  start.acc_rest_fa_m_s2 = cal.fa.acc_m_s2;
  start.mag_rest_ua_uT = cal.ua.mag_uT;
  start.mag_rest_fa_uT = cal.fa.mag_uT;
  start.mag_rest_valid = cal.ua.mag_samples > 0 && cal.fa.mag_samples > 0;
  V3 given_j1, given_j2;
  if (opt.use_given_axes && sim::given_axes(rec, given_j1, given_j2)) {
    start.elbow_axis_ua = &given_j1;
    start.pronation_axis_fa = &given_j2;
  }

  k::ArmFusionParams<double> prm = opt.params;
  prm.sample_period_s = dt;
  k::ArmFusion<double> f(rec.arm, prm);
  k::UwbAnchor<double> anchors[k::ArmFusionIdx::kAnchors];
  for (int a = 0; a < k::ArmFusionIdx::kAnchors; ++a)
    anchors[a].p_nav_m = rec.anchors[static_cast<std::size_t>(a)].p_nav_m;
  f.set_anchors(anchors, k::ArmFusionIdx::kAnchors);
  f.reset(start);
  f.state().gyr_prev_ua_rad_s = rec.imu_ua.front().gyr_rad_s;
  f.state().gyr_prev_fa_rad_s = rec.imu_fa.front().gyr_rad_s;
  f.state().has_prev_gyr = true;

  const std::size_t n = rec.imu_ua.size();
  std::vector<k::ArmFusionRecord<double>> records;
  if (opt.smooth) records.resize(n);
  out.filtered.t_s.reserve(n);
  out.filtered.p_ua_m.reserve(n);
  out.filtered.p_fa_m.reserve(n);
  // The attitude check needs one reference row per IMU sample (a simulated recording has it).
  const bool check_attitude = rec.reference.size() == n;
  AttitudeConsistencyAcc att;
  std::size_t j = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double t = rec.imu_ua[i].t_s;
    k::ArmFusionTransition<double> F;
    if (i > 0) f.propagate(rec.imu_ua[i].gyr_rad_s, rec.imu_fa[i].gyr_rad_s, &F);
    if (opt.smooth) {
      records[i].x_prior = f.state().x;
      records[i].P_prior = f.state().P;
      records[i].F = F;
    }
    f.update_accelerometer(k::Segment::kUpperArm, rec.imu_ua[i].acc_m_s2);
    f.update_accelerometer(k::Segment::kForearm, rec.imu_fa[i].acc_m_s2);
    f.update_magnetometer(k::Segment::kUpperArm, rec.imu_ua[i].mag_uT);
    f.update_magnetometer(k::Segment::kForearm, rec.imu_fa[i].mag_uT);
    f.update_elbow();
    while (j < events.size() && events[j].t_s <= t + 1e-9) {
      const RangeEvent& e = events[j++];
      f.update_range(e.tag, e.anchor_index, e.range_m, std::max(0.0, t - e.t_s));
    }
    if (opt.smooth) {
      records[i].x_post = f.state().x;
      records[i].P_post = f.state().P;
    }
    const auto pose = f.pose();
    if (check_attitude) {
      const k::ArmFusionNominal<double>& x = f.state().x;
      const auto& P = f.state().P;
      const Eigen::Matrix3d P_ua = P.block<3, 3>(k::ArmFusionIdx::kAttUa, k::ArmFusionIdx::kAttUa);
      const Eigen::Matrix3d P_fa = P.block<3, 3>(k::ArmFusionIdx::kAttFa, k::ArmFusionIdx::kAttFa);
      att.add(0, rec.reference[i].q_nav_ua, x.q_nav_ua, &P_ua);
      att.add(1, rec.reference[i].q_nav_fa, x.q_nav_fa, &P_fa);
    }
    out.filtered.t_s.push_back(t);
    out.filtered.p_ua_m.push_back(pose.unit_ua_m);
    out.filtered.p_fa_m.push_back(pose.unit_fa_m);
    out.filtered.q_nav_ua.push_back(f.state().x.q_nav_ua);
    out.filtered.q_nav_fa.push_back(f.state().x.q_nav_fa);
    if (i % 100 == 0) {
      const auto& ax = f.state().elbow_axes;
      out.axes.push_back(FusionRunResult::AxesSample{
          t, ax.flexion_axis_ua(), ax.pronation_axis_fa(), ax.status().flexion_sigma_rad,
          ax.status().pronation_sigma_rad, f.state().elbow_active});
    }
  }
  out.counters = f.state().counters;
  out.attitude = att.result();
  out.final_state = f.state().x;
  if (opt.smooth) {
    std::vector<k::ArmFusionNominal<double>> xs(n);
    if (!k::arm_fusion_rts(records.data(), static_cast<int>(n), xs.data())) {
      error = "RTS smoother: a non-finite result or a covariance that is not positive semidefinite";
      return false;
    }
    out.smoothed.t_s = out.filtered.t_s;
    for (std::size_t i = 0; i < n; ++i) {
      const auto pose = k::fusion_pose(rec.arm, xs[i], opt.params.estimate_girdle);
      out.smoothed.p_ua_m.push_back(pose.unit_ua_m);
      out.smoothed.p_fa_m.push_back(pose.unit_fa_m);
    }
  }
  return true;
}

bool add_forearm_mag_ramp(Recording& rec, double uT, double t_start_s, double ramp_s,
                          std::string& error) {
  if (rec.reference.size() != rec.imu_fa.size()) {
    error = "magnetic disturbance: needs reference.csv with one row per IMU sample (" +
            std::to_string(rec.reference.size()) + " vs " + std::to_string(rec.imu_fa.size()) + ")";
    return false;
  }
  for (std::size_t i = 0; i < rec.imu_fa.size(); ++i) {
    const double t = rec.imu_fa[i].t_s;
    const double a =
        ramp_s > 0 ? std::clamp((t - t_start_s) / ramp_s, 0.0, 1.0) : (t >= t_start_s ? 1.0 : 0.0);
    const V3 d_nav = V3(uT * a, 0.0, 0.0);
    rec.imu_fa[i].mag_uT +=
        k::quat_to_rotmat<double>(rec.reference[i].q_nav_fa).transpose() * d_nav;
  }
  return true;
}

std::size_t add_nlos_outliers(Recording& rec, double p, double min_m, double max_m,
                              std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::size_t count = 0;
  for (auto* rows : {&rec.uwb_ua, &rec.uwb_fa}) {
    for (RecRangeRow& r : *rows) {
      const double draw = u(rng), excess = min_m + (max_m - min_m) * u(rng);
      if (draw < p) {
        r.range_m += excess;
        ++count;
      }
    }
  }
  return count;
}

}  // namespace bracelet::hostsim::fusion
