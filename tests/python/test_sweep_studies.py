"""Studies as engineers run them (issue 26): linked axes, points that fail alone, stores that
grow.

Independent references, per test:
- linked axes: one ``damperx.batch`` per point, of the Vehicle the linked values describe;
- refused points: the eigenvalues of test_actuators' independent lagged loop (MODEL.md plus
  a first-order force lag): a point is refused exactly when one grows, and every point that
  runs equals its own ``damperx.batch``; the RK4 limit ``dt <= 2.785 / |lambda|`` for a step
  RK4 cannot take;
- growing stores: a fresh in-memory sweep of the grown study, to the bit, and the chunk files
  of the first sweep (untouched: only the new runs are computed).
"""

from __future__ import annotations

import os

import numpy as np
import pandas as pd
import pytest
from conftest import tyre_pulls
from test_actuators import lagged_loop

import damperx as dx

METRICS = ["seat_aw", "force_peak", "heave_rms", "travel_peak_fl", "tyre_load_ratio_rl"]
RUN = {"duration": 1.0, "n_roads": 3, "seed": 4}


def _batch_of(study: dx.Study, p: int) -> pd.DataFrame:
    pt = study.points[p]
    car, ctrl, road = study.objects[p]
    act, noise = study.hardware[p]
    b = dx.batch(car, ctrl, road, n_roads=study.n_roads, seed=study.seed, speed=pt["speed"],
                 duration=pt["duration"], first_road=study.first_road(p), actuator=act,
                 sensor_noise=noise, progress=False)  # fmt: skip
    return b.metrics[METRICS].reset_index(drop=True)


# ------------------------------------------------------------------------------------------
# linked axes
# ------------------------------------------------------------------------------------------

ZIPPED = {
    "zip": [["vehicle.ms", "vehicle.ixx", "vehicle.iyy"]],
    "vehicle": {"ms": [1200.0, 1500.0, 1800.0], "ixx": [368.0, 460.0, 552.0],
                "iyy": [1728.0, 2160.0, 2160.0]},  # a linked axis may repeat a value
    "controller": {"type": "lmfc"},
    "road": {"type": "iso8608", "class": "C"},
    "run": {**RUN, "speed": [15.0, 25.0]},
}


@tyre_pulls
def test_linked_axes_advance_together():
    study = dx.Study(ZIPPED)
    got = [(p["ms"], p["ixx"], p["iyy"], p["speed"]) for p in study.points]
    cars = list(zip(*[ZIPPED["vehicle"][k] for k in ("ms", "ixx", "iyy")]))
    assert sorted(got) == sorted((*c, v) for c in cars for v in (15.0, 25.0))
    res = dx.sweep(study, progress=False)
    for p, pt in enumerate(study.points):
        car = dx.Vehicle(ms=pt["ms"], ixx=pt["ixx"], iyy=pt["iyy"])
        ref = dx.batch(car, dx.LMFC(), dx.ISO8608Road("C"), n_roads=3, seed=4, speed=pt["speed"],
                       duration=1.0, progress=False).metrics[METRICS]  # fmt: skip
        rows = res.rows[res.rows.point == p][METRICS].reset_index(drop=True)
        pd.testing.assert_frame_equal(rows, ref.reset_index(drop=True), check_exact=True)


def test_linked_axes_in_toml(tmp_path):
    (tmp_path / "s.toml").write_text(
        'zip = [["vehicle.ms", "vehicle.iyy"]]\n[vehicle]\nms = [1200.0, 1800.0]\n'
        'iyy = [1700.0, 2600.0]\n[road]\ntype = "sine"\n[run]\nn_roads = 1\n'
    )
    study = dx.read_study(tmp_path / "s.toml")
    assert [(p["ms"], p["iyy"]) for p in study.points] == [(1200.0, 1700.0), (1800.0, 2600.0)]


