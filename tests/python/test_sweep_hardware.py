"""Sweeps over the skyhook controller and the optional [actuator] / [sensor_noise] sections."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from conftest import tyre_pulls

import damperx as dx

METRICS = ["seat_aw", "force_peak", "heave_rms", "saturation_fraction_fl"]

BASE = {
    "controller": {"type": "lmfc"},
    "road": {"type": "iso8608", "class": "D"},
    "run": {"speed": 20.0, "duration": 1.5, "n_roads": 4, "seed": 5},
}


def _reference(study: dx.Study) -> pd.DataFrame:
    """Each point as its own damperx.batch call with the point's Actuator and SensorNoise."""
    frames = []
    for p, (pt, (car, ctrl, road), (act, noise)) in enumerate(
        zip(study.points, study.objects, study.hardware)
    ):
        b = dx.batch(car, ctrl, road, n_roads=study.n_roads, seed=study.seed, speed=pt["speed"],
                     duration=pt["duration"], progress=False, actuator=act,
                     sensor_noise=noise)  # fmt: skip
        m = b.metrics[METRICS].reset_index(drop=True)
        m.insert(0, "point", p)
        frames.append(m)
    return pd.concat(frames, ignore_index=True)


@pytest.mark.filterwarnings("ignore::damperx.NonStationaryWarning")  # equality, not stationarity, is tested
@tyre_pulls
def test_actuator_saturation_axis_equals_independent_batches() -> None:
    # Reference: damperx.batch(actuator=Actuator(saturation=s)) per point on the same roads;
    # inf means unlimited and must run exactly as the ideal actuator (actuator=None).
    cfg = {**BASE, "actuator": {"saturation": [300.0, math.inf]}}
    res = dx.sweep(cfg, progress=False)
    study = dx.Study(cfg)
    assert study.n_points == 2
    assert study.hardware[0][0] == dx.Actuator(saturation=300.0)
    assert study.hardware[1] == (None, None)
    got = res.rows[["point", *METRICS]]
    pd.testing.assert_frame_equal(got, _reference(study), check_exact=True, check_dtype=False)
    assert list(res.summary["saturation"]) == [300.0, math.inf]
    # a 300 N limit is hit on a class D road; the ideal actuator never saturates
    sat = res.rows.groupby("point").saturation_fraction_fl.mean()
    assert sat[0] > 0.0 and sat[1] == 0.0
    assert (res.rows.loc[res.rows.point == 0, "force_peak"] <= 300.0 + 1e-9).all()


@pytest.mark.filterwarnings("ignore::damperx.NonStationaryWarning")  # equality, not stationarity, is tested
@tyre_pulls
def test_skyhook_and_sensor_noise_points_equal_independent_batches() -> None:
    # Reference: independent batch calls; noise streams are per road number, so the sweep
    # must hand each road its own number even though the road class is the same.
    cfg = {
        "controller": {"type": ["skyhook", "lmfc"], "c_sky": [1000.0, 3000.0]},
        "road": {"type": "iso8608", "class": "C"},
        "run": {"speed": 20.0, "duration": 1.0, "n_roads": 3, "seed": 2},
        "sensor_noise": {"heave_rate": [0.0, 0.05]},
    }
    res = dx.sweep(cfg, chunk_roads=2, progress=False)
    study = dx.Study(cfg)
    # c_sky is ignored by LMFC points, so they are not duplicated: (2 + 1) x 2 noise levels
    assert study.n_points == 6
    got = res.rows[["point", *METRICS]]
    pd.testing.assert_frame_equal(got, _reference(study), check_exact=True, check_dtype=False)
    assert "noise_heave_rate" in res.rows.columns
    assert res.rows.loc[res.rows.controller == "lmfc", "c_sky"].isna().all()
    # noise changes the result, so the axis is not silently dropped
    quiet = res.summary[res.summary.noise_heave_rate == 0.0].seat_aw_mean.to_numpy()
    noisy = res.summary[res.summary.noise_heave_rate == 0.05].seat_aw_mean.to_numpy()
    assert not np.array_equal(quiet, noisy)


