"""Figures of a closed-loop result: the paper's Figs 1-8, an overview and overlays.

All functions take `rac.SimulationResult` objects and return matplotlib
figures; ``save_paper_figures`` writes PNG files. Uses the Agg backend when no
display is available.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Sequence

import matplotlib

if not os.environ.get("DISPLAY") and not os.environ.get("MPLBACKEND"):
    matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .results import SimulationResult  # noqa: E402

_P_LABELS = [r"$\hat P_1$ ($l_2^2 m_2$)", r"$\hat P_2$ ($l_1 l_2 m_2$)", r"$\hat P_3$ ($l_1^2(m_1+m_2)$)",
             r"$\hat P_4$ ($m_2 l_2 g$)", r"$\hat P_5$ ($(m_1+m_2) l_1 g$)"]
#: Log-scale error plots show errors down to 0.1 um (smaller ones are drawn at the floor).
_FLOOR_MM = 1e-4
#: Units of the base parameters of eq. (45): inertias and gravity moments.
_P_UNITS = ["kg m$^2$", "kg m$^2$", "kg m$^2$", "N m", "N m"]


def _controller_cfg(r: SimulationResult) -> dict:
    """The controller table of the run's recorded scenario ({} if not recorded)."""
    try:
        return r.config["scenario"]["controller"]
    except (TypeError, KeyError):
        return {}


def _arm_lengths(r: SimulationResult) -> tuple:
    try:
        arm = r.config["scenario"]["arm"]
        return float(arm["l1"]), float(arm["l2"])
    except (TypeError, KeyError):
        return 1.0, 1.0


def _envelope(t: np.ndarray, y: np.ndarray, bins: int = 1500):
    """(t, y) thinned to the min and max of y in each of ``bins`` time bins: the drawn line
    covers the same pixels (chattering stays visible) at a fraction of the vertices."""
    n = len(t)
    if n <= 2 * bins:
        return t, y
    w = n // bins
    m = w * bins
    yb = y[:m].reshape(bins, w)
    tb = t[:m].reshape(bins, w)
    lo, hi = yb.argmin(axis=1), yb.argmax(axis=1)
    first = np.minimum(lo, hi)
    second = np.maximum(lo, hi)
    rows = np.arange(bins)
    tt = np.column_stack([tb[rows, first], tb[rows, second]]).ravel()
    yy = np.column_stack([yb[rows, first], yb[rows, second]]).ravel()
    return np.concatenate([tt, t[m:]]), np.concatenate([yy, y[m:]])


def _line(ax, t, y, *args, semilogy: bool = False, **kw):
    tt, yy = _envelope(np.asarray(t), np.asarray(y))
    lines = (ax.semilogy if semilogy else ax.plot)(tt, yy, *args, **kw)
    if semilogy:
        _plain_log_ticks(ax)
    return lines


