// rac/task/position3.hpp: the tip position in 3-D (M = 3), for a redundant arm such
// as the Panda (N = 7):
//   X = p_tip, J = J_v (rows 0-2 of the base-aligned tip Jacobian),
//   e = p_d - p, e_dot = p_d_dot - J_v qd,
//   X_dot_p = alpha e + p_d_dot (eq. 11), X_ddot_p = alpha e_dot + p_d_ddot.
// The four extra joints are resolved by the controller's null-space posture term
// (rac/task/controller.hpp), which leaves J qd_p, and hence the task, untouched.
#pragma once

#include "rac/task/task_types.hpp"

namespace rac {

template <class Model>
struct Position3 {
  static constexpr int M = 3;
  static constexpr int N = Model::N;
  /// Reads TaskReference::R, omega, omega_dot (the controller checks only what a task reads).
  static constexpr bool uses_orientation = false;
  static constexpr int position_dim = 3;  ///< entries of p, p_dot, p_ddot (and a measured position) read
  static constexpr const char* name = "position";
  static_assert(N == kDynamicJoints || N >= 3, "a 3-D position task needs at least 3 joints");

  template <class Meas, class Ref>
  void evaluate(const Model& model, const Meas& m, const Ref& r, double alpha, TaskTerms<M, N>& t) const noexcept {
    t.J = model.tip_jacobian().template topRows<3>();
    const Eigen::Vector3d p = has_tip_position(m) ? Eigen::Vector3d(tip_position<3>(m)) : model.tip_position();
    if (has_tip_velocity(m)) t.X_dot = tip_velocity<3>(m);  // measured tip velocity
    else t.X_dot = t.J * m.qd;
    t.e = reference_position<3>(r) - p;
    t.e_dot = reference_velocity<3>(r) - t.X_dot;
    t.X_dot_p = alpha * t.e + reference_velocity<3>(r);
    t.X_ddot_p = alpha * t.e_dot + reference_acceleration<3>(r);
    t.J_dot = model.tip_jacobian_dot().template topRows<3>();
  }
};

}  // namespace rac
