"""The study schema: the sections and keys of a study TOML, their types and defaults, and the
normalisation of a TOML-shaped dict (or damperx objects standing for sections) into a checked
config.

A study is parsed from a TOML file or a dict of the same shape::

    [vehicle]
    ms = [1200.0, 1500.0, 1800.0]      # a list is an axis, a scalar is fixed
    [controller]
    type = "lmfc"                      # passive | pd | lmfc | skyhook | groundhook | hybrid | lti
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

An ``lti`` controller is a ``damperx.LTIController``: its matrices inline (``A = [[-3.0]]``,
``B``, ``C``, ``D`` as lists of rows) or from an ``.npz`` file holding arrays ``A``, ``B``,
``C``, ``D`` (``matrices = "design.npz"``, relative to the TOML file, or to the working
directory for a dict), with ``measurements = [...]``, ``outputs = "forces" | "modes"`` and an
optional ``name``. These keys are one design, never axes (a list is a matrix row or the
measurement list); ``type = ["lmfc", "lti"]`` makes the design one choice of the type axis.
The study's hash covers the matrices by content (:func:`_lti_digest`), not the file's path:
an edited ``.npz`` makes another study, a moved or renamed one (or the same matrices inline)
the same study.

A ``profile`` road reads ``file``, a CSV of x, left, right in metres (one header line
allowed), or an ASAM OpenCRG file (``.crg``), whose wheel tracks are taken at ``offset`` (m,
default 0) -+ half the point's vehicle track (``damperx.ProfileRoad.from_crg``); the file is
relative to the TOML file, or to the working directory for a dict. ``outside`` and ``datum``
are those of ``damperx.ProfileRoad`` (a ``.crg`` file whose options refuse queries past its
ends makes ``outside = "error"`` unless the study sets it). The study's hash covers the
file's contents (and those of the file a ``.crg`` reference names), and workers receive the
referenced arrays, not the path.

Axes multiply: every combination of their values is a point. A top-level ``zip`` links axes
instead, advancing listed axes together (each group's lists of one length; the same values
may recur in a linked axis, the linked tuples may not)::

    zip = [["vehicle.ms", "vehicle.ixx", "vehicle.iyy"]]   # before the first [section]
    [vehicle]
    ms = [1200.0, 1500.0, 1800.0]
    ixx = [368.0, 460.0, 552.0]        # derived values are given, not computed
    iyy = [1728.0, 2160.0, 2592.0]

A point the engine refuses (an unstable closed loop, a step RK4 cannot take, a road the step
does not resolve) is recorded with its reason (``[run] on_refused = "record"``, the default)
and the study completes; ``on_refused = "error"`` stops the study at the first such point
instead. A study none of whose points can run is refused as a whole either way.

The controller types are ``damperx.Passive``, ``PD`` (``kp``, ``kd``), ``LMFC`` (``kp``, ``kd``,
``am``, ``bm``, ``km``), ``Skyhook`` (``c_sky``), ``Groundhook`` (``c_ground``), ``Hybrid``
(``c_sky``, ``c_ground``, ``alpha``: 1 is skyhook, 0 groundhook) and ``LTIController``
(``lti``), each key that type's field of the same name and unit.

Points differing only in a field their controller type ignores (``km`` of a skyhook point,
``c_sky`` of an LMFC or groundhook point) are one point, and the ignored field's column is NaN
in their rows. The same holds for the ``[actuator]`` section's ``type``::

    [actuator]
    type = "semi_active"               # force (the default) | semi_active
    c_min = 300.0                      # N s/m, softest damping coefficient
    c_max = [2000.0, 4000.0]           # N s/m, hardest
    response_time = 0.015              # s, first-order lag of the coefficient (0: instant)

``type = "force"`` (or no ``type``) is ``damperx.Actuator`` of the keys ``saturation``,
``bandwidth``, ``rate_limit``; ``type = "semi_active"`` is ``damperx.SemiActiveDamper`` of
``c_min``, ``c_max``, ``response_time`` (a missing one at its default). A key of the other type
is an error naming it. ``type = ["force", "semi_active"]`` is an axis: a force point ignores
the semi-active keys and a semi-active one the force keys (so an axis of ``c_max`` makes one
force point, not several), and the ``actuator`` column says which a point has. A study whose
``type`` is ``"force"`` throughout has no ``actuator`` column and the hash it had before
semi-active dampers existed.

A point's actuator is ``damperx.Actuator`` of the force keys (an ``inf`` value is that
limit's ``None``) or the ``SemiActiveDamper`` above, its noise
``damperx.SensorNoise`` of the ``[sensor_noise]`` keys (missing RMS values 0, a missing
``bandwidth`` its default); all-unlimited or all-zero RMS is the ideal case, ``actuator=None`` / ``sensor_noise=None`` in ``damperx.batch``.

``[vehicle]`` also takes the physical limits of ``damperx.Vehicle``: ``tyre = "unilateral"``,
``travel_limit`` (m each way; ``inf`` is none, the default) and ``bump_stop_stiffness`` (N/m);
its hardware: ``arb_front``, ``arb_rear`` (anti-roll bars, N m/rad) and ``tyre_footprint``
(m); and the per-axle wheels and tyres as ``mu_front``, ``mu_rear``, ``kt_front``,
``kt_rear``, ``ct_front``, ``ct_rear`` (each an axis or a range of its own; a missing axle
takes ``damperx.Vehicle``'s default; ``kt`` with ``kt_front`` or ``kt_rear`` is an error).
These become result columns only when the study sets them.

Damper curves (``damperx.Damper``, in place of ``csf``/``csr`` on their axle) are a table per
axle, ``[vehicle.damper_front]`` / ``[vehicle.damper_rear]`` (or an inline
``damper_front = { ... }``), holding either ``Damper.bilinear``'s parameters
``c_compression``, ``c_rebound`` (N s/m, both required), ``knee_velocity`` (m/s),
``c_compression_high``, ``c_rebound_high`` (N s/m), each a value, an axis or a range, or a
table ``velocity`` (m/s) and ``force`` (N), two lists that make one curve (never an axis).
They are the keys ``damper_front_c_rebound`` ... ``damper_front_velocity`` of ``[vehicle]``
(which may be given so directly, e.g. as a ``sweep`` axis ``vehicle.damper_front_c_rebound``);
the bilinear parameters become result columns under those names.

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
import math
import textwrap
from collections.abc import Mapping
from typing import Any

import numpy as np

from .. import _native
from ..controllers import LMFC, PD, Groundhook, Hybrid, LTIController, Passive, Skyhook
from ..errors import param_error
from ..actuator import Actuator, SemiActiveDamper, SensorNoise
from ..roads import BumpRoad, FlatRoad, ISO8608Road, ProfileRoad, SineRoad
from ..spec import metric_columns
from ..units import metric_unit
from ..vehicle import DAMPER_FIELDS, PER_AXLE, Vehicle
from .sampling import SAMPLERS

__all__ = ["EXAMPLE_STUDY", "MAX_POINTS", "ON_REFUSED", "config_help"]

_FLOAT, _INT, _STR, _BOOL = "float", "int", "str", "bool"
#: Most points a study may have: each point is a Python object set and a batch call group,
#: so beyond this the plan alone would take minutes and gigabytes before any simulation.
MAX_POINTS = 1_000_000
#: A real number that may also be +inf (an actuator limit: inf means none).
_LIMIT = "limit"

#: ``damperx.Damper.bilinear``'s parameters, the keys of a ``[vehicle.damper_*]`` table.
_DAMPER_PARAMS = ("c_compression", "c_rebound", "knee_velocity", "c_compression_high",
                  "c_rebound_high")  # fmt: skip
#: The keys of a ``[vehicle.damper_*]`` table given as a force-velocity table (one curve).
_DAMPER_TABLE = ("velocity", "force")
#: The flat ``[vehicle]`` keys of the bilinear parameters (axes, ranges, result columns) and of
#: the tables (one design each: never axes, not result columns), by axle field.
_DAMPER_KEYS = {f"{axle}_{k}": _FLOAT for axle in DAMPER_FIELDS for k in _DAMPER_PARAMS}
_DAMPER_TABLE_KEYS = tuple(f"{axle}_{k}" for axle in DAMPER_FIELDS for k in _DAMPER_TABLE)
_VEHICLE_KEYS = {
    "ms": _FLOAT, "mu": _FLOAT, "ksf": _FLOAT, "ksr": _FLOAT, "kt": _FLOAT, "ixx": _FLOAT,
    "iyy": _FLOAT, "a": _FLOAT, "b": _FLOAT, "track": _FLOAT, "csf": _FLOAT, "csr": _FLOAT,
    "ct": _FLOAT, "tyre": _STR, "travel_limit": _LIMIT, "bump_stop_stiffness": _FLOAT,
    "arb_front": _FLOAT, "arb_rear": _FLOAT, "tyre_footprint": _FLOAT,
    **{f"{f}_{axle}": _FLOAT for f in PER_AXLE for axle in ("front", "rear")},
    **_DAMPER_KEYS,
}  # fmt: skip
#: Vehicle fields left out of a section (so of the study's hash and its result columns) when
#: at their defaults, so that studies from before they existed keep their hash: the physical
#: limits (``travel_limit = inf`` is no limit, None) and the hardware.
_OPTIONAL_DEFAULTS = {"tyre": "linear", "travel_limit": math.inf,
                      "bump_stop_stiffness": _native.DEFAULT_BUMP_STOP_STIFFNESS,
                      "arb_front": 0.0, "arb_rear": 0.0, "tyre_footprint": 0.0,
                      "damper_front": None, "damper_rear": None}  # fmt: skip
_CONTROLLER_TYPES: dict[str, tuple[str, ...]] = {
    "passive": (),
    "pd": ("kp", "kd"),
    "lmfc": ("kp", "kd", "am", "bm", "km"),
    "skyhook": ("c_sky",),
    "groundhook": ("c_ground",),
    "hybrid": ("c_sky", "c_ground", "alpha"),
    "lti": (),  # a design, not gains: the _LTI_KEYS below
}
#: Keys of an ``lti`` controller (one design: never axes or ranges, not point parameters).
_LTI_MATRICES = ("A", "B", "C", "D")
_LTI_KEYS = (*_LTI_MATRICES, "matrices", "measurements", "outputs", "name")
#: Controller fields in the order of their result columns.
_CONTROLLER_FIELDS = ("kp", "kd", "am", "bm", "km", "c_sky", "c_ground", "alpha")
#: ``[actuator] type`` values and their keys: "force" is damperx.Actuator (its limits; the
#: default, so a section without ``type`` is one), "semi_active" damperx.SemiActiveDamper.
_ACTUATOR_TYPES: dict[str, dict[str, str]] = {
    "force": {"saturation": _LIMIT, "bandwidth": _LIMIT, "rate_limit": _LIMIT},
    "semi_active": {"c_min": _FLOAT, "c_max": _FLOAT, "response_time": _FLOAT},
}
#: The actuator type a section without ``type`` has; left out of the normalised section (so
#: of the hash and the result columns) when it is the only type, as studies before
#: semi-active dampers had it.
_DEFAULT_ACTUATOR = "force"
#: The class of each actuator type.
_ACTUATOR_CLASS = {"force": Actuator, "semi_active": SemiActiveDamper}
#: Every parameter key of [actuator] (its ``type`` aside), in the order of their columns.
_ACTUATOR_KEYS = {k: v for keys in _ACTUATOR_TYPES.values() for k, v in keys.items()}
#: Optional hardware sections: [actuator] -> damperx.Actuator or SemiActiveDamper,
#: [sensor_noise] -> SensorNoise.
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
    "profile": {"file": _STR, "outside": _STR, "offset": _FLOAT, "datum": _STR},
}  # fmt: skip
#: [run] keys that may be axes.
_RUN_AXES = {
    "speed": _FLOAT, "duration": _FLOAT, "dt": _FLOAT, "warmup": _FLOAT,
    "seat_x": _FLOAT, "seat_y": _FLOAT,
}  # fmt: skip
#: [run] keys that must be scalars.
_RUN_SCALARS = {
    "n_roads": _INT, "seed": _INT, "common_random_numbers": _BOOL, "chunk_roads": _INT,
    "on_refused": _STR,
}  # fmt: skip
#: ``[run] on_refused`` values: a refused point is recorded (its rows NaN, ``refused`` giving
#: the reason) or stops the study.
ON_REFUSED = ("record", "error")
#: [run] keys that choose how a study runs, not what it computes: left out of its hash.
_RUN_OPTIONS = ("chunk_roads", "on_refused")
_SAMPLE_KEYS = {"n": _INT, "seed": _INT, "method": _STR}
_SECTIONS = ("vehicle", "controller", "road", "run", "sample", "actuator", "sensor_noise")
#: Sections whose keys are point parameters (and may be axes or ranges).
_PARAM_SECTIONS = ("vehicle", "controller", "road", "run", "actuator", "sensor_noise")
_RUN_DEFAULTS = {"speed": 20.0, "duration": 10.0, "dt": 1e-3, "seed": 0,
                 "common_random_numbers": True}  # fmt: skip

#: Parameter columns of a road's fields in the results (``class`` is a Python keyword).
_ROAD_COLUMN = {"class": "road_class", "file": "profile_file", "outside": "profile_outside",
                "offset": "profile_offset", "datum": "profile_datum"}  # fmt: skip
#: The class of each controller and road type (keys as in _CONTROLLER_TYPES, _ROAD_TYPES).
_CONTROLLER_CLASS = {"passive": Passive, "pd": PD, "lmfc": LMFC, "skyhook": Skyhook,
                     "groundhook": Groundhook, "hybrid": Hybrid,
                     "lti": LTIController}  # fmt: skip
_ROAD_CLASS = {"iso8608": ISO8608Road, "sine": SineRoad, "bump": BumpRoad, "flat": FlatRoad,
               "profile": ProfileRoad}  # fmt: skip


#: A commented example study (``damperx sweep --example``; the README shows the same text).
EXAMPLE_STUDY = """\
# damperx study: a base scenario plus axes. A list is an axis, a scalar is fixed, and
# { min = .., max = .., log = false } is a range sampled [sample] n times.
[vehicle]                # damperx.Vehicle fields, SI (ms kg, ksf N/m, ...)
ms = [1200.0, 1500.0, 1800.0]
[controller]
type = "lmfc"            # passive | pd | lmfc | lti | skyhook (c_sky) | groundhook
                         # (c_ground) | hybrid (c_sky, c_ground, alpha) ; bm defaults to -am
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
# or type = "semi_active": c_min, c_max (N s/m), response_time (s) (SemiActiveDamper)
[sensor_noise]           # optional RMS of the measured body states
heave_rate = 0.02        # m/s; also heave, pitch, pitch_rate, roll, roll_rate, bandwidth (Hz)
"""


def config_help() -> str:
    """Every section of a study TOML with its keys and units (``damperx sweep --help``)."""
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

    plain = {k: v for k, v in _VEHICLE_KEYS.items() if k not in _DAMPER_KEYS}
    rows = [("[vehicle]", keys("vehicle", plain)),
            ("[vehicle.damper_front]", "also [vehicle.damper_rear]: a damperx.Damper in place of "
             "csf/csr: Damper.bilinear's " + keys("vehicle", {
                 k: _FLOAT for k in _DAMPER_KEYS if k.startswith("damper_front_")}).replace(
                 "damper_front_", "") + " (c_compression and c_rebound required; each an axis "
             "or a range), or a table velocity (m/s) and force (N), lists making one curve, "
             "never an axis; in [vehicle] (and as sweep axes) the same keys read "
             + ", ".join(_DAMPER_KEYS)),
            ("[controller]", "type = " + " | ".join(_CONTROLLER_TYPES) + "; bm defaults to -am")]
    for kind, fields in _CONTROLLER_TYPES.items():
        if fields:
            rows.append(("", f"{kind}: " + keys("controller", dict.fromkeys(fields, _FLOAT))))
    rows.append(("", "lti: matrices (text: an .npz of arrays A, B, C, D, relative to the TOML) "
                     "or inline A, B, C, D (lists of rows); measurements (list of text, "
                     "damperx.LTI_MEASUREMENTS); outputs = forces | modes; name (text); "
                     "one design, not an axis"))  # fmt: skip
    rows.append(("[road]", "type = " + " | ".join(_ROAD_TYPES)))
    for kind, fields in _ROAD_TYPES.items():
        if fields:
            rows.append(("", f"{kind}: {keys('road', fields)}"))
    rows += [("[run]", keys("run", _RUN_AXES)),
             ("", "metrics (list of column names, damperx.METRIC_NAMES: only those are "
                  "computed and stored, with diverged, divergence and the lift-off fractions "
                  "the validity warning reads; default every column)"),
             ("", "single values: " + keys("run", _RUN_SCALARS) + "; n_roads is required; "
                  "on_refused = " + " | ".join(f'"{v}"' for v in ON_REFUSED) + " (a point "
                  "the engine refuses, e.g. an unstable loop, is recorded in the refused "
                  "column, or stops the study; default record)"),
             ("[actuator]", "optional; type = " + " | ".join(_ACTUATOR_TYPES)
              + f" (default {_DEFAULT_ACTUATOR}; a list is an axis, each type ignoring the "
              "other's keys)"),
             *[("", f"{kind}: {keys('actuator', fields)}"
                + ("; all inf or none set: the ideal actuator" if kind == "force"
                   else "; damperx.SemiActiveDamper, f = -c v with c_min <= c <= c_max"))
               for kind, fields in _ACTUATOR_TYPES.items()],
             ("[sensor_noise]", "optional standard deviations: " + keys("sensor_noise",
                                                                          _NOISE_KEYS)),
             ("[sample]", keys("sample", _SAMPLE_KEYS) + "; method = " + " | ".join(SAMPLERS))]
    rows.append(("zip", 'top level, before the first [section]: zip = [["vehicle.ms", '
                        '"vehicle.ixx"], ...] advances the listed axes together (lists of one '
                        "length) instead of crossing them"))  # fmt: skip
    lines = ["study TOML: a list is an axis, a scalar is fixed, { min = .., max = .., "
             "log = false } a range sampled [sample] n times; axes cross (every combination) "
             "unless zip links them", ""]  # fmt: skip
    for head, text in rows:
        lines += textwrap.wrap(text, 96, initial_indent=f"  {head:<16}",
                               subsequent_indent=" " * 20)  # fmt: skip
    lines += ["", *textwrap.wrap(
        "A store grows: re-run it with more axis values, points or roads (same seed, duration, "
        "step ...) and only the new runs are computed; a study that changes or drops a stored "
        "point is refused, naming the keys.", 96),
        "damperx sweep --example prints a commented study."]  # fmt: skip
    return "\n".join(lines)




def _typed(key: str, value: Any, kind: str) -> Any:
    """``value`` checked against ``kind`` (ints are accepted for floats)."""
    if kind in (_FLOAT, _LIMIT):
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
            raise param_error(key, f"{value!r} is invalid: expected a real number", keyed=True)
        value = float(value)
        if kind == _LIMIT and value == math.inf:
            return value
        if not math.isfinite(value):
            extra = " (or inf for no limit)" if kind == _LIMIT else ""
            raise param_error(
                key,
                f"{value!r} is invalid: expected a finite number{extra}",
                keyed=True,
            )
        return value
    if kind == _INT:
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
            raise param_error(key, f"{value!r} is invalid: expected an integer", keyed=True)
        return int(value)
    if kind == _STR:
        if not isinstance(value, str):
            raise param_error(key, f"{value!r} is invalid: expected a string", keyed=True)
        return value
    if not isinstance(value, (bool, np.bool_)):
        raise param_error(key, f"{value!r} is invalid: expected true or false", keyed=True)
    return bool(value)


def _spec(key: str, value: Any, kind: str, axis_ok: bool = True,
          linked: frozenset[str] = frozenset()) -> Any:
    """Normalise a config value: a scalar, a list (axis) or a range table. An axis may repeat a
    value only when ``key`` is in ``linked`` (a zipped axis: its tuples must differ)."""
    if isinstance(value, Mapping):
        if not axis_ok:
            raise param_error(key, "must be a single value, not a range", keyed=True)
        if kind not in (_FLOAT, _LIMIT):
            raise param_error(key, "only real-valued keys can be sampled from a range", keyed=True)
        unknown = set(value) - {"min", "max", "log"}
        if unknown:
            raise param_error(
                f"{key}.{sorted(unknown)[0]}",
                "unknown key in a range (min, max, log)",
                keyed=True,
            )
        if "min" not in value or "max" not in value:
            raise param_error(key, "a range needs both min and max", keyed=True)
        lo = _typed(f"{key}.min", value["min"], _FLOAT)
        hi = _typed(f"{key}.max", value["max"], _FLOAT)
        log = _typed(f"{key}.log", value.get("log", False), _BOOL)
        if not lo < hi:
            raise param_error(key, f"range min = {lo} must be below max = {hi}", keyed=True)
        if log and lo <= 0:
            raise param_error(key, "a log range needs min > 0", keyed=True)
        return {"min": lo, "max": hi, "log": log}
    if isinstance(value, (list, tuple, np.ndarray)):
        if not axis_ok:
            raise param_error(key, "must be a single value, not a list", keyed=True)
        if len(value) == 0:
            raise param_error(key, "an axis needs at least one value", keyed=True)
        items = [_typed(f"{key}[{i}]", v, kind) for i, v in enumerate(value)]
        if len(set(items)) != len(items) and key not in linked:
            raise param_error(key, f"the axis {items} repeats a value", keyed=True)
        return items
    return _typed(key, value, kind)


def _options(spec: Any) -> list[Any]:
    return list(spec) if isinstance(spec, list) else [spec]


def _section_from_object(name: str, obj: Any) -> dict[str, Any]:
    """A TOML-shaped section from a damperx object (Vehicle, controller, road)."""
    if obj is None and name in _HARDWARE:
        return {}
    if isinstance(obj, Vehicle):
        out = dataclasses.asdict(obj)
        if out["travel_limit"] is None:
            out["travel_limit"] = math.inf
        for f in PER_AXLE:  # a (front, rear) pair is two keys, as a TOML gives it
            if isinstance(out[f], tuple):
                out[f"{f}_front"], out[f"{f}_rear"] = out.pop(f)
        for axle in DAMPER_FIELDS:  # a curve is its table, as [vehicle.damper_*] gives it
            if out[axle] is not None:
                for k, v in out.pop(axle).items():
                    out[f"{axle}_{k}"] = list(v)
        return {k: v for k, v in out.items() if _OPTIONAL_DEFAULTS.get(k, None) != v}
    if isinstance(obj, LTIController) and name == "controller":
        out = {"type": "lti", **{k: getattr(obj, k).tolist() for k in _LTI_MATRICES},
               "measurements": list(obj.measurements), "outputs": obj.outputs}  # fmt: skip
        if obj.name is not None:
            out["name"] = obj.name
        return out
    kinds = {cls: kind for kind, cls in _CONTROLLER_CLASS.items()}
    if type(obj) in kinds:
        kind = kinds[type(obj)]
        return {"type": kind, **{k: getattr(obj, k) for k in _CONTROLLER_TYPES[kind]}}
    # hardware objects give the keys the TOML form would (unset limits, zero noise left out)
    if isinstance(obj, Actuator) and name == "actuator":
        return {k: v for k, v in dataclasses.asdict(obj).items() if v is not None}
    if isinstance(obj, SemiActiveDamper) and name == "actuator":  # its three numbers: a design
        return {"type": "semi_active", **dataclasses.asdict(obj)}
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
        raise param_error(
            name,
            "a ProfileRoad object cannot be part of a study: save it as CSV "
            "(x, left, right) and give {type = 'profile', file = ...}",
            keyed=True,
        )  # fmt: skip
    raise param_error(name, f"{type(obj).__name__} cannot be part of a study", keyed=True)


def _normalise(raw: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    """Check every key, type and shape of a study config; fill the defaults that matter."""
    if not isinstance(raw, Mapping):
        raise param_error("config", "a study is a table of sections", keyed=True)
    unknown = set(raw) - set(_SECTIONS) - {"optimize", "zip"}
    if unknown:
        raise param_error(
            sorted(unknown)[0],
            f"unknown section (expected {', '.join(_SECTIONS)}, or the top-level zip)",
            keyed=True,
        )
    groups = _zip_groups(raw.get("zip"))
    linked = frozenset(k for g in groups for k in g)
    cfg: dict[str, dict[str, Any]] = {}
    for name in _SECTIONS:
        sec = raw.get(name, {})
        if not isinstance(sec, Mapping):
            sec = _section_from_object(name, sec)
        cfg[name] = dict(sec)

    out: dict[str, dict[str, Any]] = {s: {} for s in _SECTIONS}
    cfg["vehicle"] = _flat_dampers(cfg["vehicle"])
    for key, value in cfg["vehicle"].items():
        if key in _DAMPER_TABLE_KEYS:
            out["vehicle"][key] = _damper_table(f"vehicle.{key}", value)
            continue
        if key not in _VEHICLE_KEYS:
            raise param_error(
                f"vehicle.{key}",
                f"unknown key (expected one of {sorted(_VEHICLE_KEYS)})",
                keyed=True,
            )
        out["vehicle"][key] = _spec(f"vehicle.{key}", value, _VEHICLE_KEYS[key], linked=linked)
    for f in PER_AXLE:
        per_axle = [k for k in (f"{f}_front", f"{f}_rear") if k in out["vehicle"]]
        if f in out["vehicle"] and per_axle:
            raise param_error(
                f"vehicle.{f}",
                f"give {f} (both axles) or {f}_front/{f}_rear, not both: vehicle.{f} and "
                f"vehicle.{per_axle[0]} are given",
                keyed=True,
            )

    for sec, types, default, label in (
        ("controller", {k: dict.fromkeys(v, _FLOAT) for k, v in _CONTROLLER_TYPES.items()},
         "lmfc", "controller"),
        ("road", _ROAD_TYPES, "iso8608", "road"),
    ):  # fmt: skip
        kinds = _spec(f"{sec}.type", cfg[sec].get("type", default), _STR, linked=linked)
        for k in _options(kinds):
            if k not in types:
                raise param_error(
                    f"{sec}.type",
                    f"{k!r} is not a {label} type ({', '.join(types)})",
                    keyed=True,
                )
        out[sec]["type"] = kinds
        allowed: dict[str, str] = {}
        for k in _options(kinds):
            allowed.update(types[k])
        lti = sec == "controller" and "lti" in _options(kinds)
        if lti:
            out[sec].update(_lti_section(cfg[sec]))
        for key, value in cfg[sec].items():
            if key == "type" or (lti and key in _LTI_KEYS):
                continue
            if key not in allowed:
                raise param_error(
                    f"{sec}.{key}",
                    f"unknown key for {sec} type {kinds!r} (expected one of {sorted(allowed)})",
                    keyed=True,
                )
            out[sec][key] = _spec(f"{sec}.{key}", value, allowed[key], linked=linked)

    run = cfg["run"]
    for key, value in run.items():
        if key in _RUN_AXES:
            out["run"][key] = _spec(f"run.{key}", value, _RUN_AXES[key], linked=linked)
        elif key in _RUN_SCALARS:
            out["run"][key] = _spec(f"run.{key}", value, _RUN_SCALARS[key], axis_ok=False)
        elif key == "metrics":  # one list of columns, never an axis
            if not isinstance(value, list) or not value:
                raise param_error("run.metrics", f"{value!r} is invalid: expected a non-empty "
                                  "list of metrics column names", keyed=True)  # fmt: skip
            metric_columns(value, name="run.metrics")
            out["run"]["metrics"] = list(value)
        else:
            allowed_run = sorted({**_RUN_AXES, **_RUN_SCALARS, "metrics": None})
            raise param_error(
                f"run.{key}",
                f"unknown key (expected one of {allowed_run})",
                keyed=True,
            )
    for key, value in _RUN_DEFAULTS.items():
        out["run"].setdefault(key, value)
    if "n_roads" not in out["run"]:
        raise param_error("run.n_roads", "is required (roads per point)", keyed=True)
    for key, lo in (("n_roads", 1), ("seed", 0), ("chunk_roads", 1)):
        if key in out["run"] and out["run"][key] < lo:
            raise param_error(
                f"run.{key}",
                f"{out['run'][key]} is invalid: expected >= {lo}",
                keyed=True,
            )
    if out["run"].get("on_refused", "record") not in ON_REFUSED:
        raise param_error(
            "run.on_refused",
            f"{out['run']['on_refused']!r} is invalid: expected one of "
            f"{', '.join(repr(v) for v in ON_REFUSED)}",
            keyed=True,
        )
    for key in ("speed", "duration", "dt"):
        for v in _options(out["run"][key]):
            if isinstance(v, float) and not v > 0:
                raise param_error(f"run.{key}", f"{v} is invalid: expected > 0", keyed=True)
    for v in _options(out["run"].get("warmup", 0.0)):
        if isinstance(v, float) and v < 0:
            raise param_error("run.warmup", f"{v} is invalid: expected >= 0", keyed=True)

    out["actuator"] = _actuator_section(cfg["actuator"], linked)
    for sec, keys in _HARDWARE.items():
        if sec == "actuator":
            continue
        for key, value in cfg[sec].items():
            if key not in keys:
                raise param_error(
                    f"{sec}.{key}",
                    f"unknown key (expected one of {sorted(keys)})",
                    keyed=True,
                )
            out[sec][key] = _spec(f"{sec}.{key}", value, keys[key], linked=linked)

    for key, value in cfg["sample"].items():
        if key not in _SAMPLE_KEYS:
            raise param_error(
                f"sample.{key}",
                f"unknown key (expected one of {sorted(_SAMPLE_KEYS)})",
                keyed=True,
            )
        out["sample"][key] = _spec(f"sample.{key}", value, _SAMPLE_KEYS[key], axis_ok=False)
    has_range = any(isinstance(v, dict) for s in _SECTIONS for v in out[s].values())
    if has_range:
        if "n" not in out["sample"]:
            raise param_error(
                "sample.n",
                "ranges are given: say how many samples to draw",
                keyed=True,
            )
        if out["sample"]["n"] < 1:
            raise param_error(
                "sample.n",
                f"{out['sample']['n']} is invalid: expected >= 1",
                keyed=True,
            )
        out["sample"].setdefault("seed", 0)
        out["sample"].setdefault("method", "random")
        if out["sample"]["method"] not in SAMPLERS:
            raise param_error(
                "sample.method",
                f"{out['sample']['method']!r} is not one of "
                f"{', '.join(SAMPLERS)}",
                keyed=True,
            )  # fmt: skip
    elif out["sample"]:
        raise param_error(
            "sample",
            "[sample] is given but no key is a range {min, max}",
            keyed=True,
        )
    for sec in _HARDWARE:  # absent or empty: left out, so older studies keep their hash
        if not out[sec]:
            del out[sec]
    if groups:  # absent: left out, so studies without linked axes keep their hash
        _check_zip(groups, out)
        out["zip"] = [list(g) for g in groups]
    return out


def _actuator_section(sec: Mapping[str, Any], linked: frozenset[str]) -> dict[str, Any]:
    """The ``[actuator]`` section checked: its ``type`` (one of :data:`_ACTUATOR_TYPES`, or an
    axis of them) and the keys of its types. A ``type`` that is ``"force"`` alone is left out,
    so that studies from before semi-active dampers keep their hash."""
    kinds = _spec("actuator.type", sec.get("type", _DEFAULT_ACTUATOR), _STR, linked=linked)
    for k in _options(kinds):
        if k not in _ACTUATOR_TYPES:
            raise param_error(
                "actuator.type",
                f"{k!r} is not an actuator type ({', '.join(_ACTUATOR_TYPES)})",
                keyed=True,
            )
    allowed = {k: v for t in _options(kinds) for k, v in _ACTUATOR_TYPES[t].items()}
    only_default = _options(kinds) == [_DEFAULT_ACTUATOR]
    out: dict[str, Any] = {} if only_default else {"type": kinds}
    for key, value in sec.items():
        if key == "type":
            continue
        if key not in allowed:
            owner = [t for t, keys in _ACTUATOR_TYPES.items() if key in keys]
            hint = (f'a key of actuator type {owner[0]!r}, not of {kinds!r} (set actuator.type '
                    f'= "{owner[0]}", or a list of types)' if owner
                    else f"unknown key (expected type or one of {sorted(allowed)})")  # fmt: skip
            raise param_error(f"actuator.{key}", hint, keyed=True)
        out[key] = _spec(f"actuator.{key}", value, allowed[key], linked=linked)
    return out


def _flat_dampers(sec: Mapping[str, Any]) -> dict[str, Any]:
    """A ``[vehicle]`` section with its ``damper_front`` / ``damper_rear`` tables as the flat
    keys ``damper_front_c_rebound`` ..., checked for one form per axle."""
    out: dict[str, Any] = {}
    for key, value in sec.items():
        if key not in DAMPER_FIELDS:
            out[key] = value
            continue
        if value is None:
            continue
        if not isinstance(value, Mapping):
            raise param_error(
                f"vehicle.{key}",
                f"{value!r} is invalid: expected a table of Damper.bilinear's parameters "
                f"({', '.join(_DAMPER_PARAMS)}) or a velocity/force table",
                keyed=True,
            )
        for k, v in value.items():
            if k not in _DAMPER_PARAMS + _DAMPER_TABLE:
                raise param_error(
                    f"vehicle.{key}.{k}",
                    f"unknown key (expected one of {sorted(_DAMPER_PARAMS + _DAMPER_TABLE)})",
                    keyed=True,
                )
            out[f"{key}_{k}"] = v
    for axle in DAMPER_FIELDS:
        given = [k for k in (*_DAMPER_PARAMS, *_DAMPER_TABLE) if f"{axle}_{k}" in out]
        params = [k for k in given if k in _DAMPER_PARAMS]
        table = [k for k in given if k in _DAMPER_TABLE]
        if params and table:
            raise param_error(
                f"vehicle.{axle}",
                f"give Damper.bilinear's parameters or a velocity/force table, not both "
                f"({axle}.{params[0]} and {axle}.{table[0]} are given)",
                keyed=True,
            )
        for need in (("c_compression", "c_rebound") if params else _DAMPER_TABLE if table
                     else ()):  # fmt: skip
            if need not in given:
                raise param_error(
                    f"vehicle.{axle}_{need}",
                    f"is required with {axle}.{given[0]}",
                    keyed=True,
                )
    return out


def _damper_table(key: str, value: Any) -> list[float]:
    """One column of a damper's velocity/force table: a list of real numbers (one curve)."""
    if not isinstance(value, (list, tuple, np.ndarray)) or len(value) == 0:
        raise param_error(key, f"{value!r} is invalid: expected a list of numbers (the "
                          "table's column; one curve, not an axis)", keyed=True)  # fmt: skip
    return [_typed(f"{key}[{i}]", v, _FLOAT) for i, v in enumerate(value)]
