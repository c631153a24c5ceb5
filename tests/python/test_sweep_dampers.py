"""Damper curves in sweeps (``[vehicle.damper_front]`` keys) and in ``optimize`` (damper
coefficients as parameters), issue 25 item 9."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import tyre_pulls

import damperx as dx
from damperx.units import metric_unit

BASE = {
    "controller": {"type": "passive"},
    "road": {"type": "iso8608", "class": "C"},
    "run": {"n_roads": 2, "duration": 0.5, "seed": 4},
}


#: Equality with independent batches is what these sweeps test, not stationarity.
stationarity_not_tested = pytest.mark.filterwarnings("ignore::damperx.NonStationaryWarning")


@stationarity_not_tested
def test_bilinear_keys_are_axes_and_ranges_with_columns_and_rows_of_that_car() -> None:
    """Compared with: damperx.Vehicle(damper_front=Damper.bilinear(...)) built here for each
    point, and damperx.batch of that car on the same roads (bit-equal rows)."""
    cfg = {**BASE, "vehicle": {
        "csr": 1500.0,
        "damper_front": {"c_compression": 700.0, "c_rebound": [1500.0, 2100.0],
                         "knee_velocity": 0.2, "c_rebound_high": {"min": 500.0, "max": 900.0}},
    }, "sample": {"n": 2, "seed": 1}}  # fmt: skip
    st = dx.Study(cfg)
    assert st.n_points == 4
    for p, (car, _, _) in zip(st.points, st.objects):
        want = dx.Damper.bilinear(700.0, p["damper_front_c_rebound"], 0.2,
                                  c_rebound_high=p["damper_front_c_rebound_high"])  # fmt: skip
        assert car == dx.Vehicle(csr=1500.0, damper_front=want)
        assert 500.0 <= p["damper_front_c_rebound_high"] <= 900.0
    cols = st.parameter_columns
    for c, unit in (("damper_front_c_rebound", "N s/m"), ("damper_front_knee_velocity", "m/s"),
                    ("damper_front_c_compression", "N s/m")):  # fmt: skip
        assert c in cols and metric_unit(c) == unit
    assert "damper_front" not in cols and "damper_rear_c_rebound" not in cols
    rows, _ = dx.sweep(cfg, progress=False)
    car = st.objects[3][0]
    direct = dx.batch(car, dx.Passive(), dx.ISO8608Road("C"), n_roads=2, seed=4, duration=0.5,
                      progress=False).metrics  # fmt: skip
    got = rows[rows.point == 3].sort_values("road")
    for col in ("seat_aw", "travel_rms_fl", "pitch_rms"):
        np.testing.assert_array_equal(got[col].to_numpy(), direct[col].to_numpy())


def test_a_table_is_one_curve_and_a_vehicle_object_round_trips() -> None:
    """Compared with: damperx.Damper of the same table; the Study of a Vehicle object equal to
    that Vehicle; the flat keys a sweep axis gives equal to the nested table's."""
    table = {"velocity": [-1.0, 0.0, 0.3, 1.0], "force": [-800.0, 0.0, 900.0, 1500.0]}
    cfg = {**BASE, "vehicle": {"ms": [1400.0, 1500.0], "csf": 1200.0, "damper_rear": table}}
    st = dx.Study(cfg)
    assert st.n_points == 2  # the table's lists are not axes
    curve = dx.Damper(tuple(table["velocity"]), tuple(table["force"]))
    assert st.objects[1][0] == dx.Vehicle(csf=1200.0, damper_rear=curve)
    assert not any(c.startswith("damper_rear") for c in st.parameter_columns)
    car = dx.Vehicle.sedan()
    st2 = dx.Study({**BASE, "vehicle": car})
    assert st2.objects[0][0] == car
    assert dx.Study(st2.config).hash == st2.hash  # the stored config re-reads unchanged
    flat = dx.Study({**BASE, "vehicle": {"damper_front_c_compression": 700.0,
                                         "damper_front_c_rebound": 2100.0}})  # fmt: skip
    nested = dx.Study({**BASE, "vehicle": {"damper_front": {"c_compression": 700.0,
                                                            "c_rebound": 2100.0}}})  # fmt: skip
    assert flat.hash == nested.hash and flat.objects == nested.objects
    axes = dx.Study({**BASE, "vehicle": {"damper_front_c_compression": 600.0,
                                         "damper_front_c_rebound": [1800.0, 2400.0]}})  # fmt: skip
    assert [o[0].damper_front for o in axes.objects] == [
        dx.Damper.bilinear(600.0, 1800.0), dx.Damper.bilinear(600.0, 2400.0)]


