"""The adaptive laws of issue 11 compared (``docs/adaptation.md``): :data:`ESTIMATORS`,
:func:`estimator_scenario`, :func:`compare_estimators`; the excitation metric
(:func:`excitation`, :func:`filtered_regressor`) and :func:`parameter_errors`."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from .. import _core
from .conditions import condition

def _gradient(c):
    c.estimator = _core.Estimator.gradient
    c.gain_update = _core.GainUpdate.constant
    c.Gamma_joint = np.zeros(6)


def _gradient_joint(c):
    c.estimator = _core.Estimator.gradient
    c.gain_update = _core.GainUpdate.constant


def _composite_constant(c):
    c.gain_update = _core.GainUpdate.constant
    c.prediction_gain = 1.0


def _composite(c):
    pass


def _gradient_sigma(c):
    _gradient(c)
    c.leakage = _core.Leakage.sigma
    c.leakage_gain = 0.05


def _gradient_dead_zone(c):
    _gradient(c)
    c.dead_zone = 0.005


def _old_tuned(c):
    # The pre-issue-11 `tuned` adaptive law (box and Gamma chosen knowing the true P,
    # K_eff = 450): kept only as the reference the issue criticised.
    _gradient(c)
    c.K = np.array([200.0, 100.0])
    c.boundary_layer = 0.04
    c.Gamma = np.array([1.0, 1.0, 1.0, 2e4, 2e4])
    c.P_min = np.zeros(5)
    c.P_max = np.array([2.0, 2.0, 3.0, 20.0, 25.0])
    c.freeze_adaptation_when_saturated = False


#: Adaptive laws of the estimator comparison: name -> (edit of a ``tuned`` ControllerConfig, description).
ESTIMATORS: dict[str, tuple[Any, str]] = {
    "composite": (_composite, "tuned: composite, bounded-gain forgetting, joint bias and Coulomb terms"),
    "composite_constant": (_composite_constant, "composite with a constant gain (kappa = 1)"),
    "gradient_joint": (_gradient_joint, "the paper's gradient law with the joint terms"),
    "gradient": (_gradient, "the paper's gradient law, Gamma and box from priors"),
    "gradient_sigma": (_gradient_sigma, "gradient with sigma-modification (0.05 1/s)"),
    "gradient_dead_zone": (_gradient_dead_zone, "gradient with a dead zone |Z_q| <= 5 mrad/s"),
    "old_tuned": (_old_tuned, "the pre-issue-11 tuned law (bounds and Gamma from the true P)"),
}


def estimator_scenario(name: str, base: str | _core.Scenario = "tuned") -> _core.Scenario:
    """Copy of ``base`` whose adaptive law is estimator ``name`` (one of :data:`ESTIMATORS`)."""
    from ..scenarios import scenario as _scenario

    if name not in ESTIMATORS:
        raise ValueError(f"unknown estimator '{name}'; choose one of {', '.join(ESTIMATORS)}")
    sc = _scenario(base) if isinstance(base, str) else base.copy()
    ESTIMATORS[name][0](sc.controller)
    sc.controller.validate()
    return sc


def filtered_regressor(q: np.ndarray, qd: np.ndarray, dt: float, bandwidth: float = 20.0,
                       joint_terms: bool = False, coulomb_velocity: float = 0.05) -> np.ndarray:
    """W_f of the filtered torque model (rac/adaptation/filtered_regressor.hpp) along a log.

    ``q``, ``qd`` (n, 2); returns (n, 2, 5), or (n, 2, 11) with the joint-term columns
    [b, F_v qd, F_c tanh(qd / v_c)]. The same recursion as the C++ filter:
    W_f = lambda (Y_M - h*Y_M) + h*Y_2, trapezoid, z_M started at Y_M[0].
    """
    q, qd = np.asarray(q, float), np.asarray(qd, float)
    n = len(q)
    P = 11 if joint_terms else 5
    c2, s2 = np.cos(q[:, 1]), np.sin(q[:, 1])
    c1, c12 = np.cos(q[:, 0]), np.cos(q[:, 0] + q[:, 1])
    YM = np.zeros((n, 2, P))
    Y2 = np.zeros((n, 2, P))
    YM[:, 0, 0] = YM[:, 1, 0] = qd[:, 0] + qd[:, 1]
    YM[:, 0, 1] = c2 * (2 * qd[:, 0] + qd[:, 1])
    YM[:, 1, 1] = c2 * qd[:, 0]
    YM[:, 0, 2] = qd[:, 0]
    Y2[:, 0, 3] = Y2[:, 1, 3] = c12
    Y2[:, 0, 4] = c1
    Y2[:, 1, 1] = s2 * qd[:, 0] * (qd[:, 0] + qd[:, 1])
    if joint_terms:
        Y2[:, 0, 5] = Y2[:, 1, 6] = 1.0
        Y2[:, 0, 7], Y2[:, 1, 8] = qd[:, 0], qd[:, 1]
        Y2[:, 0, 9], Y2[:, 1, 10] = np.tanh(qd[:, 0] / coulomb_velocity), np.tanh(qd[:, 1] / coulomb_velocity)
    a = math.exp(-bandwidth * dt)
    b = 0.5 * (1.0 - a)
    zM, z2 = YM[0].copy(), np.zeros((2, P))
    W = np.empty_like(YM)
    W[0] = bandwidth * (YM[0] - zM)
    for k in range(1, n):
        zM = a * zM + b * (YM[k] + YM[k - 1])
        z2 = a * z2 + b * (Y2[k] + Y2[k - 1])
        W[k] = bandwidth * (YM[k] - zM) + z2
    return W


@dataclass
class Excitation:
    """How well a run excites the parameters (rac/adaptation/excitation.hpp).

    gram
        integral of W_f^T W_f dt over the run, in units normalised by ``scale``
        (W_f scaled column-wise: each parameter measured in its prior range).
    condition
        lambda_max / lambda_min of ``gram`` (inf if singular).
    eigenvalues, directions
        ascending eigenvalues and unit eigenvectors (columns) of ``gram``: the
        combinations of the normalised parameters, best excited last.
    identifiable
        directions with eigenvalue >= lambda_max / ``threshold``.
    combination_error
        |v_i^T D^-1 (P_hat(end) - P)| per direction (D = diag(scale)): the estimate's
        error along each combination, in units of the prior range (needs P_true).
    """

    gram: np.ndarray
    condition: float
    eigenvalues: np.ndarray
    directions: np.ndarray
    identifiable: np.ndarray
    combination_error: np.ndarray | None
    scale: np.ndarray


def excitation(result, bandwidth: float = 20.0, scale: np.ndarray | None = None, threshold: float = 1e4,
               t_end: float | None = None) -> Excitation:
    """The excitation metric of a :class:`rac.SimulationResult` (its logged q, qd).

    ``scale`` defaults to the prior ranges of ``tuned`` (P_max - P_min); ``t_end``
    limits the integral to t <= t_end.
    """
    t = np.asarray(result.t)
    keep = slice(None) if t_end is None else t <= t_end
    q, qd = np.asarray(result.q)[keep], np.asarray(result.qd)[keep]
    dt = float(result.dt) * (float(t[1] - t[0]) / float(result.dt) if len(t) > 1 else 1.0)
    if scale is None:
        c = _core.tuned_scenario().controller
        scale = np.asarray(c.P_max) - np.asarray(c.P_min)
    scale = np.asarray(scale, float)
    W = filtered_regressor(q, qd, dt, bandwidth) * scale[None, None, :]
    G = np.einsum("kij,kil->jl", W, W) * dt
    ev, vec = np.linalg.eigh(G)
    cond = float(ev[-1] / ev[0]) if ev[0] > 0 else float("inf")
    ident = ev >= ev[-1] / threshold
    comb = None
    if getattr(result, "P_true", None) is not None:
        err = (np.asarray(result.P_hat)[keep][-1] - np.asarray(result.P_true)) / scale
        comb = np.abs(vec.T @ err)
    return Excitation(G, cond, ev, vec, ident, comb, scale)


def parameter_errors(result, t: float | None = None) -> np.ndarray:
    """|P_hat - P| / |P| per parameter at time ``t`` (default: the end of the run)."""
    k = -1 if t is None else int(np.searchsorted(result.t, t))
    return np.abs(np.asarray(result.P_hat)[k] - result.P_true) / np.abs(result.P_true)


def compare_estimators(estimators: Sequence[str] = tuple(ESTIMATORS), conditions: Sequence[str] = ("nominal",),
                       base: str = "tuned", duration: float | None = None):
    """One row per (condition, estimator): tracking, torque, projection and parameter error.

    Columns: max_error_mm (after 1 s, both axes), peak_tau_Nm, chattering_Nm (mean of
    the joints), projected_after_1s (fraction of samples), param_error_max (max over P
    of |P_hat - P| / |P| at the end), gram_condition (excitation metric, P block).
    Returns a pandas DataFrame (or a list of dicts without pandas).
    """
    from ..run import simulate

    rows = []
    for cname in conditions:
        cond = condition(cname)
        for est in estimators:
            sc = cond.apply(estimator_scenario(est, base))
            r = simulate(sc, duration=duration, name=f"{est} ({cname})")
            s = r.summary()
            late = r.t >= 1.0
            proj = float(np.mean((r.status[late] & _core.status.PROJECTED) != 0)) if late.any() else float("nan")
            rows.append({
                "condition": cname, "estimator": est, "meets_claim": s.meets_claim,
                "max_error_mm": max(s.max_error_mm), "peak_tau_Nm": max(s.peak_tau_Nm),
                "chattering_Nm": float(np.mean(s.chattering_Nm)), "projected_after_1s": proj,
                "param_error_max": float(parameter_errors(r).max()) if not r.diverged else float("nan"),
                "gram_condition": excitation(r).condition if not r.diverged else float("nan"),
            })
    try:
        import pandas as pd

        return pd.DataFrame(rows)
    except ImportError:  # pragma: no cover
        return rows
