"""A user's LTIController in a sweep (``[controller] type = "lti"``, matrices inline or from an
.npz, hashed by content) and in ``optimize`` (``controller_factory``: a family the user
parameterises).

The references are independent paths through the public API: ``damperx.batch`` run directly
with the same ``LTIController`` on the same roads and seed (the sweep builds its controller
from TOML text or a file and runs it through the study's planner, chunks and workers), and the
same study written the other way (inline vs .npz).
"""

from __future__ import annotations

import shutil

import numpy as np
import pandas as pd
import pytest

from conftest import tyre_pulls

import damperx as dx

METRICS = ["seat_aw", "force_peak", "heave_rms", "pitch_rms", "travel_peak_fl", "force_rms_rl"]
SEED, N_ROADS, DURATION, SPEED = 5, 4, 1.5, 20.0

# Order 2: a lag on heave rate driving the heave force, one on pitch rate driving the pitch
# moment, plus a direct heave-rate term (D): every matrix matters and measurements have order.
DESIGN = {
    "A": np.array([[-3.0, 0.0], [0.0, -5.0]]),
    "B": np.array([[2.0, 0.0], [0.0, 4.0]]),
    "C": np.array([[-400.0, 0.0], [0.0, -300.0], [0.0, 0.0]]),
    "D": np.array([[-100.0, 0.0], [0.0, 0.0], [0.0, 0.0]]),
}
MEAS = ["heave_rate", "pitch_rate"]

RUN = f"""
[road]
type = "iso8608"
class = "C"
[run]
speed = {SPEED}
duration = {DURATION}
n_roads = {N_ROADS}
seed = {SEED}
chunk_roads = 3
"""

# the paper car pulls its tyres on class C roads, and 1.5 s runs are short of stationarity:
# neither is the subject (equality of paths is)
quiet = pytest.mark.filterwarnings("ignore::damperx.NonStationaryWarning")


def _rows(m: np.ndarray) -> str:
    return "[" + ", ".join("[" + ", ".join(repr(float(v)) for v in r) + "]" for r in m) + "]"


def _inline(design=DESIGN, types='"lti"', extra="") -> str:
    mats = "\n".join(f"{k} = {_rows(v)}" for k, v in design.items())
    return (f'[vehicle]\nms = [1300.0, 1600.0]\n[controller]\ntype = {types}\n{mats}\n'
            f'measurements = {MEAS!r}\noutputs = "modes"\nname = "lag"\n{extra}' + RUN)


def _npz_toml(file: str, types='"lti"', extra="") -> str:
    return (f'[vehicle]\nms = [1300.0, 1600.0]\n[controller]\ntype = {types}\n'
            f'matrices = "{file}"\nmeasurements = {MEAS!r}\noutputs = "modes"\nname = "lag"\n'
            f"{extra}" + RUN)


def _lti(design=DESIGN) -> dx.LTIController:
    return dx.LTIController(**design, measurements=MEAS, outputs="modes", name="lag")


def _batch(car: dx.Vehicle, ctrl) -> pd.DataFrame:
    b = dx.batch(car, ctrl, dx.ISO8608Road("C"), n_roads=N_ROADS, seed=SEED, speed=SPEED,
                 duration=DURATION, progress=False)  # fmt: skip
    return b.metrics[METRICS].reset_index(drop=True)


@quiet
@tyre_pulls
def test_inline_equals_npz_equals_direct_batch(tmp_path) -> None:
    # References: (1) the same study with the matrices in an .npz in a subfolder (read
    # relative to the TOML, the test runs elsewhere); (2) damperx.batch with the same
    # LTIController per point, same roads and seed. All to the bit.
    (tmp_path / "inline.toml").write_text(_inline())
    (tmp_path / "designs").mkdir()
    np.savez(tmp_path / "designs" / "lag.npz", **DESIGN)
    (tmp_path / "npz.toml").write_text(_npz_toml("designs/lag.npz"))
    a = dx.sweep(str(tmp_path / "inline.toml"), progress=False)
    b = dx.sweep(str(tmp_path / "npz.toml"), progress=False)
    assert a.summary.shape[0] == 2 and set(a.rows.controller) == {"lti"}
    pd.testing.assert_frame_equal(a.rows[["point", "road", *METRICS]],
                                  b.rows[["point", "road", *METRICS]], check_exact=True)
    for p, ms in enumerate((1300.0, 1600.0)):
        got = a.rows.loc[a.rows.point == p, METRICS].reset_index(drop=True)
        pd.testing.assert_frame_equal(got, _batch(dx.Vehicle(ms=ms), _lti()), check_exact=True)


