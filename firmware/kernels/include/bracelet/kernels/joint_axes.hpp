// The elbow's two axes estimated from the motion, never assumed: the flexion axis j1, fixed in the
// upper-arm unit's frame, and the pronation axis j2, fixed in the forearm unit's frame. Where they
// lie in the units' frames depends on how the units sit on the arm, on which way the person faces
// and on the carrying angle; the recording's conventions are not ours.
//
// Model (a two-degree-of-freedom joint, as Laidig et al. 2017 and Olsson et al. 2020 model the
// elbow): with the relative orientation M = C_ua^T C_fa of the two units,
//   M(t) = R(j1, flexion(t)) M0 R(j2, pronation(t)),
// so the relative angular rate in the upper-arm unit's frame, w_rel = M w_fa - w_ua, lies in the
// plane of j1 and M j2 (the gyroscope constraint of Olsson et al. 2020):
//   r = w_rel . (j1 x M j2) = -j1^T G j2 = 0,   G = [w_rel]x M,
// and the angle between the two axes is constant: j1^T M j2 = j1^T mean(M) j2 (the constraint
// ArmFusion applies). The axes are estimated from the rate form: it is exact without a constant
// and far less sensitive to the relative orientation's own error (a 2 deg error of M moves
// w_rel by 2 deg of |w_fa|, where the angle form has it against the few tenths the angles span).
// Each sample is weighted by 1 / (|w_fa|^2 + rate_floor^2), the variance that error gives it.
// With g = vec(G), r = vec(j1 j2^T)^T g: the axes minimise j^T S j, S the weighted second moment
// of g over the data (exponentially forgotten). The minimiser is found by alternating 3 x 3
// smallest-eigenvector problems for j1 and j2 (inverse iteration, warm-started), with priors:
//   - j1 perpendicular to the upper arm's long axis (within flexion_tilt_sigma_rad; its azimuth
//     about that axis, which depends on the facing and the mounting, is free);
//   - j2 along the forearm's long axis (within pronation_sigma_rad);
//   - axes given by the recording (arm.json elbow_axis_ua / pronation_axis_fa): a prior of
//     given_sigma_rad, not a truth.
// Identifiability. A pure hinge motion (no pronation) leaves j2 free (any forearm-fixed vector
// keeps its angle to j1), and the constraint then holds for any j2; a shoulder-only motion leaves
// both free. The axes' covariance (the Gauss-Newton information of the fit plus the priors, on the
// two tangent planes) says so; the constraint's use (ArmFusion::update_elbow) adds the axes'
// share g^T Sigma g to its variance and applies it only while j1 is known to flexion_known_rad and
// the fit's RMS residual stays below fit_rms_max_rad (a loose strap, a third degree of freedom).
// Pure: no heap, no I/O, no exceptions; the moments are kept normalised (bounded by 4) so the
// state stays in Q11.20's range.
#pragma once

#include <cstdint>

#include <Eigen/Core>

#include "bracelet/kernels/rotation.hpp"
#include "bracelet/kernels/scalar.hpp"

