#!/usr/bin/env python
"""Issue 22's bad-input survey of the N-joint surface: every case in its own subprocess.

    PYTHONPATH=python nice -n 19 python scripts/bad_input_survey.py --out docs/bad_input_survey.md

Cases are generated (argument x bad value) and hand-written over: URDF loading,
``rac.Arm`` construction from a description, ``rac.Arm`` methods, ``rac.Scenario``,
``rac.Sensor``, ``rac.Payload``, ``rac.TaskController.step``/``step_into``,
``rac.simulate``, ``TaskResult.load`` and the CLI (``python -m rac``). Every case is a
value rac should refuse (a legitimately accepted value is not a case). Each case runs in
a fresh interpreter (``--run ID``) with a timeout and is classified:

* abort: killed by a signal, or the interpreter died without reporting;
* hang: the timeout passed;
* silent accept: returned (CLI: exit status 0) without an error;
* non-finite output: returned a NaN or inf;
* vague error: an exception that is not ValueError/TypeError (ResultFileError is a
  ValueError), a CLI traceback, or a message that names none of the case's names (the
  argument, field, option or element);
* clear: a ValueError/TypeError (CLI: a one-line error, non-zero exit) naming it.

``--sample K`` runs every K-th case; ``--only SURFACE`` one surface; ``--list`` prints the
cases. The same :func:`classify` is used by tests/python/test_bad_input_survey.py.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import List, Optional, Sequence, Tuple

ROOT = Path(__file__).resolve().parents[1]
MARK = "@@SURVEY@@"
CATEGORIES = ("abort", "hang", "silent accept", "non-finite output", "vague error", "clear")


@dataclass
class Case:
    id: str
    surface: str
    code: str = ""  # Python statements run by the child (its result: the variable `result`, if set)
    names: Tuple[str, ...] = ()  # one of them must be named by the refusal (a word, case-insensitive)
    argv: Optional[List[str]] = None  # a CLI case: python -m rac *argv (in a fresh folder)
    needs: Tuple[str, ...] = field(default_factory=tuple)


# ---------------------------------------------------------------------------------------
# The cases

N = 7  # the panda's joints
VEC_SHAPE = [("len6", "np.zeros(6)"), ("len8", "np.zeros(8)"), ("empty", "np.zeros(0)"), ("scalar", "0.0"),
             ("col", "np.zeros((7, 1))"), ("row", "np.zeros((1, 7))"), ("list6", "[0.0] * 6")]
VEC_DTYPE = [("complex", "np.zeros(7, complex)"), ("str", "'abcdefg'"), ("strarr", "np.array(['0'] * 7)"),
             ("bool", "np.zeros(7, bool)"), ("datetime", "np.zeros(7, 'datetime64[s]')"),
             ("object", "np.array([None] * 7, dtype=object)"), ("dict", "{}"), ("bytes", "b'1234567'")]
VEC_NONE = [("none", "None")]
VEC_VALUE = [("nan", "np.r_[np.nan, np.zeros(6)]"), ("inf", "np.full(7, np.inf)"), ("-inf", "np.r_[np.zeros(6), -np.inf]")]
TH_SHAPE = [("len69", "np.zeros(69)"), ("len71", "np.zeros(71)"), ("7x10", "np.zeros((7, 10))"), ("scalar", "1.0")]
TH_DTYPE = [("complex", "arm.parameters().astype(complex)"), ("str", "'theta'"), ("bool", "np.ones(70, bool)"),
            ("datetime", "np.zeros(70, 'datetime64[s]')"), ("object", "np.array([None] * 70, dtype=object)")]
TH_VALUE = [("nan", "np.r_[np.nan, arm.parameters()[1:]]"), ("inf", "np.r_[arm.parameters()[:-1], np.inf]")]
HUGE = "np.full(7, 1e308)"  # overflows the linear and quadratic terms
FAST = "np.full(7, 1e200)"  # squared, overflows
TH_HUGE = "np.full(70, 1e308)"

# method -> (argument names, default expressions, arguments whose huge value overflows the result)
METHODS = {
    "forward_kinematics": (["q"], {}),
    "link_poses": (["q"], {}),
    "jacobian": (["q"], {}),
    "bias_acceleration": (["q", "qd"], {"qd": FAST}),
    "mass_matrix": (["q", "theta"], {"theta": TH_HUGE}),
    "coriolis_matrix": (["q", "qd", "theta"], {"qd": HUGE, "theta": TH_HUGE}),
    "gravity": (["q", "theta"], {"theta": TH_HUGE}),
    "inverse_dynamics": (["q", "qd", "qdd", "theta"], {"qd": FAST, "qdd": HUGE, "theta": TH_HUGE}),
    "inverse_dynamics_slotine_li": (["q", "qd", "v", "a", "theta"], {"v": HUGE, "a": HUGE, "theta": TH_HUGE}),
    "regressor_slotine_li": (["q", "qd", "v", "a"], {"v": HUGE, "a": HUGE}),
    "forward_dynamics": (["q", "qd", "tau", "theta"], {"qd": FAST, "tau": HUGE, "theta": TH_HUGE}),
    "forward_dynamics_crba": (["q", "qd", "tau", "theta"], {"qd": FAST, "tau": HUGE, "theta": TH_HUGE}),
    "friction_torque": (["qd"], {}),
    "limit_violations": (["q", "qd", "tau"], {}),
    "status": (["q", "qd", "tau"], {}),
}
FULL = ("jacobian", "inverse_dynamics", "forward_dynamics")
REDUCED = ("len6", "scalar", "col", "len69", "7x10", "complex", "strarr", "str", "bool", "datetime", "none", "nan",
           "inf")


def _call(method: str, args: dict) -> str:
    if method == "forward_dynamics_crba":
        return f"result = arm.forward_dynamics({args['q']}, {args['qd']}, {args['tau']}, method='crba', " \
               f"theta={args['theta']})"
    if method == "forward_dynamics":
        return f"result = arm.forward_dynamics({args['q']}, {args['qd']}, {args['tau']}, theta={args['theta']})"
    if method in ("limit_violations", "status"):
        return f"result = arm.{method}(" + ", ".join(f"{k}={v}" for k, v in args.items()) + ")"
    return f"result = arm.{method}(" + ", ".join(args.values()) + ")"


def arm_method_cases() -> List[Case]:
    out = []
    for method, (argn, huge) in METHODS.items():
        for a in argn:
            theta = a == "theta"
            bad = (TH_SHAPE + TH_DTYPE + TH_VALUE) if theta else (VEC_SHAPE + VEC_DTYPE + VEC_VALUE)
            if not theta and not (method in ("limit_violations", "status") and a != "q"):
                bad = bad + VEC_NONE
            if method == "status":  # a non-finite entry is the FAULT_NONFINITE bit by design, not a refusal
                bad = [b for b in bad if b[0] not in ("nan", "inf", "-inf")]
            if method not in FULL:  # the whole list on three methods, a cross-section on the others
                bad = [b for b in bad if b[0] in REDUCED]
            if a in huge:
                bad = bad + [("huge", huge[a])]
            if method in ("forward_dynamics", "forward_dynamics_crba") and theta:
                bad = bad + [("zeros", "np.zeros(70)")]
            for label, expr in bad:
                args = {}
                other = "np.full(7, 0.1)" if label == "huge" and theta else "np.zeros(7)"  # C(q, 0) = 0 for any theta
                for b in argn:
                    args[b] = expr if b == a else ("None" if b == "theta" else other)
                out.append(Case(f"arm.{method}.{a}.{label}", "rac.Arm methods", _call(method, args), (a,)))
    # scalar arguments
    scalars = [
        ("friction_torque.eps", "arm.friction_torque(np.zeros(7), eps={})", "eps",
         ["np.nan", "-1.0", "np.inf", "'x'", "True", "1j", "None"]),
        ("forward_dynamics.method", "arm.forward_dynamics(np.zeros(7), np.zeros(7), np.zeros(7), method={})", "method",
         ["'rk4'", "1", "None", "'ABA'"]),
        ("base_parameters.samples", "arm.base_parameters(samples={})", "samples", ["0", "-1", "1.5", "True", "'10'"]),
        ("base_parameters.seed", "arm.base_parameters(seed={})", "seed", ["-1", "2**32", "1.5", "'1'"]),
        ("base_parameters.tol", "arm.base_parameters(tol={})", "tol", ["np.nan", "'x'", "None"]),
        ("plant.dt", "arm.plant(dt={})", "dt", ["0.0", "-1e-3", "np.nan", "np.inf", "'x'", "True", "None"]),
        ("plant.substeps", "arm.plant(substeps={})", "substeps", ["0", "-1", "1.5", "True", "'2'"]),
        ("plant.coulomb_eps", "arm.plant(coulomb_eps={})", "coulomb_eps", ["np.nan", "-1.0", "'x'"]),
        ("plant.friction", "arm.plant(friction={})", "friction", ["1", "'yes'", "None"]),
        ("plant.method", "arm.plant(method={})", "method", ["'euler'", "3"]),
        ("scaled.mass", "arm.scaled({})", "mass",
         ["0.0", "-1.0", "np.nan", "np.inf", "1e-320", "'x'", "True", "1j", "None"]),
        ("scaled.inertia", "arm.scaled(1.0, {})", "inertia", ["0.0", "-1.0", "np.nan", "np.inf", "1j", "'x'"]),
        ("with_parameters.theta", "arm.with_parameters({})", "theta",
         ["np.zeros(69)", "np.full(70, np.nan)", "np.zeros(70)", "'x'", "arm.parameters().astype(complex)",
          "-arm.parameters()", "None", "np.r_[arm.parameters()[:60], 1.0, np.zeros(9)]"]),
        ("with_payload.mass", "arm.with_payload(mass={})", "mass", ["0.0", "-1.0", "np.nan", "np.inf", "'x'", "True"]),
        ("with_payload.com", "arm.with_payload(mass=1.0, com={})", "com",
         ["(0.0, 0.0)", "(np.nan, 0, 0)", "'abc'", "(0, 0, np.inf)"]),
        ("with_payload.inertia", "arm.with_payload(mass=1.0, inertia={})", "inertia",
         ["[[1, 2, 0], [0, 1, 0], [0, 0, 1]]", "-np.eye(3)", "np.eye(2)", "np.full((3, 3), np.nan)"]),
        ("with_payload.parameters", "arm.with_payload(parameters={})", "parameters",
         ["np.zeros(9)", "np.full(10, np.nan)", "np.r_[-1.0, np.zeros(9)]", "np.r_[[1e300, 0, 0, 0], [1e300] * 6]"]),
        ("with_payload.both", "arm.with_payload(mass=1.0, parameters={})", "parameters", ["np.r_[1.0, np.zeros(9)]"]),
        ("with_payload.none", "arm.with_payload({})", "mass", ["None"]),
    ]
    for cid, tmpl, name, vals in scalars:
        for i, v in enumerate(vals):
            out.append(Case(f"arm.{cid}.{i}", "rac.Arm methods", "result = " + tmpl.format(v), (name,)))
    return out


def description_cases() -> List[Case]:
    """rac.Arm(description) with one field of the panda's description spoiled."""
    out = []
    J = "desc['joints'][1]"
    muts = [
        ("placement.nan", f"{J}['placement'][0, 3] = np.nan", ("placement",)),
        ("placement.inf", f"{J}['placement'][1, 3] = np.inf", ("placement",)),
        ("placement.1e308", f"{J}['placement'][0, 3] = 1e308", ("placement",)),
        ("placement.1e4", f"{J}['placement'][2, 3] = 1e4", ("placement",)),
        ("placement.scaled_rotation", f"{J}['placement'][:3, :3] *= 2", ("placement",)),
        ("placement.bottom_row", f"{J}['placement'][3, 0] = 1.0", ("placement",)),
        ("placement.shape", f"{J}['placement'] = np.eye(3)", ("placement",)),
        ("placement.str", f"{J}['placement'] = 'eye'", ("placement",)),
        ("axis.zero", f"{J}['axis'] = np.zeros(3)", ("axis",)),
        ("axis.nan", f"{J}['axis'] = np.array([np.nan, 0, 1.0])", ("axis",)),
        ("axis.shape", f"{J}['axis'] = np.zeros(2)", ("axis",)),
        ("axis.str", f"{J}['axis'] = 'z'", ("axis",)),
        ("inertia.mass0", f"{J}['inertia'][0] = 0.0", ("inertia",)),
        ("inertia.mass_neg", f"{J}['inertia'][0] = -1.0", ("inertia",)),
        ("inertia.nan", f"{J}['inertia'][4] = np.nan", ("inertia",)),
        ("inertia.shape", f"{J}['inertia'] = np.zeros(9)", ("inertia",)),
        ("inertia.not_psd", f"{J}['inertia'][4] = -1.0", ("inertia",)),
        ("inertia.triangle", f"{J}['inertia'][4:10] = [10.0, 0, 0.01, 0, 0, 0.01]", ("inertia",)),
        ("inertia.huge", f"{J}['inertia'][:] = 1e308", ("inertia",)),
        ("lower_gt_upper", f"{J}['lower'], {J}['upper'] = 1.0, -1.0", ("lower", "upper")),
        ("lower.nan", f"{J}['lower'] = np.nan", ("lower",)),
        ("velocity.neg", f"{J}['velocity'] = -1.0", ("velocity",)),
        ("velocity.nan", f"{J}['velocity'] = np.nan", ("velocity",)),
        ("effort.neg", f"{J}['effort'] = -1.0", ("effort",)),
        ("damping.neg", f"{J}['damping'] = -1.0", ("damping",)),
        ("damping.nan", f"{J}['damping'] = np.nan", ("damping",)),
        ("friction.neg", f"{J}['friction'] = -1.0", ("friction",)),
        ("friction.inf", f"{J}['friction'] = np.inf", ("friction",)),
        ("type.floating", f"{J}['type'] = 'floating'", ("type",)),
        ("type.int", f"{J}['type'] = 3", ("type",)),
        ("tip.nan", "desc['tip'][0, 3] = np.nan", ("tip",)),
        ("tip.1e308", "desc['tip'][2, 3] = 1e308", ("tip",)),
        ("tip.1e4", "desc['tip'][2, 3] = 1e4", ("tip",)),
        ("tip.shape", "desc['tip'] = np.eye(3)", ("tip",)),
        ("tip.scaled_rotation", "desc['tip'][:3, :3] *= 3", ("tip",)),
        ("gravity.nan", "desc['gravity'] = np.array([0, 0, np.nan])", ("gravity",)),
        ("gravity.1e308", "desc['gravity'] = np.array([0, 0, 1e308])", ("gravity",)),
        ("gravity.1e4", "desc['gravity'] = np.array([0, 0, -1e4])", ("gravity",)),
        ("gravity.shape", "desc['gravity'] = np.zeros(2)", ("gravity",)),
        ("gravity.str", "desc['gravity'] = 'down'", ("gravity",)),
        ("inertia_tolerance.neg", "desc['inertia_tolerance'] = -1.0", ("inertia_tolerance",)),
        ("inertia_tolerance.nan", "desc['inertia_tolerance'] = np.nan", ("inertia_tolerance",)),
        ("joints.empty", "desc['joints'] = []", ("joints", "moving joints")),
        ("joints.thirteen", "desc['joints'] = desc['joints'] * 2", ("joints", "moving joints")),
        ("joints.not_dicts", "desc['joints'] = [1, 2, 3]", ("joints",)),
        ("joint.missing_inertia", f"del {J}['inertia']", ("inertia",)),
        ("joint.point_mass_on_axis", "desc['joints'][6]['inertia'] = np.r_[1.0, np.zeros(9)]", ("panda_joint7",)),
    ]
    for cid, mut, names in muts:
        out.append(Case(f"desc.{cid}", "rac.Arm(description)", f"{mut}\nresult = rac.Arm(desc)", names))
    for cid, expr in [("list", "[1, 2]"), ("str", "'panda'"), ("none", "None"), ("int", "7")]:
        out.append(Case(f"desc.not_a_description.{cid}", "rac.Arm(description)", f"result = rac.Arm({expr})",
                        ("description",)))
    return out


