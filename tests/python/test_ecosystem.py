"""numpy/xarray/pandas conventions (issue 13): seeds as numpy takes them, a unit for every
column of every metrics table, rows labelled by road number, labelled xarray traces, the store
summary against a plain numpy loop, qmc samplers in the study hash.

Each test says what it compares with; none compares damperx with itself alone.
"""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

import damperx
from damperx import _native

DUR, DT = 0.5, 1e-3
CAR, CTRL = damperx.Vehicle(csf=1500.0, csr=1500.0), damperx.LMFC()
ROAD = damperx.ISO8608Road("C")


# The paper car pulls its linear tyres and, saturated, outlives short windows: these tests are
# about seeds, units and labels, not about those warnings.
pytestmark = [pytest.mark.filterwarnings("ignore::damperx.ModelValidityWarning"),
              pytest.mark.filterwarnings("ignore::damperx.NonStationaryWarning")]


def _batch(**kw):
    args = dict(n_roads=3, seed=0, duration=DUR, dt=DT, progress=False)
    args.update(kw)
    return damperx.batch(CAR, CTRL, ROAD, **args)


def _num(df: pd.DataFrame) -> np.ndarray:
    return df.select_dtypes("number").to_numpy(dtype=np.float64)


# --- seeds (SPEC 7) ----------------------------------------------------------------------------


def test_seed_sequence_maps_to_its_generated_state():
    # compares with: numpy's own SeedSequence.generate_state, the documented mapping, and an
    # int-seeded batch with that master seed
    ss = np.random.SeedSequence(12345)
    want = int(np.random.SeedSequence(12345).generate_state(1, dtype=np.uint64)[0])
    a, b = _batch(seed=ss), _batch(seed=np.random.SeedSequence(12345))
    ref = _batch(seed=want)
    assert a.meta["seed"] == want
    np.testing.assert_array_equal(_num(a.metrics), _num(b.metrics))
    np.testing.assert_array_equal(_num(a.metrics), _num(ref.metrics))
    # spawned children are independent streams: other roads
    child = _batch(seed=ss.spawn(1)[0])
    assert (child.metrics["heave_rms"].to_numpy() != a.metrics["heave_rms"].to_numpy()).all()


def test_generator_is_advanced_by_one_draw():
    # compares with: numpy drawing the same integer from an identically seeded Generator
    g = np.random.default_rng(99)
    twin = np.random.default_rng(99)
    first, second = _batch(seed=g), _batch(seed=g)
    assert first.meta["seed"] == int(twin.integers(2**64, dtype=np.uint64))
    assert second.meta["seed"] == int(twin.integers(2**64, dtype=np.uint64))
    assert g.bit_generator.state == twin.bit_generator.state  # advanced as numpy advances
    assert (first.metrics["heave_rms"].to_numpy() != second.metrics["heave_rms"].to_numpy()).all()
    # a bare BitGenerator is wrapped in a Generator
    assert _batch(seed=np.random.PCG64(99)).meta["seed"] == first.meta["seed"]


def test_int_seed_is_the_master_seed_and_none_is_fresh():
    # compares with: the engine's seed as given (unchanged meaning of an int seed)
    assert _batch(seed=7).meta["seed"] == 7
    a, b = _batch(seed=None), _batch(seed=None)
    assert a.meta["seed"] != b.meta["seed"]
    np.testing.assert_array_equal(_num(_batch(seed=a.meta["seed"]).metrics), _num(a.metrics))


@pytest.mark.parametrize("bad", [-1, 2**64, 1.5, True, "7", [1, 2]])
def test_bad_seed_named(bad):
    with pytest.raises(damperx.ParameterError) as e:
        _batch(seed=bad)
    assert e.value.parameter == "seed"


