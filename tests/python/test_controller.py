"""Controller.step() from Python: faults, the allocation-free variant, reset, and
a Python loop of Controller.step() + Plant.step() reproducing simulate()."""

import numpy as np
import pytest

import rac

Z = np.zeros(2)
Q = np.array([0.3, 1.2])


def args(**over):
    a = dict(q=Q.copy(), qd=np.array([0.1, -0.2]), X=rac.forward_kinematics(1, 1, Q), Xd=np.array([1.1, 1.0]),
             Xd_dot=np.array([0.0, 0.2]), Xd_ddot=np.array([-0.2, 0.0]))
    a.update(over)
    return a


@pytest.mark.parametrize("field", ["q", "qd", "X", "Xd", "Xd_dot", "Xd_ddot"])
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_nonfinite_input_gives_finite_torque_and_fault(field, bad):
    c = rac.Controller(rac.scenario("tuned").controller)
    c.step(**args())
    P_before = c.P_hat.copy()
    a = args()
    a[field] = a[field].copy()
    a[field][1] = bad
    tau = c.step(**a)
    assert np.all(np.isfinite(tau))
    assert c.status & rac.status.FAULT_NONFINITE
    np.testing.assert_array_equal(c.P_hat, P_before)
    assert np.all(np.isfinite(c.output.Z_q))


def test_huge_input_is_a_range_fault():
    c = rac.Controller()
    tau = c.step(**args(qd=np.array([1e300, 0.0])))
    assert np.all(np.isfinite(tau)) and c.status & rac.status.FAULT_RANGE
    assert rac.status.FAULT_RANGE & rac.status.FAULT_MASK


def test_singular_configuration_is_bounded_and_flagged():
    c = rac.Controller()
    for q2 in (0.0, 1e-9, np.pi):
        q = np.array([0.4, q2])
        tau = c.step(**args(q=q, X=rac.forward_kinematics(1, 1, q)))
        assert np.all(np.isfinite(tau)) and np.abs(tau).max() < 1e4, tau
        assert c.status & rac.status.SINGULAR
        assert not c.status & rac.status.FAULT_MASK


def test_step_into_matches_step_and_reset_restores():
    # tuned freezes its adaptation while the torque saturates, which every one of these
    # 50 steps does: adapt through saturation here so that P_hat moves and reset() has
    # something to restore
    cfg = rac.scenario("tuned").controller
    cfg.freeze_adaptation_when_saturated = False
    c1, c2 = rac.Controller(cfg), rac.Controller(cfg)
    out = np.empty(2)
    for k in range(50):
        a = args(q=Q + 0.01 * k)
        tau = c1.step(**a)
        st = c2.step_into(out, **a)
        np.testing.assert_array_equal(out, tau)
        assert st == c1.status
    assert not np.array_equal(c1.P_hat, rac.scenario("tuned").controller.P_hat0)
    c1.reset()
    np.testing.assert_array_equal(c1.P_hat, rac.scenario("tuned").controller.P_hat0)
    c3 = rac.Controller(cfg)
    np.testing.assert_array_equal(c1.step(**args()), c3.step(**args()))
    with pytest.raises(TypeError):
        c2.step_into(np.empty(2, dtype=np.float32), **args())


