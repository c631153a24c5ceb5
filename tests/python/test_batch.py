"""Proof tests of ``damperx.batch`` (issue 3): determinism, replay, sweeps, divergence, the
streamed metrics against an offline numpy recomputation, and bad input.

Every comparison here is against something the engine did not compute the same way: another
thread count / lane width / chunking of the same ensemble (bit-identity), a separately run batch
or replay (bit-identity), or numpy formulas written from MODEL.md and the metric definitions of
``damperx.metrics`` (RMS / peak / mean over the samples after the warm-up).
"""

from __future__ import annotations

import re

import numpy as np
import pytest
from conftest import tyre_pulls

import damperx

G = 9.80665  # standard gravity, m/s^2 (the engine's static wheel loads use it)
DT = 1e-3
DUR = 1.0  # measured seconds per road: short keeps the suite fast
CAR = damperx.Vehicle()
LMFC = damperx.LMFC()
ROAD = damperx.ISO8608Road(road_class="C")

# The paper's undamped car on class C: its linear tyre pulls on nearly every road (a
# liftoff_fraction of ~0.3 at the rear), which damperx rightly warns about. These tests are
# about the batch machinery, so that warning is expected throughout.
pytestmark = tyre_pulls


def run_batch(**kw):
    """A small default ensemble: paper car, LMFC, class C, 20 m/s, 1 s + 1 s warm-up (given:
    a batch's default warm-up is none when every run starts exactly stationary, which a
    sweep with a passive pair does not)."""
    args = dict(
        car=CAR,
        controller=LMFC,
        road=ROAD,
        n_roads=11,
        seed=3,
        speed=20.0,
        duration=DUR,
        dt=DT,
        warmup=1.0 if isinstance(kw.get("road", ROAD), damperx.ISO8608Road) else None,
        progress=False,
    )
    args.update(kw)
    return damperx.batch(**args)


def numeric(df):
    """The engine's numeric metric columns (everything but the presentation columns)."""
    return df.drop(columns=["comfort", "diverged", "divergence"]).to_numpy(dtype=np.float64)


def assert_bits_equal(a, b, what=""):
    """Bit-for-bit equality of float arrays (distinguishes -0.0 from 0.0; NaN == same NaN)."""
    a = np.ascontiguousarray(a, dtype=np.float64)
    b = np.ascontiguousarray(b, dtype=np.float64)
    assert a.shape == b.shape, (what, a.shape, b.shape)
    diff = a.view(np.uint64) != b.view(np.uint64)
    if diff.any():
        idx = np.argwhere(diff)[:5]
        detail = [(tuple(i), a[tuple(i)], b[tuple(i)]) for i in idx]
        raise AssertionError(f"{what}: {diff.sum()} entries differ, e.g. {detail}")


@pytest.fixture(scope="module")
def base():
    # 11 roads in lanes of 8: the second lane group is only partly filled (roads 8, 9, 10)
    return run_batch(threads=1, lanes=8)


# --- 1. determinism -------------------------------------------------------------------------


def test_metrics_are_finite_and_nonzero(base):
    m = base.metrics
    assert list(m.index) == list(range(11)) and m.index.name == "road"
    assert not m["diverged"].any() and (m["divergence"] == "").all()
    x = numeric(m)
    assert np.isfinite(x).all()
    # a class C road excites every body mode: nothing is identically zero
    for col in ("heave_rms", "pitch_rms", "roll_rms", "force_rms_fl", "seat_aw"):
        assert (m[col] > 0).all(), col


@pytest.mark.parametrize("threads", [1, 2])
@pytest.mark.parametrize("lanes", [1, 2, 4, 8])
def test_threads_and_lanes_bit_identical(base, threads, lanes):
    # compares with: the same ensemble on 1 thread in lanes of 8
    b = run_batch(threads=threads, lanes=lanes)
    assert_bits_equal(numeric(b.metrics), numeric(base.metrics), f"threads={threads} lanes={lanes}")
    assert (b.metrics["comfort"] == base.metrics["comfort"]).all()


