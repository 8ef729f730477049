"""Adaptation that learns the model without being told the answer (issue 11,
docs/adaptation.md): the re-derived ``tuned`` (bounds and gains from priors only) on the
paper's claim, with and without projection, under two samples of delay, X noise with the
default filter, and from 50 mm initial errors in 16 directions; composite adaptation on the
exciting path identifies P; the excitation metric; the new fields from Python.

Measured with this code (10 s, 1 kHz):
  tuned             settle 0.18 s, max |e| after 1 s 0.10 mm, chattering 0.006 N m, projection 0 %
  no projection     0.10 mm (the same run: the box never acts after the saturated start)
  tuned_delay (2)   0.50 mm, chattering 0.009 N m per sample
  tuned_noise       0.05 mm noise + complementary filter: chattering 0.08 N m per sample
  16 directions     settle 0.18-0.54 s, max |e| after 1 s <= 0.10 mm
  identify          every P_i within 2.4 % of its true value at 10 s (forgetting 0.5 1/s); Gram condition (P
                    block, prior-normalised) lower than on the circle
"""

import math

import numpy as np
import pytest

import rac
from rac import study


def claim(s, chattering=0.05):
    assert not s.diverged and s.fault_samples == 0
    assert s.settle_time_s <= 1.0, s.settle_time_s
    assert max(s.max_error_mm) < 1.0, s.max_error_mm
    assert max(s.peak_tau_Nm) <= 35.0 + 1e-9, s.peak_tau_Nm
    assert max(s.chattering_Nm) <= chattering, s.chattering_Nm


def projected_fraction_after(r, t0=1.0):
    late = r.t >= t0
    return float(np.mean((r.status[late] & rac.status.PROJECTED) != 0))


def test_tuned_bounds_and_gains_come_from_priors_only():
    c = rac.scenario("tuned").controller
    known = c.known
    # m_i in [0, 4 nominal], l_i and g up to 1.2 nominal: theta_hi by hand, P = theta - theta_k
    l, g, m1, m2 = 1.2 * known.l1, 1.2 * known.g, 4 * known.m1, 4 * known.m2
    theta_hi = np.array([l * l * m2, l * l * m2, l * l * (m1 + m2), m2 * l * g, (m1 + m2) * l * g])
    theta_k = rac.theta(known)
    np.testing.assert_allclose(c.P_min, -theta_k, rtol=1e-14)
    np.testing.assert_allclose(c.P_max, theta_hi - theta_k, rtol=1e-14)
    rng = c.P_max - c.P_min
    np.testing.assert_allclose(np.diag(c.Gamma), 0.02 * rng ** 2, rtol=1e-14)
    np.testing.assert_allclose(c.Gamma_joint, 0.02 * np.array([20.0, 20.0, 0.0, 0.0, 10.0, 10.0]) ** 2, rtol=1e-14)
    # the true P lies inside the box, but nothing above was computed from it
    P = rac.theta(rac.scenario("tuned").arm) - theta_k
    assert np.all(P > c.P_min) and np.all(P < c.P_max)
    assert c.estimator == rac.Estimator.composite
    assert c.gain_update == rac.GainUpdate.bounded_forgetting


def test_tuned_meets_the_claim_with_little_projection():
    r = rac.simulate("tuned")
    claim(r.summary())
    assert projected_fraction_after(r) < 0.05


def test_tuned_meets_the_claim_without_projection():
    sc = rac.scenario("tuned")
    sc.controller.projection = False
    r = rac.simulate(sc)
    claim(r.summary())
    assert not np.any(r.status & rac.status.PROJECTED)


def test_two_sample_delay_does_not_ring():
    sc = rac.scenario("tuned_delay")
    assert sc.sensor.delay_samples == 2
    claim(rac.simulate(sc).summary(), chattering=0.1)


def test_noise_with_the_default_filter():
    sc = rac.scenario("tuned_noise")
    assert sc.sensor.x_noise_std == pytest.approx(5e-5)
    assert sc.sensor.x_filter.kind != rac._core.XFilterKind.none
    s = rac.simulate(sc).summary()
    assert max(s.max_error_mm) < 1.0
    assert max(s.chattering_Nm) <= 0.5, s.chattering_Nm