namespace bracelet::kernels {

template <typename T>
struct ElbowAxesParams {
  /// Time between add() calls [s]. Default 0.1 (the arm filter's 10 Hz window).
  T sample_period_s = T(0.1);
  /// Memory of the data: time constant of the exponential forgetting [s]. Default 60 s: a minute
  /// of motion, so that a strap that slips is relearnt within minutes.
  T memory_s = T(60);
  /// Correlation time of the orientation errors the data carry [s]: the information of the fit
  /// counts one independent sample per this much data. Default 3 s (the filter's attitude errors
  /// move with the motion's period of a few seconds).
  T correlation_s = T(3);
  /// Noise of the rate constraint per independent sample, relative to |w_fa| [rad]: the relative
  /// orientation's error plus a real elbow's departure from two fixed axes. Default 0.035 (2 deg).
  T constraint_sigma = T(0.035);
  /// Rate floor of the samples' weights [rad/s]: 1 / (|w_fa|^2 + floor^2). Default 0.2 (gyro
  /// noise and bias errors keep still samples from counting without bound).
  T rate_floor_rad_s = T(0.2);
  /// Prior of j1: perpendicular to the upper arm's long axis within this [rad]. Default 0.26 (15
  /// deg: the flexion axis is tilted by about half the carrying angle).
  T flexion_tilt_sigma_rad = T(0.26);
  /// Prior of j2: along the forearm's long axis within this [rad]. Default 0.35 (20 deg: the
  /// carrying angle, and the unit's own tilt on the forearm).
  T pronation_sigma_rad = T(0.35);
  /// Prior of given axes [rad]. Default 0.17 (10 deg: an axis measured on a person by eye).
  T given_sigma_rad = T(0.17);
  /// Weak prior on every direction so that the covariance stays finite [rad]. Default 3.
  T weak_sigma_rad = T(3);
  /// The constraint needs j1 known to this [rad] (the larger half-axis of its tangent
  /// covariance). Default 0.15 (9 deg; the axes' share of the constraint's variance covers the
  /// rest).
  T flexion_known_rad = T(0.15);
  /// ... and seen by the data alone to this [rad] (the larger half-axis from the data and the weak
  /// prior only). Default 0.3 (17 deg: a few seconds of elbow motion): given axes wait for the
  /// motion to have a say. (Learnt axes reach flexion_known_rad later than this.)
  T flexion_confirm_rad = T(0.3);
  /// The two-axis model fits while the weighted RMS of the rate constraint over the data stays
  /// below this [rad] (relative to |w_fa|). Default 0.07 (twice constraint_sigma).
  T fit_rms_max = T(0.07);
  /// add() calls between two solves. Default 10 (1 s at 10 Hz).
  int solve_every = 10;
  /// Inverse iterations per axis per solve. Default 2 (warm-started).
  int iterations = 2;
};

template <typename T>
using Mat9 = Eigen::Matrix<T, 9, 9>;
template <typename T>
using Vec9 = Eigen::Matrix<T, 9, 1>;
template <typename T>
using Mat4x4 = Eigen::Matrix<T, 4, 4>;
template <typename T>
using Mat32 = Eigen::Matrix<T, 3, 2>;

/// Two unit vectors spanning the plane perpendicular to the unit vector a.
template <typename T>
inline Mat32<T> tangent_basis(const Vec3<T>& a) {
  using std::abs;
  // The coordinate axis least aligned with a.
  Vec3<T> e = Vec3<T>::Zero();
  if (abs(a(0)) <= abs(a(1)) && abs(a(0)) <= abs(a(2))) {
    e(0) = T(1);
  } else if (abs(a(1)) <= abs(a(2))) {
    e(1) = T(1);
  } else {
    e(2) = T(1);
  }
  Vec3<T> b1 = a.cross(e);
  Vec3<T> u;
  if (!normalize_into(b1, u)) u = Vec3<T>(T(1), T(0), T(0));
  Mat32<T> b;
  b.col(0) = u;
  b.col(1) = a.cross(u);
  return b;
}

/// Inverse of a symmetric positive definite N x N matrix by Cholesky. False (out untouched) when
/// it is not positive definite or not finite.
template <typename T, int N>
inline bool spd_inverse(const Eigen::Matrix<T, N, N>& a, Eigen::Matrix<T, N, N>& out) {
  Eigen::Matrix<T, N, N> l = Eigen::Matrix<T, N, N>::Zero();
  for (int j = 0; j < N; ++j) {
    T d = a(j, j);
    for (int k = 0; k < j; ++k) d -= l(j, k) * l(j, k);
    if (!(d > T(0)) || !is_finite(d)) return false;
    l(j, j) = sqrt_of(d);
    for (int i = j + 1; i < N; ++i) {
      T s = a(i, j);
      for (int k = 0; k < j; ++k) s -= l(i, k) * l(j, k);
      l(i, j) = s / l(j, j);
    }
  }
  // L^-1 by forward substitution, then A^-1 = L^-T L^-1.
  Eigen::Matrix<T, N, N> li = Eigen::Matrix<T, N, N>::Zero();
  for (int j = 0; j < N; ++j) {
    li(j, j) = T(1) / l(j, j);
    for (int i = j + 1; i < N; ++i) {
      T s = T(0);
      for (int k = j; k < i; ++k) s -= l(i, k) * li(k, j);
      li(i, j) = s / l(i, i);
    }
  }
  const Eigen::Matrix<T, N, N> r = li.transpose() * li;
  if (!all_finite(r)) return false;
  out = r;
  return true;
}

/// What the estimator currently says.
template <typename T>
struct ElbowAxesStatus {
  /// j1 known to flexion_known_rad, and seen by the data alone to flexion_confirm_rad (given
  /// axes are a prior: the motion must confirm them before the constraint is used).
  bool known = false;
  bool fits = true;                 ///< the fit's RMS below fit_rms_max
  T flexion_sigma_rad = T(0);       ///< larger half-axis of j1's tangent covariance
  T flexion_data_sigma_rad = T(0);  ///< the same from the data alone (the weak prior only)
  T pronation_sigma_rad = T(0);     ///< the same for j2
  T fit_rms = T(0);                 ///< RMS of the constraint over the data
  std::uint32_t samples = 0;        ///< add() calls since reset
};

template <typename T>
class ElbowAxes {
 public:
  using Params = ElbowAxesParams<T>;