LINK = ('<link name="{0}"><inertial><origin xyz="{c}"/><mass value="{m}"/>'
        '<inertia ixx="{i[0]}" iyy="{i[1]}" izz="{i[2]}" ixy="0" ixz="0" iyz="0"/></inertial></link>')


def small_urdf(mass="1", moments=("0.1", "0.1", "0.1"), xyz="0 0 0.3", rpy="0 0 0", jtype="revolute",
               limit='<limit lower="-1" upper="1" effort="10" velocity="2"/>', dynamics="", axis="0 0 1",
               tip_xyz="0 0 0.1", extra="", com="0 0 0.1") -> str:
    """A 2-joint arm base -> a -> b -> tip (fixed), link b's fields replaceable."""
    return (f'<?xml version="1.0"?><robot name="r">' + LINK.format("base", c="0 0 0", m="1", i=("0.1",) * 3)
            + LINK.format("a", c="0 0 0.1", m="1", i=("0.1",) * 3) + LINK.format("b", c=com, m=mass, i=moments)
            + '<link name="tip"/>'
            '<joint name="ja" type="revolute"><parent link="base"/><child link="a"/><origin xyz="0 0 0.1"/>'
            '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="10" velocity="2"/></joint>'
            f'<joint name="jb" type="{jtype}"><parent link="a"/><child link="b"/><origin xyz="{xyz}" rpy="{rpy}"/>'
            f'<axis xyz="{axis}"/>{limit}{dynamics}</joint>'
            f'<joint name="jt" type="fixed"><parent link="b"/><child link="tip"/><origin xyz="{tip_xyz}"/></joint>'
            f'{extra}</robot>')


