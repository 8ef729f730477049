"""The comparison with full logs (:func:`compare`) and the noise remedy curve
(:func:`tradeoff_specs`, :func:`noise_tradeoff`)."""

from __future__ import annotations

from typing import Sequence

import numpy as np

from .conditions import Condition
from .laws import LAWS
from .runs import build_scenario, is_task_base, make_specs, run_specs, task_spec
from .._optional import require

def compare(laws: Sequence[str] = LAWS, conditions: Sequence[str | Condition] = ("nominal",), base: str = "tuned",
            duration: float | None = None, threads: int = 2, progress: bool = True, seed: int = 0,
            threshold_mm: float = 1.0, after_s: float = 1.0):
    """Run every law under every condition once with full logs.

    Returns ``(table, results)``: a DataFrame with one row per (condition, law) (the
    :class:`rac.Summary` figures) and ``{(condition, law): SimulationResult}``.

    On a task scenario (``base`` = ``panda_payload`` or ``ur5_pose``) the runs are
    ``rac.task_scenarios.TaskResult`` and the table has the columns of
    :func:`run_specs` for task scenarios (the claim's figures); ``threshold_mm`` and
    ``after_s`` are the bound on |e_p| and the time errors count from.
    """
    pd = require("pandas", "study", "rac.study.compare()")
    from ..run import simulate_many

    specs = make_specs(laws, conditions, runs=1, seed=seed, base=base, duration=duration)
    if is_task_base(base):
        return _compare_task(pd, specs, threads, progress, threshold_mm, after_s)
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


def _compare_task(pd, specs, threads, progress, threshold_mm, after_s):
    from .. import _core
    from ..task_scenarios import TaskResult
    from .runs import TASK_COLUMNS

    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(specs), desc="runs", unit="run")
    try:
        logs = _core.study_task_simulate([task_spec(sp) for sp in specs], int(threads), t_from_s=after_s,
                                         bound_mm=threshold_mm, progress=bar.update if bar is not None else None)
    finally:
        if bar is not None:
            bar.close()
    rows, results = [], {}
    for sp, d in zip(specs, logs):
        r = TaskResult.from_core(d, name=f"{sp['base']} {sp['condition']}/{sp['law']}")
        results[(sp["condition"], sp["law"])] = r
        m = d["study_metrics"]
        row = {"condition": sp["condition"], "law": sp["law"]}
        row.update({TASK_COLUMNS[k]: v for k, v in m.items() if k in TASK_COLUMNS})
        rows.append(row)
    return pd.DataFrame(rows), results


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
    from ..scenarios import scenario as by_name

    if is_task_base(base):
        raise ValueError(f"the noise trade-off runs on the two-link scenarios only (got base '{base}'): "
                         "its remedies are X filters and gains of the two-link camera loop")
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
