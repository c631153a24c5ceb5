"""Stationary random-road statistics and roads that do not depend on the car (issue 9, 1 and 3).

What each test compares with:
- ensemble means of squared metrics started stationary vs the exact spectral integrals of
  ``linear.random_response`` (an independent frequency-domain computation: adaptive-graded
  Gauss-Legendre over |H|^2 Gd, with the same grid factor), within 3 standard errors;
- 10 s vs 40 s windows of the same roads (no drift, by the paired difference's standard
  error), and a rest start that does drift;
- the Welch PSD (scipy.signal.welch) of the road heights the car drives vs the road PSD that
  ``random_response`` integrates;
- replayed road heights at one x for several speeds, durations and wheelbases (the road is the
  car's input, so agreement means the same road);
- a sine road's stationary start vs the exact periodic steady state (``frequency_response``).
"""

from __future__ import annotations

import re

import numpy as np
import pytest

import damperx
from damperx import linear

# The paper's car pulls its linear tyres on class C (the model's own statistics are compared
# here, as random_response computes them): that warning is asserted once, in the fixture.
pytestmark = pytest.mark.filterwarnings("ignore::damperx.ModelValidityWarning")

SPEED = 20.0
DT = 1e-3
LMFC = dict(kp=20.0, kd=5.0, am=-80.0, bm=80.0, km=-17.1)


def _z(a: np.ndarray, exact: float) -> float:
    return (a.mean() - exact) / (a.std(ddof=1) / np.sqrt(a.size))


@pytest.fixture(scope="module")
def canonical():
    car, ctrl = damperx.Vehicle(), damperx.LMFC(**LMFC)
    road = damperx.ISO8608Road("C")
    with pytest.warns(damperx.ModelValidityWarning, match="liftoff_fraction"):
        b10 = damperx.batch(car, ctrl, road, n_roads=2000, seed=11, duration=10.0,
                            progress=False)  # fmt: skip
    th = linear.random_response(car, ctrl, road, SPEED).metrics()
    return car, ctrl, road, b10, th


COLUMNS = ["heave_accel_rms", "seat_aw", "travel_rms_fl", "tyre_load_rms_fl"]


@pytest.mark.slow
@pytest.mark.parametrize("col", COLUMNS)
def test_stationary_batch_matches_exact_random_response(canonical, col):
    # 2000 class-C roads, 10 s after the default 1 s warm-up, paper car with Table 2 LMFC;
    # the mean of each squared metric against the exact stationary mean square.
    *_, b10, th = canonical
    assert b10.meta["start"] == "stationary"
    z = _z(b10.metrics[col].to_numpy() ** 2, th[col] ** 2)
    assert abs(z) < 3.0, f"{col}: z = {z:.2f}"


@pytest.mark.slow
def test_metrics_do_not_drift_with_the_window(canonical):
    """The same 500 roads over 10 s and 40 s (the 40 s window starts with the 10 s one): the
    mean over roads of each squared metric's difference between the windows is zero within 3
    standard errors of that paired difference, ``std(a_i - b_i) / sqrt(500)``. The two
    windows of one road share their first 10 s and correlate (rho 0.98 for seat_aw, travel and
    tyre load, 0.48 for heave acceleration), so the error of two independent means would be
    up to 8 times too wide (3 of it ~24 paired standard errors). Started from rest, the 10 s
    window reads far below the exact value of random_response (the transient of the paper's
    nearly undamped warp mode), which this test can see."""
    car, ctrl, road, b10, th = canonical
    b40 = damperx.batch(car, ctrl, road, n_roads=500, seed=11, duration=40.0, progress=False)
    for col in COLUMNS:
        a = b10.metrics[col].to_numpy()[:500] ** 2
        b = b40.metrics[col].to_numpy() ** 2
        d = a - b
        se = d.std(ddof=1) / np.sqrt(d.size)
        assert abs(d.mean()) < 3 * se, f"{col}: z = {d.mean() / se:.2f}"
    with pytest.warns(damperx.NonStationaryWarning, match="starts at rest"):
        rest = damperx.batch(car, ctrl, road, n_roads=200, seed=11, duration=10.0,
                             start="rest", progress=False)  # fmt: skip
    z = _z(rest.metrics["travel_rms_fl"].to_numpy() ** 2, th["travel_rms_fl"] ** 2)
    assert z < -5, f"rest start should be biased low, z = {z:.1f}"


