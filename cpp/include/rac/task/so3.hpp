// rac/task/so3.hpp: the orientation error on SO(3) used by the pose task space
// (no Euler angles): the log map, its left Jacobian's inverse, and the error's
// time derivative.
//
//   R_e = R_d R^T                       (rotation from the current to the desired
//                                        orientation, in the base frame)
//   phi = log(R_e)  in R^3, |phi| = theta in [0, pi]  (axis-angle vector)
//   d/dt R_e = S(omega_d - R_e omega) R_e              (omega, omega_d in the base frame)
//   d/dt phi = J_l^-1(phi) (omega_d - R_e omega)
//   J_l^-1(phi) = I - S(phi)/2 + (1/theta^2 - (1 + cos theta)/(2 theta sin theta)) S(phi)^2
//
// Two identities make the paper's proof carry over to orientation (docs/task.md):
// R_e^T phi = phi and J_l^-1(phi)^T phi = phi, hence
//   phi^T d/dt phi = phi^T (omega_d - omega),
// exactly as e^T d/dt e = e^T (Xd_dot - X_dot) for a position error. With
// omega_p = omega_d + alpha phi and Z_o = omega_p - omega this is
//   phi^T d/dt phi = -alpha |phi|^2 + phi^T Z_o,
// the same term the J^T e part of eq. (38) cancels in V_dot (eqs. 28-37).
#pragma once

#include <cmath>

#include <Eigen/Core>

namespace rac {
namespace so3 {

using Mat3 = Eigen::Matrix3d;
using Vec3 = Eigen::Vector3d;

/// S(w) x = w x x.
inline Mat3 skew(const Vec3& w) noexcept {
  Mat3 S;
  S << 0.0, -w[2], w[1], w[2], 0.0, -w[0], -w[1], w[0], 0.0;
  return S;
}

/// exp(S(phi)) by Rodrigues' formula (series below 1e-4 rad).
inline Mat3 exp(const Vec3& phi) noexcept {
  const double t2 = phi.squaredNorm(), t = std::sqrt(t2);
  double a, b;  // sin t / t, (1 - cos t) / t^2
  if (t < 1e-4) {
    a = 1.0 - t2 / 6.0;
    b = 0.5 - t2 / 24.0;
  } else {
    a = std::sin(t) / t;
    b = (1.0 - std::cos(t)) / t2;
  }
  const Mat3 S = skew(phi);
  return Mat3::Identity() + a * S + b * S * S;
}

/// log(R) as an axis-angle vector phi with |phi| in [0, pi]. Accurate near 0
/// (series) and near pi (axis from the symmetric part).
inline Vec3 log(const Mat3& R) noexcept {
  const double tr = R.trace();
  const double c = std::max(-1.0, std::min(1.0, 0.5 * (tr - 1.0)));
  const Vec3 w(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));  // 2 sin(theta) axis
  if (c > 0.999999) {
    // theta < 1.4e-3: theta / sin(theta) = 1 + theta^2 / 6 + ...
    const double s2 = 0.25 * w.squaredNorm();  // sin^2(theta)
    return 0.5 * (1.0 + s2 / 6.0 + 3.0 * s2 * s2 / 40.0) * w;
  }
  const double theta = std::acos(c);
  if (c > -0.99) return (0.5 * theta / std::sin(theta)) * w;
  // Near pi: R + R^T = 2 cos(theta) I + 2 (1 - cos(theta)) n n^T; take the largest column.
  const Mat3 B = 0.5 * (R + R.transpose()) - c * Mat3::Identity();  // (1 - c) n n^T
  int k = 0;
  B.diagonal().maxCoeff(&k);
  Vec3 n = B.col(k) / std::sqrt(std::max(B(k, k), 1e-300));
  n.normalize();
  if (n.dot(w) < 0.0) n = -n;  // sign from the antisymmetric part (2 sin(theta) n)
  return theta * n;
}

/// J_l^-1(phi): d/dt log(R_e) = J_l^-1(phi) omega_e for d/dt R_e = S(omega_e) R_e.
inline Mat3 left_jacobian_inverse(const Vec3& phi) noexcept {
  const double t2 = phi.squaredNorm();
  double k;
  if (t2 < 1e-6) {
    k = 1.0 / 12.0 + t2 / 720.0;
  } else {
    const double t = std::sqrt(t2);
    k = 1.0 / t2 - (1.0 + std::cos(t)) / (2.0 * t * std::sin(t));
  }
  const Mat3 S = skew(phi);
  return Mat3::Identity() - 0.5 * S + k * S * S;
}

/// The orientation error of the pose task and its time derivative.
struct OrientationError {
  Vec3 phi = Vec3::Zero();      ///< log(R_d R^T) [rad]
  Vec3 phi_dot = Vec3::Zero();  ///< d/dt phi [rad/s]
};

/// phi = log(R_d R^T) and phi_dot = J_l^-1(phi) (omega_d - R_e omega).
inline OrientationError orientation_error(const Mat3& R_d, const Vec3& omega_d, const Mat3& R,
                                          const Vec3& omega) noexcept {
  OrientationError o;
  const Mat3 R_e = R_d * R.transpose();
  o.phi = log(R_e);
  o.phi_dot = left_jacobian_inverse(o.phi) * (omega_d - R_e * omega);
  return o;
}

}  // namespace so3
}  // namespace rac
