"""Task-space scenarios on N-joint arms (issue 10): ``panda_payload`` and ``ur5_pose``.

The closed loop runs in C++ (``cpp/include/rac/task/``, the GIL released); this
module wraps its arrays in :class:`TaskResult` (save/load as ``.npz``, metrics of the
claim) and registers the names so that ``rac.simulate("panda_payload")`` and
``rac report --scenarios panda_payload,ur5_pose`` reach it.

Arrays (one row per controller period, SI units): ``t`` [s], ``q`` [rad], ``qd``
[rad/s], ``tau`` [N m], ``p``/``p_d`` tip position and its reference [m], ``e_p`` =
p_d - p [m], ``e_o`` = log(R_d R^T) [rad] (pose task; zeros otherwise), ``P_hat`` the
estimate of the payload's 10 parameters (tip frame: m [kg], m c [kg m], I about the
tip origin [kg m^2]) as the control law adapts it, ``status`` (bits of
:class:`rac.status`), ``effort`` the torque limits [N m], ``payload_true`` the payload
actually attached; with the load identifier (``panda_payload`` by default,
``rac/adaptation/load_identifier.hpp``): ``payload_id`` its payload estimate (10 per row,
same order and frame; zeros before the first load event it detects) and
``load_events`` the times of those events [s].

Why two payload estimates. The control law's ``P_hat`` is whatever torque the unknown
block must supply, the arm's own 20 % error included: from motion data a payload and an
error of the last link are the same thing (docs/task.md, "Weighing a payload"). The
load identifier learns the empty arm first and weighs the change at the load event: its
``payload_id`` is the payload.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Dict, Optional

import numpy as np

from . import _core
from .results import SimulationResult

__all__ = ["TASK_SCENARIOS", "TaskResult", "simulate_task", "is_task_scenario", "task_metrics"]

def _task_scenarios() -> Dict[str, str]:
    from .scenarios import SCENARIOS, TWO_LINK_SCENARIOS

    return {n: doc for n, (_, doc) in SCENARIOS.items() if n not in TWO_LINK_SCENARIOS}


#: Names of the shipped scenarios on N-joint arms and one line on each (from the one
#: registry, rac.scenarios.SCENARIOS).
TASK_SCENARIOS: Dict[str, str] = _task_scenarios()

_ARRAYS = ("t", "q", "qd", "tau", "p", "p_d", "e_p", "e_o", "P_hat", "status", "effort", "payload_true",
           "payload_id", "load_events")
_OPTIONAL = {"payload_id": (0, 10), "load_events": (0,)}  # absent: no load identifier ran


def is_task_scenario(name) -> bool:
    """True when ``name`` is one of :data:`TASK_SCENARIOS`."""
    return isinstance(name, str) and name in TASK_SCENARIOS


def task_metrics(r: "TaskResult", t_from: float = 1.0, recovery_window: float = 0.5,
                 bound_mm: float = 1.0) -> dict:
    """Figures of the claim (the same definitions as ``rac::task_metrics`` in C++).

    ``max_e_mm``: max |e_p| over [t_from, end] outside [t_event, t_event + window];
    ``max_e_deg`` the same for |e_o|; ``recovery_s``: time from the event until |e_p|
    stays below ``bound_mm`` (NaN: never); ``torque_ratio``: max |tau_i| / effort_i;
    ``chattering``: max over joints of mean |tau[k+1] - tau[k]| [N m/sample];
    ``payload_mass_9s`` the estimated payload mass at 9 s [kg] (the load identifier's
    when it ran, else the control law's; the truth in ``payload_true[0]``),
    ``payload_com_9s_m`` its centre of mass (tip frame) [m] and ``payload_com_error_9s_mm``
    its distance from the truth [mm], ``adaptive_mass_9s`` the control law's tip-block
    mass at 9 s [kg], ``load_event_s`` the first load event the identifier declared [s],
    ``prior_exceeded_s`` the first time the identifier's payload mass lay beyond its
    prior's bounds (a payload heavier than the arm is rated for; NaN: never, or no
    identifier).
    """
    t = r.t
    e = 1e3 * np.linalg.norm(r.e_p, axis=1)
    eo = np.degrees(np.linalg.norm(r.e_o, axis=1))
    te = r.payload_time
    # a payload attached at t = 0 is part of the plant from the start (ur5_pose's tool), not an
    # event: no window is excluded and no recovery asked for (as the C++ study's task_run_metrics)
    event = te > 0
    in_ev = (t >= te) & (t < te + recovery_window) if event else np.zeros_like(t, dtype=bool)
    win = (t >= t_from) & ~in_ev
    out = {
        "max_e_mm": float(e[win].max()) if win.any() else math.nan,
        "max_e_deg": float(eo[win].max()) if win.any() else math.nan,
        "rms_e_mm": float(np.sqrt(np.mean(e[t >= t_from] ** 2))) if (t >= t_from).any() else math.nan,
        "torque_ratio": float(np.max(np.abs(r.tau) / r.effort)),
        "chattering": float(np.max(np.mean(np.abs(np.diff(r.tau, axis=0)), axis=0))) if len(t) > 1 else math.nan,
        "diverged": bool(r.diverged),
    }
    if event:
        above = t[(t >= te) & (e >= bound_mm)]
        out["max_e_after_event_mm"] = float(e[in_ev].max()) if in_ev.any() else math.nan
        out["recovery_s"] = 0.0 if above.size == 0 else (
            math.nan if above[-1] >= t[-1] else float(above[-1] + r.dt - te))
    k9 = int(np.searchsorted(t, 9.0)) if t[-1] >= 9.0 else len(t) - 1
    adaptive = r.P_hat[k9, :4] if r.P_hat.shape[1] >= 4 else np.full(4, math.nan)
    identified = len(r.payload_id) == len(t)
    est = r.payload_id[k9, :4] if identified else adaptive
    out["payload_mass_9s"] = float(est[0])
    out["payload_com_9s_m"] = (est[1:4] / est[0]).tolist() if est[0] > 1e-9 else [math.nan] * 3
    out["adaptive_mass_9s"] = float(adaptive[0])
    out["payload_mass_true"] = float(r.payload_true[0])
    mt = r.payload_true[0]
    if mt > 0 and est[0] > 1e-9:
        out["payload_com_error_9s_mm"] = float(1e3 * np.linalg.norm(est[1:4] / est[0] - r.payload_true[1:4] / mt))
    else:
        out["payload_com_error_9s_mm"] = math.nan
    out["load_event_s"] = float(r.load_events[0]) if len(r.load_events) else math.nan
    pe = r.meta.get("prior_exceeded_time")
    out["prior_exceeded_s"] = math.nan if pe is None else float(pe)
    return out


class TaskResult(SimulationResult):
    """The :class:`rac.SimulationResult` of a run on an N-joint arm (arrays in the module
    docstring). Besides the arrays every result has (``t``, ``q``, ``qd``, ``tau``,
    ``P_hat``, ``status``, ``diverged``; ``X``/``Xd`` the tip position and its reference;
    ``e`` = (K, 3) position error [m], or (K, 6) with the orientation error log(R_d R^T)
    [rad] after it for a pose task), the chain's own: ``e_p``, ``e_o``, ``effort``,
    ``payload_true``, ``payload_id``, ``load_events``. ``V`` (eq. 28) is not computed on
    chains: NaN."""

    def __init__(self, name: str, arrays: Dict[str, np.ndarray], meta: Optional[dict] = None):
        from ._version import __version__

        meta = dict(meta or {})
        self.__dict__["arrays"] = arrays
        self.__dict__["meta"] = meta
        t = arrays["t"]
        pose = meta.get("task") == "pose"
        e = np.hstack([arrays["e_p"], arrays["e_o"]]) if pose else arrays["e_p"]
        SimulationResult.__init__(
            self, t=t, q=arrays["q"], qd=arrays["qd"], X=arrays["p"], Xd=arrays["p_d"], e=e, tau=arrays["tau"],
            P_hat=arrays["P_hat"], V=np.full(len(t), np.nan), status=arrays["status"],
            diverged=bool(meta.get("diverged", False)),
            divergence_time=float(meta.get("divergence_time", math.nan)
                                  if meta.get("divergence_time") is not None else math.nan),
            divergence_reason="diverged" if meta.get("diverged") else "", status_union=int(meta.get("status_union", 0)),
            dt=float(meta.get("dt", 1e-3)), name=name, P_true=arrays["payload_true"], config=None,
            rac_version=str(meta.get("rac_version", __version__)))

    def __getattr__(self, key):
        arrays = self.__dict__.get("arrays", {})
        if key in arrays:
            return arrays[key]
        meta = self.__dict__.get("meta", {})
        if key in meta:
            return meta[key]
        raise AttributeError(key)

    def __repr__(self) -> str:
        return "Task" + SimulationResult.__repr__(self)

    @classmethod
    def from_core(cls, d: dict, name: Optional[str] = None) -> "TaskResult":
        arrays = {k: np.asarray(d[k]) if k in d else np.zeros(_OPTIONAL[k]) for k in _ARRAYS}
        meta = {k: (v if not isinstance(v, np.ndarray) else v.tolist()) for k, v in d.items() if k not in _ARRAYS}
        return cls(name=name or d["name"], arrays=arrays, meta=meta)

    def to_dataframe(self):
        """pandas DataFrame view, one row per sample: t, q_i, qd_i, tau_i (i = 1..N), the
        tip's p, p_d and e_p (x, y, z), e_o for a pose task, P_hat_j, status (needs pandas:
        the ``study`` extra). The inherited two-link layout (two joints, five parameters)
        does not fit an N-joint run."""
        from ._optional import require

        pd = require("pandas", "study", "TaskResult.to_dataframe()")
        cols = {"t": self.t}
        for name in ("q", "qd", "tau"):
            for i in range(self.arrays[name].shape[1]):
                cols[f"{name}_{i + 1}"] = self.arrays[name][:, i]
        for name in ("p", "p_d", "e_p") + (("e_o",) if self.meta.get("task") == "pose" else ()):
            for i, ax in enumerate("xyz"):
                cols[f"{name}_{ax}"] = self.arrays[name][:, i]
        for j in range(self.P_hat.shape[1]):
            cols[f"P_hat_{j + 1}"] = self.P_hat[:, j]
        cols["status"] = self.status
        return pd.DataFrame(cols)

    def plot(self, kind: str = "errors"):
        """A matplotlib figure of the run: ``"errors"`` (|e_p| and |e_o| on a log scale);
        :func:`rac.plots_task.save_task_figures` writes the path, torque and payload figures too."""
        from . import plots_task

        if kind != "errors":
            raise ValueError(f"kind must be 'errors' for a run on an N-joint arm (got {kind!r})")
        return plots_task.error_figure(self)

    @property
    def payload_mass(self) -> np.ndarray:
        """The control law's estimate of the tip block's mass [kg] per sample (the payload plus
        whatever of the arm's error it absorbs; :attr:`identified_payload_mass` weighs the payload)."""
        return self.P_hat[:, 0]

    @property
    def identified_payload_mass(self) -> np.ndarray:
        """The load identifier's payload mass [kg] per sample (zeros before a load event;
        empty when no identifier ran)."""
        return self.payload_id[:, 0] if len(self.payload_id) else np.zeros(0)

    @property
    def identified_payload_com(self) -> np.ndarray:
        """The load identifier's payload centre of mass (tip frame) [m] per sample (NaN while
        its mass is below 0.05 kg)."""
        if not len(self.payload_id):
            return np.zeros((0, 3))
        m = self.payload_id[:, :1]
        ok = m > 0.05
        return np.where(ok, self.payload_id[:, 1:4] / np.where(ok, m, 1.0), np.nan)

    @property
    def payload_com(self) -> np.ndarray:
        """Estimated payload centre of mass in the tip frame [m] per sample (NaN while m_hat < 0.05 kg,
        where h / m is meaningless)."""
        m = self.P_hat[:, :1]
        ok = m > 0.05
        return np.where(ok, self.P_hat[:, 1:4] / np.where(ok, m, 1.0), np.nan)

    def metrics(self, **kw) -> dict:
        """:func:`task_metrics` of this run."""
        return task_metrics(self, **kw)

    def save(self, path) -> Path:
        """Write every array and the metadata (JSON) to ``path`` (.npz), through a temporary
        file renamed into place (an interrupted save leaves the previous file)."""
        from .results import write_atomic

        path = Path(path)
        if path.suffix != ".npz":
            path = path.with_suffix(path.suffix + ".npz")
        meta = {**self.meta, "name": self.name}
        write_atomic(path, lambda tmp: np.savez_compressed(
            tmp, __meta__=np.array(json.dumps(meta, default=float)), **self.arrays))
        return path

    @classmethod
    def load(cls, path) -> "TaskResult":
        """Read a file written by :meth:`save`, checking it (ValueError naming the file and what
        is wrong: a missing array, rows that do not match ``t``, a time that is not finite and
        increasing, effort limits that are not positive)."""
        from .results import ResultFileError

        p = Path(path)
        if not p.is_file():
            raise FileNotFoundError(f"no such result file: '{p}'")

        def bad(why):
            return ResultFileError(f"'{p}' is not a readable rac task result: {why}")

        reading = None  # the entry being read, named when it is corrupt
        try:
            with np.load(p, allow_pickle=False) as z:
                if "__meta__" not in z.files:
                    raise bad("no __meta__ (not written by TaskResult.save)")
                reading = "metadata '__meta__'"
                meta = json.loads(str(z["__meta__"]))
                missing = [k for k in _ARRAYS if k not in _OPTIONAL and k not in z.files]
                if missing:
                    raise bad(f"missing {', '.join(missing)}")
                arrays = {}
                for k in _ARRAYS:
                    reading = f"array '{k}'"
                    arrays[k] = z[k] if k in z.files else np.zeros(_OPTIONAL[k])
                absent = [k for k in _OPTIONAL if k not in z.files]
        except ResultFileError:
            raise
        except Exception as exc:  # zip, npy header, JSON
            where = f"{reading} is " if reading else ""
            raise bad(f"{where}corrupt or truncated ({type(exc).__name__}: {exc})") from None
        if not isinstance(meta, dict) or not isinstance(meta.get("name"), str):
            raise bad("metadata '__meta__' is not an object with a name")
        dof = meta.get("dof")
        if "dof" in meta and (isinstance(dof, bool) or not isinstance(dof, int) or dof < 1):
            raise bad(f"metadata 'dof' must be a joint count >= 1 (got {dof!r})")
        if "task" in meta and meta["task"] not in ("position", "pose"):
            raise bad(f"metadata 'task' must be 'position' or 'pose' (got {meta['task']!r})")
        if "diverged" in meta and not isinstance(meta["diverged"], bool):
            raise bad(f"metadata 'diverged' must be true or false (got {meta['diverged']!r})")
        su = meta.get("status_union", 0)
        if isinstance(su, bool) or not isinstance(su, int) or not 0 <= su < 2**32:
            raise bad(f"metadata 'status_union' must be a status word, an integer in [0, 2^32) (got {su!r})")
        if "scenario" in meta and meta["scenario"] is not None and not isinstance(meta["scenario"], dict):
            raise bad(f"metadata 'scenario' must be the recorded scenario's table (got {type(meta['scenario']).__name__})")
        ns = meta.get("nominal_scale", 1.0)
        ns_ok = [ns] if not isinstance(ns, list) else ns
        if not ns_ok or any(isinstance(x, bool) or not isinstance(x, (int, float)) or not (math.isfinite(x) and x > 0)
                            for x in ns_ok):
            raise bad(f"metadata 'nominal_scale' must be a number > 0 or one per link (got {ns!r})")
        t = arrays["t"]
        n = len(t)
        if t.ndim != 1 or t.dtype.kind != "f" or not (np.isfinite(t).all() and (np.diff(t) > 0).all()):
            raise bad("time 't' is not a finite, increasing float array")
        N = dof if isinstance(dof, int) else (arrays["q"].shape[1] if arrays["q"].ndim == 2 else -1)
        rows = {"q": N, "qd": N, "tau": N, "p": 3, "p_d": 3, "e_p": 3, "e_o": 3}
        finite = not meta.get("diverged", False)  # a run that diverged may end in inf or NaN
        for k, w in rows.items():
            a = arrays[k]
            if a.ndim != 2 or a.shape != (n, w) or a.dtype.kind != "f":
                raise bad(f"array '{k}' has shape {a.shape} (expected ({n}, {w}) floating point: {n} rows as "
                          f"'t', {w} columns{' (dof)' if w == N else ''})")
            if finite and not np.isfinite(a).all():
                raise bad(f"array '{k}' has entries that are not finite in a run that did not diverge")
        ph = arrays["P_hat"]
        unknown = meta.get("unknown")
        cols = {"payload": 10, "all_links": 10 * N, "payload_and_link_scales": 10 + N - 1}.get(unknown)
        if ph.ndim != 2 or ph.shape[0] != n or (cols is not None and ph.shape[1] != cols) or ph.dtype.kind != "f":
            raise bad(f"array 'P_hat' has shape {ph.shape} ({n} rows expected"
                      + (f", {cols} columns for unknown = '{unknown}')" if cols is not None else ")"))
        if finite and not np.isfinite(ph).all():
            raise bad("array 'P_hat' has entries that are not finite in a run that did not diverge")
        if arrays["status"].shape != (n,) or arrays["status"].dtype.kind not in "iu":
            raise bad(f"array 'status' has shape {arrays['status'].shape}, dtype {arrays['status'].dtype}")
        eff = arrays["effort"]
        if eff.shape != (N,) or not (np.isfinite(eff).all() and (eff > 0).all()):
            raise bad(f"array 'effort' must be {N} finite limits > 0")
        if arrays["payload_true"].shape != (10,):
            raise bad("array 'payload_true' must have 10 entries")
        pid = arrays["payload_id"]
        # whether the load identifier ran: the run's own flag, else its recorded scenario's (a file
        # without both and without payload_id would otherwise weigh the payload by the control law's
        # tip block: panda_payload's payload_mass_9s 3.000 kg instead of the identifier's 1.998)
        recorded = meta.get("scenario")
        planned = recorded.get("identify") if isinstance(recorded, dict) else None
        if "identified" in meta and not isinstance(meta["identified"], bool):
            raise bad(f"metadata 'identified' must be true or false (got {meta['identified']!r})")
        if planned is not None and "identified" in meta and bool(planned) != meta["identified"]:
            raise bad(f"metadata 'identified' is {meta['identified']} but the recorded scenario's 'identify' "
                      f"is {bool(planned)}")
        identified = bool(meta.get("identified", bool(planned)))
        if pid.shape != ((n, 10) if identified else (0, 10)) and not (pid.shape == (n, 10) and not identified):
            raise bad(f"array 'payload_id' has shape {pid.shape} but the run "
                      f"{'ran' if identified else 'did not run'} the load identifier "
                      f"(expected {(n, 10) if identified else (0, 10)})")
        if identified and absent:
            raise bad(f"missing {', '.join(absent)} (the run ran the load identifier)")
        ev = arrays["load_events"]
        if ev.ndim != 1 or ev.dtype.kind not in "fiu" or not np.isfinite(ev).all():
            raise bad(f"array 'load_events' must be finite times, one per event (got shape {ev.shape})")
        if ev.size and not ((ev >= t[0] - 1e-9) & (ev <= t[-1] + 1e-9)).all():
            raise bad(f"array 'load_events' has times outside the run's t = {t[0]:g}..{t[-1]:g} s")
        for k in ("payload_time", "dt"):  # what the metrics and figures read
            v = meta.get(k)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) \
                    or (k == "dt" and v <= 0):
                raise bad(f"metadata '{k}' must be a finite number{' > 0' if k == 'dt' else ''} (got {v!r})")
        name = meta.pop("name")
        return cls(name=name, arrays=arrays, meta=meta)


