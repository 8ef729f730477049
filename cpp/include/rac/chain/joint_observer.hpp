// rac/chain/joint_observer.hpp: the model-based joint-state observer of a serial chain
// (rac/sensor.hpp, estimator = observer): the joint position and velocity the controller
// reads, estimated from noisy, quantised and delayed joint measurements with the nominal
// model and the torque actually applied.
//
// Per joint i, the state [q_i, qd_i, d_i], d the acceleration the nominal model misses
// (its error, a payload, friction), a random walk. One period, torque tau held:
//   predict:  a = FD_n(q_hat, qd_hat, tau) + d_hat      (FD_n: ABA on the nominal model)
//             q_hat  <- q_hat + dt qd_hat + dt^2/2 a,   qd_hat <- qd_hat + dt a
//   correct:  r = [q_m - q_hat; qd_m - qd_hat]          (qd_m only with velocity = measured)
//             [q_hat; qd_hat; d_hat] <- [q_hat; qd_hat; d_hat] + L r
// L_i the steady-state Kalman gain of rac/sensor.hpp observer_gain for joint i's noise
// and process intensity (set_gain; zero until set). The measurement of sample k - D (D = delay_samples)
// corrects the state at t_{k-D}; what the controller reads at t_k is that state predicted
// D periods on with the torques held over them (the model and d_hat, no correction):
// the delay costs no lag where the model is right. In the first D periods the controller
// reads the first sample (rac/sensor.hpp): it passes as it is, and the observer starts
// at period D from that sample (t_0) and the torques applied since.
//
// A non-finite measurement passes through to the controller as it is (it flags the fault
// and answers with its fault torque); the observer then predicts without correcting.
// A non-finite prediction (a model far from the arm) restarts the observer from the
// measurement. reset() before a run; update() is noexcept and allocation-free (the
// torque history is allocated at construction).
#pragma once

#include <cmath>
#include <cstddef>
#include <vector>

#include "rac/chain/aba.hpp"
#include "rac/sensor.hpp"

namespace rac {

template <int N>
class JointObserver {
 public:
  JointObserver() = default;
  /// nominal: the controller's model; delay_samples >= 0. Configuration time.
  JointObserver(const SerialChain<N>& nominal, double dt, int delay_samples)
      : model_(nominal), data_(model_), dt_(dt), delay_(delay_samples) {
    tau_.assign(static_cast<std::size_t>(delay_samples) + 1, JointVec<N>::Zero(model_.dof()));
    q_ = qd_ = d_ = JointVec<N>::Zero(model_.dof());
    for (auto& l : l_) l = JointVec<N>::Zero(model_.dof());
  }
  /// Joint i's gain (observer_gain(...).L). Configuration time.
  void set_gain(int i, const Eigen::Matrix<double, 3, 2>& L) {
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 2; ++c) l_[2 * r + c][i] = L(r, c);
  }

  bool active() const noexcept { return !tau_.empty(); }
  void reset() noexcept {
    started_ = false;
    for (auto& t : tau_) t.setZero();
    head_ = 0;
    seen_ = 0;
  }

  /// The controller's joint state for this period: q, qd hold the measurement of sample
  /// k - D on entry and the estimate at t_k on return.
  void update(JointVec<N>& q, JointVec<N>& qd) noexcept {
    if (!active()) return;
    if (seen_ < delay_) {  // the first sample, held (header comment)
      ++seen_;
      return;
    }
    const bool finite = q.allFinite() && qd.allFinite();
    if (!started_) {
      if (!finite) return;
      q_ = q;
      qd_ = qd;
      d_.setZero();
      started_ = true;
    } else {
      // the torque held over [t_{k-D-1}, t_{k-D}]: the oldest of the history
      predict(q_, qd_, tau_[head_]);
      if (!(q_.allFinite() && qd_.allFinite())) {
        if (!finite) {
          started_ = false;
          return;
        }
        q_ = q;
        qd_ = qd;
        d_.setZero();
      } else if (finite) {
        for (int i = 0; i < q_.size(); ++i) {
          const double rq = q[i] - q_[i], rv = qd[i] - qd_[i];
          q_[i] += l_[0][i] * rq + l_[1][i] * rv;
          qd_[i] += l_[2][i] * rq + l_[3][i] * rv;
          d_[i] += l_[4][i] * rq + l_[5][i] * rv;
        }
      }
    }
    if (!finite) return;  // the controller sees the fault
    q = q_;
    qd = qd_;
    // on over the delay with the torques applied since t_{k-D}
    const std::size_t H = tau_.size();
    for (std::size_t j = 1; j < H; ++j) predict(q, qd, tau_[(head_ + j) % H]);
    if (!(q.allFinite() && qd.allFinite())) {
      q = q_;
      qd = qd_;
    }
  }

  /// The torque the controller applies over the coming period (call after each step).
  void applied(const JointVec<N>& tau) noexcept {
    if (!active()) return;
    if (!tau.allFinite()) return;
    tau_[head_] = tau;  // overwrites the oldest, now used
    head_ = head_ + 1 == tau_.size() ? 0 : head_ + 1;
  }

  const JointVec<N>& disturbance() const noexcept { return d_; }

 private:
  void predict(JointVec<N>& q, JointVec<N>& qd, const JointVec<N>& tau) noexcept {
    acc_ = aba(model_, data_, q, qd, tau);
    acc_ += d_;
    q += dt_ * qd + (0.5 * dt_ * dt_) * acc_;
    qd += dt_ * acc_;
  }

  SerialChain<N> model_;
  ChainData<N> data_{model_};
  JointVec<N> l_[6];  ///< the gains per joint: L(0,0), L(0,1), L(1,0), L(1,1), L(2,0), L(2,1)
  double dt_ = 0.0;
  int delay_ = 0, seen_ = 0;
  std::vector<JointVec<N>> tau_;  ///< the last D + 1 torques, oldest at head_
  std::size_t head_ = 0;
  bool started_ = false;
  JointVec<N> q_, qd_, d_, acc_;
};

}  // namespace rac
