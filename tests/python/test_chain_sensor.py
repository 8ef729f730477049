"""The sensor pipeline of the N-joint closed loop (rac/sensor.hpp): encoder resolution,
velocity by differentiation, delay, the velocity low-pass, joint and tip noise, dropout,
checked against an independent Python implementation of the same formulas around
rac.TaskController and the scenario's plant, and the outcomes of the noisy runs."""

import math

import numpy as np
import pytest

import rac


def _short(name, duration=1.0, **sensor):
    sc = rac.scenario(name)
    sc.duration = duration
    for k, v in sensor.items():
        setattr(sc.sensor, k, v)
    return sc


def _python_loop(sc):
    """The sensor of rac/sensor.hpp written again in numpy (no noise: quantisation,
    velocity difference, delay, low-pass), around TaskController and the plant."""
    s = sc.sensor
    ctrl, plant = rac.TaskController(sc), sc.make_plant()
    n, dt = sc.steps(), sc.dt
    a = 1.0 - math.exp(-2.0 * math.pi * s.velocity_cutoff * dt) if s.velocity_cutoff else 1.0
    w = s.position_crossover
    if w is None:  # derived: sigma_v / sigma_q within [2 pi, 0.5 / dt]; none without position noise
        sq = math.hypot(s.q_noise_std, s.encoder_resolution / math.sqrt(12.0))
        w = 0.0 if sq == 0 or s.velocity == "difference" else min(0.5 / dt, max(2 * math.pi, s.qd_noise_std / sq))
    b = 1.0 - math.exp(-w * dt) if w else 1.0
    ring, q_prev, y, z = [], None, None, None
    tau = np.empty((n + 1, sc.arm.dof))
    for k in range(n + 1):
        q = plant.q.copy()
        if s.encoder_resolution > 0:
            q = s.encoder_resolution * np.round(q / s.encoder_resolution)
        if s.velocity == "difference":
            qd = np.zeros_like(q) if q_prev is None else (q - q_prev) / dt
            q_prev = q
        else:
            qd = plant.qd.copy()
        ring.append((q, qd))
        qm, qdm = ring[max(0, len(ring) - 1 - s.delay_samples)]
        y = qdm.copy() if y is None else y + a * (qdm - y)
        if z is None:
            z = qm.copy()
        else:
            z = z + dt * y
            z = z + b * (qm - z)
        tau[k] = ctrl.step(z, y, k * dt)
        if k < n:
            plant.step(tau[k])
    return tau


@pytest.mark.parametrize("name", ["panda_payload", "ur5_pose"])
@pytest.mark.parametrize("sensor", [
    dict(delay_samples=2),
    dict(encoder_resolution=2 * math.pi / 2**16),
    dict(velocity="difference", encoder_resolution=2 * math.pi / 2**20, velocity_cutoff=80.0),
    dict(velocity_cutoff=40.0, delay_samples=1),
])
def test_noiseless_sensor_equals_an_independent_python_pipeline(name, sensor):
    sc = _short(name, 0.6, **sensor)
    r = rac.simulate(sc)
    tau = _python_loop(sc)
    assert np.abs(tau - r.tau).max() <= 1e-9 * np.abs(r.tau).max()


def test_a_perfect_sensor_leaves_the_run_bitwise_unchanged():
    """Every estimator parameter left to be derived (None) gives no filter for a
    noiseless sensor: the run equals the one with the estimators off, bitwise."""
    a = rac.simulate(_short("panda_payload", 0.5))
    b = rac.simulate(_short("panda_payload", 0.5, velocity_cutoff=0.0, x_time_constant=0.0))
    assert np.array_equal(a.tau, b.tau) and np.array_equal(a.q, b.q)


def test_the_delay_holds_the_first_sample():
    """With d samples of delay the controller reads the first sample d + 1 times: its
    first d + 1 steps see the same measurement (the arm moves under the first torque,
    the torques differ only through the reference and the estimate)."""
    d = 3
    sc = _short("ur5_pose", 0.05, delay_samples=d)
    r = rac.simulate(sc)
    ctrl, plant = rac.TaskController(_short("ur5_pose", 0.05)), sc.make_plant()
    q0, qd0 = plant.q.copy(), plant.qd.copy()
    for k in range(d + 1):
        assert np.array_equal(r.tau[k], ctrl.step(q0, qd0, k * sc.dt)), k
    assert not np.array_equal(r.tau[d + 1], ctrl.step(q0, qd0, (d + 1) * sc.dt))


