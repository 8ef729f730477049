"""Run specifications (plain dicts), their scenarios, and the batch runs of the study.

A spec is a plain dict (law, condition name and parameters, seed, draw spread, base
scenario, duration): cheap to ship to any worker (a Dask cluster included).

* Two-link bases (``tuned``, ``paper``, ...): :func:`build_scenario` makes the
  ``rac.Scenario``, ``rac._core.study_run_metrics`` runs it.
* Task bases (``panda_payload``, ``ur5_pose``): :func:`task_spec` makes the dict of
  ``rac::TaskStudySpec`` fields, ``rac._core.study_task_run_metrics`` runs it (C++
  std::thread pool, GIL released, only the claim's metrics kept).
"""

from __future__ import annotations

import math
import threading
from typing import Mapping, Sequence

import numpy as np

from .. import _core
from ..task_scenarios import TASK_SCENARIOS
from .conditions import Condition, condition
from .laws import LAWS, law_scenario
from .._optional import require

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



def is_task_base(base) -> bool:
    """True when ``base`` names a task scenario on a chain (``panda_payload``, ``ur5_pose``)."""
    return isinstance(base, str) and base in TASK_SCENARIOS


def draw_task_parameters(seed: int, spread: float) -> dict:
    """Random plant draw of a task scenario (reproducible from ``seed``).

    True link masses and inertias scaled by U[1 - spread, 1 + spread] (the nominal
    model stays the stated one, URDF x 0.8), the payload's mass and inertia likewise,
    the true joint friction likewise. ``spread = 0`` returns the scenario's plant.
    """
    if spread <= 0:
        return {"link_mass_scale": 1.0, "payload_scale": 1.0, "friction_draw": 1.0}
    rng = np.random.default_rng(int(seed))
    u = rng.uniform(1 - spread, 1 + spread, size=3)
    return {"link_mass_scale": float(u[0]), "payload_scale": float(u[1]), "friction_draw": float(u[2])}


def _draws(spec: Mapping) -> dict:
    f = draw_task_parameters if is_task_base(spec.get("base", "tuned")) else draw_parameters
    return f(spec.get("seed", 0), spec.get("spread", 0.0))


#: Most runs one study may ask for (draws x laws x conditions): its table holds one row per
#: run and its specs one dict each (10^6 runs of 10 s are days of CPU).
MAX_RUNS = 1_000_000


class StudySizeError(ValueError):
    """A study that asks for more than it may: ``field`` is "runs" (more than
    :data:`MAX_RUNS`) or "duration" (a run's log above the budget of every scenario)."""

    def __init__(self, field: str, message: str):
        super().__init__(message)
        self.field = field


def check_study_size(laws: Sequence[str], conditions: Sequence, runs: int, base: str = "tuned",
                     duration: float | None = None) -> None:
    """StudySizeError when the study asks for more than :data:`MAX_RUNS` runs, or (task
    scenarios) when one of its runs asks for a log above the scenario's ``max_log_bytes``
    (4 GiB, the rule of every scenario; the rate of a condition counts), before any spec
    is built or any run allocated. Two-link runs are checked by their ``Scenario.validate``."""
    if isinstance(runs, bool) or not isinstance(runs, (int, np.integer)) or runs < 0:
        raise TypeError(f"runs must be a non-negative integer (got {runs!r})")
    total = int(runs) * len(laws) * len(conditions)
    if total > MAX_RUNS:
        raise StudySizeError("runs", f"{runs} draws x {len(laws)} laws x {len(conditions)} conditions = {total} runs, "
                                     f"above the {MAX_RUNS} one study may take")
    if not is_task_base(base):
        return
    from ..scenarios import scenario

    sc = scenario(base)
    sc.identify = False  # as task_study_scenario: the study's runs do not log the identifier
    if duration is not None:
        sc.duration = duration
    for cond in conditions:
        c = condition(cond)
        rate = c.task_fields(base).get("rate_hz")
        run = sc.copy()
        if rate is not None:
            run.dt = 1.0 / float(rate)
        try:
            run.check_log_budget(hint="shorten --duration")
        except ValueError as exc:
            raise StudySizeError("duration", f"condition '{c.name}': {exc}") from None


