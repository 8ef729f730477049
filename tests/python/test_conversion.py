"""One strict conversion for every argument and field (issue 13, docs/faults.md).

Arrays take real floating-point or integer numbers of the right shape; strings, complex,
bool, datetime64, object and masked arrays are refused with TypeError naming the
argument and what was given; a wrong shape is a ValueError. Config fields refuse a
wrong type with TypeError naming the field and the expected type.
"""

import numpy as np
import pytest

import rac
from rac import _core

STEP = dict(q=np.array([0.3, 1.2]), qd=np.array([0.1, -0.2]), X=np.array([1.0, 1.0]), Xd=np.array([1.01, 1.0]),
            Xd_dot=np.zeros(2), Xd_ddot=np.zeros(2))

BAD_TYPES = {
    "list of str": ["1.0", "2.0"],
    "str": "1.0",
    "complex": np.array([1.0 + 1j, 2.0]),
    "complex without imaginary part": np.array([1.0, 2.0], dtype=complex),
    "bool": np.array([True, False]),
    "list of bool": [True, False],
    "datetime64": np.array(["2020-01-01", "2020-01-02"], dtype="datetime64[D]"),
    "timedelta64": np.array([1, 2], dtype="timedelta64[s]"),
    "object": np.array([1.0, 2.0], dtype=object),
    "list with None": [1.0, None],
    "masked": np.ma.array([1.0, 2.0], mask=[True, False]),
    "None": None,
    "dict": {},
    "bytes": b"12",
}


@pytest.mark.parametrize("arg", ["q", "qd", "X", "Xd", "Xd_dot", "Xd_ddot", "X_dot"])
@pytest.mark.parametrize("label", list(BAD_TYPES))
def test_step_refuses_non_real_input(arg, label):
    bad = BAD_TYPES[label]
    if arg == "X_dot" and bad is None:
        pytest.skip("None is X_dot's documented 'not measured'")
    kw = dict(STEP, **{arg: bad})
    c = _core.Controller()
    with pytest.raises(TypeError, match=rf"^{arg} must be an array of shape \(2,\) of real numbers"):
        c.step(**kw)
    if arg != "X_dot":
        with pytest.raises(TypeError, match=rf"^{arg} must be"):
            c.step_into(np.zeros(2), **kw)
    # the controller never ran: its state is the initial one
    assert c.status == 0 and np.array_equal(c.P_hat, np.zeros(5))


@pytest.mark.parametrize("value", [np.ones(3), np.ones((2, 1)), 1.0, []])
def test_step_wrong_shape_is_a_value_error(value):
    with pytest.raises(ValueError, match=r"^q must have shape \(2,\) \(got shape"):
        _core.Controller().step(**dict(STEP, q=value))


def test_real_numbers_of_any_kind_are_accepted_and_converted():
    ref = _core.Controller().step(**STEP)
    q = STEP["q"]
    for alt in ([0.3, 1.2], (0.3, 1.2), q[::-1][::-1],
                np.array([q[0], 0.0, q[1]])[::2], [np.float64(0.3), np.float64(1.2)]):
        np.testing.assert_array_equal(_core.Controller().step(**dict(STEP, q=alt)), ref)
    # integer arrays and lists of ints: converted exactly
    qi = dict(STEP, q=np.array([0, 1]))
    qf = dict(STEP, q=np.array([0.0, 1.0]))
    for alt in (np.array([0, 1]), np.array([0, 1], dtype=np.uint8), [0, 1], [np.int64(0), 1]):
        np.testing.assert_array_equal(_core.Controller().step(**dict(qi, q=alt)), _core.Controller().step(**qf))
    # float32 input: the float32 values, widened
    q32 = np.array([0.3, 1.2], dtype=np.float32)
    np.testing.assert_array_equal(_core.Controller().step(**dict(STEP, q=q32)),
                                  _core.Controller().step(**dict(STEP, q=q32.astype(np.float64))))


def test_other_array_arguments_use_the_same_rule():
    cases = [
        (lambda v: _core.Plant().step(v, 1e-3), "tau"),
        (lambda v: _core.Plant().acceleration(0.0, v, np.zeros(2), np.zeros(2)), "q"),
        (lambda v: _core.mass_matrix(np.ones(5), v), "q"),
        (lambda v: _core.forward_kinematics(1.0, 1.0, v), "q"),
        (lambda v: _core.initial_state_for_error(_core.table1_arm(), _core.Path(), v), "e0"),
        (lambda v: _core.Path.circle(v, 0.2, 1.0), "centre"),
        (lambda v: setattr(_core.Controller(), "P_hat", np.resize(v, 5) if isinstance(v, np.ndarray) else v), "P_hat"),
    ]
    for fn, name in cases:
        for label in ("list of str", "complex", "bool", "datetime64", "object", "masked", "None"):
            with pytest.raises(TypeError, match=rf"^{name} must be"):
                fn(BAD_TYPES[label])


