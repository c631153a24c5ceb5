"""The sweep driver, :func:`sweep`: merges a base scenario with axes into a :class:`Study`,
runs its chunks (in-process or on any ``concurrent.futures`` executor, a bounded number in
flight), streams them into a store or memory, and returns rows and per-point summaries.
pyarrow and tqdm are imported when used."""

from __future__ import annotations

import dataclasses
import json
import os
import tomllib
from collections.abc import Iterator, Mapping
from concurrent.futures import FIRST_COMPLETED, Executor, wait
from typing import Any

import numpy as np

from ..batch import warn_if_tyre_pulls
from ..errors import param_error
from ..seeding import master_seed
from . import store as _store
from .schema import (
    _CONTROLLER_TYPES, _HARDWARE, _ROAD_TYPES, _RUN_AXES, _RUN_SCALARS, _SECTIONS,
    _VEHICLE_KEYS, _section_from_object,
)  # fmt: skip
from .study import Study
from .workers import run_chunk

__all__ = ["sweep", "SweepResult"]

@dataclasses.dataclass
class SweepResult:
    """What :func:`sweep` returns; unpacks as ``rows, summary = result``.

    Attributes
    ----------
    rows : pandas.DataFrame
        One row per (point, road): ``point``, ``road`` (number in the seeded sequence), the
        point's parameters, then damperx's metrics plus ``travel_peak`` (largest of the four
        corners' peak suspension travel).
    summary : pandas.DataFrame
        One row per point: its parameters, ``n_roads``, ``n_diverged`` and, for every metric
        ``m`` over the roads that did not diverge, ``m_mean``, ``m_std`` (ddof 1), ``m_p95``
        and ``m_max``.
    store : str or None
        The store folder, if any.
    computed : int
        Chunks computed by this call (the others were already in the store).
    n_chunks : int
    """

    rows: Any
    summary: Any
    store: str | None
    computed: int
    n_chunks: int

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
) -> SweepResult:
    """Run a parameter study: every point of the product of the axes over ``n_roads`` roads.

    Parameters
    ----------
    base : mapping, str/PathLike or Study
        The scenario: a TOML-shaped dict (sections may be damperx objects, e.g.
        ``{"vehicle": Vehicle(), "controller": LMFC(), "road": ISO8608Road("C"),
        "actuator": Actuator(saturation=1050.0)}``), a TOML file, or a :class:`Study`.
        Lists in it are axes too.
    axes : mapping, optional
        ``"section.key" -> list`` (or a range ``{"min": .., "max": .., "log": ..}``); a bare
        key is accepted when only one section has it (``"ms"``, ``"speed"``, ``"km"``,
        ``"c_sky"``, ``"saturation"``). Hardware keys are ``"actuator.saturation"``,
        ``"actuator.bandwidth"``, ``"actuator.rate_limit"`` (inf: no limit) and
        ``"sensor_noise.heave"`` ... ``"sensor_noise.roll_rate"``, ``"sensor_noise.bandwidth"``;
        a scalar fixes the key.
    n_roads, seed : int, optional
        Roads per point and master seed; they override ``[run]``. ``seed`` may also be a
        ``numpy.random.SeedSequence`` or ``Generator`` (see :mod:`damperx.seeding`); the study
        and its store record the int master seed it maps to.
    store : path, optional
        A folder for a persistent, resumable Parquet store (see :func:`damperx.load`). Re-run
        with the same study to finish an interrupted sweep: only missing chunks are computed.
    executor : concurrent.futures.Executor, optional
        Where chunks run: a ``ProcessPoolExecutor``, a Dask ``client.get_executor()`` ...
        In-process when None.
    common_random_numbers : bool, optional
        True (default): every point drives roads ``0..n_roads-1`` of the seed; False: point
        ``p`` drives roads ``p*n_roads .. (p+1)*n_roads - 1``.
    chunk_roads : int, optional
        (point, road) runs per chunk (one task, one file); by default about a second of work,
        and at least ~64 chunks for large sweeps. A store keeps its chunking.
    progress : bool
        Show a progress bar of points and roads done.
    threads : int, optional
        Engine threads per chunk: all cores in-process, 1 per task with an executor.

    Returns
    -------
    SweepResult
        ``rows, summary = damperx.sweep(...)``; bit-identical whatever the executor, the
        threads or the interruptions.

    Raises
    ------
    ParameterError
        For an invalid study, naming the key; :class:`damperx.StoreMismatchError` for a
        store made by a different study.

    Warns
    -----
    ModelValidityWarning
        Once, when a (point, road) on a ``tyre="linear"`` car has ``liftoff_fraction_*`` > 0
        (see :func:`damperx.batch`), naming the worst.
    """
    if seed is not None:  # a SeedSequence or Generator becomes the int master seed it maps to
        seed = master_seed(seed)
    overrides = {"n_roads": n_roads, "seed": seed, "chunk_roads": chunk_roads,
                 "common_random_numbers": common_random_numbers}  # fmt: skip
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
        chunk = study.chunk_roads or (st.chunk_roads if st else None) or study.auto_chunk_roads()
        if st is not None:
            st.begin(chunk)
        tasks = study.plan(chunk)
        done = st.done_chunks() if st is not None else set()
        todo = [t for t in tasks if t["chunk"] not in done]
        tables: dict[int, Any] = {}
        bar = _Progress(study, tasks, done, progress)
        try:
            for result in _execute(todo, executor, task_threads):
                table = _store.chunk_table(study, tasks[result["chunk"]], result)
                if st is not None:
                    st.write_chunk(result["chunk"], table)
                else:
                    tables[result["chunk"]] = table
                bar.update(tasks[result["chunk"]])
        finally:
            bar.close()
        if st is not None:
            rows, summary = st.finish(len(tasks))
        else:
            import pyarrow as pa

            rows_t = pa.concat_tables([tables[c] for c in sorted(tables)])
            rows, summary = _store.frames(rows_t, _store.summarise(study, rows_t))
    finally:
        if st is not None:
            st.close()
    point, road = rows["point"].to_numpy(), rows["road"].to_numpy()
    linear = [study.objects[p][0].tyre == "linear" for p in point]
    warn_if_tyre_pulls(lambda c: rows[c].to_numpy(), linear,
                       lambda i: f"point {point[i]}, road {road[i]}", stacklevel=2)  # fmt: skip
    return SweepResult(rows, summary, None if st is None else st.path, len(todo), len(tasks))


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
    def __init__(self, study: Study, tasks: list[dict[str, Any]], done: set[int], on: bool):
        self.n_roads = study.n_roads
        self.left = np.full(study.n_points, study.n_roads)
        for t in tasks:
            if t["chunk"] in done:
                self._take(t)
        self.bar = None
        if on and os.environ.get("DAMPERX_NO_PROGRESS") != "1":
            from tqdm.auto import tqdm

            total = study.n_points * study.n_roads
            initial = sum(t["stop"] - t["start"] for t in tasks if t["chunk"] in done)
            self.bar = tqdm(total=total, initial=initial, unit="road", desc="damperx.sweep")
            self._postfix(study.n_points)

    def _take(self, t: dict[str, Any]) -> None:
        slots = np.arange(t["start"], t["stop"]) // self.n_roads
        np.subtract.at(self.left, slots, 1)

    def _postfix(self, n_points: int) -> None:
        if self.bar is not None:
            self.bar.set_postfix_str(f"points {int((self.left == 0).sum())}/{n_points}")

    def update(self, t: dict[str, Any]) -> None:
        self._take(t)
        if self.bar is not None:
            self.bar.update(t["stop"] - t["start"])
            self._postfix(self.left.size)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
