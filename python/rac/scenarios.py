"""Named scenarios (one registry for every arm) and the parts to build new ones.

Every scenario uses the path and initial state of docs/errata.md, C10, unless it says
otherwise: circle centre (1, 1) m, radius 0.2 m, 1 rad/s; the arm at rest with
e(0) = Xd(0) - X(0) = (45, 26) mm; controller at 1 kHz; RK4 plant.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from . import _core

#: The paper's initial task error e(0) = Xd(0) - X(0) [m] (docs/errata.md, A7).
PAPER_INITIAL_ERROR = np.array([0.045, 0.026])


def with_path(sc: _core.Scenario, path: _core.Path, e0=PAPER_INITIAL_ERROR) -> _core.Scenario:
    """Copy of ``sc`` following ``path``, starting at rest with task error ``e0`` [m]."""
    sc = sc.copy()
    sc.path = path
    sc.q0 = _core.initial_state_for_error(sc.arm, path, np.asarray(e0, dtype=float))
    sc.qd0 = np.zeros(2)
    return sc


def with_payload(sc: _core.Scenario, time: float = 5.0, m2_scale: float = 1.5, m1_scale: float = 1.0) -> _core.Scenario:
    """Copy of ``sc`` in which m1, m2 are scaled at ``time`` [s] (a payload)."""
    sc = sc.copy()
    sc.payload = _core.PayloadEvent(enabled=True, time=time, m1_scale=m1_scale, m2_scale=m2_scale)
    return sc


def with_delay(sc: _core.Scenario, samples: int = 1) -> _core.Scenario:
    """Copy of ``sc`` with the measurement delayed by ``samples`` controller periods."""
    sc = sc.copy()
    sc.sensor.delay_samples = int(samples)
    return sc


def lissajous_path() -> _core.Path:
    """Figure-eight x = 1 + 0.2 sin t, y = 1 + 0.1 sin 2t [m]."""
    return _core.Path.lissajous(np.array([1.0, 1.0]), np.array([0.2, 0.1]), np.array([1.0, 2.0]))


def _tuned_payload():
    return with_payload(_core.tuned_scenario())


def _tuned_delay():
    # two samples: the delay the tuned gains are chosen for (docs/adaptation.md)
    return with_delay(_core.tuned_scenario(), 2)


def _tuned_lissajous():
    return with_path(_core.tuned_scenario(), lissajous_path())


def _panda_payload():
    """The C++ factory's scenario (rac/task/scenarios.hpp) as data, on rac.Arm.panda()."""
    from .arm import Arm
    from .arm_scenario import ArmScenario, Payload

    return ArmScenario.from_spec(_core.chain_scenario("panda_payload"), Arm.panda(),
                                 Payload(mass=2.0, com=(0.0, 0.0, 0.05), time=4.0, size=(0.08, 0.08, 0.08)))


def _ur5_pose():
    from .arm import Arm
    from .arm_scenario import ArmScenario, Payload

    return ArmScenario.from_spec(_core.chain_scenario("ur5_pose"), Arm.ur5(),
                                 Payload(mass=1.5, com=(0.0, 0.0, 0.04), time=0.0, size=(0.06, 0.06, 0.08)))


def _panda_identify():
    from .arm import Arm
    from .arm_scenario import ArmScenario

    return ArmScenario.from_spec(_core.chain_scenario("panda_identify"), Arm.panda())


#: name -> (factory, one-line description)
SCENARIOS: dict[str, tuple[Callable[[], object], str]] = {
    "paper": (_core.paper_scenario,
              "Tables 1-2 as printed (alpha 0.4, K 100, rho 30, Gamma I, discontinuous u_r), corrected equations, Slotine-Li regressor"),
    "paper_literal": (_core.paper_literal_scenario,
                      "paper with the printed acceleration regressor (qdd by backward difference): diverges"),
    "tuned": (_core.tuned_scenario, "rac's configuration of the same controller meeting the paper's claim at 1 kHz"),
    "tuned_payload": (_tuned_payload, "tuned, m2 grows by 50 % at t = 5 s"),
    "tuned_delay": (_tuned_delay, "tuned, two-sample measurement delay"),
    "tuned_lissajous": (_tuned_lissajous, "tuned on the figure-eight x = 1 + 0.2 sin t, y = 1 + 0.1 sin 2t"),
    "tuned_noise": (_core.tuned_noise_scenario, "tuned, 0.05 mm X noise, complementary X filter on"),
    "identify": (_core.identify_scenario, "tuned on the exciting path (circle + multi-sine), viscous friction estimated too"),
    "panda_payload": (_panda_payload,
                      "Panda, 3-D circle r 0.15 m in a tilted plane, 20 % nominal error, friction, 2 kg payload "
                      "(CoM 5 cm) attached unannounced at 4 s; payload adapted, load identifier"),
    "ur5_pose": (_ur5_pose, "UR5, 6-D pose: 0.1 m circle plus +-15 deg oscillation, unknown 1.5 kg tool; payload adapted"),
    "panda_identify": (_panda_identify,
                       "Panda, all 70 link parameters unknown, composite law, null-space multi-sine within the "
                       "joint limits, box off, 60 s: what the law identifies (docs/adaptation.md)"),
}

#: The scenarios on the paper's two-link arm (the rest run on N-joint arms, rac.arm_scenario).
TWO_LINK_SCENARIOS = ("paper", "paper_literal", "tuned", "tuned_payload", "tuned_delay", "tuned_lissajous",
                      "tuned_noise", "identify")


#: name -> words for legends and tables
SCENARIO_LABELS: dict[str, str] = {
    "paper": "paper's gains (Table 2)",
    "paper_literal": "printed regressor (eq. 26)",
    "tuned": "tuned",
    "tuned_payload": "tuned, +50 % payload at 5 s",
    "tuned_delay": "tuned, two-sample delay",
    "tuned_noise": "tuned, 0.05 mm X noise, filtered",
    "identify": "tuned, exciting path",
    "tuned_lissajous": "tuned, figure-eight path",
    "panda_payload": "Panda, 2 kg payload at 4 s",
    "ur5_pose": "UR5, pose task, 1.5 kg tool",
    "panda_identify": "Panda, every link unknown, composite law",
}


def scenario_names() -> list[str]:
    """Names accepted by `scenario` and `rac.simulate`."""
    return list(SCENARIOS)


def is_arm_scenario_name(name) -> bool:
    """True for a shipped scenario on an N-joint arm (panda_payload, ur5_pose, panda_identify)."""
    return isinstance(name, str) and name in SCENARIOS and name not in TWO_LINK_SCENARIOS


def scenario(name: str):
    """A fresh copy of the named scenario (edit it freely): a ``rac.Scenario`` (the paper's
    two-link arm, or an N-joint arm for panda_payload, ur5_pose and panda_identify)."""
    if not isinstance(name, str):
        raise TypeError(f"scenario name must be a str (got {type(name).__name__}); see rac.scenario_names()")
    try:
        factory, _ = SCENARIOS[name]
    except KeyError:
        raise ValueError(f"unknown scenario '{name}'; choose one of {', '.join(SCENARIOS)}") from None
    return factory()
