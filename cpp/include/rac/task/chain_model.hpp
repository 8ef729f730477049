// rac/task/chain_model.hpp: SerialChain<N> (rac/chain/, from a URDF) as an arm model
// of the generic task-space controller (concept in rac/task/two_link_model.hpp).
//
// The nominal model is a SerialChain<N> (the URDF with the user's stated errors, e.g.
// SerialChain::scaled). What is unknown, P = theta_true - theta_k, is one of:
//  - Unknown::payload (P = 10): the 10 parameters of a body rigidly attached at the
//    tip, in the tip frame about its origin, [m, m c, I] (spatial.hpp order). The
//    payload adds to link N's parameters through the tip transform, a linear map
//    T (10 x 10, model.payload_in_last_frame), so
//        W = Y_sl(q, qd, v, a)[:, block N] T,      W P = M_P a + C_P v + g_P.
//    Only the last block column of Y_sl is formed (one pass, N motion transforms).
//  - Unknown::all_links (P = 10N): every link's parameters, W = Y_sl (N x 10N); the
//    nominal torque is then Y_sl theta_k (one pass for both).
//  - Unknown::payload_and_link_scales (P = 10 + N - 1): the stated error form "masses
//    and inertias scaled" on links 1 .. N-1, theta_i = (1 + d_i) theta_k,i, plus the 10
//    parameters of the tip body's deviation (payload and the last link's own error):
//        W = [ Y_sl[:, block N] T,  Y_sl[:, block 1] theta_k,1, ...,
//              Y_sl[:, block N-1] theta_k,N-1 ]                  (one pass, Y_sl).
//    The last link gets no scale of its own: a payload rigidly attached at the tip
//    changes only link N's 10 parameters, so any error of link N is exactly a payload
//    (its column Y_N theta_k,N lies in the span of Y_N T: no data can tell them apart,
//    test_task_chain.cpp). The payload is therefore estimated as the tip body's change
//    at a load event (docs/task.md, "Weighing a payload").
// The nominal torque M_k a + C_k(q, qd) v + g_k is rnea_slotine_li (Christoffel C),
// the same factorisation as the regressor, so the proof's identity holds.
// Parameter vectors are bounded dynamic-size Eigen types (storage for 10N inline, no
// heap): one instantiation per N serves both choices.
#pragma once

#include <limits>
#include <stdexcept>
#include <string>

#include "rac/chain/chain.hpp"
#include "rac/task/jacobian_dot.hpp"

namespace rac {

enum class Unknown : int {
  payload = 0,    ///< the payload's 10 parameters at the tip
  all_links = 1,  ///< all 10N link parameters
  payload_and_link_scales = 2,  ///< the tip body's 10 parameters + one scale per link 1 .. N-1
};

namespace task_detail {
/// Link block `i` of Y_sl (N x 10) without the other blocks: row j = s_j in F_i
/// (j <= i), the same row formula as rac/chain/regressor.hpp. Needs data.v, w, a of
/// slotine_li_forward and data.oMi of forward_kinematics.
template <int N>
inline void regressor_block(const SerialChain<N>& model, const ChainData<N>& data, int i,
                            JointRowsMat<N, 10>& Y) noexcept {
  using namespace spatial;
  const int n = model.dof();
  Y.resize(n, 10);
  const Transform& oMi = data.oMi[i];
  const Motion& vi = data.v[i];
  const Motion& wi = data.w[i];
  const Motion& ai = data.a[i];
  for (int j = 0; j < n; ++j) {
    if (j > i) {
      Y.row(j).setZero();
      continue;
    }
    // S_j as a spatial motion in the base frame, then in F_i.
    const Eigen::Vector3d aj = data.oMi[j].R * model.axis(j);
    Motion s0;
    if (model.is_revolute(j)) {
      s0.w = aj;
      s0.v = data.oMi[j].p.cross(aj);  // linear part at the base origin: p x a
    } else {
      s0.w.setZero();
      s0.v = aj;
    }
    const Motion s = motion_to_child(oMi, s0);
    Eigen::Matrix<double, 1, 10> row = Eigen::Matrix<double, 1, 10>::Zero();
    chain_detail::inertia_row(row, 1.0, s, ai);
    chain_detail::inertia_row(row, -0.5, cross(vi, s), wi);
    chain_detail::inertia_row(row, -0.5, cross(wi, s), vi);
    Y.row(j) = row;
  }
}
}  // namespace task_detail

template <int N_>
class ChainModel {
 public:
  static constexpr int N = N_;  ///< joint count, or kDynamicJoints (then dof())
  static constexpr int kMaxParameters = max_per_joint_v<N, 10>;
  using VecN = JointVec<N>;
  using MatN = JointMat<N>;
  using ParamVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxParameters, 1>;
  using ParamMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxParameters, kMaxParameters>;
  using Regressor = Eigen::Matrix<double, N, Eigen::Dynamic, 0, max_joints_v<N>, kMaxParameters>;

