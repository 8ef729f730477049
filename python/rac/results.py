"""Closed-loop results as numpy arrays, their summary, and save/load.

A saved result (``.npz``) holds the arrays, the run's metadata, the full scenario that
made it (arm, path, sensor, controller configuration and gains: ``rac.config`` layout)
and the rac version; `SimulationResult.load` checks all of it and raises one
`ResultFileError` naming the file and what is wrong.
"""

from __future__ import annotations

import json
import math
import zipfile
import zlib
from dataclasses import asdict, dataclass, field
from pathlib import Path as _FsPath
from typing import Iterable, Sequence

import numpy as np

from . import _core

_ARRAYS = ("t", "q", "qd", "X", "Xd", "e", "tau", "P_hat", "V", "status")

#: Version of the .npz layout written by `SimulationResult.save` (files without one
#: are layout 0: the same arrays and metadata, no scenario or rac version).
FILE_FORMAT = 1


def write_atomic(path, write) -> _FsPath:
    """Call ``write(tmp)`` on a temporary file beside ``path`` (same folder, same suffix), then
    rename it to ``path``: an interrupted write leaves the previous file whole, or none, and
    never a part of a new one. ``write`` may be bytes/str content instead of a callable."""
    import os
    import tempfile

    path = _FsPath(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=path.suffix or ".tmp", dir=str(path.parent))
    try:
        if callable(write):
            os.close(fd)
            write(tmp)
        else:
            with os.fdopen(fd, "wb") as fh:
                fh.write(write.encode() if isinstance(write, str) else write)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def remove_stale(*paths) -> None:
    """Remove the previous run's summary files before new arrays are written beside them: an
    interrupted report then leaves no summary rather than one of another run."""
    for q in paths:
        _FsPath(q).unlink(missing_ok=True)


class ResultFileError(ValueError):
    """A file is not a readable rac result (corrupt, truncated, foreign or inconsistent)."""

_STATUS_NAMES = {
    _core.status.SINGULAR: "singular",
    _core.status.SATURATED: "saturated",
    _core.status.PROJECTED: "projected",
    _core.status.FAULT_NONFINITE: "fault_nonfinite",
    _core.status.FAULT_RANGE: "fault_range",
    _core.status.FAULT_NUMERICAL: "fault_numerical",
}


def status_names(word: int) -> list[str]:
    """Names of the bits set in a status word (``[]`` for nominal)."""
    return [name for bit, name in _STATUS_NAMES.items() if int(word) & bit]


@dataclass
class Summary:
    """Figures of merit of one run (errors in mm, torques in N m).

    settle_time_s
        Time after which both task errors stay below ``threshold_mm`` to the end
        (``nan`` if they never do, or if the run diverged).
    max_error_mm, rms_error_mm
        Per axis (x, y), over samples with ``t >= after_s``.
    peak_tau_Nm
        max |tau_i| per joint over the run.
    chattering_Nm
        mean |tau[k] - tau[k-1]| per joint over samples with t >= 0.1 s (per logged
        sample: with ``log_every > 1`` it is per kept sample).
    chattering_limit_Nm
        The most chattering that still counts as the "acceptable" torque the paper
        claims (default 1 N m per sample; the discontinuous eq. 36 at 1 kHz gives tens).
    """

    name: str
    duration_s: float
    threshold_mm: float
    after_s: float
    settle_time_s: float
    max_error_mm: list[float]
    rms_error_mm: list[float]
    peak_tau_Nm: list[float]
    chattering_Nm: list[float]
    diverged: bool
    divergence_time_s: float
    divergence_reason: str
    fault_samples: int
    status_flags: list[str] = field(default_factory=list)
    chattering_limit_Nm: float = 1.0

    @property
    def tracking_met(self) -> bool:
        """The error part of the claim: both errors below the threshold from ``after_s`` on,
        no divergence, no fault (the comparison study's ``success``)."""
        return (
            not self.diverged
            and self.fault_samples == 0
            and math.isfinite(self.settle_time_s)
            and self.settle_time_s <= self.after_s
        )

    @property
    def torque_acceptable(self) -> bool:
        """The torque part: mean |dtau| per sample at most ``chattering_limit_Nm`` on each joint."""
        return all(c <= self.chattering_limit_Nm for c in self.chattering_Nm)

    @property
    def meets_claim(self) -> bool:
        """The paper's claim, read by rac: `tracking_met` and `torque_acceptable`."""
        return self.tracking_met and self.torque_acceptable

    def to_dict(self) -> dict:
        d = asdict(self)
        d["tracking_met"] = self.tracking_met
        d["torque_acceptable"] = self.torque_acceptable
        d["meets_claim"] = self.meets_claim
        return d

    def to_json(self) -> str:
        def clean(v):
            if isinstance(v, float) and not math.isfinite(v):
                return None
            if isinstance(v, list):
                return [clean(x) for x in v]
            return v

        return json.dumps({k: clean(v) for k, v in self.to_dict().items()}, indent=2)

    def to_markdown(self) -> str:
        def f(v, nd=3):
            return "n/a" if not math.isfinite(v) else f"{v:.{nd}f}"

        def pair(v, nd=3):
            return ", ".join(f(x, nd) for x in v)

        rows = [
            ("duration [s]", f(self.duration_s, 2)),
            (f"settle time, both \\|e\\| < {self.threshold_mm:g} mm to the end [s]",
             f(self.settle_time_s) if math.isfinite(self.settle_time_s) else "never"),
            (f"max \\|e\\| for t >= {self.after_s:g} s (x, y) [mm]", pair(self.max_error_mm)),
            (f"RMS e for t >= {self.after_s:g} s (x, y) [mm]", pair(self.rms_error_mm)),
            ("peak \\|tau\\| (joint 1, 2) [N m]", pair(self.peak_tau_Nm, 2)),
            ("chattering mean \\|dtau\\| per sample (1, 2) [N m]", pair(self.chattering_Nm, 3)),
            ("diverged", "yes at %.3f s (%s)" % (self.divergence_time_s, self.divergence_reason) if self.diverged else "no"),
            ("fault samples", str(self.fault_samples)),
            ("status flags seen", ", ".join(self.status_flags) or "none"),
            ("meets the paper's claim (errors, and chattering <= %g N m per sample)" % self.chattering_limit_Nm,
             "yes" if self.meets_claim else
             ("no: the errors meet it but the torque chatters" if self.tracking_met else "no")),
        ]
        out = [f"### {self.name}", "", "| figure | value |", "|---|---|"]
        out += [f"| {k} | {v} |" for k, v in rows]
        return "\n".join(out) + "\n"