def urdf_cases() -> List[Case]:
    out = []

    def add(cid, text_expr, names, load="rac.Arm.from_urdf(p, 'base', 'tip')", mode="w"):
        code = f"p = write({text_expr})\nresult = {load}"
        out.append(Case(f"urdf.{cid}", "URDF loading", code, names))

    # truncated shipped files
    for i, frac in enumerate((0.0001, 0.01, 0.1, 0.3, 0.5, 0.7, 0.9, 0.99, 0.9999)):
        code = (f"txt = PANDA_URDF[:int(PANDA_URDF.rindex('</robot>') * {frac})]\np = write(txt)\n"
                "result = rac.Arm.from_urdf(p, 'panda_link0', 'panda_link8', "
                "{'panda_finger_joint1': 0.0, 'panda_finger_joint2': 0.0})")
        out.append(Case(f"urdf.truncated.{i}", "URDF loading", code, ("not a readable URDF", "line")))
    malformed = [
        ("empty", "''"), ("whitespace", "'   \\n  '"), ("binary", "bytes(range(256)) * 4"),
        ("stray_lt", "small_urdf().replace('<link name=\"a\">', '<link name=\"a\"><<')"),
        ("wrong_root", "'<?xml version=\"1.0\"?><foo name=\"r\"/>'"),
        ("no_robot_name", "'<robot><link name=\"a\"/></robot>'"),
        ("doctype_entity", "'<?xml version=\"1.0\"?><!DOCTYPE r [<!ENTITY a \"aaaa\"><!ENTITY b \"&a;&a;&a;&a;\">]>"
                           "<robot name=\"&b;\"/>'"),
        ("external_entity", "'<?xml version=\"1.0\"?><!DOCTYPE r [<!ENTITY x SYSTEM \"file:///etc/passwd\">]>"
                            "<robot name=\"&x;\"/>'"),
        ("xinclude", "small_urdf(extra='<xi:include xmlns:xi=\"http://www.w3.org/2001/XInclude\" href=\"x.urdf\"/>')"),
        ("undeclared_prefix", "small_urdf(extra='<gz:plugin/>')"),
        ("huge_attribute", "small_urdf(extra='<x v=\"' + 'a' * (2**20 + 10) + '\"/>')"),
        ("huge_comment", "small_urdf(extra='<!--' + 'a' * (2**20 + 10) + '-->')"),
        ("unknown_encoding", "small_urdf().replace('<?xml version=\"1.0\"?>', '<?xml version=\"1.0\" "
                             "encoding=\"klingon\"?>')"),
        ("latin1_declared_utf8", "small_urdf().replace('name=\"r\"', 'name=\"r\\xe9\"').encode('latin-1')"),
        ("unclosed_tag", "small_urdf()[:-len('</robot>')]"),
    ]
    for cid, expr in malformed:
        add(f"malformed.{cid}", expr, ("not a readable URDF", "line"))
    out.append(Case("urdf.huge_file", "URDF loading",
                    "p = TMP / 'big.urdf'\nwith open(p, 'wb') as f:\n    f.truncate(65 * 2**20)\n"
                    "result = rac.Arm.from_urdf(p, 'base', 'tip')", ("MAX_FILE_BYTES", "larger than")))
    physical = [
        ("mass_neg", "small_urdf(mass='-1')", ("mass", "link 'b'")),
        ("mass_nan", "small_urdf(mass='nan')", ("mass", "link 'b'")),
        ("mass_inf", "small_urdf(mass='inf')", ("mass", "link 'b'")),
        ("mass_text", "small_urdf(mass='heavy')", ("mass",)),
        ("mass0_inertia", "small_urdf(mass='0')", ("mass", "link 'b'")),
        ("inertia_neg", "small_urdf(moments=('-0.1', '0.1', '0.1'))", ("inertia", "link 'b'")),
        ("inertia_triangle_20pc", "small_urdf(moments=('0.01', '0.01', '0.1'))", ("triangle", "link 'b'")),
        ("inertia_nan", "small_urdf(moments=('nan', '0.1', '0.1'))", ("inertia", "link 'b'")),
        ("inertia_text", "small_urdf(moments=('a', '0.1', '0.1'))", ("inertia", "ixx")),
        ("massless_moving_link", "small_urdf(mass='0', moments=('0', '0', '0'))", ("link 'b'", "mass")),
        ("point_mass_on_axis", "small_urdf(moments=('0', '0', '0'), com='0 0 0')", ("jb", "positive definite")),
        ("com_nan", "small_urdf(com='nan 0 0')", ("link 'b'", "inertial", "origin")),
        ("com_1e308", "small_urdf(com='1e308 0 0')", ("link 'b'", "inertia", "origin")),
    ]
    for cid, expr, names in physical:
        add(f"inertia.{cid}", expr, names)
    kin = [
        ("origin_nan", "small_urdf(xyz='nan 0 0')", ("jb", "origin")),
        ("origin_1e308", "small_urdf(xyz='1e308 0 0')", ("jb", "origin")),
        ("origin_1e4", "small_urdf(xyz='0 1e4 0')", ("jb", "origin")),
        ("origin_two_numbers", "small_urdf(xyz='0 0')", ("xyz", "origin")),
        ("rpy_text", "small_urdf(rpy='a b c')", ("rpy",)),
        ("tip_1e4", "small_urdf(tip_xyz='0 0 1e4')", ("tip",)),
        ("tip_inf", "small_urdf(tip_xyz='0 0 inf')", ("jt", "origin")),
        ("axis_zero", "small_urdf(axis='0 0 0')", ("jb", "axis")),
        ("axis_nan", "small_urdf(axis='nan 0 1')", ("jb", "axis")),
        ("type_floating", "small_urdf(jtype='floating', limit='')", ("jb", "floating")),
        ("type_planar", "small_urdf(jtype='planar', limit='')", ("jb", "planar")),
        ("type_unknown", "small_urdf(jtype='ball', limit='')", ("jb", "type")),
        ("limit_reversed", "small_urdf(limit='<limit lower=\"1\" upper=\"-1\" effort=\"1\" velocity=\"1\"/>')",
         ("jb", "lower")),
        ("limit_velocity_neg", "small_urdf(limit='<limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"-1\"/>')",
         ("jb", "velocity")),
        ("limit_effort_text", "small_urdf(limit='<limit lower=\"-1\" upper=\"1\" effort=\"x\" velocity=\"1\"/>')",
         ("effort",)),
        ("damping_neg", "small_urdf(dynamics='<dynamics damping=\"-1\"/>')", ("jb", "damping")),
        ("friction_nan", "small_urdf(dynamics='<dynamics friction=\"nan\"/>')", ("jb", "friction")),
        ("missing_child", "small_urdf().replace('<child link=\"b\"/>', '<child link=\"zz\"/>')", ("jb", "zz")),
        ("no_parent", "small_urdf().replace('<parent link=\"a\"/>', '')", ("jb", "parent")),
        ("duplicate_link", "small_urdf(extra='<link name=\"b\"/>')", ("link 'b'", "twice")),
        ("duplicate_joint", "small_urdf(extra='<joint name=\"jb\" type=\"fixed\"><parent link=\"tip\"/>"
                            "<child link=\"c\"/></joint><link name=\"c\"/>')", ("jb", "twice")),
        ("two_parents", "small_urdf(extra='<joint name=\"jx\" type=\"fixed\"><parent link=\"base\"/>"
                        "<child link=\"b\"/></joint>')", ("link 'b'", "two")),
        ("loop", "small_urdf(extra='<joint name=\"jx\" type=\"fixed\"><parent link=\"tip\"/>"
                 "<child link=\"base\"/></joint>')", ("loop", "base")),
        ("mimic_in_chain", "small_urdf(limit='<limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/>"
                           "<mimic joint=\"ja\"/>')", ("jb", "mimic")),
        ("unlocked_branch", "small_urdf(extra='<link name=\"f\"><inertial><mass value=\"1\"/><inertia ixx=\"1\" "
                            "iyy=\"1\" izz=\"1\"/></inertial></link><joint name=\"jf\" type=\"prismatic\">"
                            "<parent link=\"b\"/><child link=\"f\"/><limit lower=\"0\" upper=\"1\" effort=\"1\" "
                            "velocity=\"1\"/></joint>')", ("jf",)),
    ]
    for cid, expr, names in kin:
        add(f"kinematics.{cid}", expr, names)
    # load arguments
    args = [
        ("base_missing", "rac.Arm.from_urdf(p, 'nobase', 'tip')", ("nobase",)),
        ("tip_missing", "rac.Arm.from_urdf(p, 'base', 'notip')", ("notip",)),
        ("tip_above_base", "rac.Arm.from_urdf(p, 'tip', 'base')", ("tip_link", "base_link")),
        ("base_int", "rac.Arm.from_urdf(p, 3, 'tip')", ("base_link", "3")),
        ("tip_none", "rac.Arm.from_urdf(p, 'base', None)", ("tip_link", "None")),
        ("same_link", "rac.Arm.from_urdf(p, 'a', 'a')", ("moving joints", "'a'")),
        ("gravity_nan", "rac.Arm.from_urdf(p, 'base', 'tip', gravity=(0, 0, np.nan))", ("gravity",)),
        ("gravity_1e308", "rac.Arm.from_urdf(p, 'base', 'tip', gravity=(0, 0, 1e308))", ("gravity",)),
        ("gravity_1e4", "rac.Arm.from_urdf(p, 'base', 'tip', gravity=(1e4, 0, 0))", ("gravity",)),
        ("gravity_shape", "rac.Arm.from_urdf(p, 'base', 'tip', gravity=(0, -9.81))", ("gravity",)),
        ("gravity_str", "rac.Arm.from_urdf(p, 'base', 'tip', gravity='down')", ("gravity",)),
        ("gravity_complex", "rac.Arm.from_urdf(p, 'base', 'tip', gravity=(0, 0, 1j))", ("gravity",)),
        ("locked_list", "rac.Arm.from_urdf(p, 'base', 'tip', locked_joints=['ja'])", ("locked_joints",)),
        ("locked_str", "rac.Arm.from_urdf(p, 'base', 'tip', locked_joints='ja')", ("locked_joints",)),
        ("locked_unknown", "rac.Arm.from_urdf(p, 'base', 'tip', locked_joints={'zz': 0.0})", ("zz",)),
        ("locked_true", "rac.Arm.from_urdf(p, 'base', 'tip', locked_joints={'ja': True})", ("ja",)),
        ("locked_nan", "rac.Arm.from_urdf(p, 'base', 'tip', locked_joints={'ja': np.nan})", ("ja",)),
        ("locked_outside", "rac.Arm.from_urdf(p, 'base', 'tip', locked_joints={'ja': 5.0})", ("ja",)),
        ("locked_text", "rac.Arm.from_urdf(p, 'base', 'tip', locked_joints={'ja': 'half'})", ("ja",)),
        ("locked_fixed", "rac.Arm.from_urdf(p, 'base', 'tip', locked_joints={'jt': 0.0})", ("jt",)),
        ("locked_key_int", "rac.Arm.from_urdf(p, 'base', 'tip', locked_joints={1: 0.0})", ("locked_joints",)),
        ("locked_all", "rac.Arm.from_urdf(p, 'base', 'tip', locked_joints={'ja': 0.0, 'jb': 0.0})",
         ("moving joints",)),
        ("fix_inertia_str", "rac.Arm.from_urdf(p, 'base', 'tip', fix_inertia='yes')", ("fix_inertia",)),
        ("fix_inertia_int", "rac.Arm.from_urdf(p, 'base', 'tip', fix_inertia=1)", ("fix_inertia",)),
        ("path_dir", "rac.Arm.from_urdf(TMP, 'base', 'tip')", ("URDF", "not found", str("TMP"))),
        ("path_int", "rac.Arm.from_urdf(12345, 'base', 'tip')", ("12345", "path")),
        ("panda_fingers_out", "rac.Arm.panda(fingers=0.5)", ("panda_finger_joint1", "fingers")),
        ("panda_fingers_str", "rac.Arm.panda(fingers='open')", ("panda_finger_joint1", "fingers")),
    ]
    for cid, load, names in args:
        out.append(Case(f"urdf.args.{cid}", "URDF loading", f"p = write(small_urdf())\nresult = {load}", names))
    return out