@pytest.mark.parametrize("first, m, lanes", [(4, 5, 8), (0, 3, 2), (7, 4, 4), (10, 1, 1)])
def test_chunking_bit_identical(base, first, m, lanes):
    # compares with: rows first..first+m of the bigger batch (road i of a chunk is road
    # (seed, first_road + i)); chunks straddle the bigger batch's lane groups
    b = run_batch(n_roads=m, first_road=first, lanes=lanes, threads=2)
    assert len(b.metrics) == m
    assert_bits_equal(
        numeric(b.metrics), numeric(base.metrics)[first : first + m], f"chunk {first}+{m}"
    )


def test_recording_does_not_change_metrics(base):
    # compares with: the metrics-only batch
    b = run_batch(record=["states", "road", "seat_accel"], decimate=3, threads=2)
    assert_bits_equal(numeric(b.metrics), numeric(base.metrics), "record=")


def test_other_seed_other_metrics(base):
    b = run_batch(seed=4)
    x, y = numeric(b.metrics), numeric(base.metrics)
    # every road differs (its random profile does) in every RMS column
    for col in ("heave_rms", "roll_rms", "seat_aw", "tyre_load_rms_rr"):
        j = list(b.metrics.columns).index(col)
        assert (x[:, j] != y[:, j]).all(), col
    # and road i of seed 3 is not road i+1 of seed 3 either (roads are not shifted copies)
    assert (np.diff(y[:, 0]) != 0).all()


# --- 2. replay --------------------------------------------------------------------------------


@pytest.mark.parametrize("i", [0, 5, 7, 8, 10])
def test_replay_metrics_equal_row(base, i):
    # compares with: row i of the batch (10 is the last road of a partly filled lane group)
    run = base.replay(i)
    assert run.diverged is None
    names = list(run.metrics)
    assert names == list(base.metrics.columns[: len(names)])
    got = np.array([run.metrics[k] for k in names])
    want = base.metrics.loc[i, names].to_numpy(dtype=np.float64)
    assert_bits_equal(got, want, f"replay({i})")


def test_replay_rejects_bad_road(base):
    for bad in (11, -1, 1.5):
        with pytest.raises(damperx.ParameterError) as e:
            base.replay(bad)
        assert e.value.parameter == "road"


RECORD = ["states", "forces", "road", "body_accel", "suspension_travel", "tyre_load",
          "seat_accel"]  # fmt: skip


def test_replay_traces_equal_recorded_traces():
    # compares with: the batch's own recorded traces, at the decimated samples of the replay
    k = 7
    b = run_batch(n_roads=5, lanes=4, record=RECORD, decimate=k, threads=2)
    n_steps = round((1.0 + DUR) / DT)
    n_rec = n_steps // k + 1
    assert set(b.traces) == set(RECORD)
    for q in RECORD:
        assert b.traces[q].shape == (5, n_rec, damperx.RECORDABLE[q]), q
    np.testing.assert_allclose(b.t_record, np.arange(n_rec) * k * DT, rtol=0, atol=1e-12)
    sx, sy = damperx.DEFAULT_SEAT
    for i in (0, 3, 4):  # road 4 is alone in its (padded) lane group
        run = b.replay(i)
        assert run.t.shape == (n_steps + 1,)
        np.testing.assert_allclose(run.t[::k], b.t_record, rtol=0, atol=1e-12)
        for q in RECORD[:-1]:
            assert_bits_equal(b.traces[q][i], getattr(run, q)[::k], f"road {i} {q}")
        # the seat acceleration is body_accel combined at the seat (MODEL.md kinematics:
        # the seat, sx ahead of and sy left of the CG, moves by z - sx*theta + sy*phi)
        a = run.body_accel[::k]
        seat = a[:, 0] - sx * a[:, 1] + sy * a[:, 2]
        np.testing.assert_allclose(b.traces["seat_accel"][i][:, 0], seat, rtol=1e-12, atol=1e-15)


