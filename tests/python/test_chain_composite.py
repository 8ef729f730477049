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
    """rac.scenario("panda_identify") (the C++ factory rac::panda_identify_scenario as
    data): every link's parameters unknown, the composite law; and the nominal model's
    parameters, all the user knows."""
    sc = rac.scenario("panda_identify")
    sc.duration = duration
    return sc, sc.nominal_parameters()


def test_panda_identify_is_a_run_a_panda_can_make():
    sc, _ = _composite_panda(60.0)
    c = sc.controller
    assert sc.unknown == "all_links" and sc.payload is None and not c["projection"]
    assert c["estimator"] == "composite" and c["prediction_gate_velocity"] == pytest.approx(3 * c["coulomb_velocity"])
    # the multi-sine's reference speed a_i w_i is half the velocity limit at most, its
    # amplitude 0.6 of the start's distance to the nearer position limit
    lo, hi, vmax = sc.arm.lower, sc.arm.upper, sc.arm.velocity_limit
    a, w = np.asarray(c["posture_amplitude"]), np.asarray(c["posture_omega"])
    assert np.all(a * w <= 0.5 * vmax * (1 + 1e-12))
    q0 = np.asarray(sc.q0)
    assert np.all(a <= 0.6 * np.minimum(q0 - lo, hi - q0) * (1 + 1e-12))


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
    sc.controller["Gamma_joint"] = np.full(21, 0.02)
    sc.controller["prediction_gate_velocity"] = -0.1
    with pytest.raises(ValueError, match="prediction_gate_velocity"):
        sc.validate()
    with pytest.raises(ValueError, match="prediction_gate_velocity"):
        rac.ControllerConfig(prediction_gate_velocity=float("nan"))


def test_panda_identify_figure_counts_the_base_parameters(tmp_path):
    from rac import plots_task

    sc, th = _composite_panda(1.0)
    r = rac.simulate(sc)
    files = [f.name for f in plots_task.save_task_figures(r, tmp_path)]
    assert "panda_identify_parameters.png" in files and "panda_identify_payload.png" not in files
    t, err = plots_task.base_parameter_errors(r)
    bp = sc.arm.base_parameters()
    truth = bp.to_base(sc.arm.parameters())
    assert err.shape == (len(r.t), len(truth)) and t[-1] == r.t[-1]
    np.testing.assert_allclose(err[-1], np.abs(bp.to_base(th + r.P_hat[-1]) - truth) / np.abs(truth), rtol=1e-12)
    np.testing.assert_allclose(err[0], np.abs(bp.to_base(th) - truth) / np.abs(truth), rtol=1e-12)


def test_nominal_parameters_are_the_loops_nominal_model():
    sc = rac.scenario("panda_payload")
    th = sc.arm.parameters()
    assert np.array_equal(sc.nominal_parameters(), th * 0.8)
    scales = np.linspace(0.7, 1.3, 7)
    sc.nominal_scale = scales
    # per link: the nominal arm the C++ loop reads carries the same parameters, bitwise
    spec = sc.to_spec()
    assert spec["nominal_scale"] == 1.0
    expected = th * np.repeat(scales, 10)
    assert np.array_equal(sc.nominal_parameters(), expected)
    assert np.array_equal(np.asarray(rac._core.serial_chain(spec["nominal_arm"]).parameters()), expected)
    sc.nominal_scale = np.full(6, 0.8)
    with pytest.raises(ValueError, match="nominal_scale"):
        sc.nominal_parameters()
