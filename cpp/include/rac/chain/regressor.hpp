// rac/chain/regressor.hpp: the Slotine-Li regressor Y_sl(q, qd, v, a) (N x 10N),
//   Y_sl(q, qd, v, a) theta = M(q) a + C(q, qd) v + g(q)   (C Christoffel),
// in one recursive pass (no per-column passes, no finite differences).
//
// Link i's force in the two-velocity recursion (rnea_slotine_li.hpp) is linear in
// its parameters pi_i: f_i = I(pi_i) a_i + 1/2 (v_i x* I(pi_i) w_i + w_i x* I(pi_i) v_i).
// Joint j <= i carries tau_j += s_ji^T f_i, with s_ji = S_j expressed in F_i; for
// j > i the block is zero (Y is block upper triangular). With r(s, x) the 1 x 10
// row such that r(s, x) pi = s^T I(pi) x,
//   r(s, x) = [s_v.x_v,  (x_v x s_w - x_w x s_v)^T,
//              s_w0 x_w0, s_w0 x_w1 + s_w1 x_w0, s_w1 x_w1, s_w0 x_w2 + s_w2 x_w0,
//              s_w1 x_w2 + s_w2 x_w1, s_w2 x_w2]          (order of spatial.hpp)
// and s^T (m x* F) = -(m x s)^T F,
//   Y(j, block i) = r(s_ji, a_i) - 1/2 r(v_i x s_ji, w_i) - 1/2 r(w_i x s_ji, v_i).
// The pass: forward as in rnea_slotine_li; s_ii = S_i, s_ji = X_{i,i-1} s_j,i-1.
// Cost: N(N+1)/2 motion transforms and 3 N(N+1)/2 rows r. Writes data.Xup, data.v,
// data.w, data.a, data.sj. noexcept, allocation-free.
#pragma once

#include "rac/chain/rnea_slotine_li.hpp"

namespace rac {

namespace chain_detail {

/// row += c * r(s, x) (see the header comment).
template <typename Row>
inline void add_inertia_row(Row&& row, double c, const spatial::Motion& s, const spatial::Motion& x) noexcept {
  const Eigen::Vector3d hv = x.v.cross(s.w) - x.w.cross(s.v);
  const Eigen::Vector3d& sw = s.w;
  const Eigen::Vector3d& xw = x.w;
  row[0] += c * s.v.dot(x.v);
  row[1] += c * hv[0];
  row[2] += c * hv[1];
  row[3] += c * hv[2];
  row[4] += c * (sw[0] * xw[0]);
  row[5] += c * (sw[0] * xw[1] + sw[1] * xw[0]);
  row[6] += c * (sw[1] * xw[1]);
  row[7] += c * (sw[0] * xw[2] + sw[2] * xw[0]);
  row[8] += c * (sw[1] * xw[2] + sw[2] * xw[1]);
  row[9] += c * (sw[2] * xw[2]);
}

}  // namespace chain_detail

/// Y_sl(q, qd, v, a) into Y (N x 10N); column block i = link i's 10 parameters.
template <int N>
inline void regressor_slotine_li(const SerialChain<N>& model, ChainData<N>& data, const JointVecIn<N>& q,
                                 const JointVecIn<N>& qd, const JointVecIn<N>& v, const JointVecIn<N>& a,
                                 ChainRegressor<N>& Y) noexcept {
  using namespace spatial;
  chain_detail::joint_transforms(model, data, q);
  chain_detail::slotine_li_forward(model, data, qd, v, a, true);
  for (int i = 0; i < N; ++i) {
    for (int j = 0; j < i; ++j) data.sj[j] = motion_to_child(data.Xup[i], data.sj[j]);
    data.sj[i] = chain_detail::joint_motion(model, i, 1.0);
    const Motion& vi = data.v[i];
    const Motion& wi = data.w[i];
    const Motion& ai = data.a[i];
    for (int j = 0; j <= i; ++j) {
      const Motion& s = data.sj[j];
      Eigen::Matrix<double, 1, 10> row = Eigen::Matrix<double, 1, 10>::Zero();
      chain_detail::add_inertia_row(row, 1.0, s, ai);
      chain_detail::add_inertia_row(row, -0.5, cross(vi, s), wi);
      chain_detail::add_inertia_row(row, -0.5, cross(wi, s), vi);
      Y.template block<1, 10>(j, 10 * i) = row;
    }
    for (int j = i + 1; j < N; ++j) Y.template block<1, 10>(j, 10 * i).setZero();
  }
}

}  // namespace rac
