"""Probe rac as a hostile user would and tabulate what happens (issue 13).

    python scripts/fault_probe.py [--markdown] [--json FILE]

Every case is one call with one bad input. Its outcome is one of

    named     raises TypeError/ValueError/MemoryError/KeyboardInterrupt (or the
              callback's own exception) whose message names the argument or field
    vague     raises, but the message does not name it (e.g. pybind11's
              "incompatible function arguments")
    status    returns, with a fault bit in the status word (the real-time contract)
    accepted  returns as if nothing were wrong (silent coercion, or a hidden fault)
    abort     the process dies (SIGABRT, std::terminate, ...); batch cases run in a
              subprocess so that an abort is counted, not suffered

The same script measured the code before issue 13 (commit e990982, built from a
`git archive` of it) and after; docs/faults.md has both tables.
"""

from __future__ import annotations

import argparse
import datetime
import json
import subprocess
import sys
import textwrap
from collections import Counter, defaultdict

import numpy as np

import rac
from rac import _core

OUTCOMES = ("named", "vague", "status", "accepted", "abort")


def classify_call(fn, name: str) -> str:
    """Run fn(); classify by what it raised or returned (an int/tuple status is inspected)."""
    try:
        r = fn()
    except (TypeError, ValueError, MemoryError, KeyboardInterrupt, OverflowError, RuntimeError) as e:
        return "named" if name in str(e) else "vague"
    if isinstance(r, str) and r == "status":
        return "status"
    return "accepted"


# --- bad array-likes --------------------------------------------------------------------
def bad_arrays(n: int):
    good = np.arange(1.0, n + 1)
    return {
        "list of str": [str(x) for x in good],
        "str": "1.0",
        "complex": good.astype(complex) + 1j,
        "bool": np.ones(n, dtype=bool),
        "list of bool": [True] * n,
        "datetime64": np.array(["2020-01-01"] * n, dtype="datetime64[D]"),
        "object": good.astype(object),
        "masked": np.ma.array(good, mask=[True] + [False] * (n - 1)),
        "None": None,
        "dict": {},
        "wrong shape": np.ones(n + 1),
        "2-D": np.ones((n, 1)),
    }


STEP_ARGS = ("q", "qd", "X", "Xd", "Xd_dot", "Xd_ddot", "X_dot")


def step_cases():
    """Controller.step / step_into / _floor, Plant.step / acceleration, the model functions, set P_hat."""
    base = {k: np.array([0.3, 0.9]) for k in STEP_ARGS[:-1]}
    base["X"] = np.array([1.0, 1.0])
    base["Xd"] = np.array([1.0, 1.0])
    out = []
    for arg in STEP_ARGS:
        for label, bad in bad_arrays(2).items():
            if arg == "X_dot" and bad is None:
                continue  # None is X_dot's documented "absent"
            def fn(arg=arg, bad=bad):
                kw = dict(base)
                kw[arg] = bad
                c = _core.Controller()
                c.step(**kw)
                return "status" if c.status & _core.status.FAULT_MASK else None
            out.append(("Controller.step array argument", f"{arg} = {label}", fn, arg))
            if arg != "X_dot":
                def fn2(arg=arg, bad=bad):
                    kw = dict(base)
                    kw[arg] = bad
                    st = _core.Controller().step_into(np.zeros(2), **kw)
                    return "status" if st & _core.status.FAULT_MASK else None
                out.append(("Controller.step_into array argument", f"{arg} = {label}", fn2, arg))
    for label, bad in bad_arrays(2).items():
        out.append(("Plant / model-function array argument", f"Plant.step tau = {label}",
                    lambda bad=bad: _core.Plant().step(bad, 1e-3), "tau"))
        out.append(("Plant / model-function array argument", f"Plant.acceleration q = {label}",
                    lambda bad=bad: _core.Plant().acceleration(0.0, bad, np.zeros(2), np.zeros(2)), "q"))
        out.append(("Plant / model-function array argument", f"mass_matrix q = {label}",
                    lambda bad=bad: _core.mass_matrix(np.ones(5), bad), "q"))
        out.append(("Plant / model-function array argument", f"forward_kinematics q = {label}",
                    lambda bad=bad: _core.forward_kinematics(1.0, 1.0, bad), "q"))
    for label, bad in bad_arrays(5).items():
        def fp(bad=bad):
            c = _core.Controller()
            c.P_hat = bad
        out.append(("Controller.P_hat setter", f"P_hat = {label}", fp, "P_hat"))
    return out


# --- config fields of the wrong type ----------------------------------------------------
def _field_kind(v):
    if isinstance(v, bool):
        return "bool"
    if isinstance(v, int) and not hasattr(v, "name"):
        return "int"
    if isinstance(v, float):
        return "float"
    if isinstance(v, np.ndarray):
        return "array"
    if hasattr(v, "__members__") or hasattr(type(v), "__members__"):
        return "enum"
    return "struct"


