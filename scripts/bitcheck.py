"""Bit-identity fingerprint of damperx results (issue 10/11/12 refactors must keep it).

Usage: python scripts/bitcheck.py | diff - scripts/bitcheck_baseline.txt
The baseline was made on 5f78bd6, before issues 10-12; every change since kept it. It is not a
test of correctness (the tests compare with independent references): it shows when a refactor
moves the last bits of the canonical batch, a rest-start PD batch, a sine-road run or the
paper's reproduce table.
"""
import hashlib, warnings, tempfile
import numpy as np
import pandas as pd
import damperx

warnings.simplefilter("ignore")


def h(a):
    return hashlib.sha256(np.ascontiguousarray(a, dtype=np.float64).tobytes()).hexdigest()[:16]


car = damperx.Vehicle()
lmfc = damperx.LMFC(kp=20.0, kd=5.0, am=-80.0, bm=80.0, km=-17.1)
road = damperx.ISO8608Road("C")
b = damperx.batch(car, lmfc, road, n_roads=200, seed=7, speed=20.0, duration=10.0, dt=1e-3,
                  progress=False)
m = b.metrics
# Column names normalised (tire -> tyre) so the one-name rename of issue 10 keeps the order.
m = m.rename(columns=lambda c: c.replace("tire", "tyre"))
# The damper columns (issue 25) came after the baseline: they are fingerprinted on their own
# line, so the columns that were there keep their own fingerprint.
DAMPER = ("damper_power_", "clip_fraction_")
numeric = sorted(c for c in m.columns if pd.api.types.is_numeric_dtype(m[c]))
cols = [c for c in numeric if not c.startswith(DAMPER)]
print("canonical_batch_200", h(m[cols].to_numpy(dtype=np.float64)), len(cols), "columns")
new = [c for c in numeric if c.startswith(DAMPER)]
print("canonical_batch_200_damper", h(m[new].to_numpy(dtype=np.float64)), len(new), "columns")
for c in ["seat_aw", "heave_accel_rms", "travel_rms_fl"]:
    if c in m:
        print("  ", c, h(m[c].to_numpy()))
b2 = damperx.batch(car, damperx.PD(kp=20.0, kd=5.0), road, n_roads=64, seed=3, speed=15.0,
                   duration=5.0, dt=1e-3, progress=False, start="rest")
m2 = b2.metrics.rename(columns=lambda c: c.replace("tire", "tyre"))
cols2 = sorted(c for c in m2.columns
               if pd.api.types.is_numeric_dtype(m2[c]) and not c.startswith(DAMPER))
print("pd_rest_batch_64", h(m2[cols2].to_numpy(dtype=np.float64)))
sine = damperx.SineRoad(amplitude=0.05, wavelength=20.0, phase_deg=90.0)
r = damperx.simulate(car, lmfc, sine, speed=20.0, duration=5.0, dt=1e-3)
print("simulate_sine_lmfc", h(r.states), h(r.forces))
with tempfile.TemporaryDirectory() as d:
    from damperx.reproduce import reproduce
    rows = reproduce(d)
    s = repr([(x["road"], x["quantity"], float(x["PD"]).hex(), float(x["LMFC"]).hex()) for x in rows])
    print("reproduce_table", hashlib.sha256(s.encode()).hexdigest()[:16], len(rows), "rows")
