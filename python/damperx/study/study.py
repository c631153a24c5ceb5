"""A validated parameter study, :class:`Study`: the base scenario and its axes (crossed, or
advanced together where ``zip`` links them) expanded into points (a Vehicle, controller, road
and hardware each), checked up front (every point builds, the engine accepts every point or
it is recorded as refused), keyed by what defines each point and its roads, and planned as
picklable chunk tasks for the workers.

A point's key (:attr:`Study.point_keys`) is the SHA-256 of what its results depend on: the
car, the controller (an LTI design by its matrices' content), the road (a measured profile by
its file's content), speed, duration, step, warm-up, seat, actuator, sensor noise, the
master seed and, when ``[run] metrics`` names them, the columns kept. A (point, road) run is identified by its point's key and its road number, and
its metrics depend on nothing else (the engine's determinism contract: any chunking, thread
count, lane width or batch composition gives the same bits), which is what lets a store grow.
"""

from __future__ import annotations

import dataclasses
import hashlib
import io
import itertools
import json
import math
import os
import tomllib
from collections.abc import Mapping
from typing import Any

import numpy as np

from ..actuator import SensorNoise
from ..batch import _run_batch
from ..crg import read_crg
from ..facts import DEFAULT_SEAT, DEFAULT_WARMUP
from ..errors import param_error, ParameterError, StepSizeError, UnstableDesignError
from ..controllers import LMFC, LTIController
from ..roads import FlatRoad, ProfileRoad
from ..spec import batch_spec
from ..damper import Damper
from ..vehicle import DAMPER_FIELDS, PER_AXLE, Vehicle
from .sampling import _draw, _sampler_id
from .schema import (
    _CONTROLLER_CLASS, _CONTROLLER_FIELDS, _CONTROLLER_TYPES, _HARDWARE, _HARDWARE_COLUMN,
    _OPTIONAL_DEFAULTS, _NOISE_KEYS, _ACTUATOR_CLASS, _ACTUATOR_KEYS, _ACTUATOR_TYPES,
    _DEFAULT_ACTUATOR, _PARAM_SECTIONS, _ROAD_CLASS, _ROAD_COLUMN,
    _ROAD_TYPES, _ROAD_TYPES_KIND, _RUN_OPTIONS, _RUN_SCALARS, _VEHICLE_KEYS, MAX_POINTS,
    _controller_dict, _FLOAT, _LTI_KEYS, _LTI_MATRICES, _lti_digest, _normalise, _options,
    _DAMPER_PARAMS, _DAMPER_TABLE, _DAMPER_TABLE_KEYS,
)  # fmt: skip
from .workers import _road_task

