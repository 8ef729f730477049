"""A closed-loop run of the task-space controller on any serial arm, as data.

:class:`ArmScenario` (``rac.Scenario`` for an N-joint arm; the name ``rac.Scenario``
covers the paper's two-link scenarios too, see :mod:`rac.scenario_type`) holds
everything one run needs: the arm (a shipped robot or a URDF with base, tip and
locked joints), the task (3-D ``position`` or 6-D ``pose``), the path, the start,
the nominal model's error, the payload, the unmodelled joint friction, the sensor,
the controller's gains and priors, the load identifier, duration and rate. It is
plain data: :meth:`ArmScenario.to_dict` / :meth:`ArmScenario.from_dict` and the TOML
files of :func:`rac.save_scenario` round-trip it to the last bit, and
``rac.simulate(scenario)`` runs it in C++ (``cpp/include/rac/task/``, GIL released).

:meth:`ArmScenario.for_arm` builds one for an arm rac has never seen, with every gain
and prior derived from the nominal model and stated priors (never from the true
plant); docs/task.md, "Your own arm", gives the rules and their reasons.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, fields
from pathlib import Path as _FsPath
from typing import Any, Mapping, Optional, Sequence, Union

import numpy as np

from . import _core

__all__ = ["Payload", "Sensor", "Friction", "TaskPath", "ArmScenario", "DEFAULT_PAYLOAD_SIZE"]

#: Sides of the solid box whose inertia a :class:`Payload` has by default [m].
DEFAULT_PAYLOAD_SIZE = (0.08, 0.08, 0.08)

_TASKS = ("position", "pose")

#: The controller's model may be off the true arm by this factor, either way (a nominal_scale
#: of 1e-320 or 1e300 is a typo, not a model; the study's model_x0.5 and model_x2 are inside).
NOMINAL_SCALE_RANGE = (1e-3, 1e3)


def _vec(x, n: int, name: str) -> np.ndarray:
    raw = np.asarray(x) if not isinstance(x, (str, bytes)) else None
    if raw is None or raw.dtype.kind not in "fiu":
        raise TypeError(f"{name} must be {n} real numbers (got {type(x).__name__}"
                        f"{'' if raw is None else ' of dtype ' + str(raw.dtype)})")
    try:
        a = np.array(raw, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be {n} real numbers (got {x!r})") from None
    if a.ndim == 0:
        a = np.full(n, float(a))
    if a.shape != (n,):
        raise ValueError(f"{name} must have {n} entries (got shape {a.shape})")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite (got {a.tolist()})")
    return a


def _real(x, name: str, lo: float = -math.inf, hi: float = math.inf, lo_open: bool = False,
          allow_inf: bool = False) -> float:
    if isinstance(x, bool) or not isinstance(x, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name} must be a real number (got {type(x).__name__})")
    v = float(x)
    if math.isnan(v) or (math.isinf(v) and not allow_inf):
        raise ValueError(f"{name} must be finite (got {v})")
    if v < lo or v > hi or (lo_open and v == lo):
        raise ValueError(f"{name} must be in {'(' if lo_open else '['}{lo:g}, {hi:g}] (got {v:g})")
    return v


@dataclass
class Payload:
    """A rigid body fixed to the tip at ``time`` (unannounced to the controller) and let go
    at ``release`` (inf: never).

    mass [kg]; com its centre of mass in the tip frame [m]; inertia about the centre of
    mass [kg m^2] as a 3 x 3 matrix (tip-frame axes), or None for a solid box of sides
    ``size`` [m] (default 8 cm cube).
    """

    mass: float
    com: Sequence[float] = (0.0, 0.0, 0.0)
    time: float = 4.0
    release: float = math.inf
    size: Sequence[float] = DEFAULT_PAYLOAD_SIZE
    inertia: Optional[Any] = None

    def __post_init__(self):
        self.mass = _real(self.mass, "Payload.mass", 0.0, lo_open=True)
        self.com = tuple(_vec(self.com, 3, "Payload.com").tolist())
        self.time = _real(self.time, "Payload.time", 0.0)
        self.release = _real(self.release, "Payload.release", allow_inf=True)
        if not self.release > self.time:
            raise ValueError(f"Payload.release must be after Payload.time (got {self.release} <= {self.time})")
        self.size = tuple(_vec(self.size, 3, "Payload.size").tolist())
        if min(self.size) < 0:
            raise ValueError("Payload.size must be >= 0 m per side")
        if self.inertia is not None:
            try:
                I = np.array(self.inertia, dtype=float)
            except (TypeError, ValueError):
                raise TypeError(f"Payload.inertia must be a 3 x 3 matrix [kg m^2] or None (got {self.inertia!r})") from None
            if I.shape != (3, 3) or not np.all(np.isfinite(I)) or not np.allclose(I, I.T, atol=1e-12):
                raise ValueError("Payload.inertia must be a finite symmetric 3 x 3 matrix [kg m^2]")
            if np.linalg.eigvalsh(I).min() < -1e-12:
                raise ValueError("Payload.inertia must be positive semidefinite")
            self.inertia = I.tolist()

    def parameters(self) -> np.ndarray:
        """The 10 inertial parameters (tip frame, about its origin; rac/chain/spatial.hpp order)."""
        if self.inertia is None:
            return np.asarray(_core.box_payload(self.mass, np.array(self.com), np.array(self.size)))
        from .arm import payload_parameters

        return payload_parameters(self.mass, self.com, np.array(self.inertia))

    def to_dict(self) -> dict:
        d = {"mass": self.mass, "com": list(self.com), "time": self.time, "release": self.release,
             "size": list(self.size)}
        if self.inertia is not None:
            d["inertia"] = [list(r) for r in self.inertia]
        return d


@dataclass
class Sensor:
    """What the controller reads of the arm (rac/sensor.hpp has the formulas), and the
    estimators between the sensor and the controller.

    The sensor: ``q_noise_std`` [rad] white Gaussian noise on each joint position,
    ``encoder_resolution`` [rad] its quantisation step (0: none); ``velocity``
    ``"measured"`` (a velocity sensor with noise ``qd_noise_std`` [rad/s]) or
    ``"difference"`` (the backward difference of the measured position); ``x_noise_std``
    [m] a tip-position sensor with that noise per axis (0: none, the controller computes
    the tip from the joints); ``delay_samples`` [periods] between sensing and the
    controller; a dropout (NaN samples) of the tip sensor, and with ``dropout_joints`` of
    the joints, from ``dropout_start`` for ``dropout_duration`` [s]; ``seed`` of the noise.

    The estimators: ``velocity_cutoff`` [Hz] a first-order low-pass on the joint velocity
    (0: none); ``position_crossover`` [rad/s] a complementary filter on the joint position
    (the fast part from the filtered velocity, the slow part from the encoder; 0: none);
    ``x_time_constant`` [s] the complementary tip filter (the tip from the
    joints through the controller's kinematics, corrected by the low-passed tip-sensor
    residual; 0: none). None (the default) derives each from the stated noise: no filter
    for a noiseless signal (the run is then bitwise the unfiltered one).

    ``estimator``: ``"filter"`` (the two joint filters above), ``"observer"`` (in their
    place a model-based joint observer, rac/chain/joint_observer.hpp: a steady-state
    Kalman filter per joint on the nominal model and the applied torque, with a
    disturbance state, predicted over the delay) or ``"auto"`` (the default: the observer
    when the joint velocity is noisy and neither joint filter is set, else the filters).
    ``observer_intensity`` [rad^2/s^5] the process intensity of its disturbance state;
    None derives it (the fastest observer whose noise moves the torque by at most
    0.02 N m per sample through the largest joint gain).
    """

    x_noise_std: float = 0.0
    q_noise_std: float = 0.0
    qd_noise_std: float = 0.0
    encoder_resolution: float = 0.0
    delay_samples: int = 0
    seed: int = 1
    velocity: str = "measured"
    velocity_cutoff: Optional[float] = None
    position_crossover: Optional[float] = None
    x_time_constant: Optional[float] = None
    estimator: str = "auto"
    observer_intensity: Optional[float] = None
    dropout_start: float = 0.0
    dropout_duration: float = 0.0
    dropout_joints: bool = False

    def validate(self) -> None:
        for name in ("x_noise_std", "q_noise_std", "qd_noise_std", "encoder_resolution", "dropout_start",
                     "dropout_duration"):
            _real(getattr(self, name), f"sensor.{name}", 0.0)
        for name in ("velocity_cutoff", "position_crossover", "x_time_constant"):
            if getattr(self, name) is not None:
                _real(getattr(self, name), f"sensor.{name}", 0.0)
        if self.observer_intensity is not None:
            _real(self.observer_intensity, "sensor.observer_intensity", 0.0, lo_open=True)
        if self.estimator not in ("auto", "filter", "observer"):
            raise ValueError(f"sensor.estimator must be 'auto', 'filter' or 'observer' (got {self.estimator!r})")
        if self.velocity not in ("measured", "difference"):
            raise ValueError(f"sensor.velocity must be 'measured' or 'difference' (got {self.velocity!r})")
        if isinstance(self.delay_samples, bool) or not isinstance(self.delay_samples, (int, np.integer)):
            raise TypeError("sensor.delay_samples must be an integer")
        if not 0 <= self.delay_samples <= 10000:
            raise ValueError(f"sensor.delay_samples must be in [0, 10000] (got {self.delay_samples})")
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise TypeError("sensor.seed must be a non-negative integer")
        if not isinstance(self.dropout_joints, (bool, np.bool_)):
            raise TypeError("sensor.dropout_joints must be a bool")

    def to_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}

    def to_spec(self) -> dict:
        """The C++ form (python/src/chain_spec.hpp sensor_to_dict): None stays None (derived)."""
        d = self.to_dict()
        for k in ("x_noise_std", "q_noise_std", "qd_noise_std", "encoder_resolution", "dropout_start",
                  "dropout_duration"):
            d[k] = float(d[k])
        for k in ("velocity_cutoff", "position_crossover", "x_time_constant", "observer_intensity"):
            d[k] = None if d[k] is None else float(d[k])
        d["delay_samples"], d["seed"], d["dropout_joints"] = int(d["delay_samples"]), int(d["seed"]), \
            bool(d["dropout_joints"])
        return d


@dataclass
class Friction:
    """Joint friction of the true arm that the controller does not know, added to the
    URDF's <dynamics>: viscous [N m s/rad] and Coulomb [N m] per joint, the Coulomb term
    smoothed as tanh(qd / eps) [rad/s]."""

    viscous: Any = 0.0
    coulomb: Any = 0.0
    eps: float = 0.02

    def arrays(self, n: int):
        v = _vec(self.viscous, n, "friction.viscous")
        c = _vec(self.coulomb, n, "friction.coulomb")
        if v.min() < 0 or c.min() < 0:
            raise ValueError("friction.viscous and friction.coulomb must be >= 0")
        return v, c, _real(self.eps, "friction.eps", 0.0, lo_open=True)


@dataclass
class TaskPath:
    """The reference (rac/task/task_path.hpp): a circle of ``radius`` [m] about ``centre``
    [m] in the plane of unit ``normal`` at ``omega`` [rad/s] from ``phase`` [rad]; for
    the pose task the orientation R_d(t) = Rot(axis, amplitude sin(omega_o t)) R0."""

    centre: Sequence[float] = (0.4, 0.0, 0.5)
    radius: float = 0.1
    omega: float = 1.0
    phase: float = 0.0
    normal: Sequence[float] = (0.0, 0.0, 1.0)
    R0: Any = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
    axis: Sequence[float] = (1.0, 0.0, 0.0)
    amplitude: float = 0.0
    omega_o: float = 1.0

    def to_dict(self) -> dict:
        for f in fields(self):
            v = getattr(self, f.name)
            shape = {"R0": (3, 3), "centre": (3,), "normal": (3,), "axis": (3,)}.get(f.name, ())
            if isinstance(v, (bool, np.bool_, str, bytes)) or np.asarray(v).dtype.kind not in "fiu" \
                    or np.shape(v) != shape:
                raise TypeError(f"path.{f.name} must be {'a real number' if not shape else f'a {shape} array of real numbers'}"
                                f" (got {v!r})")
        return {"centre": list(map(float, self.centre)), "radius": float(self.radius), "omega": float(self.omega),
                "phase": float(self.phase), "normal": list(map(float, self.normal)),
                "R0": [list(map(float, r)) for r in np.asarray(self.R0, dtype=float)],
                "axis": list(map(float, self.axis)), "amplitude": float(self.amplitude),
                "omega_o": float(self.omega_o)}

    @classmethod
    def from_dict(cls, d: dict) -> "TaskPath":
        known = {f.name for f in fields(cls)}
        bad = set(d) - known
        if bad:
            raise ValueError(f"unknown field 'path.{sorted(bad)[0]}'; fields are {', '.join(sorted(known))}")
        kw = dict(d)
        for k in ("centre", "normal", "axis"):
            if k in kw:
                kw[k] = tuple(np.asarray(kw[k], dtype=float).tolist())
        if "R0" in kw:
            kw["R0"] = tuple(tuple(r) for r in np.asarray(kw["R0"], dtype=float).tolist())
        return cls(**kw)


def _arm_from_source(src: dict, base_dir: Optional[_FsPath] = None):
    from .arm import Arm

    if "robot" in src:
        robot = src["robot"]
        if robot == "panda":
            return Arm.panda(float(src.get("fingers", 0.0)))
        if robot == "ur5":
            return Arm.ur5()
        if robot == "two_link":
            return Arm.two_link()
        raise ValueError(f"arm.robot must be one of panda, ur5, two_link (got {robot!r})")
    if "urdf" in src:
        p = _FsPath(src["urdf"])
        if base_dir is not None and not p.is_absolute():
            p = base_dir / p
        for k in ("base", "tip"):
            if k not in src:
                raise ValueError(f"arm.{k} is missing (the URDF link names of the chain's base and tip)")
        return Arm.from_urdf(p, src["base"], src["tip"], src.get("locked") or None,
                             tuple(src.get("gravity", (0.0, 0.0, -9.81))), fix_inertia=src.get("fix_inertia", False))
    if "description" in src:
        return Arm(src["description"])
    raise ValueError("arm must name a shipped robot (robot = \"panda\"), a URDF (urdf, base, tip) or give a description")


class ArmScenario:
    """One closed-loop run on a serial arm (module docstring). Build one with
    :meth:`for_arm`, take a shipped one with ``rac.scenario("panda_payload")``, or read a
    file with :func:`rac.load_scenario`; edit any attribute; ``rac.simulate(sc)`` runs it.

    Attributes: ``name``; ``arm`` (:class:`rac.Arm`, the true arm); ``task``
    ("position" or "pose"); ``path`` (:class:`TaskPath`); ``q0``, ``qd0`` start [rad];
    ``nominal_scale`` (the controller's model = true masses and inertias x this: one
    number, or one per link, either side of 1); ``payload`` (:class:`Payload` or None);
    ``friction`` (:class:`Friction`); ``sensor`` (:class:`Sensor`); ``controller`` (dict
    of the controller's configuration fields, rac/task/controller.hpp
    TaskControllerConfig: ``alpha``, ``K``, ``K_matrix``, ``rho``, ``boundary_layer``,
    ``Gamma``, ``P_min``, ``P_max``, ``tau_max``, ...; :meth:`gains` lists them);
    ``identify`` (run the load identifier) and ``identifier`` (its configuration);
    ``duration`` [s]; ``dt`` controller period [s]; ``substeps`` RK4 steps of the true
    arm per period; ``plant`` ("rac" or "mujoco").
    """

    def __init__(self, arm, task: str = "position", *, name: str = "", path: Optional[TaskPath] = None,
                 q0=None, qd0=None, nominal_scale: Union[float, Sequence[float]] = 0.8,
                 payload: Optional[Payload] = None, friction: Optional[Friction] = None,
                 sensor: Optional[Sensor] = None, controller: Optional[dict] = None, identify: bool = False,
                 identifier: Optional[dict] = None, duration: float = 10.0, dt: float = 1e-3, substeps: int = 1,
                 plant: str = "rac", max_joint_speed: float = 20.0, unknown: str = "payload"):
        from .arm import Arm

        if not isinstance(arm, Arm):
            raise TypeError(f"arm must be a rac.Arm (got {type(arm).__name__})")
        self.name = str(name)
        self.arm = arm
        self.task = task
        self.path = path if path is not None else TaskPath()
        self.q0 = np.zeros(arm.dof) if q0 is None else np.array(q0, dtype=float)
        self.qd0 = np.zeros(arm.dof) if qd0 is None else np.array(qd0, dtype=float)
        self.nominal_scale = nominal_scale
        self.payload = payload
        self.friction = friction if friction is not None else Friction()
        self.sensor = sensor if sensor is not None else Sensor()
        self.controller = dict(controller or {})
        self.identify = identify
        self.identifier = dict(identifier or {})
        self.duration = duration
        self.dt = dt
        self.substeps = substeps
        self.plant = plant
        self.max_joint_speed = max_joint_speed
        self.unknown = unknown

    #: Every period is logged on an N-joint arm (the two-link loop can decimate): any other
    #: value is refused by :meth:`validate` rather than ignored.
    log_every = 1
    #: Memory budget of the run's log [bytes] (4 GiB, as the two-link ``Scenario.max_log_bytes``):
    #: :meth:`validate` refuses a run whose :meth:`log_bytes` is larger, before anything is
    #: allocated; raise it on the scenario (``sc.max_log_bytes = 16 * 2**30``) for a longer run
    #: (not saved in scenario files).
    max_log_bytes = float(4 << 30)

    def steps(self) -> int:
        """Controller periods of the run."""
        dt = _real(self.dt, "dt", 0.0, 1.0, lo_open=True)
        return int(round(_real(self.duration, "duration", 0.0, lo_open=True) / dt))

    def log_rows(self) -> int:
        """Rows of the run's log (steps + 1)."""
        return self.steps() + 1

    def log_bytes(self) -> int:
        """Bytes of the run's log (the C++ ChainTaskLog): per row t, q, qd, tau (N each), the
        tip's p, p_d, e_p, e_o (3 each), the estimate and the identifier's payload as doubles,
        and the status word (4 bytes)."""
        n = self.arm.dof
        p = 10 if self.unknown == "payload" else (10 * n if self.unknown == "all_links" else 10 + n - 1)
        return self.log_rows() * (8 * (1 + 3 * n + 12 + p + (10 if self.identify else 0)) + 4)

    def check_log_budget(self, hint: str = "shorten the run, or raise max_log_bytes") -> None:
        """ValueError unless the run's log fits :attr:`max_log_bytes` (and :attr:`log_every` is 1):
        the one rule of every scenario, checked before anything is allocated."""
        if isinstance(self.log_every, bool) or self.log_every != 1:
            raise ValueError(f"log_every: a run on an N-joint arm logs every period (got {self.log_every!r}); "
                             "set it to 1 and shorten the duration (or raise max_log_bytes) instead")
        budget = _real(self.max_log_bytes, "max_log_bytes", 0.0, lo_open=True)
        need, rows = self.log_bytes(), self.log_rows()
        if need > budget:
            raise ValueError(f"duration {self.duration:g} s at dt {self.dt:g} s asks for a log of {rows:.6g} rows x "
                             f"{need // rows} B = {need / 2**30:.3g} GiB, above the scenario's max_log_bytes = "
                             f"{budget / 2**30:.3g} GiB ({hint})")

    # ---- what the C++ loop reads ---------------------------------------------------------

    def _nominal_scales(self) -> np.ndarray:
        """nominal_scale per link, checked (ValueError naming it)."""
        s = self.nominal_scale
        lo, hi = NOMINAL_SCALE_RANGE
        if np.ndim(s) == 0:
            return np.full(self.arm.dof, _real(s, "nominal_scale", lo, hi))
        sv = _vec(s, self.arm.dof, "nominal_scale")
        if not (sv.min() >= lo and sv.max() <= hi):
            raise ValueError(f"nominal_scale must be in [{lo:g}, {hi:g}] per link (got {sv.tolist()})")
        return sv

    def nominal_parameters(self) -> np.ndarray:
        """The controller's nominal model, theta_k (10 per link): each link's 10 true
        parameters times its nominal_scale (what the C++ loop's nominal model is)."""
        return self.arm.parameters() * np.repeat(self._nominal_scales(), 10)

    def _nominal(self):
        """(nominal_scale for C++, nominal_arm description or None)."""
        if np.ndim(self.nominal_scale) == 0:
            return float(self._nominal_scales()[0]), None
        return 1.0, self.arm.chain.with_parameters(self.nominal_parameters()).description()

    def to_spec(self) -> dict:
        """The dict the C++ loop reads (python/src/chain_spec.hpp); ValueError / TypeError
        naming a bad field."""
        if self.task not in _TASKS:
            raise ValueError(f"task must be 'position' or 'pose' (got {self.task!r})")
        if self.task == "pose" and self.arm.dof < 6:
            raise ValueError(f"task 'pose' needs at least 6 moving joints; arm '{self.arm.name}' has {self.arm.dof}")
        if self.plant not in ("rac", "mujoco"):
            raise ValueError(f"plant must be 'rac' or 'mujoco' (got {self.plant!r})")
        n = self.arm.dof
        scale, nominal_arm = self._nominal()
        if not isinstance(self.sensor, Sensor):
            raise TypeError("sensor must be a rac.Sensor")
        self.sensor.validate()
        if self.payload is not None and not isinstance(self.payload, Payload):
            raise TypeError("payload must be a rac.Payload or None")
        if not isinstance(self.friction, Friction):
            raise TypeError("friction must be a rac.Friction")
        viscous, coulomb, eps = self.friction.arrays(n)
        if not isinstance(self.path, TaskPath):
            raise TypeError(f"path must be a rac.TaskPath (got {type(self.path).__name__})")
        for what in ("controller", "identifier"):
            if not isinstance(getattr(self, what), Mapping):
                raise TypeError(f"{what} must be a dict of {what} fields (got {type(getattr(self, what)).__name__})")
        if not isinstance(self.identify, (bool, np.bool_)):
            raise TypeError(f"identify must be True or False (got {self.identify!r})")
        dt = _real(self.dt, "dt", 0.0, 1.0, lo_open=True)
        duration = _real(self.duration, "duration", 0.0, lo_open=True)
        if duration < dt:
            raise ValueError(f"duration must be at least one period dt = {dt:g} s (got {duration:g})")
        self.check_log_budget()
        ctrl = dict(self.controller)
        ctrl["dt"] = dt
        ident = dict(self.identifier)
        ident.setdefault("dt", dt)
        p = self.payload
        out = {
            "name": self.name, "task": self.task, "arm": self.arm.description(), "nominal_scale": scale,
            "nominal_arm": nominal_arm, "unknown": self.unknown, "controller": ctrl,
            "path": self.path.to_dict(), "q0": _vec(self.q0, n, "q0"), "qd0": _vec(self.qd0, n, "qd0"),
            "friction": {"viscous": viscous, "coulomb": coulomb, "eps": eps},
            "payload": {"enabled": p is not None, "time": p.time if p else 4.0,
                        "release_time": p.release if p else math.inf,
                        "parameters": p.parameters() if p else np.zeros(10)},
            "duration": duration, "substeps": self.substeps, "max_joint_speed": self.max_joint_speed,
            "orientation_logged": self.task == "pose", "identify": bool(self.identify), "identifier": ident,
            "sensor": self.sensor.to_spec(),
        }
        _check_known_fields(out, self.controller, self.identifier)
        return out

    def validate(self) -> "ArmScenario":
        """Check every field (the C++ validation included) before anything runs; returns self."""
        _core.normalise_chain_scenario(self.to_spec())
        return self

    def gains(self) -> dict:
        """The controller's configuration as the C++ loop will use it (every field, defaults filled)."""
        return dict(_core.normalise_chain_scenario(self.to_spec())["controller"])

    def make_plant(self):
        """The true arm as the plant the closed loop integrates (``rac._core.ChainPlant``,
        rac/chain/plant.hpp): the URDF's friction and this scenario's unmodelled friction,
        the payload from its time to its release, the RK4 substeps of the run, at q0, qd0.
        ``step(tau)`` advances it by one period; ``q``, ``qd``, ``t``."""
        return _core.scenario_plant(self.to_spec())

    def copy(self) -> "ArmScenario":
        return copy.deepcopy(self)

    def __deepcopy__(self, memo):
        new = ArmScenario.__new__(ArmScenario)
        for k, v in self.__dict__.items():
            new.__dict__[k] = v if k == "arm" else copy.deepcopy(v, memo)  # the Arm is immutable
        return new

    def __repr__(self) -> str:
        pl = f", payload {self.payload.mass:g} kg at {self.payload.time:g} s" if self.payload else ""
        return (f"Scenario({self.name!r}: {self.arm.name} ({self.arm.dof} joints), {self.task} task, "
                f"{self.duration:g} s at {1.0 / self.dt:g} Hz{pl})")

    # ---- data both ways --------------------------------------------------------------------

    def to_dict(self, base_dir: Optional[_FsPath] = None) -> dict:
        """Plain data (the ``[scenario]`` table of a TOML file); the arm by its source
        (a shipped robot, or a URDF path relative to `base_dir`) or, without one, its whole
        description. Floats keep every bit."""
        src = self.arm.source
        if src is not None and "urdf" in src and base_dir is not None:
            try:
                src["urdf"] = str(_FsPath(src["urdf"]).resolve().relative_to(base_dir.resolve()))
            except ValueError:
                src["urdf"] = str(_FsPath(src["urdf"]).resolve())
        if src is None:
            src = {"description": _plain(self.arm.description())}
        ns = self.nominal_scale
        return {
            "kind": "arm", "task": self.task, "duration": float(self.duration), "dt": float(self.dt),
            "substeps": int(self.substeps), "plant": self.plant, "max_joint_speed": float(self.max_joint_speed),
            "unknown": self.unknown, "identify": bool(self.identify),
            "nominal_scale": float(ns) if np.ndim(ns) == 0 else [float(x) for x in ns],
            "q0": [float(x) for x in self.q0], "qd0": [float(x) for x in self.qd0],
            "arm": src, "path": self.path.to_dict(),
            **({"payload": self.payload.to_dict()} if self.payload is not None else {}),
            "friction": {"viscous": _plain(np.broadcast_to(np.asarray(self.friction.viscous, float), (self.arm.dof,))),
                         "coulomb": _plain(np.broadcast_to(np.asarray(self.friction.coulomb, float), (self.arm.dof,))),
                         "eps": float(self.friction.eps)},
            "sensor": {k: v for k, v in self.sensor.to_dict().items() if v is not None},  # None: derived
            "controller": {k: _plain(v) for k, v in self.controller.items()},
            "identifier": {k: _plain(v) for k, v in self.identifier.items()},
        }

    @classmethod
    def from_dict(cls, d: dict, name: str = "", base_dir: Optional[_FsPath] = None) -> "ArmScenario":
        """Inverse of :meth:`to_dict`; ValueError naming an unknown or bad key."""
        d = dict(d)
        known = {"kind", "task", "duration", "dt", "substeps", "plant", "max_joint_speed", "unknown", "identify",
                 "nominal_scale", "q0", "qd0", "arm", "path", "payload", "friction", "sensor", "controller",
                 "identifier"}
        bad = set(d) - known
        if bad:
            raise ValueError(f"unknown field 'scenario.{sorted(bad)[0]}'; fields are {', '.join(sorted(known))}")
        if "arm" not in d or not isinstance(d["arm"], dict):
            raise ValueError("scenario.arm is missing (robot = \"panda\", or urdf, base and tip)")
        arm = _arm_from_source(d["arm"], base_dir)
        pl = d.get("payload")
        sensor = d.get("sensor", {})
        bad = set(sensor) - {f.name for f in fields(Sensor)}
        if bad:
            raise ValueError(f"unknown field 'sensor.{sorted(bad)[0]}'")
        fr = d.get("friction", {})
        bad = set(fr) - {"viscous", "coulomb", "eps"}
        if bad:
            raise ValueError(f"unknown field 'friction.{sorted(bad)[0]}'")
        if pl is not None:
            bad = set(pl) - {f.name for f in fields(Payload)}
            if bad:
                raise ValueError(f"unknown field 'payload.{sorted(bad)[0]}'")
        ctrl = {k: (np.asarray(v, dtype=float) if isinstance(v, list) else v) for k, v in d.get("controller", {}).items()}
        ident = {k: (np.asarray(v, dtype=float) if isinstance(v, list) else v) for k, v in d.get("identifier", {}).items()}
        ns = d.get("nominal_scale", 0.8)
        return cls(arm, d.get("task", "position"), name=name, path=TaskPath.from_dict(d.get("path", {})),
                   q0=d.get("q0"), qd0=d.get("qd0"), nominal_scale=ns if np.ndim(ns) == 0 else list(ns),
                   payload=Payload(**pl) if pl is not None else None,
                   friction=Friction(**{k: (list(v) if isinstance(v, list) else v) for k, v in fr.items()}),
                   sensor=Sensor(**sensor), controller=ctrl, identify=bool(d.get("identify", False)),
                   identifier=ident, duration=d.get("duration", 10.0), dt=d.get("dt", 1e-3),
                   substeps=d.get("substeps", 1), plant=d.get("plant", "rac"),
                   max_joint_speed=d.get("max_joint_speed", 20.0), unknown=d.get("unknown", "payload"))

    @classmethod
    def from_spec(cls, spec: dict, arm, payload: Optional[Payload] = None) -> "ArmScenario":
        """From a C++ scenario dict (python/src/chain_spec.hpp) on `arm`, whose description
        must equal the dict's; the payload is given as a :class:`Payload` whose parameters
        equal the dict's (checked bitwise)."""
        p = spec["payload"]
        if bool(p["enabled"]) != (payload is not None) or (
                payload is not None and not np.array_equal(payload.parameters(), np.asarray(p["parameters"]))):
            raise ValueError("from_spec: the payload does not match the scenario's parameters")
        if payload is not None and (payload.time != p["time"] or payload.release != p["release_time"]):
            raise ValueError("from_spec: the payload's time or release does not match the scenario's")
        if spec.get("nominal_arm") is not None:
            raise ValueError("from_spec: a nominal arm of its own is not read back; use nominal_scale per link")
        s = spec["sensor"]
        f = spec["friction"]
        return cls(arm, spec["task"], name=spec["name"], path=TaskPath.from_dict(dict(spec["path"])),
                   q0=np.asarray(spec["q0"]), qd0=np.asarray(spec["qd0"]), nominal_scale=spec["nominal_scale"],
                   payload=payload,
                   friction=Friction(np.asarray(f["viscous"]).tolist(), np.asarray(f["coulomb"]).tolist(), f["eps"]),
                   sensor=Sensor(**{k: s[k] for k in (f.name for f in fields(Sensor))}),
                   controller={k: v for k, v in spec["controller"].items() if k != "dt"},
                   identify=bool(spec["identify"]),
                   identifier={k: v for k, v in spec["identifier"].items() if k != "dt"},
                   duration=spec["duration"], dt=spec["controller"]["dt"], substeps=spec["substeps"],
                   max_joint_speed=spec["max_joint_speed"], unknown=spec["unknown"])

    # ---- a scenario for an arm rac has never seen ------------------------------------------

    @classmethod
    def for_arm(cls, arm, task: str = "position", nominal_scale: Union[float, Sequence[float]] = 0.8,
                duration: float = 10.0, payload: Optional[Payload] = None, *, name: str = "",
                rated_payload: Optional[float] = None, radius: Optional[float] = None,
                initial_error: float = 0.01, friction: Optional[Friction] = None, sensor: Optional[Sensor] = None,
                dt: float = 1e-3, identify: Optional[bool] = None, q_start=None, **controller) -> "ArmScenario":
        """A scenario on `arm` with a reachable default path and gains from the nominal model.

        Path: a horizontal circle (radius 0.1 m, or 15 % of the arm's reach if smaller, at
        1 rad/s) about the tip position of a start configuration away from joint limits and
        singularities (the best-conditioned of a few seeded candidates, or `q_start`); the
        pose task adds +-10 degrees of rotation about the base x axis at 1 rad/s around the
        start orientation. The whole path is walked by IK before the run; a point that no
        candidate reaches is a ValueError naming it. The run starts at rest,
        `initial_error` [m] from the path. Gains and priors (docs/task.md, "Your own arm"):
        from the nominal model at q0 and the stated `rated_payload` [kg] (default: a
        quarter of the arm's nominal mass), never from the true arm; any controller field
        can be given as a keyword (``alpha=30.0``, ``K_matrix=...``) and overrides the rule.
        `identify` runs the load identifier (default: when the payload arrives after t = 0).
        """
        from .arm import Arm

        if not isinstance(arm, Arm):
            raise TypeError(f"arm must be a rac.Arm (got {type(arm).__name__})")
        if task not in _TASKS:
            raise ValueError(f"task must be 'position' or 'pose' (got {task!r})")
        n = arm.dof
        if task == "pose" and n < 6:
            raise ValueError(f"task 'pose' needs at least 6 moving joints; arm '{arm.name}' has {n}: use 'position'")
        if not 1 <= n <= _core.TASK_LOOP_MAX_JOINTS:
            raise ValueError(f"arm '{arm.name}' has {n} moving joints; the task loop takes 1 to "
                             f"{_core.TASK_LOOP_MAX_JOINTS}")
        if payload is not None and not isinstance(payload, Payload):
            raise TypeError("payload must be a rac.Payload or None")
        duration = _real(duration, "duration", 0.0, lo_open=True)
        sc = cls(arm, task, name=name or f"{arm.name}_{task}", nominal_scale=nominal_scale, payload=payload,
                 friction=friction, sensor=sensor, duration=duration, dt=dt)
        scale, nominal_desc = sc._nominal()
        nominal = Arm(nominal_desc) if nominal_desc is not None else Arm._wrap(arm.chain.scaled(scale), ())
        mass_nominal = float(sum(nominal.parameters()[0::10]))
        if rated_payload is None:
            rated_payload = 0.25 * mass_nominal
        rated_payload = _real(rated_payload, "rated_payload", 0.0, lo_open=True)
        sc.path, sc.q0 = _reachable_start(arm, task, radius, initial_error, q_start, sc.name)
        if payload is not None:
            _check_holdable(arm, sc.q0, payload)
        sc.unknown = "payload_and_link_scales"
        sc.controller = default_gains(nominal, sc.q0, task, dt, rated_payload, nominal_scale)
        for k, v in controller.items():
            sc.controller[k] = v
        sc.identify = (payload is not None and payload.time > 0.0) if identify is None else bool(identify)
        sc.identifier = {"decimation": 2, "mass_lo": 0.0, "mass_hi": rated_payload,
                         "com_lo": np.full(3, -0.15), "com_hi": np.full(3, 0.15)}
        sc.validate()
        return sc