@pytest.mark.parametrize(
    ("zipped", "vehicle", "says"),
    [
        ([["vehicle.ms", "vehicle.ixx"]], {"ms": [1.2e3, 1.5e3], "ixx": [400.0]},
         "vehicle.ixx has 1 values but vehicle.ms has 2"),
        ([["vehicle.ms", "vehicle.ixx"]], {"ms": [1.2e3, 1.5e3], "ixx": 400.0},
         "vehicle.ixx is a single value"),
        ([["vehicle.ms", "vehicle.kt"]], {"ms": [1.2e3, 1.5e3]}, "vehicle.kt is not set"),
        ([["vehicle.ms"]], {"ms": [1.2e3, 1.5e3]}, "at least two axes"),
        ([["vehicle.ms", "vehicle.ixx"], ["vehicle.ms", "vehicle.iyy"]],
         {"ms": [1.2e3, 1.5e3], "ixx": [4e2, 5e2], "iyy": [2e3, 2e3]}, "linked twice"),
        ([["vehicle.ms", "vehicle.ixx"]], {"ms": [1.2e3, 1.2e3], "ixx": [4e2, 4e2]},
         "repeat a tuple"),
        ("vehicle.ms", {"ms": [1.2e3, 1.5e3]}, "expected a list of groups"),
    ],
)
def test_linked_axes_errors_name_zip(zipped, vehicle, says):
    with pytest.raises(dx.ParameterError) as e:
        dx.Study({"zip": zipped, "vehicle": vehicle, "road": {"type": "sine"},
                  "run": {"n_roads": 1}})  # fmt: skip
    assert e.value.parameter.startswith("zip"), e.value.parameter
    assert says in str(e.value)
    # an unlinked axis still refuses a repeated value
    with pytest.raises(dx.ParameterError, match="repeats a value"):
        dx.Study({"vehicle": {"ms": [1.2e3, 1.2e3]}, "road": {"type": "sine"},
                  "run": {"n_roads": 1}})  # fmt: skip


# ------------------------------------------------------------------------------------------
# points that fail alone
# ------------------------------------------------------------------------------------------

#: A heave gain axis across the stability edge: a 2 Hz actuator lag makes PD's heave loop
#: oscillate and grow between kp = 60 and 90 1/s^2.
EDGE = {"controller": {"type": "pd", "kp": [20.0, 60.0, 90.0, 120.0], "kd": 5.0},
        "actuator": {"bandwidth": 2.0}, "road": {"type": "iso8608", "class": "C"},
        "run": RUN}  # fmt: skip


def _grows(ctrl: object) -> bool:
    """A mode of test_actuators' independent lagged loop grows (the engine's tolerance)."""
    ev = np.linalg.eigvals(lagged_loop(dx.Vehicle(), ctrl, 2.0)[0])
    return bool(ev.real.max() > dx.STABILITY_TOLERANCE * np.abs(ev).max())


@tyre_pulls
def test_points_across_the_stability_edge_are_recorded():
    study = dx.Study(EDGE)
    unstable = [p for p, (_, ctrl, _) in enumerate(study.objects) if _grows(ctrl)]
    assert 0 < len(unstable) < study.n_points, "the axis must cross the edge"
    assert sorted(study.refused) == unstable
    res = dx.sweep(study, progress=False)
    assert res.n_refused == len(unstable) and res.n_runs == 3 * (4 - len(unstable))
    for p in range(study.n_points):
        rows = res.rows[res.rows.point == p]
        reason = study.refused.get(p, "")
        assert (rows.refused == reason).all() and res.summary.loc[p, "refused"] == reason
        if reason:
            assert reason.startswith("UnstableDesignError (controller): ")
            assert rows[METRICS].isna().all().all() and res.summary.loc[p, "n_roads"] == 0
            assert not rows.diverged.any()
        else:
            got = rows[METRICS].reset_index(drop=True)
            pd.testing.assert_frame_equal(got, _batch_of(study, p), check_exact=True)
            assert res.summary.loc[p, "n_roads"] == 3
    # "error" stops at the first refused point, naming it
    with pytest.raises(dx.UnstableDesignError) as e:
        dx.Study({**EDGE, "run": {**RUN, "on_refused": "error"}})
    assert e.value.parameter == "controller" and f"at point {unstable[0]}" in str(e.value)
    with pytest.raises(dx.ParameterError) as e:
        dx.Study({**EDGE, "run": {**RUN, "on_refused": "skip"}})
    assert e.value.parameter == "run.on_refused"


def test_a_step_rk4_cannot_take_is_recorded():
    # PD's heave damping kd makes a real mode near -kd rad/s; RK4 at dt = 1 ms is stable to
    # |lambda| dt <= 2.785, so kd = 5000 is refused (naming run.dt) and kd = 50 runs
    study = dx.Study({"controller": {"type": "pd", "kd": [50.0, 5000.0]},
                      "road": {"type": "sine"}, "run": {"n_roads": 1, "duration": 0.1}})  # fmt: skip
    assert list(study.refused) == [1]
    assert study.refused[1].startswith("StepSizeError (run.dt): dt = 0.001 s is too large")


@tyre_pulls
def test_lmfc_gains_refused_at_construction_are_recorded():
    # LMFC gains whose reference-model error dynamics grow (km below am / b1 = -20 for Table
    # 2's kp, kd, am) are refused by LMFC itself; the study records them as well
    study = dx.Study({"controller": {"type": "lmfc", "km": [-30.0, -17.1]}, "run": RUN})
    assert list(study.refused) == [0] and "controller.km" in study.refused[0]
    assert study.points[0]["km"] == -30.0  # the point's columns are the gains given
    # a study none of whose points can run is refused as a whole
    with pytest.raises(dx.UnstableDesignError) as e:
        dx.Study({"controller": {"type": "lmfc", "km": [-30.0, -40.0]}, "run": RUN})
    assert e.value.parameter == "controller.km"


