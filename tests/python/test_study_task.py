"""The study (rac.study, rac compare, rac sweep) on the task scenarios on chains
(panda_payload, ur5_pose; issue 10 item 4): laws, the conditions that apply on a
chain and the refusal of those that do not, the claim's metrics against
TaskResult.metrics(), gains from the nominal model only, CLI exit codes, figures with
readable labels. Short runs (1.5-5 s, 0.1-0.2 s of CPU each)."""

from __future__ import annotations

import math
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from rac import _core, study
from rac.task_scenarios import simulate_task

pd = pytest.importorskip("pandas")

# panda_payload's payload arrives at 4 s: 5 s covers the 0.5 s window and the recovery.
T_PANDA = 5.0


@pytest.fixture(scope="module")
def panda_laws():
    specs = study.make_specs(study.LAWS, ["nominal"], base="panda_payload", duration=T_PANDA)
    return study.run_specs(specs, progress=False).set_index("law")


def test_proposed_meets_the_claim_and_pd_gravity_does_not(panda_laws):
    """Measured (5 s): proposed max |e| 0.34 mm, recovery 0 s (never above 1 mm);
    pd_gravity with matched gains several mm. Bounds: the claim's (1 mm, 0.5 s,
    |tau| <= effort, chattering <= 0.05 N m per sample)."""
    p, g = panda_laws.loc["proposed"], panda_laws.loc["pd_gravity"]
    assert p["success"] and p["tracking_met"] and p["recovery_met"] and p["torque_met"] and p["chattering_met"]
    assert p["max_error_mm"] < 1.0 and p["recovery_s"] <= 0.5 and p["torque_ratio"] <= 1.0 + 1e-12
    assert p["event"] and not p["diverged"] and p["fault_samples"] == 0
    assert not g["success"]
    assert g["max_error_mm"] > 3.0 * p["max_error_mm"], (g["max_error_mm"], p["max_error_mm"])
    # The ablations without the adaptive payload term miss the claim after the event.
    for law in ("computed_torque", "robust"):
        assert not panda_laws.loc[law, "success"], law
    assert (panda_laws["rms_error_mm"] <= panda_laws["max_error_mm"] + 1e-12).all()


def test_metrics_agree_with_task_result_and_the_loop_with_simulate_task():
    """The study's loop is ChainTaskSimulation's (bitwise without noise) and its
    metrics are rac.task_scenarios.task_metrics (to 1e-12)."""
    table, results = study.compare(["proposed", "adaptive"], ["nominal", "model_x0.5"], base="panda_payload",
                                   duration=T_PANDA, progress=False)
    assert set(results) == {(c, law) for c in ("nominal", "model_x0.5") for law in ("proposed", "adaptive")}
    ref = simulate_task("panda_payload", duration=T_PANDA, law="proposed")
    got = results[("nominal", "proposed")]
    for k in ("t", "q", "qd", "tau", "e_p", "P_hat", "status"):
        np.testing.assert_array_equal(getattr(got, k), getattr(ref, k), err_msg=k)
    ref_half = simulate_task("panda_payload", duration=T_PANDA, law="adaptive", nominal_scale=0.4)
    np.testing.assert_array_equal(results[("model_x0.5", "adaptive")].tau, ref_half.tau)
    for _, row in table.iterrows():
        m = results[(row["condition"], row["law"])].metrics()
        for col, key in (("max_error_mm", "max_e_mm"), ("torque_ratio", "torque_ratio"),
                         ("chattering_Nm", "chattering"), ("max_error_after_event_mm", "max_e_after_event_mm")):
            assert row[col] == pytest.approx(m[key], rel=1e-12, abs=1e-12), col
        assert (math.isnan(row["recovery_s"]) and math.isnan(m["recovery_s"])) or \
            row["recovery_s"] == pytest.approx(m["recovery_s"], abs=1e-12)
    # The metrics-only batch gives the same numbers as the full-log runs.
    df = study.run_specs(study.make_specs(["proposed", "adaptive"], ["nominal", "model_x0.5"], base="panda_payload",
                                          duration=T_PANDA), progress=False)
    cols = ["max_error_mm", "rms_error_mm", "torque_ratio", "chattering_Nm", "peak_tau_Nm"]
    np.testing.assert_allclose(df[cols].to_numpy(float), table[cols].to_numpy(float), rtol=1e-12)


