"""The ``rac`` command line.

Commands: ``report`` (the paper reproduction: every shipped scenario, figures,
summary table), ``simulate`` (one scenario, by name or from a TOML file), ``animate``
(a GIF of the arm following its path: in the plane for the two-link arm, in 3-D for an
N-joint arm), ``scenarios`` (list, or print one as TOML),
``bench`` (timing benchmarks), ``compare`` and ``sweep`` (the comparison study).

Every command checks all of its arguments before it runs or writes anything: a bad
value prints one line naming it and exits with status 2.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from . import _cli_args as A
from ._optional import install_hint
from ._version import __version__

PAPER_CLAIM = "errors < 1 mm within 1 s"
#: The runs of the paper reproduction: the default figures of `rac report` show these.
MAIN_SCENARIOS = ("paper", "paper_literal", "tuned")


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose errors are one line and exit status 2."""

    def error(self, message):  # noqa: D401
        sys.stderr.write(f"{self.prog}: error: {message} (see {self.prog} --help)\n")
        sys.exit(2)


class _UsageError(Exception):
    """A value that argparse accepted but the command cannot run with (one line, exit 2)."""


def _fail(prog: str, message: str) -> int:
    sys.stderr.write(f"{prog}: error: {message}\n")
    return 2


# kept for code that imported them from here
_positive_float = A.positive_float
_positive_int = A.positive_int


def _load_scenario(args, prog: str):
    """(Scenario, name) from --scenario or --config, with --duration / --log-every applied and
    the run's size checked. Raises _UsageError."""
    from .scenarios import scenario, scenario_names

    if getattr(args, "config", None):
        from .config import load_scenario_named

        try:
            sc, name = load_scenario_named(args.config)
        except ValueError as exc:
            raise _UsageError(f"--config: {exc}") from None
        name = name or Path(args.config).stem
    else:
        if args.scenario not in scenario_names():
            raise _UsageError(f"unknown scenario '{args.scenario}'; choose one of {', '.join(scenario_names())}")
        sc, name = scenario(args.scenario), args.scenario
    if getattr(args, "duration", None) is not None:
        sc.duration = args.duration
    try:
        sc.validate()
        steps = sc.steps()
    except ValueError as exc:
        raise _UsageError(str(exc)) from None
    if getattr(args, "log_every", None) is not None:
        from .arm_scenario import ArmScenario

        if isinstance(sc, ArmScenario) and args.log_every != 1:
            raise _UsageError("--log-every: a run on an N-joint arm logs every period; shorten --duration instead")
        if args.log_every > steps:
            raise _UsageError(f"--log-every {args.log_every} exceeds the run's {steps} controller steps")
        sc.log_every = args.log_every
    problem = A.check_run_size(sc)
    if problem:
        raise _UsageError(problem)
    return sc, name


def _write_run(result, out: Path, figures: str) -> dict:
    from . import plots
    from .results import remove_stale, write_atomic
    from .task_scenarios import TaskResult

    out.mkdir(parents=True, exist_ok=True)
    if isinstance(result, TaskResult):  # a run on an N-joint arm: its metrics and task figures
        from . import plots_task

        m = result.metrics()
        remove_stale(out / f"{result.name}_summary.json", out / f"{result.name}_summary.md")
        result.save(out / f"{result.name}.npz")
        write_atomic(out / f"{result.name}_summary.json", json.dumps(m, indent=2, default=float))
        md = ["| figure | value |", "|---|---|"] + [f"| {k} | {v} |" for k, v in m.items()]
        write_atomic(out / f"{result.name}_summary.md", "\n".join(md) + "\n")
        paths = plots_task.save_task_figures(result, out / "figures") if figures != "none" else []
        return {"summary": _TaskSummary("\n".join(md) + "\n"), "figures": paths}
    s = result.summary()
    remove_stale(out / f"{result.name}_summary.json", out / f"{result.name}_summary.md")
    result.save(out / f"{result.name}.npz")
    write_atomic(out / f"{result.name}_summary.md", s.to_markdown())
    write_atomic(out / f"{result.name}_summary.json", s.to_json())
    paths = plots.save_paper_figures(result, out / "figures", prefix=f"{result.name}_", which=figures) \
        if figures != "none" else []
    return {"summary": s, "figures": paths}


