"""Bad input on the N-joint surface (issue 22: items 4, 11, 14) and makers' slightly
non-physical URDFs (issue 20): every refusal names the field, joint or link; nothing is
silently ignored; nothing large is allocated before the run is checked."""

import math
import re
import subprocess
import sys
import warnings

import numpy as np
import pytest

import rac
from rac import _core
from rac import urdf as ru

# --------------------------------------------------------------------------------------
# Small URDFs

LINK = ('<link name="{0}"><inertial><mass value="1"/><inertia ixx="{1}" iyy="{2}" izz="{3}" ixy="0" ixz="0" '
        'iyz="0"/></inertial></link>')


def rev(name, parent, child, xyz="0 0 0.3", lower=-1.0, upper=1.0, extra=""):
    return (f'<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{xyz}"/><axis xyz="0 1 0"/><limit lower="{lower}" upper="{upper}" effort="50" '
            f'velocity="2"/>{extra}</joint>')


def link(name, moments=(0.1, 0.1, 0.1)):
    return LINK.format(name, *moments)


def urdf(tmp_path, body, name="arm"):
    p = tmp_path / f"{name}.urdf"
    p.write_text(f'<?xml version="1.0"?><robot name="{name}">{body}</robot>')
    return p


def three_link(tmp_path, moments_b=(0.1, 0.1, 0.1), extra="", xyz_b="0 0 0.3"):
    body = (link("base") + link("a") + link("b", moments_b) + link("c") + rev("ja", "base", "a")
            + rev("jb", "a", "b", xyz=xyz_b) + rev("jc", "b", "c") + extra)
    return urdf(tmp_path, body)


def principal(p):
    """Principal moments about the centre of mass of 10 parameters (rac order)."""
    m, h = p[0], np.asarray(p[1:4])
    c = h / m
    S = np.array([[0, -c[2], c[1]], [c[2], 0, -c[0]], [-c[1], c[0], 0]])
    I = np.array([[p[4], p[5], p[7]], [p[5], p[6], p[8]], [p[7], p[8], p[9]]])
    return np.linalg.eigvalsh(I - m * S.T @ S)


# 0.07 + 0.062 = 0.132 < 0.133: the triangle inequality broken by 0.75 % of the largest moment
# (the maker URDF: 0.7 %, loaded by Pinocchio)
NEAR = (0.07, 0.062, 0.133)


# --------------------------------------------------------------------------------------
# Issue 20: slightly non-physical inertias load with a warning; fix_inertia projects them


def test_near_physical_inertia_loads_with_a_warning_naming_link_and_margin(tmp_path):
    p = three_link(tmp_path, NEAR)
    with pytest.warns(rac.InertiaWarning, match=r"link 'b'.*triangle inequality.*by 0\.752 % of I3") as rec:
        arm = rac.Arm.from_urdf(p, "base", "c")
    assert len(rec) == 1 and issubclass(rac.InertiaWarning, RuntimeWarning)
    assert any("link 'b'" in n and "0.752 %" in n and "fix_inertia=True" in n for n in arm.notes)
    # loaded as given: the parameters are the file's (those Pinocchio loads)
    np.testing.assert_allclose(np.sort(principal(arm.parameters()[10:20])), np.sort(NEAR), rtol=0, atol=1e-15)
    assert arm.description()["inertia_tolerance"] == ru.INERTIA_TOLERANCE
    # the arm works: copies with other parameters, a payload, a plant
    arm.scaled(0.8).with_payload(mass=1.0)
    M = arm.mass_matrix(np.zeros(3))
    assert np.all(np.linalg.eigvalsh(M) > 0)