_KNOWN_FIELDS: dict = {}


def _check_known_fields(spec: dict, controller, identifier) -> None:
    """ValueError naming a controller or identifier field the C++ loop does not read (it
    would be ignored): the known fields are those the C++ normalisation fills in."""
    key = (spec["task"], spec["unknown"], len(spec["q0"]))
    if key not in _KNOWN_FIELDS:
        probe = dict(spec, controller={"dt": spec["controller"]["dt"]}, identifier={})
        try:
            norm = _core.normalise_chain_scenario(probe)
        except (ValueError, TypeError):
            return  # the spec's own refusal comes from the C++ check
        _KNOWN_FIELDS[key] = (set(norm["controller"]) | {"dt"}, set(norm["identifier"]) | {"dt"})
    known_c, known_i = _KNOWN_FIELDS[key]
    for what, given, known in (("controller", controller, known_c), ("identifier", identifier, known_i)):
        bad = sorted(str(k) for k in given if k not in known)
        if bad:
            raise ValueError(f"unknown field '{what}.{bad[0]}' (it would be ignored); fields are "
                             f"{', '.join(sorted(known))}")


def _plain(v):
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, (np.floating, np.integer, np.bool_)):
        return v.item()
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    return v


def _task_jacobian(arm, q, task):
    J = arm.jacobian(q)
    return J[:3] if task == "position" else J


