"""Cost of a user's LTIController in the kernel (issue 11): an order-8 law against LMFC.

The canonical batch (paper car, class C, 20 m/s, dt 1 ms, 10 s + a given 1 s warm-up, stationary
start, metrics only) with the Table 2 LMFC and with an order-8 LTIController that measures
the six body signals and the four suspension travels and commands the four corner forces
(dense A 8x8, B 8x10, C 4x8, D 4x10: the PD law in D plus a filter bank in the states).
A second order-8 law has the shape of an H2/LQG body controller: the six body signals in,
the three modal demands out (A 8x8, B 8x6, C 3x8, D 3x6). All run in the same process,
alternately, ``--repeats`` times each; the figure is ns per road-step on one thread (and the
ratio of the medians to LMFC's).

Usage::

    python benches/bench_lti.py [--roads 500] [--repeats 3] [--threads 1]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import damperx


def order8_modes(car: damperx.Vehicle) -> damperx.LTIController:
    """A stable dense order-8 law on the six body signals giving the three modal demands (the
    shape of an H2/LQG body controller): PD's gains in D plus filtered feedback."""
    pd = damperx.LTIController.from_controller(car, damperx.PD())
    rng = np.random.default_rng(6)
    A = -30.0 * np.eye(8) + 5.0 * rng.standard_normal((8, 8)) / np.sqrt(8)
    B = 0.1 * rng.standard_normal((8, 6))
    C = 10.0 * rng.standard_normal((3, 8)) * np.array([[1.0], [3.0], [1.0]])
    return damperx.LTIController(A, B, C, pd.D, pd.measurements, "modes", name="order-8 modes")


def order8(car: damperx.Vehicle) -> damperx.LTIController:
    """A stable dense order-8 law: PD's modal gains as corner forces, plus filtered feedback."""
    pd = damperx.LTIController.from_controller(car, damperx.PD())
    M = np.array([[1, 1, 1, 1], [-car.a, -car.a, car.b, car.b],
                  [car.track / 2, -car.track / 2, car.track / 2, -car.track / 2]])  # fmt: skip
    rng = np.random.default_rng(8)
    meas = list(pd.measurements) + [f"travel_{c}" for c in damperx.CORNERS]
    D = np.zeros((4, 10))
    D[:, :6] = np.linalg.pinv(M) @ pd.D
    A = -30.0 * np.eye(8) + 5.0 * rng.standard_normal((8, 8)) / np.sqrt(8)
    B = 0.1 * rng.standard_normal((8, 10))
    C = 10.0 * rng.standard_normal((4, 8))
    return damperx.LTIController(A, B, C, D, meas, "forces", name="order-8")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--roads", type=int, default=500)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--start", default="stationary", help="stationary (canonical) or rest")
    args = ap.parse_args()
    car = damperx.Vehicle()
    road = damperx.ISO8608Road("C")
    laws = {
        "LMFC": damperx.LMFC(),
        "LTI 8, 6 meas -> 3 modes": order8_modes(car),
        "LTI 8, 10 meas -> 4 forces": order8(car),
    }
    kw = dict(n_roads=args.roads, seed=1, speed=20.0, duration=10.0, dt=1e-3, warmup=1.0,
              threads=args.threads, progress=False, start=args.start)  # fmt: skip
    import warnings

    warnings.simplefilter("ignore")  # the paper car's linear tyre pulls on class C: expected
    steps = args.roads * round(11.0 / 1e-3)
    times: dict[str, list[float]] = {k: [] for k in laws}
    for _ in range(args.repeats):
        for name, law in laws.items():
            t0 = time.perf_counter()
            damperx.batch(car, law, road, **kw)
            times[name].append((time.perf_counter() - t0) / steps * 1e9 * args.threads)
    base, base_min = statistics.median(times["LMFC"]), min(times["LMFC"])
    for name, t in times.items():
        ratio, ratio_min = statistics.median(t) / base, min(t) / base_min
        print(f"{name:28s} ns per road-step x threads: " + ", ".join(f"{v:.1f}" for v in t)
              + f"  (/ LMFC's: median {ratio:.2f}x, min {ratio_min:.2f}x)")  # fmt: skip


if __name__ == "__main__":
    main()