def test_fix_inertia_gives_the_nearest_physical_inertia(tmp_path):
    p = three_link(tmp_path, NEAR)
    with pytest.warns(rac.InertiaWarning, match=r"link 'b'.*replaced them by the nearest physical moments"):
        arm = rac.Arm.from_urdf(p, "base", "c", fix_inertia=True)
    e = principal(arm.parameters()[10:20])
    v = NEAR[2] - NEAR[0] - NEAR[1]
    np.testing.assert_allclose(e, np.sort([NEAR[0] + v / 3, NEAR[1] + v / 3, NEAR[2] - v / 3]), rtol=0, atol=1e-15)
    assert e[0] + e[1] >= e[2] - 1e-15  # physical (on the boundary)
    with pytest.warns(rac.InertiaWarning):
        given = rac.Arm.from_urdf(p, "base", "c")
    # mass and centre of mass kept, the other links untouched
    np.testing.assert_array_equal(arm.parameters()[10:14], given.parameters()[10:14])
    np.testing.assert_array_equal(arm.parameters()[:10], given.parameters()[:10])
    np.testing.assert_array_equal(arm.parameters()[20:], given.parameters()[20:])
    assert arm.description()["inertia_tolerance"] == 0.0  # the C++ model's check is strict again
    assert arm.source["fix_inertia"] is True


def test_nearest_physical_inertia_keeps_the_principal_axes():
    rng = np.random.default_rng(3)
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    I = Q @ np.diag(NEAR) @ Q.T
    F = ru.nearest_physical_inertia(I)
    # the same eigenvectors: F commutes with I
    np.testing.assert_allclose(F @ I, I @ F, rtol=0, atol=1e-15)
    e = np.linalg.eigvalsh(F)
    assert abs(e[0] + e[1] - e[2]) < 1e-15
    ok = np.diag([0.1, 0.2, 0.25])
    np.testing.assert_array_equal(ru.nearest_physical_inertia(ok), ok)  # physical: unchanged


def test_what_no_body_can_have_is_refused(tmp_path):
    with pytest.raises(ValueError, match=r"link 'b'.*by 33\.3 % of I3, more than the 5 %"):
        rac.Arm.from_urdf(three_link(tmp_path, (0.1, 0.1, 0.3)), "base", "c")
    with pytest.raises(ValueError, match=r"link 'b'.*by 33\.3 % of I3, more than the 5 %"):
        rac.Arm.from_urdf(three_link(tmp_path, (0.1, 0.1, 0.3)), "base", "c", fix_inertia=True)
    with pytest.raises(ValueError, match="link 'b': rotational inertia is not positive semi-definite"):
        rac.Arm.from_urdf(three_link(tmp_path, (0.1, 0.1, -0.01)), "base", "c", fix_inertia=True)
    body = (link("base") + link("a") + link("b").replace('mass value="1"', 'mass value="-1"') + link("c")
            + rev("ja", "base", "a") + rev("jb", "a", "b") + rev("jc", "b", "c"))
    with pytest.raises(ValueError, match="link 'b': mass must be finite and >= 0"):
        rac.Arm.from_urdf(urdf(tmp_path, body), "base", "c", fix_inertia=True)
    with pytest.raises(TypeError, match="fix_inertia must be True or False"):
        rac.Arm.from_urdf(three_link(tmp_path), "base", "c", fix_inertia="yes")


def test_cpp_description_check_is_strict_unless_told(tmp_path):
    with pytest.warns(rac.InertiaWarning):
        d = rac.Arm.from_urdf(three_link(tmp_path, NEAR), "base", "c").description()
    d["inertia_tolerance"] = 0.0  # a C++ user's default
    with pytest.raises(ValueError, match=r"joint 'jb'.*triangle inequality by .*0\.75\d* % of the largest moment"):
        _core.serial_chain(d)
    d["inertia_tolerance"] = 0.005  # less than the violation
    with pytest.raises(ValueError, match="triangle inequality"):
        _core.serial_chain(d)
    d["inertia_tolerance"] = 0.01
    assert _core.serial_chain(d).dof == 3
    for bad in (-0.1, 1.0, math.nan):
        d["inertia_tolerance"] = bad
        with pytest.raises(ValueError, match=r"inertia_tolerance must be in \[0, 1\)"):
            _core.serial_chain(d)
    d.pop("inertia_tolerance")  # absent: strict
    with pytest.raises(ValueError, match="triangle inequality"):
        _core.serial_chain(d)


