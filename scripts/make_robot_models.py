#!/usr/bin/env python3
"""Regenerate the robot models shipped in python/rac/data/robots/.

    pip install example-robot-data==6.0.0
    python scripts/make_robot_models.py            # writes panda.urdf, ur5.urdf, two_link.urdf, LICENSE
    python scripts/make_robot_models.py --check    # exit 1 if the shipped files differ

panda.urdf and ur5.urdf are example-robot-data's URDFs (the package installs them under
<site-packages>/cmeel.prefix/share/example-robot-data/robots/) reduced to what dynamics
needs: links with their <inertial>, joints with origin, axis, limits and <dynamics>;
<visual>, <collision>, <material>, <gazebo> and <transmission> elements are dropped (the
meshes they reference are not shipped: the whole package is ~400 MB). Nothing numeric is
changed: attribute strings are copied as they are. Each file starts with its licence notice;
LICENSE next to them carries the licence texts.

two_link.urdf is the paper's arm (Soltanpour & Shafiei 2010, Table 1), written here from
its parameters: l1 = l2 = 1 m, point masses m1 = m2 = 1 kg at the distal ends (zero
rotational inertia), joints about z so that the arm moves in the x-y plane of the base
frame; the closed form's gravity (9.8 m/s^2 along -y) is set by rac.Arm.two_link(), since
a URDF carries no gravity.
"""

from __future__ import annotations

import argparse
import difflib
import io
import os
import site
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "python" / "rac" / "data" / "robots"
ERD_VERSION = "6.0.0"

DROP_IN_LINK = ("visual", "collision")
DROP_TOP = ("material", "gazebo", "transmission")

ERD_NOTICE = """\
example-robot-data {version} (https://github.com/Gepetto/example-robot-data, PyPI
example-robot-data): BSD-2-Clause, Copyright (C) 2018-2026 LAAS-CNRS, University of
Edinburgh, INRIA."""

MODELS = {
    "panda": {
        "source": "panda_description/urdf/panda.urdf",
        "licence_file": "panda_description/LICENSE",
        "notice": """\
Franka Emika Panda, from example-robot-data {version}'s
robots/panda_description/urdf/panda.urdf, whose upstream is
https://github.com/frankaemika/franka_ros/tree/noetic-devel/franka_description
(franka_description), licensed under the Apache License, Version 2.0 (full text in the
LICENSE file next to this one, or http://www.apache.org/licenses/LICENSE-2.0).
Modified by rac's scripts/make_robot_models.py: <visual>, <collision>, <material>,
<gazebo> and <transmission> elements removed (inertia-only model); no value changed.
""" + ERD_NOTICE,
    },
    "ur5": {
        "source": "ur_description/urdf/ur5_robot.urdf",
        "licence_file": None,
        "notice": """\
Universal Robots UR5, from example-robot-data {version}'s
robots/ur_description/urdf/ur5_robot.urdf, whose upstream is
https://github.com/ros-industrial/universal_robot/tree/kinetic-devel/ur_description
(ur_description), licence: BSD (as example-robot-data's ur_description/README.md states;
see the LICENSE file next to this one).
Modified by rac's scripts/make_robot_models.py: <visual>, <collision>, <material>,
<gazebo> and <transmission> elements removed (inertia-only model); no value changed.
""" + ERD_NOTICE,
    },
}

TWO_LINK = """\
<?xml version="1.0" encoding="utf-8"?>
<!--
The two-link elbow arm of Soltanpour & Shafiei (2010), Table 1, written by rac's
scripts/make_robot_models.py (part of rac, BSD-3-Clause).
l1 = l2 = 1 m; point masses m1 = m2 = 1 kg at the distal ends of the links (zero
rotational inertia); both joints turn about z, so the arm moves in the x-y plane of
`base`, q1 from the x axis, q2 relative to link 1. The paper's gravity, 9.8 m/s^2 along
-y, is not part of a URDF: rac.Arm.two_link() sets it. Tip frame `tip` = the second
point mass (the end effector of eq. 47).
-->
<robot name="two_link">
  <link name="base"/>
  <joint name="joint1" type="continuous">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="1 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <joint name="joint2" type="continuous">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="1 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="1 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <joint name="tip_joint" type="fixed">
    <parent link="link2"/>
    <child link="tip"/>
    <origin xyz="1 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
</robot>
"""