  explicit ElbowAxes(const Params& p = Params{}) : p_(p) {}

  const Params& params() const { return p_; }

  /// Starts over. long_axis_ua / long_axis_fa: the segments' long axes in the unit frames (unit
  /// vectors; from the mountings), the priors' references. j1_given / j2_given: the recording's
  /// axes (unit frames) or null.
  void reset(const Vec3<T>& long_axis_ua, const Vec3<T>& long_axis_fa,
             const Vec3<T>* j1_given = nullptr, const Vec3<T>* j2_given = nullptr) {
    l1_ = long_axis_ua;
    l2_ = long_axis_fa;
    has_j1_given_ = j1_given != nullptr;
    has_j2_given_ = j2_given != nullptr;
    if (has_j1_given_) j1_given_ = *j1_given;
    if (has_j2_given_) j2_given_ = *j2_given;
    // Start: j1 any direction perpendicular to the upper arm's axis, j2 along the forearm's.
    j1_ = has_j1_given_ ? j1_given_ : Vec3<T>(tangent_basis(l1_).col(0));
    j2_ = has_j2_given_ ? j2_given_ : l2_;
    mean_.setZero();
    cov_.setZero();
    weight_ = T(0);
    wsum_ = T(0);
    since_solve_ = 0;
    status_ = ElbowAxesStatus<T>{};
    axes_cov_.setZero();
    update_covariance();
  }

  /// One sample: the relative orientation M = C_ua^T C_fa (unit frames), the relative angular
  /// rate in the upper-arm unit's frame w_rel = M w_fa - w_ua [rad/s] and |w_fa|^2 [rad^2/s^2]
  /// (the sample's weight), all over the same short interval. Returns the sample's rate
  /// constraint with the current axes relative to its noise, |r| / (constraint_sigma sqrt(|w_fa|^2
  /// + floor^2)) [-]: the newest data's own consistency test (0 for an unusable sample).
  T add(const Mat3<T>& m_rel, const Vec3<T>& w_rel_ua_rad_s, T w_fa_sq) {
    if (!all_finite(m_rel) || !all_finite(w_rel_ua_rad_s) || !is_finite(w_fa_sq)) return T(0);
    Vec9<T> m, g;
    const Mat3<T> wx = skew(w_rel_ua_rad_s);
    const Mat3<T> gm = wx * m_rel;
    for (int a = 0; a < 3; ++a)
      for (int c = 0; c < 3; ++c) {
        m(3 * a + c) = m_rel(a, c);
        g(3 * a + c) = gm(a, c);
      }
    const T floor2 = p_.rate_floor_rad_s * p_.rate_floor_rad_s;
    const T w = T(1) / ((w_fa_sq > T(0) ? w_fa_sq : T(0)) + floor2);
    using std::abs;
    const T ratio = abs(j1_.dot(Vec3<T>(gm * j2_))) * sqrt_of(w) / p_.constraint_sigma;
    // Exponentially forgotten sums, kept as means (bounded): count W <- l W + 1 and weight
    // V <- l V + w; the mean M += (M - mean) / W, the weighted moment S += (w g g^T - S w) / V.
    const T lambda = forgetting();
    weight_ = weight_ * lambda + T(1);
    wsum_ = wsum_ * lambda + w;
    mean_ += (m - mean_) * (T(1) / weight_);
    const T beta = w / wsum_;
    for (int i = 0; i < 9; ++i)
      for (int j = i; j < 9; ++j) {
        const T v = cov_(i, j) + (g(i) * g(j) - cov_(i, j)) * beta;
        cov_(i, j) = v;
        cov_(j, i) = v;
      }
    if (status_.samples < 0xffffffffu) ++status_.samples;
    if (++since_solve_ >= p_.solve_every) {
      since_solve_ = 0;
      solve();
    }
    return ratio;
  }

