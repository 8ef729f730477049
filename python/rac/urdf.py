"""rac.urdf: a URDF file -> the description of one serial chain (configuration time).

The file is read with the standard library's expat (``xml.parsers.expat``), strictly,
and the kinematic tree is walked with the rules below, producing a
:class:`ChainDescription` in the conventions of ``cpp/include/rac/chain/description.hpp``
(the same as Pinocchio's, so that every number can be cross-checked against
``pinocchio.buildModelFromUrdf``):

* Reading. The file must be well-formed XML (UTF-8 unless its XML declaration names
  another encoding expat knows) whose document element is ``<robot name=...>``.
  Refused, with a ``ValueError`` naming the file and the line (and column): malformed
  XML (a truncated file, a stray ``<``, an empty file, bytes that are not the declared
  encoding), a ``<!DOCTYPE>`` (so no DTD, no entity declarations, no external
  entities; a reference to an undefined entity is malformed XML), an XInclude
  element, an undeclared namespace prefix, a file larger than ``MAX_FILE_BYTES``
  (64 MiB), a comment, attribute value or run of text longer than ``MAX_TEXT_CHARS``
  (2**20 characters), a ``<link>`` or ``<joint>`` without ``name``, a joint without
  ``type``, ``<parent link>`` or ``<child link>``, a ``<mimic>`` without ``joint``, a
  non-numeric attribute rac reads, an ``xyz``/``rpy`` that is not 3 numbers. Nothing
  is recovered: the file loads whole or not at all. Elements rac does not read
  (visuals, collisions, materials, transmissions, ``<gazebo>``, other namespaces) are
  checked for well-formedness and ignored. Only the first ``<origin>``, ``<axis>``,
  ``<limit>``, ``<dynamics>``, ``<mimic>`` of a joint and the first ``<inertial>`` of
  a link (and its first ``<origin>``, ``<mass>``, ``<inertia>``) are read. Defaults:
  ``<origin>`` xyz and rpy 0; ``<axis>`` (1, 0, 0); an ``<inertia>`` attribute left
  out is 1 for a moment, 0 for a product; ``<mass>`` without value 0; a link without
  ``<inertial>`` (or without ``<mass>``) has no mass. ``rpy`` is the rotation
  Rz(yaw) Ry(pitch) Rx(roll). These are the rules of yourdfpy (rac's parser up to
  0.2.0), with its float operations: a file it read without recovering gives the same
  description to the bit.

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
  movable joint on a branch, a non-finite ``<origin>`` (naming the joint), a joint
  placement, tip offset or ``<inertial>`` origin farther than ``MAX_LENGTH`` (1e3 m) or a gravity larger than
  ``MAX_GRAVITY`` (1e3 m/s^2) (non-physical magnitudes that overflow M and g), a negative
  or non-finite mass, a rotational inertia about the centre of mass that is not
  symmetric positive semi-definite or breaks the triangle inequality (I_a + I_b >= I_c
  of the principal moments) by more than ``INERTIA_TOLERANCE`` (5 %) of its largest
  moment, a link with zero mass but a non-zero inertia, a locked value that is not a
  real number (``True`` included: a TypeError), outside the joint's limits, or that
  puts a mimic joint following it outside that joint's limits, limits with lower > upper, negative velocity,
  effort, damping or friction, and a joint count outside 1..7 (the sizes the
  bindings instantiate). A URDF link of mass exactly zero and inertia exactly zero
  (a pure frame, such as ``panda_link8`` or ``tool0``) is allowed where it is merged
  into a body that has mass; a moving link whose merged body has no mass is rejected
  (``SerialChain`` needs m > 0 per link; Pinocchio would accept it). A point mass
  (zero rotational inertia) is allowed; whether the assembled mass matrix is
  positive definite is checked by :class:`rac.Arm`.
* Near-physical inertias. Makers' URDFs are often slightly off: a link whose principal
  moments break the triangle inequality by at most ``INERTIA_TOLERANCE`` (5 %) of the
  largest moment (Pinocchio loads such files) is loaded as given, with an
  :class:`InertiaWarning` naming the link and the margin, the same sentence in
  ``ChainDescription.notes``, and ``ChainDescription.inertia_tolerance`` set so that
  the C++ model accepts it (``rac::ChainDescription::inertia_tolerance``; 0, strict, by
  default for C++ users). With ``fix_inertia=True`` such a link gets the nearest
  physical inertia instead: its principal moments (I_1, I_2, I_3), I_3 the largest,
  projected onto the plane I_1 + I_2 = I_3 (each of I_1, I_2 raised and I_3 lowered by
  v / 3, v = I_3 - I_1 - I_2: the closest point in the Frobenius norm), the principal
  axes, the mass and the centre of mass kept; the note then states the change.
* Cost. The tree walk (loop check, path, merged bodies) is linear in the number of
  links and uses no recursion: thousands of fixed joints in a row (in the chain or
  below ``tip_link``) load.
* Defaults, reported in ``ChainDescription.notes`` (not as warnings): a missing or
  zero effort or velocity limit is +inf; a continuous joint has position limits
  -inf..+inf; missing ``<dynamics>`` damping/friction are 0.
"""

