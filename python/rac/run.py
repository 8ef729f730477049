"""Run a scenario: ``rac.simulate`` and ``rac.simulate_many`` for every arm.

A name from :func:`rac.scenario_names` or a ``rac.Scenario``; the paper's two-link
scenarios run ``rac::Simulation`` (cpp/include/rac/simulation.hpp), the scenarios on
N-joint arms ``rac::ChainTaskSimulation`` (cpp/include/rac/task/chain_simulation.hpp),
both in C++ with the GIL released. Both return a :class:`rac.SimulationResult`.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Iterable, Optional, Sequence

from . import _core
from .arm_scenario import ArmScenario
from .results import SimulationResult, _config_of, _P_true, _prepare
from .task_scenarios import TaskResult

__all__ = ["simulate", "simulate_many", "simulate_arm", "report_task_scenarios"]


def simulate_arm(sc: ArmScenario, duration: float | None = None, name: str | None = None) -> TaskResult:
    """Run an :class:`rac.arm_scenario.ArmScenario` on its plant (``sc.plant``: rac's RK4
    plant, or MuJoCo's integration of the same arm) and return its result."""
    if not isinstance(sc, ArmScenario):
        raise TypeError(f"scenario must be a rac.Scenario of an N-joint arm (got {type(sc).__name__})")
    if duration is not None:
        sc = sc.copy()
        sc.duration = duration
    label = name or sc.name
    if sc.plant == "mujoco":
        from .mujoco import simulate_task_mujoco

        r = simulate_task_mujoco(sc)
        if name:
            r.name = name
    else:
        d = _core.simulate_chain(sc.to_spec())
        r = TaskResult.from_core(d, name=label)
    r.meta["scenario"] = recorded = sc.to_dict()
    if "urdf" in recorded["arm"]:  # absolute: a saved result finds its arm from any folder (rac animate --result)
        recorded["arm"]["urdf"] = str(Path(recorded["arm"]["urdf"]).resolve())
    return r


def simulate(scenario="paper", duration: float | None = None, log_every: int | None = None,
             name: str | None = None) -> SimulationResult:
    """Run the closed loop in C++ (the GIL is released) and return its arrays.

    Parameters
    ----------
    scenario : str or Scenario
        A name from `rac.scenario_names` or a `rac.Scenario` (either arm).
    duration : float, optional
        Overrides ``scenario.duration`` [s].
    log_every : int, optional
        Keep every n-th sample (decimation for long runs; two-link scenarios only: a
        ValueError on an N-joint arm, whose log keeps every period).
    name : str, optional
        Label used in summaries and plots.
    """
    if isinstance(scenario, str):
        from .scenarios import is_arm_scenario_name, scenario as by_name

        if is_arm_scenario_name(scenario):
            scenario, name = by_name(scenario), name or scenario
    if isinstance(scenario, ArmScenario):
        if log_every not in (None, 1):
            raise ValueError("log_every: a run on an N-joint arm logs every period (got "
                             f"{log_every!r}); shorten the duration instead")
        return simulate_arm(scenario, duration=duration, name=name)
    sc, label = _prepare(scenario, duration, log_every)
    d = _core.simulate(sc)
    return SimulationResult.from_core(d, name=name or label, P_true=_P_true(sc), config=_config_of(sc, name or label))


def simulate_many(scenarios: Sequence, threads: int = 2, progress: bool = True, names: Iterable[str] | None = None,
                  chunk: int | None = None) -> list[SimulationResult]:
    """Run independent scenarios with a progress bar: the two-link ones on a C++ thread
    pool (GIL released), those on N-joint arms one after the other."""
    scenarios = list(scenarios)
    names = list(names) if names is not None else None
    if names is not None and len(names) != len(scenarios):
        raise ValueError(f"names has {len(names)} entries for {len(scenarios)} scenarios")
    from .scenarios import is_arm_scenario_name, scenario as by_name

    resolved = [by_name(s) if is_arm_scenario_name(s) else s for s in scenarios]
    labels = names or [s if isinstance(s, str) else "" for s in scenarios]
    arm_idx = [i for i, s in enumerate(resolved) if isinstance(s, ArmScenario)]
    if arm_idx:
        out: list = [None] * len(resolved)
        bar = None
        if progress:
            from tqdm.auto import tqdm

            bar = tqdm(total=len(resolved), desc="simulate", unit="run")
        try:
            two = [i for i in range(len(resolved)) if i not in set(arm_idx)]
            if two:
                for i, r in zip(two, simulate_many([resolved[i] for i in two], threads, False,
                                                   [labels[i] for i in two], chunk)):
                    out[i] = r
                if bar is not None:
                    bar.update(len(two))
            for i in arm_idx:
                out[i] = simulate_arm(resolved[i], name=labels[i] or None)
                if bar is not None:
                    bar.update(1)
        finally:
            if bar is not None:
                bar.close()
        return out
    prepared = [_prepare(s, None, None) for s in resolved]
    names = names if names is not None else [p[1] for p in prepared]
    scs = [p[0] for p in prepared]
    chunk = chunk or max(threads * 4, 1)
    results: list[SimulationResult] = []
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(scs), desc="simulate", unit="run")
    try:
        for i in range(0, len(scs), chunk):
            part = scs[i:i + chunk]
            for j, d in enumerate(_core.simulate_batch(part, threads)):
                results.append(SimulationResult.from_core(d, name=names[i + j], P_true=_P_true(part[j]),
                                                          config=_config_of(part[j], names[i + j])))
            if bar is not None:
                bar.update(len(part))
    finally:
        if bar is not None:
            bar.close()
    return results