def test_hardware_objects_as_sections() -> None:
    # The object form must read as its TOML form (same points, same hash).
    a = dx.Study({**BASE, "actuator": dx.Actuator(saturation=800.0, bandwidth=25.0)})
    b = dx.Study({**BASE, "actuator": {"saturation": 800.0, "bandwidth": 25.0}})
    assert a.points == b.points and a.hash == b.hash
    assert a.hardware[0][0] == dx.Actuator(saturation=800.0, bandwidth=25.0)
    # an absent section and an empty one give the same study as before hardware existed
    assert dx.Study(BASE).hash == dx.Study({**BASE, "actuator": {}}).hash
    assert dx.Study(BASE).hash != a.hash


@pytest.mark.parametrize(
    ("section", "key"),
    [
        ({"actuator": {"force": 1.0}}, "actuator.force"),
        ({"actuator": {"saturation": -5.0}}, "actuator.saturation"),
        ({"actuator": {"saturation": "big"}}, "actuator.saturation"),
        ({"actuator": {"rate_limit": 1e4}}, "actuator.rate_limit"),
        ({"sensor_noise": {"heave": -1e-3}}, "sensor_noise.heave"),
        ({"sensor_noise": {"heave": math.inf}}, "sensor_noise.heave"),
        ({"sensor_noise": {"heave": 1e-3, "bandwidth": 0.0}}, "sensor_noise.bandwidth"),
        ({"controller": {"type": "skyhook", "c_sky": -1.0}}, "controller.c_sky"),
    ],
)
def test_hardware_errors_name_the_key(section: dict, key: str) -> None:
    cfg = {**BASE, **section}
    with pytest.raises(ValueError, match=key.replace(".", r"\.")):
        dx.Study(cfg)


@tyre_pulls
@pytest.mark.filterwarnings("ignore::damperx.NonStationaryWarning")  # equality, not stationarity, is tested
def test_sensor_noise_bandwidth_axis_equals_independent_batches() -> None:
    # Reference: independent batch calls with SensorNoise(bandwidth=b). Points that differ only
    # in the noise bandwidth are separate calls (the bandwidth changes the noise).
    cfg = {**BASE, "run": {**BASE["run"], "n_roads": 2},
           "sensor_noise": {"heave_rate": 0.05, "bandwidth": [10.0, 50.0]}}  # fmt: skip
    res = dx.sweep(cfg, progress=False)
    study = dx.Study(cfg)
    assert [hw[1] for hw in study.hardware] == [
        dx.SensorNoise(heave_rate=0.05, bandwidth=10.0),
        dx.SensorNoise(heave_rate=0.05, bandwidth=50.0),
    ]
    got = res.rows[["point", *METRICS]]
    pd.testing.assert_frame_equal(got, _reference(study), check_exact=True, check_dtype=False)
    assert list(res.summary["noise_bandwidth"]) == [10.0, 50.0]
    a, b = (res.rows[res.rows.point == p].seat_aw.to_numpy() for p in (0, 1))
    assert not np.array_equal(a, b)
    # the default bandwidth reads as an absent key (object and TOML forms agree)
    assert dx.Study({**BASE, "sensor_noise": dx.SensorNoise(heave=1e-3)}).hash == dx.Study(
        {**BASE, "sensor_noise": {"heave": 1e-3}}
    ).hash
    # "bandwidth" alone is now in two sections: the axis must say which
    with pytest.raises(ValueError, match="section.key"):
        dx.sweep(BASE, axes={"bandwidth": [10.0, 20.0]}, progress=False)


def test_sensor_noise_band_too_fast_for_dt_names_the_point() -> None:
    # 200 Hz noise needs dt <= 1 / (8 * 200 Hz) = 0.625 ms: at 1 ms the engine refuses point 1,
    # which the study records (the default) or raises (on_refused = "error"), naming it
    cfg = {**BASE, "sensor_noise": {"heave": 1e-3, "bandwidth": [50.0, 200.0]}}
    with pytest.raises(ValueError, match="at point 1") as exc:
        dx.Study({**cfg, "run": {**BASE["run"], "on_refused": "error"}})
    assert exc.value.parameter == "run.dt"
    study = dx.Study(cfg)
    assert list(study.refused) == [1] and study.refused[1].startswith("ParameterError (run.dt)")