class _TaskSummary:
    """What cmd_simulate prints of a run on an N-joint arm."""

    def __init__(self, md: str):
        self._md = md

    def to_markdown(self) -> str:
        return self._md


def _figures_choice(args) -> str:
    if args.no_figures:
        return "none"
    return "all" if getattr(args, "all_figures", False) else args.figures


def cmd_simulate(args) -> int:
    from . import simulate

    try:
        sc, name = _load_scenario(args, "rac simulate")
    except _UsageError as exc:
        return _fail("rac simulate", str(exc))
    out = Path(args.out)
    r = simulate(sc, name=name)
    figures = _figures_choice(args)
    info = _write_run(r, out, figures)
    print(info["summary"].to_markdown())
    written = [out / f"{r.name}.npz", out / f"{r.name}_summary.md", out / f"{r.name}_summary.json"]
    print("wrote " + ", ".join(str(p) for p in written)
          + (f" and {len(info['figures'])} figures in {out / 'figures'}" if info["figures"] else ""))
    return 0


def cmd_scenarios(args) -> int:
    from .scenarios import SCENARIOS, scenario, scenario_names

    if args.toml:
        if args.toml not in scenario_names():
            return _fail("rac scenarios", f"unknown scenario '{args.toml}'; choose one of {', '.join(scenario_names())}")
        from .config import dumps_toml, save_scenario, scenario_to_dict

        if args.out:
            p = save_scenario(scenario(args.toml), args.out, name=args.toml)
            print(f"wrote {p} (run it with: rac simulate --config {p})")
        else:
            sys.stdout.write(dumps_toml(scenario_to_dict(scenario(args.toml), args.toml)))
        return 0
    if args.out:
        return _fail("rac scenarios", "--out needs --toml NAME")
    width = max(map(len, SCENARIOS))
    for name, (_, doc) in SCENARIOS.items():
        print(f"{name:<{width}}  {doc}")
    return 0


def _claim_table(summaries) -> str:
    from .scenarios import SCENARIO_LABELS

    def fmt(v, nd=2):
        return "n/a" if v != v else f"{v:.{nd}f}"

    cols = ["paper's claim"] + [f"{SCENARIO_LABELS.get(s.name, s.name)} (`{s.name}`)" for s in summaries]
    rows = [
        ("both errors < 1 mm after [s]", ["< 1"] + [fmt(s.settle_time_s) if s.settle_time_s == s.settle_time_s else "never" for s in summaries]),
        ("max abs e for t >= 1 s (x, y) [mm]", ["< 1"] + [
            "diverged" if s.diverged else f"{fmt(s.max_error_mm[0])}, {fmt(s.max_error_mm[1])}" for s in summaries]),
        ("RMS e for t >= 1 s (x, y) [mm]", ["-"] + [
            "diverged" if s.diverged else f"{fmt(s.rms_error_mm[0], 3)}, {fmt(s.rms_error_mm[1], 3)}" for s in summaries]),
        ("peak abs tau (1, 2) [N m]", ["'acceptable'"] + [f"{fmt(s.peak_tau_Nm[0], 1)}, {fmt(s.peak_tau_Nm[1], 1)}"
                                                          for s in summaries]),
        ("chattering mean abs dtau (1, 2) [N m/sample]", ["'acceptable' (rac: <= 1)"] + [
            f"{fmt(s.chattering_Nm[0], 3)}, {fmt(s.chattering_Nm[1], 3)}" for s in summaries]),
        ("diverged", ["no"] + [f"at {s.divergence_time_s:.3f} s" if s.diverged else "no" for s in summaries]),
        ("fault samples", ["-"] + [str(s.fault_samples) for s in summaries]),
        ("meets the claim", ["-"] + ["yes" if s.meets_claim else "no" for s in summaries]),
    ]
    out = ["| figure | " + " | ".join(cols) + " |", "|---" * (len(cols) + 1) + "|"]
    out += [f"| {k} | " + " | ".join(v) + " |" for k, v in rows]
    return "\n".join(out) + "\n"


