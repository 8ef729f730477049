"""Timing benchmarks of rac from Python, against what users would pick instead.

``rac bench`` measures, in one run on one machine:

- ``Controller.step()`` per call against ``Controller._floor`` (a bound method with
  the same signature that does nothing: the binding's cost floor) and
  ``step_into`` (writes into a preallocated array);
- ``rac.simulate()`` for 1, 10, 100 and 1000 s: wall time and memory (RSS growth
  sampled by psutil, and the bytes of the returned arrays), with every sample
  logged and with ``log_every=100``;
- a batch of independent runs through ``_core.simulate_batch`` on 1 and 2 threads;
- ``task``: the 10 s Panda closed loop ``rac.simulate("panda_payload")`` (10 000
  controller steps at 1 kHz, the plant's RK4 steps, the load identifier) against MuJoCo's rollout of
  the bare Panda plant (the same URDF as ``rac.mujoco`` loads it, RK4 at
  ``dt / substeps``, no controller) in the same process, plus where the time of the
  Python call goes (scenario set-up, the C++ loop, the wrapping into TaskResult);
- peers, when the ``bench/`` folder of a source checkout is found (``--bench-dir``):
  plain NumPy (``bench/numpy_peer.py``), MuJoCo (``bench/mujoco_peer.py``) and
  Pinocchio (``bench/pinocchio_peer.py``); ratios are of figures of the same run.

Figures are medians over repeats; nothing here asserts a time. The JSON written
by ``--out`` holds the raw figures, the machine, the command line and the run's
provenance (:func:`provenance`: the git commit and dirty flag of the source tree, the
rac version, the compiler of the extension module, the CPU and its frequency, the load
average at the start and the date), which ``bench/report.py`` checks before it writes a
README table.
"""

from __future__ import annotations

import argparse
import gc
import importlib
import json
import os
import pathlib
import platform
import sys
import threading
import time
from typing import Callable

import numpy as np

from . import _core

__all__ = ["cli_main", "run", "per_call_ns", "bench_controller", "bench_simulate", "bench_batch", "bench_task",
           "bench_peers", "machine", "provenance"]

#: The groups of ``rac bench`` (``--only``), in the order they run.
GROUPS = ("controller", "simulate", "batch", "task", "peers")


def _median(xs):
    xs = sorted(xs)
    return xs[len(xs) // 2]


def _row(group, name, value, unit, note="", **extra):
    return {"group": group, "name": name, "value": float(value), "unit": unit, "note": note, **extra}


def machine() -> dict:
    """CPU model, core count, Python and library versions."""
    cpu = ""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        cpu = platform.processor()
    versions = {"python": platform.python_version(), "numpy": np.__version__}
    for mod in ("rac", "mujoco", "pinocchio", "psutil"):
        try:
            versions[mod] = importlib.import_module(mod).__version__
        except Exception:  # noqa: BLE001 - optional
            pass
    return {"cpu": cpu, "logical_cpus": os.cpu_count(), "platform": platform.platform(), "versions": versions}


def _git_state(path: pathlib.Path) -> tuple[str, bool, pathlib.Path] | None:
    """(full commit, dirty, top folder) of the git work tree holding `path`, or None.
    Dirty: a tracked file differs from HEAD (bench/results/ excluded: the benchmarks
    write there)."""
    import subprocess

    try:
        run = lambda *a: subprocess.run(["git", "-C", str(path), *a], capture_output=True, text=True,  # noqa: E731
                                        timeout=10)
        top = run("rev-parse", "--show-toplevel")
        head = run("rev-parse", "HEAD")
        if top.returncode or head.returncode:
            return None
        root = pathlib.Path(top.stdout.strip())
        st = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no", "--", ".",
                             ":(exclude)bench/results"], capture_output=True, text=True, timeout=10)
        return head.stdout.strip(), bool(st.stdout.strip()) or st.returncode != 0, root
    except (OSError, subprocess.SubprocessError):
        return None


