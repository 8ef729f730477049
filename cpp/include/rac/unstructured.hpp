// rac/unstructured.hpp: the unstructured terms of eqs. (1) and (23),
//   dA = F_d qd + F_s(qd) + T_d(t),
// that the controller does not model and bounds with its robust term (eqs. 32-34).
// Table 1 read as docs/errata.md, A6: F_d = 2 viscous, F_s = 1 sign(qd) Coulomb, T_d = 5.
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>

#include "rac/types.hpp"

namespace rac {

enum class CoulombModel : int {
  sign = 0,  ///< F_s sign(qd), discontinuous (Table 1 as printed)
  tanh = 1,  ///< F_s tanh(qd / coulomb_eps), smooth
};

/// T_d(t) = constant + step_amplitude * [t >= step_time] + sin_amplitude * sin(sin_omega t + sin_phase).
/// The three shapes add up; set an amplitude to zero to drop a shape.
struct Disturbance {
  Vec2 constant = Vec2::Constant(5.0);  ///< [N m], Table 1
  Vec2 step_amplitude = Vec2::Zero();   ///< [N m]
  double step_time = 0.0;               ///< [s]
  Vec2 sin_amplitude = Vec2::Zero();    ///< [N m]
  double sin_omega = 0.0;               ///< [rad/s]
  double sin_phase = 0.0;               ///< [rad]

  Vec2 operator()(double t) const noexcept {
    Vec2 d = constant;
    if (t >= step_time) d += step_amplitude;
    if (sin_omega != 0.0 || sin_phase != 0.0) d += sin_amplitude * std::sin(sin_omega * t + sin_phase);
    return d;
  }
};

/// Friction and disturbance acting on the plant (eq. 1).
struct UnstructuredTerms {
  Vec2 F_d = Vec2::Constant(2.0);  ///< viscous coefficient per joint [N m s/rad]
  Vec2 F_s = Vec2::Constant(1.0);  ///< Coulomb level per joint [N m]
  CoulombModel coulomb = CoulombModel::sign;
  double coulomb_eps = 1e-3;  ///< velocity scale of the tanh model [rad/s]
  Disturbance T_d;

  /// dA(t, qd) of eq. (23).
  Vec2 operator()(double t, const Vec2& qd) const noexcept {
    Vec2 fs;
    for (int i = 0; i < 2; ++i) {
      if (coulomb == CoulombModel::sign)
        fs[i] = F_s[i] * static_cast<double>((qd[i] > 0.0) - (qd[i] < 0.0));
      else
        fs[i] = F_s[i] * std::tanh(qd[i] / coulomb_eps);
    }
    return F_d.cwiseProduct(qd) + fs + T_d(t);
  }

  /// No friction, no disturbance.
  static UnstructuredTerms none() noexcept {
    UnstructuredTerms u;
    u.F_d.setZero();
    u.F_s.setZero();
    u.T_d.constant.setZero();
    return u;
  }

  void validate(const std::string& where = "UnstructuredTerms") const {
    auto finite = [&](bool ok, const char* name, const char* rule) {
      if (!ok) throw std::invalid_argument(where + "." + name + " " + rule);
    };
    finite(all_finite(F_d) && (F_d.array() >= 0.0).all(), "F_d", "must be finite and >= 0");
    finite(all_finite(F_s) && (F_s.array() >= 0.0).all(), "F_s", "must be finite and >= 0");
    finite(std::isfinite(coulomb_eps) && coulomb_eps > 0.0, "coulomb_eps", "must be finite and > 0");
    finite(coulomb == CoulombModel::sign || coulomb == CoulombModel::tanh, "coulomb", "must be sign or tanh");
    finite(all_finite(T_d.constant), "T_d.constant", "must be finite");
    finite(all_finite(T_d.step_amplitude), "T_d.step_amplitude", "must be finite");
    finite(std::isfinite(T_d.step_time), "T_d.step_time", "must be finite");
    finite(all_finite(T_d.sin_amplitude), "T_d.sin_amplitude", "must be finite");
    finite(std::isfinite(T_d.sin_omega), "T_d.sin_omega", "must be finite");
    finite(std::isfinite(T_d.sin_phase), "T_d.sin_phase", "must be finite");
  }
};

}  // namespace rac
