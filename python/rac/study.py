"""The comparison and robustness study (issue 5, ``docs/study.md``).

Same plant, same path, same disturbances, five controllers (:data:`LAWS`), many runs.

Pieces
------
:func:`law_scenario`
    The base scenario (``tuned`` by default) configured for one control law, fairly:
    the ablations keep the tuned gains; ``pd_gravity`` gets task-space Kp, Kd matched
    to the proposed law's linearised impedance at q(0).
:class:`Condition`, :data:`CONDITIONS`
    Plant and sensor conditions as plain, picklable parameter dicts, composed with
    ``+`` (``CONDITIONS["payload"] + CONDITIONS["noise_0.1mm"]``) and applied to a copy
    of a Scenario by :meth:`Condition.apply`.
:func:`make_specs`, :func:`build_scenario`
    A run is a plain dict (law, condition parameters, seed, draw spread): cheap to
    ship to any worker (a Dask cluster included), where the Scenario is built.
:func:`run_specs`
    Runs specs and returns one pandas DataFrame of metrics per run. Default executor:
    the C++ std::thread pool of ``rac._core.study_run_metrics`` (GIL released, only
    metrics kept); any ``concurrent.futures.Executor`` or a ``dask.distributed.Client``
    can be passed instead.
:func:`summarize`, :func:`compare`, :func:`noise_tradeoff`
    Tables per (condition, law), the full-log comparison, the noise remedy curve.
:func:`cli_compare`, :func:`cli_sweep`
    ``rac compare`` and ``rac sweep``.
:data:`ESTIMATORS`, :func:`estimator_scenario`, :func:`compare_estimators`
    The adaptive laws of issue 11 (``docs/adaptation.md``) compared on tracking,
    torque, projection and parameter error.
:func:`excitation`, :func:`filtered_regressor`, :func:`parameter_errors`
    The excitation metric (Gram matrix of the filtered regressor, its condition
    number and identifiable combinations) and the estimate's error.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from ._cli_args import positive_float, positive_int

from . import _core

#: The five control laws of ``ControllerConfig.law``, in table order.
LAWS: tuple[str, ...] = ("proposed", "computed_torque", "adaptive", "robust", "pd_gravity")

#: Metric columns returned by the C++ batch (per axis / per joint).
METRIC_COLUMNS: tuple[str, ...] = (
    "success", "settle_time_s", "max_error_x_mm", "max_error_y_mm", "rms_error_x_mm", "rms_error_y_mm",
    "peak_tau_1_Nm", "peak_tau_2_Nm", "chattering_1_Nm", "chattering_2_Nm", "diverged", "divergence_time_s",
    "fault_samples", "status_union", "duration_s",
)


# ---------------------------------------------------------------------------------------
# Controllers
# ---------------------------------------------------------------------------------------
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
    from .scenarios import scenario as by_name

    if law not in LAWS:
        raise ValueError(f"unknown law '{law}'; choose one of {', '.join(LAWS)}")
    sc = by_name(base) if isinstance(base, str) else base.copy()
    sc.controller.law = law
    if law == "pd_gravity":
        Kp, Kd = pd_gains_matched(sc)
        sc.controller.Kp = Kp
        sc.controller.Kd = Kd
    return sc


# ---------------------------------------------------------------------------------------
# Conditions
# ---------------------------------------------------------------------------------------
def _t_model_scale(sc, v):
    k = sc.controller.known
    k.m1, k.m2 = k.m1 * float(v), k.m2 * float(v)
    sc.controller.known = k


def _t_payload(sc, v):
    v = dict(v)
    sc.payload = _core.PayloadEvent(enabled=True, time=float(v.get("time", 5.0)),
                                    m1_scale=float(v.get("m1_scale", 1.0)), m2_scale=float(v.get("m2_scale", 2.0)))


def _t_friction_scale(sc, v):
    t = sc.terms
    t.F_d = np.asarray(t.F_d) * float(v)
    t.F_s = np.asarray(t.F_s) * float(v)
    sc.terms = t


def _t_disturbance(sc, v):
    v = dict(v)
    shape = v.get("shape", "constant")
    amp = np.broadcast_to(np.asarray(v.get("amplitude", 5.0), dtype=float), (2,)).copy()
    t = sc.terms
    d = t.T_d
    if shape == "constant":
        d.constant = amp
    elif shape == "step":
        d.step_amplitude = amp
        d.step_time = float(v.get("time", 5.0))
    elif shape == "sinusoid":
        d.sin_amplitude = amp
        d.sin_omega = float(v.get("omega", 2 * math.pi))
        d.sin_phase = float(v.get("phase", 0.0))
    else:
        raise ValueError(f"disturbance shape must be constant, step or sinusoid (got '{shape}')")
    t.T_d = d
    sc.terms = t


def _t_encoder_resolution(sc, v):
    sc.sensor.encoder_resolution = float(v)


def _t_x_noise_std(sc, v):
    sc.sensor.x_noise_std = float(v)


def _t_delay_samples(sc, v):
    sc.sensor.delay_samples = int(v)


def _t_torque_limit(sc, v):
    sc.controller.torque_limit = True
    sc.controller.tau_max = np.full(2, float(v))


def _t_rate_hz(sc, v):
    sc.controller.dt = 1.0 / float(v)


def _t_x_filter(sc, v):
    v = dict(v)
    f = _core.XFilterConfig()
    for key, val in v.items():
        setattr(f, key, val)
    sc.sensor.x_filter = f


def _t_boundary_layer(sc, v):
    sc.controller.boundary_layer = float(v)


def _t_alpha(sc, v):
    sc.controller.alpha = float(v)


#: Condition parameter -> transform(scenario, value) editing the scenario in place.
TRANSFORMS = {
    "model_scale": _t_model_scale,            # known (nominal) masses m_k1, m_k2 scaled by a factor
    "payload": _t_payload,                    # {"time", "m2_scale", "m1_scale"}: plant masses change at time
    "friction_scale": _t_friction_scale,      # F_d and F_s scaled
    "disturbance": _t_disturbance,            # {"shape": constant|step|sinusoid, "amplitude", "time", "omega"}
    "encoder_resolution": _t_encoder_resolution,  # joint-angle quantisation step [rad]
    "x_noise_std": _t_x_noise_std,            # Gaussian noise on measured X [m] (seeded by the run)
    "delay_samples": _t_delay_samples,        # measurement delay [controller periods]
    "torque_limit": _t_torque_limit,          # |tau_i| <= value [N m]
    "rate_hz": _t_rate_hz,                    # controller rate [Hz] (controller.dt = 1 / rate)
    "x_filter": _t_x_filter,                  # XFilterConfig fields (the noise remedy)
    "boundary_layer": _t_boundary_layer,      # eps of the robust boundary layer [rad/s]
    "alpha": _t_alpha,                        # eq. (11) [1/s]
}


@dataclass(frozen=True)
class Condition:
    """A named set of plant/sensor changes; plain data, picklable, composable with ``+``.

    ``params`` maps keys of :data:`TRANSFORMS` to values. ``a + b`` applies both, ``b``
    winning on a shared key; its name is ``"a+b"``.
    """

    name: str = "nominal"
    params: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        bad = [k for k in self.params if k not in TRANSFORMS]
        if bad:
            raise ValueError(f"unknown condition parameter(s) {', '.join(bad)}; known: {', '.join(TRANSFORMS)}")

    def __add__(self, other: "Condition") -> "Condition":
        if self.name == "nominal":
            return other
        if other.name == "nominal":
            return self
        return Condition(f"{self.name}+{other.name}", {**self.params, **other.params})

    def apply(self, sc: _core.Scenario) -> _core.Scenario:
        """A copy of ``sc`` with every change applied (``sc`` is untouched)."""
        sc = sc.copy()
        for key, value in self.params.items():
            TRANSFORMS[key](sc, value)
        return sc


#: The noise remedy (docs/study.md): complementary filter, encoders through FK with the
#: nominal lengths l_k = 0.9 m plus an alpha-beta track (a = 0.05) of the camera residual.
REMEDY = {"kind": "complementary_ab", "alpha": 0.05, "beta": 0.05 ** 2 / 1.95, "lengths": [0.9, 0.9]}


def _preset(name: str, **params) -> Condition:
    return Condition(name, params)


#: The conditions of the study (docs/study.md explains each).
CONDITIONS: dict[str, Condition] = {c.name: c for c in (
    _preset("nominal"),
    _preset("model_x0.5", model_scale=0.5),
    _preset("model_x2", model_scale=2.0),
    _preset("payload_x1.5", payload={"time": 5.0, "m2_scale": 1.5}),
    _preset("payload_x2", payload={"time": 5.0, "m2_scale": 2.0}),
    _preset("friction_x3", friction_scale=3.0),
    _preset("step_5Nm", disturbance={"shape": "step", "amplitude": 5.0, "time": 5.0}),
    _preset("sin_5Nm_1Hz", disturbance={"shape": "sinusoid", "amplitude": 5.0, "omega": 2 * math.pi}),
    _preset("encoder_12bit", encoder_resolution=2 * math.pi / 4096),
    _preset("noise_0.1mm", x_noise_std=1e-4),
    _preset("noise_0.1mm_filtered", x_noise_std=1e-4, x_filter=REMEDY),
    _preset("delay_1", delay_samples=1),
    _preset("delay_2", delay_samples=2),
    _preset("delay_5", delay_samples=5),
    _preset("torque_30Nm", torque_limit=30.0),
    _preset("torque_28Nm", torque_limit=28.0),
    _preset("rate_500Hz", rate_hz=500.0),
    _preset("rate_2kHz", rate_hz=2000.0),
    _preset("rate_5kHz", rate_hz=5000.0),
)}


def condition(spec: str | Condition) -> Condition:
    """A :class:`Condition` from a preset name, or names joined by ``+``."""
    if isinstance(spec, Condition):
        return spec
    out = CONDITIONS["nominal"]
    for part in str(spec).split("+"):
        part = part.strip()
        if part not in CONDITIONS:
            raise ValueError(f"unknown condition '{part}'; choose from {', '.join(CONDITIONS)} (join with +)")
        out = out + CONDITIONS[part]
    return out


# ---------------------------------------------------------------------------------------
# Run specifications (plain dicts) and their scenarios
# ---------------------------------------------------------------------------------------
def draw_parameters(seed: int, spread: float) -> dict:
    """Random plant draw for one Monte Carlo run (reproducible from ``seed``).

    True masses m1, m2 scaled by U[1 - spread, 1 + spread]; friction (F_d, F_s) scaled
    by U[1 - spread, 1 + spread]; constant disturbance T_d per joint U[0, 10] N m
    (Table 1: 5). ``spread = 0`` returns the nominal plant.
    """
    if spread <= 0:
        return {"m1_scale": 1.0, "m2_scale": 1.0, "friction_draw": 1.0, "T_d1": 5.0, "T_d2": 5.0}
    rng = np.random.default_rng(int(seed))
    u = rng.uniform(1 - spread, 1 + spread, size=3)
    td = rng.uniform(0.0, 10.0, size=2)
    return {"m1_scale": float(u[0]), "m2_scale": float(u[1]), "friction_draw": float(u[2]),
            "T_d1": float(td[0]), "T_d2": float(td[1])}


def make_specs(laws: Sequence[str] = LAWS, conditions: Sequence[str | Condition] = ("nominal",),
               runs: int = 1, seed: int = 0, spread: float = 0.0, base: str = "tuned",
               duration: float | None = None) -> list[dict]:
    """One plain-dict spec per (condition, draw, law). The same draw (seed) is used for
    every law, so the laws meet identical plants, disturbances and noise."""
    specs = []
    for cond in conditions:
        c = condition(cond)
        for r in range(runs):
            s = int(seed) + r
            for law in laws:
                if law not in LAWS:
                    raise ValueError(f"unknown law '{law}'; choose one of {', '.join(LAWS)}")
                specs.append({"law": law, "condition": c.name, "params": dict(c.params), "seed": s,
                              "spread": float(spread), "base": base, "duration": duration})
    for i, sp in enumerate(specs):
        sp["run"] = i
    return specs


def build_scenario(spec: Mapping) -> _core.Scenario:
    """The Scenario of a spec (see :func:`make_specs`): base -> law -> draw -> condition."""
    sc = law_scenario(spec["law"], spec.get("base", "tuned"))
    d = draw_parameters(spec.get("seed", 0), spec.get("spread", 0.0))
    if spec.get("spread", 0.0) > 0:
        arm = sc.arm
        arm.m1, arm.m2 = arm.m1 * d["m1_scale"], arm.m2 * d["m2_scale"]
        sc.arm = arm
        sc.controller.theta_true = _core.theta(arm)
        t = sc.terms
        t.F_d = np.asarray(t.F_d) * d["friction_draw"]
        t.F_s = np.asarray(t.F_s) * d["friction_draw"]
        dist = t.T_d
        dist.constant = np.array([d["T_d1"], d["T_d2"]])
        t.T_d = dist
        sc.terms = t
    sc.sensor.seed = int(spec.get("seed", 0)) + 1
    sc = Condition(spec.get("condition", "custom"), spec.get("params", {})).apply(sc)
    if spec.get("duration") is not None:
        sc.duration = float(spec["duration"])
    return sc


def _spec_columns(specs: Sequence[Mapping]) -> dict:
    cols: dict[str, list] = {"run": [], "law": [], "condition": [], "seed": []}
    draws: dict[str, list] = {}
    for sp in specs:
        cols["run"].append(sp.get("run", 0))
        cols["law"].append(sp["law"])
        cols["condition"].append(sp.get("condition", ""))
        cols["seed"].append(int(sp.get("seed", 0)))
        for k, v in draw_parameters(sp.get("seed", 0), sp.get("spread", 0.0)).items():
            draws.setdefault(k, []).append(v)
    cols.update(draws)
    return cols


def run_chunk(specs: Sequence[Mapping], threshold_mm: float = 1.0, after_s: float = 1.0, threads: int = 1) -> dict:
    """Build and run ``specs`` in this process (C++ pool of ``threads``); returns columns.

    Module-level and taking plain data only, so any executor (a Dask worker
    included) can run it.
    """
    scs = [build_scenario(sp) for sp in specs]
    m = _core.study_run_metrics(scs, threads, threshold_mm, after_s)
    cols = _spec_columns(specs)
    cols.update({k: np.asarray(v).tolist() for k, v in m.items()})
    return cols


def _is_dask_client(ex) -> bool:
    return type(ex).__module__.split(".")[0] == "distributed"


def _frame(cols: dict):
    import pandas as pd

    df = pd.DataFrame(cols)
    df["rms_error_mm"] = np.hypot(df["rms_error_x_mm"], df["rms_error_y_mm"])
    df["max_error_mm"] = np.maximum(df["max_error_x_mm"], df["max_error_y_mm"])
    df["peak_tau_Nm"] = np.maximum(df["peak_tau_1_Nm"], df["peak_tau_2_Nm"])
    df["chattering_Nm"] = 0.5 * (df["chattering_1_Nm"] + df["chattering_2_Nm"])
    return df.sort_values("run").reset_index(drop=True)


def run_specs(specs: Sequence[Mapping], executor=None, threads: int = 2, chunk: int | None = None,
              progress: bool = True, threshold_mm: float = 1.0, after_s: float = 1.0):
    """Run every spec and return one pandas DataFrame row per run (metrics only).

    Parameters
    ----------
    specs : list of dict
        From :func:`make_specs` (or hand-made with the same keys).
    executor : None, concurrent.futures.Executor or dask.distributed.Client
        ``None``: the C++ std::thread pool (``threads`` threads, GIL released). Else
        chunks of specs are submitted to the executor (each chunk runs on one thread
        of the worker); for a Dask client the specs travel as plain dicts and the
        Scenarios are built on the workers.
    chunk : int, optional
        Specs per submitted task (default: about 4 tasks per worker).
    threshold_mm, after_s : float
        Success: both |e| < threshold_mm from after_s on, no divergence, no fault.
    """
    specs = list(specs)
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(specs), desc="runs", unit="run")
    try:
        if executor is None:
            scs = [build_scenario(sp) for sp in specs]
            cb = bar.update if bar is not None else None
            m = _core.study_run_metrics(scs, int(threads), threshold_mm, after_s, progress=cb)
            cols = _spec_columns(specs)
            cols.update({k: np.asarray(v) for k, v in m.items()})
            return _frame(cols)
        n_workers = max(1, int(threads))
        chunk = chunk or max(1, math.ceil(len(specs) / (4 * n_workers)))
        parts = [specs[i:i + chunk] for i in range(0, len(specs), chunk)]
        if _is_dask_client(executor):
            from distributed import as_completed as dask_as_completed

            futs = [executor.submit(run_chunk, p, threshold_mm, after_s, 1, pure=False) for p in parts]
            done_iter = dask_as_completed(futs)
        else:
            from concurrent.futures import as_completed

            futs = [executor.submit(run_chunk, p, threshold_mm, after_s, 1) for p in parts]
            done_iter = as_completed(futs)
        merged: dict[str, list] = {}
        for f in done_iter:
            cols = f.result()
            for k, v in cols.items():
                merged.setdefault(k, []).extend(v)
            if bar is not None:
                bar.update(len(cols["run"]))
        return _frame(merged)
    finally:
        if bar is not None:
            bar.close()


# ---------------------------------------------------------------------------------------
# Tables
# ---------------------------------------------------------------------------------------
def summarize(df):
    """One row per (condition, law): runs, success rate, error, torque, chattering."""
    import pandas as pd

    g = df.groupby(["condition", "law"], sort=False)
    out = pd.DataFrame({
        "runs": g.size(),
        "success_rate": g["success"].mean(),
        "diverged": g["diverged"].sum().astype(int),
        "rms_error_mm_median": g["rms_error_mm"].median(),
        "rms_error_mm_p90": g["rms_error_mm"].quantile(0.9),
        "max_error_mm_max": g["max_error_mm"].max(),
        "peak_tau_Nm_median": g["peak_tau_Nm"].median(),
        "chattering_Nm_median": g["chattering_Nm"].median(),
    }).reset_index()
    order = {law: i for i, law in enumerate(LAWS)}
    conds = list(dict.fromkeys(df["condition"]))
    out["_c"] = out["condition"].map({c: i for i, c in enumerate(conds)})
    out["_l"] = out["law"].map(order)
    return out.sort_values(["_c", "_l"]).drop(columns=["_c", "_l"]).reset_index(drop=True)


def to_markdown(df, floatfmt: str = ".3g") -> str:
    """A pipe table of a DataFrame (no extra dependency)."""
    def cell(v):
        if isinstance(v, (bool, np.bool_)):
            return "yes" if v else "no"
        if isinstance(v, (float, np.floating)):
            return "n/a" if not math.isfinite(v) else format(float(v), floatfmt)
        return str(v)

    cols = list(df.columns)
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for row in df.itertuples(index=False):
        lines.append("| " + " | ".join(cell(v) for v in row) + " |")
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------------------
# The comparison with full logs (overlays)
# ---------------------------------------------------------------------------------------
def compare(laws: Sequence[str] = LAWS, conditions: Sequence[str | Condition] = ("nominal",), base: str = "tuned",
            duration: float | None = None, threads: int = 2, progress: bool = True, seed: int = 0,
            threshold_mm: float = 1.0, after_s: float = 1.0):
    """Run every law under every condition once with full logs.

    Returns ``(table, results)``: a DataFrame with one row per (condition, law) (the
    :class:`rac.Summary` figures) and ``{(condition, law): SimulationResult}``.
    """
    import pandas as pd
    from .results import simulate_many

    specs = make_specs(laws, conditions, runs=1, seed=seed, base=base, duration=duration)
    scs = [build_scenario(sp) for sp in specs]
    names = [f"{sp['condition']}/{sp['law']}" for sp in specs]
    res = simulate_many(scs, threads=threads, progress=progress, names=names)
    rows, results = [], {}
    for sp, r in zip(specs, res):
        s = r.summary(threshold_mm=threshold_mm, after=after_s)
        results[(sp["condition"], sp["law"])] = r
        rows.append({
            "condition": sp["condition"], "law": sp["law"], "success": s.meets_claim,
            "settle_time_s": s.settle_time_s,
            "rms_error_mm": float(np.hypot(*s.rms_error_mm)), "max_error_mm": float(max(s.max_error_mm)),
            "peak_tau_1_Nm": s.peak_tau_Nm[0], "peak_tau_2_Nm": s.peak_tau_Nm[1],
            "chattering_Nm": float(np.mean(s.chattering_Nm)), "diverged": s.diverged,
        })
    return pd.DataFrame(rows), results


# ---------------------------------------------------------------------------------------
# The noise remedy: error against torque smoothness
# ---------------------------------------------------------------------------------------
def tradeoff_specs(noise_std: float = 1e-4, seeds: int = 3, base: str = "tuned", duration: float | None = None,
                   lengths=(0.9, 0.9)) -> list[dict]:
    """Specs of the noise trade-off: the proposed law at ``noise_std`` with

    * no filter, the boundary layer eps widened x1 .. x25 (a different boundary-layer law),
    * no filter, alpha lowered to x1 .. x0.05 of the base (a gain schedule of the outer loop),
    * a low-pass on X, time constant T,
    * an alpha-beta tracker on X, gain a (b = a^2 / (2 - a), critically damped),
    * the complementary filter FK(l_k, q) + low-pass (T) of the residual X - FK(l_k, q),
    * the complementary filter with an alpha-beta track (a) of the residual,

    with l_k = ``lengths`` the nominal link lengths (not the true ones).
    """
    from .scenarios import scenario as by_name

    c0 = by_name(base).controller
    families: list[tuple[str, float, dict]] = []
    for f in (1, 2, 5, 10, 25):
        families.append(("boundary_layer", c0.boundary_layer * f, {"boundary_layer": c0.boundary_layer * f}))
    for f in (1.0, 0.5, 0.2, 0.1, 0.05):
        families.append(("alpha", c0.alpha * f, {"alpha": c0.alpha * f}))
    for T in (0.001, 0.002, 0.005, 0.01, 0.02):
        families.append(("low_pass", T, {"x_filter": {"kind": "low_pass", "time_constant": T}}))
    for a in (0.5, 0.3, 0.15, 0.07):
        families.append(("alpha_beta", a, {"x_filter": {"kind": "alpha_beta", "alpha": a, "beta": a * a / (2 - a)}}))
    for T in (0.005, 0.01, 0.02, 0.05, 0.1):
        families.append(("complementary", T, {"x_filter": {"kind": "complementary", "time_constant": T,
                                                           "lengths": list(lengths)}}))
    for a in (0.2, 0.1, 0.05, 0.02, 0.01):
        families.append(("complementary_ab", a, {"x_filter": {"kind": "complementary_ab", "alpha": a,
                                                              "beta": a * a / (2 - a), "lengths": list(lengths)}}))
    specs = []
    for fam, value, params in families:
        for s in range(seeds):
            specs.append({"law": "proposed", "condition": f"{fam}={value:g}", "params": {"x_noise_std": noise_std, **params},
                          "seed": s, "spread": 0.0, "base": base, "duration": duration, "family": fam, "value": value})
    specs.append({"law": "proposed", "condition": "noise-free", "params": {}, "seed": 0, "spread": 0.0, "base": base,
                  "duration": duration, "family": "noise-free", "value": 0.0})
    for i, sp in enumerate(specs):
        sp["run"] = i
    return specs


def noise_tradeoff(noise_std: float = 1e-4, seeds: int = 3, base: str = "tuned", duration: float | None = None,
                   threads: int = 2, progress: bool = True):
    """Run :func:`tradeoff_specs`; returns (per-run DataFrame, per-setting DataFrame)."""
    specs = tradeoff_specs(noise_std, seeds, base, duration)
    df = run_specs(specs, threads=threads, progress=progress)
    df["family"] = [sp["family"] for sp in specs]
    df["value"] = [sp["value"] for sp in specs]
    agg = (df.groupby(["family", "value"], sort=False)
             .agg(rms_error_mm=("rms_error_mm", "mean"), max_error_mm=("max_error_mm", "max"),
                  chattering_Nm=("chattering_Nm", "mean"), peak_tau_Nm=("peak_tau_Nm", "max"),
                  success_rate=("success", "mean"))
             .reset_index())
    return df, agg


# ---------------------------------------------------------------------------------------
# Figures
# ---------------------------------------------------------------------------------------
def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_error_overlays(results: Mapping, path, conditions: Sequence[str] | None = None) -> Path:
    """|e| [mm] against t, one panel per condition, one line per law (log scale)."""
    plt = _plt()
    conds = list(conditions or dict.fromkeys(c for c, _ in results))
    ncol = min(3, len(conds))
    nrow = math.ceil(len(conds) / ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(5 * ncol, 3.2 * nrow), squeeze=False, sharey=True)
    for ax, cond in zip(axes.flat, conds):
        for law in LAWS:
            r = results.get((cond, law))
            if r is None:
                continue
            ax.semilogy(r.t, np.maximum(np.linalg.norm(r.e_mm, axis=1), 1e-4), lw=0.9, label=law)
        ax.axhline(1.0, color="k", lw=0.6, ls="--")
        ax.set_title(cond, fontsize=9)
        ax.set_xlabel("t [s]")
        ax.grid(True, which="both", alpha=0.3)
    for ax in axes[:, 0]:
        ax.set_ylabel("|e| [mm]")
    for ax in list(axes.flat)[len(conds):]:
        ax.set_visible(False)
    axes.flat[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def plot_box_rms(df, path) -> Path:
    """Box plots of RMS error after settling per law, one group per condition."""
    plt = _plt()
    conds = list(dict.fromkeys(df["condition"]))
    fig, ax = plt.subplots(figsize=(max(8, 1.6 * len(conds)), 4.5))
    width = 0.8 / len(LAWS)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for j, law in enumerate(LAWS):
        data, pos = [], []
        for i, c in enumerate(conds):
            v = df[(df["condition"] == c) & (df["law"] == law)]["rms_error_mm"].to_numpy()
            v = v[np.isfinite(v)]
            if v.size:
                data.append(v)
                pos.append(i + (j - 2) * width)
        if data:
            bp = ax.boxplot(data, positions=pos, widths=width * 0.9, patch_artist=True, showfliers=True,
                            flierprops={"markersize": 2})
            for b in bp["boxes"]:
                b.set_facecolor(colors[j % len(colors)])
            ax.plot([], [], "s", color=colors[j % len(colors)], label=law)
    ax.set_yscale("log")
    ax.axhline(1.0, color="k", lw=0.6, ls="--")
    ax.set_xticks(range(len(conds)))
    ax.set_xticklabels(conds, rotation=20, fontsize=8)
    ax.set_ylabel("RMS |e| after settling [mm]")
    ax.legend(fontsize=8, ncol=5)
    ax.grid(True, axis="y", which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def plot_success(summary_df, path) -> Path:
    """Success rate per law, one group of bars per condition."""
    plt = _plt()
    conds = list(dict.fromkeys(summary_df["condition"]))
    fig, ax = plt.subplots(figsize=(max(8, 1.6 * len(conds)), 4))
    width = 0.8 / len(LAWS)
    for j, law in enumerate(LAWS):
        sub = summary_df[summary_df["law"] == law].set_index("condition")
        vals = [float(sub["success_rate"].get(c, np.nan)) for c in conds]
        ax.bar(np.arange(len(conds)) + (j - 2) * width, vals, width, label=law)
    ax.set_xticks(range(len(conds)))
    ax.set_xticklabels(conds, rotation=20, fontsize=8)
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("success rate (|e| < 1 mm from 1 s)")
    ax.legend(fontsize=8, ncol=5)
    ax.grid(True, axis="y", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def plot_tradeoff(agg, path, noise_std: float = 1e-4) -> Path:
    """RMS error against chattering, one curve per remedy family."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 5))
    for fam, sub in agg.groupby("family", sort=False):
        if fam == "noise-free":
            ax.plot(sub["chattering_Nm"], sub["rms_error_mm"], "k*", ms=12, label="no noise (reference)")
            continue
        ax.plot(sub["chattering_Nm"], sub["rms_error_mm"], "o-", label=fam)
        for _, r in sub.iterrows():
            ax.annotate(f"{r['value']:g}", (r["chattering_Nm"], r["rms_error_mm"]), fontsize=6,
                        xytext=(3, 3), textcoords="offset points")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("chattering: mean |tau[k] - tau[k-1]| [N m per sample]")
    ax.set_ylabel("RMS |e| after settling [mm]")
    ax.set_title(f"proposed law, X noise {noise_std * 1e3:g} mm: error vs torque smoothness", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


# ---------------------------------------------------------------------------------------
# Command lines
# ---------------------------------------------------------------------------------------
from . import _cli_args  # noqa: E402  (argument checks shared by every rac command)


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        sys.stderr.write(f"{self.prog}: error: {message} (see {self.prog} --help)\n")
        sys.exit(2)


def _csv_list(choices: Iterable[str] | None = None, allow_plus: bool = False):
    choices = list(choices) if choices is not None else None

    def parse(text: str) -> list[str]:
        items = [t.strip() for t in text.split(",") if t.strip()]
        if not items:
            raise argparse.ArgumentTypeError("expected a comma-separated list")
        if choices is not None:
            for it in items:
                parts = it.split("+") if allow_plus else [it]
                for p in parts:
                    if p not in choices:
                        raise argparse.ArgumentTypeError(f"unknown '{p}'; choose from {', '.join(choices)}")
        return items

    return parse


def _base_arg(p):
    from .scenarios import scenario_names

    p.add_argument("--base", default="tuned", choices=scenario_names(), metavar="SCENARIO",
                   help="base scenario whose gains every law shares (default tuned)")


DEFAULT_COMPARE_CONDITIONS = ("nominal", "model_x0.5", "model_x2", "payload_x1.5", "payload_x2", "friction_x3",
                              "step_5Nm", "sin_5Nm_1Hz", "encoder_12bit", "noise_0.1mm", "noise_0.1mm_filtered",
                              "delay_1", "delay_2", "delay_5", "torque_30Nm", "torque_28Nm", "rate_500Hz", "rate_2kHz",
                              "rate_5kHz")


def _write_tables(df, out: Path, stem: str) -> list[Path]:
    paths = [out / f"{stem}.csv", out / f"{stem}.md"]
    df.to_csv(paths[0], index=False)
    paths[1].write_text(to_markdown(df))
    return paths


def cli_compare(argv: list[str]) -> int:
    """``rac compare``: every law under every condition once, full logs, tables and figures."""
    p = _Parser(prog="rac compare", description=(
        "Run the five controllers (same plant, path, disturbances) under each condition once; write "
        "compare.md/.csv and figures (error overlays, success bars) into --out."))
    p.add_argument("--laws", type=_csv_list(LAWS), default=list(LAWS), help="comma-separated (default: all five)")
    p.add_argument("--conditions", type=_csv_list(CONDITIONS, allow_plus=True), default=list(DEFAULT_COMPARE_CONDITIONS),
                   help="comma-separated condition names, compose with + (default: %s)" % ",".join(DEFAULT_COMPARE_CONDITIONS))
    _base_arg(p)
    p.add_argument("--duration", type=_cli_args.duration, default=None, help="seconds (default: the base scenario's)")
    p.add_argument("--threads", type=positive_int, default=2, help="C++ threads (default 2)")
    p.add_argument("--seed", type=_cli_args.seed, default=0, help="noise seed (default 0)")
    p.add_argument("--out", type=_cli_args.out_dir, default="results/compare", help="output folder (default results/compare)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    a = p.parse_args(argv)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    table, results = compare(a.laws, a.conditions, a.base, a.duration, a.threads, not a.quiet, a.seed)
    wall = time.perf_counter() - t0
    paths = _write_tables(table, out, "compare")
    conds = list(dict.fromkeys(table["condition"]))
    paths.append(plot_error_overlays(results, out / "study_error_overlays.png", conds))
    tab = table.assign(success_rate=table["success"].astype(float))
    paths.append(plot_success(tab, out / "study_compare_success.png"))
    print(to_markdown(table))
    print(f"{len(table)} runs in {wall:.1f} s; wrote " + ", ".join(str(x) for x in paths))
    return 0


def cli_sweep(argv: list[str]) -> int:
    """``rac sweep``: Monte Carlo over random plants and conditions, metrics only."""
    p = _Parser(prog="rac sweep", description=(
        "Monte Carlo: --runs random plant draws (masses, friction, T_d) per condition, each run for every law; "
        "metrics only (C++ thread pool, or a Dask local cluster). Writes runs.csv (and runs.parquet when pyarrow is installed), summary.md/.csv, "
        "box plots and success bars into --out. --preset noise_tradeoff runs the noise-remedy curve instead."))
    p.add_argument("--preset", choices=("monte_carlo", "noise_tradeoff"), default="monte_carlo",
                   help="what to sweep (default monte_carlo)")
    p.add_argument("--runs", type=positive_int, default=20, help="draws per condition (default 20)")
    p.add_argument("--laws", type=_csv_list(LAWS), default=list(LAWS), help="comma-separated (default: all five)")
    p.add_argument("--conditions", type=_csv_list(CONDITIONS, allow_plus=True), default=["nominal"],
                   help="comma-separated condition names, compose with + (default nominal)")
    p.add_argument("--spread", type=float, default=0.3, help="relative spread of masses and friction (default 0.3)")
    _base_arg(p)
    p.add_argument("--duration", type=_cli_args.duration, default=None, help="seconds (default: the base scenario's)")
    p.add_argument("--seed", type=_cli_args.seed, default=0, help="first seed (default 0)")
    p.add_argument("--executor", choices=("cpp", "threads", "dask"), default="cpp",
                   help="cpp: C++ std::thread pool (default); threads: concurrent.futures.ThreadPoolExecutor; "
                        "dask: dask.distributed LocalCluster (processes)")
    p.add_argument("--workers", type=positive_int, default=2, help="threads or Dask worker processes (default 2)")
    p.add_argument("--noise", type=positive_float, default=1e-4, help="noise_tradeoff: X noise std [m] (default 1e-4)")
    p.add_argument("--seeds", type=positive_int, default=3, help="noise_tradeoff: noise seeds per setting (default 3)")
    p.add_argument("--out", type=_cli_args.out_dir, default="results/sweep", help="output folder (default results/sweep)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    a = p.parse_args(argv)
    if not 0.0 <= a.spread < 1.0:
        p.error(f"argument --spread: must be in [0, 1), got {a.spread}")
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)

    if a.preset == "noise_tradeoff":
        t0 = time.perf_counter()
        df, agg = noise_tradeoff(a.noise, a.seeds, a.base, a.duration, a.workers, not a.quiet)
        wall = time.perf_counter() - t0
        df.to_csv(out / "tradeoff_runs.csv", index=False)
        paths = _write_tables(agg, out, "tradeoff")
        paths.append(plot_tradeoff(agg, out / "study_noise_tradeoff.png", a.noise))
        print(to_markdown(agg))
        print(f"{len(df)} runs in {wall:.1f} s; wrote " + ", ".join(str(x) for x in paths))
        return 0

    specs = make_specs(a.laws, a.conditions, runs=a.runs, seed=a.seed, spread=a.spread, base=a.base,
                       duration=a.duration)
    client = cluster = ex = None
    try:
        if a.executor == "threads":
            from concurrent.futures import ThreadPoolExecutor

            ex = ThreadPoolExecutor(a.workers)
        elif a.executor == "dask":
            try:
                from distributed import Client, LocalCluster
            except ImportError:
                sys.stderr.write("rac sweep: error: --executor dask needs dask[distributed] (pip install 'rac-control[study]')\n")
                return 2
            cluster = LocalCluster(n_workers=a.workers, threads_per_worker=1, processes=True,
                                   dashboard_address=None)
            client = ex = Client(cluster)
        t0 = time.perf_counter()
        df = run_specs(specs, executor=ex, threads=a.workers, progress=not a.quiet)
        wall = time.perf_counter() - t0
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
        if a.executor == "threads" and ex is not None:
            ex.shutdown()
    paths = []
    try:
        df.to_parquet(out / "runs.parquet", index=False)
        paths.append(out / "runs.parquet")
    except ImportError:
        pass
    df.to_csv(out / "runs.csv", index=False)
    paths.append(out / "runs.csv")
    summ = summarize(df)
    paths += _write_tables(summ, out, "summary")
    paths.append(plot_box_rms(df, out / "study_box_rms.png"))
    paths.append(plot_success(summ, out / "study_success.png"))
    meta = {"runs": len(df), "wall_time_s": wall, "executor": a.executor, "workers": a.workers,
            "command": "rac sweep " + " ".join(argv)}
    (out / "sweep_meta.json").write_text(json.dumps(meta, indent=2))
    print(to_markdown(summ))
    print(f"{len(df)} runs in {wall:.1f} s ({a.executor}, {a.workers} workers); wrote "
          + ", ".join(str(x) for x in paths))
    return 0


# ---------------------------------------------------------------------------------------
# Estimators (issue 11, docs/adaptation.md)
# ---------------------------------------------------------------------------------------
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
    from .scenarios import scenario as _scenario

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
    from .results import simulate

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
