"""Units of every column damperx's tables carry: :func:`metric_unit` and :data:`METRIC_UNITS`.

The streamed metrics' units come from the engine (``_native.metric_units``, one entry per
column of the engine's metrics row, keyed by the exact column name); the columns Python adds
(labels, flags, a sweep's ids and parameters, summary statistics) are listed here. Units are
SI, written as UDUNITS/CF strings: ``"1"`` for a dimensionless number (ratios, fractions,
counts, flags, band indices), ``""`` for a text column (a label), which has none.

Every metrics frame damperx returns also carries its units in ``frame.attrs["units"]``
(column -> unit; for the summary tables, whose rows are metrics, metric -> unit).
"""

from __future__ import annotations

import warnings
from collections.abc import Iterable
from typing import Any

from . import _native

__all__ = ["metric_unit", "METRIC_UNITS", "SUMMARY_STATISTICS", "RENAMED", "current_name"]


def _engine_units() -> dict[str, str]:
    units = {}
    for name, unit in _native.metric_units():
        # A column the engine's unit table misses stays out: metric_unit then raises for it,
        # and the test that walks every column fails until the engine gives it a unit.
        if unit is not None:
            units[name] = unit
    return units


#: Columns of ``Batch.metrics`` that Python adds to the engine's row.
_BATCH_COLUMNS = {"comfort": "", "diverged": "1", "divergence": ""}

#: Ids and derived columns of a sweep's rows and summary tables.
_SWEEP_COLUMNS = {
    "point": "1", "road": "1", "travel_peak": "m", "n_roads": "1", "n_diverged": "1",
    "n_evaluations": "1", "refused": "",
}  # fmt: skip

#: Parameter columns of a study's points (see :class:`damperx.Study`), by column name.
_PARAMETER_COLUMNS = {
    # vehicle
    "ms": "kg", "mu": "kg", "ksf": "N/m", "ksr": "N/m", "kt": "N/m", "ixx": "kg m^2",
    "iyy": "kg m^2", "a": "m", "b": "m", "track": "m", "csf": "N s/m", "csr": "N s/m",
    "ct": "N s/m", "tyre": "", "travel_limit": "m", "bump_stop_stiffness": "N/m",
    "mu_front": "kg", "mu_rear": "kg", "kt_front": "N/m", "kt_rear": "N/m",
    "ct_front": "N s/m", "ct_rear": "N s/m", "arb_front": "N m/rad", "arb_rear": "N m/rad",
    "tyre_footprint": "m",
    **{f"damper_{axle}_{k}": "m/s" if k == "knee_velocity" else "N s/m"
       for axle in ("front", "rear")
       for k in ("c_compression", "c_rebound", "knee_velocity", "c_compression_high",
                 "c_rebound_high")},
    # controller
    "controller": "", "kp": "1/s^2", "kd": "1/s", "am": "1/s", "bm": "1/s", "km": "1",
    "c_sky": "N s/m", "c_ground": "N s/m", "alpha": "1",
    # road
    "road_type": "", "road_class": "", "waviness": "1", "n_min": "cycle/m",
    "n_max": "cycle/m", "coherence": "", "track_width": "m", "length": "m", "amplitude": "m",
    "wavelength": "m", "phase_deg": "degree", "height": "m", "ramp": "m", "top": "m",
    "start": "m", "left": "1", "right": "1", "profile_file": "", "profile_outside": "", "profile_datum": "",
    "profile_offset": "m",
    # run
    "speed": "m/s", "duration": "s", "dt": "s", "warmup": "s", "seat_x": "m", "seat_y": "m",
    # hardware
    "saturation": "N", "bandwidth": "Hz", "rate_limit": "N/s", "noise_heave": "m",
    "noise_heave_rate": "m/s", "noise_pitch": "rad", "noise_pitch_rate": "rad/s",
    "noise_roll": "rad", "noise_roll_rate": "rad/s",
    "actuator": "", "c_min": "N s/m", "c_max": "N s/m", "response_time": "s",
}  # fmt: skip

#: Every column name with its unit: the engine's metrics, then the Python-side columns.
METRIC_UNITS: dict[str, str] = {
    **_engine_units(), **_BATCH_COLUMNS, **_SWEEP_COLUMNS, **_PARAMETER_COLUMNS,
}  # fmt: skip

