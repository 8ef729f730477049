"""Render the benchmark JSON in bench/results/ as the Markdown tables of the READMEs.

    python bench/report.py            # print the tables
    python bench/report.py --update   # rewrite the blocks between the BENCH markers
                                      # of bench/README.md (full) and README.md (summary),
                                      # and draw docs/figures/bench.png
    python bench/report.py --update-task   # only the BENCH-TASK block of bench/README.md
    python bench/report.py --interleave REF NEW [--rounds 6] [--calls N]
        # run two builds of rac_bench_task_two_link A B A B ... and write
        # results/cpp_task_two_link.json (medians per round, ratios of adjacent runs)

Every figure comes from one of the JSON files (cpp_latency.json, cpp_latency_native.json,
cpp_pinocchio.json, python.json); nothing is typed by hand. Ratios of the Python table
are of figures measured in the same `rac bench` run.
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


def _load(name: str) -> dict | None:
    p = RESULTS / name
    return json.loads(p.read_text()) if p.is_file() else None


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
    pairs = [("M", "crba (M)", "mass_matrix"), ("C", "computeCoriolisMatrix (C)", "coriolis_matrix"),
             ("G", "computeGeneralizedGravity (G)", "gravity"),
             ("M qdd + C qd + G", "rnea (M a + C v + G, v = qd)", "inverse_dynamics"),
             ("regressor", "computeJointTorqueRegressor", "regressor (Table 3)")]
    rows = []
    for term, pn, rn in pairs:
        p, r = _find(pin, "pinocchio", pn), _find(pin, "rac", rn)
        if p and r:
            pm, rm = p["batch"]["median"], r["batch"]["median"]
            rows.append(f"| {term} | {_ns(pm)} | {_ns(rm)} | {pm / rm:.1f}x |")
    return "\n".join(head + rows)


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


def targets(default: dict, pin: dict | None, py: dict | None) -> str:
    """The issue's targets against the measured figures."""
    out = ["| target | measured | verdict |", "|---|---|---|"]
    step = _find(default, "controller_step", "paper")
    rt = _find(default, "controller_step", "paper, no V diagnostic")
    out.append(f"| controller step median <= 100 ns (aim 80) | {_ns(step['batch']['median'])} (paper); "
               f"{_ns(rt['batch']['median'])} without the V diagnostic | "
               f"{_verdict(step['batch']['median'] <= 100)} |")
    worst = max((r for r in default["results"] if r["group"] == "controller_step"),
                key=lambda r: r["single"]["p99_9"])
    out.append(f"| controller step p99.9 <= 1 µs | worst option: {_ns(worst['single']['p99_9'])} ({worst['name']}) | "
               f"{_verdict(worst['single']['p99_9'] <= 1000)} |")
    rk4 = _find(default, "plant_step", "rk4 1 substep")
    out.append(f"| RK4 plant step <= 170 ns | {_ns(rk4['batch']['median'])} | {_verdict(rk4['batch']['median'] <= 170)} |")
    allocs = sum(max(r["allocations"], 0) for r in default["results"] if "allocating" not in r["name"])
    out.append(f"| 0 allocations in step, plant, model, Simulation::run | {allocs} | {_verdict(allocs == 0)} |")
    if py:
        sim = _py(py, "simulate('tuned', 10 s, log_every=1)")
        rac10 = _py(py, "rac.simulate('paper') 10 s (controller + plant + log)")
        out.append(f"| 10 s closed loop via simulate() <= 3 ms | {sim['value']:.2f} ms tuned, {rac10['value']:.2f} ms paper "
                   f"(medians) | {_verdict(max(sim['value'], rac10['value']) <= 3.0)} |")
        npr = _py(py, "NumPy / rac (closed loop)")
        out.append(f"| >= 300x the NumPy implementation | {npr['value']:.0f}x | {_verdict(npr['value'] >= 300)} |")
        mj = _py(py, "MuJoCo (Python loop) / rac")
        if mj and mj["value"] is not None:
            out.append(f"| >= 15x MuJoCo stepping the bare plant | {mj['value']:.0f}x (mj_step loop) | "
                       f"{_verdict(mj['value'] >= 15)} |")
        sf = _py(py, "step / floor")
        out.append(f"| Controller.step() within 1.2x of the binding floor | {sf['value']:.2f}x | {_verdict(sf['value'] <= 1.2)} |")
        terms = [r for r in py["results"] if r["name"].endswith("from Python: Pinocchio / rac")]
        if terms:
            lo = min(r["value"] for r in terms)
            out.append(f"| model terms faster than Pinocchio, from Python | {lo:.1f}x to "
                       f"{max(r['value'] for r in terms):.1f}x | {_verdict(lo > 1)} |")
        bt = _py(py, "speed-up threads=2 / threads=1 (medians)")
        bm = _py(py, "speed-up threads=2 / threads=1 (minima)")
        out.append(f"| >= 1.8x batch speed-up on 2 threads | {bt['value']:.2f}x medians, {bm['value']:.2f}x minima | "
                   f"{_verdict(bt['value'] >= 1.8)} |")
    if pin:
        ratios = []
        for pn, rn in [("crba (M)", "mass_matrix"), ("computeCoriolisMatrix (C)", "coriolis_matrix"),
                       ("computeGeneralizedGravity (G)", "gravity"), ("computeJointTorqueRegressor", "regressor (Table 3)")]:
            p, r = _find(pin, "pinocchio", pn), _find(pin, "rac", rn)
            if p and r:
                ratios.append(p["batch"]["median"] / r["batch"]["median"])
        if ratios:
            out.append(f"| model terms faster than Pinocchio, C++ | {min(ratios):.0f}x to {max(ratios):.0f}x | "
                       f"{_verdict(min(ratios) > 1)} |")
    return "\n".join(out)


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
    parts = [f"Machine: {machine_line(d, y)}", "", "### Targets", "", targets(d, p, y), "",
             "### C++ (`bench/results/cpp_latency.json`, `cpp_latency_native.json`)", "",
             "Median: per call over batches of 16 back-to-back calls (timer cost amortised). "
             "p99, p99.9, max: every call timed alone, timer cost subtracted. "
             f"{d['results'][0]['calls']} calls per benchmark after warm-up; closed loops timed one by one.", "",
             cpp_table(d, n)]
    if p:
        parts += ["", "### Pinocchio from C++ (`bench/results/cpp_pinocchio.json`)", "",
                  f"Same arm, same inputs, same harness; {p['variant']}.", "", pinocchio_table(p)]
    if y:
        parts += ["", "### Python (`bench/results/python.json`, one `rac bench` run)", "", python_table(y)]
    return "\n".join(x for x in parts if x is not None)


