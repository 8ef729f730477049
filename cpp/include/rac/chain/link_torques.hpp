// rac/chain/link_torques.hpp: each link's share of the inverse dynamics and the last
// link's regressor block, in one RNEA pass (without the N x 10N regressor).
//
// In RNEA (rnea.hpp; one velocity, gravity as a base acceleration) link i's force
//   f_i = I_i a_i + v_i x* I_i v_i
// is what link i alone asks of the joints: joint j carries the share
//   C(j, i) = s_ji . f_i   (j <= i),   C(j, i) = 0   (j > i),
// s_ji = S_j expressed in F_i (as in regressor.hpp). With Y = regressor_slotine_li(q,
// qd, qd, qdd) (v = qd: the two-velocity recursion is RNEA) and Y_i its column block i,
//   C(:, i) = Y_i theta_i,     sum_i C(:, i) = Y theta = rnea(q, qd, qdd).
// The power m . f does not depend on the frame both are expressed in ((X m) . (X* f) =
// m . f), so each product is taken in the base frame, s_j^0 = oX_j S_j and
// f_i^0 = oX_i* f_i: one transform per joint and per link instead of the regressor's
// N(N+1)/2, then N(N+1)/2 six-term dot products.
// The last link's block (its 10 columns, the only ones a payload at the tip changes):
// at v = qd the row of regressor.hpp is, with s = s_jN and t = -v_N x s (in F_N),
//   Y_N(j, :) = r(s, a_N) + r(t, v_N),
// r(s, x) the 1 x 10 row with r(s, x) pi = s^T I(pi) x (regressor.hpp), and
// s_jN = oX_N^-1 s_j^0. The overload with a frame T fixed to link N (pose in F_N) gives
// the block for parameters expressed in T (Y_N(T) pi = Y_N pi_N, pi_N = pi shifted from
// T to F_N: SerialChain::payload_in_last_frame for T = tip): the same rows with s, a_N,
// v_N expressed in T.
// Cost: RNEA's forward pass, N - 1 pose compositions, about 3N transforms, N(N+1)/2
// dot products and N rows r. Writes data.Xup, data.oMi, data.oMtip, data.v, data.a,
// data.f (link forces f_i in F_i, not accumulated) and data.sj (here: the joint axes in
// the base frame). noexcept, allocation-free.
#pragma once

#include "rac/chain/rnea.hpp"  // rnea_forward (includes kinematics.hpp)

