// rac/fault_policy.hpp: the torque a controller commands on a step that cannot run
// its law (a NaN, Inf or out-of-range input, or a non-finite torque or update), and
// the state that policy needs. docs/faults.md has the measured dropout figures.
//
//   nominal_gravity  tau = G(theta_k, q)                                   (rac <= 0.1)
//   gravity          tau = G(theta_k + P_hat, q) + b_hat - D qd             (default)
//   hold             tau = tau_last (the last good torque) while the fault run is
//                    shorter than hold_time, then as `gravity`
//
// q is the measured q when it is usable (finite, within the input limit), else the
// last valid q; with neither (no valid sample yet) the torque is zero (kSafeZero).
// -D qd is added only when the measured qd is usable. G(theta_k + P_hat, q) + b_hat is
// the best static model the controller has: the nominal parameters plus the estimated
// ones (for the two-link theta of eq. 45 only theta[3], theta[4] enter G), plus the
// estimated constant joint torques b_hat when the adaptive law estimates them (they
// absorb a constant disturbance; zero otherwise).
// Each candidate is checked finite before the torque limit clips it (the limit never
// hides a non-finite torque); a non-finite one falls back to the next:
// estimated gravity -> nominal gravity -> zero.
//
// Written over fixed-size vectors of N joints: the two-link Controller and the
// N-joint controllers share it (they differ only in how they compute G).
#pragma once

#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "rac/joint_count.hpp"
#include "rac/types.hpp"

namespace rac {

/// What the safe torque of a faulted step is (ControllerConfig::fault_policy).
enum class FaultPolicy : int {
  nominal_gravity = 0,  ///< G(theta_k, q): the nominal model only (the arm sags by its model error)
  gravity = 1,          ///< G(theta_k + P_hat, q) + b_hat - D qd
  hold = 2,             ///< the last good torque for hold_time, then as gravity
};

inline const char* fault_policy_name(FaultPolicy p) noexcept {
  switch (p) {
    case FaultPolicy::nominal_gravity: return "nominal_gravity";
    case FaultPolicy::gravity: return "gravity";
    case FaultPolicy::hold: return "hold";
  }
  return "unknown";
}

/// Throws std::invalid_argument naming the field (`where` + ".fault_policy", ...).
template <typename Vec>
void validate_fault_policy(FaultPolicy policy, const Eigen::MatrixBase<Vec>& damping, double hold_time,
                           const std::string& where) {
  const int p = static_cast<int>(policy);
  if (p < 0 || p > 2)
    throw std::invalid_argument(where + ".fault_policy must be one of nominal_gravity, gravity, hold");
  if (!all_finite(damping) || (damping.array() < 0.0).any())
    throw std::invalid_argument(where + ".fault_damping must be finite and >= 0 per joint");
  if (!std::isfinite(hold_time) || hold_time < 0.0 || hold_time > 10.0)
    throw std::invalid_argument(where + ".fault_hold_time must be finite and in [0, 10] s");
}

/// The state of the fault response of one controller: the last good torque and the
/// length of the current run of faulted steps. No allocation anywhere.
template <int N>
class FaultResponse {
 public:
  using Vec = BoundedMatrix<N, 1, max_joints_v<N>, 1>;

  void reset() noexcept {
    tau_good_.setZero();
    have_good_ = false;
    fault_steps_ = 0;
  }

  /// A step ran its law and commands `tau` (finite, already clipped): remembered for
  /// `hold`; it ends the current fault run.
  void good(const Vec& tau) noexcept {
    tau_good_ = tau;
    have_good_ = true;
    fault_steps_ = 0;
  }

  /// Faulted steps in the current run before this one.
  std::uint64_t fault_steps() const noexcept { return fault_steps_; }

  /// The safe torque of one faulted step, written into `tau`; returns the kSafe* and
  /// kSaturated bits that describe it. `gravity_of(estimated, g)` writes G at the
  /// usable q (theta_k + P_hat when `estimated`, theta_k otherwise) and returns false
  /// when there is no usable q. `qd` is the measured qd, or nullptr when unusable.
  /// `tau_max` applies when `limit`.
  template <typename GravityFn>
  std::uint32_t safe_torque(FaultPolicy policy, const Vec& damping, double hold_time, double dt, const Vec* qd,
                            bool limit, const Vec& tau_max, GravityFn&& gravity_of, Vec& tau) noexcept {
    std::uint32_t bits = 0;
    const double elapsed = static_cast<double>(fault_steps_) * dt;  // since the fault run began
    if (fault_steps_ < kMaxCount) ++fault_steps_;
    if (policy == FaultPolicy::hold && have_good_ && elapsed < hold_time) {
      tau = tau_good_;  // finite and within the limit by good()'s contract
      return status::kSafeHold;
    }
    const bool estimated = policy != FaultPolicy::nominal_gravity;
    bool ok = gravity_of(estimated, tau) && all_finite(tau);
    if (ok && estimated) bits |= status::kSafeGravity;
    if (!ok && estimated) ok = gravity_of(false, tau) && all_finite(tau);  // estimate unusable: nominal
    if (!ok) {
      tau.setZero();
      return status::kSafeZero;
    }
    if (estimated && qd != nullptr) {
      const Vec damped = tau - damping.cwiseProduct(*qd);
      if (all_finite(damped)) {
        tau = damped;
        bits |= status::kSafeDamped;
      }
    }
    if (limit) {
      const Vec c = tau.cwiseMax(-tau_max).cwiseMin(tau_max);
      if (c != tau) bits |= status::kSaturated;
      tau = c;
    }
    return bits;
  }

 private:
  static constexpr std::uint64_t kMaxCount = std::uint64_t{1} << 62;
  Vec tau_good_ = zero_or_empty<Vec>();
  bool have_good_ = false;
  std::uint64_t fault_steps_ = 0;
};

}  // namespace rac
