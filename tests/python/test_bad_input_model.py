"""Issue 22 item 7: no rac.Arm model call returns inf or NaN (a ValueError naming the call
and the argument instead); non-physical magnitudes in a description are refused at
construction naming the field; copies with other parameters pass the constructor's
positive-definite mass-matrix check."""

import copy
import warnings

import numpy as np
import pytest

import rac
from rac import urdf as ru


@pytest.fixture(scope="module")
def panda():
    return rac.Arm.panda()


def z(arm):
    return np.zeros(arm.dof)


def full(arm, v):
    return np.full(arm.dof, v)


CALLS = [
    ("inverse_dynamics", "qd", lambda a: a.inverse_dynamics(z(a), full(a, 1e200), z(a))),
    ("forward_dynamics", "tau", lambda a: a.forward_dynamics(z(a), z(a), full(a, 1e308))),
    ("forward_dynamics", "tau", lambda a: a.forward_dynamics(z(a), z(a), full(a, 1e308), method="crba")),
    ("bias_acceleration", "qd", lambda a: a.bias_acceleration(z(a), full(a, 1e200))),
    ("regressor_slotine_li", "qd", lambda a: a.regressor_slotine_li(z(a), full(a, 1e200), full(a, 1e200), z(a))),
    ("inverse_dynamics_slotine_li", "qd", lambda a: a.inverse_dynamics_slotine_li(z(a), full(a, 1e200),
                                                                              full(a, 1e200), z(a))),
    ("coriolis_matrix", "qd", lambda a: a.coriolis_matrix(z(a), full(a, 1e308))),
    ("forward_dynamics", "theta", lambda a: a.forward_dynamics(z(a), z(a), z(a), theta=np.zeros(10 * a.dof))),
    ("forward_dynamics", "theta", lambda a: a.forward_dynamics(z(a), z(a), z(a), method="crba",
                                                                theta=np.zeros(10 * a.dof))),
    ("mass_matrix", "theta", lambda a: a.mass_matrix(z(a), theta=np.full(10 * a.dof, 1e308))),
    ("gravity", "theta", lambda a: a.gravity(z(a), theta=np.full(10 * a.dof, 1e308))),
]


@pytest.mark.parametrize("call, arg, f", CALLS, ids=[f"{c}-{a}" for c, a, _ in CALLS])
def test_an_overflowing_call_names_the_call_and_the_argument(panda, call, arg, f):
    with pytest.raises(ValueError, match=rf"Arm\.{call}: (the result is not finite.*)?argument {arg}\b") as e:
        out = f(panda)
        assert np.all(np.isfinite(out)), f"{call} returned a non-finite result"
    # only the argument that overflowed is named
    # only the argument(s) that overflowed are named (slotine_li: qd and v overflow C(q, qd) v together)
    named = str(e.value).split("argument ", 1)[1]
    expected = {arg, "v"} if "slotine_li" in call else {arg}
    assert {n for n in ("q", "qd", "qdd", "v", "a", "tau", "theta")
            if named.startswith(n + " ") or f" and {n} " in named} == expected


def test_the_same_calls_at_ordinary_values_still_return(panda):
    q, qd = np.full(7, 0.3), np.full(7, 0.5)
    assert np.all(np.isfinite(panda.inverse_dynamics(q, qd, qd)))
    assert np.all(np.isfinite(panda.forward_dynamics(q, qd, np.ones(7))))
    assert np.all(np.isfinite(panda.regressor_slotine_li(q, qd, qd, qd)))
    # 1e5 rad/s is silly but finite: computed, not refused
    assert np.all(np.isfinite(panda.inverse_dynamics(q, full(panda, 1e5), z(panda))))


def description_with(arm, mutate):
    d = copy.deepcopy(arm.description())
    mutate(d)
    return d


@pytest.mark.parametrize("field, value, mutate", [
    ("joints[1] (joint 'panda_joint2').placement", 1e308, lambda d: d["joints"][1]["placement"].__setitem__((0, 3), 1e308)),
    ("joints[3] (joint 'panda_joint4').placement", 2e3, lambda d: d["joints"][3]["placement"].__setitem__((2, 3), -2e3)),
    ("gravity", 1e308, lambda d: d["gravity"].__setitem__(2, 1e308)),
    ("gravity", 1.5e3, lambda d: d["gravity"].__setitem__(0, 1.5e3)),
    ("tip", 1e308, lambda d: d["tip"].__setitem__((1, 3), 1e308)),
])
def test_a_non_physical_magnitude_is_refused_naming_the_field(panda, field, value, mutate):
    d = description_with(panda, mutate)
    with pytest.raises(ValueError, match=rf"ChainDescription\.{__import__('re').escape(field)}: .*{__import__('re').escape(f'{value:g}')}.*beyond "
                                         r"rac\.urdf\.MAX_(LENGTH|GRAVITY)"):
        rac.Arm(d)


