"""The same closed loop in plain NumPy: what a careful researcher would write.

The controller of eq. (38) in its Slotine-Li form (docs/errata.md, "The controller and the simulation"
point 2) with the `paper` scenario's configuration (Table 2: alpha 0.4, K 100,
rho 30 constant, discontinuous u_r, Gamma = I, true-length Jacobian, P_hat(0) = 0),
and the Table 1 arm integrated by RK4 under zero-order hold at 1 kHz (viscous 2,
Coulomb 1 sign(qd), disturbance 5 N m per joint). Vectorised where NumPy helps
(2-vectors, 2x5 regressors, ``np.linalg.solve`` for J and M), one Python
iteration per controller period (the loop is sequential), no compilation tricks.

Run ``python bench/numpy_peer.py`` to check it against ``rac.simulate('paper')``
over 1 s and time a 10 s closed loop.
"""

from __future__ import annotations

import time

import numpy as np

# Table 1 (true arm) and Table 2 (known model).
L1, L2, M1, M2, G = 1.0, 1.0, 1.0, 1.0, 9.8
L1K, L2K, M1K, M2K, GK = 0.9, 0.9, 0.9, 0.5, 9.0
F_D, F_S, T_D = 2.0, 1.0, 5.0
ALPHA, K_GAIN, RHO = 0.4, 100.0, 30.0
DT = 1e-3
CENTRE, RADIUS, OMEGA = np.array([1.0, 1.0]), 0.2, 1.0


def theta(l1, l2, m1, m2, g):
    """eq. (45): base parameters."""
    return np.array([l2 * l2 * m2, l1 * l2 * m2, l1 * l1 * (m1 + m2), m2 * l2 * g, (m1 + m2) * l1 * g])


TH_TRUE = theta(L1, L2, M1, M2, G)
TH_KNOWN = theta(L1K, L2K, M1K, M2K, GK)


def mass_matrix(th, q):
    c2 = np.cos(q[1])
    m12 = th[0] + th[1] * c2
    return np.array([[th[0] + th[2] + 2.0 * th[1] * c2, m12], [m12, th[0]]])


def coriolis_matrix(th, q, qd):
    k = th[1] * np.sin(q[1])
    return k * np.array([[-qd[1], -(qd[0] + qd[1])], [qd[0], 0.0]])


def gravity(th, q):
    c1, c12 = np.cos(q[0]), np.cos(q[0] + q[1])
    return np.array([th[3] * c12 + th[4] * c1, th[3] * c12])


def forward_kinematics(q):
    return np.array([L1 * np.cos(q[0]) + L2 * np.cos(q[0] + q[1]), L1 * np.sin(q[0]) + L2 * np.sin(q[0] + q[1])])


def jacobian(q):
    s1, c1 = np.sin(q[0]), np.cos(q[0])
    s12, c12 = np.sin(q[0] + q[1]), np.cos(q[0] + q[1])
    return np.array([[-L1 * s1 - L2 * s12, -L2 * s12], [L1 * c1 + L2 * c12, L2 * c12]])


def jacobian_dot(q, qd):
    s1, c1 = np.sin(q[0]), np.cos(q[0])
    s12, c12 = np.sin(q[0] + q[1]), np.cos(q[0] + q[1])
    w1, w12 = qd[0], qd[0] + qd[1]
    return np.array([[-L1 * c1 * w1 - L2 * c12 * w12, -L2 * c12 * w12],
                     [-L1 * s1 * w1 - L2 * s12 * w12, -L2 * s12 * w12]])


def regressor_slotine_li(q, qd, v, a):
    """Ysl theta = M a + C(q, qd) v + G."""
    c1, s2, c2, c12 = np.cos(q[0]), np.sin(q[1]), np.cos(q[1]), np.cos(q[0] + q[1])
    a12 = a[0] + a[1]
    return np.array([
        [a12, c2 * (2.0 * a[0] + a[1]) - s2 * (qd[1] * v[0] + (qd[0] + qd[1]) * v[1]), a[0], c12, c1],
        [a12, c2 * a[0] + s2 * qd[0] * v[0], 0.0, c12, 0.0],
    ])


def reference(t):
    c, s = np.cos(OMEGA * t), np.sin(OMEGA * t)
    return (CENTRE + RADIUS * np.array([c, s]), RADIUS * OMEGA * np.array([-s, c]),
            -RADIUS * OMEGA * OMEGA * np.array([c, s]))


