// rac/task/pose.hpp: the tip pose (M = 6), position and orientation, for a 6-joint
// arm such as the UR5:
//   e     = [p_d - p ; phi],  phi = log(R_d R^T)            (rac/task/so3.hpp)
//   e_dot = [p_d_dot - v ; J_l^-1(phi) (omega_d - R_e omega)],  [v; omega] = J qd
//   X_dot_p  = alpha e + [p_d_dot ; omega_d]                 (eq. 11)
//   X_ddot_p = alpha e_dot + [p_d_ddot ; omega_d_dot]        (its exact derivative)
//   J = the tip frame's geometric Jacobian (base-aligned, 6 x N)
// so Z_x = X_dot_p - J qd = J Z_q as in the paper. The proof of eqs. (28)-(37) holds
// unchanged because phi^T d/dt phi = -alpha |phi|^2 + phi^T Z_o (so3.hpp), the same
// form as the position part: the J^T e term of eq. (38), with e stacked as above,
// cancels the cross term of V_dot. No Euler angles, no representation singularity
// short of |phi| = pi.
#pragma once

#include "rac/task/so3.hpp"
#include "rac/task/task_types.hpp"

namespace rac {

template <class Model>
struct Pose6 {
  static constexpr int M = 6;
  static constexpr int N = Model::N;
  /// Reads TaskReference::R, omega, omega_dot (the controller checks only what a task reads).
  static constexpr bool uses_orientation = true;
  static constexpr int position_dim = 3;  ///< entries of p, p_dot, p_ddot (and a measured position) read
  static constexpr const char* name = "pose";
  static_assert(N == kDynamicJoints || N >= 6, "a 6-D pose task needs at least 6 joints");

  template <class Meas, class Ref>
  void evaluate(const Model& model, const Meas& m, const Ref& r, double alpha, TaskTerms<M, N>& t) const noexcept {
    t.J = model.tip_jacobian();
    const Eigen::Vector3d p = has_tip_position(m) ? Eigen::Vector3d(tip_position<3>(m)) : model.tip_position();
    t.X_dot = t.J * m.qd;
    if (has_tip_velocity(m)) t.X_dot.template head<3>() = tip_velocity<3>(m);  // measured linear velocity
    const so3::OrientationError oe =
        so3::orientation_error(r.R, r.omega, model.tip_rotation(), t.X_dot.template tail<3>());
    t.e.template head<3>() = reference_position<3>(r) - p;
    t.e.template tail<3>() = oe.phi;
    t.e_dot.template head<3>() = reference_velocity<3>(r) - t.X_dot.template head<3>();
    t.e_dot.template tail<3>() = oe.phi_dot;
    t.X_dot_p.template head<3>() = alpha * t.e.template head<3>() + reference_velocity<3>(r);
    t.X_dot_p.template tail<3>() = alpha * oe.phi + r.omega;
    t.X_ddot_p.template head<3>() = alpha * t.e_dot.template head<3>() + reference_acceleration<3>(r);
    t.X_ddot_p.template tail<3>() = alpha * oe.phi_dot + r.omega_dot;
    t.J_dot = model.tip_jacobian_dot();
  }
};

}  // namespace rac