__all__ = ["Study", "read_study"]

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
        (``Vehicle``, ``LMFC``, ``Skyhook``, ``Groundhook``, ``Hybrid``, ``LTIController``,
        ``ISO8608Road``, ``Actuator``, ``SemiActiveDamper``, ``SensorNoise`` ...).

    Attributes
    ----------
    config : dict
        The normalised config (types checked, run defaults filled in).
    points : list of dict
        One per point: every parameter of the point, by result column name (the given
        ``[actuator]`` keys as ``saturation``, ``bandwidth``, ``rate_limit``, ``c_min``,
        ``c_max``, ``response_time``, NaN where the point's actuator type ignores them, and
        its type as ``actuator`` when the study sets one other than ``"force"``; the given
        ``[sensor_noise]`` keys as ``noise_heave`` ...).
    objects : list of tuple
        One ``(Vehicle, controller, road)`` per point.
    hardware : list of tuple
        One ``(actuator, sensor_noise)`` per point: an ``Actuator``, a ``SemiActiveDamper``
        or None (the ideal actuator), and a ``SensorNoise`` or None (exact measurements).
    refused : dict of int to str
        The points the engine refuses (``[run] on_refused = "record"``), each with its reason:
        the error's class, the key it names and its message (an unstable closed loop, a step
        RK4 cannot take, a road the step does not resolve). They are not run; their rows
        carry NaN metrics and this reason in the ``refused`` column.
    n_roads, seed, common_random_numbers, on_refused
        From ``[run]``.

    Raises
    ------
    ParameterError
        Unknown keys, wrong types, out-of-range values (also a Vehicle, controller or road a
        point cannot build), each naming the key as ``section.key``; a point the engine
        refuses when ``on_refused = "error"``, or the first one when every point is refused.
    """

    def __init__(self, config: Mapping[str, Any], base_dir: str | os.PathLike[str] = ".") -> None:
        self.base_dir = os.fspath(base_dir)
        #: Measured profiles of ``road.file``: path as given -> (x, left, right, sha256).
        self._profiles: dict[str, tuple[Any, Any, Any, str]] = {}
        self.config = _normalise(config)
        #: The ``lti`` design (one LTIController for every lti point) and its content digest.
        self._lti: tuple[LTIController, str] | None = self._lti_design()
        run = self.config["run"]
        self.n_roads: int = run["n_roads"]
        self.seed: int = run["seed"]
        self.common_random_numbers: bool = run["common_random_numbers"]
        self.chunk_roads: int | None = run.get("chunk_roads")
        self.on_refused: str = run.get("on_refused", "record")
        self.refused: dict[int, str] = {}
        #: The error of each refused point (raised when every point is refused).
        self._refusals: dict[int, ParameterError] = {}
        #: The controller fields of points whose controller cannot be built (refused).
        self._unbuilt: dict[int, dict[str, Any]] = {}
        self._keys: list[str] | None = None
        self._groups: list[tuple[Any, ...]] | None = None
        self.points, self.objects, self.hardware = self._expand()
        self._default_warmups()
        self._check_steps()
        if len(self.refused) == self.n_points:  # nothing would run: the study is wrong
            raise self._refusals[min(self._refusals)]

    @classmethod
    def from_toml(cls, path: str | os.PathLike[str]) -> Study:
        """Read a study from a TOML file (errors name the key)."""
        with open(path, "rb") as f:
            try:
                raw = tomllib.load(f)
            except tomllib.TOMLDecodeError as e:
                raise param_error(
                    "config",
                    f"{os.fspath(path)} is not valid TOML: {e}",
                    keyed=True,
                ) from None
        # a profile file named in the TOML is relative to the TOML's directory
        return cls(raw, base_dir=os.path.dirname(os.path.abspath(path)))

    @property
    def hash(self) -> str:
        """SHA-256 of the normalised config: equal hashes give equal results.

        A measured profile enters by the SHA-256 of its contents, not its path, so an edited
        file makes another study and a moved one the same study; so do an ``lti``
        controller's matrices, inline or from ``controller.matrices``.
        """
        config = self.config
        if self._profiles:
            config = {**config, "road": dict(config["road"])}
            files = config["road"]["file"]
            digest = {f: self._profiles[f][3] for f in _options(files)}
            config["road"]["file"] = ([digest[f] for f in files] if isinstance(files, list)
                                      else digest[files])  # fmt: skip
        if self._lti is not None:  # the matrices by content, not as a path or a text form
            ctrl = {k: v for k, v in config["controller"].items()
                    if k not in (*_LTI_MATRICES, "matrices")}  # fmt: skip
            config = {**config, "controller": {**ctrl, "lti_sha256": self._lti[1]}}
        if self.sampler is not None:
            config = {**config, "sampler": self.sampler}
        # how the study runs (chunking, refused points) does not change a result
        config = {**config, "run": {k: v for k, v in config["run"].items()
                                    if k not in _RUN_OPTIONS}}  # fmt: skip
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
                if sec == "controller" and key in _LTI_KEYS:  # one design, not an axis
                    continue
                if sec == "vehicle" and key in _DAMPER_TABLE_KEYS:  # one curve, not an axis
                    continue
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

    def _units(
        self, axes: list[tuple[str, str, list[Any]]]
    ) -> list[list[tuple[str, str, list[Any]]]]:
        """The axes as the product's factors: one axis alone, or a ``zip`` group of linked
        axes (at the place of its first member in the axis order)."""
        group_of = {k: i for i, g in enumerate(self.config.get("zip", [])) for k in g}
        units: list[list[tuple[str, str, list[Any]]]] = []
        at: dict[int, int] = {}
        for a in axes:
            g = group_of.get(f"{a[0]}.{a[1]}")
            if g is None:
                units.append([a])
            elif g in at:
                units[at[g]].append(a)
            else:
                at[g] = len(units)
                units.append([a])
        return units

    def _expand(
        self,
    ) -> tuple[list[dict[str, Any]], list[tuple[Any, ...]], list[tuple[Any, Any]]]:
        axes, ranges = self._axes()
        units = self._units(axes)
        n_samples = self.config["sample"]["n"] if ranges else 1
        total = math.prod(len(u[0][2]) for u in units) * n_samples
        if total > MAX_POINTS:
            sizes = ", ".join("/".join(f"{a[0]}.{a[1]}" for a in u) + f": {len(u[0][2])}"
                              for u in units)  # fmt: skip
            if ranges:
                sizes += f", sample.n: {n_samples}"
            biggest = max(axes, key=lambda a: len(a[2])) if axes else None
            key = f"{biggest[0]}.{biggest[1]}" if biggest else "sample.n"
            raise param_error(
                key,
                f"the study has {total:,} points, more than {MAX_POINTS:,} "
                f"({sizes}): sample the space (a range with [sample] n) "
                "or split the study",
                keyed=True,
            )  # fmt: skip
        fixed = {
            (sec, key): spec
            for sec in self._sections()
            for key, spec in self.config[sec].items()
            if (not isinstance(spec, (list, dict))
                or (sec == "vehicle" and key in _DAMPER_TABLE_KEYS))
            and key not in _RUN_SCALARS and not (sec == "controller" and key in _LTI_KEYS)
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
        # each factor's values: one tuple per step (a linked group's members advance together)
        factors = [list(zip(*[a[2] for a in u])) for u in units]
        for combo in itertools.product(*factors):
            for sample in samples:
                vals = dict(fixed)
                for u, step in zip(units, combo):
                    vals.update({(a[0], a[1]): v for a, v in zip(u, step)})
                vals.update(sample)
                point, obj, hw, refusal = self._point(
                    vals, ctrl_cols, road_keys, DEFAULT_SEAT, len(points)
                )
                key = tuple(
                    (k, None if isinstance(v, float) and math.isnan(v) else v)
                    for k, v in point.items()
                )
                if key in seen:  # a field irrelevant to this point's type: same point
                    continue
                seen.add(key)
                if refusal is not None:
                    err, fields = refusal
                    self._refuse(len(points), err)
                    self._unbuilt[len(points)] = fields
                points.append(point)
                objects.append(obj)
                hardware.append(hw)
        return points, objects, hardware

    def _refuse(self, p: int, err: ParameterError) -> None:
        """Record point ``p`` as refused by ``err`` (a keyed error naming ``section.key``)."""
        self._refusals[p] = err
        text = str(err)
        prefix = f"{err.parameter}: "
        body = text[len(prefix):] if text.startswith(prefix) else text
        body = body.split(" (at point ")[0]  # the point's parameters are its row's columns
        self.refused[p] = f"{type(err).__name__} ({err.parameter}): {body}"

    def _point(
        self,
        vals: dict[tuple[str, str], Any],
        ctrl_cols: list[str],
        road_keys: list[str],
        seat: tuple[float, float],
        index: int,
    ) -> tuple[dict[str, Any], tuple[Any, ...], tuple[Any, Any], Any]:
        """A point's columns, objects and hardware, and (error, controller fields) when its
        controller is an unstable design the study records as refused (else None)."""
        def sec(name: str) -> dict[str, Any]:
            return {k: v for (s, k), v in vals.items() if s == name}

        def build(section: str, fn: Any, kwargs: dict[str, Any], alias: dict[str, str]) -> Any:
            try:
                return fn(**kwargs)
            except ParameterError as e:
                back = {v: k for k, v in alias.items()}
                name = f"{section}.{back.get(e.parameter or '', e.parameter)}"
                where = ", ".join(f"{s}.{k} = {v!r}" for (s, k), v in vals.items())
                raise param_error(
                    name,
                    f"{e} (at point {index}: {where})",
                    type(e),
                    keyed=True,
                ) from None

        vfields = sec("vehicle")
        if vfields.get("travel_limit") == math.inf:
            vfields["travel_limit"] = None
        # Per-axle keys make the field's (front, rear) pair, a missing axle at its default; an
        # error names the key of the axle at fault (ct may be 0, mu and kt must be > 0).
        axle_keys: dict[str, str] = {}
        for f in PER_AXLE:
            keys = (f"{f}_front", f"{f}_rear")
            if any(k in vfields for k in keys):
                pair = tuple(vfields.pop(k, getattr(Vehicle, f)) for k in keys)
                vfields[f] = pair
                ok = (lambda v: v >= 0) if f == "ct" else (lambda v: v > 0)
                axle_keys[keys[0] if not ok(pair[0]) else keys[1]] = f
        # A damper's keys make its Damper (bilinear parameters or a table); an error names the
        # flat key at fault.
        damper_cols: dict[str, float] = {}
        for axle in DAMPER_FIELDS:
            params = {k: vfields.pop(f"{axle}_{k}") for k in _DAMPER_PARAMS
                      if f"{axle}_{k}" in vfields}  # fmt: skip
            table = {k: vfields.pop(f"{axle}_{k}") for k in _DAMPER_TABLE
                     if f"{axle}_{k}" in vfields}  # fmt: skip
            keys_of = {f"{axle}_{k}": k for k in (*params, *table)}
            if params:
                vfields[axle] = build("vehicle", Damper.bilinear, params, keys_of)
                damper_cols.update({f"{axle}_{k}": v for k, v in params.items()})
            elif table:
                vfields[axle] = build("vehicle", Damper, table, keys_of)
        vehicle = build("vehicle", Vehicle, vfields, axle_keys)
        c = sec("controller")
        ctype = c.pop("type")
        fields = {k: v for k, v in c.items() if k in _CONTROLLER_TYPES[ctype]}
        if ctype == "lmfc" and "bm" not in fields:
            fields["bm"] = -fields.get("am", LMFC.am)  # unit DC gain, as in Table 2
        refusal = None
        if ctype == "lti":
            assert self._lti is not None  # built by __init__ whenever "lti" is a type
            controller = self._lti[0]
        else:
            try:
                controller = build("controller", _CONTROLLER_CLASS[ctype], fields, {})
            except UnstableDesignError as e:  # e.g. LMFC gains whose error dynamics grow
                if self.on_refused != "record":
                    raise
                cls = _CONTROLLER_CLASS[ctype]
                full = {k: float(fields.get(k, getattr(cls, k)))
                        for k in _CONTROLLER_TYPES[ctype]}  # fmt: skip
                controller, refusal = None, (e, {"type": ctype, **full})
        r = sec("road")
        rtype = r.pop("type")
        rfields = {k: v for k, v in r.items() if k in _ROAD_TYPES[rtype]}
        if "class" in rfields:
            rfields["road_class"] = rfields.pop("class")
        if rtype == "profile":
            if "file" not in rfields:
                raise param_error(
                    "road.file",
                    "is required for road type 'profile' (a CSV of x, "
                    "left, right in metres)",
                    keyed=True,
                )  # fmt: skip
            if _is_crg(rfields["file"]):
                rfields.setdefault("offset", 0.0)
                x, left, right, crg_outside = self._crg_tracks(rfields["file"],
                                                               rfields["offset"],
                                                               vehicle.track)  # fmt: skip
            elif "offset" in rfields:
                raise param_error(
                    "road.offset",
                    "is for OpenCRG files (.crg) only: a CSV profile "
                    "gives its two tracks",
                    keyed=True,
                )  # fmt: skip
            else:
                x, left, right, _ = self._profile(rfields["file"])
                crg_outside = None
            kw = {k: rfields[k] for k in ("outside", "datum") if k in rfields}
            if crg_outside is not None:
                kw.setdefault("outside", crg_outside)
            road = build("road", ProfileRoad, {"x": x, "left": left, "right": right, **kw}, {})
        else:
            road = build("road", _ROAD_CLASS[rtype], rfields, {"class": "road_class"})
        run = sec("run")
        # NaN: the engine's default for the point's run, resolved once the points are built
        # (Study._default_warmups)
        warmup = run.get("warmup", math.nan if rtype == "iso8608" else 0.0)

        point: dict[str, Any] = {}
        for k, v in dataclasses.asdict(vehicle).items():
            if k in DAMPER_FIELDS:  # a curve's parameters are its columns (a table has none)
                point.update({c: x for c, x in damper_cols.items() if c.startswith(k)})
            elif k in axle_keys.values():
                point[f"{k}_front"], point[f"{k}_rear"] = v
            elif k not in _OPTIONAL_DEFAULTS or k in self.config["vehicle"]:
                point[k] = v
        if "travel_limit" in point and point["travel_limit"] is None:
            point["travel_limit"] = math.inf
        point["controller"] = ctype
        gains = refusal[1] if refusal is not None else {
            k: getattr(controller, k) for k in _CONTROLLER_TYPES[ctype]}  # fmt: skip
        for k in ctrl_cols:
            point[k] = float(gains[k]) if k in _CONTROLLER_TYPES[ctype] else math.nan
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
            atype = a.pop("type", _DEFAULT_ACTUATOR)
            # the keys of the point's type; those of another type in an axis of types are
            # ignored (NaN columns), as a controller type ignores the others' fields
            mine = {k: v for k, v in a.items() if k in _ACTUATOR_TYPES[atype]}
            if atype == "force":
                mine = {k: None if v == math.inf else v for k, v in mine.items()}
                obj = build("actuator", _ACTUATOR_CLASS[atype], mine, {})
                # all limits inf: the ideal actuator, exactly as batch(actuator=None) runs it
                actuator = obj if any(v is not None for v in mine.values()) else None
            else:  # a semi-active damper is never the ideal actuator, whatever its range
                actuator = build("actuator", _ACTUATOR_CLASS[atype], mine, {})
            if "type" in self.config["actuator"]:
                point["actuator"] = atype
            for k in _ACTUATOR_KEYS:
                if k in a:
                    point[k] = a[k] if k in _ACTUATOR_TYPES[atype] else math.nan
        if "sensor_noise" in self.config:
            n = sec("sensor_noise")
            obj = build("sensor_noise", SensorNoise, n, {})
            noise = obj if any(v != 0.0 for k, v in n.items() if k != "bandwidth") else None
            for k in _NOISE_KEYS:
                if k in n:
                    point[_HARDWARE_COLUMN["sensor_noise", k]] = n[k]
        return point, (vehicle, controller, road), (actuator, noise), refusal

    def _default_warmups(self) -> None:
        """Give each point without a ``run.warmup`` the warm-up :func:`damperx.batch` gives its
        run by default (the engine's rule: none where the run starts exactly stationary, else
        1 s on a random road), once per distinct car, controller and hardware."""
        found: dict[tuple[Any, ...], float] = {}
        for i, p in enumerate(self.points):
            if not math.isnan(p["warmup"]):
                continue
            car, ctrl, road = self.objects[i]
            act, noise = self.hardware[i]
            key = (car, ctrl, act, noise)
            if key not in found:
                try:
                    *_, found[key] = batch_spec(
                        car, ctrl, road, 1, self.seed, p["speed"], p["duration"], p["dt"], [],
                        1, None, (p["seat_x"], p["seat_y"]), 8, 0, act, noise, warn=False,
                    )  # fmt: skip
                except (ParameterError, TypeError):  # refused below, or its controller unbuilt
                    found[key] = DEFAULT_WARMUP
            p["warmup"] = found[key]

    def _check_steps(self) -> None:
        """Probe, before any work, every point for what the engine would refuse: a dt RK4
        cannot integrate, an unstable closed loop, a sensor-noise band or a fixed road the
        step does not resolve. A refused point is recorded (``on_refused = "record"``) or
        raised (``"error"``), naming it."""
        # a probe is a check, not a result: no validity warning from it
        # an actuator's force lag adds a fast mode, the noise band and a fixed road's shortest
        # wavelength must be resolved: hardware and fixed roads are part of the probe
        by_call: dict[tuple[Any, ...], list[int]] = {}
        # points with equal (car, controller, dt, speed, hardware, fixed road) share a verdict:
        # the first of them is probed for all
        alike: dict[tuple[Any, ...], list[int]] = {}
        for i, (p, (car, ctrl, _)) in enumerate(zip(self.points, self.objects)):
            if i in self.refused:  # its controller could not be built
                continue
            act, noise = self.hardware[i]
            road = self._fixed_road(i)
            key = (car, ctrl, p["dt"], p["speed"], act, noise, road)
            if key not in alike:
                alike[key] = []
                by_call.setdefault((p["dt"], act, noise, road), []).append(i)
            alike[key].append(i)
        first_of = {members[0]: members for members in alike.values()}
        for (dt, act, noise, road), idx in by_call.items():
            probe_road = FlatRoad() if road is None else self.objects[idx[0]][2]
            try:
                self._probe(_run_batch, probe_road, dt, idx, act, noise)
                continue
            except ParameterError:
                pass
            failed = False
            for i in idx:  # probe each point, to name those that fail
                try:
                    self._probe(_run_batch, probe_road, dt, [i], act, noise)
                except ParameterError as e:
                    failed = True
                    if self.on_refused == "error":
                        raise self._named(i, e) from None
                    for j in first_of[i]:
                        self._refuse(j, self._named(j, e))
            if not failed:  # the group fails but no point alone does: not a point's fault
                self._probe(_run_batch, probe_road, dt, idx, act, noise)

    def _fixed_road(self, i: int) -> Any:
        p = self.points[i]
        return self.group_key(i)[0] if p["road_type"] in ("sine", "bump", "profile") else None

    def _named(self, i: int, e: ParameterError) -> ParameterError:
        """The engine's refusal ``e`` of point ``i`` as a keyed study error (``run.dt``,
        ``controller``, ``vehicle.ms`` ...) naming the point."""
        if e.parameter is not None and "." in e.parameter:  # already a study key
            key = e.parameter
        elif isinstance(e, StepSizeError):
            key = "run.dt"
        elif isinstance(e, UnstableDesignError) and e.parameter == "controller":
            key = "controller"
        elif e.parameter in _VEHICLE_KEYS or e.parameter in DAMPER_FIELDS:
            key = f"vehicle.{e.parameter}"
        elif e.parameter in _ACTUATOR_TYPES["semi_active"]:  # e.g. a lag the step misses
            key = f"actuator.{e.parameter}"
        else:
            key = f"run.{e.parameter}"
        text = str(e)
        if text.startswith(f"{key}: "):
            text = text[len(key) + 2:].split(" (at point ")[0]
        err = param_error(key, f"{text} (at point {i}: {self.points[i]})", type(e), keyed=True)
        for attr in ("mode", "eigenvalue"):
            if getattr(e, attr, None) is not None:
                setattr(err, attr, getattr(e, attr))
        return err

    def _probe(
        self, batch: Any, road: Any, dt: float, idx: list[int], actuator: Any, noise: Any
    ) -> None:
        cars = [self.objects[i][0] for i in idx]
        ctrls = [self.objects[i][1] for i in idx]
        speeds = [self.points[i]["speed"] for i in idx]
        _run_batch(cars, ctrls, road, n_roads=len(idx), speed=speeds, duration=dt, dt=dt,
              warmup=0.0, progress=False, threads=1, actuator=actuator,
              sensor_noise=noise, warn=False)  # fmt: skip

    def _lti_design(self) -> tuple[LTIController, str] | None:
        """The ``lti`` controller of the study (None without one) and its matrices' digest;
        a ``controller.matrices`` file is read once, relative to :attr:`base_dir`."""
        c = self.config["controller"]
        if "lti" not in _options(c["type"]):
            return None
        if "matrices" in c:
            file = c["matrices"]
            path = os.path.join(self.base_dir, os.path.expanduser(file))
            try:
                with np.load(path, allow_pickle=False) as npz:
                    missing = [k for k in _LTI_MATRICES if k not in npz.files]
                    if missing:
                        raise param_error(
                            "controller.matrices",
                            f"{file!r} has no array {missing[0]!r} (it holds "
                            f"{sorted(npz.files)}; an LTI design needs A, B, C, D)",
                            keyed=True,
                        )  # fmt: skip
                    arrays = {k: np.asarray(npz[k], dtype=np.float64) for k in _LTI_MATRICES}
            except OSError as e:
                raise param_error(
                    "controller.matrices",
                    f"{file!r} cannot be read: {e.strerror or e}",
                    keyed=True,
                ) from None
            except ValueError as e:  # not an .npz (or an object array needing pickle)
                if isinstance(e, ParameterError):
                    raise
                raise param_error(
                    "controller.matrices",
                    f"{file!r} is not an .npz of numeric arrays A, B, C, D: {e}",
                    keyed=True,
                ) from None
            where = f" (from {file!r})"
        else:
            arrays = {k: np.asarray(c[k], dtype=np.float64) for k in _LTI_MATRICES}
            where = ""
        try:
            ctrl = LTIController(**arrays, measurements=c["measurements"],
                                 outputs=c["outputs"], name=c.get("name"))  # fmt: skip
        except ParameterError as e:
            raise param_error(f"controller.{e.parameter}", f"{e}{where}", type(e),
                              keyed=True) from None  # fmt: skip
        return ctrl, _lti_digest(arrays)

    def _profile(self, file: str) -> tuple[Any, Any, Any, str]:
        """The (x, left, right, sha256) of a CSV profile, read once per study."""
        if file not in self._profiles:
            path = os.path.join(self.base_dir, os.path.expanduser(file))
            try:
                with open(path, "rb") as f:
                    data = f.read()
            except OSError as e:
                raise param_error(
                    "road.file",
                    f"{file!r} cannot be read: {e.strerror}",
                    keyed=True,
                ) from None
            rows = _read_profile_csv(data, file)
            self._profiles[file] = (*rows, hashlib.sha256(data).hexdigest())
        return self._profiles[file]

    def _crg_tracks(self, file: str, offset: float, track: float) -> tuple[Any, Any, Any, Any]:
        """The (x, left, right) of an OpenCRG file's tracks at ``offset -+ track/2``, and
        the ``outside`` its options ask for (None: no preference)."""
        if file not in self._profiles:
            path = os.path.join(self.base_dir, os.path.expanduser(file))
            try:
                surface = read_crg(path)
                # the study is the contents of every file read: a reference and its target
                digest = hashlib.sha256()
                for name in surface.files:
                    with open(name, "rb") as f:
                        digest.update(f.read())
            except OSError as e:
                raise param_error(
                    "road.file",
                    f"{file!r} cannot be read: {e.strerror}",
                    keyed=True,
                ) from None
            except ParameterError as e:
                raise param_error("road.file", str(e), keyed=True) from None
            self._profiles[file] = (surface, None, None, digest.hexdigest())
        surface = self._profiles[file][0]
        try:
            left, right = surface.tracks(offset + track / 2, offset - track / 2)
        except ParameterError as e:
            raise param_error(
                "road.offset" if e.parameter == "offset" else "road.file",
                str(e),
                keyed=True,
            ) from None
        return surface.u - surface.u[0], left, right, surface.outside

    # ----- planning -------------------------------------------------------------------------
    def group_key(self, p: int) -> tuple[Any, ...]:
        """Points with equal keys can share one ``damperx.batch`` call (computed once per
        point: the plan, the checks and the point keys all ask)."""
        if self._groups is None:
            self._groups = [self._group_key(q) for q in range(self.n_points)]
        return self._groups[p]

    def _group_key(self, p: int) -> tuple[Any, ...]:
        pt = self.points[p]
        road = self.objects[p][2]
        track = pt["track"] if pt["road_type"] == "iso8608" else None
        if pt["road_type"] == "profile":  # arrays: keyed by content, not by value
            native = {"profile": self._profiles[pt["profile_file"]][3], "outside": road.outside,
                      "datum": road.datum}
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

    def first_road(self, p: int) -> int:
        """Number of point ``p``'s first road: 0 with common random numbers (every point
        drives roads ``0 .. n_roads - 1``), else ``p * n_roads``."""
        return 0 if self.common_random_numbers else p * self.n_roads

    @property
    def point_keys(self) -> list[str]:
        """Each point's key: what its results depend on, hashed (see the module docs)."""
        if self._keys is None:
            self._keys = [self._point_key(p) for p in range(self.n_points)]
        return self._keys

    def _point_key(self, p: int) -> str:
        pt = self.points[p]
        car, ctrl, _ = self.objects[p]
        if p in self._unbuilt:
            controller: Any = self._unbuilt[p]
        elif isinstance(ctrl, LTIController):  # by content: the design, not its label
            assert self._lti is not None
            controller = {"type": "lti", "sha256": self._lti[1],
                          "measurements": list(ctrl.measurements), "outputs": ctrl.outputs}
        else:
            controller = _controller_dict(ctrl)
        road, duration, dt, warmup, seat_x, seat_y, hw = self.group_key(p)
        what = {"car": dataclasses.asdict(car), "controller": controller, "road": road,
                "speed": pt["speed"], "duration": duration, "dt": dt, "warmup": warmup,
                "seat": [seat_x, seat_y], "hardware": hw, "seed": self.seed}  # fmt: skip
        if "metrics" in self.config["run"]:  # its columns are a part of its results
            what["metrics"] = self.config["run"]["metrics"]
        text = json.dumps(what, sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:32]

    def run_slots(self) -> np.ndarray:
        """The global slots (``point * n_roads + j``) to run: every slot of a point not
        refused, in order."""
        runs = np.setdiff1d(np.arange(self.n_points), np.fromiter(self.refused, np.int64))
        return (runs[:, None] * self.n_roads + np.arange(self.n_roads)).reshape(-1)

    def auto_chunk_roads(self) -> int:
        """Roads per chunk: ~2e7 RK4 road-steps (about a second on 2 cores), and at least
        ~64 chunks for a large sweep, but never fewer than 8 roads."""
        steps = max((p["duration"] + p["warmup"]) / p["dt"] for p in self.points)
        total = self.n_points * self.n_roads
        by_cost = int(2e7 // max(steps, 1.0))
        return int(max(8, min(by_cost, 4096, math.ceil(total / 64))))

    def plan(self, chunk_roads: int, slots: Any = None) -> list[dict[str, Any]]:
        """Picklable task descriptions, one per chunk of ``chunk_roads`` consecutive slots of
        ``slots`` (default :meth:`run_slots`), in order. A chunk is named by its runs (the
        SHA-256 of their point keys and road numbers), so the same runs make the same chunk
        whatever study plans them."""
        slots = self.run_slots() if slots is None else np.asarray(slots, dtype=np.int64)
        keys = [self.group_key(p) for p in range(self.n_points)]
        point_keys = self.point_keys
        # road numbers matter for a random road, and for sensor noise (stream first_road + i)
        random_road = [pt["road_type"] == "iso8608" or self.hardware[p][1] is not None
                       for p, pt in enumerate(self.points)]  # fmt: skip
        tasks = []
        for start in range(0, len(slots), chunk_roads):
            part = slots[start:start + chunk_roads].tolist()
            calls: list[dict[str, Any]] = []
            cur: dict[str, Any] | None = None
            name = hashlib.sha256()
            for s in part:
                p = s // self.n_roads
                r = self.road_index(s)
                name.update(f"{point_keys[p]}:{r};".encode())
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
            tasks.append({"chunk": name.hexdigest()[:16], "slots": part,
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
            "actuator": _actuator_task(actuator),
            "sensor_noise": None if noise is None else dataclasses.asdict(noise),
            "metrics": self.config["run"].get("metrics"),
        }

    def __repr__(self) -> str:
        return f"Study({self.n_points} points x {self.n_roads} roads, seed {self.seed})"


def _actuator_task(actuator: Any) -> dict[str, Any] | None:
    """A point's actuator for a worker: its type (a key of ``_ACTUATOR_CLASS``) and fields."""
    if actuator is None:
        return None
    kind = next(k for k, cls in _ACTUATOR_CLASS.items() if type(actuator) is cls)
    return {"type": kind, **dataclasses.asdict(actuator)}


def _is_crg(file: str) -> bool:
    return file.lower().endswith(".crg")


def _read_profile_csv(data: bytes, file: str) -> tuple[Any, Any, Any]:
    """Columns x, left, right (m) of a comma-separated profile; one header line and ``#``
    comments are allowed."""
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
        raise param_error(
            "road.file",
            f"{file!r} is not a CSV of numbers: {e}",
            keyed=True,
        ) from None
    if arr.shape[0] < 2 or arr.shape[1] != 3:
        raise param_error(
            "road.file",
            f"{file!r} needs >= 2 rows of 3 columns (x, left, right), "
            f"got shape {arr.shape}",
            keyed=True,
        )  # fmt: skip
    return arr[:, 0].copy(), arr[:, 1].copy(), arr[:, 2].copy()


def read_study(path: str | os.PathLike[str]) -> Study:
    """The :class:`Study` of a TOML file (see :class:`Study` for its shape)."""
    return Study.from_toml(path)
