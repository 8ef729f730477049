"""rac.urdf (URDF -> ChainDescription) against Pinocchio's own URDF parser, and its errors.

Pinocchio (pin) builds its model from the same file; fixed joints are merged into the
parent body by its parser and locked joints by buildReducedModel, which are the rules
rac.urdf follows. Placements, 10-parameter inertias (Inertia.toDynamicParameters), the
tip frame and the joint frames' poses at random q must agree to 1e-13 (the two sides
compose the same transforms in a different order). Every rejected input is a small URDF
written here, and the error must name the element."""

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from rac import urdf as ru

pin = pytest.importorskip("pinocchio")

ROBOTS = Path(ru.__file__).resolve().parent / "data" / "robots"
TOL = 1e-13


# --------------------------------------------------------------------------------------
# Pinocchio side


def pin_model(path, locked=None):
    model = pin.buildModelFromUrdf(str(path))
    locked = dict(locked or {})
    if locked:
        q = pin.neutral(model)
        ids = []
        for name, value in locked.items():
            jid = model.getJointId(name)
            ids.append(jid)
            j = model.joints[jid]
            if j.nq == 2:  # continuous: (cos, sin)
                q[j.idx_q:j.idx_q + 2] = (math.cos(value), math.sin(value))
            else:
                q[j.idx_q] = value
        model = pin.buildReducedModel(model, ids, q)
    return model


def pin_q(model, q):
    """rac's joint positions -> Pinocchio's configuration (continuous joints take cos, sin)."""
    out = []
    for jid in range(1, model.njoints):
        j = model.joints[jid]
        if j.nq == 2:
            out += [math.cos(q[jid - 1]), math.sin(q[jid - 1])]
        else:
            out.append(q[jid - 1])
    return np.array(out)


def chain_fk(desc, q):
    """Pose of every joint frame F_i in the base frame, from the description alone."""
    T = np.eye(4)
    out = []
    for j, qi in zip(desc.joints, q):
        T = T @ j.placement @ ru._motion(j.type, j.axis, qi)
        out.append(T)
    return out


def compare_with_pinocchio(path, base, tip, locked=None, pin_locked=None, n_q=20, seed=0):
    desc = ru.load_urdf(path, base, tip, locked)
    model = pin_model(path, locked if pin_locked is None else pin_locked)
    assert model.njoints - 1 == desc.dof
    for i, j in enumerate(desc.joints, start=1):
        assert model.names[i] == j.name
        np.testing.assert_allclose(j.placement, model.jointPlacements[i].homogeneous, rtol=0, atol=TOL)
        np.testing.assert_allclose(j.inertia, model.inertias[i].toDynamicParameters(), rtol=0,
                                   atol=TOL * max(1.0, np.abs(j.inertia).max()))
    fid = model.getFrameId(tip)
    frame = model.frames[fid]
    assert frame.parentJoint == desc.dof
    np.testing.assert_allclose(desc.tip, frame.placement.homogeneous, rtol=0, atol=TOL)
    data = model.createData()
    rng = np.random.default_rng(seed)
    for _ in range(n_q):
        q = rng.uniform(-3.0, 3.0, desc.dof)
        pin.forwardKinematics(model, data, pin_q(model, q))
        for i, T in enumerate(chain_fk(desc, q), start=1):
            np.testing.assert_allclose(T, data.oMi[i].homogeneous, rtol=0, atol=1e-12)
    return desc, model


# --------------------------------------------------------------------------------------
# The shipped models


def test_panda_matches_pinocchio():
    locked = {"panda_finger_joint1": 0.02, "panda_finger_joint2": 0.02}
    desc, model = compare_with_pinocchio(ROBOTS / "panda.urdf", "panda_link0", "panda_link8", locked)
    assert desc.dof == 7 and desc.notes == []
    np.testing.assert_array_equal([j.lower for j in desc.joints], model.lowerPositionLimit)
    np.testing.assert_array_equal([j.upper for j in desc.joints], model.upperPositionLimit)
    np.testing.assert_array_equal([j.velocity for j in desc.joints], model.velocityLimit)
    np.testing.assert_array_equal([j.effort for j in desc.joints], model.effortLimit)
    np.testing.assert_array_equal([j.damping for j in desc.joints], model.damping)
    np.testing.assert_array_equal([j.friction for j in desc.joints], model.friction)
    # the hand and both fingers are merged into link 7: total mass of the arm's moving links
    assert sum(j.inertia[0] for j in desc.joints) == pytest.approx(
        4.970684 + 0.646926 + 3.228604 + 3.587895 + 1.225946 + 1.666555 + 0.735522 + 0.73 + 2 * 0.015, rel=1e-15)


