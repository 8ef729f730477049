// rac/chain/aba.hpp: forward dynamics qdd = M(q)^-1 (tau - C(q, qd) qd - g(q)),
// two ways (the bench measures both; the plant uses aba):
//
// 1. The articulated-body algorithm (Featherstone 2008, table 7.1), link frames,
//    6x6 articulated inertias IA in [angular; linear] blocks:
//   forward  (i = 1..N):  v_i = X_{i,i-1} v_{i-1} + S_i qd_i,  c_i = v_i x S_i qd_i,
//                         IA_i = I_i,  pA_i = v_i x* I_i v_i
//   backward (i = N..1):  U_i = IA_i S_i,  D_i = S_i^T U_i,  u_i = tau_i - S_i^T pA_i
//                         Ia = IA_i - U_i U_i^T / D_i,  pa = pA_i + Ia c_i + U_i u_i / D_i
//                         IA_{i-1} += X^T Ia X,  pA_{i-1} += X^T pa   (X = X_{i,i-1})
//   forward  (i = 1..N):  a_0 = [0; -gravity],  a' = X_{i,i-1} a_{i-1} + c_i
//                         qdd_i = (u_i - U_i^T a') / D_i,  a_i = a' + S_i qdd_i
//    X^T IA X for IA = [A B; B^T D], X = (R, p):  with A' = R A R^T, B' = R B R^T,
//    D' = R D R^T, P = S(p):  [A' + P B'^T - (B' + P D') P,  B' + P D';  (.)^T,  D'].
// 2. CRBA + Cholesky: M = crba(q), b = rnea(q, qd, 0), qdd = LLT(M).solve(tau - b)
//    (fixed-size Eigen::LLT in data.llt).
// Joint friction is not included (friction.hpp: add it to tau). The overloads with
// theta (10N) use those parameters. noexcept, allocation-free.
#pragma once

#include "rac/chain/crba.hpp"
#include "rac/chain/rnea.hpp"

