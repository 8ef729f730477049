// rac/chain/momentum_regressor.hpp: the two regressors of the filtered torque model
// (rac/adaptation/filtered_regressor.hpp) of a serial chain, both N x 10N, in one pass:
//   Y_M(q, qd) theta = M(q) qd                                  (generalised momentum)
//   Y_2(q, qd) theta = g(q) - C(q, qd)^T qd = g(q) - dT/dq      (T = 1/2 qd^T M(q) qd)
// (C Christoffel: [C^T qd]_j = sum_ik Gamma_ijk qd_i qd_k = 1/2 qd^T dM/dq_j qd). Then
// M qdd + C qd + g = d/dt (Y_M theta) + Y_2 theta, the Euler-Lagrange form, which the
// composite law filters so that no acceleration is needed.
//
// Derivation, link frames (spatial.hpp), v_i the link velocity (v_i = X_{i,i-1} v_{i-1}
// + S_i qd_i), s_ji = S_j expressed in F_i (j <= i), r(s, x) the 1 x 10 row with
// r(s, x) pi = s^T I(pi) x (rac/chain/regressor.hpp):
//   M qd:  row j of M qd = sum_{i >= j} s_ji^T I_i v_i
//          =>  Y_M(j, block i) = r(s_ji, v_i)
//   dT/dq: T = sum_i 1/2 v_i^T I_i v_i, and only X_{j,j-1} depends on q_j, with
//          d/dq_j X_{j,j-1} = -S_j x X_{j,j-1}, so dv_j/dq_j = -S_j x (v_j - S_j qd_j) =
//          v_j x S_j and dv_i/dq_j = X_{i,i-1} dv_{i-1}/dq_j (i > j): c_ji := dv_i/dq_j
//          is c_jj = v_j x S_j carried outwards like s_ji, and
//          dT/dq_j = sum_{i >= j} c_ji^T I_i v_i  =>  r(c_ji, v_i)
//   g:     g_j = sum_{i >= j} s_ji^T I_i a_gi,  a_g0 = [0; -gravity],
//          a_gi = X_{i,i-1} a_g,i-1 (no velocity terms)  =>  r(s_ji, a_gi)
//   Y_2(j, block i) = r(s_ji, a_gi) - r(c_ji, v_i);   both blocks zero for j > i.
// Cost: N(N+1) motion transforms and 3 N(N+1)/2 rows r. Identities against CRBA,
// gravity_torque and coriolis_matrix in tests/cpp/test_chain.cpp. Writes data.Xup,
// data.v, data.a (the gravity accelerations), data.c and data.sj. noexcept,
// allocation-free.
#pragma once

#include "rac/chain/regressor.hpp"

namespace rac {

/// Y_M (M(q) qd) and Y_2 (g(q) - C(q, qd)^T qd) into Y_M, Y_2 (N x 10N each).
template <int N>
inline void momentum_regressors(const SerialChain<N>& model, ChainData<N>& data, const JointVecIn<N>& q,
                                const JointVecIn<N>& qd, ChainRegressor<N>& Y_M, ChainRegressor<N>& Y_2) noexcept {
  using namespace spatial;
  chain_detail::joint_transforms(model, data, q);
  const int n = model.dof();
  Y_M.resize(n, 10 * n);
  Y_2.resize(n, 10 * n);
  const Motion a0{Eigen::Vector3d::Zero(), Eigen::Vector3d(-model.gravity())};
  for (int i = 0; i < n; ++i) {
    const Motion vJ = chain_detail::joint_motion(model, i, qd[i]);
    if (i == 0) {
      data.v[0] = vJ;
      data.a[0] = motion_to_child(data.Xup[0], a0);
    } else {
      data.v[i] = motion_to_child(data.Xup[i], data.v[i - 1]) + vJ;
      data.a[i] = motion_to_child(data.Xup[i], data.a[i - 1]);
    }
    for (int j = 0; j < i; ++j) {
      data.sj[j] = motion_to_child(data.Xup[i], data.sj[j]);
      data.c[j] = motion_to_child(data.Xup[i], data.c[j]);
    }
    data.sj[i] = chain_detail::joint_motion(model, i, 1.0);
    data.c[i] = cross(data.v[i], data.sj[i]);
    const Motion& vi = data.v[i];
    const Motion& gi = data.a[i];
    for (int j = 0; j <= i; ++j) {
      Eigen::Matrix<double, 1, 10> ym = Eigen::Matrix<double, 1, 10>::Zero();
      Eigen::Matrix<double, 1, 10> y2 = Eigen::Matrix<double, 1, 10>::Zero();
      chain_detail::inertia_row(ym, 1.0, data.sj[j], vi);
      chain_detail::inertia_row(y2, 1.0, data.sj[j], gi);
      chain_detail::inertia_row(y2, -1.0, data.c[j], vi);
      Y_M.template block<1, 10>(j, 10 * i) = ym;
      Y_2.template block<1, 10>(j, 10 * i) = y2;
    }
    for (int j = i + 1; j < n; ++j) {
      Y_M.template block<1, 10>(j, 10 * i).setZero();
      Y_2.template block<1, 10>(j, 10 * i).setZero();
    }
  }
}

}  // namespace rac