def _plain_log_ticks(ax) -> None:
    """Decimal tick labels (0.01, 0.1, 1, 10) on a log axis: easier to read in mm than
    10^-2 and much cheaper to draw than mathtext."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullLocator

    ax.yaxis.set_major_locator(LogLocator(base=10.0, numticks=12))
    ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    ax.yaxis.set_minor_locator(NullLocator())  # decades only: minor ticks cost half the drawing time


def _title(r: SimulationResult, text: str) -> str:
    return f"{text} — {r.name}" if r.name else text


def _mark_divergence(ax, r: SimulationResult) -> None:
    if r.diverged:
        ax.axvline(r.divergence_time, color="red", ls=":", lw=1)
        ax.text(r.divergence_time, 0.5, f" diverged at {r.divergence_time:.3f} s", color="red",
                transform=ax.get_xaxis_transform(), fontsize=8)


def desired_path(r: SimulationResult, axis: int, ax=None):
    """Figs 1-2: desired X_d(axis) and actual X(axis) against time [m]."""
    fig, ax = _fig_ax(ax)
    _line(ax, r.t, r.Xd[:, axis], "k--", lw=1.2, label=f"$X_{{d{axis + 1}}}$ desired")
    _line(ax, r.t, r.X[:, axis], lw=1.0, label=f"$X_{axis + 1}$ actual")
    ax.set_xlabel("t [s]")
    ax.set_ylabel(f"$X_{axis + 1}$ [m]")
    ax.set_title(_title(r, f"Fig. {axis + 1}: desired path $X_{{d{axis + 1}}}$"))
    ax.legend(loc="best", fontsize=8)
    _mark_divergence(ax, r)
    return fig


def tracking_error(r: SimulationResult, axis: int, ax=None, band_mm: float = 1.0, log_scale: bool = True):
    """Figs 3-4: tracking error e(axis) = Xd - X in mm; by default |e| on a log scale
    (the claim is sub-millimetre), with the 1 mm line of the claim and t = 1 s marked."""
    fig, ax = _fig_ax(ax)
    if log_scale:
        _line(ax, r.t, np.maximum(np.abs(r.e_mm[:, axis]), _FLOOR_MM), semilogy=True, lw=1.0, label=f"$|e_{axis + 1}|$")
        ax.set_ylabel(f"$|e_{axis + 1}|$ [mm] (log scale)")
    else:
        _line(ax, r.t, r.e_mm[:, axis], lw=1.0, label=f"$e_{axis + 1}$")
        ax.axhline(-band_mm, color="green", ls="--", lw=1)
        ax.set_ylabel(f"$e_{axis + 1}$ [mm]")
    ax.axhline(band_mm, color="green", ls="--", lw=1, label=f"claim: {band_mm:g} mm after 1 s")
    ax.axvline(1.0, color="grey", ls=":", lw=1)
    ax.set_xlabel("t [s]")
    ax.set_title(_title(r, f"Fig. {axis + 3}: tracking error $X_{{d{axis + 1}}} - X_{axis + 1}$"))
    ax.legend(loc="best", fontsize=8)
    _mark_divergence(ax, r)
    return fig


def joint_torque(r: SimulationResult, joint: int, ax=None):
    """Figs 5-6: input torque of one joint [N m]."""
    fig, ax = _fig_ax(ax)
    _line(ax, r.t, r.tau[:, joint], lw=0.8)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(rf"$\tau_{joint + 1}$ [N m]")
    ax.set_title(_title(r, f"Fig. {joint + 5}: input torque of joint {joint + 1}"))
    _mark_divergence(ax, r)
    return fig


def parameter_estimates(r: SimulationResult, which: Sequence[int], ax=None, fig_no: int = 7):
    """Figs 7-8: parameter estimates P_hat[which]; the true P (dashed) and, when the run
    used the box projection, its bounds (dotted) with their values in the legend."""
    fig, ax = _fig_ax(ax)
    cfg = _controller_cfg(r)
    bounds = (cfg.get("P_min"), cfg.get("P_max")) if cfg.get("projection") else None
    for i in which:
        label = _P_LABELS[i]
        extra = []
        if r.P_true is not None:
            extra.append(f"true {r.P_true[i]:.3g}")
        if bounds is not None:
            extra.append(f"bounds [{bounds[0][i]:g}, {bounds[1][i]:g}]")
        if extra:
            label += ": " + ", ".join(extra)
        line, = _line(ax, r.t, r.P_hat[:, i], lw=1.0, label=label)
        if r.P_true is not None:
            ax.axhline(r.P_true[i], color=line.get_color(), ls="--", lw=0.8)
        if bounds is not None:
            for b in (bounds[0][i], bounds[1][i]):
                ax.axhline(b, color=line.get_color(), ls=":", lw=0.8)
    units = sorted({_P_UNITS[i] for i in which})
    ax.set_xlabel("t [s]")
    ax.set_ylabel(r"$\hat P$ [" + ", ".join(units) + "]")
    ax.set_title(_title(r, f"Fig. {fig_no}: parameter estimates (dashed: true, dotted: bounds)"))
    ax.legend(loc="best", fontsize=8)
    _mark_divergence(ax, r)
    return fig


def task_space_path(r: SimulationResult, ax=None):
    """The end effector's path in the plane, X_2 against X_1 [m]: desired (dashed) and actual,
    with the start of each marked."""
    fig, ax = _fig_ax(ax, figsize=(5.5, 5))
    ax.plot(r.Xd[:, 0], r.Xd[:, 1], "k--", lw=1.2, label="desired $X_d$")
    ax.plot(r.X[:, 0], r.X[:, 1], lw=1.0, label="actual $X$")
    if len(r.t):
        ax.plot(r.Xd[0, 0], r.Xd[0, 1], "ko", ms=4, label="$X_d(0)$")
        ax.plot(r.X[0, 0], r.X[0, 1], "o", color="C0", ms=4, label="$X(0)$")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("$X_1$ [m]")
    ax.set_ylabel("$X_2$ [m]")
    ax.set_title(_title(r, "task-space path"))
    ax.legend(loc="best", fontsize=8)
    return fig


def task_space_paths(results: Sequence[SimulationResult]):
    """The X-Y paths of several runs, one panel each (desired dashed, actual solid) [m]."""
    n = len(results)
    cols = min(3, max(n, 1))
    rows = -(-n // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 4.0 * rows), squeeze=False)
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.08, top=0.9, hspace=0.35, wspace=0.3)
    for ax, r in zip(axes.ravel(), results):
        task_space_path(r, ax)
        ax.set_title(_label(r), fontsize=10)
        ax.legend(fontsize=7, loc="best")
    for ax in axes.ravel()[n:]:
        ax.set_visible(False)
    fig.suptitle("task-space paths: desired (dashed) and actual")
    return fig


def error_norm(r: SimulationResult, ax=None, band_mm: float = 1.0):
    """|e| = |Xd - X| in mm on a log scale, with the claim's 1 mm line."""
    fig, ax = _fig_ax(ax)
    _line(ax, r.t, np.maximum(np.linalg.norm(r.e_mm, axis=1), _FLOOR_MM), semilogy=True, lw=1.0, label="$|e|$")
    ax.axhline(band_mm, color="green", ls="--", lw=1, label=f"claim: {band_mm:g} mm after 1 s")
    ax.axvline(1.0, color="grey", ls=":", lw=1)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("$|e|$ [mm] (log scale)")
    ax.set_title(_title(r, "task error norm"))
    ax.legend(loc="best", fontsize=8)
    _mark_divergence(ax, r)
    return fig


