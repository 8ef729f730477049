// rac/controller.hpp: the robust adaptive task-space controller of eq. (38),
// implemented with the corrections of docs/errata.md (C1-C10):
//
//   e      = Xd - X,  Xdot = J qd (eq. 6) unless measured
//   Xdot_p = alpha e + Xd_dot                                   (eq. 11)
//   Z_x    = Xdot_p - Xdot                                       (eq. 12)
//   qd_p   = J^-1 Xdot_p                                         (eq. 14)
//   qdd_p  = J^-1 (alpha (Xd_dot - Xdot) + Xd_ddot - Jdot qd_p)  (eq. 15, errata C1)
//   Z_q    = qd_p - qd                                           (eq. 16)
//   tau    = M_k qdd_p + C_k qd_p + G_k + K Z_q + J^T e + u_a + u_r           (eq. 38)
//          = Ysl(q, qd, qd_p, qdd_p) theta_k + K Z_q + J^T e + u_a + u_r
//   u_a    = W P_hat,  W = Ysl(q, qd, qd_p, qdd_p) (default, errata C2)
//                      or Y(q, qd, qdd_hat) (printed eq. 26, qdd_hat a backward difference)
//   u_r    = rho Z_q / |Z_q| (eq. 36) or rho Z_q / max(|Z_q|, eps) (boundary layer, errata C6)
//   rho    = constant (Table 2) or xi_f0 + xi_f1 |qd| + xi_t (eq. 33, errata C5)
//   P_hat' = Gamma W^T Z_q (eq. 36 with Gamma, errata C4)
//
// The adaptive law is integrated at the controller rate by explicit Euler,
// P_hat[k+1] = P_hat[k] + dt Gamma W[k]^T Z_q[k], after u_a[k] = W[k] P_hat[k] is
// formed; the optional box projection clips P_hat[k+1] to [P_min, P_max].
//
// The same class runs the baselines of the comparison study (Law): they reuse the
// same measurements, sliding variables and status rules.
//
// The law itself is written once, for any arm: rac::Controller is the paper's
// interface (ControllerConfig, Measurement, Reference; rac/controller_config.hpp) to
// TaskController<TwoLinkModel, PlanarPosition> (rac/task/controller.hpp,
// rac/task/two_link_controller.hpp). It validates the two-link configuration (errors
// name ControllerConfig's fields), hands Measurement and Reference to the generic step
// as they are (their accessors are in rac/controller_config.hpp: nothing is copied), and
// fills the diagnostic V of eq. (28) when the true parameters are known
// (has_true_parameters).
#pragma once

#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>

#include "rac/controller_config.hpp"
#include "rac/dynamics.hpp"
#include "rac/path.hpp"
#include "rac/task/two_link_controller.hpp"

namespace rac {

/// Robust adaptive task-space controller (eq. 38) and its baselines on the paper's arm.
/// Construct with a validated config (throws std::invalid_argument); then call
/// step() once per period: noexcept, no allocation, never a non-finite torque.
class Controller {
 public:
  explicit Controller(const ControllerConfig& config = ControllerConfig{})
      : cfg_(validated(config)),
        gen_(TwoLinkModel(cfg_.known, cfg_.jacobian_lengths), two_link_task_config(cfg_, false)) {
    theta_k_ = theta(cfg_.known);
    theta_tilde0_ = cfg_.theta_true - theta_k_;
    check_derived();
    reset();
  }

  /// Restore the initial state (P_hat = P_hat0, filters cleared). No allocation.
  void reset() noexcept {
    gen_.reset();
  }

  /// One control period. Returns the output (valid until the next call).
  const ControlOutput& step(const Measurement& m, const Reference& r) noexcept {
    if (!cfg_.has_true_parameters) return gen_.step(m, r);  // the law alone: no V
    P_before_ = P_hat();
    return with_lyapunov(gen_.step(m, r));
  }

  /// The same period for a caller that already holds tq = trig(m.q) (the closed loop
  /// shares the plant's): saves one sin/cos pair per angle. Identical to step(m, r)
  /// when tq == trig(m.q); ignored on the fault path.
  const ControlOutput& step(const Measurement& m, const Reference& r, const Trig& tq) noexcept {
    if (!cfg_.has_true_parameters) return gen_.step(m, r, tq);
    P_before_ = P_hat();
    return with_lyapunov(gen_.step(m, r, tq));
  }

  /// eq. (28) with Gamma^-1: V = e'e/2 + Z_q' M Z_q / 2 + P_tilde' Gamma^-1 P_tilde / 2
  /// (the last term only for the adaptive laws); TaskController::lyapunov.
  double lyapunov(const Vec2& e, const Vec2& Z_q, const Mat2& M, const Vec5& P_tilde) const noexcept {
    return gen_.lyapunov(e, Z_q, M, P_tilde);
  }

