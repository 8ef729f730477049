// rac/chain/spatial.hpp: spatial algebra for the serial-chain algorithms, in
// Featherstone's notation ("Rigid Body Dynamics Algorithms", 2008, ch. 2).
//
// Storage. A spatial motion vector (twist, acceleration) is the pair m = [w; v]
// (angular w, linear v of the point at the frame origin), a spatial force (wrench)
// the pair f = [n; f] (moment n about the frame origin, force f): Featherstone's
// [angular; linear] order, held as two Vector3d so that nothing forms a 6x6 matrix.
// (Pinocchio orders [linear; angular]; only the Jacobian, which follows Pinocchio's
// LOCAL_WORLD_ALIGNED convention, is exposed in that order, see jacobian.hpp.)
//
// Transforms. T = (R, p) is the pose of frame B in frame A (x_A = R x_B + p).
//   motion B -> A:  w_A = R w_B,          v_A = R v_B + p x w_A
//   motion A -> B:  w_B = R^T w_A,        v_B = R^T (v_A - p x w_A)
//   force  B -> A:  f_A = R f_B,          n_A = R n_B + p x f_A
//   force  A -> B:  f_B = R^T f_A,        n_B = R^T (n_A - p x f_A)
// Cross products:
//   crm(m) m' = m x m'  = [w x w';  w x v' + v x w']
//   crf(m) f  = m x* f  = [w x n + v x f;  w x f]
// Rigid-body inertia about the frame origin: I = (m, h = m c, I_o), with I_o the
// rotational inertia about the origin (I_o = I_c + m S(c)^T S(c)); applied to a
// motion:  I [w; v] = [I_o w + h x v;  m v - h x w].
// Its 10 parameters, in Pinocchio's Inertia::toDynamicParameters order:
//   pi = [m, h_x, h_y, h_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz].
// Shifting an inertia from frame B to frame A (T = (R, p) pose of B in A):
//   m_A = m,  h_A = R h + m p,
//   I_A = R I_o R^T + (2 (R h).p + m p.p) 1 - ((R h) p^T + p (R h)^T + m p p^T).
#pragma once

#include <Eigen/Core>

#include "rac/chain/description.hpp"
#include "rac/joint_count.hpp"