def _elf_comment(path: str) -> str:
    """The .comment section of an ELF file (the compiler's identification, e.g. 'GCC:
    (Debian 12.2.0-14) 12.2.0'), '' if it has none or is not a 64-bit little-endian ELF."""
    import struct

    try:
        with open(path, "rb") as f:
            h = f.read(64)
            if h[:4] != b"\x7fELF" or h[4] != 2 or h[5] != 1:
                return ""
            shoff, = struct.unpack_from("<Q", h, 0x28)
            shentsize, shnum, shstrndx = struct.unpack_from("<HHH", h, 0x3A)
            f.seek(shoff)
            sh = f.read(shentsize * shnum)
            sec = [struct.unpack_from("<IIQQQQ", sh, k * shentsize) for k in range(shnum)]
            f.seek(sec[shstrndx][4])
            names = f.read(sec[shstrndx][5])
            for name, _type, _flags, _addr, off, size in sec:
                if names[name:names.index(b"\0", name)] == b".comment":
                    f.seek(off)
                    parts = [x.decode(errors="replace") for x in f.read(size).split(b"\0") if x]
                    return "; ".join(dict.fromkeys(parts))
    except (OSError, ValueError, struct.error, IndexError):
        pass
    return ""


def _cpuinfo(key: str) -> str:
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith(key):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return ""


