"""Task-space scenarios on N-joint arms (issue 10) from Python: rac.simulate on
panda_payload / ur5_pose (outcomes with the claim's bounds), save/load, the generated
C++ robot headers against the URDF loader, bad input naming its field, and MuJoCo
(M, bias forces, tip pose and last link against the chain model; both scenarios' metrics
within 10 % of rac's plant; the trajectories equal sample by sample on a short run)."""

import math

import numpy as np
import pytest

import rac
from rac import _core
from rac.task_scenarios import TaskResult, simulate_task


@pytest.fixture(scope="module")
def panda():
    return rac.simulate("panda_payload")


def test_panda_payload_outcomes(panda):
    r = panda
    assert isinstance(r, TaskResult)
    n = len(r.t)
    assert n == 10001 and r.q.shape == (n, 7) and r.tau.shape == (n, 7) and r.P_hat.shape == (n, 10)
    m = r.metrics()
    assert m["max_e_mm"] < 1.0, m
    assert m["recovery_s"] <= 0.5, m
    assert m["torque_ratio"] <= 1.0 + 1e-12, m
    assert m["chattering"] <= 0.05, m
    assert not m["diverged"]
    assert r.payload_true[0] == pytest.approx(2.0)


def test_panda_payload_mass_with_exact_arm():
    # With the stated 20 % arm error the payload estimate absorbs the arm's gravity
    # error (it reaches the 3 kg prior bound); with the exact nominal arm it is the payload.
    r = simulate_task("panda_payload", nominal_scale=1.0)
    assert r.metrics()["adaptive_mass_9s"] == pytest.approx(2.0, rel=0.05)


def test_ur5_pose_outcomes():
    r = rac.simulate("ur5_pose")
    m = r.metrics()
    assert m["max_e_mm"] < 1.0 and m["max_e_deg"] < 0.1, m
    assert m["torque_ratio"] <= 1.0 + 1e-12 and m["chattering"] <= 0.05, m


def test_save_load(panda, tmp_path):
    p = panda.save(tmp_path / "panda.npz")
    back = TaskResult.load(p)
    assert back.name == "panda_payload"
    for k in ("t", "q", "tau", "e_p", "P_hat", "status"):
        np.testing.assert_array_equal(getattr(back, k), getattr(panda, k))
    a, b = back.metrics(), panda.metrics()
    assert a.pop("payload_com_9s_m") == b.pop("payload_com_9s_m")
    assert a == pytest.approx(b, nan_ok=True)


def test_generated_headers_match_the_urdf_loader():
    arm = rac.Arm.panda()
    loop = _core.task_loop("panda_payload")
    rng = np.random.default_rng(1)
    for _ in range(10):
        q = np.asarray(loop.q0) + rng.uniform(-0.3, 0.3, 7)
        np.testing.assert_allclose(loop.mass_matrix(q), arm.mass_matrix(q), rtol=0, atol=1e-12)


def test_bad_input():
    with pytest.raises(ValueError, match="scenario"):
        simulate_task("kuka_payload")
    with pytest.raises(ValueError, match="law"):
        simulate_task("panda_payload", law="pid", duration=0.01)
    with pytest.raises(ValueError, match="payload_mass"):
        simulate_task("panda_payload", payload_mass=-1.0, duration=0.01)
    with pytest.raises(ValueError, match="nominal_scale"):
        simulate_task("panda_payload", nominal_scale=0.0, duration=0.01)


def test_laws_run():
    for law in ("computed_torque", "adaptive", "robust", "pd_gravity"):
        r = simulate_task("panda_payload", law=law, duration=1.0)
        assert np.isfinite(r.tau).all() and not r.diverged


mujoco = pytest.importorskip("mujoco")

# MuJoCo (rac.mujoco.MujocoChainPlant) against rac's chain plant, the same controller on
# both. Measured (mujoco 4.0.1, docs/mujoco.md): every metric equal to 4 digits, the
# trajectories equal to 2e-15 rad and the torques to 1e-11 N m over the 10 s runs.
# The former adapter gave RMS 0.50 mm against 0.20 mm (panda_payload): it gave MuJoCo's
# last moving body rac's merged last link (link 7 + hand + fingers) + payload while
# MuJoCo keeps the hand and fingers as bodies of their own (0.76 kg counted twice).

MUJOCO_METRICS = {  # metric -> absolute floor (the 10 % is relative to rac's figure)
    "max_e_mm": 0.0, "rms_e_mm": 0.0, "torque_ratio": 0.0, "chattering": 0.0,
    "recovery_s": 1e-3,  # one sample: the recovery time is counted in samples and may be 0
}


