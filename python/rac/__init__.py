"""rac: robust adaptive task-space control of manipulators.

A C++17 core (header-only, allocation-free 1 kHz ``step()``) implementing the
controller of Soltanpour & Shafiei (2010), eq. (38), with the corrections of
``paper/ERRATA.md``, and Python bindings for scripting, testing and plotting.

Main entry points
-----------------
Controller, ControllerConfig
    The controller and its validated configuration.
Plant
    The simulated arm (RK4).
simulate(scenario, duration=None)
    The closed loop in C++, returning a :class:`SimulationResult`.
scenario(name), scenario_names()
    The shipped scenarios: ``paper``, ``paper_literal``, ``tuned`` and variations.
"""

from __future__ import annotations

from . import _core
from ._core import (  # noqa: F401
    ArmParameters,
    ControlOutput,
    Controller,
    ControllerConfig,
    CoulombModel,
    Disturbance,
    Law,
    Path,
    PathKind,
    PayloadEvent,
    Plant,
    RegressorForm,
    RhoMode,
    RobustMode,
    Scenario,
    SensorModel,
    UnstructuredTerms,
    coriolis_matrix,
    forward_kinematics,
    gravity,
    initial_state_for_error,
    inverse_kinematics,
    jacobian,
    jacobian_dot,
    mass_matrix,
    regressor,
    regressor_slotine_li,
    status,
    table1_arm,
    table2_known_arm,
    theta,
)
from .results import SimulationResult, Summary, simulate, simulate_many  # noqa: F401
from .scenarios import SCENARIOS, scenario, scenario_names  # noqa: F401
from ._paths import cmake_dir, include_dir  # noqa: F401
from .arm import Arm  # noqa: F401  (an N-joint arm from a URDF: rac.Arm.panda(), .ur5(), .two_link())

__version__ = "0.1.0"

__all__ = [name for name in dir() if not name.startswith("_")]