@quiet
@tyre_pulls
def test_lti_as_one_choice_of_the_type_axis(tmp_path) -> None:
    # type = ["lmfc", "lti"] with a km axis: the lti design is one point per ms (km does not
    # apply to it: NaN, deduplicated), each equal to damperx.batch with its own controller.
    (tmp_path / "s.toml").write_text(_inline(types='["lmfc", "lti"]', extra="km = [-17.1, -12.0]\n"))
    res = dx.sweep(str(tmp_path / "s.toml"), progress=False)
    s = res.summary
    assert len(s) == 2 * (2 + 1)
    assert s.loc[s.controller == "lti", "km"].isna().all()
    for _, pt in s.iterrows():
        ctrl = _lti() if pt["controller"] == "lti" else dx.LMFC(km=pt["km"])
        got = res.rows.loc[res.rows.point == pt["point"], METRICS].reset_index(drop=True)
        pd.testing.assert_frame_equal(got, _batch(dx.Vehicle(ms=pt["ms"]), ctrl),
                                      check_exact=True)  # fmt: skip


def test_study_from_an_lticontroller_object_is_the_inline_study(tmp_path) -> None:
    # A Study whose controller section is the LTIController object itself: the same points
    # and hash as the TOML text (reference: the TOML parse of the written-out matrices).
    (tmp_path / "s.toml").write_text(_inline())
    text = dx.read_study(str(tmp_path / "s.toml"))
    obj = dx.Study({"vehicle": {"ms": [1300.0, 1600.0]}, "controller": _lti(),
                    "road": {"type": "iso8608", "class": "C"},
                    "run": {"speed": SPEED, "duration": DURATION, "n_roads": N_ROADS,
                            "seed": SEED, "chunk_roads": 3}})  # fmt: skip
    assert obj.hash == text.hash and obj.points == text.points
    ctrl = obj.objects[0][1]
    for k in "ABCD":
        assert np.array_equal(getattr(ctrl, k), DESIGN[k])
    assert ctrl.measurements == tuple(MEAS) and ctrl.outputs == "modes" and ctrl.name == "lag"


def test_hash_covers_the_matrices_by_content(tmp_path) -> None:
    # The path is not content: moving/renaming the .npz, saving it compressed, or writing the
    # same matrices inline keeps the hash; any changed matrix entry changes it.
    np.savez(tmp_path / "a.npz", **DESIGN)
    (tmp_path / "s.toml").write_text(_npz_toml("a.npz"))
    h0 = dx.read_study(str(tmp_path / "s.toml")).hash
    (tmp_path / "sub").mkdir()
    shutil.move(tmp_path / "a.npz", tmp_path / "sub" / "renamed.npz")
    (tmp_path / "s.toml").write_text(_npz_toml("sub/renamed.npz"))
    assert dx.read_study(str(tmp_path / "s.toml")).hash == h0
    np.savez_compressed(tmp_path / "sub" / "renamed.npz", **DESIGN)
    assert dx.read_study(str(tmp_path / "s.toml")).hash == h0
    (tmp_path / "i.toml").write_text(_inline())
    assert dx.read_study(str(tmp_path / "i.toml")).hash == h0
    for k in "ABCD":
        edited = {**DESIGN, k: DESIGN[k] * (1.0 + 1e-15) + (k == "D") * 1e-12}
        np.savez(tmp_path / "sub" / "renamed.npz", **edited)
        assert dx.read_study(str(tmp_path / "s.toml")).hash != h0, k
    np.savez(tmp_path / "sub" / "renamed.npz", **DESIGN)
    (tmp_path / "s.toml").write_text(_npz_toml("sub/renamed.npz").replace('"lag"', '"other"'))
    assert dx.read_study(str(tmp_path / "s.toml")).hash != h0  # the rest of the section counts


