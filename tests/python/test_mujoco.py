"""MuJoCo as an independent plant (rac.mujoco): the model, open loop, closed loop.

Measured with this code (mujoco 4.0.1, inertia_ratio 1e-9, docs/mujoco.md):
  M        MuJoCo - rac = the tip inertias exactly, [[I1 + I2, I2], [I2, I2]],
           2e-9 kg m^2 at most for Table 1; after removing them 1e-15
  C qd + G max difference 3e-14 N m on 200 random states
  open loop 2 s of sinusoidal torques: max |q_mj - q_rac| 7e-8 rad, proportional
           to inertia_ratio (7e-5 at 1e-6, 7e-11 at 1e-12): the integrators agree
  closed loop without Coulomb friction (tuned, 2 s): e equal to 1.5e-10 m, tau to
           1e-5 N m (the adapter samples, delays, filters and logs as rac::Simulation)
"""

import math
import sys

import numpy as np
import pytest

import rac

mujoco = pytest.importorskip("mujoco", reason="MuJoCo not installed: pip install rac-control[mujoco]")

from rac.mujoco import DEFAULT_INERTIA_RATIO, MujocoPlant, build_model, simulate_mujoco  # noqa: E402
from rac.scenarios import with_delay, with_payload  # noqa: E402

OTHER_ARM = dict(l1=0.7, l2=1.3, m1=2.0, m2=0.5, g=9.81)


def no_coulomb(sc):
    """Copy of sc with F_s = 0: the one term the two plants model differently."""
    sc = sc.copy()
    terms = sc.terms
    terms.F_s = [0.0, 0.0]
    sc.terms = terms
    return sc


def tip_inertia(arm, ratio=DEFAULT_INERTIA_RATIO):
    """What the tiny tip inertias add to M: [[I1 + I2, I2], [I2, I2]]."""
    I1, I2 = ratio * arm.m1 * arm.l1 ** 2, ratio * arm.m2 * arm.l2 ** 2
    return np.array([[I1 + I2, I2], [I2, I2]])


# ---- the model --------------------------------------------------------------------------
def test_model_carries_the_arm_parameters():
    arm = rac.ArmParameters(**OTHER_ARM)
    terms = rac.UnstructuredTerms(F_d=[2.0, 3.0], F_s=[1.0, 0.5])
    m = build_model(arm, terms, timestep=5e-4)
    assert m.nq == m.nv == m.nu == 2
    assert m.opt.timestep == 5e-4
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    np.testing.assert_array_equal(m.opt.gravity, [0.0, -9.81, 0.0])
    np.testing.assert_array_equal(m.body_mass[1:], [2.0, 0.5])
    np.testing.assert_array_equal(m.body_ipos[1:, 0], [0.7, 1.3])  # masses at the link tips
    np.testing.assert_array_equal(m.jnt_axis, [[0, 0, 1], [0, 0, 1]])
    np.testing.assert_array_equal(m.dof_damping, [2.0, 3.0])
    np.testing.assert_array_equal(m.dof_frictionloss, [1.0, 0.5])
    assert not m.actuator_ctrllimited.any()


@pytest.mark.parametrize("arm_fields", [None, OTHER_ARM], ids=["table1", "other"])
def test_mass_matrix_and_bias_forces_equal_rac_on_random_states(rng, arm_fields):
    arm = rac.table1_arm() if arm_fields is None else rac.ArmParameters(**arm_fields)
    th = rac.theta(arm)
    p = MujocoPlant(arm, rac.UnstructuredTerms.none())
    dM = dM_raw = dB = 0.0
    for _ in range(200):
        q, qd = rng.uniform(-math.pi, math.pi, 2), rng.uniform(-5.0, 5.0, 2)
        p.set_state(q, qd)
        M_mj, b_mj = p.mass_matrix(), p.bias_forces()
        M = rac.mass_matrix(th, q)
        b = rac.coriolis_matrix(th, q, qd) @ qd + rac.gravity(th, q)
        dM_raw = max(dM_raw, np.abs(M_mj - M).max())
        dM = max(dM, np.abs(M_mj - M - tip_inertia(arm)).max())
        dB = max(dB, np.abs(b_mj - b).max())
        np.testing.assert_allclose(p.X, rac.forward_kinematics(arm.l1, arm.l2, q), rtol=0, atol=1e-14)
    assert dM <= 1e-12  # measured 1e-15: MuJoCo's M is rac's plus the tip inertias, exactly
    assert dM_raw <= 3e-9  # measured 2e-9 (Table 1): the whole effect of the tiny inertia on M
    assert dB <= 1e-11  # measured 3e-14 N m with |qd| <= 5 rad/s


