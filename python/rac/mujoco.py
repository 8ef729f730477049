"""MuJoCo as an independent plant for rac's controller (optional extra ``rac[mujoco]``).

The two-link elbow arm of Table 1 as an MJCF model (``rac/data/two_link_arm.xml``):
point masses m1, m2 at the distal ends of links l1, l2 (docs/errata.md, "The arm model"), hinges
about z, the arm in the x-y plane, gravity along -y, ``integrator="RK4"``. The C++
controller (:class:`rac.Controller`) is stepped from Python once per period against
MuJoCo's integration of that model, with the sampling, delay line and log of
:func:`rac.simulate` (``cpp/include/rac/simulation.hpp``), and returns the same
:class:`rac.SimulationResult`.

How Table 1's unstructured terms dA = F_d qd + F_s(qd) + T_d(t) reach MuJoCo:

- F_d qd: joint ``damping`` (a passive force, integrated explicitly by RK4).
- F_s(qd): joint ``frictionloss``, MuJoCo's constraint-based dry friction. It is a
  soft constraint solved with the dynamics, not the function F_s sign(qd): at low
  speed it acts like a stiff viscous term and it can hold the joint at rest (static
  friction up to F_s), where rac's sign model chatters about qd = 0. The
  ``coulomb`` field (sign or tanh) of the terms is therefore not used here.
- T_d(t): ``qfrc_applied = -T_d(t)``, held over each MuJoCo step (rac evaluates
  T_d at the RK4 stage times: equal for Table 1's constant disturbance).
- the controller torque: two unlimited motors, ``ctrl = tau``, zero-order hold
  over the controller period.

MuJoCo needs a strictly positive body inertia: each tip mass carries a tiny
``diaginertia`` ``inertia_ratio * m * l^2`` (default 1e-9). It adds that much to M;
docs/mujoco.md gives the measured effect.
"""

from __future__ import annotations

import math
import signal
import threading
from importlib import resources
from typing import TYPE_CHECKING

import numpy as np

from . import _core
from .results import SimulationResult, _P_true, _prepare

if TYPE_CHECKING:  # pragma: no cover
    import mujoco as _mujoco_t

__all__ = ["MujocoPlant", "build_model", "model_xml", "simulate_mujoco", "DEFAULT_INERTIA_RATIO",
           "MujocoChainPlant", "urdf_inertia_only", "check_chain_model", "simulate_task_mujoco"]

#: Rotational inertia of each tip mass relative to m l^2 (MuJoCo needs it > 0).
DEFAULT_INERTIA_RATIO = 1e-9


def _mujoco():
    """Import mujoco on first use, with a message naming the extra."""
    try:
        import mujoco
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError(
            "rac.mujoco needs the MuJoCo Python bindings: pip install 'rac-control[mujoco]' (or pip install mujoco)"
        ) from exc
    return mujoco


def model_xml(arm: _core.ArmParameters | None = None, terms: _core.UnstructuredTerms | None = None,
              timestep: float = 1e-3, inertia_ratio: float = DEFAULT_INERTIA_RATIO) -> str:
    """MJCF text of the arm, from the template shipped in ``rac/data``.

    Parameters
    ----------
    arm : ArmParameters, optional
        Lengths [m], point masses [kg], g [m/s^2]; default :func:`rac.table1_arm`.
    terms : UnstructuredTerms, optional
        Friction written into the joints (``damping = F_d``, ``frictionloss = F_s``);
        default Table 1, as :class:`rac.Plant`. Pass ``UnstructuredTerms.none()``
        for a frictionless arm. T_d is not part of the model (see :class:`MujocoPlant`).
    timestep : float
        MuJoCo step [s] (``option timestep``).
    inertia_ratio : float
        Tip inertia ``inertia_ratio * m * l^2`` per body [kg m^2], > 0.
    """
    arm = _core.table1_arm() if arm is None else arm
    terms = _core.UnstructuredTerms() if terms is None else terms
    arm.validate()
    terms.validate()
    if not (math.isfinite(timestep) and timestep > 0.0):
        raise ValueError("timestep must be finite and > 0")
    if not (math.isfinite(inertia_ratio) and inertia_ratio > 0.0):
        raise ValueError("inertia_ratio must be finite and > 0 (MuJoCo needs a positive inertia)")
    F_d, F_s = np.asarray(terms.F_d, dtype=float), np.asarray(terms.F_s, dtype=float)
    text = resources.files("rac").joinpath("data/two_link_arm.xml").read_text(encoding="utf-8")
    return text.format(
        timestep=float(timestep), minus_g=-float(arm.g),
        l1=float(arm.l1), l2=float(arm.l2), m1=float(arm.m1), m2=float(arm.m2),
        I1=float(inertia_ratio * arm.m1 * arm.l1 ** 2), I2=float(inertia_ratio * arm.m2 * arm.l2 ** 2),
        F_d1=float(F_d[0]), F_d2=float(F_d[1]), F_s1=float(F_s[0]), F_s2=float(F_s[1]),
    )


def build_model(arm: _core.ArmParameters | None = None, terms: _core.UnstructuredTerms | None = None,
                timestep: float = 1e-3, inertia_ratio: float = DEFAULT_INERTIA_RATIO) -> "_mujoco_t.MjModel":
    """Compile the arm's MJCF model for these parameters (see :func:`model_xml`).

    Joint ``q1`` is measured from the x axis, ``q2`` relative to link 1; site
    ``end_effector`` is X of eq. (47); actuators ``tau1``, ``tau2`` are unlimited motors.
    """
    mujoco = _mujoco()
    return mujoco.MjModel.from_xml_string(model_xml(arm, terms, timestep, inertia_ratio))


