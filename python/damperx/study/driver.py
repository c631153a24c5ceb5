"""The sweep driver, :func:`sweep`: merges a base scenario with axes into a :class:`Study`,
runs the runs no store holds yet in chunks (in-process or on any ``concurrent.futures``
executor, a bounded number in flight), streams them into a store or memory, and returns rows
and per-point summaries. What the engine notes about a point before it runs (statistics that
may not be stationary, a road shorter than the drive) is warned once here, in the caller's
thread, naming the point; workers run silent. pyarrow and tqdm are imported when used."""

from __future__ import annotations

import dataclasses
import json
import math
import os
import tomllib
import warnings
from collections.abc import Iterator, Mapping
from concurrent.futures import FIRST_COMPLETED, Executor, wait
from typing import Any

import numpy as np

from ..batch import warn_if_tyre_pulls
from ..errors import NonStationaryWarning, param_error
from ..roads import ProfileRoad, RoadExtentWarning
from ..seeding import master_seed
from ..spec import batch_spec, nonstationary_text
from . import store as _store
from .schema import (
    _CONTROLLER_TYPES, _HARDWARE, _ROAD_TYPES, _RUN_AXES, _RUN_SCALARS, _SECTIONS,
    _VEHICLE_KEYS, ON_REFUSED, _section_from_object,
)  # fmt: skip
from .study import Study
from .workers import run_chunk

__all__ = ["sweep", "SweepResult", "SweepInterrupted"]


class SweepInterrupted(KeyboardInterrupt):
    """Ctrl-C during :func:`sweep`: a ``KeyboardInterrupt`` saying what was kept.

    Attributes
    ----------
    store : str or None
        The store folder (None for a sweep into memory, which keeps nothing).
    chunks_stored, n_chunks : int
        Chunk files of the study in the store, and how many the whole study needs.
    runs_stored, n_runs : int
        (point, road) runs stored, and how many the study runs (refused points excluded).
    """

    def __init__(self, store: str | None, chunks_stored: int, n_chunks: int,
                 runs_stored: int, n_runs: int) -> None:  # fmt: skip
        self.store, self.chunks_stored, self.n_chunks = store, chunks_stored, n_chunks
        self.runs_stored, self.n_runs = runs_stored, n_runs
        if store is None:
            text = (f"interrupted after {runs_stored} of {n_runs} runs; nothing was kept "
                    "(sweep(..., store=FOLDER) keeps finished chunks to resume from)")  # fmt: skip
        else:
            text = (f"interrupted: {chunks_stored} of {n_chunks} chunks ({runs_stored} of "
                    f"{n_runs} runs) are stored in {store!r}; run the same sweep with the same "
                    "store again to resume (only the missing runs are computed)")  # fmt: skip
        super().__init__(text)

