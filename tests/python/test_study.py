"""The comparison/robustness study (rac.study): laws, conditions, seeds, the metrics-only
batch against summary(), executors, the noise remedy and the CLIs. Fast (short runs)."""

from __future__ import annotations

import math
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

import rac
from rac import _core, study

pd = pytest.importorskip("pandas")


def test_compare_runs_all_five_laws_on_paper_scenario():
    table, results = study.compare(base="paper", duration=2.0, progress=False)
    assert list(table["law"]) == list(study.LAWS)
    assert set(results) == {("nominal", law) for law in study.LAWS}
    assert np.isfinite(table[["rms_error_mm", "max_error_mm", "peak_tau_1_Nm", "chattering_Nm"]].to_numpy()).all()
    # Each law is what it says: no adaptation outside proposed/adaptive.
    for law in study.LAWS:
        P = results[("nominal", law)].P_hat
        moved = np.abs(P[-1] - P[0]).max() > 0
        assert moved == (law in ("proposed", "adaptive")), law


def test_law_scenario_switches_law_only():
    base = rac.scenario("tuned")
    for law in ("computed_torque", "adaptive", "robust"):
        sc = study.law_scenario(law)
        assert sc.controller.law == getattr(rac.Law, law)
        assert sc.controller.alpha == base.controller.alpha and sc.controller.rho == base.controller.rho
        np.testing.assert_array_equal(sc.controller.K, base.controller.K)
    pd_sc = study.law_scenario("pd_gravity")
    Kp, Kd = study.pd_gains_matched(base)
    np.testing.assert_allclose(pd_sc.controller.Kp, Kp)
    np.testing.assert_allclose(Kp, base.controller.alpha * Kd)
    with pytest.raises(ValueError, match="unknown law"):
        study.law_scenario("lqr")


def test_conditions_compose():
    c = study.condition("payload_x2+noise_0.1mm+delay_5+rate_2kHz")
    assert c.name == "payload_x2+noise_0.1mm+delay_5+rate_2kHz"
    base = rac.scenario("tuned")
    sc = c.apply(base)
    assert sc.payload.enabled and sc.payload.m2_scale == 2.0
    assert sc.sensor.x_noise_std == 1e-4 and sc.sensor.delay_samples == 5
    assert sc.controller.dt == pytest.approx(5e-4)
    assert base.sensor.x_noise_std == 0.0 and not base.payload.enabled  # the base is untouched
    # The later condition wins on a shared key; nominal is the identity.
    a = study.Condition("a", {"x_noise_std": 1e-3})
    b = study.Condition("b", {"x_noise_std": 2e-3})
    assert (a + b).apply(base).sensor.x_noise_std == 2e-3
    assert (study.CONDITIONS["nominal"] + a) == a
    d = study.condition("model_x0.5+friction_x3+sin_5Nm_1Hz").apply(base)
    assert d.controller.known.m1 == pytest.approx(0.5 * base.controller.known.m1)
    np.testing.assert_allclose(d.terms.F_d, 3 * np.asarray(base.terms.F_d))
    np.testing.assert_allclose(d.terms.T_d.sin_amplitude, [5.0, 5.0])
    with pytest.raises(ValueError, match="unknown condition"):
        study.condition("nominal+wind")
    with pytest.raises(ValueError, match="unknown condition parameter"):
        study.Condition("x", {"wind": 1})


def test_seeds_reproduce():
    specs = study.make_specs(["proposed"], ["noise_0.1mm"], runs=3, seed=7, spread=0.3, duration=1.5)
    a = study.run_specs(specs, progress=False)
    b = study.run_specs(specs, progress=False)
    pd.testing.assert_frame_equal(a, b)
    assert len(set(a["m2_scale"])) == 3  # the draws differ between seeds...
    c = study.run_specs(study.make_specs(["proposed"], ["noise_0.1mm"], runs=3, seed=8, spread=0.3, duration=1.5),
                        progress=False)
    assert a["m2_scale"].iloc[1] == c["m2_scale"].iloc[0]  # ...and depend on the seed only
    assert a["rms_error_mm"].iloc[1] == c["rms_error_mm"].iloc[0]


@pytest.mark.parametrize("cond,law,log_every", [("nominal", "proposed", 1), ("noise_0.1mm", "robust", 1),
                                                ("payload_x2+delay_5", "adaptive", 3),
                                                ("torque_28Nm", "pd_gravity", 1)])