def test_simulate_and_noise_seed_take_seed_sequences():
    # compares with: the same run with the int master seed the SeedSequence maps to
    ss = np.random.SeedSequence(3)
    m = int(ss.generate_state(1, dtype=np.uint64)[0])
    a = damperx.simulate(CAR, CTRL, ROAD, speed=20.0, duration=DUR, seed=ss, road_index=2)
    b = damperx.simulate(CAR, CTRL, ROAD, speed=20.0, duration=DUR, seed=m, road_index=2)
    np.testing.assert_array_equal(a.states, b.states)
    noise = damperx.SensorNoise(heave_rate=0.01)
    sine = damperx.SineRoad()
    c = damperx.simulate(CAR, CTRL, sine, speed=20.0, duration=DUR, sensor_noise=noise,
                         noise_seed=np.random.SeedSequence(4))  # fmt: skip
    d = damperx.simulate(CAR, CTRL, sine, speed=20.0, duration=DUR, sensor_noise=noise,
                         noise_seed=int(np.random.SeedSequence(4).generate_state(
                             1, dtype=np.uint64)[0]))  # fmt: skip
    np.testing.assert_array_equal(c.states, d.states)


# --- units and labels --------------------------------------------------------------------------


def test_engine_gives_every_metric_column_a_unit():
    missing = [n for n, u in _native.metric_units() if u is None]
    assert not missing, f"metric columns without a unit in the engine: {missing}"


def test_units_of_known_quantities():
    # compares with: the definitions (MODEL.md, ISO 2631-1): We-weighted angular
    # accelerations are rad/s^2; labels and flags have their documented units
    u = damperx.metric_unit
    assert u("pitch_aw") == u("roll_aw") == "rad/s^2"
    assert u("pitch_rms") == "rad" and u("heave_rms") == "m" and u("seat_vdv") == "m/s^1.75"
    assert u("comfort") == "" and u("diverged") == "1" and u("divergence") == ""
    assert u("seat_aw_p95") == "m/s^2" and u("ms") == "kg" and u("speed") == "m/s"
    for bad in ("pitch", "seat_aw_p50", "nonsense", 3):
        with pytest.raises(KeyError):
            u(bad)


# The unit of each column, written here from the quantities' definitions, not read from
# damperx: MODEL.md's state and parameters (z in m, theta and phi in rad; Table 1's kg, N/m,
# kg m^2, m; dampers N s/m; forces N; road heights and lengths m, wavenumbers cycle/m, the
# phase in degrees), its controller gains (kp in 1/s^2, kd, am, bm in 1/s, km dimensionless),
# power = force x velocity in W, and ISO 2631-1: a_w and MTVV of an acceleration keep its
# unit (m/s^2 translational, rad/s^2 rotational), VDV = (integral a^4 dt)^(1/4) is m/s^1.75,
# MSDV = (integral a^2 dt)^(1/2) is m/s^1.5, crest factors, ratios, fractions, counts and the
# comfort level (an index into Annex C) are dimensionless ("1"), labels have no unit ("").
_SI_BASE = {
    **{f"{q}_{s}": u for q, u in (("heave", "m"), ("pitch", "rad"), ("roll", "rad"),
                                  ("heave_accel", "m/s^2"), ("pitch_accel", "rad/s^2"),
                                  ("roll_accel", "rad/s^2"), ("travel", "m"),
                                  ("tyre_load", "N"), ("force", "N"), ("power", "W"))
       for s in ("rms", "peak", "mean")},  # fmt: skip
    "seat_aw": "m/s^2", "seat_mtvv": "m/s^2", "seat_peak": "m/s^2", "vibration_total": "m/s^2",
    "pitch_aw": "rad/s^2", "roll_aw": "rad/s^2", "seat_vdv": "m/s^1.75", "msdv": "m/s^1.5",
    "seat_crest_factor": "1", "comfort_level": "1", "comfort": "",
    "tyre_load_ratio": "1", "saturation_fraction": "1", "saturation_events": "1",
    "saturation_longest": "s", "liftoff_fraction": "1", "liftoff_events": "1",
    "bump_stop_fraction": "1", "damper_power": "W", "clip_fraction": "1", "diverged": "1",
    "divergence": "", "refused": "", "n_diverged": "1",
    "n_roads": "1", "point": "1", "road": "1", "controller": "",
    # parameters of a sweep's rows
    "ms": "kg", "mu": "kg", "ksf": "N/m", "ksr": "N/m", "kt": "N/m", "ixx": "kg m^2",
    "iyy": "kg m^2", "a": "m", "b": "m", "track": "m", "csf": "N s/m", "csr": "N s/m",
    "ct": "N s/m", "c_sky": "N s/m", "kp": "1/s^2", "kd": "1/s", "am": "1/s", "bm": "1/s",
    "km": "1", "amplitude": "m", "wavelength": "m", "phase_deg": "degree", "height": "m",
    "ramp": "m", "top": "m", "start": "m", "length": "m", "track_width": "m",
    "n_min": "cycle/m", "n_max": "cycle/m", "waviness": "1", "road_class": "",
    "road_type": "", "coherence": "", "left": "1", "right": "1", "speed": "m/s",
    "duration": "s", "dt": "s", "warmup": "s", "seat_x": "m", "seat_y": "m",
    "saturation": "N", "bandwidth": "Hz", "noise_heave": "m",
}  # fmt: skip


