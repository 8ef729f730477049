"""MuJoCo stepping the same arm (rac.mujoco.build_model(), the MJCF shipped in rac/data): RK4 at
1 kHz, plant only.

What a user would pick instead of rac's plant: ``mujoco.mj_step`` from a Python
loop, setting ``data.ctrl`` each period (no controller: a constant torque that
holds the arm near the paper's start). Also ``mujoco.rollout`` (the C++ rollout
loop, open-loop controls given up front), the fastest way MuJoCo steps from
Python. The mass matrix and bias forces (``rac.mujoco.MujocoPlant``) are compared with
rac's first.

Run ``python bench/mujoco_peer.py``.
"""

from __future__ import annotations

import time

import numpy as np


def load():
    """The arm of rac.mujoco (the package's one MJCF: Table 1 arm and friction), RK4 at 1 kHz."""
    from rac.mujoco import MujocoPlant

    plant = MujocoPlant(timestep=1e-3)
    return plant.model, plant.data


def check_mass_matrix(samples: int = 200) -> dict:
    """Max |M_mujoco - M_rac| over random configurations, and |bias - (C qd + G)|."""
    import rac
    from rac.mujoco import MujocoPlant

    plant = MujocoPlant(timestep=1e-3)
    th = rac.theta(rac.table1_arm())
    rng = np.random.default_rng(1)
    dM = dh = 0.0
    for _ in range(samples):
        q, qd = rng.uniform(-np.pi, np.pi, 2), rng.uniform(-2, 2, 2)
        plant.set_state(q, qd)
        dM = max(dM, float(np.abs(plant.mass_matrix() - rac.mass_matrix(th, q)).max()))
        h = rac.coriolis_matrix(th, q, qd) @ qd + rac.gravity(th, q)
        dh = max(dh, float(np.abs(plant.bias_forces() - h).max()))
    return {"max_abs_diff_M": dM, "max_abs_diff_bias_CqdG": dh, "samples": samples}


def _start(data):
    import rac

    data.qpos[:] = np.asarray(rac.scenario("paper").q0)
    data.qvel[:] = 0.0
    data.time = 0.0


def time_python_loop(duration: float = 10.0, repeat: int = 3) -> list[float]:
    """Wall times [s] of mj_step from Python for `duration` [s] (1 kHz), ctrl set each step."""
    import mujoco
    import rac

    model, data = load()
    th = rac.theta(rac.table1_arm())
    tau = np.asarray(rac.gravity(th, np.asarray(rac.scenario("paper").q0)))
    n = int(round(duration / model.opt.timestep))
    out = []
    for _ in range(repeat):
        _start(data)
        step, ctrl = mujoco.mj_step, data.ctrl
        t0 = time.perf_counter()
        for _k in range(n):
            ctrl[:] = tau
            step(model, data)
        out.append(time.perf_counter() - t0)
    return out


def time_rollout(duration: float = 10.0, repeat: int = 3) -> list[float] | None:
    """Wall times [s] of mujoco.rollout over `duration` [s]; None if unavailable."""
    try:
        import mujoco
        from mujoco import rollout
    except ImportError:
        return None
    import rac

    model, data = load()
    th = rac.theta(rac.table1_arm())
    tau = np.asarray(rac.gravity(th, np.asarray(rac.scenario("paper").q0)))
    n = int(round(duration / model.opt.timestep))
    _start(data)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    x0 = np.empty(mujoco.mj_stateSize(model, spec))
    mujoco.mj_getState(model, data, x0, spec)
    ctrl = np.tile(tau, (1, n, 1))
    out = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        rollout.rollout(model, data, x0[None, :], ctrl)
        out.append(time.perf_counter() - t0)
    return out


if __name__ == "__main__":
    import mujoco

    print("MuJoCo", mujoco.__version__, "mass matrix vs rac:", check_mass_matrix())
    ts = time_python_loop()
    print(f"10 s of mj_step from Python: median {sorted(ts)[len(ts) // 2] * 1e3:.2f} ms")
    tr = time_rollout()
    if tr:
        print(f"10 s through mujoco.rollout: median {sorted(tr)[len(tr) // 2] * 1e3:.2f} ms")