# --- 3. sweeps ----------------------------------------------------------------------------------


@pytest.mark.filterwarnings("ignore::damperx.NonStationaryWarning")  # equality, not stationarity, is tested
def test_car_and_controller_sequences_equal_separate_batches():
    # 3 (car, controller) pairs x 4 roads as one sweep of 12 runs: run 4j + r drives road
    # (seed, 4j + r), so the separate batch of pair j must start at first_road = 4j.
    cars = [CAR, CAR.replace(ms=1300.0, iyy=1900.0), CAR.replace(ksf=21000.0, ksr=22000.0)]
    ctrls = [LMFC, damperx.PD(kp=30.0, kd=6.0), damperx.Passive()]
    sweep = run_batch(
        car=[c for c in cars for _ in range(4)],
        controller=[c for c in ctrls for _ in range(4)],
        n_roads=12,
        threads=2,
    )
    assert len(sweep.metrics) == 12
    for j, (car, ctrl) in enumerate(zip(cars, ctrls)):
        sep = run_batch(car=car, controller=ctrl, n_roads=4, first_road=4 * j, lanes=2)
        assert_bits_equal(
            numeric(sweep.metrics)[4 * j : 4 * j + 4], numeric(sep.metrics), f"pair {j}"
        )
    # the passive car really is passive, the others are not
    assert (sweep.metrics["force_rms_fl"].to_numpy()[8:] == 0).all()
    assert (sweep.metrics["force_rms_fl"].to_numpy()[:8] > 0).all()
    # and a sweep's replay is the replay of that run's own car
    run = sweep.replay(5)
    assert_bits_equal(
        np.array(list(run.metrics.values())),
        sweep.metrics.loc[5, list(run.metrics)].to_numpy(dtype=np.float64),
        "sweep replay",
    )


def test_per_road_speeds_equal_separate_batches():
    speeds = [12.0, 20.0, 27.5, 33.0, 20.0]
    sweep = run_batch(n_roads=5, speed=speeds, threads=2)
    for i, v in enumerate(speeds):
        one = run_batch(n_roads=1, first_road=i, speed=v, lanes=1)
        assert_bits_equal(numeric(sweep.metrics)[i : i + 1], numeric(one.metrics), f"speed {v}")
    # faster driving over the same class of road shakes the body more (not a bit-identity, a
    # sanity check that the speed reached the run): 33 m/s vs 12 m/s
    assert sweep.metrics.loc[3, "heave_accel_rms"] > sweep.metrics.loc[0, "heave_accel_rms"]


# --- 4. divergence ----------------------------------------------------------------------------