@pytest.mark.parametrize("scenario", ["panda_payload", "ur5_pose"])
def test_the_noisy_sensor_loop_is_the_scenario_loop(scenario):
    """With X noise the controller reads the measured tip position (ChainTaskSimulation's
    tip sensor) instead of its own forward kinematics; with a noise too small to move a
    coordinate (1e-300 m) it must give the noiseless run to the bit."""
    base = {"scenario": scenario, "law": "proposed", "duration": 1.5}
    a, b = _core.study_task_simulate([base, {**base, "x_noise_std": 1e-300}])
    for k in ("t", "q", "qd", "tau", "e_p", "e_o", "P_hat", "status"):
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)


@pytest.mark.parametrize("cond,field", [("delay_2", "delay_samples"), ("encoder_12bit", "encoder_resolution"),
                                        ("step_5Nm", "disturbance"), ("payload_x2", "payload"),
                                        ("noise_0.1mm_filtered", "x_filter")])
def test_a_condition_that_does_not_apply_names_its_field(cond, field):
    with pytest.raises(ValueError, match=rf"\b{field}\b does not apply to panda_payload"):
        study.make_specs(["proposed"], [cond], base="panda_payload")


def test_task_only_conditions_are_refused_on_the_two_link_arm():
    with pytest.raises(ValueError, match="payload_mass does not apply to the two-link"):
        study.build_scenario(study.make_specs(["proposed"], ["payload_3kg"])[0])
    with pytest.raises(ValueError, match="has no field 'wind'"):
        _core.study_task_run_metrics([{"scenario": "panda_payload", "wind": 1.0}])
    with pytest.raises(ValueError, match="TaskStudySpec.friction_scale"):
        _core.study_task_run_metrics([{"scenario": "ur5_pose", "friction_scale": -1.0}])
    with pytest.raises(ValueError, match="law must be one of"):
        _core.study_task_run_metrics([{"scenario": "ur5_pose", "law": "lqr"}])


def test_pd_gravity_gains_come_from_the_nominal_model_only():
    """Kp = alpha Kd, and neither moves when the true plant (link masses, payload,
    friction) is drawn differently: the gains see the nominal model and q0 only."""
    base = {"scenario": "panda_payload", "law": "pd_gravity", "duration": 0.01}
    a, b = _core.study_task_simulate([base, {**base, "link_mass_scale": 1.3, "payload_scale": 0.5,
                                             "friction_scale": 2.0}])
    np.testing.assert_array_equal(a["Kd"], b["Kd"])
    np.testing.assert_array_equal(a["Kp"], b["Kp"])
    np.testing.assert_allclose(a["Kp"], 40.0 * np.asarray(a["Kd"]), rtol=1e-15)  # the scenario's alpha = 40
    assert (np.asarray(a["Kd"]) > 0).all() and len(a["Kd"]) == 3
    u = _core.study_task_simulate([{**base, "scenario": "ur5_pose"}])[0]
    assert len(u["Kd"]) == 6 and (np.asarray(u["Kd"]) > 0).all()
    # The true plant differs, the nominal model does not: nominal_scale absorbs the draw.
    assert b["nominal_scale"] == pytest.approx(0.8 / 1.3)


