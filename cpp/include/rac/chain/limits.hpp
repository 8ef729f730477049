// rac/chain/limits.hpp: the state checks of the real-time chain functions, as a
// status word (rac/types.hpp bits, plus the chain's limit bits below): non-finite
// input -> status::kFaultNonFinite; a joint outside [lower, upper], |qd| above the
// velocity limit or |tau| above the effort limit -> the informational bits (nothing
// is clamped). noexcept, no allocation.
#pragma once

#include <cmath>
#include <cstdint>

#include "rac/chain/model.hpp"
#include "rac/types.hpp"

namespace rac {

namespace chain_status {
constexpr std::uint32_t kPositionLimit = 1u << 16;  ///< some q_i outside [lower_i, upper_i]
constexpr std::uint32_t kVelocityLimit = 1u << 17;  ///< some |qd_i| above velocity_i
constexpr std::uint32_t kEffortLimit = 1u << 18;    ///< some |tau_i| above effort_i
}  // namespace chain_status

/// Status of (q, qd): non-finite fault, position and velocity limit bits.
template <int N>
inline std::uint32_t check_state(const SerialChain<N>& model, const JointVecIn<N>& q, const JointVecIn<N>& qd) noexcept {
  std::uint32_t s = status::kOk;
  const int n = model.dof();
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(q[i]) || !std::isfinite(qd[i])) {
      s |= status::kFaultNonFinite;
      continue;
    }
    if (q[i] < model.lower()[i] || q[i] > model.upper()[i]) s |= chain_status::kPositionLimit;
    if (std::abs(qd[i]) > model.velocity_limit()[i]) s |= chain_status::kVelocityLimit;
  }
  return s;
}

/// Status of a joint torque: non-finite fault, effort limit bit.
template <int N>
inline std::uint32_t check_effort(const SerialChain<N>& model, const JointVecIn<N>& tau) noexcept {
  std::uint32_t s = status::kOk;
  const int n = model.dof();
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(tau[i]))
      s |= status::kFaultNonFinite;
    else if (std::abs(tau[i]) > model.effort_limit()[i])
      s |= chain_status::kEffortLimit;
  }
  return s;
}

}  // namespace rac
