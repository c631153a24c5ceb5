"""The native spec layer: damperx's input objects checked and assembled into the specs the
engine takes (``_native.pyi``'s TypedDicts): the hardware of a run, and a batch's spec with the
notes the engine gives before it runs (the start it resolves to, stationarity, road extent).
Shared by :func:`damperx.simulate` (a random-road run is a one-road batch) and
:func:`damperx.batch`."""

from __future__ import annotations

import contextlib
import math
import warnings
from collections.abc import Iterator, Sequence
from typing import Any

from . import _native
from .controllers import CONTROL_LAWS
from .errors import NonStationaryWarning, ParameterError, check_int, check_real, param_error
from .facts import CORNERS, DEFAULT_SEAT, METRIC_GROUPS, RECORDABLE
from .actuator import ACTUATORS, SensorNoise
from .roads import BumpRoad, FlatRoad, ISO8608Road, ProfileRoad, RoadExtentWarning, SineRoad
from .seeding import master_seed
from .units import current_name
from .vehicle import Vehicle

__all__ = ["DEFAULT_SEAT", "RECORDABLE", "hardware_spec", "batch_spec", "divergence_text",
           "nonstationary_text", "dt_error", "naming_dt", "metric_columns", "FRAME_COLUMNS"]  # fmt: skip

#: Columns of a metrics frame that the engine does not stream, in the order
#: ``Batch._presentation`` gives them: the comfort label (from ``comfort_level``) and the
#: divergence flag and reason (always in the frame).
FRAME_COLUMNS = ("comfort", "diverged", "divergence")


def metric_columns(
    metrics: Any, stacklevel: int = 4, name: str = "metrics"
) -> tuple[list[str], list[str]] | tuple[None, None]:
    """``batch(metrics=...)`` checked: the columns the frame shows (the names given, old
    spellings renamed, duplicates dropped, ``diverged`` and ``divergence`` always) and the
    engine columns to stream for them, which add ``comfort_level`` under the ``comfort``
    label and the ``liftoff_fraction_*`` the model-validity check reads. ``(None, None)``
    for every column. Errors name ``name`` (a study's ``run.metrics``)."""
    if metrics is None:
        return None, None
    if isinstance(metrics, str):
        metrics = [metrics]
    if not isinstance(metrics, Sequence) or not metrics:
        raise param_error(
            name,
            f"{name} = {metrics!r} is invalid: expected a non-empty list of column names "
            "(damperx.METRIC_NAMES, or 'comfort')",
        )
    shown: list[str] = []
    for m in metrics:
        column = current_name(m, stacklevel)
        if not isinstance(column, str) or (column not in METRIC_GROUPS
                                           and column not in FRAME_COLUMNS):  # fmt: skip
            raise param_error(
                name,
                f"{name}: {m!r} is not a metrics column (damperx.METRIC_NAMES lists the "
                "engine's; 'comfort' is the ISO 2631 label)",
            )
        if column not in shown:
            shown.append(column)
    for flag in ("diverged", "divergence"):
        if flag not in shown:
            shown.append(flag)
    streamed = [n for n in shown if n in METRIC_GROUPS]
    extra = ["comfort_level"] if "comfort" in shown else []
    extra += [f"liftoff_fraction_{c}" for c in CORNERS]
    streamed += [n for n in extra if n not in streamed]
    return shown, streamed


_CONTROLLERS = CONTROL_LAWS

_ROADS = (ISO8608Road, FlatRoad, SineRoad, BumpRoad, ProfileRoad)


def _expect(name: str, value: object, kinds: tuple[type, ...]) -> None:
    if not isinstance(value, kinds):
        allowed = ", ".join(k.__name__ for k in kinds)
        raise param_error(name, f"{name} must be one of {allowed}, got {type(value).__name__}")


def _per_road(name: str, value: Any, kinds: tuple[type, ...], n_roads: int) -> list[Any]:
    items = list(value) if isinstance(value, Sequence) and not isinstance(value, str) else [value]
    if len(items) not in (1, n_roads):
        raise param_error(name, f"{name}: needs one entry or n_roads = {n_roads}, got {len(items)}")
    for it in items:
        _expect(name, it, kinds)
    return items


def hardware_spec(
    actuator: Actuator | SemiActiveDamper | None, noise: SensorNoise | None, noise_seed: int = 0
) -> dict[str, Any] | None:
    """The binding's hardware spec, or None for the ideal case."""
    if actuator is None and noise is None:
        return None
    return {
        "actuator": None if actuator is None else actuator._spec(),
        "sensor_noise": None if noise is None else noise._spec(_seed(noise_seed)),
    }