  ChainModel(const SerialChain<N>& nominal, Unknown unknown) : model_(nominal), data_(model_), unknown_(unknown) {
    const int u = static_cast<int>(unknown);
    if (u < 0 || u > 2)
      throw std::invalid_argument("ChainModel.unknown must be payload, all_links or payload_and_link_scales");
    const int n = model_.dof();
    for (int k = 0; k < 10; ++k) T_.col(k) = model_.payload_in_last_frame(Params10::Unit(k));
    theta_k_ = model_.parameters();
    tip_body_ = T_.fullPivLu().solve(Params10(theta_k_.template tail<10>()));
    q_.setZero(n);
    qd_.setZero(n);
    J_.setZero(6, n);
    Jd_.setZero(6, n);
    Y_.setZero(n, 10 * n);
    YM_.setZero(n, 10 * n);
    Y2_.setZero(n, 10 * n);
    Yb_.setZero(n, 10);
    rac::forward_kinematics(model_, data_, VecN(VecN::Zero(n)));
  }

  /// The joint count (N, or the chain's for kDynamicJoints).
  int dof() const noexcept { return model_.dof(); }
  int num_parameters() const noexcept {
    const int n = model_.dof();
    return unknown_ == Unknown::payload ? 10 : unknown_ == Unknown::all_links ? 10 * n : 10 + n - 1;
  }
  Unknown unknown() const noexcept { return unknown_; }
  const SerialChain<N>& chain() const noexcept { return model_; }
  /// T: payload parameters (tip frame) -> link N parameters (F_N).
  const Eigen::Matrix<double, 10, 10>& payload_map() const noexcept { return T_; }
  /// The nominal last link's 10 parameters in the tip frame (T^-1 theta_k,N): the tip
  /// body of the nominal model, to which the payload block's estimate adds.
  const Params10& tip_body_nominal() const noexcept { return tip_body_; }

  void update(const VecN& q, const VecN& qd) noexcept {
    q_ = q;
    qd_ = qd;
    rac::tip_jacobian(model_, data_, q, J_);  // runs forward_kinematics
    rac::tip_jacobian_dot(model_, data_, qd, Jd_);
  }

  Eigen::Vector2d planar_position() const noexcept { return data_.oMtip.p.template head<2>(); }
  JointColsMat<2, N> planar_jacobian() const noexcept { return J_.template topRows<2>(); }
  JointColsMat<2, N> planar_jacobian_dot() const noexcept { return Jd_.template topRows<2>(); }
  double planar_det() const noexcept {
    if constexpr (N == 2) return J_(0, 0) * J_(1, 1) - J_(0, 1) * J_(1, 0);
    return 0.0;
  }
  const Eigen::Vector3d& tip_position() const noexcept { return data_.oMtip.p; }
  const Eigen::Matrix3d& tip_rotation() const noexcept { return data_.oMtip.R; }
  const ChainJacobian<N>& tip_jacobian() const noexcept { return J_; }
  const ChainJacobian<N>& tip_jacobian_dot() const noexcept { return Jd_; }

