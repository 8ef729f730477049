// rac/chain/plant.hpp: the simulated arm on a SerialChain<N>.
//
//   qdd = FD(q, qd, tau + tau_ext + tau_f(qd))        FD: aba (default) or CRBA + Cholesky
//   tau_f = -damping qd - friction tanh(qd / coulomb_eps)   (friction.hpp; eps = 0: sign, sign(0) = 0)
//           - F_v qd - F_c tanh(qd / eps_u)                 (set_unmodelled_friction: what the
//                                                             URDF does not state, per joint)
// integrated by classical RK4 with `substeps` equal substeps per step of dt, the
// torques held constant over the step (zero-order hold). A payload (10 parameters
// in the tip frame, spatial.hpp order) attached with attach_payload(p, t_attach, t_release)
// joins link N for the steps that start at t_attach <= t < t_release (the parameter set
// is switched; nothing else changes). Time is t0 + k dt after k steps from reset(q, qd,
// t0) (a product, not a running sum: the event falls on the same step as k dt >= t_attach
// in a loop that counts periods). This is the one plant of the chain closed loop
// (rac/task/chain_simulation.hpp) and of the Python loops (rac.TaskController's tests). Joint limits are reported in the status word
// (limits.hpp bits), never clamped. step() is noexcept and allocation-free: a
// non-finite torque returns status::kFaultNonFinite with the state untouched; a
// non-finite result returns status::kFaultNumerical with the state untouched.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>

#include "rac/chain/aba.hpp"
#include "rac/chain/friction.hpp"
#include "rac/chain/limits.hpp"

namespace rac {

/// How the plant computes the joint accelerations.
enum class ForwardDynamicsMethod : int { aba = 0, crba_cholesky = 1 };

struct ChainPlantConfig {
  double dt = 1e-3;            ///< step [s] (> 0)
  int substeps = 1;            ///< RK4 substeps per step, 1 .. 10000
  double coulomb_eps = 1e-2;   ///< Coulomb smoothing velocity [rad/s or m/s] (>= 0; 0 = sign)
  bool friction = true;        ///< apply the model's joint friction
  ForwardDynamicsMethod method = ForwardDynamicsMethod::aba;

  /// Throws std::invalid_argument naming the field.
  void validate(const std::string& where = "ChainPlantConfig") const {
    if (!std::isfinite(dt) || !(dt > 0.0)) throw std::invalid_argument(where + ".dt must be finite and > 0");
    if (substeps < 1 || substeps > 10000) throw std::invalid_argument(where + ".substeps must be in [1, 10000]");
    if (!std::isfinite(coulomb_eps) || !(coulomb_eps >= 0.0))
      throw std::invalid_argument(where + ".coulomb_eps must be finite and >= 0");
  }
};

template <int N>
class ChainPlant {
 public:
  using Vec = JointVec<N>;

  ChainPlant(const SerialChain<N>& model, const ChainPlantConfig& cfg = {})
      : model_(model), cfg_((cfg.validate(), cfg)), data_(model), theta_(model.parameters()), theta_payload_(theta_) {
    const int n = model_.dof();
    q_.setZero(n);
    qd_.setZero(n);
    qdd_.setZero(n);
  }

  /// Sets the state; throws std::invalid_argument unless finite (and of the model's size).
  void reset(const Vec& q, const Vec& qd, double t = 0.0) {
    if (q.size() != model_.dof() || qd.size() != model_.dof())
      throw std::invalid_argument("ChainPlant::reset: q and qd must have " + std::to_string(model_.dof()) +
                                  " entries (got " + std::to_string(q.size()) + ", " + std::to_string(qd.size()) +
                                  ")");
    if (!all_finite(q) || !all_finite(qd) || !std::isfinite(t))
      throw std::invalid_argument("ChainPlant::reset: q, qd and t must be finite");
    q_ = q;
    qd_ = qd;
    t0_ = t;
    t_ = t;
    k_ = 0;
    qdd_.setZero();
  }

  /// Joint friction of the true arm that its description does not state (configuration
  /// time: throws std::invalid_argument): tau_f -= viscous qd + coulomb tanh(qd / eps).
  void set_unmodelled_friction(const Vec& viscous, const Vec& coulomb, double eps) {
    const int n = model_.dof();
    if (viscous.size() != n || coulomb.size() != n)
      throw std::invalid_argument("ChainPlant::set_unmodelled_friction: viscous and coulomb must have " +
                                  std::to_string(n) + " entries");
    if (!all_finite(viscous) || !all_finite(coulomb) || (viscous.array() < 0.0).any() || (coulomb.array() < 0.0).any())
      throw std::invalid_argument("ChainPlant::set_unmodelled_friction: viscous and coulomb must be finite and >= 0");
    if (!(std::isfinite(eps) && eps > 0.0))
      throw std::invalid_argument("ChainPlant::set_unmodelled_friction: eps must be finite and > 0");
    viscous_ = viscous;
    coulomb_ = coulomb;
    eps_u_ = eps;
    unmodelled_ = (viscous.array() != 0.0).any() || (coulomb.array() != 0.0).any();
  }

