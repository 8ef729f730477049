// rac/chain/gravity.hpp: the gravity torque g(q) (RNEA at qd = qdd = 0):
//   a_0 = [0; -gravity];  a_i = X_{i,i-1} a_{i-1};  f_i = I_i a_i
//   tau_i = S_i^T f_i,  f_{i-1} += X_{i,i-1}^T f_i
// The overload with theta (10N) uses those parameters. Writes data.Xup, data.a,
// data.f. noexcept, allocation-free.
#pragma once

#include "rac/chain/kinematics.hpp"

namespace rac {

/// g(q) with the inertial parameters theta.
template <int N>
inline JointVec<N> gravity_torque(const SerialChain<N>& model, ChainData<N>& data, const ChainParamsIn<N>& theta,
                                  const JointVecIn<N>& q) noexcept {
  using namespace spatial;
  const int n = model.dof();
  chain_detail::joint_transforms(model, data, q);
  Motion a{Eigen::Vector3d::Zero(), -model.gravity()};
  for (int i = 0; i < n; ++i) {
    a = motion_to_child(data.Xup[i], a);
    data.a[i] = a;
    data.f[i] = apply(from_parameters(theta.template segment<10>(10 * i)), a);
  }
  JointVec<N> tau = uninitialised<JointVec<N>>(n);
  for (int i = n - 1; i >= 0; --i) {
    tau[i] = chain_detail::joint_project(model, i, data.f[i]);
    if (i > 0) data.f[i - 1] = data.f[i - 1] + force_to_parent(data.Xup[i], data.f[i]);
  }
  return tau;
}

/// g(q) with the model's parameters.
template <int N>
inline JointVec<N> gravity_torque(const SerialChain<N>& model, ChainData<N>& data, const JointVecIn<N>& q) noexcept {
  return gravity_torque(model, data, model.parameters(), q);
}

}  // namespace rac
