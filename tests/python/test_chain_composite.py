"""Composite adaptation and joint terms on an N-joint arm (issue 21): the momentum
regressor pair of rac.Arm against M qd and g - C^T qd, the chain scenario's controller
taking the composite law's fields (TOML included), a Python loop of rac.TaskController
equal to rac.simulate, and the estimate moving towards the truth's base parameters."""

import numpy as np
import pytest

import rac


@pytest.mark.parametrize("arm", [rac.Arm.panda(), rac.Arm.ur5()], ids=["panda", "ur5"])
def test_momentum_regressors_of_an_arm(arm):
    rng = np.random.default_rng(4)
    th = arm.parameters()
    for _ in range(5):
        q, qd = rng.uniform(-1.5, 1.5, arm.dof), rng.uniform(-1.5, 1.5, arm.dof)
        YM, Y2 = arm.momentum_regressors(q, qd)
        assert YM.shape == Y2.shape == (arm.dof, 10 * arm.dof)
        Mqd = arm.mass_matrix(q) @ qd
        l = arm.gravity(q) - arm.coriolis_matrix(q, qd).T @ qd
        assert np.abs(YM @ th - Mqd).max() <= 1e-12 * (1 + np.abs(Mqd).max())
        assert np.abs(Y2 @ th - l).max() <= 1e-12 * (1 + np.abs(l).max())
    with pytest.raises(ValueError, match="qd"):
        arm.momentum_regressors(np.zeros(arm.dof), np.zeros(arm.dof + 1))


def _composite_panda(duration):
    """panda_payload with every link's parameters unknown and the composite law: the
    C++ factory rac::panda_identify_scenario's settings, written as scenario data."""
    sc = rac.scenario("panda_payload")
    sc.payload, sc.identify, sc.unknown, sc.duration = None, False, "all_links", duration
    th = sc.arm.parameters() * sc.nominal_scale  # the nominal model's, all the user knows
    rng = np.empty(70)
    for i in range(7):
        m = th[10 * i]
        rng[10 * i] = 0.5 * m
        rng[10 * i + 1:10 * i + 4] = 0.5 * np.abs(th[10 * i + 1:10 * i + 4]) + 0.05 * m
        rng[10 * i + 4:10 * i + 10] = 0.5 * np.abs(th[10 * i + 4:10 * i + 10]) + 0.0025 * m
    sc.controller.update(
        Gamma=np.diag(0.02 * rng**2), P_hat0=np.zeros(70), P_min=np.full(70, -1e3), P_max=np.full(70, 1e3),
        projection=False, estimator="composite", prediction_bandwidth=20.0, prediction_gain=1000.0,
        gain_update="bounded_forgetting", forgetting=0.2, gain_bound=1e3, Gamma_joint=np.full(21, 0.02),
        joint_max=np.full(21, 10.0), posture_amplitude=np.full(7, 1.0),
        posture_omega=np.array([1.3, 1.7, 2.3, 2.9, 3.7, 4.3, 5.3]))
    return sc, th


def test_composite_law_on_a_chain_from_python(tmp_path):
    sc, th = _composite_panda(6.0)
    r = rac.simulate(sc)
    assert not r.diverged
    assert r.P_hat.shape == (sc.steps() + 1, 70)
    m = r.metrics()
    assert m["max_e_mm"] < 1.0
    # the base parameters of theta_k + P_hat against the truth's: 6 s already brings the
    # estimate several times closer than the nominal model (60 s: 157x, C++ test)
    bp = sc.arm.base_parameters()
    truth, nominal, est = bp.to_base(sc.arm.parameters()), bp.to_base(th), bp.to_base(th + r.P_hat[-1])
    assert np.linalg.norm(est - truth) < 0.25 * np.linalg.norm(nominal - truth)
    # the composite fields go through TOML and give the same run
    path = tmp_path / "composite.toml"
    rac.save_scenario(sc, path)
    back = rac.load_scenario(path)
    assert back.controller["estimator"] == "composite"
    assert back.controller["gain_update"] == "bounded_forgetting"
    r2 = rac.simulate(back)
    assert np.array_equal(r2.tau, r.tau)


def test_python_loop_with_the_composite_law_reproduces_simulate():
    sc, _ = _composite_panda(1.0)
    ctrl, plant = rac.TaskController(sc), sc.make_plant()
    n, dt = sc.steps(), sc.dt
    tau, P = np.empty((n + 1, sc.arm.dof)), np.empty((n + 1, 70))
    for k in range(n + 1):
        P[k] = ctrl.P_hat  # the estimate used at t (as the log records it)
        tau[k] = ctrl.step(plant.q, plant.qd, k * dt)
        if k < n:
            plant.step(tau[k])
    r = rac.simulate(sc)
    assert np.abs(tau - r.tau).max() <= 1e-9 * np.abs(r.tau).max()
    assert np.abs(P - r.P_hat).max() <= 1e-9 * np.abs(r.P_hat).max()
    assert np.abs(r.P_hat[-1]).max() > 1e-3  # the law moved the estimate
    # reset() restarts the law and both filtered torque models: the same run again
    ctrl.reset()
    plant = sc.make_plant()
    for k in range(n + 1):
        t2 = ctrl.step(plant.q, plant.qd, k * dt)
        assert np.array_equal(t2, tau[k]), k
        if k < n:
            plant.step(t2)


def test_composite_fields_are_checked_by_name():
    sc, _ = _composite_panda(1.0)
    sc.controller["estimator"] = "kalman"
    with pytest.raises(ValueError, match="estimator"):
        sc.validate()
    sc.controller["estimator"] = "composite"
    sc.controller["prediction_bandwidth"] = -1.0
    with pytest.raises(ValueError, match="prediction_bandwidth"):
        sc.validate()
    sc.controller["prediction_bandwidth"] = 20.0
    sc.controller["Gamma_joint"] = np.full(20, 0.02)
    with pytest.raises(ValueError, match="Gamma_joint"):
        sc.validate()
