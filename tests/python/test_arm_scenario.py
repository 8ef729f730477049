"""One scenario type, one result and a controller a user steps, for any serial arm
(rac.Scenario, rac.simulate, rac.TaskController, rac.save_scenario / load_scenario)."""

import math

import numpy as np
import pytest

import rac
from rac import _core

from arm_fixtures import CHAINS, write

ARM_NAMES = ("panda_payload", "ur5_pose")


def _same(a, b, keys=("t", "q", "qd", "tau", "P_hat", "status", "payload_id"), rtol=0.0):
    """Arrays equal bitwise (rtol 0) or to rtol relative to each array's largest entry."""
    for k in keys:
        x, y = np.asarray(getattr(a, k)), np.asarray(getattr(b, k))
        assert x.shape == y.shape, k
        if rtol == 0.0 or x.dtype.kind not in "f" or x.size == 0:
            assert np.array_equal(x, y), f"{k} differs by {np.abs(x - y).max()}"
        else:
            scale = max(np.abs(y).max(), 1e-300)
            assert np.abs(x - y).max() <= rtol * scale, f"{k} differs by {np.abs(x - y).max() / scale:.2e} relative"


@pytest.mark.parametrize("name", ARM_NAMES)
def test_shipped_arm_scenarios_are_data_and_reproduce_the_cpp_factories(name):
    sc = rac.scenario(name)
    assert isinstance(sc, rac.Scenario)
    assert isinstance(sc.payload, rac.Payload)
    for k in ("q_noise_std", "qd_noise_std", "encoder_resolution", "x_noise_std", "delay_samples"):
        assert hasattr(sc.sensor, k)
    r = rac.simulate(sc)
    # the C++ factory (rac/task/scenarios.hpp) as data: the same configuration, field by field
    spec, ref = sc.to_spec(), _core.chain_scenario(name)
    for k in ("q0", "qd0"):
        assert np.array_equal(spec[k], ref[k]), k
    for k, v in ref["controller"].items():
        assert np.array_equal(np.asarray(spec["controller"][k]), np.asarray(v)) if not isinstance(v, str) \
            else spec["controller"][k] == v, k
    assert np.array_equal(spec["payload"]["parameters"], ref["payload"]["parameters"])
    ref = rac.task_scenarios.simulate_task(name)  # the same loop through the registry's overrides path
    _same(r, ref)
    assert isinstance(r, rac.SimulationResult)
    assert r.e.shape == (len(r.t), 6 if sc.task == "pose" else 3)
    assert np.array_equal(r.e[:, :3], r.e_p)
    for k, v in ref.metrics().items():
        if isinstance(v, float) and math.isfinite(v):
            assert r.metrics()[k] == pytest.approx(v, rel=1e-9, abs=1e-12), k


@pytest.mark.parametrize("name", ARM_NAMES)
def test_toml_round_trip_of_arm_scenarios_is_bitwise(name, tmp_path):
    sc = rac.scenario(name)
    p = rac.save_scenario(sc, tmp_path / f"{name}.toml")
    back = rac.load_scenario(p)
    assert isinstance(back, rac.Scenario)
    _same(rac.simulate(back), rac.simulate(sc))


def test_scenario_is_one_name_for_both_arms():
    assert isinstance(rac.scenario("tuned"), rac.Scenario)
    assert isinstance(rac.Scenario(), rac.Scenario)  # the two-link default
    assert set(ARM_NAMES) <= set(rac.scenario_names())
    with pytest.raises(TypeError, match="save_scenario takes a rac.Scenario"):
        rac.save_scenario("tuned", "x.toml")
    with pytest.raises(TypeError):
        rac.save_scenario(None, "x.toml")


def _arm(tmp_path, which):
    base, tip = CHAINS[which]
    return rac.Arm.from_urdf(write(tmp_path, which), base, tip)


_RUNS = {}


def _for_arm_run(tmp_path_factory, which, task):
    """for_arm with default gains, 20 % nominal error and 10 % of the arm's mass attached
    unannounced at 4 s (the claim of the issue), run once per case."""
    if (which, task) not in _RUNS:
        tmp = tmp_path_factory.mktemp(f"{which}_{task}")
        arm = _arm(tmp, which)
        mass = float(np.sum(arm.parameters()[0::10]))
        sc = rac.Scenario.for_arm(arm, task=task, nominal_scale=0.8, duration=10.0,
                                  payload=rac.Payload(mass=0.1 * mass, com=(0.0, 0.0, 0.05), time=4.0))
        _RUNS[(which, task)] = (tmp, arm, sc, rac.simulate(sc))
    return _RUNS[(which, task)]


CASES = [("iiwa_like", "position"), ("iiwa_like", "pose"), ("ur10_like", "position"), ("ur10_like", "pose")]


@pytest.mark.parametrize("which,task", CASES)
def test_for_arm_meets_the_claim_on_arms_rac_does_not_ship(tmp_path_factory, which, task):
    """Position error below 1 mm from 1 s on outside the 0.5 s after the event, chattering at
    most 1e-3 of each joint's effort limit, no divergence; the load identifier weighs the payload."""
    tmp, arm, sc, r = _for_arm_run(tmp_path_factory, which, task)
    assert not r.diverged
    m = r.metrics()
    assert m["max_e_mm"] < 1.0, m
    chat = np.mean(np.abs(np.diff(r.tau, axis=0)), axis=0)
    assert np.all(chat <= 1e-3 * arm.effort_limit), (chat, arm.effort_limit)
    assert m["payload_mass_9s"] == pytest.approx(m["payload_mass_true"], rel=0.05)
    # the file round trip (URDF path relative to the file) gives the same run
    p = rac.save_scenario(sc, tmp / "mine.toml")
    assert f'urdf = "{which}.urdf"' in p.read_text()
    _same(rac.simulate(rac.load_scenario(p)), r, keys=("q", "tau", "P_hat"))


