// rac/task/two_link_model.hpp: the paper's two-link elbow arm in closed form
// (rac/dynamics.hpp, regressor.hpp, kinematics.hpp) as an arm model of the generic
// task-space controller (rac/task/controller.hpp).
//
// The arm-model concept (what TaskController<Model, Task> calls; no virtual calls,
// everything resolved at compile time):
//   static constexpr int N;                   joint count
//   VecN, MatN, ParamVector, ParamMatrix, Regressor   Eigen types (ParamVector may be a
//                                             bounded dynamic-size vector, never heap)
//   int num_parameters() const                P, the adapted parameters
//   void update(q, qd) noexcept               kinematics at (q, qd); the calls below
//                                             refer to this point
//   planar_position(), planar_jacobian(), planar_jacobian_dot(), planar_det()
//                                             task rows x, y of the base frame (2 x N)
//   [spatial models] tip_position(), tip_rotation(), tip_jacobian() (6 x N, base-
//                                             aligned, rows 0-2 linear, 3-5 angular),
//                                             tip_jacobian_dot() (d/dt J along qd)
//   void dynamics(v, a, tau_nominal, W*) noexcept
//                                             tau_nominal = M_k a + C_k(q, qd) v + g_k
//                                             and, if W != nullptr, the Slotine-Li
//                                             regressor of the unknown part:
//                                             W P = M_P a + C_P(q, qd) v + g_P
//   VecN gravity_nominal(q) noexcept          g_k(q): the safe torque on a fault
//   VecN effort_limit() const                 joint torque limits (+inf if unknown)
//   optional: acceleration_regressor(qdd, W)  W = Y(q, qd, qdd) of the printed eq. (26)
//             (else the controller uses dynamics(qd, qdd))
//   optional: momentum_regressor(), lagrange_regressor() (N x P at the current state)
//             and theta_known(): the filtered torque model of the composite law
//             (rac/adaptation/filtered_regressor.hpp); with a fixed-size ParamVector they
//             enable composite adaptation and joint terms (rac/task/controller.hpp)
//
// Here: theta_k = theta(known) (eq. 45), W = Ysl(q, qd, v, a) (5 base parameters),
// tau_nominal = Ysl theta_k, J from `jacobian_lengths` (true or nominal lengths, as
// ControllerConfig::jacobian_lengths).
#pragma once

#include <limits>

#include "rac/adaptation/filtered_regressor.hpp"
#include "rac/arm_parameters.hpp"
#include "rac/dynamics.hpp"
#include "rac/kinematics.hpp"
#include "rac/regressor.hpp"

namespace rac {

class TwoLinkModel {
 public:
  static constexpr int N = 2;
  using VecN = Vec2;
  using MatN = Mat2;
  using ParamVector = Vec5;
  using ParamMatrix = Mat5;
  using Regressor = Mat25;

  explicit TwoLinkModel(const ArmParameters& known = table2_known_arm(), const Vec2& jacobian_lengths = Vec2(1.0, 1.0))
      : known_(known), lj_(jacobian_lengths) {
    known_.validate("TwoLinkModel.known");
    if (!(all_finite(lj_) && (lj_.array() > 0.0).all()))
      throw std::invalid_argument("TwoLinkModel.jacobian_lengths must be finite and > 0");
    theta_k_ = theta(known_);
  }

  int num_parameters() const noexcept { return 5; }

  void update(const Vec2& q, const Vec2& qd) noexcept {
    tr_ = trig(q);
    qd_ = qd;
    J_ = jacobian(lj_[0], lj_[1], tr_);
  }
  /// The same with tr = trig(q) given (the closed loop shares the plant's).
  void update(const Trig& tr, const Vec2& qd) noexcept {
    tr_ = tr;
    qd_ = qd;
    J_ = jacobian(lj_[0], lj_[1], tr_);
  }

  Vec2 planar_position() const noexcept { return forward_kinematics(lj_[0], lj_[1], tr_); }
  const Mat2& planar_jacobian() const noexcept { return J_; }
  Mat2 planar_jacobian_dot() const noexcept { return jacobian_dot(lj_[0], lj_[1], tr_, qd_); }
  double planar_det() const noexcept { return jacobian_det(lj_[0], lj_[1], tr_); }

  EIGEN_ALWAYS_INLINE void dynamics(const Vec2& v, const Vec2& a, Vec2& tau_nominal, Mat25* W) const noexcept {
    const Mat25 Ysl = regressor_slotine_li(tr_, qd_, v, a);
    tau_nominal = Ysl * theta_k_;
    if (W) *W = Ysl;
  }

  Vec2 gravity_nominal(const Vec2& q) const noexcept { return gravity(theta_k_, trig(q)); }

  /// Y(q, qd, qdd): the regressor of the printed eq. (26) at the current (q, qd).
  void acceleration_regressor(const Vec2& qdd, Mat25& W) const noexcept { W = regressor(tr_, qd_, qdd); }
  /// Y_M theta = M(q) qd and the rest of the filtered torque model (composite law).
  Mat25 momentum_regressor() const noexcept { return adaptation::two_link_momentum_regressor(tr_, qd_); }
  Mat25 lagrange_regressor() const noexcept { return adaptation::two_link_lagrange_regressor(tr_, qd_); }
  Vec2 effort_limit() const noexcept { return Vec2::Constant(std::numeric_limits<double>::infinity()); }

  const Vec5& theta_known() const noexcept { return theta_k_; }
  const Trig& trig_state() const noexcept { return tr_; }

 private:
  ArmParameters known_;
  Vec2 lj_;
  Vec5 theta_k_;
  Trig tr_ = trig(Vec2::Zero());
  Vec2 qd_ = Vec2::Zero();
  Mat2 J_ = Mat2::Zero();
};

}  // namespace rac
