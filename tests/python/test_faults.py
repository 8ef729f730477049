"""Faults and bad configurations from Python (issue 13, docs/faults.md): nothing aborts
the process, every failure is raised as the right exception naming what failed, Ctrl-C
stops a long run or a batch promptly, and the fault policies keep the arm up."""

import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

import rac
from rac import _core


def short(**edits):
    sc = _core.tuned_scenario()
    sc.duration = 0.2
    for key, value in edits.items():
        obj = sc
        *path, last = key.split(".")
        for p in path:
            obj = getattr(obj, p)
        setattr(obj, last, value)
    return sc


# --- validation that bounds what a configuration may ask for ---------------------------
def test_scenario_refuses_what_it_cannot_run():
    with pytest.raises(ValueError, match=r"^Scenario.duration / controller.dt = .* periods, above the 1e10"):
        short(**{"controller.dt": 1e-300}).validate()
    with pytest.raises(ValueError, match=r"ask for a log of 1e\+09 rows x 156 B = 1\.56e\+11 bytes .*max_log_bytes"):
        short(duration=1e6).validate()
    sc = short(duration=1e6, log_every=1000)
    sc.validate()
    assert sc.log_rows() == 1_000_001
    with pytest.raises(ValueError, match="max_log_bytes"):
        short(max_log_bytes=100.0).validate()


def test_derived_quantities_and_setters_are_validated():
    cfg = _core.ControllerConfig()
    k = cfg.known
    k.l1 = k.l2 = k.m1 = k.m2 = 1e200
    cfg.known = k
    with pytest.raises(ValueError, match="ControllerConfig.known gives a non-finite theta_k"):
        _core.Controller(cfg)
    c = _core.Controller(_core.tuned_scenario().controller)
    for bad, rule in [(np.full(5, np.nan), "finite"), (np.full(5, -1.0), r"inside \[P_min, P_max\]")]:
        with pytest.raises(ValueError, match=rf"^Controller.set_P_hat: P_hat must .*{rule}"):
            c.P_hat = bad
    assert np.array_equal(c.P_hat, np.zeros(5))  # refused: the estimate is kept


def test_torque_limit_does_not_hide_a_non_finite_torque():
    cfg = _core.ControllerConfig(torque_limit=True, tau_max=35.0)
    k = cfg.known
    k.l1 = k.l2 = k.m1 = k.m2 = 1e101  # theta_k ~ 1e303: finite, but M_k qdd_p overflows
    cfg.known = k
    c = _core.Controller(cfg)
    tau = c.step(np.array([0.3, 0.9]), np.zeros(2), np.array([1.0, 1.0]), np.array([1.0, 1.0]), np.zeros(2),
                 np.array([9e5, -9e5]))  # before issue 13: tau_max and SATURATED only
    assert c.status & _core.status.FAULT_NUMERICAL
    assert np.all(np.isfinite(tau)) and np.all(np.abs(tau) <= 35.0)


# --- batches: exceptions from runs and callbacks, nothing aborts ------------------------
def test_batch_names_the_invalid_run_before_any_work():
    for fn in (_core.simulate_batch, _core.study_run_metrics):
        with pytest.raises(ValueError, match=r": run 1 of 2: Scenario.duration / controller.dt"):
            fn([short(), short(**{"controller.dt": 1e-300})], 2)


def _huge_log_fits_no_memory():
    # 1e10 rows: the first vector alone (80 GB) exceeds this machine's memory, so the
    # allocation fails at once (nothing is touched); skip where that cannot be known.
    try:
        with open("/proc/meminfo") as f:
            mem = {line.split(":")[0]: int(line.split()[1]) * 1024 for line in f}
        with open("/proc/sys/vm/overcommit_memory") as f:
            mode = int(f.read())
    except (OSError, ValueError, IndexError):
        return False
    return mode in (0, 2) and mem["MemTotal"] + mem.get("SwapTotal", 0) < 60e9


@pytest.mark.skipif(not _huge_log_fits_no_memory(), reason="needs a machine whose memory an 80 GB request exceeds")
def test_batch_memory_error_names_the_run_and_does_not_abort():
    big = short(duration=1e6, **{"controller.dt": 1e-4})
    big.max_log_bytes = 1e15
    for fn in (_core.simulate_batch, _core.study_run_metrics):
        with pytest.raises(MemoryError, match=r"run 1 of 2"):
            fn([short(), big], 2)
    with pytest.raises(MemoryError, match="cannot be allocated"):
        _core.simulate(big)


