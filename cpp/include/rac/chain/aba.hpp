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
//    IA is held by its blocks A, B, D (A, D symmetric: their upper triangles are
//    computed and mirrored, R S R^T as (R S) R^T on 6 entries). A revolute joint about
//    +z (S = [e_z; 0], the Panda's seven) takes U = column 2 of IA, D = IA(2, 2),
//    u = tau - pA_n,z, and Ia S = 0 there: row and column 2 of Ia's A block and row 2 of
//    its B block are not formed, A' = R_2 A_2 R_2^T, B' = R_2 B_2 R^T (R_2 the first
//    two columns of R); any other axis or a prismatic joint takes the general S.
// 2. CRBA + Cholesky: M = crba(q), b = rnea(q, qd, 0), qdd = LLT(M).solve(tau - b)
//    (fixed-size Eigen::LLT in data.llt).
// Joint friction is not included (friction.hpp: add it to tau). The overloads with
// theta (10N) use those parameters. noexcept, allocation-free.
#pragma once

#include <array>
#include <limits>

#include "rac/chain/crba.hpp"
#include "rac/chain/rnea.hpp"

namespace rac {

namespace chain_detail {

/// The 6x6 matrix of a rigid-body inertia, [I_o S(h); S(h)^T m 1] (spatial.hpp).
inline Eigen::Matrix<double, 6, 6> inertia_matrix(const spatial::Inertia& I) noexcept {
  Eigen::Matrix<double, 6, 6> A;
  const Eigen::Matrix3d Sh = spatial::skew(I.h);
  A.topLeftCorner<3, 3>() = I.I;
  A.topRightCorner<3, 3>() = Sh;
  A.bottomLeftCorner<3, 3>() = Sh.transpose();
  A.bottomRightCorner<3, 3>() = I.m * Eigen::Matrix3d::Identity();
  return A;
}

/// An articulated inertia [A B; B^T D] ([angular; linear] blocks) by its blocks; A and
/// D symmetric, kept exactly symmetric (every routine below computes their upper
/// triangle and mirrors it).
struct ArticulatedInertia {
  Eigen::Matrix3d A, B, D;
};

/// out = R S R^T for a symmetric S: T = R S, then the upper triangle of T R^T (mirrored).
inline void rotate_symmetric(const Eigen::Matrix3d& R, const Eigen::Matrix3d& S, Eigen::Matrix3d& out) noexcept {
  Eigen::Matrix3d T;
  T.noalias() = R * S;
  for (int r = 0; r < 3; ++r)
    for (int c = r; c < 3; ++c) {
      const double x = T(r, 0) * R(c, 0) + T(r, 1) * R(c, 1) + T(r, 2) * R(c, 2);
      out(r, c) = x;
      out(c, r) = x;
    }
}

/// IA_parent += X^T Ia X (header comment), X = (R, p) = pose of the child in the parent:
/// with P = S(p) and P^T = -P, (P B'^T)(r, c) = (p x B'_c)_r and (BPD P)(r, c) =
/// -(p x BPD_r)_c (B'_c, BPD_r: rows c of B', r of BPD), on the upper triangle of the
/// (symmetric) angular block. kZeroZ: row and column 2 of Ia.A and row 2 of Ia.B are
/// zero and not read (Ia S = 0 after the update of a revolute joint about z), so that
/// A' = R_2 A_2 R_2^T and B' = R_2 B_2 R^T (R_2 the first two columns of R).
template <bool kZeroZ>
inline void add_articulated_to_parent(const Transform& X, const ArticulatedInertia& Ia,
                                      ArticulatedInertia& out) noexcept {
  const Eigen::Matrix3d& R = X.R;
  const Eigen::Vector3d& p = X.p;
  Eigen::Matrix3d A, D, T, B, BPD;
  if (kZeroZ) {
    Eigen::Matrix<double, 3, 2> T2;
    T2.noalias() = R.template leftCols<2>() * Ia.A.template topLeftCorner<2, 2>();
    for (int r = 0; r < 3; ++r)
      for (int c = r; c < 3; ++c) {
        const double x = T2(r, 0) * R(c, 0) + T2(r, 1) * R(c, 1);
        A(r, c) = x;
        A(c, r) = x;
      }
    T.noalias() = R.template leftCols<2>() * Ia.B.template topRows<2>();
  } else {
    rotate_symmetric(R, Ia.A, A);
    T.noalias() = R * Ia.B;
  }
  B.noalias() = T * R.transpose();
  rotate_symmetric(R, Ia.D, D);
  for (int c = 0; c < 3; ++c) BPD.col(c) = B.col(c) + p.cross(D.col(c));
  Eigen::Matrix3d E, F;  // E.col(c) = p x B'_c, F.col(r) = p x BPD_r
  for (int k = 0; k < 3; ++k) {
    E.col(k) = p.cross(Eigen::Vector3d(B.row(k).transpose()));
    F.col(k) = p.cross(Eigen::Vector3d(BPD.row(k).transpose()));
  }
  for (int r = 0; r < 3; ++r)
    for (int c = r; c < 3; ++c) {
      const double x = out.A(r, c) + A(r, c) + E(r, c) + F(c, r);
      out.A(r, c) = x;
      out.A(c, r) = x;
    }
  out.B += BPD;
  out.D += D;
}

}  // namespace chain_detail

namespace chain_detail {

/// The articulated-body algorithm after joint_transforms(model, data, q) (data.Xup
/// current for q): qdd. IA is held by its blocks (ArticulatedInertia) on the stack;
/// writes data.v, data.c, data.U, data.D, data.u, data.a.
template <int N>
inline JointVec<N> aba_from_transforms(const SerialChain<N>& model, ChainData<N>& data, const ChainParamsIn<N>& theta,
                                       const JointVecIn<N>& qd, const JointVecIn<N>& tau) noexcept {
  using namespace spatial;
  const int n = model.dof();
  data.D.resize(n);
  data.u.resize(n);
  std::array<ArticulatedInertia, max_joints_v<N>> IA;
  std::array<Force, max_joints_v<N>> pA;
  for (int i = 0; i < n; ++i) {
    const Motion vJ = joint_motion(model, i, qd[i]);
    if (i == 0) {
      data.v[0] = vJ;
      data.c[0] = Motion{};
    } else {
      data.v[i] = motion_to_child(data.Xup[i], data.v[i - 1]) + vJ;
      data.c[i] = cross(data.v[i], vJ);
    }
    const Inertia I = from_parameters(theta.template segment<10>(10 * i));
    ArticulatedInertia& Ai = IA[i];
    Ai.A = I.I;
    Ai.B = skew(I.h);
    Ai.D = I.m * Eigen::Matrix3d::Identity();
    pA[i] = cross_force(data.v[i], apply(I, data.v[i]));
  }
  for (int i = n - 1; i >= 0; --i) {
    const Eigen::Vector3d& ax = model.axis(i);
    const ArticulatedInertia& Ai = IA[i];
    const Force& pAi = pA[i];
    const bool zrev = model.is_revolute(i) && ax[0] == 0.0 && ax[1] == 0.0 && ax[2] == 1.0;
    Eigen::Vector3d Ut, Ub;  // U = IA S = [Ut; Ub]
    double Di, ui;
    if (zrev) {  // S = [e_z; 0]: U = column 2 of IA
      Ut = Ai.A.col(2);
      Ub = Ai.B.row(2).transpose();
      Di = Ai.A(2, 2);
      ui = tau[i] - pAi.n[2];
    } else if (model.is_revolute(i)) {
      Ut.noalias() = Ai.A * ax;
      Ub.noalias() = Ai.B.transpose() * ax;
      Di = ax.dot(Ut);
      ui = tau[i] - ax.dot(pAi.n);
    } else {
      Ut.noalias() = Ai.B * ax;
      Ub.noalias() = Ai.D * ax;
      Di = ax.dot(Ub);
      ui = tau[i] - ax.dot(pAi.f);
    }
    data.U[i] << Ut, Ub;
    data.D[i] = Di;
    data.u[i] = ui;
    if (i == 0) break;
    const double invD = 1.0 / Di;
    const Eigen::Vector3d wt = invD * Ut, wb = invD * Ub;  // U / D
    const Motion& ci = data.c[i];
    ArticulatedInertia Ia;  // IA - U U^T / D
    Force pa;                             // pA + Ia c + U u / D
    for (int r = 0; r < 3; ++r)
      for (int c = r; c < 3; ++c) {
        const double d = Ai.D(r, c) - wb[r] * Ub[c];
        Ia.D(r, c) = d;
        Ia.D(c, r) = d;
      }
    if (zrev) {  // row and column 2 of Ia.A, row 2 of Ia.B: zero (Ia S = 0), not formed
      for (int r = 0; r < 2; ++r)
        for (int c = r; c < 2; ++c) {
          const double a = Ai.A(r, c) - wt[r] * Ut[c];
          Ia.A(r, c) = a;
          Ia.A(c, r) = a;
        }
      Ia.B.template topRows<2>().noalias() = Ai.B.template topRows<2>() - wt.template head<2>() * Ub.transpose();
      pa.n.template head<2>().noalias() = Ia.A.template topLeftCorner<2, 2>() * ci.w.template head<2>();
      pa.n.template head<2>().noalias() += Ia.B.template topRows<2>() * ci.v;
      pa.n[2] = 0.0;
      pa.f.noalias() = Ia.B.template topRows<2>().transpose() * ci.w.template head<2>();
    } else {
      for (int r = 0; r < 3; ++r)
        for (int c = r; c < 3; ++c) {
          const double a = Ai.A(r, c) - wt[r] * Ut[c];
          Ia.A(r, c) = a;
          Ia.A(c, r) = a;
        }
      Ia.B.noalias() = Ai.B - wt * Ub.transpose();
      pa.n.noalias() = Ia.A * ci.w;
      pa.n.noalias() += Ia.B * ci.v;
      pa.f.noalias() = Ia.B.transpose() * ci.w;
    }
    pa.n += pAi.n + ui * wt;
    pa.f.noalias() += Ia.D * ci.v;
    pa.f += pAi.f + ui * wb;
    if (zrev)
      add_articulated_to_parent<true>(data.Xup[i], Ia, IA[i - 1]);
    else
      add_articulated_to_parent<false>(data.Xup[i], Ia, IA[i - 1]);
    pA[i - 1] = pA[i - 1] + force_to_parent(data.Xup[i], pa);
  }
  JointVec<N> qdd = uninitialised<JointVec<N>>(n);
  Motion a{Eigen::Vector3d::Zero(), -model.gravity()};
  for (int i = 0; i < n; ++i) {
    a = motion_to_child(data.Xup[i], a) + data.c[i];
    const double Ua = data.U[i].template head<3>().dot(a.w) + data.U[i].template tail<3>().dot(a.v);
    qdd[i] = (data.u[i] - Ua) / data.D[i];
    a = a + joint_motion(model, i, qdd[i]);
    data.a[i] = a;
  }
  return qdd;
}

}  // namespace chain_detail

/// qdd by the articulated-body algorithm, with the inertial parameters theta.
template <int N>
inline JointVec<N> aba(const SerialChain<N>& model, ChainData<N>& data, const ChainParamsIn<N>& theta,
                       const JointVecIn<N>& q, const JointVecIn<N>& qd, const JointVecIn<N>& tau) noexcept {
  chain_detail::joint_transforms(model, data, q);
  return chain_detail::aba_from_transforms(model, data, theta, qd, tau);
}

/// qdd by the articulated-body algorithm, with the model's parameters.
template <int N>
inline JointVec<N> aba(const SerialChain<N>& model, ChainData<N>& data, const JointVecIn<N>& q, const JointVecIn<N>& qd,
                       const JointVecIn<N>& tau) noexcept {
  return aba(model, data, model.parameters(), q, qd, tau);
}

/// qdd by CRBA + Cholesky, with the inertial parameters theta (M left in data.M). When
/// M is not positive definite (a parameter set that is not physical, or one that
/// overflows) there is no qdd: every entry is NaN, never the solve of a partial factor,
/// so that a caller's finiteness check sees it (rac.Arm names theta; the closed loops
/// report divergence).
template <int N>
inline JointVec<N> forward_dynamics_crba(const SerialChain<N>& model, ChainData<N>& data, const ChainParamsIn<N>& theta,
                                         const JointVecIn<N>& q, const JointVecIn<N>& qd,
                                         const JointVecIn<N>& tau) noexcept {
  crba(model, data, theta, q, data.M);
  data.tmp = tau - rnea(model, data, theta, q, qd, JointVec<N>(JointVec<N>::Zero(model.dof())));
  data.llt.compute(data.M);
  if (data.llt.info() != Eigen::Success)
    return JointVec<N>::Constant(model.dof(), std::numeric_limits<double>::quiet_NaN());
  return data.llt.solve(data.tmp);
}

/// qdd by CRBA + Cholesky, with the model's parameters.
template <int N>
inline JointVec<N> forward_dynamics_crba(const SerialChain<N>& model, ChainData<N>& data, const JointVecIn<N>& q,
                                         const JointVecIn<N>& qd, const JointVecIn<N>& tau) noexcept {
  return forward_dynamics_crba(model, data, model.parameters(), q, qd, tau);
}

}  // namespace rac
