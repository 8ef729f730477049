"""rac.Arm (SerialChain<N>) against Pinocchio, MuJoCo and rac's two-link closed form.

Oracles, each built from the same shipped URDF (python/rac/data/robots/):
- Pinocchio (pin): buildModelFromUrdf; Panda's fingers locked by buildReducedModel at
  the Arm's opening; gravity set to the Arm's. M = crba, C = computeCoriolisMatrix
  (Christoffel-consistent), g = computeGeneralizedGravity, rnea, FK = oMf of the tip
  frame, J = computeFrameJacobian(LOCAL_WORLD_ALIGNED), Jdot qd = the frame's classical
  acceleration at qdd = 0; Y_sl from Pinocchio's one-velocity regressor Y(q, v, a) by
      Y_sl(q, qd, v, a) = 1/4 [Y(q, qd + v, 0) - Y(q, qd - v, 0)] + Y(q, 0, a)
  (Y(q, x, 0) theta = C(q, x) x + g and C(q, x) y symmetric in x, y). Tolerance 1e-10
  relative to the largest entry of the oracle's value, N_STATES random states per robot.
- MuJoCo: the same URDF (inertia-only already) with constraints disabled: mj_fullM and
  mj_inverse (whose qfrc_inverse includes the URDF damping as + damping qd) to 1e-9.
- rac's closed form of the paper's arm (Table 1, gravity along -y) to 1e-12.
"""

import math

import numpy as np
import pytest

import rac
from rac.arm import ROBOTS_DIR

pin = pytest.importorskip("pinocchio")

N_STATES = 1000
TOL = 1e-10

ROBOTS = {
    "panda": (lambda: rac.Arm.panda(), "panda.urdf", "panda_link8"),
    "ur5": (lambda: rac.Arm.ur5(), "ur5.urdf", "tool0"),
    "two_link": (lambda: rac.Arm.two_link(), "two_link.urdf", "tip"),
}


class PinArm:
    def __init__(self, arm, urdf, tip):
        model = pin.buildModelFromUrdf(str(ROBOTS_DIR / urdf))
        if arm.name == "panda":
            ids = [model.getJointId("panda_finger_joint1"), model.getJointId("panda_finger_joint2")]
            model = pin.buildReducedModel(model, ids, pin.neutral(model))  # fingers at 0 = Arm.panda()
        model.gravity.linear = np.array(arm.gravity_vector)
        self.model, self.data = model, model.createData()
        self.fid = model.getFrameId(tip)
        self.continuous = [model.joints[i].nq == 2 for i in range(1, model.njoints)]

    def q(self, q):
        out = []
        for qi, c in zip(q, self.continuous):
            out += [math.cos(qi), math.sin(qi)] if c else [qi]
        return np.array(out)

    def M(self, q):
        M = pin.crba(self.model, self.data, self.q(q))
        return np.triu(M) + np.triu(M, 1).T

    def Y(self, q, v, a):
        return pin.computeJointTorqueRegressor(self.model, self.data, self.q(q), v, a).copy()

    def Ysl(self, q, qd, v, a):
        z = np.zeros_like(qd)
        return 0.25 * (self.Y(q, qd + v, z) - self.Y(q, qd - v, z)) + self.Y(q, z, a)


def states(arm, rng, n):
    lo = np.where(np.isfinite(arm.lower), arm.lower, -math.pi)
    hi = np.where(np.isfinite(arm.upper), arm.upper, math.pi)
    q = rng.uniform(lo, hi, (n, arm.dof))
    qd, v, a = (rng.normal(0.0, 1.5, (n, arm.dof)) for _ in range(3))
    return q, qd, v, a


class Err:
    """The largest error relative to the largest entry of the oracle's value, per quantity."""

    def __init__(self):
        self.e = {}

    def add(self, key, got, want, floor=1e-300):
        got, want = np.asarray(got), np.asarray(want)
        assert got.shape == want.shape, key
        scale = max(np.abs(want).max(), floor)
        self.e[key] = max(self.e.get(key, 0.0), float(np.abs(got - want).max() / scale))

    def check(self, tol):
        bad = {k: v for k, v in self.e.items() if not v <= tol}
        assert not bad, f"relative errors above {tol}: {bad} (all: {self.e})"


@pytest.fixture(scope="module", params=list(ROBOTS))
def robot(request):
    make, urdf, tip = ROBOTS[request.param]
    arm = make()
    return arm, PinArm(arm, urdf, tip)


