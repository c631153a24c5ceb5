"""Every finding the README and docs/ state, computed by today's engine.

    python scripts/findings.py            # compute every section, write docs/findings.json
                                          # and the numbers in README.md and docs/*.md
    python scripts/findings.py --render   # re-render the docs from docs/findings.json only
    python scripts/findings.py --check    # exit 1 if a doc disagrees with docs/findings.json

A finding is a number with what it is, its unit, the roads and seed it was measured on, and
its standard error (None for an exact, deterministic figure: a single run, an eigenvalue, a
closed form). Monte-Carlo figures are means over roads; the standard error of a mean is the
roads' sample standard deviation over sqrt(n), of a paired change or ratio the delta method on
the per-road pairs (both controllers drive the same roads).

The docs carry each number between markers, ``<!--f:SECTION.KEY-->0.503 ± 0.004<!--/f-->``
(invisible in rendered Markdown), and each generated table between
``<!--f-table:NAME-->`` and ``<!--/f-table-->``; this script writes what is between them.
``tests/python/test_findings.py`` checks that every marked number is the findings file's, and
recomputes every section on held-out roads (another seed, fewer roads), failing when a stated
number and the fresh one differ by more than 4 combined standard errors (or, for an exact
figure, by more than 1e-6 relative).

Timings are not findings: they live in BENCHMARKS.md, with their commands and CPUs.
"""

from __future__ import annotations

import argparse
import contextlib
import datetime
import json
import math
import re
import sys
import warnings
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

import damperx
from damperx import linear, preview

ROOT = Path(__file__).resolve().parents[1]
FILE = ROOT / "docs" / "findings.json"
SPEED = 20.0
# The damped variant of the paper's car used wherever the paper's own car leaves the model's
# validity: passive dampers of 1500 N s/m at every corner and 100 N s/m of tyre damping.
DAMPED = dict(csf=1500.0, csr=1500.0, ct=100.0)


@dataclass
class Finding:
    """One stated number."""

    value: float
    se: float | None  # standard error of a Monte-Carlo estimate; None: exact
    unit: str
    fmt: str  # format spec of the value (and of its standard error)
    what: str
    recheck: bool = True  # False: an input of the section (e.g. found gains), not re-measured

    def text(self) -> str:
        """The number as the docs print it: ``value`` or ``value ± se``."""
        v = format(self.value, self.fmt)
        if self.se is None or (self.se == 0.0 and self.value == 0.0):  # exact, or 0 on every road
            return v
        # the error to one significant figure where the value's format would round it to 0
        se = format(self.se, self.fmt)
        return f"{v} ± {se if float(se) != 0.0 else format(self.se, '.1g')}"


@dataclass
class Section:
    name: str
    fn: Callable[..., dict[str, Finding]]
    setup: str  # what was run, in words
    n_roads: int  # 0: no random roads (exact figures)
    seed: int
    held_out_roads: int
    held_out_seed: int
    tables: dict[str, Callable[[dict[str, Finding]], str]]


SECTIONS: dict[str, Section] = {}


def section(name: str, setup: str, n_roads: int = 0, seed: int = 0, held_out: tuple[int, int] = (0, 0),
            tables: dict[str, Callable[[dict[str, Finding]], str]] | None = None):  # fmt: skip
    def register(fn: Callable[..., dict[str, Finding]]):
        SECTIONS[name] = Section(name, fn, setup, n_roads, seed, held_out[0], held_out[1],
                                 tables or {})  # fmt: skip
        return fn

    return register


# ------------------------------------------------------------------------------------------
# Estimators


def mean(x: Any, unit: str, fmt: str, what: str, scale: float = 1.0) -> Finding:
    """Mean over roads with its standard error."""
    x = np.asarray(x, float) * scale
    return Finding(float(x.mean()), float(x.std(ddof=1) / math.sqrt(x.size)), unit, fmt, what)


