// rac/chain/friction.hpp: joint friction torque (URDF <dynamics damping friction>):
//   tau_f,i = -damping_i qd_i - friction_i sgn_eps(qd_i)
// with sgn_eps(x) = tanh(x / eps) for eps > 0 (smooth: RK4 keeps its order) and,
// for eps = 0, the sign with sgn(0) = 0. eps [rad/s or m/s]. noexcept, no allocation.
#pragma once

#include <cmath>

#include "rac/chain/model.hpp"

namespace rac {

/// sgn_eps(x) of the header comment.
inline double smooth_sign(double x, double eps) noexcept {
  if (eps > 0.0) return std::tanh(x / eps);
  return (x > 0.0) ? 1.0 : ((x < 0.0) ? -1.0 : 0.0);
}

/// The friction torque at qd (a torque acting on the joints: add it to the drive torque).
template <int N>
inline JointVec<N> friction_torque(const SerialChain<N>& model, const JointVecIn<N>& qd, double eps = 0.0) noexcept {
  const int n = model.dof();
  JointVec<N> t = uninitialised<JointVec<N>>(n);
  for (int i = 0; i < n; ++i) t[i] = -model.damping()[i] * qd[i] - model.friction()[i] * smooth_sign(qd[i], eps);
  return t;
}

}  // namespace rac
