#include "uwb/uwb_run.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "bracelet/kernels/uwb_bias.hpp"
#include "io/cli.hpp"
#include "uwb/range_source.hpp"

namespace bracelet::hostsim {
namespace {

using kernels::ScalarUpdateDiag;
using kernels::UpdateStatus;
using kernels::UwbAnchor;

void count(const ScalarUpdateDiag<double>& d, double truth_err, UwbRunStats& s) {
  const bool off = std::abs(truth_err) > 1.0;
  if (off) ++s.off_1m;
  switch (d.status) {
    case UpdateStatus::kApplied:
      ++s.applied;
      if (d.weight < 1.0) ++s.downweighted;
      if (off) {
        ++s.off_1m_used;
        if (d.weight >= 1.0) ++s.off_1m_full_weight;
      }
      break;
    case UpdateStatus::kRejectedGate:
      ++s.rejected;
      break;
    case UpdateStatus::kNotInitialised:
      ++s.not_initialised;
      break;
    case UpdateStatus::kInvalidModel:
    case UpdateStatus::kNumericalFault:
      ++s.invalid;
      break;
  }
}

std::vector<double> estimate_bias(const RcvSequence& seq, const UwbRunOptions& opt,
                                  double& calib_end_s) {
  const size_t n = seq.anchors_m.size();
  std::vector<double> bias(n, 0.0);
  calib_end_s = -std::numeric_limits<double>::infinity();
  if (opt.bias == UwbBiasMode::kFixed) std::fill(bias.begin(), bias.end(), opt.bias_fixed_m);
  if (opt.bias != UwbBiasMode::kCalibrate) return bias;
  std::vector<double> first(n, std::numeric_limits<double>::quiet_NaN());
  std::vector<kernels::UwbBiasEstimator<double>> est(n);
  for (const RcvRange& r : seq.ranges) {
    if (!r.valid) continue;
    const size_t k = static_cast<size_t>(r.anchor);
    if (std::isnan(first[k])) first[k] = r.t_s;
    if (r.t_s > first[k] + opt.calib_s) continue;
    est[k].add(r.range_m, r.p_ref_m, seq.anchors_m[k]);
    calib_end_s = std::max(calib_end_s, r.t_s);
  }
  for (size_t k = 0; k < n; ++k) bias[k] = est[k].bias_m();
  return bias;
}

/// Per range: its anchor's true range error (range - |p_ref - a|, ranges > 1 m off left out)
/// averaged over the centred window [t - w/2, t + w/2]. Empty when w <= 0.
std::vector<double> oracle_error(const RcvSequence& seq, double window_s) {
  std::vector<double> out;
  if (!(window_s > 0.0)) return out;
  const size_t n = seq.ranges.size();
  std::vector<double> err(n);
  for (size_t i = 0; i < n; ++i) {
    const RcvRange& r = seq.ranges[i];
    err[i] = r.range_m - (r.p_ref_m - seq.anchors_m[static_cast<size_t>(r.anchor)]).norm();
  }
  out.assign(n, 0.0);
  for (size_t i = 0; i < n; ++i) {
    double sum = 0.0;
    int m = 0;
    for (size_t j = 0; j < n; ++j) {
      if (seq.ranges[j].anchor != seq.ranges[i].anchor || !(std::abs(err[j]) <= 1.0)) continue;
      if (std::abs(seq.ranges[j].t_s - seq.ranges[i].t_s) > 0.5 * window_s) continue;
      sum += err[j];
      ++m;
    }
    out[i] = m > 0 ? sum / m : 0.0;
  }
  return out;
}

void evaluate(const RcvSequence& seq, const UwbRunOptions& opt, UwbRunResult& res) {
  UwbRunStats& s = res.stats;
  double sx = 0, sy = 0, sz = 0;
  for (const UwbRunRow& row : res.rows) {
    if (!row.p_m.allFinite()) s.finite = false;
    if (row.t_s <= s.eval_from_s) continue;
    Eigen::Vector3d ref;
    if (!reference_at(seq.gt, row.t_s, opt.ref_max_gap_s, ref)) continue;
    const Eigen::Vector3d e = row.p_m - ref;
    sx += e.x() * e.x();
    sy += e.y() * e.y();
    sz += e.z() * e.z();
    s.max_h_err = std::max(s.max_h_err, std::hypot(e.x(), e.y()));
    ++s.n_eval;
  }
  if (s.n_eval > 0) {
    const double n = s.n_eval;
    s.rmse_x = std::sqrt(sx / n);
    s.rmse_y = std::sqrt(sy / n);
    s.rmse_z = std::sqrt(sz / n);
    s.rmse_h = std::sqrt((sx + sy) / n);
    s.rmse_3d = std::sqrt((sx + sy + sz) / n);
  }
}

}  // namespace

bool parse_injected_bias(const std::string& text, int n_anchors, UwbInjectedBias& out,
                         std::string& why) {
  std::vector<std::string> parts;
  size_t from = 0;
  while (true) {
    const size_t c = text.find(':', from);
    parts.push_back(text.substr(from, c == std::string::npos ? std::string::npos : c - from));
    if (c == std::string::npos) break;
    from = c + 1;
  }
  if (parts.size() < 2 || parts.size() > 3) {
    why = "'" + text + "' is not ANCHOR:METRES[:METRES_AT_END]";
    return false;
  }
  long k = 0;
  if (!parse_integer(parts[0].c_str(), k) || k < 1 || k > n_anchors) {
    why = "anchor '" + parts[0] + "' is not an integer in 1.." + std::to_string(n_anchors);
    return false;
  }
  double v[2] = {0.0, 0.0};
  for (size_t i = 1; i < parts.size(); ++i) {
    if (!parse_number(parts[i].c_str(), v[i - 1]) || !(v[i - 1] >= -5.0 && v[i - 1] <= 5.0)) {
      why = "'" + parts[i] + "' is not a number of metres in [-5, 5]";
      return false;
    }
  }
  out.anchor = static_cast<int>(k - 1);
  out.start_m = v[0];
  out.end_m = parts.size() == 3 ? v[1] : v[0];
  return true;
}

UwbRunOptions default_uwb_rcv_options() {
  UwbRunOptions o;
  std::string why;
  if (make_ds_twr_source(o.source, why)) o.source_name = "ds-twr";
  return o;
}

UwbRunResult run_uwb_rcv(const RcvSequence& seq, const UwbRunOptions& opt) {
  UwbRunResult res;
  UwbRunStats& st = res.stats;
  const int n = static_cast<int>(seq.anchors_m.size());
  double calib_end = 0;
  const UwbRunOptions& o = opt;
  std::vector<double> bias = estimate_bias(seq, o, calib_end);
  if (o.filter == UwbFilterKind::kPaper) std::fill(bias.begin(), bias.end(), 0.0);
  st.bias_m = bias;
  // Evaluated after the first calib_s seconds in every mode, so that the modes compare on the
  // same rows (the calibration mode must not be scored on its own calibration segment).
  st.eval_from_s = std::max(calib_end, seq.ranges.front().t_s + o.calib_s);

  std::vector<UwbAnchor<double>> anchors(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    anchors[static_cast<size_t>(i)].p_nav_m = seq.anchors_m[static_cast<size_t>(i)];
    anchors[static_cast<size_t>(i)].range_bias_m = bias[static_cast<size_t>(i)];
  }

  kernels::UwbRobustEkf<double> robust(o.robust);
  kernels::UwbAnchorCheckEkf<double> bank(o.robust, o.check);
  kernels::UwbPaperEkf<double> paper(o.paper);
  robust.set_anchors(anchors.data(), n);
  bank.set_anchors(anchors.data(), n);
  if (o.start_hint) {
    robust.start_at(seq.ranges.front().p_ref_m);
    bank.start_at(seq.ranges.front().p_ref_m);
  }
  std::vector<int> best_count(static_cast<size_t>(n + 1), 0);
  int best_total = 0;
  paper.set_anchors(anchors.data(), n);
  bool paper_init = false;
  std::vector<double> round_range(static_cast<size_t>(n), 0.0);
  std::vector<double> round_t(static_cast<size_t>(n), 0.0);
  std::vector<double> round_err(static_cast<size_t>(n), 0.0);
  bool have[kernels::kUwbMaxAnchors] = {};

  const std::vector<double> oracle = oracle_error(seq, o.oracle_bias_window_s);

  const double t_first = seq.ranges.front().t_s;
  const double t_span = seq.ranges.back().t_s - t_first;
  double t_prev = seq.ranges.front().t_s;
  for (size_t ri = 0; ri < seq.ranges.size(); ++ri) {
    RcvRange r = seq.ranges[ri];
    if (!r.valid) {  // a negative recorded range: a gap, whatever the source
      ++st.invalid_ranges;
      continue;
    }
    for (const UwbInjectedBias& inj : o.inject) {  // test cases: one anchor biased
      if (inj.anchor != r.anchor) continue;
      const double f = t_span > 0.0 ? (r.t_s - t_first) / t_span : 0.0;
      r.range_m += inj.start_m + (inj.end_m - inj.start_m) * f;
    }
    double range = r.range_m;
    if (o.source && !o.source(r, range)) {
      ++st.source_gaps;
      continue;
    }
    st.source_max_diff_m = std::max(st.source_max_diff_m, std::abs(range - r.range_m));
    ++st.ranges;
    const size_t k = static_cast<size_t>(r.anchor);
    if (!oracle.empty()) range -= oracle[ri] - bias[k];  // analysis only (the reference)
    const double truth_err = range - bias[k] - (r.p_ref_m - seq.anchors_m[k]).norm();
    if (o.filter == UwbFilterKind::kRobust) {
      const double dt = std::max(0.0, r.t_s - t_prev);
      t_prev = r.t_s;
      const double scale = kernels::uwb_sigma_scale_from_rx_power(r.rx_power_dbm, o.rx_power_sigma);
      const ScalarUpdateDiag<double> d = o.anchor_check ? bank.step(dt, r.anchor, range, scale)
                                                        : robust.step(dt, r.anchor, range, scale);
      count(d, truth_err, st);
      res.diag.push_back({r.t_s, r.anchor, range, truth_err, d});
      if (o.anchor_check && r.t_s > st.eval_from_s) {
        ++best_count[static_cast<size_t>(bank.best())];
        ++best_total;
      }
      if (d.status == UpdateStatus::kApplied) {
        const int fj = o.check_force_hypothesis;
        res.rows.push_back({r.t_s, !o.anchor_check      ? robust.position()
                                   : fj >= 0 && fj <= n ? bank.filter(fj).position()
                                                        : bank.position()});
      }
      continue;
    }
    // The paper's filter: one round = a fresh range from every anchor, updated together.
    if (have[k]) ++st.superseded;
    round_range[k] = range;
    round_t[k] = r.t_s;
    round_err[k] = truth_err;
    have[k] = true;
    bool complete = true;
    for (int i = 0; i < n; ++i) complete = complete && have[i];
    if (!complete) continue;
    if (!paper_init) {
      // The paper does not say how it starts: from the same multilateration as the robust filter.
      std::vector<Eigen::Vector3d> a(seq.anchors_m.begin(), seq.anchors_m.end());
      const Eigen::Vector3d hint = seq.ranges.front().p_ref_m;
      const auto fix = kernels::multilaterate<double, kernels::kUwbMaxAnchors>(
          a.data(), round_range.data(), n, o.robust.multilat, o.start_hint ? &hint : nullptr);
      if (fix.valid) {
        paper.reset(fix.p_nav_m);
        paper_init = true;
        ++st.initialisations;
      }
      for (int i = 0; i < n; ++i) {
        ScalarUpdateDiag<double> d;
        d.status = UpdateStatus::kNotInitialised;
        count(d, round_err[static_cast<size_t>(i)], st);
        have[i] = false;
      }
      continue;
    }
    ScalarUpdateDiag<double> d[kernels::kUwbMaxAnchors];
    paper.update_round(round_range.data(), have, d);
    for (int i = 0; i < n; ++i) {
      const size_t ui = static_cast<size_t>(i);
      count(d[i], round_err[ui], st);
      res.diag.push_back({round_t[ui], i, round_range[ui], round_err[ui], d[i]});
      have[i] = false;
    }
    res.rows.push_back({r.t_s, paper.state().p_nav_m});
  }
  if (o.filter == UwbFilterKind::kRobust) {
    const kernels::UwbRobustEkf<double>& f = o.anchor_check ? bank.filter(0) : robust;
    st.initialisations = f.state().initialisations;
    st.reflections = f.state().reflections;
  }
  if (o.filter == UwbFilterKind::kRobust && o.anchor_check) {
    for (int j = 0; j <= n; ++j) {
      st.hyp_share.push_back(
          best_total > 0 ? double(best_count[static_cast<size_t>(j)]) / best_total : 0.0);
      st.hyp_bias_m.push_back(j == 0 ? 0.0 : bank.filter(j).bias_deviation_m(j - 1));
    }
  }
  evaluate(seq, o, res);
  return res;
}

}  // namespace bracelet::hostsim
