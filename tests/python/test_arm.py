"""rac.Arm's interface: description, copies (payload, scaling), limits, bad input.

Dynamics values are checked against Pinocchio and MuJoCo in test_arm_oracles.py; here
the payload is checked against Pinocchio's appendBodyToJoint, scaling against its
definition, and every function's argument checks."""

import math

import numpy as np
import pytest

import rac
from rac.arm import ROBOTS_DIR, payload_parameters


@pytest.fixture(scope="module")
def panda():
    return rac.Arm.panda()


def test_panda_description(panda):
    assert panda.dof == 7 and panda.name == "panda"
    assert panda.joint_names == [f"panda_joint{i}" for i in range(1, 8)]
    assert panda.link_names == [f"panda_link{i}" for i in range(1, 8)]
    assert panda.joint_types == ["revolute"] * 7
    np.testing.assert_array_equal(panda.effort_limit, [87, 87, 87, 87, 12, 12, 12])
    np.testing.assert_array_equal(panda.damping, [0.003] * 7)
    np.testing.assert_array_equal(panda.friction, np.zeros(7))
    assert panda.lower[0] == -2.8973 and panda.upper[3] == -0.0698
    np.testing.assert_array_equal(panda.gravity_vector, [0, 0, -9.81])
    assert panda.parameters().shape == (70,) and panda.notes == ()
    np.testing.assert_allclose(panda.tip[:3, 3], [0, 0, 0.107])
    assert "panda" in repr(panda)


def test_ur5_and_two_link():
    ur5 = rac.Arm.ur5()
    assert ur5.dof == 6 and ur5.joint_names[0] == "shoulder_pan_joint"
    two = rac.Arm.two_link()
    assert two.dof == 2
    np.testing.assert_array_equal(two.gravity_vector, [0, -9.8, 0])
    assert all(math.isinf(x) for x in two.effort_limit)
    assert any("effort" in n for n in two.notes)


def test_description_round_trip(panda):
    d = panda.description()
    again = rac.Arm(d)
    np.testing.assert_array_equal(again.parameters(), panda.parameters())
    q = np.linspace(-1, 1, 7)
    np.testing.assert_array_equal(again.mass_matrix(q), panda.mass_matrix(q))


def test_payload_matches_pinocchio(panda):
    pin = pytest.importorskip("pinocchio")
    m, c = 0.8, np.array([0.01, -0.02, 0.05])
    Ic = np.array([[2e-3, 1e-4, 0], [1e-4, 3e-3, 0], [0, 0, 1e-3]])
    loaded = panda.with_payload(mass=m, com=c, inertia=Ic)
    model = pin.buildModelFromUrdf(str(ROBOTS_DIR / "panda.urdf"))
    model = pin.buildReducedModel(model, [8, 9], pin.neutral(model))
    tip = model.frames[model.getFrameId("panda_link8")].placement
    model.appendBodyToJoint(7, pin.Inertia(m, c, Ic), tip)
    data = model.createData()
    rng = np.random.default_rng(5)
    for _ in range(50):
        q, qd, a = rng.uniform(-2, 2, (3, 7))
        np.testing.assert_allclose(loaded.inverse_dynamics(q, qd, a), pin.rnea(model, data, q, qd, a),
                                   rtol=0, atol=1e-12)
    # parameters= is the same payload
    p = payload_parameters(m, c, Ic)
    np.testing.assert_array_equal(panda.with_payload(parameters=p).parameters(), loaded.parameters())
    np.testing.assert_array_equal(panda.parameters()[:60], loaded.parameters()[:60])  # only link 7 changes
    with pytest.raises(ValueError, match="mass must be finite and > 0"):
        panda.with_payload(mass=-1.0)
    with pytest.raises(ValueError, match="not both"):
        panda.with_payload(mass=1.0, parameters=p)
    with pytest.raises(ValueError, match="positive semi-definite"):
        payload_parameters(1.0, inertia=-np.eye(3))


