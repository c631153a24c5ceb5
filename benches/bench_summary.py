"""Time a store's per-point summary (``damperx.study.store.summarise``) at scale.

A study of ``--points`` points (one sampled range, ``[sample] n``) with ``--roads`` roads per
point; the rows table has every column a real sweep writes (ids, parameters, all metrics,
``comfort``, ``diverged``), filled with random numbers (a few NaN/inf and diverged roads), so
no simulation is needed. Prints the time of the summary alone and checks a sample of points
against a plain numpy loop (the statistics' definition).

    python benches/bench_summary.py --points 100000 --roads 10
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pyarrow as pa

import damperx
from damperx import _native
from damperx.study.store import summarise


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--points", type=int, default=100_000)
    ap.add_argument("--roads", type=int, default=10)
    args = ap.parse_args()
    t0 = time.perf_counter()
    study = damperx.Study({
        "vehicle": {"ms": {"min": 1200.0, "max": 1800.0}},
        "road": {"type": "sine"},
        "run": {"n_roads": args.roads, "duration": 1.0},
        "sample": {"n": args.points, "method": "lhs"},
    })  # fmt: skip
    print(f"study of {study.n_points} points built in {time.perf_counter() - t0:.1f} s")
    n, r = study.n_points, study.n_roads
    rng = np.random.default_rng(0)
    point = np.repeat(np.arange(n), r)
    cols = {"point": pa.array(point), "road": pa.array(np.tile(np.arange(r), n))}
    for name in study.parameter_columns:
        vals = [study.points[p][name] for p in range(n)]
        arr = pa.array(vals)
        cols[name] = arr.take(pa.array(point))
    names = [nm for nm, _ in _native.metric_units()]
    for name in names:
        x = rng.random(n * r)
        x[rng.integers(0, n * r, 50)] = np.nan
        x[rng.integers(0, n * r, 50)] = np.inf
        cols[name] = pa.array(x)
    cols["comfort"] = pa.array(["not uncomfortable"] * (n * r))
    diverged = np.zeros(n * r, dtype=bool)
    diverged[rng.integers(0, n * r, 100)] = True
    cols["diverged"] = pa.array(diverged)
    cols["divergence"] = pa.array([""] * (n * r))
    rows = pa.table(cols)
    print(f"rows table: {rows.num_rows:,} rows x {rows.num_columns} columns")
    t0 = time.perf_counter()
    summary = summarise(study, rows)
    dt = time.perf_counter() - t0
    cells = n * len(names)
    print(f"summary of {n:,} points x {len(names)} metrics: {dt:.2f} s "
          f"({dt / cells * 1e6:.3f} us per cell)")  # fmt: skip
    # spot check against the definition, numpy on one point at a time
    for p in rng.integers(0, n, 20):
        sel = (point == p) & ~diverged
        for name in names[:5]:
            v = np.asarray(rows.column(name))[sel]
            v = v[np.isfinite(v)]
            got = [summary.column(f"{name}_{s}")[p].as_py() for s in ("mean", "std", "p95", "max")]
            want = [v.mean(), v.std(ddof=1), np.percentile(v, 95), v.max()]
            np.testing.assert_allclose(got, want, rtol=1e-12)
    print("spot check against numpy: ok")


if __name__ == "__main__":
    main()
