"""``rac compare`` and ``rac sweep``: the study from the command line (two-link and
task scenarios; ``--base`` or its alias ``--scenario`` picks the scenario)."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Iterable

from .._cli_args import positive_float, positive_int
from .compare import compare, noise_tradeoff
from .conditions import CONDITIONS
from .figures import plot_box_rms, plot_error_overlays, plot_success, plot_task_metrics, plot_tradeoff
from .laws import LAWS
from .runs import StudySizeError, is_task_base, make_specs, run_specs
from .tables import summarize, to_markdown

from .. import _cli_args  # (argument checks shared by every rac command)


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        sys.stderr.write(f"{self.prog}: error: {message} (see {self.prog} --help)\n")
        sys.exit(2)


def _csv_list(choices: Iterable[str] | None = None, allow_plus: bool = False):
    choices = list(choices) if choices is not None else None

    def parse(text: str) -> list[str]:
        items = [t.strip() for t in text.split(",") if t.strip()]
        if not items:
            raise argparse.ArgumentTypeError("expected a comma-separated list")
        if choices is not None:
            for it in items:
                parts = it.split("+") if allow_plus else [it]
                for p in parts:
                    if p not in choices:
                        raise argparse.ArgumentTypeError(f"unknown '{p}'; choose from {', '.join(choices)}")
        return items

    return parse


def _base_arg(p):
    from ..scenarios import scenario_names
    from ..task_scenarios import TASK_SCENARIOS

    names = list(scenario_names()) + [n for n in TASK_SCENARIOS if n not in scenario_names()]
    g = p.add_mutually_exclusive_group()
    g.add_argument("--base", "--scenario", dest="base", default="tuned", choices=names, metavar="SCENARIO",
                   help="base scenario whose gains every law shares (default tuned): a two-link scenario or a "
                        "task scenario on a chain (%s)" % ", ".join(TASK_SCENARIOS))
    g.add_argument("--config", type=_cli_args.in_file, metavar="FILE.toml",
                   help="a scenario file: refused with the reason (the study's runs start from a shipped "
                        "scenario; see docs/study.md)")


def _refuse_config(p, a) -> None:
    """--config: the study cannot start from a scenario file (one line naming the option, exit 2).

    Its runs are plain-dict specs naming a shipped base: on an N-joint arm the C++
    ``TaskStudySpec`` (python/src/task_study.hpp) builds ``panda_payload`` or ``ur5_pose``
    and nothing else, so a URDF arm cannot be studied without a C++ change; a two-link
    file has no name ``law_scenario`` can rebuild on a worker."""
    if not getattr(a, "config", None):
        return
    from ..arm_scenario import ArmScenario
    from ..config import load_scenario_named
    from ..task_scenarios import TASK_SCENARIOS

    try:
        sc, _ = load_scenario_named(a.config)
    except ValueError as exc:
        p.error(f"argument --config: {exc}")
    if isinstance(sc, ArmScenario):
        p.error(f"argument --config: the study runs on an N-joint arm only for the shipped "
                f"{' and '.join(TASK_SCENARIOS)} (its runs are C++ TaskStudySpec of those scenarios), not "
                f"on the {sc.arm.name} arm of '{a.config}'; use --scenario "
                f"{'|'.join(TASK_SCENARIOS)}, or `rac simulate --config` for this arm")
    p.error(f"argument --config: the study's two-link runs start from a shipped scenario (--base NAME, see "
            f"`rac scenarios`), not from '{a.config}'")


DEFAULT_COMPARE_CONDITIONS = ("nominal", "model_x0.5", "model_x2", "payload_x1.5", "payload_x2", "friction_x3",
                              "step_5Nm", "sin_5Nm_1Hz", "encoder_12bit", "noise_0.1mm", "noise_0.1mm_filtered",
                              "delay_1", "delay_2", "delay_5", "torque_30Nm", "torque_28Nm", "rate_500Hz", "rate_2kHz",
                              "rate_5kHz")

#: Default conditions of ``rac compare`` on a task scenario (panda_payload, ur5_pose).
DEFAULT_TASK_CONDITIONS = ("nominal", "model_x0.5", "model_x2", "payload_none", "payload_3kg", "payload_4kg",
                           "friction_x3", "noise_0.01mm", "noise_0.1mm", "effort_x0.5", "effort_x0.25", "rate_500Hz",
                           "rate_2kHz")


def _specs_or_exit(p, *args, **kw):
    """make_specs, with a condition that does not apply, too many runs or a run above the
    log budget reported as a usage error naming the option (exit 2)."""
    try:
        return make_specs(*args, **kw)
    except StudySizeError as exc:
        p.error(f"argument --{exc.field}: {exc}")
    except ValueError as exc:
        p.error(f"argument --conditions: {exc}")


def _write_tables(df, out: Path, stem: str) -> list[Path]:
    paths = [out / f"{stem}.csv", out / f"{stem}.md"]
    df.to_csv(paths[0], index=False)
    paths[1].write_text(to_markdown(df))
    return paths


def cli_compare(argv: list[str]) -> int:
    """``rac compare``: every law under every condition once, full logs, tables and figures."""
    p = _Parser(prog="rac compare", description=(
        "Run the five controllers (same plant, path, disturbances) under each condition once; write "
        "compare.md/.csv and figures (error overlays, success bars; on a task scenario also the claim's "
        "figures per condition) into --out."))
    p.add_argument("--laws", type=_csv_list(LAWS), default=list(LAWS), help="comma-separated (default: all five)")
    p.add_argument("--conditions", type=_csv_list(CONDITIONS, allow_plus=True), default=None,
                   help="comma-separated condition names, compose with + (default: %s; on a task scenario: %s)"
                        % (",".join(DEFAULT_COMPARE_CONDITIONS), ",".join(DEFAULT_TASK_CONDITIONS)))
    _base_arg(p)
    p.add_argument("--duration", type=_cli_args.duration, default=None, help="seconds (default: the base scenario's)")
    p.add_argument("--threads", type=positive_int, default=2, help="C++ threads (default 2)")
    p.add_argument("--seed", type=_cli_args.seed, default=0, help="noise seed (default 0)")
    p.add_argument("--out", type=_cli_args.out_dir, default="results/compare", help="output folder (default results/compare)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    a = p.parse_args(argv)
    _refuse_config(p, a)
    task = is_task_base(a.base)
    if a.conditions is None:
        a.conditions = list(DEFAULT_TASK_CONDITIONS if task else DEFAULT_COMPARE_CONDITIONS)
    _specs_or_exit(p, a.laws, a.conditions, runs=1, seed=a.seed, base=a.base, duration=a.duration)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    table, results = compare(a.laws, a.conditions, a.base, a.duration, a.threads, not a.quiet, a.seed)
    wall = time.perf_counter() - t0
    if task:
        table.insert(0, "scenario", a.base)
    paths = _write_tables(table, out, "compare")
    conds = list(dict.fromkeys(table["condition"]))
    paths.append(plot_error_overlays(results, out / "study_error_overlays.png", conds))
    if task and table["max_error_deg"].notna().any():
        paths.append(plot_error_overlays(results, out / "study_orientation_overlays.png", conds, orientation=True))
    if task:
        paths.append(plot_task_metrics(table, out / "study_task_metrics.png"))
    tab = table.assign(success_rate=table["success"].astype(float))
    paths.append(plot_success(tab, out / "study_compare_success.png",
                              title=f"runs meeting the claim on {a.base}" if task else
                              f"runs meeting the claim on {a.base}: both |e_i| < 1 mm from 1 s and an "
                              "acceptable torque (rac.Summary.meets_claim)"))
    print(to_markdown(table))
    print(f"{len(table)} runs in {wall:.1f} s; wrote " + ", ".join(str(x) for x in paths))
    return 0


def cli_sweep(argv: list[str]) -> int:
    """``rac sweep``: Monte Carlo over random plants and conditions, metrics only."""
    p = _Parser(prog="rac sweep", description=(
        "Monte Carlo: --runs random plant draws (two-link: masses, friction, T_d; task scenarios: link masses, "
        "payload, friction) per condition, each run for every law; "
        "metrics only (C++ thread pool, or a Dask local cluster). Writes runs.csv (and runs.parquet when pyarrow is installed), summary.md/.csv, "
        "box plots and success bars into --out. --preset noise_tradeoff runs the noise-remedy curve instead."))
    p.add_argument("--preset", choices=("monte_carlo", "noise_tradeoff"), default="monte_carlo",
                   help="what to sweep (default monte_carlo)")
    p.add_argument("--runs", type=positive_int, default=20, help="draws per condition (default 20)")
    p.add_argument("--laws", type=_csv_list(LAWS), default=list(LAWS), help="comma-separated (default: all five)")
    p.add_argument("--conditions", type=_csv_list(CONDITIONS, allow_plus=True), default=["nominal"],
                   help="comma-separated condition names, compose with + (default nominal)")
    p.add_argument("--spread", type=float, default=0.3, help="relative spread of masses and friction (default 0.3)")
    _base_arg(p)
    p.add_argument("--duration", type=_cli_args.duration, default=None, help="seconds (default: the base scenario's)")
    p.add_argument("--seed", type=_cli_args.seed, default=0, help="first seed (default 0)")
    p.add_argument("--executor", choices=("cpp", "threads", "dask"), default="cpp",
                   help="cpp: C++ std::thread pool (default); threads: concurrent.futures.ThreadPoolExecutor; "
                        "dask: dask.distributed LocalCluster (processes)")
    p.add_argument("--workers", type=positive_int, default=2, help="threads or Dask worker processes (default 2)")
    p.add_argument("--noise", type=positive_float, default=1e-4, help="noise_tradeoff: X noise std [m] (default 1e-4)")
    p.add_argument("--seeds", type=positive_int, default=3, help="noise_tradeoff: noise seeds per setting (default 3)")
    p.add_argument("--out", type=_cli_args.out_dir, default="results/sweep", help="output folder (default results/sweep)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    a = p.parse_args(argv)
    _refuse_config(p, a)
    if not 0.0 <= a.spread < 1.0:
        p.error(f"argument --spread: must be in [0, 1), got {a.spread}")
    if a.preset != "noise_tradeoff":  # every argument checked before anything is written
        specs = _specs_or_exit(p, a.laws, a.conditions, runs=a.runs, seed=a.seed, spread=a.spread, base=a.base,
                               duration=a.duration)
    if a.preset == "noise_tradeoff" and is_task_base(a.base):  # refused before --out is created
        p.error(f"argument --preset: noise_tradeoff runs on the two-link scenarios only (got --base {a.base}): "
                "its remedies are X filters and gains of the two-link camera loop")
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)

    if a.preset == "noise_tradeoff":
        t0 = time.perf_counter()
        df, agg = noise_tradeoff(a.noise, a.seeds, a.base, a.duration, a.workers, not a.quiet)
        wall = time.perf_counter() - t0
        df.to_csv(out / "tradeoff_runs.csv", index=False)
        paths = _write_tables(agg, out, "tradeoff")
        paths.append(plot_tradeoff(agg, out / "study_noise_tradeoff.png", a.noise))
        print(to_markdown(agg))
        print(f"{len(df)} runs in {wall:.1f} s; wrote " + ", ".join(str(x) for x in paths))
        return 0

    client = cluster = ex = None
    try:
        if a.executor == "threads":
            from concurrent.futures import ThreadPoolExecutor

            ex = ThreadPoolExecutor(a.workers)
        elif a.executor == "dask":
            try:
                from distributed import Client, LocalCluster
            except ImportError:
                sys.stderr.write("rac sweep: error: --executor dask needs dask[distributed] (pip install 'rac-control[study]')\n")
                return 2
            cluster = LocalCluster(n_workers=a.workers, threads_per_worker=1, processes=True,
                                   dashboard_address=None)
            client = ex = Client(cluster)
        t0 = time.perf_counter()
        df = run_specs(specs, executor=ex, threads=a.workers, progress=not a.quiet)
        wall = time.perf_counter() - t0
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
        if a.executor == "threads" and ex is not None:
            ex.shutdown()
    paths = []
    try:
        df.to_parquet(out / "runs.parquet", index=False)
        paths.append(out / "runs.parquet")
    except ImportError:
        pass
    df.to_csv(out / "runs.csv", index=False)
    paths.append(out / "runs.csv")
    summ = summarize(df)
    paths += _write_tables(summ, out, "summary")
    paths.append(plot_box_rms(df, out / "study_box_rms.png"))
    paths.append(plot_success(summ, out / "study_success.png"))
    meta = {"runs": len(df), "wall_time_s": wall, "executor": a.executor, "workers": a.workers,
            "command": "rac sweep " + " ".join(argv)}
    (out / "sweep_meta.json").write_text(json.dumps(meta, indent=2))
    print(to_markdown(summ))
    print(f"{len(df)} runs in {wall:.1f} s ({a.executor}, {a.workers} workers); wrote "
          + ", ".join(str(x) for x in paths))
    return 0
