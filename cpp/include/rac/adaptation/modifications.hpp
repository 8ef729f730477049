// rac/adaptation/modifications.hpp: robust modifications of an adaptive law and the
// parameter box, shared by every estimator in rac/adaptation/ (any parameter count P).
//
// An adaptive law P_hat' = Gamma r (r the regressor-times-error "drive") integrates
// whatever reaches it, noise and unmodelled torques included; with a persistently
// non-zero drive the estimate drifts. The classical remedies (Ioannou & Sun, "Robust
// Adaptive Control", 1996, ch. 8):
//
//   dead zone       r <- max(0, 1 - delta / |s|) r    (no adaptation while |s| <= delta;
//                   continuous in s, so it does not add a switching term)
//   sigma           P_hat' = Gamma (r - sigma (P_hat - P_0))
//   e-modification  P_hat' = Gamma (r - sigma |s| (P_hat - P_0))   (Narendra & Annaswamy 1987)
//
// with s the tracking variable that drives the law (Z_q here) and P_0 the prior centre
// the leakage pulls towards (the nominal model: P_0 = 0). Sigma-modification biases the
// estimate by O(sigma); e-modification only while the error is large.
//
// The box [lo, hi] is the projection of the law onto bounds derived from priors
// (rac/adaptation/bounds.hpp): after each step P_hat is clipped component-wise. For a
// diagonal Gamma this is the orthogonal projection in the Gamma^-1 metric, so the
// Lyapunov argument survives it (Ioannou & Sun, sec. 8.5.3).
#pragma once

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Core>

#include "rac/joint_count.hpp"

namespace rac {
namespace adaptation {

/// P values, or P = Eigen::Dynamic with storage for MaxP inline (no heap).
template <int P, int MaxP = P>
using ParamVec = Eigen::Matrix<double, P, 1, 0, MaxP, 1>;
template <int P, int MaxP = P>
using ParamMat = Eigen::Matrix<double, P, P, 0, MaxP, MaxP>;

/// Leakage that keeps an estimate from drifting under a persistent drive.
enum class Leakage : int {
  none = 0,            ///< no leakage (the paper's law)
  sigma = 1,           ///< - sigma (P_hat - P_0)
  e_modification = 2,  ///< - sigma |s| (P_hat - P_0)
};

/// The robust modifications applied to any law's drive.
struct RobustModification {
  double dead_zone = 0.0;            ///< delta on |s| [unit of s]; 0 = off
  Leakage leakage = Leakage::none;
  double leakage_gain = 0.0;         ///< sigma [1/s] (sigma) or [1/unit of s] (e-modification)

  void validate(const std::string& where) const {
    if (!(std::isfinite(dead_zone) && dead_zone >= 0.0))
      throw std::invalid_argument(where + "dead_zone must be finite and >= 0");
    const int l = static_cast<int>(leakage);
    if (l < 0 || l > 2) throw std::invalid_argument(where + "leakage must be none, sigma or e_modification");
    if (!(std::isfinite(leakage_gain) && leakage_gain >= 0.0))
      throw std::invalid_argument(where + "leakage_gain must be finite and >= 0");
  }

  /// Continuous dead-zone factor max(0, 1 - delta / |s|) for |s| = s_norm.
  double dead_zone_factor(double s_norm) const noexcept {
    if (dead_zone <= 0.0) return 1.0;
    return s_norm <= dead_zone ? 0.0 : 1.0 - dead_zone / s_norm;
  }

  /// The leakage coefficient multiplying (P_hat - P_0) for |s| = s_norm.
  double leak(double s_norm) const noexcept {
    switch (leakage) {
      case Leakage::none: return 0.0;
      case Leakage::sigma: return leakage_gain;
      case Leakage::e_modification: return leakage_gain * s_norm;
    }
    return 0.0;
  }
};

/// Component-wise bounds lo <= P_hat <= hi (projection of the law). For P = Dynamic
/// the owner sizes lo and hi (they start empty).
template <int P, int MaxP = P>
struct ParameterBox {
  bool enabled = false;
  ParamVec<P, MaxP> lo = constant_or_empty<ParamVec<P, MaxP>>(-1e3);
  ParamVec<P, MaxP> hi = constant_or_empty<ParamVec<P, MaxP>>(1e3);

  void validate(const std::string& where) const {
    if (lo.size() != hi.size()) throw std::invalid_argument(where + "bounds lo and hi must have one size");
    for (int i = 0; i < int(lo.size()); ++i)
      if (!(std::isfinite(lo[i]) && std::isfinite(hi[i]) && lo[i] <= hi[i]))
        throw std::invalid_argument(where + "bounds must be finite with lo <= hi (component " + std::to_string(i) + ")");
  }
  bool contains(const ParamVec<P, MaxP>& v) const noexcept {
    return (v.array() >= lo.array()).all() && (v.array() <= hi.array()).all();
  }
  /// Clip v into the box when enabled; returns true when a component moved.
  bool clamp(ParamVec<P, MaxP>& v) const noexcept {
    if (!enabled) return false;
    bool acted = false;
    for (int i = 0; i < int(v.size()); ++i) {
      const double c = std::min(std::max(v[i], lo[i]), hi[i]);
      acted |= c != v[i];
      v[i] = c;
    }
    return acted;
  }
};

}  // namespace adaptation
}  // namespace rac