@quiet
@tyre_pulls
def test_store_resumes_and_refuses_edited_matrices(tmp_path) -> None:
    # Resume: a store with one chunk file deleted recomputes that chunk only and gives the
    # rows of the uninterrupted sweep (reference). A moved .npz with the same content resumes;
    # an edited one is refused as a different study, naming controller.matrices.
    np.savez(tmp_path / "a.npz", **DESIGN)
    cfg = tmp_path / "s.toml"
    cfg.write_text(_npz_toml("a.npz"))
    store = tmp_path / "store"
    full = dx.sweep(str(cfg), store=str(store), progress=False)
    chunks = sorted((store / "rows").glob("chunk-*.parquet"))
    assert len(chunks) == full.n_chunks > 1
    chunks[1].unlink()
    shutil.move(tmp_path / "a.npz", tmp_path / "b.npz")
    cfg.write_text(_npz_toml("b.npz"))
    again = dx.sweep(str(cfg), store=str(store), progress=False)
    assert again.computed == 1
    pd.testing.assert_frame_equal(again.rows[METRICS], full.rows[METRICS], check_exact=True)
    np.savez(tmp_path / "b.npz", **{**DESIGN, "C": DESIGN["C"] * 2.0})
    with pytest.raises(dx.StoreMismatchError, match=r"controller\.matrices"):
        dx.sweep(str(cfg), store=str(store), progress=False)


def _err(tmp_path, text: str) -> dx.ParameterError:
    (tmp_path / "bad.toml").write_text(text)
    with pytest.raises(dx.ParameterError) as exc:
        dx.read_study(str(tmp_path / "bad.toml"))
    return exc.value


def test_bad_lti_sections_name_the_key(tmp_path) -> None:
    e = _err(tmp_path, _npz_toml("missing.npz"))
    assert e.parameter == "controller.matrices" and "cannot be read" in str(e)
    np.savez(tmp_path / "no_c.npz", A=DESIGN["A"], B=DESIGN["B"], D=DESIGN["D"])
    e = _err(tmp_path, _npz_toml("no_c.npz"))
    assert e.parameter == "controller.matrices" and "'C'" in str(e)
    (tmp_path / "text.npz").write_text("not a zip")
    assert _err(tmp_path, _npz_toml("text.npz")).parameter == "controller.matrices"
    np.savez(tmp_path / "shape.npz", **{**DESIGN, "B": np.ones((3, 2))})
    e = _err(tmp_path, _npz_toml("shape.npz"))
    assert e.parameter == "controller.B" and "shape.npz" in str(e)
    e = _err(tmp_path, _inline({**DESIGN, "C": np.ones((4, 2))}))  # 4 rows: forces, not modes
    assert e.parameter == "controller.C"
    e = _err(tmp_path, _inline().replace("'pitch_rate'", "'pitch_speed'"))
    assert e.parameter == "controller.measurements" and "pitch_speed" in str(e)
    e = _err(tmp_path, _inline().replace('"modes"', '"torques"'))
    assert e.parameter == "controller.outputs"
    e = _err(tmp_path, _inline().replace("A = [[-3.0, 0.0], [0.0, -5.0]]", "A = [[-3.0, 0.0], [0.0]]"))
    assert e.parameter == "controller.A"
    e = _err(tmp_path, _inline().replace("D = [[-100.0, 0.0], [0.0, 0.0], [0.0, 0.0]]", ""))
    assert e.parameter == "controller.D" and "required" in str(e)
    e = _err(tmp_path, _inline().replace('outputs = "modes"', 'outputs = "modes"\nmatrices = "a.npz"'))
    assert e.parameter == "controller.A" and "not both" in str(e)
    e = _err(tmp_path, _inline(types='"pd"'))
    assert e.parameter == "controller.A" and "unknown key" in str(e)
    e = _err(tmp_path, '[controller]\ntype = "lti"\n' + RUN)
    assert e.parameter == "controller.matrices" and "required" in str(e)
    # a growing closed loop (positive feedback of heave rate) is refused before any run
    unstable = {**DESIGN, "D": np.array([[5e4, 0.0], [0.0, 0.0], [0.0, 0.0]])}
    e = _err(tmp_path, _inline(unstable))
    assert isinstance(e, dx.UnstableDesignError) and e.parameter == "controller"


def test_help_and_example_list_the_lti_type() -> None:
    assert "lti" in dx.study.EXAMPLE_STUDY.split("[controller]")[1].split("\n")[1]
    help_text = dx.study.config_help()
    assert "lti" in help_text and "matrices" in help_text and "measurements" in help_text


# ----- optimize over a user-parameterised family -----------------------------------------

OPT = dict(n_roads=4, seed=3, speed=20.0, duration=2.0, max_force=None)


def lag(p: dict[str, float]) -> dx.LTIController:
    """A first-order lag on heave rate driving the heave force: gain (N s/m), corner fc (Hz)."""
    wc = 2.0 * np.pi * p["fc"]
    return dx.LTIController(A=[[-wc]], B=[[wc]], C=[[-p["gain"]], [0.0], [0.0]],
                            D=[[0.0], [0.0], [0.0]], measurements=["heave_rate"],
                            outputs="modes")  # fmt: skip


