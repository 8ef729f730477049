// rac/adaptation/options.hpp: the adaptive-law options that the two-link configuration
// (rac::ControllerConfig) and the generic one (rac::TaskControllerConfig) share field for
// field, declared once (LawOptions, the base of both) with their rules
// (validate_law_options): the regressor form, the estimator and the composite law
// (composite.hpp), its robust modifications (modifications.hpp), the joint terms, and
// that composite adaptation and joint terms need the Slotine-Li regressor. Each config's
// validate() calls the rules with its own `need(ok, field, rule)` (which prefixes its name),
// as it does those of the gains and limits they share (validate_gains).
#pragma once

#include <cmath>
#include <type_traits>

#include <Eigen/Cholesky>

#include "rac/adaptation/composite.hpp"
#include "rac/joint_count.hpp"
#include "rac/law.hpp"
#include "rac/types.hpp"

namespace rac {
namespace adaptation {

/// The adaptive-law options of a configuration. JointVec holds the joint terms in the
/// order [b_1 .. b_N, F_v,1 .. F_v,N, F_c,1 .. F_c,N] (fixed size: its defaults; run-time
/// size: empty until the configuration sizes its joints).
template <class JointVec>
struct LawOptions {
  RegressorForm regressor = RegressorForm::slotine_li;
  double qdd_filter_time_constant = 0.0;    ///< low-pass of qdd_hat (acceleration form) [s]; 0 = none
  Estimator estimator = Estimator::gradient;
  double prediction_bandwidth = 20.0;       ///< composite: lambda of the filtered torque model [rad/s]
  double prediction_gain = 1.0;             ///< composite: kappa, weight of W_f^T eps against W^T Z_q
  double prediction_normalisation = 0.0;    ///< composite: nu of m^2 = 1 + nu |W_f|^2
  GainUpdate gain_update = GainUpdate::constant;  ///< composite: Gamma constant or bounded-gain forgetting
  double forgetting = 1.0;                  ///< lambda_0 of bounded-gain forgetting [1/s]
  double gain_bound = 1e4;                  ///< k_0: |Gamma|_F stays below it
  double dead_zone = 0.0;                   ///< no tracking-driven adaptation while |Z_q| <= dead_zone [rad/s]
  Leakage leakage = Leakage::none;          ///< sigma- or e-modification towards P_hat0
  double leakage_gain = 0.0;                ///< sigma [1/s] or e-modification gain [s/rad]
  JointVec Gamma_joint = zero_or_empty<JointVec>();        ///< gains of the joint terms (0 = not estimated)
  JointVec joint_max = constant_or_empty<JointVec>(10.0);  ///< with projection: |b| <= max, 0 <= F_v, F_c <= max
  double coulomb_velocity = 0.05;           ///< F_c column uses tanh(qd / coulomb_velocity) [rad/s]
  /// composite: joint i's prediction row only while |qd_i| >= it (rac/task/controller.hpp) [rad/s]; 0 = off
  double prediction_gate_velocity = 0.0;

  LawOptions() = default;
  /// The same options over another joint-vector type (Eigen's sizes convert; the
  /// target's bounds must hold the source's size).
  template <class Other>
  explicit LawOptions(const LawOptions<Other>& o)
      : regressor(o.regressor), qdd_filter_time_constant(o.qdd_filter_time_constant), estimator(o.estimator),
        prediction_bandwidth(o.prediction_bandwidth), prediction_gain(o.prediction_gain),
        prediction_normalisation(o.prediction_normalisation), gain_update(o.gain_update), forgetting(o.forgetting),
        gain_bound(o.gain_bound), dead_zone(o.dead_zone), leakage(o.leakage), leakage_gain(o.leakage_gain),
        Gamma_joint(o.Gamma_joint), joint_max(o.joint_max), coulomb_velocity(o.coulomb_velocity),
        prediction_gate_velocity(o.prediction_gate_velocity) {}

