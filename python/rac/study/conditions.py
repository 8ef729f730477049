"""Plant and sensor conditions of the study (``rac.study.Condition``, ``CONDITIONS``).

A condition is plain data: a name and a dict of parameters. On a two-link Scenario
:meth:`Condition.apply` edits a copy through :data:`TRANSFORMS`; on a task scenario
(``panda_payload``, ``ur5_pose``) :meth:`Condition.task_fields` turns it into fields of
the C++ run spec through :data:`TASK_FIELDS`. A parameter that has no meaning on the
scenario's kind is refused with a ValueError naming it and saying why
(:data:`NOT_ON_TASK`, :data:`TASK_ONLY`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from .. import _core

def _t_model_scale(sc, v):
    k = sc.controller.known
    k.m1, k.m2 = k.m1 * float(v), k.m2 * float(v)
    sc.controller.known = k


def _t_payload(sc, v):
    v = dict(v)
    sc.payload = _core.PayloadEvent(enabled=True, time=float(v.get("time", 5.0)),
                                    m1_scale=float(v.get("m1_scale", 1.0)), m2_scale=float(v.get("m2_scale", 2.0)))


def _t_friction_scale(sc, v):
    t = sc.terms
    t.F_d = np.asarray(t.F_d) * float(v)
    t.F_s = np.asarray(t.F_s) * float(v)
    sc.terms = t


def _t_disturbance(sc, v):
    v = dict(v)
    shape = v.get("shape", "constant")
    amp = np.broadcast_to(np.asarray(v.get("amplitude", 5.0), dtype=float), (2,)).copy()
    t = sc.terms
    d = t.T_d
    if shape == "constant":
        d.constant = amp
    elif shape == "step":
        d.step_amplitude = amp
        d.step_time = float(v.get("time", 5.0))
    elif shape == "sinusoid":
        d.sin_amplitude = amp
        d.sin_omega = float(v.get("omega", 2 * math.pi))
        d.sin_phase = float(v.get("phase", 0.0))
    else:
        raise ValueError(f"disturbance shape must be constant, step or sinusoid (got '{shape}')")
    t.T_d = d
    sc.terms = t


def _t_encoder_resolution(sc, v):
    sc.sensor.encoder_resolution = float(v)


def _t_x_noise_std(sc, v):
    sc.sensor.x_noise_std = float(v)


def _t_delay_samples(sc, v):
    sc.sensor.delay_samples = int(v)


def _t_torque_limit(sc, v):
    sc.controller.torque_limit = True
    sc.controller.tau_max = np.full(2, float(v))


def _t_rate_hz(sc, v):
    sc.controller.dt = 1.0 / float(v)


def _t_x_filter(sc, v):
    v = dict(v)
    f = _core.XFilterConfig()
    for key, val in v.items():
        setattr(f, key, val)
    sc.sensor.x_filter = f


def _t_boundary_layer(sc, v):
    sc.controller.boundary_layer = float(v)


def _t_alpha(sc, v):
    sc.controller.alpha = float(v)


#: Condition parameter -> transform(scenario, value) editing the scenario in place.
TRANSFORMS = {
    "model_scale": _t_model_scale,            # known (nominal) masses m_k1, m_k2 scaled by a factor
    "payload": _t_payload,                    # {"time", "m2_scale", "m1_scale"}: plant masses change at time
    "friction_scale": _t_friction_scale,      # F_d and F_s scaled
    "disturbance": _t_disturbance,            # {"shape": constant|step|sinusoid, "amplitude", "time", "omega"}
    "encoder_resolution": _t_encoder_resolution,  # joint-angle quantisation step [rad]
    "x_noise_std": _t_x_noise_std,            # Gaussian noise on measured X [m] (seeded by the run)
    "delay_samples": _t_delay_samples,        # measurement delay [controller periods]
    "torque_limit": _t_torque_limit,          # |tau_i| <= value [N m]
    "rate_hz": _t_rate_hz,                    # controller rate [Hz] (controller.dt = 1 / rate)
    "x_filter": _t_x_filter,                  # XFilterConfig fields (the noise remedy)
    "boundary_layer": _t_boundary_layer,      # eps of the robust boundary layer [rad/s]
    "alpha": _t_alpha,                        # eq. (11) [1/s]
}


#: Condition parameters of the task scenarios only -> what they set.
TASK_ONLY: dict[str, str] = {
    "payload_mass": "payload mass [kg] attached at payload_time; its inertia scaled with it, 0: no payload",
    "payload_time": "when the payload is attached [s]",
    "effort_scale": "torque limit = URDF effort limit x value",
}


def _same(key):
    return lambda v: {key: float(v)}


#: Condition parameter -> fields of the task-scenario run spec (rac::TaskStudySpec).
TASK_FIELDS = {
    "model_scale": _same("model_scale"),        # nominal masses and inertias x value (on top of the stated 20 %)
    "friction_scale": _same("friction_scale"),  # the true joint friction (viscous, Coulomb, URDF damping) x value
    "x_noise_std": _same("x_noise_std"),        # Gaussian noise on the measured tip position [m], seeded by the run
    "torque_limit": _same("torque_limit"),      # |tau_i| <= min(value, URDF effort_i) [N m]
    "rate_hz": _same("rate_hz"),                # controller rate [Hz]
    "boundary_layer": _same("boundary_layer"),  # eps of the robust boundary layer [rad/s]
    "alpha": _same("alpha"),                    # eq. (11) [1/s]
    "payload_mass": _same("payload_mass"),
    "payload_time": _same("payload_time"),
    "effort_scale": _same("effort_scale"),
}

#: Two-link condition parameters with no meaning on a chain task scenario, and why.
NOT_ON_TASK: dict[str, str] = {
    "payload": "it scales the two-link masses m1, m2 (on a chain use payload_mass [kg] and payload_time [s], "
               "e.g. the presets payload_none, payload_3kg, payload_4kg)",
    "disturbance": "the chain plant has no external joint torque T_d",
    "encoder_resolution": "the study's task runs vary the tip sensor only; the chain loop's encoder model is "
                          "rac.Sensor(encoder_resolution=...) of a rac.Scenario, run with rac.simulate",
    "delay_samples": "the study's task runs vary the tip sensor only; the chain loop's delay line is "
                     "rac.Sensor(delay_samples=...) of a rac.Scenario, run with rac.simulate",
    "x_filter": "the X filters (rac/filters.hpp) complement a two-link camera with the FK of two link lengths",
}



@dataclass(frozen=True)
class Condition:
    """A named set of plant/sensor changes; plain data, picklable, composable with ``+``.

    ``params`` maps keys of :data:`TRANSFORMS` to values. ``a + b`` applies both, ``b``
    winning on a shared key; its name is ``"a+b"``.
    """

    name: str = "nominal"
    params: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        known = {**TRANSFORMS, **TASK_ONLY}
        bad = [k for k in self.params if k not in known]
        if bad:
            raise ValueError(f"unknown condition parameter(s) {', '.join(bad)}; known: {', '.join(known)}")

    def __add__(self, other: "Condition") -> "Condition":
        if self.name == "nominal":
            return other
        if other.name == "nominal":
            return self
        return Condition(f"{self.name}+{other.name}", {**self.params, **other.params})

    def apply(self, sc: _core.Scenario) -> _core.Scenario:
        """A copy of the two-link ``sc`` with every change applied (``sc`` is untouched)."""
        for key in self.params:
            if key in TASK_ONLY:
                raise ValueError(f"condition '{self.name}': {key} does not apply to the two-link scenarios "
                                 f"({TASK_ONLY[key]}, on the task scenarios only)")
        sc = sc.copy()
        for key, value in self.params.items():
            TRANSFORMS[key](sc, value)
        return sc

    def task_fields(self, scenario: str = "panda_payload") -> dict:
        """The fields of a task-scenario run spec (``rac._core.study_task_run_metrics``)
        this condition sets; ValueError naming the first parameter that does not apply."""
        out: dict = {}
        for key, value in self.params.items():
            if key in NOT_ON_TASK:
                raise ValueError(f"condition '{self.name}': {key} does not apply to {scenario}: {NOT_ON_TASK[key]}")
            out.update(TASK_FIELDS[key](value))
        return out


#: The noise remedy (docs/study.md): complementary filter, encoders through FK with the
#: nominal lengths l_k = 0.9 m plus an alpha-beta track (a = 0.05) of the camera residual.
REMEDY = {"kind": "complementary_ab", "alpha": 0.05, "beta": 0.05 ** 2 / 1.95, "lengths": [0.9, 0.9]}


def _preset(name: str, **params) -> Condition:
    return Condition(name, params)


#: The conditions of the study (docs/study.md explains each).
CONDITIONS: dict[str, Condition] = {c.name: c for c in (
    _preset("nominal"),
    _preset("model_x0.5", model_scale=0.5),
    _preset("model_x2", model_scale=2.0),
    _preset("payload_x1.5", payload={"time": 5.0, "m2_scale": 1.5}),
    _preset("payload_x2", payload={"time": 5.0, "m2_scale": 2.0}),
    _preset("friction_x3", friction_scale=3.0),
    _preset("step_5Nm", disturbance={"shape": "step", "amplitude": 5.0, "time": 5.0}),
    _preset("sin_5Nm_1Hz", disturbance={"shape": "sinusoid", "amplitude": 5.0, "omega": 2 * math.pi}),
    _preset("encoder_12bit", encoder_resolution=2 * math.pi / 4096),
    _preset("noise_0.1mm", x_noise_std=1e-4),
    _preset("noise_0.1mm_filtered", x_noise_std=1e-4, x_filter=REMEDY),
    _preset("delay_1", delay_samples=1),
    _preset("delay_2", delay_samples=2),
    _preset("delay_5", delay_samples=5),
    _preset("torque_30Nm", torque_limit=30.0),
    _preset("torque_28Nm", torque_limit=28.0),
    _preset("rate_500Hz", rate_hz=500.0),
    _preset("rate_2kHz", rate_hz=2000.0),
    _preset("rate_5kHz", rate_hz=5000.0),
    # The task scenarios (panda_payload, ur5_pose) only:
    _preset("payload_none", payload_mass=0.0),
    _preset("payload_3kg", payload_mass=3.0),
    _preset("payload_4kg", payload_mass=4.0),
    _preset("effort_x0.5", effort_scale=0.5),
    _preset("effort_x0.25", effort_scale=0.25),
    _preset("noise_0.01mm", x_noise_std=1e-5),
)}


def condition(spec: str | Condition) -> Condition:
    """A :class:`Condition` from a preset name, or names joined by ``+``."""
    if isinstance(spec, Condition):
        return spec
    out = CONDITIONS["nominal"]
    for part in str(spec).split("+"):
        part = part.strip()
        if part not in CONDITIONS:
            raise ValueError(f"unknown condition '{part}'; choose from {', '.join(CONDITIONS)} (join with +)")
        out = out + CONDITIONS[part]
    return out


#: Readable names of the preset conditions (figures).
CONDITION_LABELS: dict[str, str] = {
    "nominal": "nominal",
    "model_x0.5": "nominal model masses x0.5",
    "model_x2": "nominal model masses x2",
    "payload_x1.5": "plant m2 x1.5 at 5 s",
    "payload_x2": "plant m2 x2 at 5 s",
    "friction_x3": "friction x3",
    "step_5Nm": "5 N m torque step at 5 s",
    "sin_5Nm_1Hz": "5 N m, 1 Hz torque disturbance",
    "encoder_12bit": "12-bit encoders",
    "noise_0.1mm": "X noise 0.1 mm",
    "noise_0.1mm_filtered": "X noise 0.1 mm, complementary filter",
    "delay_1": "delay 1 sample",
    "delay_2": "delay 2 samples",
    "delay_5": "delay 5 samples",
    "torque_30Nm": "torque limit 30 N m",
    "torque_28Nm": "torque limit 28 N m",
    "rate_500Hz": "control at 500 Hz",
    "rate_2kHz": "control at 2 kHz",
    "rate_5kHz": "control at 5 kHz",
    "payload_none": "no payload",
    "payload_3kg": "payload 3 kg",
    "payload_4kg": "payload 4 kg",
    "effort_x0.5": "torque limit 0.5 x URDF effort",
    "effort_x0.25": "torque limit 0.25 x URDF effort",
    "noise_0.01mm": "X noise 0.01 mm",
}


def condition_label(name: str) -> str:
    """The readable name of a condition (presets joined by + keep their order)."""
    return " + ".join(CONDITION_LABELS.get(p.strip(), p.strip()) for p in str(name).split("+"))