class _MujocoArm:
    """What both plants share: the state of ``self.model`` / ``self.data`` (set by the
    subclass with ``self._mj`` and an n x n buffer ``self._M``) and MuJoCo's own M and
    bias forces at it."""

    @property
    def q(self) -> np.ndarray:
        """Joint positions [rad or m], (n,)."""
        return self.data.qpos.copy()

    @property
    def qd(self) -> np.ndarray:
        """Joint velocities [rad/s or m/s], (n,)."""
        return self.data.qvel.copy()

    @property
    def t(self) -> float:
        """MuJoCo time [s]."""
        return float(self.data.time)

    def set_state(self, q, qd, t: float = 0.0) -> None:
        """Set q, qd and time [s]; positions are recomputed (mj_forward). ValueError for a
        wrong shape or a non-finite entry."""
        n = self.model.nq
        q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
        for arg, v in (("q", q), ("qd", qd)):  # checked before anything is written: a refusal leaves the state
            if v.shape != (n,) or not np.isfinite(v).all():
                raise ValueError(f"set_state: {arg} must be {n} finite numbers (got shape {v.shape}"
                                 f"{', non-finite entries' if v.shape == (n,) else ''}); the state is left as it was")
        if not math.isfinite(float(t)):
            raise ValueError(f"set_state: t must be finite (got {t!r}); the state is left as it was")
        self.data.qpos[:] = q
        self.data.qvel[:] = qd
        self.data.time = float(t)
        self.data.qacc_warmstart[:] = 0.0
        self._mj.mj_forward(self.model, self.data)

    def mass_matrix(self) -> np.ndarray:
        """MuJoCo's joint-space inertia (mj_fullM) at the current state, (n, n)."""
        self._mj.mj_forward(self.model, self.data)
        if hasattr(self.data, "qM"):  # MuJoCo 3.x: mj_fullM(m, dst, qM)
            self._mj.mj_fullM(self.model, self._M, self.data.qM)
        else:  # MuJoCo >= 4: mj_fullM(m, d, dst)
            self._mj.mj_fullM(self.model, self.data, self._M)
        return self._M.copy()

    def bias_forces(self) -> np.ndarray:
        """MuJoCo's qfrc_bias = C qd + g at the current state (no damping), (n,)."""
        self._mj.mj_forward(self.model, self.data)
        return self.data.qfrc_bias.copy()


class MujocoPlant(_MujocoArm):
    """The arm of :func:`build_model` as a plant with :class:`rac.Plant`'s interface.

    ``step(tau, dt)`` holds ``tau`` [N m] on the motors and ``-T_d(t)`` in
    ``qfrc_applied`` for ``round(dt / timestep)`` MuJoCo RK4 steps.

    Parameters
    ----------
    arm, terms, timestep, inertia_ratio
        As :func:`build_model`; ``terms.T_d`` is the disturbance applied.
    """

    def __init__(self, arm: _core.ArmParameters | None = None, terms: _core.UnstructuredTerms | None = None,
                 timestep: float = 1e-3, inertia_ratio: float = DEFAULT_INERTIA_RATIO):
        mujoco = _mujoco()
        self._mj = mujoco
        self.arm = _core.table1_arm() if arm is None else arm
        self.terms = _core.UnstructuredTerms() if terms is None else terms
        self.inertia_ratio = float(inertia_ratio)
        self.model = build_model(self.arm, self.terms, timestep, inertia_ratio)
        self.data = mujoco.MjData(self.model)
        self._b1 = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, "link1")
        self._b2 = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, "link2")
        self._site = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, "end_effector")
        self._jac = np.zeros((3, self.model.nv))
        self._M = np.zeros((self.model.nv, self.model.nv))
        self._badqacc = int(mujoco.mjtWarning.mjWARN_BADQACC)
        self._theta = np.asarray(_core.theta(self.arm), dtype=float)
        mujoco.mj_forward(self.model, self.data)

    # ---- state ------------------------------------------------------------------------
    @property
    def timestep(self) -> float:
        return float(self.model.opt.timestep)

    @property
    def X(self) -> np.ndarray:
        """End-effector position [m], (2,): MuJoCo's site ``end_effector`` (current after step())."""
        return self.data.site_xpos[self._site, :2].copy()

    @property
    def X_dot(self) -> np.ndarray:
        """End-effector velocity J qd [m/s], (2,), from MuJoCo's site Jacobian."""
        self._mj.mj_jacSite(self.model, self.data, self._jac, None, self._site)
        return self._jac[:2] @ self.data.qvel

    @property
    def theta_true(self) -> np.ndarray:
        """theta of eq. (45) of the current masses, (5,)."""
        return self._theta.copy()

    @property
    def unstable(self) -> bool:
        """MuJoCo flagged a bad acceleration (it then resets the state)."""
        return self.data.warning[self._badqacc].number > 0

    # ---- dynamics: mass_matrix(), bias_forces() of _MujocoArm ---------------------------
    def step(self, tau, dt: float) -> None:
        """Advance dt [s] under the constant torque tau [N m], (2,)."""
        mj, m, d = self._mj, self.model, self.data
        n = max(1, int(round(dt / m.opt.timestep)))
        d.ctrl[:] = tau
        for _ in range(n):
            d.qfrc_applied[:] = -np.asarray(self.terms.T_d(d.time))
            mj.mj_step(m, d)
        mj.mj_kinematics(m, d)  # site_xpos at the new state (mj_step leaves it at the old one)

    def set_masses(self, m1: float, m2: float) -> None:
        """Change the tip masses in flight (a payload); the tip inertias scale with them."""
        if not (math.isfinite(m1) and m1 > 0.0 and math.isfinite(m2) and m2 > 0.0):
            raise ValueError("MujocoPlant.set_masses: m1, m2 must be finite and > 0")
        m = self.model
        for b, mass, length in ((self._b1, m1, self.arm.l1), (self._b2, m2, self.arm.l2)):
            m.body_mass[b] = mass
            m.body_inertia[b, :] = self.inertia_ratio * mass * length ** 2
        # Derived constants (subtree masses, invweight0 used by the frictionloss
        # constraint); a scratch MjData so that the state is untouched.
        self._mj.mj_setConst(m, self._mj.MjData(m))
        self.arm = _core.ArmParameters(l1=self.arm.l1, l2=self.arm.l2, m1=float(m1), m2=float(m2), g=self.arm.g)
        self._theta = np.asarray(_core.theta(self.arm), dtype=float)