def erd_robots_dir() -> Path:
    """example-robot-data's robots/ directory in this environment."""
    try:
        from importlib.metadata import version
        have = version("example-robot-data")
    except Exception:  # noqa: BLE001 - not installed
        have = None
    if have != ERD_VERSION:
        sys.exit(f"needs example-robot-data=={ERD_VERSION} (found {have}): pip install example-robot-data=={ERD_VERSION}")
    for sp in site.getsitepackages() + [site.getusersitepackages()]:
        d = Path(sp) / "cmeel.prefix" / "share" / "example-robot-data" / "robots"
        if d.is_dir():
            return d
    sys.exit("example-robot-data is installed but its robots/ directory was not found under cmeel.prefix")


def strip(source: Path, notice: str) -> str:
    """The inertia-only URDF text of `source`, headed by `notice` as an XML comment."""
    tree = ET.parse(source)  # comments (the xacro banner) are dropped by the parser
    root = tree.getroot()
    for el in list(root):
        if el.tag in DROP_TOP:
            root.remove(el)
        elif el.tag == "link":
            for sub in list(el):
                if sub.tag in DROP_IN_LINK:
                    el.remove(sub)
    for el in root.iter():  # whitespace from the removed elements
        el.tail = None
        if len(el):
            el.text = None
    ET.indent(tree, space="  ")
    body = io.StringIO()
    tree.write(body, encoding="unicode", xml_declaration=False)
    text = notice.strip().replace("--", "- -")
    return f'<?xml version="1.0" encoding="utf-8"?>\n<!--\n{text}\n-->\n{body.getvalue()}\n'


def licence_text(robots: Path) -> str:
    erd_licence = None
    import importlib.metadata as md
    dist = md.distribution("example-robot-data")
    for f in dist.files or []:
        if f.name == "LICENSE" and "dist-info" in str(f):
            erd_licence = Path(dist.locate_file(f)).read_text()
    if erd_licence is None:
        sys.exit("example-robot-data's LICENSE was not found in its dist-info")
    apache = (robots / MODELS["panda"]["licence_file"]).read_text()
    return f"""\
Licences of the robot models in this directory
==============================================

panda.urdf and ur5.urdf are inertia-only copies (visual, collision, material, gazebo and
transmission elements removed; no value changed) of URDFs from example-robot-data
{ERD_VERSION}, made by rac's scripts/make_robot_models.py. two_link.urdf is rac's own
(BSD-3-Clause, see the repository's LICENSE).

- panda.urdf: from franka_description (https://github.com/frankaemika/franka_ros),
  Apache License 2.0 (text below, as shipped in example-robot-data's
  robots/panda_description/LICENSE).
- ur5.urdf: from ur_description (https://github.com/ros-industrial/universal_robot),
  licence "BSD" as stated by example-robot-data (robots/ur_description/README.md and its
  package.xml); example-robot-data ships no separate licence text for it.
- Both files as packaged by example-robot-data, BSD-2-Clause (text below).

-------------------------------------------------------------------------------
example-robot-data {ERD_VERSION} licence
-------------------------------------------------------------------------------
{erd_licence.strip()}

-------------------------------------------------------------------------------
Apache License 2.0 (panda.urdf)
-------------------------------------------------------------------------------
{apache.rstrip()}
"""


def outputs() -> dict:
    robots = erd_robots_dir()
    files = {}
    for name, spec in MODELS.items():
        files[f"{name}.urdf"] = strip(robots / spec["source"], spec["notice"].format(version=ERD_VERSION))
    files["two_link.urdf"] = TWO_LINK
    files["LICENSE"] = licence_text(robots)
    return files


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="compare with the shipped files instead of writing")
    ap.add_argument("--out", type=Path, default=OUT, help="output directory (default: %(default)s)")
    args = ap.parse_args(argv)
    files = outputs()
    if args.check:
        bad = 0
        for name, text in files.items():
            p = args.out / name
            old = p.read_text() if p.exists() else ""
            if old != text:
                bad += 1
                sys.stdout.writelines(difflib.unified_diff(old.splitlines(True), text.splitlines(True), str(p), "new"))
        return 1 if bad else 0
    os.makedirs(args.out, exist_ok=True)
    for name, text in files.items():
        (args.out / name).write_text(text)
        print(f"wrote {args.out / name}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