  /// tau_nominal = M_k a + C_k(q, qd) v + g_k and, if W, the regressor of the unknown part.
  void dynamics(const VecN& v, const VecN& a, VecN& tau_nominal, Regressor* W) noexcept {
    if (unknown_ == Unknown::all_links && W) {
      regressor_slotine_li(model_, data_, q_, qd_, v, a, Y_);
      tau_nominal.noalias() = Y_ * theta_k_;
      *W = Y_;
      return;
    }
    if (unknown_ == Unknown::payload_and_link_scales && W) {
      const int n = model_.dof();
      regressor_slotine_li(model_, data_, q_, qd_, v, a, Y_);
      tau_nominal.setZero(n);
      W->resize(n, 10 + n - 1);
      for (int i = 0; i < n; ++i) {
        const VecN col = Y_.template middleCols<10>(10 * i) * theta_k_.template segment<10>(10 * i);
        tau_nominal += col;
        if (i < n - 1) W->col(10 + i) = col;
      }
      W->template leftCols<10>().noalias() = Y_.template rightCols<10>() * T_;
      return;
    }
    tau_nominal = rnea_slotine_li(model_, data_, theta_k_, q_, qd_, v, a);  // leaves data.v, w, a
    if (W) {
      task_detail::regressor_block(model_, data_, model_.dof() - 1, Yb_);
      W->noalias() = Yb_ * T_;
    }
  }

  /// The filtered torque model of the composite law (rac/adaptation/filtered_regressor.hpp)
  /// at the q of update() and the velocity qd, in the parameters of `unknown` (as W of
  /// dynamics()): Y_M P the unknown part of M(q) qd, Y_2 P of g(q) - C(q, qd)^T qd
  /// (rac/chain/momentum_regressor.hpp, one pass), and the nominal model's parts
  /// m_k = M_k qd, l_k = g_k - C_k^T qd. Overwrites the kinematics workspace.
  void torque_model(const VecN& qd, Regressor& Y_M, Regressor& Y_2, VecN& m_k, VecN& l_k) noexcept {
    const int n = model_.dof();
    momentum_regressors(model_, data_, q_, qd, YM_, Y2_);
    m_k.noalias() = YM_ * theta_k_;
    l_k.noalias() = Y2_ * theta_k_;
    if (unknown_ == Unknown::all_links) {
      Y_M = YM_;
      Y_2 = Y2_;
      return;
    }
    Y_M.resize(n, num_parameters());
    Y_2.resize(n, num_parameters());
    Y_M.template leftCols<10>().noalias() = YM_.template rightCols<10>() * T_;
    Y_2.template leftCols<10>().noalias() = Y2_.template rightCols<10>() * T_;
    if (unknown_ == Unknown::payload_and_link_scales) {
      for (int i = 0; i < n - 1; ++i) {
        Y_M.col(10 + i).noalias() = YM_.template middleCols<10>(10 * i) * theta_k_.template segment<10>(10 * i);
        Y_2.col(10 + i).noalias() = Y2_.template middleCols<10>(10 * i) * theta_k_.template segment<10>(10 * i);
      }
    }
  }

  /// g_k(q) (the safe torque on a fault). Overwrites the kinematics workspace.
  VecN gravity_nominal(const VecN& q) noexcept { return gravity_torque(model_, data_, theta_k_, q); }
  VecN effort_limit() const noexcept { return model_.effort_limit(); }

  const ChainData<N>& data() const noexcept { return data_; }

 private:
  SerialChain<N> model_;
  ChainData<N> data_;
  Unknown unknown_;
  Eigen::Matrix<double, 10, 10> T_;
  Params10 tip_body_ = Params10::Zero();
  ChainParams<N> theta_k_;
  VecN q_, qd_;              // sized (zero) by the constructor
  ChainJacobian<N> J_, Jd_;
  ChainRegressor<N> Y_;
  ChainRegressor<N> YM_, Y2_;  // torque_model's full regressors
  JointRowsMat<N, 10> Yb_;
};

}  // namespace rac
