"""The ``rac`` command line.

Commands: ``report`` (the paper reproduction: every shipped scenario, figures,
summary table), ``simulate`` (one scenario), ``scenarios`` (list), ``bench``
(timing benchmarks), ``compare`` and ``sweep`` (the comparison study).
A bad option prints one line and exits with status 2.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

PAPER_CLAIM = "errors < 1 mm within 1 s"


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose errors are one line and exit status 2."""

    def error(self, message):  # noqa: D401
        sys.stderr.write(f"{self.prog}: error: {message} (see {self.prog} --help)\n")
        sys.exit(2)


def _positive_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got '{text}'") from None
    if not v > 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text}")
    return v


def _positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got '{text}'") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {text}")
    return v


def _write_run(result, out: Path, figures: bool) -> dict:
    from . import plots

    out.mkdir(parents=True, exist_ok=True)
    s = result.summary()
    result.save(out / f"{result.name}.npz")
    (out / f"{result.name}_summary.md").write_text(s.to_markdown())
    (out / f"{result.name}_summary.json").write_text(s.to_json())
    paths = plots.save_paper_figures(result, out / "figures", prefix=f"{result.name}_") if figures else []
    return {"summary": s, "figures": paths}


def cmd_simulate(args) -> int:
    from . import simulate
    from .scenarios import scenario_names

    if args.scenario not in scenario_names():
        sys.stderr.write(f"rac simulate: error: unknown scenario '{args.scenario}'; choose one of "
                         f"{', '.join(scenario_names())}\n")
        return 2
    r = simulate(args.scenario, duration=args.duration, log_every=args.log_every)
    info = _write_run(r, Path(args.out), figures=not args.no_figures)
    print(info["summary"].to_markdown())
    print(f"wrote {args.out}/{r.name}.npz, {r.name}_summary.md/.json"
          + (f" and {len(info['figures'])} figures in {args.out}/figures/" if info["figures"] else ""))
    return 0


def cmd_scenarios(args) -> int:
    from .scenarios import SCENARIOS

    width = max(map(len, SCENARIOS))
    for name, (_, doc) in SCENARIOS.items():
        print(f"{name:<{width}}  {doc}")
    return 0


def _claim_table(summaries) -> str:
    def fmt(v, nd=2):
        return "n/a" if v != v else f"{v:.{nd}f}"

    cols = ["paper's claim"] + [s.name for s in summaries]
    rows = [
        ("both errors < 1 mm after [s]", ["< 1"] + [fmt(s.settle_time_s) if s.settle_time_s == s.settle_time_s else "never" for s in summaries]),
        ("max abs e for t >= 1 s (x, y) [mm]", ["< 1"] + [
            "diverged" if s.diverged else f"{fmt(s.max_error_mm[0])}, {fmt(s.max_error_mm[1])}" for s in summaries]),
        ("RMS e for t >= 1 s (x, y) [mm]", ["-"] + [
            "diverged" if s.diverged else f"{fmt(s.rms_error_mm[0], 3)}, {fmt(s.rms_error_mm[1], 3)}" for s in summaries]),
        ("peak abs tau (1, 2) [N m]", ["'acceptable'"] + [f"{fmt(s.peak_tau_Nm[0], 1)}, {fmt(s.peak_tau_Nm[1], 1)}"
                                                          for s in summaries]),
        ("chattering mean abs dtau (1, 2) [N m/sample]", ["-"] + [
            f"{fmt(s.chattering_Nm[0], 3)}, {fmt(s.chattering_Nm[1], 3)}" for s in summaries]),
        ("diverged", ["no"] + [f"at {s.divergence_time_s:.3f} s" if s.diverged else "no" for s in summaries]),
        ("fault samples", ["-"] + [str(s.fault_samples) for s in summaries]),
        ("meets the claim", ["-"] + ["yes" if s.meets_claim else "no" for s in summaries]),
    ]
    out = ["| figure | " + " | ".join(cols) + " |", "|---" * (len(cols) + 1) + "|"]
    out += [f"| {k} | " + " | ".join(v) + " |" for k, v in rows]
    return "\n".join(out) + "\n"


def cmd_report(args) -> int:
    from tqdm.auto import tqdm

    from . import plots, simulate
    from .scenarios import scenario_names

    out = Path(args.out)
    names = args.scenarios or scenario_names()
    results, summaries = [], []
    for name in tqdm(names, desc="scenarios", unit="run", disable=args.quiet):
        r = simulate(name, duration=args.duration)
        info = _write_run(r, out, figures=not args.no_figures)
        results.append(r)
        summaries.append(info["summary"])
    main = [r for r in results if r.name in ("paper", "paper_literal", "tuned")]
    if not args.no_figures and main:
        plots.save_comparison(main, out / "figures" / "comparison.png")
    table = _claim_table(summaries)
    md = ["# rac report: the paper's scenario reproduced", "",
          f"Duration {args.duration:g} s, controller at 1 kHz, RK4 plant; e(0) = (45, 26) mm; "
          "circle centre (1, 1) m, radius 0.2 m, 1 rad/s (ERRATA point 10).", "", table, ""]
    md += [s.to_markdown() for s in summaries]
    (out / "summary.md").write_text("\n".join(md))
    (out / "summary.json").write_text(json.dumps([json.loads(s.to_json()) for s in summaries], indent=2))
    print(table)
    print(f"wrote {out}/summary.md, summary.json, <scenario>.npz"
          + ("" if args.no_figures else f", figures in {out}/figures/ (comparison.png, <scenario>_overview.png, ...)"))
    return 0


def _delegate(module: str, func: str, argv: list[str]) -> int:
    import importlib

    try:
        mod = importlib.import_module(f"rac.{module}")
    except ImportError as exc:
        sys.stderr.write(f"rac: error: this command needs rac.{module}, which could not be imported ({exc})\n")
        return 2
    return int(getattr(mod, func)(argv) or 0)


def build_parser() -> _Parser:
    p = _Parser(prog="rac", description="Robust adaptive task-space control (Soltanpour & Shafiei 2010): "
                                        "simulate, report, benchmark, compare.")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    r = sub.add_parser("report", help="run every shipped scenario; figures, arrays and the summary table",
                       description="The paper scenario and rac's tuned configuration, with figures and summary.")
    r.add_argument("--out", default="results", help="output folder (default: results)")
    r.add_argument("--duration", type=_positive_float, default=10.0, help="seconds per run (default 10)")
    r.add_argument("--scenarios", nargs="+", metavar="NAME", help="subset of scenarios (default: all)")
    r.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.set_defaults(func=cmd_report)

    s = sub.add_parser("simulate", help="run one scenario and write figures, .npz and summary",
                       description="Run one scenario; write <out>/<name>.npz, summaries and figures.")
    s.add_argument("--scenario", default="tuned", help="scenario name (see `rac scenarios`; default tuned)")
    s.add_argument("--duration", type=_positive_float, default=10.0, help="seconds (default 10)")
    s.add_argument("--out", default="results", help="output folder (default: results)")
    s.add_argument("--log-every", type=_positive_int, default=None, help="keep every n-th sample")
    s.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    s.set_defaults(func=cmd_simulate)

    sc = sub.add_parser("scenarios", help="list the shipped scenarios", description="List the shipped scenarios.")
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
    return int(args.func(args) or 0)


if __name__ == "__main__":
    sys.exit(main())
