// rac/law.hpp: the names of the choices the controller of eq. (38) offers (which law,
// which regressor form, how rho and the robust term are formed, which adaptive law).
// Shared by the generic controller (rac/task/controller.hpp) and the paper's two-link
// interface (rac/controller.hpp).
#pragma once

namespace rac {

/// Which control law step() runs.
enum class Law : int {
  proposed = 0,         ///< eq. (38): nominal model + K Z_q + J^T e + adaptive u_a + robust u_r
  computed_torque = 1,  ///< nominal model + K Z_q + J^T e; no adaptation, no robust term
  adaptive = 2,         ///< Slotine-Li adaptive: eq. (38) without u_r
  robust = 3,           ///< sliding mode: eq. (38) without u_a (no adaptation)
  pd_gravity = 4,       ///< task-space PD: J^T (Kp e + Kd edot) + G_k(q)
};

/// Regressor W used by the adaptive term (eq. 26).
enum class RegressorForm : int {
  slotine_li = 0,    ///< W = Ysl(q, qd, qd_p, qdd_p): the sound form (default, docs/errata.md C2)
  acceleration = 1,  ///< W = Y(q, qd, qdd_hat), printed form; qdd_hat by backward difference. Unstable.
};

enum class RhoMode : int {
  constant = 0,  ///< rho as given (Table 2: 30)
  bound = 1,     ///< eq. (33): rho = xi_f0 + xi_f1 |qd| + xi_t
};

enum class RobustMode : int {
  discontinuous = 0,   ///< eq. (36): rho Z_q / |Z_q|
  boundary_layer = 1,  ///< rho Z_q / max(|Z_q|, boundary_layer)
};

/// Which adaptive law updates P_hat (rac/adaptation/, docs/adaptation.md).
enum class Estimator : int {
  gradient = 0,   ///< P_hat' = Gamma W^T Z_q (eq. 36 with Gamma): the paper's law
  composite = 1,  ///< Slotine-Li 1989: tracking error plus the filtered-torque prediction error
};


}  // namespace rac