def _seed(value: object) -> int:
    return master_seed(value, "noise_seed")


def divergence_text(diverged: Any) -> str | None:
    """The message of a replay's ``diverged`` entry, or None for a road that did not."""
    return None if not diverged else f"diverged at t = {diverged[0][1]:g} s: {diverged[0][2]}"


def batch_spec(
    car: Any,
    controller: Any,
    road: Any,
    n_roads: Any,
    seed: Any,
    speed: Any,
    duration: Any,
    dt: Any,
    record: Sequence[str] | None,
    decimate: Any,
    warmup: Any,
    seat: tuple[float, float],
    lanes: Any,
    first_road: Any,
    actuator: Any,
    sensor_noise: Any,
    noise_seed: Any = None,
    start: Any = None,
    stacklevel: int = 3,
    warn: bool = True,
    metrics: Any = None,
) -> tuple[dict[str, Any], list[Any], list[Any], list[float], float]:
    """The checked native spec of a batch (shared by :func:`batch` and random-road
    :func:`damperx.simulate`), with the per-road cars, controllers, speeds and the warm-up;
    ``spec["notes"]`` holds what the engine notes before running it (``_native.check_batch``).
    Warns (at ``stacklevel`` of the caller's caller) when the statistics may not be stationary
    or a run drives past its road's length, unless ``warn`` is False (a sweep's workers: the
    sweep warns once for all, naming the point). ``metrics``: see :func:`metric_columns`;
    ``spec["shown"]`` holds the frame's columns (None: every column)."""
    n_roads = check_int("n_roads", n_roads, 1)
    shown, streamed = metric_columns(metrics, stacklevel + 1)
    seed = master_seed(seed)
    first_road = check_int("first_road", first_road, 0)
    decimate = check_int("decimate", decimate, 1)
    lanes = check_int("lanes", lanes, 1)
    cars = _per_road("car", car, (Vehicle,), n_roads)
    ctrls = _per_road("controller", controller, _CONTROLLERS, n_roads)
    _expect("road", road, _ROADS)
    speeds = speed if isinstance(speed, Sequence) else [speed]
    speeds = [check_real("speed", s) for s in speeds]
    if len(speeds) not in (1, n_roads):
        raise param_error("speed", f"speed: needs one value or n_roads = {n_roads}")
    rec = [current_name(q, stacklevel) for q in record or []]
    for q in rec:
        if q not in RECORDABLE:
            raise param_error("record", f"record: {q!r} is not one of {sorted(RECORDABLE)}")
    duration = check_real("duration", duration)
    dt = check_real("dt", dt)
    # None: the engine's default (none where every run starts exactly stationary, else 1 s
    # on a random road), read back from check_batch below.
    if warmup is not None:
        warmup = check_real("warmup", warmup)
    if isinstance(road, ProfileRoad) and (warn or road.outside == "error"):
        road._check_extent(max(speeds) * ((warmup or 0.0) + duration), stacklevel=5)
    if isinstance(road, ISO8608Road):
        if road.coherence == "isotropic" and road.track_width is None:
            tracks = {c.track for c in cars}
            if len(tracks) > 1:
                raise param_error(
                    "track_width",
                    "cars with different track widths share one random road: give "
                    "ISO8608Road(track_width=...)",
                )
        road_native = road._spec(cars[0].track)
    else:
        road_native = road._to_native()
    if actuator is not None:
        _expect("actuator", actuator, ACTUATORS)
    if sensor_noise is not None:
        _expect("sensor_noise", sensor_noise, (SensorNoise,))
    if start is not None and start not in ("stationary", "rest"):
        raise param_error(
            "start",
            f"start = {start!r} is invalid: expected 'stationary', 'rest' or None",
        )
    spec = {
        "hardware": hardware_spec(
            actuator,
            sensor_noise,
            seed if noise_seed is None else master_seed(noise_seed, "noise_seed"),
        ),
        "vehicles": [c._to_native() for c in cars],
        "controllers": [c._to_native() for c in ctrls],
        "speeds": speeds,
        "road": road_native,
        "seed": seed,
        "n_roads": n_roads,
        "first_road": first_road,
        "duration": duration,
        "dt": dt,
        "warmup": warmup,
        "start": "auto" if start is None else start,
        "seat": (check_real("seat x", seat[0]), check_real("seat y", seat[1])),
        "record": rec,
        "decimate": decimate,
        "lanes": lanes,
        "metrics": streamed,
    }
    with naming_dt(dt):  # the comfort filters' rate is 1/dt: the user gave dt
        notes = _native.check_batch(spec)
    spec["resolved_start"] = notes["start"]  # "rest", "stationary" or "mixed" (a sweep)
    spec["notes"] = notes
    spec["shown"] = shown
    warmup = spec["warmup"] = float(notes["warmup"])
    if not warn:
        return spec, cars, ctrls, speeds, warmup
    ns = notes["nonstationary"]
    if ns is not None:
        # a stationary start applies only to a run forced to rest whose loop allows one
        stationary_ok = start == "rest" and (
            _native.check_batch({**spec, "start": "auto"})["start"] != "rest")  # fmt: skip
        warnings.warn(
            nonstationary_text(ns, duration, warmup, start_remedy=stationary_ok),
            NonStationaryWarning,
            stacklevel=stacklevel,
        )
    if "road_length" in notes and notes["distance"] > notes["road_length"]:
        warnings.warn(
            f"a run drives {notes['distance']:.6g} m of road (rear axle from -wheelbase to the "
            f"front's end) but each random road is {notes['road_length']:g} m long: beyond it the "
            "road repeats its lines; give ISO8608Road(length=...) at least that",
            RoadExtentWarning,
            stacklevel=stacklevel,
        )
    return spec, cars, ctrls, speeds, warmup


