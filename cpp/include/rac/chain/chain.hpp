// rac/chain/chain.hpp: the N-joint serial-chain core (umbrella header).
//
// N is a compile-time joint count >= 1, or N = kDynamicJoints (rac/joint_count.hpp): the
// count is then the description's, 1 .. kMaxJoints = 12, chosen at run time, with storage
// for kMaxJoints inline in every type (Eigen's MaxRows/MaxCols): no heap allocation in any
// algorithm either way, and one instantiation serves every arm. For a fixed N the types
// are the plain fixed-size Eigen ones (the results bit for bit those of before).
// Model (model.hpp; description in description.hpp, spatial algebra in spatial.hpp):
//   SerialChain<N>(const ChainDescription&)      validated, immutable; throws std::invalid_argument
//     .dof() .joint_name(i) .joint_names() .joint_type(i) .axis(i) .placement(i)
//     .lower() .upper() .velocity_limit() .effort_limit() .damping() .friction()
//     .parameters() (10N) .gravity() .tip() .description()
//     .with_parameters(theta) .scaled(s) .with_payload(p10) .parameters_with_payload(p10)
//   ChainData<N> data(model) (or ChainData<N>)   preallocated workspace (kDynamicJoints: a
//                                                default-constructed one is sized by the algorithms)
//   Types: JointVec<N>, JointMat<N>, ChainParams<N> (10N), ChainRegressor<N> (N x 10N),
//          ChainJacobian<N> (6 x N, [linear; angular]), Vec6, Params10, Transform.
// Algorithms, all noexcept and allocation-free, all (const SerialChain<N>& model,
// ChainData<N>& data, ...); those marked [theta] also take `const ChainParams<N>&
// theta` right after data, to use other parameters than the model's:
//   forward_kinematics(model, data, q)                        kinematics.hpp
//   tip_pose(model, data) -> const Transform&                 kinematics.hpp
//   frame_pose(data, link, T) -> Transform                    kinematics.hpp
//   tip_jacobian(model, data, q, J)                           jacobian.hpp
//   tip_bias_acceleration(model, data, q, qd) -> Vec6         jacobian.hpp
//   frame_jacobian(model, data, q, link, T, J)                jacobian.hpp (frame T on link `link`)
//   frame_bias_acceleration(model, data, q, qd, link, T) -> Vec6   jacobian.hpp
//   rnea(model, data, [theta,] q, qd, qdd) -> JointVec<N>     rnea.hpp
//   rnea_slotine_li(model, data, [theta,] q, qd, v, a) -> JointVec<N>     rnea_slotine_li.hpp
//   regressor_slotine_li(model, data, q, qd, v, a, Y)         regressor.hpp
//   crba(model, data, [theta,] q, M)                          crba.hpp
//   coriolis_matrix(model, data, [theta,] q, qd, C)           coriolis.hpp
//   gravity_torque(model, data, [theta,] q) -> JointVec<N>    gravity.hpp
//   aba(model, data, [theta,] q, qd, tau) -> JointVec<N>      aba.hpp
//   forward_dynamics_crba(model, data, [theta,] q, qd, tau) -> JointVec<N>   aba.hpp
//   friction_torque(model, qd, eps = 0) -> JointVec<N>        friction.hpp
//   check_state(model, q, qd) -> status word                  limits.hpp
//   check_effort(model, tau) -> status word                   limits.hpp
//     (bits: status::kFaultNonFinite, chain_status::kPositionLimit/kVelocityLimit/kEffortLimit)
// Configuration time (may allocate):
//   BaseParameters<N>(model, samples = 50, seed = 1, tol = 1e-9)     base_parameters.hpp
//     .rank() .independent() .dependent() .K_d() .map() (r x 10N)
//     real time: .to_base(theta, tb) .regressor(Y, Yb)   (tb: BaseVec, Yb: BaseRegressor,
//     fixed-capacity Eigen types, no heap)
// Plant (plant.hpp): ChainPlant<N>(model, ChainPlantConfig), .reset(q, qd, t = 0),
//   .step(tau[, tau_ext]) -> status, .attach_payload(p10, t_attach), .detach_payload(),
//   .acceleration(q, qd, u), .q() .qd() .qdd() .t() .payload_attached() .parameters()
#pragma once

#include "rac/chain/aba.hpp"
#include "rac/chain/base_parameters.hpp"
#include "rac/chain/coriolis.hpp"
#include "rac/chain/crba.hpp"
#include "rac/chain/description.hpp"
#include "rac/chain/friction.hpp"
#include "rac/chain/gravity.hpp"
#include "rac/chain/jacobian.hpp"
#include "rac/chain/kinematics.hpp"
#include "rac/chain/limits.hpp"
#include "rac/chain/link_torques.hpp"
#include "rac/chain/model.hpp"
#include "rac/chain/momentum_regressor.hpp"
#include "rac/chain/plant.hpp"
#include "rac/chain/regressor.hpp"
#include "rac/chain/rnea.hpp"
#include "rac/chain/rnea_slotine_li.hpp"
#include "rac/chain/spatial.hpp"