def test_divergent_road_is_flagged_and_rest_completes():
    # A fixed profile: a small bump at 5 m, then a 1e300 m spike at 100 m. At 1 s (no warm-up
    # for fixed roads) only runs faster than ~100 m/s reach the spike.
    x = np.array([0.0, 5.0, 5.5, 6.0, 99.0, 100.0, 101.0, 200.0])
    h = np.array([0.0, 0.0, 0.05, 0.0, 0.0, 1e300, 0.0, 0.0])
    road = damperx.ProfileRoad(x, h, 0.5 * h)
    speeds = [20.0, 150.0, 25.0, 30.0, 180.0, 20.0, 22.0, 35.0, 40.0]
    fast = {1, 4}
    # the 0.5 m spacing is a 1 m shortest wavelength: 8 steps of it at 180 m/s need dt <= 0.69 ms
    dt = 5e-4
    b = run_batch(road=road, n_roads=len(speeds), speed=speeds, lanes=8, threads=2, dt=dt)
    m = b.metrics
    assert set(np.flatnonzero(m["diverged"].to_numpy())) == fast
    for i in fast:
        msg = m.loc[i, "divergence"]
        mt = re.fullmatch(r"diverged at t = (\S+) s: (\S+) = (\S+)", msg)
        assert mt, msg
        t = float(mt.group(1))
        # the front wheels reach the spike's foot at 99 m; the state blows up after that and
        # before the end of the run
        assert 99.0 / speeds[i] - dt <= t <= DUR, (i, t)
        assert mt.group(2) in damperx.STATE_NAMES or mt.group(2).startswith("reference"), msg
        run = b.replay(i)
        assert run.diverged is not None and run.diverged.startswith(f"diverged at t = {mt.group(1)}")
    ok = [i for i in range(len(speeds)) if i not in fast]
    assert (m.loc[ok, "divergence"] == "").all()
    assert np.isfinite(numeric(m)[ok]).all()
    assert (m.loc[ok, "heave_rms"] > 0).all()  # they drove over the small bump
    # the diverging lanes did not disturb their lane-mates: each other run alone is identical
    for i in ok[:3]:
        one = run_batch(road=road, n_roads=1, speed=speeds[i], lanes=1, dt=dt)
        assert_bits_equal(numeric(m)[i : i + 1], numeric(one.metrics), f"road {i} alone")


def test_divergence_is_flagged_on_its_road_number_with_first_road():
    # compares with: the divergent road's own row when the batch starts at road 0. With
    # first_road = 5 the flag belongs to road label 5 + i (the frame's index), and no row is
    # added: the frame keeps exactly n_roads rows.
    x = np.array([0.0, 5.0, 5.5, 6.0, 99.0, 100.0, 101.0, 200.0])
    h = np.array([0.0, 0.0, 0.05, 0.0, 0.0, 1e300, 0.0, 0.0])
    road = damperx.ProfileRoad(x, h, 0.5 * h)
    speeds = [20.0, 150.0, 25.0]
    kw = dict(road=road, n_roads=3, speed=speeds, dt=5e-4)
    at0 = run_batch(**kw).metrics
    at5 = run_batch(first_road=5, **kw).metrics
    assert list(at5.index) == [5, 6, 7]
    assert list(at5["diverged"]) == list(at0["diverged"]) == [False, True, False]
    assert at5.loc[6, "divergence"] == at0.loc[1, "divergence"] != ""


def test_column_is_the_frame_column(base):
    # compares with: the DataFrame built from the same rows (column() skips building it)
    for name in ("heave_rms", "seat_aw", "liftoff_fraction_rl"):
        assert_bits_equal(base.column(name), base.metrics[name].to_numpy(), name)
    with pytest.raises(damperx.ParameterError) as exc:
        base.column("comfort")  # a presentation column, not an engine metric
    assert exc.value.parameter == "name"


# --- 5. streamed metrics vs offline ---------------------------------------------------------------


