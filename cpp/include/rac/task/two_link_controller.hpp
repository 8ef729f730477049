// rac/task/two_link_controller.hpp: the generic controller on the paper's arm,
// TaskController<TwoLinkModel, PlanarPosition>, configured from a rac::ControllerConfig.
// rac::Controller (rac/controller.hpp) is this controller behind the paper's interface;
// every field of ControllerConfig maps onto TaskControllerConfig (the regressor form,
// the composite law and the joint terms included). tests/cpp/test_task_two_link.cpp
// replays the previous, separate implementation of rac::Controller against it.
#pragma once

#include <stdexcept>

#include "rac/controller_config.hpp"
#include "rac/path.hpp"
#include "rac/task/controller.hpp"
#include "rac/task/planar_position.hpp"
#include "rac/task/two_link_model.hpp"

namespace rac {

using TwoLinkTaskController = TaskController<TwoLinkModel, PlanarPosition>;

/// The generic controller's configuration equal to `c` (throws std::invalid_argument
/// naming the ControllerConfig field if `c` is invalid; `validate` = false when the
/// caller has just validated it).
inline TwoLinkTaskController::Config two_link_task_config(const ControllerConfig& c, bool validate = true) {
  if (validate) c.validate();
  TwoLinkTaskController::Config t;
  t.law = c.law;
  t.alpha = c.alpha;
  t.K = c.K;
  t.rho_mode = c.rho_mode;
  t.rho = c.rho;
  t.xi_f0 = c.xi_f0;
  t.xi_f1 = c.xi_f1;
  t.xi_t = c.xi_t;
  t.robust_mode = c.robust_mode;
  t.boundary_layer = c.boundary_layer;
  t.Gamma = c.Gamma;
  t.P_hat0 = c.P_hat0;
  t.projection = c.projection;
  t.P_min = c.P_min;
  t.P_max = c.P_max;
  t.torque_limit = c.torque_limit;
  t.tau_max = c.tau_max;
  t.freeze_adaptation_when_saturated = c.freeze_adaptation_when_saturated;
  t.dt = c.dt;
  t.singular_threshold = c.singular_det;
  t.damping = c.damping;
  t.input_limit = c.input_limit;
  t.Kp = c.Kp;
  t.Kd = c.Kd;
  t.fault_policy = c.fault_policy;
  t.fault_damping = c.fault_damping;
  t.fault_hold_time = c.fault_hold_time;
  using LawOptions = adaptation::LawOptions<TwoLinkTaskController::Config::JointVector>;
  t.law_options() = LawOptions(c.law_options());  // regressor form, estimator, composite law, joint terms
  return t;
}

inline TwoLinkTaskController make_two_link_task_controller(const ControllerConfig& c) {
  return TwoLinkTaskController(TwoLinkModel(c.known, c.jacobian_lengths), two_link_task_config(c));
}

/// rac::Reference (planar) as a TaskReference.
inline TaskReference task_reference(const Reference& r) noexcept {
  TaskReference t;
  t.p.head<2>() = r.Xd;
  t.p_dot.head<2>() = r.Xd_dot;
  t.p_ddot.head<2>() = r.Xd_ddot;
  return t;
}

}  // namespace rac