@pytest.mark.parametrize("which,task", [
    ("iiwa_like", "pose"),
    pytest.param("ur10_like", "pose", marks=pytest.mark.xfail(
        strict=True, reason="measured 0.57 deg: the default gains hold the position (0.74 mm) but not 0.1 deg of "
                            "orientation on this arm's light wrist (issue: Bring your own arm)")),
])
def test_for_arm_orientation_claim(tmp_path_factory, which, task):
    _, _, _, r = _for_arm_run(tmp_path_factory, which, task)
    assert r.metrics()["max_e_deg"] < 0.1


def test_for_arm_refuses_what_cannot_run(tmp_path):
    arm = _arm(tmp_path, "iiwa_like")
    with pytest.raises(ValueError, match="task must be"):
        rac.Scenario.for_arm(arm, task="orientation")
    with pytest.raises(ValueError, match="more than the arm can hold"):
        rac.Scenario.for_arm(arm, payload=rac.Payload(mass=400.0, time=4.0))
    with pytest.raises(ValueError, match="mass"):
        rac.Payload(mass=-4.0)
    with pytest.raises(ValueError, match="alpha"):
        rac.simulate(rac.Scenario.for_arm(arm, alpha=-1.0))
    two = rac.Arm.two_link()
    with pytest.raises(ValueError, match="pose"):
        rac.Scenario.for_arm(two, task="pose")


def test_task_controller_steps_from_python(tmp_path):
    sc = rac.scenario("panda_payload")
    ctrl = rac.TaskController(sc)
    q, qd = sc.q0, np.zeros(7)
    tau = ctrl.step(q, qd, 0.0)
    assert tau.shape == (7,) and np.all(np.isfinite(tau))
    out = np.empty(7)
    ctrl.reset()
    st = ctrl.step_into(out, q, qd, 0.0)
    assert np.array_equal(out, tau) and st == ctrl.status
    ref = ctrl.reference(0.3)
    ctrl.reset()
    a = ctrl.step(q, qd, 0.3)
    ctrl.reset()
    b = ctrl.step(q, qd, p_d=ref["p"], p_d_dot=ref["p_dot"], p_d_ddot=ref["p_ddot"])
    assert np.array_equal(a, b)
    bad = ctrl.step(np.full(7, np.nan), qd, 0.4)  # a NaN measurement: a status, never a NaN torque
    assert np.all(np.isfinite(bad)) and rac.status(ctrl.status)
    with pytest.raises(ValueError, match="q must have shape"):
        ctrl.step(np.zeros(3), qd, 0.0)
    with pytest.raises(TypeError, match="q must be"):
        ctrl.step(np.zeros(7, dtype=complex), qd, 0.0)
    # a controller for a URDF of one's own: the URDF is the nominal model
    arm = _arm(tmp_path, "ur10_like")
    c2 = rac.TaskController(arm, task="pose")
    assert c2.dof == 6 and c2.task == "pose"
    assert np.all(np.isfinite(c2.step(c2.scenario.q0, np.zeros(6), 0.0)))


@pytest.mark.parametrize("name", ARM_NAMES)
def test_python_loop_of_task_controller_and_plant_reproduces_simulate(name):
    """rac.TaskController stepped from Python on the scenario's plant (the payload event, the
    friction, the load identifier included) gives rac.simulate's run to 1e-9."""
    sc = rac.scenario(name)
    ctrl, plant = rac.TaskController(sc), sc.make_plant()
    n, dt = sc.steps(), sc.dt
    q, tau = np.empty((n + 1, sc.arm.dof)), np.empty((n + 1, sc.arm.dof))
    for k in range(n + 1):
        q[k] = plant.q
        tau[k] = ctrl.step(plant.q, plant.qd, k * dt)
        if k < n:
            plant.step(tau[k])
    r = rac.simulate(sc)
    assert np.abs(q - r.q).max() <= 1e-9
    assert np.abs(tau - r.tau).max() <= 1e-9 * np.abs(r.tau).max()
    if sc.identify:
        assert ctrl.load_events == pytest.approx(list(r.load_events))


def test_an_eight_joint_chain_loads_and_runs(tmp_path):
    """A 7-joint arm on a prismatic lift: 8 moving joints, one binding."""
    arm = _arm(tmp_path, "on_lift")
    assert arm.dof == 8 and arm.joint_types[0] == "prismatic"
    M = arm.mass_matrix(np.zeros(8))
    assert np.allclose(M, M.T) and np.linalg.eigvalsh(M).min() > 0
    sc = rac.Scenario.for_arm(arm, task="position", duration=2.0)
    r = rac.simulate(sc)
    assert not r.diverged and r.tau.shape == (2001, 8)
    assert r.metrics()["max_e_mm"] < 1.0


def test_result_of_an_arm_scenario_as_a_dataframe():
    pd = pytest.importorskip("pandas")
    r = rac.simulate(rac.scenario("ur5_pose"), duration=0.05)
    df = r.to_dataframe()
    assert isinstance(df, pd.DataFrame) and len(df) == len(r.t)
    assert {"q_6", "tau_6", "e_o_z", "P_hat_10", "status"} <= set(df.columns)
    assert np.array_equal(df["tau_6"].to_numpy(), r.tau[:, 5])