def overview(r: SimulationResult):
    """The eight paper figures on one 4x2 page."""
    fig, axes = plt.subplots(4, 2, figsize=(12, 13))
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.04, top=0.97, hspace=0.42, wspace=0.2)  # fixed: fast
    desired_path(r, 0, axes[0, 0])
    desired_path(r, 1, axes[0, 1])
    tracking_error(r, 0, axes[1, 0])
    tracking_error(r, 1, axes[1, 1])
    joint_torque(r, 0, axes[2, 0])
    joint_torque(r, 1, axes[2, 1])
    parameter_estimates(r, [0, 1, 2], axes[3, 0], 7)
    parameter_estimates(r, [3, 4], axes[3, 1], 8)
    return fig


def _label(r: SimulationResult) -> str:
    from .scenarios import SCENARIO_LABELS

    return SCENARIO_LABELS.get(r.name, r.name)


def compare(results: Sequence[SimulationResult], band_mm: float = 1.0, log_scale: bool = True):
    """Overlay of several results: |e| per axis (mm, log scale) and torques; runs are named
    in words (``rac.scenarios.SCENARIO_LABELS``)."""
    fig, axes = plt.subplots(2, 2, figsize=(12, 7), constrained_layout=True)
    for r in results:
        for a in range(2):
            err = np.abs(r.e_mm[:, a])
            _line(axes[0, a], r.t, np.maximum(err, _FLOOR_MM) if log_scale else r.e_mm[:, a], lw=0.9, label=_label(r))
            _line(axes[1, a], r.t, r.tau[:, a], lw=0.6, label=_label(r))
    finite = [r for r in results if not r.diverged and len(r.t)]
    if finite and len(finite) < len(results):
        # keep the bounded runs readable: a diverged run's torque goes off scale
        lim = 1.15 * max(float(np.abs(r.tau).max()) for r in finite)
        for a in range(2):
            axes[1, a].set_ylim(-lim, lim)
            axes[1, a].set_title("diverged runs clipped", fontsize=8)
    for a in range(2):
        ax = axes[0, a]
        if log_scale:
            ax.set_yscale("log")
            _plain_log_ticks(ax)
            ax.axhline(band_mm, color="green", ls="--", lw=1, label=f"claim: {band_mm:g} mm")
        ax.axvline(1.0, color="grey", ls=":", lw=1)
        ax.set_ylabel(f"$|e_{a + 1}|$ [mm]" + (" (log scale)" if log_scale else ""))
        ax.set_xlabel("t [s]")
        ax.legend(fontsize=8)
        axes[1, a].set_ylabel(rf"$\tau_{a + 1}$ [N m]")
        axes[1, a].set_xlabel("t [s]")
    fig.suptitle("Comparison of runs")
    return fig