def simulate_task(name: str = "panda_payload", duration: Optional[float] = None, law: Optional[str] = None,
                  nominal_scale: Optional[float] = None, payload_time: Optional[float] = None,
                  payload_mass: Optional[float] = None, label: Optional[str] = None,
                  identify: Optional[bool] = None) -> TaskResult:
    """Run a task scenario's closed loop on rac's chain plant (C++, GIL released).

    Parameters
    ----------
    name : {"panda_payload", "ur5_pose"}
    duration : float, optional
        Overrides the 10 s [s].
    law : {"proposed", "computed_torque", "adaptive", "robust", "pd_gravity"}, optional
    nominal_scale : float, optional
        Nominal masses and inertias = true x this (0.8 by default: the stated 20 % error).
    payload_time : float, optional
        When the payload is attached [s].
    payload_mass : float, optional
        Payload mass [kg] (inertia scaled with it; 0: no payload).
    identify : bool, optional
        Run the load identifier beside the controller (default: the scenario's; on for
        ``panda_payload``, off for ``ur5_pose``, whose tool is there from the start).
    """
    if not is_task_scenario(name):
        raise ValueError(f"scenario must be one of {', '.join(TASK_SCENARIOS)} (got {name!r})")
    from .scenarios import scenario

    from .arm import _arg

    sc = scenario(name)  # the registry's rac.Scenario; the overrides below are edits of it
    # each override converted here (TypeError naming it), not by a binding
    if duration is not None:
        sc.duration = _arg(duration, "duration")
    if identify is not None:
        sc.identify = _arg(identify, "identify", "bool")
    if law is not None:
        if not isinstance(law, str):
            raise TypeError(f"law must be a law's name, a str (got {type(law).__name__} {law!r})")
        sc.controller["law"] = law
    if nominal_scale is not None:
        sc.nominal_scale = nominal_scale if np.ndim(nominal_scale) else _arg(nominal_scale, "nominal_scale")
    if label is not None and not isinstance(label, str):
        raise TypeError(f"label must be a str (got {type(label).__name__})")
    if payload_time is not None:
        payload_time = _arg(payload_time, "payload_time")
    if payload_mass is not None:
        payload_mass = _arg(payload_mass, "payload_mass")
        if not (math.isfinite(payload_mass) and payload_mass >= 0.0):
            raise ValueError(f"payload_mass must be finite and >= 0 kg (got {payload_mass!r})")
        if payload_mass == 0.0:
            sc.payload = None
        elif sc.payload is not None:
            p = sc.payload
            sc.payload = type(p)(mass=float(payload_mass), com=p.com, time=p.time, release=p.release, size=p.size,
                                 inertia=p.inertia)
    if payload_time is not None and sc.payload is not None:
        sc.payload.time = float(payload_time)
    d = _core.simulate_chain(sc.to_spec())
    return TaskResult.from_core(d, name=label or name)