class _Gaussian:
    """rac's deterministic Gaussian source (splitmix64 + Box-Muller, simulation.hpp)."""

    _MASK = (1 << 64) - 1

    def __init__(self, seed: int):
        self._s = int(seed) & self._MASK
        self._spare = 0.0
        self._have = False

    def _next(self) -> int:
        self._s = (self._s + 0x9E3779B97F4A7C15) & self._MASK
        z = self._s
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & self._MASK
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & self._MASK
        return z ^ (z >> 31)

    def __call__(self) -> float:
        if self._have:
            self._have = False
            return self._spare
        u1 = ((self._next() >> 11) + 0.5) * 2.0 ** -53
        u2 = (self._next() >> 11) * 2.0 ** -53
        r, a = math.sqrt(-2.0 * math.log(u1)), 6.283185307179586 * u2
        self._spare, self._have = r * math.sin(a), True
        return r * math.cos(a)


class _XFilter:
    """Port of rac::XFilter (rac/filters.hpp): the filter stage on the measured X."""

    KINDS = ("none", "low_pass", "alpha_beta", "complementary", "complementary_ab")

    def __init__(self, cfg):
        self.kind = str(getattr(cfg.kind, "name", cfg.kind)) if cfg is not None else "none"
        if self.kind not in self.KINDS:
            raise NotImplementedError(f"rac.mujoco: sensor.x_filter kind '{self.kind}' is not ported from rac/filters.hpp")
        self.cfg = cfg
        self.started = False
        self.y = np.zeros(2)
        self.v = np.zeros(2)

    @property
    def active(self) -> bool:
        return self.kind != "none"

    def apply(self, q, qd, X, X_dot, dt: float):
        if not (np.isfinite(X).all() and np.isfinite(q).all()):
            return q, qd, X, X_dot  # the controller flags the fault
        c = self.cfg
        if self.kind == "low_pass":
            self.y = X.copy() if not self.started else self.y + (dt / (c.time_constant + dt)) * (X - self.y)
            X = self.y.copy()
        elif self.kind == "alpha_beta":
            if not self.started:
                self.y, self.v = X.copy(), np.zeros(2)
            else:
                xp = self.y + dt * self.v
                r = X - xp
                self.y = xp + c.alpha * r
                self.v = self.v + (c.beta / dt) * r
            X = self.y.copy()
            if c.pass_x_dot:
                X_dot = self.v.copy()
        elif self.kind == "complementary":
            l1, l2 = np.asarray(c.lengths)
            fk = np.asarray(_core.forward_kinematics(l1, l2, q))
            self.y = X - fk if not self.started else self.y + (dt / (c.time_constant + dt)) * ((X - fk) - self.y)
            X = fk + self.y
        elif self.kind == "complementary_ab":
            l1, l2 = np.asarray(c.lengths)
            fk = np.asarray(_core.forward_kinematics(l1, l2, q))
            res = X - fk
            if not self.started:
                self.y, self.v = res, np.zeros(2)
            else:
                rp = self.y + dt * self.v
                r = res - rp
                self.y = rp + c.alpha * r
                self.v = self.v + (c.beta / dt) * r
            X = fk + self.y
        self.started = True
        return q, qd, X, X_dot


def _round_half_away(x: float) -> float:
    return math.copysign(math.floor(abs(x) + 0.5), x)


def _measure(plant: MujocoPlant, sensor, noise: _Gaussian):
    """(q, qd, X, X_dot or None) seen by the controller, as rac::measure()."""
    q, qd, X = plant.q, plant.qd, plant.X
    res = sensor.encoder_resolution
    if res > 0.0:
        q = np.array([res * _round_half_away(qi / res) for qi in q])
    if sensor.x_noise_std > 0.0:
        X = X + sensor.x_noise_std * np.array([noise(), noise()])
    X_dot = plant.X_dot if sensor.measure_x_dot else None
    return q, qd, X, X_dot