def test_conditions_reach_the_run():
    names = ["nominal", "friction_x3", "payload_none", "effort_x0.5", "torque_30Nm", "rate_2kHz", "noise_0.01mm"]
    table, res = study.compare(["proposed"], names, base="panda_payload", duration=T_PANDA, progress=False)
    t = table.set_index("condition")
    assert not t.loc["payload_none", "event"] and math.isnan(t.loc["payload_none", "recovery_s"])
    assert t.loc["nominal", "event"]
    assert t.loc["effort_x0.5", "torque_ratio"] <= 0.5 + 1e-12
    eff = np.asarray(res[("nominal", "proposed")].effort)
    np.testing.assert_array_equal(res[("torque_30Nm", "proposed")].meta["tau_max"], np.minimum(eff, 30.0))
    assert np.abs(res[("torque_30Nm", "proposed")].tau).max() <= 30.0 + 1e-12
    assert res[("rate_2kHz", "proposed")].dt == pytest.approx(5e-4)
    assert not np.array_equal(res[("friction_x3", "proposed")].tau, res[("nominal", "proposed")].tau)
    # Noise on the measured tip position: reproducible from the seed, different between seeds.
    spec = study.make_specs(["proposed"], ["noise_0.1mm"], base="panda_payload", duration=1.0, seed=4)
    a = study.run_specs(spec, progress=False)
    b = study.run_specs(spec, progress=False)
    c = study.run_specs(study.make_specs(["proposed"], ["noise_0.1mm"], base="panda_payload", duration=1.0, seed=5),
                        progress=False)
    pd.testing.assert_frame_equal(a, b)
    assert a["chattering_Nm"].iloc[0] != c["chattering_Nm"].iloc[0]
    # the noise reaches the torque (through the derived complementary tip filter of
    # rac/sensor.hpp, which holds 0.1 mm at about 0.1 N m/sample instead of 2.1)
    assert a["chattering_Nm"].iloc[0] > 2 * t.loc["nominal", "chattering_Nm"]


def test_ur5_pose_orientation_error_and_draws():
    df = study.run_specs(study.make_specs(["proposed", "pd_gravity"], ["nominal"], runs=2, spread=0.2, seed=1,
                                          base="ur5_pose", duration=2.0), progress=False)
    assert list(df["scenario"].unique()) == ["ur5_pose"]
    assert len(set(df["link_mass_scale"])) == 2  # two draws, each met by both laws
    assert (df.groupby("seed")["link_mass_scale"].nunique() == 1).all()
    p = df[df["law"] == "proposed"]
    assert (p["max_error_deg"] < 0.1).all() and (p["max_error_mm"] < 1.0).all() and p["tracking_met"].all()
    # The tool is there from t = 0: part of the plant, no event, no recovery asked for.
    assert not df["event"].any() and df["recovery_s"].isna().all() and df["recovery_met"].all()
    assert df["max_error_after_event_mm"].isna().all()
    summ = study.summarize(df)
    assert list(summ["law"]) == ["proposed", "pd_gravity"] and (summ["runs"] == 2).all()
    assert "max_error_deg_max" in summ and "torque_ratio_max" in summ


def test_executor_gives_the_same_table():
    specs = study.make_specs(["proposed", "robust"], ["nominal", "friction_x3"], runs=2, spread=0.3,
                             base="panda_payload", duration=1.0)
    ref = study.run_specs(specs, progress=False)
    with ThreadPoolExecutor(2) as ex:
        got = study.run_specs(specs, executor=ex, threads=2, progress=False)
    pd.testing.assert_frame_equal(ref, got, check_dtype=False)
    with pytest.raises(ValueError, match="mix two-link and task"):
        study.run_specs(specs + study.make_specs(["proposed"], ["nominal"], duration=0.5), progress=False)