from __future__ import annotations

import math
import os
import warnings
from dataclasses import dataclass, field
from typing import Dict, List, Mapping, Optional, Sequence

import numpy as np

__all__ = ["JointDescription", "ChainDescription", "load_urdf", "MAX_DOF", "MIN_DOF", "INERTIA_TOLERANCE",
           "InertiaWarning", "nearest_physical_inertia", "MAX_LENGTH", "MAX_GRAVITY", "check_magnitudes"]

MIN_DOF = 1
MAX_DOF = 12  # rac::kMaxJoints (cpp/include/rac/joint_count.hpp): one binding for 1 to 12 joints

#: Largest violation of the triangle inequality of a link's principal moments that is loaded
#: (with an InertiaWarning), as a fraction of the largest moment; more is refused.
INERTIA_TOLERANCE = 0.05

#: Largest translation a joint placement (the folded ``<origin>`` between two moving joints),
#: the tip offset or a link's ``<inertial>`` origin may have [m] (each axis for the last):
#: beyond it a number is a typo or an overflow, not an arm.
MAX_LENGTH = 1e3
#: Largest gravitational acceleration accepted [m/s^2] (about 100 g).
MAX_GRAVITY = 1e3


def check_magnitudes(description, where: str = "ChainDescription") -> None:
    """ValueError naming the field when a description (a :class:`ChainDescription` or its
    dict) has a joint placement or tip translation longer than ``MAX_LENGTH`` or a gravity
    larger than ``MAX_GRAVITY`` (non-physical magnitudes that overflow M and g). Entries
    that are not numbers, or not finite, are left to the description's own check."""
    d = description.to_dict() if isinstance(description, ChainDescription) else description

    def norm(x, size):
        try:
            a = np.asarray(x, dtype=float)
        except (TypeError, ValueError):
            return None
        if a.shape == (4, 4) and size == 4:
            a = a[:3, 3]
        elif a.shape != (3,):
            return None
        with np.errstate(over="ignore", invalid="ignore"):
            n = float(np.max(np.abs(a))) if a.size else 0.0
        return n if math.isfinite(n) else None  # NaN/inf: the description's own "must be finite"

    try:
        joints = list(d.get("joints", ()))
    except TypeError:
        joints = []
    for i, j in enumerate(joints):
        if not isinstance(j, Mapping):
            continue
        n = norm(j.get("placement"), 4)
        if n is not None and not n <= MAX_LENGTH:
            raise ValueError(f"{where}.joints[{i}] (joint '{j.get('name')}').placement: a translation of {n:.6g} m, "
                             f"beyond rac.urdf.MAX_LENGTH ({MAX_LENGTH:g} m)")
    n = norm(d.get("tip"), 4)
    if n is not None and not n <= MAX_LENGTH:
        raise ValueError(f"{where}.tip: a translation of {n:.6g} m, beyond rac.urdf.MAX_LENGTH ({MAX_LENGTH:g} m)")
    n = norm(d.get("gravity"), 3)
    if n is not None and not n <= MAX_GRAVITY:
        raise ValueError(f"{where}.gravity: {n:.6g} m/s^2, beyond rac.urdf.MAX_GRAVITY ({MAX_GRAVITY:g} m/s^2)")