def _reach(arm) -> float:
    """Sum of the joint offsets and the tip offset [m]: an upper bound of the arm's reach."""
    d = arm.description()
    r = sum(float(np.linalg.norm(np.asarray(j["placement"])[:3, 3])) for j in d["joints"][1:])
    return r + float(np.linalg.norm(np.asarray(d["tip"])[:3, 3]))


def _start_candidates(arm, q_start):
    if q_start is not None:
        return [_vec(q_start, arm.dof, "q_start")]
    lo = np.where(np.isfinite(arm.lower), arm.lower, -math.pi)
    hi = np.where(np.isfinite(arm.upper), arm.upper, math.pi)
    mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
    rng = np.random.default_rng(20101)
    cands = [mid + 0.3 * half * rng.uniform(-1.0, 1.0, arm.dof) for _ in range(24)]
    cands.append(mid)
    return cands


def _score(arm, q, task) -> float:
    """Manipulability of the task Jacobian, weighted by the distance to the joint limits
    and by the tip's distance from the base axis (a tip over the base is a singular pose
    for most arms)."""
    J = _task_jacobian(arm, q, task)
    w = math.sqrt(max(np.linalg.det(J @ J.T), 0.0))
    lo, hi = arm.lower, arm.upper
    span = np.where(np.isfinite(hi - lo), hi - lo, 2 * math.pi)
    margin = np.min(np.minimum(q - np.where(np.isfinite(lo), lo, -np.inf),
                               np.where(np.isfinite(hi), hi, np.inf) - q) / span)
    p = arm.forward_kinematics(q)[:3, 3]
    radial = float(np.hypot(p[0], p[1]))
    return w * min(1.0, 4.0 * margin) * min(1.0, radial / max(0.3 * _reach(arm), 1e-9))


