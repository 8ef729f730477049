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

  template <class Meas, class Ref>
  EIGEN_ALWAYS_INLINE void evaluate(const Model& model, const Meas& m, const Ref& r, double alpha,
                                    TaskTerms<M, N>& t) const noexcept {
    t.J = model.planar_jacobian();
    const Eigen::Vector2d X = has_tip_position(m) ? Eigen::Vector2d(tip_position<2>(m))
                                                  : Eigen::Vector2d(model.planar_position());
    if (has_tip_velocity(m)) t.X_dot = tip_velocity<2>(m);  // measured tip velocity
    else t.X_dot = t.J * m.qd;                               // eq. (6)
    t.e = reference_position<2>(r) - X;
    t.e_dot = reference_velocity<2>(r) - t.X_dot;
    t.X_dot_p = alpha * t.e + reference_velocity<2>(r);         // eq. (11)
    t.X_ddot_p = alpha * t.e_dot + reference_acceleration<2>(r);  // its derivative
    t.J_dot = model.planar_jacobian_dot();
    if constexpr (N == 2) t.det = model.planar_det();
  }
};

}  // namespace rac
