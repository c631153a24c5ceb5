"""Monte-Carlo ensembles: :func:`batch` and the :class:`Batch` it returns."""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

import numpy as np

from . import _native
from .controllers import LMFC, PD, Passive, Skyhook, StateFeedback
from .hardware import Actuator, SensorNoise, hardware_native
import warnings

from .errors import NonStationaryWarning, check_real
from .errors import param_error as _param_error
from .roads import BumpRoad, FlatRoad, ISO8608Road, ProfileRoad, RoadExtentWarning, SineRoad
from .labelled import Traces
from .run import CORNERS, Run, _expect, _warn_liftoff
from .seeding import SeedLike, master_seed
from .units import label, metric_unit
from .vehicle import Vehicle

__all__ = ["batch", "Batch", "Traces", "DEFAULT_SEAT", "RECORDABLE"]

#: Driver's seat of a left-hand-drive saloon: 0.2 m ahead of the CG, 0.37 m to its left.
DEFAULT_SEAT = (0.2, 0.37)

#: Quantities ``record=`` accepts, with their widths.
RECORDABLE = {
    "states": 14,
    "forces": 4,
    "road": 4,
    "body_accel": 3,
    "suspension_travel": 4,
    "tire_force": 4,
    "seat_accel": 1,
}

_CONTROLLERS = (Passive, PD, LMFC, Skyhook, StateFeedback)
_ROADS = (ISO8608Road, FlatRoad, SineRoad, BumpRoad, ProfileRoad)


def _per_road(name: str, value: Any, kinds: tuple[type, ...], n_roads: int) -> list[Any]:
    items = list(value) if isinstance(value, Sequence) and not isinstance(value, str) else [value]
    if len(items) not in (1, n_roads):
        raise _param_error(name, f"{name}: needs one entry or n_roads = {n_roads}, got {len(items)}")
    for it in items:
        _expect(name, it, kinds)
    return items


