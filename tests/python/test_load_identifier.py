"""The load identifier beside the panda_payload controller (rac/adaptation/load_identifier.hpp)
from Python: it weighs the unannounced 2 kg payload (mass within 5 %, centre of mass within
1 cm by 9 s, with the stated 20 % arm error), reports nothing before the load event it
detects, raises no false alarm without a payload, and its arrays survive save/load."""

import numpy as np
import pytest

from rac.task_scenarios import TaskResult, simulate_task


@pytest.fixture(scope="module")
def panda():
    return simulate_task("panda_payload")


def test_weighs_the_payload(panda):
    m = panda.metrics()
    assert panda.payload_id.shape == (len(panda.t), 10)
    assert m["payload_mass_9s"] == pytest.approx(2.0, rel=0.05), m
    assert m["payload_com_error_9s_mm"] <= 10.0, m
    assert 4.0 <= m["load_event_s"] <= 4.05, m
    assert len(panda.load_events) == 1
    before = panda.t < panda.load_events[0]
    assert np.all(panda.payload_id[before] == 0.0)
    # the control law's own tip block is not the payload (it carries the arm's error too)
    assert abs(m["adaptive_mass_9s"] - 2.0) > 0.1, m


def test_identified_properties(panda):
    k = int(np.searchsorted(panda.t, 9.0))
    assert panda.identified_payload_mass[k] == pytest.approx(panda.payload_id[k, 0])
    c = panda.identified_payload_com[k]
    assert np.linalg.norm(c - np.array([0.0, 0.0, 0.05])) <= 0.01
    assert np.all(np.isnan(panda.identified_payload_com[panda.t < 3.9]))


def test_no_payload_no_event():
    r = simulate_task("panda_payload", payload_mass=0.0, duration=6.0)
    assert len(r.load_events) == 0
    assert np.all(r.payload_id == 0.0)


def test_identifier_off():
    r = simulate_task("panda_payload", identify=False, duration=2.0)
    assert r.payload_id.shape == (0, 10) and len(r.load_events) == 0
    m = r.metrics()
    assert m["payload_mass_9s"] == m["adaptive_mass_9s"]  # falls back to the control law's estimate
    assert np.isnan(m["load_event_s"])


def test_save_load_keeps_identifier(panda, tmp_path):
    back = TaskResult.load(panda.save(tmp_path / "p.npz"))
    np.testing.assert_array_equal(back.payload_id, panda.payload_id)
    np.testing.assert_array_equal(back.load_events, panda.load_events)
