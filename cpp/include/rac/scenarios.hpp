// rac/scenarios.hpp: the paper's simulation (Tables 1-2, docs/errata.md C10) and the
// configurations rac ships: `paper`, `paper_literal` and `tuned`.
#pragma once

#include <stdexcept>

#include "rac/adaptation/bounds.hpp"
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
/// (errors below 1 mm by 1 s, peak torque <= 35 N m, chattering <= 0.05 N m/sample),
/// re-derived so that no bound or gain comes from the true plant (docs/adaptation.md):
///  - bounds from priors only (rac/adaptation/bounds.hpp): every length and g within
///    [0.8, 1.2] and [0.9, 1.2] of the Table 2 nominal, every mass in [0, 4 x nominal];
///    P = theta - theta_k then lies in [-theta_k, theta_hi - theta_k]. The constant joint
///    torque within +-rho (the bound the robust term is sized for), Coulomb in [0, rho].
///  - Gamma_i = gamma (hi_i - lo_i)^2 with gamma = 0.02 1/s: each parameter crosses its
///    prior interval at the same normalised rate (units cancel), for P and joint terms.
///  - composite adaptation (Slotine-Li 1989) with bounded-gain forgetting (lambda_0 =
///    0.2 1/s, k_0 = 1e3, kappa = 100, filter 20 rad/s): the
///    filtered-torque prediction error identifies what the path excites; the adapted
///    model includes a constant torque and Coulomb friction per joint (the structure of
///    eq. 23), which is the integral action the old design got from winding the gravity
///    estimates between their bounds. Viscous friction is not estimated on the circle:
///    at constant joint-speed amplitude F_v qd and F_c tanh(qd / v_c) are nearly
///    collinear (see `identify` for the path that separates them).
///  - alpha = 75 1/s; K = (100, 50) and rho / boundary_layer = 10 / 0.08 = 125: the
///    effective gain on Z_q, K + rho / eps, is halved from the old design so that two
///    samples of measurement delay do not ring. The sampled loop z[k+1] = z[k] - a z[k-d]
///    is stable for a < 2 sin(pi / (2 (2 d + 1))) (1 for d = 1, 0.618 for d = 2), with
///    a = dt lambda_max(M^-1 (K + rho/eps)) + alpha dt. On the circle with the model the
///    composite law identifies, a = 0.47 (the old K_eff = (450, 350): 0.87, which rings
///    at d = 2 and not at d = 1). With the lighter nominal model a = 0.87: the margin
///    relies on the arm being at least as heavy as identified (docs/adaptation.md).
///  - adaptation frozen while the torque saturates (the first ~0.15 s), box on.
inline Scenario tuned_scenario() {
  Scenario sc = paper_scenario();
  ControllerConfig& c = sc.controller;
  c.alpha = 75.0;
  c.K = Vec2(100.0, 50.0);
  c.rho_mode = RhoMode::constant;
  c.rho = 10.0;
  c.robust_mode = RobustMode::boundary_layer;
  c.boundary_layer = 0.08;
  const adaptation::ParameterBox<5> box = adaptation::two_link_P_box(c.known, adaptation::TwoLinkPrior{});
  c.projection = true;
  c.P_min = box.lo;
  c.P_max = box.hi;
  constexpr double gamma = 0.02;
  const Vec5 range = box.hi - box.lo;
  c.Gamma = Mat5::Zero();
  c.Gamma.diagonal() = gamma * range.cwiseProduct(range);
  c.joint_max << c.rho, c.rho, c.rho, c.rho, c.rho, c.rho;
  const double bias_range = 2.0 * c.rho, coulomb_range = c.rho;
  c.Gamma_joint << gamma * bias_range * bias_range, gamma * bias_range * bias_range, 0.0, 0.0,
      gamma * coulomb_range * coulomb_range, gamma * coulomb_range * coulomb_range;
  c.estimator = Estimator::composite;
  c.prediction_bandwidth = 20.0;
  c.prediction_gain = 100.0;
  c.gain_update = adaptation::GainUpdate::bounded_forgetting;
  c.forgetting = 0.2;
  c.gain_bound = 1e3;
  c.torque_limit = true;
  c.tau_max = Vec2(35.0, 35.0);
  c.freeze_adaptation_when_saturated = true;
  return sc;
}

/// `tuned` on the exciting path (Path::exciting(), the circle plus a multi-sine) with
/// viscous friction estimated too (Gamma from the same rule, F_v in [0, rho] N m s/rad):
/// the identification run of docs/adaptation.md (every base parameter within 10 % by 10 s).
inline Scenario identify_scenario() {
  Scenario sc = tuned_scenario();
  sc.path = Path::exciting();
  sc.initial = initial_state_for_error(sc.arm, sc.path);
  ControllerConfig& c = sc.controller;
  const double viscous_range = c.rho;
  c.Gamma_joint[2] = c.Gamma_joint[3] = 0.02 * viscous_range * viscous_range;
  // Faster forgetting for identification (no sudden change expected): 2.4 % instead of
  // 8 % at 10 s. `tuned` keeps 0.2 1/s: with 0.5 the m2 x 1.5 payload at 5 s drives the
  // poorly excited directions (joint-1 bias against P5 on the circle) into the box.
  c.forgetting = 0.5;
  return sc;
}

/// `tuned` with 0.05 mm Gaussian noise on each component of X and the shipped remedy on
/// (docs/study.md): the complementary filter, X_f = FK(l, q) + low-pass(X - FK(l, q)),
/// T = 10 ms, with the controller's Jacobian lengths.
inline Scenario tuned_noise_scenario() {
  Scenario sc = tuned_scenario();
  sc.sensor.x_noise_std = 5e-5;
  sc.sensor.x_filter.kind = XFilterKind::complementary;
  sc.sensor.x_filter.time_constant = 0.01;
  sc.sensor.x_filter.lengths = sc.controller.jacobian_lengths;
  return sc;
}

}  // namespace rac
