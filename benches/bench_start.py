"""The canonical batch per road against FlatRoad's, and a one-road 0.1 s call, with the default
warm-up (none under a stationary start since issue 22). Run it with two builds' pythons
alternately to compare them; the ratio canonical / FlatRoad is issue 22's road-cost target.

Usage::

    python benches/bench_start.py [roads]     # 300 roads x 10 s, 1 thread, 3 repeats
"""
import statistics, sys, time, warnings
import damperx
warnings.simplefilter("ignore")
car = damperx.Vehicle(); lm = damperx.LMFC(kp=20.0, kd=5.0, am=-80.0, bm=80.0, km=-17.1)
road = damperx.ISO8608Road("C")
R = int(sys.argv[1]) if len(sys.argv) > 1 else 500
out = {}
for rep in range(3):
    for name, kw in [("canonical", {}), ("flat", {"road": damperx.FlatRoad(), "warmup": 1.0})]:
        r = kw.pop("road", road)
        t = time.perf_counter()
        b = damperx.batch(car, lm, r, n_roads=R, seed=rep, duration=10.0, threads=1, progress=False, **kw)
        out.setdefault(name, []).append(time.perf_counter() - t)
        out.setdefault(name + "_warmup", []).append(b.meta.get("warmup"))
small = []
damperx.batch(car, lm, road, n_roads=1, seed=0, duration=0.1, progress=False)
for i in range(200):
    t = time.perf_counter()
    damperx.batch(car, lm, road, n_roads=1, seed=0, duration=0.1, progress=False)
    small.append(time.perf_counter() - t)
c, f = statistics.median(out["canonical"]), statistics.median(out["flat"])
print(f"canonical {c / R * 1e3:.3f} ms/road (warmup {out['canonical_warmup'][0]}), flat 11 s {f / R * 1e3:.3f} ms/road, "
      f"canonical/flat {c / f:.3f}; per measured road-step canonical {c / (R * 10000) * 1e9:.1f} ns, flat {f / (R * 11000) * 1e9:.1f} ns; "
      f"one-road 0.1 s call min {min(small) * 1e3:.3f} ms median {statistics.median(small) * 1e3:.3f} ms")