  /// This part of a configuration (to copy it into another's).
  const LawOptions& law_options() const noexcept { return *this; }
  LawOptions& law_options() noexcept { return *this; }
};

/// Config: a LawOptions with dt and adapts() (the two configurations). Need: callable
/// need(bool ok, field, rule) that throws std::invalid_argument naming the field.
template <class Config, class Need>
void validate_law_options(const Config& c, const Need& need) {
  const int rf = static_cast<int>(c.regressor);
  need(rf == 0 || rf == 1, "regressor", "must be slotine_li or acceleration");
  need(std::isfinite(c.qdd_filter_time_constant) && c.qdd_filter_time_constant >= 0.0, "qdd_filter_time_constant",
       "must be finite and >= 0");
  const int es = static_cast<int>(c.estimator);
  need(es == 0 || es == 1, "estimator", "must be gradient or composite");
  const bool dt_ok = std::isfinite(c.dt) && c.dt > 0.0 && c.dt <= 1.0;  // dt itself is checked (and named) by the caller
  need(std::isfinite(c.prediction_bandwidth) && c.prediction_bandwidth > 0.0 &&
           (!dt_ok || c.prediction_bandwidth * c.dt < 1.0),
       "prediction_bandwidth", "must be finite, > 0 and < 1 / dt");
  need(std::isfinite(c.prediction_gain) && c.prediction_gain >= 0.0, "prediction_gain", "must be finite and >= 0");
  need(std::isfinite(c.prediction_normalisation) && c.prediction_normalisation >= 0.0, "prediction_normalisation",
       "must be finite and >= 0");
  const int gu = static_cast<int>(c.gain_update);
  need(gu == 0 || gu == 1, "gain_update", "must be constant or bounded_forgetting");
  need(std::isfinite(c.forgetting) && c.forgetting >= 0.0, "forgetting", "must be finite and >= 0");
  need(std::isfinite(c.gain_bound) && c.gain_bound > 0.0, "gain_bound", "must be finite and > 0");
  need(std::isfinite(c.dead_zone) && c.dead_zone >= 0.0, "dead_zone", "must be finite and >= 0");
  const int lk = static_cast<int>(c.leakage);
  need(lk >= 0 && lk <= 2, "leakage", "must be none, sigma or e_modification");
  need(std::isfinite(c.leakage_gain) && c.leakage_gain >= 0.0, "leakage_gain", "must be finite and >= 0");
  need(all_finite(c.Gamma_joint) && (c.Gamma_joint.array() >= 0.0).all(), "Gamma_joint", "must be finite and >= 0");
  need(all_finite(c.joint_max) && (c.joint_max.array() >= 0.0).all(), "joint_max", "must be finite and >= 0");
  need(std::isfinite(c.coulomb_velocity) && c.coulomb_velocity > 0.0, "coulomb_velocity", "must be finite and > 0");
  need(std::isfinite(c.prediction_gate_velocity) && c.prediction_gate_velocity >= 0.0, "prediction_gate_velocity",
       "must be finite and >= 0");
  if (c.adapts() && (c.estimator == Estimator::composite || (c.Gamma_joint.array() != 0.0).any()))
    need(c.regressor == RegressorForm::slotine_li, "estimator",
         "composite adaptation and joint terms need regressor = slotine_li");
}

/// The rules of the gains and limits both configurations share (eqs. 11, 33 and 36, the
/// torque limit, the period, the damped inverse, the input range, pd_gravity), written once.
/// Config: law, alpha, K, rho_mode, robust_mode, rho, xi_f0, xi_f1, xi_t, boundary_layer,
/// Gamma, P_hat0, P_min, P_max, projection, tau_max, dt, damping, input_limit, Kp, Kd and
/// adapts(); its sizes are checked by the caller first. Need: as validate_law_options.
template <class Config, class Need>
void validate_gains(const Config& c, const Need& need) {
  const int lw = static_cast<int>(c.law);
  need(lw >= 0 && lw <= 4, "law", "must be one of proposed, computed_torque, adaptive, robust, pd_gravity");
  need(std::isfinite(c.alpha) && c.alpha > 0.0, "alpha", "must be finite and > 0");
  need(all_finite(c.K) && (c.K.array() > 0.0).all(), "K", "must be finite and > 0 per joint");
  const int rm = static_cast<int>(c.rho_mode), bm = static_cast<int>(c.robust_mode);
  need(rm == 0 || rm == 1, "rho_mode", "must be constant or bound");
  need(bm == 0 || bm == 1, "robust_mode", "must be discontinuous or boundary_layer");
  need(std::isfinite(c.rho) && c.rho >= 0.0, "rho", "must be finite and >= 0");
  need(std::isfinite(c.xi_f0) && c.xi_f0 >= 0.0, "xi_f0", "must be finite and >= 0");
  need(std::isfinite(c.xi_f1) && c.xi_f1 >= 0.0, "xi_f1", "must be finite and >= 0");
  need(std::isfinite(c.xi_t) && c.xi_t >= 0.0, "xi_t", "must be finite and >= 0");
  need(std::isfinite(c.boundary_layer) && c.boundary_layer > 0.0, "boundary_layer", "must be finite and > 0");
  need(all_finite(c.Gamma), "Gamma", "must be finite");
  if (c.adapts() && c.Gamma.size() > 0) {
    need((c.Gamma - c.Gamma.transpose()).cwiseAbs().maxCoeff() <= 1e-12 * (1.0 + c.Gamma.cwiseAbs().maxCoeff()),
         "Gamma", "must be symmetric");
    Eigen::LLT<std::decay_t<decltype(c.Gamma)>> llt(c.Gamma);
    need(llt.info() == Eigen::Success, "Gamma", "must be positive definite");
  }
  need(all_finite(c.P_hat0), "P_hat0", "must be finite");
  need(all_finite(c.P_min) && all_finite(c.P_max) && (c.P_min.array() <= c.P_max.array()).all(), "P_min/P_max",
       "must be finite with P_min <= P_max");
  if (c.projection)
    need((c.P_hat0.array() >= c.P_min.array()).all() && (c.P_hat0.array() <= c.P_max.array()).all(), "P_hat0",
         "must lie inside [P_min, P_max] when projection is on");
  need(all_finite(c.tau_max) && (c.tau_max.array() > 0.0).all(), "tau_max", "must be finite and > 0");
  need(std::isfinite(c.dt) && c.dt > 0.0 && c.dt <= 1.0, "dt", "must be finite, > 0 and <= 1 s");
  need(std::isfinite(c.damping) && c.damping > 0.0, "damping", "must be finite and > 0");
  need(std::isfinite(c.input_limit) && c.input_limit > 0.0, "input_limit", "must be finite and > 0");
  need(all_finite(c.Kp) && (c.Kp.array() >= 0.0).all(), "Kp", "must be finite and >= 0");
  need(all_finite(c.Kd) && (c.Kd.array() >= 0.0).all(), "Kd", "must be finite and >= 0");
}

}  // namespace adaptation
}  // namespace rac