def test_mujoco_model_matches_chain():
    from rac.mujoco import check_chain_model

    for name in ("panda_payload", "ur5_pose"):
        d = check_chain_model(name, samples=10)
        assert d["M_rel"] < 1e-9 and d["bias_rel"] < 1e-9, (name, d)
        assert d["tip_pos_m"] < 1e-12 and d["tip_R"] < 1e-12, (name, d)
        # MuJoCo's bodies from the last joint on == rac's merged last link, and again
        # with the payload attached (the former adapter: 0.22, the hand counted twice)
        assert d["last_link_rel"] < 1e-12 and d["last_link_payload_rel"] < 1e-12, (name, d)


@pytest.fixture(scope="module")
def panda_mujoco():
    from rac.mujoco import simulate_task_mujoco

    return simulate_task_mujoco("panda_payload")


@pytest.fixture(scope="module")
def ur5():
    return rac.simulate("ur5_pose")


@pytest.fixture(scope="module")
def ur5_mujoco():
    from rac.mujoco import simulate_task_mujoco

    return simulate_task_mujoco("ur5_pose")


def test_mujoco_panda_payload_meets_the_claim(panda_mujoco):
    b = panda_mujoco.metrics()
    assert b["max_e_mm"] < 1.0 and b["recovery_s"] <= 0.5 and b["torque_ratio"] <= 1.0 + 1e-12, b
    assert b["chattering"] <= 0.05, b


@pytest.mark.parametrize("name", ["panda_payload", "ur5_pose"])
def test_mujoco_metrics_within_10_percent_of_rac(name, request):
    """Issue 10's agreement: each metric of the MuJoCo run within 10 % of rac's plant's."""
    a = request.getfixturevalue("panda" if name == "panda_payload" else "ur5").metrics()
    b = request.getfixturevalue(name.split("_")[0] + "_mujoco").metrics()
    floors = dict(MUJOCO_METRICS, max_e_after_event_mm=0.0)
    if name == "ur5_pose":
        floors["max_e_deg"] = 0.0  # the Panda's task is position only
        # the tool is there from t = 0: no payload event, so neither run has a recovery time
        # or an error after the event
        for k in ("recovery_s", "max_e_after_event_mm"):
            assert k not in a and k not in b, k
            floors.pop(k)
    assert not b["diverged"]
    floors["payload_mass_9s"] = 0.0  # the estimate the result reports (the load identifier's where it runs)
    for k, floor in floors.items():
        assert math.isfinite(a[k]), (k, a[k])
        assert b[k] == pytest.approx(a[k], rel=0.10, abs=floor), (name, k, a[k], b[k])


# Sample by sample, on a short run with the payload event inside it: the state, task
# errors and torques of the two plants at every controller sample. Tolerances 1e-9 rad,
# 1e-9 m, 1e-9 rad, 1e-6 N m: measured 2e-15, 7e-16, 1e-15, 1e-11; applying the friction
# once per MuJoCo step instead of at each RK4 stage (the former adapter) gives 3e-5 rad
# and 1e-6 m within 10 ms and fails it.
SAMPLE_TOL = {"q": 1e-9, "qd": 1e-9, "e_p": 1e-9, "e_o": 1e-9, "tau": 1e-6}


def _sample_differences(name, duration, payload_time, **kw):
    from rac.mujoco import simulate_task_mujoco

    a = simulate_task(name, duration=duration, payload_time=payload_time)
    b = simulate_task_mujoco(name, duration=duration, payload_time=payload_time, **kw)
    assert len(a.t) == len(b.t) == int(round(duration / a.dt)) + 1
    np.testing.assert_array_equal(a.t, b.t)
    return {k: float(np.abs(getattr(a, k) - getattr(b, k)).max()) for k in SAMPLE_TOL}


@pytest.mark.parametrize("name, payload_time", [("panda_payload", 0.3), ("ur5_pose", 0.0)])
def test_mujoco_trajectory_equals_rac_sample_by_sample(name, payload_time):
    d = _sample_differences(name, 0.6, payload_time)
    for k, tol in SAMPLE_TOL.items():
        assert d[k] <= tol, (name, k, d[k], tol)


def test_sample_check_catches_friction_applied_once_per_step():
    d = _sample_differences("panda_payload", 0.05, 0.3, friction_in_stages=False)
    assert d["q"] > 1e3 * SAMPLE_TOL["q"], d


def test_mujoco_passive_callback_is_restored_after_a_step():
    # MuJoCo's mjcb_passive is process-wide: the chain plant installs its friction only
    # while it steps and puts back whatever was there.
    from rac.mujoco import MujocoChainPlant

    def other(m, d):
        pass

    loop = _core.task_loop("ur5_pose")
    plant = MujocoChainPlant(loop)
    plant.set_state(np.asarray(loop.q0), np.full(6, 0.1))
    mujoco.set_mjcb_passive(other)
    try:
        plant.step(np.zeros(6), 2)
        assert mujoco.get_mjcb_passive() is other
    finally:
        mujoco.set_mjcb_passive(None)
    plant.step(np.zeros(6), 1)
    assert mujoco.get_mjcb_passive() is None
