"""Cost of real suspension hardware in the kernel (issue 25): damper curves, anti-roll bars and
semi-active dampers, against the paper car, in one process.

The canonical batch (class C, 20 m/s, dt 1 ms, 10 s + 1 s warm-up (given: every set-up the same work), stationary start, metrics
only) with Table 2 LMFC on:

- the paper car (the base);
- the paper car with a 3:1 bilinear damper with a knee on each axle and anti-roll bars;
- the paper car on a semi-active damper (no lag, and a 15 ms lag) against LMFC on the ideal
  actuator.

All run alternately in the same process, ``--repeats`` times each; the figure is ns per
road-step on ``--threads`` threads (times the thread count) and the ratio of the medians to
the base.

Usage::

    python benches/bench_hardware.py [--roads 500] [--repeats 3] [--threads 1]
"""

from __future__ import annotations

import argparse
import statistics
import time
import warnings

import damperx


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--roads", type=int, default=500)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--threads", type=int, default=1)
    args = ap.parse_args()
    paper = damperx.Vehicle()
    knee = damperx.Damper.bilinear(700.0, 2100.0, knee_velocity=0.2, c_compression_high=350.0,
                                   c_rebound_high=1000.0)  # fmt: skip
    hardware = paper.replace(damper_front=knee, damper_rear=knee, arb_front=30000.0,
                             arb_rear=15000.0)  # fmt: skip
    lmfc = damperx.LMFC()
    setups = {
        "paper car, LMFC": (paper, None),
        "curves + bars, LMFC": (hardware, None),
        "semi-active, LMFC": (paper, damperx.SemiActiveDamper(300.0, 4000.0)),
        "semi-active 15 ms, LMFC": (paper, damperx.SemiActiveDamper(300.0, 4000.0, 0.015)),
    }
    road = damperx.ISO8608Road("C")
    kw = dict(n_roads=args.roads, seed=1, speed=20.0, duration=10.0, dt=1e-3, warmup=1.0,
              threads=args.threads, progress=False, start="stationary")  # fmt: skip
    warnings.simplefilter("ignore")  # the paper car's linear tyre pulls on class C: expected
    steps = args.roads * round(11.0 / 1e-3)
    times: dict[str, list[float]] = {k: [] for k in setups}
    for _ in range(args.repeats):
        for name, (car, act) in setups.items():
            t0 = time.perf_counter()
            damperx.batch(car, lmfc, road, actuator=act, **kw)
            times[name].append((time.perf_counter() - t0) / steps * 1e9 * args.threads)
    base = statistics.median(times["paper car, LMFC"])
    print(f"{args.roads} roads x 11 s, {args.threads} thread(s), {args.repeats} repeats")
    print(f"{'set-up':26s} {'ns/road-step (median)':>22s} {'min':>8s} {'vs paper car':>13s}")
    for name, t in times.items():
        med = statistics.median(t)
        print(f"{name:26s} {med:22.1f} {min(t):8.1f} {med / base:12.2f}x")


if __name__ == "__main__":
    main()