class InertiaWarning(RuntimeWarning):
    """A link's inertia breaks the triangle inequality by a little (at most
    ``INERTIA_TOLERANCE``): loaded as given, or corrected with ``fix_inertia=True``."""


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
    inertia_tolerance: float = 0.0  # triangle-inequality slack the C++ model accepts (module docstring)

    @property
    def dof(self) -> int:
        return len(self.joints)

    def to_dict(self) -> dict:
        """The plain dict ``rac._core.SerialChain`` is built from."""
        return {
            "name": self.name, "base_link": self.base_link, "tip_link": self.tip_link,
            "joints": [j.to_dict() for j in self.joints], "tip": np.array(self.tip, dtype=float),
            "gravity": np.array(self.gravity, dtype=float), "inertia_tolerance": float(self.inertia_tolerance),
        }


# ---------------------------------------------------------------------------------------
# Small rigid-body helpers (4x4 homogeneous transforms, numpy).

_I3, _I4 = np.eye(3), np.eye(4)
_I3.setflags(write=False)
_I4.setflags(write=False)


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
    I = R @ I_c @ R.T + mass * (np.dot(c, c) * _I3 - np.outer(c, c))
    h = mass * c
    return np.array([mass, h[0], h[1], h[2], I[0, 0], I[0, 1], I[1, 1], I[0, 2], I[1, 2], I[2, 2]])


def nearest_physical_inertia(I_c) -> np.ndarray:
    """The rotational inertia nearest to the symmetric positive semi-definite (3, 3) `I_c`
    (Frobenius norm) whose principal moments obey the triangle inequality, with the same
    principal axes: the largest moment lowered and the two others raised by a third of
    the violation each (module docstring). `I_c` itself when it obeys it."""
    I_c = np.asarray(I_c, dtype=float)
    eig, V = np.linalg.eigh(0.5 * (I_c + I_c.T))
    v = eig[2] - eig[0] - eig[1]
    if not v > 0.0:
        return I_c.copy()
    eig = eig + (v / 3.0) * np.array([1.0, 1.0, -1.0])
    out = (V * eig) @ V.T
    return 0.5 * (out + out.T)


def _check_link_inertia(link, fix: bool = False) -> tuple:
    """(mass, com 4x4, I_c 3x3, note or None) of a link, validated; ValueError naming the link.
    A triangle inequality broken by at most INERTIA_TOLERANCE of the largest moment gives a
    note (and, with `fix`, the nearest physical inertia)."""
    inertial = link.inertial
    if inertial is None:
        return 0.0, np.eye(4), np.zeros((3, 3)), None
    mass = 0.0 if inertial.mass is None else float(inertial.mass)
    com = np.eye(4) if inertial.origin is None else np.asarray(inertial.origin, dtype=float)
    I_c = np.zeros((3, 3)) if inertial.inertia is None else np.asarray(inertial.inertia, dtype=float)
    where = f"link '{link.name}'"
    if not math.isfinite(mass) or mass < 0.0:
        raise ValueError(f"{where}: mass must be finite and >= 0 (got {mass})")
    if not (np.all(np.isfinite(I_c)) and np.all(np.isfinite(com))):
        raise ValueError(f"{where}: <inertial> has a non-finite entry")
    reach = float(np.abs(com[:3, 3]).max())
    if not reach <= MAX_LENGTH:
        raise ValueError(f"{where}: <inertial> origin {reach:.6g} m from the link frame, beyond rac.urdf.MAX_LENGTH "
                         f"({MAX_LENGTH:g} m)")
    if mass == 0.0:
        if np.any(I_c != 0.0):
            raise ValueError(f"{where}: mass is 0 but the rotational inertia is not (a massless link "
                             "must have zero inertia)")
        return mass, com, I_c, None
    eig = np.linalg.eigvalsh(I_c)
    scale = max(float(np.abs(eig).max()), 1e-300)
    tol = 1e-12 * scale
    if eig[0] < -tol:
        raise ValueError(f"{where}: rotational inertia is not positive semi-definite "
                         f"(principal moments {eig.tolist()})")
    if eig[0] + eig[1] >= eig[2] - tol:
        return mass, com, I_c, None
    margin = (eig[2] - eig[0] - eig[1]) / eig[2]
    text = (f"{where}: principal moments {eig.tolist()} break the triangle inequality I1 + I2 >= I3 by "
            f"{100 * margin:.3g} % of I3")
    if margin > INERTIA_TOLERANCE:
        raise ValueError(f"{text}, more than the {100 * INERTIA_TOLERANCE:g} % rac.urdf.INERTIA_TOLERANCE "
                         "accepts: not a physical body")
    if not fix:
        return mass, com, I_c, (f"{text} (at most {100 * INERTIA_TOLERANCE:g} % is accepted): loaded as given; "
                                "fix_inertia=True loads the nearest physical inertia")
    fixed = nearest_physical_inertia(I_c)
    new = np.linalg.eigvalsh(fixed)
    return mass, com, fixed, (f"{text}: fix_inertia=True replaced them by the nearest physical moments "
                              f"{new.tolist()} (principal axes, mass and centre of mass kept; change "
                              f"{np.linalg.norm(fixed - I_c):.3g} kg m^2, Frobenius)")


