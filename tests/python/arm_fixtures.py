"""URDFs of arms rac does not ship, written by the tests (no file is vendored).

- ``iiwa_like``: a 7-joint arm with the joint layout of a KUKA LBR iiwa 14 (every axis
  a z axis, +-90 degree frame turns; offsets 0.1575, 0.2025, 0.2045, 0.2155, 0.1845,
  0.2155, 0.081, flange 0.045 m), masses 4, 4, 3, 2.7, 1.7, 1.8, 0.3 kg (about 17.5 kg),
  efforts 320, 320, 176, 176, 110, 40, 40 N m: numbers of the order of the maker's
  published ones, not its data.
- ``ur10_like``: a 6-joint arm with the frames of a UR10 (shoulder 0.1273, upper arm
  0.612, forearm 0.5723, wrists 0.1157 / 0.0922 m), masses 7.8, 12.9, 3.9, 2.0, 2.0,
  0.2 kg, efforts 330, 330, 150, 54, 54, 54 N m.
- ``on_lift``: the iiwa-like arm on a vertical prismatic lift of 0.8 m travel (8 joints).
"""

from __future__ import annotations

import math
from pathlib import Path

HALF_PI = math.pi / 2


def _box_inertia(m, a, b, c):
    return (m * (b * b + c * c) / 12.0, m * (a * a + c * c) / 12.0, m * (a * a + b * b) / 12.0)


def _link(name, mass, com, sides):
    if mass is None:
        return f'  <link name="{name}"/>\n'
    ixx, iyy, izz = _box_inertia(mass, *sides)
    return (f'  <link name="{name}">\n    <inertial>\n      <origin xyz="{com[0]} {com[1]} {com[2]}" rpy="0 0 0"/>\n'
            f'      <mass value="{mass}"/>\n'
            f'      <inertia ixx="{ixx}" ixy="0" ixz="0" iyy="{iyy}" iyz="0" izz="{izz}"/>\n'
            f'    </inertial>\n  </link>\n')


def _joint(name, kind, parent, child, xyz, rpy, axis=(0, 0, 1), lower=None, upper=None, effort=None,
           velocity=2.0, damping=0.0):
    s = f'  <joint name="{name}" type="{kind}">\n    <parent link="{parent}"/>\n    <child link="{child}"/>\n'
    s += f'    <origin xyz="{xyz[0]} {xyz[1]} {xyz[2]}" rpy="{rpy[0]} {rpy[1]} {rpy[2]}"/>\n'
    if kind != "fixed":
        s += f'    <axis xyz="{axis[0]} {axis[1]} {axis[2]}"/>\n'
        s += f'    <limit lower="{lower}" upper="{upper}" effort="{effort}" velocity="{velocity}"/>\n'
        if damping:
            s += f'    <dynamics damping="{damping}"/>\n'
    return s + "  </joint>\n"