def simulate_mujoco(scenario="paper", duration: float | None = None, progress: bool = False,
                    log_every: int | None = None, name: str | None = None,
                    inertia_ratio: float = DEFAULT_INERTIA_RATIO) -> SimulationResult:
    """Run the closed loop of :func:`rac.simulate` with MuJoCo as the plant.

    Same sampling as ``rac::Simulation``: at each period k the measurement enters
    the delay line, the controller reads the one ``sensor.delay_samples`` periods
    old (through ``sensor.x_filter`` when one is set), its torque is held for
    ``controller.dt`` (``substeps`` MuJoCo RK4 steps of ``dt / substeps``); the
    payload event scales the MuJoCo body masses at its time.
    The log holds the true q, qd, X (MuJoCo's site) and V of eq. (28) with the
    plant's current theta (rac's M(q) formula), as rac::Simulation logs them.

    Parameters
    ----------
    scenario : str or Scenario
        A name from :func:`rac.scenario_names` or a :class:`rac.Scenario`.
    duration : float, optional
        Overrides ``scenario.duration`` [s].
    progress : bool
        Show a tqdm progress bar.
    log_every : int, optional
        Keep every n-th sample.
    name : str, optional
        Label for summaries and plots (default: the scenario name + " (MuJoCo)").
    inertia_ratio : float
        Tip inertia of the model, see :func:`build_model`.

    Returns
    -------
    SimulationResult
        As :func:`rac.simulate`; ``summary()`` and the plots work unchanged.
    """
    sc, label = _prepare(scenario, duration, log_every)
    cfg = sc.controller
    dt = float(cfg.dt)
    plant = MujocoPlant(sc.arm, sc.terms, timestep=dt / sc.substeps, inertia_ratio=inertia_ratio)
    plant.set_state(sc.q0, sc.qd0, 0.0)
    ctrl = _core.Controller(cfg)
    theta_k = np.asarray(ctrl.theta_known)
    adapts = cfg.law in (_core.Law.proposed, _core.Law.adaptive)
    Gamma_inv = np.linalg.inv(np.asarray(cfg.Gamma)) if adapts else np.zeros((5, 5))
    fault_mask = int(_core.status.FAULT_MASK)

    steps, rows = sc.steps(), sc.log_rows()  # rac's own count (round half away from zero)
    every = int(sc.log_every)
    t_log = np.zeros(rows)
    q_log, qd_log, X_log, Xd_log, e_log, tau_log = (np.zeros((rows, 2)) for _ in range(6))
    P_log = np.zeros((rows, 5))
    V_log = np.zeros(rows)
    st_log = np.zeros(rows, dtype=np.uint32)

    noise = _Gaussian(sc.sensor.seed)
    D = int(sc.sensor.delay_samples) + 1
    xf = _XFilter(getattr(sc.sensor, "x_filter", None))  # the field exists when rac.study is built
    delay: list = [None] * D
    payload = sc.payload
    payload_done = not payload.enabled
    status_union = 0
    diverged, divergence_time, reason = False, float("nan"), ""
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=steps, desc="simulate_mujoco", unit="step", unit_scale=True)
    row = 0
    try:
        for k in range(steps + 1):
            t = k * dt
            if not payload_done and t >= payload.time:
                plant.set_masses(sc.arm.m1 * payload.m1_scale, sc.arm.m2 * payload.m2_scale)
                payload_done = True
            now = _measure(plant, sc.sensor, noise)
            if k == 0:
                delay = [now] * D
            delay[k % D] = now
            mq, mqd, mX, mXdot = delay[(k + 1) % D]
            if xf.active:
                mq, mqd, mX, mXdot = xf.apply(mq, mqd, mX, mXdot, dt)
            Xd, Xd_dot, Xd_ddot = sc.path(t)
            P_used = ctrl.P_hat
            tau = ctrl.step(mq, mqd, mX, Xd, Xd_dot, Xd_ddot, mXdot)
            out = ctrl.output
            status_union |= int(out.status)

            if k % every == 0:
                q, qd, X = plant.q, plant.qd, plant.X
                e = Xd - X
                t_log[row] = t
                q_log[row], qd_log[row], X_log[row] = q, qd, X
                Xd_log[row], e_log[row], tau_log[row] = Xd, e, tau
                P_log[row] = P_used
                if int(out.status) & fault_mask:
                    V_log[row] = float("nan")
                else:
                    Z_q = np.asarray(out.Z_q)
                    M = np.asarray(_core.mass_matrix(plant.theta_true, q))
                    P_tilde = plant.theta_true - theta_k - P_used
                    V_log[row] = 0.5 * e @ e + 0.5 * Z_q @ M @ Z_q + (0.5 * P_tilde @ Gamma_inv @ P_tilde if adapts else 0.0)
                st_log[row] = out.status
                row += 1
            if k >= steps:
                break
            plant.step(tau, dt)
            if bar is not None and (k + 1) % 100 == 0:
                bar.update(100)
            q, qd = plant.data.qpos, plant.data.qvel
            if plant.unstable or not (np.isfinite(q).all() and np.isfinite(qd).all()):
                diverged, reason = True, "non-finite plant state"
            elif np.abs(qd).max() > sc.max_joint_speed:
                diverged, reason = True, "joint speed beyond max_joint_speed"
            if diverged:
                divergence_time = (k + 1) * dt
                break
    finally:
        if bar is not None:
            bar.close()

    return SimulationResult(
        t=t_log[:row], q=q_log[:row], qd=qd_log[:row], X=X_log[:row], Xd=Xd_log[:row], e=e_log[:row],
        tau=tau_log[:row], P_hat=P_log[:row], V=V_log[:row], status=st_log[:row],
        diverged=diverged, divergence_time=divergence_time, divergence_reason=reason,
        status_union=status_union, dt=dt,
        name=name or (f"{label} (MuJoCo)" if label else "MuJoCo"), P_true=_P_true(sc),
    )


# ---------------------------------------------------------------------------------------
# N-joint arms from a URDF (issue 10): the task scenarios on MuJoCo's plant.
#
# How rac's chain plant (cpp/include/rac/task/chain_simulation.hpp) reaches MuJoCo:
#   M qdd + C qd + g = tau - d_urdf qd - f_urdf sgn(qd) - D qd - F_c tanh(qd / eps)
# - M, C qd + g: MuJoCo's own CRBA / RNE on the URDF (visuals stripped, inertias kept,
#   every body kept: no static fusion); check_chain_model() compares them with rac's.
# - d_urdf qd: the URDF's <dynamics damping> as MuJoCo's dof_damping (a passive force).
# - f_urdf sgn(qd), D qd, F_c tanh(qd / eps): added to qfrc_passive by a mjcb_passive
#   callback, so that MuJoCo's RK4 evaluates them at each of its four stages, as rac's
#   RK4 does. (Applied once per step through qfrc_applied, the stiff tanh term,
#   slope F_c / eps = 15 N m s/rad, is frozen over the step: 3e-5 rad of difference
#   within 10 ms of the start, docs/mujoco.md.) The URDF <dynamics friction>, which
#   MuJoCo reads as the constraint-based frictionloss, is moved into that callback.
# - tau: qfrc_applied, held over the controller period (zero-order hold).
# - the payload: the tip body (panda_link8, tool0: massless in the URDF) receives the
#   payload's mass, centre of mass and inertia (the scenario's 10 parameters in the tip
#   frame) at payload_time. The hand and fingers stay the separate bodies they are.
# - constraints and contacts disabled (no joint limits, no collisions), as rac's plant.

#: |qd| beyond this counts as divergence [rad/s] (ChainTaskScenario::max_joint_speed's default).
_MAX_JOINT_SPEED = 20.0

