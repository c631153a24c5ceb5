"""Advice that fits the case (issue 26): a warning names only remedies that apply to the run
that raised it, and which point raised it; an error names the argument the user gave.

Compared with, per test: the car's own fields (a passive damper is advised only where the
car has none); the start the engine resolves the same batch to without ``start`` (a
stationary start is advised only when the loop has one and the run was forced to rest); the
remedy itself (the road length a sweep's warning asks for silences it); the engine's own
sample-rate rule for the comfort filters (``fs = 1/dt``).
"""

from __future__ import annotations

import warnings

import pytest

import damperx as dx

ROAD = dx.ISO8608Road("C")
DAMPED = dx.Vehicle(csf=1500.0, csr=1500.0, ct=100.0)
KW = dict(n_roads=2, seed=1, duration=1.0, progress=False)


def _messages(category, call) -> list[str]:
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        call()
    return [str(w.message) for w in rec if issubclass(w.category, category)]


@pytest.mark.parametrize(
    ("car", "advised"),
    [(dx.Vehicle(), "csf, csr, ct"), (dx.Vehicle(csf=1500.0, csr=1500.0), "ct"), (DAMPED, None)],
)
def test_passive_dampers_are_advised_only_to_a_car_without_them(car, advised):
    road = dx.ISO8608Road("D")  # rough enough that even the damped car's linear tyres pull
    msgs = _messages(dx.ModelValidityWarning, lambda: dx.batch(car, dx.LMFC(), road, **KW))
    assert len(msgs) == 1
    assert 'tyre="unilateral"' in msgs[0]
    if advised is None:
        assert "damper" not in msgs[0], msgs[0]
    else:
        assert f"passive dampers ({advised}, now 0)" in msgs[0], msgs[0]


@pytest.mark.filterwarnings("ignore::damperx.ModelValidityWarning")  # the paper car pulls
def test_a_stationary_start_is_advised_only_where_it_applies():
    car, lmfc = dx.Vehicle(), dx.LMFC()  # the paper's loop: warp decays over ~112 s
    # forced to rest, a loop that has a stationary start: the start is a remedy
    msgs = _messages(dx.NonStationaryWarning,
                     lambda: dx.batch(car, lmfc, ROAD, start="rest", **KW))  # fmt: skip
    assert len(msgs) == 1 and "start=None or 'stationary'" in msgs[0], msgs
    auto = dx.batch(car, lmfc, ROAD, **KW)
    assert auto.meta["start"] == "stationary"  # where the remedy leads
    # non-linear (saturation): it already starts from its linear part's stationary state
    sat = dx.Actuator(saturation=800.0)
    msgs = _messages(dx.NonStationaryWarning,
                     lambda: dx.batch(car, lmfc, ROAD, actuator=sat, **KW))  # fmt: skip
    assert len(msgs) == 1 and "not linear" in msgs[0]
    assert "start=" not in msgs[0] and "a longer warmup (now 1 s)" in msgs[0], msgs[0]
    # the undamped passive car has no stationary start (its modes never decay): neither the
    # start nor a longer warm-up helps, only damping
    b = None

    def passive():
        nonlocal b
        b = dx.batch(car, dx.Passive(), ROAD, **KW)

    msgs = _messages(dx.NonStationaryWarning, passive)
    assert b.meta["start"] == "rest"
    assert len(msgs) == 1 and "does not decay" in msgs[0], msgs
    assert msgs[0].endswith("remedy: more damping of the heave mode"), msgs[0]