  /// The constraint's value for a relative orientation: j1^T (M - mean M) j2, and its gradient on
  /// the axes' tangent parameters (g, for the axes' share g^T Sigma g of its variance).
  T constraint(const Mat3<T>& m_rel, Eigen::Matrix<T, 4, 1>* g = nullptr) const {
    const Mat3<T> a = m_rel - mean_matrix();
    if (g != nullptr) {
      const Mat32<T> b1 = tangent_basis(j1_), b2 = tangent_basis(j2_);
      g->template head<2>() = b1.transpose() * Vec3<T>(a * j2_);
      g->template tail<2>() = b2.transpose() * Vec3<T>(a.transpose() * j1_);
    }
    return j1_.dot(Vec3<T>(a * j2_));
  }

  /// j1^T mean(M) j2: the constraint's constant.
  T constant() const { return j1_.dot(Vec3<T>(mean_matrix() * j2_)); }

  /// The axes' share of the constraint's variance for a relative orientation.
  T axes_variance(const Mat3<T>& m_rel) const {
    Eigen::Matrix<T, 4, 1> g;
    constraint(m_rel, &g);
    return g.dot(Eigen::Matrix<T, 4, 1>(axes_cov_ * g));
  }

  const Vec3<T>& flexion_axis_ua() const { return j1_; }
  const Vec3<T>& pronation_axis_fa() const { return j2_; }
  /// Covariance of the axes on their tangent planes (tangent_basis of each) [rad^2].
  const Mat4x4<T>& axes_covariance() const { return axes_cov_; }
  const ElbowAxesStatus<T>& status() const { return status_; }
  /// The mean relative orientation (not a rotation: the mean of the data's matrices).
  Mat3<T> mean_matrix() const {
    Mat3<T> m;
    for (int a = 0; a < 3; ++a)
      for (int c = 0; c < 3; ++c) m(a, c) = mean_(3 * a + c);
    return m;
  }

  /// Solves for the axes now (add() does it every solve_every samples).
  void solve() {
    for (int it = 0; it < p_.iterations; ++it) {
      j1_ = smallest_eigenvector(axis_matrix(true), j1_);
      j2_ = smallest_eigenvector(axis_matrix(false), j2_);
    }
    update_covariance();
  }

 private:
  T forgetting() const {
    // exp(-dt / tau) by its series to second order (dt / tau is small): no transcendental.
    const T x = p_.memory_s > T(0) ? p_.sample_period_s / p_.memory_s : T(0);
    return T(1) - x + x * x * T(0.5);
  }

  /// The data's information scale: the weights of the independent samples, sum(w) dt / tau_c
  /// [s^2/rad^2]; at least 0.01 (the priors then dominate; it keeps the scaled priors in range).
  T effective_samples() const {
    const T n = wsum_ * (p_.sample_period_s / p_.correlation_s);
    return n > T(0.01) ? n : T(0.01);
  }

  /// S1(j2) (for_j1) or S2(j1): the data's quadratic form in one axis with the other held, in
  /// units of the per-sample constraint noise.
  Mat3<T> data_form(bool for_j1) const {
    Mat3<T> s = Mat3<T>::Zero();
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) {
        T acc = T(0);
        for (int c = 0; c < 3; ++c)
          for (int d = 0; d < 3; ++d) {
            // S1_ab = sum_cd C[(a,c),(b,d)] j2_c j2_d; S2_cd = sum_ab C[(a,c),(b,d)] j1_a j1_b.
            acc += for_j1 ? cov_(3 * a + c, 3 * b + d) * j2_(c) * j2_(d)
                          : cov_(3 * c + a, 3 * d + b) * j1_(c) * j1_(d);
          }
        s(a, b) = acc;
      }
    return s;
  }