@pytest.mark.parametrize("fn", ["simulate_batch", "study_run_metrics"])
@pytest.mark.parametrize("exc", [ValueError("boom from the callback"), KeyboardInterrupt("stop from the callback")])
def test_progress_callback_exception_stops_the_batch_and_is_re_raised(fn, exc):
    calls = []

    def cb(n):
        calls.append(n)
        raise exc

    scs = [short(duration=10.0, log_every=100) for _ in range(40)]
    t0 = time.perf_counter()
    with pytest.raises(type(exc), match=str(exc)):
        getattr(_core, fn)(scs, 2, progress=cb)
    elapsed = time.perf_counter() - t0
    assert len(calls) == 1  # called once (after the first 20 ms), then the batch stopped
    # the remaining runs were not executed: far less than the batch's cost on 2 threads
    one = time.perf_counter()
    _core.simulate(scs[0])
    one = time.perf_counter() - one
    assert elapsed < 0.5 * 40 * one / 2, (elapsed, one)


def test_progress_reports_every_run():
    seen = []
    _core.study_run_metrics([short() for _ in range(7)], 2, progress=seen.append)
    assert sum(seen) == 7
    seen.clear()
    out = _core.simulate_batch([short() for _ in range(5)], 2, progress=seen.append)
    assert sum(seen) == 5 and len(out) == 5


# --- Ctrl-C ---------------------------------------------------------------------------
CHILD = textwrap.dedent("""
    import signal, sys, time
    # A child of a background job (a CI runner's) starts with SIGINT ignored, and Python
    # then installs no KeyboardInterrupt handler: restore it, as in an interactive session.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    from rac import _core
    sc = _core.tuned_scenario()
    sc.duration = 20000.0          # 2e7 periods: tens of seconds
    sc.log_every = 1000
    what = sys.argv[1]
    print("ready", flush=True)
    try:
        if what == "simulate":
            _core.simulate(sc)
        elif what == "batch":
            _core.simulate_batch([sc, sc, sc], 2)
        else:
            _core.study_run_metrics([sc, sc, sc], 2)
    except KeyboardInterrupt:
        print("interrupted", time.perf_counter(), flush=True)
        sys.exit(0)
    print("finished", flush=True)
    sys.exit(1)
""")


@pytest.mark.skipif(sys.platform == "win32", reason="SIGINT to a child process")
@pytest.mark.parametrize("what", ["simulate", "batch", "study"])
def test_ctrl_c_stops_a_long_run_promptly(what):
    p = subprocess.Popen([sys.executable, "-c", CHILD, what], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True)
    try:
        assert p.stdout.readline().strip() == "ready"
        time.sleep(0.4)  # inside the C++ call
        t_kill = time.perf_counter()
        p.send_signal(signal.SIGINT)
        line = p.stdout.readline().split()
        latency = time.perf_counter() - t_kill
        p.wait(timeout=30)
        err = p.stderr.read()
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
        p.stdout.close()
        p.stderr.close()
    assert line and line[0] == "interrupted", err
    assert p.returncode == 0
    # The run checks every 20 ms; the figure includes the child's wake-up on a shared VM.
    print(f"{what}: Ctrl-C -> KeyboardInterrupt in {latency * 1e3:.0f} ms")
    assert latency < 1.0


# --- the fault policies keep the arm up -------------------------------------------------
def _dropout_run(policy, duration_s, joints=False):
    sc = _core.tuned_scenario()
    sc.duration = 3.0
    sc.controller.fault_policy = policy
    sc.sensor.dropout_start = 1.5
    sc.sensor.dropout_duration = duration_s
    sc.sensor.dropout_joints = joints
    d = _core.simulate(sc)
    t, e, st = d["t"], d["e"], d["status"]
    w = t >= 1.5
    return 1e3 * np.max(np.hypot(e[w, 0], e[w, 1])), st[(t >= 1.5) & (t < 1.5 + duration_s)]


def test_dropout_gravity_policy_holds_the_arm_better_than_nominal_gravity():
    drop_nom, st_nom = _dropout_run("nominal_gravity", 0.1)
    drop_grav, st_grav = _dropout_run("gravity", 0.1)
    drop_hold, st_hold = _dropout_run("hold", 0.1)
    assert np.all(st_nom & _core.status.FAULT_NONFINITE)
    assert not np.any(st_nom & (_core.status.SAFE_GRAVITY | _core.status.SAFE_HOLD))
    assert np.all(st_grav & _core.status.SAFE_GRAVITY) and np.all(st_grav & _core.status.SAFE_DAMPED)
    assert np.all(st_hold[:50] & _core.status.SAFE_HOLD) and np.all(st_hold[50:] & _core.status.SAFE_GRAVITY)
    assert drop_grav < 0.5 * drop_nom, (drop_grav, drop_nom)
    assert drop_hold < drop_nom, (drop_hold, drop_nom)
