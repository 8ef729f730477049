"""Figures of the task-space scenarios (needs matplotlib): the 3-D path desired and
actual, position and orientation errors (log scale), torques against the URDF effort
limits, and the payload estimate (mass, centre of mass) against the truth."""

from __future__ import annotations

from pathlib import Path
from typing import List

import numpy as np

__all__ = ["save_task_figures", "error_figure"]


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_task_figures(r, outdir) -> List[Path]:
    """Write ``<name>_path.png``, ``_errors.png``, ``_torques.png`` and ``_payload.png`` (or, when
    every link's parameters are the unknown, ``_parameters.png``: :func:`base_parameter_figure`);
    return the paths."""
    plt = _plt()
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    files = []
    t = r.t

    fig = plt.figure(figsize=(6, 5))
    ax = fig.add_subplot(111, projection="3d")
    ax.plot(*r.p_d.T, "k--", lw=1, label="desired")
    ax.plot(*r.p.T, "C0", lw=1, label="actual")
    ax.set_xlabel("x [m]"), ax.set_ylabel("y [m]"), ax.set_zlabel("z [m]")
    ax.legend()
    ax.set_title(f"{r.name}: tip path")
    files.append(out / f"{r.name}_path.png")
    fig.savefig(files[-1], dpi=110, bbox_inches="tight")
    plt.close(fig)

    fig = error_figure(r)
    files.append(out / f"{r.name}_errors.png")
    fig.savefig(files[-1], dpi=110, bbox_inches="tight")
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7, 4))
    for i in range(r.tau.shape[1]):
        ax.plot(t, r.tau[:, i] / r.effort[i], lw=0.8, label=f"joint {i + 1} ({r.effort[i]:g} N m)")
    ax.axhline(1.0, color="r", ls=":"), ax.axhline(-1.0, color="r", ls=":")
    ax.set_ylabel("tau / effort limit")
    ax.set_xlabel("t [s]")
    ax.legend(fontsize=7, ncol=2)
    ax.set_title(f"{r.name}: torques against the URDF effort limits")
    files.append(out / f"{r.name}_torques.png")
    fig.savefig(files[-1], dpi=110, bbox_inches="tight")
    plt.close(fig)

    if getattr(r, "meta", {}).get("unknown") == "all_links" and isinstance(r.meta.get("scenario"), dict):
        fig = base_parameter_figure(r)
        files.append(out / f"{r.name}_parameters.png")
        fig.savefig(files[-1], dpi=110, bbox_inches="tight")
        plt.close(fig)
        return files

    fig, axs = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    identified = len(getattr(r, "payload_id", ())) == len(t)
    if identified:
        axs[0].plot(t, r.payload_id[:, 0], "C3", lw=1.5, label="load identifier (payload)")
        for te in r.load_events:
            axs[0].axvline(te, color="C3", ls=":", lw=0.8)
    axs[0].plot(t, r.P_hat[:, 0], "C0", lw=1.0, alpha=0.7,
                label="control law's tip block (payload + arm error)")
    m_true = np.where(t >= r.payload_time, r.payload_true[0], 0.0) if r.payload_time >= 0 else 0 * t
    axs[0].plot(t, m_true, "k--", label="truth")
    axs[0].set_ylabel("payload mass [kg]")
    axs[0].legend(fontsize=7)
    com = r.identified_payload_com if identified else r.payload_com
    c_true = r.payload_true[1:4] / r.payload_true[0] if r.payload_true[0] > 0 else np.zeros(3)
    src = "load identifier" if identified else "control law"
    for i, lab in enumerate("xyz"):
        axs[1].plot(t, 100 * com[:, i], f"C{i}", label=f"$c_{lab}$ ({src})")
        axs[1].axhline(100 * c_true[i], color=f"C{i}", ls="--", lw=0.8)
    axs[1].set_ylabel("payload CoM, tip frame [cm]")
    axs[1].set_xlabel("t [s]")
    axs[1].legend(fontsize=7)
    axs[0].set_title(f"{r.name}: payload estimates vs truth (dashed)")
    files.append(out / f"{r.name}_payload.png")
    fig.savefig(files[-1], dpi=110, bbox_inches="tight")
    plt.close(fig)
    return files


