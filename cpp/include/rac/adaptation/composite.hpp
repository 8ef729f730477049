// rac/adaptation/composite.hpp: composite adaptation (Slotine & Li, Automatica 25(4),
// 1989; "Applied Nonlinear Control", 1991, sec. 8.8 and 9.3): the gradient law driven by
// the tracking error plus the prediction error of the filtered torque model of
// rac/adaptation/filtered_regressor.hpp,
//
//   eps     = y_f - W_f P_hat                    (y_f = h * tau - W_f theta_k: the part of
//                                                  the filtered torque the estimate must explain)
//   m^2     = 1 + nu |W_f|_F^2                   (normalisation; nu = 0: none)
//   P_hat'  = Gamma (d(|s|) W^T s + kappa W_f^T eps / m^2 - l(|s|) (P_hat - P_0))
//   Gamma'  = lambda(t) Gamma - kappa Gamma W_f^T W_f Gamma / m^2,  i.e. d(Gamma^-1)/dt =
//             kappa W_f^T W_f / m^2 - lambda(t) Gamma^-1,
//             lambda(t) = lambda_0 (1 - |Gamma|_F / k_0)     (bounded-gain forgetting)
//             or Gamma' = 0                                  (constant gain)
//   G'      = W_f^T W_f                          (Gram matrix of the prediction regressor)
//
// then P_hat is clipped to the box. With V = s^T M s / 2 + P~^T Gamma^-1 P~ / 2 (plus
// the task term of eq. 28) the tracking parts cancel as in the gradient law and the
// prediction part adds -kappa |W_f P~|^2 / m^2 <= 0 (without unmodelled torque), so the
// estimate converges wherever the path excites: P~ -> 0 along the directions in which
// the Gram matrix G grows (its eigenvectors with large eigenvalues are the
// identifiable combinations; its condition number is the excitation metric of
// rac/adaptation/excitation.hpp). The bounded-gain forgetting keeps Gamma between
// bounds (0 < Gamma <= k_0 in norm) so that the law neither stops adapting nor winds up.
// With kappa = 0 and a constant gain this is the gradient law of gradient.hpp.
// Discretisation at the controller period dt: the tracking and leakage parts by explicit
// Euler (as the gradient law); the prediction part, linear in P_hat and stiff when
// dt kappa Gamma W_f^T W_f is not small, by backward Euler,
//     P_hat += dt k Gamma W_f^T S^-1 eps,  S = 1 + dt k W_f Gamma W_f^T,  k = kappa / m^2,
// which is stable for any gain; the gain by its exact information update
//     Gamma <- (Gamma^-1 + dt k W_f^T W_f)^-1 (1 + dt lambda(t))   (positive definite).
#pragma once

#include <algorithm>
#include <Eigen/Cholesky>
#include <cmath>
#include <stdexcept>
#include <string>

#include "rac/adaptation/gradient.hpp"

namespace rac {
namespace adaptation {

/// How the gain Gamma evolves in the composite law.
enum class GainUpdate : int {
  constant = 0,            ///< Gamma fixed at its configured value
  bounded_forgetting = 1,  ///< least-squares gain with bounded-gain forgetting
};

template <int N, int P>
class CompositeLaw {
 public:
  using VecP = ParamVec<P>;
  using MatP = ParamMat<P>;
  using MatNP = Eigen::Matrix<double, N, P>;
  using VecN = Eigen::Matrix<double, N, 1>;

  struct Config {
    MatP Gamma = MatP::Identity();  ///< initial (or constant) gain, symmetric positive semi-definite
    double prediction_gain = 1.0;   ///< kappa [1/(N m)^2 per unit drive]; 0 = gradient law
    double normalisation = 0.0;     ///< nu >= 0
    GainUpdate gain_update = GainUpdate::constant;
    double forgetting = 1.0;        ///< lambda_0 [1/s]
    double gain_bound = 1e3;        ///< k_0: bound on |Gamma|_F
    RobustModification modification;
    ParameterBox<P> box;
    VecP center = VecP::Zero();     ///< P_0 of the leakage

    void validate(const std::string& where) const {
      auto need = [&](bool ok, const char* name, const char* rule) {
        if (!ok) throw std::invalid_argument(where + name + " " + rule);
      };
      need(Gamma.allFinite(), "Gamma", "must be finite");
      need(std::isfinite(prediction_gain) && prediction_gain >= 0.0, "prediction_gain", "must be finite and >= 0");
      need(std::isfinite(normalisation) && normalisation >= 0.0, "prediction_normalisation", "must be finite and >= 0");
      const int g = static_cast<int>(gain_update);
      need(g == 0 || g == 1, "gain_update", "must be constant or bounded_forgetting");
      need(std::isfinite(forgetting) && forgetting >= 0.0, "forgetting", "must be finite and >= 0");
      need(std::isfinite(gain_bound) && gain_bound > 0.0, "gain_bound", "must be finite and > 0");
      if (gain_update == GainUpdate::bounded_forgetting)
        need(Gamma.norm() <= gain_bound, "gain_bound", "must be >= |Gamma|_F (the initial gain)");
      modification.validate(where);
      box.validate(where);
      need(center.allFinite(), "center", "must be finite");
    }
  };

  CompositeLaw() = default;
  explicit CompositeLaw(const Config& c) noexcept { configure(c); }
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

}  // namespace adaptation
}  // namespace rac