def _zip_groups(raw: Any) -> list[tuple[str, ...]]:
    """The top-level ``zip``: groups of ``section.key`` names (lists of strings), each name in
    one group only."""
    if raw is None:
        return []
    if not isinstance(raw, (list, tuple)) or not all(
        isinstance(g, (list, tuple)) and all(isinstance(k, str) for k in g) for g in raw
    ):
        raise param_error(
            "zip",
            f"{raw!r} is invalid: expected a list of groups of axis names, e.g. "
            '[["vehicle.ms", "vehicle.ixx", "vehicle.iyy"]]',
            keyed=True,
        )
    seen: set[str] = set()
    groups = []
    for i, g in enumerate(raw):
        if len(g) < 2:
            raise param_error(f"zip[{i}]", f"{list(g)!r}: a group links at least two axes",
                              keyed=True)  # fmt: skip
        for k in g:
            if k in seen:
                raise param_error(f"zip[{i}]", f"{k} is linked twice (one group per axis)",
                                  keyed=True)  # fmt: skip
            seen.add(k)
        groups.append(tuple(g))
    return groups


def _check_zip(groups: list[tuple[str, ...]], out: Mapping[str, Any]) -> None:
    """Every linked name is a list axis of the study, a group's lists have one length and its
    tuples differ."""
    for i, g in enumerate(groups):
        lists = []
        for k in g:
            sec, _, key = k.partition(".")
            spec = out.get(sec, {}).get(key) if sec in _PARAM_SECTIONS else None
            if not isinstance(spec, list) or (sec == "controller" and key in _LTI_KEYS):
                what = ("a range: ranges are drawn jointly already" if isinstance(spec, dict)
                        else "not set" if spec is None else "a single value")  # fmt: skip
                raise param_error(
                    f"zip[{i}]",
                    f"{k} is {what}; zip links axes (lists) of the study, named section.key",
                    keyed=True,
                )
            lists.append(spec)
        first = len(lists[0])
        for k, spec in zip(g[1:], lists[1:]):
            if len(spec) != first:
                raise param_error(
                    f"zip[{i}]",
                    f"{k} has {len(spec)} values but {g[0]} has {first}: linked axes "
                    "advance together, so their lists need one length",
                    keyed=True,
                )
        tuples = list(zip(*lists))
        if len(set(tuples)) != len(tuples):
            raise param_error(f"zip[{i}]", f"the linked values of {list(g)} repeat a tuple",
                              keyed=True)  # fmt: skip


