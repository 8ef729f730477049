"""Tip drop and recovery time for sensor dropouts under each fault policy (docs/faults.md).

    python scripts/dropout_table.py [--scenario tuned] [--start 3] [--after 5] [--damping D]

For each policy (nominal_gravity = rac before issue 13, gravity, hold) and each dropout
length (10, 100, 500 ms) the scenario runs with SensorModel.dropout_start = start and
dropout_duration = length, once with only the task-space sensor lost (X, X_dot NaN: the
encoders still work, so -D qd damps) and once with every measurement lost (q, qd too).

    fall [mm]      max over the dropout of X_y(start) - X_y(t): how far the tip falls
                   from where it was when the sensor was lost
    drop [mm]      max over t >= start of (Xd_y - X_y): how far the tip falls below
                   the moving reference, recovery included (max |e| in brackets)
    recovery [s]   from the end of the dropout to the first sample after which both
                   |e_x|, |e_y| < 1 mm until the end of the run ("never" if they do not)
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

import rac
from rac import _core

POLICIES = ("nominal_gravity", "gravity", "hold")
LENGTHS_MS = (10, 100, 500)


def run(scenario: str, policy: str, length_ms: float, joints: bool, start: float, after: float,
        damping: float | None):
    sc = rac.scenario(scenario)
    sc.duration = start + length_ms / 1e3 + after
    sc.controller.fault_policy = policy
    if damping is not None:
        sc.controller.fault_damping = damping
    sc.sensor.dropout_start = start
    sc.sensor.dropout_duration = length_ms / 1e3
    sc.sensor.dropout_joints = joints
    d = _core.simulate(sc)
    t, e, X = d["t"], 1e3 * d["e"], 1e3 * d["X"]
    w = t >= start
    k0 = int(np.searchsorted(t, start))
    dw = (t >= start) & (t < start + length_ms / 1e3 + 1e-9)
    fall = float(np.max(X[k0, 1] - X[dw, 1]))
    drop = float(np.max(e[w, 1]))  # e = Xd - X: positive e_y = tip below the reference
    emax = float(np.max(np.hypot(e[w, 0], e[w, 1])))
    end = start + length_ms / 1e3
    over = np.nonzero((np.abs(e[:, 0]) >= 1.0) | (np.abs(e[:, 1]) >= 1.0))[0]
    if d["diverged"]:
        rec = "diverged"
    elif len(over) == 0 or t[over[-1]] < end:
        rec = "0"
    elif over[-1] == len(t) - 1:
        rec = "never"
    else:
        rec = f"{max(0.0, t[over[-1] + 1] - end):.3f}"
    return fall, drop, emax, rec


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenario", default="tuned")
    ap.add_argument("--start", type=float, default=3.0, help="dropout start [s] (default 3)")
    ap.add_argument("--after", type=float, default=5.0, help="seconds run after the dropout (default 5)")
    ap.add_argument("--damping", type=float, default=None, help="override ControllerConfig.fault_damping [N m s/rad]")
    a = ap.parse_args(argv)
    cfg = rac.scenario(a.scenario).controller
    D = a.damping if a.damping is not None else list(np.asarray(cfg.fault_damping))
    print(f"scenario {a.scenario}, dropout at {a.start:g} s, fault_damping {D}, fault_hold_time "
          f"{cfg.fault_hold_time:g} s")
    for joints, title in ((False, "task-space sensor lost (X, X_dot NaN; q, qd valid)"),
                          (True, "every measurement lost (X, X_dot, q, qd NaN)")):
        print(f"\n{title}\n")
        print("| policy | " + " | ".join(f"{ms} ms: fall [mm] | drop [mm] (max abs e) | recovery [s]"
                                         for ms in LENGTHS_MS) + " |")
        print("|---|" + "---|---|---|" * len(LENGTHS_MS))
        for pol in POLICIES:
            cells = []
            for ms in LENGTHS_MS:
                fall, drop, emax, rec = run(a.scenario, pol, ms, joints, a.start, a.after, a.damping)
                cells += [f"{fall:.1f}", f"{drop:.1f} ({emax:.1f})", rec]
            print(f"| {pol} | " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