# ------------------------------------------------------------------------------------------
# stores that grow
# ------------------------------------------------------------------------------------------

GROW = {"vehicle": {"ms": [1300.0, 1600.0]}, "controller": {"type": "lmfc"},
        "road": {"type": "iso8608", "class": "C"},
        "run": {"duration": 1.0, "n_roads": 4, "seed": 3, "chunk_roads": 3}}  # fmt: skip


def _with(base: dict, **run: object) -> dict:
    return {**base, "run": {**base["run"], **run}}


def _chunks(store) -> dict[str, int]:
    rows = store / "rows"
    return {f: os.stat(rows / f).st_mtime_ns for f in os.listdir(rows)}


@tyre_pulls
def test_grown_study_equals_a_fresh_run_and_computes_only_what_is_new(tmp_path):
    store = tmp_path / "store"
    first = dx.sweep(GROW, store=store, progress=False)
    assert first.computed_runs == 8
    before = _chunks(store)
    # one more axis value: only the new point's 4 roads are run
    more = {**GROW, "vehicle": {"ms": [1300.0, 1600.0, 1900.0]}}
    grown = dx.sweep(more, store=store, progress=False)
    assert grown.computed_runs == 4 and grown.n_runs == 12
    assert {f: t for f, t in _chunks(store).items() if f in before} == before
    fresh = dx.sweep(more, progress=False)
    pd.testing.assert_frame_equal(grown.rows, fresh.rows, check_exact=True)
    pd.testing.assert_frame_equal(grown.summary, fresh.summary, check_exact=True)
    # more roads (common random numbers: roads 4, 5 of every point)
    longer = _with(more, n_roads=6)
    again = dx.sweep(longer, store=store, progress=False)
    assert again.computed_runs == 3 * 2
    fresh = dx.sweep(longer, progress=False)
    pd.testing.assert_frame_equal(again.rows, fresh.rows, check_exact=True)
    pd.testing.assert_frame_equal(again.summary, fresh.summary, check_exact=True)
    rows, summary = dx.load(store)
    pd.testing.assert_frame_equal(rows, fresh.rows, check_exact=True)
    pd.testing.assert_frame_equal(summary, fresh.summary, check_exact=True)
    # re-running it computes nothing; another chunking changes no bit
    assert dx.sweep(longer, store=store, progress=False).computed_runs == 0
    other = dx.sweep(_with(longer, chunk_roads=5), progress=False)
    pd.testing.assert_frame_equal(other.rows, fresh.rows, check_exact=True)


@tyre_pulls
def test_a_study_that_changes_a_stored_point_is_refused_by_name(tmp_path):
    store = tmp_path / "store"
    dx.sweep(GROW, store=store, progress=False)
    for cfg, says in [
        (_with(GROW, duration=2.0), "run.duration: 1.0 in the store, 2.0 now"),
        ({**GROW, "vehicle": {"ms": [1300.0, 1900.0]}}, "ms = 1600.0"),  # a point dropped
        (_with(GROW, n_roads=2), "has 4 roads in the store, 2 now"),
        ({**GROW, "road": {"type": "iso8608", "class": "D"}}, "road.class: 'C' in the store"),
    ]:
        with pytest.raises(dx.StoreMismatchError, match="does not keep") as e:
            dx.sweep(cfg, store=store, progress=False)
        assert e.value.parameter == "store" and says in str(e.value), str(e.value)
    # without common random numbers a point's roads follow its position: growth moves them
    plain = tmp_path / "plain"
    dx.sweep(_with(GROW, common_random_numbers=False), store=plain, progress=False)
    with pytest.raises(dx.StoreMismatchError, match="common random numbers"):
        dx.sweep(_with(GROW, common_random_numbers=False, n_roads=6), store=plain,
                 progress=False)  # fmt: skip
    # the store is untouched by the refusals
    rows, _ = dx.load(store)
    assert len(rows) == 8 and sorted(rows.ms.unique()) == [1300.0, 1600.0]


def test_a_store_of_the_former_format_is_refused_by_name(tmp_path):
    # a damperx-sweep/1 store numbered its chunks by position: its rows cannot be matched to
    # points, so it is refused (not silently recomputed or mixed)
    import json

    store = tmp_path / "old"
    (store / "rows").mkdir(parents=True)
    (store / "manifest.json").write_text(json.dumps({"format": "damperx-sweep/1"}))
    with pytest.raises(dx.StoreMismatchError, match="older damperx"):
        dx.sweep({"road": {"type": "sine"}, "run": {"n_roads": 1, "duration": 0.1}},
                 store=store, progress=False)  # fmt: skip