def scenario_cases() -> List[Case]:
    out = []
    fields_ = {
        "task": ["'x'", "3", "None"],
        "q0": ["np.zeros(6)", "np.full(7, np.nan)", "'abc'", "np.zeros(7, complex)", "np.zeros((7, 2))"],
        "qd0": ["np.zeros(8)", "np.full(7, np.inf)", "None", "np.zeros(7, 'datetime64[s]')"],
        "nominal_scale": ["0.0", "-1.0", "np.nan", "np.inf", "'x'", "np.ones(6)", "np.r_[np.ones(6), -1.0]", "1j",
                          "1e-320", "1e300", "np.r_[np.ones(6), 1e-320]"],
        "dt": ["0.0", "-1e-3", "np.nan", "np.inf", "2.0", "'x'", "True"],
        "duration": ["0.0", "-1.0", "np.nan", "np.inf", "1e12", "'x'", "1e-5"],
        "substeps": ["0", "-1", "1.5", "True", "'x'", "10**9"],
        "plant": ["'x'", "3"],
        "max_joint_speed": ["0.0", "-1.0", "np.nan", "'x'"],
        "unknown": ["'x'", "3"],
        "identify": ["'yes'", "2"],
        "controller": ["{'nope': 1}", "{'alpha': -1.0}", "{'alpha': np.nan}", "{'K': 'x'}", "{'tau_max': -1.0}",
                       "{'Gamma': np.nan}", "'gains'"],
        "identifier": ["{'nope': 1}", "3"],
        "sensor": ["3", "'noisy'"],
        "payload": ["3", "'heavy'"],
        "friction": ["None", "3"],
        "path": ["None", "3"],
        "max_log_bytes": ["0.0", "np.nan"],
        "log_every": ["2", "0"],
    }
    names = {"controller": ("controller", "alpha", "K", "tau_max", "Gamma", "nope"),
             "identifier": ("identifier", "nope"), "path": ("path",)}
    for f, vals in fields_.items():
        for i, v in enumerate(vals):
            out.append(Case(f"scenario.{f}.{i}", "rac.Scenario", f"sc.{f} = {v}\nresult = sc.validate()",
                            names.get(f, (f,))))
    path_fields = {"radius": ["-0.1", "np.nan", "np.inf", "'x'"], "omega": ["np.nan", "'x'"],
                   "centre": ["(0, 0)", "(np.nan, 0, 0)", "'abc'"], "normal": ["(0, 0, 0)", "(np.nan, 0, 1)"],
                   "R0": ["np.eye(3) * 2", "np.zeros((2, 2))", "np.full((3, 3), np.nan)"],
                   "axis": ["(0, 0, 0)", "(np.nan, 0, 0)"], "amplitude": ["np.nan", "'x'"],
                   "omega_o": ["np.nan"], "phase": ["np.inf"]}
    for f, vals in path_fields.items():
        for i, v in enumerate(vals):
            out.append(Case(f"scenario.path.{f}.{i}", "rac.Scenario", f"sc.path.{f} = {v}\nresult = sc.validate()",
                            (f"path.{f}", f)))
    fr = {"viscous": ["-1.0", "np.nan", "np.zeros(6)", "'x'"], "coulomb": ["-1.0", "np.inf", "np.zeros(8)"],
          "eps": ["0.0", "-1.0", "np.nan", "'x'"]}
    for f, vals in fr.items():
        for i, v in enumerate(vals):
            out.append(Case(f"scenario.friction.{f}.{i}", "rac.Scenario",
                            f"sc.friction = rac.Friction({f}={v})\nresult = sc.validate()", (f"friction.{f}",)))
    for_arm = [
        ("arm_str", "rac.Scenario.for_arm('panda')", ("arm",)),
        ("arm_none", "rac.Scenario.for_arm(None)", ("arm",)),
        ("task_pose_2dof", "rac.Scenario.for_arm(rac.Arm.two_link(), task='pose')", ("pose", "task")),
        ("task_bad", "rac.Scenario.for_arm(arm, task='orientation')", ("task",)),
        ("nominal_scale_neg", "rac.Scenario.for_arm(arm, nominal_scale=-1.0)", ("nominal_scale",)),
        ("payload_str", "rac.Scenario.for_arm(arm, payload='1kg')", ("payload",)),
        ("payload_unholdable", "rac.Scenario.for_arm(arm, payload=rac.Payload(mass=1e4))", ("payload",)),
        ("unknown_kw", "rac.Scenario.for_arm(arm, nope=1)", ("nope",)),
        ("radius_neg", "rac.Scenario.for_arm(arm, radius=-0.1)", ("radius",)),
        ("q_start_shape", "rac.Scenario.for_arm(arm, q_start=np.zeros(3))", ("q_start",)),
        ("q_start_nan", "rac.Scenario.for_arm(arm, q_start=np.full(7, np.nan))", ("q_start",)),
        ("shipped_unknown", "rac.scenario('panda_payloadd')", ("panda_payloadd",)),
        ("shipped_int", "rac.scenario(3)", ("3", "name")),
    ]
    for cid, code, nm in for_arm:
        out.append(Case(f"scenario.for_arm.{cid}", "rac.Scenario", f"result = {code}", nm))
    return out


