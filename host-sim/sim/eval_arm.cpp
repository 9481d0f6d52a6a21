#include "sim/eval_arm.hpp"

#include <cmath>

#include "bracelet/kernels/arm_imu_only.hpp"
#include "bracelet/kernels/imu_uwb.hpp"
#include "bracelet/kernels/quaternion.hpp"
// The UWB EKF is the uwbekf engineer's kernel; until it is in the tree, eval-arm falls back to the
// own minimal multilateration below (uwb_ekf_available() says which).
#if __has_include("bracelet/kernels/uwb_ekf.hpp")
#include "bracelet/kernels/uwb_ekf.hpp"
#define BRACELET_HAVE_UWB_EKF 1
#else
#define BRACELET_HAVE_UWB_EKF 0
#endif

namespace bracelet::hostsim::sim {

namespace k = kernels;
using V3 = Eigen::Vector3d;

bool parse_fixes(const std::string& list, k::ImuUwbFixes& fixes, std::string& error) {
  fixes = k::ImuUwbFixes::paper();
  if (list == "none") return true;
  if (list == "all") {
    fixes = k::ImuUwbFixes::corrected();
    return true;
  }
  std::size_t a = 0;
  while (a <= list.size()) {
    const std::size_t b = std::min(list.find(',', a), list.size());
    const std::string name = list.substr(a, b - a);
    if (name == "rotate_about_shoulder") {
      fixes.rotate_about_shoulder = true;
    } else if (name == "forearm_through_elbow") {
      fixes.forearm_through_elbow = true;
    } else if (name == "true_jacobian") {
      fixes.true_jacobian = true;
    } else if (name == "position_process_noise") {
      fixes.position_process_noise = true;
    } else if (name == "full_rank_p0") {
      fixes.full_rank_p0 = true;
    } else if (name == "tag_lever_arm") {
      fixes.tag_lever_arm = true;
    } else {
      error = "unknown fix '" + name + "'";
      return false;
    }
    a = b + 1;
  }
  return true;
}

bool uwb_ekf_available() {
  return BRACELET_HAVE_UWB_EKF != 0;
}

bool parse_arm_method(const std::string& s, ArmMethod& m) {
  for (ArmMethod x : {ArmMethod::kImuEuler, ArmMethod::kImuRk4, ArmMethod::kImuUwb,
                      ArmMethod::kImuUwbLiteral, ArmMethod::kImuUwbCorrected, ArmMethod::kUwb}) {
    if (s == arm_method_name(x)) {
      m = x;
      return true;
    }
  }
  return false;
}

const char* arm_method_name(ArmMethod m) {
  switch (m) {
    case ArmMethod::kImuEuler:
      return "imu_euler";
    case ArmMethod::kImuRk4:
      return "imu_rk4";
    case ArmMethod::kImuUwb:
      return "imu_uwb";
    case ArmMethod::kImuUwbLiteral:
      return "imu_uwb_literal";
    case ArmMethod::kImuUwbCorrected:
      return "imu_uwb_corrected";
    case ArmMethod::kUwb:
      return "uwb";
  }
  return "?";
}

bool multilaterate(const std::vector<V3>& anchors, const std::vector<double>& ranges, V3& p,
                   int iterations) {
  if (anchors.size() < 4 || anchors.size() != ranges.size()) return false;
  for (int it = 0; it < iterations; ++it) {
    Eigen::Matrix<double, Eigen::Dynamic, 3> h(anchors.size(), 3);
    Eigen::VectorXd y(anchors.size());
    for (std::size_t i = 0; i < anchors.size(); ++i) {
      const V3 d = p - anchors[i];
      const double r = d.norm();
      if (r < 1e-6) return false;
      h.row(static_cast<Eigen::Index>(i)) = d.transpose() / r;
      y(static_cast<Eigen::Index>(i)) = ranges[i] - r;
    }
    const Eigen::Matrix3d hth = h.transpose() * h;
    if (std::abs(hth.determinant()) < 1e-9) return false;
    const V3 dx = hth.ldlt().solve(h.transpose() * y);
    p += dx;
    if (!p.allFinite()) return false;
    if (dx.norm() < 1e-6) return true;
  }
  return true;
}

std::vector<UwbFix> uwb_fixes(const Recording& rec, const std::vector<RecRangeRow>& ranges,
                              const V3& p0, const EvalOptions& opt) {
  const int n = static_cast<int>(rec.anchors.size());
  std::vector<V3> apos;
  for (int i = 0; i < n; ++i) apos.push_back(rec.anchors[static_cast<std::size_t>(i)].p_nav_m);
#if BRACELET_HAVE_UWB_EKF
  std::vector<k::UwbAnchor<double>> anchors(rec.anchors.size());
  for (int i = 0; i < n; ++i)
    anchors[static_cast<std::size_t>(i)].p_nav_m = apos[static_cast<std::size_t>(i)];
  k::UwbPaperEkf<double> ekf;
  ekf.set_anchors(anchors.data(), n);
  ekf.reset(p0);
  const bool use_ekf = opt.uwb_solver == UwbSolver::kPaperEkf;
#else
  const bool use_ekf = false;
#endif
  V3 p_lsq = p0;
  std::vector<UwbFix> out;
  std::size_t i = 0;
  while (i < ranges.size()) {
    // One round: consecutive ranges within round_window_s of the first, one per anchor.
    const double t0 = ranges[i].t_s;
    std::vector<double> r(static_cast<std::size_t>(n), 0.0);
    std::vector<char> have(static_cast<std::size_t>(n), 0);
    double t_last = t0;
    while (i < ranges.size() && ranges[i].t_s - t0 < opt.round_window_s) {
      int slot = -1;
      for (int a = 0; a < n; ++a)
        if (rec.anchors[static_cast<std::size_t>(a)].id == ranges[i].anchor) slot = a;
      if (slot < 0) {  // not an anchor of anchors.csv (read_recording() never lets one through)
        ++i;
        continue;
      }
      const auto si = static_cast<std::size_t>(slot);
      if (have[si]) break;  // a second range of one anchor: it starts the next round
      have[si] = 1;
      r[si] = ranges[i].range_m;
      t_last = ranges[i].t_s;
      ++i;
    }
    if (use_ekf) {
#if BRACELET_HAVE_UWB_EKF
      bool hv[k::kUwbMaxAnchors] = {};
      for (int a = 0; a < n && a < k::kUwbMaxAnchors; ++a)
        hv[a] = have[static_cast<std::size_t>(a)] != 0;
      if (ekf.update_round(r.data(), hv, nullptr) > 0)
        out.push_back(UwbFix{t_last, ekf.state().p_nav_m});
#endif
    } else {
      std::vector<V3> a_used;
      std::vector<double> r_used;
      for (int a = 0; a < n; ++a) {
        if (have[static_cast<std::size_t>(a)]) {
          a_used.push_back(apos[static_cast<std::size_t>(a)]);
          r_used.push_back(r[static_cast<std::size_t>(a)]);
        }
      }
      V3 p = p_lsq;
      if (multilaterate(a_used, r_used, p)) {
        p_lsq = p;
        out.push_back(UwbFix{t_last, p});
      }
    }
  }
  return out;
}

namespace {

k::ImuSample<double> sample(const RecImuRow& r) {
  k::ImuSample<double> s;
  s.gyr_rad_s = r.gyr_rad_s;
  s.acc_m_s2 = r.acc_m_s2;
  s.mag_uT = r.mag_uT;
  return s;
}

}  // namespace

bool run_arm_method(const Recording& rec, const EvalOptions& opt, ArmEstimate& out,
                    std::string& error) {
  out = ArmEstimate{};
  if (!check_imu_streams_paired(rec, error)) return false;
  if (opt.init_from_reference && rec.reference.empty()) {
    error = "--init-from-reference: the recording has no reference.csv";
    return false;
  }
  const double dt = rec.imu_ua.size() > 1 ? rec.imu_ua[1].t_s - rec.imu_ua[0].t_s : 0.01;
  StartOptions so;
  so.mount = opt.mount;
  so.init_from_reference = opt.init_from_reference;
  so.still_s = opt.still_s;
  if (!calibrate_start(rec, so, out.start, error)) return false;
  const StartCalibration& cal = out.start;
  const k::ArmParams<double> arm = arm_with_mounts(rec, cal);

  // Initial pose: the units' orientations (the reference's, or the still start's).
  k::Quat<double> q_ua = k::quat_identity<double>(), q_fa = k::quat_identity<double>();
  V3 p_ua, p_fa;
  if (opt.init_from_reference) {
    q_ua = rec.reference.front().q_nav_ua;
    q_fa = rec.reference.front().q_nav_fa;
    p_ua = rec.reference.front().p_ua_m;
    p_fa = rec.reference.front().p_fa_m;
  } else {
    k::quat_from_acc_mag<double>(cal.ua.acc_m_s2, cal.ua.mag_uT, q_ua);
    k::quat_from_acc_mag<double>(cal.fa.acc_m_s2, cal.fa.mag_uT, q_fa);
    const auto pose = k::arm_forward_units(arm, q_ua, q_fa);
    p_ua = pose.unit_ua_m;
    p_fa = pose.unit_fa_m;
  }
  const V3 bias_ua = cal.ua.gyr_rad_s, bias_fa = cal.fa.gyr_rad_s;

  k::MadgwickParams<double> mp;
  mp.sample_period_s = dt;
  if (opt.beta_rad_s >= 0) mp.beta_rad_s = opt.beta_rad_s;
  mp.integration =
      opt.method == ArmMethod::kImuEuler ? k::Integration::kEuler : k::Integration::kRk4;

  const std::size_t n = rec.imu_ua.size();
  out.t_s.reserve(n);
  out.p_ua_m.reserve(n);
  out.p_fa_m.reserve(n);
  const bool uses_uwb = opt.method == ArmMethod::kUwb || opt.method == ArmMethod::kImuUwb ||
                        opt.method == ArmMethod::kImuUwbLiteral ||
                        opt.method == ArmMethod::kImuUwbCorrected;
  if (uses_uwb) {
    const V3 t_ua = p_ua + k::quat_rotate(q_ua, arm.upper_arm.tag_offset_m);
    const V3 t_fa = p_fa + k::quat_rotate(q_fa, arm.forearm.tag_offset_m);
    out.uwb_ua = uwb_fixes(rec, rec.uwb_ua, t_ua, opt);
    out.uwb_fa = uwb_fixes(rec, rec.uwb_fa, t_fa, opt);
  }

  if (opt.method == ArmMethod::kImuEuler || opt.method == ArmMethod::kImuRk4) {
    k::ArmImuOnlyParams<double> prm;
    prm.madgwick = mp;
    prm.gyr_bias_ua_rad_s = bias_ua;
    prm.gyr_bias_fa_rad_s = bias_fa;
    k::ArmImuOnly<double> f(arm, prm);
    f.reset(q_ua, q_fa);
    for (std::size_t i = 0; i < n; ++i) {
      if (i > 0) f.step(sample(rec.imu_ua[i]), sample(rec.imu_fa[i]));  // row 0 is the initial pose
      const auto pose = f.pose();
      out.t_s.push_back(rec.imu_ua[i].t_s);
      out.p_ua_m.push_back(pose.unit_ua_m);
      out.p_fa_m.push_back(pose.unit_fa_m);
      out.q_nav_ua.push_back(f.q_nav_ua());
      out.q_nav_fa.push_back(f.q_nav_fa());
    }
    return true;
  }

  if (opt.method == ArmMethod::kUwb) {
    // The UWB EKF alone: its latest tag position at each tick (held between rounds), against the
    // unit.
    std::size_t ju = 0, jf = 0;
    V3 cu = p_ua, cf = p_fa;
    for (std::size_t i = 0; i < n; ++i) {
      const double t = rec.imu_ua[i].t_s;
      while (ju < out.uwb_ua.size() && out.uwb_ua[ju].t_s <= t + 1e-9)
        cu = out.uwb_ua[ju++].p_nav_m;
      while (jf < out.uwb_fa.size() && out.uwb_fa[jf].t_s <= t + 1e-9)
        cf = out.uwb_fa[jf++].p_nav_m;
      out.t_s.push_back(t);
      out.p_ua_m.push_back(cu);
      out.p_fa_m.push_back(cf);
    }
    return true;
  }

  k::ImuUwbParams<double> prm;
  prm.madgwick = mp;
  prm.gyr_bias_ua_rad_s = bias_ua;
  prm.gyr_bias_fa_rad_s = bias_fa;
  prm.fixes = opt.method == ArmMethod::kImuUwb          ? k::ImuUwbFixes::as_run()
              : opt.method == ArmMethod::kImuUwbLiteral ? k::ImuUwbFixes::paper()
                                                        : k::ImuUwbFixes::corrected();
  if (opt.fixes_override) prm.fixes = opt.fixes;
  k::ImuUwbArm<double> f(arm, prm);
  f.reset(p_ua, q_ua, p_fa, q_fa);
  std::size_t ju = 0, jf = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double t = rec.imu_ua[i].t_s;
    if (i > 0) {
      // The latest fix that arrived since the previous tick (older ones of the same tick are
      // superseded).
      const V3* zu = nullptr;
      const V3* zf = nullptr;
      while (ju < out.uwb_ua.size() && out.uwb_ua[ju].t_s <= t + 1e-9)
        zu = &out.uwb_ua[ju++].p_nav_m;
      while (jf < out.uwb_fa.size() && out.uwb_fa[jf].t_s <= t + 1e-9)
        zf = &out.uwb_fa[jf++].p_nav_m;
      f.step(sample(rec.imu_ua[i]), sample(rec.imu_fa[i]), zu, zf);
    }
    out.t_s.push_back(t);
    out.p_ua_m.push_back(f.upper_arm().state().p_nav_m);
    out.p_fa_m.push_back(f.forearm().state().p_nav_m);
    out.q_nav_ua.push_back(f.upper_arm().state().q_nav_body);
    out.q_nav_fa.push_back(f.forearm().state().q_nav_body);
  }
  return true;
}