def _lti_section(sec: Mapping[str, Any]) -> dict[str, Any]:
    """The ``lti`` keys of a controller section, checked and JSON-shaped (matrices as lists
    of float rows, so the normalised config is stored and re-read unchanged)."""
    out: dict[str, Any] = {}
    inline = [k for k in _LTI_MATRICES if k in sec]
    if "matrices" in sec:
        if inline:
            raise param_error(
                f"controller.{inline[0]}",
                "give the matrices either inline (A, B, C, D) or as matrices = file.npz, "
                "not both",
                keyed=True,
            )
        out["matrices"] = _typed("controller.matrices", sec["matrices"], _STR)
    else:
        for k in _LTI_MATRICES:
            if k not in sec:
                raise param_error(
                    f"controller.{k}" if inline else "controller.matrices",
                    "is required for controller type 'lti' (matrices = \"design.npz\" with "
                    "arrays A, B, C, D, or inline A, B, C, D as lists of rows)",
                    keyed=True,
                )
            try:
                arr = np.asarray(sec[k], dtype=np.float64)
            except (TypeError, ValueError):
                arr = None
            if arr is None or arr.ndim != 2:
                raise param_error(
                    f"controller.{k}",
                    f"{sec[k]!r} is invalid: expected a matrix (a list of rows of real "
                    "numbers, all rows of one length)",
                    keyed=True,
                )
            out[k] = arr.tolist()
    meas = sec.get("measurements", [])
    if isinstance(meas, str):
        meas = [meas]
    if not isinstance(meas, (list, tuple)) or not all(isinstance(m, str) for m in meas):
        raise param_error(
            "controller.measurements",
            f"{meas!r} is invalid: expected a list of measurement names",
            keyed=True,
        )
    out["measurements"] = list(meas)
    out["outputs"] = _typed("controller.outputs", sec.get("outputs", "forces"), _STR)
    if "name" in sec:
        out["name"] = _typed("controller.name", sec["name"], _STR)
    return out


def _lti_digest(arrays: Mapping[str, np.ndarray]) -> str:
    """SHA-256 of an LTI design's A, B, C, D by content: shape and float64 bytes of each, so
    the same matrices inline or in any .npz (compressed or not, anywhere) hash alike."""
    h = hashlib.sha256()
    for k in _LTI_MATRICES:
        a = np.ascontiguousarray(arrays[k], dtype="<f8")
        h.update(f"{k}{a.shape}".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def _ROAD_TYPES_KIND(key: str) -> str:
    for fields in _ROAD_TYPES.values():
        if key in fields:
            return fields[key]
    return _FLOAT


def _controller_dict(c: Any) -> dict[str, Any]:
    return _section_from_object("controller", c)