def summary() -> str:
    d, p, y = (_load(f) for f in ("cpp_latency.json", "cpp_pinocchio.json", "python.json"))
    return f"Machine: {machine_line(d, y)}\n\n{targets(d, p, y)}"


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
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(report, indent=2) + "\n")
    print(f"wrote {out}")
    return report


def task_table(t: dict) -> str:
    """cpp_task.json: every row, with the Panda step against its Pinocchio-assembled peer."""
    head = ["| group | benchmark | median | p99 | p99.9 | max | allocs |", "|---|---|---:|---:|---:|---:|---:|"]
    rows = []
    for r in t["results"]:
        b, s = r["batch"], r["single"]
        rows.append(f"| {r['group']} | {r['name']} | {_ns(b['median'])} | {_ns(s['p99'])} | {_ns(s['p99_9'])} | "
                    f"{_ns(s['max'])} | {r['allocations']} |")
    return "\n".join(head + rows)


def task_targets(t: dict, tl: dict | None, py: dict | None) -> str:
    out = ["| target (issue 10) | measured | verdict |", "|---|---|---|"]
    rac = _find(t, "panda_payload/rac", "TaskController::step")
    pin = _find(t, "panda_payload/pinocchio", "step from Pinocchio calls")
    if rac:
        m = rac["batch"]["median"]
        out.append(f"| Panda step median <= 3 µs | {_ns(m)} (p99 {_ns(rac['single']['p99'])}, "
                   f"p99.9 {_ns(rac['single']['p99_9'])}) | {_verdict(m <= 3000)} |")
        if pin:
            ratio = m / pin["batch"]["median"]
            out.append(f"| Panda step <= 0.5x the step from Pinocchio calls (same run) | {ratio:.2f}x "
                       f"({_ns(m)} vs {_ns(pin['batch']['median'])}) | {_verdict(ratio <= 0.5)} |")
        allocs = sum(max(r["allocations"], 0) for r in t["results"] if r["group"].endswith("/rac"))
        out.append(f"| 0 allocations in the step (Panda, UR5) | {allocs} | {_verdict(allocs == 0)} |")
    ur5 = _find(t, "ur5_pose/rac", "TaskController::step")
    if ur5:
        out.append(f"| UR5 pose step (for the record) | {_ns(ur5['batch']['median'])} | - |")
    if tl:
        for r in tl["ratios"]:  # every pairing: rac::Controller and the generic law, with V and without
            v = r["median_of_round_ratios"]
            out.append(f"| two-link: {r['name']} <= 1.0 | {v:.2f}x (median of {tl['rounds']} round ratios) | "
                       f"{_verdict(v <= 1.0)} |")
    if py:
        loop = _py(py, "rac.simulate('panda_payload') 10 s")
        ratio = _py(py, "rac.simulate('panda_payload') / MuJoCo rollout (10 000 mj_step)")
        if loop:
            out.append(f"| Python: 10 s Panda closed loop <= 100 ms | {loop['value']:.1f} ms | "
                       f"{_verdict(loop['value'] <= 100)} |")
        if ratio and ratio["value"] is not None:
            out.append(f"| ... and faster than MuJoCo's rollout of the bare plant | {ratio['value']:.2f}x | "
                       f"{_verdict(ratio['value'] < 1.0)} |")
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
    parts = ["### Targets", "", task_targets(t, tl, y), "",
             "### Task controller step (`bench/results/cpp_task.json`, one run)", "",
             f"{t['variant']}.", "", task_table(t)]
    if tl:
        parts += ["", "### Two-link step before and after the generic controller (`bench/results/cpp_task_two_link.json`)",
                  "", two_link_table(tl)]
    return "\n".join(parts)


def _replace(path: pathlib.Path, text: str, tag: str = "BENCH") -> None:
    src = path.read_text()
    pat = re.compile(rf"(<!-- {tag}:BEGIN -->\n).*?(<!-- {tag}:END -->)", re.S)
    if not pat.search(src):
        raise SystemExit(f"{path}: no <!-- {tag}:BEGIN --> ... <!-- {tag}:END --> block")
    path.write_text(pat.sub(lambda m: m.group(1) + text + "\n" + m.group(2), src))
    print(f"updated {path}")


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--update", action="store_true", help="rewrite the BENCH blocks of bench/README.md and README.md")
    ap.add_argument("--update-task", action="store_true", help="rewrite only the BENCH-TASK block of bench/README.md")
    ap.add_argument("--task", action="store_true", help="print the task-step tables")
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
        _replace(HERE / "README.md", task_full(), "BENCH-TASK")
        return 0
    if a.task:
        print(task_full())
        return 0
    if a.update:
        _replace(HERE / "README.md", full())
        _replace(HERE.parent / "README.md", summary())
        figure(HERE.parent / "docs" / "figures" / "bench.png")
    else:
        print(full())
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
