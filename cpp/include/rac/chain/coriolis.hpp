// rac/chain/coriolis.hpp: the Christoffel-consistent Coriolis matrix C(q, qd)
// (Mdot - 2 C skew; C(q, x) y = C(q, y) x), column by column from the two-velocity
// recursion of rnea_slotine_li.hpp with v = e_k, a = 0 and no gravity:
//   C(q, qd) e_k = M(q) 0 + C(q, qd) e_k.
// The link velocities v_i (from qd) and I_i v_i are computed once; for column k the
// second velocity w_i vanishes for i < k, so column k's forward pass starts at link
// k:  w_k = S_k,  w_i = X_{i,i-1} w_{i-1};
//     c_k = 1/2 (v_k x S_k + S_k x S_k qd_k),  c_i = X_{i,i-1} c_{i-1} + 1/2 w_i x S_i qd_i
//     f_i = I_i c_i + 1/2 (v_i x* I_i w_i + w_i x* I_i v_i)   (i >= k),
// then the backward pass to the base. O(N^2) work. The overload with theta uses
// those parameters. Writes data.Xup, data.v, data.w, data.a, data.f. noexcept,
// allocation-free.
#pragma once

#include "rac/chain/kinematics.hpp"

namespace rac {

/// C(q, qd) with the inertial parameters theta.
template <int N>
inline void coriolis_matrix(const SerialChain<N>& model, ChainData<N>& data, const ChainParamsIn<N>& theta,
                            const JointVecIn<N>& q, const JointVecIn<N>& qd, JointMat<N>& C) noexcept {
  using namespace spatial;
  const int n = model.dof();
  C.resize(n, n);
  chain_detail::joint_transforms(model, data, q);
  constexpr int kMax = max_joints_v<N>;
  std::array<Inertia, kMax> I;
  std::array<Force, kMax> Iv;
  std::array<Motion, kMax> vJ;
  for (int i = 0; i < n; ++i) {
    vJ[i] = chain_detail::joint_motion(model, i, qd[i]);
    data.v[i] = (i == 0) ? vJ[0] : motion_to_child(data.Xup[i], data.v[i - 1]) + vJ[i];
    I[i] = from_parameters(theta.template segment<10>(10 * i));
    Iv[i] = apply(I[i], data.v[i]);
  }
  for (int k = 0; k < n; ++k) {
    for (int i = k; i < n; ++i) {
      if (i == k) {
        data.w[i] = chain_detail::joint_motion(model, i, 1.0);
        data.a[i] = 0.5 * (cross(data.v[i], data.w[i]) + cross(data.w[i], vJ[i]));
      } else {
        data.w[i] = motion_to_child(data.Xup[i], data.w[i - 1]);
        data.a[i] = motion_to_child(data.Xup[i], data.a[i - 1]) + 0.5 * cross(data.w[i], vJ[i]);
      }
      data.f[i] = apply(I[i], data.a[i]) +
                  0.5 * (cross_force(data.v[i], apply(I[i], data.w[i])) + cross_force(data.w[i], Iv[i]));
    }
    for (int i = n - 1; i >= 0; --i) {
      C(i, k) = chain_detail::joint_project(model, i, data.f[i]);
      if (i > 0) {
        const Force up = force_to_parent(data.Xup[i], data.f[i]);
        data.f[i - 1] = (i - 1 >= k) ? data.f[i - 1] + up : up;
      }
    }
  }
}

/// C(q, qd) with the model's parameters.
template <int N>
inline void coriolis_matrix(const SerialChain<N>& model, ChainData<N>& data, const JointVecIn<N>& q,
                            const JointVecIn<N>& qd, JointMat<N>& C) noexcept {
  coriolis_matrix(model, data, model.parameters(), q, qd, C);
}

}  // namespace rac