def make_specs(laws: Sequence[str] = LAWS, conditions: Sequence[str | Condition] = ("nominal",),
               runs: int = 1, seed: int = 0, spread: float = 0.0, base: str = "tuned",
               duration: float | None = None) -> list[dict]:
    """One plain-dict spec per (condition, draw, law). The same draw (seed) is used for
    every law, so the laws meet identical plants, disturbances and noise.

    ``base`` a two-link scenario name (``tuned`` ...) or a task scenario
    (``panda_payload``, ``ur5_pose``); on a task scenario a condition parameter that
    does not apply raises ValueError naming it (:data:`~rac.study.NOT_ON_TASK`). A study
    above :data:`MAX_RUNS` runs, or a task-scenario run above the log budget, raises
    :class:`StudySizeError` (:func:`check_study_size`).
    """
    for cond in conditions:  # a condition that does not apply is named before the sizes are counted
        c = condition(cond)
        if is_task_base(base):
            c.task_fields(base)
    check_study_size(laws, conditions, runs, base, duration)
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
    if is_task_base(base):
        for sp in specs[:: max(1, len(laws) * runs)]:  # one per condition: a field that does not apply is named now
            task_spec(sp)
    return specs


def build_scenario(spec: Mapping) -> _core.Scenario:
    """The Scenario of a two-link spec (see :func:`make_specs`): base -> law -> draw -> condition.
    (A task-scenario spec runs in C++ from :func:`task_spec`.)"""
    if is_task_base(spec.get("base", "tuned")):
        raise ValueError(f"build_scenario: base '{spec['base']}' is a task scenario; its runs are "
                         "rac.study.task_spec(spec) dicts for rac._core.study_task_run_metrics")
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



def task_spec(spec: Mapping) -> dict:
    """The ``rac::TaskStudySpec`` fields of a task-scenario spec: base -> law -> draw -> condition.

    The draw multiplies the true link masses, the payload and the friction
    (:func:`draw_task_parameters`); the condition adds its fields
    (:meth:`Condition.task_fields`, ValueError naming a parameter that does not apply).
    The noise seed is the run's seed + 1, as on the two-link scenarios.
    """
    base = spec.get("base", "panda_payload")
    if not is_task_base(base):
        raise ValueError(f"task_spec: base must be one of {', '.join(TASK_SCENARIOS)} (got '{base}')")
    law = spec["law"]
    if law not in LAWS:
        raise ValueError(f"unknown law '{law}'; choose one of {', '.join(LAWS)}")
    d = draw_task_parameters(spec.get("seed", 0), spec.get("spread", 0.0))
    out = {"scenario": base, "law": law, "seed": int(spec.get("seed", 0)) + 1,
           "link_mass_scale": d["link_mass_scale"], "payload_scale": d["payload_scale"]}
    if spec.get("duration") is not None:
        out["duration"] = float(spec["duration"])
    fields = Condition(spec.get("condition", "custom"), spec.get("params", {})).task_fields(base)
    fields["friction_scale"] = fields.get("friction_scale", 1.0) * d["friction_draw"]
    out.update(fields)
    return out


def _spec_columns(specs: Sequence[Mapping]) -> dict:
    cols: dict[str, list] = {"run": [], "law": [], "condition": [], "seed": []}
    task = bool(specs) and is_task_base(specs[0].get("base", "tuned"))
    if task:
        cols = {"run": [], "scenario": [], "law": [], "condition": [], "seed": []}
    draws: dict[str, list] = {}
    for sp in specs:
        cols["run"].append(sp.get("run", 0))
        if task:
            cols["scenario"].append(sp["base"])
        cols["law"].append(sp["law"])
        cols["condition"].append(sp.get("condition", ""))
        cols["seed"].append(int(sp.get("seed", 0)))
        for k, v in _draws(sp).items():
            draws.setdefault(k, []).append(v)
    cols.update(draws)
    return cols


class StudyInterrupted(Exception):
    """Raised in a chunk running on a thread of this process once its study was interrupted
    (:func:`run_specs` on a ThreadPoolExecutor, Ctrl-C); nobody reads it."""


def _stop_when(stop):
    def progress(_n):  # called by the C++ pool's watcher as runs finish; raising stops the pool
        if stop.is_set():
            raise StudyInterrupted("the study was interrupted")
    return progress


def run_chunk(specs: Sequence[Mapping], threshold_mm: float = 1.0, after_s: float = 1.0, threads: int = 1,
              stop=None) -> dict:
    """Build and run ``specs`` in this process (C++ pool of ``threads``); returns columns.

    Module-level and taking plain data only, so any executor (a Dask worker
    included) can run it. ``stop``: a ``threading.Event`` (a chunk on a thread of this
    process); once it is set the chunk ends when its next run finishes, raising
    :class:`StudyInterrupted` (a Ctrl-C reaches only the main thread, whose C++ watcher
    would otherwise let the chunk run to its end).
    """
    m = _run_metrics(specs, threads, threshold_mm, after_s, None if stop is None else _stop_when(stop))
    cols = _spec_columns(specs)
    cols.update({k: np.asarray(v).tolist() for k, v in m.items()})
    return cols


