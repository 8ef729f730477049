"""Argument checks shared by every ``rac`` command (report, simulate, animate, bench,
compare, sweep): each returns the parsed value or raises ``argparse.ArgumentTypeError``
with one line naming the bad value, so that a bad option exits with status 2 before
anything is written."""

from __future__ import annotations

import argparse
import math
import os
import tempfile
from pathlib import Path

#: Longest run a command accepts [s]: 10^6 s (11.6 days) of 1 kHz control is 10^9 steps.
MAX_DURATION_S = 1e6
#: Largest log a command may ask for [bytes] (this machine class has 24 GiB).
LOG_BUDGET_BYTES = 4 << 30
#: Seeds are unsigned 64-bit in C++.
MAX_SEED = 2**63 - 1


def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got '{text}'") from None


def positive_float(text: str) -> float:
    v = _number(text)
    if not (v > 0 and math.isfinite(v)):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text}")
    return v


def duration(text: str) -> float:
    """A run length in seconds: finite, > 0 and at most `MAX_DURATION_S`."""
    v = positive_float(text)
    if v > MAX_DURATION_S:
        raise argparse.ArgumentTypeError(f"must be at most {MAX_DURATION_S:g} s, got {text}")
    return v


def positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got '{text}'") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {text}")
    if v > MAX_SEED:
        raise argparse.ArgumentTypeError(f"must be at most {MAX_SEED}, got {text}")
    return v


def seed(text: str) -> int:
    """A random seed: an integer in [0, 2^63)."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got '{text}'") from None
    if not 0 <= v <= MAX_SEED:
        raise argparse.ArgumentTypeError(f"must be in [0, {MAX_SEED}], got {text}")
    return v


def _nearest_existing(p: Path) -> Path:
    p = p.absolute()
    while not p.exists() and p != p.parent:
        p = p.parent
    return p


def _probe(d: Path) -> bool:
    """Can a file be created in the existing folder d? (root passes os.access checks on
    read-only permission bits but not on read-only file systems; a probe tells the truth)."""
    try:
        fd, name = tempfile.mkstemp(prefix=".rac-probe-", dir=d)
    except OSError:
        return False
    os.close(fd)
    os.unlink(name)
    return True


def out_dir(text: str) -> str:
    """An output folder: not empty, not an existing file, and inside a writable folder."""
    if not text.strip():
        raise argparse.ArgumentTypeError("must name a folder, got ''")
    p = Path(text)
    if p.exists() and not p.is_dir():
        raise argparse.ArgumentTypeError(f"'{text}' exists and is not a folder")
    base = _nearest_existing(p)
    if not base.is_dir():
        raise argparse.ArgumentTypeError(f"'{text}' cannot be created: '{base}' is not a folder")
    if not _probe(base):
        raise argparse.ArgumentTypeError(f"'{text}' is not writable ('{base}' does not accept new files)")
    return text


def out_file(text: str, suffixes: tuple = ()) -> str:
    """An output file: not empty, not an existing folder, with an allowed suffix, in a writable folder."""
    if not text.strip():
        raise argparse.ArgumentTypeError("must name a file, got ''")
    p = Path(text)
    if p.is_dir():
        raise argparse.ArgumentTypeError(f"'{text}' is a folder, not a file")
    if suffixes and p.suffix.lower() not in suffixes:
        raise argparse.ArgumentTypeError(f"'{text}' must end in {' or '.join(suffixes)}")
    if p.exists() and not os.access(p, os.W_OK):
        raise argparse.ArgumentTypeError(f"'{text}' exists and is read-only")
    base = _nearest_existing(p.parent)
    if not base.is_dir() or not _probe(base):
        raise argparse.ArgumentTypeError(f"'{text}' is not writable ('{base}' does not accept new files)")
    return text


def out_file_of(*suffixes: str):
    def check(text: str) -> str:
        return out_file(text, suffixes)

    check.__name__ = "out_file"
    return check


def in_file(text: str) -> str:
    p = Path(text)
    if not p.is_file():
        raise argparse.ArgumentTypeError(f"no such file: '{text}'")
    return text


def log_bytes(rows: int, joints: int = 2, task: int = 2, params: int = 5) -> int:
    """Bytes of a closed-loop log: t, V, status and the q, qd, tau, X, Xd, e, P_hat columns."""
    return int(rows) * 8 * (3 + 3 * joints + 3 * task + params)


def check_run_size(sc, option: str = "--duration") -> str | None:
    """None if the scenario's run fits its log budget (`LOG_BUDGET_BYTES` for a two-link
    run; an N-joint arm's ``max_log_bytes``, counted by its ``log_bytes()``), else one line
    saying why not."""
    from .arm_scenario import ArmScenario

    try:
        rows = sc.log_rows()
        if isinstance(sc, ArmScenario):
            need, budget = sc.log_bytes(), float(sc.max_log_bytes)
            if need > budget:
                return (f"{option} {sc.duration:g} s needs a {need / 2**30:.1f} GiB log on {sc.arm.name} "
                        f"(budget {budget / 2**30:.3g} GiB, the scenario's max_log_bytes): shorten the run")
            return None
    except (ValueError, TypeError, OverflowError) as exc:
        return f"{option}: {exc}"
    need = log_bytes(rows, len(sc.q0))
    if need > LOG_BUDGET_BYTES:
        return (f"{option} {sc.duration:g} s with --log-every {sc.log_every} needs a {need / 2**30:.1f} GiB log "
                f"(budget {LOG_BUDGET_BYTES / 2**30:.0f} GiB): shorten the run or raise --log-every")
    return None