BAD_BY_KIND = {
    "float": {"str": "abc", "None": None, "list": [1.0, 2.0], "complex": 1 + 2j, "bool": True},
    "int": {"str": "abc", "None": None, "float": 2.5, "complex": 1 + 2j, "bool": True},
    "bool": {"str": "yes", "None": None, "int": 2, "float": 0.5},
    "array": {"str": "abc", "None": None, "list of str": ["a", "b"], "complex": np.array([1 + 1j, 2]),
              "bool": np.array([True, False])},
    "enum": {"None": None, "float": 2.5, "list": [1], "complex": 1 + 2j},
    "struct": {"str": "abc", "None": None, "float": 1.0},
}

CONFIG_CLASSES = ("ControllerConfig", "ArmParameters", "Scenario", "SensorModel", "PayloadEvent", "Path",
                  "Disturbance", "UnstructuredTerms", "XFilterConfig")


def config_cases():
    out = []
    for cls_name in CONFIG_CLASSES:
        cls = getattr(_core, cls_name)
        obj = cls()
        for field in sorted(dir(obj)):
            if field.startswith("_"):
                continue
            attr = getattr(cls, field, None)
            if not isinstance(attr, property) or attr.fset is None:
                continue
            kind = _field_kind(getattr(obj, field))
            for label, bad in BAD_BY_KIND[kind].items():
                def fn(cls=cls, field=field, bad=bad):
                    o = cls()
                    setattr(o, field, bad)
                out.append((f"config field of the wrong type ({kind})", f"{cls_name}.{field} = {label}", fn, field))
    return out


# --- what a configuration may ask for ----------------------------------------------------
def _sc(**edits):
    sc = _core.tuned_scenario()
    for k, v in edits.items():
        obj = sc
        *path, last = k.split(".")
        for p in path:
            obj = getattr(obj, p)
        setattr(obj, last, v)
    return sc


def validation_cases():
    out = []
    # Scenario.validate() must refuse what the run cannot do (no work started).
    for label, edits, name in [
        ("dt = 1e-300", {"controller.dt": 1e-300}, "dt"),
        ("dt = 1e-9, duration 1e6 s", {"controller.dt": 1e-9, "duration": 1e6}, "controller.dt"),
        ("dt = 1e-6, duration 1e5 s", {"controller.dt": 1e-6, "duration": 1e5}, "controller.dt"),
        ("duration 1e6 s at 1 kHz, full log", {"duration": 1e6}, "bytes"),
    ]:
        out.append(("configuration beyond bounds (Scenario.validate)", label, lambda e=edits: _sc(**e).validate(), name))

    def big_arm(torque_limit: bool):
        def fn():
            cfg = _core.ControllerConfig(torque_limit=torque_limit, tau_max=np.array([35.0, 35.0]))
            k = cfg.known
            k.l1 = k.l2 = k.m1 = k.m2 = 1e200
            cfg.known = k
            c = _core.Controller(cfg)
            tau = c.step(np.array([0.3, 0.9]), np.zeros(2), np.array([1.0, 1.0]), np.array([1.01, 1.0]),
                         np.zeros(2), np.zeros(2))
            if not np.all(np.isfinite(tau)):
                return None  # an infinite torque handed out: "accepted"
            return "status" if c.status & _core.status.FAULT_MASK else None
        return fn
    out.append(("derived quantity not finite (nominal arm 1e200)", "no torque limit", big_arm(False), "known"))
    out.append(("derived quantity not finite (nominal arm 1e200)", "torque limit 35 N m", big_arm(True), "known"))

    def set_p(v):
        def fn():
            c = _core.Controller()
            c.P_hat = v
            c.step(np.array([0.3, 0.9]), np.zeros(2), np.array([1.0, 1.0]), np.array([1.01, 1.0]), np.zeros(2),
                   np.zeros(2))
            return "status" if c.status & _core.status.FAULT_MASK else None
        return fn
    # 1e308 is finite: P_hat0 = 1e308 passes the constructor too, so the setter takes it
    for label, v in [("NaN", np.full(5, np.nan)), ("Inf", np.full(5, np.inf)),
                     ("1e308 (finite: valid for P_hat0 too)", np.full(5, 1e308))]:
        out.append(("setter validated like the constructor (set_P_hat)", label, set_p(v), "P_hat"))

    def hidden_inf():
        # A finite nominal model whose torque overflows for an in-range input: the torque
        # limit must not turn the Inf into tau_max reported as SATURATED only.
        cfg = _core.ControllerConfig(torque_limit=True, tau_max=np.array([35.0, 35.0]))
        k = cfg.known
        k.l1 = k.l2 = k.m1 = k.m2 = 1e101
        cfg.known = k
        try:
            c = _core.Controller(cfg)
        except ValueError as e:
            raise ValueError(f"known: {e}")
        c.step(np.array([0.3, 0.9]), np.zeros(2), np.array([1.0, 1.0]), np.array([1.0, 1.0]), np.zeros(2),
               np.array([9e5, -9e5]))
        st = c.status
        return "status" if st & _core.status.FAULT_NUMERICAL else None
    out.append(("torque limit hides a non-finite torque", "arm 1e101, Xd_ddot (9e5, -9e5)", hidden_inf, "known"))
    return out