def _float_or(value, default: float) -> float:
    return default if value is None else float(value)


# ---------------------------------------------------------------------------------------
# The XML reader: the standard library's expat, strict, no DTD. Only the elements rac
# reads are kept (robot > link > inertial > origin/mass/inertia, robot > joint >
# parent/child/origin/axis/limit/dynamics/mimic); every other element is checked for
# well-formedness and dropped. The numbers are converted with the operations yourdfpy
# (the former parser) used, so that every description is the same to the bit.

#: Largest URDF file read [bytes]; a 20 000-link chain with inertias is about 5 MB.
MAX_FILE_BYTES = 64 * 2**20
#: Longest comment, attribute value or run of character data [characters].
MAX_TEXT_CHARS = 2**20

_PIECE = 2**20  # bytes handed to expat at a time
_MARKUP = ((b"<!--", "comment"), (b"<![CDATA[", "CDATA section"), (b"<?", "processing instruction"),
           (b"<!", "declaration"), (b"<", "tag"))
_XINCLUDE = ("http://www.w3.org/2001/XInclude", "http://www.w3.org/2003/XInclude")
_KEEP = {  # parent tag -> the child tags read (None: the document, whose element must be <robot>)
    None: ("robot",),
    "robot": ("link", "joint"),
    "link": ("inertial",),
    "inertial": ("origin", "mass", "inertia"),
    "joint": ("parent", "child", "origin", "axis", "limit", "dynamics", "mimic"),
}


class _Element:
    __slots__ = ("tag", "attrib", "line", "children")

    def __init__(self, tag: str, attrib: dict, line: int):
        self.tag, self.attrib, self.line, self.children = tag, attrib, line, []

    def find(self, tag: str):
        """The first child element `tag` (the one yourdfpy read), or None."""
        for c in self.children:
            if c.tag == tag:
                return c
        return None

    def get(self, key: str, default=None):
        return self.attrib.get(key, default)


def _name(tag: str) -> str:
    """expat's "uri}local" as ElementTree spells it, "{uri}local"."""
    return "{" + tag if "}" in tag else tag


class _Refused(Exception):
    def __init__(self, line: int, column: int, reason: str):
        super().__init__(reason)
        self.line, self.column, self.reason = line, column, reason


