"""The five control laws of the study and their gains (``rac.study.LAWS``).

Two-link scenarios: :func:`law_scenario` (``pd_gravity`` gets :func:`pd_gains_matched`).
Task scenarios on chains (``panda_payload``, ``ur5_pose``): the law is a field of the
run's spec and the C++ side (``rac::task_study_scenario``, ``cpp/include/rac/study.hpp``)
keeps every gain of the scenario, set from the nominal model and the stated priors;
``pd_gravity`` gets ``rac::pd_gains_matched``, the chain analogue of the function here.
"""

from __future__ import annotations

import numpy as np

from .. import _core

#: The five control laws of ``ControllerConfig.law``, in table order.
LAWS: tuple[str, ...] = ("proposed", "computed_torque", "adaptive", "robust", "pd_gravity")

#: Metric columns returned by the C++ batch (per axis / per joint).
METRIC_COLUMNS: tuple[str, ...] = (
    "success", "settle_time_s", "max_error_x_mm", "max_error_y_mm", "rms_error_x_mm", "rms_error_y_mm",
    "peak_tau_1_Nm", "peak_tau_2_Nm", "chattering_1_Nm", "chattering_2_Nm", "diverged", "divergence_time_s",
    "fault_samples", "status_union", "duration_s",
)


def pd_gains_matched(sc: _core.Scenario) -> tuple[np.ndarray, np.ndarray]:
    """Task-space Kp [N/m], Kd [N s/m] matching the proposed law's linearised impedance.

    Inside the boundary layer the robust term is a gain rho/eps on Z_q, so the
    proposed law acts like tau ~ K_eff Z_q with K_eff = K + rho/eps and
    Z_q = J^-1 (alpha e + e_dot). In task space this is a damping
    D = J^-T K_eff J^-1 and a stiffness alpha D. We take the diagonal of D at q(0):
    Kd = diag(D), Kp = alpha Kd (same corner frequency alpha, same damping level).
    """
    c = sc.controller
    K_eff = np.asarray(c.K, dtype=float).copy()
    if c.robust_mode == _core.RobustMode.boundary_layer:
        K_eff += c.rho / c.boundary_layer
    l1, l2 = np.asarray(c.jacobian_lengths)
    Jinv = np.linalg.inv(_core.jacobian(l1, l2, np.asarray(sc.q0)))
    D = Jinv.T @ np.diag(K_eff) @ Jinv
    Kd = np.diag(D).copy()
    return c.alpha * Kd, Kd


def law_scenario(law: str, base: str | _core.Scenario = "tuned") -> _core.Scenario:
    """Copy of ``base`` running control law ``law`` (one of :data:`LAWS`).

    ``proposed``, ``computed_torque``, ``adaptive`` and ``robust`` keep every gain of
    the base (alpha, K, rho, boundary layer, Gamma, projection, torque limit): the
    law only switches the adaptive and robust parts off. ``pd_gravity`` gets
    :func:`pd_gains_matched` and the same torque limit.
    """
    from ..scenarios import scenario as by_name

    if law not in LAWS:
        raise ValueError(f"unknown law '{law}'; choose one of {', '.join(LAWS)}")
    sc = by_name(base) if isinstance(base, str) else base.copy()
    sc.controller.law = law
    if law == "pd_gravity":
        Kp, Kd = pd_gains_matched(sc)
        sc.controller.Kp = Kp
        sc.controller.Kd = Kd
    return sc


#: Readable names of the laws (figures, tables).
LAW_LABELS: dict[str, str] = {
    "proposed": "proposed (eq. 38)",
    "computed_torque": "computed torque",
    "adaptive": "adaptive (Slotine-Li)",
    "robust": "robust (sliding mode)",
    "pd_gravity": "PD + gravity",
}


def law_label(law: str) -> str:
    """The readable name of a law (the identifier itself when unknown)."""
    return LAW_LABELS.get(law, law)