@dataclasses.dataclass
class SweepResult:
    """What :func:`sweep` returns; unpacks as ``rows, summary = result``.

    Attributes
    ----------
    rows : pandas.DataFrame
        One row per (point, road): ``point``, ``road`` (number in the seeded sequence), the
        point's parameters, then damperx's metrics plus ``travel_peak`` (largest of the four
        corners' peak suspension travel) and ``refused`` (why the engine refused the point,
        empty for a point that ran; a refused point's metrics are NaN). Every column is
        defined in ``docs/columns.md``.
    summary : pandas.DataFrame
        One row per point: its parameters, ``n_roads`` (roads it ran on), ``n_diverged``,
        ``refused`` and, for every metric ``m`` over the roads that did not diverge,
        ``m_mean``, ``m_std`` (ddof 1), ``m_p95`` and ``m_max``.
    store : str or None
        The store folder, if any.
    computed : int
        Chunks computed by this call (the others were already in the store).
    n_chunks : int
        Chunks holding the study's runs: those computed and the stored ones.
    computed_runs, n_runs : int
        (point, road) runs computed by this call, and the runs of the study (refused points
        are not run).
    n_refused : int
        Points the engine refused (their rows: NaN metrics, the reason in ``refused``).
    """

    rows: Any
    summary: Any
    store: str | None
    computed: int
    n_chunks: int
    computed_runs: int = 0
    n_runs: int = 0
    n_refused: int = 0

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
        raise param_error(
            key,
            "give the axis as section.key (e.g. vehicle.ms, run.speed)",
            keyed=True,
        )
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
        raise param_error(
            "base",
            f"expected a config dict, a TOML path or a Study, got {type(base)}",
            keyed=True,
        )
    for key, value in (axes or {}).items():
        sec, name = _resolve_key(key)
        if sec not in _SECTIONS:
            raise param_error(key, f"unknown section {sec!r}", keyed=True)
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
    on_refused: str | None = None,
) -> SweepResult:
    """Run a parameter study: every point of the product of the axes over ``n_roads`` roads.

    Parameters
    ----------
    base : mapping, str/PathLike or Study
        The scenario: a TOML-shaped dict (sections may be damperx objects, e.g.
        ``{"vehicle": Vehicle(), "controller": LMFC(), "road": ISO8608Road("C"),
        "actuator": Actuator(saturation=1050.0)}``, and a top-level ``"zip"`` links axes),
        a TOML file, or a :class:`Study`. Lists in it are axes too.
    axes : mapping, optional
        ``"section.key" -> list`` (or a range ``{"min": .., "max": .., "log": ..}``); a bare
        key is accepted when only one section has it (``"ms"``, ``"speed"``, ``"km"``,
        ``"c_sky"``, ``"saturation"``). Hardware keys are ``"actuator.saturation"``,
        ``"actuator.bandwidth"``, ``"actuator.rate_limit"`` (inf: no limit); with
        ``"actuator.type": "semi_active"`` (or an axis of types), ``"actuator.c_min"``,
        ``"actuator.c_max"``, ``"actuator.response_time"`` (a ``damperx.SemiActiveDamper``);
        and
        ``"sensor_noise.heave"`` ... ``"sensor_noise.roll_rate"``, ``"sensor_noise.bandwidth"``;
        a scalar fixes the key.
    n_roads, seed : int, optional
        Roads per point and master seed; they override ``[run]``. ``seed`` may also be a
        ``numpy.random.SeedSequence`` or ``Generator`` (see :mod:`damperx.seeding`); the study
        and its store record the int master seed it maps to.
    store : path, optional
        A folder for a persistent Parquet store (see :func:`damperx.load`). Re-run with the
        same study to finish an interrupted sweep, or with a grown one (more axis values,
        points or roads): only the runs the store lacks are computed.
    executor : concurrent.futures.Executor, optional
        Where chunks run: a ``ProcessPoolExecutor`` (any start method), a Dask
        ``client.get_executor()`` ... In-process when None.
    common_random_numbers : bool, optional
        True (default): every point drives roads ``0..n_roads-1`` of the seed; False: point
        ``p`` drives roads ``p*n_roads .. (p+1)*n_roads - 1``.
    chunk_roads : int, optional
        (point, road) runs per chunk (one task, one file); by default about a second of work,
        and at least ~64 chunks for large sweeps. A store keeps its chunking unless given.
    progress : bool
        Show a progress bar of points and roads done.
    threads : int, optional
        Engine threads per chunk: all cores in-process, 1 per task with an executor.
    on_refused : {"record", "error"}, optional
        Overrides ``[run] on_refused``: a point the engine refuses (an unstable loop, a step
        RK4 cannot take) is recorded in the ``refused`` column (default), or raises.

    Returns
    -------
    SweepResult
        ``rows, summary = damperx.sweep(...)``; bit-identical whatever the executor, the
        threads, the interruptions or the growth of the store.

    Raises
    ------
    ParameterError
        For an invalid study, naming the key; :class:`damperx.StoreMismatchError` for a
        store holding points the study does not keep.
    SweepInterrupted
        On Ctrl-C (a ``KeyboardInterrupt``), saying how many chunks are stored.

    Warns
    -----
    ModelValidityWarning
        Once, when a (point, road) on a ``tyre="linear"`` car has ``liftoff_fraction_*`` > 0
        (see :func:`damperx.batch`), naming the worst.
    NonStationaryWarning, RoadExtentWarning
        Once per group of points driving one road, naming the worst point (see
        :func:`damperx.batch`).
    """
    if seed is not None:  # a SeedSequence or Generator becomes the int master seed it maps to
        seed = master_seed(seed)
    if on_refused is not None and on_refused not in ON_REFUSED:
        raise param_error(
            "on_refused",
            f"on_refused = {on_refused!r} is invalid: expected one of "
            f"{', '.join(repr(v) for v in ON_REFUSED)}",
        )
    overrides = {"n_roads": n_roads, "seed": seed, "chunk_roads": chunk_roads,
                 "common_random_numbers": common_random_numbers,
                 "on_refused": on_refused}  # fmt: skip
    cfg, base_dir = _merge(base, axes, {k: v for k, v in overrides.items() if v is not None})
    study = cfg if isinstance(cfg, Study) else Study(cfg, base_dir=base_dir)
    if threads is not None and (isinstance(threads, bool) or not isinstance(threads, int)
                                or threads < 1):  # fmt: skip
        raise param_error(
            "threads",
            f"{threads!r} is invalid: expected an integer >= 1",
            keyed=True,
        )
    if executor is not None and not isinstance(executor, Executor):
        raise param_error(
            "executor",
            f"expected a concurrent.futures.Executor, got {type(executor)}",
            keyed=True,
        )
    task_threads = threads if threads is not None else (1 if executor is not None else None)

    st = _store.Store.open(store, study) if store is not None else None
    try:
        _warn_notes(study)
        chunk = study.chunk_roads or (st.chunk_roads if st else None) or study.auto_chunk_roads()
        if st is not None:
            st.begin(chunk)
        run_slots = study.run_slots()
        if st is not None:
            have, n_stored_files = st.stored_slots()
        else:
            have, n_stored_files = np.zeros(0, np.int64), 0
        todo = np.setdiff1d(run_slots, have, assume_unique=True)
        tasks = {t["chunk"]: t for t in study.plan(chunk, todo)}
        n_chunks = n_stored_files + len(tasks)
        tables: list[Any] = []
        bar = _Progress(study, run_slots.size, run_slots.size - todo.size, progress)
        done = written = 0
        try:
            for result in _execute(list(tasks.values()), executor, task_threads):
                task = tasks[result["chunk"]]
                table = _store.chunk_table(study, task, result)
                if st is not None:
                    st.write_chunk(result["chunk"], table)
                else:
                    tables.append(table)
                done += len(task["slots"])
                written += 1
                bar.update(task)
        except KeyboardInterrupt:
            if st is None:
                raise SweepInterrupted(None, 0, n_chunks, done, int(run_slots.size)) from None
            # What the store holds now, read back: the interrupt may land after a chunk's
            # file is in place but before this loop counted it.
            try:
                now, files = st.stored_slots()
                stored_runs = int(np.intersect1d(now, run_slots).size)
            except Exception:  # noqa: BLE001 - the counts kept here, if the store does not read back
                files, stored_runs = n_stored_files + written, int(run_slots.size - todo.size + done)
            raise SweepInterrupted(st.path, files, n_chunks, stored_runs,
                                   int(run_slots.size)) from None  # fmt: skip
        finally:
            bar.close()
        if st is not None:
            rows, summary = st.finish()
        else:
            points = _store.points_table(study)
            rows_t = _store.assemble(points, study.n_roads, tables, partial=False, path="")
            rows, summary = _store.frames(rows_t, _store.summarise(points, rows_t))
    finally:
        if st is not None:
            st.close()
    point, road = rows["point"].to_numpy(), rows["road"].to_numpy()
    linear = [study.objects[p][0].tyre == "linear" for p in point]
    warn_if_tyre_pulls(lambda c: rows[c].to_numpy(), linear,
                       lambda i: f"point {point[i]}, road {road[i]}", stacklevel=2,
                       car=lambda i: study.objects[point[i]][0], study=True)  # fmt: skip
    return SweepResult(rows, summary, None if st is None else st.path, len(tasks), n_chunks,
                       int(todo.size), int(run_slots.size), len(study.refused))  # fmt: skip


