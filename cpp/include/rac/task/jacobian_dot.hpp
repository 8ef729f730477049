// rac/task/jacobian_dot.hpp: the time derivative of the tip frame's geometric
// Jacobian (6 x N, base-aligned, rows 0-2 linear, 3-5 angular; rac/chain/jacobian.hpp)
// as a matrix, Jdot(q, qd). The redundant task needs Jdot itself, not only Jdot qd
// (rac/chain/jacobian.hpp's tip_bias_acceleration): qdd_p contains Jdot qd_p and
// Jdot^T y (rac/task/controller.hpp).
//
// In the base frame, after forward_kinematics (data.oMi, data.oMtip): a_j = oR_j axis_j,
// p_j = origin of F_j (fixed to link j), p_t = tip origin. Velocities by one pass:
//   omega_j = omega_{j-1} + a_j qd_j [revolute]                  (link j's angular velocity)
//   v_j     = v_{j-1} + omega_{j-1} x (p_j - p_{j-1}) + a_j qd_j [prismatic]   (of p_j)
//   v_t     = v_N + omega_N x (p_t - p_N)
// and, since d/dt a_j = omega_j x a_j,
//   revolute:   Jdot_j = [(omega_j x a_j) x (p_t - p_j) + a_j x (v_t - v_j);  omega_j x a_j]
//   prismatic:  Jdot_j = [omega_j x a_j;  0]
// Then Jdot qd equals tip_bias_acceleration (tested). noexcept, allocation-free.
#pragma once

#include "rac/chain/kinematics.hpp"

namespace rac {

/// Jdot(q, qd) of the tip frame into Jd, from the poses of the last forward_kinematics.
template <int N>
inline void tip_jacobian_dot(const SerialChain<N>& model, const ChainData<N>& data, const JointVec<N>& qd,
                             ChainJacobian<N>& Jd) noexcept {
  const int n = model.dof();
  Jd.resize(6, n);
  Eigen::Vector3d a[max_joints_v<N>], w[max_joints_v<N>], v[max_joints_v<N>];
  Eigen::Vector3d wp = Eigen::Vector3d::Zero(), vp = Eigen::Vector3d::Zero(), pp = Eigen::Vector3d::Zero();
  for (int j = 0; j < n; ++j) {
    const Eigen::Vector3d& pj = data.oMi[j].p;
    a[j] = data.oMi[j].R * model.axis(j);
    v[j] = vp + wp.cross(pj - pp);
    if (model.is_revolute(j)) {
      w[j] = wp + a[j] * qd[j];
    } else {
      w[j] = wp;
      v[j] += a[j] * qd[j];
    }
    wp = w[j];
    vp = v[j];
    pp = pj;
  }
  const Eigen::Vector3d& pt = data.oMtip.p;
  const Eigen::Vector3d vt = vp + wp.cross(pt - pp);
  for (int j = 0; j < n; ++j) {
    const Eigen::Vector3d da = w[j].cross(a[j]);
    if (model.is_revolute(j)) {
      Jd.template block<3, 1>(0, j) = da.cross(pt - data.oMi[j].p) + a[j].cross(vt - v[j]);
      Jd.template block<3, 1>(3, j) = da;
    } else {
      Jd.template block<3, 1>(0, j) = da;
      Jd.template block<3, 1>(3, j).setZero();
    }
  }
}

}  // namespace rac