def _fig_ax(ax, figsize=(7, 3.6)):
    if ax is None:
        fig, ax = plt.subplots(figsize=figsize, constrained_layout=True)
        return fig, ax
    return ax.figure, ax


#: Figure sets of `save_paper_figures`: ``"summary"`` (the default of ``rac report``:
#: the overview page) or ``"all"`` (also each of the paper's Figs 1-8 and the X-Y path).
FIGURE_SETS = ("summary", "all")


def save_paper_figures(r: SimulationResult, out_dir, prefix: str = "", dpi: int = 110,
                       which: str = "all") -> list[Path]:
    """Write the run's figures as PNG files into ``out_dir``; return their paths.

    ``which="all"``: fig1..fig8 (the paper's figures), the X-Y path and the overview page;
    ``which="summary"``: the overview page only.
    """
    if which not in FIGURE_SETS:
        raise ValueError(f"which must be one of {', '.join(FIGURE_SETS)}, got {which!r}")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    makers = [
        ("fig1_desired_path_x", lambda: desired_path(r, 0)),
        ("fig2_desired_path_y", lambda: desired_path(r, 1)),
        ("fig3_error_x", lambda: tracking_error(r, 0)),
        ("fig4_error_y", lambda: tracking_error(r, 1)),
        ("fig5_torque_1", lambda: joint_torque(r, 0)),
        ("fig6_torque_2", lambda: joint_torque(r, 1)),
        ("fig7_estimates_inertial", lambda: parameter_estimates(r, [0, 1, 2], fig_no=7)),
        ("fig8_estimates_gravity", lambda: parameter_estimates(r, [3, 4], fig_no=8)),
        ("path_xy", lambda: task_space_path(r)),
    ] if which == "all" else []
    makers += [("overview", lambda: overview(r))]
    paths = []
    for stem, make in makers:
        fig = make()
        p = out / f"{prefix}{stem}.png"
        fig.savefig(p, dpi=dpi)
        plt.close(fig)
        paths.append(p)
    return paths


def _figures_job(args):
    kind, payload = args
    if kind == "paper":
        r, out_dir, prefix, which = payload
        return save_paper_figures(r, out_dir, prefix=prefix, which=which)
    results, path = payload
    if kind == "paths":
        fig = task_space_paths(results)
        p = Path(path)
        p.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(p, dpi=110)
        plt.close(fig)
        return [p]
    return [save_comparison(results, path)]


def save_many(jobs, workers: int | None = None) -> list[Path]:
    """Draw figure jobs in a process pool (matplotlib is single-threaded).

    ``jobs``: ``("paper", (result, out_dir, prefix, which))``, ``("comparison", (results,
    path))`` or ``("paths", (results, path))`` tuples. ``workers`` defaults to the number of CPUs (at most the number of
    jobs); 1 draws in this process.
    """
    jobs = list(jobs)
    workers = min(workers or os.cpu_count() or 1, len(jobs))
    if workers <= 1:
        return [p for job in jobs for p in _figures_job(job)]
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    import threading

    # fork is fast (no re-import of matplotlib) and safe while this process runs one thread
    method = "fork" if "fork" in mp.get_all_start_methods() and threading.active_count() == 1 else "spawn"
    ctx = mp.get_context(method)
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx)
    try:
        out = [p for paths in pool.map(_figures_job, jobs) for p in paths]
    except KeyboardInterrupt:
        # Ctrl-C: the jobs not started are dropped and the workers ended now, not after every
        # queued figure is drawn (8 s for 40 jobs before: scripts/interrupt_latency.py)
        procs = list((getattr(pool, "_processes", None) or {}).values())
        pool.shutdown(wait=False, cancel_futures=True)
        for proc in procs:
            proc.terminate()
        for proc in procs:
            proc.join(1.0)
        raise
    except BaseException:
        pool.shutdown(wait=True)  # as the former `with` block: the other jobs run, then the error
        raise
    pool.shutdown()
    return out


def save_comparison(results: Sequence[SimulationResult], path, dpi: int = 110) -> Path:
    """Write the overlay of `compare` to ``path``."""
    fig = compare(results)
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(p, dpi=dpi)
    plt.close(fig)
    return p
