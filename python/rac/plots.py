"""Figures of a closed-loop result: the paper's Figs 1-8, an overview and overlays.

All functions take :class:`rac.SimulationResult` objects and return matplotlib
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
    ax.plot(r.t, r.Xd[:, axis], "k--", lw=1.2, label=f"$X_{{d{axis + 1}}}$ desired")
    ax.plot(r.t, r.X[:, axis], lw=1.0, label=f"$X_{axis + 1}$ actual")
    ax.set_xlabel("t [s]")
    ax.set_ylabel(f"$X_{axis + 1}$ [m]")
    ax.set_title(_title(r, f"Fig. {axis + 1}: desired path $X_{{d{axis + 1}}}$"))
    ax.legend(loc="best", fontsize=8)
    _mark_divergence(ax, r)
    return fig


def tracking_error(r: SimulationResult, axis: int, ax=None, band_mm: float = 1.0):
    """Figs 3-4: tracking error e(axis) = Xd - X in mm, with the +-1 mm band."""
    fig, ax = _fig_ax(ax)
    ax.plot(r.t, r.e_mm[:, axis], lw=1.0)
    ax.axhspan(-band_mm, band_mm, color="green", alpha=0.12, label=f"±{band_mm:g} mm")
    ax.axvline(1.0, color="grey", ls=":", lw=1)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(f"$e_{axis + 1}$ [mm]")
    ax.set_title(_title(r, f"Fig. {axis + 3}: tracking error $X_{{d{axis + 1}}} - X_{axis + 1}$"))
    ax.legend(loc="best", fontsize=8)
    _mark_divergence(ax, r)
    return fig


def joint_torque(r: SimulationResult, joint: int, ax=None):
    """Figs 5-6: input torque of one joint [N m]."""
    fig, ax = _fig_ax(ax)
    ax.plot(r.t, r.tau[:, joint], lw=0.8)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(rf"$\tau_{joint + 1}$ [N m]")
    ax.set_title(_title(r, f"Fig. {joint + 5}: input torque of joint {joint + 1}"))
    _mark_divergence(ax, r)
    return fig


def parameter_estimates(r: SimulationResult, which: Sequence[int], ax=None, fig_no: int = 7):
    """Figs 7-8: parameter estimates P_hat[which], true P dashed."""
    fig, ax = _fig_ax(ax)
    for i in which:
        line, = ax.plot(r.t, r.P_hat[:, i], lw=1.0, label=_P_LABELS[i])
        if r.P_true is not None:
            ax.axhline(r.P_true[i], color=line.get_color(), ls="--", lw=0.8)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(r"$\hat P$")
    ax.set_title(_title(r, f"Fig. {fig_no}: parameter estimates (dashed: true P)"))
    ax.legend(loc="best", fontsize=8)
    _mark_divergence(ax, r)
    return fig


def overview(r: SimulationResult):
    """The eight paper figures on one 4x2 page."""
    fig, axes = plt.subplots(4, 2, figsize=(12, 13), constrained_layout=True)
    desired_path(r, 0, axes[0, 0])
    desired_path(r, 1, axes[0, 1])
    tracking_error(r, 0, axes[1, 0])
    tracking_error(r, 1, axes[1, 1])
    joint_torque(r, 0, axes[2, 0])
    joint_torque(r, 1, axes[2, 1])
    parameter_estimates(r, [0, 1, 2], axes[3, 0], 7)
    parameter_estimates(r, [3, 4], axes[3, 1], 8)
    return fig


def compare(results: Sequence[SimulationResult], band_mm: float = 1.0, log_scale: bool = True):
    """Overlay of several results: |e| per axis (mm, log scale) and torques."""
    fig, axes = plt.subplots(2, 2, figsize=(12, 7), constrained_layout=True)
    for r in results:
        for a in range(2):
            err = np.abs(r.e_mm[:, a])
            axes[0, a].plot(r.t, np.maximum(err, 1e-6) if log_scale else r.e_mm[:, a], lw=0.9, label=r.name)
            axes[1, a].plot(r.t, r.tau[:, a], lw=0.6, label=r.name)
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
            ax.axhline(band_mm, color="green", ls="--", lw=1, label=f"{band_mm:g} mm")
        ax.axvline(1.0, color="grey", ls=":", lw=1)
        ax.set_ylabel(f"|e_{a + 1}| [mm]")
        ax.set_xlabel("t [s]")
        ax.legend(fontsize=8)
        axes[1, a].set_ylabel(rf"$\tau_{a + 1}$ [N m]")
        axes[1, a].set_xlabel("t [s]")
    fig.suptitle("Comparison of runs")
    return fig


def _fig_ax(ax):
    if ax is None:
        fig, ax = plt.subplots(figsize=(7, 3.6), constrained_layout=True)
        return fig, ax
    return ax.figure, ax


def save_paper_figures(r: SimulationResult, out_dir, prefix: str = "", dpi: int = 110) -> list[Path]:
    """Write fig1..fig8 and the overview as PNG files into ``out_dir``; return their paths."""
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
        ("overview", lambda: overview(r)),
    ]
    paths = []
    for stem, make in makers:
        fig = make()
        p = out / f"{prefix}{stem}.png"
        fig.savefig(p, dpi=dpi)
        plt.close(fig)
        paths.append(p)
    return paths


def save_comparison(results: Sequence[SimulationResult], path, dpi: int = 110) -> Path:
    """Write the overlay of :func:`compare` to ``path``."""
    fig = compare(results)
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(p, dpi=dpi)
    plt.close(fig)
    return p
