// rac/task/task_types.hpp: what the generic task-space controller reads each period
// (measurement, reference) and what a task space hands it (TaskTerms).
//
// A task space (planar_position.hpp, position3.hpp, pose.hpp) is a small class with
//   static constexpr int M;     task dimension
//   void evaluate(const Model&, const ArmMeasurement<N>&, const TaskReference&,
//                 double alpha, TaskTerms<M, N>&) noexcept
// that fills, at the model's current (q, qd):
//   e       task error (position Xd - X; orientation log(R_d R^T), rac/task/so3.hpp)
//   e_dot   its time derivative
//   X_dot   J qd (its position rows: the measured tip velocity when given)
//   X_dot_p alpha e + Xd_dot                    (eq. 11)
//   X_ddot_p alpha e_dot + Xd_ddot              (its exact time derivative)
//   J, J_dot the task Jacobian (M x N) and d/dt J along qd
//
// The controller and the tasks read a measurement m and a reference r through the
// accessors below (found by argument-dependent lookup), so an interface with its own
// types passes them on without copying: rac::Measurement and rac::Reference of the
// paper's two-link controller (rac/controller_config.hpp) offer the planar ones.
//   m.q, m.qd                                   joint position and velocity (N-vectors)
//   has_tip_position(m), tip_position<K>(m)     the measured tip position (first K rows)
//   has_tip_velocity(m), tip_velocity<K>(m)     the measured tip velocity (first K rows)
//   reference_position<K>(r), reference_velocity<K>(r), reference_acceleration<K>(r)
//   r.R, r.omega, r.omega_dot                   orientation tasks only (TaskReference)
#pragma once

#include <cstdint>

#include <Eigen/Core>

#include "rac/joint_count.hpp"
#include "rac/types.hpp"  // status bits

namespace rac {

/// Joint measurement of an N-joint arm, optionally the measured tip position [m]
/// (else the controller's forward kinematics is used). N = kDynamicJoints: q and qd
/// start empty, to be set to the arm's count.
template <int N>
struct ArmMeasurement {
  using Vec = BoundedMatrix<N, 1, max_joints_v<N>, 1>;
  Vec q = zero_or_empty<Vec>();   ///< [rad or m]
  Vec qd = zero_or_empty<Vec>();  ///< [rad/s or m/s]
  bool has_position = false;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< measured tip position (planar: x, y)
  /// Measured tip velocity [m/s] (planar: x, y), else J qd (eq. 6); the task's position
  /// rows use it (a pose task takes its angular rows from J qd).
  bool has_velocity = false;
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
};

/// Desired tip motion: position, velocity, acceleration (base frame) and, for the
/// pose task, orientation R_d with angular velocity and acceleration (base frame).
struct TaskReference {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  Eigen::Vector3d p_dot = Eigen::Vector3d::Zero();
  Eigen::Vector3d p_ddot = Eigen::Vector3d::Zero();
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d omega = Eigen::Vector3d::Zero();
  Eigen::Vector3d omega_dot = Eigen::Vector3d::Zero();
};

template <int N>
bool has_tip_position(const ArmMeasurement<N>& m) noexcept {
  return m.has_position;
}
template <int K, int N>
auto tip_position(const ArmMeasurement<N>& m) noexcept {
  return m.position.template head<K>();
}
template <int N>
bool has_tip_velocity(const ArmMeasurement<N>& m) noexcept {
  return m.has_velocity;
}
template <int K, int N>
auto tip_velocity(const ArmMeasurement<N>& m) noexcept {
  return m.velocity.template head<K>();
}
template <int K>
auto reference_position(const TaskReference& r) noexcept {
  return r.p.template head<K>();
}
template <int K>
auto reference_velocity(const TaskReference& r) noexcept {
  return r.p_dot.template head<K>();
}
template <int K>
auto reference_acceleration(const TaskReference& r) noexcept {
  return r.p_ddot.template head<K>();
}

/// What a task space computes for the controller (see the header comment).
template <int M, int N>
struct TaskTerms {
  Eigen::Matrix<double, M, 1> e, e_dot, X_dot, X_dot_p, X_ddot_p;
  JointColsMat<M, N> J, J_dot;
  double det = 0.0;  ///< det J when M == N == 2 (closed-form inverse), else unused
};

/// The torque, status and diagnostics of one step of TaskController (N = kDynamicJoints:
/// the joint vectors start empty; the controller sizes them to the arm).
template <int N, int M>
struct TaskControlOutput {
  using VecN = BoundedMatrix<N, 1, max_joints_v<N>, 1>;
  VecN tau = zero_or_empty<VecN>();                                       ///< joint torque [N m]
  std::uint32_t status = status::kOk;                                     ///< bits of rac::status
  Eigen::Matrix<double, M, 1> e = Eigen::Matrix<double, M, 1>::Zero();      ///< task error
  Eigen::Matrix<double, M, 1> e_dot = Eigen::Matrix<double, M, 1>::Zero();  ///< its rate
  Eigen::Matrix<double, M, 1> Z_x = Eigen::Matrix<double, M, 1>::Zero();    ///< eq. (12)
  VecN Z_q = zero_or_empty<VecN>();       ///< eq. (16)
  VecN q_dot_p = zero_or_empty<VecN>();   ///< eq. (14)
  VecN q_ddot_p = zero_or_empty<VecN>();  ///< eq. (15)
  VecN u_a = zero_or_empty<VecN>();       ///< adaptive term
  VecN u_r = zero_or_empty<VecN>();       ///< robust term
  double rho = 0.0;           ///< robust gain used
  double manipulability = 0;  ///< w = sqrt(det(J J^T))
  /// eq. (28), only where the caller knows the true plant and records it
  /// (rac::Controller with has_true_parameters); 0 otherwise: step() never computes it.
  double V = 0.0;
  bool saturated = false;
  bool projected = false;
};

}  // namespace rac
