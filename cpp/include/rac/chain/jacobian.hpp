// rac/chain/jacobian.hpp: the tip frame's geometric Jacobian and bias acceleration,
// in Pinocchio's LOCAL_WORLD_ALIGNED convention: rows 0-2 the linear velocity of
// the tip origin, rows 3-5 the angular velocity, both in base-frame coordinates.
//
// Jacobian, column j (a_j = oR_j axis_j, p_j = origin of F_j, p_t = tip origin,
// all in the base frame):
//   revolute:   J_j = [a_j x (p_t - p_j);  a_j]
//   prismatic:  J_j = [a_j;                0  ]
// Bias acceleration Jdot qd (the tip's classical acceleration at qdd = 0, no
// gravity), by the velocity recursion in link frames (spatial.hpp):
//   v_i = X_{i,i-1} v_{i-1} + S_i qd_i,   c_i = X_{i,i-1} c_{i-1} + v_i x S_i qd_i
//   at the tip (T = tip in F_N):  v_t = T^-1 v_N,  c_t = T^-1 c_N
//   Jdot qd = [oR_t (c_t,lin + v_t,ang x v_t,lin);  oR_t c_t,ang]
// frame_jacobian / frame_bias_acceleration do the same for any frame fixed to a link
// (columns of later joints zero). All run forward_kinematics (data.oMi, data.oMtip).
// noexcept, allocation-free.
#pragma once

#include "rac/chain/kinematics.hpp"

namespace rac {

/// J (6 x N), LOCAL_WORLD_ALIGNED, of the frame T fixed to link `link` (0-based;
/// T = pose in F_{link+1}); columns of joints beyond `link` are zero. Runs
/// forward_kinematics (data.oMtip is the model's tip, whatever the frame).
template <int N>
inline void frame_jacobian(const SerialChain<N>& model, ChainData<N>& data, const JointVecIn<N>& q, int link,
                           const Transform& T, ChainJacobian<N>& J) noexcept {
  const int n = model.dof();
  J.resize(6, n);
  forward_kinematics(model, data, q);
  const Eigen::Vector3d pt = data.oMi[link].R * T.p + data.oMi[link].p;
  for (int j = 0; j < n; ++j) {
    if (j > link) {
      J.col(j).setZero();
      continue;
    }
    const Eigen::Vector3d a = data.oMi[j].R * model.axis(j);
    if (model.is_revolute(j)) {
      J.template block<3, 1>(0, j) = a.cross(pt - data.oMi[j].p);
      J.template block<3, 1>(3, j) = a;
    } else {
      J.template block<3, 1>(0, j) = a;
      J.template block<3, 1>(3, j).setZero();
    }
  }
}

/// J (6 x N) of the tip frame at q, LOCAL_WORLD_ALIGNED (see the header comment).
template <int N>
inline void tip_jacobian(const SerialChain<N>& model, ChainData<N>& data, const JointVecIn<N>& q,
                         ChainJacobian<N>& J) noexcept {
  frame_jacobian(model, data, q, model.dof() - 1, model.tip(), J);
}

/// Jdot qd of the frame T fixed to link `link` (0-based) at (q, qd), [linear; angular]
/// in the base frame.
template <int N>
inline Vec6 frame_bias_acceleration(const SerialChain<N>& model, ChainData<N>& data, const JointVecIn<N>& q,
                                    const JointVecIn<N>& qd, int link, const Transform& T) noexcept {
  using namespace spatial;
  forward_kinematics(model, data, q);
  Motion v, c;
  for (int i = 0; i <= link; ++i) {
    const Motion vJ = chain_detail::joint_motion(model, i, qd[i]);
    if (i == 0) {
      v = vJ;
      c = Motion{};
    } else {
      v = motion_to_child(data.Xup[i], v) + vJ;
      c = motion_to_child(data.Xup[i], c) + cross(v, vJ);
    }
  }
  const Motion vt = motion_to_child(T, v);
  const Motion ct = motion_to_child(T, c);
  const Eigen::Matrix3d R = data.oMi[link].R * T.R;
  Vec6 r;
  r.head<3>().noalias() = R * (ct.v + vt.w.cross(vt.v));
  r.tail<3>().noalias() = R * ct.w;
  return r;
}

/// Jdot qd of the tip frame at (q, qd), [linear; angular] in the base frame.
template <int N>
inline Vec6 tip_bias_acceleration(const SerialChain<N>& model, ChainData<N>& data, const JointVecIn<N>& q,
                                  const JointVecIn<N>& qd) noexcept {
  return frame_bias_acceleration(model, data, q, qd, model.dof() - 1, model.tip());
}

}  // namespace rac