def test_scalar_arguments_are_strict():
    with pytest.raises(TypeError, match=r"^l1 must be a real number \(float or int\); got a str"):
        _core.forward_kinematics("1", 1.0, np.zeros(2))
    with pytest.raises(TypeError, match="^dt must be a real number"):
        _core.Plant().step(np.zeros(2), True)
    with pytest.raises(TypeError, match="^elbow_up must be a bool"):
        _core.inverse_kinematics(1.0, 1.0, np.array([1.0, 1.0]), 1)
    with pytest.raises(TypeError, match="^threads must be an integer"):
        _core.simulate_batch([], 2.0)
    with pytest.raises(TypeError, match=r"^scenarios\[1\] must be a Scenario; got a str"):
        _core.simulate_batch([_core.tuned_scenario(), "tuned"])
    with pytest.raises(TypeError, match="^config must be a ControllerConfig; got a dict"):
        _core.Controller({})
    with pytest.raises(TypeError, match="^progress must be callable"):
        _core.study_run_metrics([], progress=3)
    # ints and numpy scalars are real numbers
    np.testing.assert_array_equal(_core.forward_kinematics(1, np.float32(1.0), np.zeros(2)), [2.0, 0.0])


def _fields(obj):
    cls = type(obj)
    for name in sorted(dir(obj)):
        attr = getattr(cls, name, None)
        if not name.startswith("_") and isinstance(attr, property) and attr.fset is not None:
            yield name, getattr(obj, name)


def _kind(v):
    if isinstance(v, bool):
        return "bool"
    if hasattr(type(v), "__members__"):
        return "enum"
    if isinstance(v, int):
        return "int"
    if isinstance(v, float):
        return "float"
    if isinstance(v, np.ndarray):
        return "array"
    return "struct"


WRONG = {
    "float": (["abc", None, [1.0], 1 + 2j, True, np.bool_(True)], r"must be a real number \(float or int\)"),
    "int": (["abc", None, 2.5, 1 + 2j, True], r"must be an integer \(int\)"),
    "bool": (["yes", None, 1, 0.0, 2], r"must be a bool \(True or False\)"),
    "array": (["abc", None, ["a", "b"], np.array([1 + 1j, 2]), np.array([True, False])],
              r"must be (an array of shape|a scalar, a \(5,\) diagonal)"),
    "enum": ([None, 2.5, [1], 1 + 2j, 1], "must be a .* or one of its names"),
    "struct": (["abc", None, 1.0], "must be a "),
}
CLASSES = ["ControllerConfig", "ArmParameters", "Scenario", "SensorModel", "PayloadEvent", "Path", "Disturbance",
           "UnstructuredTerms", "XFilterConfig"]


@pytest.mark.parametrize("cls_name", CLASSES)
def test_every_config_field_refuses_a_wrong_type_naming_it(cls_name):
    obj = getattr(_core, cls_name)()
    n = 0
    for field, value in _fields(obj):
        bads, rule = WRONG[_kind(value)]
        for bad in bads:
            o = getattr(_core, cls_name)()
            with pytest.raises(TypeError, match=rf"^{cls_name}\.{field} {rule}[^;]*; got "):
                setattr(o, field, bad)
            n += 1
        setattr(obj, field, value)  # the right type round-trips
    assert n >= 10


def test_fields_accept_ints_and_numpy_scalars_and_keep_in_place_edits():
    cfg = _core.ControllerConfig(alpha=2, rho=np.float32(3.5), projection=np.bool_(True))
    assert cfg.alpha == 2.0 and cfg.rho == 3.5 and cfg.projection is True
    sc = _core.Scenario(substeps=np.int64(2))
    assert sc.substeps == 2
    sc.sensor.delay_samples = 3  # sub-structs are edited in place
    assert sc.sensor.delay_samples == 3
    with pytest.raises(ValueError, match=r"^Scenario.substeps must be in \["):
        sc.substeps = 2 ** 40
    with pytest.raises(ValueError, match=r"^SensorModel.seed must be in \[0, 2\^64 - 1\]"):
        sc.sensor.seed = -1
    with pytest.raises(ValueError, match="^ControllerConfig.law must be one of"):
        cfg.law = "pid"
    cfg.law = _core.Law.robust
    cfg.law = "adaptive"
    assert cfg.law == _core.Law.adaptive
    with pytest.raises(TypeError, match="^ControllerConfig.alpha must be"):
        _core.ControllerConfig(alpha="1")  # keyword construction goes through the same setter
    with pytest.raises(TypeError, match=r"^ControllerConfig.Gamma must be a scalar, a \(5,\) diagonal or a \(5, 5\) "
                                        r"matrix of real numbers"):
        cfg.Gamma = np.eye(5, dtype=complex)
