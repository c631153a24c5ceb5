"""Fixed costs of small calls (issue 12, item 5): what a `batch` of one road costs, and a loop
of many small batches (an optimisation loop or a sweep of points with few roads) against one
batch of the same road-seconds.

Usage::

    python benches/bench_small.py               # 50 calls; 1000 points x 4 roads x 1 s
    python benches/bench_small.py --points 10000

Every call after the first reuses what depends only on (car, controller, actuator, dt, road
definition): the road's FFT plan and coherency table, the eigenvalue checks, the stationary
start's modal model and the thread pool; the first call (in the same process) pays them. A
batch of at most 32 roads also keeps its roads (lines, grid, stationary-start inputs, and the
start of each car, controller and speed) for the next call on the same roads, so the one-road
call is timed both on the same road (a repeated call's case) and on a new road every call.
"""

from __future__ import annotations

import argparse
import os
import time
import warnings

import numpy as np

import damperx

warnings.simplefilter("ignore", damperx.ModelValidityWarning)


def timed(fn, n):
    fn()
    walls = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        walls.append(time.perf_counter() - t0)
    return np.min(walls) * 1e3, np.median(walls) * 1e3


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=50)
    ap.add_argument("--points", type=int, default=1000)
    ap.add_argument("--roads", type=int, default=4)
    args = ap.parse_args()
    print(f"damperx {damperx.__version__} ({damperx.build_info()['simd']}), load average "
          f"{os.getloadavg()[0]:.2f}")
    car, ctrl = damperx.Vehicle(), damperx.LMFC()
    random = damperx.ISO8608Road("C")
    for label, road in (("ISO 8608 C", random), ("FlatRoad", damperx.FlatRoad())):
        for threads in (None, 1):
            lo, med = timed(lambda: damperx.batch(car, ctrl, road, n_roads=1, duration=0.1,
                                                  threads=threads, progress=False), args.calls)
            print(f"1 road x 0.1 s, {label}, threads={threads}: {lo:.2f} ms min, "
                  f"{med:.2f} ms median")
    # Each call on a road no call drove before: the road is generated, not copied.
    fresh = iter(range(1000, 1000 + 10 * args.calls))
    lo, med = timed(lambda: damperx.batch(car, ctrl, random, n_roads=1, duration=0.1,
                                          first_road=next(fresh), progress=False), args.calls)
    print(f"1 road x 0.1 s, ISO 8608 C, a new road every call: {lo:.2f} ms min, "
          f"{med:.2f} ms median")
    t = time.perf_counter()
    ctrls = [damperx.LMFC(kp=18.0 + 4.0 * i / args.points) for i in range(args.points)]
    for i, c in enumerate(ctrls):
        damperx.batch(car, c, random, n_roads=args.roads, duration=1.0, first_road=i * args.roads,
                      progress=False)
    loop = time.perf_counter() - t
    # An optimisation loop: every design on the same roads (common random numbers), which
    # small batches keep (road::iso8608::kept) with their stationary-start inputs (each new
    # controller computes its own start).
    t = time.perf_counter()
    for c in ctrls:
        damperx.batch(car, c, random, n_roads=args.roads, duration=1.0, progress=False)
    same = time.perf_counter() - t
    t = time.perf_counter()
    damperx.batch(car, ctrl, random, n_roads=args.points * args.roads, duration=1.0,
                  progress=False)
    one = time.perf_counter() - t
    rs = args.points * args.roads
    print(f"{args.points} points x {args.roads} roads x 1 s, one call per point (each a new "
          f"controller): {loop:.2f} s; one call of {rs} roads x 1 s: {one:.2f} s; ratio "
          f"{loop / one:.2f} (target <= 2)")
    print(f"the same points, every one on roads 0..{args.roads - 1} (an optimisation loop): "
          f"{same:.2f} s, ratio {same / one:.2f}")
    # The same points as a damperx.sweep (in-process): the driver packs many points' roads into
    # each native call (per-road controllers), so its fixed costs are per chunk, not per point.
    kps = [18.0 + 4.0 * i / args.points for i in range(args.points)]
    t = time.perf_counter()
    damperx.sweep({"vehicle": car, "controller": ctrl, "road": random,
                   "run": {"duration": 1.0, "n_roads": args.roads, "seed": 0}},
                  axes={"controller.kp": kps}, common_random_numbers=False, progress=False)
    swept = time.perf_counter() - t
    print(f"the same {args.points} points as one damperx.sweep: {swept:.2f} s; ratio to one "
          f"batch call {swept / one:.2f} (target <= 2)")
    t = time.perf_counter()
    damperx.sweep({"vehicle": car, "controller": ctrl, "road": random,
                   "run": {"duration": 1.0, "n_roads": args.roads, "seed": 0}},
                  axes={"controller.kp": kps}, progress=False)
    crn = time.perf_counter() - t
    print(f"the same sweep with common random numbers (its default): {crn:.2f} s; ratio "
          f"{crn / one:.2f}")


if __name__ == "__main__":
    main()