#: Suffixes of a sweep summary's per-point statistics (``seat_aw_mean`` ...), whose unit is
#: their metric's.
SUMMARY_STATISTICS = ("mean", "std", "p95", "max")


#: Names renamed to one spelling per concept ("tyre", the engine's), old -> new: the metrics
#: ``tire_load_rms_fl`` ... (now ``tyre_load_*``), the trace and recordable quantity
#: ``tire_force`` (now ``tyre_load``) and the linear outputs ``tire_load_fl`` .... Every place
#: that takes such a name as a string (``metric_unit``, ``record=``, ``Batch.traces[...]``,
#: ``Comparison`` metrics, ``optimize(objective=...)``, ``linear.outputs(...).select``) still
#: accepts the old one for this release, with a ``DeprecationWarning``; a frame's columns are
#: the new names (``frame.rename(columns={v: k for k, v in RENAMED.items()})`` gives the old).
RENAMED: dict[str, str] = {
    **{n.replace("tyre_load", "tire_load"): n for n, _ in _native.metric_units()
       if "tyre_load" in n},
    **{f"tire_load_{c}": f"tyre_load_{c}" for c in _native.CORNERS},
    "tire_force": "tyre_load",
}  # fmt: skip


def current_name(name: Any, stacklevel: int = 3) -> Any:
    """``name``, or its new spelling (with a ``DeprecationWarning``) if it is one of
    :data:`RENAMED`'s old names; anything else is returned unchanged."""
    if isinstance(name, str) and name in RENAMED:
        new = RENAMED[name]
        warnings.warn(f"{name!r} is deprecated: it is now {new!r}", DeprecationWarning,
                      stacklevel=stacklevel)  # fmt: skip
        return new
    return name


def metric_unit(column: str) -> str:
    """Unit of a column of any damperx metrics table (``"heave_rms"`` -> ``"m"``).

    Exact names only: a column of ``Batch.metrics`` (``"pitch_aw"`` -> ``"rad/s^2"``,
    ``"comfort"`` -> ``""``), a sweep's parameter and id columns (``"ms"`` -> ``"kg"``) and
    its summary statistics (``"seat_aw_mean"`` -> ``"m/s^2"``).

    Raises
    ------
    KeyError
        For a name that is no column of damperx's tables.
    """
    if not isinstance(column, str):
        raise KeyError(column)
    column = current_name(column)
    unit = METRIC_UNITS.get(column)
    if unit is not None:
        return unit
    stem, _, stat = column.rpartition("_")
    if stat in SUMMARY_STATISTICS and stem in METRIC_UNITS:
        return METRIC_UNITS[stem]
    raise KeyError(column)


def units_of(columns: Iterable[Any]) -> dict[str, str]:
    """``{column: unit}`` of ``columns``, for ``DataFrame.attrs["units"]``.

    A column without a unit is left out rather than failing the computation that made the
    table; the test suite walks every column of every table, so such a column fails there.
    """
    out = {}
    for c in columns:
        try:
            out[str(c)] = metric_unit(str(c))
        except KeyError:
            pass
    return out


class Units(dict):  # type: ignore[type-arg]
    """A table's ``{column: unit}`` (``frame.attrs["units"]``), read-only.

    pandas deep-copies ``attrs`` into every frame or column derived from a frame (each
    ``frame[col]``); a read-only mapping can be shared instead of copied, which keeps a
    column access of a 90-column metrics frame at microseconds rather than half a millisecond.
    ``dict(units)`` gives a mutable copy.
    """

    def __deepcopy__(self, memo: Any) -> Units:
        return self

    def __copy__(self) -> Units:
        return self

    def __reduce__(self) -> Any:
        return (Units, (dict(self),))

    def _read_only(self, *args: Any, **kwargs: Any) -> Any:
        raise TypeError("a table's units are read-only; dict(frame.attrs['units']) copies them")

    __setitem__ = __delitem__ = __ior__ = _read_only  # type: ignore[assignment]
    clear = pop = popitem = setdefault = update = _read_only  # type: ignore[assignment]


def label(frame: Any, names: Iterable[Any] | None = None) -> Any:
    """Set ``frame.attrs["units"]`` to the units of its columns (or of ``names``, e.g. the
    metrics a summary's rows hold), as read-only :class:`Units`; returns ``frame``."""
    frame.attrs["units"] = Units(units_of(frame.columns if names is None else names))
    return frame
