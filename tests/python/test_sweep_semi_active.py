"""Studies of semi-active dampers and the semi-active control laws (issue 25, item 9):
``[actuator] type = "semi_active"`` (``c_min``, ``c_max``, ``response_time``), an axis of
actuator types, and the ``groundhook`` / ``hybrid`` controller types.

Compared with: ``damperx.batch`` run directly, point by point, with ``SemiActiveDamper``,
``Actuator``, ``Skyhook``, ``Groundhook`` and ``Hybrid`` objects the test builds itself from
the study's text (not the study's own objects), on the same seeded roads, to the bit
(``seat_aw``, ``clip_fraction_*``, ``damper_power_*``, ``force_peak``); the serial in-process
sweep for the ``--workers 2`` run; the study hashes the code gave before semi-active dampers
existed (pinned below) for the studies that do not use them.
"""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import warnings

import numpy as np
import pandas as pd
import pytest
from conftest import tyre_pulls

import damperx as dx
from damperx.study.driver import _resolve_key
from damperx.study.schema import config_help

CORNERS = dx.CORNERS
METRICS = ["seat_aw", "force_peak", *[f"clip_fraction_{c}" for c in CORNERS],
           *[f"damper_power_{c}" for c in CORNERS]]  # fmt: skip
RUN = {"speed": 20.0, "duration": 0.5, "n_roads": 3, "seed": 3}
ROAD = {"type": "iso8608", "class": "C"}
#: The paper's car with passive dampers, which the semi-active ones act beside: without any,
#: groundhook's demand (met, the loop the engine checks for stability) leaves the body's roll
#: mode undamped and the study would refuse the point.
CAR = {"csf": 1000.0, "csr": 1000.0}

#: The semi-active study as a TOML text: c_max 2 x {skyhook, groundhook} = 4 points.
TOML = """
[vehicle]
csf = 1000.0
csr = 1000.0
[controller]
type = ["skyhook", "groundhook"]
c_sky = 2500.0
c_ground = 1500.0
[road]
type = "iso8608"
class = "C"
[run]
speed = 20.0
duration = 0.5
n_roads = 3
seed = 3
chunk_roads = 2
[actuator]
type = "semi_active"
c_min = 300.0
c_max = [2000.0, 4000.0]
response_time = 0.01
"""


def _direct(points: list[tuple[object, object]], n_roads: int = 3, seed: int = 3) -> pd.DataFrame:
    """``damperx.batch`` of each (controller, actuator) on :data:`CAR`, class C at 20 m/s,
    with the warm-up a study gives a random road (1 s) and the study's roads."""
    frames = []
    for p, (ctrl, act) in enumerate(points):
        with warnings.catch_warnings():  # equality is tested, not stationarity or validity
            warnings.simplefilter("ignore", dx.NonStationaryWarning)
            warnings.simplefilter("ignore", dx.ModelValidityWarning)
            b = dx.batch(dx.Vehicle(**CAR), ctrl, dx.ISO8608Road("C"), n_roads=n_roads,
                         seed=seed, speed=20.0, duration=0.5, warmup=1.0, progress=False,
                         actuator=act)  # fmt: skip
        m = b.metrics[METRICS].reset_index(drop=True)
        m.insert(0, "point", p)
        frames.append(m)
    return pd.concat(frames, ignore_index=True)


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    """The TOML study, read from its file and swept serially in this process."""
    path = tmp_path_factory.mktemp("semi") / "study.toml"
    path.write_text(TOML)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", dx.ModelValidityWarning)  # the paper car's tyres pull
        warnings.simplefilter("ignore", dx.NonStationaryWarning)  # equality is tested
        study = dx.read_study(path)
        return path, study, dx.sweep(study, progress=False)


