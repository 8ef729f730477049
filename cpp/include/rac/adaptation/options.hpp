// rac/adaptation/options.hpp: the rules of the adaptive-law options that the two-link
// configuration (rac::ControllerConfig) and the generic one (rac::TaskControllerConfig)
// share field for field: the estimator and the composite law (composite.hpp), its
// robust modifications (modifications.hpp), the joint terms, and that composite
// adaptation and joint terms need the Slotine-Li regressor. Written once; each config's
// validate() calls it with its own `need(ok, field, rule)` (which prefixes its name).
#pragma once

#include <cmath>

#include "rac/adaptation/composite.hpp"
#include "rac/law.hpp"
#include "rac/types.hpp"

namespace rac {
namespace adaptation {

/// Config: estimator, prediction_bandwidth, prediction_gain, prediction_normalisation,
/// gain_update, forgetting, gain_bound, dead_zone, leakage, leakage_gain, Gamma_joint,
/// joint_max, coulomb_velocity, prediction_gate_velocity, regressor, dt and adapts(). Need: callable
/// need(bool ok, field, rule) that throws std::invalid_argument naming the field.
template <class Config, class Need>
void validate_law_options(const Config& c, const Need& need) {
  const int es = static_cast<int>(c.estimator);
  need(es == 0 || es == 1, "estimator", "must be gradient or composite");
  const bool dt_ok = std::isfinite(c.dt) && c.dt > 0.0 && c.dt <= 1.0;  // dt itself is checked (and named) by the caller
  need(std::isfinite(c.prediction_bandwidth) && c.prediction_bandwidth > 0.0 &&
           (!dt_ok || c.prediction_bandwidth * c.dt < 1.0),
       "prediction_bandwidth", "must be finite, > 0 and < 1 / dt");
  need(std::isfinite(c.prediction_gain) && c.prediction_gain >= 0.0, "prediction_gain", "must be finite and >= 0");
  need(std::isfinite(c.prediction_normalisation) && c.prediction_normalisation >= 0.0, "prediction_normalisation",
       "must be finite and >= 0");
  const int gu = static_cast<int>(c.gain_update);
  need(gu == 0 || gu == 1, "gain_update", "must be constant or bounded_forgetting");
  need(std::isfinite(c.forgetting) && c.forgetting >= 0.0, "forgetting", "must be finite and >= 0");
  need(std::isfinite(c.gain_bound) && c.gain_bound > 0.0, "gain_bound", "must be finite and > 0");
  need(std::isfinite(c.dead_zone) && c.dead_zone >= 0.0, "dead_zone", "must be finite and >= 0");
  const int lk = static_cast<int>(c.leakage);
  need(lk >= 0 && lk <= 2, "leakage", "must be none, sigma or e_modification");
  need(std::isfinite(c.leakage_gain) && c.leakage_gain >= 0.0, "leakage_gain", "must be finite and >= 0");
  need(all_finite(c.Gamma_joint) && (c.Gamma_joint.array() >= 0.0).all(), "Gamma_joint", "must be finite and >= 0");
  need(all_finite(c.joint_max) && (c.joint_max.array() >= 0.0).all(), "joint_max", "must be finite and >= 0");
  need(std::isfinite(c.coulomb_velocity) && c.coulomb_velocity > 0.0, "coulomb_velocity", "must be finite and > 0");
  need(std::isfinite(c.prediction_gate_velocity) && c.prediction_gate_velocity >= 0.0, "prediction_gate_velocity",
       "must be finite and >= 0");
  if (c.adapts() && (c.estimator == Estimator::composite || (c.Gamma_joint.array() != 0.0).any()))
    need(c.regressor == RegressorForm::slotine_li, "estimator",
         "composite adaptation and joint terms need regressor = slotine_li");
}

}  // namespace adaptation
}  // namespace rac