def test_cli_sweep_and_compare_on_a_task_scenario(tmp_path):
    out = tmp_path / "sweep"
    rc = study.cli_sweep(["--base", "panda_payload", "--runs", "2", "--laws", "proposed,pd_gravity", "--conditions",
                          "nominal,friction_x3", "--duration", "1.5", "--out", str(out), "--quiet"])
    assert rc == 0
    runs = pd.read_csv(out / "runs.csv")
    assert len(runs) == 8 and set(runs["scenario"]) == {"panda_payload"}
    assert np.isfinite(runs[["max_error_mm", "rms_error_mm", "torque_ratio", "chattering_Nm"]].to_numpy()).all()
    assert (out / "study_box_rms.png").exists() and (out / "study_success.png").exists()
    out = tmp_path / "compare"
    r = subprocess.run([sys.executable, "-m", "rac", "compare", "--scenario", "ur5_pose", "--laws", "proposed,robust",
                        "--conditions", "nominal,noise_0.01mm", "--duration", "1.5", "--out", str(out), "--quiet"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    table = pd.read_csv(out / "compare.csv")
    assert len(table) == 4 and table["max_error_deg"].notna().all()
    for f in ("study_error_overlays.png", "study_orientation_overlays.png", "study_task_metrics.png",
              "study_compare_success.png"):
        assert (out / f).exists(), f


def test_cli_exit_codes_for_what_does_not_apply(tmp_path):
    r = subprocess.run([sys.executable, "-m", "rac", "compare", "--scenario", "panda_payload", "--conditions",
                        "nominal,delay_2", "--out", str(tmp_path)], capture_output=True, text=True)
    assert r.returncode == 2 and "delay_samples does not apply to panda_payload" in r.stderr, r.stderr
    with pytest.raises(SystemExit) as e:
        study.cli_sweep(["--base", "ur5_pose", "--preset", "noise_tradeoff", "--out", str(tmp_path)])
    assert e.value.code == 2
    with pytest.raises(SystemExit) as e:
        study.cli_compare(["--scenario", "kuka", "--out", str(tmp_path)])
    assert e.value.code == 2


def test_figures_have_readable_labels(monkeypatch, tmp_path):
    """Every study figure: axis labels with units, laws and conditions by their
    readable names in legends, tick labels and titles, no identifier left."""
    texts = []

    def keep(fig, path):
        for ax in fig.axes:
            texts.extend([ax.get_xlabel(), ax.get_ylabel(), ax.get_title()])
            texts.extend(t.get_text() for t in ax.get_xticklabels())
            if ax.get_legend() is not None:
                texts.extend(t.get_text() for t in ax.get_legend().get_texts())
        if fig._suptitle is not None:
            texts.append(fig._suptitle.get_text())
        import matplotlib.pyplot as plt

        plt.close(fig)
        return path

    monkeypatch.setattr(study.figures, "_save", keep)
    table, res = study.compare(study.LAWS, ["nominal", "noise_0.01mm"], base="ur5_pose", duration=1.2, progress=False)
    table.insert(0, "scenario", "ur5_pose")
    study.plot_error_overlays(res, tmp_path / "a.png")
    study.plot_error_overlays(res, tmp_path / "b.png", orientation=True)
    study.plot_task_metrics(table, tmp_path / "c.png")
    study.plot_success(table.assign(success_rate=table["success"].astype(float)), tmp_path / "d.png")
    df = study.run_specs(study.make_specs(["proposed", "pd_gravity"], ["nominal", "noise_0.1mm"], duration=0.5),
                         progress=False)
    study.plot_box_rms(df, tmp_path / "e.png")
    agg = pd.DataFrame({"family": ["alpha_beta", "alpha_beta", "noise-free"], "value": [0.5, 0.3, 0.0],
                        "rms_error_mm": [0.2, 0.21, 0.19], "chattering_Nm": [2.0, 1.0, 0.01]})
    study.plot_tradeoff(agg, tmp_path / "f.png")
    joined = "\n".join(texts)
    for ident in ("pd_gravity", "computed_torque", "x_noise_std", "noise_0.01mm", "noise_0.1mm", "alpha_beta",
                  "noise-free", "rms_error_mm"):
        assert ident not in joined, ident
    for readable in ("PD + gravity", "computed torque", "X noise 0.01 mm", "[mm]", "[deg]", "[s]", "[N m"):
        assert readable in joined, readable