def offline_metrics(run, car, warmup_steps):
    """Metrics recomputed in numpy from a run's traces, MODEL.md's geometry and the static
    wheel loads of the moment balance (front ms g b / 2L + mu g, rear ms g a / 2L + mu g)."""
    s = run.states[warmup_steps:]
    f = run.forces[warmup_steps:]
    zr = run.road[warmup_steps:]
    acc = run.body_accel[warmup_steps:]
    lever = np.array([-car.a, -car.a, car.b, car.b])
    side = np.array([1, -1, 1, -1]) * car.track / 2
    zb = s[:, [0]] + lever * s[:, [2]] + side * s[:, [4]]
    dzb = s[:, [1]] + lever * s[:, [3]] + side * s[:, [5]]
    zu, dzu = s[:, 6::2], s[:, 7::2]
    travel = zb - zu
    vel = dzb - dzu
    tyre = car.kt * (zr - zu)  # ct = 0 for the paper's car
    L = car.a + car.b
    front = car.ms * G * car.b / (2 * L) + car.mu * G
    rear = car.ms * G * car.a / (2 * L) + car.mu * G
    static = np.array([front, front, rear, rear])
    rms = lambda v: np.sqrt(np.mean(v**2, axis=0))  # noqa: E731
    peak = lambda v: np.max(np.abs(v), axis=0)  # noqa: E731
    out = {}
    for j, name in enumerate(("heave", "pitch", "roll")):
        out[f"{name}_rms"] = rms(s[:, 2 * j])
        out[f"{name}_peak"] = peak(s[:, 2 * j])
        out[f"{name}_accel_rms"] = rms(acc[:, j])
        out[f"{name}_accel_peak"] = peak(acc[:, j])
    power = f * vel
    for c, corner in enumerate(damperx.CORNERS):
        out[f"travel_rms_{corner}"] = rms(travel[:, c])
        out[f"travel_peak_{corner}"] = peak(travel[:, c])
        out[f"tyre_load_rms_{corner}"] = rms(tyre[:, c])
        out[f"tyre_load_peak_{corner}"] = peak(tyre[:, c])
        out[f"force_rms_{corner}"] = rms(f[:, c])
        out[f"force_peak_{corner}"] = peak(f[:, c])
        out[f"tyre_load_ratio_{corner}"] = rms(tyre[:, c]) / static[c]
        out[f"power_mean_{corner}"] = np.mean(power[:, c])
        out[f"power_peak_{corner}"] = peak(power[:, c])
    out["force_peak"] = peak(f).max()
    out["power_mean"] = np.mean(power.sum(axis=1))
    out["power_peak"] = peak(power.sum(axis=1))
    return out


def test_streamed_metrics_match_offline(base):
    warmup_steps = round(1.0 / DT)
    for i in (2, 10):
        run = base.replay(i)
        # the replayed traces are consistent with the states (so the offline inputs are sound)
        np.testing.assert_allclose(
            run.suspension_travel,
            run.states[:, [0]]
            + np.array([-CAR.a, -CAR.a, CAR.b, CAR.b]) * run.states[:, [2]]
            + np.array([1, -1, 1, -1]) * CAR.track / 2 * run.states[:, [4]]
            - run.states[:, 6::2],
            rtol=1e-12,
            atol=1e-15,
        )
        want = offline_metrics(run, CAR, warmup_steps)
        row = base.metrics.loc[i]
        for name, value in want.items():
            np.testing.assert_allclose(row[name], value, rtol=1e-9, atol=0, err_msg=name)
        # the mean power is a signed quantity: it must not be a mean of |power|
        assert abs(row["power_mean"]) < row["power_peak"]


def test_warmup_is_excluded():
    # compares with: offline metrics over the samples after a 0.3 s warm-up on a fixed bump road
    # whose front wheels hit it inside the warm-up (so including it would change the RMS)
    road = damperx.BumpRoad(height=0.05, ramp=0.5, top=0.5, start=1.0)
    b = run_batch(road=road, n_roads=1, warmup=0.3, speed=10.0)
    run = b.replay(0)
    want = offline_metrics(run, CAR, 300)
    all_samples = offline_metrics(run, CAR, 0)
    row = b.metrics.loc[0]
    for name in ("heave_peak", "heave_rms", "force_peak", "travel_rms_rl"):
        np.testing.assert_allclose(row[name], want[name], rtol=1e-9, err_msg=name)
    for name in ("heave_accel_rms", "force_rms_fl"):
        assert abs(all_samples[name] / row[name] - 1) > 1e-3, name


# --- 7. bad input -------------------------------------------------------------------------------


def bad(parameter, exc=damperx.ParameterError, **kw):
    with pytest.raises(exc) as e:
        run_batch(**kw)
    assert isinstance(e.value, ValueError)
    assert e.value.parameter == parameter, (parameter, e.value.parameter, str(e.value))
    assert parameter.split("_")[0] in str(e.value) or parameter in str(e.value), str(e.value)


