// The UWB localization filters over an rcv_uwb sequence: range source, bias calibration, filter,
// and the comparison with the optical reference. Shared by `host-sim uwb-rcv` and `eval-uwb-rcv`.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "bracelet/kernels/uwb_ekf.hpp"
#include "uwb/rcv_data.hpp"

namespace bracelet::hostsim {

enum class UwbFilterKind { kRobust, kPaper };
enum class UwbBiasMode {
  kNone,       ///< no bias (the paper)
  kCalibrate,  ///< per anchor, from the first calib_s seconds of its ranges and the reference
  kFixed,      ///< the same bias_fixed_m for every anchor
};

/// The range-source step: turns a recorded range into the range the tag's firmware would have
/// computed. `direct` passes it through; the DS-TWR source plays it through the virtual radio.
/// Returns false when the exchange produced no range (a gap, not a stale value).
using UwbRangeSourceFn = std::function<bool(const RcvRange& in, double& range_out_m)>;

/// A range bias injected into one anchor's recorded ranges (a test case for the failure mode of an
/// anchor biased for minutes): start_m at the sequence's first range, growing linearly to end_m at
/// its last (end_m = start_m: constant). Added before the range source, so the filter and the
/// truth error see it; the reported bias of the anchor is unchanged.
struct UwbInjectedBias {
  int anchor = 0;  ///< 0-based
  double start_m = 0.0;
  double end_m = 0.0;
};

/// Parses "ANCHOR:METRES[:METRES_AT_END]" (ANCHOR 1-based, 1..n_anchors; metres strict decimal in
/// [-5, 5]). False, with `why`, on anything else.
bool parse_injected_bias(const std::string& text, int n_anchors, UwbInjectedBias& out,
                         std::string& why);

struct UwbRunOptions {
  UwbFilterKind filter = UwbFilterKind::kRobust;
  /// Default: one bias for all anchors, 0.25 m (the best of 0.20-0.28 on sequence 1; the 15 s
  /// reference calibration is worse there: its ground-level poses do not represent the flight).
  UwbBiasMode bias = UwbBiasMode::kFixed;
  double bias_fixed_m = 0.25;  ///< for kFixed [m]
  double calib_s = 15.0;       ///< calibration segment per anchor, kCalibrate [s]
  /// Start the filters at the reference position of the first range (the take-off point is
  /// known) instead of a multilateration: picks the right one of the mirror solutions of
  /// near-coplanar / collinear anchors.
  bool start_hint = true;
  kernels::UwbRobustParams<double> robust{};
  /// Robust filter: the biased-anchor check (kernels::UwbAnchorCheckEkf, a bank of one-anchor
  /// bias hypotheses around the robust filter); false: the robust filter alone.
  bool anchor_check = true;
  kernels::UwbAnchorCheckParams<double> check{};
  /// ANALYSIS ONLY: >= 0 outputs hypothesis J's filter of the anchor check (0 = no bias state,
  /// i = anchor i's bias state) instead of the weighted mean. -1 = off.
  int check_force_hypothesis = -1;
  /// Robust filter: range sigma scaled by the RX power of the range (the DW1000's estimate that
  /// came with it, the file's Rxpower column): sigma x clamp(1 + (-70 dBm - P) / 8 dB, 0.7, 3).
  /// 8 dB: the best of 4-32 on sequence 1 (flat from 6 to 12); ref and clamps not tuned.
  kernels::UwbRxPowerSigmaParams<double> rx_power_sigma{-70.0, 8.0, 0.7, 3.0};
  /// ANALYSIS ONLY (an oracle, uses the reference): > 0 corrects every range by its anchor's
  /// true range error averaged over a centred window of this length [s], before the filter. Shows
  /// how fast the range error would have to be tracked to reach a given accuracy. 0 = off.
  double oracle_bias_window_s = 0.0;
  /// Biases injected into the recorded ranges (test cases; empty = the data as recorded).
  std::vector<UwbInjectedBias> inject;
  kernels::UwbPaperParams<double> paper{};
  /// The reference is interpolated only between poses at most this far apart [s].
  double ref_max_gap_s = 0.05;
  std::string source_name = "direct";
  UwbRangeSourceFn source;  ///< empty: direct
};

struct UwbRunRow {
  double t_s = 0.0;
  Eigen::Vector3d p_m{};
};

/// Per-range diagnostics, as the filter reported them.
struct UwbRangeDiagRow {
  double t_s = 0.0;
  int anchor = 0;
  double range_m = 0.0;
  double truth_error_m = 0.0;  ///< range - bias - |p_ref - a| (what the range was really off by)
  kernels::ScalarUpdateDiag<double> diag{};
};

struct UwbRunStats {
  int ranges = 0;                  ///< ranges offered to the filter
  int invalid_ranges = 0;          ///< recorded ranges that are negative (RcvRange::valid), gaps
  int source_gaps = 0;             ///< ranges the source did not deliver
  double source_max_diff_m = 0.0;  ///< largest |source range - recorded range| [m]
  int applied = 0;                 ///< used by an update (full or reduced weight)
  int downweighted = 0;            ///< used with weight < 1
  int rejected = 0;                ///< gated out (chi-square or absolute bound)
  int invalid = 0;                 ///< invalid model / numerical fault
  int not_initialised = 0;         ///< arrived while the filter waited for initialisation
  int superseded = 0;  ///< paper: replaced by a newer range of the anchor before the round
  int initialisations = 0;
  int reflections = 0;  ///< robust: mirrored back into the height band
  /// Anchor check: per hypothesis (0 = none, i = anchor i biased) the share of the ranges after
  /// the calibration segment at which it was the most probable, and its final bias estimate [m].
  std::vector<double> hyp_share;
  std::vector<double> hyp_bias_m;
  int off_1m = 0;              ///< ranges more than 1 m off the truth (after bias)
  int off_1m_full_weight = 0;  ///< ... of these, used at full weight
  int off_1m_used = 0;         ///< ... of these, used at all (down-weighted)
  std::vector<double> bias_m;  ///< per anchor, as used
  double eval_from_s = 0.0;    ///< rows before this (calibration segment) are not evaluated
  int n_eval = 0;
  double rmse_x = 0, rmse_y = 0, rmse_z = 0, rmse_h = 0, rmse_3d = 0;
  double max_h_err = 0;
  bool finite = true;  ///< every output finite
};

struct UwbRunResult {
  std::vector<UwbRunRow> rows;
  std::vector<UwbRangeDiagRow> diag;
  UwbRunStats stats;
};

/// Runs one filter over one sequence.
UwbRunResult run_uwb_rcv(const RcvSequence& seq, const UwbRunOptions& opt);

/// Settings used by the commands (one set for all sequences; see README): the DS-TWR source when
/// this build has the virtual radio, else direct.
UwbRunOptions default_uwb_rcv_options();

}  // namespace bracelet::hostsim