bool arm_rmse(const Recording& rec, const ArmEstimate& est, ArmRmse& out, std::string& error) {
  out = ArmRmse{};
  if (rec.reference.size() < 2) {
    error = "no reference.csv (or fewer than 2 rows): RMSE needs the reference";
    return false;
  }
  const auto& ref = rec.reference;
  double su[3] = {0, 0, 0}, sf[3] = {0, 0, 0};
  std::size_t j = 0;
  for (std::size_t i = 0; i < est.t_s.size(); ++i) {
    const double t = est.t_s[i];
    if (t < ref.front().t_s - 1e-9 || t > ref.back().t_s + 1e-9) continue;
    while (j + 1 < ref.size() && ref[j + 1].t_s < t) ++j;
    const std::size_t j1 = std::min(j + 1, ref.size() - 1);
    const double span = ref[j1].t_s - ref[j].t_s;
    const double a = span > 0 ? std::clamp((t - ref[j].t_s) / span, 0.0, 1.0) : 0.0;
    const V3 ru = ref[j].p_ua_m * (1 - a) + ref[j1].p_ua_m * a;
    const V3 rf = ref[j].p_fa_m * (1 - a) + ref[j1].p_fa_m * a;
    for (int c = 0; c < 3; ++c) {
      su[c] += std::pow(est.p_ua_m[i](c) - ru(c), 2);
      sf[c] += std::pow(est.p_fa_m[i](c) - rf(c), 2);
    }
    ++out.samples;
  }
  if (out.samples == 0) {
    error = "the estimate and the reference do not overlap in time";
    return false;
  }
  for (int c = 0; c < 3; ++c) {
    out.ua_cm[c] = 100.0 * std::sqrt(su[c] / static_cast<double>(out.samples));
    out.fa_cm[c] = 100.0 * std::sqrt(sf[c] / static_cast<double>(out.samples));
  }
  return true;
}

}  // namespace bracelet::hostsim::sim