def test_scaled(panda):
    q = np.linspace(-1, 1, 7)
    np.testing.assert_allclose(panda.scaled(2.0).mass_matrix(q), 2 * panda.mass_matrix(q), rtol=1e-14)
    np.testing.assert_allclose(panda.scaled(1.0, 1.0).parameters(), panda.parameters(), rtol=1e-14, atol=1e-16)
    # mass only: gravity (m c) scales, rotational inertia about the centre of mass stays
    s = panda.scaled(mass=1.5, inertia=1.0)
    np.testing.assert_allclose(s.gravity(q), 1.5 * panda.gravity(q), rtol=1e-13, atol=1e-13)
    th, ts = panda.parameters().reshape(7, 10), s.parameters().reshape(7, 10)
    for p, ps in zip(th, ts):
        c = p[1:4] / p[0]
        S = np.array([[0, -c[2], c[1]], [c[2], 0, -c[0]], [-c[1], c[0], 0]])
        I = lambda x: np.array([[x[4], x[5], x[7]], [x[5], x[6], x[8]], [x[7], x[8], x[9]]])  # noqa: E731
        np.testing.assert_allclose(I(ps) - ps[0] * S.T @ S, I(p) - p[0] * S.T @ S, atol=1e-14)
    with pytest.raises(ValueError, match="mass factor"):
        panda.scaled(0.0)
    with pytest.raises(ValueError, match="inertia factor"):
        panda.scaled(1.0, float("nan"))


def test_forward_dynamics_inverts_inverse_dynamics(panda):
    rng = np.random.default_rng(1)
    q, qd, qdd = rng.uniform(-1, 1, (3, 7))
    tau = panda.inverse_dynamics(q, qd, qdd)
    for method in ("aba", "crba"):
        np.testing.assert_allclose(panda.forward_dynamics(q, qd, tau, method=method), qdd, rtol=0, atol=1e-10)
    with pytest.raises(ValueError, match="method"):
        panda.forward_dynamics(q, qd, tau, method="euler")