@pytest.mark.filterwarnings("ignore::damperx.ModelValidityWarning")  # the paper car pulls
def test_sweep_warnings_name_the_point_and_the_study_key():
    base = {"controller": {"type": "passive"}, "road": {"type": "iso8608", "class": "C"},
            "run": {"speed": [15.0, 25.0], "duration": 1.0, "n_roads": 1}}  # fmt: skip
    msgs = _messages(dx.NonStationaryWarning, lambda: dx.sweep(base, progress=False))
    assert len(msgs) == 1 and msgs[0].startswith("point 0 (speed = 15.0): "), msgs
    assert "start=" not in msgs[0] and "more damping" in msgs[0]
    # a drive longer than the road: the warning gives the road.length that fits, which is
    # then silent
    long = {"vehicle": DAMPED, "controller": dx.PD(), "road": {"type": "iso8608", "class": "C"},
            "run": {"speed": [10.0, 30.0], "duration": 40.0, "n_roads": 1}}  # fmt: skip
    msgs = _messages(dx.RoadExtentWarning, lambda: dx.sweep(long, progress=False))
    assert len(msgs) == 1 and msgs[0].startswith("point 1 (speed = 30.0): "), msgs
    need = float(msgs[0].split("set road.length = ")[1].split()[0])
    fixed = {**long, "road": {**long["road"], "length": need}}
    assert _messages(dx.RoadExtentWarning, lambda: dx.sweep(fixed, progress=False)) == []


def test_a_step_too_coarse_for_the_comfort_filters_names_dt():
    # Wk needs a sample rate of at least 250 Hz (the engine's rule, quoted by its own error
    # for fs): dt = 5 ms is refused naming dt, the argument given, everywhere dt is given
    calls = [
        lambda: dx.batch(DAMPED, dx.PD(), ROAD, dt=5e-3, **KW),
        lambda: dx.simulate(DAMPED, dx.PD(), ROAD, 20.0, 1.0, dt=5e-3),
        lambda: dx.simulate(DAMPED, dx.PD(), dx.SineRoad(0.01, 20.0), 20.0, 1.0, dt=5e-3).comfort(),
        lambda: dx.compare({"PD": dx.PD()}, DAMPED, ROAD, dt=5e-3, **KW),
    ]
    for call in calls:
        with pytest.raises(dx.ParameterError) as e:
            call()
        assert e.value.parameter == "dt", str(e.value)
        assert "dt = 0.005 is invalid" in str(e.value) and "fs =" not in str(e.value)
        assert "dt <= 0.004 s" in str(e.value)
    with pytest.raises(dx.ParameterError) as e:
        dx.Study({"vehicle": DAMPED, "road": {"type": "sine", "amplitude": 0.01},
                  "run": {"n_roads": 1, "dt": 5e-3}})  # fmt: skip
    assert e.value.parameter == "run.dt" and "dt = 0.005 is invalid" in str(e.value)
    # the comfort functions take fs themselves: there fs is the name given
    with pytest.raises(dx.ParameterError) as e:
        dx.comfort.apply([0.0, 1.0, 0.0], 200.0, "Wk")
    assert e.value.parameter == "fs"


def test_a_sweep_past_a_measured_profile_names_the_point(tmp_path):
    # compares with: the distance the point's front wheels drive (speed x (warm-up +
    # duration) = 25 m/s x 3 s = 75 m) against the profile's 50 m; the remedy is the study's key
    x = [0.0, 25.0, 50.0]
    (tmp_path / "road.csv").write_text("x,left,right\n" + "".join(f"{v},0,0\n" for v in x))
    study = {"vehicle": DAMPED, "road": {"type": "profile", "file": str(tmp_path / "road.csv")},
             "run": {"speed": [10.0, 25.0], "duration": 3.0, "n_roads": 1}}  # fmt: skip
    msgs = _messages(dx.RoadExtentWarning, lambda: dx.sweep(study, progress=False))
    assert msgs == ["point 1 (speed = 25.0): the run drives the front wheels to 75 m but the "
                    'profile ends at 50 m: the road is 0 beyond it; road.outside = "zero" '
                    "accepts this silently"], msgs
    quiet = {**study, "road": {**study["road"], "outside": "zero"}}
    assert _messages(dx.RoadExtentWarning, lambda: dx.sweep(quiet, progress=False)) == []