def base_parameter_errors(r, every: int = 1):
    """(t, relative error) of the base parameters (rac.Arm.base_parameters) of the nominal
    model plus P_hat against the true arm's, for a run whose unknown is every link's
    parameters: error[k, i] = |b_hat_i(t_k) - b_i| / |b_i|, t every ``every``-th sample."""
    from .arm_scenario import ArmScenario

    sc = ArmScenario.from_dict(r.meta["scenario"])
    arm = sc.arm
    nominal = sc.nominal_parameters()
    bp = arm.base_parameters()
    truth = bp.to_base(arm.parameters())
    ks = np.arange(0, len(r.t), max(1, int(every)))
    if ks[-1] != len(r.t) - 1:
        ks = np.append(ks, len(r.t) - 1)
    est = np.array([bp.to_base(nominal + r.P_hat[k]) for k in ks])
    return r.t[ks], np.abs(est - truth) / np.abs(truth)


def base_parameter_figure(r):
    """Each base parameter's relative error over the run (log scale) with the 10 % line;
    the title counts those within 10 % at the end. Returns the matplotlib figure."""
    plt = _plt()
    t, err = base_parameter_errors(r, every=max(1, len(r.t) // 600))
    fig, ax = plt.subplots(figsize=(7, 4.5))
    final = err[-1]
    worst = np.argsort(final)[-3:]
    for i in range(err.shape[1]):
        if i not in worst:
            ax.semilogy(t, np.maximum(err[:, i], 1e-6), color="0.6", lw=0.6)
    for j, i in enumerate(worst):
        ax.semilogy(t, np.maximum(err[:, i], 1e-6), color=f"C{j}", lw=1.2, label=f"base {i} ({100 * final[i]:.1f} % at the end)")
    ax.axhline(0.1, color="r", ls=":", lw=1, label="10 %")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("|b_hat - b| / |b|")
    ax.legend(fontsize=7, loc="upper right")
    ax.set_title(f"{r.name}: {int(np.sum(final <= 0.1))} of {len(final)} base parameters within 10 % at "
                 f"{t[-1]:g} s")
    return fig


def error_figure(r):
    """|e_p| [mm] (and |e_o| [deg] for a pose task) on a log scale, the bounds of the claim
    and the payload event; returns the matplotlib figure."""
    plt = _plt()
    t = r.t
    fig, axs = plt.subplots(2 if np.any(r.e_o) else 1, 1, figsize=(7, 5), sharex=True, squeeze=False)
    e = 1e3 * np.linalg.norm(r.e_p, axis=1)
    axs[0, 0].semilogy(t, np.maximum(e, 1e-6), "C0")
    axs[0, 0].axhline(1.0, color="r", ls=":", lw=1, label="1 mm")
    if r.payload_time > 0:  # attached at t = 0: part of the plant from the start, no event
        axs[0, 0].axvline(r.payload_time, color="k", ls="--", lw=0.8, label="payload attached")
    axs[0, 0].set_ylabel("|e_p| [mm]")
    axs[0, 0].legend(loc="upper right")
    if axs.shape[0] > 1:
        eo = np.degrees(np.linalg.norm(r.e_o, axis=1))
        axs[1, 0].semilogy(t, np.maximum(eo, 1e-6), "C1")
        axs[1, 0].axhline(0.1, color="r", ls=":", lw=1, label="0.1 deg")
        axs[1, 0].set_ylabel("|e_o| [deg]")
        axs[1, 0].legend(loc="upper right")
    axs[-1, 0].set_xlabel("t [s]")
    axs[0, 0].set_title(f"{r.name}: task errors")
    return fig