def _point_name(study: Study, p: int) -> str:
    """``point p (key = value, ...)`` with the parameters that vary across the study."""
    varying = [k for k in study.parameter_columns
               if len({repr(q[k]) for q in study.points}) > 1]  # fmt: skip
    params = ", ".join(f"{k} = {study.points[p][k]!r}" for k in varying[:6])
    return f"point {p}" + (f" ({params})" if params else "")


def _warn_notes(study: Study) -> None:
    """Warn, once per group of points sharing a road and a window, what the engine notes
    before running them (as :func:`damperx.batch` would for each), naming the worst point."""
    groups: dict[tuple[Any, ...], list[int]] = {}
    for p in range(study.n_points):
        if p not in study.refused:
            groups.setdefault(study.group_key(p), []).append(p)
    for pts in groups.values():
        def notes(sel: list[int]) -> dict[str, Any]:
            pt = study.points[sel[0]]
            act, noise = study.hardware[sel[0]]
            spec, *_ = batch_spec(
                [study.objects[p][0] for p in sel], [study.objects[p][1] for p in sel],
                study.objects[sel[0]][2], len(sel), study.seed,
                [study.points[p]["speed"] for p in sel], pt["duration"], pt["dt"], [], 1,
                pt["warmup"], (pt["seat_x"], pt["seat_y"]), 8, 0, act, noise, warn=False,
            )  # fmt: skip
            return dict(spec["notes"])

        found = notes(pts)
        ns = found["nonstationary"]
        if ns is not None:
            worst = pts
            while len(worst) > 1:  # halve towards a point with the group's largest share
                half = notes(worst[: len(worst) // 2])["nonstationary"]
                worst = (worst[: len(worst) // 2] if half is not None
                         and half["share"] == ns["share"] else worst[len(worst) // 2:])  # fmt: skip
            pt = study.points[worst[0]]
            text = nonstationary_text(ns, pt["duration"], pt["warmup"], start_remedy=False,
                                      warmup_name="run.warmup")  # fmt: skip
            warnings.warn(f"{_point_name(study, worst[0])}: {text}", NonStationaryWarning,
                          stacklevel=3)  # fmt: skip
        road = study.objects[pts[0]][2]
        if isinstance(road, ProfileRoad) and road.outside == "warn":  # as batch() warns it
            pt = study.points[pts[0]]
            far = max(pts, key=lambda p: study.points[p]["speed"])
            drive = study.points[far]["speed"] * (pt["warmup"] + pt["duration"])
            if drive > float(road.x[-1]):
                warnings.warn(
                    f"{_point_name(study, far)}: the run drives the front wheels to {drive:g} m "
                    f"but the profile ends at {float(road.x[-1]):g} m: the road is 0 beyond it; "
                    'road.outside = "zero" accepts this silently',
                    RoadExtentWarning,
                    stacklevel=3,
                )
        if "road_length" in found and found["distance"] > found["road_length"]:
            far = max(pts, key=lambda p: study.points[p]["speed"])
            need = math.ceil(found["distance"])
            warnings.warn(
                f"{_point_name(study, far)}: a run drives {found['distance']:.6g} m of road "
                f"(rear axle from -wheelbase to the front's end) but each random road is "
                f"{found['road_length']:g} m long: beyond it the road repeats its lines; set "
                f"road.length = {need} (m) or more",
                RoadExtentWarning,
                stacklevel=3,
            )


def _execute(
    tasks: list[dict[str, Any]], executor: Executor | None, threads: int | None
) -> Iterator[dict[str, Any]]:
    for t in tasks:
        t["threads"] = threads
    if executor is None:
        for t in tasks:
            yield run_chunk(t)
        return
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
    def __init__(self, study: Study, total: int, initial: int, on: bool):
        self.bar = None
        if on and os.environ.get("DAMPERX_NO_PROGRESS") != "1":
            from tqdm.auto import tqdm

            self.bar = tqdm(total=total, initial=initial, unit="road", desc="damperx.sweep")

    def update(self, t: dict[str, Any]) -> None:
        if self.bar is not None:
            self.bar.update(len(t["slots"]))

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
