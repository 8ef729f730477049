"""The comparison and robustness study (issue 5, ``docs/study.md``).

Same plant, same path, same disturbances, five controllers (:data:`LAWS`), many runs:
on the two-link scenarios (``tuned``, ``paper``, ...) and on the task scenarios on
chains (``panda_payload``, ``ur5_pose``: ``base="panda_payload"``, ``rac compare
--scenario panda_payload``).

Modules: :mod:`~rac.study.laws`, :mod:`~rac.study.conditions`, :mod:`~rac.study.runs`,
:mod:`~rac.study.tables`, :mod:`~rac.study.compare`, :mod:`~rac.study.figures`,
:mod:`~rac.study.cli`, :mod:`~rac.study.estimators`; every name is re-exported here.

Pieces
------
:func:`law_scenario`
    The base scenario (``tuned`` by default) configured for one control law, fairly:
    the ablations keep the tuned gains; ``pd_gravity`` gets task-space Kp, Kd matched
    to the proposed law's linearised impedance at q(0).
:class:`Condition`, :data:`CONDITIONS`
    Plant and sensor conditions as plain, picklable parameter dicts, composed with
    ``+`` (``CONDITIONS["payload"] + CONDITIONS["noise_0.1mm"]``) and applied to a copy
    of a Scenario by :meth:`Condition.apply`.
:func:`make_specs`, :func:`build_scenario`, :func:`task_spec`
    A run is a plain dict (law, condition parameters, seed, draw spread): cheap to
    ship to any worker (a Dask cluster included), where the Scenario is built (a task
    scenario's run is the dict of ``rac::TaskStudySpec`` fields, run in C++).
    :meth:`Condition.task_fields` refuses, naming it, a parameter with no meaning on a
    chain (:data:`NOT_ON_TASK`).
:func:`run_specs`
    Runs specs and returns one pandas DataFrame of metrics per run. Default executor:
    the C++ std::thread pool of ``rac._core.study_run_metrics`` (GIL released, only
    metrics kept); any ``concurrent.futures.Executor`` or a ``dask.distributed.Client``
    can be passed instead.
:func:`summarize`, :func:`compare`, :func:`noise_tradeoff`
    Tables per (condition, law), the full-log comparison, the noise remedy curve.
:func:`cli_compare`, :func:`cli_sweep`
    ``rac compare`` and ``rac sweep``.
:data:`ESTIMATORS`, :func:`estimator_scenario`, :func:`compare_estimators`
    The adaptive laws of issue 11 (``docs/adaptation.md``) compared on tracking,
    torque, projection and parameter error.
:func:`excitation`, :func:`filtered_regressor`, :func:`parameter_errors`
    The excitation metric (Gram matrix of the filtered regressor, its condition
    number and identifiable combinations) and the estimate's error.
"""

from __future__ import annotations

from .laws import LAW_LABELS, LAWS, METRIC_COLUMNS, law_label, law_scenario, pd_gains_matched
from .conditions import (CONDITION_LABELS, CONDITIONS, NOT_ON_TASK, REMEDY, TASK_FIELDS, TASK_ONLY, TRANSFORMS,
                         Condition, condition, condition_label)
from .runs import (MAX_RUNS, TASK_COLUMNS, StudySizeError, build_scenario, check_study_size, draw_parameters,
                   draw_task_parameters, is_task_base, make_specs, run_chunk, run_specs, task_spec)
from .tables import summarize, to_markdown
from .compare import compare, noise_tradeoff, tradeoff_specs
from .figures import (FAMILY_LABELS, plot_box_rms, plot_error_overlays, plot_success, plot_task_metrics,
                      plot_tradeoff)
from .cli import DEFAULT_COMPARE_CONDITIONS, DEFAULT_TASK_CONDITIONS, cli_compare, cli_sweep
from .estimators import (ESTIMATORS, Excitation, compare_estimators, estimator_scenario, excitation,
                         filtered_regressor, parameter_errors)

__all__ = [
    "LAWS", "LAW_LABELS", "METRIC_COLUMNS", "law_label", "law_scenario", "pd_gains_matched",
    "CONDITIONS", "CONDITION_LABELS", "NOT_ON_TASK", "REMEDY", "TASK_FIELDS", "TASK_ONLY", "TRANSFORMS", "Condition",
    "condition", "condition_label",
    "TASK_COLUMNS", "build_scenario", "draw_parameters", "draw_task_parameters", "is_task_base", "make_specs",
    "run_chunk", "run_specs", "task_spec", "MAX_RUNS", "StudySizeError", "check_study_size",
    "summarize", "to_markdown", "compare", "noise_tradeoff", "tradeoff_specs",
    "FAMILY_LABELS", "plot_box_rms", "plot_error_overlays", "plot_success", "plot_task_metrics", "plot_tradeoff",
    "DEFAULT_COMPARE_CONDITIONS", "DEFAULT_TASK_CONDITIONS", "cli_compare", "cli_sweep",
    "ESTIMATORS", "Excitation", "compare_estimators", "estimator_scenario", "excitation", "filtered_regressor",
    "parameter_errors",
]