def test_panda_mimic_finger_follows_its_locked_master():
    # panda_finger_joint2 mimics joint1: locking joint1 locks it at the same opening
    compare_with_pinocchio(ROBOTS / "panda.urdf", "panda_link0", "panda_link8", {"panda_finger_joint1": 0.03},
                           pin_locked={"panda_finger_joint1": 0.03, "panda_finger_joint2": 0.03})


def test_panda_unlocked_finger_is_rejected():
    with pytest.raises(ValueError, match="panda_finger_joint1.*locked_joints"):
        ru.load_urdf(ROBOTS / "panda.urdf", "panda_link0", "panda_link8")


def test_ur5_matches_pinocchio():
    desc, model = compare_with_pinocchio(ROBOTS / "ur5.urdf", "base_link", "tool0")
    assert desc.dof == 6 and desc.notes == []
    np.testing.assert_array_equal([j.effort for j in desc.joints], model.effortLimit)
    np.testing.assert_array_equal([j.lower for j in desc.joints], model.lowerPositionLimit)


def test_two_link_is_the_papers_arm():
    desc, _ = compare_with_pinocchio(ROBOTS / "two_link.urdf", "base", "tip")
    assert desc.dof == 2
    for j in desc.joints:
        assert j.type == "revolute" and np.array_equal(j.axis, [0, 0, 1])
        assert j.lower == -math.inf and j.upper == math.inf and j.effort == math.inf
        # point mass 1 kg at (1, 0, 0) of F_i: m c = (1, 0, 0), I about the origin = diag(0, 1, 1)
        np.testing.assert_array_equal(j.inertia, [1, 1, 0, 0, 0, 0, 1, 0, 0, 1])
    np.testing.assert_array_equal(desc.joints[1].placement[:3, 3], [1, 0, 0])
    np.testing.assert_array_equal(desc.tip[:3, 3], [1, 0, 0])
    assert any("joint1" in n and "effort" in n for n in desc.notes)
    assert any("continuous" in n for n in desc.notes)


