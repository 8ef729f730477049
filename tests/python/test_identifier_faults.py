"""The load identifier and bad samples (issue 22, item 10; rac/adaptation/load_identifier.hpp,
"What is not evidence"): a range fault, a frozen sensor or a zeroed reading must neither
declare a load event nor spoil the weighing of the real one.

``panda_payload`` (2.0 kg attached at 4.0 s) is stepped through rac.TaskController and the
scenario's own plant, with the glitch written into the measurement the controller and its
identifier read. Outcomes: the load events are exactly the real one (within 0.1 s after
4.0 s), the payload is weighed within 5 % at the end (10 s), and the skipped samples are
counted (``identifier_skipped``). Before the mend (the identifier ungated in the Python
loop, repeated samples used) the range fault gave a false event at 6.018 s, the frozen
sensor at 3.0 s two false events and 1.53 kg."""

import math

import numpy as np
import pytest

import rac

PAYLOAD_TIME, MASS = 4.0, 2.0


def _run(kind=None, t0=0.0, duration=0.0, end=10.0):
    sc = rac.scenario("panda_payload")
    assert sc.payload.time == PAYLOAD_TIME and sc.payload.mass == MASS
    ctrl, plant = rac.TaskController(sc), sc.make_plant()
    dt = ctrl.dt
    n = int(round(end / dt))
    held, statuses = None, []
    for k in range(n + 1):
        t = k * dt
        q, qd = plant.q.copy(), plant.qd.copy()
        if kind is not None and t0 - 1e-9 <= t < t0 + duration - 1e-9:
            if kind == "freeze":  # the last good reading, repeated
                if held is None:
                    held = (q.copy(), qd.copy())
                q, qd = held
            elif kind == "range":  # an encoder wrap / bus garbage: the controller flags FAULT_RANGE
                q = q + 1e7
            elif kind == "zero":  # a zeroed register
                q, qd = np.zeros_like(q), np.zeros_like(qd)
        tau = ctrl.step(q, qd, t)
        statuses.append(ctrl.status)
        assert np.all(np.isfinite(tau))
        if k == n:
            break
        plant.step(tau)
    return ctrl, np.array(statuses)


def _real_event_only(ctrl):
    ev = ctrl.load_events
    assert len(ev) == 1, f"load events {ev}: one expected, the real one after {PAYLOAD_TIME} s"
    assert PAYLOAD_TIME <= ev[0] <= PAYLOAD_TIME + 0.1 + 0.1  # (+0.1 s when a glitch covers the attach)


def test_the_clean_run_weighs_the_payload_and_skips_nothing():
    ctrl, _ = _run()
    _real_event_only(ctrl)
    assert ctrl.payload_identified[0] == pytest.approx(MASS, rel=0.05)
    assert ctrl.identifier_skipped == {"faulted": 0, "stale": 0}


@pytest.mark.parametrize("kind, t0, duration", [
    ("range", 6.0, 0.02),   # the case: q + 1e7 rad for 20 ms
    ("range", 3.0, 0.02),   # before the load: no event of its own
    ("freeze", 3.0, 0.1),   # the case: a frozen sensor for 100 ms (before the load)
    ("freeze", 6.0, 0.1),   # and after it
    ("freeze", 3.98, 0.1),  # over the attach itself: the real event still found
    ("zero", 6.0, 0.1),     # zeroed readings for 100 ms
])
def test_a_glitch_is_no_load_event_and_the_payload_is_still_weighed(kind, t0, duration):
    ctrl, statuses = _run(kind, t0, duration)
    _real_event_only(ctrl)
    assert ctrl.payload_identified[0] == pytest.approx(MASS, rel=0.05)
    skipped = ctrl.identifier_skipped
    samples = int(round(duration / ctrl.dt))
    faulted_steps = int(np.count_nonzero(statuses & int(rac.status.FAULT_RANGE)))
    if kind == "range":
        # every glitched sample is flagged by the controller and so skipped (the gate)
        assert skipped["faulted"] == samples and faulted_steps == samples
    elif kind == "freeze":
        # the first held reading differs from its predecessor; the rest repeat it
        assert skipped["stale"] == samples - 1
    else:
        assert skipped["stale"] >= samples - 2  # the first zero and the jump back are fresh samples
    assert math.isfinite(ctrl.payload_identified[0])


def test_a_result_counts_the_samples_its_identifier_skipped():
    # the closed loop in C++ (rac.simulate) reports the same counters as the stepped controller
    sc = rac.scenario("panda_payload")
    r = rac.simulate(sc, duration=2.0)
    assert r.meta["identifier_faulted"] == 0 and r.meta["identifier_stale"] == 0
    sc.sensor = rac.Sensor(dropout_joints=True, dropout_start=1.0, dropout_duration=0.05)
    r = rac.simulate(sc, duration=2.0)
    assert r.meta["identifier_faulted"] == 50, r.meta["identifier_faulted"]
    assert len(r.load_events) == 0