def sensor_cases() -> List[Case]:
    out = []
    vals = {
        "x_noise_std": ["-1e-3", "np.nan", "np.inf", "'x'", "1j"],
        "q_noise_std": ["-1e-3", "np.nan", "'x'"],
        "qd_noise_std": ["-1e-3", "np.inf", "None"],
        "encoder_resolution": ["-1e-4", "np.nan", "'12bit'"],
        "delay_samples": ["-1", "1.5", "True", "10**6", "'2'"],
        "seed": ["-1", "1.5", "True", "'1'"],
        "velocity": ["'x'", "3", "None"],
        "velocity_cutoff": ["-1.0", "np.nan", "'x'"],
        "position_crossover": ["-1.0", "np.inf"],
        "x_time_constant": ["-1.0", "np.nan"],
        "dropout_start": ["-1.0", "np.nan", "'x'"],
        "dropout_duration": ["-1.0", "np.inf"],
        "dropout_joints": ["1", "'yes'", "None"],
    }
    for f, vs in vals.items():
        for i, v in enumerate(vs):
            out.append(Case(f"sensor.{f}.{i}", "rac.Sensor", f"sc.sensor = rac.Sensor({f}={v})\nresult = sc.validate()",
                            (f"sensor.{f}",)))
    out.append(Case("sensor.unknown_field", "rac.Sensor", "result = rac.Sensor(noise=1.0)", ("noise",)))
    return out


def payload_cases() -> List[Case]:
    out = []
    vals = {
        "mass": ["0.0", "-1.0", "np.nan", "np.inf", "'x'", "True", "1j", "None"],
        "com": ["(0, 0)", "(np.nan, 0, 0)", "'abc'", "(0, 0, np.inf)", "np.zeros((3, 1))"],
        "time": ["-1.0", "np.nan", "np.inf", "'x'"],
        "release": ["1.0", "np.nan", "'x'"],
        "size": ["(-0.1, 0.1, 0.1)", "(0.1, 0.1)", "(np.nan, 0.1, 0.1)", "'cube'"],
        "inertia": ["[[1, 2, 0], [0, 1, 0], [0, 0, 1]]", "-np.eye(3)", "np.eye(2)", "np.full((3, 3), np.nan)",
                    "'solid'"],
    }
    for f, vs in vals.items():
        for i, v in enumerate(vs):
            kw = f"mass=1.0, {f}={v}" if f != "mass" else f"mass={v}"
            out.append(Case(f"payload.{f}.{i}", "rac.Payload",
                            f"sc.payload = rac.Payload({kw})\nresult = sc.validate()", (f"Payload.{f}", f)))
    return out


def controller_cases() -> List[Case]:
    out = []
    ctor = [("int", "3", ("TaskController", "scenario")), ("unknown_name", "'nope'", ("nope",)),
            ("two_link", "'tuned'", ("two-link", "TaskController", "rac.Controller")),
            ("task_mismatch", "rac.scenario('panda_payload'), task='pose'", ("task",)),
            ("arm_bad_task", "rac.Arm.two_link(), task='pose'", ("pose", "task"))]
    for cid, args, nm in ctor:
        out.append(Case(f"controller.init.{cid}", "rac.TaskController", f"result = rac.TaskController({args})", nm))
    q, qd = "np.zeros(7)", "np.zeros(7)"
    bad = VEC_SHAPE + VEC_DTYPE + VEC_NONE  # a non-finite measurement is the safe torque by design: not a case
    for a in ("q", "qd"):
        for label, expr in bad:
            args = {"q": q, "qd": qd}
            args[a] = expr
            out.append(Case(f"controller.step.{a}.{label}", "rac.TaskController",
                            f"result = tc.step({args['q']}, {args['qd']}, 0.1)", (a,)))
            out.append(Case(f"controller.step_into.{a}.{label}", "rac.TaskController",
                            f"result = tc.step_into(np.zeros(7), {args['q']}, {args['qd']}, 0.1)", (a,)))
    for label, expr in [("nan", "np.nan"), ("str", "'now'"), ("inf", "np.inf"), ("complex", "1j"),
                        ("bool", "True")]:
        out.append(Case(f"controller.step.t.{label}", "rac.TaskController",
                        f"result = tc.step(np.zeros(7), np.zeros(7), {expr})", ("t",)))
        out.append(Case(f"controller.step_into.t.{label}", "rac.TaskController",
                        f"result = tc.step_into(np.zeros(7), np.zeros(7), np.zeros(7), {expr})", ("t",)))
    out.append(Case("controller.step.t.missing", "rac.TaskController", "result = tc.step(np.zeros(7), np.zeros(7))",
                    ("t",)))
    for label, expr in [("shape", "np.zeros(2)"), ("str", "'here'"), ("complex", "np.zeros(3, complex)")]:
        out.append(Case(f"controller.step.x.{label}", "rac.TaskController",
                        f"result = tc.step(np.zeros(7), np.zeros(7), 0.1, x={expr})", ("x",)))
    ref = "p_d=np.zeros(3), p_d_dot=np.zeros(3), p_d_ddot=np.zeros(3)"
    for f in ("p_d", "p_d_dot", "p_d_ddot"):
        for label, v in [("shape", "np.zeros(2)"), ("nan", "np.full(3, np.nan)"), ("str", "'abc'")]:
            r = ref.replace(f"{f}=np.zeros(3)", f"{f}={v}")
            out.append(Case(f"controller.step_reference.{f}.{label}", "rac.TaskController",
                            f"result = tc.step(np.zeros(7), np.zeros(7), {r})", (f,)))
    out.append(Case("controller.step_reference.partial", "rac.TaskController",
                    "result = tc.step(np.zeros(7), np.zeros(7), p_d=np.zeros(3))", ("p_d_dot", "p_d_ddot")))
    tau_out = [("float32", "np.zeros(7, np.float32)"), ("shape", "np.zeros(6)"), ("list", "[0.0] * 7"),
               ("readonly", "np.zeros(7); out_.setflags(write=False)"), ("strided", "np.zeros(14)[::2]"),
               ("none", "None"), ("int", "np.zeros(7, int)"), ("2d", "np.zeros((7, 1))")]
    for label, expr in tau_out:
        out.append(Case(f"controller.step_into.tau_out.{label}", "rac.TaskController",
                        f"out_ = {expr}\nresult = tc.step_into(out_, np.zeros(7), np.zeros(7), 0.1)", ("tau_out",)))
    for label, expr in [("nan", "np.nan"), ("str", "'x'")]:
        out.append(Case(f"controller.reference.t.{label}", "rac.TaskController", f"result = tc.reference({expr})",
                        ("t",)))
    return out


def simulate_cases() -> List[Case]:
    out = []
    c = [("none", "rac.simulate(None)", ("scenario",)), ("int", "rac.simulate(3)", ("scenario",)),
         ("unknown_name", "rac.simulate('pandaa')", ("pandaa",)),
         ("duration_neg", "rac.simulate(sc, duration=-1.0)", ("duration",)),
         ("duration_nan", "rac.simulate(sc, duration=np.nan)", ("duration",)),
         ("duration_str", "rac.simulate(sc, duration='1s')", ("duration",)),
         ("duration_zero", "rac.simulate(sc, duration=0.0)", ("duration",)),
         ("duration_huge", "rac.simulate(sc, duration=1e9)", ("duration", "max_log_bytes")),
         ("duration_inf", "rac.simulate(sc, duration=np.inf)", ("duration",)),
         ("dict", "rac.simulate({'arm': 'panda'})", ("scenario",))]
    for cid, code, nm in c:
        out.append(Case(f"simulate.{cid}", "rac.simulate", f"result = {code}", nm))
    spoil = [("q0_nan", "sc.q0 = np.full(7, np.nan)", ("q0",)), ("dt_neg", "sc.dt = -1.0", ("dt",)),
             ("substeps_zero", "sc.substeps = 0", ("substeps",)),
             ("sensor_delay", "sc.sensor.delay_samples = -3", ("sensor.delay_samples",)),
             ("payload_mass", "sc.payload.mass = -2.0", ("mass", "payload")),
             ("payload_release", "sc.payload.release = 0.0", ("release", "payload_release_time")),
             ("controller_alpha", "sc.controller['alpha'] = -5.0", ("alpha",)),
             ("controller_unknown", "sc.controller['alpah'] = 5.0", ("alpah",)),
             ("friction_neg", "sc.friction.viscous = -1.0", ("friction.viscous",)),
             ("path_radius_nan", "sc.path.radius = np.nan", ("radius",)),
             ("arm_swapped", "sc.arm = rac.Arm.ur5()", ("q0", "joints", "arm", "friction.viscous")),
             ("task_typo", "sc.task = 'posee'", ("task",)),
             ("plant_unknown", "sc.plant = 'bullet'", ("plant",)),
             ("nominal_zero", "sc.nominal_scale = 0.0", ("nominal_scale",))]
    for cid, mut, nm in spoil:
        out.append(Case(f"simulate.spoiled.{cid}", "rac.simulate", f"{mut}\nresult = rac.simulate(sc)", nm))
    return out


