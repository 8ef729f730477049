// rac/dynamics.hpp: M(q), C(q, qd) and G(q) of eqs. (39)-(44), written in the base
// parameters theta of eq. (45) so that the true plant (theta_true), the known part
// (theta_k) and the unknown part (P = theta - theta_k) share one code path.
// Corrections (docs/errata.md, A1-A4): 1. M11's cos q2 term carries m2
// (theta2); 2. M12 has cos q2, not cos q1; 4. C is the Christoffel matrix, so that
// Mdot - 2C is skew (Property 2).
#pragma once

#include "rac/types.hpp"

namespace rac {

/// Inertia matrix, eqs. (40)-(42) corrected:
///   M = [[th1 + th3 + 2 th2 c2, th1 + th2 c2], [th1 + th2 c2, th1]]   [kg m^2]
inline Mat2 mass_matrix(const Vec5& th, const Trig& t) noexcept {
  const double m12 = th[0] + th[1] * t.c2;
  Mat2 M;
  M << th[0] + th[2] + 2.0 * th[1] * t.c2, m12, m12, th[0];
  return M;
}

/// Christoffel Coriolis/centrifugal matrix (docs/errata.md, A4), C qd = h without G:
///   C = th2 s2 [[-qd2, -(qd1 + qd2)], [qd1, 0]]
inline Mat2 coriolis_matrix(const Vec5& th, const Trig& t, const Vec2& qd) noexcept {
  const double k = th[1] * t.s2;
  Mat2 C;
  C << -k * qd[1], -k * (qd[0] + qd[1]), k * qd[0], 0.0;
  return C;
}

/// Gravity torque, eqs. (43)-(44): G = [th4 c12 + th5 c1, th4 c12] [N m].
inline Vec2 gravity(const Vec5& th, const Trig& t) noexcept {
  return Vec2(th[3] * t.c12 + th[4] * t.c1, th[3] * t.c12);
}

/// M a + C(q, qd) v + G evaluated directly (the reference the regressors are tested against).
inline Vec2 inverse_dynamics(const Vec5& th, const Trig& t, const Vec2& qd, const Vec2& v,
                             const Vec2& a) noexcept {
  return mass_matrix(th, t) * a + coriolis_matrix(th, t, qd) * v + gravity(th, t);
}

/// Closed-form solve of the symmetric positive definite 2x2 system M x = b.
inline Vec2 solve_mass(const Mat2& M, const Vec2& b) noexcept {
  const double inv_det = 1.0 / (M(0, 0) * M(1, 1) - M(0, 1) * M(1, 0));
  return Vec2((M(1, 1) * b[0] - M(0, 1) * b[1]) * inv_det, (M(0, 0) * b[1] - M(1, 0) * b[0]) * inv_det);
}

}  // namespace rac
