"""The paper's scenario, end to end, asserted as measured (10 s, 1 kHz, RK4).

Measured with this code (see README, `rac report`):
  paper          bounded; max |e| after 1 s about 44 mm (x) and 40 mm (y); chattering
                 tens of N m per sample (the discontinuous u_r of eq. 36 at 1 kHz)
  paper_literal  diverges at 0.606 s: the printed regressor needs qdd, taken as a
                 backward difference of qd; tau then depends on qdd (an algebraic loop)
                 and the loop gain through M_u / dt is above one (docs/errata.md, C2)
  tuned          meets the claim: both errors < 1 mm from t <= 1 s to 10 s
"""

import numpy as np
import pytest

import rac

ARRAYS = ("t", "q", "qd", "X", "Xd", "e", "tau", "P_hat", "V")


def assert_all_finite(r):
    for k in ARRAYS:
        assert np.all(np.isfinite(getattr(r, k))), k


def test_paper_literal_is_reported_as_diverged():
    r = rac.simulate("paper_literal")
    assert r.diverged
    assert 0.55 <= r.divergence_time <= 0.65, r.divergence_time  # measured 0.606 s
    assert "speed" in r.divergence_reason or "non-finite" in r.divergence_reason
    assert_all_finite(r)  # arrays stop at the last finite sample: no NaN handed back
    assert r.t[-1] < r.divergence_time
    s = r.summary()
    assert s.diverged and not s.meets_claim and np.isnan(s.settle_time_s)


def test_paper_gains_stay_bounded_but_miss_the_claim():
    r = rac.simulate("paper")
    assert not r.diverged
    assert r.t[-1] == pytest.approx(10.0)
    assert_all_finite(r)
    s = r.summary()
    # bounded: measured max |e| after 1 s = 44.0, 39.8 mm
    assert max(s.max_error_mm) < 60.0
    # the claim "errors converge to zero in less than one second" fails: with
    # alpha = 0.4 the sliding surface gives edot = -0.4 e (67 % left after 1 s)
    assert max(s.max_error_mm) > 20.0
    assert not s.meets_claim
    assert s.fault_samples == 0


def tuned_targets(s, check_torque=True):
    assert not s.diverged
    assert s.fault_samples == 0
    assert s.settle_time_s <= 1.0, s.settle_time_s
    assert max(s.max_error_mm) < 1.0, s.max_error_mm
    if check_torque:
        assert max(s.peak_tau_Nm) <= 35.0 + 1e-9, s.peak_tau_Nm
        assert max(s.chattering_Nm) <= 0.5, s.chattering_Nm


def test_tuned_meets_every_target():
    s = rac.simulate("tuned").summary()
    tuned_targets(s)
    assert s.meets_claim


@pytest.mark.parametrize("name", ["tuned_payload", "tuned_delay", "tuned_lissajous"])
def test_tuned_variations_keep_error_below_1mm(name):
    r = rac.simulate(name)
    s = r.summary()
    tuned_targets(s)
    if name == "tuned_payload":
        late = r.t >= 5.0
        assert np.abs(r.e[late]).max() < 1e-3


def test_scenario_parts_compose():
    sc = rac.scenarios.with_payload(rac.scenarios.with_path(rac.scenario("tuned"), rac.scenarios.lissajous_path()),
                                    time=3.0, m2_scale=1.2)
    assert sc.payload.enabled and sc.payload.time == 3.0
    Xd0 = sc.path(0.0)[0]
    X0 = rac.forward_kinematics(1, 1, sc.q0)
    np.testing.assert_allclose(Xd0 - X0, [0.045, 0.026], atol=1e-12)
    r = rac.simulate(sc, duration=1.0)
    assert not r.diverged


def test_nominal_jacobian_lengths_leave_a_bias():
    """docs/errata.md, C7: with the exact model (computed torque, known = Table 1, no friction
    or disturbance) the error converges with the true Jacobian and settles to a bias with
    the nominal lengths 0.9 m. Measured on [5, 10] s: max |e| 2.2e-4 mm (true J) against a
    mean |e| of 0.35, 0.33 mm (nominal J); asserted < 1e-2 mm and > 0.1 mm."""
    late = {}
    for lengths in (1.0, 0.9):
        sc = rac.scenario("tuned")
        sc.controller.jacobian_lengths = [lengths, lengths]
        sc.controller.law = "computed_torque"
        sc.controller.known = rac.table1_arm()
        sc.terms = rac.UnstructuredTerms.none()
        r = rac.simulate(sc)
        late[lengths] = np.abs(r.e_mm[r.t >= 5.0])
    assert late[1.0].max() < 1e-2
    assert (late[0.9].mean(axis=0) > 0.1).all()