def test_a_near_physical_arm_round_trips_through_a_scenario_file(tmp_path):
    p = three_link(tmp_path, NEAR)
    with pytest.warns(rac.InertiaWarning):
        arm = rac.Arm.from_urdf(p, "base", "c", fix_inertia=True)
    sc = rac.Scenario(arm, "position", name="near", duration=0.01)
    d = sc.to_dict()
    assert d["arm"]["fix_inertia"] is True
    with pytest.warns(rac.InertiaWarning):
        back = rac.arm_scenario.ArmScenario.from_dict(d)
    np.testing.assert_array_equal(back.arm.parameters(), arm.parameters())


# --------------------------------------------------------------------------------------
# 22.14: errors that name what is wrong


def test_locked_joints_must_be_a_mapping(tmp_path):
    p = three_link(tmp_path)
    for bad in (["jb"], "jb", ("jb", 0.0), {"jb"}):
        with pytest.raises(TypeError, match=r"locked_joints must be a mapping \{joint name: position\}"):
            rac.Arm.from_urdf(p, "base", "c", bad)
    with pytest.raises(TypeError, match="joint names must be strings"):
        rac.Arm.from_urdf(p, "base", "c", {1: 0.0})
    assert rac.Arm.from_urdf(p, "base", "c", {"jb": 0.2}).dof == 2


def test_a_non_finite_origin_names_the_joint(tmp_path):
    for xyz in ("nan 0 0.3", "0 inf 0.3"):
        with pytest.raises(ValueError, match=r"line 1: not a readable URDF: joint 'jb': <origin xyz=.* is not finite"):
            rac.Arm.from_urdf(three_link(tmp_path, xyz_b=xyz), "base", "c")
    # a description built by hand: "must be finite", not "must be homogeneous"
    d = rac.Arm.from_urdf(three_link(tmp_path), "base", "c").description()
    d["joints"][1]["placement"][0, 3] = math.nan
    with pytest.raises(ValueError, match=r"joints\[1\]\.placement must be finite \(entry \[0, 3\] is nan\)"):
        rac.Arm(d)


# --------------------------------------------------------------------------------------
# 22.11: lock values


def test_lock_value_true_is_a_type_error_naming_the_joint(tmp_path):
    p = three_link(tmp_path)
    for bad in (True, np.bool_(False)):
        with pytest.raises(TypeError, match=r"locked_joints\['jb'\] must be a position in rad or m, not a bool"):
            rac.Arm.from_urdf(p, "base", "c", {"jb": bad})


def test_lock_value_that_puts_a_mimic_joint_outside_its_limits(tmp_path):
    # finger joint jm mimics jf (x 2): jf = 0.4 is inside jf's limits, jm = 0.8 is outside jm's [-0.5, 0.5]
    extra = (link("f") + link("m") + rev("jf", "c", "f", lower=-1, upper=1)
             + rev("jm", "c", "m", lower=-0.5, upper=0.5, extra='<mimic joint="jf" multiplier="2"/>'))
    p = three_link(tmp_path, extra=extra)
    with pytest.raises(ValueError, match=r"locked_joints\['jf'\] = 0.4 puts mimic joint 'jm' .* at 0.8, "
                                         r"outside its limits \[-0.5, 0.5\]"):
        rac.Arm.from_urdf(p, "base", "c", {"jf": 0.4})
    assert rac.Arm.from_urdf(p, "base", "c", {"jf": 0.2}).dof == 3


# --------------------------------------------------------------------------------------
# 22.11: log_every on an N-joint arm is refused, not ignored