#: C++ column of study_task_run_metrics -> column of the study's table (the two-link names where they mean the same).
TASK_COLUMNS = {
    "success": "success", "tracking_met": "tracking_met", "recovery_met": "recovery_met", "torque_met": "torque_met",
    "chattering_met": "chattering_met", "max_e_mm": "max_error_mm", "rms_e_outside_mm": "rms_error_mm",
    "max_e_deg": "max_error_deg", "max_e_after_event_mm": "max_error_after_event_mm", "recovery_s": "recovery_s",
    "torque_ratio": "torque_ratio", "peak_tau_Nm": "peak_tau_Nm", "chattering_Nm": "chattering_Nm",
    "payload_mass_end_kg": "payload_mass_end_kg", "event": "event", "diverged": "diverged",
    "divergence_time_s": "divergence_time_s", "fault_samples": "fault_samples", "status_union": "status_union",
    "duration_s": "duration_s",
}


def _kind(specs: Sequence[Mapping]) -> str:
    kinds = {is_task_base(sp.get("base", "tuned")) for sp in specs}
    if len(kinds) > 1:
        raise ValueError("run_specs: specs mix two-link and task-scenario bases; run them separately "
                         "(their metric columns differ)")
    return "task" if kinds == {True} else "two_link"


def _run_metrics(specs, threads, threshold_mm, after_s, cb) -> dict:
    """Metric columns of ``specs`` from the right C++ batch."""
    if _kind(specs) == "task":
        m = _core.study_task_run_metrics([task_spec(sp) for sp in specs], int(threads), t_from_s=after_s,
                                         bound_mm=threshold_mm, progress=cb)
        return {TASK_COLUMNS[k]: v for k, v in m.items() if k in TASK_COLUMNS}
    scs = [build_scenario(sp) for sp in specs]
    return _core.study_run_metrics(scs, int(threads), threshold_mm, after_s, progress=cb)


def _is_dask_client(ex) -> bool:
    return type(ex).__module__.split(".")[0] == "distributed"


def _frame(cols: dict):
    pd = require("pandas", "study", "rac.study.run_specs()")

    df = pd.DataFrame(cols)
    if "rms_error_x_mm" not in df:  # a task scenario: the norms come from C++
        return df.sort_values("run").reset_index(drop=True)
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
        Two-link: success = both |e| < threshold_mm from after_s on, no divergence, no
        fault. Task scenarios: the claim's bound on |e_p| and the time errors count
        from (the other bounds: ``rac._core.study_task_run_metrics`` defaults).

    Task-scenario columns (one row per run): ``max_error_mm`` max |e_p| from 1 s
    outside the 0.5 s after the payload event, ``rms_error_mm`` its RMS over the same
    samples, ``max_error_deg`` max |e_o| (pose task; NaN otherwise),
    ``max_error_after_event_mm``, ``recovery_s`` (NaN: never back below the bound),
    ``torque_ratio`` max |tau_i| / URDF effort_i, ``peak_tau_Nm``, ``chattering_Nm``
    (max over joints of mean |tau[k] - tau[k-1]|), ``payload_mass_end_kg`` the
    estimate at the end, the verdicts ``tracking_met``, ``recovery_met``,
    ``torque_met``, ``chattering_met`` and ``success`` (all four, no divergence, no
    fault sample), and the draws.
    """
    specs = list(specs)
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(specs), desc="runs", unit="run")
    try:
        if executor is None:
            cb = bar.update if bar is not None else None
            m = _run_metrics(specs, threads, threshold_mm, after_s, cb)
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
            from concurrent.futures import ThreadPoolExecutor, as_completed

            # threads of this process: a Ctrl-C (main thread only) sets `stop`, which ends the running chunks
            stop = threading.Event() if isinstance(executor, ThreadPoolExecutor) else None
            extra = {} if stop is None else {"stop": stop}
            futs = [executor.submit(run_chunk, p, threshold_mm, after_s, 1, **extra) for p in parts]
            done_iter = as_completed(futs)
        merged: dict[str, list] = {}
        try:
            for f in done_iter:
                cols = f.result()
                for k, v in cols.items():
                    merged.setdefault(k, []).extend(v)
                if bar is not None:
                    bar.update(len(cols["run"]))
        except KeyboardInterrupt:  # the chunks not started are dropped, the running ones stopped
            if not _is_dask_client(executor):
                for f in futs:
                    f.cancel()
                if stop is not None:
                    stop.set()
            raise
        return _frame(merged)
    finally:
        if bar is not None:
            bar.close()