def test_metrics_batch_agrees_with_summary(cond, law, log_every):
    spec = study.make_specs([law], [cond], runs=1, seed=3, spread=0.2, duration=3.0)[0]
    sc = study.build_scenario(spec)
    sc.log_every = log_every
    s = rac.simulate(sc).summary(threshold_mm=1.0, after=1.0)
    m = {k: v[0] for k, v in _core.study_run_metrics([sc], 1, 1.0, 1.0).items()}
    got = [m["max_error_x_mm"], m["max_error_y_mm"], m["rms_error_x_mm"], m["rms_error_y_mm"], m["peak_tau_1_Nm"],
           m["peak_tau_2_Nm"], m["chattering_1_Nm"], m["chattering_2_Nm"]]
    want = s.max_error_mm + s.rms_error_mm + s.peak_tau_Nm + s.chattering_Nm
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)
    assert (math.isnan(m["settle_time_s"]) and math.isnan(s.settle_time_s)) or m["settle_time_s"] == s.settle_time_s
    assert bool(m["success"]) == s.tracking_met  # the study's success is the error part of the claim
    assert bool(m["diverged"]) == s.diverged and int(m["fault_samples"]) == s.fault_samples


def test_executors_give_the_same_table():
    specs = study.make_specs(["proposed", "pd_gravity"], ["nominal", "noise_0.1mm"], runs=2, spread=0.3, duration=1.0)
    ref = study.run_specs(specs, progress=False)
    assert len(ref) == 8
    with ThreadPoolExecutor(2) as ex:
        got = study.run_specs(specs, executor=ex, threads=2, progress=False)
    pd.testing.assert_frame_equal(ref, got, check_dtype=False)


def test_dask_gives_the_same_table():
    distributed = pytest.importorskip("distributed", reason="dask[distributed] is not installed")
    specs = study.make_specs(["proposed", "robust"], ["nominal", "noise_0.1mm"], runs=2, spread=0.3, duration=1.0)
    ref = study.run_specs(specs, progress=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cl, \
            distributed.Client(cl) as client:
        got = study.run_specs(specs, executor=client, threads=2, progress=False)
    pd.testing.assert_frame_equal(ref, got, check_dtype=False)


def test_noise_remedy_reduces_chattering():
    """At 0.1 mm X noise the tuned law chatters several N m per sample; the complementary
    filter (FK with nominal lengths + alpha-beta track of the residual) cuts it ~30x
    (measured 5.6 -> 0.18 N m) at no cost in RMS error (0.19 mm both)."""
    names = ["nominal", "noise_0.1mm", "noise_0.1mm_filtered"]
    specs = study.make_specs(["proposed"], names, runs=1, seed=0, duration=4.0)
    df = study.run_specs(specs, progress=False).set_index("condition")
    raw, fil, clean = (df.loc[n] for n in ("noise_0.1mm", "noise_0.1mm_filtered", "nominal"))
    assert raw["chattering_Nm"] > 2.0  # the open question: several N m per sample
    factor = raw["chattering_Nm"] / fil["chattering_Nm"]
    assert 15.0 < factor < 60.0, factor
    assert fil["rms_error_mm"] < 1.3 * clean["rms_error_mm"] + 0.02
    assert fil["success"]


def test_x_filter_validation_and_passthrough():
    with pytest.raises(ValueError, match="x_filter.beta"):
        sc = rac.scenario("tuned")
        sc.sensor.x_filter = _core.XFilterConfig(kind="alpha_beta", alpha=0.5, beta=0.1)
        f = sc.sensor.x_filter
        f.beta = 3.5
        sc.sensor.x_filter = f
        sc.validate()
    with pytest.raises(ValueError, match="kind"):
        _core.XFilterConfig(kind="kalman")
    # Without noise, complementary with the true lengths reproduces the unfiltered run exactly.
    sc = rac.scenario("tuned")
    sc.duration = 1.0
    a = rac.simulate(sc)
    sc.sensor.x_filter = _core.XFilterConfig(kind="complementary", lengths=[1.0, 1.0], time_constant=0.05)
    b = rac.simulate(sc)
    np.testing.assert_allclose(a.tau, b.tau, atol=1e-9)


def test_cli_help_and_bad_option(tmp_path):
    for cmd in ("compare", "sweep"):
        r = subprocess.run([sys.executable, "-m", "rac", cmd, "--help"], capture_output=True, text=True)
        assert r.returncode == 0 and "--out" in r.stdout, r.stderr
    for argv in (["--bogus"], ["--laws", "lqr"], ["--runs", "0"], ["--executor", "mpi"]):
        with pytest.raises(SystemExit) as e:
            study.cli_sweep(argv)
        assert e.value.code == 2
    with pytest.raises(SystemExit) as e:
        study.cli_compare(["--conditions", "nominal+wind"])
    assert e.value.code == 2


def test_cli_sweep_tiny(tmp_path):
    rc = study.cli_sweep(["--runs", "2", "--laws", "proposed,adaptive", "--conditions", "nominal,delay_5",
                          "--duration", "1", "--out", str(tmp_path), "--quiet"])
    assert rc == 0
    summ = pd.read_csv(tmp_path / "summary.csv")
    assert len(summ) == 4 and (summ["runs"] == 2).all()
    assert (tmp_path / "study_box_rms.png").exists() and (tmp_path / "study_success.png").exists()
