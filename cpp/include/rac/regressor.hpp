// rac/regressor.hpp: linear parameterisations of the arm dynamics (Property 3, eq. 4).
#pragma once

#include "rac/types.hpp"

namespace rac {

/// Slotine-Li regressor (docs/errata.md, C2), Ysl theta = M a + C(q, qd) v + G:
///   row 1 = [a1+a2, c2 (2 a1 + a2) - s2 (qd2 v1 + (qd1+qd2) v2), a1, c12, c1]
///   row 2 = [a1+a2, c2 a1 + s2 qd1 v1,                            0,  c12, 0 ]
/// With v = qd_p, a = qdd_p this is the form in which eq. (38) is implemented.
inline Mat25 regressor_slotine_li(const Trig& t, const Vec2& qd, const Vec2& v, const Vec2& a) noexcept {
  Mat25 Y;
  const double a12 = a[0] + a[1];
  Y << a12, t.c2 * (2.0 * a[0] + a[1]) - t.s2 * (qd[1] * v[0] + (qd[0] + qd[1]) * v[1]), a[0], t.c12, t.c1,
      a12, t.c2 * a[0] + t.s2 * qd[0] * v[0], 0.0, t.c12, 0.0;
  return Y;
}

/// Table 3 (corrected, docs/errata.md A3), Y theta = M qdd + C qd + G; equals
/// regressor_slotine_li(t, qd, qd, qdd). W12 carries s2 qd2^2, W22 s2 qd1^2.
inline Mat25 regressor(const Trig& t, const Vec2& qd, const Vec2& qdd) noexcept {
  Mat25 Y;
  const double a12 = qdd[0] + qdd[1];
  Y << a12, t.c2 * (2.0 * qdd[0] + qdd[1]) - t.s2 * (qd[1] * qd[1] + 2.0 * qd[0] * qd[1]), qdd[0], t.c12,
      t.c1, a12, t.c2 * qdd[0] + t.s2 * qd[0] * qd[0], 0.0, t.c12, 0.0;
  return Y;
}

}  // namespace rac
