"""rac: robust adaptive task-space control of manipulators.

A C++17 core (header-only, allocation-free 1 kHz ``step()``) implementing the
controller of Soltanpour & Shafiei (2010), eq. (38), with the corrections listed in
``docs/errata.md``, and Python bindings for scripting, testing and plotting.
Install with ``pip install rac-control`` (the import name is ``rac``).

Main entry points
-----------------
Controller, ControllerConfig
    The paper's two-link controller and its validated configuration.
TaskController
    eq. (38) on any serial arm (a rac.Arm from a URDF), stepped from Python.
Scenario, Payload, Sensor, Friction, TaskPath
    A run on any arm as data: ``rac.Scenario.for_arm(rac.Arm.from_urdf(...), task="pose")``.
Plant
    The simulated arm (RK4).
simulate(scenario, duration=None)
    The closed loop in C++, returning a :class:`SimulationResult`.
scenario(name), scenario_names()
    The shipped scenarios: ``paper``, ``paper_literal``, ``tuned`` and variations.
load_scenario(path), save_scenario(scenario, path)
    A scenario as a TOML file (``rac simulate --config FILE``).
plots, animate, study, mujoco, config
    Submodules, imported on first use (``rac.plots.overview(result)``).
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
    Estimator,
    GainUpdate,
    Law,
    Leakage,
    Path,
    PathKind,
    PayloadEvent,
    Plant,
    RegressorForm,
    RhoMode,
    RobustMode,
    SensorModel,
    UnstructuredTerms,
    initial_state_for_error,
    inverse_kinematics,
    table1_arm,
    table2_known_arm,
    theta,
)
from .results import SimulationResult, Summary  # noqa: F401
from .run import simulate, simulate_many  # noqa: F401
from .scenarios import SCENARIOS, scenario, scenario_names  # noqa: F401
from .scenario_type import Scenario, TwoLinkScenario  # noqa: F401  (one scenario name for every arm)
from .arm_scenario import Friction, Payload, Sensor, TaskPath  # noqa: F401
from .task_controller import TaskController  # noqa: F401
from ._paths import cmake_dir, include_dir  # noqa: F401
from .arm import Arm  # noqa: F401  (an N-joint arm from a URDF: rac.Arm.panda(), .ur5(), .two_link())
from .urdf import InertiaWarning  # noqa: F401  (a URDF link loaded with a slightly non-physical inertia)
from ._version import __version__  # noqa: F401
from ._wrappers import (  # noqa: F401  (batched model functions, status as an IntFlag)
    coriolis_matrix,
    forward_kinematics,
    gravity,
    jacobian,
    jacobian_dot,
    mass_matrix,
    regressor,
    regressor_slotine_li,
    status,
)
from .config import load_scenario, save_scenario  # noqa: F401
from ._optional import MissingDependency  # noqa: F401

_LAZY = ("plots", "animate", "study", "mujoco", "config", "bench")


def __getattr__(name):  # PEP 562: rac.plots etc. import on first use (matplotlib is slow to import)
    if name in _LAZY:
        import importlib

        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [name for name in dir() if not name.startswith("_") and name not in _LAZY]