def test_semi_active_sweep_equals_direct_batches(serial) -> None:
    _, study, res = serial
    # hardware axes go outermost: c_max, then the controller type
    want = [(law, dx.SemiActiveDamper(c_min=300.0, c_max=c_max, response_time=0.01))
            for c_max in (2000.0, 4000.0)
            for law in (dx.Skyhook(c_sky=2500.0), dx.Groundhook(c_ground=1500.0))]  # fmt: skip
    assert study.n_points == 4
    assert [(o[1], h[0]) for o, h in zip(study.objects, study.hardware)] == want
    ref = _direct(want)
    got = res.rows[["point", *METRICS]]
    pd.testing.assert_frame_equal(got, ref, check_exact=True, check_dtype=False)
    # the axes are not silently dropped: the damper clips, and its range changes the result
    clip = res.rows.groupby("point")[[f"clip_fraction_{c}" for c in CORNERS]].mean()
    assert (clip.to_numpy() > 0).all()
    a, b = (res.rows[res.rows.point == p].seat_aw.to_numpy() for p in (0, 2))
    assert not np.array_equal(a, b)
    # result columns: the set keys with their units; the ignored law field is NaN
    s = res.summary
    assert list(s["c_max"]) == [2000.0, 2000.0, 4000.0, 4000.0]
    assert (s["c_min"] == 300.0).all() and (s["response_time"] == 0.01).all()
    assert list(s["actuator"]) == ["semi_active"] * 4
    assert list(s["controller"]) == ["skyhook", "groundhook"] * 2
    assert s.loc[s.controller == "groundhook", "c_sky"].isna().all()
    assert s.loc[s.controller == "skyhook", "c_ground"].isna().all()
    units = res.rows.attrs["units"]
    assert units["c_max"] == units["c_min"] == units["c_ground"] == "N s/m"
    assert units["response_time"] == "s" and units["actuator"] == ""
    assert units["clip_fraction_fl"] == "1" and units["damper_power_fl"] == "W"


TIMEOUT = 240


