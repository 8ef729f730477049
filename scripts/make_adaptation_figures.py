"""Figures of docs/adaptation.md (docs/figures/adaptation_*.png) and the numbers quoted there.

Usage: python scripts/make_adaptation_figures.py [--out docs/figures]
Prints the measured figures (one line per run) so the doc can quote them.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

import rac
from rac import study

NAMES = ["P1 = l2^2 m2", "P2 = l1 l2 m2", "P3 = l1^2 (m1+m2)", "P4 = m2 l2 g", "P5 = (m1+m2) l1 g"]


def plot_P_hat(results, out, title):
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(5, 1, figsize=(8, 10), sharex=True)
    c = rac.scenario("tuned").controller
    lo, hi = np.asarray(c.P_min), np.asarray(c.P_max)
    for i, ax in enumerate(axes):
        ax.axhspan(lo[i], hi[i], color="0.92", label="prior bounds" if i == 0 else None)
        ax.axhline(lo[i], color="0.5", lw=0.8)
        ax.axhline(hi[i], color="0.5", lw=0.8)
        for label, r in results.items():
            ax.plot(r.t, r.P_hat[:, i], lw=1.2, label=label if i == 0 else None)
        ax.axhline(results[next(iter(results))].P_true[i], color="k", ls="--", lw=1.0, label="true P" if i == 0 else None)
        ax.set_ylabel(NAMES[i], fontsize=8)
        span = hi[i] - lo[i]
        ax.set_ylim(lo[i] - 0.05 * span, hi[i] + 0.05 * span)
    axes[0].legend(fontsize=7, loc="upper right", ncol=2)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def plot_P_hat_zoom(results, out, title):
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(5, 1, figsize=(8, 9), sharex=True)
    for i, ax in enumerate(axes):
        P = results[next(iter(results))].P_true[i]
        for label, r in results.items():
            ax.plot(r.t, r.P_hat[:, i], lw=1.2, label=label if i == 0 else None)
        ax.axhline(P, color="k", ls="--", lw=1.0, label="true P" if i == 0 else None)
        ax.axhspan(0.9 * P, 1.1 * P, color="0.9", label="+-10 %" if i == 0 else None)
        ax.set_ylim(-0.2 * abs(P), 2.0 * abs(P))
        ax.set_ylabel(NAMES[i], fontsize=8)
    axes[0].legend(fontsize=7, loc="upper right", ncol=2)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def plot_delay(new, old, out):
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    for ax, (label, r) in zip(axes, [("tuned (K_eff = (225, 175))", new), ("pre-issue-11 tuned (K_eff = (450, 350))", old)]):
        w = (r.t >= 5.0) & (r.t <= 5.1)
        ax.plot(r.t[w], r.tau[w, 0], lw=1, label="tau1")
        ax.plot(r.t[w], r.tau[w, 1], lw=1, label="tau2")
        s = r.summary()
        ax.set_title(f"{label}, two-sample delay: chattering {max(s.chattering_Nm):.3g} N m/sample", fontsize=9)
        ax.set_ylabel("tau [N m]")
        ax.legend(fontsize=7)
    axes[-1].set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def plot_directions(runs, out):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 4))
    for a, r in runs:
        ax.semilogy(r.t, 1e3 * np.linalg.norm(r.e, axis=1), lw=0.8)
    ax.axhline(1.0, color="k", ls="--", lw=1)
    ax.axvline(1.0, color="0.5", ls=":", lw=1)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("|e| [mm]")
    ax.set_title("tuned from e(0) = 50 mm in 16 directions", fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--out", default="docs/figures")
    args = p.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    def line(name, r):
        s = r.summary()
        late = r.t >= 1.0
        proj = float(np.mean((r.status[late] & rac.status.PROJECTED) != 0))
        err = study.parameter_errors(r)
        print(f"{name:28s} settle {s.settle_time_s:.3f} s  max|e|(t>=1) {max(s.max_error_mm):.3f} mm  "
              f"peak {max(s.peak_tau_Nm):.1f} N m  chat {max(s.chattering_Nm):.4f}  proj {100 * proj:.1f} %  "
              f"max |dP|/P {100 * err.max():.1f} %  gram cond {study.excitation(r).condition:.3g}")

    tuned = rac.simulate("tuned")
    sc = rac.scenario("tuned")
    sc.controller.projection = False
    noproj = rac.simulate(sc, name="tuned, no projection")
    grad = rac.simulate(study.estimator_scenario("gradient"), name="gradient")
    old = rac.simulate(study.estimator_scenario("old_tuned"), name="old tuned")
    for n, r in [("tuned", tuned), ("tuned, no projection", noproj), ("gradient (priors)", grad), ("old tuned", old)]:
        line(n, r)
    plot_P_hat({"tuned (composite)": tuned, "gradient, same priors": grad, "pre-issue-11 tuned": old},
               out / "adaptation_tuned_P_hat.png", "P_hat on the circle (tuned), with the prior bounds")

    ident = rac.simulate("identify")
    grad_id = rac.simulate(study.estimator_scenario("gradient", "identify"), name="gradient on identify")
    const_id = rac.simulate(study.estimator_scenario("composite_constant", "identify"), name="composite, constant gain")
    for n, r in [("identify (composite, BGF)", ident), ("identify, composite const", const_id),
                 ("identify, gradient", grad_id)]:
        line(n, r)
    plot_P_hat_zoom({"composite, bounded-gain forgetting": ident, "composite, constant gain": const_id,
                     "gradient": grad_id}, out / "adaptation_identify_P_hat.png",
                    "P_hat on the exciting path (identify)")
    plot_P_hat({"composite (identify)": ident}, out / "adaptation_identify_bounds.png",
               "P_hat on the exciting path, with the prior bounds")

    d_new = rac.simulate("tuned_delay")
    d_old = rac.simulate(rac.scenarios.with_delay(study.estimator_scenario("old_tuned"), 2), name="old tuned, delay 2")
    line("tuned, delay 2", d_new)
    line("old tuned, delay 2", d_old)
    plot_delay(d_new, d_old, out / "adaptation_delay.png")
    line("tuned_noise", rac.simulate("tuned_noise"))

    runs = []
    for k in range(16):
        a = 2 * math.pi * k / 16
        s16 = rac.scenarios.with_path(rac.scenario("tuned"), rac.scenario("tuned").path,
                                      e0=0.05 * np.array([math.cos(a), math.sin(a)]))
        r = rac.simulate(s16, name=f"dir {k}")
        runs.append((a, r))
    st = [r.summary().settle_time_s for _, r in runs]
    em = [max(r.summary().max_error_mm) for _, r in runs]
    print(f"16 directions: settle {min(st):.3f}-{max(st):.3f} s, max|e|(t>=1) <= {max(em):.3f} mm")
    plot_directions(runs, out / "adaptation_directions.png")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
