// rac/adaptation/filtered_regressor.hpp: the filtered torque model of composite
// adaptation (Slotine & Li, "Composite adaptive control of robot manipulators",
// Automatica 25(4), 1989): a prediction of the applied torque that needs neither
// the joint acceleration nor its measurement.
//
// Derivation (first-order filter h(s) = lambda / (s + lambda), "*" = convolution).
// The rigid-body dynamics M(q) qdd + C(q, qd) qd + G(q) = Y theta are linear in theta.
// With Mdot = C + C^T (Property 2),
//     M qdd + C qd = d/dt (M qd) - Mdot qd + C qd = d/dt (M qd) - C^T qd,
// and h * (dy/dt) = lambda (y - h * y) (filter state started at y(0)). Hence
//     h * tau = lambda (Y_M - h * Y_M) theta + h * Y_2 theta =: W_f theta,
//     Y_M theta = M(q) qd                 (momentum regressor)
//     Y_2 theta = G(q) - C(q, qd)^T qd    (= -dL/dq, the rest of the Euler-Lagrange form)
// so W_f is built from q and qd only. Static joint terms (a constant torque, viscous
// F_v qd, Coulomb F_c sign(qd)) have no momentum part: their columns of Y_M are zero
// and their columns of Y_2 are (1, qd, sign qd). The prediction error
//     eps = h * tau - W_f theta_hat = W_f (theta - theta_hat) + h * (what is not modelled)
// is what composite adaptation feeds back besides the tracking error.
//
// For the two-link arm in the base parameters of eq. (45) (docs/errata.md, A5):
//     Y_M = [[qd1 + qd2, c2 (2 qd1 + qd2), qd1, 0, 0],
//            [qd1 + qd2, c2 qd1,           0,   0, 0]]
//     Y_2 = [[0, 0,                    0, c12, c1],
//            [0, s2 qd1 (qd1 + qd2),   0, c12, 0 ]]
// (two_link_momentum_regressor, two_link_lagrange_regressor below; identities tested
// against M qd and G - C^T qd in tests/cpp/test_adaptation.cpp). For a chain, Y_M is
// the Slotine-Li regressor at (v = 0, a = qd) minus the gravity regressor, and Y_2 the
// regressor of G - C^T qd.
//
// Discretisation at the controller period dt, a = exp(-lambda dt): the torque is held
// over a period (zero-order hold), so its filter is exact,
//     tau_f[k] = a tau_f[k-1] + (1 - a) tau[k-1];
// the regressor signals are sampled, so their filters use the trapezoid,
//     z[k] = a z[k-1] + (1 - a) (y[k] + y[k-1]) / 2,
// with z_M started at Y_M[0] and z_2, tau_f at zero. The residual of the discrete
// identity is O(dt) of the signals' rate of change (measured in the test).
#pragma once

#include <cmath>

#include <Eigen/Core>

#include "rac/joint_count.hpp"
#include "rac/types.hpp"

namespace rac {
namespace adaptation {

/// The filtered torque model of an N-joint arm with P parameters. Allocation-free.
/// N or P may be Eigen::Dynamic with storage for MaxN x MaxP inline: configure() then
/// takes the sizes.
template <int N, int P, int MaxN = N, int MaxP = P>
class FilteredRegressor {
 public:
  using MatNP = BoundedMatrix<N, P, MaxN, MaxP>;
  using VecN = BoundedMatrix<N, 1, MaxN, 1>;

  /// lambda [rad/s] > 0 and dt [s] > 0 (validated by the owner); rows x cols the sizes
  /// (ignored for fixed sizes).
  void configure(double lambda, double dt, int rows = N, int cols = P) noexcept {
    lambda_ = lambda;
    a_ = std::exp(-lambda * dt);
    if constexpr (MatNP::SizeAtCompileTime == Eigen::Dynamic) {
      zM_.resize(rows, cols);
      z2_.resize(rows, cols);
      YM_prev_.resize(rows, cols);
      Y2_prev_.resize(rows, cols);
      W_f_.resize(rows, cols);
      tau_f_.resize(rows);
    } else {
      (void)rows;
      (void)cols;
    }
    reset();
  }
  void reset() noexcept {
    started_ = false;
    zM_.setZero();
    z2_.setZero();
    YM_prev_.setZero();
    Y2_prev_.setZero();
    tau_f_.setZero();
    W_f_.setZero();
  }

  /// One sample: Y_M, Y_2 at this sample, tau_prev the torque held over the period
  /// that ended at it (ignored on the first call). Updates W_f and tau_f.
  void update(const MatNP& Y_M, const MatNP& Y_2, const VecN& tau_prev) noexcept {
    if (!started_) {
      zM_ = Y_M;  // h * dY_M/dt starts at zero
      z2_.setZero();
      tau_f_.setZero();
      started_ = true;
    } else {
      const double b = 1.0 - a_;
      zM_ = a_ * zM_ + (0.5 * b) * (Y_M + YM_prev_);
      z2_ = a_ * z2_ + (0.5 * b) * (Y_2 + Y2_prev_);
      tau_f_ = a_ * tau_f_ + b * tau_prev;
    }
    YM_prev_ = Y_M;
    Y2_prev_ = Y_2;
    W_f_ = lambda_ * (Y_M - zM_) + z2_;
  }

  const MatNP& W_f() const noexcept { return W_f_; }    ///< filtered regressor
  const VecN& tau_f() const noexcept { return tau_f_; }  ///< filtered applied torque [N m]
  bool started() const noexcept { return started_; }

 private:
  double lambda_ = 10.0, a_ = 0.99;
  bool started_ = false;
  MatNP zM_ = zero_or_empty<MatNP>(), z2_ = zero_or_empty<MatNP>(), YM_prev_ = zero_or_empty<MatNP>(),
        Y2_prev_ = zero_or_empty<MatNP>(), W_f_ = zero_or_empty<MatNP>();
  VecN tau_f_ = zero_or_empty<VecN>();
};

/// Y_M(q, qd) of the two-link arm: Y_M theta = M(q) qd (eq. 45 parameters).
inline Mat25 two_link_momentum_regressor(const Trig& t, const Vec2& qd) noexcept {
  Mat25 Y;
  Y << qd[0] + qd[1], t.c2 * (2.0 * qd[0] + qd[1]), qd[0], 0.0, 0.0, qd[0] + qd[1], t.c2 * qd[0], 0.0, 0.0, 0.0;
  return Y;
}

/// Y_2(q, qd) of the two-link arm: Y_2 theta = G(q) - C(q, qd)^T qd.
inline Mat25 two_link_lagrange_regressor(const Trig& t, const Vec2& qd) noexcept {
  Mat25 Y;
  Y << 0.0, 0.0, 0.0, t.c12, t.c1, 0.0, t.s2 * qd[0] * (qd[0] + qd[1]), 0.0, t.c12, 0.0;
  return Y;
}

}  // namespace adaptation
}  // namespace rac
