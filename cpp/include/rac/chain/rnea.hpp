// rac/chain/rnea.hpp: recursive Newton-Euler inverse dynamics
//   tau = M(q) qdd + C(q, qd) qd + g(q)
// (Featherstone 2008, table 5.1), in link frames, gravity as a base acceleration:
//   forward  (i = 1..N):  v_0 = 0,  a_0 = [0; -gravity]
//     v_i = X_{i,i-1} v_{i-1} + S_i qd_i
//     a_i = X_{i,i-1} a_{i-1} + S_i qdd_i + v_i x S_i qd_i
//     f_i = I_i a_i + v_i x* I_i v_i
//   backward (i = N..1):  tau_i = S_i^T f_i,  f_{i-1} += X_{i,i-1}^T f_i
// Joint friction is not included (friction.hpp). The overload with theta (10N,
// order of spatial.hpp) uses those parameters instead of the model's.
// Writes data.Xup, data.v, data.a, data.f. noexcept, allocation-free.
#pragma once

#include "rac/chain/kinematics.hpp"

namespace rac {

namespace chain_detail {

/// The forward pass (header) after joint_transforms(q): data.v, data.a, data.f in link frames.
/// Shared by rnea and link_torques.hpp.
template <int N>
inline void rnea_forward(const SerialChain<N>& model, ChainData<N>& data, const ChainParamsIn<N>& theta,
                         const JointVecIn<N>& qd, const JointVecIn<N>& qdd) noexcept {
  using namespace spatial;
  const Motion a0{Eigen::Vector3d::Zero(), -model.gravity()};
  const int n = model.dof();
  for (int i = 0; i < n; ++i) {
    const Motion vJ = joint_motion(model, i, qd[i]);
    const Motion aJ = joint_motion(model, i, qdd[i]);
    if (i == 0) {
      data.v[0] = vJ;
      data.a[0] = motion_to_child(data.Xup[0], a0) + aJ;
    } else {
      data.v[i] = motion_to_child(data.Xup[i], data.v[i - 1]) + vJ;
      data.a[i] = motion_to_child(data.Xup[i], data.a[i - 1]) + aJ + cross(data.v[i], vJ);
    }
    const Inertia I = from_parameters(theta.template segment<10>(10 * i));
    data.f[i] = apply(I, data.a[i]) + cross_force(data.v[i], apply(I, data.v[i]));
  }
}

}  // namespace chain_detail

/// RNEA with the inertial parameters theta (10N).
template <int N>
inline JointVec<N> rnea(const SerialChain<N>& model, ChainData<N>& data, const ChainParamsIn<N>& theta,
                        const JointVecIn<N>& q, const JointVecIn<N>& qd, const JointVecIn<N>& qdd) noexcept {
  using namespace spatial;
  chain_detail::joint_transforms(model, data, q);
  chain_detail::rnea_forward(model, data, theta, qd, qdd);
  const int n = model.dof();
  JointVec<N> tau = uninitialised<JointVec<N>>(n);
  for (int i = n - 1; i >= 0; --i) {
    tau[i] = chain_detail::joint_project(model, i, data.f[i]);
    if (i > 0) data.f[i - 1] = data.f[i - 1] + force_to_parent(data.Xup[i], data.f[i]);
  }
  return tau;
}

/// RNEA with the model's parameters.
template <int N>
inline JointVec<N> rnea(const SerialChain<N>& model, ChainData<N>& data, const JointVecIn<N>& q,
                        const JointVecIn<N>& qd, const JointVecIn<N>& qdd) noexcept {
  return rnea(model, data, model.parameters(), q, qd, qdd);
}

}  // namespace rac