def _parse_xml(path: str) -> _Element:
    """The document element of the file, kept elements only; ValueError naming the file
    and the line for anything that is not well-formed, DTD-free, namespace-valid XML."""
    from xml.parsers import expat  # the standard library's (pyexpat); imported here: `import rac` stays light

    with open(path, "rb") as f:
        too_big = os.fstat(f.fileno()).st_size > MAX_FILE_BYTES
        data = b"" if too_big else f.read(MAX_FILE_BYTES + 1)
    if too_big or len(data) > MAX_FILE_BYTES:
        raise ValueError(f"{path}: not a readable URDF: larger than {MAX_FILE_BYTES} bytes (rac.urdf.MAX_FILE_BYTES)")
    p = expat.ParserCreate(namespace_separator="}")  # "{uri}tag" is spelled "uri}tag"
    p.buffer_text = True
    p.SetParamEntityParsing(expat.XML_PARAM_ENTITY_PARSING_NEVER)
    document = _Element(None, {}, 0)
    stack: List[Optional[_Element]] = [document]  # None: inside an element that is not kept
    text = [0]  # characters of the current run of character data
    keep, new_element, limit = _KEEP, _Element, MAX_TEXT_CHARS

    def refuse(reason: str):
        raise _Refused(p.CurrentLineNumber, p.CurrentColumnNumber + 1, reason)

    def start(tag, attrib):
        text[0] = 0
        if "}" in tag and tag.partition("}")[0] in _XINCLUDE:
            refuse(f"XInclude (<{_name(tag)}>) is refused: a URDF is one file")
        if attrib and max(map(len, attrib.values())) > limit:
            k = max(attrib, key=lambda k: len(attrib[k]))
            refuse(f"attribute '{_name(k)}' of <{_name(tag)}> has more than {limit} characters")
        parent = stack[-1]
        if parent is not None:
            if tag in keep[parent.tag]:
                el = new_element(tag, attrib, p.CurrentLineNumber)
                parent.children.append(el)
                stack.append(el)
                return
            if parent is document:
                refuse(f"the document element is <{_name(tag)}>, not <robot>")
        stack.append(None)

    def end(tag):
        text[0] = 0
        stack.pop()

    def characters(data):
        text[0] += len(data)
        if text[0] > limit:
            refuse(f"more than {limit} characters of text in a row")

    def comment(data):
        if len(data) > limit:
            refuse(f"a comment of more than {limit} characters")

    def doctype(name, *_):
        refuse(f"a DOCTYPE declaration (<!DOCTYPE {name} ...>) is refused: no DTD, no entity declarations")

    def entity(name, *_):
        refuse(f"an entity declaration ('{name}') is refused")

    def external(*_):
        refuse("an external entity reference is refused")

    p.StartElementHandler, p.EndElementHandler = start, end
    p.CharacterDataHandler, p.CommentHandler = characters, comment
    p.StartDoctypeDeclHandler, p.EntityDeclHandler = doctype, entity
    p.UnparsedEntityDeclHandler = p.NotationDeclHandler = entity
    p.ExternalEntityRefHandler = external
    try:
        # In pieces: a piece of markup still unfinished after 4 * MAX_TEXT_CHARS bytes (at
        # least MAX_TEXT_CHARS characters in any encoding) is refused before it is complete.
        for i in range(0, len(data), _PIECE):
            p.Parse(data[i:i + _PIECE], False)
            at = p.CurrentByteIndex
            if at >= 0 and min(i + _PIECE, len(data)) - at > 4 * limit:
                kind = next((k for m, k in _MARKUP if data.startswith(m, at)), "piece of markup")
                refuse(f"a {kind} of more than {limit} characters")
        p.Parse(b"", True)
    except _Refused as e:
        raise ValueError(f"{path}: line {e.line}, column {e.column}: not a readable URDF: {e.reason}") from None
    except expat.ExpatError as e:
        raise ValueError(f"{path}: line {e.lineno}, column {e.offset + 1}: not a readable URDF: malformed XML "
                         f"({expat.ErrorString(e.code)})") from None
    except LookupError as e:  # an XML declaration naming an encoding Python does not know
        raise ValueError(f"{path}: line 1: not a readable URDF: its XML declaration names an unknown encoding "
                         f"({e})") from None
    return document.children[0]


class _Bad(Exception):
    """An attribute rac cannot read; raised with the element, turned into a ValueError."""

    def __init__(self, el: _Element, reason: str):
        super().__init__(reason)
        self.el, self.reason = el, reason


def _required(el: _Element, key: str) -> str:
    v = el.get(key)
    if v is None:
        raise _Bad(el, f"<{el.tag}> has no '{key}' attribute")
    return v


def _float_attr(el: _Element, key: str, default=None):
    """float(attribute), or `default` when absent (yourdfpy's _str2float)."""
    v = el.get(key, default)
    if v is None:
        return None
    try:
        return float(v)
    except ValueError:
        raise _Bad(el, f"<{el.tag} {key}=\"{v}\">: not a number") from None


def _vector3(el: _Element, key: str, default: str) -> np.ndarray:
    v = el.get(key, default)
    try:
        a = np.array(list(map(float, v.split())))
    except ValueError:
        raise _Bad(el, f"<{el.tag} {key}=\"{v}\">: not 3 numbers") from None
    if a.shape != (3,):
        raise _Bad(el, f"<{el.tag} {key}=\"{v}\">: {a.size} numbers, not 3")
    return a


