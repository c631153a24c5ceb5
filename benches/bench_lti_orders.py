"""Cost per LTI order (which padded orders pay for themselves, issue 22): ns per road-step on
1 thread against LMFC, modal laws of order n (A n x n dense, the six body signals in, three
modal demands out), 200 class-C roads x 5 s, alternately, 3 repeats.

Usage::

    python benches/bench_lti_orders.py [orders...]    # default 1 4 5 8 9 16 17 24
"""
import statistics, sys, time, warnings
import numpy as np
import damperx
warnings.simplefilter("ignore")
car = damperx.Vehicle()
pd = damperx.LTIController.from_controller(car, damperx.PD())
def law(n):
    rng = np.random.default_rng(n)
    A = -30.0 * np.eye(n) + 5.0 * rng.standard_normal((n, n)) / np.sqrt(n)
    B = 0.1 * rng.standard_normal((n, 6))
    C = 1.0 * rng.standard_normal((3, n))
    return damperx.LTIController(A, B, C, pd.D, pd.measurements, "modes", name=f"o{n}")
orders = [int(a) for a in sys.argv[1:]] or [1, 4, 5, 8, 9, 16, 17, 24]
road = damperx.ISO8608Road("C")
lm = damperx.LMFC(kp=20.0, kd=5.0, am=-80.0, bm=80.0, km=-17.1)
ctrls = {"lmfc": lm, **{f"o{n}": law(n) for n in orders}}
R, D = 200, 5.0
times = {k: [] for k in ctrls}
for rep in range(3):
    for k, c in ctrls.items():
        t = time.perf_counter()
        damperx.batch(car, c, road, n_roads=R, seed=1, duration=D, warmup=0.0, threads=1, progress=False)
        times[k].append(time.perf_counter() - t)
base = statistics.median(times["lmfc"])
for k, v in times.items():
    m = statistics.median(v)
    print(f"{k:6s} {m / (R * D / 1e-3) * 1e9:7.1f} ns/road-step  {m / base:5.2f}x LMFC")