def nonstationary_text(ns: dict[str, Any], duration: float, warmup: float, *,
                       start_remedy: bool, warmup_name: str = "warmup") -> str:  # fmt: skip
    """The message of a ``NonStationaryWarning`` from the engine's note ``ns``, advising only
    what applies: a stationary start only when ``start_remedy`` (a run forced to rest whose
    loop has one), damping of the mode that is slow, and a longer warm-up (``warmup_name``)."""
    freq = f"{ns['frequency']:.3g} Hz" if ns["frequency"] > 0 else "non-oscillatory"
    mode = ns["mode"]
    if mode.startswith("reference model"):
        damp = "a faster reference model (am further below 0)"
    elif mode == "actuator lag":
        damp = "a faster actuator (a higher bandwidth)"
    elif mode.startswith("controller"):
        damp = "faster controller dynamics"
    else:
        damp = f"more damping of the {mode} mode"
    remedies = [damp]
    if start_remedy:
        remedies.append("a stationary start (start=None or 'stationary')")
    tau = ns["time_constant"]
    if math.isfinite(tau):  # a mode that never decays outlasts any warm-up
        remedies.append(f"a longer {warmup_name} (now {warmup:g} s)")
        decay = f"decays with time constant {tau:.3g} s"
    else:
        decay = "does not decay (an infinite time constant)"
    advice = remedies[0] if len(remedies) == 1 else (
        f"{', '.join(remedies[:-1])} or {remedies[-1]}")  # fmt: skip
    return (
        f"the statistics may not be stationary: {ns['reason']}, and the slowest closed-loop "
        f"mode, {mode} (eigenvalue {ns['re']:.3g} {ns['im']:+.3g}j rad/s, {freq}), {decay}, "
        f"so up to {100 * ns['share']:.0f} % of the mean squares over the {duration:g} s "
        f"window after the {warmup:g} s warm-up may be start-up transient; "
        f"{'remedies' if len(remedies) > 1 else 'remedy'}: {advice}"
    )


def dt_error(dt: float, e: ParameterError) -> ParameterError:
    """The engine's refusal of the comfort filters' sample rate ``fs = 1/dt`` (``e``, naming
    ``fs``) as the error of the ``dt`` the user gave."""
    text = str(e)
    need = text.split("expected ", 1)[1] if "expected " in text else text
    return param_error(
        "dt",
        f"dt = {dt!r} is invalid: the ISO 2631 comfort filters sample at 1/dt = {1 / dt:g} Hz "
        f"and need {need}",
        type(e),
    )


@contextlib.contextmanager
def naming_dt(dt: float) -> Iterator[None]:
    """Around an engine call given the step ``dt``: its refusal of the comfort filters' rate
    ``fs = 1/dt`` names ``dt``, the argument the user gave (:func:`dt_error`)."""
    try:
        yield
    except ParameterError as e:
        if e.parameter == "fs":
            raise dt_error(dt, e) from None
        raise
