// rac/chain/kinematics.hpp: forward kinematics of a SerialChain<N>.
//
// Recursion (i = 1..N, F_0 = base; joint transform in rac/chain/model.hpp):
//   Xup_i  = placement_i * joint_i(q_i)          pose of F_i in F_{i-1}
//   oM_i   = oM_{i-1} * Xup_i                    pose of F_i in the base frame (oM_0 = 1)
//   oMtip  = oM_N * tip
// A frame T fixed to link i has the pose oM_i * T (frame_pose).
// Writes data.Xup, data.oMi, data.oMtip. noexcept, allocation-free.
#pragma once

#include <cmath>

#include "rac/chain/model.hpp"

namespace rac {

namespace chain_detail {

/// data.Xup from q (the only place joint angles enter: one sin/cos per revolute joint).
template <int N>
inline void joint_transforms(const SerialChain<N>& model, ChainData<N>& data, const JointVecIn<N>& q) noexcept {
  const int n = model.dof();
  for (int i = 0; i < n; ++i) {
    const Transform& P = model.placement(i);
    Transform& X = data.Xup[i];
    if (model.is_revolute(i)) {
      const double s = std::sin(q[i]), c = std::cos(q[i]);
      X.R = P.R + s * model.R0Sa(i) + (1.0 - c) * model.R0Sa2(i);
      X.p = P.p;
    } else {
      X.R = P.R;
      X.p = P.p + q[i] * model.R0a(i);
    }
  }
}

/// S_i qdot_i in F_i.
template <int N>
inline spatial::Motion joint_motion(const SerialChain<N>& model, int i, double qdot) noexcept {
  spatial::Motion m;
  if (model.is_revolute(i))
    m.w = qdot * model.axis(i);
  else
    m.v = qdot * model.axis(i);
  return m;
}

/// S_i^T f (f in F_i).
template <int N>
inline double joint_project(const SerialChain<N>& model, int i, const spatial::Force& f) noexcept {
  return model.is_revolute(i) ? model.axis(i).dot(f.n) : model.axis(i).dot(f.f);
}

/// data.oMi and data.oMtip from data.Xup.
template <int N>
inline void world_poses(const SerialChain<N>& model, ChainData<N>& data) noexcept {
  const int n = model.dof();
  data.oMi[0] = data.Xup[0];
  for (int i = 1; i < n; ++i) data.oMi[i] = spatial::compose(data.oMi[i - 1], data.Xup[i]);
  data.oMtip = spatial::compose(data.oMi[n - 1], model.tip());
}

}  // namespace chain_detail

/// Link poses (data.Xup, data.oMi) and the tip pose (data.oMtip) at q.
template <int N>
inline void forward_kinematics(const SerialChain<N>& model, ChainData<N>& data, const JointVecIn<N>& q) noexcept {
  chain_detail::joint_transforms(model, data, q);
  chain_detail::world_poses(model, data);
}

/// The tip pose in the base frame computed by the last forward_kinematics (or
/// tip_jacobian / tip_bias_acceleration) call.
template <int N>
inline const Transform& tip_pose(const SerialChain<N>&, const ChainData<N>& data) noexcept {
  return data.oMtip;
}

/// Pose in the base frame of a frame T fixed to link `link` (0-based; T = pose in
/// F_{link+1}), after forward_kinematics.
template <int N>
inline Transform frame_pose(const ChainData<N>& data, int link, const Transform& T) noexcept {
  return spatial::compose(data.oMi[link], T);
}

}  // namespace rac