@pytest.mark.slow
def test_driven_road_psd_is_what_random_response_integrates():
    # Welch PSD of the front-left height the car drives (50 roads x 20 s at 1 kHz) vs the
    # temporal road PSD random_response integrates (grid factor included): within 4 standard
    # errors at 1, 5 and 20 Hz, the error taken from the 50 roads' own band ratios (a road
    # holds only ~10 lines in 0.9-1.1 Hz, so at 1 Hz it is ~8 %, at 20 Hz ~2.5 %), and within
    # 4 % (~3 standard errors) at 50 Hz, where the grid factor itself is ~8 %.
    from scipy.signal import welch

    car = damperx.Vehicle(csf=1500.0, csr=1500.0)
    road = damperx.ISO8608Road("C")
    b = damperx.batch(car, damperx.PD(), road, n_roads=50, seed=3, duration=20.0, warmup=0.0,
                      record=["road"], progress=False)  # fmt: skip
    f, p = welch(b.traces["road"][:, :, 0], fs=1 / DT, nperseg=8192, axis=-1)
    rr = linear.random_response(car, damperx.PD(), road, SPEED, outputs=["heave"])
    model = np.interp(f, rr.f, rr.road_psd)
    exact = linear.random_response(car, damperx.PD(), road, SPEED, outputs=["heave"],
                                   interpolated=False)  # fmt: skip
    continuous = np.interp(f, exact.f, exact.road_psd)
    for fc, tol in ((1.0, None), (5.0, None), (20.0, None), (50.0, 0.04)):
        sel = (f > fc * 0.9) & (f < fc * 1.1)
        per_road = p[:, sel].mean(axis=1) / model[sel].mean()
        ratio, se = per_road.mean(), per_road.std(ddof=1) / np.sqrt(per_road.size)
        assert se < 0.1, f"{fc} Hz: standard error {se:.3f}"  # the test stays sharp
        assert abs(ratio - 1) < (4 * se if tol is None else tol), f"{fc} Hz: {ratio:.3f} +- {se:.3f}"
    sel = (f > 45) & (f < 55)
    assert model[sel].mean() / continuous[sel].mean() < 0.95  # the factor is really applied


def _fl_heights(speed: float, duration: float, car: damperx.Vehicle | None = None):
    car = car or damperx.Vehicle()
    b = damperx.batch(car, damperx.LMFC(**LMFC), damperx.ISO8608Road("C"), n_roads=4, seed=5,
                      speed=speed, duration=duration, warmup=0.0, record=["road"],
                      progress=False)  # fmt: skip
    h = b.traces["road"][3, :, 0]
    return np.arange(h.size) * speed * DT, h


def test_same_road_at_every_speed_duration_and_wheelbase():
    # Road 3 replayed at 15, 20 and 25 m/s: front-left heights at the same x (multiples of
    # 0.3 m, where all three sample) agree to 1 % of the road's RMS (they are the same road);
    # a 2 s and a 20 s run share their first 40 m; a longer wheelbase drives the same front
    # profile. Before roads were fixed by the road alone, each of these gave a different road.
    runs = {v: _fl_heights(v, 4.0) for v in (15.0, 20.0, 25.0)}
    rms = runs[20.0][1].std()
    step = {15.0: 20, 20.0: 15, 25.0: 12}  # samples per 0.3 m
    common = {v: runs[v][1][:: step[v]][:150] for v in runs}
    for v in (15.0, 25.0):
        np.testing.assert_allclose(common[v], common[20.0], atol=0.01 * rms, rtol=0)
    short, long_ = _fl_heights(20.0, 2.0)[1], _fl_heights(20.0, 20.0)[1]
    np.testing.assert_allclose(short, long_[: short.size], atol=0.01 * rms, rtol=0)
    moved = _fl_heights(20.0, 4.0, damperx.Vehicle(a=1.1, b=2.0))[1]
    np.testing.assert_allclose(moved, runs[20.0][1], atol=0.01 * rms, rtol=0)