def test_noise_is_seeded_and_reproducible():
    a = rac.simulate(_short("panda_payload", 0.3, q_noise_std=1e-5, qd_noise_std=1e-3, seed=7))
    b = rac.simulate(_short("panda_payload", 0.3, q_noise_std=1e-5, qd_noise_std=1e-3, seed=7))
    c = rac.simulate(_short("panda_payload", 0.3, q_noise_std=1e-5, qd_noise_std=1e-3, seed=8))
    assert np.array_equal(a.tau, b.tau)
    assert not np.array_equal(a.tau, c.tau)


@pytest.mark.parametrize("estimator", ["filter", "auto"])
def test_the_derived_estimator_cuts_the_torque_noise_of_a_noisy_velocity(estimator):
    """qd noise 1e-3 rad/s: the derived low-pass (estimator "filter") and the derived
    observer (the default for a noisy velocity) against no estimator (0 Hz)."""
    raw = rac.simulate(_short("panda_payload", 1.0, qd_noise_std=1e-3, velocity_cutoff=0.0)).metrics()
    r = rac.simulate(_short("panda_payload", 1.0, qd_noise_std=1e-3, estimator=estimator))
    assert r.estimator == ("filter" if estimator == "filter" else "observer")
    w = np.asarray(r.observer_intensity)
    assert w.shape == (7,)
    assert (r.velocity_cutoff > 0) == (estimator == "filter") and bool((w > 0).all()) == (estimator == "auto")
    assert r.metrics()["chattering"] < 0.5 * raw["chattering"]


def test_a_joint_dropout_gives_a_safe_torque_and_the_fault_status():
    sc = _short("panda_payload", 1.0, dropout_start=0.5, dropout_duration=0.02, dropout_joints=True)
    r = rac.simulate(sc)
    assert np.isfinite(r.tau).all() and not r.diverged
    k = np.searchsorted(r.t, 0.505)
    assert r.status[k] & rac._core.status.FAULT_NONFINITE
    assert not r.status[np.searchsorted(r.t, 0.6)] & rac._core.status.FAULT_MASK  # and back after it


@pytest.mark.parametrize("field,value", [("q_noise_std", -1.0), ("qd_noise_std", math.nan),
                                         ("encoder_resolution", math.inf), ("delay_samples", -1),
                                         ("velocity", "guess"), ("velocity_cutoff", -3.0),
                                         ("estimator", "kalman"), ("observer_intensity", 0.0),
                                         ("observer_intensity", math.nan)])
def test_bad_sensor_fields_are_refused_naming_the_field(field, value):
    sc = _short("panda_payload")
    setattr(sc.sensor, field, value)
    with pytest.raises((ValueError, TypeError), match=field):
        sc.validate()


def test_sensor_round_trips_through_toml(tmp_path):
    sc = _short("ur5_pose", 0.3, q_noise_std=1e-5, qd_noise_std=1e-3, encoder_resolution=2 * math.pi / 2**20,
                delay_samples=1, velocity_cutoff=55.0)
    rac.save_scenario(sc, tmp_path / "s.toml")
    back = rac.load_scenario(tmp_path / "s.toml")
    assert back.sensor == sc.sensor
    assert np.array_equal(rac.simulate(back).tau, rac.simulate(sc).tau)


def test_tip_noise_reaches_the_torque_unfiltered_and_the_derived_filter_holds_it():
    """0.1 mm of tip noise without the complementary filter chatters more than 10x the
    noiseless run (the study's noise_0.1mm condition asked this before the filter became
    the default); the derived filter brings it below a fifth of the unfiltered figure."""
    nominal = rac.simulate(_short("panda_payload", 1.0)).metrics()["chattering"]
    raw = rac.simulate(_short("panda_payload", 1.0, x_noise_std=1e-4, x_time_constant=0.0)).metrics()["chattering"]
    filt = rac.simulate(_short("panda_payload", 1.0, x_noise_std=1e-4)).metrics()["chattering"]
    assert raw > 10 * nominal
    assert filt < 0.2 * raw