@pytest.mark.parametrize("n", [0, -1, 1.5, True, "3"])
def test_bad_n_roads(n):
    bad("n_roads", n_roads=n)


@pytest.mark.parametrize(
    "kw, parameter",
    [
        (dict(seed=-1), "seed"),
        (dict(seed=2.5), "seed"),
        (dict(decimate=0), "decimate"),
        (dict(lanes=3), "lanes"),
        (dict(lanes=16), "lanes"),
        (dict(threads=0), "threads"),
        (dict(first_road=-2), "first_road"),
        (dict(record=["road", "velocity"]), "record"),
        (dict(car=[CAR, CAR]), "car"),
        (dict(car=[CAR, "car"] + [CAR] * 9), "car"),
        (dict(controller=[LMFC] * 10), "controller"),
        (dict(speed=[20.0] * 10 + [0.0]), "speed"),
        (dict(speed=[20.0] * 10 + [-3.0]), "speed"),
        (dict(speed=[20.0, 30.0]), "speed"),
        (dict(speed=float("nan")), "speed"),
        (dict(duration=0.0), "duration"),
        (dict(duration=float("inf")), "duration"),
        (dict(warmup=-1.0), "warmup"),
        (dict(road="C"), "road"),
    ],
)
def test_bad_batch_arguments(kw, parameter):
    bad(parameter, **kw)


def test_step_too_large():
    # the paper car's wheel hop (~9.4 Hz, weakly damped) is far inside RK4's region at 1 ms,
    # but a 0.1 s step is outside it for the tyre mode (sqrt(kt/mu) ~ 57 rad/s: RK4's real-axis
    # limit 2.785/57 ~ 0.05 s)
    bad("dt", exc=damperx.StepSizeError, dt=0.1)


def test_mixed_track_widths_need_a_track_width():
    cars = [CAR] * 10 + [CAR.replace(track=1.7)]
    bad("track_width", car=cars)
    # with an explicit width the sweep runs
    b = run_batch(car=cars, road=damperx.ISO8608Road(track_width=1.6), n_roads=11)
    assert len(b.metrics) == 11


@pytest.mark.parametrize(
    "kw, parameter",
    [
        (dict(road_class="Z"), "road_class"),
        (dict(road_class="CD"), "road_class"),
        (dict(road_class=3), "road_class"),
        (dict(coherence="foo"), "coherence"),
        (dict(waviness=float("nan")), "waviness"),
        (dict(waviness=10.0), "waviness"),
        (dict(n_min=3.0, n_max=2.0), "n_min"),
        (dict(n_min=2.0, n_max=2.0), "n_min"),
        (dict(n_min=-0.1), "n_min"),
        (dict(track_width=-1.0), "track_width"),
    ],
)
def test_bad_iso8608_road(kw, parameter):
    with pytest.raises(damperx.ParameterError) as e:
        damperx.ISO8608Road(**kw)
    # n_min >= n_max may fairly be blamed on either end of the band
    allowed = {parameter} | ({"n_min", "n_max"} if parameter == "n_min" else set())
    assert e.value.parameter in allowed, (kw, e.value.parameter, str(e.value))


def test_units_are_shared_read_only_and_serialise(base):
    # compares with: a plain dict of the same units (equality, json, pickle), and pandas'
    # attrs propagation (a column taken from the frame carries the very same mapping).
    import json
    import pickle

    units = base.metrics.attrs["units"]
    plain = dict(units)
    assert units == plain and units["heave_rms"] == "m"
    assert base.metrics["heave_rms"].attrs["units"] is units  # shared, not deep-copied
    with pytest.raises(TypeError):
        units["heave_rms"] = "mm"
    with pytest.raises(TypeError):
        units.update(x="1")
    assert units == plain
    assert json.loads(json.dumps(units)) == plain
    assert pickle.loads(pickle.dumps(base.metrics)).attrs["units"] == plain
