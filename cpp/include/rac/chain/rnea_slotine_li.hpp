// rac/chain/rnea_slotine_li.hpp: the two-velocity (Slotine-Li) inverse dynamics
//   tau = M(q) a + C(q, qd) v + g(q),   C the Christoffel matrix,
// by one recursive pass.
//
// Why it is Christoffel-consistent. With Christoffel symbols Gamma_ijk (symmetric in
// j, k), C(q, x) y = sum_jk Gamma_ijk x_k y_j is a symmetric bilinear form in (x, y),
// and C(q, x) x is the velocity-product term of RNEA. So C(q, qd) v is the
// polarisation of RNEA's velocity products: each product of two velocity-linear
// quantities u(qd) o u'(qd) in the recursion is replaced by 1/2 [u(qd) o u'(v) +
// u(v) o u'(qd)]. The recursion (link frames, spatial.hpp; cf. spatial_v2_extended's
// ID_SlotineLi, which carries the same two velocities):
//   forward  (i = 1..N):  v_0 = w_0 = 0,  a_0 = [0; -gravity]
//     v_i = X_{i,i-1} v_{i-1} + S_i qd_i             (link velocity)
//     w_i = X_{i,i-1} w_{i-1} + S_i v_i              (second, "reference" velocity)
//     a_i = X_{i,i-1} a_{i-1} + S_i a_i + 1/2 (v_i x S_i v_i + w_i x S_i qd_i)
//     f_i = I_i a_i + 1/2 (v_i x* I_i w_i + w_i x* I_i v_i)
//   backward (i = N..1):  tau_i = S_i^T f_i,  f_{i-1} += X_{i,i-1}^T f_i
// With v = qd it is rnea (rnea.hpp). It then satisfies, for every x, y:
//   C(q, x) y = C(q, y) x  and  Mdot - 2 C skew  (tests/cpp/test_chain.cpp).
// The overload with theta (10N) uses those parameters (controllers adapt them).
// Writes data.Xup, data.v, data.w, data.a, data.f. noexcept, allocation-free.
#pragma once

#include "rac/chain/kinematics.hpp"

namespace rac {

namespace chain_detail {

/// Forward pass of the two-velocity recursion (data.v, data.w, data.a), after joint_transforms.
/// `with_gravity` false drops a_0 (the Coriolis matrix).
template <int N>
inline void slotine_li_forward(const SerialChain<N>& model, ChainData<N>& data, const JointVecIn<N>& qd,
                               const JointVecIn<N>& v, const JointVecIn<N>& a, bool with_gravity) noexcept {
  using namespace spatial;
  const Motion a0{Eigen::Vector3d::Zero(), with_gravity ? Eigen::Vector3d(-model.gravity()) : Eigen::Vector3d::Zero()};
  const int n = model.dof();
  for (int i = 0; i < n; ++i) {
    const Motion vJ = joint_motion(model, i, qd[i]);
    const Motion wJ = joint_motion(model, i, v[i]);
    const Motion aJ = joint_motion(model, i, a[i]);
    if (i == 0) {
      data.v[0] = vJ;
      data.w[0] = wJ;
      data.a[0] = motion_to_child(data.Xup[0], a0) + aJ;  // v_0 x wJ + w_0 x vJ = wJ x vJ + vJ x wJ = 0
    } else {
      data.v[i] = motion_to_child(data.Xup[i], data.v[i - 1]) + vJ;
      data.w[i] = motion_to_child(data.Xup[i], data.w[i - 1]) + wJ;
      data.a[i] = motion_to_child(data.Xup[i], data.a[i - 1]) + aJ +
                  0.5 * (cross(data.v[i], wJ) + cross(data.w[i], vJ));
    }
  }
}

/// Link forces f_i and the backward pass; returns tau.
template <int N>
inline JointVec<N> slotine_li_backward(const SerialChain<N>& model, ChainData<N>& data,
                                       const ChainParamsIn<N>& theta) noexcept {
  using namespace spatial;
  const int n = model.dof();
  for (int i = 0; i < n; ++i) {
    const Inertia I = from_parameters(theta.template segment<10>(10 * i));
    data.f[i] = apply(I, data.a[i]) +
                0.5 * (cross_force(data.v[i], apply(I, data.w[i])) + cross_force(data.w[i], apply(I, data.v[i])));
  }
  JointVec<N> tau = uninitialised<JointVec<N>>(n);
  for (int i = n - 1; i >= 0; --i) {
    tau[i] = joint_project(model, i, data.f[i]);
    if (i > 0) data.f[i - 1] = data.f[i - 1] + force_to_parent(data.Xup[i], data.f[i]);
  }
  return tau;
}

}  // namespace chain_detail

/// M(q) a + C(q, qd) v + g(q) with the inertial parameters theta (10N).
template <int N>
inline JointVec<N> rnea_slotine_li(const SerialChain<N>& model, ChainData<N>& data, const ChainParamsIn<N>& theta,
                                   const JointVecIn<N>& q, const JointVecIn<N>& qd, const JointVecIn<N>& v,
                                   const JointVecIn<N>& a) noexcept {
  chain_detail::joint_transforms(model, data, q);
  chain_detail::slotine_li_forward(model, data, qd, v, a, true);
  return chain_detail::slotine_li_backward(model, data, theta);
}

/// M(q) a + C(q, qd) v + g(q) with the model's parameters.
template <int N>
inline JointVec<N> rnea_slotine_li(const SerialChain<N>& model, ChainData<N>& data, const JointVecIn<N>& q,
                                   const JointVecIn<N>& qd, const JointVecIn<N>& v, const JointVecIn<N>& a) noexcept {
  return rnea_slotine_li(model, data, model.parameters(), q, qd, v, a);
}

}  // namespace rac