def report_task_scenarios(names, out, duration: Optional[float] = None, mujoco: bool = False,
                          figures: bool = True) -> dict:
    """Run the task scenarios ``names``; write ``<name>.npz``, ``task_summary.md``/``.json``
    and the figures of :mod:`rac.plots_task` under ``out`` (``rac report --scenarios
    panda_payload,ur5_pose`` calls this). With ``mujoco``, also on MuJoCo's plant."""
    from . import plots_task

    from .results import remove_stale, write_atomic

    out = Path(out)
    (out / "figures" if figures else out).mkdir(parents=True, exist_ok=True)
    # the previous report's summary goes before any new array is written; the new one is
    # written (atomically) only once every run is done
    remove_stale(out / "task_summary.md", out / "task_summary.json")
    rows = {}
    for n in names:
        runs = [simulate(n, duration=duration)]
        if mujoco:
            from .mujoco import simulate_task_mujoco

            runs.append(simulate_task_mujoco(n, duration=duration))
        for r in runs:
            r.save(out / f"{r.name}.npz")
            if figures:
                plots_task.save_task_figures(r, out / "figures")
            rows[r.name] = r.metrics()
    keys = ["max_e_mm", "max_e_deg", "max_e_after_event_mm", "recovery_s", "torque_ratio", "chattering", "rms_e_mm",
            "payload_mass_9s", "payload_mass_true", "payload_com_error_9s_mm", "load_event_s"]
    md = ["# rac report: task-space scenarios on N-joint arms", "",
          "Errors from 1 s to the end, outside the 0.5 s after a payload event; torque ratio = max |tau_i| / URDF "
          "effort limit; chattering = max over joints of mean |dtau| per sample [N m].", "",
          "| run | " + " | ".join(keys) + " |", "|---" * (len(keys) + 1) + "|"]
    for name, m in rows.items():
        md.append(f"| {name} | " + " | ".join(f"{m.get(k, math.nan):.4g}" for k in keys) + " |")
    write_atomic(out / "task_summary.json", json.dumps(rows, indent=2, default=float))
    write_atomic(out / "task_summary.md", "\n".join(md) + "\n")
    print("\n".join(md))
    return rows