  /// K_ad = sum_cb C[(a,c),(b,d)] j2_c j1_b: the cross term of the fit's information.
  Mat3<T> cross_form() const {
    Mat3<T> k = Mat3<T>::Zero();
    for (int a = 0; a < 3; ++a)
      for (int d = 0; d < 3; ++d) {
        T acc = T(0);
        for (int c = 0; c < 3; ++c)
          for (int b = 0; b < 3; ++b) acc += cov_(3 * a + c, 3 * b + d) * j2_(c) * j1_(b);
        k(a, d) = acc;
      }
    return k;
  }

  /// The prior's quadratic form of one axis [1/rad^2], scaled like the data's (times the noise
  /// variance over the independent samples), so that both stay of order one.
  Mat3<T> prior_form(bool for_j1) const {
    const T scale = p_.constraint_sigma * p_.constraint_sigma / effective_samples();
    const T weak = T(1) / (p_.weak_sigma_rad * p_.weak_sigma_rad);
    Mat3<T> f = Mat3<T>::Identity() * weak;
    if (for_j1) {
      f += l1_ * l1_.transpose() / (p_.flexion_tilt_sigma_rad * p_.flexion_tilt_sigma_rad);
      if (has_j1_given_)
        f += (Mat3<T>::Identity() - j1_given_ * j1_given_.transpose()) /
             (p_.given_sigma_rad * p_.given_sigma_rad);
    } else {
      f += (Mat3<T>::Identity() - l2_ * l2_.transpose()) /
           (p_.pronation_sigma_rad * p_.pronation_sigma_rad);
      if (has_j2_given_)
        f += (Mat3<T>::Identity() - j2_given_ * j2_given_.transpose()) /
             (p_.given_sigma_rad * p_.given_sigma_rad);
    }
    return Mat3<T>(f * scale);
  }

  Mat3<T> axis_matrix(bool for_j1) const { return Mat3<T>(data_form(for_j1) + prior_form(for_j1)); }

  /// Inverse iteration towards the smallest eigenvector of the symmetric positive semi-definite
  /// a, from x0 (kept where a does not tell): x <- adj(a + mu I) x, normalised (the adjugate
  /// avoids dividing by a small determinant; mu keeps it regular).
  Vec3<T> smallest_eigenvector(const Mat3<T>& a, const Vec3<T>& x0) const {
    const T tr = a(0, 0) + a(1, 1) + a(2, 2);
    if (!(tr > T(0)) || !is_finite(tr)) return x0;
    Mat3<T> s = a / tr + Mat3<T>::Identity() * T(1e-4);
    Mat3<T> adj;
    adj(0, 0) = s(1, 1) * s(2, 2) - s(1, 2) * s(2, 1);
    adj(0, 1) = s(0, 2) * s(2, 1) - s(0, 1) * s(2, 2);
    adj(0, 2) = s(0, 1) * s(1, 2) - s(0, 2) * s(1, 1);
    adj(1, 0) = s(1, 2) * s(2, 0) - s(1, 0) * s(2, 2);
    adj(1, 1) = s(0, 0) * s(2, 2) - s(0, 2) * s(2, 0);
    adj(1, 2) = s(0, 2) * s(1, 0) - s(0, 0) * s(1, 2);
    adj(2, 0) = s(1, 0) * s(2, 1) - s(1, 1) * s(2, 0);
    adj(2, 1) = s(0, 1) * s(2, 0) - s(0, 0) * s(2, 1);
    adj(2, 2) = s(0, 0) * s(1, 1) - s(0, 1) * s(1, 0);
    Vec3<T> x = x0;
    for (int i = 0; i < 3; ++i) {
      Vec3<T> y;
      if (!normalize_into(Vec3<T>(adj * x), y)) return x0;
      x = y;
    }
    return x.dot(x0) < T(0) ? Vec3<T>(-x) : x;
  }