def _si_unit(name: str) -> str:
    """The unit of column ``name`` from the table above, after stripping a corner (``_fl``
    ..) and then a summary statistic (``_mean``, ``_std``, ``_max``, ``_p95``: each in the
    unit of its quantity)."""

    def known(n: str) -> str | None:
        if n in _SI_BASE:
            return _SI_BASE[n]
        for c in damperx.CORNERS:
            if n.endswith(f"_{c}") and n[: -len(c) - 1] in _SI_BASE:
                return _SI_BASE[n[: -len(c) - 1]]
        return None

    unit = known(name)
    for suffix in ("_mean", "_std", "_max", "_p95"):
        if unit is None and name.endswith(suffix):
            unit = known(name[: -len(suffix)])
    assert unit is not None, f"{name}: not in the test's table of units"
    return unit


def _assert_labelled(frame: pd.DataFrame, names) -> None:
    # compares with: the table of units written above from MODEL.md and ISO 2631-1
    units = frame.attrs.get("units")
    assert units is not None
    for c in names:
        assert str(c) in units, f"{c} has no unit in attrs"
        assert units[str(c)] == _si_unit(str(c)), c


def test_every_column_of_every_metrics_table_has_a_unit(tmp_path):
    # walks every column of each table the library makes: Batch.metrics (with saturation
    # columns), Batch.summary, Comparison tables, a sweep's rows and summary, load()
    act = damperx.Actuator(saturation=300.0)
    b = _batch(actuator=act, sensor_noise=damperx.SensorNoise(heave=1e-3))
    _assert_labelled(b.metrics, b.metrics.columns)
    s = b.summary()
    _assert_labelled(s, s.index)
    cmp = damperx.compare({"PD": damperx.PD(), "LMFC": CTRL}, CAR, ROAD, n_roads=2, seed=0,
                          duration=DUR, progress=False)  # fmt: skip
    t = cmp.table()
    _assert_labelled(t, t.index.get_level_values("metric").unique())
    p = cmp.paired("seat_aw")
    assert p.attrs["units"] == {"base": "m/s^2", "other": "m/s^2", "difference": "m/s^2",
                                "ratio": "1"}  # fmt: skip
    cfg = {"vehicle": {"ms": [1400.0, 1600.0]}, "controller": {"type": ["pd", "lmfc", "skyhook"]},
           "road": {"type": ["iso8608", "sine", "bump"]},
           "run": {"n_roads": 2, "duration": DUR, "seat_x": [0.2]},
           "actuator": {"saturation": [500.0, math.inf], "bandwidth": 30.0},
           "sensor_noise": {"heave": 1e-3}}  # fmt: skip
    rows, summary = damperx.sweep(cfg, store=tmp_path / "st", progress=False)
    for frame in (rows, summary, *damperx.load(tmp_path / "st")):
        _assert_labelled(frame, frame.columns)


