"""Ctrl-C answers the long calls promptly (issue 22), through scripts/interrupt_latency.py's own runner.

Six of its cheap cases (scripts/interrupt_latency.py QUICK: a long two-link run, one whose
full log is 3 GB (the Ctrl-C lands while the log is being faulted in), a long panda_payload
run, a loop of Arm.base_parameters(2000), a 20000-link URDF being loaded, and
`rac simulate` from the command line), each in a child interpreter that imports the rac this
test imports (the installed package in CI: the script's survey_env), SIGINT 1 s after the
call began.

Tolerance: the rule is 0.5 s, and docs/interrupt_latency.md states the survey's figures
against it. This test allows TOLERANCE_S = 1.5 s: on a loaded 2-core CI machine (pytest
itself, other jobs) the child's wake-up and exit are delayed by the scheduler, not by rac;
the calls measured here answer in about 0.1 s on an idle machine, so 1.5 s still catches a
call that stops polling (a hang, or a call that runs to its end: seconds).
"""

from __future__ import annotations

import importlib.util
import signal
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
TOLERANCE_S = 1.5


def _script():
    spec = importlib.util.spec_from_file_location("interrupt_latency", ROOT / "scripts" / "interrupt_latency.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("interrupt_latency", mod)
    spec.loader.exec_module(mod)
    return mod


S = _script()
CASES = {c.name: c for c in S.cases()}


@pytest.mark.skipif(sys.platform == "win32", reason="SIGINT to a child process")
@pytest.mark.parametrize("name", S.QUICK)
def test_ctrl_c_answers_within_the_tolerance(name):
    r = S.run_case(CASES[name], setup_timeout=60.0)
    detail = f"{name}: {r.outcome}, return code {r.returncode}\n{r.stderr[-2000:]}"
    assert r.outcome == "KeyboardInterrupt", detail
    print(f"{name}: Ctrl-C -> exit in {r.latency_s:.3f} s")
    assert r.latency_s <= TOLERANCE_S, detail


def test_the_children_import_this_rac():
    """The children's PYTHONPATH starts with the folder of the rac imported here (never the
    source tree's python/ by name: in CI that holds no built module)."""
    import rac

    where = str(Path(rac.__file__).resolve().parents[1])
    assert S.survey_env()["PYTHONPATH"].split(":")[0] == where


def test_a_case_that_ends_before_the_signal_is_reported_as_such():
    r = S.run_case(S.Case("too_short", "pass"), delay=0.5)
    assert r.outcome == "ended before the signal" and not r.passed


def test_a_case_that_ignores_sigint_is_a_hang():
    case = S.Case("ignores", "import time\nsignal.signal(signal.SIGINT, signal.SIG_IGN)\ntime.sleep(30)")
    r = S.run_case(case, delay=0.2, hang_after=1.0)
    assert r.outcome.startswith("hang") and not r.passed
    assert r.returncode == -signal.SIGKILL