def test_diagnostics_identities():
    """tau = Ysl (theta_k + P_hat) + K Z_q + J^T e + u_r for the proposed law (eq. 38)."""
    cfg = rac.scenario("paper").controller
    c = rac.Controller(cfg)
    a = args()
    P = c.P_hat.copy()
    tau = c.step(**a)
    o = c.output
    J = rac.jacobian(1, 1, a["q"])
    Ysl = rac.regressor_slotine_li(a["q"], a["qd"], o.q_dot_p, o.q_ddot_p)
    expect = Ysl @ (c.theta_known + P) + np.asarray(cfg.K) * o.Z_q + J.T @ o.e + o.u_r
    np.testing.assert_allclose(tau, expect, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(J @ o.Z_q, o.Z_x, atol=1e-12)  # eq. (17) with the exact Jacobian
    np.testing.assert_allclose(np.linalg.norm(o.u_r), cfg.rho, rtol=1e-12)  # eq. (36)


def python_loop(sc):
    """simulate() written out with the bindings (same sampling, no sensor model)."""
    ctrl = rac.Controller(sc.controller)
    plant = rac.Plant(sc.arm, sc.terms, sc.substeps)
    plant.q, plant.qd = sc.q0, sc.qd0
    dt = sc.controller.dt
    n = int(round(sc.duration / dt))
    e, tau_log = [], []
    for k in range(n + 1):
        t = k * dt
        Xd, Xd_dot, Xd_ddot = sc.path(t)
        X = plant.X
        tau = ctrl.step(plant.q, plant.qd, X, Xd, Xd_dot, Xd_ddot)
        e.append(Xd - X)
        tau_log.append(tau)
        if k < n:
            plant.step(tau, dt)
    return np.array(e), np.array(tau_log), ctrl.P_hat


@pytest.mark.parametrize("name", ["paper", "tuned"])
def test_python_loop_reproduces_simulate(name):
    sc = rac.scenario(name)
    sc.duration = 1.0
    e, tau, P = python_loop(sc)
    r = rac.simulate(sc)
    assert r.t.shape == (1001,)
    np.testing.assert_allclose(r.e, e, rtol=0, atol=1e-12)
    np.testing.assert_allclose(r.tau, tau, rtol=0, atol=1e-12)
    assert np.max(np.abs(r.P_hat[-1] - P)) < 1.0  # last logged is before the last update


def test_step_accepts_any_float_array_like_and_names_a_bad_argument():
    """The fast path (float64 arrays, any stride) and the converting path (lists, ints,
    float32) give the same torque; a wrong shape is a ValueError naming the argument."""
    a = args()
    ref = rac.Controller(rac.scenario("paper").controller).step(**a)
    strided = {k: np.repeat(v, 2)[::2] for k, v in a.items()}  # non-contiguous views
    assert not strided["q"].flags.c_contiguous
    lists = {k: [float(x) for x in v] for k, v in a.items()}
    f32 = {k: v.astype(np.float32).astype(np.float64) for k, v in a.items()}
    for variant in (strided, lists):
        np.testing.assert_array_equal(rac.Controller(rac.scenario("paper").controller).step(**variant), ref)
    assert np.all(np.isfinite(rac.Controller(rac.scenario("paper").controller).step(**f32)))
    c = rac.Controller(rac.scenario("paper").controller)
    for name in ("q", "qd", "X", "Xd", "Xd_dot", "Xd_ddot"):
        with pytest.raises(ValueError, match=rf"^{name} must have shape \(2,\)"):
            c.step(**{**a, name: np.zeros(3)})
    with pytest.raises(ValueError, match=r"^X_dot must"):
        c.step(**a, X_dot=np.zeros((2, 2)))
    out = np.zeros(4)[::2]  # strided output is written in place
    c2 = rac.Controller(rac.scenario("paper").controller)
    c2.step_into(out, **a)
    np.testing.assert_array_equal(out, ref)
    ro = np.zeros(2)
    ro.flags.writeable = False
    with pytest.raises(TypeError, match="writable float64"):
        c2.step_into(ro, **a)


def test_model_functions_fast_path_matches_converting_path():
    th = rac.theta(rac.table1_arm())
    q, qd = np.array([0.3, 1.2]), np.array([0.1, -0.2])
    np.testing.assert_array_equal(rac.mass_matrix(th, q), rac.mass_matrix(list(th), q.tolist()))
    np.testing.assert_array_equal(rac.coriolis_matrix(th, q, qd), rac.coriolis_matrix(th, np.repeat(q, 2)[::2], qd))
    with pytest.raises(ValueError, match=r"^q must have shape \(2,\)"):
        rac.gravity(th, np.zeros(3))