def _task_scenarios():
    """(is_task_scenario, report_task_scenarios, names) of the N-joint task scenarios
    (rac.task_scenarios), or None where that module is absent."""
    try:
        from .run import report_task_scenarios
        from .task_scenarios import TASK_SCENARIOS, is_task_scenario
    except ImportError:
        return None
    return is_task_scenario, report_task_scenarios, list(TASK_SCENARIOS)


def cmd_report(args) -> int:
    from .scenarios import is_arm_scenario_name, scenario, scenario_names

    task = _task_scenarios()
    # names separated by spaces or commas: --scenarios panda_payload,ur5_pose
    asked = [n for a in (args.scenarios or []) for n in a.split(",") if n]
    unknown = [n for n in asked if n not in scenario_names()]
    if unknown:
        return _fail("rac report", f"unknown scenario '{unknown[0]}'; choose from {', '.join(scenario_names())}")
    every = asked or scenario_names()
    task_names = [n for n in every if is_arm_scenario_name(n)]
    names = [n for n in every if n not in task_names]
    for n in every:  # every run is checked before the first one starts
        sc = scenario(n)
        sc.duration = args.duration
        problem = A.check_run_size(sc)
        if problem:
            return _fail("rac report", problem)
        try:
            sc.validate()
        except ValueError as exc:
            return _fail("rac report", f"--duration: {exc}")
    if task_names:  # N-joint arms (rac.task_scenarios): their own files and figures
        task[1](task_names, Path(args.out), args.duration, figures=_figures_choice(args) != "none")
        if not names:
            return 0

    from tqdm.auto import tqdm

    from . import plots, simulate

    from .results import remove_stale, write_atomic

    t0 = time.perf_counter()
    out = Path(args.out)
    figures = _figures_choice(args)
    out.mkdir(parents=True, exist_ok=True)
    remove_stale(out / "summary.md", out / "summary.json")  # before any new run's array is written
    results, summaries = [], []
    for name in tqdm(names, desc="scenarios", unit="run", disable=args.quiet):
        r = simulate(name, duration=args.duration)
        info = _write_run(r, out, figures="none")
        results.append(r)
        summaries.append(info["summary"])
    n_fig = 0
    if figures != "none":
        main = [r for r in results if r.name in MAIN_SCENARIOS]
        # summary: one overview page per run of the paper reproduction (paper, paper_literal,
        # tuned); every run is in paths_xy.png and has its .npz and summary.
        # all: every run's overview page, its Figs 1-8 and X-Y path one per file.
        paged = results if figures == "all" else (main or results)
        jobs = [("paper", (r, out / "figures", f"{r.name}_", figures)) for r in paged]
        if main:
            jobs.insert(0, ("comparison", (main, out / "figures" / "comparison.png")))
        jobs.insert(0, ("paths", (results, out / "figures" / "paths_xy.png")))
        n_fig = len(plots.save_many(jobs, workers=args.jobs))
    table = _claim_table(summaries)
    md = ["# rac report: the paper's scenario reproduced", "",
          f"Duration {args.duration:g} s, controller at 1 kHz, RK4 plant; e(0) = (45, 26) mm; "
          "circle centre (1, 1) m, radius 0.2 m, 1 rad/s (docs/errata.md, C10). "
          f"rac {__version__}; each run's scenario and gains are recorded in its .npz.", "", table, ""]
    md += [s.to_markdown() for s in summaries]
    write_atomic(out / "summary.json", json.dumps([json.loads(s.to_json()) for s in summaries], indent=2))
    write_atomic(out / "summary.md", "\n".join(md))
    print(table)
    print(f"wrote {out / 'summary.md'}, {out / 'summary.json'}, {len(results)} <scenario>.npz"
          + ("" if figures == "none" else f", {n_fig} figures in {out / 'figures'} (comparison.png, "
                                          "paths_xy.png, <scenario>_overview.png, ...)")
          + f" in {time.perf_counter() - t0:.1f} s")
    return 0


