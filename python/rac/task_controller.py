"""``rac.TaskController``: eq. (38) on any serial arm, stepped from Python.

The C++ ``rac::TaskController<ChainModel<N>, Task>`` (cpp/include/rac/task/controller.hpp)
with its configuration, on the nominal model of a scenario: numpy in, numpy out, no NaN
ever out (a non-finite measurement gives the documented safe torque and a status bit).
A Python loop of :meth:`TaskController.step` and the scenario's plant reproduces
``rac.simulate(scenario)`` (tests/python/test_task_controller.py).
"""

from __future__ import annotations

from typing import Optional

import numpy as np

from . import _core
from .arm import _arg
from .arm_scenario import ArmScenario

__all__ = ["TaskController"]


class TaskController:
    """The controller of a scenario on an N-joint arm.

    ``TaskController(scenario)``: the controller of ``rac.simulate(scenario)``, on the
    scenario's nominal model (the true arm x ``nominal_scale``) with its gains and priors.
    ``TaskController(arm, task="position", **for_arm_keywords)``: for a real robot whose
    URDF *is* the model: ``arm`` is the nominal model (``nominal_scale`` 1 unless given)
    and the gains follow :meth:`rac.Scenario.for_arm`'s rules.

    ``step(q, qd, t)`` follows the scenario's path at time t [s]; ``step(q, qd,
    p_d=..., p_d_dot=..., p_d_ddot=..., R_d=..., omega_d=..., omega_d_dot=...)`` an
    explicit reference (base frame; R_d and the angular terms for the pose task). Pass
    ``x=`` a measured tip position [m] to use it instead of the forward kinematics.
    Returns tau (N,) [N m]; :attr:`status` is the status word of the step
    (``rac.status(word)`` names its bits), :meth:`output` its diagnostics.
    """

    def __init__(self, scenario, task: Optional[str] = None, **kwargs):
        from .arm import Arm

        if isinstance(scenario, Arm):
            kwargs.setdefault("nominal_scale", 1.0)
            scenario = ArmScenario.for_arm(scenario, task or "position", **kwargs)
        elif isinstance(scenario, str):
            from .scenarios import scenario as by_name

            scenario = by_name(scenario)
        if not isinstance(scenario, ArmScenario):
            raise TypeError("TaskController takes a rac.Scenario of an N-joint arm, a shipped scenario's name or a "
                            f"rac.Arm (got {type(scenario).__name__}); the two-link arm has rac.Controller")
        if task is not None and task != scenario.task:
            raise ValueError(f"task {task!r} differs from the scenario's {scenario.task!r}")
        self.scenario = scenario
        self._loop = _core.task_loop(scenario.to_spec())

    @property
    def dof(self) -> int:
        return self._loop.dof

    @property
    def task(self) -> str:
        return self._loop.task

    @property
    def dt(self) -> float:
        """The controller period [s]."""
        return self._loop.dt

    def step(self, q, qd, t: Optional[float] = None, *, p_d=None, p_d_dot=None, p_d_ddot=None, R_d=None,
             omega_d=None, omega_d_dot=None, x=None) -> np.ndarray:
        """tau [N m] at the measured (q, qd) (module docstring)."""
        if p_d is None:
            if t is None:
                raise ValueError("step needs the time t [s] (the scenario's reference) or p_d, p_d_dot, p_d_ddot")
            return self._loop.step(q, qd, _arg(t, "t"), x)
        if p_d_dot is None or p_d_ddot is None:
            raise ValueError("an explicit reference needs p_d, p_d_dot and p_d_ddot")
        return self._loop.step_reference(q, qd, p_d, p_d_dot, p_d_ddot, R_d, omega_d, omega_d_dot, x,
                                         0.0 if t is None else _arg(t, "t"))

    def step_into(self, tau_out: np.ndarray, q, qd, t: float, x=None) -> int:
        """:meth:`step` writing tau into ``tau_out`` (float64, shape (N,)); returns the status word."""
        if not (isinstance(tau_out, np.ndarray) and tau_out.dtype == np.float64 and tau_out.shape == (self.dof,)
                and tau_out.flags.c_contiguous and tau_out.flags.writeable):
            what = (f"{type(tau_out).__name__}" if not isinstance(tau_out, np.ndarray) else
                    f"dtype {tau_out.dtype}, shape {tau_out.shape}, "
                    f"{'contiguous' if tau_out.flags.c_contiguous else 'strided'}, "
                    f"{'writeable' if tau_out.flags.writeable else 'read-only'}")
            raise TypeError(f"tau_out must be a writeable contiguous float64 numpy array of shape ({self.dof},) "
                            f"(got {what}): the torque is written into it")
        return self._loop.step_into(tau_out, q, qd, _arg(t, "t"), x)

    def reference(self, t: float) -> dict:
        """The scenario's reference at t: p, p_dot, p_ddot [m, m/s, m/s^2], R, omega, omega_dot."""
        t = _arg(t, "t")
        if not np.isfinite(t):
            raise ValueError(f"t must be finite (got {t})")
        return self._loop.reference(t)

    def output(self) -> dict:
        """Diagnostics of the last step: tau, status, e, e_dot, Z_x, Z_q, q_dot_p, q_ddot_p, u_a, u_r, rho, ..."""
        return self._loop.output()

    @property
    def status(self) -> int:
        return self._loop.status

    @property
    def P_hat(self) -> np.ndarray:
        """The estimate of the unknown parameters (the tip block's 10: m, m c, I about the tip origin)."""
        return self._loop.P_hat

    @property
    def payload_identified(self) -> np.ndarray:
        """The load identifier's payload (10, tip frame; zeros before its first load event or without one)."""
        return self._loop.payload_identified

    @property
    def load_events(self) -> list:
        """Times [s] of the load events the identifier declared."""
        return list(self._loop.load_events)

    @property
    def identifier_skipped(self) -> dict:
        """Samples the load identifier did not use: ``faulted`` (the step's status had a fault bit,
        or a value was not finite) and ``stale`` ((q, qd) repeated the previous sample bitwise:
        a frozen sensor). Such samples are gaps, never evidence of a load."""
        return dict(self._loop.identifier_skipped)

    def reset(self) -> None:
        """Back to the initial estimate (and an empty load identifier)."""
        self._loop.reset()

    def __repr__(self) -> str:
        return f"TaskController({self.scenario.arm.name}, {self.dof} joints, {self.task} task, dt {self.dt:g} s)"