def test_rows_are_indexed_by_road_number():
    # compares with: the first_road contract (row i is road first_road + i of the seed)
    whole = _batch(n_roads=8)
    part = _batch(n_roads=3, first_road=5)
    assert part.metrics.index.name == "road"
    assert list(part.metrics.index) == [5, 6, 7]
    np.testing.assert_array_equal(_num(part.metrics), _num(whole.metrics.loc[5:7]))
    run = part.replay(6)
    got = np.array([run.metrics[k] for k in run.metrics])
    np.testing.assert_array_equal(got, part.metrics.loc[6, list(run.metrics)].to_numpy(float))
    for bad in (4, 8):
        with pytest.raises(damperx.ParameterError, match="5..7"):
            part.replay(bad)


# --- xarray ------------------------------------------------------------------------------------


def test_batch_traces_dataset_matches_the_arrays():
    # compares with: the bare arrays of the same batch (the mapping form, unchanged), the
    # recorded times, MODEL.md's state order and the SI units of each quantity
    xr = pytest.importorskip("xarray")
    rec = ["states", "forces", "road", "body_accel", "suspension_travel", "tyre_load",
           "seat_accel"]  # fmt: skip
    b = _batch(n_roads=3, first_road=4, record=rec, decimate=5)
    ds = b.traces()
    assert isinstance(ds, xr.Dataset)
    assert dict(ds.sizes) == {"road": 3, "time": len(b.t_record), "corner": 4, "state": 14}
    assert list(ds.road.values) == [4, 5, 6]
    np.testing.assert_array_equal(ds.time.values, b.t_record)
    assert ds.time.attrs["units"] == "s"
    assert list(ds.state.values) == list(damperx.STATE_NAMES)
    assert list(ds.state_unit.values[:6]) == ["m", "m/s", "rad", "rad/s", "rad", "rad/s"]
    np.testing.assert_array_equal(ds.states.values, b.traces["states"])
    np.testing.assert_array_equal(ds.road_height.sel(corner="rl").values, b.traces["road"][..., 2])
    np.testing.assert_array_equal(ds.pitch_accel.values, b.traces["body_accel"][..., 1])
    assert ds.pitch_accel.attrs["units"] == "rad/s^2" and ds.heave_accel.attrs["units"] == "m/s^2"
    assert ds.forces.attrs["units"] == "N" and ds.road_height.attrs["units"] == "m"
    full = b.to_xarray()
    np.testing.assert_array_equal(full.seat_aw.values, b.metrics["seat_aw"].to_numpy())
    assert full.seat_aw.attrs["units"] == "m/s^2" and full.comfort.dtype.kind == "U"
    # a replayed road's Dataset is that road's slice of the batch's (decimated)
    one = b.replay(5).to_xarray()
    assert int(one.road) == 5
    np.testing.assert_array_equal(one.states.values[::5], ds.states.sel(road=5).values)
    with pytest.raises(damperx.ParameterError) as e:
        _batch().traces()
    assert e.value.parameter == "record"


def test_missing_xarray_names_the_extra(tmp_path):
    # xarray made unimportable in a subprocess: the error names the pip extra
    code = ("import sys, importlib.abc\n"
            "class B(importlib.abc.MetaPathFinder):\n"
            "    def find_spec(self, name, path=None, target=None):\n"
            "        if name.split('.')[0] == 'xarray': raise ModuleNotFoundError(name)\n"
            "sys.meta_path.insert(0, B())\n"
            "import damperx\n"
            "r = damperx.simulate(damperx.Vehicle(), damperx.PD(), damperx.FlatRoad(), 20.0, 0.1)\n"
            "try:\n    r.to_xarray()\n"
            "except damperx.MissingDependencyError as e:\n    print(e); sys.exit(0)\n"
            "sys.exit(1)\n")  # fmt: skip
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert "pip install 'damperx[xarray]'" in r.stdout


# --- store summary and samplers ----------------------------------------------------------------