namespace rac {

namespace chain_detail {

/// r(s, a) + r(t, v), the 10 entries of regressor.hpp's row (order of spatial.hpp).
inline void regressor_row(const spatial::Motion& s, const spatial::Motion& a, const spatial::Motion& t,
                          const spatial::Motion& v, double* y, int stride) noexcept {
  const Eigen::Vector3d hh = a.v.cross(s.w) - a.w.cross(s.v) + v.v.cross(t.w) - v.w.cross(t.v);
  const Eigen::Vector3d& sw = s.w;
  const Eigen::Vector3d& xa = a.w;
  const Eigen::Vector3d& tw = t.w;
  const Eigen::Vector3d& xv = v.w;
  y[0] = s.v.dot(a.v) + t.v.dot(v.v);
  y[stride] = hh[0];
  y[2 * stride] = hh[1];
  y[3 * stride] = hh[2];
  y[4 * stride] = sw[0] * xa[0] + tw[0] * xv[0];
  y[5 * stride] = sw[0] * xa[1] + sw[1] * xa[0] + tw[0] * xv[1] + tw[1] * xv[0];
  y[6 * stride] = sw[1] * xa[1] + tw[1] * xv[1];
  y[7 * stride] = sw[0] * xa[2] + sw[2] * xa[0] + tw[0] * xv[2] + tw[2] * xv[0];
  y[8 * stride] = sw[1] * xa[2] + sw[2] * xa[1] + tw[1] * xv[2] + tw[2] * xv[1];
  y[9 * stride] = sw[2] * xa[2] + tw[2] * xv[2];
}

/// The pass of link_torques; `last` (pose in F_N of the frame of the last block) or null for F_N.
template <int N>
inline JointVec<N> link_torques_pass(const SerialChain<N>& model, ChainData<N>& data, const ChainParamsIn<N>& theta,
                                     const JointVecIn<N>& q, const JointVecIn<N>& qd, const JointVecIn<N>& qdd,
                                     JointMat<N>& C, JointRowsMat<N, 10>& Y_last,
                                     const Transform* last) noexcept {
  using namespace spatial;
  const int n = model.dof();
  C.resize(n, n);
  Y_last.resize(n, 10);
  joint_transforms(model, data, q);
  world_poses(model, data);
  rnea_forward(model, data, theta, qd, qdd);  // data.v, data.a, data.f (rnea.hpp)
  Force f0[max_joints_v<N>];  // f_i in the base frame
  for (int i = 0; i < n; ++i) {
    f0[i] = force_to_parent(data.oMi[i], data.f[i]);
    Motion& s = data.sj[i];  // S_i in the base frame: oX_i S_i
    if (model.is_revolute(i)) {
      s.w.noalias() = data.oMi[i].R * model.axis(i);
      s.v = data.oMi[i].p.cross(s.w);
    } else {
      s.w.setZero();
      s.v.noalias() = data.oMi[i].R * model.axis(i);
    }
  }
  JointVec<N> tau = JointVec<N>::Zero(n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j <= i; ++j) C(j, i) = dot(data.sj[j], f0[i]);
    for (int j = i + 1; j < n; ++j) C(j, i) = 0.0;
    tau += C.col(i);
  }
  // the last block: s_jN, a_N, v_N in F_N (or in the frame `last` on link N)
  const Transform oMl = last ? compose(data.oMi[n - 1], *last) : data.oMi[n - 1];
  const Motion aN = last ? motion_to_child(*last, data.a[n - 1]) : data.a[n - 1];
  const Motion vN = last ? motion_to_child(*last, data.v[n - 1]) : data.v[n - 1];
  for (int j = 0; j < n; ++j) {
    const Motion s = motion_to_child(oMl, data.sj[j]);
    const Motion t{-vN.w.cross(s.w), -(vN.w.cross(s.v) + vN.v.cross(s.w))};
    regressor_row(s, aN, t, vN, &Y_last(j, 0), n);
  }
  return tau;
}

}  // namespace chain_detail

/// rnea(q, qd, qdd) with theta, returned; C(j, i) = joint j's share of link i's force
/// (C(:, i) = Y_i theta_i, upper triangular) and Y_last = the last link's 10 regressor
/// columns (Y.rightCols<10>() of regressor_slotine_li(q, qd, qd, qdd)).
template <int N>
inline JointVec<N> link_torques(const SerialChain<N>& model, ChainData<N>& data, const ChainParamsIn<N>& theta,
                                const JointVecIn<N>& q, const JointVecIn<N>& qd, const JointVecIn<N>& qdd,
                                JointMat<N>& C, JointRowsMat<N, 10>& Y_last) noexcept {
  return chain_detail::link_torques_pass(model, data, theta, q, qd, qdd, C, Y_last, nullptr);
}

/// The same with the last block for parameters expressed in the frame T fixed to link N
/// (T = pose in F_N; Y_last = Y.rightCols<10>() times the shift of an inertia from T to F_N).
template <int N>
inline JointVec<N> link_torques(const SerialChain<N>& model, ChainData<N>& data, const ChainParamsIn<N>& theta,
                                const JointVecIn<N>& q, const JointVecIn<N>& qd, const JointVecIn<N>& qdd,
                                const Transform& T, JointMat<N>& C, JointRowsMat<N, 10>& Y_last) noexcept {
  return chain_detail::link_torques_pass(model, data, theta, q, qd, qdd, C, Y_last, &T);
}

}  // namespace rac