  const ControlOutput& output() const noexcept { return gen_.output(); }
  const Vec5& P_hat() const noexcept { return gen_.P_hat(); }
  /// Overwrite the estimate (e.g. a warm start), validated as P_hat0 is by the
  /// constructor: finite, inside [P_min, P_max] with projection, and giving a finite
  /// gravity model theta_k + P. Throws std::invalid_argument (the estimate is kept).
  void set_P_hat(const Vec5& P) {
    if (!all_finite(P)) throw std::invalid_argument("Controller.set_P_hat: P_hat must be finite");
    if (cfg_.projection && !((P.array() >= cfg_.P_min.array()).all() && (P.array() <= cfg_.P_max.array()).all()))
      throw std::invalid_argument("Controller.set_P_hat: P_hat must lie inside [P_min, P_max] when projection is on");
    if (!all_finite(Vec5(theta_k_ + P)))
      throw std::invalid_argument("Controller.set_P_hat: theta_k + P_hat must be finite");
    gen_.set_P_hat(P);
  }
  const Vec5& theta_known() const noexcept { return theta_k_; }
  /// Estimated joint terms [b_1, b_2, F_v,1, F_v,2, F_c,1, F_c,2] (zero unless Gamma_joint > 0).
  const JointTerms& joint_terms() const noexcept { return gen_.joint_terms(); }
  /// The adaptive law of the extended parameter vector [P_hat; joint terms] (gain, Gram
  /// matrix of the filtered regressor, last prediction error); in use when
  /// uses_adaptive_law() (composite, joint terms, dead zone or leakage configured).
  const adaptation::CompositeLaw<2, 11>& adaptive_law() const noexcept { return gen_.adaptive_law(); }
  bool uses_adaptive_law() const noexcept { return gen_.uses_adaptive_law(); }
  /// Filtered regressor W_f and filtered torque of the composite law (2 x 11, [N m]).
  const adaptation::FilteredRegressor<2, 11>& filtered_model() const noexcept { return gen_.filtered_model(); }
  const ControllerConfig& config() const noexcept { return cfg_; }
  /// The generic controller that computes the law.
  const TwoLinkTaskController& task_controller() const noexcept { return gen_; }

 private:
  static ControllerConfig validated(const ControllerConfig& c) {
    c.validate();
    return c;
  }

  // V of eq. (28) from the true parameters, at the estimate the step used.
  const ControlOutput& with_lyapunov(const ControlOutput& o) noexcept {
    if (!status::is_fault(o.status))
      gen_.record_lyapunov(lyapunov(o.e, o.Z_q, mass_matrix(cfg_.theta_true, gen_.model().trig_state()),
                                    theta_tilde0_ - P_before_));
    return o;
  }

  // Quantities derived from a valid config must be finite too (a nominal arm of
  // lengths and masses 1e200 passes validate() but gives theta_k = Inf).
  void check_derived() const {
    auto need = [](bool ok, const char* what) {
      if (!ok) throw std::invalid_argument(std::string("ControllerConfig.") + what);
    };
    need(all_finite(theta_k_), "known gives a non-finite theta_k (eq. 45): lengths and masses too large");
    // M_k at cos q2 = +-1 and |G_k| <= th4 + th5: the model terms of every step.
    need(std::isfinite(theta_k_[0] + theta_k_[2] + 2.0 * std::abs(theta_k_[1])) &&
             std::isfinite(std::abs(theta_k_[3]) + std::abs(theta_k_[4])),
         "known gives a non-finite nominal M_k or G_k: lengths and masses too large");
    if (cfg_.adapts())
      need(all_finite(Mat5(cfg_.Gamma.llt().solve(Mat5::Identity()))), "Gamma gives a non-finite Gamma^-1 (ill-conditioned)");
    const double tf = cfg_.qdd_filter_time_constant;
    need(std::isfinite(tf > 0.0 ? cfg_.dt / (tf + cfg_.dt) : 1.0), "qdd_filter_time_constant gives a non-finite filter gain");
    need(all_finite(Vec5(theta_k_ + cfg_.P_hat0)), "P_hat0 gives a non-finite theta_k + P_hat0");
    if (cfg_.projection)
      need(all_finite(Vec5(theta_k_ + cfg_.P_min)) && all_finite(Vec5(theta_k_ + cfg_.P_max)),
           "P_min/P_max give a non-finite theta_k + P");
    if (cfg_.has_true_parameters)
      need(all_finite(theta_tilde0_), "theta_true - theta_k is not finite");
  }

  ControllerConfig cfg_;
  TwoLinkTaskController gen_;
  Vec5 theta_k_;
  Vec5 theta_tilde0_;  // theta_true - theta_k: P~ = theta_tilde0_ - P_hat (V; has_true_parameters)
  Vec5 P_before_ = Vec5::Zero();  // the estimate the step used (V; has_true_parameters)
};

}  // namespace rac