def test_sine_stationary_start_is_the_periodic_steady_state():
    # Damped car, PD, 2 cm x 10 m sine with a 90 degree phase: started stationary, the state
    # repeats after one period (0.5 s at 20 m/s) from t = 0, and the heave amplitude is
    # |H| A from linear.frequency_response; started at rest it does not repeat.
    car = damperx.Vehicle(csf=1500.0, csr=1500.0)
    road = damperx.SineRoad(amplitude=0.02, wavelength=10.0, phase_deg=90.0)
    run = damperx.simulate(car, damperx.PD(), road, speed=SPEED, duration=1.0, start="stationary")
    period = round(10.0 / SPEED / DT)
    s = run.states
    scale = np.abs(s).max(axis=0) + 1e-12
    assert np.max(np.abs(s[period : 2 * period] - s[:period]) / scale) < 1e-5
    rest = damperx.simulate(car, damperx.PD(), road, speed=SPEED, duration=1.0)
    assert np.max(np.abs(rest.states[period : 2 * period] - rest.states[:period]) / scale) > 1e-2
    h = linear.frequency_response(car, damperx.PD(), [SPEED / 10.0], SPEED,
                                  excitation=(1.0, np.exp(-0.5j * np.pi)),
                                  outputs=["heave"])["heave"].iloc[0]  # fmt: skip
    # the road is A sin(w t) = Im(A e^{jwt}): heave(t) = A Im(h e^{jwt})
    t = run.t
    want = 0.02 * np.imag(h * np.exp(2j * np.pi * SPEED / 10.0 * t))
    np.testing.assert_allclose(run.heave, want, atol=1e-6 * np.abs(want).max(), rtol=0)


def test_start_is_refused_where_there_is_no_stationary_state():
    road = damperx.ISO8608Road("C")
    for bad_road in (damperx.BumpRoad(), damperx.ProfileRoad([0, 10, 20], [0, 0.01, 0], [0, 0, 0])):
        with pytest.raises(damperx.ParameterError) as e:
            damperx.simulate(damperx.Vehicle(), damperx.PD(), bad_road, 20.0, 0.5,
                             start="stationary")  # fmt: skip
        assert e.value.parameter == "start"
    # the paper's undamped car without control: every mode is undamped
    with pytest.raises(damperx.ParameterError) as e:
        damperx.batch(damperx.Vehicle(), damperx.Passive(), road, n_roads=1, duration=0.1,
                      start="stationary", progress=False)  # fmt: skip
    assert e.value.parameter == "start"
    with pytest.raises(damperx.ParameterError) as e:
        damperx.batch(damperx.Vehicle(), damperx.PD(), road, n_roads=1, duration=0.1,
                      start="steady", progress=False)  # fmt: skip
    assert e.value.parameter == "start"
    with pytest.raises(damperx.ParameterError) as e:
        damperx.ISO8608Road("C", length=100.0)  # < 4 / n_min
    assert e.value.parameter == "length"


def test_warnings_name_the_slow_mode_and_the_road_extent():
    """What the warnings say, against MODEL.md's passive paper car (no damper, an undamped
    tyre: every mode on the imaginary axis, so it starts at rest and its time constant is
    infinite, or ~1e15 s from the eigenvalues' rounding), the saturating LMFC run (its warp
    mode) and a run longer than the road."""
    road = damperx.ISO8608Road("C")
    # the default start of an undamped car is rest: its statistics are a start-up transient
    with pytest.warns(damperx.NonStationaryWarning, match=r"infinite time constant") as w:
        b = damperx.batch(damperx.Vehicle(), damperx.Passive(), road, n_roads=2, duration=1.0,
                          progress=False)  # fmt: skip
    assert b.meta["start"] == "rest"
    msg = str(w[0].message)
    assert "it starts at rest" in msg, msg
    assert "does not decay (an infinite time constant)" in msg, msg
    # an undamped mode's transient never decays: all of the window may be transient
    assert "up to 100 % of the mean squares over the 1 s window after the 1 s warm-up" in msg
    # saturation makes the loop non-linear: the paper's slow warp mode (~111 s) is named
    with pytest.warns(damperx.NonStationaryWarning, match=r"not linear.*wheel hop \(warp\)"):
        damperx.batch(damperx.Vehicle(), damperx.LMFC(**LMFC), road, n_roads=2, duration=1.0,
                      actuator=damperx.Actuator(saturation=800.0), progress=False)  # fmt: skip
    # a well-damped car with the same saturation settles within the warm-up: no warning
    damperx.batch(damperx.Vehicle(csf=1500.0, csr=1500.0), damperx.PD(), road, n_roads=2,
                  duration=1.0, actuator=damperx.Actuator(saturation=800.0), progress=False)
    with pytest.warns(damperx.RoadExtentWarning, match="length"):
        damperx.batch(damperx.Vehicle(csf=1500.0, csr=1500.0), damperx.PD(), road, n_roads=1,
                      duration=60.0, progress=False)  # fmt: skip
