"""``rac.Scenario``: the one name for a scenario of any arm.

``rac.Scenario.for_arm(arm, task=...)`` and ``rac.Scenario(arm, ...)`` build a
scenario on an N-joint arm (:class:`rac.arm_scenario.ArmScenario`); ``rac.Scenario()``
with the two-link keywords (or none) builds one on the paper's two-link arm
(:class:`rac.TwoLinkScenario`, the C++ ``rac::Scenario`` of
cpp/include/rac/scenarios.hpp). ``isinstance(x, rac.Scenario)`` is true for both, and
every verb (``rac.simulate``, ``rac.save_scenario``, ``rac simulate --config``) takes
both. The two-link arm keeps its own configuration type for now: its closed loop is
``rac::Simulation``, whose results the tests hold bitwise.
"""

from __future__ import annotations

from . import _core
from .arm_scenario import ArmScenario

__all__ = ["Scenario", "TwoLinkScenario"]

#: The scenario of the paper's two-link arm (C++ ``rac::Scenario``).
TwoLinkScenario = _core.Scenario


class _ScenarioType(type):
    def __instancecheck__(cls, obj) -> bool:
        return isinstance(obj, (ArmScenario, _core.Scenario))

    def __subclasscheck__(cls, sub) -> bool:
        return isinstance(sub, type) and issubclass(sub, (ArmScenario, _core.Scenario))


class Scenario(metaclass=_ScenarioType):
    """A closed-loop run of rac's controller, on any arm (module docstring).

    ``Scenario(arm, task, ...)`` with a :class:`rac.Arm`: an N-joint arm's scenario (the
    keywords of :class:`rac.arm_scenario.ArmScenario`). ``Scenario(**fields)`` without one:
    the paper's two-link arm (fields of :class:`rac.TwoLinkScenario`).
    ``Scenario.for_arm(arm, task="position" | "pose", nominal_scale=0.8, duration=10.0,
    payload=rac.Payload(...))``: a reachable default path and gains from the nominal model.
    """

    def __new__(cls, *args, **kwargs):
        from .arm import Arm

        if (args and isinstance(args[0], Arm)) or isinstance(kwargs.get("arm"), Arm):
            return ArmScenario(*args, **kwargs)
        return _core.Scenario(*args, **kwargs)

    for_arm = ArmScenario.for_arm