def _direct(ctrl) -> pd.DataFrame:
    return dx.batch(dx.Vehicle(), ctrl, dx.ISO8608Road("C"), n_roads=OPT["n_roads"],
                    seed=OPT["seed"], speed=OPT["speed"], duration=OPT["duration"],
                    progress=False).metrics  # fmt: skip


@quiet
@tyre_pulls
def test_optimize_a_user_lti_family() -> None:
    # References: damperx.batch run directly with lag(x) on the same roads and seed, at the
    # start and at the returned optimum: the reported objective and force are those
    # ensemble statistics to the bit, and the optimum is no worse than the start.
    x0 = {"gain": 300.0, "fc": 1.0}
    res = dx.optimize(controller_factory=lag, params=["gain", "fc"], x0=x0,
                      bounds={"gain": (50.0, 5000.0, True), "fc": (0.2, 20.0, True)},
                      maxiter=12, **OPT)  # fmt: skip
    # the search runs in box-scaled (log) coordinates: its first design is x0 to rounding
    first = {k: float(res.history.iloc[0][k]) for k in x0}
    np.testing.assert_allclose([first[k] for k in x0], list(x0.values()), rtol=1e-13)
    start = _direct(lag(first))
    assert res.history.iloc[0]["objective"] == float(np.mean(start["seat_aw"]))
    m = _direct(lag(res.gains))
    assert res.objective == float(np.mean(m["seat_aw"]))
    assert res.force == float(np.max(m["force_peak"]))
    assert res.objective <= float(np.mean(start["seat_aw"]))
    assert res.objective < 0.99 * float(np.mean(start["seat_aw"]))  # the search moved
    assert set(res.gains) == {"gain", "fc"} and res.effective_pd == {}
    assert 50.0 <= res.gains["gain"] <= 5000.0 and 0.2 <= res.gains["fc"] <= 20.0
    assert np.array_equal(res.controller.C, lag(res.gains).C)
    assert {"gain", "fc", "objective", "status"} <= set(res.history.columns)


@quiet
@tyre_pulls
def test_optimize_factory_fixed_parameters_and_refusals() -> None:
    # x0's keys outside params reach the factory unchanged; a design the factory refuses
    # (ParameterError) is a penalty, not a crash, as an unstable LMFC is.
    seen: list[dict[str, float]] = []

    def family(p: dict[str, float]) -> dx.LTIController:
        seen.append(dict(p))
        if p["gain"] > 2000.0:
            raise dx.ParameterError("gain too large for this actuator")
        return lag(p)

    res = dx.optimize(controller_factory=family, params=["gain"], x0={"gain": 300.0, "fc": 2.0},
                      bounds={"gain": (50.0, 4000.0)}, method="powell", maxiter=2, **OPT)  # fmt: skip
    assert all(p["fc"] == 2.0 for p in seen) and res.gains["fc"] == 2.0
    assert res.gains["gain"] <= 2000.0
    refused = res.history[res.history.status.str.startswith("ParameterError")]
    assert len(refused) > 0 and (refused.gain > 2000.0).all()


def test_optimize_factory_bad_input_names_the_parameter() -> None:
    ok = dict(controller_factory=lag, params=["gain"], x0={"gain": 300.0, "fc": 1.0},
              bounds={"gain": (50.0, 5000.0)})  # fmt: skip
    cases = [
        ({"params": None}, "params"),
        ({"x0": None}, "x0"),
        ({"bounds": None}, "bounds"),
        ({"x0": {"fc": 1.0}}, "x0.gain"),
        ({"bounds": {"fc": (0.1, 1.0)}}, "bounds.gain"),
        ({"bounds": {"gain": (5.0, 1.0)}}, "bounds.gain"),
        ({"bounds": {"gain": (-5.0, 1.0, True)}}, "bounds.gain"),
        ({"bounds": {"gain": 5.0}}, "bounds.gain"),
        ({"params": ["objective"], "x0": {"objective": 1.0}, "bounds": {"objective": (0, 2)}},
         "params"),
        ({"controller_factory": "lag"}, "controller_factory"),
        ({"controller_type": "pd"}, "controller_type"),
        ({"controller_factory": lambda p: "not a controller"}, "controller_factory"),
    ]
    for change, name in cases:
        with pytest.raises(dx.ParameterError) as exc:
            dx.optimize(**{**ok, **change}, **OPT)
        assert exc.value.parameter == name, (change, exc.value)
