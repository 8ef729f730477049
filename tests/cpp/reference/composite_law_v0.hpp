// tests/cpp/reference/composite_law_v0.hpp: the composite law's update as it was before
// issue 24 (rac/adaptation/composite.hpp at 2e15546, Eigen's default products: the
// 11 x 11 ones through its blocked GEMM/GEMV kernels, LDLT::solve on the 2 x 11
// right-hand side), kept as the computed reference that the new update is replayed
// against (tests/cpp/test_adaptation.cpp, and through two_link_controller_v0.hpp in
// tests/cpp/test_task_two_link.cpp: every step and the shipped closed loops). Test-only.
#pragma once

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>

#include "rac/adaptation/composite.hpp"

namespace rac_reference {

using rac::adaptation::GainUpdate;
using rac::adaptation::ParamMat;
using rac::adaptation::ParamVec;
using rac::adaptation::UpdateInfo;

template <int N, int P>
class CompositeLawV0 {
 public:
  using VecP = ParamVec<P>;
  using MatP = ParamMat<P>;
  using MatNP = Eigen::Matrix<double, N, P>;
  using VecN = Eigen::Matrix<double, N, 1>;

  using Config = typename rac::adaptation::CompositeLaw<N, P>::Config;  // the same configuration

  CompositeLawV0() = default;
  explicit CompositeLawV0(const Config& c) noexcept { configure(c); }
  void configure(const Config& c) noexcept {
    cfg_ = c;
    reset();
  }
  /// Gain back to its configured value, Gram matrix cleared.
  void reset() noexcept {
    Gamma_ = cfg_.Gamma;
    gram_.setZero();
    gram_time_ = 0.0;
    last_eps_.setZero();
  }

  /// One period. W, s: tracking regressor and variable; W_f, y_f: filtered regressor and
  /// the filtered torque less the known model's part. `freeze` skips everything.
  UpdateInfo update(VecP& P_hat, const MatNP& W, const VecN& s, const MatNP& W_f, const VecN& y_f, double dt,
                    bool freeze = false) noexcept {
    UpdateInfo info;
    last_eps_ = y_f - W_f * P_hat;
    if (freeze) {
      info.frozen = true;
      return info;
    }
    const double n = s.norm();
    const double d = cfg_.modification.dead_zone_factor(n);
    info.dead = d == 0.0 && cfg_.modification.dead_zone > 0.0;
    const double inv_m2 = 1.0 / (1.0 + cfg_.normalisation * W_f.squaredNorm());
    const double k = cfg_.prediction_gain * inv_m2;
    VecP r = W.transpose() * s;
    if (d != 1.0) r *= d;
    const double l = cfg_.modification.leak(n);
    if (l != 0.0) r -= l * (P_hat - cfg_.center);
    P_hat += dt * (Gamma_ * r);
    if (k != 0.0) {
      // Prediction part by backward Euler (it is linear in P_hat and stiff when Gamma
      // W_f^T W_f dt is large): P+ = P + dt k Gamma W_f^T S^-1 eps, S = 1 + dt k W_f Gamma W_f^T.
      const Eigen::Matrix<double, P, N> GWt = Gamma_ * W_f.transpose();
      Eigen::Matrix<double, N, N> S = (dt * k) * (W_f * GWt);
      S.diagonal().array() += 1.0;
      const Eigen::LDLT<Eigen::Matrix<double, N, N>> ldlt(S);
      const VecN eps_now = y_f - W_f * P_hat;
      P_hat.noalias() += (dt * k) * (GWt * ldlt.solve(eps_now));
      if (cfg_.gain_update == GainUpdate::bounded_forgetting) {
        // Information update Gamma+ = (Gamma^-1 + dt k W_f^T W_f)^-1 (matrix inversion
        // lemma: stays positive definite), then forgetting (1 + dt lambda(t)).
        Gamma_.noalias() -= (dt * k) * (GWt * ldlt.solve(GWt.transpose()));
        const double lam = cfg_.forgetting * std::max(0.0, 1.0 - Gamma_.norm() / cfg_.gain_bound);
        Gamma_ *= 1.0 + dt * lam;
        Gamma_ = (0.5 * (Gamma_ + Gamma_.transpose())).eval();
      }
    }
    info.projected = cfg_.box.clamp(P_hat);

    gram_.noalias() += dt * (W_f.transpose() * W_f);
    gram_time_ += dt;
    return info;
  }

  const MatP& gain() const noexcept { return Gamma_; }        ///< current Gamma
  const MatP& gram() const noexcept { return gram_; }         ///< integral of W_f^T W_f dt
  double gram_time() const noexcept { return gram_time_; }    ///< [s] integrated
  const VecN& prediction_error() const noexcept { return last_eps_; }  ///< eps of the last update [N m]
  const Config& config() const noexcept { return cfg_; }

 private:
  Config cfg_;
  MatP Gamma_ = MatP::Identity();
  MatP gram_ = MatP::Zero();
  double gram_time_ = 0.0;
  VecN last_eps_ = VecN::Zero();
};


}  // namespace rac_reference