def test_magnitudes_at_the_bound_load(panda):
    d = description_with(panda, lambda d: d["gravity"].__setitem__(2, -ru.MAX_GRAVITY))
    arm = rac.Arm(d)
    assert np.all(np.isfinite(arm.gravity(z(arm))))
    d = description_with(panda, lambda d: d["tip"].__setitem__((2, 3), ru.MAX_LENGTH))
    assert np.all(np.isfinite(rac.Arm(d).forward_kinematics(z(arm))))


def test_urdf_origins_and_gravity_beyond_the_bound_are_refused(tmp_path):
    def robot(xyz, tip_xyz="0 0 0.1"):
        link = '<link name="{0}"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1"/></inertial></link>'
        body = (link.format("base") + link.format("a") + '<link name="t"/>'
                f'<joint name="ja" type="revolute"><parent link="base"/><child link="a"/><origin xyz="{xyz}"/>'
                '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
                f'<joint name="jt" type="fixed"><parent link="a"/><child link="t"/><origin xyz="{tip_xyz}"/></joint>')
        p = tmp_path / "r.urdf"
        p.write_text(f'<robot name="r">{body}</robot>')
        return p
    assert rac.Arm.from_urdf(robot("0 0 0.3"), "base", "t").dof == 1
    with pytest.raises(ValueError, match=r"joint 'ja': its <origin>.* 1e\+308 m .*MAX_LENGTH"):
        rac.Arm.from_urdf(robot("1e308 0 0"), "base", "t")
    with pytest.raises(ValueError, match=r"tip_link 't': .* 5000 m .*MAX_LENGTH"):
        rac.Arm.from_urdf(robot("0 0 0.3", "0 5000 0"), "base", "t")
    with pytest.raises(ValueError, match=r"^gravity: 1e\+308 m/s\^2, beyond rac\.urdf\.MAX_GRAVITY"):
        rac.Arm.from_urdf(robot("0 0 0.3"), "base", "t", gravity=(0, 0, 1e308))


@pytest.mark.parametrize("factor", [1e-320, 1e-310])
def test_scaled_to_a_denormal_mass_is_refused_like_the_constructor(panda, factor):
    with pytest.raises(ValueError, match=r"^scaled: the factors mass = .*the mass matrix is not positive definite"):
        panda.scaled(factor)


def test_scaled_that_overflows_the_parameters_is_refused(panda):
    with pytest.raises(ValueError, match=r"^scaled: "):
        panda.scaled(1e308, 1e308)


def test_with_parameters_goes_through_the_mass_matrix_check(panda):
    theta = panda.parameters().copy()
    # the last link: a point mass on joint 7's axis (no rotational inertia, c on the axis):
    # C++ accepts the parameters (m > 0, I >= 0) but the mass matrix is singular
    theta[60:70] = [1.0, 0, 0, 0, 0, 0, 0, 0, 0, 0]
    with pytest.raises(ValueError, match=r"^with_parameters: theta: the mass matrix is not positive definite.*"
                                         r"joint 'panda_joint7'"):
        panda.with_parameters(theta)
    # the same check the constructor makes
    d = panda.description()
    d["joints"][6]["inertia"] = theta[60:70]
    with pytest.raises(ValueError, match=r"^the mass matrix is not positive definite.*joint 'panda_joint7'"):
        rac.Arm(d)
    # and ordinary parameters still make an arm
    assert np.allclose(panda.with_parameters(panda.parameters() * 1.1).mass_matrix(z(panda)),
                       1.1 * panda.mass_matrix(z(panda)))


def test_with_payload_goes_through_the_mass_matrix_check(panda):
    arm = panda.with_payload(mass=2.0, com=(0, 0, 0.05))
    assert arm.parameters()[60] > panda.parameters()[60]
    p = np.zeros(10)
    p[[0, 4, 6, 9]] = 1e300  # M would lose every digit of the arm: the C++ body check bounds the mass (1e6 kg)
    with pytest.raises(ValueError, match=r"^with_payload: parameters: .*joint 'panda_joint7'.*mass must be at most "
                                         r"1000000 kg"):
        panda.with_payload(parameters=p)
