"""Parameter studies: :class:`Study` (a base scenario plus axes) and :func:`sweep`.

A study is parsed from a TOML file or a dict of the same shape::

    [vehicle]
    ms = [1200.0, 1500.0, 1800.0]      # a list is an axis, a scalar is fixed
    [controller]
    type = "lmfc"                      # passive | pd | lmfc | skyhook
    km = [-17.1, -10.0]
    c_sky = 2000.0                     # skyhook's rate (ignored by the other types)
    [road]
    type = "iso8608"                   # iso8608 | sine | bump | flat | profile
    class = "C"                        # also waviness, n_min, n_max, coherence, length (m)
    [run]
    speed = [15.0, 20.0, 25.0]
    duration = 10.0
    n_roads = 500
    seed = 7
    [actuator]                         # optional; absent = the paper's ideal actuator
    saturation = [1050.0, 2000.0]      # N; inf = unlimited (also bandwidth, rate_limit)
    bandwidth = 20.0                   # Hz, first-order force lag
    rate_limit = 5e4                   # N/s
    [sensor_noise]                     # optional RMS (heave, heave_rate, pitch, pitch_rate,
    heave = 1e-3                       # roll, roll_rate) and bandwidth (Hz, default 50)

A ``profile`` road reads ``file``, a CSV of x, left, right in metres (one header line
allowed), or an ASAM OpenCRG file (``.crg``), whose wheel tracks are taken at ``offset`` (m,
default 0) -+ half the point's vehicle track (``damperx.ProfileRoad.from_crg``); the file is
relative to the TOML file, or to the working directory for a dict. The study's hash covers
the file's contents, and workers receive the arrays, not the path.

Points differing only in a field their controller type ignores (``km`` of a skyhook point,
``c_sky`` of an LMFC point) are one point. A point's actuator is ``damperx.Actuator`` of the
``[actuator]`` keys (an ``inf`` value is that limit's ``None``), its noise
``damperx.SensorNoise`` of the ``[sensor_noise]`` keys (missing RMS values 0, a missing
``bandwidth`` its default); all-unlimited or all-zero RMS is the ideal case, ``actuator=None`` / ``sensor_noise=None`` in ``damperx.batch``.

``[vehicle]`` also takes the physical limits of ``damperx.Vehicle``: ``tyre = "unilateral"``,
``travel_limit`` (m each way; ``inf`` is none, the default) and ``bump_stop_stiffness`` (N/m);
they become result columns only when the study sets them.

A table ``{ min = 1200.0, max = 1800.0 }`` (``log = true`` for a log-uniform draw) is a
sampled range: ``[sample] n = 100, seed = 0, method = "random" | "lhs" | "sobol" | "halton"``
draws ``n`` joint samples of every range, and they form one more axis of the product:
``random`` is numpy's ``default_rng(seed).random``, the others are ``scipy.stats.qmc``'s
``LatinHypercube``, scrambled ``Sobol`` (best with n a power of 2) and scrambled ``Halton``,
seeded by ``default_rng(seed)``. The sampler and, for the qmc ones, scipy's version are part of
the study's hash (:attr:`Study.sampler`), so a store is never resumed with other points.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import tomllib
from collections.abc import Iterator, Mapping, Sequence
from concurrent.futures import Executor, ThreadPoolExecutor
from typing import Any

import numpy as np

from . import _native
from .controllers import LMFC, PD, Passive, Skyhook
from .errors import DamperxError, ParameterError, StepSizeError, UnstableDesignError
from .roads import BumpRoad, FlatRoad, ISO8608Road, ProfileRoad, SineRoad

__all__ = ["Study", "SweepResult", "sweep", "read_study"]

_FLOAT, _INT, _STR, _BOOL = "float", "int", "str", "bool"
#: Most points a study may have: each point is a Python object set and a batch call group,
#: so beyond this the plan alone would take minutes and gigabytes before any simulation.
MAX_POINTS = 1_000_000
#: A real number that may also be +inf (an actuator limit: inf means none).
_LIMIT = "limit"

_VEHICLE_KEYS = {
    "ms": _FLOAT, "mu": _FLOAT, "ksf": _FLOAT, "ksr": _FLOAT, "kt": _FLOAT, "ixx": _FLOAT,
    "iyy": _FLOAT, "a": _FLOAT, "b": _FLOAT, "track": _FLOAT, "csf": _FLOAT, "csr": _FLOAT,
    "ct": _FLOAT, "tyre": _STR, "travel_limit": _LIMIT, "bump_stop_stiffness": _FLOAT,
}  # fmt: skip
#: Vehicle fields of the physical limits: left out of a section (so of the study's hash and
#: its result columns) when at their defaults; ``travel_limit = inf`` is no limit (None).
_LIMIT_DEFAULTS = {"tyre": "linear", "travel_limit": math.inf,
                   "bump_stop_stiffness": _native.DEFAULT_BUMP_STOP_STIFFNESS}  # fmt: skip
_CONTROLLER_TYPES: dict[str, tuple[str, ...]] = {
    "passive": (),
    "pd": ("kp", "kd"),
    "lmfc": ("kp", "kd", "am", "bm", "km"),
    "skyhook": ("c_sky",),
}
#: Controller fields in the order of their result columns.
_CONTROLLER_FIELDS = ("kp", "kd", "am", "bm", "km", "c_sky")
#: Optional hardware sections: [actuator] -> damperx.Actuator, [sensor_noise] -> SensorNoise.
_ACTUATOR_KEYS = {"saturation": _LIMIT, "bandwidth": _LIMIT, "rate_limit": _LIMIT}
_NOISE_KEYS = dict.fromkeys(
    ("heave", "heave_rate", "pitch", "pitch_rate", "roll", "roll_rate", "bandwidth"), _FLOAT
)
_HARDWARE = {"actuator": _ACTUATOR_KEYS, "sensor_noise": _NOISE_KEYS}
#: Result columns of the hardware fields ("heave" alone would read as a motion metric).
_HARDWARE_COLUMN = {("sensor_noise", k): f"noise_{k}" for k in _NOISE_KEYS}
_ROAD_TYPES: dict[str, dict[str, str]] = {
    "iso8608": {
        "class": _STR, "waviness": _FLOAT, "n_min": _FLOAT, "n_max": _FLOAT,
        "coherence": _STR, "track_width": _FLOAT, "length": _FLOAT,
    },
    "sine": {"amplitude": _FLOAT, "wavelength": _FLOAT, "phase_deg": _FLOAT},
    "bump": {
        "height": _FLOAT, "ramp": _FLOAT, "top": _FLOAT, "start": _FLOAT,
        "left": _BOOL, "right": _BOOL,
    },
    "flat": {},
    "profile": {"file": _STR, "outside": _STR, "offset": _FLOAT},
}  # fmt: skip
#: [run] keys that may be axes.
_RUN_AXES = {
    "speed": _FLOAT, "duration": _FLOAT, "dt": _FLOAT, "warmup": _FLOAT,
    "seat_x": _FLOAT, "seat_y": _FLOAT,
}  # fmt: skip
#: [run] keys that must be scalars.
_RUN_SCALARS = {
    "n_roads": _INT, "seed": _INT, "common_random_numbers": _BOOL, "chunk_roads": _INT,
}  # fmt: skip
_SAMPLE_KEYS = {"n": _INT, "seed": _INT, "method": _STR}
_SECTIONS = ("vehicle", "controller", "road", "run", "sample", "actuator", "sensor_noise")
#: Sections whose keys are point parameters (and may be axes or ranges).
_PARAM_SECTIONS = ("vehicle", "controller", "road", "run", "actuator", "sensor_noise")
_RUN_DEFAULTS = {"speed": 20.0, "duration": 10.0, "dt": 1e-3, "seed": 0,
                 "common_random_numbers": True}  # fmt: skip

#: Parameter columns of a road's fields in the results (``class`` is a Python keyword).
_ROAD_COLUMN = {"class": "road_class", "file": "profile_file", "outside": "profile_outside",
                "offset": "profile_offset"}  # fmt: skip
#: The class of each controller and road type (keys as in _CONTROLLER_TYPES, _ROAD_TYPES).
_CONTROLLER_CLASS = {"passive": Passive, "pd": PD, "lmfc": LMFC, "skyhook": Skyhook}
_ROAD_CLASS = {"iso8608": ISO8608Road, "sine": SineRoad, "bump": BumpRoad, "flat": FlatRoad,
               "profile": ProfileRoad}  # fmt: skip


#: A commented example study (``damperx sweep --example``; the README shows the same text).
EXAMPLE_STUDY = """\
# damperx study: a base scenario plus axes. A list is an axis, a scalar is fixed, and
# { min = .., max = .., log = false } is a range sampled [sample] n times.
[vehicle]                # damperx.Vehicle fields, SI (ms kg, ksf N/m, ...)
ms = [1200.0, 1500.0, 1800.0]
[controller]
type = "lmfc"            # passive | pd | lmfc | skyhook (c_sky) ; bm defaults to -am
km = [-17.1, -10.0]
[road]
type = "iso8608"         # iso8608 | sine | bump | flat | profile (file = "road.csv" or .crg)
class = "C"
[run]
speed = [15.0, 20.0, 25.0]   # m/s
duration = 10.0          # s measured per road, after the warm-up
dt = 1e-3                # s
n_roads = 20             # roads per point (the same roads for every point)
seed = 7
[actuator]               # optional, absent = the paper's ideal actuator
saturation = [1050.0, inf]   # N (inf: no limit); also bandwidth (Hz), rate_limit (N/s)
[sensor_noise]           # optional RMS of the measured body states
heave_rate = 0.02        # m/s; also heave, pitch, pitch_rate, roll, roll_rate, bandwidth (Hz)
"""


def config_help() -> str:
    """Every section of a study TOML with its keys and units (``damperx sweep --help``)."""
    import textwrap

    from .units import metric_unit

    def keys(sec: str, d: Mapping[str, str]) -> str:
        out = []
        for k, kind in d.items():
            col = _ROAD_COLUMN.get(k, k) if sec == "road" else _HARDWARE_COLUMN.get((sec, k), k)
            try:
                unit = metric_unit(col)
            except KeyError:
                unit = ""
            if kind in (_STR, _BOOL, _INT) or unit in ("", "1"):
                unit = {"limit": "", _STR: "text", _BOOL: "true/false", _INT: "integer"}.get(
                    kind, unit)  # fmt: skip
            out.append(f"{k} ({unit}{', inf: none' if kind == _LIMIT else ''})" if unit else k)
        return ", ".join(out)

    rows = [("[vehicle]", keys("vehicle", _VEHICLE_KEYS)),
            ("[controller]", "type = " + " | ".join(_CONTROLLER_TYPES) + "; bm defaults to -am")]
    for kind, fields in _CONTROLLER_TYPES.items():
        if fields:
            rows.append(("", f"{kind}: " + keys("controller", dict.fromkeys(fields, _FLOAT))))
    rows.append(("[road]", "type = " + " | ".join(_ROAD_TYPES)))
    for kind, fields in _ROAD_TYPES.items():
        if fields:
            rows.append(("", f"{kind}: {keys('road', fields)}"))
    rows += [("[run]", keys("run", _RUN_AXES)),
             ("", "single values: " + keys("run", _RUN_SCALARS) + "; n_roads is required"),
             ("[actuator]", "optional: " + keys("actuator", _ACTUATOR_KEYS)),
             ("[sensor_noise]", "optional standard deviations: " + keys("sensor_noise",
                                                                          _NOISE_KEYS)),
             ("[sample]", keys("sample", _SAMPLE_KEYS) + "; method = " + " | ".join(SAMPLERS))]
    lines = ["study TOML: a list is an axis, a scalar is fixed, { min = .., max = .., "
             "log = false } a range sampled [sample] n times", ""]  # fmt: skip
    for head, text in rows:
        lines += textwrap.wrap(text, 96, initial_indent=f"  {head:<16}",
                               subsequent_indent=" " * 20)  # fmt: skip
    lines += ["", "damperx sweep --example prints a commented study."]
    return "\n".join(lines)


def _err(key: str, msg: str, cls: type[ParameterError] = ParameterError) -> ParameterError:
    err = cls(f"{key}: {msg}")
    err.parameter = key
    return err


def _typed(key: str, value: Any, kind: str) -> Any:
    """``value`` checked against ``kind`` (ints are accepted for floats)."""
    if kind in (_FLOAT, _LIMIT):
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
            raise _err(key, f"{value!r} is invalid: expected a real number")
        value = float(value)
        if kind == _LIMIT and value == math.inf:
            return value
        if not math.isfinite(value):
            extra = " (or inf for no limit)" if kind == _LIMIT else ""
            raise _err(key, f"{value!r} is invalid: expected a finite number{extra}")
        return value
    if kind == _INT:
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
            raise _err(key, f"{value!r} is invalid: expected an integer")
        return int(value)
    if kind == _STR:
        if not isinstance(value, str):
            raise _err(key, f"{value!r} is invalid: expected a string")
        return value
    if not isinstance(value, (bool, np.bool_)):
        raise _err(key, f"{value!r} is invalid: expected true or false")
    return bool(value)


def _spec(key: str, value: Any, kind: str, axis_ok: bool = True) -> Any:
    """Normalise a config value: a scalar, a list (axis) or a range table."""
    if isinstance(value, Mapping):
        if not axis_ok:
            raise _err(key, "must be a single value, not a range")
        if kind not in (_FLOAT, _LIMIT):
            raise _err(key, "only real-valued keys can be sampled from a range")
        unknown = set(value) - {"min", "max", "log"}
        if unknown:
            raise _err(f"{key}.{sorted(unknown)[0]}", "unknown key in a range (min, max, log)")
        if "min" not in value or "max" not in value:
            raise _err(key, "a range needs both min and max")
        lo = _typed(f"{key}.min", value["min"], _FLOAT)
        hi = _typed(f"{key}.max", value["max"], _FLOAT)
        log = _typed(f"{key}.log", value.get("log", False), _BOOL)
        if not lo < hi:
            raise _err(key, f"range min = {lo} must be below max = {hi}")
        if log and lo <= 0:
            raise _err(key, "a log range needs min > 0")
        return {"min": lo, "max": hi, "log": log}
    if isinstance(value, (list, tuple, np.ndarray)):
        if not axis_ok:
            raise _err(key, "must be a single value, not a list")
        if len(value) == 0:
            raise _err(key, "an axis needs at least one value")
        items = [_typed(f"{key}[{i}]", v, kind) for i, v in enumerate(value)]
        if len(set(items)) != len(items):
            raise _err(key, f"the axis {items} repeats a value")
        return items
    return _typed(key, value, kind)


def _options(spec: Any) -> list[Any]:
    return list(spec) if isinstance(spec, list) else [spec]


def _section_from_object(name: str, obj: Any) -> dict[str, Any]:
    """A TOML-shaped section from a damperx object (Vehicle, controller, road)."""
    from .hardware import Actuator, SensorNoise
    from .vehicle import Vehicle

    if obj is None and name in _HARDWARE:
        return {}
    if isinstance(obj, Vehicle):
        out = dataclasses.asdict(obj)
        if out["travel_limit"] is None:
            out["travel_limit"] = math.inf
        return {k: v for k, v in out.items() if _LIMIT_DEFAULTS.get(k, None) != v}
    kinds = {cls: kind for kind, cls in _CONTROLLER_CLASS.items()}
    if type(obj) in kinds:
        kind = kinds[type(obj)]
        return {"type": kind, **{k: getattr(obj, k) for k in _CONTROLLER_TYPES[kind]}}
    # hardware objects give the keys the TOML form would (unset limits, zero noise left out)
    if isinstance(obj, Actuator) and name == "actuator":
        return {k: v for k, v in dataclasses.asdict(obj).items() if v is not None}
    if isinstance(obj, SensorNoise) and name == "sensor_noise":
        default = SensorNoise.bandwidth
        return {k: v for k, v in dataclasses.asdict(obj).items()
                if v != (default if k == "bandwidth" else 0.0)}  # fmt: skip
    if isinstance(obj, ISO8608Road):
        out = {"type": "iso8608", "class": obj.road_class, "waviness": obj.waviness,
               "n_min": obj.n_min, "n_max": obj.n_max, "coherence": obj.coherence,
               "length": obj.length}  # fmt: skip
        if obj.track_width is not None:
            out["track_width"] = obj.track_width
        return out
    if isinstance(obj, SineRoad):
        return {"type": "sine", **dataclasses.asdict(obj)}
    if isinstance(obj, BumpRoad):
        return {"type": "bump", **dataclasses.asdict(obj)}
    if isinstance(obj, FlatRoad):
        return {"type": "flat"}
    if isinstance(obj, ProfileRoad):
        raise _err(name, "a ProfileRoad object cannot be part of a study: save it as CSV "
                         "(x, left, right) and give {type = 'profile', file = ...}")  # fmt: skip
    raise _err(name, f"{type(obj).__name__} cannot be part of a study")


def _normalise(raw: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    """Check every key, type and shape of a study config; fill the defaults that matter."""
    if not isinstance(raw, Mapping):
        raise _err("config", "a study is a table of sections")
    unknown = set(raw) - set(_SECTIONS) - {"optimize"}
    if unknown:
        raise _err(sorted(unknown)[0], f"unknown section (expected {', '.join(_SECTIONS)})")
    cfg: dict[str, dict[str, Any]] = {}
    for name in _SECTIONS:
        sec = raw.get(name, {})
        if not isinstance(sec, Mapping):
            sec = _section_from_object(name, sec)
        cfg[name] = dict(sec)

    out: dict[str, dict[str, Any]] = {s: {} for s in _SECTIONS}
    for key, value in cfg["vehicle"].items():
        if key not in _VEHICLE_KEYS:
            raise _err(f"vehicle.{key}", f"unknown key (expected one of {sorted(_VEHICLE_KEYS)})")
        out["vehicle"][key] = _spec(f"vehicle.{key}", value, _VEHICLE_KEYS[key])

    for sec, types, default, label in (
        ("controller", {k: dict.fromkeys(v, _FLOAT) for k, v in _CONTROLLER_TYPES.items()},
         "lmfc", "controller"),
        ("road", _ROAD_TYPES, "iso8608", "road"),
    ):  # fmt: skip
        kinds = _spec(f"{sec}.type", cfg[sec].get("type", default), _STR)
        for k in _options(kinds):
            if k not in types:
                raise _err(f"{sec}.type", f"{k!r} is not a {label} type ({', '.join(types)})")
        out[sec]["type"] = kinds
        allowed: dict[str, str] = {}
        for k in _options(kinds):
            allowed.update(types[k])
        for key, value in cfg[sec].items():
            if key == "type":
                continue
            if key not in allowed:
                raise _err(
                    f"{sec}.{key}",
                    f"unknown key for {sec} type {kinds!r} (expected one of {sorted(allowed)})",
                )
            out[sec][key] = _spec(f"{sec}.{key}", value, allowed[key])

    run = cfg["run"]
    for key, value in run.items():
        if key in _RUN_AXES:
            out["run"][key] = _spec(f"run.{key}", value, _RUN_AXES[key])
        elif key in _RUN_SCALARS:
            out["run"][key] = _spec(f"run.{key}", value, _RUN_SCALARS[key], axis_ok=False)
        else:
            allowed_run = sorted({**_RUN_AXES, **_RUN_SCALARS})
            raise _err(f"run.{key}", f"unknown key (expected one of {allowed_run})")
    for key, value in _RUN_DEFAULTS.items():
        out["run"].setdefault(key, value)
    if "n_roads" not in out["run"]:
        raise _err("run.n_roads", "is required (roads per point)")
    for key, lo in (("n_roads", 1), ("seed", 0), ("chunk_roads", 1)):
        if key in out["run"] and out["run"][key] < lo:
            raise _err(f"run.{key}", f"{out['run'][key]} is invalid: expected >= {lo}")
    for key in ("speed", "duration", "dt"):
        for v in _options(out["run"][key]):
            if isinstance(v, float) and not v > 0:
                raise _err(f"run.{key}", f"{v} is invalid: expected > 0")
    for v in _options(out["run"].get("warmup", 0.0)):
        if isinstance(v, float) and v < 0:
            raise _err("run.warmup", f"{v} is invalid: expected >= 0")

    for sec, keys in _HARDWARE.items():
        for key, value in cfg[sec].items():
            if key not in keys:
                raise _err(f"{sec}.{key}", f"unknown key (expected one of {sorted(keys)})")
            out[sec][key] = _spec(f"{sec}.{key}", value, keys[key])

    for key, value in cfg["sample"].items():
        if key not in _SAMPLE_KEYS:
            raise _err(f"sample.{key}", f"unknown key (expected one of {sorted(_SAMPLE_KEYS)})")
        out["sample"][key] = _spec(f"sample.{key}", value, _SAMPLE_KEYS[key], axis_ok=False)
    has_range = any(isinstance(v, dict) for s in _SECTIONS for v in out[s].values())
    if has_range:
        if "n" not in out["sample"]:
            raise _err("sample.n", "ranges are given: say how many samples to draw")
        if out["sample"]["n"] < 1:
            raise _err("sample.n", f"{out['sample']['n']} is invalid: expected >= 1")
        out["sample"].setdefault("seed", 0)
        out["sample"].setdefault("method", "random")
        if out["sample"]["method"] not in SAMPLERS:
            raise _err("sample.method", f"{out['sample']['method']!r} is not one of "
                                        f"{', '.join(SAMPLERS)}")  # fmt: skip
    elif out["sample"]:
        raise _err("sample", "[sample] is given but no key is a range {min, max}")
    for sec in _HARDWARE:  # absent or empty: left out, so older studies keep their hash
        if not out[sec]:
            del out[sec]
    return out


#: ``[sample] method`` values: numpy's generator or a ``scipy.stats.qmc`` engine.
SAMPLERS = ("random", "lhs", "sobol", "halton")


def _sampler_id(method: str) -> str:
    """What makes a sampler's points: its algorithm and, for scipy's, scipy's version."""
    if method == "random":
        return "numpy.random.default_rng(seed).random"
    import scipy

    name = {"lhs": "LatinHypercube", "sobol": "Sobol", "halton": "Halton"}[method]
    return f"scipy.stats.qmc.{name}(scramble=True) scipy {scipy.__version__}"