namespace rac {

namespace chain_detail {

inline Vec6 to_vec6(const spatial::Force& f) noexcept {
  Vec6 r;
  r << f.n, f.f;
  return r;
}
inline spatial::Force to_force(const Vec6& x) noexcept { return {x.head<3>(), x.tail<3>()}; }

inline Eigen::Matrix<double, 6, 6> inertia_matrix(const spatial::Inertia& I) noexcept {
  Eigen::Matrix<double, 6, 6> A;
  const Eigen::Matrix3d Sh = spatial::skew(I.h);
  A.topLeftCorner<3, 3>() = I.I;
  A.topRightCorner<3, 3>() = Sh;
  A.bottomLeftCorner<3, 3>() = Sh.transpose();
  A.bottomRightCorner<3, 3>() = I.m * Eigen::Matrix3d::Identity();
  return A;
}

/// IA_parent += X^T Ia X (header comment), X = (R, p) = pose of the child in the parent.
inline void add_articulated_to_parent(const Transform& X, const Eigen::Matrix<double, 6, 6>& Ia,
                                      Eigen::Matrix<double, 6, 6>& out) noexcept {
  const Eigen::Matrix3d& R = X.R;
  const Eigen::Matrix3d A = R * Ia.topLeftCorner<3, 3>() * R.transpose();
  const Eigen::Matrix3d B = R * Ia.topRightCorner<3, 3>() * R.transpose();
  const Eigen::Matrix3d D = R * Ia.bottomRightCorner<3, 3>() * R.transpose();
  const Eigen::Matrix3d P = spatial::skew(X.p);
  const Eigen::Matrix3d BPD = B + P * D;
  out.topLeftCorner<3, 3>() += A + P * B.transpose() - BPD * P;
  out.topRightCorner<3, 3>() += BPD;
  out.bottomLeftCorner<3, 3>() += BPD.transpose();
  out.bottomRightCorner<3, 3>() += D;
}

}  // namespace chain_detail

/// qdd by the articulated-body algorithm, with the inertial parameters theta.
template <int N>
inline JointVec<N> aba(const SerialChain<N>& model, ChainData<N>& data, const ChainParamsIn<N>& theta,
                       const JointVecIn<N>& q, const JointVecIn<N>& qd, const JointVecIn<N>& tau) noexcept {
  using namespace spatial;
  chain_detail::joint_transforms(model, data, q);
  for (int i = 0; i < N; ++i) {
    const Motion vJ = chain_detail::joint_motion(model, i, qd[i]);
    if (i == 0) {
      data.v[0] = vJ;
      data.c[0] = Motion{};
    } else {
      data.v[i] = motion_to_child(data.Xup[i], data.v[i - 1]) + vJ;
      data.c[i] = cross(data.v[i], vJ);
    }
    const Inertia I = from_parameters(theta.template segment<10>(10 * i));
    data.IA[i] = chain_detail::inertia_matrix(I);
    data.pA[i] = chain_detail::to_vec6(cross_force(data.v[i], apply(I, data.v[i])));
  }
  for (int i = N - 1; i >= 0; --i) {
    const Eigen::Vector3d& ax = model.axis(i);
    if (model.is_revolute(i)) {
      data.U[i].noalias() = data.IA[i].template leftCols<3>() * ax;
      data.u[i] = tau[i] - ax.dot(data.pA[i].template head<3>());
    } else {
      data.U[i].noalias() = data.IA[i].template rightCols<3>() * ax;
      data.u[i] = tau[i] - ax.dot(data.pA[i].template tail<3>());
    }
    data.D[i] = model.is_revolute(i) ? ax.dot(data.U[i].template head<3>()) : ax.dot(data.U[i].template tail<3>());
    if (i > 0) {
      const double invD = 1.0 / data.D[i];
      Eigen::Matrix<double, 6, 6> Ia = data.IA[i];
      Ia.noalias() -= (invD * data.U[i]) * data.U[i].transpose();
      Vec6 ci;
      ci << data.c[i].w, data.c[i].v;
      Vec6 pa = data.pA[i];
      pa.noalias() += Ia * ci;
      pa += (data.u[i] * invD) * data.U[i];
      chain_detail::add_articulated_to_parent(data.Xup[i], Ia, data.IA[i - 1]);
      data.pA[i - 1] += chain_detail::to_vec6(force_to_parent(data.Xup[i], chain_detail::to_force(pa)));
    }
  }
  JointVec<N> qdd;
  Motion a{Eigen::Vector3d::Zero(), -model.gravity()};
  for (int i = 0; i < N; ++i) {
    a = motion_to_child(data.Xup[i], a) + data.c[i];
    const double Ua = data.U[i].template head<3>().dot(a.w) + data.U[i].template tail<3>().dot(a.v);
    qdd[i] = (data.u[i] - Ua) / data.D[i];
    a = a + chain_detail::joint_motion(model, i, qdd[i]);
    data.a[i] = a;
  }
  return qdd;
}

/// qdd by the articulated-body algorithm, with the model's parameters.
template <int N>
inline JointVec<N> aba(const SerialChain<N>& model, ChainData<N>& data, const JointVecIn<N>& q, const JointVecIn<N>& qd,
                       const JointVecIn<N>& tau) noexcept {
  return aba(model, data, model.parameters(), q, qd, tau);
}

/// qdd by CRBA + Cholesky, with the inertial parameters theta (M left in data.M).
template <int N>
inline JointVec<N> forward_dynamics_crba(const SerialChain<N>& model, ChainData<N>& data, const ChainParamsIn<N>& theta,
                                         const JointVecIn<N>& q, const JointVecIn<N>& qd,
                                         const JointVecIn<N>& tau) noexcept {
  crba(model, data, theta, q, data.M);
  data.tmp = tau - rnea(model, data, theta, q, qd, JointVec<N>(JointVec<N>::Zero()));
  data.llt.compute(data.M);
  return data.llt.solve(data.tmp);
}

/// qdd by CRBA + Cholesky, with the model's parameters.
template <int N>
inline JointVec<N> forward_dynamics_crba(const SerialChain<N>& model, ChainData<N>& data, const JointVecIn<N>& q,
                                         const JointVecIn<N>& qd, const JointVecIn<N>& tau) noexcept {
  return forward_dynamics_crba(model, data, model.parameters(), q, qd, tau);
}

}  // namespace rac