_ROBOT_URDF = {
    "panda_payload": ("panda.urdf", ("panda_finger_joint1", "panda_finger_joint2"), "panda_link8"),
    "ur5_pose": ("ur5.urdf", (), "tool0"),
}


def urdf_inertia_only(path, locked_joints=()) -> str:
    """The URDF text with ``<visual>``/``<collision>`` removed (inertias kept) and the
    ``locked_joints`` turned into fixed joints (at 0, as rac.urdf locks them), plus a
    ``<mujoco><compiler>`` element that keeps every body (no static fusion), keeps
    the inertias as given and does not clamp joint ranges."""
    import xml.etree.ElementTree as ET

    root = ET.parse(str(path)).getroot()
    for link in root.findall("link"):
        for tag in ("visual", "collision"):
            for e in link.findall(tag):
                link.remove(e)
    for j in root.findall("joint"):
        if j.get("name") in locked_joints:
            j.set("type", "fixed")
            for tag in ("limit", "dynamics", "mimic", "axis"):
                for e in j.findall(tag):
                    j.remove(e)
    for e in root.findall("transmission") + root.findall("gazebo"):
        root.remove(e)
    mj = ET.SubElement(root, "mujoco")
    ET.SubElement(mj, "compiler", {"fusestatic": "false", "discardvisual": "true", "balanceinertia": "false",
                                   "inertiafromgeom": "false", "boundmass": "0", "boundinertia": "0"})
    return ET.tostring(root, encoding="unicode")


def _skew(c) -> np.ndarray:
    return np.array([[0.0, -c[2], c[1]], [c[2], 0.0, -c[0]], [-c[1], c[0], 0.0]])


def _params10(mass: float, com, R_c, I_diag) -> np.ndarray:
    """rac's 10 parameters (m, m c, Ixx, Ixy, Iyy, Ixz, Iyz, Izz about the origin) of a
    body of this mass, centre ``com`` and principal inertia ``I_diag`` along the axes ``R_c``."""
    c = np.asarray(com, dtype=float)
    I_o = R_c @ np.diag(I_diag) @ R_c.T + mass * _skew(c).T @ _skew(c)
    return np.array([mass, *(mass * c), I_o[0, 0], I_o[0, 1], I_o[1, 1], I_o[0, 2], I_o[1, 2], I_o[2, 2]])


def _principal(p) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
    """(mass, centre, iquat, principal moments) of 10 parameters (mass > 0)."""
    p = np.asarray(p, dtype=float)
    mass = float(p[0])
    c = p[1:4] / mass
    I_o = np.array([[p[4], p[5], p[7]], [p[5], p[6], p[8]], [p[7], p[8], p[9]]])
    I_c = I_o - mass * _skew(c).T @ _skew(c)
    w, V = np.linalg.eigh(0.5 * (I_c + I_c.T))
    if np.linalg.det(V) < 0:
        V[:, 0] = -V[:, 0]
    quat = np.zeros(4)
    _mujoco().mju_mat2Quat(quat, np.ascontiguousarray(V).reshape(-1))
    return mass, c, quat, np.maximum(w, 0.0)