def result_cases() -> List[Case]:
    out = []
    raw = [("truncated_10", "RES.read_bytes()[:10]"), ("truncated_half", "RES.read_bytes()[:len(RES.read_bytes()) // 2]"),
           ("truncated_last", "RES.read_bytes()[:-1]"), ("empty", "b''"), ("text", "b'hello world'"),
           ("random", "bytes(np.random.default_rng(0).integers(0, 256, 5000, dtype=np.uint8))"),
           ("flipped", "flip(RES.read_bytes(), 3000)")]
    for cid, expr in raw:
        out.append(Case(f"result.raw.{cid}", "TaskResult.load",
                        f"p = write({expr}, 'r.npz')\nresult = TaskResult.load(p)", ("r.npz",)))
    keys = ["t", "q", "qd", "tau", "p", "p_d", "e_p", "e_o", "P_hat", "status", "effort", "payload_true",
            "payload_id", "load_events", "__meta__"]
    for k in keys:
        out.append(Case(f"result.drop.{k}", "TaskResult.load",
                        f"p = rewrite(drop=[{k!r}])\nresult = TaskResult.load(p)", (k,)))
    arrays = {"t": ["z['t'][:5]", "z['t'][::-1].copy()", "z['t'].astype(complex)", "np.full_like(z['t'], np.nan)"],
              "q": ["z['q'][:, :6]", "z['q'].astype(str)", "np.full_like(z['q'], np.inf)"],
              "tau": ["z['tau'][:10]", "np.full_like(z['tau'], np.nan)"],
              "qd": ["z['qd'].T.copy()"], "p": ["z['p'][:, :2]"], "P_hat": ["z['P_hat'][:, :3]"],
              "status": ["z['status'].astype(float) + 0.5", "-np.ones(len(z['t']))"],
              "effort": ["z['effort'][:3]", "-z['effort']", "np.zeros(7)"],
              "load_events": ["np.array([np.nan])", "np.array([1e9])"],
              "payload_true": ["np.zeros(3)"], "e_o": ["np.full_like(z['e_o'], np.nan)"]}
    for k, vs in arrays.items():
        for i, v in enumerate(vs):
            out.append(Case(f"result.array.{k}.{i}", "TaskResult.load",
                            f"p = rewrite(arrays={{{k!r}: lambda z: {v}}})\nresult = TaskResult.load(p)", (k,)))
    metas = {"dof": ["'seven'", "-1", "6"], "dt": ["-1.0", "'x'", "None"], "task": ["'x'", "3"],
             "name": ["3", "None"], "payload_time": ["'x'"], "diverged": ["'maybe'"],
             "status_union": ["-1", "'x'"], "scenario": ["'not toml'", "3"], "nominal_scale": ["'x'", "-1"]}
    for k, vs in metas.items():
        for i, v in enumerate(vs):
            out.append(Case(f"result.meta.{k}.{i}", "TaskResult.load",
                            f"p = rewrite(meta={{{k!r}: {v}}})\nresult = TaskResult.load(p)", (k,)))
    out.append(Case("result.meta.not_json", "TaskResult.load",
                    "p = rewrite(meta_raw='{not json')\nresult = TaskResult.load(p)", ("__meta__",)))
    out.append(Case("result.meta.list", "TaskResult.load",
                    "p = rewrite(meta_raw='[1, 2]')\nresult = TaskResult.load(p)", ("__meta__",)))
    out.append(Case("result.pickled_object", "TaskResult.load",
                    "p = rewrite(arrays={'q': lambda z: np.array([object()] * 3, dtype=object)})\n"
                    "result = TaskResult.load(p)", ("q",)))
    return out


def cli_cases() -> List[Case]:
    D = ["--duration", "0.05"]
    NF = ["--no-figures", "--out", "out"]
    c = [
        ("simulate.duration_neg", ["simulate", "--scenario", "panda_payload", "--duration", "-1"], "--duration"),
        ("simulate.duration_nan", ["simulate", "--scenario", "panda_payload", "--duration", "nan"], "--duration"),
        ("simulate.duration_text", ["simulate", "--scenario", "panda_payload", "--duration", "ten"], "--duration"),
        ("simulate.duration_zero", ["simulate", "--scenario", "panda_payload", "--duration", "0"], "--duration"),
        ("simulate.duration_inf", ["simulate", "--scenario", "panda_payload", "--duration", "inf"], "--duration"),
        ("simulate.duration_huge", ["simulate", "--scenario", "panda_payload", "--duration", "1e12", *NF],
         "duration"),
        ("simulate.scenario_unknown", ["simulate", "--scenario", "nope", *NF], "nope"),
        ("simulate.config_missing", ["simulate", "--config", "missing.toml", *NF], "--config"),
        ("simulate.config_malformed", ["simulate", "--config", "@bad.toml", *NF], "bad.toml"),
        ("simulate.config_unknown_field", ["simulate", "--config", "@unknown.toml", *NF], "nope"),
        ("simulate.config_bad_value", ["simulate", "--config", "@badvalue.toml", *NF], "dt"),
        ("simulate.config_dir", ["simulate", "--config", ".", *NF], "--config"),
        ("simulate.config_and_scenario", ["simulate", "--config", "@unknown.toml", "--scenario", "tuned", *NF],
         "--scenario"),
        ("simulate.log_every_zero", ["simulate", "--scenario", "panda_payload", "--log-every", "0", *NF],
         "--log-every"),
        ("simulate.log_every_text", ["simulate", "--scenario", "panda_payload", "--log-every", "x", *NF],
         "--log-every"),
        ("simulate.log_every_task", ["simulate", "--scenario", "panda_payload", "--log-every", "2", *D, *NF],
         "--log-every"),
        ("simulate.out_is_file", ["simulate", "--scenario", "panda_payload", *D, "--no-figures", "--out", "@file"],
         "--out"),
        ("simulate.figures_bogus", ["simulate", "--figures", "some", *NF], "--figures"),
        ("simulate.unknown_option", ["simulate", "--speed", "2", *NF], "--speed"),
        ("report.duration_neg", ["report", "--duration", "-1", *NF], "--duration"),
        ("report.scenarios_unknown", ["report", "--scenarios", "nope", *D, *NF], "nope"),
        ("report.jobs_zero", ["report", "--jobs", "0", *D, *NF], "--jobs"),
        ("report.jobs_text", ["report", "--jobs", "many", *D, *NF], "--jobs"),
        ("report.out_is_file", ["report", *D, "--no-figures", "--out", "@file"], "--out"),
        ("report.figures_bogus", ["report", "--figures", "few", *NF], "--figures"),
        ("animate.fps_zero", ["animate", "--scenario", "panda_payload", "--fps", "0"], "--fps"),
        ("animate.fps_neg", ["animate", "--scenario", "panda_payload", "--fps", "-5"], "--fps"),
        ("animate.fps_nan", ["animate", "--scenario", "panda_payload", "--fps", "nan"], "--fps"),
        ("animate.speed_zero", ["animate", "--scenario", "panda_payload", "--speed", "0"], "--speed"),
        ("animate.speed_text", ["animate", "--scenario", "panda_payload", "--speed", "fast"], "--speed"),
        ("animate.out_txt", ["animate", "--scenario", "panda_payload", "--out", "a.txt"], "--out"),
        ("animate.result_missing", ["animate", "--result", "none.npz"], "--result"),
        ("animate.result_corrupt", ["animate", "--result", "@corrupt.npz", "--out", "a.gif"], "corrupt.npz"),
        ("animate.result_text", ["animate", "--result", "@file", "--out", "a.gif"], "--result"),
        ("animate.result_and_scenario", ["animate", "--result", "@res.npz", "--scenario", "tuned"], "--result"),
        ("animate.too_many_frames", ["animate", "--scenario", "panda_payload", "--fps", "1000", "--out", "a.gif"],
         "frames"),
        ("animate.duration_neg", ["animate", "--scenario", "panda_payload", "--duration", "-2"], "--duration"),
        ("compare.laws_unknown", ["compare", "--laws", "nope", *D, "--out", "out"], "nope"),
        ("compare.conditions_unknown", ["compare", "--conditions", "nope", *D, "--out", "out"], "nope"),
        ("compare.duration_neg", ["compare", "--duration", "-1", "--out", "out"], "--duration"),
        ("compare.threads_zero", ["compare", "--threads", "0", *D, "--out", "out"], "--threads"),
        ("compare.seed_text", ["compare", "--seed", "x", *D, "--out", "out"], "--seed"),
        ("compare.seed_neg", ["compare", "--seed", "-1", "--laws", "proposed", "--conditions", "nominal", *D,
                              "--out", "out"], "--seed"),
        ("compare.base_unknown", ["compare", "--base", "nope", *D, "--out", "out"], "nope"),
        ("compare.config", ["compare", "--config", "@unknown.toml", *D, "--out", "out"], "--config"),
        ("compare.out_is_file", ["compare", *D, "--laws", "proposed", "--conditions", "nominal", "--out", "@file"],
         "--out"),
        ("compare.unknown_option", ["compare", "--runs", "3"], "--runs"),
        ("sweep.runs_zero", ["sweep", "--runs", "0", *D, "--out", "out"], "--runs"),
        ("sweep.runs_text", ["sweep", "--runs", "x", *D, "--out", "out"], "--runs"),
        ("sweep.spread_neg", ["sweep", "--spread", "-1", *D, "--out", "out"], "--spread"),
        ("sweep.spread_nan", ["sweep", "--spread", "nan", *D, "--out", "out"], "--spread"),
        ("sweep.preset_bogus", ["sweep", "--preset", "bogus"], "--preset"),
        ("sweep.executor_bogus", ["sweep", "--executor", "mpi"], "--executor"),
        ("sweep.workers_zero", ["sweep", "--workers", "0", *D, "--out", "out"], "--workers"),
        ("sweep.noise_text", ["sweep", "--preset", "noise_tradeoff", "--noise", "x", *D, "--out", "out"], "--noise"),
        ("sweep.seeds_text", ["sweep", "--seeds", "x", *D, "--out", "out"], "--seeds"),
        ("sweep.conditions_unknown", ["sweep", "--conditions", "nope", *D, "--out", "out"], "nope"),
        ("sweep.base_unknown", ["sweep", "--base", "nope", *D, "--out", "out"], "nope"),
        ("sweep.duration_zero", ["sweep", "--duration", "0", "--out", "out"], "--duration"),
        ("scenarios.toml_unknown", ["scenarios", "--toml", "nope"], "nope"),
        ("scenarios.out_wrong_ext", ["scenarios", "--toml", "tuned", "--out", "x.json"], "--out"),
        ("command_unknown", ["simulat"], "simulat"),
    ]
    return [Case(f"cli.{cid}", "CLI (python -m rac)", argv=argv, names=(name,)) for cid, argv, name in c]


