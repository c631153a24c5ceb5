"""docs/columns.md defines every metric column (issue 26).

Compared with: the engine's own column names and units (``_native.metric_units``, the
engine's table), the columns Python adds (``damperx.units``), the columns of real batches,
sweeps and comparisons, and the engine facts the page quotes (``damperx.facts``). Two of the
page's definitions are checked against the physics they state: the tyre-load ratio against
MODEL.md's static wheel load, and the power sign against an actuator that is a pure damper
(``f = -c v`` can only dissipate, so its power is ``-force_rms^2 / c``).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from conftest import tyre_pulls

import damperx
from damperx import _native, facts
from damperx.units import _BATCH_COLUMNS, _SWEEP_COLUMNS, SUMMARY_STATISTICS

DOC = Path(__file__).resolve().parents[2] / "docs" / "columns.md"
ROW = re.compile(r"^\| `([^`]+)` \| ([^|]*) \| (.+) \|$")


def _documented() -> dict[str, str]:
    """Column -> unit of the page's tables, per-corner rows expanded over the corners."""
    out = {}
    for line in DOC.read_text().splitlines():
        m = ROW.match(line)
        if not m or m.group(1).startswith("{m}"):
            continue
        name, unit = m.group(1), m.group(2).strip()
        for c in damperx.CORNERS if "{c}" in name else [None]:
            out[name.replace("{c}", c) if c else name] = unit
    return out


def test_every_column_is_documented_with_its_unit():
    doc = _documented()
    engine = [name for name, _ in _native.metric_units()]
    want = [*engine, *_BATCH_COLUMNS, *_SWEEP_COLUMNS]
    assert sorted(doc) == sorted(want), (set(want) - set(doc), set(doc) - set(want))
    for name, unit in doc.items():
        assert unit == damperx.metric_unit(name), name
    text = DOC.read_text()
    for stat in SUMMARY_STATISTICS:
        assert f"`{{m}}_{stat}`" in text, stat


@tyre_pulls
def test_the_columns_of_real_tables_are_documented():
    doc = _documented()
    b = damperx.batch(damperx.Vehicle(), damperx.LMFC(), damperx.SineRoad(), n_roads=1,
                      duration=0.2, progress=False)  # fmt: skip
    assert set(b.metrics.columns) <= set(doc)
    res = damperx.sweep({"road": {"type": "sine"}, "run": {"n_roads": 1, "duration": 0.2}},
                        progress=False)  # fmt: skip
    study = damperx.Study({"road": {"type": "sine"}, "run": {"n_roads": 1}})
    params = set(study.parameter_columns)
    assert set(res.rows.columns) - params <= set(doc)
    for c in set(res.summary.columns) - params - set(doc):
        stem, _, stat = c.rpartition("_")
        assert stat in SUMMARY_STATISTICS and stem in doc, c


def test_quoted_facts_are_the_engines():
    text = DOC.read_text()
    assert f"`K_PITCH` = {facts.K_PITCH:g} m/rad" in text.replace("`damperx.facts.K_PITCH`",
                                                                  "`K_PITCH`")  # fmt: skip
    assert f"`K_ROLL` = {facts.K_ROLL:g} m/rad" in text
    assert f"`damperx.DEFAULT_SEAT` = ({facts.DEFAULT_SEAT[0]:g}, {facts.DEFAULT_SEAT[1]:g})" in text
    edges = ", ".join(f"{e:g}" for e in facts.COMFORT_BAND_EDGES[1:])
    assert f"0 below {facts.COMFORT_BAND_EDGES[0]:g} m/s^2, then {edges}" in text
    assert ", ".join(facts.COMFORT_LABELS) in text
    assert f"`{', '.join(damperx.CORNERS)}`" in text.replace("`, `", ", ")


def test_tyre_load_ratio_is_over_the_static_wheel_load():
    # MODEL.md: W_f = ms g b / (2 L) + mu g, W_r = ms g a / (2 L) + mu g (g of the engine's
    # metrics, 9.80665 m/s^2)
    car = damperx.Vehicle(csf=1500.0, csr=1500.0, ct=100.0)
    g, L = 9.80665, car.a + car.b
    w = {"f": car.ms * g * car.b / (2 * L) + car.mu * g, "r": car.ms * g * car.a / (2 * L) + car.mu * g}
    m = damperx.batch(car, damperx.PD(), damperx.ISO8608Road("C"), n_roads=2, duration=1.0,
                      progress=False).metrics  # fmt: skip
    for c in damperx.CORNERS:
        np.testing.assert_allclose(m[f"tyre_load_ratio_{c}"], m[f"tyre_load_rms_{c}"] / w[c[0]],
                                   rtol=1e-12)  # fmt: skip


def test_a_damping_actuator_has_negative_power():
    # f_i = -c v_i (the actuator as a linear damper on each corner's travel rate): the power
    # f v = -c v^2 is dissipated, so power_mean_i = -mean(f^2) / c = -force_rms_i^2 / c < 0
    c = 1200.0
    meas = [f"travel_rate_{k}" for k in damperx.CORNERS]
    damper = damperx.LTIController(A=np.zeros((0, 0)), B=np.zeros((0, 4)), C=np.zeros((4, 0)),
                                   D=-c * np.eye(4), measurements=meas)  # fmt: skip
    m = damperx.batch(damperx.Vehicle(), damper, damperx.ISO8608Road("C"), n_roads=2,
                      duration=1.0, progress=False).metrics  # fmt: skip
    for k in damperx.CORNERS:
        assert (m[f"power_mean_{k}"] < 0).all()
        np.testing.assert_allclose(m[f"power_mean_{k}"], -m[f"force_rms_{k}"] ** 2 / c, rtol=1e-9)
    total = sum(m[f"power_mean_{k}"] for k in damperx.CORNERS)
    np.testing.assert_allclose(m["power_mean"], total, rtol=1e-12)
    assert (m["power_mean"] < 0).all()


@pytest.mark.parametrize("seat", [(0.2, 0.37), (-0.8, -0.4)])
@pytest.mark.filterwarnings("ignore::damperx.NonStationaryWarning")  # arithmetic is tested
def test_the_seat_point_is_a_rigid_floor_point(seat):
    # seat_aw from the engine against Wk applied here to ddz - x ddtheta + y ddphi of the
    # recorded body accelerations at the CG: no seat dynamics between floor and occupant.
    # From rest, where the engine's filters start as this one does (started stationary, they
    # start in their stationary state: tests/python/test_warmup.py).
    run = damperx.batch(damperx.Vehicle(csf=1500.0, csr=1500.0, ct=100.0), damperx.PD(),
                        damperx.ISO8608Road("C"), n_roads=1, duration=2.0, seat=seat,
                        record=["body_accel"], start="rest", progress=False)  # fmt: skip
    acc = run.traces["body_accel"][0]
    floor = acc[:, 0] - seat[0] * acc[:, 1] + seat[1] * acc[:, 2]
    aw = damperx.comfort.apply(floor, 1 / 1e-3, "Wk")
    start = round(run.meta["warmup"] / 1e-3)  # samples 0 .. n, the window from the warm-up
    want = np.sqrt(np.mean(aw[start:] ** 2))
    np.testing.assert_allclose(run.metrics["seat_aw"].iloc[0], want, rtol=1e-12)
