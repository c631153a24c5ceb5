"""Alternatives side by side on the same roads: :func:`compare` and its :class:`Comparison`
(the statistics are :mod:`damperx.summary`'s). An entry is a controller, a ``(car,
controller)`` pair, or a dict of ``car``, ``controller``, ``actuator`` and ``sensor_noise``:
controllers, cars and hardware alike are compared road by road, every entry driving the same
seeded roads. pandas is imported when a table is made."""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .errors import ParameterError, param_error
from .roads import ISO8608Road
from .seeding import master_seed
from .batch import _default_warmup, batch
from .summary import NOT_METRICS, column_stats
from .units import current_name, label, metric_unit
from .vehicle import Vehicle

__all__ = ["compare", "Comparison", "DEFAULT_METRICS", "ENTRY_KEYS"]

#: Metrics :meth:`Comparison.table` shows by default: comfort first, then road holding,
#: packaging and actuator effort.
DEFAULT_METRICS = (
    "vibration_total",
    "seat_aw",
    "seat_vdv",
    "seat_mtvv",
    "pitch_aw",
    "roll_aw",
    "msdv",
    "tyre_load_ratio_fl",
    "tyre_load_ratio_rl",
    "travel_rms_fl",
    "travel_rms_rl",
    "force_peak",
    "power_mean",
)

#: Keys of a dict entry of :func:`compare` (``controller`` is required).
ENTRY_KEYS = ("car", "controller", "actuator", "sensor_noise")



class Comparison:
    """Several entries run by :func:`compare` on the same roads.

    Attributes
    ----------
    batches : dict of str to Batch
        The batch of each entry, in the order given.
    metrics : dict of str to pandas.DataFrame
        ``batches[name].metrics`` for each entry (rows = roads, the same roads for all).
    names : list of str
        Entry names; the first is the default base of :meth:`table`.
    entries : dict of str to dict
        What each entry ran: its ``car``, ``controller``, ``actuator`` and ``sensor_noise``
        (None for the ideal hardware).
    """

    def __init__(self, batches: dict[str, Any], entries: dict[str, dict[str, Any]] | None = None
                 ) -> None:  # fmt: skip
        self.batches = dict(batches)
        self.metrics = {k: b.metrics for k, b in self.batches.items()}
        self.names = list(self.batches)
        self.entries = dict(entries) if entries is not None else {
            k: {"car": b.meta["car"], "controller": b.meta["controller"],
                "actuator": b.meta["actuator"], "sensor_noise": b.meta["sensor_noise"]}
            for k, b in self.batches.items()}  # fmt: skip

    def _controller(self, param: str, name: Any) -> str:
        if name not in self.metrics:
            raise param_error(param, f"{param} = {name!r} is invalid: expected one of {self.names}")
        return name

    def _metric(self, param: str, metric: Any) -> str:
        metric = current_name(metric, stacklevel=4)
        cols = self.metrics[self.names[0]].columns
        ok = isinstance(metric, str) and metric in cols and metric not in NOT_METRICS
        if not ok:
            raise param_error(
                param,
                f"{param} = {metric!r} is invalid: expected a numeric column of batch.metrics",
            )
        return metric

    def _valid(self, names: Sequence[str] | None = None) -> np.ndarray:
        """Roads on which none of ``names`` (default: every entry) diverged."""
        ok = np.ones(len(self.metrics[self.names[0]]), dtype=bool)
        for name in self.names if names is None else names:
            ok &= ~self.metrics[name]["diverged"].to_numpy(dtype=bool)
        return ok

    def paired(self, metric: str, base: str | None = None, other: str | None = None) -> Any:
        """Per-road values of ``metric`` for two entries, their difference and ratio.

        Parameters
        ----------
        metric : str
            A numeric column of ``batch.metrics``, e.g. ``"vibration_total"``.
        base, other : str, optional
            Entry names; by default the first and the second given to :func:`compare`.

        Returns
        -------
        pandas.DataFrame
            Indexed by road (roads on which either entry diverged are left out), columns
            ``base`` and ``other`` (the values), ``difference = other - base`` and
            ``ratio = other / base``.

        Raises
        ------
        ParameterError
            Unknown ``metric``, ``base`` or ``other``, or fewer than two entries.
        """
        import pandas as pd

        if len(self.names) < 2 and (base is None or other is None):
            raise param_error("other", "other: a paired comparison needs two entries")
        base = self._controller("base", self.names[0] if base is None else base)
        other = self._controller("other", self.names[1] if other is None else other)
        metric = self._metric("metric", metric)
        ok = self._valid([base, other])
        a = self.metrics[base][metric].to_numpy(dtype=np.float64)[ok]
        b = self.metrics[other][metric].to_numpy(dtype=np.float64)[ok]
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = b / a
        index = self.metrics[base].index[ok]
        out = pd.DataFrame(
            {"base": a, "other": b, "difference": b - a, "ratio": ratio}, index=index
        )
        unit = metric_unit(metric)
        out.attrs["units"] = {"base": unit, "other": unit, "difference": unit, "ratio": "1"}
        return out

    def table(self, metrics: Sequence[str] | None = None, base: str | None = None) -> Any:
        """Means per entry and paired differences against a base entry.

        Statistics use the roads on which no entry diverged (``n`` of them). For every metric
        and entry: the mean; the mean paired difference ``entry - base`` with its 95 %
        confidence interval (Student's t on the per-road differences, normal 1.96 without
        scipy); and the mean of the per-road ratios ``entry / base``. The base rows carry
        difference 0 and ratio 1.

        Parameters
        ----------
        metrics : sequence of str, optional
            Columns of ``batch.metrics``; ``DEFAULT_METRICS`` (comfort, road holding,
            travel, effort) when omitted.
        base : str, optional
            The reference entry; the first given to :func:`compare` by default.

        Returns
        -------
        pandas.DataFrame
            Index (``metric``, ``entry``), the entry by the name given to :func:`compare`;
            columns ``mean``, ``difference``, ``ci95_low``, ``ci95_high``, ``ratio``, ``n``.

        Raises
        ------
        ParameterError
            Unknown metric (named ``metrics``) or ``base``.
        """
        import pandas as pd

        base = self._controller("base", self.names[0] if base is None else base)
        if metrics is None:
            metrics = list(DEFAULT_METRICS)
        elif isinstance(metrics, str):
            metrics = [metrics]
        metrics = [self._metric("metrics", m) for m in metrics]
        ok = self._valid()
        n = int(ok.sum())
        rows = []
        index = []
        for m in metrics:
            a = self.metrics[base][m].to_numpy(dtype=np.float64)[ok]
            for name in self.names:
                b = self.metrics[name][m].to_numpy(dtype=np.float64)[ok]
                with np.errstate(divide="ignore", invalid="ignore"):
                    d = column_stats((b - a)[:, None])
                    ratio = float(np.mean(b / a)) if n else np.nan
                mean = float(np.mean(b)) if n else np.nan
                rows.append(
                    {
                        "mean": mean,
                        "difference": float(d["mean"][0]),
                        "ci95_low": float(d["ci95_low"][0]),
                        "ci95_high": float(d["ci95_high"][0]),
                        "ratio": ratio,
                        "n": n,
                    }
                )
                index.append((m, name))
        idx = pd.MultiIndex.from_tuples(index, names=["metric", "entry"])
        return label(pd.DataFrame(rows, index=idx), metrics)  # units: metric -> unit

    def __repr__(self) -> str:
        n = len(self.metrics[self.names[0]])
        return f"Comparison({', '.join(self.names)} on {n} roads)"