# --- batches, threads and callbacks (subprocess: an abort is counted) -------------------
BATCH_PRELUDE = textwrap.dedent("""
    import sys, numpy as np
    from rac import _core
    def sc(**e):
        s = _core.tuned_scenario(); s.duration = 0.2
        for k, v in e.items():
            o = s
            *p, last = k.split('.')
            for x in p: o = getattr(o, x)
            setattr(o, last, v)
        return s
    def bypass(s):
        # a scenario the up-front validation cannot see through: the worker meets it
        return s
""")

BATCH_CASES = [
    ("simulate_batch dt=1e-300", "_core.simulate_batch([sc(), sc(**{'controller.dt': 1e-300})], 2)", "run 1"),
    ("simulate_batch log beyond memory", "_core.simulate_batch([sc(), sc(duration=1e6)], 2)", "run 1"),
    ("study_run_metrics dt=1e-300", "_core.study_run_metrics([sc(), sc(**{'controller.dt': 1e-300})], 2)", "run 1"),
    ("study_run_metrics log beyond memory", "_core.study_run_metrics([sc(), sc(duration=1e6)], 2)", "run 1"),
    ("progress callback raises ValueError",
     "def cb(n):\n    raise ValueError('cb boom')\n_core.study_run_metrics([sc() for _ in range(4)], 2, progress=cb)",
     "cb boom"),
    ("progress callback raises KeyboardInterrupt",
     "def cb(n):\n    raise KeyboardInterrupt('cb stop')\n_core.study_run_metrics([sc() for _ in range(4)], 2, progress=cb)",
     "cb stop"),
    ("rac.simulate_many dt=1e-300", "import rac\nrac.simulate_many([sc(), sc(**{'controller.dt': 1e-300})], progress=False)",
     "dt"),
]


def batch_cases():
    out = []
    for label, code, name in BATCH_CASES:
        def fn(code=code, name=name):
            src = BATCH_PRELUDE + "\ntry:\n" + textwrap.indent(code, "    ") + (
                "\nexcept BaseException as e:\n    print('RAISED', type(e).__name__, str(e)); sys.exit(3)\n"
                "print('RETURNED')\n")
            p = subprocess.run([sys.executable, "-c", src], capture_output=True, text=True, timeout=120)
            if p.returncode < 0 or p.returncode in (134, 139) or "terminate called" in p.stderr:
                return "abort"
            if "RAISED" in p.stdout:
                return "named" if name in p.stdout else "vague"
            return "accepted"
        out.append(("batch / worker thread / callback exception", label, fn, name))
    return out


def run(groups):
    rows = []
    for cls, label, fn, name in groups:
        if cls.startswith("batch"):
            res = fn()
        else:
            res = classify_call(fn, name)
        rows.append({"class": cls, "case": label, "outcome": res})
    return rows


def table(rows) -> str:
    by = defaultdict(Counter)
    order = []
    for r in rows:
        if r["class"] not in by:
            order.append(r["class"])
        by[r["class"]][r["outcome"]] += 1
    lines = ["| input class | cases | " + " | ".join(OUTCOMES) + " |", "|---|---|" + "---|" * len(OUTCOMES)]
    tot = Counter()
    for c in order:
        n = sum(by[c].values())
        tot += by[c]
        lines.append(f"| {c} | {n} | " + " | ".join(str(by[c][o]) for o in OUTCOMES) + " |")
    lines.append(f"| **total** | {sum(tot.values())} | " + " | ".join(str(tot[o]) for o in OUTCOMES) + " |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--json", help="write every case and its outcome here")
    ap.add_argument("--only", default="step,config,validation,batch")
    ap.add_argument("-v", "--verbose", action="store_true", help="list every case that is not 'named'/'status'")
    a = ap.parse_args(argv)
    groups = []
    sel = a.only.split(",")
    if "step" in sel:
        groups += step_cases()
    if "config" in sel:
        groups += config_cases()
    if "validation" in sel:
        groups += validation_cases()
    if "batch" in sel:
        groups += batch_cases()
    rows = run(groups)
    print(f"rac {getattr(rac, '__version__', '?')} from {rac.__file__}, {datetime.date.today()}")
    print(table(rows))
    if a.verbose:
        for r in rows:
            if r["outcome"] not in ("named", "status"):
                print(f"  {r['outcome']:9s} {r['class']}: {r['case']}")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