def _observer_gain(dt, sq, sv, w, measured):
    """The steady-state Kalman gain of rac/sensor.hpp observer_gain, by numpy: state
    [q, qd, d], d a random walk of intensity w; measured q (and qd when measured)."""
    F = np.array([[1.0, dt, dt * dt / 2], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
    H = np.eye(3)[:2] if measured else np.eye(3)[:1]
    R = np.diag([sq ** 2, sv ** 2]) if measured else np.diag([sq ** 2])
    Q = np.diag([0.0, 0.0, w * dt])
    P = np.diag([sq ** 2, sv ** 2 if measured else sq ** 2 / dt ** 2, 1.0])
    for _ in range(200000):
        Pm = F @ P @ F.T + Q
        L = Pm @ H.T @ np.linalg.inv(H @ Pm @ H.T + R)
        Pn = (np.eye(3) - L @ H) @ Pm
        Pn = 0.5 * (Pn + Pn.T)
        done = np.abs(Pn - P).max() < 1e-13 * np.abs(Pn).max()
        P = Pn
        if done:
            break
    return L if measured else np.hstack([L, np.zeros((3, 1))])


def _python_observer_loop(sc):
    """The joint observer of rac/chain/joint_observer.hpp written again in numpy (a
    deterministic sensor: quantised position, velocity by difference), around
    TaskController and the plant; the nominal model through Arm.forward_dynamics."""
    s = sc.sensor
    ctrl, plant = rac.TaskController(sc), sc.make_plant()
    n, dt, N, D = sc.steps(), sc.dt, sc.arm.dof, s.delay_samples
    theta = sc.arm.parameters() * sc.nominal_scale
    L = _observer_gain(dt, s.encoder_resolution / math.sqrt(12.0), 0.0, s.observer_intensity, False)

    def predict(q, qd, d, tau):
        a = sc.arm.forward_dynamics(q, qd, tau, theta=theta) + d
        return q + dt * qd + 0.5 * dt * dt * a, qd + dt * a

    samples, taus, x = [], [], None
    tau = np.empty((n + 1, N))
    q_prev = None
    for k in range(n + 1):
        q = s.encoder_resolution * np.round(plant.q / s.encoder_resolution)
        qd = np.zeros(N) if q_prev is None else (q - q_prev) / dt
        q_prev = q
        samples.append((q, qd))
        qm, qdm = samples[max(0, k - D)]
        if k < D:
            qc, qdc = qm, qdm
        else:
            if x is None:
                x = [qm.copy(), qdm.copy(), np.zeros(N)]
            else:
                j = k - D - 1  # the torque held over [t_{k-D-1}, t_{k-D}]
                qh, qdh = predict(x[0], x[1], x[2], taus[j] if j >= 0 else np.zeros(N))
                r = qm - qh
                x = [qh + L[0, 0] * r, qdh + L[1, 0] * r, x[2] + L[2, 0] * r]
            qc, qdc = x[0], x[1]
            for j in range(k - D, k):
                qc, qdc = predict(qc, qdc, x[2], taus[j])
        tau[k] = ctrl.step(qc, qdc, k * dt)
        taus.append(tau[k].copy())
        if k < n:
            plant.step(tau[k])
    return tau


@pytest.mark.parametrize("name,delay", [("panda_payload", 0), ("ur5_pose", 2)])
def test_the_observer_equals_an_independent_python_pipeline(name, delay):
    sc = _short(name, 0.6, velocity="difference", encoder_resolution=2 * math.pi / 2**16, delay_samples=delay,
                observer_intensity=1e-2)
    r = rac.simulate(sc)
    assert r.estimator == "observer" and np.array_equal(r.observer_intensity, np.full(sc.arm.dof, 1e-2))
    tau = _python_observer_loop(sc)
    assert np.abs(tau - r.tau).max() <= 1e-9 * np.abs(r.tau).max()


@pytest.mark.parametrize("name", ["panda_payload", "ur5_pose"])
def test_joint_noise_encoder_and_delay_meet_the_claim(name):
    """The issue's joint sensor (1e-5 rad, 1e-3 rad/s, encoder 2 pi / 2^20, one sample of
    delay), 10 s, every estimator parameter derived: error below 1 mm from 1 s on
    (outside the 0.5 s after the payload event), orientation below 0.1 deg, chattering at
    most 0.05 N m/sample."""
    sc = _short(name, 10.0, q_noise_std=1e-5, qd_noise_std=1e-3, encoder_resolution=2 * math.pi / 2**20,
                delay_samples=1)
    r = rac.simulate(sc)
    m = r.metrics()
    assert r.estimator == "observer" and not r.diverged
    assert m["max_e_mm"] < 1.0
    if name == "ur5_pose":
        assert m["max_e_deg"] < 0.1
    assert m["chattering"] <= 0.05
