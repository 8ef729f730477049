// rac/scenarios.hpp: the paper's simulation (Tables 1-2, ERRATA point 10) and the
// configurations rac ships: `paper`, `paper_literal` and `tuned`.
#pragma once

#include <stdexcept>

#include "rac/kinematics.hpp"
#include "rac/simulation.hpp"

namespace rac {

/// q(0) by inverse kinematics (elbow q2 > 0) such that e(0) = Xd(0) - X(0) = e0,
/// at rest (ERRATA points 7 and 10). Throws std::invalid_argument if out of reach.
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
/// backward difference of qd). Documented as unstable (ERRATA controller point 2).
inline Scenario paper_literal_scenario() {
  Scenario sc = paper_scenario();
  sc.controller.regressor = RegressorForm::acceleration;
  return sc;
}

/// rac's configuration of the same controller that meets the paper's claim at 1 kHz
/// (errors below 1 mm by 1 s, peak torque <= 35 N m, no chattering). See README.
inline Scenario tuned_scenario() {
  Scenario sc = paper_scenario();
  ControllerConfig& c = sc.controller;
  c.alpha = 8.0;
  c.K = Vec2(30.0, 30.0);
  c.rho_mode = RhoMode::constant;
  c.rho = 15.0;
  c.robust_mode = RobustMode::boundary_layer;
  c.boundary_layer = 0.05;
  c.Gamma = Mat5::Identity();
  c.Gamma.diagonal() << 1.0, 1.0, 1.0, 200.0, 200.0;
  c.projection = true;
  c.P_min = Vec5(-1.0, -1.0, -1.0, -20.0, -20.0);
  c.P_max = Vec5(3.0, 3.0, 3.0, 30.0, 30.0);
  c.torque_limit = true;
  c.tau_max = Vec2(35.0, 35.0);
  return sc;
}

}  // namespace rac