def _euler_sxyz(ai, aj, ak) -> np.ndarray:
    """4x4 rotation of static-axes roll ai, pitch aj, yaw ak (R = Rz(ak) Ry(aj) Rx(ai)), with
    the float operations of trimesh.transformations.euler_matrix(ai, aj, ak, 'sxyz')."""
    si, sj, sk = np.sin(ai), np.sin(aj), np.sin(ak)
    ci, cj, ck = np.cos(ai), np.cos(aj), np.cos(ak)
    cc, cs = ci * ck, ci * sk
    sc, ss = si * ck, si * sk
    M = _I4.copy()
    M[0, 0] = cj * ck
    M[0, 1] = sj * sc - cs
    M[0, 2] = sj * cc + ss
    M[1, 0] = cj * sk
    M[1, 1] = sj * ss + cc
    M[1, 2] = sj * cs - sc
    M[2, 0] = -sj
    M[2, 1] = cj * si
    M[2, 2] = cj * ci
    return M


def _origin(el: Optional[_Element]) -> Optional[np.ndarray]:
    """4x4 pose of <origin xyz rpy> (None when absent), as trimesh.transformations.compose_matrix
    (translate=xyz, angles=rpy) forms it."""
    if el is None:
        return None
    xyz = _vector3(el, "xyz", "0 0 0")
    rpy = _vector3(el, "rpy", "0 0 0")
    if not (np.all(np.isfinite(xyz)) and np.all(np.isfinite(rpy))):
        return np.full((4, 4), math.nan)  # refused by the caller, which names the joint or link
    T = _I4.copy()
    T[:3, 3] = xyz[:3]
    M = np.dot(_I4, T)
    M = np.dot(M, _euler_sxyz(rpy[0], rpy[1], rpy[2]))
    M /= M[3, 3]
    return M


class _Inertial:
    __slots__ = ("origin", "mass", "inertia")

    def __init__(self, el: _Element):
        self.origin = _origin(el.find("origin"))
        m = el.find("mass")
        self.mass = None if m is None else _float_attr(m, "value", 0.0)
        x = el.find("inertia")
        self.inertia = None
        if x is not None:  # a missing moment is 1, a missing product 0 (yourdfpy's defaults)
            g = x.attrib.get
            xx, yy, zz = g("ixx", 1.0), g("iyy", 1.0), g("izz", 1.0)
            xy, xz, yz = g("ixy", 0.0), g("ixz", 0.0), g("iyz", 0.0)
            try:
                self.inertia = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]], dtype=np.float64)
            except ValueError:
                for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"):
                    _float_attr(x, k)  # names the non-number
                raise _Bad(x, "<inertia>: not six numbers") from None


class _Link:
    __slots__ = ("name", "line", "inertial")

    def __init__(self, el: _Element):
        self.name, self.line = _required(el, "name"), el.line
        i = el.find("inertial")
        self.inertial = None if i is None else _Inertial(i)


class _Limit:
    __slots__ = ("lower", "upper", "velocity", "effort")

    def __init__(self, el: _Element):
        self.lower, self.upper = _float_attr(el, "lower"), _float_attr(el, "upper")
        self.velocity, self.effort = _float_attr(el, "velocity"), _float_attr(el, "effort")


class _Dynamics:
    __slots__ = ("damping", "friction")

    def __init__(self, el: _Element):
        self.damping, self.friction = _float_attr(el, "damping"), _float_attr(el, "friction")


class _Mimic:
    __slots__ = ("joint", "multiplier", "offset")

    def __init__(self, el: _Element):
        self.joint = _required(el, "joint")
        self.multiplier, self.offset = _float_attr(el, "multiplier", 1.0), _float_attr(el, "offset", 0.0)


class _Joint:
    __slots__ = ("name", "line", "type", "parent", "child", "origin", "axis", "limit", "dynamics", "mimic")

    def __init__(self, el: _Element):
        self.name, self.line = _required(el, "name"), el.line
        self.type = _required(el, "type")
        for role in ("parent", "child"):
            r = el.find(role)
            if r is None:
                raise _Bad(el, f"joint '{self.name}' has no <{role}>")
            setattr(self, role, _required(r, "link"))
        o = el.find("origin")
        self.origin = _origin(o)
        if self.origin is not None and not np.all(np.isfinite(self.origin)):
            raise _Bad(o, f"joint '{self.name}': <origin xyz=\"{o.get('xyz', '0 0 0')}\" "
                          f"rpy=\"{o.get('rpy', '0 0 0')}\"> is not finite")
        a = el.find("axis")
        self.axis = np.array([1.0, 0, 0]) if a is None else _vector3(a, "xyz", "1 0 0")
        sub = {t: el.find(t) for t in ("limit", "dynamics", "mimic")}
        self.limit = None if sub["limit"] is None else _Limit(sub["limit"])
        self.dynamics = None if sub["dynamics"] is None else _Dynamics(sub["dynamics"])
        self.mimic = None if sub["mimic"] is None else _Mimic(sub["mimic"])


