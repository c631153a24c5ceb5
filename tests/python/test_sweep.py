"""Sweeps: rows against independent batch calls, the resumable store, config errors, Dask."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest
from conftest import tyre_pulls

import damperx as dx

METRICS = ["seat_aw", "force_peak", "heave_rms", "travel_peak_fl", "comfort_level"]

SMALL = {
    "vehicle": {"ms": [1300.0, 1600.0]},
    "controller": {"type": ["passive", "lmfc"], "km": [-17.1, -12.0]},
    "road": {"type": "iso8608", "class": "C"},
    "run": {"speed": [15.0, 25.0], "duration": 1.5},
}

TOML = """
[vehicle]
ms = [1300.0, 1600.0]
[controller]
type = "lmfc"
km = [-17.1, -12.0]
[road]
type = "iso8608"
class = "D"
[run]
speed = 20.0
duration = 2.0
n_roads = 16
seed = 11
chunk_roads = 4
"""


def _independent(study: dx.Study, crn: bool) -> pd.DataFrame:
    """The same (point, road) runs, one damperx.batch call per point (the reference)."""
    frames = []
    for p, (pt, (car, ctrl, road)) in enumerate(zip(study.points, study.objects)):
        first = 0 if crn else p * study.n_roads
        b = dx.batch(car, ctrl, road, n_roads=study.n_roads, seed=study.seed, speed=pt["speed"],
                     duration=pt["duration"], first_road=first, progress=False)  # fmt: skip
        m = b.metrics[METRICS].reset_index(drop=True)
        m.insert(0, "road", np.arange(first, first + study.n_roads))
        m.insert(0, "point", p)
        frames.append(m)
    return pd.concat(frames, ignore_index=True)


@pytest.mark.filterwarnings("ignore::damperx.NonStationaryWarning")  # equality, not stationarity, is tested
@tyre_pulls
@pytest.mark.parametrize("crn", [True, False])
def test_rows_equal_independent_batches(crn: bool) -> None:
    # Independent reference: a plain damperx.batch per point on the same seed and road numbers;
    # the sweep packs points into shared batch calls and chunks, which must not change a bit.
    res = dx.sweep(SMALL, n_roads=5, seed=3, chunk_roads=7, common_random_numbers=crn,
                   progress=False)  # fmt: skip
    study = dx.Study({**SMALL, "run": {**SMALL["run"], "n_roads": 5, "seed": 3}})
    # passive points ignore km, so they are not duplicated: 2 ms x (1 + 2) x 2 speeds
    assert study.n_points == 12 and res.summary.shape[0] == 12
    ref = _independent(study, crn)
    got = res.rows[["point", "road", *METRICS]]
    pd.testing.assert_frame_equal(got, ref, check_exact=True, check_dtype=False)
    # parameters are columns; the summary mean equals a plain groupby mean
    assert set(res.rows.loc[res.rows.point == 0, "controller"]) == {"passive"}
    assert res.rows.loc[res.rows.controller == "passive", "km"].isna().all()
    np.testing.assert_allclose(res.summary["seat_aw_mean"], ref.groupby("point").seat_aw.mean(),
                               rtol=1e-14)  # fmt: skip
    if crn:  # every point drove roads 0..4
        assert (res.rows.groupby("point").road.apply(list) == pd.Series([[0, 1, 2, 3, 4]] * 12)).all()


@tyre_pulls
def test_fixed_road_points_share_one_batch_call() -> None:
    # A deterministic road ignores road numbers, so all points go into one damperx.batch call.
    study = dx.Study({"controller": {"type": "pd", "kd": [2.0, 4.0, 8.0]},
                      "road": {"type": "bump", "height": 0.04},
                      "run": {"duration": 2.0, "n_roads": 1}})  # fmt: skip
    tasks = study.plan(100)
    assert len(tasks) == 1 and len(tasks[0]["calls"]) == 1
    res = dx.sweep(study, progress=False)
    for p, kd in enumerate((2.0, 4.0, 8.0)):
        run = dx.batch(dx.Vehicle(), dx.PD(kd=kd), dx.BumpRoad(height=0.04), n_roads=1,
                       duration=2.0, progress=False).metrics  # fmt: skip
        assert res.rows.loc[p, "seat_aw"] == run.loc[0, "seat_aw"]


def _cli(args: list[str], **kw: object) -> subprocess.Popen[str]:
    env = dict(os.environ, DAMPERX_NO_PROGRESS="1")
    return subprocess.Popen([sys.executable, "-m", "damperx.cli", *args], env=env, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, **kw)  # fmt: skip


@tyre_pulls
def test_resume_after_kill9_equals_uninterrupted(tmp_path) -> None:
    # Reference: an uninterrupted sweep of the same study. The interrupted one is killed with
    # SIGKILL as soon as its first chunk file lands, then re-run with the same command.
    cfg = tmp_path / "study.toml"
    cfg.write_text(TOML)
    killed = tmp_path / "killed"
    rows_dir = killed / "rows"
    proc = _cli(["sweep", str(cfg), "--store", str(killed)])
    t0 = time.time()
    while time.time() - t0 < 60:
        if rows_dir.is_dir() and any(f.endswith(".parquet") for f in os.listdir(rows_dir)):
            break
        time.sleep(0.002)
    proc.send_signal(signal.SIGKILL)
    proc.communicate()
    n_chunks = 4 * 16 // 4
    stored = sorted(f for f in os.listdir(rows_dir) if f.endswith(".parquet"))
    assert 1 <= len(stored) < n_chunks, "the kill must land mid-sweep"
    mtimes = {f: os.stat(rows_dir / f).st_mtime_ns for f in stored}
    with pytest.raises(dx.StoreIncompleteError):
        dx.load(killed)

    out, err = _cli(["sweep", str(cfg), "--store", str(killed)]).communicate(timeout=120)
    assert f"computed {n_chunks - len(stored)} of {n_chunks} chunks" in out, err
    assert {f: os.stat(rows_dir / f).st_mtime_ns for f in stored} == mtimes  # not recomputed

    clean = tmp_path / "clean"
    ref = dx.sweep(dx.read_study(cfg), store=clean, progress=False)
    assert ref.computed == n_chunks
    rows, summary = dx.load(killed)
    pd.testing.assert_frame_equal(rows, ref.rows, check_exact=True)
    pd.testing.assert_frame_equal(summary, ref.summary, check_exact=True)
    for f in os.listdir(clean / "rows"):  # and the chunk files themselves, byte for byte
        assert (clean / "rows" / f).read_bytes() == (rows_dir / f).read_bytes()
    # a third run has nothing left to do
    again = dx.sweep(dx.read_study(cfg), store=killed, progress=False)
    assert again.computed == 0
    pd.testing.assert_frame_equal(again.rows, ref.rows, check_exact=True)


@tyre_pulls
def test_mismatched_store_is_refused(tmp_path) -> None:
    store = tmp_path / "s"
    base = {"controller": {"type": "pd"}, "run": {"duration": 1.0, "n_roads": 2, "seed": 1}}
    dx.sweep(base, axes={"run.speed": [10.0, 20.0]}, store=store, progress=False)
    with pytest.raises(dx.StoreMismatchError) as e:
        dx.sweep(base, axes={"run.speed": [10.0, 30.0]}, store=store, progress=False)
    assert e.value.parameter == "store"
    assert "run.speed: [10.0, 20.0] in the store, [10.0, 30.0] now" in str(e.value)
    with pytest.raises(dx.StoreMismatchError, match=r"run\.seed: 1 in the store, 2 now"):
        dx.sweep(base, axes={"run.speed": [10.0, 20.0]}, seed=2, store=store, progress=False)
    # the store is untouched: still loads, with the original speeds
    rows, _ = dx.load(store)
    assert sorted(rows.speed.unique()) == [10.0, 20.0]


@pytest.mark.parametrize(
    ("config", "key"),
    [
        ({"vehicle": {"mass": 1500.0}}, "vehicle.mass"),
        ({"vehicle": {"ms": "heavy"}}, "vehicle.ms"),
        ({"vehicle": {"ms": [1500.0, -3.0]}}, "vehicle.ms"),
        ({"vehicle": {"ms": [1500.0, 1500.0]}}, "vehicle.ms"),
        ({"controller": {"type": "pid"}}, "controller.type"),
        ({"controller": {"type": "pd", "km": -10.0}}, "controller.km"),
        ({"controller": {"type": "lmfc", "km": -30.0}}, "controller.km"),  # unstable design
        ({"road": {"class": "Z"}}, "road.class"),
        ({"road": {"type": "sine", "class": "C"}}, "road.class"),
        ({"road": {"type": "sine", "wavelength": -1.0}}, "road.wavelength"),
        ({"run": {"speed": 0.0}}, "run.speed"),
        ({"run": {"n_roads": [1, 2]}}, "run.n_roads"),
        ({"run": {"n_roads": 2, "dt": 0.05}}, "run.dt"),  # RK4 step too large
        ({"run": {"n_roads": 2, "spead": 20.0}}, "run.spead"),
        ({"run": {"n_roads": 2}, "vehicle": {"ms": {"min": 1.0}}}, "vehicle.ms"),
        ({"run": {"n_roads": 2}, "vehicle": {"ms": {"min": 1000.0, "max": 2000.0}}}, "sample.n"),
        ({"run": {}}, "run.n_roads"),
        ({"roads": {}}, "roads"),
    ],
)
def test_config_errors_name_the_key(config: dict, key: str) -> None:
    config = {**config, "run": {"n_roads": 2, **config.get("run", {})}} if key != "run.n_roads" \
        else config  # fmt: skip
    with pytest.raises(dx.ParameterError) as e:
        dx.Study(config)
    assert e.value.parameter == key
    assert key in str(e.value)


def test_toml_errors_and_samples(tmp_path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text('[run]\nn_roads = 2\nspeed = "fast"\n')
    out, err = _cli(["sweep", str(bad), "--store", str(tmp_path / "x")]).communicate(timeout=60)
    assert "run.speed" in err and "expected a real number" in err
    # seeded random samples of a range: reproducible, inside the range, crossed with the axis
    cfg = {"vehicle": {"ms": {"min": 1200.0, "max": 1800.0}, "kt": [1.8e5, 2.0e5]},
           "controller": {"type": "pd"},
           "run": {"n_roads": 1}, "sample": {"n": 5, "seed": 4, "method": "lhs"}}  # fmt: skip
    a, b = dx.Study(cfg), dx.Study(cfg)
    ms = [p["ms"] for p in a.points]
    assert a.n_points == 10 and ms == [p["ms"] for p in b.points]
    assert all(1200.0 <= m <= 1800.0 for m in ms)
    # Latin hypercube: exactly one sample in each fifth of the range
    assert sorted(int((m - 1200.0) / 120.0) for m in ms[:5]) == [0, 1, 2, 3, 4]


@tyre_pulls
def test_dask_local_cluster_matches_local_run(tmp_path) -> None:
    # Reference: the in-process run. Two worker processes via client.get_executor() must give
    # bit-identical rows and summary.
    distributed = pytest.importorskip("dask.distributed")
    base = {"vehicle": {"ms": [1300.0, 1600.0]}, "controller": {"type": "lmfc"},
            "run": {"speed": [15.0, 20.0], "duration": 1.0, "n_roads": 6, "seed": 5}}  # fmt: skip
    local = dx.sweep(base, chunk_roads=4, progress=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:  # fmt: skip
        with distributed.Client(cluster) as client:
            remote = dx.sweep(base, chunk_roads=4, store=tmp_path / "dask",
                              executor=client.get_executor(), progress=False)  # fmt: skip
    pd.testing.assert_frame_equal(remote.rows, local.rows, check_exact=True)
    pd.testing.assert_frame_equal(remote.summary, local.summary, check_exact=True)
    assert remote.computed == remote.n_chunks == 6


def test_tyre_warning_names_the_worst_point_and_road():
    # compares with: the sweep's own rows, whose largest liftoff_fraction_* names the
    # (point, road) the warning must report
    base = {"vehicle": dx.Vehicle(), "controller": dx.LMFC(), "road": dx.ISO8608Road("C"),
            "run": {"duration": 1.0, "n_roads": 3, "seed": 0}}  # fmt: skip
    with pytest.warns(dx.ModelValidityWarning) as rec:
        res = dx.sweep(base, axes={"controller.kp": [18.0, 20.0]}, progress=False)
    frac = res.rows[[f"liftoff_fraction_{c}" for c in dx.CORNERS]].to_numpy()
    row, corner = np.unravel_index(np.argmax(frac), frac.shape)
    p, r = res.rows["point"].iloc[row], res.rows["road"].iloc[row]
    msg = str(rec[0].message)
    worst = f"liftoff_fraction_{dx.CORNERS[corner]} = {frac[row, corner]:.3g}"
    want = f"{worst} on point {p}, road {r}"
    assert want in msg, msg


@tyre_pulls
def test_a_sweep_of_a_few_metrics_stores_those_columns(tmp_path) -> None:
    # [run] metrics: the sweep streams only those columns' groups (batch(metrics=...)); its
    # rows are the full sweep's values, bit for bit (compared with: the same sweep of every
    # column), and a store made with other metrics is another study.
    cfg = {"controller": {"type": "pd", "kd": [2.0, 6.0]}, "road": {"type": "iso8608"},
           "run": {"duration": 1.0, "n_roads": 4, "seed": 2}}  # fmt: skip
    few = ["seat_aw", "tyre_load_rms_fl"]
    full = dx.sweep(cfg, progress=False)
    part = dx.sweep({**cfg, "run": {**cfg["run"], "metrics": few}}, progress=False,
                    store=tmp_path / "s")  # fmt: skip
    for m in few:
        np.testing.assert_array_equal(part.rows[m].to_numpy(), full.rows[m].to_numpy())
        np.testing.assert_array_equal(part.summary[f"{m}_mean"], full.summary[f"{m}_mean"])
    assert "heave_rms" not in part.rows.columns and "comfort" not in part.rows.columns
    assert "heave_rms_mean" not in part.summary.columns
    with pytest.raises(dx.StoreMismatchError, match="run.metrics"):
        dx.sweep({**cfg, "run": {**cfg["run"], "metrics": ["seat_aw"]}}, progress=False,
                 store=tmp_path / "s")  # fmt: skip
    for bad in ([], ["seat_aw", "nope"], "seat_aw"):
        with pytest.raises(dx.ParameterError) as e:
            dx.Study({**cfg, "run": {**cfg["run"], "metrics": bad}})
        assert e.value.parameter == "run.metrics"