def controller_step(P_hat, q, qd, X, Xd, Xd_dot, Xd_ddot):
    """eq. (38), Slotine-Li form. Returns tau and the updated P_hat (explicit Euler)."""
    J = jacobian(q)
    e = Xd - X
    e_dot = Xd_dot - J @ qd
    Xdot_p = ALPHA * e + Xd_dot                         # eq. (11)
    Xddot_p = ALPHA * e_dot + Xd_ddot
    qd_p = np.linalg.solve(J, Xdot_p)                   # eq. (14)
    qdd_p = np.linalg.solve(J, Xddot_p - jacobian_dot(q, qd) @ qd_p)  # eq. (15)
    Z = qd_p - qd                                       # eq. (16)
    Y = regressor_slotine_li(q, qd, qd_p, qdd_p)
    n = np.linalg.norm(Z)
    u_r = RHO * Z / n if n > 0.0 else np.zeros(2)       # eq. (36)
    tau = Y @ TH_KNOWN + K_GAIN * Z + J.T @ e + Y @ P_hat + u_r
    P_hat = P_hat + DT * (Y.T @ Z)                      # Gamma = I
    return tau, P_hat


def acceleration(q, qd, tau):
    """Forward dynamics of the true arm with friction and disturbance."""
    dA = F_D * qd + F_S * np.sign(qd) + T_D
    rhs = tau - coriolis_matrix(TH_TRUE, q, qd) @ qd - gravity(TH_TRUE, q) - dA
    return np.linalg.solve(mass_matrix(TH_TRUE, q), rhs)


def rk4(q, qd, tau, h):
    a1 = acceleration(q, qd, tau)
    q2, v2 = q + 0.5 * h * qd, qd + 0.5 * h * a1
    a2 = acceleration(q2, v2, tau)
    q3, v3 = q + 0.5 * h * v2, qd + 0.5 * h * a2
    a3 = acceleration(q3, v3, tau)
    q4, v4 = q + h * v3, qd + h * a3
    a4 = acceleration(q4, v4, tau)
    return q + (h / 6.0) * (qd + 2.0 * v2 + 2.0 * v3 + v4), qd + (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4)


def simulate(q0, duration=10.0):
    """Closed loop from rest at q0; returns t, q, qd, tau (tau[k] applied over [t_k, t_k+1))."""
    n = int(round(duration / DT))
    t = np.arange(n + 1) * DT
    q_log, qd_log, tau_log = np.empty((n + 1, 2)), np.empty((n + 1, 2)), np.empty((n + 1, 2))
    q, qd, P_hat = np.array(q0, dtype=float), np.zeros(2), np.zeros(5)
    for k in range(n + 1):
        Xd, Xd_dot, Xd_ddot = reference(t[k])
        tau, P_hat = controller_step(P_hat, q, qd, forward_kinematics(q), Xd, Xd_dot, Xd_ddot)
        q_log[k], qd_log[k], tau_log[k] = q, qd, tau
        if k < n:
            q, qd = rk4(q, qd, tau, DT)
    return {"t": t, "q": q_log, "qd": qd_log, "tau": tau_log}


def check(duration: float = 1.0) -> dict:
    """Max differences to rac.simulate('paper') over `duration` [s]."""
    import rac

    ref = rac.simulate("paper", duration=duration)
    mine = simulate(np.asarray(rac.scenario("paper").q0), duration)
    return {
        "duration_s": duration,
        "max_abs_diff_q_rad": float(np.abs(mine["q"] - ref.q).max()),
        "max_abs_diff_qd_rad_s": float(np.abs(mine["qd"] - ref.qd).max()),
        "max_abs_diff_tau_Nm": float(np.abs(mine["tau"] - ref.tau).max()),
    }


def time_closed_loop(duration: float = 10.0, repeat: int = 3) -> list[float]:
    """Wall times [s] of `repeat` closed loops of `duration` [s]."""
    import rac

    q0 = np.asarray(rac.scenario("paper").q0)
    out = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        simulate(q0, duration)
        out.append(time.perf_counter() - t0)
    return out


if __name__ == "__main__":
    print("agreement with rac.simulate('paper') over 1 s:", check(1.0))
    ts = time_closed_loop(10.0, 3)
    print(f"10 s closed loop in NumPy: median {sorted(ts)[1] * 1e3:.1f} ms over {len(ts)} runs")
