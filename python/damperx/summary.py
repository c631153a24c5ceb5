"""Ensemble statistics of a metrics table: the per-metric mean, spread, percentiles and 95 %
confidence interval behind :meth:`damperx.Batch.summary` and :class:`damperx.Comparison`.
pandas and scipy are imported when a table is made (``import damperx`` stays light)."""

from __future__ import annotations

from typing import Any

import numpy as np

from .units import label

__all__ = ["summary_table", "column_stats", "NOT_METRICS"]


# Columns of batch.metrics that are not statistics of a road (labels, flags, band index).
NOT_METRICS = {"comfort", "comfort_level", "diverged", "divergence"}


def _t975(dof: np.ndarray) -> np.ndarray:
    """Two-sided 95 % critical value: Student's t with ``dof`` degrees of freedom (scipy), or
    the normal 1.96 when scipy is not installed. NaN where ``dof < 1``."""
    dof = np.asarray(dof, dtype=np.float64)
    try:
        from scipy import stats
    except ImportError:  # pragma: no cover - scipy is a test dependency
        crit = np.full(dof.shape, 1.959963984540054)
    else:
        crit = stats.t.ppf(0.975, np.maximum(dof, 1.0))
    return np.where(dof >= 1, crit, np.nan)


def column_stats(values: np.ndarray) -> dict[str, np.ndarray]:
    """Column statistics of a 2-D array (rows = roads), NaNs ignored per column."""
    v = np.asarray(values, dtype=np.float64)
    finite = np.isfinite(v)
    n = finite.sum(axis=0)
    out: dict[str, np.ndarray] = {}
    with np.errstate(invalid="ignore", divide="ignore"):
        masked = np.where(finite, v, 0.0)
        mean = np.where(n > 0, masked.sum(axis=0) / np.maximum(n, 1), np.nan)
        dev = np.where(finite, v - mean, 0.0)
        std = np.where(n > 1, np.sqrt((dev * dev).sum(axis=0) / np.maximum(n - 1, 1)), np.nan)
        half = _t975(n - 1) * std / np.sqrt(np.maximum(n, 1))
    pct = {}
    for q, name in ((5, "p5"), (50, "p50"), (95, "p95")):
        col = np.full(v.shape[1], np.nan)
        for j in range(v.shape[1]):
            if n[j] > 0:
                col[j] = np.percentile(v[finite[:, j], j], q)
        pct[name] = col
    out["mean"] = mean
    out["std"] = std
    out.update(pct)
    out["ci95_low"] = mean - half
    out["ci95_high"] = mean + half
    out["n"] = n
    return out


def summary_table(frame: Any) -> Any:
    """Ensemble statistics of every numeric metric column of a ``batch.metrics`` frame.

    Diverged rows are dropped; within a column, non-finite values are ignored (and not
    counted in ``n``). See :meth:`damperx.Batch.summary`.
    """
    import pandas as pd

    df = frame
    if "diverged" in df.columns:
        df = df[~df["diverged"].astype(bool)]
    cols = [
        c
        for c in df.columns
        if c not in NOT_METRICS
        and pd.api.types.is_numeric_dtype(df[c])
        and not pd.api.types.is_bool_dtype(df[c])
    ]
    st = column_stats(df[cols].to_numpy(dtype=np.float64).reshape(len(df), len(cols)))
    out = pd.DataFrame(st, index=pd.Index(cols, name="metric"))
    out["n"] = out["n"].astype(int)
    return label(out, cols)  # rows are metrics: attrs["units"] is metric -> unit
