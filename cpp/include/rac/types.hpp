// rac/types.hpp: fixed-size Eigen types and the status bits shared by every header.
#pragma once

#include <cmath>
#include <cstdint>

#include <Eigen/Core>

namespace rac {

/// Default memory budget of one closed-loop run's log [bytes] (4 GiB): Scenario::max_log_bytes
/// and the chain study's runs.
constexpr double kDefaultMaxLogBytes = 4294967296.0;

using Vec2 = Eigen::Matrix<double, 2, 1>;
using Mat2 = Eigen::Matrix<double, 2, 2>;
using Vec5 = Eigen::Matrix<double, 5, 1>;
using Mat5 = Eigen::Matrix<double, 5, 5>;
using Mat25 = Eigen::Matrix<double, 2, 5>;  // regressor: 2 joints x 5 parameters

/// Bits of the status word returned by every controller step (0 = nominal).
/// Bits below `kFaultMask` are informational; bits in it mean the torque is the
/// documented safe torque and the adaptive state was left untouched.
namespace status {
constexpr std::uint32_t kOk = 0;
constexpr std::uint32_t kSingular = 1u << 0;        ///< damped Jacobian inverse in use (q2 near 0 or pi)
constexpr std::uint32_t kSaturated = 1u << 1;       ///< torque clipped to the configured limit
constexpr std::uint32_t kProjected = 1u << 2;       ///< box projection of P_hat acted
constexpr std::uint32_t kFaultNonFinite = 1u << 3;  ///< a measurement or reference was NaN or Inf
constexpr std::uint32_t kFaultRange = 1u << 4;      ///< an input exceeded the configured magnitude limit
constexpr std::uint32_t kFaultNumerical = 1u << 5;  ///< the computed torque or update was not finite
constexpr std::uint32_t kFaultMask = kFaultNonFinite | kFaultRange | kFaultNumerical;
// Which fault policy produced the safe torque (rac/fault_policy.hpp); set only together
// with a fault bit. None of them: the nominal gravity G_k(q) (FaultPolicy::nominal_gravity).
constexpr std::uint32_t kSafeGravity = 1u << 6;  ///< safe torque: gravity of theta_k + estimated P_hat (policy gravity, or hold after its time)
constexpr std::uint32_t kSafeHold = 1u << 7;     ///< safe torque: the last good torque, held (policy hold, within hold_time)
constexpr std::uint32_t kSafeDamped = 1u << 8;   ///< joint damping -D qd added to the safe torque (qd was valid)
constexpr std::uint32_t kSafeZero = 1u << 9;     ///< no usable model or q: zero torque (before any valid sample, or a non-finite safe torque)

/// True when any fault bit is set.
constexpr bool is_fault(std::uint32_t s) noexcept { return (s & kFaultMask) != 0; }
}  // namespace status

/// Sines and cosines of one configuration, computed once per evaluation point:
/// one sin/cos pair per joint angle, the sums by the addition theorems.
struct Trig {
  double c1, s1, c2, s2, c12, s12;
};

/// Trig from the sines and cosines of q1, q2; those of q1 + q2 by angle addition.
inline Trig trig_from(double s1, double c1, double s2, double c2) noexcept {
  return Trig{c1, s1, c2, s2, c1 * c2 - s1 * s2, s1 * c2 + c1 * s2};
}

inline Trig trig(const Vec2& q) noexcept {
  return trig_from(std::sin(q[0]), std::cos(q[0]), std::sin(q[1]), std::cos(q[1]));
}

/// trig(q0 + dq) from t0 = trig(q0) without calling sin or cos: the angle-addition
/// formulas with sin(dq_i), cos(dq_i) from their Taylor series, for |dq_i| <= 1/8 rad
/// (truncation below dq^11 / 11! < 1.2e-17, under half an ulp of the result; checked
/// against sin, cos in long double in tests/cpp/test_model.cpp). Larger (or non-finite) increments fall
/// back to trig(). RK4's inner stages use it (plant.hpp): the plant then costs one
/// sin/cos pair per angle per step, like the controller.
inline Trig trig_shift(const Vec2& q0, const Trig& t0, const Vec2& dq) noexcept {
  constexpr double kMax = 0.125;
  if (!(std::abs(dq[0]) <= kMax && std::abs(dq[1]) <= kMax)) return trig(Vec2(q0 + dq));
  auto sc = [](double d, double& s, double& c) {
    const double d2 = d * d;
    s = d + d * d2 * (-1.0 / 6 + d2 * (1.0 / 120 + d2 * (-1.0 / 5040 + d2 * (1.0 / 362880))));
    c = 1.0 + d2 * (-0.5 + d2 * (1.0 / 24 + d2 * (-1.0 / 720 + d2 * (1.0 / 40320 + d2 * (-1.0 / 3628800)))));
  };
  double sd1, cd1, sd2, cd2;
  sc(dq[0], sd1, cd1);
  sc(dq[1], sd2, cd2);
  return trig_from(t0.s1 * cd1 + t0.c1 * sd1, t0.c1 * cd1 - t0.s1 * sd1, t0.s2 * cd2 + t0.c2 * sd2,
                   t0.c2 * cd2 - t0.s2 * sd2);
}

/// All entries finite (no NaN, no Inf): sum_i 0 * v_i is 0 exactly when every v_i is
/// finite (0 * Inf and 0 * NaN are NaN); no branch per entry, vectorised by Eigen.
template <typename Derived>
inline bool all_finite(const Eigen::MatrixBase<Derived>& v) noexcept {
  return (v.derived().array() * 0.0).sum() == 0.0;
}

}  // namespace rac