def iiwa_like_urdf(lift: bool = False) -> str:
    P = math.pi
    joints = [  # origin xyz, rpy, limit, effort
        ((0, 0, 0.1575), (0, 0, 0), 2.96, 320.0),
        ((0, 0, 0.2025), (HALF_PI, 0, P), 2.09, 320.0),
        ((0, 0.2045, 0), (HALF_PI, 0, P), 2.96, 176.0),
        ((0, 0, 0.2155), (HALF_PI, 0, 0), 2.09, 176.0),
        ((0, 0.1845, 0), (-HALF_PI, P, 0), 2.96, 110.0),
        ((0, 0, 0.2155), (HALF_PI, 0, 0), 2.09, 40.0),
        ((0, 0.081, 0), (-HALF_PI, P, 0), 3.05, 40.0),
    ]
    links = [  # mass, com, box sides
        (4.0, (0, -0.03, 0.12), (0.12, 0.12, 0.3)),
        (4.0, (0.0003, 0.059, 0.042), (0.12, 0.3, 0.12)),
        (3.0, (0, 0.03, 0.13), (0.1, 0.1, 0.3)),
        (2.7, (0, 0.067, 0.034), (0.1, 0.25, 0.1)),
        (1.7, (0.0001, 0.021, 0.076), (0.08, 0.08, 0.22)),
        (1.8, (0, 0.0006, 0.0004), (0.1, 0.1, 0.1)),
        (0.3, (0, 0, 0.02), (0.06, 0.06, 0.04)),
    ]
    s = '<?xml version="1.0"?>\n<robot name="iiwa_like">\n' + _link("world" if lift else "base", None, None, None)
    parent = "base"
    if lift:
        s += _link("carriage", 6.0, (0, 0, 0.05), (0.3, 0.3, 0.1))
        s += _joint("lift", "prismatic", "world", "carriage", (0, 0, 0.3), (0, 0, 0), (0, 0, 1), 0.0, 0.8, 2000.0,
                    0.5)
        s += _link("base", 3.0, (0, 0, 0.05), (0.2, 0.2, 0.1))
        s += _joint("mount", "fixed", "carriage", "base", (0, 0, 0.1), (0, 0, 0))
    else:
        s += ""
    for i, ((xyz, rpy, lim, eff), (m, c, sides)) in enumerate(zip(joints, links), start=1):
        s += _link(f"link{i}", m, c, sides)
        s += _joint(f"joint{i}", "revolute", parent, f"link{i}", xyz, rpy, (0, 0, 1), -lim, lim, eff)
        parent = f"link{i}"
    s += _link("flange", None, None, None)
    s += _joint("flange_joint", "fixed", parent, "flange", (0, 0, 0.045), (0, 0, 0))
    return s + "</robot>\n"


def ur10_like_urdf() -> str:
    P = math.pi
    s = '<?xml version="1.0"?>\n<robot name="ur10_like">\n' + _link("base_link", 4.0, (0, 0, 0.03), (0.15, 0.15, 0.06))
    spec = [  # joint origin xyz, rpy, effort; link mass, com, sides
        ((0, 0, 0.1273), (0, 0, 0), 330.0, 7.778, (0, 0, 0), (0.15, 0.15, 0.15)),
        ((0, 0.220941, 0), (0, HALF_PI, 0), 330.0, 12.93, (0, 0, 0.306), (0.15, 0.15, 0.7)),
        ((0, -0.1719, 0.612), (0, 0, 0), 150.0, 3.87, (0, 0, 0.28615), (0.1, 0.1, 0.6)),
        ((0, 0, 0.5723), (0, HALF_PI, 0), 54.0, 1.96, (0, 0, 0), (0.09, 0.09, 0.12)),
        ((0, 0.1149, 0), (0, 0, 0), 54.0, 1.96, (0, 0, 0), (0.09, 0.09, 0.12)),
        ((0, 0, 0.1157), (0, 0, 0), 54.0, 0.202, (0, 0, 0), (0.08, 0.08, 0.04)),
    ]
    axes = [(0, 0, 1), (0, 1, 0), (0, 1, 0), (0, 1, 0), (0, 0, 1), (0, 1, 0)]
    parent = "base_link"
    names = ["shoulder", "upper_arm", "forearm", "wrist_1", "wrist_2", "wrist_3"]
    for i, ((xyz, rpy, eff, m, c, sides), ax, nm) in enumerate(zip(spec, axes, names), start=1):
        s += _link(f"{nm}_link", m, c, sides)
        s += _joint(f"{nm}_joint", "revolute", parent, f"{nm}_link", xyz, rpy, ax, -2 * P, 2 * P, eff, 2.0)
        parent = f"{nm}_link"
    s += _link("tool0", None, None, None)
    s += _joint("tool0_fixed", "fixed", parent, "tool0", (0, 0.0922, 0), (-HALF_PI, 0, 0))
    return s + "</robot>\n"


def write(tmp: Path, which: str) -> Path:
    text = {"iiwa_like": iiwa_like_urdf(), "ur10_like": ur10_like_urdf(), "on_lift": iiwa_like_urdf(lift=True)}[which]
    p = Path(tmp) / f"{which}.urdf"
    p.write_text(text)
    return p


#: (file, base link, tip link) of each arm.
CHAINS = {"iiwa_like": ("base", "flange"), "ur10_like": ("base_link", "tool0"), "on_lift": ("world", "flange")}
