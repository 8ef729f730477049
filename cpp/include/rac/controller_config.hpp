// rac/controller_config.hpp: the paper's two-link controller as its users configure
// and call it: ControllerConfig (Table 2 defaults, the corrections of docs/errata.md),
// Measurement, ControlOutput. rac::Controller (rac/controller.hpp) validates the
// configuration and runs it on the generic law of rac/task/controller.hpp.
#pragma once

#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>

#include "rac/adaptation/composite.hpp"
#include "rac/adaptation/options.hpp"
#include "rac/arm_parameters.hpp"
#include "rac/fault_policy.hpp"
#include "rac/law.hpp"
#include "rac/path.hpp"
#include "rac/task/task_types.hpp"
#include "rac/types.hpp"

namespace rac {

/// Joint-level terms the adaptive part may also estimate (columns appended to W):
/// a constant torque b_i, viscous F_v,i and Coulomb F_c,i per joint, the structure of
/// the unstructured terms of eq. (23). Order of Gamma_joint, joint_max, joint_terms():
/// [b_1, b_2, F_v,1, F_v,2, F_c,1, F_c,2].
using JointTerms = Eigen::Matrix<double, 6, 1>;

/// Everything the controller needs, validated once by Controller's constructor.
/// Defaults are Table 2 with the corrected equations (the `paper` scenario).
struct ControllerConfig : adaptation::LawOptions<JointTerms> {
  Law law = Law::proposed;
  ArmParameters known = table2_known_arm();  ///< nominal model M_k, C_k, G_k (Table 2)
  Vec2 jacobian_lengths = Vec2(1.0, 1.0);    ///< l1, l2 used for J and Jdot (true: 1, 1; nominal: 0.9, 0.9)
  double alpha = 0.4;                        ///< eq. (11) [1/s]
  Vec2 K = Vec2(100.0, 100.0);               ///< gain on Z_q per joint [N m s/rad]
  RhoMode rho_mode = RhoMode::constant;
  double rho = 30.0;                         ///< constant robust gain [N m]
  double xi_f0 = 0.0, xi_f1 = 0.0, xi_t = 0.0;  ///< eq. (33) bounds
  RobustMode robust_mode = RobustMode::discontinuous;
  double boundary_layer = 0.01;              ///< eps of the boundary layer [rad/s]
  Mat5 Gamma = Mat5::Identity();             ///< adaptation gain, symmetric positive definite
  Vec5 P_hat0 = Vec5::Zero();                ///< initial estimate of P = theta - theta_k
  bool projection = false;                   ///< clip P_hat to [P_min, P_max] after each update
  Vec5 P_min = Vec5::Constant(-1e3);
  Vec5 P_max = Vec5::Constant(1e3);
  // The adaptive law beyond the gradient step (regressor form, estimator, composite law,
  // modifications, joint terms): the base adaptation::LawOptions (rac/adaptation/options.hpp,
  // docs/adaptation.md), shared with TaskControllerConfig.
  bool torque_limit = false;                 ///< clip tau to [-tau_max, tau_max]
  Vec2 tau_max = Vec2(1e3, 1e3);             ///< [N m]
  bool freeze_adaptation_when_saturated = false;  ///< skip the P_hat update on saturated samples
  double dt = 1e-3;                          ///< controller period [s]
  double singular_det = 0.05;                ///< |det J| [m^2] below which the damped inverse is used
  double damping = 0.05;                     ///< damping lambda at det J = 0 [m]
  double input_limit = 1e6;                  ///< any |input| above this is a range fault
  // ---- fault response (rac/fault_policy.hpp, docs/faults.md) ----
  FaultPolicy fault_policy = FaultPolicy::gravity;  ///< safe torque of a faulted step
  Vec2 fault_damping = Vec2(2.0, 2.0);       ///< D of -D qd in the gravity and hold policies [N m s/rad]
  double fault_hold_time = 0.05;             ///< hold: the last good torque is held this long [s]
  Vec2 Kp = Vec2(400.0, 400.0);              ///< pd_gravity: task-space stiffness [N/m]
  Vec2 Kd = Vec2(40.0, 40.0);                ///< pd_gravity: task-space damping [N s/m]
  bool has_true_parameters = false;          ///< theta_true known (simulation): V of eq. (28) is reported
  Vec5 theta_true = Vec5::Zero();

  bool adapts() const noexcept { return law == Law::proposed || law == Law::adaptive; }
  bool uses_robust() const noexcept { return law == Law::proposed || law == Law::robust; }

  /// Throws std::invalid_argument naming the field and the rule it breaks.
  void validate() const {
    const std::string w = "ControllerConfig.";
    auto need = [&](bool ok, const std::string& name, const std::string& rule) {
      if (!ok) throw std::invalid_argument(w + name + " " + rule);
    };
    known.validate(w + "known");
    need(all_finite(jacobian_lengths) && (jacobian_lengths.array() > 0.0).all(), "jacobian_lengths",
         "must be finite and > 0");
    adaptation::validate_gains(*this, need);        // law, gains, bounds, limits, period
    adaptation::validate_law_options(*this, need);  // regressor form, estimator, composite law, joint terms
    if (adapts() && gain_update == adaptation::GainUpdate::bounded_forgetting)
      need(std::sqrt(Gamma.squaredNorm() + Gamma_joint.squaredNorm()) <= gain_bound, "gain_bound",
           "must be >= |Gamma|_F (the initial gain, joint terms included)");
    need(std::isfinite(singular_det) && singular_det > 0.0, "singular_det", "must be finite and > 0");
    validate_fault_policy(fault_policy, fault_damping, fault_hold_time, "ControllerConfig");
    need(all_finite(theta_true), "theta_true", "must be finite");
  }
};

/// What the controller measures each period: q [rad], qd [rad/s], X [m] and,
/// if `has_X_dot`, X_dot [m/s] (else X_dot = J qd, eq. 6).
struct Measurement {
  Vec2 q = Vec2::Zero();
  Vec2 qd = Vec2::Zero();
  Vec2 X = Vec2::Zero();
  Vec2 X_dot = Vec2::Zero();
  bool has_X_dot = false;
};

// The measurement and reference accessors of rac/task/task_types.hpp for the two-link
// types (a planar task: K = 2), so that rac::Controller hands them to the generic
// controller as they are, without copying.
constexpr bool has_tip_position(const Measurement&) noexcept { return true; }
template <int K>
const Vec2& tip_position(const Measurement& m) noexcept {
  static_assert(K == 2, "rac::Measurement holds a planar tip position");
  return m.X;
}
inline bool has_tip_velocity(const Measurement& m) noexcept { return m.has_X_dot; }
template <int K>
const Vec2& tip_velocity(const Measurement& m) noexcept {
  static_assert(K == 2, "rac::Measurement holds a planar tip velocity");
  return m.X_dot;
}
template <int K>
const Vec2& reference_position(const Reference& r) noexcept {
  static_assert(K == 2, "rac::Reference is planar");
  return r.Xd;
}
template <int K>
const Vec2& reference_velocity(const Reference& r) noexcept {
  static_assert(K == 2, "rac::Reference is planar");
  return r.Xd_dot;
}
template <int K>
const Vec2& reference_acceleration(const Reference& r) noexcept {
  static_assert(K == 2, "rac::Reference is planar");
  return r.Xd_ddot;
}

/// The torque, the status and the diagnostics of one step: the generic controller's
/// output for two joints and a planar task (rac/task/controller.hpp), whose V the
/// two-link controller fills when has_true_parameters.
using ControlOutput = TaskControlOutput<2, 2>;

}  // namespace rac
