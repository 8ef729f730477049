// rac/chain/crba.hpp: the joint-space inertia matrix M(q) by the composite-rigid-
// body algorithm (Featherstone 2008, table 6.2), in link frames:
//   Ic_i = I_i;  for i = N..1:
//     F = Ic_i S_i;  M_ii = S_i^T F
//     for j = i-1..1 (walking to the base):  F = X_{j+1,j}^T F;  M_ji = M_ij = S_j^T F
//     Ic_{i-1} += X_{i,i-1}^T Ic_i X_{i,i-1}   (inertia shift, spatial.hpp)
// Both triangles are filled (M symmetric to the last bit). The overload with theta
// (10N) uses those parameters. Writes data.Xup, data.Ic. noexcept, no allocation.
#pragma once

#include "rac/chain/kinematics.hpp"

namespace rac {

/// M(q) with the inertial parameters theta.
template <int N>
inline void crba(const SerialChain<N>& model, ChainData<N>& data, const ChainParamsIn<N>& theta,
                 const JointVecIn<N>& q, JointMat<N>& M) noexcept {
  using namespace spatial;
  const int n = model.dof();
  M.resize(n, n);
  chain_detail::joint_transforms(model, data, q);
  for (int i = 0; i < n; ++i) data.Ic[i] = from_parameters(theta.template segment<10>(10 * i));
  for (int i = n - 1; i >= 0; --i) {
    const Inertia& Ic = data.Ic[i];
    const Eigen::Vector3d& ax = model.axis(i);
    Force F;  // Ic S_i: S = [a; 0] (revolute) or [0; a] (prismatic)
    if (model.is_revolute(i)) {
      F.n.noalias() = Ic.I * ax;
      F.f = ax.cross(Ic.h);
      M(i, i) = ax.dot(F.n);
    } else {
      F.n = Ic.h.cross(ax);
      F.f = Ic.m * ax;
      M(i, i) = ax.dot(F.f);
    }
    for (int j = i; j > 0; --j) {
      F = force_to_parent(data.Xup[j], F);
      M(j - 1, i) = M(i, j - 1) = chain_detail::joint_project(model, j - 1, F);
    }
    if (i > 0) data.Ic[i - 1] = data.Ic[i - 1] + inertia_to_parent(data.Xup[i], data.Ic[i]);
  }
}

/// M(q) with the model's parameters.
template <int N>
inline void crba(const SerialChain<N>& model, ChainData<N>& data, const JointVecIn<N>& q, JointMat<N>& M) noexcept {
  crba(model, data, model.parameters(), q, M);
}

}  // namespace rac
