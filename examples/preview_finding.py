"""LMFC alone against LMFC + rear wheelbase preview (damperx.preview.rear_feedforward) on the
same 500 ISO 8608 class C roads at 10, 20 and 30 m/s: the README's "Your own controller"
finding. Prints the means of seat a_w, pitch a_w and RMS, and rear (rl) travel and actuator
force RMS, with the paired change.

    python examples/preview_finding.py [n_roads]
"""

from __future__ import annotations

import sys
import warnings

import damperx
from damperx import preview

COLUMNS = ["seat_aw", "pitch_aw", "pitch_rms", "travel_rms_rl", "force_rms_rl"]


def main(n_roads: int = 500) -> None:
    # The paper's car has no dampers and a linear tyre, which pulls on class C roads: damperx
    # warns; the comparison is of the linear model as written.
    warnings.simplefilter("ignore", damperx.ModelValidityWarning)
    car = damperx.Vehicle()
    road = damperx.ISO8608Road("C")
    print(f"{'speed':>6} {'metric':>14} {'LMFC':>10} {'+preview':>10} {'change':>8}")
    for speed in (10.0, 20.0, 30.0):
        ctrls = {
            "LMFC": damperx.LMFC(),
            "LMFC + preview": preview.rear_feedforward(car, damperx.LMFC(), speed),
        }
        cmp = damperx.compare(ctrls, car, road, n_roads=n_roads, seed=2026, speed=speed,
                              progress=False)  # fmt: skip
        base, prev = (cmp.batches[k].metrics for k in ctrls)
        for c in COLUMNS:
            b, p = base[c].mean(), prev[c].mean()
            print(f"{speed:6.0f} {c:>14} {b:10.4g} {p:10.4g} {100 * (p / b - 1):+7.1f}%")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 500)
