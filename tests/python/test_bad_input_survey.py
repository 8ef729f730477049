"""Issue 22's survey (scripts/bad_input_survey.py): a sample of its cases, each in its own
interpreter through the survey's own runner and classifier, must be clear refusals; the
classifier itself tells the six outcomes apart."""

import importlib.util
import json
import shutil
import sys
import tempfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def survey():
    spec = importlib.util.spec_from_file_location("bad_input_survey", ROOT / "scripts" / "bad_input_survey.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # dataclasses look their module up there
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def shared(survey):
    d = Path(tempfile.mkdtemp(prefix="rac-survey-test-"))
    survey.prepare_shared(d, survey.survey_env())
    yield d
    shutil.rmtree(d, ignore_errors=True)


# one or two per surface, the issue's own items among them and what the survey's first run found
SAMPLE = [
    "arm.inverse_dynamics.qd.huge", "arm.forward_dynamics.tau.huge", "arm.forward_dynamics_crba.theta.zeros",
    "arm.jacobian.q.complex", "arm.scaled.mass.4", "arm.with_payload.parameters.2",
    "desc.gravity.1e308", "desc.placement.1e308",
    "urdf.truncated.4", "urdf.kinematics.origin_1e308", "urdf.args.gravity_str",
    "scenario.controller.0", "scenario.identify.0", "scenario.path.radius.3",
    "sensor.delay_samples.0", "payload.inertia.4",
    "controller.step_into.tau_out.list", "controller.reference.t.nan",
    "simulate.spoiled.controller_unknown",
    "result.meta.dof.0", "result.array.q.2",
    "cli.simulate.duration_neg",
]


def test_the_survey_has_the_issues_430_cases_or_more(survey):
    cases = survey.build_cases()
    assert len(cases) >= 430
    assert {c.surface for c in cases} >= {"URDF loading", "rac.Arm methods", "rac.Scenario", "rac.Sensor",
                                          "rac.Payload", "rac.TaskController", "rac.simulate", "TaskResult.load",
                                          "CLI (python -m rac)"}
    assert set(SAMPLE) <= {c.id for c in cases}


@pytest.mark.parametrize("cid", SAMPLE)
def test_a_sampled_case_is_a_clear_refusal(survey, shared, cid):
    case = next(c for c in survey.build_cases() if c.id == cid)
    cat, detail, _ = survey.run_case(case, shared, survey.survey_env(), timeout=20.0)
    assert cat == "clear", f"{cid}: {cat}: {detail}"


def _report(**r):
    return "noise\n" + "@@SURVEY@@" + json.dumps(r) + "\n"


def test_the_classifier_tells_the_outcomes_apart(survey):
    py = survey.Case("x", "s", "result = 1", names=("qd",))
    cli = survey.Case("y", "s", argv=["simulate"], names=("--duration",))
    C = survey.classify
    assert C(py, None, "", "", True)[0] == "hang"
    assert C(py, -6, "", "terminate called", False)[0] == "abort"
    assert C(py, 1, "", "Fatal Python error", False)[0] == "abort"  # died without reporting
    assert C(py, 0, _report(outcome="returned", nonfinite=False, repr="1"), "", False)[0] == "silent accept"
    assert C(py, 0, _report(outcome="returned", nonfinite=True, repr="nan"), "", False)[0] == "non-finite output"
    raised = dict(outcome="raised", type="ValueError", vt=True)
    assert C(py, 0, _report(msg="qd must be finite", **raised), "", False)[0] == "clear"
    assert C(py, 0, _report(msg="must be finite", **raised), "", False)[0] == "vague error"  # names nothing
    assert C(py, 0, _report(msg="qdd must be finite", **raised), "", False)[0] == "vague error"  # a word, not a prefix
    assert C(py, 0, _report(outcome="raised", type="KeyError", vt=False, msg="qd"), "", False)[0] == "vague error"
    assert C(cli, 0, "done", "", False)[0] == "silent accept"
    assert C(cli, 2, "", "rac simulate: error: argument --duration: must be > 0", False)[0] == "clear"
    assert C(cli, 1, "", "Traceback (most recent call last):\n ...\nKeyError: '--duration'", False)[0] == \
        "vague error"
    assert C(cli, -9, "", "", False)[0] == "abort"