# ---- open loop ----------------------------------------------------------------------------
def open_loop(terms, inertia_ratio=DEFAULT_INERTIA_RATIO, seconds=2.0, dt=1e-3):
    mj = MujocoPlant(rac.table1_arm(), terms, timestep=dt, inertia_ratio=inertia_ratio)
    pl = rac.Plant(rac.table1_arm(), terms)
    q0 = np.array([0.3, 1.2])
    mj.set_state(q0, [0.0, 0.0])
    pl.q, pl.qd = q0, [0.0, 0.0]
    dq = dqd = 0.0
    for k in range(int(round(seconds / dt))):
        t = k * dt
        tau = np.array([15.0 + 20.0 * math.sin(2.0 * t), 8.0 * math.cos(3.0 * t)])  # ZOH per period
        mj.step(tau, dt)
        pl.step(tau, dt)
        dq = max(dq, np.abs(mj.q - pl.q).max())
        dqd = max(dqd, np.abs(mj.qd - pl.qd).max())
    travelled = np.abs(pl.q - q0).max()
    return dq, dqd, travelled


OPEN_LOOP_TERMS = {
    "frictionless": rac.UnstructuredTerms.none(),
    "viscous": rac.UnstructuredTerms(F_s=[0.0, 0.0], T_d=rac.Disturbance(constant=[0.0, 0.0])),
    "viscous_and_T_d": rac.UnstructuredTerms(F_s=[0.0, 0.0]),
}


@pytest.mark.parametrize("case", list(OPEN_LOOP_TERMS))
def test_open_loop_trajectories_agree(case):
    dq, dqd, travelled = open_loop(OPEN_LOOP_TERMS[case])
    assert travelled > 0.5  # the arm really moves (rad)
    assert dq <= 1e-6, dq  # measured 7e-8 rad (frictionless), 5e-9 (viscous)
    assert dqd <= 1e-5, dqd  # measured 7e-7 rad/s, 3e-9


def test_open_loop_difference_is_the_tip_inertia():
    # Both plants are RK4 at the same step: what is left scales with the inertia.
    err = {r: open_loop(OPEN_LOOP_TERMS["frictionless"], inertia_ratio=r)[0] for r in (1e-12, 1e-9, 1e-6)}
    assert err[1e-12] <= 1e-9  # measured 7e-11 rad
    assert 900.0 <= err[1e-6] / err[1e-9] <= 1100.0  # measured 1000: linear in the inertia


def test_frictionloss_is_dry_friction_of_level_F_s():
    # Held still by frictionloss below F_s, moving above it: MuJoCo's dry friction.
    terms = rac.UnstructuredTerms(F_d=[0.0, 0.0], F_s=[1.0, 1.0], T_d=rac.Disturbance(constant=[0.0, 0.0]))
    arm = rac.ArmParameters(l1=1.0, l2=1.0, m1=1.0, m2=1.0, g=0.0)
    for tau, moves in ((0.5, False), (2.0, True)):
        p = MujocoPlant(arm, terms)
        p.set_state([0.0, 0.5], [0.0, 0.0])
        for _ in range(200):
            p.step([0.0, tau], 1e-3)
        assert (abs(p.q[1] - 0.5) > 1e-3) == moves, (tau, p.q)


