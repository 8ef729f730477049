"""Ctrl-C latency of rac's long calls (issue 22: "Ctrl-C answered within 0.5 s by every long call").

Each case runs in its own child interpreter (this ``sys.executable``, importing the rac this
interpreter imports: :func:`survey_env`). The child imports rac and does its set-up, prints a
marker line just before the long call and starts it; the parent waits for the marker, waits
``--delay`` seconds more (1.0 s), sends SIGINT to the child's pid (``os.kill``) and measures
with ``time.perf_counter`` the time from the kill to the child's exit. The child's import
and set-up time are not in the figure (they come before the marker); its exit after the
KeyboardInterrupt is.

Outcomes:

* ``KeyboardInterrupt``: a Python call raised it (the child catches it, prints a line and
  exits 0); for a CLI case the command ended on an uncaught KeyboardInterrupt (traceback,
  killed by SIGINT: return code -2 here, 130 in a shell; rac's CLI documents no other status
  for Ctrl-C);
* ``ended before the signal``: a mistake in the case (make its call longer);
* ``hang``: no exit within ``--hang-after`` seconds (10) of the signal (the child's process
  group is then killed);
* anything else: the other exception or return code, with the last line of stderr.

A case passes when its outcome is KeyboardInterrupt and its latency <= ``PASS_S`` (0.5 s).

    python scripts/interrupt_latency.py --out docs/interrupt_latency.md
    python scripts/interrupt_latency.py --cases simulate_two_link,cli_simulate_tuned
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import platform
import signal
import subprocess
import sys
import tempfile
import textwrap
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import List, Optional

ROOT = Path(__file__).resolve().parent.parent
PASS_S = 0.5  #: the rule of issue 22: KeyboardInterrupt (or the CLI's exit) within 0.5 s of SIGINT
DELAY_S = 1.0  #: from the child's marker to the signal
HANG_S = 10.0  #: no exit within this long after the signal: a hang
SETUP_S = 180.0  #: most a child may take to reach its marker (imports, a generated URDF)
MARKER = "@@rac-interrupt-latency: the long call begins"
ENDED = "@@rac-interrupt-latency: the long call ended by itself"
CAUGHT = "@@rac-interrupt-latency: KeyboardInterrupt"


@dataclass
class Case:
    """One long call. ``setup`` runs before the marker, ``call`` after it (Python source, in
    the child's namespace; ``tmp`` is a scratch folder). ``cli``: ``call`` is the argument list
    of the ``rac`` command, run as its console script does (``sys.exit(rac.cli.main(argv))``,
    KeyboardInterrupt not caught). ``group``: the signal goes to the child's whole process
    group, as a terminal's Ctrl-C does (its pool workers get it too), not to its pid only."""

    name: str
    call: str
    setup: str = ""
    cli: Optional[List[str]] = None
    group: bool = False
    note: str = ""


@dataclass
class Outcome:
    case: Case
    latency_s: float = float("nan")
    outcome: str = ""
    returncode: Optional[int] = None
    stdout: str = ""
    stderr: str = ""
    passed: bool = False
    extra: dict = field(default_factory=dict)


_URDF_SETUP = r'''
def _chain_urdf(path, n_links=20000, n_moving=6):
    """A serial chain of n_links links: n_moving revolute joints spread along it, the rest fixed."""
    inertial = ('<inertial><origin xyz="0 0 0.005" rpy="0 0 0"/><mass value="0.01"/>'
                '<inertia ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="1e-6"/></inertial>')
    parts = ['<?xml version="1.0"?>', '<robot name="long_chain">']
    parts += [f'<link name="l{i}">{inertial}</link>' for i in range(n_links)]
    step = max(1, (n_links - 1) // n_moving)
    for i in range(1, n_links):
        moving = i % step == 0 and i // step <= n_moving
        lim = '<limit lower="-3" upper="3" effort="100" velocity="2"/><axis xyz="0 0 1"/>' if moving else ""
        parts.append(f'<joint name="j{i}" type="{"revolute" if moving else "fixed"}"><parent link="l{i - 1}"/>'
                     f'<child link="l{i}"/><origin xyz="0 0 0.0001" rpy="0 0 0"/>{lim}</joint>')
    parts.append('</robot>')
    with open(path, "w") as f:
        f.write("\n".join(parts))
    return path
URDF = _chain_urdf(os.path.join(tmp, "chain20000.urdf"))
'''

_TWO_LINK_LONG = "sc = rac.scenario('tuned'); sc.duration = 20000.0; sc.log_every = 1000"


def cases() -> List[Case]:
    """Every case of the survey (the long calls of rac's public surface)."""
    out = "os.path.join(tmp, 'out')"
    return [
        Case("simulate_two_link", "rac.simulate(sc)", _TWO_LINK_LONG,
             note="tuned, 20000 s, log_every 1000 (about 35 s): rac._core.simulate, its own 20 ms poll"),
        Case("simulate_two_link_full_log", "rac.simulate('tuned', duration=20000.0)",
             note="tuned, 20000 s, every sample logged (2e7 rows, as `rac report --duration 20000` runs it)"),
        Case("simulate_panda_payload", "rac.simulate('panda_payload', duration=400.0)",
             note="C++ ChainTaskSimulation through racpy::watch (about 18 s)"),
        Case("simulate_panda_full_log", "rac.simulate('panda_payload', duration=7000.0)",
             note="panda_payload, 7000 s: a log of about 3 GB (the budget is 4 GiB), which takes seconds to fault "
                  "in: sized in chunks that read the stop flag"),
        Case("simulate_ur5_pose", "rac.simulate('ur5_pose', duration=400.0)", note="as panda_payload (about 10 s)"),
        Case("simulate_many_two_link", "rac.simulate_many([sc] * 6, threads=2, progress=False)",
             "sc = rac.scenario('tuned'); sc.duration = 5000.0; sc.log_every = 1000",
             note="6 runs of 5000 s: rac._core.simulate_batch through racpy::watch"),
        Case("simulate_many_two_link_full_log", "rac.simulate_many([sc] * 2, threads=2, progress=False)",
             "sc = rac.scenario('tuned'); sc.duration = 20000.0",
             note="2 runs of 20000 s, every sample logged (3 GB each), on 2 threads: each log sized in chunks"),
        Case("simulate_many_arms", "rac.simulate_many([sc] * 8, progress=False)",
             "sc = rac.scenario('panda_payload'); sc.duration = 60.0",
             note="8 panda_payload runs of 60 s, one after the other from Python"),
        Case("arm_base_parameters", "[arm.base_parameters(samples=2000, seed=s) for s in range(1000)]",
             "arm = rac.Arm.panda()",
             note="one call (2000 samples, the most) takes about 0.1 s with the GIL held and no stop flag: "
                  "the loop of 1000 seeds makes the case long; the latency is bounded by one call"),
        Case("arm_plant_substeps", "for _ in range(100000): plant.step(tau)",
             "import numpy as np; arm = rac.Arm.panda(); plant = arm.plant(substeps=10000); tau = np.zeros(7)",
             note="ChainPlant.step with 10000 RK4 substeps (the most; about 0.07 s each, GIL held) in a loop"),
        Case("task_controller_loop",
             "for k in range(10**7):\n    plant.step(ctrl.step(plant.q, plant.qd, k * sc.dt))",
             "sc = rac.scenario('panda_payload'); ctrl, plant = rac.TaskController(sc), sc.make_plant()",
             note="rac.TaskController and the scenario's plant stepped from Python"),
        Case("urdf_load_20000_links", "rac.Arm.from_urdf(URDF, 'l0', 'l19999')", _URDF_SETUP,
             note="a generated 20000-link chain (6 revolute joints, 5.9 MB): rac.urdf, pure Python (about 4 s)"),
        Case("mujoco_two_link", "rac.mujoco.simulate_mujoco('tuned', duration=400.0)", "import rac.mujoco",
             note="rac's controller on MuJoCo's plant, a Python loop"),
        Case("mujoco_task_panda", "rac.mujoco.simulate_task_mujoco('panda_payload', duration=400.0)",
             "import rac.mujoco", note="MujocoChainPlant (friction in a ctypes mjcb_passive), a Python loop"),
        Case("plots_save_many", "rac.plots.save_many(jobs, workers=2)",
             "import rac.plots; r = rac.simulate('tuned'); "
             "jobs = [('paper', (r, os.path.join(tmp, 'f'), f'r{i}_', 'all')) for i in range(40)]",
             note="40 figure jobs in a process pool of 2 (the figures of `rac report`); SIGINT to the parent only"),
        Case("plots_save_many_group", "rac.plots.save_many(jobs, workers=2)",
             "import rac.plots; r = rac.simulate('tuned'); "
             "jobs = [('paper', (r, os.path.join(tmp, 'f'), f'r{i}_', 'all')) for i in range(40)]",
             group=True, note="as plots_save_many, SIGINT to the process group (a terminal's Ctrl-C)"),
        Case("cli_simulate_tuned", "", cli=["simulate", "--scenario", "tuned", "--duration", "20000",
                                            "--log-every", "1000", "--no-figures", "--out", out],
             note="rac simulate, two-link"),
        Case("cli_simulate_panda", "", cli=["simulate", "--scenario", "panda_payload", "--duration", "400",
                                            "--no-figures", "--out", out], note="rac simulate, N-joint arm"),
        Case("cli_report", "", cli=["report", "--duration", "400", "--no-figures", "--quiet", "--out", out],
             note="every shipped scenario (the task ones first)"),
        Case("cli_report_two_link", "", cli=["report", "--scenarios", "paper,tuned,paper_literal", "--duration",
                                             "20000", "--no-figures", "--quiet", "--out", out],
             note="the two-link runs, one after the other"),
        Case("cli_animate_two_link", "", cli=["animate", "--scenario", "tuned", "--duration", "190", "--out",
                                              "os.path.join(tmp, 'a.gif')"],
             note="2850 frames drawn by matplotlib into a GIF"),
        Case("cli_animate_panda", "", cli=["animate", "--scenario", "panda_payload", "--duration", "190",
                                           "--out", "os.path.join(tmp, 'a.gif')"], note="the arm in 3-D"),
        Case("cli_compare_two_link", "", cli=["compare", "--conditions", "nominal,model_x2", "--duration", "400",
                                              "--quiet", "--out", out],
             note="10 runs through simulate_many (racpy::watch)"),
        Case("cli_compare_panda", "", cli=["compare", "--scenario", "panda_payload", "--conditions", "nominal",
                                           "--duration", "60", "--quiet", "--out", out],
             note="5 runs through study_task_simulate (racpy::watch)"),
        Case("cli_sweep", "", cli=["sweep", "--runs", "200", "--duration", "50", "--quiet", "--out", out],
             note="1000 runs on the C++ pool: study_run_metrics (racpy::watch)"),
        Case("cli_sweep_panda", "", cli=["sweep", "--scenario", "panda_payload", "--runs", "20", "--duration", "30",
                                         "--quiet", "--out", out], note="study_task_run_metrics (racpy::watch)"),
        Case("cli_sweep_threads", "", cli=["sweep", "--runs", "200", "--duration", "50", "--executor", "threads",
                                           "--quiet", "--out", out],
             note="chunks on a ThreadPoolExecutor of 2"),
        Case("cli_sweep_noise_tradeoff", "", cli=["sweep", "--preset", "noise_tradeoff", "--seeds", "20",
                                                  "--duration", "50", "--quiet", "--out", out],
             note="the noise-remedy curve"),
        Case("cli_sweep_dask", "", cli=["sweep", "--runs", "200", "--duration", "50", "--executor", "dask",
                                        "--quiet", "--out", out],
             note="a Dask LocalCluster of 2 worker processes; SIGINT to the parent only"),
    ]


#: The cheap cases of tests/python/test_interrupt_latency.py (each child well under 15 s).
QUICK = ("simulate_two_link", "simulate_two_link_full_log", "simulate_panda_payload", "arm_base_parameters",
         "urdf_load_20000_links", "cli_simulate_tuned")


#: Why a case misses 0.5 s (written into the document under its figure).
CAUSES: dict = {}  # none at present; the two-link log allocation (7 s for 3 GB) was mended


def survey_env() -> dict:
    """scripts/bad_input_survey.py's survey_env (the children import the rac this interpreter
    imports: the installed package, or a source tree's python/ with a built module), unbuffered."""
    name = "bad_input_survey"
    mod = sys.modules.get(name)
    if mod is None:  # loaded by path: scripts/ is not a package (the tests load this file the same way)
        spec = importlib.util.spec_from_file_location(name, Path(__file__).resolve().with_name(name + ".py"))
        mod = importlib.util.module_from_spec(spec)
        sys.modules[name] = mod  # its dataclasses look their module up there
        spec.loader.exec_module(mod)
    env = mod.survey_env()
    env["PYTHONUNBUFFERED"] = "1"
    return env


def child_source(case: Case) -> str:
    """The child's program: SIGINT's default handler restored (a child of a background job
    starts with SIGINT ignored, and Python then raises no KeyboardInterrupt), rac imported,
    the set-up, the marker, the call."""
    head = textwrap.dedent(f"""\
        import faulthandler, os, signal, sys, time
        signal.signal(signal.SIGINT, signal.default_int_handler)
        faulthandler.register(signal.SIGUSR1)  # the parent asks a hung child for its stacks
        import rac
        tmp = os.environ["RAC_INTERRUPT_LATENCY_TMP"]
        """)
    body = textwrap.dedent(case.setup).strip("\n") + "\n" if case.setup else ""
    if case.cli is not None:
        argv = "[" + ", ".join(a if a.startswith("os.path.") else repr(a) for a in case.cli) + "]"
        body += textwrap.dedent(f"""\
            from rac.cli import main
            argv = {argv}
            print({MARKER!r}, flush=True)
            rc = main(argv)
            print({ENDED!r}, rc, flush=True)
            sys.exit(3)
            """)
    else:
        body += (f"print({MARKER!r}, flush=True)\n"
                 "try:\n" + textwrap.indent(textwrap.dedent(case.call).strip("\n"), "    ") + "\n"
                 "except KeyboardInterrupt:\n"
                 f"    print({CAUGHT!r}, flush=True)\n"
                 "    sys.exit(0)\n"
                 f"print({ENDED!r}, flush=True)\n"
                 "sys.exit(3)\n")
    return head + body


def _drain(stream, sink: list, marker: Optional[threading.Event]) -> None:
    for line in iter(stream.readline, ""):
        sink.append(line)
        if marker is not None and line.rstrip("\n") == MARKER:
            marker.set()
    stream.close()


def _kill_group(p: subprocess.Popen) -> None:
    try:
        os.killpg(p.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass


def run_case(case: Case, delay: float = DELAY_S, hang_after: float = HANG_S, setup_timeout: float = SETUP_S,
             pass_s: float = PASS_S) -> Outcome:
    """Run one case in a child interpreter; see the module docstring."""
    res = Outcome(case)
    out_lines: list = []
    err_lines: list = []
    began = threading.Event()
    scratch = tempfile.TemporaryDirectory(prefix="rac-sigint-")
    env = survey_env()
    env["RAC_INTERRUPT_LATENCY_TMP"] = scratch.name
    p = subprocess.Popen([sys.executable, "-c", child_source(case)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True, env=env, start_new_session=True, cwd=scratch.name)
    readers = [threading.Thread(target=_drain, args=(p.stdout, out_lines, began), daemon=True),
               threading.Thread(target=_drain, args=(p.stderr, err_lines, None), daemon=True)]
    for t in readers:
        t.start()
    try:
        t_start = time.perf_counter()
        while not began.wait(0.05):
            if p.poll() is not None or time.perf_counter() - t_start > setup_timeout:
                break
        if not began.is_set():
            res.outcome = "no marker (set-up failed or too slow)"
            return res
        time.sleep(delay)
        if p.poll() is not None:
            res.outcome = "ended before the signal"
            return res
        exited = threading.Event()
        t_exit = [0.0]

        def reap():  # a blocking wait: the exit is timed when it happens, not at a polling tick
            p.wait()
            t_exit[0] = time.perf_counter()
            exited.set()

        t_kill = time.perf_counter()
        if case.group:
            os.killpg(p.pid, signal.SIGINT)
        else:
            os.kill(p.pid, signal.SIGINT)
        threading.Thread(target=reap, daemon=True).start()
        if exited.wait(hang_after):
            res.latency_s = t_exit[0] - t_kill
        else:
            res.outcome = f"hang (no exit within {hang_after:g} s)"
            os.kill(p.pid, signal.SIGUSR1)  # its Python stacks, to stderr
            exited.wait(1.0)
            return res
    finally:
        if p.poll() is None:
            _kill_group(p)
            p.wait()
        else:
            _kill_group(p)  # pool workers the child left behind
        for t in readers:
            t.join(timeout=5)
        res.returncode = p.returncode
        res.stdout, res.stderr = "".join(out_lines), "".join(err_lines)
        scratch.cleanup()
    ended = any(line.startswith(ENDED) for line in out_lines)
    if ended:
        res.outcome = "ended before the signal"
    elif case.cli is None and res.returncode == 0 and any(line.startswith(CAUGHT) for line in out_lines):
        res.outcome = "KeyboardInterrupt"
    elif case.cli is not None and res.returncode == -signal.SIGINT and "KeyboardInterrupt" in res.stderr:
        res.outcome = "KeyboardInterrupt"
    else:
        last = [ln.strip() for ln in err_lines if ln.strip() and "it/s]" not in ln]
        res.outcome = f"return code {res.returncode}" + (f": {last[-1][:160]}" if last else "")
    res.passed = res.outcome == "KeyboardInterrupt" and res.latency_s <= pass_s
    return res


def _call_text(case: Case) -> str:
    if case.cli is not None:
        return "`rac " + " ".join(os.path.basename(a[len("os.path.join(tmp, "):-1].strip("'")) if
                                  a.startswith("os.path.") else a for a in case.cli) + "`"
    return "`" + case.call.replace("\n", "; ").replace("    ", "").replace("|", r"\|") + "`"


def table(results: List[Outcome]) -> str:
    rows = ["| case | call | latency s | outcome |", "|---|---|---|---|"]
    for r in results:
        lat = "-" if r.latency_s != r.latency_s else f"{r.latency_s:.3f}"
        verdict = ("pass" if r.passed else "**miss**") if r.outcome == "KeyboardInterrupt" else "**fail**"
        rows.append(f"| {r.case.name} | {_call_text(r.case)} | {lat} | {r.outcome.replace('|', '/')} ({verdict}) |")
    return "\n".join(rows) + "\n"


def machine() -> str:
    try:
        cpu = next((ln.split(":", 1)[1].strip() for ln in open("/proc/cpuinfo") if ln.startswith("model name")),
                   platform.processor())
    except OSError:
        cpu = platform.processor()
    load = ", ".join(f"{x:.2f}" for x in os.getloadavg()) if hasattr(os, "getloadavg") else "n/a"
    return (f"{os.cpu_count()} logical CPUs ({cpu}), {platform.system()} {platform.release()}, Python "
            f"{platform.python_version()}; load average before the run {load}")


def document(results: List[Outcome], command: str, wall: float, mach: str) -> str:
    misses = [r for r in results if not r.passed]
    lines = [
        "# Ctrl-C latency of the long calls",
        "",
        "How long after a SIGINT each long-running call of rac's public surface raises",
        "`KeyboardInterrupt` (or the `rac` command exits on it). The rule (issue 22): "
        f"**pass: at most {PASS_S:g} s**.",
        "",
        f"Command: `{command}` (from the repository root; {wall:.0f} s).",
        "",
        f"Machine: {mach}.",
        "",
        "Method (`scripts/interrupt_latency.py`): each case runs in its own child interpreter, which imports",
        "rac, does its set-up and prints a marker just before the long call; the parent waits for the",
        f"marker, waits {DELAY_S:g} s more, sends SIGINT to the child's pid (`os.kill`) and times, with",
        "`time.perf_counter`, the kill to the child's exit. The child's import and set-up are excluded; its",
        "exit after the interrupt is included. A Python call passes when the child catches",
        "`KeyboardInterrupt`; a `rac` command when it ends on it (traceback, killed by SIGINT: 130 in a",
        f"shell; the CLI documents no other status for Ctrl-C). No exit within {HANG_S:g} s of the signal is",
        "a hang. The case plots_save_many_group sends the signal to the child's process group, as a",
        "terminal's Ctrl-C does. `tests/python/test_interrupt_latency.py` runs five of the cases.",
        "",
        table(results),
        "Cases:",
        "",
    ]
    lines += [f"- **{r.case.name}**: {r.case.note}" for r in results]
    lines += ["", "## Calls that miss 0.5 s", ""]
    if misses:
        for r in misses:
            lat = "-" if r.latency_s != r.latency_s else f"{r.latency_s:.2f} s"
            lines.append(f"- **{r.case.name}** ({r.outcome}, {lat}): "
                         + CAUSES.get(r.case.name, "cause not yet known: run the case with --verbose."))
    else:
        lines.append("None.")
    lines += ["", MENDED]
    return "\n".join(lines) + "\n"


MENDED = """## Mended in Python (issue 22)

These calls missed the rule before; the figures above are after the mend.

- **mujoco_task_panda** (`rac.mujoco.simulate_task_mujoco`, `MujocoChainPlant.step`): the Ctrl-C was
  *lost* about one time in two (the run went on: a hang). The friction is a ctypes `mjcb_passive`
  callback that MuJoCo calls at every RK4 stage; a KeyboardInterrupt raised inside it is printed as
  "Exception ignored on calling ctypes callback function" and dropped (and one raised inside its `try`
  became a RuntimeError). `step` now holds a SIGINT while it steps (python/rac/mujoco.py
  `_sigint_held`, main thread only, over a Python handler only) and hands it to the previous handler
  between two `mj_step` calls; a KeyboardInterrupt stored by the callback is re-raised as it is.
- **plots_save_many** (`rac.plots.save_many`, the figures of `rac report`): 8.3 s (3.2 s with the
  signal to the process group). Its `with ProcessPoolExecutor` block waited, on the way out, for every
  queued figure job. On KeyboardInterrupt the jobs not started are now cancelled and the workers
  terminated (python/rac/plots.py `save_many`; it reads the pool's `_processes`, a CPython attribute).
- **cli_sweep_threads** (`rac sweep --executor threads`, `rac.study.run_specs` on a ThreadPoolExecutor):
  a hang. The signal reaches only the main thread; the chunks on the worker threads ran to their
  end and `ex.shutdown()` waited for them and for every queued chunk. `run_specs` now cancels the
  chunks not started and sets a stop event that each running chunk's C++ pool sees through its
  progress callback (python/rac/study/runs.py `run_chunk(stop=...)`): a chunk ends when its current
  run finishes (a run stops at once; the callback is called as runs finish, so a very long single
  run on a worker thread would still be waited for).
"""


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cases", default=None, help="comma-separated case names (default: all); 'quick': the test's")
    ap.add_argument("--out", default=None, help="write the markdown document here (e.g. docs/interrupt_latency.md)")
    ap.add_argument("--delay", type=float, default=DELAY_S, help="seconds from the marker to SIGINT (default 1.0)")
    ap.add_argument("--list", action="store_true", help="list the cases")
    ap.add_argument("--verbose", action="store_true", help="print each child's stderr")
    a = ap.parse_args(argv)
    every = cases()
    if a.list:
        for c in every:
            print(f"{c.name:28s} {_call_text(c)}")
        return 0
    chosen = every
    if a.cases:
        names = list(QUICK) if a.cases == "quick" else [n.strip() for n in a.cases.split(",") if n.strip()]
        known = {c.name: c for c in every}
        bad = [n for n in names if n not in known]
        if bad:
            ap.error(f"unknown case(s): {', '.join(bad)}")
        chosen = [known[n] for n in names]
    if importlib.util.find_spec("mujoco") is None:
        chosen = [c for c in chosen if not c.name.startswith("mujoco")]
    if importlib.util.find_spec("distributed") is None:
        chosen = [c for c in chosen if c.name != "cli_sweep_dask"]
    mach = machine()
    t0 = time.perf_counter()
    results = []
    for c in chosen:
        r = run_case(c, delay=a.delay)
        lat = "-" if r.latency_s != r.latency_s else f"{r.latency_s:.3f} s"
        print(f"{c.name:28s} {lat:>9s}  {r.outcome}", flush=True)
        if a.verbose:
            print(textwrap.indent(r.stderr[-4000:], "    | "), flush=True)
        results.append(r)
    wall = time.perf_counter() - t0
    print()
    print(table(results))
    if a.out:
        cmd = "python scripts/interrupt_latency.py" + (f" --cases {a.cases}" if a.cases else "") + f" --out {a.out}"
        Path(a.out).write_text(document(results, cmd, wall, mach), encoding="utf-8")
        print(f"wrote {a.out}")
    return 0 if all(r.passed for r in results) else 1


if __name__ == "__main__":
    sys.exit(main())