class _Robot:
    __slots__ = ("name", "links", "joints")

    def __init__(self, path: str):
        root = _parse_xml(path)
        try:
            self.name = _required(root, "name")
            self.links = [_Link(e) for e in root.children if e.tag == "link"]
            self.joints = [_Joint(e) for e in root.children if e.tag == "joint"]
        except _Bad as e:
            raise ValueError(f"{path}: line {e.el.line}: not a readable URDF: {e.reason}") from None


# ---------------------------------------------------------------------------------------


def load_urdf(path, base_link: str, tip_link: str, locked_joints: Optional[Mapping[str, float]] = None,
              gravity: Sequence[float] = (0.0, 0.0, -9.81), fix_inertia: bool = False) -> ChainDescription:
    """Read the serial chain from `base_link` to `tip_link` of the URDF at `path`.

    locked_joints: {joint name: position [rad or m]} of movable joints to treat as fixed
    (inside the chain or on a branch). gravity: the gravitational acceleration in the
    frame of `base_link` [m/s^2]. fix_inertia: give a link whose inertia breaks the
    triangle inequality by at most ``INERTIA_TOLERANCE`` the nearest physical inertia
    instead of loading it as given (either way an :class:`InertiaWarning` and a note).
    Returns a :class:`ChainDescription`; raises ValueError naming the offending element
    (module docstring), TypeError for locked_joints that is not a mapping or a locked
    value that is not a real number, FileNotFoundError for a missing file.
    """
    try:
        path = os.fspath(path)
    except TypeError:
        raise TypeError(f"path must be a str or os.PathLike naming a URDF file (got {type(path).__name__} "
                        f"{path!r})") from None
    if os.path.isdir(path):
        raise ValueError(f"path: '{path}' is a folder, not a URDF file")
    if not os.path.isfile(path):
        raise FileNotFoundError(f"URDF file not found: {path}")
    robot = _Robot(path)
    g = np.asarray(gravity) if not isinstance(gravity, (str, bytes)) else None
    if g is None or g.dtype.kind not in "fiu":
        raise TypeError(f"gravity must be 3 real numbers [m/s^2] (got {gravity!r})")
    g = g.astype(float)
    if g.shape != (3,) or not np.all(np.isfinite(g)):
        raise ValueError(f"gravity must be 3 finite numbers (got {gravity!r})")
    if not np.max(np.abs(g)) <= MAX_GRAVITY:
        raise ValueError(f"gravity: {np.max(np.abs(g)):.6g} m/s^2, beyond rac.urdf.MAX_GRAVITY ({MAX_GRAVITY:g} m/s^2)")
    locked = _locked_mapping(locked_joints)

    # --- the tree: names, references, one parent per link, no cycle ---------------------
    links: Dict[str, object] = {}
    for link in robot.links:
        if link.name in links:
            raise ValueError(f"link '{link.name}' is defined twice (lines {links[link.name].line} and {link.line})")
        links[link.name] = link
    joints: Dict[str, object] = {}
    parent_joint: Dict[str, object] = {}
    children: Dict[str, list] = {name: [] for name in links}
    for j in robot.joints:
        if j.name in joints:
            raise ValueError(f"joint '{j.name}' is defined twice (lines {joints[j.name].line} and {j.line})")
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
    # A cycle of parent pointers (every link has at most one parent): walk up from each link
    # until a link already known to reach a root; each link is walked over once.
    reaches_root = set()
    for start in links:
        walk, on_walk, ln = [], set(), start
        while ln in parent_joint and ln not in reaches_root:
            if ln in on_walk:
                raise ValueError(f"kinematic loop through link '{ln}' (joint '{parent_joint[ln].name}')")
            walk.append(ln)
            on_walk.add(ln)
            ln = parent_joint[ln].parent
        reaches_root.update(walk)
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
        if isinstance(value, (bool, np.bool_)):
            raise TypeError(f"locked_joints['{name}'] must be a position in rad or m, not a bool (got {value!r})")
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
            value = mult * locked[j.mimic.joint] + off
            lo, hi = limits_of(j)
            if not math.isfinite(value) or not (lo <= value <= hi):
                raise ValueError(f"locked_joints['{j.mimic.joint}'] = {locked[j.mimic.joint]} puts mimic joint "
                                 f"'{j.name}' ({mult:g} x + {off:g}) at {value}, outside its limits [{lo}, {hi}]")
            locked[j.name] = value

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
    inertia_notes: Dict[str, str] = {}  # link -> note of a near-physical inertia (each link once)

    # --- bodies rigidly attached to each moving link --------------------------------------
    def collect(link_name: str) -> np.ndarray:
        """The parameters, in the frame of `link_name`, of that link and of everything rigidly
        attached below it, stopping at the next moving joint of the chain. Depth first, children
        in file order, on an explicit stack (a branch may be thousands of links deep)."""
        acc = np.zeros(10)
        stack = [(link_name, np.eye(4))]  # (link, its pose in the frame of link_name) or (joint, parent's pose)
        while stack:
            item, T = stack.pop()
            if isinstance(item, str):
                mass, com, I_c, note = _check_link_inertia(links[item], fix_inertia)
                if note is not None:
                    inertia_notes.setdefault(item, note)
                if mass != 0.0:
                    acc = acc + _link_parameters(T, mass, com, I_c)
                stack.extend((cj, T) for cj in reversed(children[item]))
                continue
            cj = item
            if cj.name in moving_names:
                continue
            if cj.type == "fixed" or cj.name in locked:
                stack.append((cj.child, T @ fold(cj)))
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
        with np.errstate(over="ignore", invalid="ignore"):
            reach = float(np.max(np.abs(placement[:3, 3])))
        if not reach <= MAX_LENGTH:
            raise ValueError(f"joint '{j.name}': its <origin> (with the fixed joints before it) puts it {reach:.6g} m "
                             f"from the previous moving joint, beyond rac.urdf.MAX_LENGTH ({MAX_LENGTH:g} m)")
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
        inertia = collect(j.child)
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
    with np.errstate(over="ignore", invalid="ignore"):
        reach = float(np.max(np.abs(tip[:3, 3])))
    if not reach <= MAX_LENGTH:
        raise ValueError(f"tip_link '{tip_link}': its <origin>s put it {reach:.6g} m from the last moving joint, "
                         f"beyond rac.urdf.MAX_LENGTH ({MAX_LENGTH:g} m)")
    off_path = [name for name in locked if name not in on_path]
    if off_path:
        below_first = {moving[0].child}  # the links below the first moving joint
        stack = [moving[0].child]
        while stack:
            for cj in children[stack.pop()]:
                below_first.add(cj.child)
                stack.append(cj.child)
        for name in off_path:
            if joints[name].parent not in below_first:
                notes.append(f"locked joint '{name}' moves no body of the chain (it hangs on the base)")
    for note in inertia_notes.values():
        warnings.warn(f"{path}: {note}", InertiaWarning, stacklevel=3)
    notes.extend(inertia_notes.values())
    kept = bool(inertia_notes) and not fix_inertia  # near-physical links loaded as given
    return ChainDescription(name=robot.name, base_link=base_link, tip_link=tip_link, joints=descs, tip=tip,
                            gravity=g, notes=notes, inertia_tolerance=INERTIA_TOLERANCE if kept else 0.0)


def _locked_mapping(locked_joints) -> Dict[str, object]:
    """{name: value} of `locked_joints` (None: none); TypeError for anything but a mapping
    (a list of names, or one name, would otherwise be read pair by pair, character by character)."""
    if locked_joints is None:
        return {}
    if not isinstance(locked_joints, Mapping):
        raise TypeError(f"locked_joints must be a mapping {{joint name: position}}, e.g. {{'j2': 0.0}} (got "
                        f"{type(locked_joints).__name__} {locked_joints!r})")
    for k in locked_joints:
        if not isinstance(k, str):
            raise TypeError(f"locked_joints: joint names must be strings (got {k!r})")
    return dict(locked_joints)

