// rac/task/task_path.hpp: the reference of the task scenarios, with analytic
// derivatives (the reference of eqs. 11-13 in 3-D):
//   p_d(t)     = centre + radius (cos(w t + phase) u + sin(w t + phase) v)
//                (u, v an orthonormal basis of the plane with unit normal `normal`)
//   R_d(t)     = Rot(axis, A sin(w_o t)) R0               (orientation oscillation)
//   omega_d(t) = axis A w_o cos(w_o t),  omega_d_dot = -axis A w_o^2 sin(w_o t)
// (a rotation about a fixed base-frame axis: its angular velocity is axis * angle rate).
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>

#include "rac/task/so3.hpp"
#include "rac/task/task_types.hpp"

namespace rac {

struct TaskPath {
  Eigen::Vector3d centre = Eigen::Vector3d(0.4, 0.0, 0.5);  ///< [m], base frame
  double radius = 0.15;                                     ///< [m]
  double omega = 1.0;                                       ///< [rad/s]
  double phase = 0.0;                                       ///< [rad]
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();        ///< plane normal (normalised on validate)
  Eigen::Matrix3d R0 = Eigen::Matrix3d::Identity();         ///< mean orientation (pose task)
  Eigen::Vector3d axis = Eigen::Vector3d::UnitX();          ///< oscillation axis, base frame
  double amplitude = 0.0;                                   ///< A [rad]
  double omega_o = 1.0;                                     ///< w_o [rad/s]

  void validate(const std::string& where = "TaskPath") const {
    auto need = [&](bool ok, const char* name, const char* rule) {
      if (!ok) throw std::invalid_argument(where + "." + name + " " + rule);
    };
    need(centre.allFinite(), "centre", "must be finite");
    need(std::isfinite(radius) && radius >= 0.0, "radius", "must be finite and >= 0");
    need(std::isfinite(omega) && std::isfinite(phase), "omega", "and phase must be finite");
    need(normal.allFinite() && normal.norm() > 1e-9, "normal", "must be a finite non-zero vector");
    need(R0.allFinite() && (R0.transpose() * R0 - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-9 &&
             R0.determinant() > 0.0,
         "R0", "must be a rotation matrix");
    need(axis.allFinite() && axis.norm() > 1e-9, "axis", "must be a finite non-zero vector");
    need(std::isfinite(amplitude) && std::abs(amplitude) < 3.0, "amplitude", "must be finite and below 3 rad");
    need(std::isfinite(omega_o), "omega_o", "must be finite");
  }

  /// Basis (u, v) of the plane: u = normalised (e_x - (e_x . n) n) (or e_y), v = n x u.
  void basis(Eigen::Vector3d& u, Eigen::Vector3d& v) const noexcept {
    const Eigen::Vector3d n = normal.normalized();
    Eigen::Vector3d x = Eigen::Vector3d::UnitX();
    if (std::abs(n.dot(x)) > 0.9) x = Eigen::Vector3d::UnitY();
    u = (x - x.dot(n) * n).normalized();
    v = n.cross(u);
  }

  TaskReference operator()(double t) const noexcept {
    TaskReference r;
    Eigen::Vector3d u, v;
    basis(u, v);
    const double a = omega * t + phase, c = std::cos(a), s = std::sin(a);
    r.p = centre + radius * (c * u + s * v);
    r.p_dot = radius * omega * (-s * u + c * v);
    r.p_ddot = -radius * omega * omega * (c * u + s * v);
    const Eigen::Vector3d ax = axis.normalized();
    const double so = std::sin(omega_o * t), co = std::cos(omega_o * t);
    r.R = so3::exp(ax * (amplitude * so)) * R0;
    r.omega = ax * (amplitude * omega_o * co);
    r.omega_dot = ax * (-amplitude * omega_o * omega_o * so);
    return r;
  }
};

}  // namespace rac