def build_cases() -> List[Case]:
    cases = (arm_method_cases() + description_cases() + urdf_cases() + scenario_cases() + sensor_cases()
             + payload_cases() + controller_cases() + simulate_cases() + result_cases() + cli_cases())
    ids = [c.id for c in cases]
    assert len(ids) == len(set(ids)), [i for i in ids if ids.count(i) > 1][:5]
    return cases


# ---------------------------------------------------------------------------------------
# The child: run one case, report one JSON line


def _namespace(case: Case, tmp: Path, shared: Path) -> dict:
    import numpy as np

    import rac
    from rac.task_scenarios import TaskResult

    code = case.code

    def uses(w):
        return re.search(rf"\b{w}\b", code) is not None

    def write(text, name="r.urdf"):
        p = tmp / name
        (p.write_bytes if isinstance(text, bytes) else p.write_text)(text)
        return p

    def flip(b: bytes, at: int) -> bytes:
        b = bytearray(b)
        for i in range(at, min(at + 64, len(b))):
            b[i] ^= 0xFF
        return bytes(b)

    def rewrite(drop=(), arrays=None, meta=None, meta_raw=None):
        with np.load(shared / "res.npz") as z:
            a = {k: z[k] for k in z.files}
        zc = dict(a)
        m = json.loads(str(a["__meta__"]))
        for k in drop:
            if k in m:
                m.pop(k)
            else:
                a.pop(k, None)
        m.update(meta or {})
        a["__meta__"] = np.array(meta_raw if meta_raw is not None else json.dumps(m))
        if "__meta__" in drop:
            a.pop("__meta__")
        for k, f in (arrays or {}).items():
            a[k] = f(zc)
        p = tmp / "r.npz"
        np.savez(p, **a)
        return p

    ns = {"rac": rac, "np": np, "TMP": tmp, "write": write, "flip": flip, "rewrite": rewrite,
          "TaskResult": TaskResult, "small_urdf": small_urdf, "RES": shared / "res.npz"}
    if uses("arm") or uses("desc"):
        ns["arm"] = rac.Arm.panda()
        ns["desc"] = ns["arm"].description()
    if uses("sc"):
        sc = rac.scenario("panda_payload")
        sc.duration = 0.2  # an accepted run stays short
        ns["sc"] = sc
    if uses("tc"):
        ns["tc"] = rac.TaskController("panda_payload")
    if uses("PANDA_URDF"):
        ns["PANDA_URDF"] = (Path(rac.__file__).parent / "data" / "robots" / "panda.urdf").read_text()
    return ns


def _nonfinite(x, depth=0) -> bool:
    import numpy as np

    if depth > 4:
        return False
    if isinstance(x, (float, np.floating)):
        return not np.isfinite(x)
    if isinstance(x, np.ndarray) and x.dtype.kind in "fc":
        return not bool(np.all(np.isfinite(x)))
    if isinstance(x, (list, tuple)):
        return any(_nonfinite(v, depth + 1) for v in x)
    if isinstance(x, dict):
        return any(_nonfinite(v, depth + 1) for v in x.values())
    return False


def run_in_child(case: Case, tmp: Path, shared: Path) -> dict:
    import warnings

    warnings.simplefilter("ignore")
    try:
        ns = _namespace(case, tmp, shared)
    except Exception as e:  # the setup itself failed: the survey's bug, not rac's
        return {"outcome": "setup", "type": type(e).__name__, "msg": str(e)[:500]}
    try:
        exec(compile(case.code, case.id, "exec"), ns)
    except Exception as e:
        return {"outcome": "raised", "type": type(e).__name__, "msg": str(e)[:2000],
                "vt": isinstance(e, (ValueError, TypeError))}
    r = ns.get("result")
    return {"outcome": "returned", "nonfinite": _nonfinite(r), "repr": repr(r)[:200]}


# ---------------------------------------------------------------------------------------
# The parent: classify


def _names_in(msg: str, names: Sequence[str]) -> bool:
    for n in names:
        pat = re.escape(n)
        if re.match(r"\w", n):
            pat = r"(?<![A-Za-z0-9_])" + pat
        if re.search(r"\w$", n):
            pat = pat + r"(?![A-Za-z0-9_])"
        if re.search(pat, msg, re.I):
            return True
    return False


def classify(case: Case, rc: Optional[int], stdout: str, stderr: str, timed_out: bool) -> Tuple[str, str]:
    """(category, detail) of one finished case."""
    if timed_out:
        return "hang", "timeout"
    if rc is not None and rc < 0:
        return "abort", f"signal {-rc}: {stderr.strip()[-300:]}"
    if case.argv is not None:
        err = stderr.strip()
        if rc == 0:
            return "silent accept", f"exit 0: {stdout.strip()[-200:]}"
        if "Traceback (most recent call last)" in err:
            return "vague error", f"exit {rc}, traceback: {err.splitlines()[-1][:300]}"
        if not _names_in(err, case.names):
            return "vague error", f"exit {rc}, does not name {case.names}: {err[-300:]}"
        return "clear", err.splitlines()[-1][:300] if err else ""
    line = next((ln for ln in reversed(stdout.splitlines()) if ln.startswith(MARK)), None)
    if line is None:
        return "abort", f"exit {rc} without a report: {stderr.strip()[-300:]}"
    r = json.loads(line[len(MARK):])
    if r["outcome"] == "setup":
        return "setup error", f"{r['type']}: {r['msg']}"
    if r["outcome"] == "returned":
        if r["nonfinite"]:
            return "non-finite output", r["repr"]
        return "silent accept", r["repr"]
    msg = f"{r['type']}: {r['msg']}"
    if not r["vt"]:
        return "vague error", msg[:400]
    if not _names_in(r["msg"], case.names):
        return "vague error", f"does not name {' / '.join(case.names)}: {msg[:400]}"
    return "clear", msg[:300]


def prepare_shared(shared: Path, env: dict) -> None:
    """A saved short panda run and the CLI's input files, once per survey."""
    shared.mkdir(parents=True, exist_ok=True)
    if not (shared / "res.npz").exists():
        subprocess.run([sys.executable, "-c", "import rac, sys; rac.simulate('panda_payload', duration=0.3)"
                        f".save({str(shared / 'res.npz')!r})"], check=True, env=env, timeout=120)
    (shared / "bad.toml").write_text("[scenario\narm = ")
    (shared / "unknown.toml").write_text('[scenario]\nnope = 1\n')
    (shared / "badvalue.toml").write_text('[scenario]\ndt = -1.0\n')
    (shared / "file").write_text("not a folder, not a result\n")
    (shared / "corrupt.npz").write_bytes((shared / "res.npz").read_bytes()[:5000])


