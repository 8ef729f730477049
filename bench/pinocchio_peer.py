"""Pinocchio (``pin`` on PyPI) computing the model terms of the same arm from Python.

The model is built programmatically: two revolute-Z joints, the second at
(l1, 0, 0) in the first link's frame, point masses (zero rotational inertia) at
the link tips, gravity (0, -g, 0). ``crba`` (M), ``computeCoriolisMatrix`` (C),
``computeGeneralizedGravity`` (G) and ``computeJointTorqueRegressor`` are timed
against ``rac.mass_matrix``, ``rac.coriolis_matrix``, ``rac.gravity`` and
``rac.regressor`` called the same way (numpy in, numpy out) in the same run.
The C++ side of the comparison is bench/bench_pinocchio.cpp.

Run ``python bench/pinocchio_peer.py``.
"""

from __future__ import annotations

import numpy as np


def build_model(l1=1.0, l2=1.0, m1=1.0, m2=1.0, g=9.8):
    import pinocchio as pin

    model = pin.Model()
    j1 = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "q1")
    model.appendBodyToJoint(j1, pin.Inertia(m1, np.array([l1, 0.0, 0.0]), np.zeros((3, 3))), pin.SE3.Identity())
    j2 = model.addJoint(j1, pin.JointModelRZ(), pin.SE3(np.eye(3), np.array([l1, 0.0, 0.0])), "q2")
    model.appendBodyToJoint(j2, pin.Inertia(m2, np.array([l2, 0.0, 0.0]), np.zeros((3, 3))), pin.SE3.Identity())
    model.gravity.linear = np.array([0.0, -g, 0.0])
    return model


def check(samples: int = 200) -> dict:
    """Max differences of M, G and C qd between Pinocchio and rac."""
    import pinocchio as pin
    import rac

    model = build_model()
    data = model.createData()
    th = rac.theta(rac.table1_arm())
    rng = np.random.default_rng(2)
    dM = dG = dC = 0.0
    for _ in range(samples):
        q, v = rng.uniform(-np.pi, np.pi, 2), rng.uniform(-2, 2, 2)
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        dM = max(dM, float(np.abs(M - rac.mass_matrix(th, q)).max()))
        dG = max(dG, float(np.abs(pin.computeGeneralizedGravity(model, data, q) - rac.gravity(th, q)).max()))
        C = pin.computeCoriolisMatrix(model, data, q, v)
        dC = max(dC, float(np.abs(C @ v - rac.coriolis_matrix(th, q, v) @ v).max()))
    return {"max_abs_diff_M": dM, "max_abs_diff_G": dG, "max_abs_diff_Cqd": dC, "samples": samples}


def time_terms(n: int = 20000, repeat: int = 5) -> list[dict]:
    """Per-call times [ns] of each term, Pinocchio and rac, measured back to back."""
    import pinocchio as pin
    import rac
    from rac.bench import per_call_ns

    model = build_model()
    data = model.createData()
    th = np.asarray(rac.theta(rac.table1_arm()))
    q, v, a = np.array([0.3, 1.2]), np.array([0.1, -0.2]), np.array([0.5, 0.4])
    pairs = [
        ("M", (pin.crba, (model, data, q)), (rac.mass_matrix, (th, q))),
        ("C", (pin.computeCoriolisMatrix, (model, data, q, v)), (rac.coriolis_matrix, (th, q, v))),
        ("G", (pin.computeGeneralizedGravity, (model, data, q)), (rac.gravity, (th, q))),
        ("regressor", (pin.computeJointTorqueRegressor, (model, data, q, v, a)), (rac.regressor, (q, v, a))),
    ]
    out = []
    for name, (pf, pa), (rf, ra) in pairs:
        tp = per_call_ns(pf, pa, n, repeat)
        tr = per_call_ns(rf, ra, n, repeat)
        out.append({"term": name, "pinocchio_ns": tp, "rac_ns": tr, "ratio_pinocchio_over_rac": tp / tr})
    return out


if __name__ == "__main__":
    import pinocchio as pin

    print("Pinocchio", pin.__version__, "vs rac:", check())
    for row in time_terms():
        print(f"  {row['term']:10s} pinocchio {row['pinocchio_ns']:8.0f} ns   rac {row['rac_ns']:8.0f} ns   "
              f"ratio {row['ratio_pinocchio_over_rac']:.2f}")
