"""Traces as labelled ``xarray.Dataset`` objects (``Run.to_xarray``, ``Batch.traces()``).

Dimensions: ``road`` (the road number as the user gave it: ``first_road + i``), ``time``
(s, the recorded samples), ``corner`` (``fl, fr, rl, rr``), ``state`` (the 14 plant states
in MODEL.md's order, ``damperx.STATE_NAMES``). Every variable carries ``attrs["units"]``
(SI, UDUNITS spelling) and ``attrs["long_name"]``; the ``states`` variable mixes m, m/s, rad
and rad/s, so its per-state units are the ``state_unit`` coordinate. Three-component body
quantities are split by mode (``heave_accel`` m/s^2, ``pitch_accel``, ``roll_accel``
rad/s^2). The road height under each corner is ``road_height`` (``road`` is the dimension).

xarray is an optional dependency (``pip install 'damperx[xarray]'``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from collections.abc import Iterator, Mapping

from .errors import param_error, require
from .facts import CORNERS, STATE_NAMES, STATE_UNITS
from .units import current_name

__all__ = ["Traces", "CORNERS", "state_units", "dataset", "batch_dataset"]

_MODES = ("heave", "pitch", "roll")


_STATE_UNITS = dict(zip(STATE_NAMES, STATE_UNITS))


def state_units(names: tuple[str, ...]) -> list[str]:
    """Units of the plant states ``names`` (the engine's: m, m/s, rad, rad/s)."""
    return [_STATE_UNITS[n] for n in names]


#: Recordable quantity -> (variable name(s), dims after road/time, unit(s), long name).
_LAYOUT: dict[str, tuple[Any, str | None, Any, str]] = {
    "states": ("states", "state", None, "plant states (MODEL.md order)"),
    "forces": ("forces", "corner", "N", "actuator force, positive pushing the body up"),
    "road": ("road_height", "corner", "m", "road height under each corner"),
    "body_accel": (
        tuple(f"{m}_accel" for m in _MODES), None, ("m/s^2", "rad/s^2", "rad/s^2"),
        "body acceleration at the CG",
    ),
    "suspension_travel": ("suspension_travel", "corner", "m",
                          "body-to-wheel deflection, positive extending"),
    "tyre_load": ("tyre_load", "corner", "N", "dynamic tyre load, positive compressing"),
    "seat_accel": ("seat_accel", None, "m/s^2", "vertical acceleration at the seat"),
    "reference_model": (
        tuple(f"xm_{m}" for m in _MODES), None, ("m", "rad", "rad"),
        "LMFC reference-model state",
    ),
}


def dataset(
    arrays: dict[str, np.ndarray],
    t: np.ndarray,
    roads: np.ndarray | None,
    state_names: tuple[str, ...],
    attrs: dict[str, Any],
) -> Any:
    """The Dataset of recorded ``arrays`` (``(n_roads, n_t, width)`` when ``roads`` is given,
    else ``(n_t, width)`` of one run)."""
    xr = require("xarray", "xarray", "to_xarray / traces()")
    lead = ("road", "time") if roads is not None else ("time",)
    data: dict[str, Any] = {}
    for q, arr in arrays.items():
        names, dim, unit, long = _LAYOUT[q]
        if isinstance(names, tuple):  # split by mode
            for j, (name, u) in enumerate(zip(names, unit)):
                data[name] = (lead, arr[..., j], {"units": u, "long_name": f"{long}, {_MODES[j]}"})
        elif dim is None:
            data[names] = (lead, arr[..., 0], {"units": unit, "long_name": long})
        else:
            a = {"units": unit, "long_name": long}
            if q == "states":
                a = {"units": "see state_unit", "long_name": long}
            data[names] = ((*lead, dim), arr, a)
    coords: dict[str, Any] = {
        "time": ("time", np.asarray(t, dtype=np.float64), {"units": "s", "long_name": "time"}),
        "corner": ("corner", list(CORNERS), {"long_name": "corner (front/rear, left/right)"}),
        "state": ("state", list(state_names), {"long_name": "plant state"}),
        "state_unit": ("state", state_units(state_names), {"long_name": "unit of each state"}),
    }
    if roads is not None:
        coords["road"] = ("road", np.asarray(roads, dtype=np.int64),
                          {"units": "1", "long_name": "road number in the seeded sequence"})  # fmt: skip
    return xr.Dataset(data, coords=coords, attrs=attrs)


def attrs_of(meta: dict[str, Any]) -> dict[str, Any]:
    """Scalar run settings as netCDF-safe Dataset attributes (objects by their repr)."""
    out: dict[str, Any] = {}
    for k, v in meta.items():
        if v is None:
            continue
        if isinstance(v, (bool, np.bool_)):
            out[k] = int(v)
        elif isinstance(v, (int, np.integer)):
            # netCDF attributes hold int64 at most: a 64-bit master seed may not fit
            out[k] = int(v) if -(2**63) <= v < 2**63 else str(int(v))
        elif isinstance(v, (float, str, np.floating)):
            out[k] = v
        elif isinstance(v, (list, tuple)) and all(isinstance(x, (int, float)) for x in v):
            out[k] = list(v)
        else:
            out[k] = repr(v)
    return out


def batch_dataset(b: Any, with_metrics: bool) -> Any:
    """The Dataset of a :class:`damperx.Batch`: its traces, and its metrics columns as
    variables along ``road`` when ``with_metrics``."""
    keep = ("controller", "road", "seed", "speed", "duration", "dt", "warmup", "seat",
            "actuator", "sensor_noise")  # fmt: skip
    attrs = attrs_of({k: b.meta.get(k) for k in keep})
    attrs["decimate"] = int(b._spec["decimate"])
    t = b.t_record if b.t_record is not None else np.empty(0)
    ds = dataset(dict(b.traces), t, b.roads, STATE_NAMES, attrs)
    if with_metrics:
        units = b.metrics.attrs.get("units", {})
        for c in b.metrics.columns:
            values = b.metrics[c].to_numpy()
            if values.dtype == object:
                values = values.astype(str)
            ds[c] = ("road", values, {"units": units.get(c, "")})
    return ds


class Traces(Mapping[str, np.ndarray]):
    """The recorded traces of a :class:`Batch` (``batch.traces``).

    A read-only mapping, quantity (``record=`` name) -> array ``(n_roads, n_samples, width)``,
    as the attribute always was (``batch.traces["road"]``); calling it, ``batch.traces()``,
    returns them as a labelled ``xarray.Dataset`` (dims ``road``, ``time``, ``corner``,
    ``state``, SI units in ``attrs``; see :mod:`damperx.labelled`).
    """

    def __init__(self, arrays: dict[str, np.ndarray], owner: Any) -> None:
        self._arrays = arrays
        self._owner = owner

    def __getitem__(self, key: str) -> np.ndarray:
        return self._arrays[current_name(key)]

    def __iter__(self) -> Iterator[str]:
        return iter(self._arrays)

    def __len__(self) -> int:
        return len(self._arrays)

    def __call__(self) -> Any:
        """The traces as an ``xarray.Dataset``.

        Raises
        ------
        ParameterError
            Naming ``record`` when nothing was recorded.
        MissingDependencyError
            When xarray is not installed (``pip install 'damperx[xarray]'``).
        """
        if not self._arrays:
            raise param_error("record", "nothing was recorded: give batch(..., record=[...])")
        return batch_dataset(self._owner, with_metrics=False)

    def __repr__(self) -> str:
        shapes = ", ".join(f"{k}: {v.shape}" for k, v in self._arrays.items())
        return f"Traces({shapes})"
