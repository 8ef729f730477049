// rac/arm_parameters.hpp: the two-link elbow arm's physical parameters and the
// base-parameter vector theta of eq. (45) (docs/errata.md, A5).
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>

#include "rac/types.hpp"

namespace rac {

/// Planar two-link elbow arm with point masses m1, m2 at the distal ends of links
/// l1, l2; q1 measured from the x axis, q2 relative; gravity g along -y (Table 1).
struct ArmParameters {
  double l1 = 1.0;  ///< link 1 length [m]
  double l2 = 1.0;  ///< link 2 length [m]
  double m1 = 1.0;  ///< point mass at the end of link 1 [kg]
  double m2 = 1.0;  ///< point mass at the end of link 2 [kg]
  double g = 9.8;   ///< gravitational acceleration [m/s^2]

  /// Throws std::invalid_argument naming the field unless every value is finite,
  /// lengths and masses are > 0 and g >= 0. `where` prefixes the field name.
  void validate(const std::string& where = "ArmParameters") const {
    auto positive = [&](double v, const char* name) {
      if (!std::isfinite(v) || !(v > 0.0))
        throw std::invalid_argument(where + "." + name + " must be finite and > 0 (got " +
                                    std::to_string(v) + ")");
    };
    positive(l1, "l1");
    positive(l2, "l2");
    positive(m1, "m1");
    positive(m2, "m2");
    if (!std::isfinite(g) || g < 0.0)
      throw std::invalid_argument(where + ".g must be finite and >= 0 (got " + std::to_string(g) +
                                  ")");
  }
};

/// Table 1: the simulated (true) arm.
inline ArmParameters table1_arm() noexcept { return ArmParameters{1.0, 1.0, 1.0, 1.0, 9.8}; }
/// Table 2: the controller's known (nominal) model.
inline ArmParameters table2_known_arm() noexcept { return ArmParameters{0.9, 0.9, 0.9, 0.5, 9.0}; }

/// eq. (45), read as docs/errata.md, A5: the base parameters in which M, C, G are linear,
///   theta = [l2^2 m2, l1 l2 m2, l1^2 (m1+m2), m2 l2 g, (m1+m2) l1 g].
inline Vec5 theta(const ArmParameters& p) noexcept {
  Vec5 th;
  th << p.l2 * p.l2 * p.m2, p.l1 * p.l2 * p.m2, p.l1 * p.l1 * (p.m1 + p.m2), p.m2 * p.l2 * p.g,
      (p.m1 + p.m2) * p.l1 * p.g;
  return th;
}

}  // namespace rac
