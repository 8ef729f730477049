"""Every bad configuration field raises ValueError naming the field (and its rule)."""

import numpy as np
import pytest

import rac

BAD_CONTROLLER = [
    ("alpha", -1.0), ("alpha", float("nan")), ("K", [1.0, -1.0]), ("K", float("inf")), ("rho", -0.1),
    ("xi_f0", -1.0), ("xi_f1", float("nan")), ("xi_t", -2.0), ("boundary_layer", 0.0), ("dt", 0.0), ("dt", -1e-3),
    ("dt", 2.0), ("qdd_filter_time_constant", -1.0), ("singular_det", 0.0), ("damping", -1.0), ("input_limit", 0.0),
    ("tau_max", [0.0, 1.0]), ("Kp", [-1.0, 1.0]), ("Kd", [float("nan"), 1.0]), ("jacobian_lengths", [0.0, 1.0]),
    ("P_hat0", [np.nan, 0, 0, 0, 0]), ("theta_true", [np.inf, 0, 0, 0, 0]),
]


@pytest.mark.parametrize("field,value", BAD_CONTROLLER)
def test_controller_config_bad_field(field, value):
    with pytest.raises(ValueError, match=field):
        rac.ControllerConfig(**{field: value})
    cfg = rac.ControllerConfig()
    setattr(cfg, field, value)
    with pytest.raises(ValueError, match=field):
        rac.Controller(cfg)


def test_gamma_rules():
    g = np.eye(5)
    g[0, 1] = 0.5
    with pytest.raises(ValueError, match="Gamma.*symmetric"):
        rac.ControllerConfig(Gamma=g)
    with pytest.raises(ValueError, match="Gamma.*positive definite"):
        rac.ControllerConfig(Gamma=np.diag([1, 1, 1, 1, -1.0]))
    with pytest.raises(ValueError, match="Gamma"):
        rac.ControllerConfig(Gamma=np.ones((3, 3)))
    # Gamma is irrelevant without adaptation: accepted
    rac.Controller(rac.ControllerConfig(law="computed_torque", Gamma=np.diag([1, 1, 1, 1, -1.0])))


def test_projection_bounds():
    with pytest.raises(ValueError, match="P_min/P_max"):
        rac.ControllerConfig(P_min=np.ones(5), P_max=np.zeros(5))
    with pytest.raises(ValueError, match="P_hat0"):
        rac.ControllerConfig(projection=True, P_hat0=np.full(5, 5.0), P_min=np.zeros(5), P_max=np.ones(5))


@pytest.mark.parametrize("field", ["l1", "l2", "m1", "m2"])
@pytest.mark.parametrize("value", [0.0, -1.0, float("nan")])
def test_arm_bad_field(field, value):
    with pytest.raises(ValueError, match=rf"\.{field} must be finite and > 0"):
        rac.ArmParameters(**{field: value})
    cfg = rac.ControllerConfig()
    known = cfg.known
    setattr(known, field, value)
    cfg.known = known
    with pytest.raises(ValueError, match=rf"ControllerConfig\.known\.{field}"):
        rac.Controller(cfg)
    with pytest.raises(ValueError, match=field):
        arm = rac.ArmParameters()
        setattr(arm, field, value)
        rac.Plant(arm)


def test_gravity_rule_and_enums_and_unknown_field():
    with pytest.raises(ValueError, match=r"\.g must be finite and >= 0"):
        rac.ArmParameters(g=-9.8)
    with pytest.raises(ValueError, match="law must be one of"):
        rac.ControllerConfig(law="pid")
    with pytest.raises(ValueError, match="robust_mode"):
        rac.ControllerConfig(robust_mode="smooth")
    with pytest.raises(ValueError, match="no field 'alpah'"):
        rac.ControllerConfig(alpah=1.0)
    with pytest.raises(ValueError, match="K must have shape"):
        rac.ControllerConfig(K=[1.0, 2.0, 3.0])


def test_scenario_and_plant_and_terms_rules():
    sc = rac.scenario("paper")
    sc.duration = -1.0
    with pytest.raises(ValueError, match="Scenario.duration"):
        rac.simulate(sc)
    sc = rac.scenario("paper")
    sc.sensor.delay_samples = -1
    with pytest.raises(ValueError, match="delay_samples"):
        rac.simulate(sc)
    sc = rac.scenario("paper")
    sc.controller.alpha = 0.0
    with pytest.raises(ValueError, match="alpha"):
        rac.simulate(sc)
    with pytest.raises(ValueError, match="substeps"):
        rac.Plant(rac.table1_arm(), rac.UnstructuredTerms(), 0)
    with pytest.raises(ValueError, match="F_d"):
        rac.UnstructuredTerms(F_d=[-1.0, 0.0])
    with pytest.raises(ValueError, match="unknown scenario"):
        rac.scenario("nope")


def test_config_arrays_are_read_only():
    cfg = rac.ControllerConfig()
    with pytest.raises(ValueError, match="read-only"):
        cfg.K[0] = 5.0
    cfg.K = 5.0  # assignment of the whole field works, a scalar broadcasts
    np.testing.assert_array_equal(cfg.K, [5.0, 5.0])
