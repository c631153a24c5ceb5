"""Monte-Carlo ensembles: :func:`batch` and the :class:`Batch` it returns. pandas and tqdm are
imported when a batch runs (``import damperx`` stays light)."""

from __future__ import annotations

import functools
import os
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from . import _native
from .actuator import Actuator, SemiActiveDamper, SensorNoise
from .errors import check_int, param_error
from .facts import METRIC_NAMES
from .labelled import Traces, batch_dataset
from .run import CORNERS, Run, _warn_liftoff
from .seeding import SeedLike
from .spec import (
    DEFAULT_SEAT, FRAME_COLUMNS, RECORDABLE, batch_spec, divergence_text, naming_dt,
)
from .summary import summary_table
from .units import Units, units_of
from .vehicle import Vehicle

__all__ = ["batch", "Batch", "Traces", "DEFAULT_SEAT", "RECORDABLE"]


class Batch:
    """A finished ensemble.

    Attributes
    ----------
    metrics : pandas.DataFrame
        One row per road, indexed by the road number as given (``first_road + i``, index
        name ``road``); columns are damperx's streamed metrics plus ``comfort`` (ISO 2631-1
        Annex C label), ``diverged`` and ``divergence`` (the reason, empty when the road did
        not diverge). Units: ``metrics.attrs["units"]``, ``damperx.metric_unit(column)``.
    traces : Traces
        The recorded quantities (``record=``). Indexing it gives bare arrays as before,
        ``traces["road"]`` of shape ``(n_roads, n_samples, width)``; calling it,
        ``traces()``, gives the labelled ``xarray.Dataset`` (see :meth:`to_xarray`). Empty
        when nothing was recorded.
    t_record : ndarray or None
        Times of the recorded samples, s.
    """

    def __init__(self, spec: dict[str, Any], out: dict[str, Any], meta: dict[str, Any]) -> None:
        self._spec = spec
        self.meta = meta
        # The engine's rows (n_roads x n_metrics) and names; the DataFrame is built from them
        # when first read (building it costs about a millisecond, most of a small batch).
        self._rows: np.ndarray = out["metrics"]
        self._names: list[str] = list(out["names"])
        # The frame's columns when batch(metrics=...) named them (None: every column).
        self._shown: list[str] | None = spec.get("shown")
        self._diverged: list[Any] = out["diverged"]
        self._metrics: Any = None
        self.t_record: np.ndarray | None = None
        arrays: dict[str, np.ndarray] = {}
        if "traces" in out:
            arr = out["traces"]
            col = 0
            for q in spec["record"]:
                w = RECORDABLE[q]
                arrays[q] = arr[:, :, col : col + w]
                col += w
            self.t_record = np.arange(arr.shape[1]) * spec["dt"] * spec["decimate"]
        self.traces = Traces(arrays, self)

    @property
    def metrics(self) -> Any:
        """One row per road (see the class docs); a ``pandas.DataFrame`` built on first use."""
        if self._metrics is None:
            self._metrics = self._frame()
        return self._metrics

    @metrics.setter
    def metrics(self, frame: Any) -> None:
        # An attribute before it was built lazily: assigning a frame (an edited copy) stays
        # possible; summary() and replay() then read it. column() reads the engine's rows.
        self._metrics = frame

    def column(self, name: str) -> np.ndarray:
        """The engine's metric ``name`` of every road, a read-only float64 array (a view of the
        rows, without building :attr:`metrics`: what an optimisation loop over small batches
        reads)."""
        try:
            j = self._names.index(name)
        except ValueError:
            raise param_error(
                "name", f"name = {name!r} is not one of the metrics: {self._names}"
            ) from None
        col = self._rows[:, j]
        col.flags.writeable = False
        return col

    def _presentation(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The ``comfort`` label, ``diverged`` flag and ``divergence`` reason of every road
        (object, bool and object arrays), from the engine's rows."""
        labels = np.array(_native.comfort_labels() + [""], dtype=object)
        if "comfort_level" in self._names:
            level = self._rows[:, self._names.index("comfort_level")]
        else:  # not streamed (batch(metrics=...)): no label either
            level = np.full(len(self._rows), np.nan)
        comfort = labels[np.where(np.isfinite(level), level, len(labels) - 1).astype(int)]
        diverged = np.zeros(len(self._rows), dtype=bool)
        divergence = np.full(len(self._rows), "", dtype=object)
        for road, t, quantity, value in self._diverged:
            diverged[road] = True
            divergence[road] = f"diverged at t = {t:g} s: {quantity} = {value:g}"
        return comfort, diverged, divergence

    def _frame(self) -> Any:
        import pandas as pd

        first = int(self._spec["first_road"])
        roads = pd.RangeIndex(first, first + len(self._rows), name="road")
        if self._shown is not None:
            return self._chosen_frame(roads)
        columns, units = _frame_labels(tuple(self._names))
        # copy=False: the frame's float block is the engine's buffer itself (pandas 3 would
        # copy by default), so a million-road batch holds its rows once.
        df = pd.DataFrame(self._rows, columns=columns, index=roads, copy=False)
        df["comfort"], df["diverged"], df["divergence"] = self._presentation()
        df.attrs["units"] = units
        return df

    def _chosen_frame(self, roads: Any) -> Any:
        """The frame of ``batch(metrics=...)``: just the columns named, in their order."""
        import pandas as pd

        shown = self._shown or []
        presented = dict(zip(FRAME_COLUMNS, self._presentation()))
        data = {n: presented[n] if n in presented else self._rows[:, self._names.index(n)]
                for n in shown}  # fmt: skip
        df = pd.DataFrame(data, index=roads)
        df.attrs["units"] = Units(units_of(shown))
        return df

    @property
    def n_roads(self) -> int:
        return int(self._spec["n_roads"])

    @property
    def roads(self) -> np.ndarray:
        """Road numbers of the rows, ``first_road .. first_road + n_roads - 1``."""
        return self.metrics.index.to_numpy()

    def to_xarray(self) -> Any:
        """The batch as an ``xarray.Dataset``: the recorded traces (dims ``road``, ``time``,
        ``corner``, ``state``; see :mod:`damperx.labelled`) and every metrics column as a
        variable along ``road``, each with its unit in ``attrs["units"]``.

        Raises
        ------
        MissingDependencyError
            When xarray is not installed (``pip install 'damperx[xarray]'``).
        """
        return batch_dataset(self, with_metrics=True)

    def replay(self, road: int) -> Run:
        """The full :class:`Run` of road number ``road`` (a label of ``metrics.index``, i.e.
        ``first_road .. first_road + n_roads - 1``), every sample kept.

        Its ``metrics`` (a dict) are bit-identical to ``self.metrics.loc[road]``. A road that
        diverged replays up to the divergence; ``run.diverged`` then says where.
        """
        first = int(self._spec["first_road"])
        road = check_int("road", road, 0)
        if not first <= road < first + self.n_roads:
            raise param_error(
                "road",
                f"road = {road} is invalid: expected "
                f"{first}..{first + self.n_roads - 1}",
            )  # fmt: skip
        with naming_dt(self._spec["dt"]):
            data = _native.replay(self._spec, road - first)
        metrics = data.pop("metrics")
        diverged = data.pop("diverged")
        meta = dict(self.meta, road=road, road_index=road)
        if "filter_start" in data:  # its comfort filters' stationary start (Run.comfort)
            meta["filter_start"] = tuple(data.pop("filter_start"))
        run = Run(data, meta)
        row = dict(zip(METRIC_NAMES, metrics))
        keep = METRIC_NAMES if self._shown is None else [n for n in self._shown if n in row]
        run.metrics = {n: row[n] for n in keep}
        run.diverged = divergence_text(diverged)
        return run

    def summary(self) -> Any:
        """Ensemble statistics of every numeric metric across the roads.

        Diverged roads are left out; so is, within a column, any non-finite value. The
        ``comfort_level`` band index and the label/flag columns are not summarised.

        Returns
        -------
        pandas.DataFrame
            One row per metric (index ``metric``), columns ``mean``, ``std`` (sample standard
            deviation, ddof = 1), ``p5``, ``p50``, ``p95`` (numpy's linear percentiles),
            ``ci95_low``, ``ci95_high`` (95 % confidence interval of the mean,
            ``mean -+ t(0.975, n-1) std / sqrt(n)`` with Student's t from scipy, or 1.96 when
            scipy is not installed; NaN for n < 2) and ``n`` (roads counted).
        """
        return summary_table(self.metrics)

    def __repr__(self) -> str:
        return f"Batch({self.n_roads} roads, {self.meta.get('controller')!r})"


@functools.lru_cache(maxsize=4)
def _frame_labels(names: tuple[str, ...]) -> tuple[Any, Units]:
    """The metrics frame's column index and units, made once per set of engine names (a
    string index of 86 names and their units cost ~0.15 ms a frame otherwise)."""
    import pandas as pd

    columns = pd.Index(names)
    return columns, Units(units_of([*names, *FRAME_COLUMNS]))


def batch(
    car: Vehicle | Sequence[Vehicle],
    controller: Any,
    road: Any,
    n_roads: int,
    seed: SeedLike = 0,
    speed: float | Sequence[float] = 20.0,
    duration: float = 10.0,
    dt: float = 1e-3,
    threads: int | None = None,
    progress: bool = True,
    record: Sequence[str] | None = None,
    decimate: int = 1,
    warmup: float | None = None,
    seat: tuple[float, float] = DEFAULT_SEAT,
    lanes: int = 8,
    first_road: int = 0,
    actuator: Actuator | SemiActiveDamper | None = None,
    sensor_noise: SensorNoise | None = None,
    start: str | None = None,
    metrics: Sequence[str] | None = None,
) -> Batch:
    """Simulate ``n_roads`` runs in parallel and stream their metrics.

    Parameters
    ----------
    car : Vehicle or sequence of Vehicle
        One car for every road, or one per road (a sweep).
    controller : Passive, PD, LMFC or a sequence of them (one per road)
    road : ISO8608Road, SineRoad, BumpRoad, ProfileRoad or FlatRoad
        A random road is generated per road from ``(seed, first_road + i)``; a fixed road is
        driven by every run.
    n_roads : int
        Number of runs (>= 1).
    seed : int, numpy.random.SeedSequence, numpy.random.Generator or None
        The randomness, mapped to the engine's 64-bit master seed as numpy users expect (an
        int is the master seed, a SeedSequence always gives the same batch, a Generator is
        advanced by one draw, None is fresh entropy; see :mod:`damperx.seeding`; the master
        seed used is ``meta["seed"]``). The same seed gives bit-identical metrics for any
        ``threads``.
    speed : float or sequence of float
        m/s, one for all or one per road.
    duration : float
        Measured time per road after the warm-up, s.
    dt : float
        RK4 step, s; refused, before any run, as in :func:`damperx.simulate` (RK4 stability,
        the road's shortest wavelength at every speed, the sensor-noise band).
    threads : int, optional
        Worker threads (all cores when None).
    progress : bool
        Show a tqdm progress bar (only for batches longer than about a second).
    record : sequence of str, optional
        Quantities to keep per road (see ``RECORDABLE``), every ``decimate``-th sample;
        nothing is kept by default, so memory holds the metrics alone.
    warmup : float, optional
        Simulated time before the statistics start, s. By default none where every run starts
        in its exact stationary state: a stationary start (the car, and the ISO 2631 weighting
        filters with it, from the same road lines) of a linear loop without sensor noise, and
        fixed roads. Elsewhere on a random road 1.0, for the start-up transient of a run from
        rest (whose road also fades in over its first half) or of a non-linear car started
        from its linear part's state. The default is the batch's, so its rows share one
        window: a sweep mixing in one run that is not exactly stationary gives 1 s to all
        (give ``warmup`` to compare such a sweep with separate batches). ``meta["warmup"]``
        says which.
    seat : (float, float)
        Seat position ahead of and to the left of the CG, m, for the ISO 2631 comfort metrics.
    lanes : int
        Most roads per SIMD vector: 1, 2, 4 or 8, capped at the active path's width
        (``damperx.build_info()["lanes"]``: 8 on AVX-512, 4 on AVX2, 1 on the SSE2 baseline). Results do
        not depend on it.
    first_road : int
        Number of the first road in the seeded sequence.
    actuator : Actuator or SemiActiveDamper, optional
        Force saturation, lag, rate limit (saturation statistics become metrics columns), or
        semi-active dampers that meet each demand as nearly as dissipation allows
        (``clip_fraction_*`` and ``damper_power_*`` then describe them).
    sensor_noise : SensorNoise, optional
        Measurement noise; road i draws it from stream ``first_road + i`` of ``seed``.
    start : {None, "stationary", "rest"}
        Initial state. ``"stationary"``: where the loop's linear part would be at t = 0 had it
        always driven this road (from the road's spectral lines and the exact resolvent; see
        the README), so random-road metrics are stationary from the start; on a sine road the
        steady state. ``"rest"``: static equilibrium, a random road faded in over the warm-up
        (on a :class:`~damperx.ProfileRoad`, the car's static equilibrium on the heights under
        its wheels at t = 0).
        None (default): stationary on random roads where every mode of the loop decays, rest
        otherwise (so the paper's undamped car with ``Passive`` starts at rest). A start that
        leaves a transient the slowest mode cannot clear within the warm-up and window (rest,
        saturation or rate limits, sensor noise) warns ``NonStationaryWarning``.
    metrics : sequence of str, optional
        The metrics columns to compute (names of ``damperx.METRIC_NAMES``, and ``"comfort"``
        for the ISO 2631 label): the engine streams only the groups of accumulators they need
        (``damperx.METRIC_GROUPS``: ``seat_aw`` needs the ISO 2631 filters, ``tyre_load_rms_fl``
        the corner statistics), so a batch that wants a few columns does not pay for every
        one. ``metrics`` (the frame) then holds just those columns in the order given, with
        ``diverged`` and ``divergence``; each column's values are the same bits as in a batch
        of every column. The lift-off fractions are always streamed (not shown unless named)
        for the model-validity warning. None (default): every column.

    Returns
    -------
    Batch

    Raises
    ------
    ParameterError
        For any invalid input, named. Roads that diverge do not raise: their row is flagged.
    KeyboardInterrupt
        Ctrl-C stops the batch within about a second.

    Warns
    -----
    ModelValidityWarning
        When a road driven on a ``tyre="linear"`` car has ``liftoff_fraction_*`` > 0: its
        linear tyre pulled, so that row is outside the model's validity. The message names
        the worst fraction, its corner and road, and the remedies.
    """
    result = _run_batch(
        car, controller, road, n_roads, seed, speed, duration, dt, threads, progress, record,
        decimate, warmup, seat, lanes, first_road, actuator, sensor_noise, start,
        metrics=metrics,
    )  # fmt: skip
    cars = car if isinstance(car, Sequence) else [car]
    linear = np.broadcast_to([c.tyre == "linear" for c in cars], (result.n_roads,))
    first = int(result._spec["first_road"])
    warn_if_tyre_pulls(result.column, linear, lambda i: f"road {first + i}", stacklevel=2,
                       car=lambda i: cars[i if len(cars) > 1 else 0])  # fmt: skip
    return result


def warn_if_tyre_pulls(
    column: Callable[[str], Any], linear: Any, name: Callable[[int], str], stacklevel: int,
    car: Callable[[int], Vehicle] | None = None, study: bool = False,
) -> None:
    """Warn (``ModelValidityWarning``) if a row run on a linear tyre (``linear``, one bool per
    row) has a positive ``liftoff_fraction_*``. ``column(metric)`` gives a metric's value per
    row; ``name(i)`` names row i in the message and ``car(i)`` gives its Vehicle (for the
    remedies that apply to it), each called for the one row named (a million-road batch
    builds no million labels); ``study`` words the remedies as a study's keys."""
    linear = np.asarray(linear, dtype=bool)
    if linear.any():
        rows = np.flatnonzero(linear)
        frac = np.stack([column(f"liftoff_fraction_{c}") for c in CORNERS], axis=1)[rows]
        which = None if car is None else (lambda i: car(int(rows[i])))
        _warn_liftoff(frac, _Named(rows, name), stacklevel + 1, car=which, study=study)


class _Named:
    """``name(rows[i])`` on indexing: the label of the i-th row of a selection."""

    def __init__(self, rows: Any, name: Callable[[int], str]) -> None:
        self.rows, self.name = rows, name

    def __getitem__(self, i: Any) -> str:
        return self.name(int(self.rows[i]))


def _default_warmup(car: Any, controller: Any, road: Any, speed: Any = 20.0,
                    duration: Any = 10.0, dt: Any = 1e-3, seat: Any = DEFAULT_SEAT,
                    actuator: Any = None, sensor_noise: Any = None, start: Any = None,
                    **_: Any) -> float:  # fmt: skip
    """The warm-up :func:`batch` gives a run of ``car`` under ``controller`` by default (the
    engine's rule reads the pair, the road's kind, the hardware and the start); the other
    keyword arguments of :func:`batch` are accepted and not read."""
    if isinstance(speed, Sequence):
        speed = speed[0]
    *_, warmup = batch_spec(car, controller, road, 1, 0, speed, duration, dt, [], 1, None, seat,
                            8, 0, actuator, sensor_noise, None, start, 3, False)  # fmt: skip
    return float(warmup)


def _run_batch(
    car: Any,
    controller: Any,
    road: Any,
    n_roads: Any,
    seed: Any = 0,
    speed: Any = 20.0,
    duration: Any = 10.0,
    dt: Any = 1e-3,
    threads: Any = None,
    progress: Any = True,
    record: Any = None,
    decimate: Any = 1,
    warmup: Any = None,
    seat: Any = DEFAULT_SEAT,
    lanes: Any = 8,
    first_road: Any = 0,
    actuator: Any = None,
    sensor_noise: Any = None,
    start: Any = None,
    stacklevel: int = 4,
    warn: bool = True,
    metrics: Any = None,
) -> Batch:
    """:func:`batch` (same arguments and defaults) without its validity warning, for callers
    that report it once for many batches (a sweep's workers, which run in threads) or run a
    check, not a result (a sweep's up-front probes); ``warn=False`` also silences the notes
    given before the run (stationarity, road extent), which a sweep gives once itself."""
    if threads is not None:
        threads = check_int("threads", threads, 1)
    spec, cars, ctrls, speeds, warmup = batch_spec(
        car, controller, road, n_roads, seed, speed, duration, dt, record, decimate, warmup,
        seat, lanes, first_road, actuator, sensor_noise, None, start, stacklevel, warn,
        metrics=metrics,
    )  # fmt: skip
    n_roads, seed = spec["n_roads"], spec["seed"]
    bar = None
    callback = None
    if progress and n_roads * duration / dt > 2e7 and os.environ.get("DAMPERX_NO_PROGRESS") != "1":
        from tqdm.auto import tqdm

        bar = tqdm(total=n_roads, unit="road", desc="damperx.batch")

        def callback(done: int) -> None:
            bar.update(done - bar.n)

    try:
        with naming_dt(spec["dt"]):
            out = _native.batch(spec, threads, callback)
    finally:
        if bar is not None:
            bar.update(bar.total - bar.n) if bar.n < bar.total else None
            bar.close()
    meta = {
        "car": cars[0] if len(cars) == 1 else cars,
        "controller": ctrls[0] if len(ctrls) == 1 else ctrls,
        "road": road,
        "seed": seed,
        "speed": speeds[0] if len(speeds) == 1 else speeds,
        "duration": duration,
        "dt": dt,
        "warmup": warmup,
        "start": spec["resolved_start"],
        "seat": spec["seat"],
        "actuator": actuator,
        "sensor_noise": sensor_noise,
        "metric_groups": tuple(spec["notes"]["metric_groups"]),
    }
    return Batch(spec, out, meta)