@pytest.mark.parametrize("k", range(16))
def test_claim_from_50mm_in_any_direction(k):
    a = 2 * math.pi * k / 16
    sc = rac.scenarios.with_path(rac.scenario("tuned"), rac.scenario("tuned").path,
                                 e0=0.05 * np.array([math.cos(a), math.sin(a)]))
    claim(rac.simulate(sc).summary())


def test_composite_identifies_P_on_the_exciting_path():
    r = rac.simulate("identify")
    claim(r.summary())
    err = study.parameter_errors(r)
    assert err.max() < 0.10, err  # measured 2.4 %
    ex_id = study.excitation(r)
    ex_circle = study.excitation(rac.simulate("tuned"))
    assert np.isfinite(ex_id.condition) and ex_id.condition < ex_circle.condition
    assert ex_id.identifiable.all()
    assert ex_id.combination_error.max() < 0.02  # in units of the prior range


def test_gradient_law_alone_is_bounded_but_misses_1mm_with_the_delay_aware_gains():
    # The paper's law with the same prior-derived Gamma and box and the same (halved)
    # K_eff, without the joint terms: bounded, the box idle, but the 5 N m disturbance and
    # friction are left to K_eff and the error stays above 1 mm (measured 1.26 mm); the
    # estimate stays far from P. This is why `tuned` uses composite adaptation with joint terms.
    r = rac.simulate(study.estimator_scenario("gradient"))
    s = r.summary()
    assert not s.diverged and s.fault_samples == 0
    assert 1.0 < max(s.max_error_mm) < 2.0, s.max_error_mm
    assert projected_fraction_after(r) < 0.05
    assert study.parameter_errors(r).max() > 0.3


def test_filtered_regressor_predicts_the_torque_without_friction():
    sc = rac.scenario("tuned")
    sc.terms = rac.UnstructuredTerms.none()
    r = rac.simulate(sc, duration=3.0)
    W = study.filtered_regressor(r.q, r.qd, r.dt, 20.0)
    # h * tau with the torque held over each period (zero-order hold)
    a = math.exp(-20.0 * r.dt)
    tf = np.zeros_like(r.tau)
    for k in range(1, len(tf)):
        tf[k] = a * tf[k - 1] + (1 - a) * r.tau[k - 1]
    pred = W @ rac.theta(sc.arm)
    late = r.t >= 0.5
    assert np.abs(tf[late] - pred[late]).max() < 2e-3 * np.abs(tf[late]).max()


def test_new_fields_validate_and_name_themselves():
    c = rac.ControllerConfig(estimator="composite", gain_update="bounded_forgetting", leakage="sigma",
                             leakage_gain=0.1, dead_zone=0.01)
    assert c.estimator == rac.Estimator.composite
    with pytest.raises(ValueError, match="prediction_bandwidth"):
        rac.ControllerConfig(prediction_bandwidth=-1.0)
    with pytest.raises(ValueError, match="Gamma_joint"):
        rac.Controller(rac.ControllerConfig(Gamma_joint=-np.ones(6)))
    with pytest.raises(ValueError, match="leakage"):
        rac.ControllerConfig(leakage="strong")
    ctl = rac.Controller(rac.scenario("identify").controller)
    assert ctl.joint_terms.shape == (6,) and ctl.prediction_gram.shape == (11, 11)


def test_estimator_comparison_table():
    df = study.compare_estimators(["composite", "gradient"], base="identify")
    assert list(df["estimator"]) == ["composite", "gradient"]
    # measured: composite 0.06 mm and 2.4 %; gradient 1.22 mm and 100 % (P_hat barely moves)
    assert df.loc[0, "max_error_mm"] < 1.0 < df.loc[1, "max_error_mm"]
    assert df.loc[0, "param_error_max"] < 0.1 < df.loc[1, "param_error_max"]
    assert (df["projected_after_1s"] < 0.05).all()
