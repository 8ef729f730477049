// rac/adaptation/bounds.hpp: parameter bounds derived from stated priors, never from
// the true plant (docs/adaptation.md, "Bounds from physics").
//
// Two-link arm (point masses m1, m2 at the ends of links l1, l2, gravity g). A user
// states, for each physical quantity, an interval around the nominal (Table 2) model:
//     l_i in [f_lo, f_hi] l_i,nom,   g in [g_lo, g_hi] g_nom,   m_i in [0, k m_i,nom]
// Every base parameter of eq. (45) is a product of non-negative factors, monotone in
// each, so its interval is the product of the factors' end points:
//     theta1 = l2^2 m2              in [0, l2+^2 m2+]
//     theta2 = l1 l2 m2             in [0, l1+ l2+ m2+]
//     theta3 = l1^2 (m1 + m2)       in [0, l1+^2 (m1+ + m2+)]
//     theta4 = m2 l2 g              in [0, m2+ l2+ g+]
//     theta5 = (m1 + m2) l1 g       in [0, (m1+ + m2+) l1+ g+]
// (lower ends 0 because a mass may be 0), and P = theta - theta_k lies in
// [theta_lo - theta_k, theta_hi - theta_k]. The nominal model itself (P = 0) is
// always inside. A consistency condition every point-mass arm satisfies, used as a
// check: theta2^2 <= theta1 theta3 (M(q) positive definite for every q2).
//
// Rigid bodies (10 parameters, for a payload or a chain link): RigidBodyPrior states a
// mass interval [m_lo, m_hi] and a box for the centre of mass; rac/adaptation/
// consistent.hpp keeps an estimate inside that set and physically consistent.
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Core>

#include "rac/arm_parameters.hpp"
#include "rac/adaptation/modifications.hpp"

namespace rac {
namespace adaptation {

/// Priors on the two-link arm's physical quantities, relative to the nominal model.
struct TwoLinkPrior {
  double length_lo = 0.8;   ///< l_i >= length_lo l_i,nom
  double length_hi = 1.2;   ///< l_i <= length_hi l_i,nom
  double gravity_lo = 0.9;  ///< g >= gravity_lo g_nom
  double gravity_hi = 1.2;  ///< g <= gravity_hi g_nom
  double mass_factor = 4.0; ///< m_i in [0, mass_factor m_i,nom]

  void validate(const std::string& where = "TwoLinkPrior.") const {
    auto need = [&](bool ok, const char* name, const char* rule) {
      if (!ok) throw std::invalid_argument(where + name + " " + rule);
    };
    need(std::isfinite(length_lo) && length_lo > 0.0, "length_lo", "must be finite and > 0");
    need(std::isfinite(length_hi) && length_hi >= length_lo, "length_hi", "must be finite and >= length_lo");
    need(std::isfinite(gravity_lo) && gravity_lo >= 0.0, "gravity_lo", "must be finite and >= 0");
    need(std::isfinite(gravity_hi) && gravity_hi >= gravity_lo, "gravity_hi", "must be finite and >= gravity_lo");
    need(std::isfinite(mass_factor) && mass_factor >= 1.0, "mass_factor", "must be finite and >= 1");
  }
};

/// Interval [lo, hi] of theta (eq. 45) implied by the prior around `nominal`.
inline void two_link_theta_bounds(const ArmParameters& nominal, const TwoLinkPrior& prior, Vec5& lo, Vec5& hi) {
  prior.validate();
  const double l1 = prior.length_hi * nominal.l1, l2 = prior.length_hi * nominal.l2;
  const double m1 = prior.mass_factor * nominal.m1, m2 = prior.mass_factor * nominal.m2;
  const double g = prior.gravity_hi * nominal.g;
  lo.setZero();
  hi << l2 * l2 * m2, l1 * l2 * m2, l1 * l1 * (m1 + m2), m2 * l2 * g, (m1 + m2) * l1 * g;
}

/// The box for P = theta - theta_k implied by the prior (the projection of `tuned`).
inline ParameterBox<5> two_link_P_box(const ArmParameters& nominal, const TwoLinkPrior& prior) {
  Vec5 lo, hi;
  two_link_theta_bounds(nominal, prior, lo, hi);
  const Vec5 th_k = theta(nominal);
  ParameterBox<5> b;
  b.enabled = true;
  b.lo = lo - th_k;
  b.hi = hi - th_k;
  return b;
}

/// theta2^2 <= theta1 theta3 (and theta1, theta3 >= 0): M(q) >= 0 for every q2.
inline bool two_link_consistent(const Vec5& th) noexcept {
  return th[0] >= 0.0 && th[2] >= 0.0 && th[1] * th[1] <= th[0] * th[2];
}

/// Prior on one rigid body: mass interval and centre-of-mass box (in the body frame).
struct RigidBodyPrior {
  double mass_lo = 0.0;                                   ///< [kg]
  double mass_hi = 1.0;                                   ///< [kg]
  Eigen::Vector3d com_lo = Eigen::Vector3d::Constant(-0.1);  ///< [m]
  Eigen::Vector3d com_hi = Eigen::Vector3d::Constant(0.1);   ///< [m]

  void validate(const std::string& where = "RigidBodyPrior.") const {
    if (!(std::isfinite(mass_lo) && mass_lo >= 0.0)) throw std::invalid_argument(where + "mass_lo must be finite and >= 0");
    if (!(std::isfinite(mass_hi) && mass_hi > mass_lo))
      throw std::invalid_argument(where + "mass_hi must be finite and > mass_lo");
    if (!(com_lo.allFinite() && com_hi.allFinite() && (com_lo.array() <= com_hi.array()).all()))
      throw std::invalid_argument(where + "com_lo/com_hi must be finite with com_lo <= com_hi");
  }
  /// A rigid body of mass m_nom times [lo_factor, hi_factor] with its centre of mass
  /// within `half_extent` of `centre` (the bounding box of the body).
  static RigidBodyPrior around(double m_nom, double lo_factor, double hi_factor, const Eigen::Vector3d& centre,
                               const Eigen::Vector3d& half_extent) {
    RigidBodyPrior p;
    p.mass_lo = lo_factor * m_nom;
    p.mass_hi = hi_factor * m_nom;
    p.com_lo = centre - half_extent;
    p.com_hi = centre + half_extent;
    return p;
  }
};

}  // namespace adaptation
}  // namespace rac