# ---- closed loop -------------------------------------------------------------------------
def _variants():
    base = no_coulomb(rac.scenario("tuned"))
    out = {"plain": base, "delay2_payload": with_payload(with_delay(base, 2), time=1.0, m2_scale=1.5)}
    sc = base.copy()
    sensor = sc.sensor
    sensor.x_noise_std, sensor.encoder_resolution, sensor.measure_x_dot = 1e-4, 1e-4, True
    sc.sensor = sensor
    out["noise_encoder_xdot"] = sc
    sc = base.copy()
    sc.substeps, sc.log_every = 4, 7
    out["substeps_decimated"] = sc
    if hasattr(rac._core, "XFilterConfig"):  # the X filter stage of rac/filters.hpp
        for kind, extra in (("low_pass", {}), ("alpha_beta", {"pass_x_dot": True}),
                            ("complementary", {"lengths": [0.9, 0.9]}),
                            ("complementary_ab", {"lengths": [0.9, 0.9]})):
            if kind not in rac._core.XFilterKind.__members__:
                continue
            sc = out["noise_encoder_xdot"].copy()
            sensor = sc.sensor
            sensor.measure_x_dot = False
            sensor.x_filter = rac._core.XFilterConfig(kind=kind, **extra)
            sc.sensor = sensor
            out["x_filter_" + kind] = sc
    return out


@pytest.mark.parametrize("case", list(_variants()))
def test_closed_loop_reproduces_rac_simulate_without_coulomb_friction(case):
    sc = _variants()[case]
    a = rac.simulate(sc, duration=2.0)
    b = simulate_mujoco(sc, duration=2.0)
    assert isinstance(b, rac.SimulationResult)
    np.testing.assert_array_equal(a.t, b.t)
    np.testing.assert_array_equal(a.status, b.status)
    # What is left is the 1e-9 tip inertia, amplified by the loop gains.
    assert np.abs(a.e - b.e).max() <= 1e-8  # measured 1.5e-10 m
    assert np.abs(a.tau - b.tau).max() <= 1e-4  # measured 9e-6 N m
    assert np.abs(a.P_hat - b.P_hat).max() <= 1e-5  # measured 8e-7 (Gamma 2e4 on P_hat 4, 5)
    assert np.nanmax(np.abs(a.V - b.V)) <= 1e-6  # measured 4e-8
    assert b.P_true is not None and np.allclose(b.P_true, a.P_true)


def test_payload_and_delay_change_the_mujoco_run():
    # Guards the test above: the variants must differ from the plain run.
    v = _variants()
    plain = simulate_mujoco(v["plain"], duration=2.0)
    other = simulate_mujoco(v["delay2_payload"], duration=2.0)
    assert np.abs(plain.e - other.e)[plain.t >= 1.0].max() > 1e-5


def test_tuned_meets_its_targets_on_mujoco():
    r = simulate_mujoco("tuned")
    s = r.summary(threshold_mm=1.0, after=1.0)
    assert not s.diverged and s.fault_samples == 0
    assert r.t[-1] == pytest.approx(10.0)
    assert max(s.max_error_mm) < 1.0, s.max_error_mm
    assert max(s.peak_tau_Nm) <= 35.0 + 1e-9, s.peak_tau_Nm
    assert max(s.chattering_Nm) <= 0.5, s.chattering_Nm
    assert s.meets_claim
    assert r.name == "tuned (MuJoCo)"


def test_divergence_is_reported_like_rac():
    r = simulate_mujoco("paper_literal", duration=2.0)
    assert r.diverged
    assert 0.5 <= r.divergence_time <= 0.8, r.divergence_time  # rac: 0.606 s
    assert np.isfinite(r.e).all() and r.t[-1] < r.divergence_time


def test_missing_mujoco_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "mujoco", None)  # import mujoco now raises ImportError
    with pytest.raises(ImportError, match=r"pip install 'rac-control\[mujoco\]'"):
        build_model()