  void update_covariance() {
    const Mat32<T> b1 = tangent_basis(j1_), b2 = tangent_basis(j2_);
    // Information on the tangent parameters (d1, d2), in units of n / sigma^2: the fit's
    // Gauss-Newton matrix of r_t = j1^T A_t j2 plus the priors.
    Mat4x4<T> info;
    info.template block<2, 2>(0, 0) = b1.transpose() * axis_matrix(true) * b1;
    info.template block<2, 2>(2, 2) = b2.transpose() * axis_matrix(false) * b2;
    const Eigen::Matrix<T, 2, 2> x = b1.transpose() * cross_form() * b2;
    info.template block<2, 2>(0, 2) = x;
    info.template block<2, 2>(2, 0) = x.transpose();
    Mat4x4<T> inv;
    const T scale = p_.constraint_sigma * p_.constraint_sigma / effective_samples();
    const T big = T(1) / (p_.weak_sigma_rad * p_.weak_sigma_rad);
    if (spd_inverse<T, 4>(Mat4x4<T>((info + info.transpose()) * T(0.5)), inv)) {
      axes_cov_ = inv * scale;
    } else {
      axes_cov_ = Mat4x4<T>::Identity() * (T(1) / big);
    }
    // The larger half-axis of each 2 x 2 block: (a + d)/2 + sqrt(((a - d)/2)^2 + b^2).
    auto half_axis = [](T a, T b, T d) {
      const T h = (a - d) * T(0.5);
      return sqrt_of((a + d) * T(0.5) + sqrt_of(h * h + b * b));
    };
    status_.flexion_sigma_rad = half_axis(axes_cov_(0, 0), axes_cov_(0, 1), axes_cov_(1, 1));
    // The data alone on j1 (with the weak prior to keep it finite): the inverse of the 2 x 2
    // block's smaller eigenvalue, (a + d)/2 - sqrt(((a - d)/2)^2 + b^2).
    const Eigen::Matrix<T, 2, 2> dj = b1.transpose() * data_form(true) * b1;
    const T weak = T(1) / (p_.weak_sigma_rad * p_.weak_sigma_rad) * scale;
    const T ha = (dj(0, 0) - dj(1, 1)) * T(0.5);
    const T lmin = (dj(0, 0) + dj(1, 1)) * T(0.5) - sqrt_of(ha * ha + dj(0, 1) * dj(0, 1)) + weak;
    status_.flexion_data_sigma_rad = lmin > T(0) ? sqrt_of(scale / lmin) : p_.weak_sigma_rad;
    status_.pronation_sigma_rad = half_axis(axes_cov_(2, 2), axes_cov_(2, 3), axes_cov_(3, 3));
    // The RMS of the rate constraint relative to its noise scale sqrt(|w_fa|^2 + floor^2):
    // mean(w r^2) = (sum w r^2 / sum w) (sum w / count).
    const T r2 = j1_.dot(Vec3<T>(data_form(true) * j1_));
    const T mean_w = weight_ > T(0) ? wsum_ / weight_ : T(1);
    const T rel2 = r2 * mean_w;
    status_.fit_rms = rel2 > T(0) ? sqrt_of(rel2) : T(0);
    status_.known = status_.flexion_sigma_rad < p_.flexion_known_rad &&
                    status_.flexion_data_sigma_rad < p_.flexion_confirm_rad;
    status_.fits = status_.fit_rms < p_.fit_rms_max;
  }

  Params p_;
  Vec3<T> l1_ = Vec3<T>(T(0), T(0), T(1)), l2_ = Vec3<T>(T(0), T(0), T(1));
  Vec3<T> j1_ = Vec3<T>(T(1), T(0), T(0)), j2_ = Vec3<T>(T(0), T(0), T(1));
  Vec3<T> j1_given_ = Vec3<T>::Zero(), j2_given_ = Vec3<T>::Zero();
  bool has_j1_given_ = false, has_j2_given_ = false;
  Vec9<T> mean_ = Vec9<T>::Zero();
  Mat9<T> cov_ = Mat9<T>::Zero();  ///< weighted second moment of vec([w_rel]x M)
  T weight_ = T(0);                ///< forgotten count of samples
  T wsum_ = T(0);                  ///< forgotten sum of their weights [s^2/rad^2]
  int since_solve_ = 0;
  Mat4x4<T> axes_cov_ = Mat4x4<T>::Zero();
  ElbowAxesStatus<T> status_;
};

}  // namespace bracelet::kernels