def test_workers_equal_the_serial_sweep(serial, tmp_path) -> None:
    # compares with: the serial in-process sweep of the same TOML, to the bit; the run is a
    # subprocess under a timeout, so a hang fails the test
    path, _, ref = serial
    store = tmp_path / "store"
    proc = subprocess.Popen([sys.executable, "-m", "damperx.cli", "sweep", str(path), "--store",
                             str(store), "--workers", "2"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True,
                            env=dict(os.environ, DAMPERX_NO_PROGRESS="1"))  # fmt: skip
    try:
        _, err = proc.communicate(timeout=TIMEOUT)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        pytest.fail(f"damperx sweep --workers 2 hung for {TIMEOUT} s")
    assert proc.returncode == 0, err
    rows, summary = dx.load(store)
    pd.testing.assert_frame_equal(rows, ref.rows, check_exact=True)
    pd.testing.assert_frame_equal(summary, ref.summary, check_exact=True)


@tyre_pulls
@pytest.mark.filterwarnings("ignore::damperx.NonStationaryWarning")  # equality is tested
def test_actuator_type_axis_equals_direct_batches() -> None:
    # type = [force, semi_active]: the force point ignores c_max (one point, not two), the
    # semi-active points ignore saturation; each equals batch with the actuator built here
    cfg = {"vehicle": CAR, "controller": {"type": "skyhook", "c_sky": 2500.0}, "road": ROAD,
           "run": RUN,
           "actuator": {"type": ["force", "semi_active"], "saturation": 1050.0,
                        "c_max": [2000.0, 4000.0]}}  # fmt: skip
    study = dx.Study(cfg)
    want = [dx.Actuator(saturation=1050.0), dx.SemiActiveDamper(c_max=2000.0),
            dx.SemiActiveDamper(c_max=4000.0)]
    assert [h[0] for h in study.hardware] == want
    res = dx.sweep(cfg, progress=False)
    ref = _direct([(dx.Skyhook(c_sky=2500.0), a) for a in want])
    pd.testing.assert_frame_equal(res.rows[["point", *METRICS]], ref, check_exact=True,
                                  check_dtype=False)  # fmt: skip
    s = res.summary
    assert list(s["actuator"]) == ["force", "semi_active", "semi_active"]
    assert s["saturation"].tolist()[0] == 1050.0 and s["saturation"][1:].isna().all()
    assert math.isnan(s["c_max"][0]) and s["c_max"].tolist()[1:] == [2000.0, 4000.0]
    # an ideal actuator has no clipping; the force actuator no damper to clip
    assert (res.rows.loc[res.rows.point == 0, "clip_fraction_fl"] == 0.0).all()
    # a force point without force keys is the ideal actuator, as batch(actuator=None) runs it
    bare = dx.Study({**cfg, "actuator": {"type": ["force", "semi_active"]}})
    assert [h[0] for h in bare.hardware] == [None, dx.SemiActiveDamper()]


def test_hook_laws_make_the_points_their_fields_ask_for() -> None:
    # compares with: the product counted by hand, skyhook 2 c_sky, groundhook 1 (c_sky is
    # ignored), hybrid 2 c_sky x 2 alpha; and the controllers built here
    cfg = {"controller": {"type": ["skyhook", "groundhook", "hybrid"], "c_sky": [1000.0, 3000.0],
                          "c_ground": 2000.0, "alpha": [0.25, 0.75]},
           "vehicle": CAR, "road": ROAD, "run": RUN}  # fmt: skip
    study = dx.Study(cfg)
    want = [dx.Skyhook(1000.0), dx.Skyhook(3000.0), dx.Groundhook(2000.0),
            *[dx.Hybrid(c_sky=c, c_ground=2000.0, alpha=a) for c in (1000.0, 3000.0)
              for a in (0.25, 0.75)]]  # fmt: skip
    assert sorted(map(repr, (o[1] for o in study.objects))) == sorted(map(repr, want))
    assert len(study.objects) == len(want)
    for pt, (_, ctrl, _) in zip(study.points, study.objects):
        for k in ("c_sky", "c_ground", "alpha"):
            assert (pt[k] == getattr(ctrl, k)) if hasattr(ctrl, k) else math.isnan(pt[k]), k
    # the object form is the TOML form
    for obj, text in ((dx.Groundhook(1200.0), {"type": "groundhook", "c_ground": 1200.0}),
                      (dx.Hybrid(1000.0, 2000.0, 0.3),
                       {"type": "hybrid", "c_sky": 1000.0, "c_ground": 2000.0, "alpha": 0.3})):
        a = dx.Study({"vehicle": CAR, "controller": obj, "road": ROAD, "run": RUN})
        b = dx.Study({"vehicle": CAR, "controller": text, "road": ROAD, "run": RUN})
        assert a.hash == b.hash and a.points == b.points and a.objects[0][1] == obj


@pytest.mark.parametrize(
    ("section", "key"),
    [
        ({"actuator": {"type": "semi_active", "saturation": 1050.0}}, "actuator.saturation"),
        ({"actuator": {"type": "semi_active", "bandwidth": 20.0}}, "actuator.bandwidth"),
        ({"actuator": {"c_max": 3000.0}}, "actuator.c_max"),  # type "force" by default
        ({"actuator": {"type": "force", "response_time": 0.01}}, "actuator.response_time"),
        ({"actuator": {"type": "semi_active", "c_min": -1.0}}, "actuator.c_min"),
        ({"actuator": {"type": "semi_active", "c_max": "hard"}}, "actuator.c_max"),
        ({"actuator": {"type": "semi_active", "response_time": -0.01}},
         "actuator.response_time"),
        ({"actuator": {"type": "semi_active", "c_max": math.inf}}, "actuator.c_max"),
        ({"actuator": {"type": "mr_fluid"}}, "actuator.type"),
        ({"actuator": {"type": ["force", "force"]}}, "actuator.type"),
        ({"actuator": {"type": {"min": 0.0, "max": 1.0}}}, "actuator.type"),
        ({"controller": {"type": "groundhook", "c_ground": -1.0}}, "controller.c_ground"),
        ({"controller": {"type": "groundhook", "km": 1.0}}, "controller.km"),
        ({"controller": {"type": "hybrid", "alpha": 1.5}}, "controller.alpha"),
        ({"controller": {"type": "hybrid", "alpha": -0.1}}, "controller.alpha"),
    ],
)
def test_bad_keys_name_the_key(section: dict, key: str) -> None:
    cfg = {"controller": {"type": "skyhook"}, "road": ROAD, "run": RUN, **section}
    with pytest.raises(dx.ParameterError, match=key.replace(".", r"\.")) as exc:
        dx.Study(cfg)
    assert exc.value.parameter == key


def test_c_min_above_c_max_names_the_keys() -> None:
    with pytest.raises(dx.ParameterError, match=r"actuator\.c_max") as exc:
        dx.Study({"road": ROAD, "run": RUN,
                  "actuator": {"type": "semi_active", "c_min": 5000.0, "c_max": 3000.0}})
    assert exc.value.parameter == "actuator.c_max"
    assert "c_max >= c_min = 5000" in str(exc.value)


def test_a_c_max_the_step_cannot_integrate_is_a_refused_point() -> None:
    # the engine's step check at c_max (a passive damper of c_max beside the car's own, RK4 at
    # dt = 1 ms): 1e7 N s/m needs dt ~1e-5 s; the study records the point, naming the key
    cfg = {"road": ROAD, "run": RUN, "actuator": {"type": "semi_active",
                                                   "c_max": [2000.0, 1e7]}}  # fmt: skip
    study = dx.Study(cfg)
    assert list(study.refused) == [1]
    assert study.refused[1].startswith("ParameterError (actuator.c_max)")
    with pytest.raises(dx.ParameterError, match="at point 1") as exc:
        dx.Study({**cfg, "run": {**RUN, "on_refused": "error"}})
    assert exc.value.parameter == "actuator.c_max"


def test_a_wrong_type_key_says_which_type_has_it() -> None:
    with pytest.raises(dx.ParameterError, match="semi_active") as exc:
        dx.Study({"road": ROAD, "run": RUN, "actuator": {"c_min": 100.0}})
    assert exc.value.parameter == "actuator.c_min"


#: Study hashes of studies without the new types, as the code gave them before
#: ``[actuator] type`` and the hook laws existed (commit 7345a49): a store of such a study
#: must resume unchanged.
BASE = {"controller": {"type": "lmfc"}, "road": {"type": "iso8608", "class": "D"},
        "run": {"speed": 20.0, "duration": 1.5, "n_roads": 4, "seed": 5}}  # fmt: skip
PINNED = [
    (BASE, "5f7d61a433cd88235594204c3d04dedbfe63c01dd41897065adb0eb95edb4721"),
    ({**BASE, "actuator": {"saturation": [300.0, math.inf]}},
     "eabf9959f52e470640931ad487d786abd468732d28c58faba8f1862d418ba56c"),
    ({**BASE, "actuator": {"saturation": 800.0, "bandwidth": 25.0}},
     "ddf5fd89c31f7aa3835dbcef03d3d38115c2614a9e93b51d75db7415c490c337"),
]


@pytest.mark.parametrize(("cfg", "digest"), PINNED, ids=["no actuator", "saturation axis",
                                                          "saturation and bandwidth"])
def test_studies_without_the_new_types_keep_their_hash(cfg: dict, digest: str) -> None:
    assert dx.Study(cfg).hash == digest
    act = cfg.get("actuator", {})
    explicit = dx.Study({**cfg, "actuator": {"type": "force", **act}})
    assert explicit.hash == digest  # "force" is the default: saying it changes nothing
    assert explicit.parameter_columns == dx.Study(cfg).parameter_columns
    assert "actuator" not in explicit.parameter_columns


def test_semi_active_object_is_its_toml_form() -> None:
    obj = dx.Study({**BASE, "actuator": dx.SemiActiveDamper(c_min=200.0, c_max=3000.0,
                                                             response_time=0.015)})
    text = dx.Study({**BASE, "actuator": {"type": "semi_active", "c_min": 200.0,
                                          "c_max": 3000.0, "response_time": 0.015}})
    assert obj.hash == text.hash and obj.points == text.points
    assert obj.hardware[0][0] == dx.SemiActiveDamper(200.0, 3000.0, 0.015)
    assert obj.hash not in {d for _, d in PINNED}
    # sweep(axes=...) takes the bare new keys: each is in one section only
    assert _resolve_key("c_max") == ("actuator", "c_max")
    assert _resolve_key("response_time") == ("actuator", "response_time")
    assert _resolve_key("c_ground") == ("controller", "c_ground")


def test_help_lists_the_actuator_types_and_hook_laws() -> None:
    text = " ".join(config_help().split())
    for words in ("type = force | semi_active", "c_min (N s/m)", "c_max (N s/m)",
                  "response_time (s)", "groundhook: c_ground (N s/m)",
                  "hybrid: c_sky (N s/m), c_ground (N s/m), alpha (1)", "saturation (N"):
        assert words in text, words
