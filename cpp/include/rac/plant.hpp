// rac/plant.hpp: the simulated arm, eq. (1): M qdd + C qd + G + dA(t, qd) = tau,
// integrated by classical RK4 under a zero-order-hold torque.
#pragma once

#include <stdexcept>
#include <string>

#include "rac/arm_parameters.hpp"
#include "rac/dynamics.hpp"
#include "rac/kinematics.hpp"
#include "rac/unstructured.hpp"

namespace rac {

/// Joint state of the arm: angles [rad] and velocities [rad/s].
struct PlantState {
  Vec2 q = Vec2::Zero();
  Vec2 qd = Vec2::Zero();
};

/// The true arm plus friction and disturbance. Configuration is validated at
/// construction; step() is noexcept and allocation-free.
class Plant {
 public:
  explicit Plant(const ArmParameters& arm = table1_arm(), const UnstructuredTerms& terms = UnstructuredTerms{},
                 int substeps = 1)
      : arm_(arm), terms_(terms), substeps_(substeps) {
    arm_.validate("Plant.arm");
    terms_.validate("Plant.terms");
    if (substeps < 1) throw std::invalid_argument("Plant.substeps must be >= 1 (got " + std::to_string(substeps) + ")");
    theta_ = theta(arm_);
  }

  /// Forward dynamics: qdd = M^-1 (tau - C qd - G - dA(t, qd)), closed-form 2x2 solve.
  Vec2 acceleration(double t, const Vec2& q, const Vec2& qd, const Vec2& tau) const noexcept {
    return acceleration(t, trig(q), qd, tau);
  }
  /// The same with the sines and cosines of q given (tr = trig(q)).
  Vec2 acceleration(double t, const Trig& tr, const Vec2& qd, const Vec2& tau) const noexcept {
    const Mat2 M = mass_matrix(theta_, tr);
    const Vec2 rhs = tau - coriolis_matrix(theta_, tr, qd) * qd - gravity(theta_, tr) - terms_(t, qd);
    return solve_mass(M, rhs);
  }

  /// Advance by dt [s] under constant tau [N m] with `substeps` RK4 steps.
  void step(const Vec2& tau, double dt) noexcept {
    const double h = dt / substeps_;
    for (int i = 0; i < substeps_; ++i) rk4(tau, h);
  }

  const PlantState& state() const noexcept { return x_; }
  void set_state(const PlantState& s) noexcept {
    x_ = s;
    tr_ = trig(x_.q);
  }
  /// trig(state().q), kept with the state: RK4's first stage, X(), X_dot() and the
  /// closed loop's measurement share one sin/cos pair per angle and step.
  const Trig& state_trig() const noexcept { return tr_; }
  double time() const noexcept { return t_; }
  void set_time(double t) noexcept { t_ = t; }
  /// End-effector position from the true kinematics, eq. (47).
  Vec2 X() const noexcept { return forward_kinematics(arm_.l1, arm_.l2, tr_); }
  /// End-effector velocity J qd from the true kinematics, eq. (6).
  Vec2 X_dot() const noexcept { return jacobian(arm_.l1, arm_.l2, tr_) * x_.qd; }

  const ArmParameters& arm() const noexcept { return arm_; }
  const Vec5& theta_true() const noexcept { return theta_; }
  const UnstructuredTerms& terms() const noexcept { return terms_; }
  int substeps() const noexcept { return substeps_; }

  /// Change the arm's masses in flight (a payload), lengths and g kept; the caller
  /// validated the values (noexcept: no check here).
  void set_masses(double m1, double m2) noexcept {
    arm_.m1 = m1;
    arm_.m2 = m2;
    theta_ = theta(arm_);
  }

 private:
  void rk4(const Vec2& tau, double h) noexcept {
    // Stages 2-4 get sin/cos of q + dq from tr_ = trig(q) by trig_shift (no libm call
    // for |dq| <= 1/8 rad, i.e. below 125 rad/s at h = 1 ms); only the new state
    // calls trig().
    const Vec2 q = x_.q, qd = x_.qd;
    const Vec2 a1 = acceleration(t_, tr_, qd, tau);
    const Vec2 v2 = qd + 0.5 * h * a1;
    const Vec2 a2 = acceleration(t_ + 0.5 * h, trig_shift(q, tr_, Vec2(0.5 * h * qd)), v2, tau);
    const Vec2 v3 = qd + 0.5 * h * a2;
    const Vec2 a3 = acceleration(t_ + 0.5 * h, trig_shift(q, tr_, Vec2(0.5 * h * v2)), v3, tau);
    const Vec2 v4 = qd + h * a3;
    const Vec2 a4 = acceleration(t_ + h, trig_shift(q, tr_, Vec2(h * v3)), v4, tau);
    x_.q = q + (h / 6.0) * (qd + 2.0 * v2 + 2.0 * v3 + v4);
    x_.qd = qd + (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
    t_ += h;
    tr_ = trig(x_.q);
  }

  ArmParameters arm_;
  UnstructuredTerms terms_;
  int substeps_;
  Vec5 theta_;
  PlantState x_;
  Trig tr_ = trig(Vec2::Zero());
  double t_ = 0.0;
};

}  // namespace rac