def test_against_pinocchio(robot):
    arm, p = robot
    model, data = p.model, p.data
    assert model.nv == arm.dof and list(model.names)[1:] == arm.joint_names
    theta = arm.parameters()
    np.testing.assert_allclose(theta, np.concatenate([model.inertias[i].toDynamicParameters()
                                                      for i in range(1, model.njoints)]), rtol=0, atol=1e-14)
    rng = np.random.default_rng(20101)
    err = Err()
    for q, qd, v, a in zip(*states(arm, rng, N_STATES)):
        pq = p.q(q)
        M = p.M(q)
        C = pin.computeCoriolisMatrix(model, data, pq, qd).copy()
        g = pin.computeGeneralizedGravity(model, data, pq).copy()
        err.add("M", arm.mass_matrix(q), M)
        err.add("C", arm.coriolis_matrix(q, qd), C)
        err.add("g", arm.gravity(q), g)
        err.add("rnea", arm.inverse_dynamics(q, qd, a), pin.rnea(model, data, pq, qd, a))
        want = M @ a + C @ v + g
        Y = arm.regressor_slotine_li(q, qd, v, a)
        err.add("Ysl theta", Y @ theta, want)
        err.add("Ysl", Y, p.Ysl(q, qd, v, a))
        err.add("rnea_slotine_li", arm.inverse_dynamics_slotine_li(q, qd, v, a), want)
        pin.framesForwardKinematics(model, data, pq)
        err.add("FK", arm.forward_kinematics(q), data.oMf[p.fid].homogeneous)
        err.add("J", arm.jacobian(q),
                pin.computeFrameJacobian(model, data, pq, p.fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED))
        pin.forwardKinematics(model, data, pq, qd, np.zeros(arm.dof))
        acc = pin.getFrameClassicalAcceleration(model, data, p.fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        err.add("Jdot qd", arm.bias_acceleration(q, qd), acc.vector)
        tau = arm.inverse_dynamics(q, qd, a)
        err.add("aba", arm.forward_dynamics(q, qd, tau), a)
        err.add("crba+llt", arm.forward_dynamics(q, qd, tau, method="crba"), a)
        err.add("pin aba", arm.forward_dynamics(q, qd, v), pin.aba(model, data, pq, qd, v))
    print(arm.name, {k: f"{e:.1e}" for k, e in err.e.items()})
    err.check(TOL)


def test_christoffel_and_skew(robot):
    """C(q, x) y = C(q, y) x and Mdot - 2C skew (Mdot by central differences along qd)."""
    arm, _ = robot
    rng = np.random.default_rng(7)
    h = 1e-6
    for q, qd, v, _ in zip(*states(arm, rng, 100)):
        np.testing.assert_allclose(arm.coriolis_matrix(q, qd) @ v, arm.coriolis_matrix(q, v) @ qd,
                                   rtol=0, atol=1e-12 * (1 + np.abs(arm.coriolis_matrix(q, qd)).max() * np.abs(v).max()))
        Mdot = (arm.mass_matrix(q + h * qd) - arm.mass_matrix(q - h * qd)) / (2 * h)
        N = Mdot - 2 * arm.coriolis_matrix(q, qd)
        assert np.abs(N + N.T).max() <= 1e-7 * max(1.0, np.abs(Mdot).max())
        # without skewness the check above would see |Mdot| itself
        assert np.abs(Mdot).max() > 1e-6


def test_two_link_equals_closed_form():
    arm = rac.Arm.two_link()
    p = rac.table1_arm()
    th = rac.theta(p)
    rng = np.random.default_rng(3)
    for q, qd, v, a in zip(*states(arm, rng, N_STATES)):
        close = lambda got, want: np.testing.assert_allclose(got, want, rtol=0,  # noqa: E731
                                                            atol=1e-12 * max(1.0, np.abs(want).max()))
        close(arm.mass_matrix(q), rac.mass_matrix(th, q))
        close(arm.coriolis_matrix(q, qd), rac.coriolis_matrix(th, q, qd))
        close(arm.gravity(q), rac.gravity(th, q))
        close(arm.regressor_slotine_li(q, qd, v, a) @ arm.parameters(), rac.regressor_slotine_li(q, qd, v, a) @ th)
        T = arm.forward_kinematics(q)
        close(T[:2, 3], rac.forward_kinematics(p.l1, p.l2, q))
        assert T[2, 3] == 0.0
        J = arm.jacobian(q)
        close(J[:2], rac.jacobian(p.l1, p.l2, q))
        close(J[2:5], np.zeros((3, 2)))
        close(J[5], [1.0, 1.0])
        close(arm.bias_acceleration(q, qd)[:2], rac.jacobian_dot(p.l1, p.l2, q, qd) @ qd)


mujoco = None


def _mujoco():
    global mujoco
    if mujoco is None:
        mujoco = pytest.importorskip("mujoco")
    return mujoco


def mujoco_model(arm, urdf):
    mj = _mujoco()
    text = (ROBOTS_DIR / urdf).read_text()
    if arm.name == "two_link":
        # MuJoCo refuses moving bodies with zero rotational inertia (point masses): bound it
        # at 1e-14 kg m^2, which changes M by 2e-14 relative, far below the tolerance.
        text = text.replace('<robot name="two_link">',
                            '<robot name="two_link"><mujoco><compiler boundinertia="1e-14"/></mujoco>')
    model = mj.MjModel.from_xml_string(text)
    model.opt.disableflags |= int(mj.mjtDisableBit.mjDSBL_CONSTRAINT)
    model.opt.gravity[:] = arm.gravity_vector
    return model


@pytest.mark.parametrize("name", list(ROBOTS))
def test_against_mujoco(name):
    mj = _mujoco()
    make, urdf, _ = ROBOTS[name]
    arm = make()
    model = mujoco_model(arm, urdf)
    data = mj.MjData(model)
    n = arm.dof
    assert model.nv >= n  # Panda: + 2 finger joints, kept at 0 (= the Arm's locked opening)
    np.testing.assert_array_equal(model.dof_damping[:n], arm.damping)
    rng = np.random.default_rng(11)
    err = Err()
    Mfull = np.zeros((model.nv, model.nv))
    for q, qd, _, a in zip(*states(arm, rng, N_STATES)):
        data.qpos[:] = 0.0
        data.qvel[:] = 0.0
        data.qacc[:] = 0.0
        data.qpos[:n], data.qvel[:n], data.qacc[:n] = q, qd, a
        mj.mj_inverse(model, data)
        if hasattr(data, "qM"):
            mj.mj_fullM(model, Mfull, data.qM)
        else:
            mj.mj_fullM(model, data, Mfull)
        err.add("M", arm.mass_matrix(q), Mfull[:n, :n])
        err.add("inverse", arm.inverse_dynamics(q, qd, a) + arm.damping * qd, data.qfrc_inverse[:n])
    print(name, {k: f"{e:.1e}" for k, e in err.e.items()})
    err.check(1e-9)


@pytest.mark.parametrize("seed", range(8))
def test_random_chains_against_pinocchio(tmp_path, seed):
    """Chains with prismatic joints, unaligned axes, fixed and locked joints, side branches
    and bodies below the tip (test_urdf.random_tree), 1..7 joints: the same quantities
    against Pinocchio's model of the same file (locked joints by buildReducedModel)."""
    from test_urdf import pin_model, random_tree

    rng = np.random.default_rng(900 + seed)
    n = 1 + seed % 7
    xml, tip, locked = random_tree(rng, n)
    path = tmp_path / "random.urdf"
    path.write_text(xml)
    arm = rac.Arm.from_urdf(path, "root", tip, locked)
    p = PinArm.__new__(PinArm)
    model = pin_model(path, locked)
    p.model, p.data, p.fid = model, model.createData(), model.getFrameId(tip)
    p.continuous = [model.joints[i].nq == 2 for i in range(1, model.njoints)]
    data = p.data
    err = Err()
    theta = arm.parameters()
    for q, qd, v, a in zip(*states(arm, rng, 100)):
        pq = p.q(q)
        M = p.M(q)
        C = pin.computeCoriolisMatrix(model, data, pq, qd).copy()
        g = pin.computeGeneralizedGravity(model, data, pq).copy()
        err.add("M", arm.mass_matrix(q), M)
        # C of one joint is 0 (round-off on either side): scale by |M| |qd|, the size of C's terms
        err.add("C", arm.coriolis_matrix(q, qd), C, floor=np.abs(M).max() * np.abs(qd).max())
        err.add("g", arm.gravity(q), g)
        err.add("rnea", arm.inverse_dynamics(q, qd, a), pin.rnea(model, data, pq, qd, a))
        err.add("Ysl theta", arm.regressor_slotine_li(q, qd, v, a) @ theta, M @ a + C @ v + g)
        pin.framesForwardKinematics(model, data, pq)
        err.add("FK", arm.forward_kinematics(q), data.oMf[p.fid].homogeneous)
        J = pin.computeFrameJacobian(model, data, pq, p.fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        err.add("J", arm.jacobian(q), np.reshape(J, (6, arm.dof)))  # eigenpy gives (6,) for one joint
        pin.forwardKinematics(model, data, pq, qd, np.zeros(arm.dof))
        acc = pin.getFrameClassicalAcceleration(model, data, p.fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        err.add("Jdot qd", arm.bias_acceleration(q, qd), acc.vector)
        err.add("aba", arm.forward_dynamics(q, qd, v), pin.aba(model, data, pq, qd, v))
    print(n, {k: f"{e:.1e}" for k, e in err.e.items()})
    err.check(TOL)