def cmd_animate(args) -> int:
    from . import simulate
    from .results import ResultFileError

    sc = None
    if args.result:
        if args.config or args.scenario_given:
            return _fail("rac animate", "--result cannot be combined with --scenario or --config")
        try:
            r = _load_result(args.result)
        except (ResultFileError, FileNotFoundError) as exc:
            return _fail("rac animate", f"--result: {exc}")
    else:
        try:
            sc, name = _load_scenario(args, "rac animate")
        except _UsageError as exc:
            return _fail("rac animate", str(exc))
        r = None
    from .animate import animate, frame_indices

    if r is None:
        r = simulate(sc, name=name)
    frames = len(frame_indices(r, args.fps, args.speed))
    if frames > 3000:
        return _fail("rac animate", f"{frames} frames is too many (at most 3000): lower --fps or raise --speed")
    arm = None
    if sc is not None and _is_task_result(r):  # the arm in 3-D: the scenario's own
        arm = sc.arm
    elif _is_task_result(r):  # a saved run: its arm rebuilt (and checked) before anything is written
        from .animate import arm_of_result

        try:
            arm = arm_of_result(r)
        except ValueError as exc:
            return _fail("rac animate", f"{'--result: ' if args.result else ''}{exc}")
    p = animate(r, args.out, fps=args.fps, speed=args.speed, arm=arm)
    view = f", {arm.name} in 3-D" if arm is not None else ""
    print(f"wrote {p} ({frames} frames at {args.fps:g} fps{view})")
    return 0


def _is_task_result(r) -> bool:
    from .task_scenarios import TaskResult

    return isinstance(r, TaskResult)


def _load_result(path):
    """A saved result: a run on an N-joint arm (TaskResult.save writes ``__meta__``) or a
    two-link run (SimulationResult.save)."""
    import zipfile

    from .results import SimulationResult

    try:
        with zipfile.ZipFile(path) as z:
            task = "__meta__.npy" in z.namelist()
    except (OSError, zipfile.BadZipFile):
        task = False  # SimulationResult.load names what is wrong with the file
    if task:
        from .task_scenarios import TaskResult

        return TaskResult.load(path)
    return SimulationResult.load(path)


def _delegate(module: str, func: str, argv: list[str]) -> int:
    import importlib
    import importlib.util

    if module == "study" and not any(a in ("-h", "--help") for a in argv):
        missing = [m for m in ("pandas",) if importlib.util.find_spec(m) is None]
        if missing:
            sys.stderr.write(f"rac: error: this command needs {', '.join(missing)}: {install_hint('study')}\n")
            return 2
    try:
        mod = importlib.import_module(f"rac.{module}")
    except ImportError as exc:
        sys.stderr.write(f"rac: error: this command needs rac.{module}, which could not be imported ({exc})\n")
        return 2
    return int(getattr(mod, func)(argv) or 0)


def _add_source(p, default_duration):
    g = p.add_mutually_exclusive_group()
    g.add_argument("--scenario", default="tuned", help="scenario name (see `rac scenarios`; default tuned)")
    g.add_argument("--config", type=A.in_file, metavar="FILE.toml",
                   help="scenario from a TOML file (write one with `rac scenarios --toml tuned --out my.toml`)")
    p.add_argument("--duration", type=A.duration, default=default_duration,
                   help="seconds (default: the scenario's, 10 for the shipped ones)")