def test_log_every_on_an_arm_scenario_is_refused():
    sc = rac.scenario("panda_payload")
    sc.duration = 0.01
    sc.log_every = 10
    with pytest.raises(ValueError, match="log_every: a run on an N-joint arm logs every period"):
        sc.validate()
    with pytest.raises(ValueError, match="log_every"):
        rac.simulate(sc)
    with pytest.raises(ValueError, match="log_every"):
        rac.simulate("panda_payload", duration=0.01, log_every=10)


# --------------------------------------------------------------------------------------
# 22.4: one log budget for every scenario


def test_arm_scenario_log_budget_is_checked_before_anything_is_allocated():
    sc = rac.scenario("panda_payload")
    sc.duration = 1e5
    per_row = sc.log_bytes() // sc.log_rows()
    with pytest.raises(ValueError, match=rf"duration 100000 s at dt 0.001 s asks for a log of 1e\+08 rows x "
                                         rf"{per_row} B = .* GiB, above the scenario's max_log_bytes = 4 GiB "
                                         r"\(shorten the run, or raise max_log_bytes\)"):
        sc.validate()
    sc.max_log_bytes = 64 * 2**30  # raised on the scenario: validation passes (the run is not started here)
    sc.validate()
    sc.duration = 1.0
    sc.max_log_bytes = 1000.0
    with pytest.raises(ValueError, match="max_log_bytes = 9.31e-07 GiB"):
        rac.simulate(sc)
    sc.max_log_bytes = math.nan
    with pytest.raises(ValueError, match="max_log_bytes must be finite"):
        sc.validate()


def test_study_task_runs_have_the_same_budget():
    from rac import study

    with pytest.raises(study.StudySizeError, match=r"condition 'nominal': duration 100000 s .*shorten --duration"):
        study.make_specs(["proposed"], ["nominal"], base="panda_payload", duration=1e5)
    # the condition's rate counts: 2 kHz doubles the log
    study.make_specs(["proposed"], ["nominal"], base="panda_payload", duration=7000.0)
    with pytest.raises(study.StudySizeError, match="condition 'rate_2kHz'"):
        study.make_specs(["proposed"], ["rate_2kHz"], base="panda_payload", duration=7000.0)
    with pytest.raises(study.StudySizeError, match=r"1000000000 draws x 5 laws x 1 conditions = 5000000000 runs, "
                                                   r"above the 1000000"):
        study.make_specs(runs=10**9)
    # the C++ batch refuses it too, for a caller of rac._core
    with pytest.raises(ValueError, match=r"TaskStudySpec.duration 100000 s .* above the 4 GiB budget"):
        _core.study_task_run_metrics([{"scenario": "panda_payload", "law": "proposed", "duration": 1e5}], 1)


def test_mujoco_task_run_applies_the_budget_to_its_duration():
    pytest.importorskip("mujoco")
    from rac.mujoco import simulate_task_mujoco

    with pytest.raises(ValueError, match="above the scenario's max_log_bytes"):
        simulate_task_mujoco("panda_payload", duration=1e5)


# --------------------------------------------------------------------------------------
# The command line: one line, exit 2, nothing written


def rac_cli(*args, cwd):
    return subprocess.run([sys.executable, "-m", "rac", *args], capture_output=True, text=True, timeout=300, cwd=cwd)


CLI_BAD = [
    (["simulate", "--scenario", "panda_payload", "--duration", "2e5"], "max_log_bytes"),
    (["simulate", "--scenario", "ur5_pose", "--log-every", "10"], "--log-every"),
    (["report", "--scenarios", "panda_payload", "--duration", "1e5"], "max_log_bytes"),
    (["report", "--scenarios", "tuned", "--duration", "0.0004"], "at least one controller period"),
    (["report", "--scenarios", "panda_payload", "--duration", "0.0004"], "at least one period"),
    (["simulate", "--scenario", "tuned", "--duration", "0.0004"], "at least one controller period"),
    (["compare", "--base", "panda_payload", "--duration", "1e5", "--laws", "proposed"], "argument --duration"),
    (["sweep", "--base", "panda_payload", "--duration", "1e5", "--runs", "1"], "argument --duration"),
    (["sweep", "--runs", "1000000000"], "argument --runs: 1000000000 draws"),
]