@dataclass
class SimulationResult:
    """Logged signals of one closed-loop run, one row per kept sample.

    Arrays: ``t`` (n,) [s]; ``q`` (n, 2) [rad]; ``qd`` (n, 2) [rad/s]; ``X``, ``Xd``
    (n, 2) [m] (true end-effector and desired); ``e = Xd - X`` (n, 2) [m]; ``tau``
    (n, 2) [N m] applied over the following period; ``P_hat`` (n, 5) estimate used at
    the sample; ``V`` (n,) Lyapunov function of eq. (28); ``status`` (n,) bits of
    `rac.status`. After a divergence the arrays stop at the last finite sample
    and ``diverged``, ``divergence_time``, ``divergence_reason`` say when and why.
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    X: np.ndarray
    Xd: np.ndarray
    e: np.ndarray
    tau: np.ndarray
    P_hat: np.ndarray
    V: np.ndarray
    status: np.ndarray
    diverged: bool = False
    divergence_time: float = float("nan")
    divergence_reason: str = ""
    status_union: int = 0
    dt: float = 1e-3
    name: str = ""
    P_true: np.ndarray | None = None
    #: The scenario that made the run, as plain data (``rac.config`` layout), or None.
    config: dict | None = field(default=None, repr=False)
    #: rac version that made the run.
    rac_version: str = ""

    def __repr__(self) -> str:
        n = len(self.t)
        span = f"t = {self.t[0]:g}..{self.t[-1]:g} s" if n else "empty"
        state = (f"diverged at {self.divergence_time:.3f} s ({self.divergence_reason})" if self.diverged else "bounded")
        label = f"'{self.name}', " if self.name else ""
        return f"SimulationResult({label}{n} samples, {span}, {state})"

    @property
    def scenario(self):
        """The `rac.Scenario` that made the run (rebuilt from `config`), or None."""
        if self.config is None:
            return None
        from .config import scenario_from_dict

        return scenario_from_dict(self.config, f"result '{self.name}'")[0]

    def plot(self, kind: str = "overview"):
        """A matplotlib figure of the run: ``"overview"`` (the paper's Figs 1-8 on one page),
        ``"path"`` (task-space X-Y path) or ``"errors"`` (|e| on a log scale)."""
        from . import plots

        makers = {"overview": plots.overview, "path": plots.task_space_path, "errors": plots.error_norm}
        if kind not in makers:
            raise ValueError(f"kind must be one of {', '.join(makers)}, got {kind!r}")
        return makers[kind](self)

    @classmethod
    def from_core(cls, d: dict, name: str = "", P_true=None, config: dict | None = None) -> "SimulationResult":
        from ._version import __version__

        return cls(
            **{k: d[k] for k in _ARRAYS},
            diverged=bool(d["diverged"]),
            divergence_time=float(d["divergence_time"]),
            divergence_reason=str(d["divergence_reason"]),
            status_union=int(d["status_union"]),
            dt=float(d["dt"]),
            name=name,
            P_true=None if P_true is None else np.asarray(P_true, dtype=float),
            config=config,
            rac_version=__version__,
        )

    @property
    def e_mm(self) -> np.ndarray:
        """Task error in millimetres, (n, 2)."""
        return 1e3 * self.e

    def summary(self, threshold_mm: float = 1.0, after: float = 1.0) -> Summary:
        """Figures of merit; see `Summary`."""
        t, e_mm, tau = self.t, np.abs(self.e_mm), self.tau
        n = len(t)
        over = np.flatnonzero((e_mm >= threshold_mm).any(axis=1))
        if self.diverged or n == 0:
            settle = float("nan")
        elif over.size == 0:
            settle = float(t[0])
        elif over[-1] == n - 1:
            settle = float("nan")
        else:
            settle = float(t[over[-1] + 1])
        late = t >= after
        if late.any():
            max_e = e_mm[late].max(axis=0)
            rms_e = np.sqrt((e_mm[late] ** 2).mean(axis=0))
        else:
            max_e = rms_e = np.full(2, np.nan)
        peak = np.abs(tau).max(axis=0) if n else np.full(2, np.nan)
        k = np.flatnonzero(t >= 0.1)
        k = k[k >= 1]
        chat = np.abs(tau[k] - tau[k - 1]).mean(axis=0) if k.size else np.full(2, np.nan)
        faults = int(np.count_nonzero(self.status & _core.status.FAULT_MASK))
        return Summary(
            name=self.name,
            duration_s=float(t[-1]) if n else 0.0,
            threshold_mm=threshold_mm,
            after_s=after,
            settle_time_s=settle,
            max_error_mm=[float(x) for x in max_e],
            rms_error_mm=[float(x) for x in rms_e],
            peak_tau_Nm=[float(x) for x in peak],
            chattering_Nm=[float(x) for x in chat],
            diverged=self.diverged,
            divergence_time_s=self.divergence_time,
            divergence_reason=self.divergence_reason,
            fault_samples=faults,
            status_flags=status_names(self.status_union),
        )

    def save(self, path) -> None:
        """Write every array, the run's metadata, its scenario and the rac version to one ``.npz``
        (through a temporary file renamed into place: an interrupted save leaves the previous file)."""
        from ._version import __version__

        meta = dict(
            format=FILE_FORMAT,
            rac_version=self.rac_version or __version__,
            diverged=self.diverged,
            divergence_time=self.divergence_time,
            divergence_reason=self.divergence_reason,
            status_union=self.status_union,
            dt=self.dt,
            name=self.name,
            config=self.config,
        )
        extra = {} if self.P_true is None else {"P_true": self.P_true}
        path = str(path) if str(path).endswith(".npz") else f"{path}.npz"  # numpy's naming, kept
        arrays = {k: getattr(self, k) for k in _ARRAYS}
        write_atomic(path, lambda tmp: np.savez_compressed(tmp, **arrays, meta=json.dumps(meta), **extra))

    @classmethod
    def load(cls, path) -> "SimulationResult":
        """Read a file written by `save`, checking it: keys, shapes, dtypes, metadata
        types and the layout version. Anything wrong raises one `ResultFileError`
        (a ``ValueError``) that names the file and the problem; a missing file raises
        ``FileNotFoundError``."""
        p = _FsPath(path)
        if not p.is_file():
            raise FileNotFoundError(f"no such result file: '{p}'")

        def bad(why):
            return ResultFileError(f"'{p}' is not a readable rac result: {why}")

        try:
            with open(p, "rb") as fh:  # our handle: closed whatever np.load raises
                z = np.load(fh, allow_pickle=False)
                if not hasattr(z, "files"):
                    raise bad("a single .npy array, not an .npz archive written by SimulationResult.save()")
                files = set(z.files)
                missing = [k for k in (*_ARRAYS, "meta") if k not in files]
                if missing:
                    raise bad(f"missing {', '.join(missing)} (a foreign .npz?)")
                arrays = {k: z[k] for k in _ARRAYS}
                meta_arr = z["meta"]
                P_true = z["P_true"] if "P_true" in files else None
                z.close()
        except ResultFileError:
            raise
        except (zipfile.BadZipFile, EOFError, zlib.error, OSError, KeyError) as exc:
            raise bad(f"corrupt or truncated ({type(exc).__name__}: {exc})") from None
        except ValueError as exc:  # pickled objects, bad .npy headers
            raise bad(f"unreadable contents ({exc})") from None
        try:
            meta = json.loads(str(meta_arr))
        except ValueError as exc:
            raise bad(f"metadata is not JSON ({exc})") from None
        if not isinstance(meta, dict):
            raise bad("metadata is not a JSON object")
        fmt = meta.pop("format", 0)
        if not isinstance(fmt, int) or not 0 <= fmt <= FILE_FORMAT:
            raise bad(f"layout version {fmt!r}; this rac reads versions 0 to {FILE_FORMAT} (a newer rac wrote it?)")
        types = dict(diverged=bool, divergence_time=(float, int, type(None)), divergence_reason=str, status_union=int,
                     dt=(float, int), name=str, rac_version=str, config=(dict, type(None)))
        unknown = set(meta) - set(types)
        if unknown:
            raise bad(f"unknown metadata key '{sorted(unknown)[0]}'")
        for k in ("diverged", "divergence_time", "divergence_reason", "status_union", "dt", "name"):
            if k not in meta:
                raise bad(f"metadata lacks '{k}'")
        for k, v in meta.items():
            if not isinstance(v, types[k]) or (types[k] is int and isinstance(v, bool)):
                raise bad(f"metadata '{k}' has type {type(v).__name__}")
        if meta["divergence_time"] is None:
            meta["divergence_time"] = float("nan")
        _check_arrays(arrays, P_true, bad)
        return cls(**arrays, P_true=P_true, **meta)

    def to_dataframe(self):
        """pandas DataFrame view, one row per sample (needs pandas: the ``study`` extra)."""
        from ._optional import require

        pd = require("pandas", "study", "SimulationResult.to_dataframe()")

        cols = {"t": self.t}
        for name, arr, sub in (
            ("q", self.q, ("1", "2")),
            ("qd", self.qd, ("1", "2")),
            ("X", self.X, ("x", "y")),
            ("Xd", self.Xd, ("x", "y")),
            ("e", self.e, ("x", "y")),
            ("tau", self.tau, ("1", "2")),
        ):
            for i, s in enumerate(sub):
                cols[f"{name}_{s}"] = arr[:, i]
        for i in range(5):
            cols[f"P_hat_{i + 1}"] = self.P_hat[:, i]
        cols["V"] = self.V
        cols["status"] = self.status
        return pd.DataFrame(cols)


def _check_arrays(arrays: dict, P_true, bad) -> None:
    """Shapes and dtypes of a loaded result: every array has the same number of rows n;
    t, V, status are (n,); q, qd, tau share a joint count; X, Xd, e share a task dimension;
    P_hat is (n, p) and P_true (p,); floats are real floating point, status unsigned/int."""
    n = None
    for k, a in arrays.items():
        kind = "iu" if k == "status" else "f"
        if a.dtype.kind not in kind:
            raise bad(f"array '{k}' has dtype {a.dtype} (expected {'integers' if k == 'status' else 'floating point'})")
        ndim = 1 if k in ("t", "V", "status") else 2
        if a.ndim != ndim:
            raise bad(f"array '{k}' has shape {a.shape} (expected {ndim} dimension{'s' if ndim > 1 else ''})")
        if n is None:
            n = a.shape[0]
        elif a.shape[0] != n:
            raise bad(f"array '{k}' has {a.shape[0]} rows, 't' has {n}")
    for group in (("q", "qd", "tau"), ("X", "Xd", "e")):
        widths = {arrays[k].shape[1] for k in group}
        if len(widths) != 1:
            raise bad(f"arrays {', '.join(group)} differ in width: {[arrays[k].shape for k in group]}")
    if P_true is not None:
        if P_true.dtype.kind != "f" or P_true.shape != (arrays["P_hat"].shape[1],):
            raise bad(f"array 'P_true' has shape {P_true.shape}, dtype {P_true.dtype} "
                      f"(expected ({arrays['P_hat'].shape[1]},) floating point)")
    t = arrays["t"]
    if n and not (np.isfinite(t).all() and (np.diff(t) > 0).all()):
        raise bad("time 't' is not finite and increasing")


def _as_scenario(scenario) -> tuple[_core.Scenario, str]:
    from .scenarios import scenario as by_name

    if isinstance(scenario, str):
        return by_name(scenario), scenario
    if isinstance(scenario, _core.Scenario):
        return scenario.copy(), ""
    raise ValueError("scenario must be a rac.Scenario or a scenario name (see rac.scenario_names())")


def _prepare(scenario, duration, log_every):
    sc, name = _as_scenario(scenario)
    if duration is not None:
        sc.duration = float(duration)
    if log_every is not None:
        sc.log_every = int(log_every)
    sc.validate()
    return sc, name


def _config_of(sc: _core.Scenario, name: str) -> dict:
    from .config import scenario_to_dict

    return scenario_to_dict(sc, name)


def _P_true(sc: _core.Scenario) -> np.ndarray:
    return np.asarray(_core.theta(sc.arm)) - np.asarray(_core.theta(sc.controller.known))