namespace rac {

/// Joint-sized types: N fixed, or N = kDynamicJoints (rac/joint_count.hpp) with the
/// run-time count's storage bounded by kMaxJoints (inline, no heap). For a fixed N each
/// is the plain fixed-size Eigen type.
template <int N>
using JointVec = BoundedMatrix<N, 1, max_joints_v<N>, 1>;  ///< one value per joint
template <int N>
using JointMat = BoundedMatrix<N, N, max_joints_v<N>, max_joints_v<N>>;  ///< N x N (M, C)
template <int N>
using ChainParams = BoundedMatrix<per_joint_v<N, 10>, 1, max_per_joint_v<N, 10>, 1>;  ///< 10 parameters per link, link 1 first
template <int N>
using ChainRegressor = BoundedMatrix<N, per_joint_v<N, 10>, max_joints_v<N>, max_per_joint_v<N, 10>>;  ///< Y: N x 10N
template <int N>
using ChainJacobian = JointColsMat<6, N>;  ///< rows [linear; angular] (Pinocchio order)
using Vec6 = Eigen::Matrix<double, 6, 1>;

namespace chain_detail {
template <class T>
struct identity {
  using type = T;
};
}  // namespace chain_detail
/// Input types of the algorithms: not deduced (N comes from the model), so that
/// Eigen expressions (JointVec<N>::Zero(), q + h * qd) are accepted as arguments.
template <int N>
using JointVecIn = typename chain_detail::identity<JointVec<N>>::type;
template <int N>
using ChainParamsIn = typename chain_detail::identity<ChainParams<N>>::type;
using Params10 = Eigen::Matrix<double, 10, 1>;

namespace spatial {

/// Spatial motion [w; v] (angular, linear at the frame origin).
struct Motion {
  Eigen::Vector3d w = Eigen::Vector3d::Zero();
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
};

/// Spatial force [n; f] (moment about the frame origin, force).
struct Force {
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  Eigen::Vector3d f = Eigen::Vector3d::Zero();
};

/// Rigid-body inertia about the frame origin: mass m, first moment h = m c,
/// rotational inertia I (about the origin, symmetric).
struct Inertia {
  double m = 0.0;
  Eigen::Vector3d h = Eigen::Vector3d::Zero();
  Eigen::Matrix3d I = Eigen::Matrix3d::Zero();
};

inline Motion operator+(const Motion& a, const Motion& b) noexcept { return {a.w + b.w, a.v + b.v}; }
inline Motion operator-(const Motion& a, const Motion& b) noexcept { return {a.w - b.w, a.v - b.v}; }
inline Motion operator*(double s, const Motion& a) noexcept { return {s * a.w, s * a.v}; }
inline Force operator+(const Force& a, const Force& b) noexcept { return {a.n + b.n, a.f + b.f}; }
inline Force operator-(const Force& a, const Force& b) noexcept { return {a.n - b.n, a.f - b.f}; }
inline Force operator*(double s, const Force& a) noexcept { return {s * a.n, s * a.f}; }

/// m . f (power).
inline double dot(const Motion& m, const Force& f) noexcept { return m.w.dot(f.n) + m.v.dot(f.f); }

/// crm(a) b = a x b.
inline Motion cross(const Motion& a, const Motion& b) noexcept {
  return {a.w.cross(b.w), a.w.cross(b.v) + a.v.cross(b.w)};
}
/// crf(a) f = a x* f.
inline Force cross_force(const Motion& a, const Force& f) noexcept {
  return {a.w.cross(f.n) + a.v.cross(f.f), a.w.cross(f.f)};
}

/// Motion in B to A (T = pose of B in A).
inline Motion motion_to_parent(const Transform& T, const Motion& m) noexcept {
  Motion r;
  r.w.noalias() = T.R * m.w;
  r.v.noalias() = T.R * m.v;
  r.v += T.p.cross(r.w);
  return r;
}
/// Motion in A to B (T = pose of B in A).
inline Motion motion_to_child(const Transform& T, const Motion& m) noexcept {
  Motion r;
  r.w.noalias() = T.R.transpose() * m.w;
  const Eigen::Vector3d t = m.v - T.p.cross(m.w);
  r.v.noalias() = T.R.transpose() * t;
  return r;
}
/// Force in B to A (T = pose of B in A).
inline Force force_to_parent(const Transform& T, const Force& f) noexcept {
  Force r;
  r.f.noalias() = T.R * f.f;
  r.n.noalias() = T.R * f.n;
  r.n += T.p.cross(r.f);
  return r;
}
/// Force in A to B (T = pose of B in A).
inline Force force_to_child(const Transform& T, const Force& f) noexcept {
  Force r;
  r.f.noalias() = T.R.transpose() * f.f;
  const Eigen::Vector3d t = f.n - T.p.cross(f.f);
  r.n.noalias() = T.R.transpose() * t;
  return r;
}

/// Pose composition: (A <- B) * (B <- C) = (A <- C).
inline Transform compose(const Transform& ab, const Transform& bc) noexcept {
  Transform r;
  r.R.noalias() = ab.R * bc.R;
  r.p.noalias() = ab.R * bc.p;
  r.p += ab.p;
  return r;
}
/// Inverse pose.
inline Transform inverse(const Transform& T) noexcept {
  Transform r;
  r.R = T.R.transpose();
  r.p.noalias() = -(r.R * T.p);
  return r;
}

/// I * m.
inline Force apply(const Inertia& I, const Motion& m) noexcept {
  Force r;
  r.n.noalias() = I.I * m.w;
  r.n += I.h.cross(m.v);
  r.f = I.m * m.v - I.h.cross(m.w);
  return r;
}

/// The 10 parameters (order in the header comment) as an Inertia.
template <typename Derived>
inline Inertia from_parameters(const Eigen::MatrixBase<Derived>& pi) noexcept {
  Inertia r;
  r.m = pi[0];
  r.h = Eigen::Vector3d(pi[1], pi[2], pi[3]);
  r.I << pi[4], pi[5], pi[7], pi[5], pi[6], pi[8], pi[7], pi[8], pi[9];
  return r;
}
/// The Inertia's 10 parameters.
inline Params10 to_parameters(const Inertia& I) noexcept {
  Params10 pi;
  pi << I.m, I.h[0], I.h[1], I.h[2], I.I(0, 0), I.I(0, 1), I.I(1, 1), I.I(0, 2), I.I(1, 2), I.I(2, 2);
  return pi;
}

/// Inertia expressed in B shifted to A (T = pose of B in A); formula in the header
/// comment, evaluated on the upper triangle (the result is symmetric).
inline Inertia inertia_to_parent(const Transform& T, const Inertia& I) noexcept {
  Inertia r;
  r.m = I.m;
  const Eigen::Matrix3d& R = T.R;
  const Eigen::Vector3d& p = T.p;
  const Eigen::Vector3d hr = R * I.h;
  r.h = hr + I.m * p;
  const Eigen::Matrix3d A = R * I.I;  // then (R I) R^T entry by entry
  const double s = 2.0 * hr.dot(p) + I.m * p.squaredNorm();
  for (int i = 0; i < 3; ++i)
    for (int j = i; j < 3; ++j) {
      double v = A(i, 0) * R(j, 0) + A(i, 1) * R(j, 1) + A(i, 2) * R(j, 2);
      v -= hr[i] * p[j] + p[i] * hr[j] + I.m * p[i] * p[j];
      if (i == j) v += s;
      r.I(i, j) = v;
      r.I(j, i) = v;
    }
  return r;
}

inline Inertia operator+(const Inertia& a, const Inertia& b) noexcept { return {a.m + b.m, a.h + b.h, a.I + b.I}; }

/// S(x): the cross-product matrix, S(x) y = x x y.
inline Eigen::Matrix3d skew(const Eigen::Vector3d& x) noexcept {
  Eigen::Matrix3d S;
  S << 0.0, -x[2], x[1], x[2], 0.0, -x[0], -x[1], x[0], 0.0;
  return S;
}

}  // namespace spatial
}  // namespace rac