class MujocoChainPlant(_MujocoArm):
    """MuJoCo's integration of a shipped URDF (the true arm of a task scenario).

    ``timestep = dt / substeps`` with ``integrator="RK4"``, no joint limits or contacts
    (``disableflags`` constraint and contact), the URDF's joint damping kept
    (``dof_damping``), the controller torque held in ``qfrc_applied`` over the period,
    and the friction of rac's plant (the scenario's viscous + Coulomb tanh, the URDF's
    Coulomb sign) added to ``qfrc_passive`` at every RK4 stage by a ``mjcb_passive``
    callback, installed only while a plant's :meth:`step` runs. MuJoCo's callback is
    process-wide: the plants share one dispatcher (a C function pointer) that adds the
    friction only to the data of a plant inside its step, so plants step from several
    threads at once, and any other MuJoCo model (stepped or compiled meanwhile, in any
    thread) is untouched; one plant is stepped by one thread at a time (RuntimeError
    otherwise). The payload is given to the tip body (:meth:`attach_payload`).

    Parameters
    ----------
    loop
        ``rac._core.task_loop(name)``: the scenario (its friction, period, substeps).
    friction_in_stages : bool
        False: apply the friction once per MuJoCo step through ``qfrc_applied`` at the
        step's starting velocity (the former adapter; kept to measure the difference).
    """

    def __init__(self, loop, friction_in_stages: bool = True, urdf=None):
        mj = _mujoco()
        self._mj = mj
        self.loop = loop
        if urdf is None:
            if loop.name not in _ROBOT_URDF:
                raise ValueError(f"MujocoChainPlant: give urdf=(path, locked joints, tip link) for '{loop.name}'")
            fname, locked, tip = _ROBOT_URDF[loop.name]
            path = resources.files("rac").joinpath(f"data/robots/{fname}")
        else:
            path, locked, tip = urdf
            fname = str(path)
        self.model = mj.MjModel.from_xml_string(urdf_inertia_only(path, locked))
        m = self.model
        m.opt.timestep = loop.dt / loop.substeps
        m.opt.integrator = mj.mjtIntegrator.mjINT_RK4
        m.opt.disableflags |= int(mj.mjtDisableBit.mjDSBL_CONSTRAINT) | int(mj.mjtDisableBit.mjDSBL_CONTACT)
        self._urdf_coulomb = m.dof_frictionloss.copy()  # rac: f sgn(qd), a force, not a constraint
        m.dof_frictionloss[:] = 0.0
        self.data = mj.MjData(m)
        self.n = m.nv
        if self.n != len(loop.q0):
            raise ValueError(f"MuJoCo model of {fname} has {self.n} dofs, the scenario {len(loop.q0)}")
        self._last_body = int(m.jnt_bodyid[self.n - 1])
        self.tip_body = mj.mj_name2id(m, mj.mjtObj.mjOBJ_BODY, tip)
        if self.tip_body < 0:  # pragma: no cover - the shipped URDFs have it
            raise ValueError(f"{fname} has no body '{tip}'")
        self._M = np.zeros((self.n, self.n))
        self._visc = np.asarray(loop.friction_viscous, dtype=float)
        self._coul = np.asarray(loop.friction_coulomb, dtype=float)
        self._eps = float(loop.friction_eps)
        self.friction_in_stages = bool(friction_in_stages)
        self._addr = (m._address, self.data._address)
        self._passive_error = None

    def friction(self, qd) -> np.ndarray:
        """rac's plant friction at qd (a torque on the joints, without the URDF damping
        that MuJoCo applies as dof_damping) [N m], (N,)."""
        qd = np.asarray(qd, dtype=float)
        return -self._urdf_coulomb * np.sign(qd) - self._visc * qd - self._coul * np.tanh(qd / self._eps)

    def tip_pose(self) -> np.ndarray:
        """4 x 4 pose of MuJoCo's tip body at the current q (its own kinematics)."""
        self._mj.mj_kinematics(self.model, self.data)
        T = np.eye(4)
        T[:3, :3] = self.data.xmat[self.tip_body].reshape(3, 3)
        T[:3, 3] = self.data.xpos[self.tip_body]
        return T

    def subtree_parameters(self, body: int | None = None) -> np.ndarray:
        """The 10 parameters (rac's order, about the body's origin, in its frame) of
        ``body`` (default: the last moving body) with every body welded below it, as
        MuJoCo holds them now: rac's chain merges the same bodies into its last link."""
        mj, m, d = self._mj, self.model, self.data
        b0 = self._last_body if body is None else int(body)
        mj.mj_kinematics(m, d)
        R0, p0 = d.xmat[b0].reshape(3, 3), d.xpos[b0]
        total = np.zeros(10)
        for b in range(m.nbody):
            a = b
            while a > 0 and a != b0:
                a = int(m.body_parentid[a])
            if a != b0 or m.body_mass[b] == 0.0:
                continue
            c = R0.T @ (d.xipos[b] - p0)
            R_c = R0.T @ d.ximat[b].reshape(3, 3)
            total += _params10(float(m.body_mass[b]), c, R_c, m.body_inertia[b])
        return total

    def attach_payload(self, payload) -> None:
        """Weld the payload (10 parameters in the tip frame, about the tip origin: the
        scenario's ``payload_true``) to the tip body: its inertia is added to what the
        tip body already holds (nothing, for the shipped URDFs)."""
        payload = np.asarray(payload, dtype=float)
        if payload.shape != (10,) or not np.isfinite(payload).all() or not payload[0] > 0.0:
            raise ValueError("attach_payload: the payload must be 10 finite parameters with a mass > 0 kg")
        mj, m, b = self._mj, self.model, self.tip_body
        R = np.zeros(9)
        mj.mju_quat2Mat(R, m.body_iquat[b])
        old = _params10(float(m.body_mass[b]), m.body_ipos[b], R.reshape(3, 3), m.body_inertia[b])
        mass, c, quat, w = _principal(old + np.asarray(payload, dtype=float))
        m.body_mass[b] = mass
        m.body_ipos[b] = c
        m.body_iquat[b] = quat
        m.body_inertia[b] = w
        mj.mj_setConst(m, mj.MjData(m))  # subtree masses etc.; a scratch MjData keeps the state

    def _passive(self, m, d) -> None:  # a Python mjcb_passive of its own (kept for callers of the former API)
        if (m._address, d._address) == self._addr:
            d.qfrc_passive[:] += self.friction(d.qvel)

    def step(self, tau, n_steps: int) -> None:
        """``n_steps`` MuJoCo RK4 steps with ``tau`` [N m] held. ValueError for a wrong
        shape or a non-finite torque (the state is left as it was); RuntimeError when
        another thread is stepping this same plant."""
        mj, m, d = self._mj, self.model, self.data
        tau = np.asarray(tau, dtype=float)
        if tau.shape != (self.n,) or not np.isfinite(tau).all():
            raise ValueError(f"step: tau must be {self.n} finite torques [N m] (the state is left as it was)")
        n_steps = int(n_steps)
        if n_steps < 0:
            raise ValueError(f"step: n_steps must be >= 0 (got {n_steps})")
        if not self.friction_in_stages:
            for _ in range(n_steps):
                d.qfrc_applied[:] = tau + self.friction(d.qvel)
                mj.mj_step(m, d)
            return
        d.qfrc_applied[:] = tau
        with _friction_installed(self), _sigint_held() as held:
            for _ in range(n_steps):
                mj.mj_step(m, d)
                held.check()
                if self._passive_error is not None:
                    exc, self._passive_error = self._passive_error, None
                    if not isinstance(exc, Exception):  # KeyboardInterrupt, SystemExit: as they are
                        raise exc
                    raise RuntimeError(f"step: the friction callback failed ({type(exc).__name__}: {exc})") \
                        from exc


class _sigint_held:
    """While a chain plant steps with its friction callback, a SIGINT (Ctrl-C) is held and
    handed to the previous handler between two mj_step calls (``check``) or on leaving.
    Raised inside the ctypes callback, its KeyboardInterrupt would be printed as "Exception
    ignored on calling ctypes callback function" and lost: the run went on (issue 22,
    scripts/interrupt_latency.py, case mujoco_task_panda). Only in the main thread, and only
    over a Python handler (a SIG_IGN or SIG_DFL disposition is left alone)."""

    def __enter__(self):
        self.previous, self.caught = None, None
        if threading.current_thread() is threading.main_thread():
            h = signal.getsignal(signal.SIGINT)
            if callable(h):
                self.previous = h
                signal.signal(signal.SIGINT, self._hold)
        return self

    def _hold(self, signum, frame):
        self.caught = (signum, frame)

    def check(self) -> None:
        if self.caught is not None:
            signum, frame = self.caught
            self.caught = None
            self.previous(signum, frame)  # default_int_handler: KeyboardInterrupt

    def __exit__(self, *exc):
        if self.previous is not None:
            signal.signal(signal.SIGINT, self.previous)
            if exc[0] is None:
                self.check()
        return False


