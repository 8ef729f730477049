"""rac.Arm: an N-joint serial arm (1 to 7 joints) from a URDF, with numpy dynamics.

An :class:`Arm` wraps the C++ model ``SerialChain<N>`` (``cpp/include/rac/chain/``)
through ``rac._core.SerialChainN``; every function below is one call of the C++
algorithm named in its docstring. Conventions (those of Pinocchio, so that values can
be compared with ``pinocchio`` directly):

* q [rad or m], qd [rad/s or m/s], qdd [rad/s^2 or m/s^2], tau [N m or N].
* Inertial parameters: 10 per link, link 1 first, each
  ``[m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz]`` in the joint frame
  F_i, I about its origin (Pinocchio's ``Inertia.toDynamicParameters`` order).
* Tip Jacobian (6, N) and Jdot qd (6,): rows 0-2 the linear velocity of the tip origin,
  rows 3-5 the angular velocity, both in base-frame axes (Pinocchio's
  ``LOCAL_WORLD_ALIGNED``).
* C(q, qd) is the Christoffel matrix: Mdot - 2 C is skew and
  ``regressor_slotine_li(q, qd, v, a) @ parameters() == M a + C(q, qd) v + g``.
* Joint friction (URDF ``<dynamics damping friction>``) is not in
  ``inverse_dynamics``/``forward_dynamics`` (rigid-body terms, as Pinocchio's rnea and
  aba); ``friction_torque(qd)`` gives it.

Bad input: a wrong shape or a non-finite entry (NaN, inf) in any argument is a
``ValueError`` naming the argument, never a NaN passed on. A finite argument whose
result overflows (qd = 1e200 in ``inverse_dynamics``, tau = 1e308 in ``forward_dynamics``,
a theta whose mass matrix is singular) is a ``ValueError`` naming the call and the
argument: no model call returns inf or NaN. Positions outside the joint limits are
computed (the model is defined there); ``limit_violations`` reports them.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Dict, List, Mapping, Optional, Sequence, Union

import numpy as np

from . import _core
from .urdf import ChainDescription, check_magnitudes, load_urdf

__all__ = ["Arm", "BaseParameterMap", "ROBOTS_DIR", "payload_parameters"]

#: Directory of the shipped URDFs (panda.urdf, ur5.urdf, two_link.urdf and their LICENSE).
ROBOTS_DIR = Path(__file__).resolve().parent / "data" / "robots"

#: The paper's gravity (Table 1): 9.8 m/s^2 along -y of the two-link arm's base frame.
TWO_LINK_GRAVITY = (0.0, -9.8, 0.0)


def _arg(x, name: str, kind: str = "real"):
    """An argument converted in Python before it reaches a binding (whose own refusal is
    pybind11's "incompatible function arguments"): ``kind`` "real" (int or float, not a
    bool), "int" (an integer, not a bool) or "bool"; TypeError naming `name`."""
    if isinstance(x, np.ndarray) and x.ndim == 0:
        x = x[()]  # a 0-d array: its scalar
    if kind == "bool":
        if not isinstance(x, (bool, np.bool_)):
            raise TypeError(f"{name} must be True or False (got {type(x).__name__} {x!r})")
        return bool(x)
    if isinstance(x, (bool, np.bool_)):
        raise TypeError(f"{name} must be {'an integer' if kind == 'int' else 'a real number'}, not a bool")
    if kind == "int":
        if not isinstance(x, (int, np.integer)):
            raise TypeError(f"{name} must be an integer (got {type(x).__name__} {x!r})")
        return int(x)
    if not isinstance(x, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name} must be a real number (got {type(x).__name__} {x!r})")
    return float(x)


def _skew(c: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -c[2], c[1]], [c[2], 0.0, -c[0]], [-c[1], c[0], 0.0]])


def _sym(p: np.ndarray) -> np.ndarray:
    """The rotational inertia of 10 parameters (order above) as a 3x3 matrix."""
    return np.array([[p[4], p[5], p[7]], [p[5], p[6], p[8]], [p[7], p[8], p[9]]])


def payload_parameters(mass: float, com: Sequence[float] = (0.0, 0.0, 0.0),
                       inertia: Optional[Sequence[Sequence[float]]] = None) -> np.ndarray:
    """The 10 parameters of a rigid payload, about the origin of the frame `com` is given in.

    mass [kg] > 0; com [m], its centre of mass; inertia [kg m^2], its (3, 3) rotational
    inertia about the centre of mass (default zero: a point mass), symmetric positive
    semi-definite. Returns ``[m, m c, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz]`` with
    I = inertia + m S(c)^T S(c).
    """
    m = _arg(mass, "mass")
    if not (math.isfinite(m) and m > 0.0):
        raise ValueError(f"mass must be finite and > 0 (got {mass})")
    c = np.asarray(com) if not isinstance(com, (str, bytes)) else None
    if c is None or c.dtype.kind not in "fiu":
        raise TypeError(f"com must be 3 real numbers [m] (got {com!r})")
    c = c.astype(float)
    if c.shape != (3,) or not np.all(np.isfinite(c)):
        raise ValueError(f"com must be 3 finite numbers (got {com!r})")
    Ic = np.zeros((3, 3)) if inertia is None else np.asarray(inertia, dtype=float)
    if Ic.shape != (3, 3) or not np.all(np.isfinite(Ic)) or not np.allclose(Ic, Ic.T, rtol=0, atol=1e-15):
        raise ValueError("inertia must be a finite symmetric (3, 3) matrix")
    if np.linalg.eigvalsh(Ic)[0] < -1e-12 * (1.0 + np.trace(Ic)):
        raise ValueError("inertia must be positive semi-definite")
    S = _skew(c)
    I = Ic + m * S.T @ S
    h = m * c
    return np.array([m, h[0], h[1], h[2], I[0, 0], I[0, 1], I[1, 1], I[0, 2], I[1, 2], I[2, 2]])



#: Most samples :meth:`Arm.base_parameters` stacks (each one Y_sl on a random state).
MAX_BASE_SAMPLES = 2000

class BaseParameterMap:
    """Identifiable parameters of an arm (from :meth:`Arm.base_parameters`).

    rank: r; independent, dependent: column indices into the 10N parameters;
    map: the (r, 10N) matrix P with theta_b = P theta; residual: how exactly the
    stacked regressor satisfies the map. ``to_base(theta)`` = P theta;
    ``regressor(Y)`` = Y[:, independent], so that regressor(Y) @ to_base(theta) == Y @ theta.
    """

    def __init__(self, d: dict):
        self.rank = int(d["rank"])
        self.independent = np.asarray(d["independent"], dtype=int)
        self.dependent = np.asarray(d["dependent"], dtype=int)
        self.map = np.asarray(d["map"])
        self.residual = float(d["residual"])
        for a in (self.independent, self.dependent, self.map):
            a.flags.writeable = False

    def to_base(self, theta) -> np.ndarray:
        """theta_b = P theta, (r,)."""
        theta = np.asarray(theta, dtype=float)
        if theta.shape != (self.map.shape[1],):
            raise ValueError(f"theta must have shape ({self.map.shape[1]},) (got {theta.shape})")
        return self.map @ theta

    def regressor(self, Y) -> np.ndarray:
        """Y_b = Y[:, independent], (N, r)."""
        Y = np.asarray(Y, dtype=float)
        if Y.ndim != 2 or Y.shape[1] != self.map.shape[1]:
            raise ValueError(f"Y must have shape (N, {self.map.shape[1]}) (got {Y.shape})")
        return Y[:, self.independent]

    def __repr__(self) -> str:
        return f"BaseParameterMap(rank={self.rank} of {self.map.shape[1]})"


class Arm:
    """A serial arm: model functions of ``SerialChain<N>`` on numpy arrays.

    Build one with :meth:`from_urdf`, :meth:`panda`, :meth:`ur5` or :meth:`two_link`, or
    from a :class:`rac.urdf.ChainDescription` (or its ``to_dict()``). Construction
    validates the description (``ValueError`` naming the joint or link) and checks that
    the mass matrix is positive definite at four configurations inside the limits.
    Instances are immutable; :meth:`with_payload`, :meth:`scaled` and
    :meth:`with_parameters` return new arms. Not thread-safe: each Arm owns one
    workspace (make one Arm per thread).
    """

    def __init__(self, description: Union[ChainDescription, Mapping], notes: Sequence[str] = ()):
        if isinstance(description, ChainDescription):
            notes = tuple(description.notes) + tuple(notes)
            description = description.to_dict()
        elif not isinstance(description, Mapping):
            raise ValueError("description must be a rac.urdf.ChainDescription or a dict")
        n = len(description.get("joints", ()))
        if not (1 <= n <= _core.CHAIN_MAX_DOF):
            raise ValueError(f"description has {n} moving joints; rac.Arm supports 1 to {_core.CHAIN_MAX_DOF}")
        check_magnitudes(description)
        self._init(_core.serial_chain(dict(description)), tuple(notes))
        self._check_mass_matrix()

    def _init(self, chain, notes):
        self._chain = chain
        self._notes = tuple(notes)
        self._source = None  # where the arm came from (a shipped robot or a URDF file), for scenario files

    @property
    def source(self) -> Optional[dict]:
        """Where this arm was loaded from: ``{"robot": "panda"}`` for a shipped arm,
        ``{"urdf": path, "base": ..., "tip": ..., "locked": {...}, "gravity": [...]}`` for
        :meth:`from_urdf`, ``None`` for an arm built from a description or a copy with other
        parameters (a scenario file then carries the whole description)."""
        return None if self._source is None else dict(self._source)

    @classmethod
    def _wrap(cls, chain, notes) -> "Arm":
        arm = cls.__new__(cls)
        arm._init(chain, notes)
        return arm

    # --- construction ---------------------------------------------------------------------

    @classmethod
    def from_urdf(cls, path, base_link: str, tip_link: str, locked_joints: Optional[Mapping[str, float]] = None,
                  gravity: Sequence[float] = (0.0, 0.0, -9.81), fix_inertia: bool = False) -> "Arm":
        """The chain from `base_link` to `tip_link` of a URDF file (rules: :mod:`rac.urdf`).

        locked_joints: {joint name: position [rad or m]} of movable joints held fixed (in
        the chain, or on a branch such as a gripper's fingers); gravity [m/s^2] in the
        base_link frame. Defaults the URDF left open (missing effort or velocity limits:
        +inf; continuous joints: no position limits) are listed in :attr:`notes`.
        A link whose principal moments break the triangle inequality by at most
        ``rac.urdf.INERTIA_TOLERANCE`` (5 %) of the largest is loaded as given with a
        :class:`rac.urdf.InertiaWarning` (and a note); ``fix_inertia=True`` loads the
        nearest physical inertia instead (:func:`rac.urdf.nearest_physical_inertia`).
        """
        if not isinstance(fix_inertia, (bool, np.bool_)):
            raise TypeError(f"fix_inertia must be True or False (got {fix_inertia!r})")
        arm = cls(load_urdf(path, base_link, tip_link, locked_joints, gravity, fix_inertia=bool(fix_inertia)))
        arm._source = {"urdf": str(path), "base": str(base_link), "tip": str(tip_link),
                       "locked": {str(k): float(v) for k, v in dict(locked_joints or {}).items()},
                       "gravity": [float(g) for g in gravity]}
        if fix_inertia:
            arm._source["fix_inertia"] = True
        return arm

    @classmethod
    def panda(cls, fingers: float = 0.0) -> "Arm":
        """Franka Emika Panda (example-robot-data 6.0.0, inertia only): 7 arm joints,
        base ``panda_link0``, tip ``panda_link8`` (the flange); the hand and both fingers,
        locked at opening `fingers` [m] each (0 to 0.04), are merged into link 7.
        Gravity (0, 0, -9.81)."""
        arm = cls.from_urdf(ROBOTS_DIR / "panda.urdf", "panda_link0", "panda_link8",
                            {"panda_finger_joint1": fingers, "panda_finger_joint2": fingers})
        arm._source = {"robot": "panda", "fingers": float(fingers)}
        return arm

    @classmethod
    def ur5(cls) -> "Arm":
        """Universal Robots UR5 (example-robot-data 6.0.0, inertia only): 6 joints, base
        ``base_link``, tip ``tool0``. Gravity (0, 0, -9.81)."""
        arm = cls.from_urdf(ROBOTS_DIR / "ur5.urdf", "base_link", "tool0")
        arm._source = {"robot": "ur5"}
        return arm

    @classmethod
    def two_link(cls) -> "Arm":
        """The paper's two-link arm (Table 1: l1 = l2 = 1 m, point masses m1 = m2 = 1 kg at
        the distal ends) from two_link.urdf, moving in the x-y plane of its base frame
        with gravity 9.8 m/s^2 along -y, so that its M, C, g, FK and J equal rac's closed
        form (``rac.mass_matrix(rac.theta(rac.table1_arm()), q)``, ...). The tip is the
        second mass. No torque limits (the URDF gives none: +inf, see :attr:`notes`)."""
        arm = cls.from_urdf(ROBOTS_DIR / "two_link.urdf", "base", "tip", gravity=TWO_LINK_GRAVITY)
        arm._source = {"robot": "two_link"}
        return arm

    # --- description ----------------------------------------------------------------------

    @property
    def chain(self):
        """The underlying ``rac._core.SerialChainN`` object."""
        return self._chain

    @property
    def dof(self) -> int:
        """Number of moving joints N."""
        return self._chain.dof

    @property
    def name(self) -> str:
        return self._chain.name

    @property
    def joint_names(self) -> List[str]:
        return list(self._chain.joint_names)

    @property
    def link_names(self) -> List[str]:
        """The moving links (URDF child link of each joint)."""
        return list(self._chain.link_names)

    @property
    def joint_types(self) -> List[str]:
        """'revolute' or 'prismatic' per joint."""
        return list(self._chain.joint_types)

    @property
    def lower(self) -> np.ndarray:
        """Lower position limits [rad or m] (-inf where none)."""
        return self._chain.lower

    @property
    def upper(self) -> np.ndarray:
        """Upper position limits [rad or m] (+inf where none)."""
        return self._chain.upper

    @property
    def velocity_limit(self) -> np.ndarray:
        """Velocity limits [rad/s or m/s] (+inf where none)."""
        return self._chain.velocity_limit

    @property
    def effort_limit(self) -> np.ndarray:
        """Effort limits [N m or N] (+inf where none)."""
        return self._chain.effort_limit

    @property
    def damping(self) -> np.ndarray:
        """Viscous joint friction [N m s/rad or N s/m]."""
        return self._chain.damping

    @property
    def friction(self) -> np.ndarray:
        """Coulomb joint friction [N m or N]."""
        return self._chain.friction

    @property
    def gravity_vector(self) -> np.ndarray:
        """Gravitational acceleration in the base frame [m/s^2], (3,)."""
        return self._chain.gravity

    @property
    def tip(self) -> np.ndarray:
        """Pose of the tip frame in the last joint frame F_N, (4, 4)."""
        return self._chain.tip

    @property
    def notes(self) -> tuple:
        """Defaults the loader used (missing limits and the like) and links loaded with a
        near-physical inertia (:class:`rac.urdf.InertiaWarning`), one sentence each."""
        return self._notes

    def description(self) -> dict:
        """The validated description (the dict form of :class:`rac.urdf.ChainDescription`)."""
        return self._chain.description()

    def parameters(self) -> np.ndarray:
        """The 10N inertial parameters (order in the module docstring) [kg, kg m, kg m^2]."""
        return self._chain.parameters()

    def __repr__(self) -> str:
        return f"Arm({self.name!r}, dof={self.dof}, joints={self.joint_names})"

    # --- kinematics -----------------------------------------------------------------------

    def forward_kinematics(self, q) -> np.ndarray:
        """Tip pose in the base frame, (4, 4) homogeneous [m] (rac/chain/kinematics.hpp)."""
        return self._finite("forward_kinematics", self._chain.forward_kinematics, ("q",), (q,))

    def link_poses(self, q) -> np.ndarray:
        """Poses of the joint frames F_1..F_N in the base frame, (N, 4, 4)."""
        return self._finite("link_poses", self._chain.link_poses, ("q",), (q,))

    def jacobian(self, q) -> np.ndarray:
        """Tip Jacobian (6, N): [linear [m/rad]; angular [1]] in base-frame axes
        (rac/chain/jacobian.hpp, Pinocchio's LOCAL_WORLD_ALIGNED)."""
        return self._finite("jacobian", self._chain.jacobian, ("q",), (q,))

    def bias_acceleration(self, q, qd) -> np.ndarray:
        """Jdot(q, qd) qd of the tip (6,): the tip's linear [m/s^2] and angular [rad/s^2]
        acceleration at qdd = 0 without gravity (Pinocchio's classical acceleration)."""
        return self._finite("bias_acceleration", self._chain.bias_acceleration, ("q", "qd"), (q, qd))

    # --- dynamics -------------------------------------------------------------------------

    def mass_matrix(self, q, theta=None) -> np.ndarray:
        """M(q) (N, N) [kg m^2 / kg] by CRBA (rac/chain/crba.hpp); `theta` (10N) replaces
        the arm's parameters."""
        return self._finite("mass_matrix", self._chain.mass_matrix, ("q", "theta"), (q, theta))

    def coriolis_matrix(self, q, qd, theta=None) -> np.ndarray:
        """The Christoffel matrix C(q, qd) (N, N) [N m s/rad] (rac/chain/coriolis.hpp)."""
        return self._finite("coriolis_matrix", self._chain.coriolis_matrix, ("q", "qd", "theta"), (q, qd, theta))

    def gravity(self, q, theta=None) -> np.ndarray:
        """g(q) (N,) [N m or N] (rac/chain/gravity.hpp)."""
        return self._finite("gravity", self._chain.gravity_torque, ("q", "theta"), (q, theta))

    def inverse_dynamics(self, q, qd, qdd, theta=None) -> np.ndarray:
        """tau = M(q) qdd + C(q, qd) qd + g(q) (N,) by RNEA (rac/chain/rnea.hpp)."""
        return self._finite("inverse_dynamics", self._chain.rnea, ("q", "qd", "qdd", "theta"), (q, qd, qdd, theta))

    def inverse_dynamics_slotine_li(self, q, qd, v, a, theta=None) -> np.ndarray:
        """M(q) a + C(q, qd) v + g(q) (N,) by the two-velocity RNEA (rac/chain/rnea_slotine_li.hpp)."""
        return self._finite("inverse_dynamics_slotine_li", self._chain.rnea_slotine_li, ("q", "qd", "v", "a", "theta"), (q, qd, v, a, theta))

    def regressor_slotine_li(self, q, qd, v, a) -> np.ndarray:
        """Y_sl(q, qd, v, a) (N, 10N) with Y_sl @ parameters() = M(q) a + C(q, qd) v + g(q),
        in one recursive pass (rac/chain/regressor.hpp)."""
        return self._finite("regressor_slotine_li", self._chain.regressor_slotine_li, ("q", "qd", "v", "a"), (q, qd, v, a))

    def momentum_regressors(self, q, qd):
        """(Y_M, Y_2), each (N, 10N): Y_M @ parameters() = M(q) qd and Y_2 @ parameters() =
        g(q) - C(q, qd)^T qd, the filtered torque model of composite adaptation, in one
        recursive pass (rac/chain/momentum_regressor.hpp)."""
        Y = self._finite("momentum_regressors", lambda q, qd: np.stack(self._chain.momentum_regressors(q, qd)),
                         ("q", "qd"), (q, qd))
        return Y[0], Y[1]

    def forward_dynamics(self, q, qd, tau, method: str = "aba", theta=None) -> np.ndarray:
        """qdd = M(q)^-1 (tau - C(q, qd) qd - g(q)) (N,), by the articulated-body algorithm
        (method='aba') or CRBA + Cholesky ('crba') (rac/chain/aba.hpp). Joint friction is
        not included: pass ``tau + friction_torque(qd)`` for the arm with friction."""
        if method == "aba":
            return self._finite("forward_dynamics", self._chain.aba, ("q", "qd", "tau", "theta"), (q, qd, tau, theta))
        if method == "crba":
            if theta is not None:  # CRBA + Cholesky on a singular M(q, theta) would return a finite guess
                M = self._finite("forward_dynamics", self._chain.mass_matrix, ("q", "theta"), (q, theta))
                try:
                    np.linalg.cholesky(M)
                except np.linalg.LinAlgError:
                    raise ValueError("Arm.forward_dynamics: argument theta (not a physical parameter set: its mass "
                                     "matrix is not positive definite at q)") from None
            return self._finite("forward_dynamics", self._chain.forward_dynamics_crba, ("q", "qd", "tau", "theta"), (q, qd, tau, theta))
        raise ValueError(f"method must be 'aba' or 'crba' (got {method!r})")

    def friction_torque(self, qd, eps: float = 0.0) -> np.ndarray:
        """-damping qd - friction sgn(qd) (N,) [N m or N]; sgn smoothed as tanh(qd/eps) when
        eps > 0 [rad/s or m/s] (rac/chain/friction.hpp)."""
        return self._finite("friction_torque", self._chain.friction_torque, ("qd", "eps"), (qd, _arg(eps, "eps")))

    def limit_violations(self, q, qd=None, tau=None) -> List[str]:
        """The joints outside their position, velocity or effort limits, one sentence each
        (empty when none). ValueError on a wrong shape or a non-finite entry."""
        out = []
        checks = [("q", q, self.lower, self.upper, "position")]
        if qd is not None:
            checks.append(("qd", qd, -self.velocity_limit, self.velocity_limit, "velocity"))
        if tau is not None:
            checks.append(("tau", tau, -self.effort_limit, self.effort_limit, "effort"))
        for arg, x, lo, hi, what in checks:
            x = self._vector(x, arg)
            for i in np.nonzero((x < lo) | (x > hi))[0]:
                out.append(f"joint '{self.joint_names[i]}': {arg} = {x[i]:.6g} outside its {what} limits "
                           f"[{lo[i]:.6g}, {hi[i]:.6g}]")
        return out

    def status(self, q, qd, tau=None) -> int:
        """The real-time status word of (q, qd[, tau]) (rac/chain/limits.hpp): bit
        ``rac.status.FAULT_NONFINITE`` for a NaN/inf entry (no ValueError here: this is
        the check a loop runs), and the informational bits ``rac._core.CHAIN_POSITION_LIMIT``,
        ``CHAIN_VELOCITY_LIMIT``, ``CHAIN_EFFORT_LIMIT``. 0 = all within limits."""
        s = self._chain.check_state(q, qd)
        if tau is not None:
            s |= self._chain.check_effort(tau)
        return int(s)

    # --- identifiable parameters and simulation -------------------------------------------

    def base_parameters(self, samples: int = 50, seed: int = 1, tol: float = 1e-9) -> "BaseParameterMap":
        """The identifiable (base) parameters: numeric column-pivoted QR of Y_sl stacked on
        `samples` seeded random states (rac/chain/base_parameters.hpp; computed once per
        argument set and cached). Panda: 43 of 70, UR5: 36 of 60. At most
        :data:`MAX_BASE_SAMPLES` samples (about 0.25 s on a 7-joint arm; the rank is settled
        long before: 50 give the Panda's 43)."""
        key = (_arg(samples, "samples", "int"), _arg(seed, "seed", "int"), _arg(tol, "tol"))
        if not 1 <= key[0] <= MAX_BASE_SAMPLES:
            raise ValueError(f"samples must be in [1, {MAX_BASE_SAMPLES}] (got {samples})")
        if not 0 <= key[1] < 2**32:
            raise ValueError(f"seed must be in [0, 2^32) (got {seed})")
        cache = self.__dict__.setdefault("_base_cache", {})
        if key not in cache:
            cache[key] = BaseParameterMap(self._chain.base_parameters(*key))
        return cache[key]

    def plant(self, dt: float = 1e-3, substeps: int = 1, coulomb_eps: float = 1e-2, friction: bool = True,
              method: str = "aba"):
        """A simulated copy of this arm, ``rac._core.ChainPlantN`` (rac/chain/plant.hpp): RK4
        with `substeps` per step dt [s], the URDF joint friction (Coulomb term smoothed as
        tanh(qd / coulomb_eps), coulomb_eps [rad/s]; friction=False drops it), forward
        dynamics by 'aba' or 'crba'. ``reset(q, qd)``, ``step(tau, tau_ext=None)`` -> status
        word (limits reported, never clamped), ``attach_payload(payload_parameters(...),
        t_attach)``, ``q``, ``qd``, ``qdd``, ``t``. substeps at most 10000 (a step of dt / 10^4)."""
        if not isinstance(method, str):
            raise TypeError(f"method must be 'aba' or 'crba' (got {type(method).__name__})")
        return self._chain.plant(_arg(dt, "dt"), _arg(substeps, "substeps", "int"), _arg(coulomb_eps, "coulomb_eps"),
                                 _arg(friction, "friction", "bool"), method)

    # --- copies with other parameters -----------------------------------------------------

    def with_parameters(self, theta) -> "Arm":
        """A copy with the 10N inertial parameters `theta` (validated: ValueError naming the link)."""
        return self._checked_copy(lambda: self._chain.with_parameters(theta), "with_parameters: theta: ",
                                  "with_parameters: theta: ")

    def _checked_copy(self, make, refused: str, checked: str) -> "Arm":
        """The Arm of the chain `make()` returns, its ValueError prefixed with `refused`, its
        mass matrix checked (positive definite, finite) with the prefix `checked`."""
        try:
            chain = make()
        except ValueError as e:
            raise ValueError(f"{refused}{e}") from None
        arm = Arm._wrap(chain, self._notes)
        arm._check_mass_matrix(checked)
        return arm

    def with_payload(self, mass: Optional[float] = None, com: Sequence[float] = (0.0, 0.0, 0.0),
                     inertia=None, parameters=None) -> "Arm":
        """A copy with a rigid payload fixed to the tip frame and merged into link N.

        Either mass [kg], com [m] (in the tip frame) and inertia [kg m^2] (about the
        payload's centre of mass, tip-frame axes; default zero = point mass), or its 10
        `parameters` about the tip origin (see :func:`payload_parameters`).
        """
        if parameters is None:
            if mass is None:
                raise ValueError("with_payload needs mass (and com, inertia) or parameters")
            parameters = payload_parameters(mass, com, inertia)
        elif mass is not None:
            raise ValueError("with_payload takes mass/com/inertia or parameters, not both")
        else:
            p = self._vector_of(parameters, 10, "parameters")
            if not p[0] > 0.0:
                raise ValueError(f"with_payload: parameters[0], the payload's mass, must be > 0 (got {p[0]:g})")
        return self._checked_copy(lambda: self._chain.with_payload(parameters), "with_payload: parameters: ",
                                  "with_payload: the payload: ")

    def scaled(self, mass: float = 1.0, inertia: Optional[float] = None) -> "Arm":
        """A nominal copy: every link's mass times `mass` (centres of mass kept) and its
        rotational inertia about the centre of mass times `inertia` (default: `mass`, so
        that all 10 parameters scale together). Both factors finite and > 0."""
        s_m = _arg(mass, "mass")
        s_i = s_m if inertia is None else _arg(inertia, "inertia")
        for name, s in (("mass", s_m), ("inertia", s_i)):
            if not (math.isfinite(s) and s > 0.0):
                raise ValueError(f"{name} factor must be finite and > 0 (got {s})")
        theta = self.parameters().copy()
        with np.errstate(over="ignore", invalid="ignore"):
            self._scale_into(theta, s_m, s_i)
        if not np.all(np.isfinite(theta)):
            raise ValueError(f"scaled: the factors mass = {s_m:g}, inertia = {s_i:g} overflow the parameters")
        arm = Arm._wrap(self._chain.with_parameters(theta), self._notes)
        arm._check_mass_matrix(f"scaled: the factors mass = {s_m:g}, inertia = {s_i:g}: ")
        return arm

    def _scale_into(self, theta: np.ndarray, s_m: float, s_i: float) -> None:
        for i in range(self.dof):
            p = theta[10 * i:10 * i + 10]
            m, h = p[0], p[1:4]
            c = h / m
            S = _skew(c)
            Ic = _sym(p) - m * S.T @ S
            I = s_i * Ic + s_m * m * S.T @ S
            theta[10 * i:10 * i + 10] = [s_m * m, *(s_m * h), I[0, 0], I[0, 1], I[1, 1], I[0, 2], I[1, 2], I[2, 2]]

    # --- helpers --------------------------------------------------------------------------

    @staticmethod
    def _vector_of(x, n: int, name: str) -> np.ndarray:
        raw = np.asarray(x) if not isinstance(x, (str, bytes)) else None
        if raw is None or raw.dtype.kind not in "fiu":
            raise TypeError(f"{name} must be {n} real numbers (got {type(x).__name__})")
        a = raw.astype(float)
        if a.shape != (n,) or not np.all(np.isfinite(a)):
            raise ValueError(f"{name} must be {n} finite numbers (got shape {a.shape})")
        return a

    def _vector(self, x, name: str) -> np.ndarray:
        raw = x if isinstance(x, np.ndarray) else np.asarray(x) if not isinstance(x, (str, bytes)) else None
        if raw is None or raw.dtype.kind not in "fiu" or isinstance(x, np.ma.MaskedArray):
            what = type(x).__name__ if raw is None else f"dtype {raw.dtype}"
            raise TypeError(f"{name} must be an array of shape ({self.dof},) of real numbers (float or int); "
                            f"got {what}")
        try:
            a = np.asarray(raw, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"{name} must be a float array of shape ({self.dof},)") from None
        if a.shape != (self.dof,):
            raise ValueError(f"{name} must have shape ({self.dof},) (got {a.shape})")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"{name} must be finite (got {a.tolist()})")
        return a

    _NOMINAL_ARGS = ("qd", "qdd", "v", "a", "tau")

    def _finite(self, call: str, fn, names, values):
        """fn(*values), or ValueError naming `call` and the argument(s) that made its result
        non-finite: each argument in turn replaced by a nominal one (zeros; theta: the
        arm's parameters) and the call repeated (only on this error path)."""
        out = fn(*values)
        if np.all(np.isfinite(out)):
            return out
        culprits = []
        for i, name in enumerate(names):
            if values[i] is None or name == "eps":
                continue
            if name == "theta":
                nominal = None
            elif name in self._NOMINAL_ARGS or name == "q":
                nominal = np.zeros(self.dof)
            else:
                continue
            trial = list(values)
            trial[i] = nominal
            try:
                if np.all(np.isfinite(fn(*trial))):
                    culprits.append(name)
            except (ValueError, TypeError):
                pass
        if not culprits:
            culprits = [n for n, v in zip(names, values) if v is not None and n != "eps"]

        def size(v):
            try:
                with np.errstate(over="ignore", invalid="ignore"):
                    return f"{float(np.max(np.abs(np.asarray(v, dtype=float)))):.3g}"
            except (TypeError, ValueError):
                return "?"
        what = " and ".join(f"theta (not a physical parameter set: its mass matrix is singular or overflows)"
                            if n == "theta" else f"{n} (largest |entry| {size(values[names.index(n)])}: too large "
                            "for this arm)" for n in culprits)
        raise ValueError(f"Arm.{call}: the result is not finite (an overflow or a singular mass matrix); "
                         f"argument {what}")

    def _check_mass_matrix(self, prefix: str = "") -> None:
        """M(q) finite and positive definite, with an inverse that does not overflow, at
        q = the limits' midpoints (0 where unlimited) and at three seeded random
        configurations inside the limits; ValueError naming the joint (`prefix`: the call
        that made this arm, for copies)."""
        lo = np.where(np.isfinite(self.lower), self.lower, -math.pi)
        hi = np.where(np.isfinite(self.upper), self.upper, math.pi)
        rng = np.random.default_rng(0)
        qs = [0.5 * (lo + hi)]  # 0 where unlimited
        qs += [rng.uniform(lo, hi) for _ in range(3)]
        for q in qs:
            M = self._chain.mass_matrix(q, None)
            if not np.all(np.isfinite(M)):
                raise ValueError(f"{prefix}a mass matrix that is not finite at q = {np.round(q, 6).tolist()} "
                                 "(an inertia, joint placement or tip too large)")
            for k in range(1, self.dof + 1):
                try:
                    L = np.linalg.cholesky(M[:k, :k])
                    with np.errstate(over="ignore", divide="ignore"):
                        pivot = float(L[k - 1, k - 1]) ** 2
                        if not (pivot > 0.0 and math.isfinite(1.0 / pivot)):
                            raise np.linalg.LinAlgError
                except np.linalg.LinAlgError:
                    raise ValueError(
                        f"{prefix}the mass matrix is not positive definite at q = {np.round(q, 6).tolist()}: joint "
                        f"'{self.joint_names[k - 1]}' moves no inertia that the joints before it do not "
                        "(a point mass on its axis, a massless end, or an inertia too small to invert?)") from None
