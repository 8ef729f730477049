"""Bindings against independent numpy formulas written here from docs/errata.md, "The arm model".

Tolerance: 1e-12 relative (both sides are a handful of flops in float64)."""

import numpy as np
import pytest

import rac

N = 300


def theta_np(l1, l2, m1, m2, g):
    return np.array([l2**2 * m2, l1 * l2 * m2, l1**2 * (m1 + m2), m2 * l2 * g, (m1 + m2) * l1 * g])


def M_np(th, q):
    c2 = np.cos(q[1])
    return np.array([[th[0] + th[2] + 2 * th[1] * c2, th[0] + th[1] * c2], [th[0] + th[1] * c2, th[0]]])


def C_np(th, q, qd):
    s2 = np.sin(q[1])
    return th[1] * s2 * np.array([[-qd[1], -(qd[0] + qd[1])], [qd[0], 0.0]])


def G_np(th, q):
    return np.array([th[3] * np.cos(q[0] + q[1]) + th[4] * np.cos(q[0]), th[3] * np.cos(q[0] + q[1])])


def Y_np(q, qd, qdd):
    c2, s2, c1, c12 = np.cos(q[1]), np.sin(q[1]), np.cos(q[0]), np.cos(q[0] + q[1])
    return np.array([
        [qdd[0] + qdd[1], c2 * (2 * qdd[0] + qdd[1]) - s2 * (qd[1] ** 2 + 2 * qd[0] * qd[1]), qdd[0], c12, c1],
        [qdd[0] + qdd[1], c2 * qdd[0] + s2 * qd[0] ** 2, 0.0, c12, 0.0],
    ])


def Ysl_np(q, qd, v, a):
    c2, s2, c1, c12 = np.cos(q[1]), np.sin(q[1]), np.cos(q[0]), np.cos(q[0] + q[1])
    return np.array([
        [a[0] + a[1], c2 * (2 * a[0] + a[1]) - s2 * (qd[1] * v[0] + (qd[0] + qd[1]) * v[1]), a[0], c12, c1],
        [a[0] + a[1], c2 * a[0] + s2 * qd[0] * v[0], 0.0, c12, 0.0],
    ])


def X_np(l1, l2, q):
    return np.array([l1 * np.cos(q[0]) + l2 * np.cos(q[0] + q[1]), l1 * np.sin(q[0]) + l2 * np.sin(q[0] + q[1])])


def J_np(l1, l2, q):
    s1, c1, s12, c12 = np.sin(q[0]), np.cos(q[0]), np.sin(q[0] + q[1]), np.cos(q[0] + q[1])
    return np.array([[-l1 * s1 - l2 * s12, -l2 * s12], [l1 * c1 + l2 * c12, l2 * c12]])


def close(a, b, tol=1e-12):
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape
    np.testing.assert_allclose(a, b, rtol=tol, atol=tol * (1 + np.abs(b).max()))


def test_theta_tables():
    close(rac.theta(rac.table1_arm()), [1, 1, 2, 9.8, 19.6])
    close(rac.theta(rac.table2_known_arm()), [0.405, 0.405, 1.134, 4.05, 11.34])
    arm = rac.ArmParameters(l1=0.7, l2=1.3, m1=2.0, m2=0.4, g=9.81)
    close(arm.theta(), theta_np(0.7, 1.3, 2.0, 0.4, 9.81))


def test_dynamics_and_regressors_match_numpy(rng):
    for _ in range(N):
        l1, l2, m1, m2 = rng.uniform(0.3, 2.0, 4)
        th = theta_np(l1, l2, m1, m2, 9.8)
        q, qd, qdd, v, a = (rng.uniform(-4, 4, 2) for _ in range(5))
        close(rac.mass_matrix(th, q), M_np(th, q))
        close(rac.coriolis_matrix(th, q, qd), C_np(th, q, qd))
        close(rac.gravity(th, q), G_np(th, q))
        close(rac.regressor(q, qd, qdd), Y_np(q, qd, qdd))
        close(rac.regressor_slotine_li(q, qd, v, a), Ysl_np(q, qd, v, a))
        close(rac.forward_kinematics(l1, l2, q), X_np(l1, l2, q))
        close(rac.jacobian(l1, l2, q), J_np(l1, l2, q))
        # identities, through the bindings
        close(rac.regressor(q, qd, qdd) @ th, M_np(th, q) @ qdd + C_np(th, q, qd) @ qd + G_np(th, q), 1e-11)
        close(rac.regressor_slotine_li(q, qd, v, a) @ th, M_np(th, q) @ a + C_np(th, q, qd) @ v + G_np(th, q), 1e-11)


def test_jacobian_dot_and_inverse_kinematics(rng):
    h = 1e-6
    for _ in range(100):
        q, qd = rng.uniform(-3, 3, 2), rng.uniform(-3, 3, 2)
        fd = (J_np(1, 1, q + h * qd) - J_np(1, 1, q - h * qd)) / (2 * h)
        np.testing.assert_allclose(rac.jacobian_dot(1.0, 1.0, q, qd), fd, atol=1e-7)
        X = X_np(1.0, 1.0, q)
        qi = rac.inverse_kinematics(1.0, 1.0, X, True)
        if qi is not None and abs(np.sin(q[1])) > 1e-3:
            np.testing.assert_allclose(X_np(1.0, 1.0, qi), X, atol=1e-10)
            assert qi[1] >= 0
    assert rac.inverse_kinematics(1.0, 1.0, np.array([3.0, 0.0]), True) is None


def test_model_functions_reject_bad_shapes():
    with pytest.raises(ValueError, match="q"):
        rac.mass_matrix(np.ones(5), np.ones(3))
    with pytest.raises(ValueError, match="theta"):
        rac.gravity(np.ones(4), np.ones(2))
