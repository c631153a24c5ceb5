"""How much of LMFC's gain over a passive car survives on a damper that can only dissipate?

Five set-ups of ``damperx.Vehicle.sedan()`` on the same ISO 8608 class C roads at 20 m/s,
started stationary, compared road by road (one ``damperx.compare`` call):

- ``passive``: the sedan's own bilinear dampers, no control;
- ``skyhook (semi-active)``: the clipped skyhook law on a semi-active damper in place of the
  passive ones;
- ``LMFC (semi-active)``: the paper's Table 2 LMFC on that semi-active damper (its demand
  clipped to what the damper can produce);
- ``LMFC (ideal)``: the same LMFC on the paper's ideal actuator;
- ``LMFC (1050 N)``: that actuator saturated at 1050 N.

In the four controlled set-ups the device replaces the passive dampers (as in the paper's car,
which has none), so the three LMFC set-ups differ only in what delivers the force. The
semi-active damper spans the passive rates: ``SEMI_ACTIVE`` below (a CDC valve's 0.3-4 kN s/m,
answering in 15 ms).

Run ``python examples/semi_active.py [n_roads] [figure.png]``; ``scripts/findings.py`` runs
:func:`run` for the README's table.
"""

from __future__ import annotations

import sys
from typing import Any

import damperx

#: The semi-active damper of the finding: N s/m, N s/m, s.
SEMI_ACTIVE = damperx.SemiActiveDamper(c_min=300.0, c_max=4000.0, response_time=0.015)
#: The skyhook rate of the clipped skyhook law, N s/m.
C_SKY = 4000.0
#: Speed (m/s), duration (s) of each road, and the warm-up before it (s): the semi-active
#: loops start from the car with the valve at c_min, whose heave mode decays with a time
#: constant of ~3 s, and the bare car's wheel hop under the ideal LMFC in ~2.3 s; after 6 s
#: what is left of either start is under NonStationaryWarning's 1 % of the mean squares.
SPEED, DURATION, WARMUP = 20.0, 10.0, 6.0

#: Columns of the table: (label, how to read it from a batch's metrics).
COLUMNS = (
    "seat a_w (m/s^2)", "pitch a_w (rad/s^2)", "tyre-load ratio", "travel RMS (mm)",
    "bump-stop (%)", "clip (%)", "dissipated (W)", "actuator power (W)",
)  # fmt: skip


def setups() -> dict[str, dict[str, Any]]:
    """The five set-ups as ``damperx.compare`` entries."""
    sedan = damperx.Vehicle.sedan()
    bare = sedan.replace(damper_front=None, damper_rear=None)  # the valve replaces the damper
    lmfc = damperx.LMFC()
    return {
        "passive": {"car": sedan, "controller": damperx.Passive()},
        "skyhook (semi-active)": {"car": bare, "controller": damperx.Skyhook(c_sky=C_SKY),
                                  "actuator": SEMI_ACTIVE},
        "LMFC (semi-active)": {"car": bare, "controller": lmfc, "actuator": SEMI_ACTIVE},
        "LMFC (ideal)": {"car": bare, "controller": lmfc},
        "LMFC (1050 N)": {"car": bare, "controller": lmfc,
                          "actuator": damperx.Actuator(saturation=1050.0)},
    }  # fmt: skip


def corner_mean(m: Any, stem: str) -> Any:
    """The four corners' mean of a per-corner column, per road."""
    return sum(m[f"{stem}_{c}"] for c in damperx.CORNERS) / 4


def per_road(m: Any) -> dict[str, Any]:
    """Each table column, per road, from a batch's metrics (SI units scaled as labelled)."""
    clip = corner_mean(m, "clip_fraction") + corner_mean(m, "saturation_fraction")
    return {
        "seat a_w (m/s^2)": m["seat_aw"],
        "pitch a_w (rad/s^2)": m["pitch_aw"],
        "tyre-load ratio": corner_mean(m, "tyre_load_ratio"),
        "travel RMS (mm)": 1e3 * corner_mean(m, "travel_rms"),
        "bump-stop (%)": 100 * corner_mean(m, "bump_stop_fraction"),
        "clip (%)": 100 * clip,
        # heat in the four corners' dampers (passive and semi-active), W
        "dissipated (W)": sum(m[f"damper_power_{c}"] for c in damperx.CORNERS),
        # mean power the force element puts into the suspension, sum of f v over the corners
        # (negative for a semi-active damper: it only takes energy out)
        "actuator power (W)": m["power_mean"],
    }


def run(n_roads: int, seed: int) -> damperx.Comparison:
    """The five set-ups on the same ``n_roads`` roads of master seed ``seed``."""
    import warnings

    with warnings.catch_warnings():
        # the ideal LMFC pulls a tyre now and then; the table states the validity figures
        warnings.simplefilter("ignore", damperx.ModelValidityWarning)
        return damperx.compare(setups(), road=damperx.ISO8608Road("C"), n_roads=n_roads,
                               seed=seed, speed=SPEED, duration=DURATION, warmup=WARMUP,
                               progress=False)  # fmt: skip


def figure(cmp: damperx.Comparison, path: str) -> None:
    """Seat a_w against the RMS dynamic tyre-load ratio, one cloud of roads per set-up."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    for name, m in cmp.metrics.items():
        ax.scatter(corner_mean(m, "tyre_load_ratio"), m["seat_aw"], s=6, alpha=0.5, label=name)
    ax.set_xlabel("RMS dynamic tyre load / static load (mean of corners)")
    ax.set_ylabel("seat a_w, ISO 2631-1 Wk (m/s²)")
    ax.set_title("Vehicle.sedan(), class C, 20 m/s: each point a road")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


if __name__ == "__main__":
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 200
    cmp = run(n, seed=2025)
    for name, m in cmp.metrics.items():
        vals = per_road(m)
        print(f"{name:24s}", "  ".join(f"{k} {float(v.mean()):.4g}" for k, v in vals.items()))
    if len(sys.argv) > 2:
        figure(cmp, sys.argv[2])