def test_store_summary_equals_a_numpy_loop():
    # compares with: the statistics' definitions evaluated point by point with numpy (the
    # former implementation), on a table with NaN, inf and diverged rows, and a missing point
    # (whose parameters still come from the study's points)
    import pyarrow as pa

    from damperx.study.store import summarise

    study = damperx.Study({"vehicle": {"ms": [1200.0, 1300.0, 1400.0, 1500.0]},
                           "road": {"type": "sine"}, "run": {"n_roads": 6}})  # fmt: skip
    rng = np.random.default_rng(1)
    point = np.repeat([0, 1, 3], 6)  # point 2 has no rows (a partial store)
    x = rng.normal(size=point.size)
    x[2], x[8] = np.nan, np.inf
    diverged = np.zeros(point.size, bool)
    diverged[[3, 13]] = True
    x[13] = 1e9  # a diverged road's value must not count
    single = np.where(point == 3, np.nan, x)
    single[12] = 0.5  # point 3: one finite value -> std NaN
    rows = pa.table({"point": point, "road": np.tile(np.arange(6), 3),
                     "ms": np.array([study.points[p]["ms"] for p in point]),
                     **{k: [study.points[p][k] for p in point]
                        for k in study.parameter_columns if k != "ms"},
                     "m1": x, "m2": single, "diverged": diverged})  # fmt: skip
    out = summarise(study, rows).to_pandas()
    assert list(out["n_roads"]) == [6, 6, 0, 6] and list(out["n_diverged"]) == [1, 0, 0, 1]
    assert out.loc[2, "ms"] == 1400.0 and list(out["refused"]) == [""] * 4
    for m, col in (("m1", x), ("m2", single)):
        for p in range(4):
            sel = (point == p) & ~diverged
            v = col[sel]
            v = v[np.isfinite(v)]
            want = ([v.mean(), v.std(ddof=1) if v.size > 1 else np.nan, np.percentile(v, 95),
                     v.max()] if v.size else [np.nan] * 4)  # fmt: skip
            got = [out.loc[p, f"{m}_{s}"] for s in ("mean", "std", "p95", "max")]
            np.testing.assert_allclose(got, want, rtol=1e-13, err_msg=f"{m} point {p}")


@pytest.mark.parametrize("method", ["lhs", "sobol", "halton"])
def test_qmc_samplers_are_scipys(method):
    # compares with: scipy.stats.qmc's engine seeded with default_rng(seed), scaled to the range
    from scipy.stats import qmc

    cfg = {"vehicle": {"ms": {"min": 1000.0, "max": 2000.0},
                       "kt": {"min": 1e5, "max": 4e5, "log": True}},
           "road": {"type": "sine"}, "run": {"n_roads": 1},
           "sample": {"n": 8, "seed": 3, "method": method}}  # fmt: skip
    st = damperx.Study(cfg)
    cls = {"lhs": qmc.LatinHypercube, "sobol": qmc.Sobol, "halton": qmc.Halton}[method]
    import inspect

    key = "rng" if "rng" in inspect.signature(cls).parameters else "seed"
    u = cls(2, **{key: np.random.default_rng(3)}).random(8)
    ms = 1000.0 + u[:, 0] * 1000.0
    kt = np.exp(np.log(1e5) + u[:, 1] * (np.log(4e5) - np.log(1e5)))
    np.testing.assert_allclose([p["ms"] for p in st.points], ms, rtol=1e-14)
    np.testing.assert_allclose([p["kt"] for p in st.points], kt, rtol=1e-14)
    assert cls.__name__ in st.sampler


def test_sampler_is_part_of_the_hash(tmp_path):
    # a store made with one sampler is refused for another, naming the sampler
    base = {"vehicle": {"ms": {"min": 1000.0, "max": 2000.0}}, "road": {"type": "sine"},
            "run": {"n_roads": 1, "duration": 0.2}, "sample": {"n": 2, "method": "lhs"}}  # fmt: skip
    other = {**base, "sample": {"n": 2, "method": "halton"}}
    assert damperx.Study(base).hash != damperx.Study(other).hash
    damperx.sweep(base, store=tmp_path / "s", progress=False)
    with pytest.raises(damperx.StoreMismatchError, match="sample.method"):
        damperx.sweep(other, store=tmp_path / "s", progress=False)
    # a store whose manifest names another sampler (e.g. an older scipy) is refused too
    import json

    man_path = tmp_path / "s" / "manifest.json"
    man = json.loads(man_path.read_text())
    man["sampler"], man["config_hash"] = "scipy.stats.qmc.LatinHypercube scipy 0.0", "x"
    man_path.write_text(json.dumps(man))
    with pytest.raises(damperx.StoreMismatchError, match="sampler"):
        damperx.sweep(base, store=tmp_path / "s", progress=False)