def _int(name: str, value: Any, lo: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < lo:
        raise _param_error(name, f"{name} = {value!r} is invalid: expected an integer >= {lo}")
    return int(value)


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
        import pandas as pd

        self._spec = spec
        self.meta = meta
        names = list(out["names"])
        first = int(spec["first_road"])
        roads = pd.RangeIndex(first, first + len(out["metrics"]), name="road")
        df = pd.DataFrame(out["metrics"], columns=names, index=roads)
        labels = np.array(_native.comfort_labels() + [""], dtype=object)
        level = df["comfort_level"].to_numpy()
        idx = np.where(np.isfinite(level), level, len(labels) - 1).astype(int)
        df["comfort"] = labels[idx]
        df["diverged"] = False
        df["divergence"] = ""
        for road, t, quantity, value in out["diverged"]:
            df.loc[road, "diverged"] = True
            df.loc[road, "divergence"] = f"diverged at t = {t:g} s: {quantity} = {value:g}"
        self.metrics = label(df)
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
        from .labelled import batch_dataset

        return batch_dataset(self, with_metrics=True)

    def replay(self, road: int) -> Run:
        """The full :class:`Run` of road number ``road`` (a label of ``metrics.index``, i.e.
        ``first_road .. first_road + n_roads - 1``), every sample kept.

        Its ``metrics`` (a dict) are bit-identical to ``self.metrics.loc[road]``. A road that
        diverged replays up to the divergence; ``run.diverged`` then says where.
        """
        first = int(self._spec["first_road"])
        road = _int("road", road, 0)
        if not first <= road < first + self.n_roads:
            raise _param_error("road", f"road = {road} is invalid: expected "
                                       f"{first}..{first + self.n_roads - 1}")  # fmt: skip
        data = _native.replay(self._spec, road - first)
        metrics = data.pop("metrics")
        diverged = data.pop("diverged")
        run = Run(data, dict(self.meta, road=road, road_index=road))
        run.metrics = dict(zip(self.metrics.columns[: len(metrics)], metrics))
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
        from .compare import summary_table

        return summary_table(self.metrics)

    def __repr__(self) -> str:
        return f"Batch({self.n_roads} roads, {self.meta.get('controller')!r})"


def divergence_text(diverged: Any) -> str | None:
    """The message of a replay's ``diverged`` entry, or None for a road that did not."""
    return None if not diverged else f"diverged at t = {diverged[0][1]:g} s: {diverged[0][2]}"


def _batch_spec(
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
) -> tuple[dict[str, Any], list[Any], list[Any], list[float], float]:
    """The checked native spec of a batch (shared by :func:`batch` and random-road
    :func:`damperx.simulate`), with the per-road cars, controllers, speeds and the warm-up.
    Warns (at ``stacklevel`` of the caller's caller) when the statistics may not be stationary
    or a run drives past its random road's length."""
    n_roads = _int("n_roads", n_roads, 1)
    seed = master_seed(seed)
    first_road = _int("first_road", first_road, 0)
    decimate = _int("decimate", decimate, 1)
    lanes = _int("lanes", lanes, 1)
    cars = _per_road("car", car, (Vehicle,), n_roads)
    ctrls = _per_road("controller", controller, _CONTROLLERS, n_roads)
    _expect("road", road, _ROADS)
    speeds = speed if isinstance(speed, Sequence) else [speed]
    speeds = [check_real("speed", s) for s in speeds]
    if len(speeds) not in (1, n_roads):
        raise _param_error("speed", f"speed: needs one value or n_roads = {n_roads}")
    rec = list(record or [])
    for q in rec:
        if q not in RECORDABLE:
            raise _param_error("record", f"record: {q!r} is not one of {sorted(RECORDABLE)}")
    duration = check_real("duration", duration)
    dt = check_real("dt", dt)
    if warmup is None:
        warmup = 1.0 if isinstance(road, ISO8608Road) else 0.0
    warmup = check_real("warmup", warmup)
    if isinstance(road, ProfileRoad):
        road._check_extent(max(speeds) * (warmup + duration), stacklevel=5)
    if isinstance(road, ISO8608Road):
        if road.coherence == "isotropic" and road.track_width is None:
            tracks = {c.track for c in cars}
            if len(tracks) > 1:
                raise _param_error(
                    "track_width",
                    "cars with different track widths share one random road: give "
                    "ISO8608Road(track_width=...)",
                )
        road_native = road._spec(cars[0].track)
    else:
        road_native = road._to_native()
    if actuator is not None:
        _expect("actuator", actuator, (Actuator,))
    if sensor_noise is not None:
        _expect("sensor_noise", sensor_noise, (SensorNoise,))
    if start is not None and start not in ("stationary", "rest"):
        raise _param_error(
            "start", f"start = {start!r} is invalid: expected 'stationary', 'rest' or None"
        )
    spec = {
        "hardware": hardware_native(
            actuator, sensor_noise, seed if noise_seed is None else master_seed(noise_seed, "noise_seed")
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
    }
    notes = _native.check_batch(spec)
    spec["resolved_start"] = notes["start"]  # "rest", "stationary" or "mixed" (a sweep)
    ns = notes["nonstationary"]
    if ns is not None:
        mode = f"{ns['frequency']:.3g} Hz" if ns["frequency"] > 0 else "non-oscillatory"
        warnings.warn(
            f"the statistics may not be stationary: {ns['reason']}, and the slowest "
            f"closed-loop mode, {ns['mode']} (eigenvalue {ns['re']:.3g} {ns['im']:+.3g}j "
            f"rad/s, {mode}), "
            f"decays with time constant {ns['time_constant']:.3g} s, so up to "
            f"{100 * ns['share']:.0f} % of the mean squares over the {duration:g} s window "
            f"after the {warmup:g} s warm-up may be start-up transient; add damping, start "
            "stationary (start=None or 'stationary'), or lengthen the warm-up",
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
    actuator: Actuator | None = None,
    sensor_noise: SensorNoise | None = None,
    start: str | None = None,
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
        Simulated time before the statistics start, s: 1.0 for random roads (the ISO 2631
        weighting filters, which start from rest, settle in it; started from rest the road
        also fades in over its first half), 0 for fixed roads.
    seat : (float, float)
        Seat position ahead of and to the left of the CG, m, for the ISO 2631 comfort metrics.
    lanes : int
        Roads per SIMD vector: 1, 2, 4 or 8. Results do not depend on it.
    first_road : int
        Number of the first road in the seeded sequence.
    actuator : Actuator, optional
        Force saturation, lag, rate limit (saturation statistics become metrics columns).
    sensor_noise : SensorNoise, optional
        Measurement noise; road i draws it from stream ``first_road + i`` of ``seed``.
    start : {None, "stationary", "rest"}
        Initial state. ``"stationary"``: where the loop's linear part would be at t = 0 had it
        always driven this road (from the road's spectral lines and the exact resolvent; see
        the README), so random-road metrics are stationary from the start; on a sine road the
        steady state. ``"rest"``: static equilibrium, the road faded in over the warm-up.
        None (default): stationary on random roads where every mode of the loop decays, rest
        otherwise (so the paper's undamped car with ``Passive`` starts at rest). A start that
        leaves a transient the slowest mode cannot clear within the warm-up and window (rest,
        saturation or rate limits, sensor noise) warns ``NonStationaryWarning``.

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
    )  # fmt: skip
    cars = car if isinstance(car, Sequence) else [car]
    linear = np.broadcast_to([c.tyre == "linear" for c in cars], (result.n_roads,))
    roads = [f"road {i}" for i in result.metrics.index]
    warn_if_tyre_pulls(result.metrics, linear, roads, stacklevel=2)
    return result


def warn_if_tyre_pulls(metrics: Any, linear: Any, where: Any, stacklevel: int) -> None:
    """Warn (``ModelValidityWarning``) if a row of ``metrics`` run on a linear tyre
    (``linear``, one bool per row) has a positive ``liftoff_fraction_*``; ``where[i]`` names
    row i in the message."""
    linear = np.asarray(linear, dtype=bool)
    if linear.any():
        frac = metrics[[f"liftoff_fraction_{c}" for c in CORNERS]].to_numpy()[linear]
        _warn_liftoff(frac, np.asarray(where, dtype=object)[linear], stacklevel + 1)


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
) -> Batch:
    """:func:`batch` (same arguments and defaults) without its validity warning, for callers
    that report it once for many batches (a sweep's workers, which run in threads) or run a
    check, not a result (a sweep's up-front probes)."""
    if threads is not None:
        threads = _int("threads", threads, 1)
    spec, cars, ctrls, speeds, warmup = _batch_spec(
        car, controller, road, n_roads, seed, speed, duration, dt, record, decimate, warmup,
        seat, lanes, first_road, actuator, sensor_noise, None, start, stacklevel,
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
    }
    return Batch(spec, out, meta)