def _unit_samples(n: int, d: int, seed: int, method: str) -> np.ndarray:
    """``(n, d)`` points in the unit cube."""
    rng = np.random.default_rng(seed)
    if method == "random":
        return rng.random((n, d))
    import inspect
    import warnings

    from scipy.stats import qmc

    cls = {"lhs": qmc.LatinHypercube, "sobol": qmc.Sobol, "halton": qmc.Halton}[method]
    # scipy >= 1.15 names the generator rng= (SPEC 7); older versions take it as seed=
    key = "rng" if "rng" in inspect.signature(cls).parameters else "seed"
    engine = cls(d, **{key: rng})
    with warnings.catch_warnings():
        # Sobol' points keep their balance properties for n a power of 2 only; other n are
        # valid samples, documented, not an error
        warnings.filterwarnings("ignore", message=".*balance properties.*", category=UserWarning)
        return engine.random(n)


def _draw(ranges: list[dict[str, Any]], n: int, seed: int, method: str) -> np.ndarray:
    """``(n, len(ranges))`` seeded samples, uniform (or log-uniform) per range."""
    u = _unit_samples(n, len(ranges), seed, method)
    lo = np.array([r["min"] for r in ranges])
    hi = np.array([r["max"] for r in ranges])
    log = np.array([r["log"] for r in ranges], dtype=bool)
    span_lo = np.where(log, np.log(np.where(log, lo, 1.0)), lo)
    span_hi = np.where(log, np.log(np.where(log, hi, 1.0)), hi)
    x = span_lo + u * (span_hi - span_lo)
    out = x.copy()
    out[:, log] = np.exp(x[:, log])
    return out


