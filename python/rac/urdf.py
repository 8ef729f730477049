"""rac.urdf: a URDF file -> the description of one serial chain (configuration time).

The URDF is parsed by yourdfpy (a maintained parser); this module only walks the
kinematic tree and applies the rules below, producing a :class:`ChainDescription`
in the conventions of ``cpp/include/rac/chain/description.hpp`` (the same as
Pinocchio's, so that every number can be cross-checked against
``pinocchio.buildModelFromUrdf``):

* Frames. Joint i's frame F_i is the frame of its URDF child link. ``placement`` is
  the 4x4 pose of F_i in F_{i-1} at q_i = 0 (F_0 = the frame of ``base_link``) with
  every fixed joint, and every locked joint at its given value, in between folded
  in. ``axis`` is the unit joint axis in F_i. ``tip`` is the pose of ``tip_link``
  in F_N.
* Joints. Between ``base_link`` and ``tip_link`` only ``revolute``, ``continuous``
  (a revolute joint without position limits) and ``prismatic`` joints move;
  ``fixed`` and locked joints are folded away; ``floating`` and ``planar`` joints,
  mimic joints and zero axes are rejected.
* Bodies. Each moving link's 10 inertial parameters collect every body rigidly
  attached to it: children through fixed joints, through locked joints (at the
  locked value) and side branches, also those hanging below ``tip_link`` (a hand,
  locked fingers). A movable joint on such a branch must be locked (a mimic joint
  whose master is locked follows it). What hangs on the base (``base_link`` and
  everything rigidly attached to it before the first moving joint, or above it)
  is the fixed base and carries no parameters.
* Parameters, per link, in Pinocchio's ``Inertia::toDynamicParameters`` order about
  the origin of F_i: ``[m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz]``
  with ``I = I_c + m S(c)^T S(c)``.
* Validation (``ValueError`` naming the element): a link defined twice, a joint
  naming a missing link, a link with two parent joints or a cycle (a kinematic
  loop), ``base_link``/``tip_link`` missing or ``tip_link`` not below
  ``base_link``, a floating/planar/mimic/zero-axis joint in the chain, an unlocked
  movable joint on a branch, a negative or non-finite mass, a rotational inertia
  about the centre of mass that is not symmetric positive semi-definite or breaks
  the triangle inequality (I_a + I_b >= I_c of the principal moments), a link with
  zero mass but a non-zero inertia, limits with lower > upper, negative velocity,
  effort, damping or friction, and a joint count outside 1..7 (the sizes the
  bindings instantiate). A URDF link of mass exactly zero and inertia exactly zero
  (a pure frame, such as ``panda_link8`` or ``tool0``) is allowed where it is merged
  into a body that has mass; a moving link whose merged body has no mass is rejected
  (``SerialChain`` needs m > 0 per link; Pinocchio would accept it). A point mass
  (zero rotational inertia) is allowed; whether the assembled mass matrix is
  positive definite is checked by :class:`rac.Arm`.
* Defaults, reported in ``ChainDescription.notes`` (not as warnings): a missing or
  zero effort or velocity limit is +inf; a continuous joint has position limits
  -inf..+inf; missing ``<dynamics>`` damping/friction are 0.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from typing import Dict, List, Mapping, Optional, Sequence

import numpy as np

__all__ = ["JointDescription", "ChainDescription", "load_urdf", "MAX_DOF", "MIN_DOF"]

MIN_DOF = 1
MAX_DOF = 7  # the joint counts python/src/bind_chain.cpp instantiates

_MOVABLE = ("revolute", "continuous", "prismatic")
_KNOWN = _MOVABLE + ("fixed", "floating", "planar")


@dataclass
class JointDescription:
    """One moving joint and the link it carries (units: m, rad, kg, s, N)."""

    name: str
    link: str
    type: str  # "revolute" or "prismatic"
    placement: np.ndarray  # (4, 4) pose of F_i in F_{i-1} at q_i = 0
    axis: np.ndarray  # (3,) unit axis in F_i
    inertia: np.ndarray  # (10,) [m, m c, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz] about F_i's origin
    lower: float = -math.inf  # [rad or m]
    upper: float = math.inf
    velocity: float = math.inf  # [rad/s or m/s]
    effort: float = math.inf  # [N m or N]
    damping: float = 0.0  # viscous friction [N m s/rad or N s/m]
    friction: float = 0.0  # Coulomb friction [N m or N]

    def to_dict(self) -> dict:
        return {
            "name": self.name, "link": self.link, "type": self.type,
            "placement": np.array(self.placement, dtype=float), "axis": np.array(self.axis, dtype=float),
            "inertia": np.array(self.inertia, dtype=float), "lower": float(self.lower), "upper": float(self.upper),
            "velocity": float(self.velocity), "effort": float(self.effort), "damping": float(self.damping),
            "friction": float(self.friction),
        }


@dataclass
class ChainDescription:
    """A serial chain from the base frame to the tip frame (see the module docstring)."""

    name: str
    base_link: str
    tip_link: str
    joints: List[JointDescription]
    tip: np.ndarray = field(default_factory=lambda: np.eye(4))  # (4, 4) tip frame in F_N
    gravity: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, -9.81]))  # [m/s^2], base frame
    notes: List[str] = field(default_factory=list)  # defaults the loader used

    @property
    def dof(self) -> int:
        return len(self.joints)

    def to_dict(self) -> dict:
        """The plain dict ``rac._core.SerialChain`` is built from."""
        return {
            "name": self.name, "base_link": self.base_link, "tip_link": self.tip_link,
            "joints": [j.to_dict() for j in self.joints], "tip": np.array(self.tip, dtype=float),
            "gravity": np.array(self.gravity, dtype=float),
        }


# ---------------------------------------------------------------------------------------
# Small rigid-body helpers (4x4 homogeneous transforms, numpy).


def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rotation matrix about the unit `axis` by `angle` (Rodrigues)."""
    x, y, z = axis
    c, s = math.cos(angle), math.sin(angle)
    C = 1.0 - c
    return np.array([
        [c + x * x * C, x * y * C - z * s, x * z * C + y * s],
        [y * x * C + z * s, c + y * y * C, y * z * C - x * s],
        [z * x * C - y * s, z * y * C + x * s, c + z * z * C],
    ])


