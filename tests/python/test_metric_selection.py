"""``batch(metrics=[...])``: the engine streams only the groups of accumulators the named
columns need, and the frame holds just those columns.

What each test compares with:
- the columns' values: a batch of every column on the same roads (itself checked against the
  metrics' definitions and exact solutions elsewhere), bit for bit, for columns of every group;
- the groups streamed: ``damperx.METRIC_GROUPS`` (the engine's table), through
  ``meta["metric_groups"]``;
- the validity warning: the same batch without a selection, which warns for the same road;
- bad input: the error names ``metrics``.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import damperx

CAR = damperx.Vehicle(csf=1500.0, csr=1400.0, ct=100.0)
ROAD = damperx.ISO8608Road("B")
KW = dict(n_roads=6, seed=3, duration=1.0, progress=False)


def full_batch(**kw):
    return damperx.batch(CAR, damperx.LMFC(), ROAD, **KW, **kw)


def test_selected_columns_are_the_full_batchs_bits_in_the_order_given():
    full = full_batch()
    names = ["seat_aw", "tyre_load_rms_fl", "heave_rms", "power_mean", "seat_vdv",
             "travel_peak_rr"]  # fmt: skip
    part = full_batch(metrics=names)
    frame = part.metrics
    assert list(frame.columns) == [*names, "diverged", "divergence"]
    for n in names:
        assert np.array_equal(frame[n].to_numpy(), full.metrics[n].to_numpy()), n
        assert frame.attrs["units"][n] == damperx.metric_unit(n)
    assert not frame["diverged"].any()
    # the groups the engine streamed: those of the columns, and limits (the validity check)
    want = {damperx.METRIC_GROUPS[n] for n in names} | {"limits"}
    assert set(part.meta["metric_groups"]) == want
    assert set(full.meta["metric_groups"]) == set(damperx.METRIC_GROUPS.values())


def test_every_group_alone_gives_the_full_batchs_bits():
    act = damperx.Actuator(saturation=400.0)
    full = full_batch(actuator=act)
    for group in sorted(set(damperx.METRIC_GROUPS.values())):
        cols = [n for n, g in damperx.METRIC_GROUPS.items() if g == group]
        part = full_batch(actuator=act, metrics=cols)
        for n in cols:
            a, b = part.metrics[n].to_numpy(), full.metrics[n].to_numpy()
            assert np.array_equal(a, b, equal_nan=True), (group, n)


def test_comfort_label_replay_and_summary_of_a_selection():
    full = full_batch()
    part = full_batch(metrics=["comfort", "seat_aw"])
    assert list(part.metrics.columns) == ["comfort", "seat_aw", "diverged", "divergence"]
    assert list(part.metrics["comfort"]) == list(full.metrics["comfort"])
    run = part.replay(2)
    assert list(run.metrics) == ["seat_aw"]
    assert run.metrics["seat_aw"] == part.metrics["seat_aw"].loc[2]
    assert list(part.summary().index) == ["seat_aw"]


def test_the_validity_warning_does_not_depend_on_the_selection():
    # The paper's undamped car on class C pulls its linear tyres: both batches warn, naming
    # the same road, though the selection shows no lift-off column.
    car, road = damperx.Vehicle(), damperx.ISO8608Road("C")
    kw = dict(n_roads=4, seed=1, duration=2.0, progress=False)
    with pytest.warns(damperx.ModelValidityWarning) as full:
        damperx.batch(car, damperx.LMFC(), road, **kw)
    with pytest.warns(damperx.ModelValidityWarning) as part:
        b = damperx.batch(car, damperx.LMFC(), road, metrics=["seat_aw"], **kw)
    assert str(full[0].message) == str(part[0].message)
    assert "liftoff_fraction_fl" not in b.metrics.columns


def test_compare_passes_the_selection_to_every_entry():
    # compares with: each entry's own batch of every column on the same roads and window
    kw = dict(n_roads=4, seed=2, duration=1.0, progress=False)
    ctrls = {"PD": damperx.PD(), "LMFC": damperx.LMFC()}
    cmp = damperx.compare(ctrls, CAR, ROAD, metrics=["seat_aw"], **kw)
    for name, b in cmp.batches.items():
        assert list(b.metrics.columns) == ["seat_aw", "diverged", "divergence"]
        alone = damperx.batch(CAR, ctrls[name], ROAD, warmup=b.meta["warmup"], **kw)
        assert np.array_equal(b.metrics["seat_aw"], alone.metrics["seat_aw"]), name


@pytest.mark.parametrize("bad", [[], ["seat_aw", "nope"], 3, [None]])
def test_bad_selections_name_metrics(bad):
    with pytest.raises(damperx.ParameterError, match="metrics"):
        full_batch(metrics=bad)


def test_a_renamed_column_is_accepted_with_a_deprecation_warning():
    with pytest.warns(DeprecationWarning, match="tire_load_rms_fl"):
        b = full_batch(metrics=["tire_load_rms_fl"])
    assert list(b.metrics.columns) == ["tyre_load_rms_fl", "diverged", "divergence"]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        one = full_batch(metrics="seat_aw")  # one name alone
    assert list(one.metrics.columns)[0] == "seat_aw"
