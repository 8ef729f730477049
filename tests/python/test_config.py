"""rac.config: exact dict/TOML round trips, pickling, readable reprs, named errors."""

import pickle

import numpy as np
import pytest

import rac
from rac import config


@pytest.mark.parametrize("name", rac.scenario_names())
def test_scenario_toml_round_trip_is_exact(name, tmp_path):
    sc = rac.scenario(name)
    p = config.save_scenario(sc, tmp_path / f"{name}.toml", name=name)
    back, label = config.load_scenario_named(p)
    assert label == name
    assert config.to_dict(back) == config.to_dict(sc)  # every field, floats to the last bit
    a, b = rac.simulate(sc, duration=0.5), rac.simulate(back, duration=0.5)
    np.testing.assert_array_equal(a.tau, b.tau)


def test_edited_toml_changes_the_run(tmp_path):
    p = config.save_scenario(rac.scenario("tuned"), tmp_path / "t.toml")
    text = p.read_text().replace("alpha = 75.0", "alpha = 20.0")
    assert text != p.read_text()
    p.write_text(text)
    assert rac.load_scenario(p).controller.alpha == 20.0


@pytest.mark.parametrize("text, words", [
    ("[scenario]\nduration = 1.0\n[scenario.controller]\nalfa = 3.0\n", "scenario.controller.alfa"),
    ("[scenario.controller]\nrobust_mode = 'smooth'\n", "scenario.controller.robust_mode"),
    ("[scenario.controller]\nalpha = -1.0\n", "alpha"),
    ("[scenario]\ndt = 1e-3\n", "scenario.dt"),
    ("duration = 1.0\n", "no [scenario] table"),
    ("format = 99\n[scenario]\n", "format 99"),
    ("[scenario\n", "not valid TOML"),
    ("[scenario.arm]\nl1 = 'long'\n", "scenario.arm.l1"),
])
def test_bad_files_raise_value_error_naming_the_key(tmp_path, text, words):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    with pytest.raises(ValueError, match=words.replace("[", r"\[").replace(".", r"\.")):
        rac.load_scenario(p)


@pytest.mark.parametrize("obj", [
    rac.scenario("tuned"), rac.scenario("tuned").controller, rac.scenario("tuned_lissajous").path,
    rac.SensorModel(delay_samples=2, x_noise_std=1e-4), rac.table2_known_arm(), rac.PayloadEvent(enabled=True, time=2.0),
])
def test_config_objects_pickle_and_compare_equal(obj):
    back = pickle.loads(pickle.dumps(obj))
    assert type(back) is type(obj) and back == obj
    assert config.to_dict(back) == config.to_dict(obj)


def test_reprs_are_short_and_name_what_differs():
    assert repr(rac.ControllerConfig()) == "ControllerConfig()"
    r = repr(rac.ControllerConfig(alpha=20.0, K=50.0))
    assert r.startswith("ControllerConfig(") and "alpha=20.0" in r and "K=[50.0, 50.0]" in r and "object at" not in r
    sc = rac.scenario("tuned")
    sc.controller.Gamma = np.diag([1.0, 1.0, 1.0, 2e4, 2e4])
    r = repr(sc)
    assert "Gamma=diag([1.0, 1.0, 1.0, 20000.0, 20000.0])" in r and len(r) < 800
    assert "object at" not in repr(rac.Path.circle([1.0, 1.0], 0.2, 1.0))
    assert "delay_samples=2" in repr(rac.SensorModel(delay_samples=2))


def test_default_scenario_starts_at_the_papers_initial_error_not_at_a_singularity():
    sc = rac.Scenario()
    np.testing.assert_array_equal(sc.q0, rac.scenario("paper").q0)
    X0 = rac.forward_kinematics(sc.arm.l1, sc.arm.l2, sc.q0)
    np.testing.assert_allclose(sc.path(0.0)[0] - X0, [0.045, 0.026], atol=1e-12)
    r = rac.simulate(sc, duration=2.0)
    assert not r.diverged
    np.testing.assert_array_equal(rac.Scenario(q0=[0.1, 0.2]).q0, [0.1, 0.2])  # an explicit q0 wins