  /// Attach `payload` (10 parameters in the tip frame) from t_attach until t_release
  /// (configuration time: throws).
  void attach_payload(const Params10& payload, double t_attach,
                      double t_release = std::numeric_limits<double>::infinity()) {
    if (std::isnan(t_attach)) throw std::invalid_argument("ChainPlant::attach_payload: t_attach must not be NaN");
    if (!(t_release > t_attach)) throw std::invalid_argument("ChainPlant::attach_payload: t_release must be after t_attach");
    theta_payload_ = model_.parameters_with_payload(payload);
    model_.with_parameters(theta_payload_);  // validates the loaded link (throws naming it)
    t_attach_ = t_attach;
    t_release_ = t_release;
  }
  void detach_payload() noexcept { t_attach_ = std::numeric_limits<double>::infinity(); }

  /// One step of dt with the drive torque tau and an external joint torque tau_ext.
  std::uint32_t step(const Vec& tau, const Vec& tau_ext) noexcept {
    if constexpr (N == kDynamicJoints) {
      if (tau.size() != q_.size() || tau_ext.size() != q_.size()) return status::kFaultRange;
    }
    if (!all_finite(tau) || !all_finite(tau_ext)) return status::kFaultNonFinite;
    const ChainParams<N>& th = payload_attached() ? theta_payload_ : theta_;
    const Vec u = tau + tau_ext;
    const double h = cfg_.dt / cfg_.substeps;
    Vec q = q_, qd = qd_, a1 = Vec::Zero(model_.dof());
    for (int k = 0; k < cfg_.substeps; ++k) {
      a1 = accel(th, q, qd, u);
      const Vec q2 = q + 0.5 * h * qd, v2 = qd + 0.5 * h * a1;
      const Vec a2 = accel(th, q2, v2, u);
      const Vec q3 = q + 0.5 * h * v2, v3 = qd + 0.5 * h * a2;
      const Vec a3 = accel(th, q3, v3, u);
      const Vec q4 = q + h * v3, v4 = qd + h * a3;
      const Vec a4 = accel(th, q4, v4, u);
      q += (h / 6.0) * (qd + 2.0 * v2 + 2.0 * v3 + v4);
      qd += (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
    }
    if (!all_finite(q) || !all_finite(qd)) return status::kFaultNumerical;
    q_ = q;
    qd_ = qd;
    qdd_ = a1;
    t_ = t0_ + static_cast<double>(++k_) * cfg_.dt;
    return check_state(model_, q_, qd_) | check_effort(model_, tau);
  }
  std::uint32_t step(const Vec& tau) noexcept { return step(tau, Vec::Zero(model_.dof())); }

  /// qdd at (q, qd) under the joint torque u (friction added), current parameter set.
  Vec acceleration(const Vec& q, const Vec& qd, const Vec& u) noexcept {
    return accel(payload_attached() ? theta_payload_ : theta_, q, qd, u);
  }

  const Vec& q() const noexcept { return q_; }
  const Vec& qd() const noexcept { return qd_; }
  /// qdd at the start of the last step.
  const Vec& qdd() const noexcept { return qdd_; }
  double t() const noexcept { return t_; }
  bool payload_attached() const noexcept { return t_ >= t_attach_ && t_ < t_release_; }
  const SerialChain<N>& model() const noexcept { return model_; }
  const ChainPlantConfig& config() const noexcept { return cfg_; }
  /// The parameters in use now (10N).
  const ChainParams<N>& parameters() const noexcept { return payload_attached() ? theta_payload_ : theta_; }

 private:
  Vec accel(const ChainParams<N>& th, const Vec& q, const Vec& qd, const Vec& u) noexcept {
    Vec t = u;
    if (cfg_.friction) t += friction_torque(model_, qd, cfg_.coulomb_eps);
    if (unmodelled_)
      for (int i = 0; i < model_.dof(); ++i) t[i] -= viscous_[i] * qd[i] + coulomb_[i] * std::tanh(qd[i] / eps_u_);
    return cfg_.method == ForwardDynamicsMethod::aba ? aba(model_, data_, th, q, qd, t)
                                                     : forward_dynamics_crba(model_, data_, th, q, qd, t);
  }

  SerialChain<N> model_;
  ChainPlantConfig cfg_;
  ChainData<N> data_;
  ChainParams<N> theta_, theta_payload_;
  double t_attach_ = std::numeric_limits<double>::infinity();
  double t_release_ = std::numeric_limits<double>::infinity();
  Vec viscous_ = zero_or_empty<Vec>(), coulomb_ = zero_or_empty<Vec>();
  double eps_u_ = 0.02;
  bool unmodelled_ = false;
  double t0_ = 0.0;
  long long k_ = 0;
  Vec q_, qd_, qdd_;  // sized by the constructor
  double t_ = 0.0;
};

}  // namespace rac
