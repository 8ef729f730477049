"""Figures of the study, with readable axis labels, legends and titles (issue 11):
laws and conditions by name (:data:`~rac.study.LAW_LABELS`,
:data:`~rac.study.CONDITION_LABELS`), quantities with their units."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from .conditions import condition_label
from .laws import LAWS, law_label

#: Readable names of the noise-remedy families (the swept value in brackets).
FAMILY_LABELS: dict[str, str] = {
    "boundary_layer": "wider boundary layer (eps [rad/s])",
    "alpha": "lower alpha (alpha [1/s])",
    "low_pass": "low-pass on X (T [s])",
    "alpha_beta": "alpha-beta tracker on X (gain a)",
    "complementary": "complementary filter, low-pass residual (T [s])",
    "complementary_ab": "complementary filter, alpha-beta residual (gain a)",
    "noise-free": "no noise (reference)",
}


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path) -> Path:
    if fig._suptitle is not None:  # keep the figure title clear of the panel titles
        fig.tight_layout(rect=(0, 0, 1, 1 - 0.45 / fig.get_figheight()))
    else:
        fig.tight_layout()
    fig.savefig(path, dpi=110)
    import matplotlib.pyplot as plt

    plt.close(fig)
    return Path(path)


def _position_error_mm(r) -> np.ndarray:
    """|e| [mm] per sample of a two-link SimulationResult or a TaskResult."""
    if hasattr(r, "e_mm"):
        return np.linalg.norm(np.asarray(r.e_mm), axis=1)
    return 1e3 * np.linalg.norm(np.asarray(r.e_p), axis=1)


def _scenario_of(results: Mapping) -> str | None:
    for r in results.values():
        name = getattr(r, "name", "")
        return str(name).split(" ")[0] if hasattr(r, "e_p") else None
    return None


def plot_error_overlays(results: Mapping, path, conditions: Sequence[str] | None = None,
                        orientation: bool = False, bound: float | None = None) -> Path:
    """Tracking error against time, one panel per condition, one line per law (log scale).

    ``results`` maps (condition, law) to a two-link ``SimulationResult`` or a task
    scenario's ``TaskResult``. ``orientation``: plot |e_o| [deg] of a pose task instead
    of |e_p| [mm]. The dashed line is the claim's bound (1 mm, 0.1 deg by default); on
    a task scenario the grey band is the 0.5 s after the payload event, excluded from
    the claim's maximum.
    """
    plt = _plt()
    conds = list(conditions or dict.fromkeys(c for c, _ in results))
    ncol = min(3, len(conds))
    nrow = math.ceil(len(conds) / ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(5 * ncol, 3.4 * nrow + 0.6), squeeze=False, sharey=True)
    if bound is None:
        bound = 0.1 if orientation else 1.0
    for ax, cond in zip(axes.flat, conds):
        band = None
        for law in LAWS:
            r = results.get((cond, law))
            if r is None:
                continue
            if orientation:
                y = np.degrees(np.linalg.norm(np.asarray(r.e_o), axis=1))
                floor = 1e-5
            else:
                y = _position_error_mm(r)
                floor = 1e-4
            ax.semilogy(r.t, np.maximum(y, floor), lw=0.9, label=law_label(law))
            te = getattr(r, "payload_time", -1.0) if hasattr(r, "e_p") else -1.0
            if te is not None and te > 0 and te <= r.t[-1]:
                band = te
        if band is not None:
            ax.axvspan(band, band + 0.5, color="0.85", zorder=0, label="0.5 s after the payload event")
        ax.axhline(bound, color="k", lw=0.6, ls="--", label=f"claim: {bound:g} {'deg' if orientation else 'mm'}")
        ax.set_title(condition_label(cond), fontsize=9)
        ax.set_xlabel("time t [s]")
        ax.grid(True, which="both", alpha=0.3)
    for ax in axes[:, 0]:
        ax.set_ylabel("orientation error |e_o| [deg]" if orientation else "position error |e| [mm]")
    for ax in list(axes.flat)[len(conds):]:
        ax.set_visible(False)
    axes.flat[0].legend(fontsize=7)
    scen = _scenario_of(results)
    what = "orientation error" if orientation else "tracking error"
    fig.suptitle(f"{what} of the five controllers" + (f" on {scen}" if scen else "") + ", per condition",
                 fontsize=11)
    return _save(fig, path)


def plot_box_rms(df, path) -> Path:
    """Box plots of the RMS error after settling per law, one group per condition."""
    plt = _plt()
    conds = list(dict.fromkeys(df["condition"]))
    fig, ax = plt.subplots(figsize=(max(8, 1.6 * len(conds)), 4.8))
    width = 0.8 / len(LAWS)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for j, law in enumerate(LAWS):
        data, pos = [], []
        for i, c in enumerate(conds):
            v = df[(df["condition"] == c) & (df["law"] == law)]["rms_error_mm"].to_numpy(dtype=float)
            v = v[np.isfinite(v)]
            if v.size:
                data.append(v)
                pos.append(i + (j - 2) * width)
        if data:
            bp = ax.boxplot(data, positions=pos, widths=width * 0.9, patch_artist=True, showfliers=True,
                            flierprops={"markersize": 2})
            for b in bp["boxes"]:
                b.set_facecolor(colors[j % len(colors)])
            ax.plot([], [], "s", color=colors[j % len(colors)], label=law_label(law))
    ax.set_yscale("log")
    ax.axhline(1.0, color="k", lw=0.6, ls="--", label="1 mm")
    ax.set_xticks(range(len(conds)))
    ax.set_xticklabels([condition_label(c) for c in conds], rotation=20, fontsize=8, ha="right")
    task = "torque_ratio" in df
    ax.set_ylabel("RMS position error from 1 s [mm]" if not task else
                  "RMS position error from 1 s,\noutside the 0.5 s after the payload event [mm]")
    ax.set_xlabel("condition")
    scen = f" on {df['scenario'].iloc[0]}" if "scenario" in df and len(df) else ""
    ax.set_title(f"RMS tracking error over {df.groupby(['condition', 'law']).size().max()} random plants "
                 f"per condition{scen}", fontsize=10)
    ax.legend(fontsize=8, ncol=3)
    ax.grid(True, axis="y", which="both", alpha=0.3)
    return _save(fig, path)


def plot_success(summary_df, path, title: str | None = None) -> Path:
    """Success rate (runs meeting the claim) per law, one group of bars per condition."""
    plt = _plt()
    conds = list(dict.fromkeys(summary_df["condition"]))
    fig, ax = plt.subplots(figsize=(max(8, 1.6 * len(conds)), 4.4))
    width = 0.8 / len(LAWS)
    for j, law in enumerate(LAWS):
        sub = summary_df[summary_df["law"] == law].set_index("condition")
        vals = [float(sub["success_rate"].get(c, np.nan)) for c in conds]
        ax.bar(np.arange(len(conds)) + (j - 2) * width, vals, width, label=law_label(law))
    ax.set_xticks(range(len(conds)))
    ax.set_xticklabels([condition_label(c) for c in conds], rotation=20, fontsize=8, ha="right")
    ax.set_ylim(0, 1.05)
    ax.set_xlabel("condition")
    task = "torque_ratio_max" in summary_df or "torque_ratio" in summary_df
    ax.set_ylabel("fraction of runs meeting the claim" if task else "fraction of runs with |e| < 1 mm from 1 s")
    ax.set_title(title or ("success: |e_p| < 1 mm from 1 s (outside 0.5 s after the payload event), recovery "
                           "<= 0.5 s,\n|tau| <= effort, chattering <= 0.05 N m per sample (pose: |e_o| < 0.1 deg)"
                           if task else "success: both |e_i| < 1 mm from 1 s on, no divergence, no fault"),
                 fontsize=9)
    ax.legend(fontsize=8, ncol=3)
    ax.grid(True, axis="y", alpha=0.3)
    return _save(fig, path)


def plot_task_metrics(table, path, title: str | None = None) -> Path:
    """The claim's figures of a task-scenario comparison, one group of bars per
    condition, one bar per law: max position error [mm], recovery time [s], max |tau| /
    effort, chattering [N m per sample] (and max orientation error [deg] for a pose
    task), each panel with the claim's bound dashed."""
    plt = _plt()
    conds = list(dict.fromkeys(table["condition"]))
    panels = [("max_error_mm", "max position error from 1 s [mm]", 1.0, True),
              ("recovery_s", "recovery after the payload event [s]", 0.5, False),
              ("torque_ratio", "max |tau_i| / URDF effort limit", 1.0, False),
              ("chattering_Nm", "chattering: mean |tau[k] - tau[k-1]| [N m]", 0.05, True)]
    if "max_error_deg" in table and table["max_error_deg"].notna().any():
        panels.insert(1, ("max_error_deg", "max orientation error from 1 s [deg]", 0.1, True))
    if not table["recovery_s"].notna().any():
        panels = [p for p in panels if p[0] != "recovery_s"]
    fig, axes = plt.subplots(len(panels), 1, figsize=(max(8, 1.5 * len(conds)), 2.4 * len(panels) + 0.8),
                             sharex=True, squeeze=False)
    width = 0.8 / len(LAWS)
    x = np.arange(len(conds))
    for ax, (col, label, bound, log) in zip(axes[:, 0], panels):
        for j, law in enumerate(LAWS):
            sub = table[table["law"] == law].set_index("condition")
            if sub.empty:
                continue
            vals = np.array([float(sub[col].get(c, np.nan)) for c in conds])
            ax.bar(x + (j - 2) * width, vals, width, label=law_label(law))
            if col == "recovery_s" and "event" in sub:
                never = np.array([bool(sub["event"].get(c, False)) for c in conds]) & np.isnan(vals)
                ax.plot((x + (j - 2) * width)[never], np.full(never.sum(), bound), "kx", ms=5,
                        label="never back below 1 mm" if j == 0 else None)
        ax.axhline(bound, color="k", lw=0.7, ls="--")
        if log:
            ax.set_yscale("log")
        ax.set_ylabel(label, fontsize=8)
        ax.grid(True, axis="y", which="both", alpha=0.3)
    axes[-1, 0].set_xticks(x)
    axes[-1, 0].set_xticklabels([condition_label(c) for c in conds], rotation=20, fontsize=8, ha="right")
    axes[-1, 0].set_xlabel("condition (dashed: the claim's bound; recovery: x = never back below 1 mm, "
                           "no mark = never above it or no payload event)")
    axes[0, 0].legend(fontsize=7, ncol=5)
    scen = f" on {table['scenario'].iloc[0]}" if "scenario" in table else ""
    fig.suptitle(title or f"the task scenario's claim, per condition and controller{scen}", fontsize=11)
    return _save(fig, path)


def plot_tradeoff(agg, path, noise_std: float = 1e-4) -> Path:
    """RMS error against chattering, one curve per remedy family."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7.5, 5.2))
    for fam, sub in agg.groupby("family", sort=False):
        if fam == "noise-free":
            ax.plot(sub["chattering_Nm"], sub["rms_error_mm"], "k*", ms=12, label=FAMILY_LABELS[fam])
            continue
        ax.plot(sub["chattering_Nm"], sub["rms_error_mm"], "o-", label=FAMILY_LABELS.get(fam, fam))
        for _, r in sub.iterrows():
            ax.annotate(f"{r['value']:g}", (r["chattering_Nm"], r["rms_error_mm"]), fontsize=6,
                        xytext=(3, 3), textcoords="offset points")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("chattering: mean |tau[k] - tau[k-1]| [N m per sample]")
    ax.set_ylabel("RMS position error from 1 s [mm]")
    ax.set_title(f"proposed law with X noise of {noise_std * 1e3:g} mm: error against torque smoothness\n"
                 "(the number at each point is the swept value)", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    return _save(fig, path)