def compare(
    entries: Mapping[str, Any],
    car: Any = None,
    road: Any = None,
    n_roads: Any = None,
    seed: Any = 0,
    **batch_kwargs: Any,
) -> Comparison:
    """Run every entry on the same roads and compare them road by road.

    Each entry gets its own :func:`damperx.batch` with the same road, seed and options, so
    road ``i`` is the same profile for all of them and the per-road differences are paired
    (their spread excludes the road-to-road variation).

    Parameters
    ----------
    entries : mapping of str to entry
        Names and what to run, each one of: a controller (any :func:`damperx.batch` accepts),
        run on ``car``; a ``(car, controller)`` pair; or a dict with ``controller`` and
        optionally ``car``, ``actuator``, ``sensor_noise`` (each missing one is the argument
        of :func:`compare`), e.g. ``{"passive": (sedan, Passive()), "LMFC": LMFC(),
        "LMFC, slow actuator": {"controller": LMFC(), "actuator": Actuator(bandwidth=5.0)}}``.
        The first is the base of the comparisons.
    car : Vehicle or sequence of Vehicle, optional
        The car of entries that do not give one.
    road : ISO8608Road, SineRoad, BumpRoad, ProfileRoad or FlatRoad
        Driven by every entry. An isotropic random road of cars with different track widths
        needs ``ISO8608Road(track_width=...)``: the same roads are one surface, of one track.
    n_roads : int
    seed : int, numpy.random.SeedSequence or Generator
        Mapped once to the master seed every entry's batch uses (see
        :mod:`damperx.seeding`), so all entries drive the same roads.
    **batch_kwargs
        Passed to :func:`damperx.batch` (``speed``, ``duration``, ``dt``, ``warmup``,
        ``seat``, ``record``, ``metrics``, ``threads``, and ``actuator``, ``sensor_noise`` as
        the default hardware of the entries). Without ``warmup`` every entry gets the longest of the
        entries' default warm-ups, so all read the same window of the same roads.

    Returns
    -------
    Comparison

    Raises
    ------
    ParameterError
        ``entries`` not a non-empty mapping with string keys, an entry of another shape, an
        entry without a car when ``car`` is not given, cars of different tracks on an
        isotropic road without ``track_width``; anything :func:`damperx.batch` refuses
        (the message names the entry).

    Warns
    -----
    ModelValidityWarning, NonStationaryWarning, RoadExtentWarning
        As :func:`damperx.batch` would for each entry, the message naming the entry.
    """
    if not isinstance(entries, Mapping) or len(entries) == 0:
        raise param_error(
            "entries",
            "entries: needs a non-empty dict of name -> controller, (car, controller) or "
            "{car, controller, actuator, sensor_noise}",
        )
    for k in entries:
        if not isinstance(k, str):
            raise param_error("entries", f"entries: names must be strings, got {k!r}")
    for bad in ("controller", "n_roads", "seed", "car", "road"):
        if bad in batch_kwargs:
            raise param_error(bad, f"{bad}: given twice (compare sets it for every entry)")
    if road is None:
        raise param_error("road", "road: required (the road every entry drives)")
    if n_roads is None:
        raise param_error("n_roads", "n_roads: required (roads per entry)")
    defaults = {"car": car, "actuator": batch_kwargs.pop("actuator", None),
                "sensor_noise": batch_kwargs.pop("sensor_noise", None)}  # fmt: skip
    resolved = {name: _entry(name, value, defaults) for name, value in entries.items()}
    _check_same_roads(road, resolved)
    # one master seed for every entry: a Generator is drawn from once, not once each, so all
    # entries drive the same roads
    seed = master_seed(seed)
    if batch_kwargs.get("warmup") is None:
        # One window for every entry, so that a paired difference compares the same stretch
        # of each road: the longest of the entries' default warm-ups.
        longest = 0.0
        for name, e in resolved.items():
            try:
                longest = max(longest, _default_warmup(
                    e["car"], e["controller"], road, actuator=e["actuator"],
                    sensor_noise=e["sensor_noise"], **batch_kwargs))  # fmt: skip
            except ParameterError as err:
                raise _named(name, err) from None
        batch_kwargs["warmup"] = longest
    batches = {}
    for name, e in resolved.items():
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                batches[name] = batch(e["car"], e["controller"], road, n_roads=n_roads,
                                      seed=seed, actuator=e["actuator"],
                                      sensor_noise=e["sensor_noise"], **batch_kwargs)  # fmt: skip
            except ParameterError as err:
                raise _named(name, err) from None
        for w in caught:  # said again, naming the entry (the user's filters apply here)
            warnings.warn(f"entry {name!r}: {w.message}", w.category, stacklevel=2)
    return Comparison(batches, resolved)


