// Offline Rauch-Tung-Striebel smoother over ArmFusion's model (arm_fusion.hpp), for recorded data.
//
// The forward filter leaves one record per tick: the prior (after propagate(), before the tick's
// updates) and the posterior nominal state and covariance, and the blocks of F used to get from
// the previous posterior to this prior. Backwards, in the error state of the filter:
//   G_k   = P_k+ F_k+1^T (P_k+1-)^-1
//   dx_k  = G_k (x_k+1^s (-) x_k+1-)              x_k^s = x_k+ (+) dx_k
//   P_k^s = P_k+ + G_k (P_k+1^s - P_k+1-) G_k^T
// (-) / (+) are fusion_boxminus / fusion_boxplus (attitude errors in the nav frame). The inverse
// is an LDLT solve; a zero-variance direction (e.g. range biases not estimated) has a zero pivot
// and gets no smoothing gain. The caller owns the arrays (no heap here); 2 x 35 x 35 scalars per
// tick. Double and float only (the filter itself is not usable in fixed point).
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "bracelet/kernels/arm_fusion.hpp"

namespace bracelet::kernels {

template <typename T>
struct ArmFusionRecord {
  ArmFusionNominal<T> x_prior, x_post;
  FusionMat<T> P_prior, P_post;
  ArmFusionTransition<T> F;  ///< previous posterior -> this prior
};

/// F P for F = I + G (G: dth rows, db and dk columns).
template <typename T>
inline FusionMat<T> fusion_apply_transition(const ArmFusionTransition<T>& f,
                                            const FusionMat<T>& P) {
  using I = ArmFusionIdx;
  FusionMat<T> out = P;
  out.template middleRows<3>(I::kAttUa) +=
      f.F_att_bias_ua * P.template middleRows<3>(I::kBiasUa) +
      f.F_att_scale_ua * P.template middleRows<3>(I::kGyrScaleUa);
  out.template middleRows<3>(I::kAttFa) +=
      f.F_att_bias_fa * P.template middleRows<3>(I::kBiasFa) +
      f.F_att_scale_fa * P.template middleRows<3>(I::kGyrScaleFa);
  return out;
}

/// Smooths n records; x_smooth[k] receives the smoothed nominal state of tick k and, when
/// P_smooth_diag is not null, P_smooth_diag[k] the diagonal of its covariance. Returns false (and
/// writes the filtered states) when n < 1 or a result is not finite.
template <typename T>
inline bool arm_fusion_rts(const ArmFusionRecord<T>* rec, int n, ArmFusionNominal<T>* x_smooth,
                           FusionVec<T>* P_smooth_diag = nullptr) {
  static_assert(!fx::is_fixed_v<T>, "arm_fusion_rts: double or float");
  if (n < 1) return false;
  for (int k = 0; k < n; ++k) x_smooth[k] = rec[k].x_post;
  if (P_smooth_diag != nullptr) {
    for (int k = 0; k < n; ++k) P_smooth_diag[k] = rec[k].P_post.diagonal();
  }
  FusionMat<T> P_next_s = rec[n - 1].P_post;
  for (int k = n - 2; k >= 0; --k) {
    const ArmFusionRecord<T>& r = rec[k];
    const ArmFusionRecord<T>& r1 = rec[k + 1];
    // G^T = (P_k+1-)^-1 F P_k+  (P_k+1- symmetric).
    const Eigen::LDLT<FusionMat<T>> ldlt(r1.P_prior);
    if (ldlt.info() != Eigen::Success) return false;
    const FusionMat<T> Gt = ldlt.solve(fusion_apply_transition(r1.F, r.P_post));
    const FusionMat<T> G = Gt.transpose();
    const FusionVec<T> e = fusion_boxminus(x_smooth[k + 1], r1.x_prior);
    const FusionVec<T> dx = G * e;
    const FusionMat<T> P_s = r.P_post + G * (P_next_s - r1.P_prior) * Gt;
    if (!all_finite(dx) || !all_finite(P_s)) {
      for (int j = 0; j < n; ++j) x_smooth[j] = rec[j].x_post;
      return false;
    }
    x_smooth[k] = fusion_boxplus(r.x_post, dx);
    P_next_s = (P_s + P_s.transpose()) * T(0.5);
    if (P_smooth_diag != nullptr) P_smooth_diag[k] = P_next_s.diagonal();
  }
  return true;
}

}  // namespace bracelet::kernels