def _reachable_start(arm, task, radius, e0, q_start, where):
    reach = _reach(arm)
    r = min(0.1, 0.15 * reach) if radius is None else _real(radius, "radius", 0.0)
    e0 = _real(e0, "initial_error", 0.0)
    cands = sorted(_start_candidates(arm, q_start), key=lambda q: -_score(arm, q, task))
    last = None
    for qs in cands[:8]:
        T = arm.forward_kinematics(qs)
        # the circle passes through the start tip position at t = 0 (phase 0: centre - r u)
        path = TaskPath(centre=tuple((T[:3, 3] - np.array([r, 0.0, 0.0])).tolist()), radius=r,
                        normal=(0.0, 0.0, 1.0), R0=tuple(map(tuple, T[:3, :3].tolist())),
                        amplitude=math.radians(10.0) if task == "pose" else 0.0)
        spec = {"arm": arm.description(), "task": task, "path": path.to_dict(),
                "e0": e0 * np.array([1.0, 1.0, -1.0]) / math.sqrt(3.0), "seed": qs, "name": where}
        try:
            q0 = np.asarray(_core.chain_initial_configuration(spec))
        except ValueError as exc:
            last = exc
            continue
        if _score(arm, q0, task) < 0.2 * _score(arm, qs, task):
            last = ValueError(f"{where}.path: the start configuration is close to a singularity")
            continue
        return path, q0
    raise ValueError(f"{where}: no reachable default path found ({last}); pass q_start= or radius=")


