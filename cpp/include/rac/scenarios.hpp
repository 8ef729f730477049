// rac/scenarios.hpp: the paper's simulation (Tables 1-2, docs/errata.md C10) and the
// configurations rac ships: `paper`, `paper_literal` and `tuned`.
#pragma once

#include <stdexcept>

#include "rac/kinematics.hpp"
#include "rac/simulation.hpp"

namespace rac {

/// q(0) by inverse kinematics (elbow q2 > 0) such that e(0) = Xd(0) - X(0) = e0,
/// at rest (docs/errata.md, A7 and C10). Throws std::invalid_argument if out of reach.
inline PlantState initial_state_for_error(const ArmParameters& arm, const Path& path,
                                          const Vec2& e0 = Vec2(0.045, 0.026)) {
  const Vec2 X0 = path(0.0).Xd - e0;
  PlantState s;
  if (!inverse_kinematics(arm.l1, arm.l2, X0, s.q, true))
    throw std::invalid_argument("initial_state_for_error: Xd(0) - e0 is out of the arm's reach");
  s.qd.setZero();
  return s;
}

/// Tables 1 and 2 as printed (alpha 0.4, K 100, rho 30, Gamma = I, discontinuous
/// robust term), corrected equations, Slotine-Li regressor, true-length Jacobian,
/// circle centre (1, 1) m, radius 0.2 m, 1 rad/s; 1 kHz; P_hat(0) = 0.
inline Scenario paper_scenario() {
  Scenario sc;
  sc.arm = table1_arm();
  sc.terms = UnstructuredTerms{};
  sc.controller = ControllerConfig{};
  sc.path = Path::circle(Vec2(1.0, 1.0), 0.2, 1.0);
  sc.initial = initial_state_for_error(sc.arm, sc.path);
  sc.controller.has_true_parameters = true;
  sc.controller.theta_true = theta(sc.arm);
  return sc;
}

/// `paper` with the printed acceleration regressor of eq. (26)/Table 3 (qdd from a
/// backward difference of qd). Documented as unstable (docs/errata.md, C2).
inline Scenario paper_literal_scenario() {
  Scenario sc = paper_scenario();
  sc.controller.regressor = RegressorForm::acceleration;
  return sc;
}

/// rac's configuration of the same controller that meets the paper's claim at 1 kHz
/// (errors below 1 mm by 1 s, peak torque <= 35 N m, no chattering). See README.
///
/// What it takes (tuned by closed-loop sweeps over the circle, the payload, the
/// one-sample delay and the Lissajous path):
///  - alpha = 75 1/s: on Z_x = 0 the error decays as exp(-alpha t); the residual of
///    the unmodelled terms (T_d = 5, Coulomb, viscous) leaves e ~ J Z_q / alpha, so a
///    large alpha is what brings the steady error well below 1 mm.
///  - the effective gain on Z_q, K + rho / boundary_layer = (200, 100) + 250, is kept
///    below the sampled-loop limit (roughly K_eff dt / lambda_min(M) < 1 with one sample
///    of delay; K_eff ~ 850 makes the delayed loop limit-cycle); a boundary layer this
///    wide removes the chattering of eq. (36); rho = 10 N m exceeds the unstructured
///    terms on the path (rho = 2 with the same slope more than doubles the error).
///  - a large adaptation gain on the gravity parameters P_hat(4), P_hat(5) (2e4)
///    acts as integral action and absorbs the gravity error and most of T_d.
///  - the box projection keeps P_hat in [0, (2, 2, 3, 20, 25)] (true P = [0.595,
///    0.595, 0.866, 5.75, 8.26], with the 1.5 m2 payload [1.1, 1.1, 1.37, 10.65, 13.16])
///    against the wind-up of the initial saturation.
///  - the torque limit of 35 N m acts only during the first ~0.15 s of the approach.
inline Scenario tuned_scenario() {
  Scenario sc = paper_scenario();
  ControllerConfig& c = sc.controller;
  c.alpha = 75.0;
  c.K = Vec2(200.0, 100.0);
  c.rho_mode = RhoMode::constant;
  c.rho = 10.0;
  c.robust_mode = RobustMode::boundary_layer;
  c.boundary_layer = 0.04;
  c.Gamma = Mat5::Identity();
  c.Gamma.diagonal() << 1.0, 1.0, 1.0, 2.0e4, 2.0e4;
  c.projection = true;
  c.P_min = Vec5(0.0, 0.0, 0.0, 0.0, 0.0);
  c.P_max = Vec5(2.0, 2.0, 3.0, 20.0, 25.0);
  c.torque_limit = true;
  c.tau_max = Vec2(35.0, 35.0);
  c.freeze_adaptation_when_saturated = false;
  return sc;
}

}  // namespace rac