def provenance(bench_dir: str | os.PathLike | None = None) -> dict:
    """What is measured, how it was built, where and when it runs: the git commit (full
    hash) and dirty flag of the tree rac is imported from (or, for an installed wheel,
    of the source checkout holding `bench_dir`, which ``commit_source`` then says: the
    wheel does not record the commit it was built from), the rac version, the compiler
    of rac._core (its ELF .comment) and the build type pyproject.toml gives it, the CPU
    model and frequency, the load average now and the UTC date. Take it at the start."""
    from . import __version__

    pkg = pathlib.Path(__file__).resolve().parent
    state, source = _git_state(pkg), f"the git tree rac is imported from ({pkg})"
    if state is None and bench_dir is not None:
        state = _git_state(pathlib.Path(bench_dir))
        source = (f"the source checkout of {pathlib.Path(bench_dir).resolve()}; rac itself is installed at {pkg} "
                  "(a wheel does not record the commit it was built from: assumed built from this checkout)")
    root = state[2] if state else None
    build_type = "unknown"
    if root is not None and (root / "pyproject.toml").is_file():
        for line in (root / "pyproject.toml").read_text().splitlines():
            if line.strip().startswith("cmake.build-type"):
                build_type = line.split("=", 1)[1].strip().strip('"')
    try:
        load = " ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:
        load = "n/a"
    return {
        "commit": state[0] if state else "unknown", "dirty": state[1] if state else True,
        "commit_source": source if state else "not a git checkout: commit unknown",
        "rac_version": __version__,
        "compiler": _elf_comment(_core.__file__) or "unknown",
        "flags": f"not recorded by the module; pyproject.toml: cmake.build-type = {build_type}",
        "build_type": build_type, "python": platform.python_version(),
        "cpu": _cpuinfo("model name") or platform.processor(), "cpu_mhz": _cpuinfo("cpu MHz"),
        "logical_cpus": os.cpu_count(), "load_average_start": load,
        "date_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }


def per_call_ns(f: Callable, args: tuple, n: int, repeat: int) -> float:
    """Median over `repeat` loops of n calls of f(*args): ns per call (loop overhead included)."""
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter_ns()
        for _k in range(n):
            f(*args)
        ts.append((time.perf_counter_ns() - t0) / n)
    return _median(ts)


# ---- Controller.step --------------------------------------------------------------------------


def bench_controller(n: int = 100_000, repeat: int = 7) -> list[dict]:
    """step(), _floor() and step_into() per call, interleaved in the same run."""
    sc = _core.paper_scenario()
    ctrl = _core.Controller(sc.controller)
    q = np.asarray(sc.q0, dtype=float)
    qd = np.zeros(2)
    X = np.asarray(_core.forward_kinematics(1.0, 1.0, q))
    Xd, Xd_dot, Xd_ddot = (np.asarray(a) for a in sc.path(0.0))
    args = (q, qd, X, Xd, Xd_dot, Xd_ddot)
    tau = np.zeros(2)
    empty = lambda *a: None  # noqa: E731 - the Python call floor
    # Interleave the three so that frequency drift hits all of them alike.
    step, floor, into, py = [], [], [], []
    for _ in range(repeat):
        ctrl.reset()
        step.append(per_call_ns(ctrl.step, args, n, 1))
        floor.append(per_call_ns(ctrl._floor, args, n, 1))
        ctrl.reset()
        into.append(per_call_ns(ctrl.step_into, (tau,) + args, n, 1))
        py.append(per_call_ns(empty, args, n, 1))
    s, f, i, p = _median(step), _median(floor), _median(into), _median(py)
    return [
        _row("controller", "Controller.step()", s, "ns/call", "6 numpy (2,) arrays in, tau array out"),
        _row("controller", "Controller._floor() (binding floor)", f, "ns/call",
             "reads the 6 arrays as step() does and returns a (2,) array; no controller"),
        _row("controller", "Controller.step_into()", i, "ns/call", "tau written into a preallocated array"),
        _row("controller", "empty Python function, same args", p, "ns/call", "interpreter call floor"),
        _row("controller", "step / floor", s / f, "ratio", "target <= 1.2"),
        _row("controller", "step - floor (work seen from Python)", s - f, "ns/call"),
    ]


# ---- simulate() ---------------------------------------------------------------------------------


class _RssPeak:
    """Samples the process RSS in a thread (the GIL is released during simulate)."""

    def __init__(self, period_s: float = 5e-4):
        import psutil

        self._p = psutil.Process()
        self._period = period_s
        self.base = self._p.memory_info().rss
        self.peak = self.base
        self._stop = threading.Event()
        self._t = threading.Thread(target=self._run, daemon=True)

    def _run(self):
        while not self._stop.is_set():
            self.peak = max(self.peak, self._p.memory_info().rss)
            time.sleep(self._period)

    def __enter__(self):
        self._t.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self._t.join()
        self.peak = max(self.peak, self._p.memory_info().rss)


def _have_psutil() -> bool:
    try:
        import psutil  # noqa: F401
    except ImportError:
        return False
    return True


def bench_simulate_pair(rounds: int = 21, duration: float = 10.0) -> list[dict]:
    """rac.simulate('paper') and rac.simulate('tuned') interleaved (paper, tuned, paper, ...),
    the ratio the median of the per-round ratios (issue 24: the composite estimator's cost)."""
    from .run import simulate

    tp, tt = [], []
    for _ in range(rounds):
        for name, ts in (("paper", tp), ("tuned", tt)):
            gc.collect()
            t0 = time.perf_counter()
            r = simulate(name, duration=duration)
            ts.append(time.perf_counter() - t0)
            del r
    ratio = _median([b / a for a, b in zip(tp, tt)])
    return [_row("simulate", f"simulate('paper', {duration:g} s) (interleaved with tuned)", _median(tp) * 1e3, "ms",
                 f"min {min(tp) * 1e3:.3g} ms of {rounds}", round_ms=[x * 1e3 for x in tp]),
            _row("simulate", f"simulate('tuned', {duration:g} s) (interleaved with paper)", _median(tt) * 1e3, "ms",
                 f"min {min(tt) * 1e3:.3g} ms of {rounds}", round_ms=[x * 1e3 for x in tt]),
            _row("simulate", f"simulate tuned / paper ({duration:g} s, interleaved)", ratio, "ratio",
                 f"median of {rounds} per-round ratios; target <= 1.3 (issue 24)")]


def bench_simulate(durations=(1.0, 10.0, 100.0, 1000.0), log_every_long: int = 100, repeat: int = 21,
                   scenario: str = "tuned", progress: Callable[[], None] | None = None) -> list[dict]:
    """Wall time and memory of rac.simulate() per duration, full log and decimated."""
    from .run import simulate

    rows = []
    for every in (1, log_every_long):
        for d in durations:
            # Many repeats of the short runs (a noisy 2-core VM), a few of the long ones.
            reps = repeat if d <= 10 else (min(repeat, 5) if d <= 100 else min(repeat, 3))
            ts = []
            for _ in range(reps):
                gc.collect()
                t0 = time.perf_counter()
                r = simulate(scenario, duration=d, log_every=every)
                ts.append(time.perf_counter() - t0)
                del r
            gc.collect()
            _core._log_pool_clear()  # the RSS run writes into fresh memory, not recycled logs
            rss = float("nan")
            if _have_psutil():
                with _RssPeak() as m:
                    r = simulate(scenario, duration=d, log_every=every)
                rss = (m.peak - m.base) / 2**20
            else:
                r = simulate(scenario, duration=d, log_every=every)
            nbytes = sum(getattr(r, k).nbytes for k in ("t", "q", "qd", "X", "Xd", "e", "tau", "P_hat", "V", "status"))
            n = len(r.t)
            del r
            gc.collect()
            rows.append(_row("simulate", f"simulate('{scenario}', {d:g} s, log_every={every})", _median(ts) * 1e3, "ms",
                             f"{n} rows, arrays {nbytes / 2**20:.2f} MiB, RSS growth {rss:.2f} MiB; min {min(ts) * 1e3:.3g} ms "
                             f"of {reps}",
                             duration_s=d, log_every=every, rows=n, array_MiB=nbytes / 2**20, rss_growth_MiB=rss,
                             repeats=reps, per_step_ns=_median(ts) / (d / 1e-3) * 1e9))
            if progress:
                progress()
    return rows


# ---- batch ----------------------------------------------------------------------------------------


def bench_batch(runs: int = 16, duration: float = 10.0, repeat: int = 3) -> list[dict]:
    """_core.simulate_batch of `runs` independent tuned scenarios on 1 and 2 threads."""
    scs = []
    for k in range(runs):
        sc = _core.tuned_scenario()
        sc.duration = duration
        sc.path = _core.Path.circle(np.array([1.0, 1.0]), 0.2, 1.0 + 0.01 * k)
        scs.append(sc)
    ts = {1: [], 2: []}
    for _ in range(repeat):  # interleaved: load from other processes hits both alike
        for threads in (1, 2):
            t0 = time.perf_counter()
            _core.simulate_batch(scs, threads)
            ts[threads].append(time.perf_counter() - t0)
    t = {k: _median(v) for k, v in ts.items()}
    best = {k: min(v) for k, v in ts.items()}
    note = f"target >= 1.8 on {os.cpu_count()} cores; load average {_loadavg()}"
    return [
        _row("batch", f"simulate_batch {runs} x {duration:g} s, threads=1", t[1] * 1e3, "ms", f"min {best[1] * 1e3:.1f} ms"),
        _row("batch", f"simulate_batch {runs} x {duration:g} s, threads=2", t[2] * 1e3, "ms", f"min {best[2] * 1e3:.1f} ms"),
        _row("batch", "speed-up threads=2 / threads=1 (medians)", t[1] / t[2], "ratio", note),
        _row("batch", "speed-up threads=2 / threads=1 (minima)", best[1] / best[2], "ratio",
             "least-disturbed repeat of each"),
    ]


def _loadavg() -> str:
    try:
        return " ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:
        return "n/a"


# ---- task scenarios (N-joint arms) ------------------------------------------------------------------


def _mujoco_panda_rollout(steps: int, repeat: int) -> tuple[list[float], dict]:
    """mujoco.rollout of the bare Panda plant for `steps` mj_step: the model of
    rac.mujoco.MujocoChainPlant (same URDF, timestep dt / substeps, RK4, constraints and
    contacts off), from the scenario's q0 at rest, no actuator and no control."""
    import mujoco
    from mujoco import rollout

    from .mujoco import MujocoChainPlant

    loop = _core.task_loop("panda_payload")
    plant = MujocoChainPlant(loop)
    plant.set_state(np.asarray(loop.q0), np.zeros(plant.n))
    m, d = plant.model, plant.data
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    x0 = np.empty(mujoco.mj_stateSize(m, spec))
    mujoco.mj_getState(m, d, x0, spec)
    ctrl = np.zeros((1, steps, m.nu))
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        rollout.rollout(m, d, x0[None, :], ctrl)
        ts.append(time.perf_counter() - t0)
    info = {"timestep_s": float(m.opt.timestep), "integrator": "RK4", "nv": int(m.nv), "nu": int(m.nu),
            "simulated_s": steps * float(m.opt.timestep)}
    return ts, info


def bench_task(repeat: int = 21, duration: float = 10.0, progress: Callable[[], None] | None = None) -> list[dict]:
    """rac.simulate('panda_payload') against MuJoCo's rollout of the bare Panda, same process."""
    from .run import simulate
    from .task_scenarios import TaskResult

    rows = []
    steps = int(round(duration / 1e-3))
    # Interleaved: each repeat times every piece once, so that load hits them alike.
    full, core, setup, wrap = [], [], [], []
    for _ in range(repeat):
        gc.collect()
        full.append(_timed(lambda: simulate("panda_payload", duration=duration)))
        t0 = time.perf_counter()
        d = _core.simulate_chain(_panda_spec(duration))
        core.append(time.perf_counter() - t0)
        wrap.append(_timed(lambda: TaskResult.from_core(d, name="panda_payload")))
        del d
        setup.append(_timed(lambda: _core.simulate_chain(_panda_spec(1e-3))))
    if progress:
        progress()
    f, c, s, w = (_median(x) * 1e3 for x in (full, core, setup, wrap))
    rows.append(_row("task", f"rac.simulate('panda_payload') {duration:g} s", f, "ms",
                     f"{steps} controller steps at 1 kHz (TaskController<ChainModel<7>, Position3>), "
                     f"{int(_core.task_loop('panda_payload').substeps)} RK4 plant step(s) each, the load identifier, "
                     f"every sample logged, TaskResult; min {min(full) * 1e3:.3g} ms of {repeat}; "
                     "target <= 100 ms", repeats=repeat, per_step_us=f / steps * 1e3))
    rows.append(_row("task", "  of which _core.simulate_chain (C++: set-up + loop + arrays)", c, "ms"))
    rows.append(_row("task", "  of which set-up (simulate_chain of 1 ms: scenario, log allocation, arrays)", s, "ms",
                     "panda_payload_scenario() solves the start by IK and walks the path by IK continuation "
                     "(201 solves) every call"))
    rows.append(_row("task", "  of which the C++ loop (simulate_chain - set-up)", c - s, "ms",
                     f"{(c - s) / steps * 1e3:.2f} us per period: controller step + RK4 plant + load identifier + log"))
    rows.append(_row("task", "  of which TaskResult.from_core (Python wrapping)", w, "ms"))
    mj = None
    try:
        import mujoco  # noqa: F401
        from mujoco import rollout  # noqa: F401
    except ImportError as exc:
        rows.append(_row("task", "MuJoCo rollout of the bare Panda", float("nan"), "", f"skipped: {exc}"))
    else:
        # 10 000 mj_step (the count) and, when rac's plant takes more than one
        # RK4 substep per period, as many mj_step as it takes substeps (the same 10 s).
        loop = _core.task_loop("panda_payload")
        per_period = int(loop.substeps)
        counts = (steps,) if per_period == 1 else (steps, steps * per_period)
        for n in counts:
            ts, info = _mujoco_panda_rollout(n, max(3, repeat // 3))
            mj = mj if mj is not None else _median(ts) * 1e3
            rows.append(_row("task", f"MuJoCo rollout, bare Panda, {n} mj_step", _median(ts) * 1e3, "ms",
                             f"timestep {info['timestep_s'] * 1e3:g} ms RK4 ({info['simulated_s']:g} s simulated), "
                             f"constraints off, nu {info['nu']}, no controller; min {min(ts) * 1e3:.3g} ms",
                             mj_steps=n, **info))
        rows.append(_row("task", f"rac.simulate('panda_payload') / MuJoCo rollout ({steps:,} mj_step)".replace(",", " "),
                         f / mj, "ratio", "target < 1 (faster than MuJoCo's rollout of the bare plant)"))
        if per_period > 1:
            two = rows[-2]["value"]
            rows.append(_row("task", f"rac.simulate('panda_payload') / MuJoCo rollout ({steps * per_period} mj_step, "
                             "the same simulated 10 s)", f / two, "ratio"))
    if progress:
        progress()
    return rows


# ---- peers ------------------------------------------------------------------------------------------


def find_bench_dir(given: str | None = None) -> pathlib.Path | None:
    """bench/ of a source checkout: --bench-dir, $RAC_BENCH_DIR, ./bench, or beside the package source."""
    cands = [given, os.environ.get("RAC_BENCH_DIR"), "bench", pathlib.Path(__file__).resolve().parents[2] / "bench"]
    for c in cands:
        if c and (pathlib.Path(c) / "numpy_peer.py").is_file():
            return pathlib.Path(c).resolve()
    return None


def _import_peer(bench_dir: pathlib.Path, name: str, needs: str | None = None):
    """bench/<name>.py as a module; None (and a skip row in `rows`) if `needs` is not installed."""
    if str(bench_dir) not in sys.path:
        sys.path.insert(0, str(bench_dir))
    if needs:
        importlib.import_module(needs)  # ImportError: the caller reports the peer as skipped
    return importlib.import_module(name)


def _optional_peer(rows: list, bench_dir: pathlib.Path, name: str, needs: str, label: str):
    try:
        return _import_peer(bench_dir, name, needs)
    except ImportError as exc:
        rows.append(_row("peers", label, float("nan"), "", f"skipped: {exc}"))
        return None


def _panda_spec(duration: float) -> dict:
    """panda_payload's scenario as the dict the C++ loop reads, with another duration."""
    from .scenarios import scenario

    sc = scenario("panda_payload")
    sc.duration = duration
    return sc.to_spec()


def _timed(f) -> float:
    t0 = time.perf_counter()
    f()
    return time.perf_counter() - t0


def bench_peers(bench_dir: pathlib.Path, quick: bool = False, progress: Callable[[], None] | None = None) -> list[dict]:
    """NumPy, MuJoCo and Pinocchio peers, with rac measured alongside in the same run."""
    from .run import simulate

    rows = []
    rep = 1 if quick else 3
    dur = 1.0 if quick else 10.0
    rac_ms = _median([_timed(lambda: simulate("paper", duration=dur)) for _ in range(3 if quick else 21)]) * 1e3
    rows.append(_row("peers", f"rac.simulate('paper') {dur:g} s (controller + plant + log)", rac_ms, "ms"))

    np_peer = _import_peer(bench_dir, "numpy_peer")
    chk = np_peer.check(0.2 if quick else 1.0)
    ts = np_peer.time_closed_loop(dur, rep)
    rows.append(_row("peers", f"NumPy closed loop {dur:g} s (bench/numpy_peer.py)", _median(ts) * 1e3, "ms",
                     f"max abs diff to rac over {chk['duration_s']:g} s: q {chk['max_abs_diff_q_rad']:.1e} rad, "
                     f"qd {chk['max_abs_diff_qd_rad_s']:.1e} rad/s, tau {chk['max_abs_diff_tau_Nm']:.1e} N m",
                     check=chk))
    rows.append(_row("peers", "NumPy / rac (closed loop)", _median(ts) * 1e3 / rac_ms, "ratio", "target >= 300"))
    if progress:
        progress()

    mj = _optional_peer(rows, bench_dir, "mujoco_peer", "mujoco", "MuJoCo")
    if mj:
        chk = mj.check_mass_matrix(50 if quick else 200)
        ts = mj.time_python_loop(dur, rep)
        rows.append(_row("peers", f"MuJoCo mj_step RK4 loop from Python {dur:g} s, plant only", _median(ts) * 1e3, "ms",
                         "max abs(M_mj - M_rac) %.1e (rac.mujoco model: point masses with tiny inertia)" % chk["max_abs_diff_M"],
                         check=chk))
        rows.append(_row("peers", "MuJoCo (Python loop) / rac", _median(ts) * 1e3 / rac_ms, "ratio", "target >= 15"))
        tr = mj.time_rollout(dur, rep)
        if tr:
            rows.append(_row("peers", f"MuJoCo mujoco.rollout {dur:g} s, plant only", _median(tr) * 1e3, "ms",
                             "C++ rollout loop, open-loop controls"))
            rows.append(_row("peers", "MuJoCo (rollout) / rac", _median(tr) * 1e3 / rac_ms, "ratio"))
    if progress:
        progress()

    pp = _optional_peer(rows, bench_dir, "pinocchio_peer", "pinocchio", "Pinocchio")
    if pp:
        chk = pp.check(50 if quick else 200)
        rows.append(_row("peers", "Pinocchio vs rac: max abs diff of M, G", max(chk["max_abs_diff_M"], chk["max_abs_diff_G"]),
                         "abs", f"M {chk['max_abs_diff_M']:.1e}, G {chk['max_abs_diff_G']:.1e}", check=chk))
        for r in pp.time_terms(2000 if quick else 20000, 3 if quick else 5):
            rows.append(_row("peers", f"{r['term']} from Python: Pinocchio / rac", r["ratio_pinocchio_over_rac"], "ratio",
                             f"pinocchio {r['pinocchio_ns']:.0f} ns, rac {r['rac_ns']:.0f} ns per call", **r))
    if progress:
        progress()
    return rows


# ---- driver --------------------------------------------------------------------------------------------


def run(quick: bool = False, only: tuple[str, ...] = GROUPS, bench_dir: str | None = None,
        progress: bool = True) -> dict:
    """Run the selected benchmarks; returns the report (machine, results)."""
    durations = (1.0, 10.0) if quick else (1.0, 10.0, 100.0, 1000.0)
    bdir = find_bench_dir(bench_dir) if "peers" in only else None
    total = (("controller" in only) + ("simulate" in only) * 2 * len(durations) + ("batch" in only)
             + ("task" in only) * 2 + (3 if bdir else 0))
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=total, desc="rac bench", unit="bench", leave=False)
    tick = (lambda: bar.update(1)) if bar else None
    rows: list[dict] = []
    try:
        if "controller" in only:
            rows += bench_controller(*((5_000, 3) if quick else (100_000, 11)))
            tick and tick()
        if "simulate" in only:
            rows += bench_simulate(durations, repeat=2 if quick else 21, progress=tick)
            rows += bench_simulate_pair(rounds=2 if quick else 21)
        if "batch" in only:
            rows += bench_batch(*((4, 1.0, 1) if quick else (16, 10.0, 15)))
            tick and tick()
        if "task" in only:
            rows += bench_task(*((1, 1.0) if quick else (21, 10.0)), progress=tick)
        if "peers" in only:
            if bdir is None:
                rows.append(_row("peers", "peers", float("nan"), "", "skipped: bench/ not found (use --bench-dir)"))
            else:
                rows += bench_peers(bdir, quick=quick, progress=tick)
    finally:
        if bar:
            bar.close()
    return {"benchmark": "rac Python", "quick": quick, "machine": machine(), "results": rows}


def format_table(report: dict) -> str:
    """The results as a Markdown table."""
    out = ["| group | benchmark | value | unit | note |", "|---|---|---:|---|---|"]
    for r in report["results"]:
        v = r["value"]
        if v != v:
            vs = "n/a"
        elif r["unit"] in ("ratio",):
            vs = f"{v:.2f}"
        elif abs(v) >= 100:
            vs = f"{v:.0f}"
        elif abs(v) >= 1e-3:
            vs = f"{v:.3g}"
        else:
            vs = f"{v:.1e}"
        out.append(f"| {r['group']} | {r['name']} | {vs} | {r['unit']} | {r['note']} |")
    return "\n".join(out)


def cli_main(argv: list[str]) -> int:
    """``rac bench``: run the Python benchmarks, print a table, optionally write JSON."""
    from . import _cli_args
    from .cli import _Parser  # one-line errors, exit status 2

    ap = _Parser(prog="rac bench", description="Timing benchmarks of rac from Python against NumPy, "
                                 "MuJoCo and Pinocchio, measured in the same run (see bench/README.md).")
    ap.add_argument("--quick", action="store_true", help="tiny counts (a smoke run, figures not meaningful)")
    ap.add_argument("--only", default=",".join(GROUPS),
                    help=f"comma-separated subset of {', '.join(GROUPS)} (default: all)")
    ap.add_argument("--bench-dir", default=None, help="the bench/ folder of a source checkout (for the peers)")
    ap.add_argument("--out", type=_cli_args.out_file_of(".json"), default=None,
                    help="write the raw report as JSON to this file (checked before the benchmarks run)")
    ap.add_argument("--merge", action="store_true",
                    help="with --out FILE that exists: replace only the rows of the groups run now (the rest of "
                         "FILE is kept; the run is listed under 'merged_runs' with its command and load average)")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    a = ap.parse_args(argv)
    only = tuple(s.strip() for s in a.only.split(",") if s.strip())
    bad = [s for s in only if s not in GROUPS]
    if bad:
        ap.error(f"unknown benchmark(s): {', '.join(bad)}")
    prov = provenance(find_bench_dir(a.bench_dir))  # before the run: its load average, its date
    report = run(quick=a.quick, only=only, bench_dir=a.bench_dir, progress=not a.no_progress)
    report["command"] = "rac bench " + " ".join(argv)
    report["provenance"] = prov
    m = report["machine"]
    print(f"rac {m['versions'].get('rac', '?')} on {m['cpu']} ({m['logical_cpus']} logical CPUs), "
          f"Python {m['versions']['python']}")
    print(format_table(report))
    if a.out:
        pathlib.Path(a.out).parent.mkdir(parents=True, exist_ok=True)

        def clean(o):
            if isinstance(o, float) and o != o:
                return None
            if isinstance(o, dict):
                return {k: clean(v) for k, v in o.items()}
            if isinstance(o, list):
                return [clean(v) for v in o]
            return o

        if a.merge and pathlib.Path(a.out).is_file():
            base = json.loads(pathlib.Path(a.out).read_text())
            base["results"] = [r for r in base["results"] if r["group"] not in only] + report["results"]
            base.setdefault("merged_runs", []).append(
                {"command": report["command"], "groups": list(only), "load_average": _loadavg(),
                 "time_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), "machine": report["machine"],
                 "provenance": prov})
            report = base
        pathlib.Path(a.out).write_text(json.dumps(clean(report), indent=2) + "\n")
        print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(cli_main(sys.argv[1:]))
