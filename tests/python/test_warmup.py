"""No warm-up under a stationary start (issue 22): the ISO 2631 weighting filters start in
their own stationary state, computed from the same road lines as the car's.

What each test compares with:
- a sine road (deterministic): the comfort columns of a window from t = 0, started
  stationary, against the same window 60 s later in a run from rest (every transient,
  the car's and the filters', decayed by then), to 1e-6;
- random roads: seat a_w, VDV, MTVV and crest factor of a 2 s window from t = 0, started
  stationary, against a 2 s window after a 60 s warm-up from rest (no stationary machinery
  at all), ensemble means within 3 standard errors of their difference;
- the default warm-up against the rule the docs state (none where every run starts exactly
  stationary, 1 s elsewhere on a random road).
"""

from __future__ import annotations

import numpy as np
import pytest

import damperx

COMFORT = ["seat_aw", "seat_vdv", "seat_mtvv", "seat_crest_factor", "seat_peak", "pitch_aw",
           "roll_aw", "msdv"]  # fmt: skip


def test_sine_road_window_from_t0_is_the_steady_state():
    # A damped car on a 2 Hz sine (5 m at 10 m/s, the tracks 90 degrees apart): a 2 s window
    # from t = 0 started stationary reads what a 2 s window after 60 s from rest reads (60 s
    # is 120 periods, so the two windows see the same phase). Started from rest with no
    # warm-up, the filters' and the car's transients show (checked: > 1e-3 apart).
    car = damperx.Vehicle(csf=1500.0, csr=1500.0)
    road = damperx.SineRoad(amplitude=0.01, wavelength=5.0, phase_deg=90.0)
    kw = dict(n_roads=1, speed=10.0, duration=2.0, progress=False)
    now = damperx.batch(car, damperx.PD(), road, start="stationary", **kw)
    assert now.meta["warmup"] == 0.0
    later = damperx.batch(car, damperx.PD(), road, start="rest", warmup=60.0, **kw)
    cold = damperx.batch(car, damperx.PD(), road, start="rest", warmup=0.0, **kw)
    for col in COMFORT:
        a, b = now.metrics[col].iloc[0], later.metrics[col].iloc[0]
        assert a == pytest.approx(b, rel=1e-6), col
    assert abs(cold.metrics["seat_vdv"].iloc[0] / later.metrics["seat_vdv"].iloc[0] - 1) > 1e-3
    # The replayed run's trace gives its row again through Run.comfort (the filters' start is
    # in its meta); without that start (filters from rest on the stationary car) the
    # filters' own transient shows.
    run = now.replay(0)
    assert run.comfort()["seat_vdv"] == now.metrics["seat_vdv"].iloc[0]
    del run.meta["filter_start"]
    from_rest = run.comfort()
    assert abs(from_rest["seat_vdv"] / later.metrics["seat_vdv"].iloc[0] - 1) > 1e-3


@pytest.mark.slow
def test_random_road_2s_window_needs_no_warmup():
    # 400 class-B roads at 10 m/s (a 62 s run drives 620 m of the 1000 m road), the paper car
    # under PD. The 2 s windows from t = 0 and after 60 s from rest are different stretches
    # of the same roads: their means differ by less than 3 standard errors of the difference
    # (independent windows: sqrt(se_a^2 + se_b^2)).
    car, ctrl = damperx.Vehicle(csf=1500.0, csr=1500.0), damperx.PD()
    road = damperx.ISO8608Road("B")
    kw = dict(n_roads=400, seed=2026, speed=10.0, duration=2.0, progress=False)
    now = damperx.batch(car, ctrl, road, **kw)
    assert now.meta["start"] == "stationary" and now.meta["warmup"] == 0.0
    later = damperx.batch(car, ctrl, road, start="rest", warmup=60.0, **kw)
    for col in ["seat_aw", "seat_vdv", "seat_mtvv", "seat_crest_factor"]:
        a, b = now.metrics[col].to_numpy(), later.metrics[col].to_numpy()
        se = np.hypot(a.std(ddof=1), b.std(ddof=1)) / np.sqrt(a.size)
        z = (a.mean() - b.mean()) / se
        assert abs(z) < 3.0, f"{col}: z = {z:.2f}"


def test_default_warmup_follows_the_start():
    # The documented rule (damperx.batch's warmup): 0 where every run starts exactly
    # stationary, DEFAULT_WARMUP (1 s) where a transient remains, 0 on fixed roads; a given
    # warm-up is kept.
    road = damperx.ISO8608Road("B")
    kw = dict(n_roads=1, duration=0.1, progress=False)
    linear_car = damperx.Vehicle(csf=1500.0, csr=1500.0)

    def warmup(car=linear_car, **extra):
        return damperx.batch(car, damperx.PD(), extra.pop("road", road), **kw, **extra).meta[
            "warmup"
        ]

    assert damperx.DEFAULT_WARMUP == 1.0
    assert warmup() == 0.0
    assert warmup(start="rest") == 1.0
    assert warmup(warmup=0.25) == 0.25
    with pytest.warns(damperx.NonStationaryWarning, match="starts at rest"):
        assert warmup(start="rest", warmup=0.0) == 0.0
    assert warmup(road=damperx.FlatRoad()) == 0.0
    # non-linear parts (the car starts from its linear part's state) and sensor noise (its
    # response starts at rest): a transient remains
    assert warmup(car=damperx.Vehicle.sedan()) == 1.0
    assert warmup(sensor_noise=damperx.SensorNoise(heave_rate=0.01)) == 1.0


@pytest.mark.filterwarnings("ignore::damperx.NonStationaryWarning")  # the passive entry's
@pytest.mark.filterwarnings("ignore::damperx.ModelValidityWarning")  # the paper car's tyres
def test_a_comparison_reads_one_window():
    # compare() gives every entry the longest of their default warm-ups, so that paired
    # differences read the same stretch of each road: the paper car without control has no
    # decaying mode and starts at rest (1 s), so the LMFC entry waits 1 s too and equals its
    # own batch with warmup=1 to the bit (against a lone batch, not compare's own code).
    car, road = damperx.Vehicle(), damperx.ISO8608Road("B")
    kw = dict(n_roads=3, seed=9, duration=0.5, progress=False)
    c = damperx.compare({"lmfc": damperx.LMFC(), "passive": damperx.Passive()}, car=car,
                        road=road, **kw)  # fmt: skip
    assert {b.meta["warmup"] for b in c.batches.values()} == {1.0}
    alone = damperx.batch(car, damperx.LMFC(), road, warmup=1.0, **kw)
    a = c.batches["lmfc"].metrics.drop(columns=["comfort", "diverged", "divergence"])
    b = alone.metrics.drop(columns=["comfort", "diverged", "divergence"])
    assert (a.to_numpy().view(np.uint64) == b.to_numpy().view(np.uint64)).all()
    lmfc_only = damperx.compare({"lmfc": damperx.LMFC()}, car=car, road=road, **kw)
    assert lmfc_only.batches["lmfc"].meta["warmup"] == 0.0