def _check_holdable(arm, q0, payload) -> None:
    """The payload's gravity torque at the start within the effort limits."""
    loaded = arm.with_payload(parameters=payload.parameters())
    g = loaded.gravity(q0)
    eff = arm.effort_limit
    over = np.flatnonzero(np.abs(g) > eff)
    if over.size:
        i = int(over[0])
        raise ValueError(f"payload: {payload.mass:g} kg is more than the arm can hold at the start: joint "
                         f"'{arm.joint_names[i]}' needs {abs(g[i]):.1f} N m of gravity torque, its effort limit is "
                         f"{eff[i]:.1f} N m")


def default_gains(nominal, q0, task: str, dt: float, rated_payload: float, nominal_scale) -> dict:
    """The controller's configuration for the nominal arm at q0: the rules of
    cpp/include/rac/task/default_gains.hpp (the one place they are written; docs/task.md,
    "Your own arm"), from the nominal model and the stated priors only.

    The tip block (the payload plus the last link's own error) and one scale per link
    1 .. N-1 adapt (``unknown = "payload_and_link_scales"``); K = kappa M_k(q0) with
    kappa = 100 1/s, alpha = 40 1/s; rho = 0.5 N m with the boundary layer that keeps
    dt (kappa + alpha + rho/eps lambda_max(M_k^-1)) at 0.4; adaptation rates capped per
    regressor column by its stiffness on the nominal mass matrix; the tip block's box
    from the rated payload and the stated relative error e = |1/nominal_scale - 1|; the
    effort limits; a damped inverse below 5 % of the start's manipulability; a null-space
    posture term on a redundant arm.
    """
    s = np.asarray(nominal_scale, dtype=float)
    e = float(np.max(np.abs(1.0 / s - 1.0)))
    g = dict(nominal.chain.default_gains(np.asarray(q0, dtype=float), float(dt), float(rated_payload), e,
                                         3 if task == "position" else 6))
    n = nominal.dof
    g.update({"law": "proposed", "K_full": True, "rho_mode": "constant", "robust_mode": "boundary_layer",
              "P_hat0": np.zeros(10 + n - 1), "projection": True, "torque_limit": True})
    return g