def check_chain_model(name: str = "panda_payload", samples: int = 20, seed: int = 0) -> dict:
    """Cross-check MuJoCo's model of the scenario's arm against rac's chain on random
    states: largest relative differences of M and of the bias forces C qd + g, largest
    tip-pose difference [m, and rotation-matrix entries], and the last link's 10
    parameters (MuJoCo's subtree of the last moving body against rac's merged last
    link) without and with the payload attached."""
    loop = _core.task_loop(name)
    plant = MujocoChainPlant(loop)
    rng = np.random.default_rng(seed)
    worst_M = worst_b = worst_p = worst_R = 0.0
    for _ in range(samples):
        q = np.asarray(loop.q0) + rng.uniform(-0.5, 0.5, plant.n)
        qd = rng.uniform(-1.0, 1.0, plant.n)
        plant.set_state(q, qd)
        M, b = plant.mass_matrix(), plant.bias_forces()
        Mr, br = np.asarray(loop.mass_matrix(q)), np.asarray(loop.bias(q, qd))
        worst_M = max(worst_M, float(np.abs(M - Mr).max() / np.abs(Mr).max()))
        worst_b = max(worst_b, float(np.abs(b - br).max() / max(1.0, np.abs(br).max())))
        T, Tr = plant.tip_pose(), np.asarray(loop.tip_pose(q))
        worst_p = max(worst_p, float(np.abs(T[:3, 3] - Tr[:3, 3]).max()))
        worst_R = max(worst_R, float(np.abs(T[:3, :3] - Tr[:3, :3]).max()))

    def rel(a, b):
        return float(np.abs(a - b).max() / np.abs(b).max())

    link = rel(plant.subtree_parameters(), np.asarray(loop.last_link))
    plant.attach_payload(loop.payload_true)
    link_pay = rel(plant.subtree_parameters(), np.asarray(loop.last_link_with_payload))
    return {"M_rel": worst_M, "bias_rel": worst_b, "tip_pos_m": worst_p, "tip_R": worst_R,
            "last_link_rel": link, "last_link_payload_rel": link_pay}


def _identifies(name: str, loop) -> bool:
    """Whether the scenario's controller loop runs the load identifier."""
    return bool(getattr(loop, "identify", False))


# MuJoCo's mjcb_passive is one pointer for the whole process, called for every model that
# any thread steps or compiles. The chain plants share one dispatcher, a C function pointer
# (ctypes) rather than a Python callable: it receives the raw mjModel*/mjData* and adds the
# friction only to the data of a plant that is inside its step() (looked up by address), so a
# model being compiled or stepped elsewhere is untouched (a Python callback would make
# MuJoCo wrap that model, which fails while it is being compiled: "Python exception
# raised"). It is installed while at least one plant steps, and whatever was there before
# is put back when the last one leaves; plants in several threads step at once.
_PASSIVE_LOCK = threading.Lock()
_STEPPING: dict = {}  # (model address, data address) -> the plant inside its step()
_INSTALLED: dict = {"count": 0, "previous": None}


def _add_friction(key) -> bool:
    """Add the friction of the plant stepping the data at ``key``; False when none is."""
    plant = _STEPPING.get(key)
    if plant is None:
        return False
    try:
        d = plant.data
        d.qfrc_passive[:] += plant.friction(d.qvel)
    except BaseException as exc:  # a ctypes callback cannot raise: step() raises it after mj_step
        plant._passive_error = exc
    return True


def _dispatch(m_ptr, d_ptr) -> None:  # the C callback: raw mjModel*, mjData*
    if not _add_friction((m_ptr, d_ptr)):
        prev = _INSTALLED["previous"]
        if prev is not None:  # a C pointer (ctypes) installed by the caller before: still called
            prev(m_ptr, d_ptr)


def _chained(m, d) -> None:  # the caller had a Python callback of their own: it stays in charge
    if not _add_friction((m._address, d._address)):
        _INSTALLED["previous"](m, d)


def _c_dispatch():
    import ctypes

    cb = _INSTALLED.get("c")
    if cb is None:
        cb = _INSTALLED["c"] = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_void_p)(_dispatch)
    return cb


class _friction_installed:
    """One chain plant's step: registers the plant with the dispatcher (installing the
    dispatcher when no plant was stepping) and unregisters it (putting back the previous
    callback after the last one). RuntimeError when the plant is already stepping in
    another thread."""

    def __init__(self, plant):
        self.plant = plant
        self.key = (plant.model._address, plant.data._address)

    def __enter__(self):
        mj = self.plant._mj
        with _PASSIVE_LOCK:
            if self.key in _STEPPING:
                raise RuntimeError("MujocoChainPlant.step: this plant is being stepped by another thread "
                                   "(one plant per thread)")
            if _INSTALLED["count"] == 0:
                prev = mj.get_mjcb_passive()
                _INSTALLED["previous"] = prev
                import ctypes

                if prev is None or isinstance(prev, ctypes._CFuncPtr):
                    mj.set_mjcb_passive(_c_dispatch())
                else:
                    mj.set_mjcb_passive(_chained)
            _INSTALLED["count"] += 1
            self.plant._passive_error = None
            _STEPPING[self.key] = self.plant
        return self

    def __exit__(self, *exc):
        mj = self.plant._mj
        with _PASSIVE_LOCK:
            _STEPPING.pop(self.key, None)
            _INSTALLED["count"] -= 1
            if _INSTALLED["count"] == 0:
                mj.set_mjcb_passive(_INSTALLED["previous"])
                _INSTALLED["previous"] = None
        return False