# Axes that change the batch a point can join go outermost, so that the points of one batch
# group are numbered contiguously (and, without common random numbers, their roads too).
_OUTER = [("run", k) for k in ("duration", "dt", "warmup", "seat_x", "seat_y")] + [
    ("road", "type")
]


class Study:
    """A validated parameter study: a base scenario plus axes.

    Parameters
    ----------
    config : mapping
        TOML-shaped: sections ``vehicle``, ``controller``, ``road``, ``run`` and optionally
        ``actuator``, ``sensor_noise`` and ``sample``; a list is an axis, a table
        ``{min, max, log}`` a sampled range. Sections may also be damperx objects
        (``Vehicle``, ``LMFC``, ``Skyhook``, ``ISO8608Road``, ``Actuator``, ``SensorNoise`` ...).

    Attributes
    ----------
    config : dict
        The normalised config (types checked, run defaults filled in).
    points : list of dict
        One per point: every parameter of the point, by result column name (the given
        ``[actuator]`` keys as ``saturation``, ``bandwidth``, ``rate_limit``, the given
        ``[sensor_noise]`` keys as ``noise_heave`` ...).
    objects : list of tuple
        One ``(Vehicle, controller, road)`` per point.
    hardware : list of tuple
        One ``(Actuator or None, SensorNoise or None)`` per point.
    n_roads, seed, common_random_numbers
        From ``[run]``.

    Raises
    ------
    ParameterError
        Unknown keys, wrong types, out-of-range values (also a Vehicle, controller or road a
        point cannot build, and RK4 step sizes too large for a point), each naming the key as
        ``section.key``.
    """

    def __init__(self, config: Mapping[str, Any], base_dir: str | os.PathLike[str] = ".") -> None:
        self.base_dir = os.fspath(base_dir)
        #: Measured profiles of ``road.file``: path as given -> (x, left, right, sha256).
        self._profiles: dict[str, tuple[Any, Any, Any, str]] = {}
        self.config = _normalise(config)
        run = self.config["run"]
        self.n_roads: int = run["n_roads"]
        self.seed: int = run["seed"]
        self.common_random_numbers: bool = run["common_random_numbers"]
        self.chunk_roads: int | None = run.get("chunk_roads")
        self.points, self.objects, self.hardware = self._expand()
        self._check_steps()

    @classmethod
    def from_toml(cls, path: str | os.PathLike[str]) -> Study:
        """Read a study from a TOML file (errors name the key)."""
        with open(path, "rb") as f:
            try:
                raw = tomllib.load(f)
            except tomllib.TOMLDecodeError as e:
                raise _err("config", f"{os.fspath(path)} is not valid TOML: {e}") from None
        # a profile file named in the TOML is relative to the TOML's directory
        return cls(raw, base_dir=os.path.dirname(os.path.abspath(path)))

    @property
    def hash(self) -> str:
        """SHA-256 of the normalised config: equal hashes give equal results.

        A measured profile enters by the SHA-256 of its contents, not its path, so an edited
        file makes another study and a moved one the same study.
        """
        config = self.config
        if self._profiles:
            config = {**config, "road": dict(config["road"])}
            files = config["road"]["file"]
            digest = {f: self._profiles[f][3] for f in _options(files)}
            config["road"]["file"] = ([digest[f] for f in files] if isinstance(files, list)
                                      else digest[files])  # fmt: skip
        if self.sampler is not None:
            config = {**config, "sampler": self.sampler}
        text = json.dumps(config, sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()

    @property
    def sampler(self) -> str | None:
        """The algorithm (and library version) that draws the sampled ranges, or None for a
        study without ranges; part of :attr:`hash`."""
        s = self.config["sample"]
        return _sampler_id(s["method"]) if s else None

    @property
    def n_points(self) -> int:
        return len(self.points)

    @property
    def parameter_columns(self) -> list[str]:
        return list(self.points[0])

    def _sections(self) -> list[str]:
        """The config's sections that hold point parameters."""
        return [s for s in _PARAM_SECTIONS if s in self.config]

    def _axes(self) -> tuple[list[tuple[str, str, list[Any]]], list[tuple[str, str]]]:
        axes, ranges = [], []
        for sec in self._sections():
            for key, spec in self.config[sec].items():
                if isinstance(spec, list):
                    axes.append((sec, key, spec))
                elif isinstance(spec, dict):
                    ranges.append((sec, key))

        def order(a: tuple[str, str, list[Any]]) -> int:
            if (a[0], a[1]) in _OUTER or a[0] in _HARDWARE:  # one hardware setting per call
                return 0
            if a[0] == "road" or (a[0], a[1]) == ("vehicle", "track"):
                return 1
            return 2

        axes.sort(key=order)  # stable: the config order within each class
        return axes, ranges

    def _expand(
        self,
    ) -> tuple[list[dict[str, Any]], list[tuple[Any, ...]], list[tuple[Any, Any]]]:
        import itertools

        from .batch import DEFAULT_SEAT

        axes, ranges = self._axes()
        n_samples = self.config["sample"]["n"] if ranges else 1
        total = math.prod(len(a[2]) for a in axes) * n_samples
        if total > MAX_POINTS:
            sizes = ", ".join(f"{a[0]}.{a[1]}: {len(a[2])}" for a in axes)
            if ranges:
                sizes += f", sample.n: {n_samples}"
            biggest = max(axes, key=lambda a: len(a[2])) if axes else None
            key = f"{biggest[0]}.{biggest[1]}" if biggest else "sample.n"
            raise _err(key, f"the study has {total:,} points, more than {MAX_POINTS:,} "
                            f"({sizes}): sample the space (a range with [sample] n) "
                            "or split the study")  # fmt: skip
        fixed = {
            (sec, key): spec
            for sec in self._sections()
            for key, spec in self.config[sec].items()
            if not isinstance(spec, (list, dict)) and key not in _RUN_SCALARS
        }
        samples: list[dict[tuple[str, str], float]] = [{}]
        if ranges:
            s = self.config["sample"]
            vals = _draw([self.config[a][b] for a, b in ranges], s["n"], s["seed"], s["method"])
            samples = [dict(zip(ranges, row.tolist())) for row in vals]
        ctrl_types = _options(self.config["controller"]["type"])
        road_types = _options(self.config["road"]["type"])
        ctrl_cols = [k for k in _CONTROLLER_FIELDS
                     if any(k in _CONTROLLER_TYPES[t] for t in ctrl_types)]  # fmt: skip
        road_keys = [k for t in road_types for k in _ROAD_TYPES[t]]
        points: list[dict[str, Any]] = []
        objects: list[tuple[Any, ...]] = []
        hardware: list[tuple[Any, Any]] = []
        seen: set[tuple[Any, ...]] = set()
        for combo in itertools.product(*[a[2] for a in axes]):
            for sample in samples:
                vals = dict(fixed)
                vals.update({(a[0], a[1]): v for a, v in zip(axes, combo)})
                vals.update(sample)
                point, obj, hw = self._point(
                    vals, ctrl_cols, road_keys, DEFAULT_SEAT, len(points)
                )
                key = tuple(
                    (k, None if isinstance(v, float) and math.isnan(v) else v)
                    for k, v in point.items()
                )
                if key in seen:  # a field irrelevant to this point's type: same point
                    continue
                seen.add(key)
                points.append(point)
                objects.append(obj)
                hardware.append(hw)
        return points, objects, hardware

    def _point(
        self,
        vals: dict[tuple[str, str], Any],
        ctrl_cols: list[str],
        road_keys: list[str],
        seat: tuple[float, float],
        index: int,
    ) -> tuple[dict[str, Any], tuple[Any, ...], tuple[Any, Any]]:
        from .hardware import Actuator, SensorNoise
        from .vehicle import Vehicle

        def sec(name: str) -> dict[str, Any]:
            return {k: v for (s, k), v in vals.items() if s == name}

        def build(section: str, fn: Any, kwargs: dict[str, Any], alias: dict[str, str]) -> Any:
            try:
                return fn(**kwargs)
            except ParameterError as e:
                back = {v: k for k, v in alias.items()}
                name = f"{section}.{back.get(e.parameter or '', e.parameter)}"
                where = ", ".join(f"{s}.{k} = {v!r}" for (s, k), v in vals.items())
                raise _err(name, f"{e} (at point {index}: {where})", type(e)) from None

        vfields = sec("vehicle")
        if vfields.get("travel_limit") == math.inf:
            vfields["travel_limit"] = None
        vehicle = build("vehicle", Vehicle, vfields, {})
        c = sec("controller")
        ctype = c.pop("type")
        fields = {k: v for k, v in c.items() if k in _CONTROLLER_TYPES[ctype]}
        if ctype == "lmfc" and "bm" not in fields:
            fields["bm"] = -fields.get("am", LMFC.am)  # unit DC gain, as in Table 2
        controller = build("controller", _CONTROLLER_CLASS[ctype], fields, {})
        r = sec("road")
        rtype = r.pop("type")
        rfields = {k: v for k, v in r.items() if k in _ROAD_TYPES[rtype]}
        if "class" in rfields:
            rfields["road_class"] = rfields.pop("class")
        if rtype == "profile":
            if "file" not in rfields:
                raise _err("road.file", "is required for road type 'profile' (a CSV of x, "
                                        "left, right in metres)")  # fmt: skip
            if _is_crg(rfields["file"]):
                rfields.setdefault("offset", 0.0)
                x, left, right = self._crg_tracks(rfields["file"], rfields["offset"],
                                                  vehicle.track)  # fmt: skip
            elif "offset" in rfields:
                raise _err("road.offset", "is for OpenCRG files (.crg) only: a CSV profile "
                                          "gives its two tracks")  # fmt: skip
            else:
                x, left, right, _ = self._profile(rfields["file"])
            kw = {"outside": rfields["outside"]} if "outside" in rfields else {}
            road = build("road", ProfileRoad, {"x": x, "left": left, "right": right, **kw}, {})
        else:
            road = build("road", _ROAD_CLASS[rtype], rfields, {"class": "road_class"})
        run = sec("run")
        warmup = run.get("warmup", 1.0 if rtype == "iso8608" else 0.0)

        point: dict[str, Any] = {
            k: v for k, v in dataclasses.asdict(vehicle).items()
            if k not in _LIMIT_DEFAULTS or k in self.config["vehicle"]
        }  # fmt: skip
        if "travel_limit" in point and point["travel_limit"] is None:
            point["travel_limit"] = math.inf
        point["controller"] = ctype
        for k in ctrl_cols:
            point[k] = float(getattr(controller, k)) if k in _CONTROLLER_TYPES[ctype] else math.nan
        point["road_type"] = rtype
        for k in road_keys:
            col = _ROAD_COLUMN.get(k, k)
            if k in _ROAD_TYPES[rtype]:
                v = rfields.get(k) if k in ("file", "offset") else getattr(
                    road, "road_class" if k == "class" else k
                )
                point[col] = math.nan if v is None else v
            else:
                point[col] = None if _ROAD_TYPES_KIND(k) != _FLOAT else math.nan
        point["speed"] = run["speed"]
        point["duration"] = run["duration"]
        point["dt"] = run["dt"]
        point["warmup"] = float(warmup)
        point["seat_x"] = run.get("seat_x", seat[0])
        point["seat_y"] = run.get("seat_y", seat[1])

        actuator = noise = None
        if "actuator" in self.config:
            a = sec("actuator")
            limits = {k: None if v == math.inf else v for k, v in a.items()}
            obj = build("actuator", Actuator, limits, {})
            # all limits inf: the ideal actuator, exactly as batch(actuator=None) runs it
            actuator = obj if any(v is not None for v in limits.values()) else None
            for k in _ACTUATOR_KEYS:
                if k in a:
                    point[k] = a[k]
        if "sensor_noise" in self.config:
            n = sec("sensor_noise")
            obj = build("sensor_noise", SensorNoise, n, {})
            noise = obj if any(v != 0.0 for k, v in n.items() if k != "bandwidth") else None
            for k in _NOISE_KEYS:
                if k in n:
                    point[_HARDWARE_COLUMN["sensor_noise", k]] = n[k]
        return point, (vehicle, controller, road), (actuator, noise)

    def _check_steps(self) -> None:
        """Refuse, before any work, a point the engine would refuse (naming it): a dt RK4
        cannot integrate, an unstable closed loop, a sensor-noise band or a fixed road the
        step does not resolve."""
        # a probe is a check, not a result: no validity warning from it
        from .batch import _run_batch as batch

        # an actuator's force lag adds a fast mode, the noise band and a fixed road's shortest
        # wavelength must be resolved: hardware and fixed roads are part of the probe
        by_call: dict[tuple[Any, ...], list[int]] = {}
        combos: set[tuple[Any, ...]] = set()
        for i, (p, (car, ctrl, _)) in enumerate(zip(self.points, self.objects)):
            act, noise = self.hardware[i]
            road = self.group_key(i)[0] if p["road_type"] in ("sine", "bump", "profile") else None
            key = (car, ctrl, p["dt"], p["speed"], act, noise, road)
            if key not in combos:
                combos.add(key)
                by_call.setdefault((p["dt"], act, noise, road), []).append(i)
        for (dt, act, noise, road), idx in by_call.items():
            probe_road = FlatRoad() if road is None else self.objects[idx[0]][2]
            try:
                self._probe(batch, probe_road, dt, idx, act, noise)
            except ParameterError:
                for i in idx:  # find the first point that fails, to name it
                    try:
                        self._probe(batch, probe_road, dt, [i], act, noise)
                    except ParameterError as e:
                        if isinstance(e, StepSizeError):
                            key = "run.dt"
                        elif isinstance(e, UnstableDesignError) and e.parameter == "controller":
                            key = "controller"
                        elif e.parameter in _VEHICLE_KEYS:
                            key = f"vehicle.{e.parameter}"
                        else:
                            key = f"run.{e.parameter}"
                        err = _err(key, f"{e} (at point {i}: {self.points[i]})", type(e))
                        for attr in ("mode", "eigenvalue"):
                            if getattr(e, attr, None) is not None:
                                setattr(err, attr, getattr(e, attr))
                        raise err from None
                raise

    def _probe(
        self, batch: Any, road: Any, dt: float, idx: list[int], actuator: Any, noise: Any
    ) -> None:
        cars = [self.objects[i][0] for i in idx]
        ctrls = [self.objects[i][1] for i in idx]
        speeds = [self.points[i]["speed"] for i in idx]
        batch(cars, ctrls, road, n_roads=len(idx), speed=speeds, duration=dt, dt=dt,
              warmup=0.0, progress=False, threads=1, actuator=actuator,
              sensor_noise=noise)  # fmt: skip

    def _profile(self, file: str) -> tuple[Any, Any, Any, str]:
        """The (x, left, right, sha256) of a CSV profile, read once per study."""
        if file not in self._profiles:
            path = os.path.join(self.base_dir, os.path.expanduser(file))
            try:
                with open(path, "rb") as f:
                    data = f.read()
            except OSError as e:
                raise _err("road.file", f"{file!r} cannot be read: {e.strerror}") from None
            rows = _read_profile_csv(data, file)
            self._profiles[file] = (*rows, hashlib.sha256(data).hexdigest())
        return self._profiles[file]

    def _crg_tracks(self, file: str, offset: float, track: float) -> tuple[Any, Any, Any]:
        """The (x, left, right) of an OpenCRG file's tracks at ``offset -+ track/2``."""
        from .crg import read_crg

        if file not in self._profiles:
            path = os.path.join(self.base_dir, os.path.expanduser(file))
            try:
                with open(path, "rb") as f:
                    digest = hashlib.sha256(f.read()).hexdigest()
                surface = read_crg(path)
            except OSError as e:
                raise _err("road.file", f"{file!r} cannot be read: {e.strerror}") from None
            except ParameterError as e:
                raise _err("road.file", str(e)) from None
            self._profiles[file] = (surface, None, None, digest)
        surface = self._profiles[file][0]
        try:
            left, right = surface.tracks(offset + track / 2, offset - track / 2)
        except ParameterError as e:
            raise _err("road.offset" if e.parameter == "offset" else "road.file", str(e)) from None
        return surface.u - surface.u[0], left, right

    # ----- planning -------------------------------------------------------------------------
    def group_key(self, p: int) -> tuple[Any, ...]:
        """Points with equal keys can share one ``damperx.batch`` call."""
        pt = self.points[p]
        road = self.objects[p][2]
        track = pt["track"] if pt["road_type"] == "iso8608" else None
        if pt["road_type"] == "profile":  # arrays: keyed by content, not by value
            native = {"profile": self._profiles[pt["profile_file"]][3], "outside": road.outside}
            if _is_crg(pt["profile_file"]):  # the tracks depend on where the car drives
                native.update(offset=pt["profile_offset"], track=pt["track"])
        elif pt["road_type"] == "iso8608":
            native = road._spec(track)
        else:
            native = road._spec()
        actuator, noise = self.hardware[p]
        hw = (None if actuator is None else actuator._spec(),
              None if noise is None else dataclasses.asdict(noise))  # fmt: skip
        return (json.dumps(native, sort_keys=True), pt["duration"], pt["dt"], pt["warmup"],
                pt["seat_x"], pt["seat_y"], json.dumps(hw))  # fmt: skip

    def road_index(self, slot: int) -> int:
        """Road number in the seeded sequence of global slot ``slot`` (point-major)."""
        p, j = divmod(slot, self.n_roads)
        return j if self.common_random_numbers else p * self.n_roads + j

    def auto_chunk_roads(self) -> int:
        """Roads per chunk: ~2e7 RK4 road-steps (about a second on 2 cores), and at least
        ~64 chunks for a large sweep, but never fewer than 8 roads."""
        steps = max((p["duration"] + p["warmup"]) / p["dt"] for p in self.points)
        total = self.n_points * self.n_roads
        by_cost = int(2e7 // max(steps, 1.0))
        return int(max(8, min(by_cost, 4096, math.ceil(total / 64))))

    def plan(self, chunk_roads: int) -> list[dict[str, Any]]:
        """Picklable task descriptions, one per chunk, in order."""
        total = self.n_points * self.n_roads
        keys = [self.group_key(p) for p in range(self.n_points)]
        # road numbers matter for a random road, and for sensor noise (stream first_road + i)
        random_road = [pt["road_type"] == "iso8608" or self.hardware[p][1] is not None
                       for p, pt in enumerate(self.points)]  # fmt: skip
        tasks = []
        for c, start in enumerate(range(0, total, chunk_roads)):
            stop = min(start + chunk_roads, total)
            calls: list[dict[str, Any]] = []
            cur: dict[str, Any] | None = None
            for s in range(start, stop):
                p = s // self.n_roads
                r = self.road_index(s)
                if (
                    cur is not None
                    and cur["key"] == keys[p]
                    and (not random_road[p] or r == cur["first_road"] + cur["n"])
                ):
                    cur["points"].append(p)
                    cur["n"] += 1
                    continue
                cur = {"key": keys[p], "points": [p], "first_road": r, "n": 1}
                calls.append(cur)
            tasks.append({"chunk": c, "start": start, "stop": stop,
                          "calls": [self._call(cl) for cl in calls]})  # fmt: skip
        return tasks

    def _call(self, cl: dict[str, Any]) -> dict[str, Any]:
        pts = cl["points"]
        p0 = self.points[pts[0]]
        car0, _, road = self.objects[pts[0]]
        actuator, noise = self.hardware[pts[0]]  # one per call: part of the group key

        def per_slot(values: list[Any]) -> list[Any]:
            return values[:1] if all(v == values[0] for v in values) else values

        return {
            "cars": per_slot([dataclasses.asdict(self.objects[p][0]) for p in pts]),
            "controllers": per_slot([_controller_dict(self.objects[p][1]) for p in pts]),
            "speeds": per_slot([self.points[p]["speed"] for p in pts]),
            "road": _road_task(road),
            "seed": self.seed,
            "first_road": cl["first_road"],
            "n": cl["n"],
            "duration": p0["duration"],
            "dt": p0["dt"],
            "warmup": p0["warmup"],
            "seat": (p0["seat_x"], p0["seat_y"]),
            "actuator": None if actuator is None else dataclasses.asdict(actuator),
            "sensor_noise": None if noise is None else dataclasses.asdict(noise),
        }

    def __repr__(self) -> str:
        return f"Study({self.n_points} points x {self.n_roads} roads, seed {self.seed})"


def _ROAD_TYPES_KIND(key: str) -> str:
    for fields in _ROAD_TYPES.values():
        if key in fields:
            return fields[key]
    return _FLOAT


def _is_crg(file: str) -> bool:
    return file.lower().endswith(".crg")


def _read_profile_csv(data: bytes, file: str) -> tuple[Any, Any, Any]:
    """Columns x, left, right (m) of a comma-separated profile; one header line and ``#``
    comments are allowed."""
    import io

    text = data.decode("utf-8", errors="replace").splitlines()
    body = [ln for ln in text if ln.strip() and not ln.lstrip().startswith("#")]
    if body:
        try:
            [float(v) for v in body[0].split(",")]
        except ValueError:
            body = body[1:]  # a header line
    try:
        arr = np.loadtxt(io.StringIO("\n".join(body)), delimiter=",", ndmin=2)
    except ValueError as e:
        raise _err("road.file", f"{file!r} is not a CSV of numbers: {e}") from None
    if arr.shape[0] < 2 or arr.shape[1] != 3:
        raise _err("road.file", f"{file!r} needs >= 2 rows of 3 columns (x, left, right), "
                                f"got shape {arr.shape}")  # fmt: skip
    return arr[:, 0].copy(), arr[:, 1].copy(), arr[:, 2].copy()


def _controller_dict(c: Any) -> dict[str, Any]:
    return _section_from_object("controller", c)


def read_study(path: str | os.PathLike[str]) -> Study:
    """The :class:`Study` of a TOML file (see :class:`Study` for its shape)."""
    return Study.from_toml(path)


# ----- workers -------------------------------------------------------------------------------
def _build_controller(d: dict[str, Any]) -> Any:
    d = dict(d)
    kind = d.pop("type")
    return _CONTROLLER_CLASS[kind](**d)


def _build_road(d: dict[str, Any]) -> Any:
    d = dict(d)
    kind = d.pop("type")
    if "class" in d:
        d["road_class"] = d.pop("class")
    return _ROAD_CLASS[kind](**d)


def _road_task(road: Any) -> dict[str, Any]:
    """A picklable description of a point's road for a worker (a profile travels as arrays,
    so workers need no shared file system)."""
    if isinstance(road, ProfileRoad):
        return {"type": "profile", "x": road.x, "left": road.left, "right": road.right,
                "outside": road.outside}  # fmt: skip
    return _section_from_object("road", road)


def _run_call(call: dict[str, Any], threads: int | None) -> Any:
    # the validity warning is given once by sweep(), from its thread, not by each worker
    from .batch import _run_batch as batch
    from .hardware import Actuator, SensorNoise
    from .vehicle import Vehicle

    act, noise = call.get("actuator"), call.get("sensor_noise")
    b = batch(
        car=[Vehicle(**c) for c in call["cars"]],
        controller=[_build_controller(c) for c in call["controllers"]],
        road=_build_road(call["road"]),
        n_roads=call["n"],
        seed=call["seed"],
        speed=call["speeds"],
        duration=call["duration"],
        dt=call["dt"],
        threads=threads,
        progress=False,
        record=None,
        decimate=1,
        warmup=call["warmup"],
        seat=tuple(call["seat"]),
        lanes=8,
        first_road=call["first_road"],
        actuator=None if act is None else Actuator(**act),
        sensor_noise=None if noise is None else SensorNoise(**noise),
    )
    return b.metrics


def run_chunk(task: dict[str, Any]) -> dict[str, Any]:
    """Compute one chunk (runs in a worker: plain dicts in, numpy arrays out).

    Many small ``batch`` calls run on a thread pool (each single-threaded): a batch call has
    a fixed ~0.1 s latency, which the pool overlaps.
    """
    import pandas as pd

    calls = task["calls"]
    threads = task.get("threads")
    if len(calls) == 1:
        frames = [_run_call(calls[0], threads)]
    else:
        width = min(len(calls), 32)
        with ThreadPoolExecutor(width) as pool:
            frames = list(pool.map(lambda c: _run_call(c, 1), calls))
    df = pd.concat(frames, ignore_index=True)
    cols = {c: df[c].to_numpy() for c in df.columns}
    cols["comfort"] = df["comfort"].astype(object).to_numpy()
    cols["divergence"] = df["divergence"].astype(object).to_numpy()
    return {"chunk": task["chunk"], "columns": cols, "names": list(df.columns)}


# ----- driver --------------------------------------------------------------------------------
@dataclasses.dataclass
class SweepResult:
    """What :func:`sweep` returns; unpacks as ``rows, summary = result``.

    Attributes
    ----------
    rows : pandas.DataFrame
        One row per (point, road): ``point``, ``road`` (number in the seeded sequence), the
        point's parameters, then damperx's metrics plus ``travel_peak`` (largest of the four
        corners' peak suspension travel).
    summary : pandas.DataFrame
        One row per point: its parameters, ``n_roads``, ``n_diverged`` and, for every metric
        ``m`` over the roads that did not diverge, ``m_mean``, ``m_std`` (ddof 1), ``m_p95``
        and ``m_max``.
    store : str or None
        The store folder, if any.
    computed : int
        Chunks computed by this call (the others were already in the store).
    n_chunks : int
    """

    rows: Any
    summary: Any
    store: str | None
    computed: int
    n_chunks: int

    def __iter__(self) -> Iterator[Any]:
        return iter((self.rows, self.summary))


def _resolve_key(key: str) -> tuple[str, str]:
    if "." in key:
        sec, name = key.split(".", 1)
        return sec, name
    owners = []
    if key in _VEHICLE_KEYS:
        owners.append("vehicle")
    if key in {k for v in _CONTROLLER_TYPES.values() for k in v}:
        owners.append("controller")
    if key in {k for v in _ROAD_TYPES.values() for k in v}:
        owners.append("road")
    if key in _RUN_AXES or key in _RUN_SCALARS:
        owners.append("run")
    owners.extend(sec for sec, keys in _HARDWARE.items() if key in keys)
    if len(owners) != 1:
        raise _err(key, "give the axis as section.key (e.g. vehicle.ms, run.speed)")
    return owners[0], key


def _merge(
    base: Any, axes: Mapping[str, Any] | None, overrides: dict[str, Any]
) -> tuple[dict[str, Any] | Study, str]:
    """The merged config and the directory its relative file names are read from."""
    if isinstance(base, Study) and not axes and not overrides:
        return base, base.base_dir
    base_dir = "."
    if isinstance(base, Study):
        cfg: dict[str, Any] = json.loads(json.dumps(base.config))
        base_dir = base.base_dir
    elif isinstance(base, (str, os.PathLike)):
        with open(base, "rb") as f:
            cfg = tomllib.load(f)
        base_dir = os.path.dirname(os.path.abspath(base))
    elif base is None:
        cfg = {}
    elif isinstance(base, Mapping):
        cfg = {}
        for k, v in base.items():
            cfg[k] = dict(v) if isinstance(v, Mapping) else (
                _section_from_object(k, v) if k in _SECTIONS else v)  # fmt: skip
    else:
        raise _err("base", f"expected a config dict, a TOML path or a Study, got {type(base)}")
    for key, value in (axes or {}).items():
        sec, name = _resolve_key(key)
        if sec not in _SECTIONS:
            raise _err(key, f"unknown section {sec!r}")
        cfg.setdefault(sec, {})
        if not isinstance(cfg[sec], dict):
            cfg[sec] = _section_from_object(sec, cfg[sec])
        cfg[sec][name] = list(value) if isinstance(value, (tuple, np.ndarray)) else value
    for key, value in overrides.items():
        if value is not None:
            cfg.setdefault("run", {})[key] = value
    return cfg, base_dir


def sweep(
    base: Any = None,
    axes: Mapping[str, Any] | None = None,
    n_roads: int | None = None,
    seed: Any = None,
    store: str | os.PathLike[str] | None = None,
    executor: Executor | None = None,
    common_random_numbers: bool | None = None,
    chunk_roads: int | None = None,
    progress: bool = True,
    threads: int | None = None,
) -> SweepResult:
    """Run a parameter study: every point of the product of the axes over ``n_roads`` roads.

    Parameters
    ----------
    base : mapping, str/PathLike or Study
        The scenario: a TOML-shaped dict (sections may be damperx objects, e.g.
        ``{"vehicle": Vehicle(), "controller": LMFC(), "road": ISO8608Road("C"),
        "actuator": Actuator(saturation=1050.0)}``), a TOML file, or a :class:`Study`.
        Lists in it are axes too.
    axes : mapping, optional
        ``"section.key" -> list`` (or a range ``{"min": .., "max": .., "log": ..}``); a bare
        key is accepted when only one section has it (``"ms"``, ``"speed"``, ``"km"``,
        ``"c_sky"``, ``"saturation"``). Hardware keys are ``"actuator.saturation"``,
        ``"actuator.bandwidth"``, ``"actuator.rate_limit"`` (inf: no limit) and
        ``"sensor_noise.heave"`` ... ``"sensor_noise.roll_rate"``, ``"sensor_noise.bandwidth"``;
        a scalar fixes the key.
    n_roads, seed : int, optional
        Roads per point and master seed; they override ``[run]``. ``seed`` may also be a
        ``numpy.random.SeedSequence`` or ``Generator`` (see :mod:`damperx.seeding`); the study
        and its store record the int master seed it maps to.
    store : path, optional
        A folder for a persistent, resumable Parquet store (see :func:`damperx.load`). Re-run
        with the same study to finish an interrupted sweep: only missing chunks are computed.
    executor : concurrent.futures.Executor, optional
        Where chunks run: a ``ProcessPoolExecutor``, a Dask ``client.get_executor()`` ...
        In-process when None.
    common_random_numbers : bool, optional
        True (default): every point drives roads ``0..n_roads-1`` of the seed; False: point
        ``p`` drives roads ``p*n_roads .. (p+1)*n_roads - 1``.
    chunk_roads : int, optional
        (point, road) runs per chunk (one task, one file); by default about a second of work,
        and at least ~64 chunks for large sweeps. A store keeps its chunking.
    progress : bool
        Show a progress bar of points and roads done.
    threads : int, optional
        Engine threads per chunk: all cores in-process, 1 per task with an executor.

    Returns
    -------
    SweepResult
        ``rows, summary = damperx.sweep(...)``; bit-identical whatever the executor, the
        threads or the interruptions.

    Raises
    ------
    ParameterError
        For an invalid study, naming the key; :class:`damperx.StoreMismatchError` for a
        store made by a different study.

    Warns
    -----
    ModelValidityWarning
        Once, when a (point, road) on a ``tyre="linear"`` car has ``liftoff_fraction_*`` > 0
        (see :func:`damperx.batch`), naming the worst.
    """
    from . import store as _store
    from .seeding import master_seed

    if seed is not None:  # a SeedSequence or Generator becomes the int master seed it maps to
        seed = master_seed(seed)
    overrides = {"n_roads": n_roads, "seed": seed, "chunk_roads": chunk_roads,
                 "common_random_numbers": common_random_numbers}  # fmt: skip
    cfg, base_dir = _merge(base, axes, {k: v for k, v in overrides.items() if v is not None})
    study = cfg if isinstance(cfg, Study) else Study(cfg, base_dir=base_dir)
    if threads is not None and (isinstance(threads, bool) or not isinstance(threads, int)
                                or threads < 1):  # fmt: skip
        raise _err("threads", f"{threads!r} is invalid: expected an integer >= 1")
    if executor is not None and not isinstance(executor, Executor):
        raise _err("executor", f"expected a concurrent.futures.Executor, got {type(executor)}")
    task_threads = threads if threads is not None else (1 if executor is not None else None)

    st = _store.Store.open(store, study) if store is not None else None
    try:
        chunk = study.chunk_roads or (st.chunk_roads if st else None) or study.auto_chunk_roads()
        if st is not None:
            st.begin(chunk)
        tasks = study.plan(chunk)
        done = st.done_chunks() if st is not None else set()
        todo = [t for t in tasks if t["chunk"] not in done]
        tables: dict[int, Any] = {}
        bar = _Progress(study, tasks, done, progress)
        try:
            for result in _execute(todo, executor, task_threads):
                table = _store.chunk_table(study, tasks[result["chunk"]], result)
                if st is not None:
                    st.write_chunk(result["chunk"], table)
                else:
                    tables[result["chunk"]] = table
                bar.update(tasks[result["chunk"]])
        finally:
            bar.close()
        if st is not None:
            rows, summary = st.finish(len(tasks))
        else:
            import pyarrow as pa

            rows_t = pa.concat_tables([tables[c] for c in sorted(tables)])
            rows, summary = _store.frames(rows_t, _store.summarise(study, rows_t))
    finally:
        if st is not None:
            st.close()
    from .batch import warn_if_tyre_pulls

    point, road = rows["point"].to_numpy(), rows["road"].to_numpy()
    linear = [study.objects[p][0].tyre == "linear" for p in point]
    where = [f"point {p}, road {r}" for p, r in zip(point, road)]
    warn_if_tyre_pulls(rows, linear, where, stacklevel=2)
    return SweepResult(rows, summary, None if st is None else st.path, len(todo), len(tasks))


def _execute(
    tasks: list[dict[str, Any]], executor: Executor | None, threads: int | None
) -> Iterator[dict[str, Any]]:
    for t in tasks:
        t["threads"] = threads
    if executor is None:
        for t in tasks:
            yield run_chunk(t)
        return
    from concurrent.futures import FIRST_COMPLETED, wait

    # Keep a bounded number of tasks in flight so results stream into the store.
    pending: set[Any] = set()
    it = iter(tasks)
    limit = 4 * _workers(executor)
    try:
        for t in it:
            pending.add(executor.submit(run_chunk, t))
            if len(pending) >= limit:
                break
        while pending:
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            for f in finished:
                yield f.result()
                nxt = next(it, None)
                if nxt is not None:
                    pending.add(executor.submit(run_chunk, nxt))
    finally:
        for f in pending:
            f.cancel()


def _workers(executor: Executor) -> int:
    n = getattr(executor, "_max_workers", None)
    client = getattr(executor, "_client", None)
    if client is not None:
        try:
            n = sum(client.nthreads().values())
        except Exception:  # noqa: BLE001 - a best-effort hint only
            n = None
    return max(int(n or os.cpu_count() or 2), 1)


class _Progress:
    def __init__(self, study: Study, tasks: list[dict[str, Any]], done: set[int], on: bool):
        self.n_roads = study.n_roads
        self.left = np.full(study.n_points, study.n_roads)
        for t in tasks:
            if t["chunk"] in done:
                self._take(t)
        self.bar = None
        if on and os.environ.get("DAMPERX_NO_PROGRESS") != "1":
            from tqdm.auto import tqdm

            total = study.n_points * study.n_roads
            initial = sum(t["stop"] - t["start"] for t in tasks if t["chunk"] in done)
            self.bar = tqdm(total=total, initial=initial, unit="road", desc="damperx.sweep")
            self._postfix(study.n_points)

    def _take(self, t: dict[str, Any]) -> None:
        slots = np.arange(t["start"], t["stop"]) // self.n_roads
        np.subtract.at(self.left, slots, 1)

    def _postfix(self, n_points: int) -> None:
        if self.bar is not None:
            self.bar.set_postfix_str(f"points {int((self.left == 0).sum())}/{n_points}")

    def update(self, t: dict[str, Any]) -> None:
        self._take(t)
        if self.bar is not None:
            self.bar.update(t["stop"] - t["start"])
            self._postfix(self.left.size)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


_ = DamperxError  # re-exported errors live in damperx.errors