@pytest.mark.parametrize(
    "vehicle, key",
    [
        ({"damper_front": {"c_rebound": 2000.0}}, "vehicle.damper_front_c_compression"),
        ({"damper_front": {"c_compression": 1.0, "c_rebound": 2.0, "velocity": [0.0, 1.0]}},
         "vehicle.damper_front"),
        ({"damper_rear": {"c_compression": 1.0, "c_rebound": 2.0, "knee": 0.1}},
         "vehicle.damper_rear.knee"),
        ({"damper_rear": {"velocity": [0.0, 1.0]}}, "vehicle.damper_rear_force"),
        ({"damper_rear": {"velocity": [0.0, 1.0], "force": [0.0, -1.0]}},
         "vehicle.damper_rear_force"),
        ({"damper_front": {"c_compression": -1.0, "c_rebound": 2.0}},
         "vehicle.damper_front_c_compression"),
        ({"damper_front": {"c_compression": 1.0, "c_rebound": 2.0, "c_rebound_high": 1.0}},
         "vehicle.damper_front_c_rebound_high"),
        ({"csf": 1000.0, "damper_front": {"c_compression": 1.0, "c_rebound": 2.0}},
         "vehicle.damper_front"),
        ({"damper_front": 1500.0}, "vehicle.damper_front"),
    ],
)
def test_bad_damper_keys_name_the_key(vehicle: dict, key: str) -> None:
    """Compared with: the contract (a ParameterError naming the study key at fault)."""
    with pytest.raises(dx.ParameterError) as e:
        dx.Study({**BASE, "vehicle": vehicle})
    assert e.value.parameter == key, (vehicle, e.value.parameter, e.value)


def test_sweep_help_lists_the_damper_keys() -> None:
    """Compared with: the keys the schema accepts (each named in ``damperx sweep --help``)."""
    text = " ".join(dx.study.config_help().split())
    assert "[vehicle.damper_front]" in text and "[vehicle.damper_rear]" in text
    for k in ("c_compression (N s/m)", "c_rebound (N s/m)", "knee_velocity (m/s)",
              "c_compression_high (N s/m)", "c_rebound_high (N s/m)", "velocity (m/s)",
              "force (N)"):  # fmt: skip
        assert k in text, k


BUMP = dx.BumpRoad(height=0.05)


@tyre_pulls
def test_optimize_finds_the_rebound_rate_of_a_dense_scan() -> None:
    """Compared with: a dense scan of the front rebound rate (one batch call, a car per run)
    on a fixed bump, the passive car's best seat a_w."""
    rates = np.geomspace(200.0, 20000.0, 401)
    cars = [dx.Vehicle(csr=1500.0, damper_front=dx.Damper.bilinear(700.0, c)) for c in rates]
    m = dx.batch(cars, dx.Passive(), BUMP, n_roads=rates.size, duration=2.0,
                 progress=False).metrics  # fmt: skip
    i = int(np.argmin(m["seat_aw"].to_numpy()))
    assert 0 < i < rates.size - 1, "the scan's optimum must be interior"
    start = dx.Vehicle(csr=1500.0, damper_front=dx.Damper.bilinear(700.0, 1000.0))
    res = dx.optimize(start, BUMP, controller_type="passive", params=["damper_front_c_rebound"],
                      bounds={"damper_front_c_rebound": (200.0, 20000.0)}, max_force=None,
                      tol=1e-6, n_roads=1, duration=2.0)  # fmt: skip
    step = rates[1] / rates[0]
    got = res.gains["damper_front_c_rebound"]
    assert rates[i] / step**2 <= got <= rates[i] * step**2, (got, rates[i])
    assert res.gains["damper_front_c_compression"] == pytest.approx(700.0)
    assert res.car.damper_front == dx.Damper.bilinear(700.0, got)
    assert res.objective <= m["seat_aw"].iloc[i] * (1 + 1e-6)
    assert isinstance(res.controller, dx.Passive)
    # with the gains: LMFC gains and a damper parameter searched together
    both = dx.optimize(start, BUMP, params=["km", "damper_front_c_rebound"], max_force=None,
                       maxiter=8, n_roads=1, duration=2.0)  # fmt: skip
    assert set(both.history.columns) >= {"km", "damper_front_c_rebound"}
    assert both.car.damper_front.bilinear_parameters()["c_rebound"] == pytest.approx(
        both.gains["damper_front_c_rebound"])


def test_optimize_damper_parameters_need_a_start() -> None:
    """Compared with: the contract (a curve not of the bilinear shape has no start to read;
    an unknown name is refused, listing the damper parameters)."""
    odd = dx.Damper((-1.0, 0.0, 0.1, 0.2, 1.0), (-500.0, 0.0, 100.0, 150.0, 900.0))
    with pytest.raises(dx.ParameterError) as e:
        dx.optimize(dx.Vehicle(damper_front=odd), BUMP, controller_type="passive",
                    params=["damper_front_c_rebound"], n_roads=1, duration=0.5)  # fmt: skip
    assert e.value.parameter == "x0.damper_front_c_rebound"
    with pytest.raises(dx.ParameterError) as e:
        dx.optimize(None, BUMP, controller_type="passive", params=["damper_front_c_bump"],
                    n_roads=1, duration=0.5)  # fmt: skip
    assert e.value.parameter == "params" and "damper_front_c_rebound" in str(e.value)