def _entry(name: str, value: Any, defaults: dict[str, Any]) -> dict[str, Any]:
    """An entry as its car, controller, actuator and sensor noise."""
    if isinstance(value, Mapping):
        unknown = [k for k in value if k not in ENTRY_KEYS]
        if unknown:
            raise param_error(
                "entries",
                f"entries[{name!r}]: unknown key {unknown[0]!r} (expected {', '.join(ENTRY_KEYS)})",
            )
        if "controller" not in value:
            raise param_error("entries", f"entries[{name!r}]: needs a controller")
        out = {**defaults, **value}
    elif isinstance(value, tuple):
        if len(value) != 2:
            raise param_error(
                "entries",
                f"entries[{name!r}]: a tuple entry is (car, controller), got {len(value)} items",
            )
        out = {**defaults, "car": value[0], "controller": value[1]}
    else:
        out = {**defaults, "controller": value}
    if out["car"] is None:
        raise param_error(
            "car",
            f"entries[{name!r}]: no car: give compare(..., car=...) or the entry as "
            "(car, controller)",
        )
    return out


def _check_same_roads(road: Any, entries: dict[str, dict[str, Any]]) -> None:
    """Refuse entries that could not drive the same roads: the two tracks of an isotropic
    random road are generated for one track width."""
    if not (isinstance(road, ISO8608Road) and road.coherence == "isotropic"
            and road.track_width is None):  # fmt: skip
        return
    tracks: dict[float, str] = {}
    for name, e in entries.items():
        cars = e["car"] if isinstance(e["car"], Sequence) else [e["car"]]
        for c in cars:
            if isinstance(c, Vehicle):
                tracks.setdefault(c.track, name)
    if len(tracks) > 1:
        (t0, a), (t1, b) = list(tracks.items())[:2]
        raise param_error(
            "road",
            f"road: entries {a!r} (track {t0:g} m) and {b!r} (track {t1:g} m) would drive "
            "different isotropic roads (the right track is generated at the car's track "
            "width): give ISO8608Road(..., track_width=...) so every entry drives the same "
            "surface",
        )


def _named(name: str, err: ParameterError) -> ParameterError:
    """``err`` of entry ``name``: the same class and parameter, the message naming the entry."""
    out = param_error(err.parameter or "entries", f"entry {name!r}: {err}", type(err))
    for attr in ("mode", "eigenvalue"):
        if getattr(err, attr, None) is not None:
            setattr(out, attr, getattr(err, attr))
    return out


# ``damperx.compare`` is this function (the module is hidden behind it in the package's
# namespace), so the function carries the names its docs cite.
compare.DEFAULT_METRICS = DEFAULT_METRICS  # type: ignore[attr-defined]
compare.Comparison = Comparison  # type: ignore[attr-defined]
compare.ENTRY_KEYS = ENTRY_KEYS  # type: ignore[attr-defined]