def run_case(case: Case, shared: Path, env: dict, timeout: float) -> Tuple[str, str, float]:
    tmp = Path(tempfile.mkdtemp(prefix="rac-survey-"))
    t0 = time.perf_counter()
    try:
        if case.argv is not None:
            argv = []
            for a in case.argv:
                if a.startswith("@"):
                    name = a[1:]
                    if name == "file":
                        shutil.copy(shared / "file", tmp / "file")
                    else:
                        shutil.copy(shared / ("res.npz" if name == "res.npz" else name), tmp / name)
                    a = name
                argv.append(a)
            cmd = [sys.executable, "-m", "rac", *argv]
        else:
            cmd = [sys.executable, str(Path(__file__).resolve()), "--run", case.id, "--tmp", str(tmp),
                   "--shared", str(shared)]
        try:
            p = subprocess.run(cmd, cwd=tmp, env=env, capture_output=True, text=True, timeout=timeout)
            cat, detail = classify(case, p.returncode, p.stdout, p.stderr, False)
        except subprocess.TimeoutExpired:
            cat, detail = classify(case, None, "", "", True)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return cat, detail, time.perf_counter() - t0


def survey_env() -> dict:
    """The child interpreters import the rac this one imports: the installed package (CI, a user's
    venv), or the source tree's python/ when that holds a built module (a developer's build)."""
    env = dict(os.environ)
    spec = importlib.util.find_spec("rac")
    if spec is not None and spec.origin:
        where = str(Path(spec.origin).resolve().parents[1])
    else:
        where = str(ROOT / "python")
    env["PYTHONPATH"] = where + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    env["MPLBACKEND"] = "Agg"
    env.setdefault("OMP_NUM_THREADS", "1")
    return env


NOT_CASES = """## What is not a case

Values rac accepts by design (a case is a value rac should refuse):

* a NaN or inf measurement in `TaskController.step`/`step_into` and `Arm.status`: the documented
  safe torque and the `FAULT_NONFINITE` status bit (wrong shapes and dtypes there are cases);
* a huge joint position (1e308 rad) in the kinematics: the model is defined there, the result finite;
  `coriolis_matrix(q, 0, theta)` is 0 for any theta; `scaled(1, inertia=1e-320)` is an arm of point masses;
* a URDF nested 200000 elements deep in elements rac does not read, or in UTF-16: loaded (no recursion);
* a payload heavier than the arm can hold set on a scenario: the study's overload conditions
  (`payload_3kg`, ...) are such runs; `Scenario.for_arm` refuses it (case `scenario.for_arm.payload_unholdable`);
* `rac.simulate(sc, name=3)`: a label, made a string as `Scenario.name` is;
* a URDF or result file that does not exist: `FileNotFoundError` naming the path (documented;
  an `OSError`, so outside the survey's ValueError/TypeError rule); a folder given as the URDF is a case.

Each case builds its own arm (`rac.Arm.panda()`), scenario (`panda_payload`, 0.2 s) or controller in a
fresh interpreter; the arm-method cases run the whole list of bad values on `jacobian`,
`inverse_dynamics` and `forward_dynamics` and a cross-section on the other methods."""


HISTORY = """## Runs

The first run (on 14a5e8a, this branch with its rac.Arm overflow checks, 1167 cases, 429 s)
found 0 aborts, 0 hangs, 36 silent accepts, 1 non-finite output and 30 vague errors. Of those
67, 6 were values rac accepts by design (below: taken out of the list), 5 were mistakes of the
survey's own cases (a truncated URDF cut after its last element, two name lists missing the
C++ field name, a CLI case refused for another option first; fixed), and 56 were mended in
Python on branch bad-input-survey: scenario field types (complex q0, identify = 'yes', a path
or controller of the wrong type) and unknown controller/identifier fields (ignored before),
TaskPath/Payload fields that are not numbers, `step_into` with a `tau_out` it could not write
into (a list, float32, strided: the torque was lost), `reference(t=nan)`, `load_urdf`'s path,
gravity and XML encoding, `with_parameters`/`with_payload` naming their argument (and a
negative payload mass, accepted before), `TaskResult.load`'s metadata (dof, task, diverged,
status_union, scenario, nominal_scale) and non-finite arrays, a folder given as a URDF. A
second run (1164 cases, 403 s) found one vague error (an unknown XML encoding: a LookupError),
mended; three cases were then added (a nominal_scale of 1e-320 or 1e300, accepted before, now
refused outside rac.arm_scenario.NOMINAL_SCALE_RANGE). The table above is the final run."""


def report(cases, results, command: str, wall: float) -> str:
    surfaces = list(dict.fromkeys(c.surface for c in cases))
    cats = list(CATEGORIES) + sorted({r[0] for r in results.values()} - set(CATEGORIES))
    lines = ["# Bad-input survey of the N-joint surface (issue 22)", "",
             f"Made by `{command}` ({len(cases)} cases, each in its own interpreter, "
             f"wall time {wall:.0f} s). Categories: scripts/bad_input_survey.py's docstring.", "",
             "| surface | cases | " + " | ".join(cats) + " |", "|---|---:|" + "---:|" * len(cats)]
    tot = {k: 0 for k in cats}
    for s in surfaces:
        row = [r for c, r in ((c, results[c.id]) for c in cases) if c.surface == s]
        counts = {k: sum(1 for r in row if r[0] == k) for k in cats}
        for k in cats:
            tot[k] += counts[k]
        lines.append(f"| {s} | {len(row)} | " + " | ".join(str(counts[k]) for k in cats) + " |")
    lines.append(f"| **all** | **{len(cases)}** | " + " | ".join(f"**{tot[k]}**" for k in cats) + " |")
    lines += ["", HISTORY, "", NOT_CASES]
    lines += ["", "## Every case that is not a clear refusal", ""]
    bad = [c for c in cases if results[c.id][0] != "clear"]
    if not bad:
        lines.append("None.")
    for c in bad:
        cat, detail, _ = results[c.id]
        what = " ".join(c.argv) if c.argv is not None else c.code.replace("\n", "; ")
        lines.append(f"- **{cat}** `{c.id}`: `{what}` -> {detail.replace('|', '/')}")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--run", help=argparse.SUPPRESS)
    ap.add_argument("--tmp", help=argparse.SUPPRESS)
    ap.add_argument("--shared", help=argparse.SUPPRESS)
    ap.add_argument("--out", help="write the markdown report here")
    ap.add_argument("--timeout", type=float, default=20.0)
    ap.add_argument("--sample", type=int, default=1, help="every K-th case")
    ap.add_argument("--only", help="one surface (substring)")
    ap.add_argument("--ids", help="only these case ids (comma-separated, or @FILE with one a line)")
    ap.add_argument("--list", action="store_true")
    a = ap.parse_args(argv)
    cases = build_cases()
    if a.run:
        case = next(c for c in cases if c.id == a.run)
        print(MARK + json.dumps(run_in_child(case, Path(a.tmp), Path(a.shared))), flush=True)
        return 0
    if a.only:
        cases = [c for c in cases if a.only in c.surface or c.id.startswith(a.only)]
    if a.ids:
        want = (Path(a.ids[1:]).read_text().split() if a.ids.startswith("@") else a.ids.split(","))
        cases = [c for c in cases if c.id in set(want)]
    cases = cases[::a.sample]
    if a.list:
        for c in cases:
            print(c.id, "|", c.surface, "|", c.argv if c.argv is not None else c.code.replace("\n", "; "))
        print(len(cases), "cases")
        return 0
    env = survey_env()
    shared = Path(tempfile.mkdtemp(prefix="rac-survey-shared-"))
    t0 = time.perf_counter()
    results = {}
    try:
        prepare_shared(shared, env)
        for i, c in enumerate(cases, 1):
            results[c.id] = run_case(c, shared, env, a.timeout)
            if results[c.id][0] != "clear":
                print(f"[{i}/{len(cases)}] {results[c.id][0]}: {c.id}: {results[c.id][1][:160]}", flush=True)
    finally:
        shutil.rmtree(shared, ignore_errors=True)
    wall = time.perf_counter() - t0
    cmd = "PYTHONPATH=python nice -n 19 python scripts/bad_input_survey.py" + \
          "".join(f" {x}" for x in (argv if argv is not None else sys.argv[1:]))
    md = report(cases, results, cmd, wall)
    if a.out:
        Path(a.out).write_text(md)
    print(md.split("## Every")[0])
    return 0


if __name__ == "__main__":
    sys.exit(main())
