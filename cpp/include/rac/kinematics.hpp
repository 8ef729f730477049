// rac/kinematics.hpp: forward kinematics X (eq. 47), Jacobian J (eq. 46) and its
// time derivative Jdot (needed by eq. 15) of the two-link elbow arm.
#pragma once

#include "rac/types.hpp"

namespace rac {

/// eq. (47): X = [l1 c1 + l2 c12, l1 s1 + l2 s12] [m].
inline Vec2 forward_kinematics(double l1, double l2, const Trig& t) noexcept {
  return Vec2(l1 * t.c1 + l2 * t.c12, l1 * t.s1 + l2 * t.s12);
}
inline Vec2 forward_kinematics(double l1, double l2, const Vec2& q) noexcept {
  return forward_kinematics(l1, l2, trig(q));
}

/// eq. (46): J = dX/dq, 2x2 [m/rad].
inline Mat2 jacobian(double l1, double l2, const Trig& t) noexcept {
  Mat2 J;
  J << -l1 * t.s1 - l2 * t.s12, -l2 * t.s12, l1 * t.c1 + l2 * t.c12, l2 * t.c12;
  return J;
}
inline Mat2 jacobian(double l1, double l2, const Vec2& q) noexcept { return jacobian(l1, l2, trig(q)); }

/// dJ/dt along the joint velocity qd (eq. 15 needs Jdot qd_p, docs/errata.md, C1).
inline Mat2 jacobian_dot(double l1, double l2, const Trig& t, const Vec2& qd) noexcept {
  const double w1 = qd[0], w12 = qd[0] + qd[1];
  Mat2 Jd;
  Jd << -l1 * t.c1 * w1 - l2 * t.c12 * w12, -l2 * t.c12 * w12, -l1 * t.s1 * w1 - l2 * t.s12 * w12,
      -l2 * t.s12 * w12;
  return Jd;
}

/// det J = l1 l2 sin q2: zero at the singular configurations q2 = 0, pi (docs/errata.md, C9).
inline double jacobian_det(double l1, double l2, const Trig& t) noexcept { return l1 * l2 * t.s2; }

/// Inverse kinematics of eq. (47), elbow q2 in [0, pi] when `elbow_up` (q2 > 0).
/// Returns false (q untouched) when X is out of reach.
inline bool inverse_kinematics(double l1, double l2, const Vec2& X, Vec2& q, bool elbow_up = true) noexcept {
  const double r2 = X.squaredNorm();
  const double c2 = (r2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
  if (!(c2 >= -1.0 && c2 <= 1.0)) return false;
  const double q2 = (elbow_up ? 1.0 : -1.0) * std::acos(c2);
  const double q1 = std::atan2(X[1], X[0]) - std::atan2(l2 * std::sin(q2), l1 + l2 * std::cos(q2));
  q = Vec2(q1, q2);
  return true;
}

}  // namespace rac