def test_urdf_models_are_the_script_output():
    """The shipped files are what scripts/make_robot_models.py writes (when the source is here)."""
    import importlib.util
    root = Path(__file__).resolve().parents[2]
    spec = importlib.util.spec_from_file_location("make_robot_models", root / "scripts" / "make_robot_models.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    try:
        from importlib.metadata import version
        have = version("example-robot-data")
    except Exception:  # noqa: BLE001
        have = None
    if have != mod.ERD_VERSION:
        pytest.skip(f"example-robot-data=={mod.ERD_VERSION} not installed (have {have})")
    for name, text in mod.outputs().items():
        assert (ROBOTS / name).read_text() == text, name
    assert "Apache License" in (ROBOTS / "LICENSE").read_text()
    for name in ("panda.urdf", "ur5.urdf"):
        head = (ROBOTS / name).read_text()[:1500]
        assert "example-robot-data" in head and "licen" in head.lower()
        root = ET.parse(ROBOTS / name).getroot()
        assert not [el.tag for el in root.iter() if el.tag in ("visual", "collision", "gazebo", "transmission")]


# --------------------------------------------------------------------------------------
# Random trees: fixed joints, side branches, locked joints, bodies below the tip


def _origin(rng):
    xyz = rng.uniform(-0.5, 0.5, 3)
    rpy = rng.uniform(-math.pi, math.pi, 3)
    return f'<origin xyz="{xyz[0]:.17g} {xyz[1]:.17g} {xyz[2]:.17g}" rpy="{rpy[0]:.17g} {rpy[1]:.17g} {rpy[2]:.17g}"/>'


def _inertial(rng, mass=None):
    m = rng.uniform(0.2, 3.0) if mass is None else mass
    if m == 0.0:
        return ""
    A = rng.normal(size=(3, 3))
    Q, _ = np.linalg.qr(A)
    d = rng.uniform(0.01, 0.1, 3)
    d[2] = rng.uniform(abs(d[0] - d[1]) + 1e-3, d[0] + d[1])  # triangle inequality
    I = Q @ np.diag(d) @ Q.T
    return (f'<inertial>{_origin(rng)}<mass value="{m:.17g}"/><inertia ixx="{I[0,0]:.17g}" ixy="{I[0,1]:.17g}" '
            f'ixz="{I[0,2]:.17g}" iyy="{I[1,1]:.17g}" iyz="{I[1,2]:.17g}" izz="{I[2,2]:.17g}"/></inertial>')


def _axis(rng):
    if rng.uniform() < 0.5:
        a = np.zeros(3)
        a[rng.integers(3)] = rng.choice([-1.0, 1.0])
    else:
        a = rng.normal(size=3)
    return f'<axis xyz="{a[0]:.17g} {a[1]:.17g} {a[2]:.17g}"/>'


def random_tree(rng, n_moving):
    """A URDF whose chain root -> tip has n_moving moving joints, with fixed and locked joints
    between them, side branches (fixed, locked revolute/prismatic) and bodies below the tip."""
    links, joints, locked = ["root"], [], {}
    counter = [0]

    def new_link(mass=None):
        counter[0] += 1
        name = f"l{counter[0]}"
        links.append(f'<link name="{name}">{_inertial(rng, mass)}</link>')
        return name

    def joint(kind, parent, child, extra=""):
        name = f"j{len(joints) + 1}"
        lim = ""
        if kind in ("revolute", "prismatic"):
            lim = '<limit lower="-3.1" upper="3.1" effort="10" velocity="2"/>'
        joints.append(f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
                      f'{_origin(rng)}{_axis(rng) if kind != "fixed" else ""}{lim}{extra}</joint>')
        return name

    def branch(parent, depth=0):
        kind = rng.choice(["fixed", "revolute", "prismatic"])
        child = new_link()
        name = joint(kind, parent, child)
        if kind != "fixed":
            locked[name] = float(rng.uniform(-1.0, 1.0))
        if depth < 1 and rng.uniform() < 0.5:
            branch(child, depth + 1)

    links[0] = '<link name="root"/>'
    branch("root")  # hangs on the base: carries no parameters
    parent = "root"
    for i in range(n_moving):
        for _ in range(rng.integers(0, 2)):  # fixed or locked joints before the moving one
            kind = rng.choice(["fixed", "revolute"])
            child = new_link(mass=0.0 if rng.uniform() < 0.3 else None)
            name = joint(kind, parent, child)
            if kind == "revolute":
                locked[name] = float(rng.uniform(-1.0, 1.0))
            parent = child
        kind = rng.choice(["revolute", "revolute", "continuous", "prismatic"])
        child = new_link()
        joint(kind, parent, child)
        parent = child
        for _ in range(rng.integers(0, 2)):
            branch(parent)
    tip = new_link(mass=0.0)
    joint("fixed", parent, tip)
    branch(tip)  # a body below the tip (a tool)
    xml = '<?xml version="1.0"?><robot name="random">' + "".join(links) + "".join(joints) + "</robot>"
    return xml, tip, locked


@pytest.mark.parametrize("seed", range(12))
def test_random_trees_match_pinocchio(tmp_path, seed):
    rng = np.random.default_rng(100 + seed)
    n = 1 + seed % 7
    xml, tip, locked = random_tree(rng, n)
    path = tmp_path / "random.urdf"
    path.write_text(xml)
    desc, _ = compare_with_pinocchio(path, "root", tip, locked, n_q=5, seed=seed)
    assert desc.dof == n


# --------------------------------------------------------------------------------------
# Errors: one broken URDF per rule; the message names the element

LINK = '<link name="{0}"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>'


def rev(name, parent, child, extra=""):
    return (f'<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/>'
            f'<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="5" velocity="1"/>{extra}</joint>')


def write(tmp_path, body, name="robot"):
    p = tmp_path / f"{name}.urdf"
    p.write_text(f'<?xml version="1.0"?><robot name="{name}">{body}</robot>')
    return p


def two_link(link2=None, joint2=None, extra=""):
    return (LINK.format("base") + LINK.format("a") + (link2 or LINK.format("b")) + rev("ja", "base", "a")
            + (joint2 or rev("jb", "a", "b")) + extra)


def test_good_reference_loads(tmp_path):
    d = ru.load_urdf(write(tmp_path, two_link()), "base", "b")
    assert d.dof == 2 and [j.name for j in d.joints] == ["ja", "jb"] and d.notes == []


# (URDF body, base_link, tip_link, locked_joints, regex the message must match); also used by
# test_urdf_cpp.py for the C++ loader.
BAD_CASES = [
    (two_link(extra=rev("jloop", "base", "b")), "base", "b", None, "link 'b' is the child of two joints"),
    (LINK.format("a") + LINK.format("b") + rev("j1", "a", "b") + rev("j2", "b", "a"), "a", "b", None,
     "kinematic loop through link"),
    (two_link(joint2=rev("jb", "a", "ghost")), "base", "b", None, "joint 'jb' names a missing link 'ghost'"),
    (two_link(), "nowhere", "b", None, "base_link 'nowhere' is not a link"),
    (two_link(), "base", "nowhere", None, "tip_link 'nowhere' is not a link"),
    (two_link(), "b", "base", None, "tip_link 'base' is not below base_link 'b'"),
    (two_link(joint2='<joint name="jb" type="floating"><parent link="a"/><child link="b"/></joint>'),
     "base", "b", None, "joint 'jb' is floating"),
    (two_link(joint2='<joint name="jb" type="planar"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>'
                     '</joint>'), "base", "b", None, "joint 'jb' is planar"),
    (two_link(joint2='<joint name="jb" type="spherical"><parent link="a"/><child link="b"/></joint>'),
     "base", "b", None, "joint 'jb' has unknown type 'spherical'"),
    (two_link(joint2=rev("jb", "a", "b", '<mimic joint="ja"/>')), "base", "b", None, "joint 'jb' mimics joint 'ja'"),
    (two_link(joint2=rev("jb", "a", "b").replace('<axis xyz="0 0 1"/>', '<axis xyz="0 0 0"/>')), "base", "b",
     None, "joint 'jb' has a zero"),
    (two_link(extra=LINK.format("side") + rev("jside", "a", "side")), "base", "b", None,
     "joint 'jside' .*branch.*lock it"),
    (two_link(link2='<link name="b"><inertial><mass value="-1"/><inertia ixx="0.1" iyy="0.1" izz="0.1"/>'
                    '</inertial></link>'), "base", "b", None, "link 'b': mass must be finite and >= 0"),
    (two_link(link2='<link name="b"><inertial><mass value="0"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" '
                    'ixz="0" iyz="0"/></inertial></link>'), "base", "b", None, "link 'b': mass is 0 but"),
    (two_link(link2='<link name="b"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="-0.1" ixy="0" '
                    'ixz="0" iyz="0"/></inertial></link>'), "base", "b", None, "link 'b'.*not positive semi-definite"),
    (two_link(link2='<link name="b"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.3" ixy="0" '
                    'ixz="0" iyz="0"/></inertial></link>'), "base", "b", None, "link 'b'.*triangle inequality"),
    (two_link(extra=LINK.format("side") + '<joint name="jf" type="fixed"><parent link="b"/><child link="side"/>'
              '</joint>').replace('<link name="side"><inertial><mass value="1"/>',
                                  '<link name="side"><inertial><mass value="nan"/>'), "base", "b", None,
     "link 'side': mass"),
    (two_link(link2='<link name="b"><inertial><origin xyz="1e308 0 0"/><mass value="1"/><inertia ixx="0.1" '
                    'iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>'), "base", "b", None,
     "link 'b': <inertial> origin .*m from the link frame, beyond"),
    (two_link(joint2=rev("jb", "a", "b").replace('lower="-1"', 'lower="2"')), "base", "b", None,
     "joint 'jb': <limit> lower 2(.0)? > upper 1"),
    (two_link(joint2=rev("jb", "a", "b").replace('effort="5"', 'effort="-5"')), "base", "b", None,
     "joint 'jb': <limit> effort must be >= 0"),
    (two_link(joint2=rev("jb", "a", "b", '<dynamics damping="-0.1"/>')), "base", "b", None,
     "joint 'jb': <dynamics> damping"),
    (two_link(), "base", "base", None, "has 0 moving joints"),
    (two_link(), "base", "b", {"ja": 0.1, "jb": 0.2}, "has 0 moving joints"),
    (two_link(), "base", "b", {"jz": 0.1}, "locked_joints: robot 'robot' has no joint 'jz'"),
    (two_link(), "base", "b", {"jb": 2.0}, r"locked_joints\['jb'\] = 2(.0)? is outside"),
    (two_link(), "base", "b", {"jb": "open"}, r"locked_joints\['jb'\] must be a number"),
    (two_link(extra='<link name="t"/><joint name="jt" type="fixed"><parent link="b"/><child link="t"/></joint>'),
     "base", "t", {"jt": 0.0}, "locked_joints: joint 'jt' is fixed"),
    (two_link() + LINK.format("a"), "base", "b", None, "link 'a' is defined twice"),
    (two_link() + rev("ja", "a", "b"), "base", "b", None, "joint 'ja' is defined twice"),
]


@pytest.mark.parametrize("body, base, tip, locked, match", BAD_CASES)
def test_bad_urdf_names_the_element(tmp_path, body, base, tip, locked, match):
    with pytest.raises(ValueError, match=match):
        ru.load_urdf(write(tmp_path, body), base, tip, locked)


def test_too_many_joints(tmp_path):
    n = ru.MAX_DOF + 1
    body = "".join(LINK.format(f"l{i}") for i in range(n + 1))
    body += "".join(rev(f"j{i}", f"l{i}", f"l{i + 1}") for i in range(n))
    p = write(tmp_path, body)
    with pytest.raises(ValueError, match=f"has {n} moving joints .*supported: 1 to {ru.MAX_DOF}"):
        ru.load_urdf(p, "l0", f"l{n}")
    d = ru.load_urdf(p, "l0", f"l{n}", {"j0": 0.5})  # locking one makes it loadable
    assert d.dof == ru.MAX_DOF


def test_missing_file_and_unreadable_file(tmp_path):
    with pytest.raises(FileNotFoundError):
        ru.load_urdf(tmp_path / "none.urdf", "a", "b")
    p = tmp_path / "bad.urdf"
    p.write_text('<?xml version="1.0"?><robot name="r"><joint name="j" type="fixed"></joint></robot>')
    with pytest.raises(ValueError, match="not a readable URDF"):
        ru.load_urdf(p, "a", "b")


def test_bad_gravity(tmp_path):
    with pytest.raises(ValueError, match="gravity"):
        ru.load_urdf(write(tmp_path, two_link()), "base", "b", gravity=(0, 0))


def test_defaults_are_reported_in_notes(tmp_path):
    j2 = ('<joint name="jb" type="continuous"><parent link="a"/><child link="b"/><axis xyz="0 1 0"/></joint>')
    j1 = rev("ja", "base", "a").replace(' effort="5"', "")
    d = ru.load_urdf(write(tmp_path, two_link(joint2=j2).replace(rev("ja", "base", "a"), j1)), "base", "b")
    a, b = d.joints
    assert a.effort == math.inf and a.velocity == 1.0 and (a.lower, a.upper) == (-1.0, 1.0)
    assert b.effort == math.inf and b.velocity == math.inf and (b.lower, b.upper) == (-math.inf, math.inf)
    assert b.damping == 0.0 and b.friction == 0.0
    text = "\n".join(d.notes)
    assert "joint 'ja' gives no effort limit: +inf" in text
    assert "joint 'jb' is continuous" in text and "joint 'jb' gives no velocity limit" in text


def test_massless_frames_merge_and_point_masses_are_allowed(tmp_path):
    point = '<link name="b"><inertial><origin xyz="1 0 0"/><mass value="2"/><inertia ixx="0" iyy="0" izz="0" ' \
            'ixy="0" ixz="0" iyz="0"/></inertial></link>'
    frame = '<link name="f"/><joint name="jf" type="fixed"><parent link="b"/><child link="f"/></joint>'
    d = ru.load_urdf(write(tmp_path, two_link(link2=point, extra=frame)), "base", "f")
    np.testing.assert_array_equal(d.joints[1].inertia, [2, 2, 0, 0, 0, 0, 2, 0, 0, 2])
    # a moving link whose merged body has no mass is rejected
    body = two_link().replace(LINK.format("a"), '<link name="a"/>')
    with pytest.raises(ValueError, match="link 'a' \\(moved by joint 'ja'\\) has no mass"):
        ru.load_urdf(write(tmp_path, body), "base", "b")


def test_locked_joint_on_the_base_is_noted(tmp_path):
    body = two_link(extra=LINK.format("cam") + rev("jcam", "base", "cam"))
    d = ru.load_urdf(write(tmp_path, body), "base", "b")  # a movable joint on the base: not part of the chain
    assert d.dof == 2
    d = ru.load_urdf(write(tmp_path, body), "base", "b", {"jcam": 0.5})
    assert any("jcam" in n and "base" in n for n in d.notes)


# --------------------------------------------------------------------------------------
# Reading: strict XML (expat), refused with the file and the line


GOOD = ('<?xml version="1.0"?>\n<robot name="robot">\n' + "\n".join(
    [LINK.format("base"), LINK.format("a"), LINK.format("b"), rev("ja", "base", "a"), rev("jb", "a", "b")])
    + "\n</robot>\n")


def _bad_file(tmp_path, data: bytes):
    p = tmp_path / "bad.urdf"
    p.write_bytes(data)
    return p


def _line_of(text: str, needle: str) -> int:
    return text[:text.index(needle)].count("\n") + 1


# (name, file bytes, line the message must name, regex the message must match)
MALFORMED = [
    ("empty", b"", 1, "malformed XML .*no element found"),
    ("truncated inside a link", GOOD[:GOOD.index('<link name="b">') + 40].encode(), 5, "malformed XML"),
    ("a stray <", GOOD.replace('<link name="a">', '<link name="a"> < ').encode(), 4, "malformed XML"),
    ("an unclosed element", GOOD.replace("</robot>", "").encode(), 9, "malformed XML .*no element found"),
    ("not UTF-8", GOOD.replace('name="b"', 'name="b\xe9\xff"').encode("latin-1"), 5, "malformed XML"),
    ("binary", b"\x00\x01\x02<robot>", 1, "malformed XML"),
    ("an undefined entity", GOOD.replace('name="a">', 'name="&a;">').encode(), 4,
     "malformed XML .*undefined entity"),
    ("a DOCTYPE", GOOD.replace("<robot", '<!DOCTYPE robot [<!ENTITY a "aaaa">]>\n<robot').encode(), 2,
     "DOCTYPE declaration .* refused"),
    ("entity expansion", ('<?xml version="1.0"?>\n<!DOCTYPE lolz [<!ENTITY lol "lol">'
                          '<!ENTITY lol2 "&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;">]>\n'
                          '<robot name="&lol2;"/>').encode(), 2, "DOCTYPE declaration .* refused"),
    ("an external entity", ('<?xml version="1.0"?>\n<!DOCTYPE robot [<!ENTITY x SYSTEM "file:///etc/passwd">]>'
                            '\n<robot name="&x;"/>').encode(), 2, "DOCTYPE declaration .* refused"),
    ("an external DTD", b'<?xml version="1.0"?>\n<!DOCTYPE robot SYSTEM "robot.dtd">\n<robot name="r"/>', 2,
     "DOCTYPE declaration .* refused"),
    ("XInclude", GOOD.replace('<robot name="robot">', '<robot name="robot" '
                              'xmlns:xi="http://www.w3.org/2001/XInclude">\n<xi:include href="arm.urdf"/>').encode(),
     3, "XInclude .* refused"),
    ("an undeclared prefix", GOOD.replace("</robot>", "<xacro:include filename='arm.xacro'/></robot>").encode(),
     8, "malformed XML .*unbound prefix"),
    ("not a robot", b'<?xml version="1.0"?>\n\n<sdf name="r"/>', 3, "document element is <sdf>, not <robot>"),
    ("a robot without name", GOOD.replace(' name="robot"', "").encode(), 2, "<robot> has no 'name'"),
    ("a link without name", GOOD.replace('<link name="a">', "<link>").encode(), 4, "<link> has no 'name'"),
    ("a joint without type", GOOD.replace('name="jb" type="revolute"', 'name="jb"').encode(), 7,
     "<joint> has no 'type'"),
    ("a joint without child", GOOD.replace('<child link="b"/>', "").encode(), 7, "joint 'jb' has no <child>"),
    ("a child without link", GOOD.replace('<child link="b"/>', "<child/>").encode(), 7, "<child> has no 'link'"),
    ("a non-numeric mass", GOOD.replace('<mass value="1"/>', '<mass value="one"/>', 1).encode(), 3,
     '<mass value="one">: not a number'),
    ("a non-numeric limit", GOOD.replace('effort="5"', 'effort="5 N m"', 1).encode(), 6,
     '<limit effort="5 N m">: not a number'),
    ("a two-number xyz", GOOD.replace('<axis xyz="0 0 1"/>', '<origin xyz="0 1"/><axis xyz="0 0 1"/>', 1).encode(),
     6, '<origin xyz="0 1">: 2 numbers, not 3'),
    ("a four-number axis", GOOD.replace('<axis xyz="0 0 1"/>', '<axis xyz="0 0 1 0"/>', 1).encode(), 6,
     '<axis xyz="0 0 1 0">: 4 numbers, not 3'),
]


@pytest.mark.parametrize("what, data, line, match", MALFORMED, ids=[m[0] for m in MALFORMED])
def test_malformed_file_is_refused_with_its_line(tmp_path, what, data, line, match):
    p = _bad_file(tmp_path, data)
    with pytest.raises(ValueError, match=match) as e:
        ru.load_urdf(p, "base", "b")
    msg = str(e.value)
    assert msg.startswith(f"{p}: line {line}"), msg
    assert "not a readable URDF" in msg


def test_good_file_of_the_malformed_cases_loads(tmp_path):
    # the files above differ from this one by the fault alone
    d = ru.load_urdf(_bad_file(tmp_path, GOOD.encode()), "base", "b")
    assert d.dof == 2 and d.notes == []


def test_truncated_shipped_robot_is_refused(tmp_path):
    """A file cut anywhere (here: inside each link in turn) is refused, never loaded with
    the links after the cut missing."""
    text = (ROBOTS / "ur5.urdf").read_text()
    starts = [i for i in range(len(text)) if text.startswith("<link ", i)]
    assert len(starts) > 5
    for i in starts:
        cut = text[:i + 20]
        with pytest.raises(ValueError, match=rf"line {cut.count(chr(10)) + 1}, column \d+: not a readable URDF"):
            ru.load_urdf(_bad_file(tmp_path, cut.encode()), "base_link", "tool0")


def test_oversized_text_is_refused_with_its_line(tmp_path):
    big = "x" * (50 * 2**20)  # a 50 MB comment
    data = GOOD.replace('<link name="a">', f'<!--{big}-->\n<link name="a">').encode()
    with pytest.raises(ValueError, match=r"line 4, column 1: not a readable URDF: a comment of more than 1048576 "):
        ru.load_urdf(_bad_file(tmp_path, data), "base", "b")
    data = GOOD.replace('<link name="a">', f'<!--{"x" * (ru.MAX_TEXT_CHARS + 1)}-->\n<link name="a">')
    with pytest.raises(ValueError, match=r"line 4, column 1: not a readable URDF: a comment of more than 1048576 "):
        ru.load_urdf(_bad_file(tmp_path, data.encode()), "base", "b")
    data = GOOD.replace('<robot name="robot">', f'<robot name="robot" note="{"y" * (ru.MAX_TEXT_CHARS + 1)}">')
    with pytest.raises(ValueError, match="line 2.*attribute 'note' of <robot> has more than 1048576 characters"):
        ru.load_urdf(_bad_file(tmp_path, data.encode()), "base", "b")
    data = GOOD.replace('<robot name="robot">', f'<robot name="robot" note="{"y" * (50 * 2**20)}">')
    with pytest.raises(ValueError, match="line 2, column 1: not a readable URDF: a tag of more than 1048576 characters"):
        ru.load_urdf(_bad_file(tmp_path, data.encode()), "base", "b")
    data = GOOD.replace('<link name="a">', '<link name="a">' + "z" * (ru.MAX_TEXT_CHARS + 1))
    with pytest.raises(ValueError, match="line 4.*characters of text in a row"):
        ru.load_urdf(_bad_file(tmp_path, data.encode()), "base", "b")
    p = tmp_path / "huge.urdf"
    with open(p, "wb") as f:
        f.truncate(ru.MAX_FILE_BYTES + 1)
    with pytest.raises(ValueError, match=f"{p}: not a readable URDF: larger than {ru.MAX_FILE_BYTES} bytes"):
        ru.load_urdf(p, "base", "b")


def test_what_rac_does_not_read_is_ignored(tmp_path):
    """Comments, processing instructions, CDATA, other namespaces and elements rac does not
    read (visuals, materials, <gazebo>, a second <origin>) leave the description as it is."""
    ref = ru.load_urdf(_bad_file(tmp_path, GOOD.encode()), "base", "b")
    text = (GOOD.replace('<robot name="robot">', '<robot name="robot" xmlns:xacro="http://www.ros.org/wiki/xacro">'
                         '<!-- a comment --><?pi data?><material name="m"><color rgba="1 0 0 1"/></material>'
                         '<gazebo reference="a"><mu1>0.2</mu1><![CDATA[ <not parsed> ]]></gazebo>'
                         '<xacro:property name="p" value="1"/>')
            .replace('<axis xyz="0 0 1"/>', '<origin xyz="0 0 0"/><axis xyz="0 0 1"/><origin xyz="5 5 5"/>'
                     '<axis xyz="1 0 0"/>', 1)
            .replace('</joint>', '<limit lower="-9" upper="9" effort="9" velocity="9"/></joint>', 1)
            .replace('<inertial>', '<visual><geometry><mesh filename="package://x.stl"/></geometry></visual>'
                                   '<inertial>', 1))
    text = text.replace('<?xml version="1.0"?>', '<?xml version="1.0" encoding="ISO-8859-1"?>')
    d = ru.load_urdf(_bad_file(tmp_path, text.encode("latin-1")), "base", "b")
    for a, b in zip(d.joints, ref.joints):
        for k, v in a.to_dict().items():
            np.testing.assert_array_equal(v, b.to_dict()[k])


def test_origin_rpy_is_rz_ry_rx(tmp_path):
    """rpy (roll, pitch, yaw) about the fixed axes: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = 0.3, -0.7, 1.9
    joint = rev("jb", "a", "b").replace('<axis', f'<origin xyz="0.1 -0.2 0.3" rpy="{r} {p} {y}"/><axis')
    d = ru.load_urdf(write(tmp_path, two_link(joint2=joint)), "base", "b")
    Rx = ru._rotation(np.array([1.0, 0, 0]), r)
    Ry = ru._rotation(np.array([0, 1.0, 0]), p)
    Rz = ru._rotation(np.array([0, 0, 1.0]), y)
    np.testing.assert_allclose(d.joints[1].placement[:3, :3], Rz @ Ry @ Rx, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(d.joints[1].placement[:3, 3], [0.1, -0.2, 0.3])
    np.testing.assert_array_equal(d.joints[1].placement[3], [0, 0, 0, 1])


# --------------------------------------------------------------------------------------
# The graph walk is linear and iterative: long chains, deep branches, long cycles

FRAME = '<link name="{0}"><inertial><mass value="0.5"/><inertia ixx="0.01" iyy="0.01" izz="0.01"/></inertial></link>'


def fixed(name, parent, child):
    return (f'<joint name="{name}" type="fixed"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="0.001 0 0" rpy="0 0 0.001"/></joint>')


def test_long_fixed_chain_loads_in_linear_time(tmp_path):
    """base -ja-> a, then 20 000 fixed joints: the tip is the last link; every body merges into a."""
    import time
    n = 20000
    body = LINK.format("base") + LINK.format("a") + rev("ja", "base", "a")
    body += "".join(FRAME.format(f"f{i}") for i in range(n))
    body += fixed("x0", "a", "f0") + "".join(fixed(f"x{i}", f"f{i - 1}", f"f{i}") for i in range(1, n))
    p = write(tmp_path, body)
    t = time.process_time()
    d = ru.load_urdf(p, "base", f"f{n - 1}")
    cpu = time.process_time() - t
    assert d.dof == 1 and d.joints[0].inertia[0] == pytest.approx(1.0 + 0.5 * n, rel=1e-12)
    np.testing.assert_allclose(d.tip[:3, :3], ru._rotation(np.array([0, 0, 1.0]), 0.001 * n), atol=1e-9)
    # about 3 s of CPU on a loaded 2-core machine; rac 0.2.0 spent 100 s (45 s of CPU) in
    # its quadratic loop check, then its recursive walk overflowed the stack
    assert cpu < 15.0, cpu


def test_deep_tool_below_the_tip_loads(tmp_path):
    """5 000 fixed links hanging below tip_link (a deep tool) merge into the last moving link."""
    n = 5000
    body = two_link() + "".join(FRAME.format(f"f{i}") for i in range(n))
    body += fixed("x0", "b", "f0") + "".join(fixed(f"x{i}", f"f{i - 1}", f"f{i}") for i in range(1, n))
    d = ru.load_urdf(write(tmp_path, body), "base", "b")
    assert d.dof == 2 and d.joints[1].inertia[0] == pytest.approx(1.0 + 0.5 * n, rel=1e-12)
    np.testing.assert_array_equal(d.tip, np.eye(4))
    # the same bodies on a side branch with a locked joint at its root
    body = body.replace(fixed("x0", "b", "f0"), rev("x0", "a", "f0"))
    d2 = ru.load_urdf(write(tmp_path, body), "base", "b", {"x0": 0.0})
    assert d2.joints[0].inertia[0] == pytest.approx(1.0 + 0.5 * n, rel=1e-12)


def test_long_cycle_is_refused_naming_the_link(tmp_path):
    """A ring of 20 000 links (each with one parent) hanging nowhere: refused at once."""
    n = 20000
    body = two_link() + "".join(f'<link name="r{i}"/>' for i in range(n))
    body += "".join(f'<joint name="y{i}" type="fixed"><parent link="r{i}"/><child link="r{(i + 1) % n}"/></joint>'
                    for i in range(n))
    with pytest.raises(ValueError, match=r"kinematic loop through link 'r\d+' \(joint 'y\d+'\)"):
        ru.load_urdf(write(tmp_path, body), "base", "b")
