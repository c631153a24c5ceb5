"""Sweeps over measured profiles: road type "profile" reading a CSV of x, left, right, or an
OpenCRG file (tracks where each point's car drives)."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import damperx as dx

TOML = """
[controller]
type = ["pd", "lmfc"]
[road]
type = "profile"
file = "{file}"
[run]
speed = [10.0, 20.0]
duration = 2.0
n_roads = 2
"""


def _profile(tmp_path, name="road.csv", amp=0.02):
    # 0.1 m spacing: its 0.2 m Nyquist wavelength takes 8 steps of 1 ms at 20 m/s, the rule
    x = np.linspace(0.0, 60.0, 601)
    left, right = amp * np.sin(2 * np.pi * x / 15.0), amp * np.cos(2 * np.pi * x / 9.0)
    np.savetxt(tmp_path / name, np.c_[x, left, right], delimiter=",", header="x,left,right",
               comments="")  # fmt: skip
    return x, left, right


def test_profile_points_equal_independent_batches(tmp_path) -> None:
    # Reference: damperx.batch on a ProfileRoad of the same arrays, per point. The TOML names
    # the file relative to itself, and the test runs from another directory.
    x, left, right = _profile(tmp_path)
    (tmp_path / "study.toml").write_text(TOML.format(file="road.csv"))
    res = dx.sweep(str(tmp_path / "study.toml"), progress=False)
    assert res.summary.shape[0] == 4
    road = dx.ProfileRoad(x, left, right)
    ctrls = {"pd": dx.PD(), "lmfc": dx.LMFC()}
    for _, pt in res.summary.iterrows():
        b = dx.batch(dx.Vehicle(), ctrls[pt["controller"]], road, 2, speed=pt["speed"],
                     duration=2.0, progress=False)  # fmt: skip
        got = res.rows.loc[res.rows.point == pt["point"], ["seat_aw", "heave_rms"]]
        pd.testing.assert_frame_equal(got.reset_index(drop=True),
                                      b.metrics[["seat_aw", "heave_rms"]].reset_index(drop=True),
                                      check_exact=True)  # fmt: skip
    assert set(res.rows.profile_file) == {"road.csv"}


def test_edited_profile_is_another_study(tmp_path) -> None:
    # The hash covers the file's contents: an edited profile is refused by the store.
    _profile(tmp_path)
    (tmp_path / "study.toml").write_text(TOML.format(file="road.csv"))
    store = tmp_path / "store"
    dx.sweep(str(tmp_path / "study.toml"), store=str(store), progress=False)
    h0 = dx.read_study(str(tmp_path / "study.toml")).hash
    _profile(tmp_path, amp=0.03)
    assert dx.read_study(str(tmp_path / "study.toml")).hash != h0
    with pytest.raises(dx.StoreMismatchError, match="road.file"):
        dx.sweep(str(tmp_path / "study.toml"), store=str(store), progress=False)


def test_profile_errors_name_the_key(tmp_path) -> None:
    base = {"road": {"type": "profile"}, "run": {"n_roads": 1, "duration": 1.0}}
    with pytest.raises(ValueError, match=r"road\.file") as exc:
        dx.Study(base)
    assert exc.value.parameter == "road.file"
    missing = {**base, "road": {"type": "profile", "file": str(tmp_path / "nope.csv")}}
    with pytest.raises(ValueError, match="cannot be read"):
        dx.Study(missing)
    (tmp_path / "bad.csv").write_text("x,left,right\n0,1\n1,2\n")
    with pytest.raises(ValueError, match="3 columns|not a CSV"):
        dx.Study({**base, "road": {"type": "profile", "file": str(tmp_path / "bad.csv")}})
    x, left, right = _profile(tmp_path)
    with pytest.raises(ValueError, match="save it as CSV"):
        dx.Study({**base, "road": dx.ProfileRoad(x, left, right)})
    with pytest.raises(ValueError, match=r"road\.outside"):
        dx.Study({**base, "road": {"type": "profile", "file": str(tmp_path / "road.csv"),
                                   "outside": "holds"}})  # fmt: skip


@pytest.mark.filterwarnings("ignore::damperx.ModelValidityWarning")  # the paper car pulls its tyres; not the subject
def test_crg_profile_in_a_sweep(tmp_path) -> None:
    # Reference: damperx.batch over ProfileRoad.from_crg of the same file, for each vehicle
    # track and offset (the sweep takes the tracks where each point's car drives)
    sys.path.insert(0, str(Path(__file__).parent))
    from test_measured_roads import U, V, _surface, write_crg

    write_crg(tmp_path / "road.crg", U, V, _surface(U, V), fmt="KDBI")
    (tmp_path / "study.toml").write_text(
        '[vehicle]\ntrack = [1.2, 1.59]\n[controller]\ntype = "pd"\n'
        '[road]\ntype = "profile"\nfile = "road.crg"\noffset = [0.0, 0.2]\n'
        "[run]\nn_roads = 1\nduration = 2.0\nspeed = 20.0\n"
    )
    res = dx.sweep(str(tmp_path / "study.toml"), progress=False)
    assert res.summary.shape[0] == 4
    for _, pt in res.summary.iterrows():
        road = dx.ProfileRoad.from_crg(tmp_path / "road.crg", offset=pt["profile_offset"],
                                       track=pt["track"])  # fmt: skip
        b = dx.batch(dx.Vehicle(track=pt["track"]), dx.PD(), road, n_roads=1, duration=2.0,
                     progress=False)  # fmt: skip
        assert pt["seat_aw_mean"] == b.metrics["seat_aw"].iloc[0]
    assert res.rows.attrs["units"]["profile_offset"] == "m"
    with pytest.raises(ValueError, match=r"road\.offset") as exc:
        dx.Study({"road": {"type": "profile", "file": str(tmp_path / "road.crg"),
                           "offset": 5.0}, "run": {"n_roads": 1}})  # fmt: skip
    assert exc.value.parameter == "road.offset"
    x, left, right = _profile(tmp_path)
    with pytest.raises(ValueError, match="OpenCRG files"):
        dx.Study({"road": {"type": "profile", "file": str(tmp_path / "road.csv"),
                           "offset": 0.1}, "run": {"n_roads": 1}})  # fmt: skip