def build_parser() -> _Parser:
    p = _Parser(prog="rac", description="Robust adaptive task-space control (Soltanpour & Shafiei 2010): "
                                        "simulate, report, animate, benchmark, compare.")
    p.add_argument("--version", action="version", version=f"rac {__version__} (PyPI: rac-control)")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    r = sub.add_parser("report", help="run every shipped scenario; figures, arrays and the summary table",
                       description="The paper scenario and rac's tuned configuration, with figures and summary.")
    r.add_argument("--out", type=A.out_dir, default="results", help="output folder (default: results)")
    r.add_argument("--duration", type=A.duration, default=10.0, help="seconds per run (default 10)")
    r.add_argument("--scenarios", nargs="+", metavar="NAME", help="subset of scenarios (default: all)")
    r.add_argument("--figures", choices=("summary", "all"), default="summary",
                   help="summary: comparison.png, paths_xy.png (every run) and the overview page of paper, "
                        "paper_literal and tuned (default); all: every run's overview, Figs 1-8 and X-Y path")
    r.add_argument("--all-figures", action="store_true", help="same as --figures all")
    r.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    r.add_argument("--jobs", type=A.positive_int, default=None, help="processes drawing figures (default: CPUs)")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.set_defaults(func=cmd_report)

    s = sub.add_parser("simulate", help="run one scenario and write figures, .npz and summary",
                       description="Run one scenario (by name or from a TOML file); write <out>/<name>.npz "
                                   "(arrays, scenario, gains, rac version), summaries and figures.")
    _add_source(s, None)
    s.add_argument("--out", type=A.out_dir, default="results", help="output folder (default: results)")
    s.add_argument("--log-every", type=A.positive_int, default=None, help="keep every n-th sample")
    s.add_argument("--figures", choices=("summary", "all"), default="all",
                   help="all: the paper's Figs 1-8, the X-Y path and the overview (default); summary: the overview")
    s.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    s.set_defaults(func=cmd_simulate)

    a = sub.add_parser("animate", help="GIF (or MP4 with ffmpeg) of the arm following its path",
                       description="Animate one run: a scenario, a TOML file or a saved result. The two-link arm "
                                   "is drawn in the plane; an N-joint arm (panda_payload, ur5_pose, a URDF arm) in "
                                   "3-D: its links between the joint frames, the desired tip path and the tip's "
                                   "trace.")
    _add_source(a, None)
    a.add_argument("--result", type=A.in_file, metavar="FILE.npz", help="animate a saved result instead")
    a.add_argument("--out", type=A.out_file_of(".gif", ".mp4"), default="results/animation.gif",
                   help="output file, .gif or .mp4 (default results/animation.gif)")
    a.add_argument("--fps", type=A.positive_float, default=15.0, help="frames per second (default 15)")
    a.add_argument("--speed", type=A.positive_float, default=1.0, help="seconds of run per second of animation")
    a.set_defaults(func=cmd_animate)

    sc = sub.add_parser("scenarios", help="list the shipped scenarios, or print one as TOML",
                        description="List the shipped scenarios; --toml NAME prints (or --out writes) one as a "
                                    "TOML file for `rac simulate --config`.")
    sc.add_argument("--toml", metavar="NAME", help="print this scenario as TOML")
    sc.add_argument("--out", type=A.out_file_of(".toml"), default=None, help="with --toml: write to this file")
    sc.set_defaults(func=cmd_scenarios)

    for name, module, func, text in (("bench", "bench", "cli_main", "timing benchmarks (see bench/README.md)"),
                                     ("compare", "study", "cli_compare", "compare the five controllers"),
                                     ("sweep", "study", "cli_sweep", "Monte Carlo sweep over conditions")):
        d = sub.add_parser(name, help=text, add_help=False, description=text)
        d.set_defaults(delegate=(module, func))
    return p


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser()
    if argv and argv[0] in ("bench", "compare", "sweep"):
        ns = parser.parse_args(argv[:1])
        return _delegate(*ns.delegate, argv[1:])
    args = parser.parse_args(argv)
    if not getattr(args, "command", None):
        parser.print_help()
        return 0
    if args.command == "animate":
        args.scenario_given = any(x == "--scenario" or x.startswith("--scenario=") for x in argv)
    return int(args.func(args) or 0)


if __name__ == "__main__":
    sys.exit(main())