def rms(x: Any, unit: str, fmt: str, what: str) -> Finding:
    """``sqrt(mean(x^2))`` over roads, the ensemble counterpart of an exact stationary RMS,
    with the delta-method standard error ``se(mean(x^2)) / (2 sqrt(mean(x^2)))``."""
    x2 = np.asarray(x, float) ** 2
    m = x2.mean()
    return Finding(math.sqrt(m), float(x2.std(ddof=1) / math.sqrt(x2.size) / (2.0 * math.sqrt(m))), unit, fmt,
                   what)  # fmt: skip


def change(new: Any, base: Any, what: str, fmt: str = ".1f") -> Finding:
    """Paired relative change of the means, ``100 (mean(new) / mean(base) - 1)`` %, with the
    delta-method standard error of a ratio of paired means."""
    new, base = np.asarray(new, float), np.asarray(base, float)
    r = new.mean() / base.mean()
    se = (new - r * base).std(ddof=1) / math.sqrt(new.size) / base.mean()
    return Finding(100.0 * (r - 1.0), 100.0 * float(se), "%", fmt, what)


def exact(value: float, unit: str, fmt: str, what: str) -> Finding:
    return Finding(float(value), None, unit, fmt, what)


@contextlib.contextmanager
def _quiet() -> Any:
    """The paper's car leaves the linear model's validity on random roads (its tyres pull),
    which damperx warns about; the findings state the validity figures beside each number
    instead (the share of time a tyre pulls, the peak travel)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", damperx.ModelValidityWarning)
        yield


def _batch(car: Any, ctrl: Any, n_roads: int, seed: int, **kw: Any) -> Any:
    with _quiet():
        return damperx.batch(car, ctrl, kw.pop("road", damperx.ISO8608Road("C")), n_roads=n_roads,
                             seed=seed, speed=kw.pop("speed", SPEED), progress=False, **kw)  # fmt: skip


CORNERS = damperx.CORNERS


def _corners(m: Any, stem: str) -> np.ndarray:
    return np.column_stack([m[f"{stem}_{c}"].to_numpy() for c in CORNERS])


# ------------------------------------------------------------------------------------------
# The paper, reproduced (exact: single runs)

PAPER_MODES = (("heave", "m"), ("pitch", "rad"), ("roll", "rad"))


def _paper_table(f: dict[str, Finding]) -> str:
    lines = ["| road | quantity | PD | LMFC | LMFC/PD |", "|---|---|---:|---:|---:|"]
    for road in ("bump", "sine90"):
        for q, label in [(f"{s}_{m}", f"{s} {m} ({u})") for m, u in PAPER_MODES for s in ("peak", "rms")] + [
            ("peak_force", "peak actuator force (N)")
        ]:  # fmt: skip
            k = f"{road}.{q}"
            if f"{k}.PD" not in f:
                continue
            lines.append(f"| {road} | {label} | {f[k + '.PD'].text()} | {f[k + '.LMFC'].text()} | "
                         f"{f[k + '.ratio'].text()} |")  # fmt: skip
    return "\n".join(lines)


@section(
    "paper",
    "the paper's car (Table 1) with its Table 2 gains, 20 m/s, dt 1 ms, over a 5 cm bump "
    "(0.5 m ramps, 1 m top, 2 m ahead; 5 s) and a 5 cm, 20 m sine with the right track 90 "
    "degrees behind (10 s): damperx reproduce",
    tables={"paper": _paper_table},
)
def paper(n_roads: int, seed: int, stored: dict[str, Finding] | None = None) -> dict[str, Finding]:
    from damperx.reproduce import BUMP, SINE

    car = damperx.Vehicle()
    ctrls = {"PD": damperx.PD(kp=20.0, kd=5.0), "LMFC": damperx.LMFC()}
    out: dict[str, Finding] = {}
    for road_name, road, duration in (("bump", BUMP, 5.0), ("sine90", SINE, 10.0)):
        with _quiet():  # the validity figures are stated beside the table
            runs = {k: damperx.simulate(car, c, road, speed=SPEED, duration=duration, dt=1e-3)
                    for k, c in ctrls.items()}  # fmt: skip
        stats = {}
        for mode, unit in PAPER_MODES:
            for s, fn in (("peak", lambda v: np.max(np.abs(v))), ("rms", lambda v: np.sqrt(np.mean(v**2)))):
                vals = {k: float(fn(getattr(r, mode))) for k, r in runs.items()}
                if max(vals.values()) > 0.0:  # roll on a bump under both tracks is 0
                    stats[f"{s}_{mode}"] = (vals, unit)
        stats["peak_force"] = ({k: float(np.max(np.abs(r.forces))) for k, r in runs.items()}, "N")
        # validity: the share of the run the worst corner's linear tyre pulls (total load < 0)
        static = np.asarray(car.static_wheel_load)
        for k, r in runs.items():
            pulls = (np.asarray(r.tyre_load) + static < 0.0).mean(axis=0).max()
            out[f"{road_name}.liftoff.{k}"] = exact(100.0 * pulls, "%", ".0f",
                                                    f"share of the run a tyre pulls (worst corner), {k}")  # fmt: skip
        for q, (vals, unit) in stats.items():
            for k, v in vals.items():
                out[f"{road_name}.{q}.{k}"] = exact(v, unit, ".4g", f"{q} under {k}, {road_name}")
            out[f"{road_name}.{q}.ratio"] = exact(vals["LMFC"] / vals["PD"], "1", ".3f",
                                                  f"{q}: LMFC / PD, {road_name}")  # fmt: skip
    lmfc = damperx.LMFC()
    out["lmfc_pd_scale"] = exact(lmfc.km - lmfc.am * lmfc.kd / lmfc.kp, "1", ".2g",
                                 "with r = 0, LMFC is PD scaled by km - am kd / kp")  # fmt: skip
    # wheel-hop damping under each law (the paper's car has no passive dampers)
    for k, c in ctrls.items():
        m = linear.modes(car, c)
        hop = m[m["label"] == "wheel hop"]
        out[f"hop_zeta_min.{k}"] = exact(hop["zeta"].min(), "1", ".1g", f"least wheel-hop damping ratio, {k}")
        out[f"hop_zeta_max.{k}"] = exact(hop["zeta"].max(), "1", ".1g", f"largest wheel-hop damping ratio, {k}")
        out[f"hop_decay_max.{k}"] = exact(hop["decay_time_s"].max(), "s", ".3g",
                                          f"longest wheel-hop decay time 1/-Re(lambda), {k}")  # fmt: skip
        out[f"hop_freq.{k}"] = exact(hop["f_n_hz"].median(), "Hz", ".2g", f"wheel-hop frequency, {k}")
    # levelling: a 2 cm heave step demand under LMFC on a flat road
    with _quiet():
        run = damperx.simulate(car, lmfc, damperx.FlatRoad(), speed=SPEED, duration=20.0, dt=1e-3,
                               reference=damperx.Reference.step(0.5, heave=0.02))  # fmt: skip
    out["levelling_ratio"] = exact(run.heave[-1] / 0.02, "1", ".3f",
                                   "settled body heave / demanded 2 cm step, LMFC, 20 s")  # fmt: skip
    # forces scale with the road: a 10 cm sine
    big = damperx.SineRoad(amplitude=0.10, wavelength=20.0, phase_deg=90.0)
    with _quiet():
        r = damperx.simulate(car, lmfc, big, speed=SPEED, duration=10.0, dt=1e-3)
    out["sine10cm_peak_force"] = exact(np.max(np.abs(r.forces)), "N", ".3g",
                                       "LMFC peak actuator force on a 10 cm, 20 m sine")  # fmt: skip
    return out


# ------------------------------------------------------------------------------------------
# The paper's car on random roads: stationary statistics and validity


@section(
    "random",
    "the paper's car with Table 2 LMFC (and the damped car csf = csr = 1500 N s/m, ct = 100 "
    "N s/m), ISO 8608 class C, 20 m/s, 10 s after the default stationary start, dt 1 ms",
    n_roads=2000, seed=0, held_out=(400, 101),
)
def random_roads(n_roads: int, seed: int, stored: dict[str, Finding] | None = None) -> dict[str, Finding]:
    out: dict[str, Finding] = {}
    road = damperx.ISO8608Road("C")
    for name, car in (("paper", damperx.Vehicle()), ("damped", damperx.Vehicle(**DAMPED))):
        m = _batch(car, damperx.LMFC(), n_roads, seed).metrics
        out[f"{name}.seat_aw"] = mean(m["seat_aw"], "m/s^2", ".3f", f"mean seat a_w, {name} car")
        out[f"{name}.seat_aw_rms"] = rms(m["seat_aw"], "m/s^2", ".3f",
                                         f"RMS over roads of seat a_w (random_response's), {name} car")  # fmt: skip
        out[f"{name}.liftoff"] = mean(_corners(m, "liftoff_fraction").mean(axis=1), "%", ".1f",
                                      f"share of time a tyre pulls (mean of the corners), {name} car",
                                      scale=100.0)  # fmt: skip
        out[f"{name}.tyre_ratio"] = mean(_corners(m, "tyre_load_ratio").mean(axis=1), "1", ".2f",
                                         f"RMS dynamic tyre load / static load, {name} car")  # fmt: skip
        out[f"{name}.travel_rms"] = mean(_corners(m, "travel_rms").mean(axis=1), "mm", ".1f",
                                         f"RMS suspension travel, {name} car", scale=1e3)  # fmt: skip
        out[f"{name}.travel_peak"] = mean(_corners(m, "travel_peak").max(axis=1), "mm", ".0f",
                                          f"peak suspension travel per road, {name} car", scale=1e3)  # fmt: skip
        out[f"{name}.force_peak"] = mean(_corners(m, "force_peak").max(axis=1), "N", ".0f",
                                         f"peak actuator force per road, {name} car")  # fmt: skip
        rr = linear.random_response(car, damperx.LMFC(), road, SPEED)
        out[f"{name}.seat_aw_exact"] = exact(rr.weighted["seat_aw"], "m/s^2", ".3f",
                                             f"exact stationary seat a_w (random_response), {name} car")  # fmt: skip
    car = damperx.Vehicle()
    with warnings.catch_warnings():  # the rest start's transient is what this number shows
        warnings.simplefilter("ignore", damperx.NonStationaryWarning)
        rest = _batch(car, damperx.LMFC(), n_roads, seed, start="rest").metrics
    out["paper.seat_aw_rest"] = rms(rest["seat_aw"], "m/s^2", ".3f",
                                    "RMS over roads of seat a_w of 10 s after a rest start, paper car")  # fmt: skip
    pd_rr = linear.random_response(car, damperx.PD(), road, SPEED)
    out["paper.pd_tyre_load_exact"] = exact(pd_rr.rms["tyre_load_fl"], "N", ".3g",
                                            "exact stationary RMS dynamic tyre load fl under PD")  # fmt: skip
    out["paper.static_load_fl"] = exact(car.static_wheel_load[0], "N", ".0f", "static wheel load fl")
    return out


# ------------------------------------------------------------------------------------------
# Your own controller: LQG on to_control's plant, and the wheelbase preview


def _load_example(name: str) -> Any:
    import importlib.util

    spec = importlib.util.spec_from_file_location(name, ROOT / "examples" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    assert spec.loader is not None
    spec.loader.exec_module(mod)
    return mod


LQG_COLUMNS = (("seat_aw", "seat a_w (m/s^2)", "m/s^2", ".3f", 1.0),
               ("force_rms", "force RMS, mean of corners (N)", "N", ".0f", 1.0),
               ("travel_rms_rl", "rear travel RMS (mm)", "mm", ".1f", 1e3))  # fmt: skip


def _lqg_table(f: dict[str, Finding]) -> str:
    lines = ["| controller | " + " | ".join(c[1] for c in LQG_COLUMNS) + " |",
             "|---|" + "---:|" * len(LQG_COLUMNS)]  # fmt: skip
    for k in ("PD", "LMFC", "LQG"):
        lines.append(f"| {k} | " + " | ".join(f[f"{k}.{c[0]}"].text() for c in LQG_COLUMNS) + " |")
    return "\n".join(lines)


@section(
    "lqg",
    "examples/lqg_vs_lmfc.py: an order-14 LQG designed with python-control on "
    "linear.to_control's plant, with PD and LMFC, the paper's car, class C, 20 m/s, 10 s",
    n_roads=1000, seed=2026, held_out=(200, 102), tables={"lqg": _lqg_table},
)
def lqg(n_roads: int, seed: int, stored: dict[str, Finding] | None = None) -> dict[str, Finding]:
    car = damperx.Vehicle()
    ctrls = {"PD": damperx.PD(), "LMFC": damperx.LMFC(), "LQG": _load_example("lqg_vs_lmfc").lqg(car)}
    out: dict[str, Finding] = {}
    for k, c in ctrls.items():
        m = _batch(car, c, n_roads, seed).metrics
        vals = {"seat_aw": m["seat_aw"], "force_rms": _corners(m, "force_rms").mean(axis=1),
                "travel_rms_rl": m["travel_rms_rl"]}  # fmt: skip
        for col, label, unit, fmt, scale in LQG_COLUMNS:
            out[f"{k}.{col}"] = mean(vals[col], unit, fmt, f"{label}, {k}", scale=scale)
        if k == "LQG":
            out["LQG.liftoff"] = mean(_corners(m, "liftoff_fraction").mean(axis=1), "%", ".2f",
                                      "share of time a tyre pulls, LQG", scale=100.0)  # fmt: skip
    return out


PREVIEW_COLUMNS = (("seat_aw", "seat a_w (m/s^2)", ".4f", 1.0), ("pitch_aw", "pitch a_w (rad/s^2)", ".4f", 1.0),
                   ("pitch_rms", "pitch RMS (mrad)", ".2f", 1e3),
                   ("travel_rms_rl", "rear travel RMS (mm)", ".1f", 1e3),
                   ("force_rms_rl", "rear force RMS (N)", ".0f", 1.0))  # fmt: skip
PREVIEW_UNITS = {"seat_aw": "m/s^2", "pitch_aw": "rad/s^2", "pitch_rms": "mrad", "travel_rms_rl": "mm",
                 "force_rms_rl": "N"}  # fmt: skip
PREVIEW_SPEEDS = (10, 20, 30)


def _preview_table(f: dict[str, Finding]) -> str:
    lines = ["| speed | " + " | ".join(c[1] for c in PREVIEW_COLUMNS) + " |",
             "|---|" + "---|" * len(PREVIEW_COLUMNS)]  # fmt: skip
    for v in PREVIEW_SPEEDS:
        cells = [f"{f[f'{v}.{c}.LMFC'].text()} -> {f[f'{v}.{c}.preview'].text()} "
                 f"({f[f'{v}.{c}.change'].text()} %)" for c, *_ in PREVIEW_COLUMNS]  # fmt: skip
        lines.append(f"| {v} m/s | " + " | ".join(cells) + " |")
    return "\n".join(lines)


@section(
    "preview",
    "examples/preview_finding.py: Table 2 LMFC alone and with preview.rear_feedforward, the "
    "paper's car, class C, 10 s after the stationary start, at 10, 20 and 30 m/s",
    n_roads=500, seed=2026, held_out=(150, 103), tables={"preview": _preview_table},
)
def preview_finding(n_roads: int, seed: int, stored: dict[str, Finding] | None = None) -> dict[str, Finding]:
    car = damperx.Vehicle()
    out: dict[str, Finding] = {}
    for v in PREVIEW_SPEEDS:
        base = _batch(car, damperx.LMFC(), n_roads, seed, speed=float(v)).metrics
        prev = _batch(car, preview.rear_feedforward(car, damperx.LMFC(), float(v)), n_roads, seed,
                      speed=float(v)).metrics  # fmt: skip
        for c, label, fmt, scale in PREVIEW_COLUMNS:
            out[f"{v}.{c}.LMFC"] = mean(base[c], PREVIEW_UNITS[c], fmt, f"{label}, LMFC, {v} m/s", scale)
            out[f"{v}.{c}.preview"] = mean(prev[c], PREVIEW_UNITS[c], fmt, f"{label}, + preview, {v} m/s",
                                           scale)  # fmt: skip
            out[f"{v}.{c}.change"] = change(prev[c], base[c], f"{label}: preview's paired change, {v} m/s")
    return out


# ------------------------------------------------------------------------------------------
# Gain optimisation


OPT_TRAIN = dict(n_roads=32, seed=0)


def _optimum(car: Any, max_force: float, max_travel: float | None) -> dict[str, float]:
    with _quiet():
        res = damperx.optimize(car, damperx.ISO8608Road("C"), "lmfc", max_force=max_force,
                               max_travel=max_travel, **OPT_TRAIN)  # fmt: skip
    return {k: float(v) for k, v in res.gains.items()}


# Each case: the car's fields, the force limit on the worst of the 32 training roads (N) and
# the travel limit (m, None: none).
OPT_CASES = {
    "paper_1000": ({}, 1000.0, None),
    "paper_2000": ({}, 2000.0, None),
    "damped_1000": (DAMPED, 1000.0, 0.1),
}
PAPER_GAINS = {"kp": 20.0, "kd": 5.0, "am": -80.0, "km": -17.1}


def _lmfc(g: dict[str, float]) -> Any:
    return damperx.LMFC(kp=g["kp"], kd=g["kd"], am=g["am"], bm=-g["am"], km=g["km"])


def _opt_table(f: dict[str, Finding]) -> str:
    lines = ["| car, force limit | gains | kp, kd, am, km | seat a_w (m/s^2) | change | peak force (N) | "
             "peak travel (mm) |", "|---|---|---|---:|---:|---:|---:|"]  # fmt: skip
    for case in OPT_CASES:
        for which in ("paper", "optimum"):
            k = f"{case}.{which}"
            gains = ", ".join(f[f"{k}.{g}"].text() for g in PAPER_GAINS)
            ch = "" if which == "paper" else f[f"{case}.change"].text() + " %"
            car, limit = case.split("_")
            lines.append(f"| {car} car, {limit} N | {'Table 2' if which == 'paper' else which} | {gains} | "
                         f"{f[k + '.seat_aw'].text()} | {ch} "
                         f"| {f[k + '.force_peak'].text()} | {f[k + '.travel_peak'].text()} |")  # fmt: skip
    return "\n".join(lines)


@section(
    "optimisation",
    "damperx.optimize(car, ISO8608Road('C'), 'lmfc', n_roads=32, seed=0, max_force=...) "
    "(Nelder-Mead on kp, kd, am, km with bm = -am; the force limit on the worst training "
    "road), the paper's and the optimum gains then evaluated on other roads: class C, 20 m/s, "
    "10 s after the stationary start",
    n_roads=1000, seed=1, held_out=(300, 104), tables={"optimisation": _opt_table},
)
def optimisation(n_roads: int, seed: int, stored: dict[str, Finding] | None = None) -> dict[str, Finding]:
    out: dict[str, Finding] = {}
    for case, (fields, max_force, max_travel) in OPT_CASES.items():
        car = damperx.Vehicle(**fields)
        if stored is None:
            best = _optimum(car, max_force, max_travel)
        else:  # a held-out check evaluates the stated optimum; it does not search again
            head = f"{case}.optimum."
            best = {k[len(head):]: f.value for k, f in stored.items() if k.startswith(head) and not f.recheck}
        metrics = {}
        for which, g in (("paper", PAPER_GAINS), ("optimum", best)):
            for name, v in g.items():
                out[f"{case}.{which}.{name}"] = Finding(v, None, "", ".4g", f"{name}, {which}, {case}",
                                                        recheck=False)  # fmt: skip
            m = _batch(car, _lmfc(g), n_roads, seed).metrics
            metrics[which] = m
            k = f"{case}.{which}"
            out[k + ".seat_aw"] = mean(m["seat_aw"], "m/s^2", ".3f", f"mean seat a_w, {which}, {case}")
            out[k + ".force_peak"] = mean(_corners(m, "force_peak").max(axis=1), "N", ".0f",
                                          f"mean per-road peak force, {which}, {case}")  # fmt: skip
            out[k + ".travel_peak"] = mean(_corners(m, "travel_peak").max(axis=1), "mm", ".0f",
                                           f"mean per-road peak travel, {which}, {case}", scale=1e3)  # fmt: skip
        out[f"{case}.change"] = change(metrics["optimum"]["seat_aw"], metrics["paper"]["seat_aw"],
                                       f"seat a_w: optimum against the paper's gains, {case}")  # fmt: skip
    return out


# ------------------------------------------------------------------------------------------
# Semi-active dampers on a realistic car (examples/semi_active.py)


def _semi_table(f: dict[str, Finding]) -> str:
    cols = _load_example("semi_active").COLUMNS
    lines = ["| set-up | " + " | ".join(cols) + " |", "|---|" + "---:|" * len(cols)]
    for name in SEMI_SETUPS:
        lines.append(f"| {name} | " + " | ".join(f[f"{name}.{c}"].text() for c in cols) + " |")
    return "\n".join(lines)


SEMI_SETUPS = ("passive", "skyhook (semi-active)", "LMFC (semi-active)", "LMFC (ideal)",
               "LMFC (1050 N)")  # fmt: skip
SEMI_FORMATS = {"seat a_w (m/s^2)": (".3f", "m/s^2"), "pitch a_w (rad/s^2)": (".3f", "rad/s^2"),
                "tyre-load ratio": (".3f", "1"), "travel RMS (mm)": (".1f", "mm"),
                "bump-stop (%)": (".2f", "%"), "clip (%)": (".1f", "%"),
                "dissipated (W)": (".0f", "W"), "actuator power (W)": (".0f", "W")}  # fmt: skip


@section(
    "semi_active",
    "examples/semi_active.py: Vehicle.sedan() passive; and without its dampers, a clipped "
    "skyhook and Table 2 LMFC on a semi-active damper (0.3-4 kN s/m, 15 ms), LMFC on an ideal "
    "and on a 1050 N actuator; class C, 20 m/s, 10 s after a 6 s warm-up from the stationary "
    "start",
    n_roads=1000, seed=2025, held_out=(200, 106), tables={"semi_active": _semi_table},
)
def semi_active(n_roads: int, seed: int, stored: dict[str, Finding] | None = None) -> dict[str, Finding]:
    ex = _load_example("semi_active")
    cmp = ex.run(n_roads, seed)
    out: dict[str, Finding] = {}
    vals = {name: ex.per_road(cmp.metrics[name]) for name in SEMI_SETUPS}
    for name in SEMI_SETUPS:
        for col in ex.COLUMNS:
            fmt, unit = SEMI_FORMATS[col]
            out[f"{name}.{col}"] = mean(vals[name][col], unit, fmt, f"{col}, {name}")
    aw = {name: vals[name]["seat a_w (m/s^2)"] for name in SEMI_SETUPS}
    for name, slug in zip(SEMI_SETUPS[1:], ("skyhook_semi", "lmfc_semi", "lmfc_ideal", "lmfc_1050")):
        out[f"{slug}_change"] = change(aw[name], aw["passive"], f"seat a_w against passive, {name}")
    out["lmfc_semi_vs_ideal"] = change(aw["LMFC (semi-active)"], aw["LMFC (ideal)"],
                                       "seat a_w: LMFC on the semi-active damper against LMFC "
                                       "on the ideal actuator")  # fmt: skip
    m = cmp.metrics["LMFC (ideal)"]
    out["ideal_tyre_pull"] = mean(ex.corner_mean(m, "liftoff_fraction"), "%", ".1f",
                                  "share of time a wheel is in the air, LMFC (ideal)", scale=100.0)  # fmt: skip
    return out


# ------------------------------------------------------------------------------------------
# The guide's measured figures


@section(
    "guide",
    "the International Roughness Index (roads.iri) of generated ISO 8608 class C roads "
    "(waviness 2), 400 m of the left track of each, as a batch records it at 20 m/s",
    n_roads=200, seed=4, held_out=(100, 105),
)
def guide(n_roads: int, seed: int, stored: dict[str, Finding] | None = None) -> dict[str, Finding]:
    # the road does not depend on the car: a damped one that starts stationary records it
    b = _batch(damperx.Vehicle(**DAMPED), damperx.PD(), n_roads, seed, duration=20.0, record=["road"])
    keep = b.t_record >= b.meta["warmup"]
    x = SPEED * b.t_record[keep]
    iri = [damperx.roads.iri(x, b.traces["road"][i, keep, 0]) for i in range(n_roads)]
    return {"iri_class_c": mean(iri, "m/km", ".2f", "IRI of a class C road")}


# ------------------------------------------------------------------------------------------
# The file and the docs


INLINE = re.compile(r"<!--f:([\w.]+)-->(.*?)<!--/f-->", re.S)
TABLE = re.compile(r"(<!--f-table:(\w+)-->\n)(.*?)(<!--/f-table-->)", re.S)


def docs() -> list[Path]:
    """The documents that state findings: the README and every page under docs/."""
    return [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def compute(name: str, n_roads: int | None = None, seed: int | None = None,
            stored: dict[str, Finding] | None = None) -> dict[str, Finding]:  # fmt: skip
    s = SECTIONS[name]
    return s.fn(s.n_roads if n_roads is None else n_roads, s.seed if seed is None else seed, stored)


def save(results: dict[str, dict[str, Finding]], path: Path = FILE) -> None:
    doc = {
        "damperx": damperx.__version__,
        "generated": datetime.date.today().isoformat(),
        "command": "python scripts/findings.py",
        "sections": {
            name: {
                "setup": SECTIONS[name].setup,
                "n_roads": SECTIONS[name].n_roads,
                "seed": SECTIONS[name].seed,
                "held_out": {"n_roads": SECTIONS[name].held_out_roads, "seed": SECTIONS[name].held_out_seed},
                "findings": {k: asdict(f) for k, f in found.items()},
            }
            for name, found in results.items()
        },
    }
    path.write_text(json.dumps(doc, indent=1, ensure_ascii=False) + "\n")


def load(path: Path = FILE) -> dict[str, dict[str, Finding]]:
    doc = json.loads(path.read_text())
    return {name: {k: Finding(**f) for k, f in sec["findings"].items()} for name, sec in doc["sections"].items()}


def render(text: str, results: dict[str, dict[str, Finding]], where: str = "") -> str:
    """``text`` with every marked number and table written from ``results``."""

    def inline(m: re.Match) -> str:
        sec, _, key = m.group(1).partition(".")
        if key == "roads" and sec in SECTIONS:  # the roads a section's numbers were measured on
            return f"<!--f:{m.group(1)}-->{SECTIONS[sec].n_roads} roads, seed {SECTIONS[sec].seed}<!--/f-->"
        try:
            f = results[sec][key]
        except KeyError:
            raise KeyError(f"{where}: no finding {m.group(1)!r} in {FILE.name}") from None
        return f"<!--f:{m.group(1)}-->{f.text()}<!--/f-->"

    def table(m: re.Match) -> str:
        name = m.group(2)
        sec = next((s for s in SECTIONS.values() if name in s.tables), None)
        if sec is None:
            raise KeyError(f"{where}: no findings table {name!r}")
        return m.group(1) + sec.tables[name](results[sec.name]) + "\n" + m.group(4)

    return TABLE.sub(table, INLINE.sub(inline, text))


def stale(results: dict[str, dict[str, Finding]]) -> list[str]:
    """The documents whose marked numbers differ from ``results``."""
    return [str(p.relative_to(ROOT)) for p in docs() if render(p.read_text(), results, p.name) != p.read_text()]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--render", action="store_true", help="re-render the docs from the findings file")
    ap.add_argument("--check", action="store_true", help="exit 1 if a document is stale")
    ap.add_argument("--only", nargs="*", help="compute only these sections (others kept from the file)")
    a = ap.parse_args(argv)
    if a.check:
        bad = stale(load())
        for p in bad:
            print(f"{p}: stale; run python scripts/findings.py --render")
        return 1 if bad else 0
    if not a.render:
        results = load() if FILE.exists() else {}
        for name in a.only or SECTIONS:
            print(f"computing {name} ...", file=sys.stderr, flush=True)
            results[name] = compute(name)
            save({k: results[k] for k in SECTIONS if k in results})  # each section as it ends
    results = load()
    for p in docs():
        new = render(p.read_text(), results, p.name)
        if new != p.read_text():
            p.write_text(new)
            print(f"updated {p.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
