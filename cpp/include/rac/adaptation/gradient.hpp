// rac/adaptation/gradient.hpp: the paper's gradient adaptive law (eq. 36 with a gain
// matrix, docs/errata.md C4), for any regressor size N x P, with the robust modifications and
// the box of rac/adaptation/modifications.hpp:
//
//   P_hat' = Gamma (d(|s|) W^T s - l(|s|) (P_hat - P_0)),   then  P_hat <- clip(P_hat, lo, hi)
//
// W the N x P regressor of the tracking law (Slotine-Li: W = Ysl(q, qd, qd_p, qdd_p)),
// s the N-vector that drives it (Z_q), d the dead-zone factor, l the leakage.
// Integrated by explicit Euler at the controller period: P_hat[k+1] = P_hat[k] + dt P_hat'[k].
// With no modification and Gamma diagonal the arithmetic is exactly the one the
// controller has always done (Gamma_ii (W^T s)_i, then + dt), so the paper's runs are
// unchanged to the last bit.
#pragma once

#include <Eigen/Cholesky>

#include "rac/adaptation/modifications.hpp"

namespace rac {
namespace adaptation {

/// Flags of one estimator update.
struct UpdateInfo {
  bool projected = false;  ///< the box clipped the estimate
  bool frozen = false;     ///< the caller asked for no update (e.g. torque saturated)
  bool dead = false;       ///< the dead zone removed the tracking drive entirely
};

/// Gradient law with robust modifications and box. Configure once, then update().
template <int N, int P>
class GradientLaw {
 public:
  using VecP = ParamVec<P>;
  using MatP = ParamMat<P>;
  using MatNP = Eigen::Matrix<double, N, P>;
  using VecN = Eigen::Matrix<double, N, 1>;

  struct Config {
    MatP Gamma = MatP::Identity();  ///< symmetric positive semi-definite gain (a zero row freezes that parameter)
    RobustModification modification;
    ParameterBox<P> box;
    VecP center = VecP::Zero();     ///< P_0 of the leakage
  };

  GradientLaw() = default;
  explicit GradientLaw(const Config& c) noexcept { configure(c); }
  void configure(const Config& c) noexcept {
    cfg_ = c;
    diagonal_ = c.Gamma.isDiagonal(0.0);
    diag_ = c.Gamma.diagonal();
  }

  /// Gamma v (diagonal fast path).
  VecP gamma_times(const VecP& v) const noexcept {
    if (diagonal_) return diag_.cwiseProduct(v);
    return cfg_.Gamma * v;
  }

  /// The drive d(|s|) W^T s - l(|s|) (P_hat - P_0) of the law (before Gamma).
  VecP drive(const VecP& P_hat, const MatNP& W, const VecN& s, UpdateInfo& info) const noexcept {
    const double n = s.norm();
    const double d = cfg_.modification.dead_zone_factor(n);
    info.dead = d == 0.0 && cfg_.modification.dead_zone > 0.0;
    VecP r = W.transpose() * s;
    if (d != 1.0) r *= d;
    const double l = cfg_.modification.leak(n);
    if (l != 0.0) r -= l * (P_hat - cfg_.center);
    return r;
  }

  /// P_hat <- clip(P_hat + dt Gamma drive); no change when `freeze`.
  UpdateInfo update(VecP& P_hat, const MatNP& W, const VecN& s, double dt, bool freeze = false) const noexcept {
    UpdateInfo info;
    if (freeze) {
      info.frozen = true;
      return info;
    }
    const VecP rate = gamma_times(drive(P_hat, W, s, info));
    P_hat += dt * rate;
    info.projected = cfg_.box.clamp(P_hat);
    return info;
  }

  const Config& config() const noexcept { return cfg_; }

 private:
  Config cfg_;
  bool diagonal_ = true;
  VecP diag_ = VecP::Ones();
};

}  // namespace adaptation
}  // namespace rac