def test_a_generator_is_drawn_once_per_call_not_per_controller():
    # compares with: compare() and sweep() given the int master seed the Generator maps to:
    # one draw, shared by every controller / point (common random numbers preserved)
    g, twin = np.random.default_rng(8), np.random.default_rng(8)
    master = int(twin.integers(2**64, dtype=np.uint64))
    kw = dict(n_roads=2, duration=DUR, progress=False)
    a = damperx.compare({"PD": damperx.PD(), "LMFC": CTRL}, CAR, ROAD, seed=g, **kw)
    b = damperx.compare({"PD": damperx.PD(), "LMFC": CTRL}, CAR, ROAD, seed=master, **kw)
    for name in ("PD", "LMFC"):
        np.testing.assert_array_equal(_num(a.metrics[name]), _num(b.metrics[name]))
    cfg = {"vehicle": {"ms": [1400.0, 1600.0]}, "run": {"n_roads": 2, "duration": DUR}}
    r1 = damperx.sweep(cfg, seed=np.random.SeedSequence(4), progress=False)
    r2 = damperx.sweep(cfg, seed=int(np.random.SeedSequence(4).generate_state(
        1, dtype=np.uint64)[0]), progress=False)  # fmt: skip
    pd.testing.assert_frame_equal(r1.rows, r2.rows)


def test_optimize_takes_rng_for_its_search():
    """compares with: the same search under the same SeedSequence (the same evaluations), under
    another SeedSequence and under the default search seed (``de_seed`` 0, used when ``rng`` is
    None): both of those must evaluate other designs, or ``rng`` would be ignored. The roads
    are ``seed``'s in every call: the same design scores the same in all of them."""
    kw = dict(n_roads=2, duration=0.5, maxiter=4, method="differential_evolution", popsize=3)
    a = damperx.optimize(CAR, ROAD, "pd", rng=np.random.SeedSequence(1), **kw)
    b = damperx.optimize(CAR, ROAD, "pd", rng=np.random.SeedSequence(1), **kw)
    other = damperx.optimize(CAR, ROAD, "pd", rng=np.random.SeedSequence(2), **kw)
    default = damperx.optimize(CAR, ROAD, "pd", **kw)
    assert a.gains == b.gains and a.n_evaluations == b.n_evaluations
    pd.testing.assert_frame_equal(a.history, b.history)

    def tried(r):
        return r.history[["kp", "kd"]].to_numpy()

    for r in (other, default):
        n = min(len(tried(a)), len(tried(r)))
        assert not np.array_equal(tried(r)[:n], tried(a)[:n])
    # the roads do not move with rng: a design's score is the plain evaluation's
    design = dict(zip(("kp", "kd"), tried(other)[0]))
    want = damperx.evaluate(CAR, damperx.PD(**design), ROAD, n_roads=2, duration=0.5)
    assert other.history["objective"].iloc[0] == want["objective"]


def test_run_dataframe_has_units():
    # compares with: MODEL.md's quantities (states in m, m/s, rad, rad/s; forces N)
    run = damperx.simulate(CAR, CTRL, damperx.SineRoad(), speed=20.0, duration=0.1)
    df = run.to_dataframe()
    u = df.attrs["units"]
    assert set(u) == set(df.columns)
    assert u["pitch_rate"] == "rad/s" and u["wheel_rl"] == "m" and u["force_fl"] == "N"
    assert u["roll_accel"] == "rad/s^2" and u["xm_heave"] == "m"