def _motion(kind: str, axis: np.ndarray, value: float) -> np.ndarray:
    """The joint's own motion at position `value` (4x4), kind revolute/continuous/prismatic."""
    T = np.eye(4)
    if value == 0.0:
        return T
    if kind == "prismatic":
        T[:3, 3] = axis * value
    else:
        T[:3, :3] = _rotation(axis, value)
    return T


def _link_parameters(T: np.ndarray, mass: float, com: np.ndarray, I_c: np.ndarray) -> np.ndarray:
    """10 parameters about the origin of frame F of a body whose link frame has pose T in F,
    whose centre-of-mass frame has pose `com` in the link frame and whose rotational inertia
    about the centre of mass, in that frame, is I_c."""
    R = T[:3, :3] @ com[:3, :3]
    c = T[:3, :3] @ com[:3, 3] + T[:3, 3]
    I = R @ I_c @ R.T + mass * (np.dot(c, c) * np.eye(3) - np.outer(c, c))
    h = mass * c
    return np.array([mass, h[0], h[1], h[2], I[0, 0], I[0, 1], I[1, 1], I[0, 2], I[1, 2], I[2, 2]])


def _check_link_inertia(link) -> tuple:
    """(mass, com 4x4, I_c 3x3) of a yourdfpy Link, validated; ValueError naming the link."""
    inertial = link.inertial
    if inertial is None:
        return 0.0, np.eye(4), np.zeros((3, 3))
    mass = 0.0 if inertial.mass is None else float(inertial.mass)
    com = np.eye(4) if inertial.origin is None else np.asarray(inertial.origin, dtype=float)
    I_c = np.zeros((3, 3)) if inertial.inertia is None else np.asarray(inertial.inertia, dtype=float)
    where = f"link '{link.name}'"
    if not math.isfinite(mass) or mass < 0.0:
        raise ValueError(f"{where}: mass must be finite and >= 0 (got {mass})")
    if not (np.all(np.isfinite(I_c)) and np.all(np.isfinite(com))):
        raise ValueError(f"{where}: <inertial> has a non-finite entry")
    if mass == 0.0:
        if np.any(I_c != 0.0):
            raise ValueError(f"{where}: mass is 0 but the rotational inertia is not (a massless link "
                             "must have zero inertia)")
        return mass, com, I_c
    eig = np.linalg.eigvalsh(I_c)
    scale = max(float(np.abs(eig).max()), 1e-300)
    tol = 1e-12 * scale
    if eig[0] < -tol:
        raise ValueError(f"{where}: rotational inertia is not positive semi-definite "
                         f"(principal moments {eig.tolist()})")
    if eig[0] + eig[1] < eig[2] - tol:
        raise ValueError(f"{where}: rotational inertia breaks the triangle inequality "
                         f"I1 + I2 >= I3 (principal moments {eig.tolist()}): not a physical body")
    return mass, com, I_c


