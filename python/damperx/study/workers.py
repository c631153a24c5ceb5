"""What runs a chunk of a sweep, in-process or in a worker: plain dicts in (cars, controllers,
road and hardware as the schema's sections, a profile as arrays), the metrics columns out. No
warning is given here (a worker's would be lost in a process, or repeated per call): the
driver gives each once, from its own thread, naming the point. A chunk's columns come from
the engine's rows as numpy arrays (no pandas)."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np

from ..batch import _run_batch
from ..actuator import SensorNoise
from ..roads import ProfileRoad
from ..spec import FRAME_COLUMNS
from ..vehicle import Vehicle
from .schema import _ACTUATOR_CLASS, _CONTROLLER_CLASS, _ROAD_CLASS, _section_from_object

__all__ = ["run_chunk"]

def _build_controller(d: dict[str, Any]) -> Any:
    d = dict(d)
    kind = d.pop("type")
    return _CONTROLLER_CLASS[kind](**d)


def _build_actuator(d: dict[str, Any] | None) -> Any:
    if d is None:
        return None
    d = dict(d)
    return _ACTUATOR_CLASS[d.pop("type")](**d)


def _build_road(d: dict[str, Any]) -> Any:
    d = dict(d)
    kind = d.pop("type")
    if "class" in d:
        d["road_class"] = d.pop("class")
    if kind == "profile":  # heights already referenced to their datum, taken bit for bit
        return ProfileRoad._of_heights(**d)
    return _ROAD_CLASS[kind](**d)


def _road_task(road: Any) -> dict[str, Any]:
    """A picklable description of a point's road for a worker (a profile travels as arrays,
    so workers need no shared file system)."""
    if isinstance(road, ProfileRoad):
        return {"type": "profile", "x": road.x, "left": road.left, "right": road.right,
                "outside": road.outside, "datum": road.datum}  # fmt: skip
    return _section_from_object("road", road)


def _run_call(call: dict[str, Any], threads: int | None) -> Any:
    # the validity warning is given once by sweep(), from its thread, not by each worker
    act, noise = call.get("actuator"), call.get("sensor_noise")
    b = _run_batch(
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
        actuator=_build_actuator(act),
        sensor_noise=None if noise is None else SensorNoise(**noise),
        warn=False,  # the sweep warns once, from its own thread, naming the point
        metrics=call.get("metrics"),
    )
    return b


def run_chunk(task: dict[str, Any]) -> dict[str, Any]:
    """Compute one chunk (runs in a worker: plain dicts in, numpy arrays out).

    Many small ``batch`` calls run on a thread pool (each single-threaded): a batch call has
    a fixed ~0.1 s latency, which the pool overlaps.
    """
    calls = task["calls"]
    threads = task.get("threads")
    if len(calls) == 1:
        batches = [_run_call(calls[0], threads)]
    else:
        width = min(len(calls), 32)
        with ThreadPoolExecutor(width) as pool:
            batches = list(pool.map(lambda c: _run_call(c, 1), calls))
    # Straight from the engine's rows (no DataFrame per call: pandas copies a frame's attrs
    # into every column taken from it, which cost more than the simulation of small chunks).
    names = batches[0]._names
    rows = np.concatenate([b._rows for b in batches])
    cols = {name: rows[:, j] for j, name in enumerate(names)}
    extra = [b._presentation() for b in batches]
    shown = batches[0]._shown  # [run] metrics: the comfort label only when named
    for k, name in enumerate(FRAME_COLUMNS):
        if shown is None or name in shown:
            cols[name] = np.concatenate([e[k] for e in extra])
    return {"chunk": task["chunk"], "columns": cols, "names": list(cols)}