@pytest.mark.parametrize("argv, match", CLI_BAD, ids=[" ".join(a) for a, _ in CLI_BAD])
def test_cli_refuses_with_one_line(tmp_path, argv, match):
    pytest.importorskip("pandas")
    p = rac_cli(*argv, "--out", str(tmp_path / "out"), cwd=tmp_path)
    lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert p.returncode == 2 and len(lines) == 1 and "Traceback" not in p.stderr, p.stderr[-3000:]
    assert re.search(match, lines[0]), lines[0]
    assert not (tmp_path / "out").exists(), "wrote files before failing"


def test_report_no_figures_on_a_task_scenario_draws_none(tmp_path):
    out = tmp_path / "r"
    p = rac_cli("report", "--scenarios", "panda_payload", "--duration", "0.05", "--no-figures", "--quiet",
                "--out", str(out), cwd=tmp_path)
    assert p.returncode == 0, p.stderr[-3000:]
    assert (out / "task_summary.md").is_file() and (out / "panda_payload.npz").is_file()
    assert list(out.rglob("*.png")) == [] and not (out / "figures").exists()


# --------------------------------------------------------------------------------------
# 22.14: wrong-typed arguments are converted in Python (TypeError naming the field), not
# left to a binding's "incompatible function arguments"


def test_wrong_typed_arguments_name_the_field():
    from rac.task_scenarios import simulate_task

    arm = rac.Arm.two_link()
    cases = [
        (lambda: arm.plant(dt="1e-3"), "dt must be a real number"),
        (lambda: arm.plant(substeps=2.0), "substeps must be an integer"),
        (lambda: arm.plant(friction="yes"), "friction must be True or False"),
        (lambda: arm.plant(method=1), "method must be 'aba' or 'crba'"),
        (lambda: arm.friction_torque(np.zeros(2), eps="0.1"), "eps must be a real number"),
        (lambda: arm.base_parameters(samples="50"), "samples must be an integer"),
        (lambda: arm.scaled(True), "mass must be a real number, not a bool"),
        (lambda: rac.arm.payload_parameters("1"), "mass must be a real number"),
        (lambda: simulate_task("ur5_pose", duration=0.01, payload_time="4"), "payload_time must be a real number"),
        (lambda: simulate_task("ur5_pose", duration=0.01, identify="no"), "identify must be True or False"),
        (lambda: simulate_task("ur5_pose", duration=0.01, law=3), "law must be a law's name"),
        (lambda: simulate_task("ur5_pose", duration=0.01, payload_mass=True), "payload_mass must be a real number"),
        (lambda: simulate_task("ur5_pose", duration="0.01"), "duration must be a real number"),
    ]
    for call, match in cases:
        with pytest.raises(TypeError, match=match):
            call()
    with pytest.raises(ValueError, match=r"seed must be in \[0, 2\^32\)"):
        arm.base_parameters(seed=-1)
    # the long calls are bounded (issue 22 item 3): no 25 s uninterruptible stack, no 2^31 substeps
    with pytest.raises(ValueError, match=r"samples must be in \[1, 2000\]"):
        arm.base_parameters(samples=200000)
    with pytest.raises(ValueError, match=r"substeps must be in \[1, 10000\]"):
        arm.plant(substeps=2**31 - 1)
    ctrl = rac.TaskController("ur5_pose")
    q = np.asarray(rac.scenario("ur5_pose").q0)
    with pytest.raises(TypeError, match="t must be a real number"):
        ctrl.step(q, np.zeros(6), "0.1")
    assert np.all(np.isfinite(ctrl.step(q, np.zeros(6), np.array(0.0))))  # a 0-d array is a number
