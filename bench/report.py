"""Render the benchmark JSON in bench/results/ as the Markdown tables of the READMEs.

    python bench/report.py            # print the tables
    python bench/report.py --update   # rewrite every generated block: BENCH of bench/README.md
                                      # (full) and README.md (summary), BENCH-CHAIN and
                                      # BENCH-TASK of bench/README.md, BENCH-TASK-SUMMARY of
                                      # README.md; and draw docs/figures/bench.png (--no-figure)
    python bench/report.py --update-task   # only the task blocks (BENCH-TASK, BENCH-TASK-SUMMARY)
    python bench/report.py --update --allow-stale   # the same from results of another commit
    python bench/report.py --interleave REF NEW [--rounds 6] [--calls N]
        # run two builds of rac_bench_task_two_link A B A B ... and write
        # results/cpp_task_two_link.json (medians per round, ratios of adjacent runs)

Every figure comes from one of the JSON files (cpp_latency.json, cpp_latency_native.json,
cpp_pinocchio.json, cpp_chain.json, cpp_task.json, cpp_task_two_link.json, python.json);
nothing is typed by hand. Ratios of the Python table are of figures measured in the same
`rac bench` run; ratios of interleaved C++ pairs are medians of the per-round ratios.

Provenance. Each results file records the commit its figures were measured at (and a
dirty flag), the rac version, compiler, flags, CPU, load average and date
(bench/json_out.hpp, rac.bench.provenance). --update refuses to write a table from a
file whose commit is not HEAD's, whose tree was dirty, or which records no commit (the
files written before provenance was recorded), unless --allow-stale. Every generated
table carries a line "Measured at commit XXXXXXX (rac V, date) on <CPU> with <compiler>:
<file>" (or "Measured at unknown commit ..."), whatever the mode, and the target tables
say per row which commit each figure is from; tests/python/test_provenance.py checks
that the README blocks are what these files give.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import re
import subprocess
import sys
import tempfile

HERE = pathlib.Path(__file__).resolve().parent
RESULTS = HERE / "results"


#: Every results file read by the tables, by name; filled by _load (for the stale check).
_USED: dict[str, dict] = {}


def _load(name: str) -> dict | None:
    p = RESULTS / name
    if not p.is_file():
        return None
    rep = json.loads(p.read_text())
    rep.setdefault("_file", name)
    _USED[name] = rep
    return rep


# ---- provenance -------------------------------------------------------------------------------


def git_head(root: pathlib.Path = HERE.parent) -> str | None:
    """The full commit of HEAD of the checkout holding bench/, or None."""
    try:
        r = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    return r.stdout.strip() if r.returncode == 0 else None


def _norm(p: dict | None, rep: dict, machine: dict | None = None, when: str | None = None) -> dict:
    """A provenance record in one shape: commit (None: not recorded), dirty, rac, cpu,
    compiler, flags, date. Files without one give what they do record."""
    m = machine or rep.get("machine", {})
    if p:
        return {"commit": p.get("commit") if p.get("commit") not in (None, "", "unknown") else None,
                "dirty": bool(p.get("dirty", True)), "rac": p.get("rac_version") or "unrecorded",
                "cpu": p.get("cpu") or m.get("cpu", "?"), "cpus": p.get("logical_cpus", m.get("logical_cpus", "?")),
                "mhz": p.get("cpu_mhz") or m.get("cpu_mhz", ""), "compiler": p.get("compiler", "unknown"),
                "flags": p.get("flags", ""), "date": (p.get("date_utc") or "")[:10],
                "load": p.get("load_average_start", "")}
    return {"commit": None, "dirty": True, "rac": m.get("versions", {}).get("rac", "unrecorded"),
            "cpu": m.get("cpu", "?"), "cpus": m.get("logical_cpus", "?"), "mhz": m.get("cpu_mhz", ""),
            "compiler": rep.get("compiler", "unknown"), "flags": rep.get("flags", ""), "date": (when or "")[:10],
            "load": ""}


def sources(rep: dict) -> list[tuple[list[str] | None, dict]]:
    """(groups, provenance) of a results file: one entry for a C++ file; for python.json
    the base run's (groups None: all not listed after it) and each --merge run's, the
    last run of a group being the one its rows come from."""
    base = _norm(rep.get("provenance"), rep)
    merged = rep.get("merged_runs") or []
    if not merged:
        return [(None, base)]
    owner: dict[str, int] = {}
    for k, run in enumerate(merged):
        for g in run.get("groups", []):
            owner[g] = k
    out: list[tuple[list[str] | None, dict]] = []
    groups = list(dict.fromkeys(r["group"] for r in rep.get("results", [])))
    base_groups = [g for g in groups if g not in owner]
    if base_groups:
        out.append((base_groups, base))
    for k, run in enumerate(merged):
        gs = [g for g in groups if owner.get(g) == k]
        if gs:
            out.append((gs, _norm(run.get("provenance"), rep, run.get("machine"), run.get("time_utc"))))
    return out


def source_of(rep: dict, group: str | None = None) -> dict:
    """The provenance of the rows of `group` (None: the file's, i.e. its first source)."""
    srcs = sources(rep)
    for gs, p in srcs:
        if group is not None and gs is not None and group in gs:
            return p
    return srcs[0][1]


def commit_label(p: dict) -> str:
    """'1a2b3c4', '1a2b3c4-dirty' or 'unknown commit'."""
    if p["commit"] is None:
        return "unknown commit"
    return p["commit"][:7] + ("-dirty" if p["dirty"] else "")


def _mhz(p: dict) -> str:
    try:
        return f", {float(p['mhz']):.0f} MHz"
    except (TypeError, ValueError):
        return ""


def measured_lines(rep: dict, only: set[str] | None = None) -> list[str]:
    """'Measured at commit ...' for every source of a results file (the line a table
    carries); `only`: just the sources of these groups (python.json's task group)."""
    out = []
    for gs, p in sources(rep):
        if only is not None and gs is not None and not only & set(gs):
            continue
        where = f"`bench/results/{rep['_file']}`" + (f" (groups {', '.join(gs)})" if gs else "")
        what = f"rac {p['rac']}" + (f", {p['date']}" if p["date"] else "")
        if p["commit"] is None:
            head = (f"Measured at unknown commit ({what}; no commit recorded: the file predates the benchmarks' "
                    f"provenance, an older tree than the one it ships with)")
        else:
            head = f"Measured at commit {commit_label(p)} ({what}{', load ' + p['load'] if p['load'] else ''})"
        flags = f", `{p['flags']}`" if p["flags"] and not p["flags"].startswith("not recorded") else ""
        comp = p["compiler"] if p["compiler"] not in ("", "unknown") else "compiler unrecorded"
        out.append(f"{head} on {p['cpu']} ({p['cpus']} logical CPUs{_mhz(p)}) with {comp}{flags}: {where}.")
    return out


def measured_block(*reps: dict | None, only: set[str] | None = None) -> str:
    return "\n".join(line for r in reps if r for line in measured_lines(r, only))


def stale_reasons(reps: list[dict], head: str | None) -> list[str]:
    """Why figures of these files are not of HEAD (empty: all measured at HEAD, clean tree)."""
    out = []
    for rep in reps:
        for gs, p in sources(rep):
            where = rep["_file"] + (f" ({', '.join(gs)})" if gs else "")
            if p["commit"] is None:
                out.append(f"{where}: no recorded commit (unknown provenance)")
            elif head is None:
                out.append(f"{where}: measured at {p['commit'][:7]}, but HEAD is unknown (not a git checkout)")
            elif p["commit"] != head:
                out.append(f"{where}: measured at {p['commit'][:7]}, HEAD is {head[:7]}")
            elif p["dirty"]:
                out.append(f"{where}: measured at HEAD ({head[:7]}) on a dirty tree")
    return out


def _ns(x: float) -> str:
    if x is None:
        return "n/a"
    if x >= 1e6:
        return f"{x / 1e6:.2f} ms"
    if x >= 1e4:
        return f"{x / 1e3:.0f} µs"
    if x >= 1e3:
        return f"{x / 1e3:.2f} µs"
    return f"{x:.1f} ns" if x < 100 else f"{x:.0f} ns"


def _find(report: dict, group: str, name: str) -> dict | None:
    for r in report["results"]:
        if r["group"] == group and r["name"] == name:
            return r
    return None


def _py(report: dict, name: str) -> dict | None:
    for r in report["results"]:
        if r["name"] == name:
            return r
    return None


def _verdict(ok: bool | None) -> str:
    return "n/a" if ok is None else ("met" if ok else "**missed**")


def cpp_table(default: dict, native: dict | None) -> str:
    """Every C++ benchmark: batch median, single-call tail, allocations; -march=native median."""
    head = ["| group | benchmark | median | p99 | p99.9 | max | allocs | median, -march=native |",
            "|---|---|---:|---:|---:|---:|---:|---:|"]
    rows = []
    for r in default["results"]:
        nat = _find(native, r["group"], r["name"]) if native else None
        b, s = r["batch"], r["single"]
        rows.append(f"| {r['group']} | {r['name']} | {_ns(b['median'])} | {_ns(s['p99'])} | {_ns(s['p99_9'])} | "
                    f"{_ns(s['max'])} | {r['allocations']} | {_ns(nat['batch']['median']) if nat else 'n/a'} |")
    return "\n".join(head + rows)


def pinocchio_table(pin: dict) -> str:
    head = ["| term | Pinocchio (C++) | rac (C++) | Pinocchio / rac |", "|---|---:|---:|---:|"]
    how = None
    pairs = [("M", "crba (M)", "mass_matrix"), ("C", "computeCoriolisMatrix (C)", "coriolis_matrix"),
             ("G", "computeGeneralizedGravity (G)", "gravity"),
             ("M qdd + C qd + G", "rnea (M a + C v + G, v = qd)", "inverse_dynamics"),
             ("regressor", "computeJointTorqueRegressor", "regressor (Table 3)")]
    rows = []
    for term, pn, rn in pairs:
        p, r = _find(pin, "pinocchio", pn), _find(pin, "rac", rn)
        if p and r:
            pm, rm = p["batch"]["median"], r["batch"]["median"]
            rows.append(f"| {term} | {_ns(pm)} | {_ns(rm)} | {_ratio(p, r):.1f}x |")
            how = how or ("ratios: median of the per-round ratios, each pair timed interleaved "
                          f"({len(p['round_medians'])} rounds)" if _interleaved(p, r) else
                          "ratios: of the medians, each pair timed one after the other")
    return "\n".join(head + rows + ([f"\n{how}."] if how else []))


def python_table(py: dict) -> str:
    head = ["| benchmark | value | note |", "|---|---:|---|"]
    rows = []
    for r in py["results"]:
        v, u = r["value"], r["unit"]
        if v is None:
            vs = "n/a"
        elif u == "ratio":
            vs = f"{v:.2f}x"
        elif u == "ns/call":
            vs = f"{v:.0f} ns"
        elif u == "ms":
            vs = f"{v:.3g} ms" if v < 100 else f"{v:.0f} ms"
        elif u == "abs":
            vs = f"{v:.1e}"
        else:
            vs = f"{v:g} {u}"
        rows.append(f"| {r['name']} | {vs} | {r['note']} |")
    return "\n".join(head + rows)


def _at(rep: dict, row: dict | None = None) -> str:
    """The 'measured at' cell of a target row: the commit of the file (or group) it is from."""
    return commit_label(source_of(rep, row.get("group") if row else None))


def targets(default: dict, pin: dict | None, py: dict | None) -> str:
    """The issue's targets against the measured figures; each row says which commit it is from."""
    out = ["| target | measured | verdict | measured at |", "|---|---|---|---|"]
    step = _find(default, "controller_step", "paper")
    rt = _find(default, "controller_step", "paper, no V diagnostic")
    at = _at(default)
    out.append(f"| controller step median <= 100 ns (aim 80) | {_ns(step['batch']['median'])} (paper); "
               f"{_ns(rt['batch']['median'])} without the V diagnostic | "
               f"{_verdict(step['batch']['median'] <= 100)} | {at} |")
    worst = max((r for r in default["results"] if r["group"] == "controller_step"),
                key=lambda r: r["single"]["p99_9"])
    out.append(f"| controller step p99.9 <= 1 µs | worst option: {_ns(worst['single']['p99_9'])} ({worst['name']}) | "
               f"{_verdict(worst['single']['p99_9'] <= 1000)} | {at} |")
    tp = _find(default, "controller_step", "paper (interleaved with tuned, adapting)")
    ta = _find(default, "controller_step", "tuned, adapting (inputs of its own loop, interleaved)")
    if tp and ta:
        r = _ratio(ta, tp)
        how = (f"median of {len(ta['round_medians'])} interleaved round ratios" if _interleaved(ta, tp)
               else "ratio of medians")
        out.append(f"| `tuned` step (adapting) <= 1.3x the paper configuration's step (issue 24) | "
                   f"{r:.2f}x ({_ns(ta['batch']['median'])} vs {_ns(tp['batch']['median'])}; {how}) | "
                   f"{_verdict(r <= 1.3)} | {at} |")
    lp = _find(default, "closed_loop_10s", "Simulation::run paper")
    lt = _find(default, "closed_loop_10s", "Simulation::run tuned")
    if lp and lt:
        r = lt["batch"]["median"] / lp["batch"]["median"]
        out.append(f"| `Simulation::run` tuned <= 1.3x paper (issue 24) | {r:.2f}x ({_ns(lt['batch']['median'])} vs "
                   f"{_ns(lp['batch']['median'])}; ratio of medians) | {_verdict(r <= 1.3)} | {at} |")
    rk4 = _find(default, "plant_step", "rk4 1 substep")
    out.append(f"| RK4 plant step <= 170 ns | {_ns(rk4['batch']['median'])} | {_verdict(rk4['batch']['median'] <= 170)} "
               f"| {at} |")
    allocs = sum(max(r["allocations"], 0) for r in default["results"] if "allocating" not in r["name"])
    out.append(f"| 0 allocations in step, plant, model, Simulation::run | {allocs} | {_verdict(allocs == 0)} | {at} |")
    if py:
        sim = _py(py, "simulate('tuned', 10 s, log_every=1)")
        rac10 = _py(py, "rac.simulate('paper') 10 s (controller + plant + log)")
        ats = sorted({_at(py, sim), _at(py, rac10)})
        out.append(f"| 10 s closed loop via simulate() <= 3 ms | {sim['value']:.2f} ms tuned, {rac10['value']:.2f} ms paper "
                   f"(medians) | {_verdict(max(sim['value'], rac10['value']) <= 3.0)} | {', '.join(ats)} |")
        pr = _py(py, "simulate tuned / paper (10 s, interleaved)")
        if pr:
            a, b = _py(py, "simulate('tuned', 10 s) (interleaved with paper)"), _py(py, "simulate('paper', 10 s) (interleaved with tuned)")
            out.append(f"| rac.simulate('tuned') <= 1.3x rac.simulate('paper') (issue 24) | {pr['value']:.2f}x "
                       f"({a['value']:.2f} vs {b['value']:.2f} ms; {pr['note'].split(';')[0]}) | "
                       f"{_verdict(pr['value'] <= 1.3)} | {_at(py, pr)} |")
        else:  # a python.json from before the pair: its simulate rows are of another tuned
            out.append("| rac.simulate('tuned') <= 1.3x rac.simulate('paper') (issue 24) | not measured: python.json "
                       "has no interleaved pair (`rac bench --only simulate`) | n/a | - |")
        npr = _py(py, "NumPy / rac (closed loop)")
        out.append(f"| >= 300x the NumPy implementation | {npr['value']:.0f}x | {_verdict(npr['value'] >= 300)} | "
                   f"{_at(py, npr)} |")
        mj = _py(py, "MuJoCo (Python loop) / rac")
        if mj and mj["value"] is not None:
            out.append(f"| >= 15x MuJoCo stepping the bare plant | {mj['value']:.0f}x (mj_step loop) | "
                       f"{_verdict(mj['value'] >= 15)} | {_at(py, mj)} |")
        sf = _py(py, "step / floor")
        out.append(f"| Controller.step() within 1.2x of the binding floor | {sf['value']:.2f}x | "
                   f"{_verdict(sf['value'] <= 1.2)} | {_at(py, sf)} |")
        terms = [r for r in py["results"] if r["name"].endswith("from Python: Pinocchio / rac")]
        if terms:
            lo = min(r["value"] for r in terms)
            out.append(f"| model terms faster than Pinocchio, from Python | {lo:.1f}x to "
                       f"{max(r['value'] for r in terms):.1f}x | {_verdict(lo > 1)} | {_at(py, terms[0])} |")
        bt = _py(py, "speed-up threads=2 / threads=1 (medians)")
        bm = _py(py, "speed-up threads=2 / threads=1 (minima)")
        out.append(f"| >= 1.8x batch speed-up on 2 threads | {bt['value']:.2f}x medians, {bm['value']:.2f}x minima | "
                   f"{_verdict(bt['value'] >= 1.8)} | {_at(py, bt)} |")
    if pin:
        ratios = []
        for pn, rn in [("crba (M)", "mass_matrix"), ("computeCoriolisMatrix (C)", "coriolis_matrix"),
                       ("computeGeneralizedGravity (G)", "gravity"), ("computeJointTorqueRegressor", "regressor (Table 3)")]:
            p, r = _find(pin, "pinocchio", pn), _find(pin, "rac", rn)
            if p and r:
                ratios.append(_ratio(p, r))
        if ratios:
            out.append(f"| model terms faster than Pinocchio, C++ | {min(ratios):.0f}x to {max(ratios):.0f}x | "
                       f"{_verdict(min(ratios) > 1)} | {_at(pin)} |")
    return "\n".join(out)


def _ratio(a: dict, b: dict) -> float:
    """a / b: the median of the per-round ratios when the two were timed interleaved
    (round_medians, Harness::run_interleaved), else the ratio of the medians."""
    ra, rb = a.get("round_medians"), b.get("round_medians")
    if ra and rb and len(ra) == len(rb):
        return _med([x / y for x, y in zip(ra, rb)])
    return a["batch"]["median"] / b["batch"]["median"]


def _interleaved(*rows: dict) -> bool:
    return all(r.get("round_medians") for r in rows)


def machine_line(default: dict, py: dict | None) -> str:
    m = default["machine"]
    s = (f"{m['cpu']}, {m['logical_cpus']} logical CPUs at {m.get('cpu_mhz', '?')} MHz; {default['compiler']}, "
         f"`{default['flags']}`; timer: {default['timer']['name']}, its own cost {default['timer']['cost_ns']['median']:.0f} ns "
         f"(median of back-to-back reads, subtracted)")
    if py:
        v = py["machine"]["versions"]
        s += "; " + ", ".join(f"{k} {v[k]}" for k in ("python", "numpy", "mujoco", "pinocchio") if k in v)
    return s + "."


def full() -> str:
    d, n, p, y = (_load(f) for f in ("cpp_latency.json", "cpp_latency_native.json", "cpp_pinocchio.json", "python.json"))
    if d is None:
        raise SystemExit("bench/results/cpp_latency.json not found: build and run the C++ benchmarks first")
    parts = [f"Machine: {machine_line(d, y)}", "", "### Targets", "", measured_block(d, p, y), "", targets(d, p, y), "",
             "### C++ (`bench/results/cpp_latency.json`, `cpp_latency_native.json`)", "", measured_block(d, n), "",
             "Median: per call over batches of 16 back-to-back calls (timer cost amortised). "
             "p99, p99.9, max: every call timed alone, timer cost subtracted. "
             f"{d['results'][0]['calls']} calls per benchmark after warm-up; closed loops timed one by one.", "",
             cpp_table(d, n)]
    if p:
        parts += ["", "### Pinocchio from C++ (`bench/results/cpp_pinocchio.json`)", "", measured_block(p), "",
                  f"Same arm, same inputs, same harness; {p['variant']}.", "", pinocchio_table(p)]
    if y:
        parts += ["", "### Python (`bench/results/python.json`, one `rac bench` run)", "", measured_block(y), "",
                  python_table(y)]
    return "\n".join(x for x in parts if x is not None)


def summary() -> str:
    d, p, y = (_load(f) for f in ("cpp_latency.json", "cpp_pinocchio.json", "python.json"))
    return f"Machine: {machine_line(d, y)}\n\n{measured_block(d, p, y)}\n\n{targets(d, p, y)}"


# ---- the serial-chain core against Pinocchio (bench_chain.cpp) ------------------------------------

#: (quantity, rac name, Pinocchio name) of the chain table.
CHAIN_PAIRS = [("Y_sl", "regressor_slotine_li", "computeJointTorqueRegressor"),
               ("two-velocity RNEA", "rnea_slotine_li", "rnea"), ("RNEA", "rnea", "rnea"),
               ("M (CRBA)", "crba", "crba"), ("forward dynamics, ABA", "aba", "aba"),
               ("forward dynamics, CRBA + Cholesky", "forward_dynamics_crba", "aba"),
               ("C (Christoffel)", "coriolis_matrix", "computeCoriolisMatrix"),
               ("g", "gravity_torque", "computeGeneralizedGravity"),
               ("tip Jacobian (LWA)", "tip_jacobian", "computeFrameJacobian (LWA)")]


def chain_full() -> str:
    c = _load("cpp_chain.json")
    if c is None:
        raise SystemExit("bench/results/cpp_chain.json not found: run rac_bench_chain first")
    robots = [r for r in ("panda", "ur5") if any(x["group"].startswith(r + "/") for x in c["results"])]
    head = ["| quantity | rac | Pinocchio | " + " | ".join(f"{r.capitalize() if r == 'panda' else r.upper()} rac / "
                                                          f"Pinocchio (ns) | ratio" for r in robots) + " |",
            "|---|---|---|" + "---|---|" * len(robots)]
    rows, worst, ysl, inter = [], 0.0, [], []
    for q, rn, pn in CHAIN_PAIRS:
        cells = []
        for rb in robots:
            a, b = _find(c, f"{rb}/rac", rn), _find(c, f"{rb}/pinocchio", pn)
            if not (a and b):
                cells.append("n/a | n/a")
                continue
            x = _ratio(a, b)
            inter.append(_interleaved(a, b))
            worst = max(worst, x)
            if rn == "regressor_slotine_li":
                ysl.append(x)
            cells.append(f"{a['batch']['median']:.0f} / {b['batch']['median']:.0f} | {x:.2f}x")
        rows.append(f"| {q} | `{rn}` | `{pn}` | " + " | ".join(cells) + " |")
    allocs = sum(max(r["allocations"], 0) for r in c["results"])
    how = ("ns: batch medians over all rounds; ratio: the median of the per-round ratios, each Pinocchio call and its "
           "rac peers timed interleaved" if inter and all(inter) else
           "ns: batch medians; ratio: of the medians, each rac call timed right after its Pinocchio peer")
    verdict = (f"Verdict (targets of issue 9: each at or below 1.0x Pinocchio in the same run, aim 0.5x for Y_sl): "
               f"worst pair {worst:.2f}x ({_verdict(worst <= 1.0)}); Y_sl {', '.join(f'{x:.2f}x' for x in ysl)} "
               f"(aim 0.5x {_verdict(max(ysl) <= 0.5) if ysl else 'n/a'}). Allocations in the timed loops: {allocs}.")
    return "\n".join([measured_block(c), "", f"Agreement before timing: {c['variant']}.", "",
                      f"{how}; {c['results'][0]['calls']} calls per benchmark.", "", *head, *rows, "", verdict])


def figure(path: pathlib.Path) -> None:
    """Two panels: the 10 s closed loop against the peers (log scale), and the C++ per-call
    medians with their p99.9 (the tail a 1 kHz loop must budget for)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    d, y = _load("cpp_latency.json"), _load("python.json")
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(13, 5.2), gridspec_kw={"width_ratios": [1, 1.3]})
    if y:
        bars = [("rac.simulate()\ncontroller + plant + log", "rac.simulate('paper') 10 s (controller + plant + log)"),
                ("MuJoCo mj_step loop\nplant only", "MuJoCo mj_step RK4 loop from Python 10 s, plant only"),
                ("MuJoCo rollout\nplant only", "MuJoCo mujoco.rollout 10 s, plant only"),
                ("NumPy\ncontroller + plant", "NumPy closed loop 10 s (bench/numpy_peer.py)")]
        rows = [(lab, _py(y, key)) for lab, key in bars]
        rows = [(lab, r["value"]) for lab, r in rows if r and r["value"] is not None]
        labels, vals = zip(*rows)
        colors = ["tab:green"] + ["tab:gray"] * (len(vals) - 1)
        a1.barh(range(len(vals)), vals, color=colors)
        a1.set_yticks(range(len(vals)), labels)
        a1.invert_yaxis()
        a1.set_xscale("log")
        a1.set_xlabel("wall time of 10 s at 1 kHz, from Python [ms] (median)")
        for i, v in enumerate(vals):
            a1.text(v * 1.1, i, f"{v:.3g} ms" + ("" if i == 0 else f"  ({v / vals[0]:.0f}x)"), va="center")
        a1.set_xlim(right=max(vals) * 12)
        a1.set_title("closed loop against the peers (same run)")
    groups = [r for r in d["results"] if r["group"] in ("controller_step", "plant_step", "model")
              and r["name"] != "rk4 4 substeps"]
    names = [f"{r['group'].replace('_step', '')}: {r['name']}" for r in groups]
    med = [r["batch"]["median"] for r in groups]
    tail = [r["single"]["p99_9"] for r in groups]
    idx = range(len(groups))
    a2.barh(idx, tail, color="tab:orange", alpha=0.35, label="p99.9 (each call timed alone)")
    a2.barh(idx, med, color="tab:blue", label="median (batches of 16)")
    a2.set_yticks(idx, names, fontsize=8)
    a2.invert_yaxis()
    a2.axvline(100, color="k", ls="--", lw=0.8)
    a2.text(102, len(groups) - 0.5, "100 ns", fontsize=8)
    a2.set_xlabel("ns per call (C++, -O3, this machine)")
    a2.set_title(f"C++ per call; allocations: {sum(max(r['allocations'], 0) for r in groups)}")
    a2.legend(loc="lower right", fontsize=8)
    fig.suptitle(f"rac benchmarks on {d['machine']['cpu']}, {d['machine']['logical_cpus']} CPUs (bench/results/*.json)")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    print(f"wrote {path}")


# ---- task scenarios (bench_task.cpp) ---------------------------------------------------------


def _med(xs: list[float]) -> float:
    xs = sorted(xs)
    n = len(xs)
    return xs[n // 2] if n % 2 else 0.5 * (xs[n // 2 - 1] + xs[n // 2])


#: The two-link pairs compared across builds: (label, row of the new build, row of the reference).
TWO_LINK_PAIRS = [
    ("Controller paper, V on: this tree / reference", "two_link/Controller", "paper (V diagnostic on)",
     "paper (V diagnostic on)"),
    ("Controller paper, no V: this tree / reference", "two_link/Controller", "paper, no V diagnostic",
     "paper, no V diagnostic"),
    ("Controller boundary layer, no V: this tree / reference", "two_link/Controller", "paper, boundary layer, no V",
     "paper, boundary layer, no V"),
    ("TaskController paper / reference Controller paper, V on", "two_link/TaskController", "paper",
     "paper (V diagnostic on)"),
    ("TaskController paper / reference Controller paper, no V", "two_link/TaskController", "paper",
     "paper, no V diagnostic"),
    ("TaskController boundary layer / reference Controller boundary layer, no V", "two_link/TaskController",
     "paper, boundary layer", "paper, boundary layer, no V"),
]


def interleave(ref_exe: str, new_exe: str, rounds: int, calls: int, out: pathlib.Path,
               ref_label: str = "reference", new_label: str = "this tree") -> dict:
    """Run the two binaries A B A B ... (`rounds` each) and merge their JSON."""
    runs: dict[str, list[dict]] = {ref_label: [], new_label: []}
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(rounds):
            for lab, exe in ((ref_label, ref_exe), (new_label, new_exe)):
                path = os.path.join(tmp, f"{lab.replace(' ', '_')}_{k}.json")
                subprocess.run([exe, "--calls", str(calls), "--out", path], check=True, stdout=subprocess.DEVNULL)
                runs[lab].append(json.loads(pathlib.Path(path).read_text()))
                print(f"round {k + 1}/{rounds}: {lab} done", flush=True)
    rows = []
    for lab, rs in runs.items():
        keys = [(r["group"], r["name"]) for r in rs[0]["results"]]
        for g, n in keys:
            per = [next(r for r in run["results"] if (r["group"], r["name"]) == (g, n)) for run in rs]
            rows.append({"build": lab, "group": g, "name": n, "allocations": max(r["allocations"] for r in per),
                         "median_per_round": [r["batch"]["median"] for r in per],
                         "median": _med([r["batch"]["median"] for r in per]),
                         "p99_per_round": [r["single"]["p99"] for r in per],
                         "p99_9_per_round": [r["single"]["p99_9"] for r in per],
                         "max_per_round": [r["single"]["max"] for r in per]})

    def row(build, g, n):
        return next((r for r in rows if r["build"] == build and r["group"] == g and r["name"] == n), None)

    ratios = []
    for label, g, n_new, n_ref in TWO_LINK_PAIRS:
        a, b = row(new_label, g, n_new), row(ref_label, "two_link/Controller", n_ref)
        if not (a and b):
            continue
        per_round = [x / y for x, y in zip(a["median_per_round"], b["median_per_round"])]
        ratios.append({"name": label, "ratio_of_medians": a["median"] / b["median"],
                       "median_of_round_ratios": _med(per_round), "round_ratios": per_round})
    first = runs[new_label][0]
    report = {"benchmark": "two-link step, two builds interleaved", "rounds": rounds, "calls": calls,
              "order": f"{ref_label}, {new_label}, repeated {rounds} times",
              "binaries": {ref_label: runs[ref_label][0]["variant"], new_label: first["variant"]},
              "command": " ".join(sys.argv), "machine": first["machine"], "compiler": first["compiler"],
              "flags": first["flags"], "rows": rows, "ratios": ratios}
    if "provenance" in first:  # this tree's binary: its commit is the figures' (the reference differs in headers)
        report["provenance"] = dict(first["provenance"])
        report["provenance"]["date_utc"] = runs[ref_label][0].get("provenance", first["provenance"])["date_utc"]
        report["provenance"]["load_average_start"] = runs[ref_label][0].get("provenance", first["provenance"]).get(
            "load_average_start", "")
        report["reference_provenance"] = runs[ref_label][0].get("provenance")
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(report, indent=2) + "\n")
    print(f"wrote {out}")
    return report


def task_table(t: dict) -> str:
    """cpp_task.json: every row, with the Panda step against its Pinocchio peers."""
    head = ["| group | benchmark | median | p99 | p99.9 | max | allocs |", "|---|---|---:|---:|---:|---:|---:|"]
    rows = []
    for r in t["results"]:
        b, s = r["batch"], r["single"]
        rows.append(f"| {r['group']} | {r['name']}{' (interleaved)' if r.get('round_medians') else ''} | "
                    f"{_ns(b['median'])} | {_ns(s['p99'])} | {_ns(s['p99_9'])} | {_ns(s['max'])} | {r['allocations']} |")
    inter = [r for r in t["results"] if r.get("round_medians")]
    if inter:
        rows += ["", f"Interleaved: {inter[0]['interleaved']}; the median and tails pool all rounds, the ratios "
                 "below are medians of the per-round ratios. Per-round medians (ns): " +
                 "; ".join(f"{r['name']} {', '.join(f'{x:.0f}' for x in r['round_medians'])}" for r in inter) + "."]
    return "\n".join(head + rows)


def _panda(t: dict) -> tuple[dict | None, dict | None, dict | None]:
    return (_find(t, "panda_payload/rac", "TaskController::step"),
            _find(t, "panda_payload/pinocchio", "step from Pinocchio calls"),
            _find(t, "panda_payload/pinocchio", "lean step from Pinocchio calls"))


def _how(a: dict, b: dict) -> str:
    return f"median of {len(a['round_medians'])} interleaved round ratios" if _interleaved(a, b) else "ratio of medians"


def task_targets(t: dict, tl: dict | None, py: dict | None) -> str:
    out = ["| target (issue 10) | measured | verdict | measured at |", "|---|---|---|---|"]
    rac, pin, lean = _panda(t)
    at = _at(t)
    if rac:
        m = rac["batch"]["median"]
        out.append(f"| Panda step median <= 3 µs | {_ns(m)} (p99 {_ns(rac['single']['p99'])}, "
                   f"p99.9 {_ns(rac['single']['p99_9'])}) | {_verdict(m <= 3000)} | {at} |")
        if pin:
            ratio = _ratio(rac, pin)
            out.append(f"| Panda step <= 0.5x the step from Pinocchio calls (same run) | {ratio:.2f}x "
                       f"({_ns(m)} vs {_ns(pin['batch']['median'])}; {_how(rac, pin)}) | {_verdict(ratio <= 0.5)} | {at} |")
        if lean:
            ratio = _ratio(rac, lean)
            out.append(f"| Panda step / the lean step from Pinocchio calls (same run; for the record) | {ratio:.2f}x "
                       f"({_ns(m)} vs {_ns(lean['batch']['median'])}; {_how(rac, lean)}) | - | {at} |")
        allocs = sum(max(r["allocations"], 0) for r in t["results"] if r["group"].endswith("/rac"))
        out.append(f"| 0 allocations in the step (Panda, UR5) | {allocs} | {_verdict(allocs == 0)} | {at} |")
    ur5 = _find(t, "ur5_pose/rac", "TaskController::step")
    if ur5:
        out.append(f"| UR5 pose step (for the record) | {_ns(ur5['batch']['median'])} | - | {at} |")
    if tl:
        for r in tl["ratios"]:  # every pairing: rac::Controller and the generic law, with V and without
            v = r["median_of_round_ratios"]
            out.append(f"| two-link: {r['name']} <= 1.0 | {v:.2f}x (median of {tl['rounds']} round ratios) | "
                       f"{_verdict(v <= 1.0)} | {_at(tl)} |")
    if py:
        loop = _py(py, "rac.simulate('panda_payload') 10 s")
        ratio = _py(py, "rac.simulate('panda_payload') / MuJoCo rollout (10 000 mj_step)")
        if loop:
            out.append(f"| Python: 10 s Panda closed loop <= 100 ms | {loop['value']:.1f} ms | "
                       f"{_verdict(loop['value'] <= 100)} | {_at(py, loop)} |")
        if ratio and ratio["value"] is not None:
            out.append(f"| ... and faster than MuJoCo's rollout of the bare plant | {ratio['value']:.2f}x | "
                       f"{_verdict(ratio['value'] < 1.0)} | {_at(py, ratio)} |")
    return "\n".join(out)


def two_link_table(tl: dict) -> str:
    out = [f"Builds: {'; '.join(f'{k}: {v}' for k, v in tl['binaries'].items())}. Order: {tl['order']}; "
           f"{tl['calls']} calls per benchmark per run.", "",
           "| build | benchmark | median of rounds | per-round medians | worst p99.9 | allocs |",
           "|---|---|---:|---|---:|---:|"]
    for r in tl["rows"]:
        out.append(f"| {r['build']} | {r['group']}/{r['name']} | {_ns(r['median'])} | "
                   f"{', '.join(f'{x:.0f}' for x in r['median_per_round'])} | {_ns(max(r['p99_9_per_round']))} | "
                   f"{r['allocations']} |")
    out += ["", "| ratio | of the medians | median of the per-round ratios |", "|---|---:|---:|"]
    for r in tl["ratios"]:
        out.append(f"| {r['name']} | {r['ratio_of_medians']:.2f}x | {r['median_of_round_ratios']:.2f}x |")
    return "\n".join(out)


def task_full() -> str:
    t, tl, y = _load("cpp_task.json"), _load("cpp_task_two_link.json"), _load("python.json")
    if t is None:
        raise SystemExit("bench/results/cpp_task.json not found: run rac_bench_task first")
    parts = ["### Targets", "", measured_block(t, tl, y, only={"task"}), "", task_targets(t, tl, y), "",
             "### Task controller step (`bench/results/cpp_task.json`, one run)", "", measured_block(t), "",
             f"{t['variant']}.", "", task_table(t)]
    if tl:
        parts += ["", "### Two-link step before and after the generic controller (`bench/results/cpp_task_two_link.json`)",
                  "", measured_block(tl), "", two_link_table(tl)]
    return "\n".join(parts)


#: Short names of TWO_LINK_PAIRS for the README summary, in that order.
_TWO_LINK_SHORT = ["rac::Controller with V", "rac::Controller without V", "rac::Controller boundary layer",
                   "TaskController vs the old step with V", "TaskController vs the old step without V",
                   "TaskController boundary layer"]


def task_summary() -> str:
    """README.md's task table (the BENCH-TASK-SUMMARY block): the targets, shortly."""
    t, tl, y = _load("cpp_task.json"), _load("cpp_task_two_link.json"), _load("python.json")
    if t is None:
        raise SystemExit("bench/results/cpp_task.json not found: run rac_bench_task first")
    out = [measured_block(t, tl, y, only={"task"}), "", "| target | measured | verdict | measured at |",
           "|---|---|---|---|"]
    rac, pin, lean = _panda(t)
    at = _at(t)
    if rac:
        m = rac["batch"]["median"]
        out.append(f"| Panda step (panda_payload: 3-D task, null space, payload adaptation) <= 3 µs median | {_ns(m)} "
                   f"(p99 {_ns(rac['single']['p99'])}), {rac['allocations']} allocations | {_verdict(m <= 3000)} | {at} |")
        if pin:
            x = _ratio(rac, pin)
            out.append(f"| ... <= 0.5x the same step assembled from Pinocchio calls (crba, C, g, the 7 x 70 regressor), "
                       f"same run | {x:.2f}x ({_ns(pin['batch']['median'])}; {_how(rac, pin)}) | {_verdict(x <= 0.5)} | {at} |")
        if lean:
            x = _ratio(rac, lean)
            out.append(f"| ... against the lean Pinocchio step (two rnea passes + the tip body's regressor: no M, C or "
                       f"full regressor), same run | {x:.2f}x ({_ns(lean['batch']['median'])}; {_how(rac, lean)}) | "
                       f"(record) | {at} |")
    ur5 = _find(t, "ur5_pose/rac", "TaskController::step")
    if ur5:
        out.append(f"| UR5 pose step | {_ns(ur5['batch']['median'])} | (record) | {at} |")
    if tl and tl["ratios"]:
        ref = next(iter(tl["binaries"]))
        vals = [r["median_of_round_ratios"] for r in tl["ratios"]]
        txt = "; ".join(f"{_TWO_LINK_SHORT[k] if k < len(_TWO_LINK_SHORT) else r['name']} {r['median_of_round_ratios']:.2f}x"
                        for k, r in enumerate(tl["ratios"]))
        out.append(f"| two-link step not slower for being generic ({tl['rounds']} interleaved rounds against {ref}) | "
                   f"{txt} | {_verdict(max(vals) <= 1.0)} | {_at(tl)} |")
    if y:
        loop = _py(y, "rac.simulate('panda_payload') 10 s")
        ratio = _py(y, "rac.simulate('panda_payload') / MuJoCo rollout (10 000 mj_step)")
        if loop:
            out.append(f"| 10 s Panda loop from Python <= 100 ms | {loop['value']:.1f} ms | "
                       f"{_verdict(loop['value'] <= 100)} | {_at(y, loop)} |")
        if ratio and ratio["value"] is not None:
            out.append(f"| ... faster than MuJoCo's rollout of the bare Panda, same process | {ratio['value']:.2f}x of "
                       f"10 000 mj_step | {_verdict(ratio['value'] < 1.0)} | {_at(y, ratio)} |")
    return "\n".join(out)


#: Every generated block: (file relative to the checkout, marker tag, generator).
BLOCKS = [("bench/README.md", "BENCH", full), ("README.md", "BENCH", summary),
          ("bench/README.md", "BENCH-CHAIN", chain_full), ("bench/README.md", "BENCH-TASK", task_full),
          ("README.md", "BENCH-TASK-SUMMARY", task_summary)]


def _replace(path: pathlib.Path, text: str, tag: str = "BENCH") -> None:
    src = path.read_text()
    pat = re.compile(rf"(<!-- {tag}:BEGIN -->\n).*?(<!-- {tag}:END -->)", re.S)
    if not pat.search(src):
        raise SystemExit(f"{path}: no <!-- {tag}:BEGIN --> ... <!-- {tag}:END --> block")
    path.write_text(pat.sub(lambda m: m.group(1) + text + "\n" + m.group(2), src))
    print(f"updated {path}")


def _check_fresh(allow_stale: bool) -> None:
    """Refuse (SystemExit) to write tables from results not measured at HEAD on a clean
    tree, unless allow_stale; then only warn (the tables say which commit each is from)."""
    head = git_head()
    why = stale_reasons(list(_USED.values()), head)
    if not why:
        return
    msg = "\n  ".join(why)
    if not allow_stale:
        raise SystemExit(f"report.py: results not measured at HEAD ({head[:7] if head else 'unknown'}):\n  {msg}\n"
                         "Re-run the benchmarks at HEAD (clean tree), or pass --allow-stale: the tables then say "
                         "which commit each figure is from.")
    print(f"report.py --allow-stale: tables marked with the commit they were measured at:\n  {msg}", file=sys.stderr)


def update(tags: set[str], allow_stale: bool, draw: bool = True) -> None:
    """Regenerate the blocks of BLOCKS whose tag is in `tags` (check first, write after)."""
    _USED.clear()
    texts = [(path, tag, gen()) for path, tag, gen in BLOCKS if tag in tags]
    _check_fresh(allow_stale)
    for path, tag, text in texts:
        _replace(HERE.parent / path, text, tag)
    if draw and "BENCH" in tags:
        figure(HERE.parent / "docs" / "figures" / "bench.png")


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--update", action="store_true", help="rewrite every generated block of bench/README.md and README.md")
    ap.add_argument("--update-task", action="store_true", help="rewrite only the task blocks (BENCH-TASK, "
                    "BENCH-TASK-SUMMARY)")
    ap.add_argument("--allow-stale", action="store_true", help="write tables from results of another commit (or "
                    "of none recorded): every table says which commit its figures are from")
    ap.add_argument("--no-figure", action="store_true", help="with --update: do not redraw docs/figures/bench.png")
    ap.add_argument("--task", action="store_true", help="print the task-step tables")
    ap.add_argument("--chain", action="store_true", help="print the serial-chain table")
    ap.add_argument("--interleave", nargs=2, metavar=("REF", "NEW"),
                    help="two rac_bench_task_two_link binaries to run A B A B ...")
    ap.add_argument("--rounds", type=int, default=6)
    ap.add_argument("--calls", type=int, default=1 << 20)
    ap.add_argument("--ref-label", default="reference")
    ap.add_argument("--out", default=str(RESULTS / "cpp_task_two_link.json"))
    a = ap.parse_args(argv)
    if a.interleave:
        rep = interleave(a.interleave[0], a.interleave[1], a.rounds, a.calls, pathlib.Path(a.out), a.ref_label)
        print(two_link_table(rep))
        return 0
    if a.update_task:
        update({"BENCH-TASK", "BENCH-TASK-SUMMARY"}, a.allow_stale, draw=False)
        return 0
    if a.update:
        update({tag for _p, tag, _g in BLOCKS}, a.allow_stale, draw=not a.no_figure)
        return 0
    print(task_full() if a.task else chain_full() if a.chain else full())
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
