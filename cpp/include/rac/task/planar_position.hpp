// rac/task/planar_position.hpp: the paper's task space, the tip position in the
// base frame's x-y plane (M = 2):
//   X = (x, y) of the tip,  J = rows 0-1 of the tip Jacobian,
//   e = Xd - X, e_dot = Xd_dot - J qd (or the measured tip velocity),
//   X_dot_p = alpha e + Xd_dot (eq. 11), X_ddot_p = alpha e_dot + Xd_ddot.
// With the two-link arm (M = N = 2) the controller uses J^-1 as in the paper; on a
// longer chain the task is redundant (rac/task/controller.hpp).
#pragma once

#include "rac/task/task_types.hpp"

namespace rac {

template <class Model>
struct PlanarPosition {
  static constexpr int M = 2;
  static constexpr int N = Model::N;
  /// Reads TaskReference::R, omega, omega_dot (the controller checks only what a task reads).
  static constexpr bool uses_orientation = false;
  static constexpr int position_dim = 2;  ///< entries of p, p_dot, p_ddot (and a measured position) read
  static constexpr const char* name = "planar";

  EIGEN_ALWAYS_INLINE void evaluate(const Model& model, const ArmMeasurement<N>& m, const TaskReference& r, double alpha,
                TaskTerms<M, N>& t) const noexcept {
    t.J = model.planar_jacobian();
    const Eigen::Vector2d X = m.has_position ? Eigen::Vector2d(m.position.template head<2>())
                                             : Eigen::Vector2d(model.planar_position());
    if (m.has_velocity) t.X_dot = m.velocity.template head<2>();  // measured tip velocity
    else t.X_dot = t.J * m.qd;                                     // eq. (6)
    t.e = r.p.template head<2>() - X;
    t.e_dot = r.p_dot.template head<2>() - t.X_dot;
    t.X_dot_p = alpha * t.e + r.p_dot.template head<2>();       // eq. (11)
    t.X_ddot_p = alpha * t.e_dot + r.p_ddot.template head<2>();  // its derivative
    t.J_dot = model.planar_jacobian_dot();
    if constexpr (N == 2) t.det = model.planar_det();
  }
};

}  // namespace rac