def _float_or(value, default: float) -> float:
    return default if value is None else float(value)


# ---------------------------------------------------------------------------------------


def load_urdf(path, base_link: str, tip_link: str, locked_joints: Optional[Mapping[str, float]] = None,
              gravity: Sequence[float] = (0.0, 0.0, -9.81)) -> ChainDescription:
    """Read the serial chain from `base_link` to `tip_link` of the URDF at `path`.

    locked_joints: {joint name: position [rad or m]} of movable joints to treat as fixed
    (inside the chain or on a branch). gravity: the gravitational acceleration in the
    frame of `base_link` [m/s^2]. Returns a :class:`ChainDescription`; raises ValueError
    naming the offending element (module docstring), FileNotFoundError for a missing file.
    """
    import yourdfpy  # a runtime dependency; imported here so that `import rac` stays light

    path = os.fspath(path)
    if not os.path.isfile(path):
        raise FileNotFoundError(f"URDF file not found: {path}")
    try:
        urdf = yourdfpy.URDF.load(path, build_scene_graph=False, build_collision_scene_graph=False,
                                  load_meshes=False, load_collision_meshes=False)
    except (KeyError, AttributeError, TypeError, ValueError) as e:
        raise ValueError(f"{path}: not a readable URDF ({type(e).__name__}: {e})") from e
    robot = urdf.robot
    g = np.asarray(gravity, dtype=float)
    if g.shape != (3,) or not np.all(np.isfinite(g)):
        raise ValueError(f"gravity must be 3 finite numbers (got {gravity!r})")
    locked: Dict[str, float] = {} if locked_joints is None else {str(k): v for k, v in dict(locked_joints).items()}

    # --- the tree: names, references, one parent per link, no cycle ---------------------
    links: Dict[str, object] = {}
    for link in robot.links:
        if link.name in links:
            raise ValueError(f"link '{link.name}' is defined twice")
        links[link.name] = link
    joints: Dict[str, object] = {}
    parent_joint: Dict[str, object] = {}
    children: Dict[str, list] = {name: [] for name in links}
    for j in robot.joints:
        if j.name in joints:
            raise ValueError(f"joint '{j.name}' is defined twice")
        joints[j.name] = j
        if j.type not in _KNOWN:
            raise ValueError(f"joint '{j.name}' has unknown type '{j.type}'")
        for role, ln in (("parent", j.parent), ("child", j.child)):
            if ln not in links:
                raise ValueError(f"joint '{j.name}' names a missing link '{ln}' as its {role}")
        if j.child in parent_joint:
            raise ValueError(f"link '{j.child}' is the child of two joints ('{parent_joint[j.child].name}' and "
                             f"'{j.name}'): a kinematic loop, which a serial chain cannot hold")
        parent_joint[j.child] = j
        children[j.parent].append(j)
    for start in links:  # a cycle of parent pointers (every link has at most one parent)
        seen, ln = set(), start
        while ln in parent_joint:
            if ln in seen:
                raise ValueError(f"kinematic loop through link '{ln}' (joint '{parent_joint[ln].name}')")
            seen.add(ln)
            ln = parent_joint[ln].parent
    for role, ln in (("base_link", base_link), ("tip_link", tip_link)):
        if ln not in links:
            raise ValueError(f"{role} '{ln}' is not a link of robot '{robot.name}'")

    # --- locked joints: validated, mimic joints follow a locked master -------------------
    def limits_of(j):
        lim = j.limit
        lo = -math.inf if (lim is None or lim.lower is None or j.type == "continuous") else float(lim.lower)
        hi = math.inf if (lim is None or lim.upper is None or j.type == "continuous") else float(lim.upper)
        return lo, hi

    for name, value in list(locked.items()):
        if name not in joints:
            raise ValueError(f"locked_joints: robot '{robot.name}' has no joint '{name}'")
        j = joints[name]
        if j.type not in _MOVABLE:
            raise ValueError(f"locked_joints: joint '{name}' is {j.type}; only revolute, continuous and "
                             "prismatic joints can be locked")
        try:
            value = float(value)
        except (TypeError, ValueError):
            raise ValueError(f"locked_joints['{name}'] must be a number (got {value!r})") from None
        lo, hi = limits_of(j)
        if not math.isfinite(value) or not (lo <= value <= hi):
            raise ValueError(f"locked_joints['{name}'] = {value} is outside the joint's limits [{lo}, {hi}]")
        locked[name] = value
    for j in robot.joints:  # mimic joints of locked masters are locked at the mimicked value
        if j.mimic is not None and j.name not in locked and j.mimic.joint in locked and j.type in _MOVABLE:
            mult = _float_or(j.mimic.multiplier, 1.0)
            off = _float_or(j.mimic.offset, 0.0)
            locked[j.name] = mult * locked[j.mimic.joint] + off

    def axis_of(j) -> np.ndarray:
        a = np.asarray(j.axis if j.axis is not None else (1.0, 0.0, 0.0), dtype=float)
        n = float(np.linalg.norm(a)) if np.all(np.isfinite(a)) else 0.0
        if not n > 0.0:
            raise ValueError(f"joint '{j.name}' has a zero or non-finite <axis> {a.tolist()}")
        return a / n

    def origin_of(j) -> np.ndarray:
        return np.eye(4) if j.origin is None else np.asarray(j.origin, dtype=float)

    def fold(j) -> np.ndarray:
        """Transform across a fixed or locked joint (child link frame in parent link frame)."""
        if j.type == "fixed":
            return origin_of(j)
        return origin_of(j) @ _motion(j.type, axis_of(j), locked[j.name])

    # --- the path base_link -> tip_link ---------------------------------------------------
    path_joints = []
    ln = tip_link
    while ln != base_link:
        if ln not in parent_joint:
            raise ValueError(f"tip_link '{tip_link}' is not below base_link '{base_link}' in robot '{robot.name}'")
        j = parent_joint[ln]
        path_joints.append(j)
        ln = j.parent
    path_joints.reverse()
    on_path = {j.name for j in path_joints}
    moving = []
    for j in path_joints:
        if j.type == "fixed" or j.name in locked:
            continue
        if j.type in ("floating", "planar"):
            raise ValueError(f"joint '{j.name}' is {j.type}: only revolute, continuous, prismatic and fixed "
                             f"joints may lie between base_link '{base_link}' and tip_link '{tip_link}'")
        if j.mimic is not None:
            raise ValueError(f"joint '{j.name}' mimics joint '{j.mimic.joint}': mimic joints inside the chain "
                             "are not supported (lock both, or remove the mimic tag)")
        moving.append(j)
    if not (MIN_DOF <= len(moving) <= MAX_DOF):
        names = [j.name for j in moving]
        raise ValueError(f"the chain from '{base_link}' to '{tip_link}' has {len(moving)} moving joints {names}; "
                         f"supported: {MIN_DOF} to {MAX_DOF} (lock joints with locked_joints)")
    moving_names = {j.name for j in moving}

    notes: List[str] = []

    # --- bodies rigidly attached to each moving link --------------------------------------
    def collect(link_name: str, T: np.ndarray, acc: np.ndarray) -> np.ndarray:
        """Adds the parameters (in F) of `link_name` (pose T in F) and of everything rigidly
        attached below it, stopping at the next moving joint of the chain."""
        mass, com, I_c = _check_link_inertia(links[link_name])
        if mass != 0.0:
            acc = acc + _link_parameters(T, mass, com, I_c)
        for cj in children[link_name]:
            if cj.name in moving_names:
                continue
            if cj.type == "fixed" or cj.name in locked:
                acc = collect(cj.child, T @ fold(cj), acc)
            else:
                kind = "mimic " if cj.mimic is not None else ""
                raise ValueError(f"joint '{cj.name}' ({kind}{cj.type}, child of link '{cj.parent}') is movable and "
                                 f"lies on a branch rigidly attached to the chain: lock it with "
                                 f"locked_joints={{'{cj.name}': value}}")
        return acc

    def between(j_from_child: str, until) -> np.ndarray:
        """Transform from the frame of link `j_from_child` to the parent frame of joint `until`
        (None: to tip_link) along the path, across folded joints."""
        T = np.eye(4)
        started = False
        for pj in path_joints:
            if not started:
                started = pj.parent == j_from_child
                if not started:
                    continue
            if until is not None and pj is until:
                return T
            T = T @ fold(pj)
            if until is None and pj.child == tip_link:
                return T
        return T

    descs: List[JointDescription] = []
    prev_link = base_link
    for j in moving:
        placement = (between(prev_link, j) if prev_link != j.parent else np.eye(4)) @ origin_of(j)
        axis = axis_of(j)
        lim = j.limit
        lo, hi = limits_of(j)
        if lo > hi:
            raise ValueError(f"joint '{j.name}': <limit> lower {lo} > upper {hi}")
        if j.type == "continuous":
            notes.append(f"joint '{j.name}' is continuous: position limits -inf..+inf")
        elif lim is None or lim.lower is None or lim.upper is None:
            notes.append(f"joint '{j.name}' ({j.type}) gives no position limits: -inf..+inf")
        vel = None if lim is None else lim.velocity
        eff = None if lim is None else lim.effort
        for what, v in (("velocity", vel), ("effort", eff)):
            if v is not None and (math.isnan(float(v)) or float(v) < 0.0):
                raise ValueError(f"joint '{j.name}': <limit> {what} must be >= 0 (got {v})")
        if vel is None or float(vel) == 0.0:
            notes.append(f"joint '{j.name}' gives no velocity limit: +inf used")
            vel = math.inf
        if eff is None or float(eff) == 0.0:
            notes.append(f"joint '{j.name}' gives no effort limit: +inf used")
            eff = math.inf
        dyn = j.dynamics
        damping = 0.0 if dyn is None else _float_or(dyn.damping, 0.0)
        friction = 0.0 if dyn is None else _float_or(dyn.friction, 0.0)
        for what, v in (("damping", damping), ("friction", friction)):
            if not (math.isfinite(v) and v >= 0.0):
                raise ValueError(f"joint '{j.name}': <dynamics> {what} must be finite and >= 0 (got {v})")
        inertia = collect(j.child, np.eye(4), np.zeros(10))
        if not inertia[0] > 0.0:
            raise ValueError(f"link '{j.child}' (moved by joint '{j.name}') has no mass, counting every body rigidly "
                             "attached to it: a moving link needs mass > 0 (merge a massless link into its "
                             "neighbour with a fixed joint, or give it a mass)")
        descs.append(JointDescription(
            name=j.name, link=j.child, type="prismatic" if j.type == "prismatic" else "revolute",
            placement=placement, axis=axis, inertia=inertia, lower=lo, upper=hi, velocity=float(vel),
            effort=float(eff), damping=damping, friction=friction))
        prev_link = j.child
    tip = between(prev_link, None) if prev_link != tip_link else np.eye(4)
    for name in locked:
        j = joints[name]
        if name not in on_path and not _below(j.parent, moving[0].child, parent_joint):
            notes.append(f"locked joint '{name}' moves no body of the chain (it hangs on the base)")
    return ChainDescription(name=robot.name, base_link=base_link, tip_link=tip_link, joints=descs, tip=tip,
                            gravity=g, notes=notes)


def _below(link: str, ancestor: str, parent_joint) -> bool:
    """True when `link` is `ancestor` or lies below it in the tree."""
    while True:
        if link == ancestor:
            return True
        if link not in parent_joint:
            return False
        link = parent_joint[link].parent
