#include "tag/tag_eval.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>

#include "bracelet/kernels/uwb_ekf.hpp"
#include "bracelet/kernels/uwb_multilateration.hpp"

namespace bracelet::hostsim {

namespace kn = bracelet::kernels;

namespace {

std::vector<kn::UwbAnchor<double>> anchors_of(const TagRecording& rec, const TagRunOptions& opt) {
  std::vector<kn::UwbAnchor<double>> a(rec.anchors.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    a[i].p_nav_m = rec.anchors[i].p_nav_m;
    a[i].range_bias_m = opt.oracle_bias && rec.has_range_bias ? rec.range_bias_m[i] : 0.0;
  }
  return a;
}

// The bursts: [begin, end) index ranges of rec.uwb sharing a time stamp.
std::vector<std::pair<std::size_t, std::size_t>> bursts(const TagRecording& rec) {
  std::vector<std::pair<std::size_t, std::size_t>> b;
  std::size_t i = 0;
  while (i < rec.uwb.size()) {
    std::size_t j = i + 1;
    while (j < rec.uwb.size() && rec.uwb[j].t_s == rec.uwb[i].t_s) ++j;
    b.emplace_back(i, j);
    i = j;
  }
  return b;
}

void count(const kn::ScalarUpdateDiag<double>& d, TagRunStats& s) {
  ++s.ranges;
  if (d.status == kn::UpdateStatus::kApplied && !d.rejected) ++s.applied;
  if (d.status == kn::UpdateStatus::kRejectedGate) ++s.rejected;
}

}  // namespace

std::vector<TagEstimateRow> run_tag_uwb_paper(const TagRecording& rec, const TagRunOptions& opt,
                                              TagRunStats& stats) {
  stats = TagRunStats{};
  std::vector<TagEstimateRow> out;
  const auto anchors = anchors_of(rec, opt);
  const int n = static_cast<int>(anchors.size());
  kn::UwbPaperParams<double> pp;
  pp.process_var_m2 = opt.uwb_process_var_m2;
  pp.range_sigma_m = opt.uwb_range_sigma_m;
  kn::UwbPaperEkf<double> ekf(pp);
  ekf.set_anchors(anchors.data(), n);
  bool started = false;
  double last[kn::kUwbMaxAnchors] = {};
  bool have_any[kn::kUwbMaxAnchors] = {};
  for (const auto& [b, e] : bursts(rec)) {
    double r[kn::kUwbMaxAnchors] = {};
    bool have[kn::kUwbMaxAnchors] = {};
    for (std::size_t i = b; i < e; ++i) {
      r[rec.uwb[i].anchor] = rec.uwb[i].range_m;  // a repeated anchor in a burst: the last one
      have[rec.uwb[i].anchor] = true;
      last[rec.uwb[i].anchor] = rec.uwb[i].range_m;
      have_any[rec.uwb[i].anchor] = true;
    }
    if (!started) {
      // The start: the multilateration of the first burst with every anchor (eq. 26's P_u0).
      bool all = true;
      for (int k = 0; k < n; ++k) all = all && have[k];
      if (!all) continue;
      kn::Vec3<double> a[kn::kUwbMaxAnchors];
      double rr[kn::kUwbMaxAnchors];
      for (int k = 0; k < n; ++k) {
        a[k] = anchors[static_cast<std::size_t>(k)].p_nav_m;
        rr[k] = std::max(0.0, last[k] - anchors[static_cast<std::size_t>(k)].range_bias_m);
      }
      const auto fix = kn::multilaterate<double, kn::kUwbMaxAnchors>(
          a, rr, n, kn::UwbMultilatParams<double>{}, nullptr);
      if (!fix.valid) continue;
      ekf.reset(fix.p_nav_m);
      started = true;
    }
    // The paper's filter has no bias: the calibration biases are taken off the ranges here.
    for (int k = 0; k < n; ++k) r[k] -= anchors[static_cast<std::size_t>(k)].range_bias_m;
    kn::ScalarUpdateDiag<double> diag[kn::kUwbMaxAnchors];
    ekf.update_round(r, have, diag);
    for (int k = 0; k < n; ++k)
      if (have[k]) count(diag[k], stats);
    TagEstimateRow row;
    row.t_s = rec.uwb[b].t_s;
    row.p_nav_m = ekf.state().p_nav_m;
    out.push_back(row);
  }
  (void)have_any;
  return out;
}

std::vector<TagEstimateRow> run_tag_uwb_robust(const TagRecording& rec, const TagRunOptions& opt,
                                               TagRunStats& stats) {
  stats = TagRunStats{};
  std::vector<TagEstimateRow> out;
  const auto anchors = anchors_of(rec, opt);
  kn::UwbRobustParams<double> p;
  p.range_sigma_m = opt.uwb_robust_range_sigma_m;
  p.acc_psd_m2_s3 = 1.0;  // a walking person (rcv_uwb's drone: 0.3)
  kn::UwbRobustEkf<double> ekf(p);
  ekf.set_anchors(anchors.data(), static_cast<int>(anchors.size()));
  double t_prev = rec.uwb.empty() ? 0.0 : rec.uwb.front().t_s;
  for (const auto& [b, e] : bursts(rec)) {
    for (std::size_t i = b; i < e; ++i) {
      const TagRange& r = rec.uwb[i];
      count(ekf.step(r.t_s - t_prev, r.anchor, r.range_m), stats);
      t_prev = r.t_s;
    }
    if (!ekf.initialised()) continue;
    TagEstimateRow row;
    row.t_s = rec.uwb[b].t_s;
    row.p_nav_m = ekf.position();
    out.push_back(row);
  }
  return out;
}

std::vector<TagEstimateRow> run_tag_best(const TagRecording& rec, const TagRunOptions& opt,
                                         TagRunStats& stats) {
  stats = TagRunStats{};
  std::vector<TagEstimateRow> out;
  out.reserve(rec.imu.size());
  const auto anchors = anchors_of(rec, opt);
  kn::TagIns<double> ins(opt.ins);
  ins.set_anchors(anchors.data(), static_cast<int>(anchors.size()));
  double t_prev = std::min(rec.imu.front().t_s, rec.uwb.front().t_s);
  const double t0 = t_prev;
  std::size_t j = 0;  // next range
  for (const TagImuRow& s : rec.imu) {
    // The ranges before this sample, each at its own time (the previous sample held).
    for (; j < rec.uwb.size() && rec.uwb[j].t_s < s.t_s; ++j) {
      const TagRange& r = rec.uwb[j];
      count(ins.range(r.t_s - t_prev, r.anchor, r.range_m), stats);
      t_prev = r.t_s;
    }
    ins.imu(s.t_s - t_prev, s.gyr_rad_s, s.acc_m_s2);
    t_prev = s.t_s;
    if (stats.selected_hypothesis < 0 && ins.selected() >= 0) {
      stats.selected_hypothesis = ins.selected();
      stats.gravity_sign = ins.best().gravity_sign();
      stats.selected_at_s = s.t_s - t0;
    }
    if (!ins.initialised()) continue;
    TagEstimateRow row;
    row.t_s = s.t_s;
    row.p_nav_m = ins.best().nominal().p_nav_m;
    row.q_nav_body = ins.best().nominal().q_nav_body;
    out.push_back(row);
  }
  for (int k = 0; k < static_cast<int>(anchors.size()); ++k)
    stats.range_bias_m.push_back(anchors[static_cast<std::size_t>(k)].range_bias_m +
                                 ins.best().range_bias_m(k));
  return out;
}

bool set_tag_ins_param(kn::TagInsParams<double>& p, const std::string& name, double value) {
  struct Entry {
    const char* name;
    double* field;
  };
  const Entry table[] = {
      {"gravity_m_s2", &p.gravity_m_s2},
      {"gyr_noise_rad_s_rthz", &p.gyr_noise_rad_s_rthz},
      {"acc_noise_m_s2_rthz", &p.acc_noise_m_s2_rthz},
      {"gyr_bias_rw", &p.gyr_bias_rw},
      {"acc_bias_rw", &p.acc_bias_rw},
      {"range_bias_rw_m_rts", &p.range_bias_rw_m_rts},
      {"range_sigma_m", &p.range_sigma_m},
      {"gate_chi2", &p.gate_chi2},
      {"huber_k", &p.huber_k},
      {"max_innovation_m", &p.max_innovation_m},
      {"init_pos_sigma_m", &p.init_pos_sigma_m},
      {"init_vel_sigma_m_s", &p.init_vel_sigma_m_s},
      {"init_tilt_sigma_rad", &p.init_tilt_sigma_rad},
      {"init_gyr_bias_sigma_rad_s", &p.init_gyr_bias_sigma_rad_s},
      {"init_acc_bias_sigma_m_s2", &p.init_acc_bias_sigma_m_s2},
      {"init_range_bias_sigma_m", &p.init_range_bias_sigma_m},
      {"init_lever_sigma_m", &p.init_lever_sigma_m},
      {"init_window_s", &p.init_window_s},
      {"init_max_rms_m", &p.init_max_rms_m},
      {"acc_lp_tau_s", &p.acc_lp_tau_s},
      {"select_margin", &p.select_margin},
      {"select_hold_s", &p.select_hold_s},
      {"select_same_heading_tan_half", &p.select_same_heading_tan_half},
  };
  if (name == "gravity_sign") {
    if (value != -1 && value != 0 && value != 1) return false;
    p.gravity_sign = static_cast<int>(value);
    return true;
  }
  for (const Entry& e : table) {
    if (name == e.name) {
      *e.field = value;
      return true;
    }
  }
  return false;
}

TagRmse tag_rmse(const std::vector<TagEstimateRow>& est, const std::vector<TagRefRow>& ref,
                 double skip_s, double max_gap_s) {
  TagRmse r;
  if (est.empty() || ref.size() < 2) return r;
  const double t_from = est.front().t_s + skip_s;
  Eigen::Vector3d sse = Eigen::Vector3d::Zero();
  std::size_t j = 0;
  for (const TagEstimateRow& e : est) {
    if (e.t_s < t_from) continue;
    while (j + 1 < ref.size() && ref[j + 1].t_s < e.t_s) ++j;
    if (j + 1 >= ref.size() || e.t_s < ref[j].t_s || e.t_s > ref[j + 1].t_s) continue;
    const double gap = ref[j + 1].t_s - ref[j].t_s;
    if (gap > max_gap_s) continue;
    const double a = gap > 0 ? (e.t_s - ref[j].t_s) / gap : 0.0;
    const Eigen::Vector3d p = ref[j].p_nav_m + (ref[j + 1].p_nav_m - ref[j].p_nav_m) * a;
    const Eigen::Vector3d d = e.p_nav_m - p;
    sse += d.cwiseProduct(d);
    ++r.n;
  }
  if (r.n == 0) return r;
  const Eigen::Vector3d m = sse / r.n;
  r.x = std::sqrt(m(0));
  r.y = std::sqrt(m(1));
  r.z = std::sqrt(m(2));
  r.horizontal = std::sqrt(m(0) + m(1));
  r.d3 = std::sqrt(m.sum());
  return r;
}

bool write_tag_estimate(const std::string& path, const std::vector<TagEstimateRow>& rows,
                        std::string& error) {
  std::ofstream f(path, std::ios::binary);
  if (!f) {
    error = path + ": cannot write";
    return false;
  }
  f << "t_s,x,y,z,qw,qx,qy,qz\n";
  char b[256];
  for (const TagEstimateRow& r : rows) {
    std::snprintf(b, sizeof b, "%.6f,%.5f,%.5f,%.5f,%.6f,%.6f,%.6f,%.6f\n", r.t_s, r.p_nav_m(0),
                  r.p_nav_m(1), r.p_nav_m(2), r.q_nav_body(0), r.q_nav_body(1), r.q_nav_body(2),
                  r.q_nav_body(3));
    f << b;
  }
  if (!f) {
    error = path + ": write failed";
    return false;
  }
  return true;
}

}  // namespace bracelet::hostsim
