"""Tables of the study: :func:`summarize` (one row per condition and law) and
:func:`to_markdown` (a pipe table without extra dependencies)."""

from __future__ import annotations

import math

import numpy as np

from .laws import LAWS
from .._optional import require

def summarize(df):
    """One row per (condition, law): runs, success rate, error, torque, chattering
    (task scenarios: also the orientation error, recovery and torque / effort ratio)."""
    pd = require("pandas", "study", "rac.study.summarize()")

    g = df.groupby(["condition", "law"], sort=False)
    if "torque_ratio" in df:  # task scenarios: the figures of their claim
        out = pd.DataFrame({
            "runs": g.size(),
            "success_rate": g["success"].mean(),
            "diverged": g["diverged"].sum().astype(int),
            "max_error_mm_median": g["max_error_mm"].median(),
            "max_error_mm_max": g["max_error_mm"].max(),
            "rms_error_mm_median": g["rms_error_mm"].median(),
            "rms_error_mm_p90": g["rms_error_mm"].quantile(0.9),
            **({"max_error_deg_max": g["max_error_deg"].max()} if df["max_error_deg"].notna().any() else {}),
            "recovery_s_max": g["recovery_s"].max(),
            "recovered_rate": g["recovery_met"].mean(),
            "torque_ratio_max": g["torque_ratio"].max(),
            "chattering_Nm_median": g["chattering_Nm"].median(),
        }).reset_index()
        return _ordered(out, df)
    out = pd.DataFrame({
        "runs": g.size(),
        "success_rate": g["success"].mean(),
        "diverged": g["diverged"].sum().astype(int),
        "rms_error_mm_median": g["rms_error_mm"].median(),
        "rms_error_mm_p90": g["rms_error_mm"].quantile(0.9),
        "max_error_mm_max": g["max_error_mm"].max(),
        "peak_tau_Nm_median": g["peak_tau_Nm"].median(),
        "chattering_Nm_median": g["chattering_Nm"].median(),
    }).reset_index()
    return _ordered(out, df)


def _ordered(out, df):
    order = {law: i for i, law in enumerate(LAWS)}
    conds = list(dict.fromkeys(df["condition"]))
    out["_c"] = out["condition"].map({c: i for i, c in enumerate(conds)})
    out["_l"] = out["law"].map(order)
    return out.sort_values(["_c", "_l"]).drop(columns=["_c", "_l"]).reset_index(drop=True)


def to_markdown(df, floatfmt: str = ".3g") -> str:
    """A pipe table of a DataFrame (no extra dependency)."""
    def cell(v):
        if isinstance(v, (bool, np.bool_)):
            return "yes" if v else "no"
        if isinstance(v, (float, np.floating)):
            return "n/a" if not math.isfinite(v) else format(float(v), floatfmt)
        return str(v)

    cols = list(df.columns)
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for row in df.itertuples(index=False):
        lines.append("| " + " | ".join(cell(v) for v in row) + " |")
    return "\n".join(lines) + "\n"
