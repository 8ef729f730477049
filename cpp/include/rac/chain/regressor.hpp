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
// By bilinearity the last two terms are r(t, w_i) + r(u, v_i) with t = -1/2 v_i x s_ji,
// u = -1/2 w_i x s_ji; the three rows are summed entry by entry, written in place.
// The pass: forward as in rnea_slotine_li; s_ii = S_i, s_ji = X_{i,i-1} s_j,i-1.
// Cost: N(N+1)/2 motion transforms and 3 N(N+1)/2 rows r. Writes data.Xup, data.v,
// data.w, data.a, data.sj. noexcept, allocation-free.
#pragma once

#include "rac/chain/rnea_slotine_li.hpp"

namespace rac {

namespace chain_detail {
/// row += c * r(s, x), r(s, x) pi = s^T I(pi) x (the row of the header comment,
/// spatial.hpp's parameter order).
template <typename Row>
inline void inertia_row(Row& row, double c, const spatial::Motion& s, const spatial::Motion& x) noexcept {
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
  const int n = model.dof();
  Y.resize(n, 10 * n);
  chain_detail::slotine_li_forward(model, data, qd, v, a, true);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < i; ++j) data.sj[j] = motion_to_child(data.Xup[i], data.sj[j]);
    data.sj[i] = chain_detail::joint_motion(model, i, 1.0);
    const Motion& vi = data.v[i];
    const Motion& wi = data.w[i];
    const Motion& ai = data.a[i];
    for (int j = 0; j <= i; ++j) {
      const Motion& s = data.sj[j];
      // t = -1/2 v_i x s, u = -1/2 w_i x s; row = r(s, a_i) + r(t, w_i) + r(u, v_i)
      const Eigen::Vector3d tw = -0.5 * vi.w.cross(s.w);
      const Eigen::Vector3d tv = -0.5 * (vi.w.cross(s.v) + vi.v.cross(s.w));
      const Eigen::Vector3d uw = -0.5 * wi.w.cross(s.w);
      const Eigen::Vector3d uv = -0.5 * (wi.w.cross(s.v) + wi.v.cross(s.w));
      const Eigen::Vector3d hh = ai.v.cross(s.w) - ai.w.cross(s.v) + wi.v.cross(tw) - wi.w.cross(tv) +
                                 vi.v.cross(uw) - vi.w.cross(uv);
      const Eigen::Vector3d& sw = s.w;
      const Eigen::Vector3d& xa = ai.w;
      const Eigen::Vector3d& xw = wi.w;
      const Eigen::Vector3d& xv = vi.w;
      double* y = &Y(j, 10 * i);  // column-major: the next column is n doubles on
      y[0] = s.v.dot(ai.v) + tv.dot(wi.v) + uv.dot(vi.v);
      y[n] = hh[0];
      y[2 * n] = hh[1];
      y[3 * n] = hh[2];
      y[4 * n] = sw[0] * xa[0] + tw[0] * xw[0] + uw[0] * xv[0];
      y[5 * n] = sw[0] * xa[1] + sw[1] * xa[0] + tw[0] * xw[1] + tw[1] * xw[0] + uw[0] * xv[1] + uw[1] * xv[0];
      y[6 * n] = sw[1] * xa[1] + tw[1] * xw[1] + uw[1] * xv[1];
      y[7 * n] = sw[0] * xa[2] + sw[2] * xa[0] + tw[0] * xw[2] + tw[2] * xw[0] + uw[0] * xv[2] + uw[2] * xv[0];
      y[8 * n] = sw[1] * xa[2] + sw[2] * xa[1] + tw[1] * xw[2] + tw[2] * xw[1] + uw[1] * xv[2] + uw[2] * xv[1];
      y[9 * n] = sw[2] * xa[2] + tw[2] * xw[2] + uw[2] * xv[2];
    }
    for (int j = i + 1; j < n; ++j) Y.template block<1, 10>(j, 10 * i).setZero();
  }
}

}  // namespace rac