def test_theta_argument_uses_other_parameters(panda):
    q, qd = np.linspace(-1, 1, 7), np.linspace(1, -1, 7)
    th2 = 2.0 * panda.parameters()
    np.testing.assert_allclose(panda.mass_matrix(q, theta=th2), 2 * panda.mass_matrix(q), rtol=1e-14)
    np.testing.assert_allclose(panda.coriolis_matrix(q, qd, theta=th2), 2 * panda.coriolis_matrix(q, qd),
                               rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(panda.gravity(q, theta=th2), 2 * panda.gravity(q), rtol=1e-14)
    with pytest.raises(ValueError, match=r"theta must have shape \(70,\)"):
        panda.mass_matrix(q, theta=np.ones(7))


def test_friction_and_limits(panda):
    qd = np.array([1.0, -2.0, 0, 0, 0, 0, 0])
    np.testing.assert_allclose(panda.friction_torque(qd), -0.003 * qd)
    q = np.zeros(7)
    v = panda.limit_violations(q, qd=np.full(7, 3.0), tau=np.zeros(7))
    assert any("panda_joint4" in s and "position" in s for s in v)  # joint 4's range excludes 0
    assert sum("velocity" in s for s in v) == 7
    assert panda.limit_violations(0.5 * (panda.lower + panda.upper)) == []


BAD = [np.full(7, np.nan), np.array([0, 0, 0, np.inf, 0, 0, 0.0])]


@pytest.mark.parametrize("call, arg", [
    (lambda a, x: a.mass_matrix(x), "q"),
    (lambda a, x: a.gravity(x), "q"),
    (lambda a, x: a.forward_kinematics(x), "q"),
    (lambda a, x: a.jacobian(x), "q"),
    (lambda a, x: a.coriolis_matrix(np.zeros(7), x), "qd"),
    (lambda a, x: a.bias_acceleration(np.zeros(7), x), "qd"),
    (lambda a, x: a.inverse_dynamics(np.zeros(7), np.zeros(7), x), "qdd"),
    (lambda a, x: a.inverse_dynamics_slotine_li(np.zeros(7), np.zeros(7), x, np.zeros(7)), "v"),
    (lambda a, x: a.regressor_slotine_li(np.zeros(7), np.zeros(7), np.zeros(7), x), "a"),
    (lambda a, x: a.forward_dynamics(np.zeros(7), np.zeros(7), x), "tau"),
    (lambda a, x: a.forward_dynamics(np.zeros(7), np.zeros(7), x, method="crba"), "tau"),
    (lambda a, x: a.friction_torque(x), "qd"),
    (lambda a, x: a.limit_violations(x), "q"),
])
def test_non_finite_and_bad_shapes_raise_naming_the_argument(panda, call, arg):
    for x in BAD:
        with pytest.raises(ValueError, match=f"{arg} must be finite"):
            call(panda, x)
    with pytest.raises(ValueError, match=rf"{arg} must have shape \(7,\)"):
        call(panda, np.zeros(6))
    # not real numbers: a TypeError naming the argument (python/src/values.hpp, the two-link rules)
    for x in ("zero", np.zeros(7, dtype=complex), np.zeros(7, dtype=bool), np.array(["0"] * 7),
              np.zeros(7, dtype="datetime64[s]")):
        with pytest.raises(TypeError, match=f"{arg} must be"):
            call(panda, x)


def test_bad_description_names_the_field(panda):
    d = panda.description()
    d["joints"][2]["placement"] = np.diag([2.0, 1.0, 1.0, 1.0])
    with pytest.raises(ValueError, match=r"joints\[2\].*placement"):
        rac.Arm(d)
    d = panda.description()
    d["joints"][1]["inertia"] = -d["joints"][1]["inertia"]
    with pytest.raises(ValueError, match=r"joints\[1\].*mass"):
        rac.Arm(d)
    d = panda.description()
    d["joints"][0]["type"] = "helical"
    with pytest.raises(ValueError, match=r"joints\[0\]\.type"):
        rac.Arm(d)
    d = panda.description()
    del d["joints"][0]["inertia"]
    with pytest.raises(ValueError, match=r"joints\[0\]\.inertia"):
        rac.Arm(d)
    with pytest.raises(ValueError, match="1 to 12"):
        rac.Arm({"joints": []})
    with pytest.raises(ValueError, match="description must be"):
        rac.Arm([1, 2])
    with pytest.raises(ValueError, match="mass must be"):
        panda.with_parameters(np.zeros(70))


def test_singular_mass_matrix_is_rejected(tmp_path):
    # link b's only mass sits on joint jb's axis: jb moves no inertia
    urdf = tmp_path / "r.urdf"
    urdf.write_text(
        '<?xml version="1.0"?><robot name="r"><link name="base"/>'
        '<link name="a"><inertial><origin xyz="1 0 0"/><mass value="1"/><inertia ixx="0" iyy="0" izz="0" ixy="0" '
        'ixz="0" iyz="0"/></inertial></link>'
        '<link name="b"><inertial><mass value="1"/><inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/>'
        '</inertial></link>'
        '<joint name="ja" type="continuous"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/></joint>'
        '<joint name="jb" type="continuous"><parent link="a"/><child link="b"/><origin xyz="1 0 0"/>'
        '<axis xyz="0 0 1"/></joint></robot>')
    with pytest.raises(ValueError, match="not positive definite.*joint 'jb'"):
        rac.Arm.from_urdf(urdf, "base", "b")


def test_from_urdf_errors_are_value_errors():
    with pytest.raises(ValueError, match="panda_finger_joint1"):
        rac.Arm.from_urdf(ROBOTS_DIR / "panda.urdf", "panda_link0", "panda_link8")
    with pytest.raises(ValueError, match="tip_link 'nope'"):
        rac.Arm.from_urdf(ROBOTS_DIR / "ur5.urdf", "base_link", "nope")


@pytest.mark.parametrize("n", list(range(1, 9)) + [12])
def test_every_joint_count(n):
    """Chains of 1..12 joints load into one binding (the count chosen at run time) and
    satisfy Y_sl theta = rnea (v = qd, a = qdd)."""
    joints = []
    for i in range(n):
        T = np.eye(4)
        T[:3, 3] = [0.0, 0.0, 0.3]
        joints.append({"name": f"j{i}", "type": "prismatic" if i == 1 else "revolute", "placement": T,
                       "axis": np.roll([1.0, 0, 0], i), "inertia": payload_parameters(1.0, (0.1, 0.0, 0.05),
                                                                                      0.01 * np.eye(3))})
    arm = rac.Arm({"name": f"r{n}", "joints": joints})
    assert arm.dof == n and type(arm.chain).__name__ == "SerialChain"
    rng = np.random.default_rng(n)
    q, qd, qdd = rng.normal(size=(3, n))
    np.testing.assert_allclose(arm.regressor_slotine_li(q, qd, qd, qdd) @ arm.parameters(),
                               arm.inverse_dynamics(q, qd, qdd), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("make, rank", [(rac.Arm.panda, 43), (rac.Arm.ur5, 36), (rac.Arm.two_link, 6)])
def test_base_parameters(make, rank):
    arm = make()
    b = arm.base_parameters()
    assert b.rank == rank and b.map.shape == (rank, 10 * arm.dof) and b.residual < 1e-12
    assert arm.base_parameters() is b  # computed once
    assert sorted(list(b.independent) + list(b.dependent)) == list(range(10 * arm.dof))
    theta = arm.parameters()
    rng = np.random.default_rng(9)
    for _ in range(20):  # fresh states, not the ones the map was fitted on
        q, qd, v, a = rng.uniform(-2, 2, (4, arm.dof))
        Y = arm.regressor_slotine_li(q, qd, v, a)
        np.testing.assert_allclose(b.regressor(Y) @ b.to_base(theta), Y @ theta, rtol=0,
                                   atol=1e-11 * max(1.0, np.abs(Y @ theta).max()))
    with pytest.raises(ValueError, match="theta must have shape"):
        b.to_base(np.ones(3))


def test_status_word(panda):
    mid = 0.5 * (panda.lower + panda.upper)
    z = np.zeros(7)
    assert panda.status(mid, z) == 0
    assert panda.status(np.full(7, np.nan), z) & int(rac.status.FAULT_NONFINITE)
    assert panda.status(z, z) & rac._core.CHAIN_POSITION_LIMIT  # joint 4 cannot be at 0
    assert panda.status(mid, np.full(7, 10.0)) == rac._core.CHAIN_VELOCITY_LIMIT
    assert panda.status(mid, z, tau=np.full(7, 100.0)) == rac._core.CHAIN_EFFORT_LIMIT
    assert panda.status(mid, z, tau=np.full(7, np.inf)) & int(rac.status.FAULT_NONFINITE)


def test_plant_is_rk4_of_forward_dynamics_with_friction(panda):
    dt = 2e-3
    plant = panda.plant(dt=dt, coulomb_eps=0.0)
    q0 = 0.5 * (panda.lower + panda.upper)
    qd0 = np.linspace(-0.5, 0.5, 7)
    tau = np.linspace(1.0, -1.0, 7)
    plant.reset(q0, qd0)
    f = lambda q, qd: panda.forward_dynamics(q, qd, tau + panda.friction_torque(qd))  # noqa: E731
    k1v, k1a = qd0, f(q0, qd0)
    k2v, k2a = qd0 + dt / 2 * k1a, f(q0 + dt / 2 * k1v, qd0 + dt / 2 * k1a)
    k3v, k3a = qd0 + dt / 2 * k2a, f(q0 + dt / 2 * k2v, qd0 + dt / 2 * k2a)
    k4v, k4a = qd0 + dt * k3a, f(q0 + dt * k3v, qd0 + dt * k3a)
    assert plant.step(tau) == 0
    np.testing.assert_allclose(plant.q, q0 + dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v), rtol=0, atol=1e-14)
    np.testing.assert_allclose(plant.qd, qd0 + dt / 6 * (k1a + 2 * k2a + 2 * k3a + k4a), rtol=0, atol=1e-12)
    assert plant.t == pytest.approx(dt)
    # a non-finite torque: fault status, state untouched
    q_before = plant.q
    assert plant.step(np.full(7, np.nan)) & int(rac.status.FAULT_NONFINITE)
    np.testing.assert_array_equal(plant.q, q_before)
    with pytest.raises(ValueError, match=r"tau must have shape \(7,\)"):
        plant.step(np.zeros(6))
    with pytest.raises(ValueError, match="method"):
        panda.plant(method="euler")
    with pytest.raises(ValueError, match="dt"):
        panda.plant(dt=0.0)


def test_plant_payload_switches_at_its_time(panda):
    p10 = payload_parameters(1.0, (0, 0, 0.05))
    plant = panda.plant(dt=1e-3)
    plant.reset(0.5 * (panda.lower + panda.upper), np.zeros(7))
    plant.attach_payload(p10, 0.0025)
    for _ in range(2):
        plant.step(np.zeros(7))
        assert not plant.payload_attached
        np.testing.assert_array_equal(plant.parameters(), panda.parameters())
    plant.step(np.zeros(7))
    plant.step(np.zeros(7))  # starts at t = 0.003 >= 0.0025
    assert plant.payload_attached
    np.testing.assert_allclose(plant.parameters(), panda.with_payload(parameters=p10).parameters(), rtol=1e-15)


def test_crba_forward_dynamics_is_nan_on_a_singular_mass_matrix():
    """C++ forward_dynamics_crba (rac/chain/aba.hpp) on a parameter set whose M is not
    positive definite returns NaN in every entry, never the solve of a partial Cholesky
    factor (it returned finite numbers before); rac.Arm names theta."""
    arm = rac.Arm.panda()
    z = np.zeros(7)
    massless_end = arm.parameters().copy()
    massless_end[60:70] = 0.0
    for theta in (massless_end, np.zeros(70)):
        assert np.all(np.isnan(arm._chain.forward_dynamics_crba(z, z, z, theta)))
        with pytest.raises(ValueError, match="theta"):
            arm.forward_dynamics(z, z, z, method="crba", theta=theta)
    np.testing.assert_allclose(arm._chain.forward_dynamics_crba(z, z, z, arm.parameters()),
                               arm.forward_dynamics(z, z, z), rtol=0, atol=1e-9)