def _urdf_of(arm):
    """(URDF path, locked joint names, tip link) of a rac.Arm loaded from a file."""
    src = arm.source
    if src is None:
        raise ValueError("the MuJoCo plant is built from the arm's URDF: this arm was not loaded from one "
                         "(rac.Arm.from_urdf, .panda(), .ur5())")
    if "robot" in src:
        names = {"panda": "panda_payload", "ur5": "ur5_pose"}
        if src["robot"] not in names:
            raise ValueError(f"no MuJoCo model for the shipped arm '{src['robot']}' of an N-joint scenario")
        fname, locked, tip = _ROBOT_URDF[names[src["robot"]]]
        return resources.files("rac").joinpath(f"data/robots/{fname}"), locked, tip
    return src["urdf"], tuple(src.get("locked", {})), src["tip"]


def simulate_task_mujoco(name="panda_payload", duration: float | None = None,
                         payload_time: float | None = None, friction_in_stages: bool = True):
    """Run a task scenario with rac's controller (stepped from Python) on MuJoCo's
    plant; returns a :class:`rac.task_scenarios.TaskResult` with the same arrays as
    :func:`rac.simulate_task` (same sampling: the controller sees the state at t = k dt
    and its torque is held for dt). The tip position and orientation error come from
    MuJoCo's own kinematics (its tip body).

    Parameters
    ----------
    name : str or rac.Scenario
        A shipped scenario on an N-joint arm (``panda_payload``, ``ur5_pose``) or a
        ``rac.Scenario`` of an arm loaded from a URDF.
    duration : float, optional
        Overrides the scenario's duration [s].
    payload_time : float, optional
        Overrides when the payload is attached [s] (as :func:`rac.simulate_task`'s).
    friction_in_stages : bool
        See :class:`MujocoChainPlant`.
    """
    from .arm_scenario import ArmScenario
    from .scenarios import scenario as by_name
    from .task_scenarios import TaskResult

    sc = by_name(name) if isinstance(name, str) else name
    if not isinstance(sc, ArmScenario):
        raise TypeError(f"simulate_task_mujoco takes a scenario on an N-joint arm (got {type(sc).__name__})")
    name = sc.name
    if duration is not None:  # through the scenario, so that its validation (the log budget) sees it
        sc = sc.copy()
        sc.duration = duration
    loop = _core.task_loop(sc.to_spec())
    plant = MujocoChainPlant(loop, friction_in_stages=friction_in_stages, urdf=_urdf_of(sc.arm))
    n, dt = plant.n, float(loop.dt)
    T = float(loop.duration if duration is None else duration)
    if not (math.isfinite(T) and T > 0.0):
        raise ValueError("duration must be finite and > 0")
    steps = int(round(T / dt))
    rows = steps + 1
    n_par = len(np.asarray(loop.P_hat))  # the controller's unknowns (10 for the payload alone)
    A = {k: np.zeros((rows, c)) for k, c in (("q", n), ("qd", n), ("tau", n), ("p", 3), ("p_d", 3), ("e_p", 3),
                                               ("e_o", 3), ("P_hat", n_par))}
    t_arr = np.arange(rows) * dt
    status = np.zeros(rows, dtype=np.uint32)
    plant.set_state(np.asarray(loop.q0), np.zeros(n))
    t_pay = float(loop.payload_time)
    if payload_time is not None and t_pay >= 0.0:
        if not math.isfinite(payload_time):
            raise ValueError("payload_time must be finite")
        t_pay = float(payload_time)
    attached = t_pay < 0
    with_o = bool(loop.orientation_logged)
    sub = int(loop.substeps)
    identified = _identifies(name, loop)
    if identified:  # the load identifier runs inside loop.step, beside the controller
        A["payload_id"] = np.zeros((rows, 10))
    diverged, t_div = False, math.nan
    row = 0
    for k in range(rows):
        t = k * dt
        if not attached and t >= t_pay:
            plant.attach_payload(loop.payload_true)
            attached = True
        q, qd = plant.q, plant.qd
        A["P_hat"][k] = loop.P_hat
        tau = np.asarray(loop.step(q, qd, t))
        status[k] = loop.status
        ref = loop.reference(t)
        Tp = plant.tip_pose()
        A["q"][k], A["qd"][k], A["tau"][k] = q, qd, tau
        if identified:
            A["payload_id"][k] = loop.payload_identified
        A["p"][k], A["p_d"][k] = Tp[:3, 3], ref["p"]
        A["e_p"][k] = ref["p"] - Tp[:3, 3]
        if with_o:
            Re = np.asarray(ref["R"]) @ Tp[:3, :3].T
            c = max(-1.0, min(1.0, 0.5 * (np.trace(Re) - 1.0)))
            th = math.acos(c)
            w = np.array([Re[2, 1] - Re[1, 2], Re[0, 2] - Re[2, 0], Re[1, 0] - Re[0, 1]])
            A["e_o"][k] = (0.5 * th / math.sin(th) if th > 1e-9 else 0.5) * w
        row = k + 1
        if k == steps:
            break
        plant.step(tau, sub)
        v = plant.data.qvel
        if not (np.isfinite(plant.data.qpos).all() and np.isfinite(v).all()) or np.abs(v).max() > _MAX_JOINT_SPEED:
            diverged, t_div = True, (k + 1) * dt
            break
    A = {k: v[:row] for k, v in A.items()}
    d = {"name": name + "_mujoco", "t": t_arr[:row], "status": status[:row], "effort": np.asarray(loop.effort),
         "payload_true": np.asarray(loop.payload_true), "payload_time": t_pay, "diverged": diverged,
         "divergence_time": t_div, "dt": dt, "dof": n, "plant": "mujoco", **A}
    d["identified"] = identified  # recorded either way: TaskResult.load checks payload_id against it
    if identified:
        d["load_events"] = np.asarray(loop.load_events, dtype=float)
    return TaskResult.from_core(d, name=name + "_mujoco")
