"""The persistent, resumable, growable result store of a sweep, and :func:`load`.

Layout of a store folder::

    manifest.json              study config, its hash, damperx version, engine build, chunking
    points.parquet             a row per point: its key, first road, refusal and parameters
    rows/chunk-<name>.parquet  a row per (point, road) run: its point's key, road, metrics
    summary.parquet            a row per point (written when every run is in)

A run is keyed by what defines it, its point's key (:attr:`Study.point_keys`: car, controller,
road, speed, step, duration, hardware, seed) and its road number, never by its position in a
study. A re-run of the study computes the runs no chunk file holds (an interrupted sweep
resumes); a grown study (more axis values, points, or roads) reuses every stored run and
computes only the new ones, with results bit-identical to a fresh run of the grown study. A
study must keep every point the store holds, with its roads: one that changes a stored point
(another seed, duration, road, car ...), drops one, or moves its roads (without common random
numbers a point's roads follow its position) is refused, naming the keys that differ
(:class:`StoreMismatchError`), and so is a store of another damperx version or engine build.

Every file is written to a temporary name, flushed to disk, then renamed into place
(``os.replace``), so a sweep killed at any moment leaves only whole files. A chunk is named by
its runs, so the same runs give the same file. A lock file keeps two sweeps from writing one
store at once.

pyarrow and pandas are imported where a table is written or read (``import damperx`` stays
light); ``fcntl`` where the lock is taken (POSIX only).
"""

from __future__ import annotations

import hashlib
import json
import os
import re
from typing import Any

import numpy as np

from .. import _native
from ..errors import DamperxError, param_error, ParameterError
from ..run import CORNERS
from ..units import label
from .study import Study

__all__ = ["load", "StoreMismatchError", "StoreIncompleteError", "FORMAT"]

#: Store format tag, in the manifest.
FORMAT = "damperx-sweep/2"
_CHUNK = re.compile(r"^chunk-([0-9a-f]{16})\.parquet$")
#: The key column of the chunk files and of points.parquet (not of the returned tables).
_KEY = "point_key"


class StoreMismatchError(ParameterError):
    """A store folder whose points the given study does not keep (another study, or one that
    changes a stored point), or of another damperx version or engine build.

    Attributes
    ----------
    differences : list of str
        Each differing key, with the store's value and the given one, and the stored points
        the study no longer has.
    """

    differences: list[str]


class StoreIncompleteError(DamperxError):
    """:func:`load` of a sweep that has not finished (re-run it, or ``partial=True``)."""


def _version() -> str:
    return str(_native.__version__)


_ENGINE: list[str] = []


def _engine() -> str:
    """SHA-256 of the compiled engine: a rebuilt engine may round differently, so a store
    refuses to mix its results with an older build's, even at the same version number."""
    if not _ENGINE:
        h = hashlib.sha256()
        with open(_native.__file__, "rb") as f:
            for block in iter(lambda: f.read(1 << 20), b""):
                h.update(block)
        _ENGINE.append(h.hexdigest()[:16])
    return _ENGINE[0]


def _atomic_write(path: str, write: Any) -> None:
    tmp = f"{os.path.join(os.path.dirname(path), '.' + os.path.basename(path))}.tmp-{os.getpid()}"
    try:
        with open(tmp, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    try:  # make the rename itself durable
        fd = os.open(os.path.dirname(path) or ".", os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
    except OSError:
        pass


def _diff(a: Any, b: Any, prefix: str = "") -> list[str]:
    if isinstance(a, dict) and isinstance(b, dict):
        out = []
        for k in sorted(set(a) | set(b)):
            key = f"{prefix}.{k}" if prefix else k
            if k not in a:
                out.append(f"{key}: not set in the store, {b[k]!r} now")
            elif k not in b:
                out.append(f"{key}: {a[k]!r} in the store, not set now")
            else:
                out.extend(_diff(a[k], b[k], key))
        return out
    return [] if a == b else [f"{prefix}: {a!r} in the store, {b!r} now"]


def _mismatch(path: str, diffs: list[str]) -> StoreMismatchError:
    err = param_error(
        "store",
        f"store {path!r} holds points this study does not keep; refusing to mix results (a "
        "store grows by axis values, points and roads, keeping every stored point; use a new "
        "store folder otherwise). Differences: " + "; ".join(diffs),
        StoreMismatchError,
    )
    err.differences = diffs
    return err


class Store:
    """An open store folder (created if needed), locked for the duration of a sweep."""

    def __init__(self, path: str, study: Study) -> None:
        self.path = path
        self.study = study
        self.rows_dir = os.path.join(path, "rows")
        self.manifest_path = os.path.join(path, "manifest.json")
        self.points_path = os.path.join(path, "points.parquet")
        self.chunk_roads: int | None = None
        self._lock: Any = None
        self._manifest: dict[str, Any] | None = None

    @classmethod
    def open(cls, path: str | os.PathLike[str], study: Study) -> Store:
        path = os.fspath(path)
        if os.path.exists(path) and not os.path.isdir(path):
            raise param_error("store", f"store {path!r} exists and is not a folder")
        os.makedirs(os.path.join(path, "rows"), exist_ok=True)
        st = cls(path, study)
        st._acquire()
        try:
            st._check()
        except BaseException:
            st.close()
            raise
        return st

    def _acquire(self) -> None:
        import fcntl

        self._lock = open(os.path.join(self.path, ".lock"), "w")
        try:
            fcntl.flock(self._lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            self._lock.close()
            self._lock = None
            raise param_error(
                "store",
                f"store {self.path!r} is in use by another running sweep",
            ) from None

    def _check(self) -> None:
        """Refuse a store this study cannot extend (see the module docs)."""
        import pyarrow.parquet as pq

        if not os.path.exists(self.manifest_path):
            stray = [f for f in os.listdir(self.rows_dir) if f.endswith(".parquet")]
            if stray:
                raise param_error(
                    "store",
                    f"store {self.path!r} has chunk files but no manifest.json",
                )
            return
        with open(self.manifest_path) as f:
            man = json.load(f)
        if man.get("format") != FORMAT:
            old = str(man.get("format", ""))
            why = (f"made by an older damperx ({old}: chunks by position, not keyed by "
                   "point), so its rows cannot be matched to points"
                   if old.startswith("damperx-sweep/") else f"not a damperx sweep store ({FORMAT})")  # fmt: skip
            raise _mismatch(self.path, [f"format: {why}"])
        study = self.study
        diffs = []
        if man.get("damperx_version") != _version():
            diffs.append(
                f"damperx version: {man.get('damperx_version')} in the store, {_version()} now"
            )
        if man.get("engine") != _engine():
            diffs.append(f"engine build: {man.get('engine')} in the store, {_engine()} now")
        if man.get("sampler") and study.sampler and man["sampler"] != study.sampler:
            diffs.append(f"sampler: {man['sampler']!r} in the store, {study.sampler!r} now")
        if not os.path.exists(self.points_path):
            raise _mismatch(self.path, ["points.parquet: missing (the store's points are "
                                        "unknown, so its rows cannot be matched)"])  # fmt: skip
        lost = self._lost_points(pq.read_table(self.points_path), int(man["n_roads"]))
        if lost:
            config_diffs = [d for d in _diff(man.get("config"), study.config)
                            if not d.startswith(("run.chunk_roads", "run.on_refused"))]  # fmt: skip
            if man.get("config_hash") != study.hash and not config_diffs:
                why = [w for w, on in (("a road.file profile", study._profiles),
                                       ("the controller.matrices file",
                                        "matrices" in study.config["controller"]))
                       if on]  # fmt: skip
                config_diffs.append("config hash differs" + (
                    f" (the contents of {' or '.join(why)} changed)" if why else ""))
            diffs += config_diffs + lost
        if diffs:
            raise _mismatch(self.path, diffs)
        self._manifest = man
        self.chunk_roads = int(man["chunk_roads"])

    def _lost_points(self, stored: Any, n_roads: int) -> list[str]:
        """The stored points the study does not keep with all their roads, described (at
        most three, then a count)."""
        study = self.study
        index = {k: p for p, k in enumerate(study.point_keys)}
        keys = stored.column(_KEY).to_pylist()
        first = stored.column("first_road").to_pylist()
        out = []
        n_lost = 0
        for q, (key, r0) in enumerate(zip(keys, first)):
            p = index.get(key)
            if p is None:
                why = "is not a point of the study now"
            elif study.first_road(p) != r0:
                why = (f"drives roads {r0}..{r0 + n_roads - 1} in the store, "
                       f"{study.first_road(p)}.. now (without common random numbers a point's "
                       "roads follow its position in the study)")  # fmt: skip
            elif study.n_roads < n_roads:
                why = f"has {n_roads} roads in the store, {study.n_roads} now"
            else:
                continue
            n_lost += 1
            if len(out) < 3:
                out.append(f"stored point {q} ({_point_text(stored, q)}) {why}")
        if n_lost > len(out):
            out.append(f"and {n_lost - len(out)} more stored points")
        return out

    def begin(self, chunk_roads: int) -> None:
        """Write the manifest and the points of this study (a grown study replaces the
        store's), and clear temporary files of a killed run."""
        import pyarrow.parquet as pq

        for d in (self.rows_dir, self.path):
            for f in os.listdir(d):
                if f.startswith(".") and ".tmp-" in f:
                    os.unlink(os.path.join(d, f))
        self.chunk_roads = chunk_roads
        study = self.study
        man = {
            "format": FORMAT,
            "damperx_version": _version(),
            "engine": _engine(),
            "config_hash": study.hash,
            "config": study.config,
            "sampler": study.sampler,
            "base_dir": os.path.abspath(study.base_dir),
            "n_points": study.n_points,
            "n_roads": study.n_roads,
            "n_refused": len(study.refused),
            "chunk_roads": chunk_roads,
            "complete": False,
        }
        # the points first: a store is then never described by a manifest of fewer points
        points = points_table(study)
        _atomic_write(self.points_path, lambda f: pq.write_table(points, f))
        _atomic_write(self.manifest_path, lambda f: f.write(json.dumps(man, indent=1).encode()))
        self._manifest = man

    def chunk_files(self) -> list[str]:
        return sorted(os.path.join(self.rows_dir, f) for f in os.listdir(self.rows_dir)
                      if _CHUNK.match(f))  # fmt: skip

    def stored_slots(self) -> tuple[np.ndarray, int]:
        """The study's slots some chunk file holds, and how many files hold any."""
        import pyarrow.parquet as pq

        found = []
        n_files = 0
        for path in self.chunk_files():
            try:
                ids = pq.read_table(path, columns=[_KEY, "road"])
            except Exception:  # noqa: BLE001 - an unreadable file is recomputed
                continue
            slots = _slots(self.study.point_keys, self.study, ids)
            slots = slots[slots >= 0]
            if slots.size:
                n_files += 1
                found.append(slots)
        return (np.unique(np.concatenate(found)) if found else np.zeros(0, np.int64)), n_files

    def write_chunk(self, name: str, table: Any) -> None:
        import pyarrow.parquet as pq

        table = table.replace_schema_metadata(
            {**(table.schema.metadata or {}), b"damperx.version": _version().encode(),
             b"damperx.engine": _engine().encode()}
        )  # fmt: skip
        path = os.path.join(self.rows_dir, f"chunk-{name}.parquet")
        _atomic_write(path, lambda f: pq.write_table(table, f))

    def finish(self) -> tuple[Any, Any]:
        """Write the per-point summary and mark the store complete; return both tables."""
        import pyarrow.parquet as pq

        points = points_table(self.study)
        rows = assemble(points, self.study.n_roads, _read_chunks(self.chunk_files()),
                        partial=False, path=self.path)  # fmt: skip
        summary = summarise(points, rows)
        _atomic_write(os.path.join(self.path, "summary.parquet"),
                      lambda f: pq.write_table(summary, f))  # fmt: skip
        man = dict(self._manifest or {}, complete=True)
        _atomic_write(self.manifest_path, lambda f: f.write(json.dumps(man, indent=1).encode()))
        return frames(rows, summary)

    def close(self) -> None:
        if self._lock is not None:
            self._lock.close()
            self._lock = None


def _point_text(points: Any, q: int) -> str:
    """``name = value`` of a stored point's parameters that vary across the stored points."""
    cols = [c for c in points.column_names
            if c not in ("point", _KEY, "first_road", "refused")]  # fmt: skip
    shown = []
    for c in cols:
        col = points.column(c)
        if len(col) > 1 and len(set(col.to_pylist())) == 1:
            continue
        shown.append(f"{c} = {col[q].as_py()!r}")
    return ", ".join(shown[:6]) or "its parameters"


def _slots(keys: list[str], study: Study, ids: Any) -> np.ndarray:
    """The study slot (``point * n_roads + j``) of each (point_key, road) row of ``ids``, -1
    for a run that is not the study's."""
    import pyarrow as pa
    import pyarrow.compute as pc

    p = pc.index_in(ids.column(_KEY), value_set=pa.array(keys, pa.string()))
    p = p.to_numpy(zero_copy_only=False)
    known = ~np.isnan(p) if p.dtype.kind == "f" else np.ones(len(p), bool)
    p = np.where(known, np.nan_to_num(p, nan=-1), -1).astype(np.int64)
    first = np.where(p >= 0, 0 if study.common_random_numbers else p * study.n_roads, 0)
    j = ids.column("road").to_numpy() - first
    ok = (p >= 0) & (j >= 0) & (j < study.n_roads)
    if study.refused:
        ok &= ~np.isin(p, np.fromiter(study.refused, np.int64))
    return np.where(ok, p * study.n_roads + j, -1)


def _read_chunks(paths: list[str]) -> list[Any]:
    import pyarrow.parquet as pq

    out = []
    for path in paths:
        try:
            out.append(pq.read_table(path).replace_schema_metadata(None))
        except Exception:  # noqa: BLE001 - an unreadable file holds no run
            continue
    return out


def points_table(study: Study, keys: bool = True) -> Any:
    """The Arrow table of a study's points: id, key (unless not ``keys``), first road,
    refusal, parameters."""
    import pyarrow as pa

    n = study.n_points
    cols: dict[str, Any] = {"point": pa.array(np.arange(n, dtype=np.int64))}
    if keys:
        cols[_KEY] = pa.array(study.point_keys, pa.string())
    cols["first_road"] = pa.array(np.array([study.first_road(p) for p in range(n)], np.int64))
    cols["refused"] = pa.array([study.refused.get(p, "") for p in range(n)], pa.string())
    for name in study.parameter_columns:
        cols[name] = _param_array(name, study, [pt[name] for pt in study.points])
    return pa.table(cols)


def chunk_table(study: Study, task: dict[str, Any], result: dict[str, Any]) -> Any:
    """The Arrow table of one computed chunk: each run's point key and road, its metrics."""
    import pyarrow as pa

    slots = np.asarray(task["slots"], dtype=np.int64)
    points = slots // study.n_roads
    roads = np.array([study.road_index(s) for s in slots.tolist()], dtype=np.int64)
    keys = study.point_keys
    cols: dict[str, Any] = {_KEY: pa.array([keys[p] for p in points.tolist()], pa.string()),
                            "road": pa.array(roads)}  # fmt: skip
    res = result["columns"]
    for name in result["names"]:
        v = res[name]
        if name in ("comfort", "divergence"):
            cols[name] = pa.array([str(x) for x in v], pa.string())
        elif name == "diverged":
            cols[name] = pa.array(np.asarray(v, dtype=bool))
        else:
            cols[name] = pa.array(np.asarray(v, dtype=np.float64))
    corners = [f"travel_peak_{c}" for c in CORNERS]
    if all(c in res for c in corners):  # not in a study of other columns ([run] metrics)
        cols["travel_peak"] = pa.array(np.column_stack([res[c] for c in corners]).max(axis=1))
    return pa.table(cols)


def _param_array(name: str, study: Study, values: list[Any]) -> Any:
    import pyarrow as pa

    kinds = {type(study.points[0][name])} | {type(p[name]) for p in study.points}
    kinds.discard(type(None))
    if kinds <= {float, int}:
        return pa.array(np.asarray(values, dtype=np.float64))
    if kinds == {bool}:
        return pa.array(values, pa.bool_())
    if float in kinds:  # strings with NaN for "not applicable" -> nulls
        values = [None if isinstance(v, float) else v for v in values]
    return pa.array(values, pa.string())


def assemble(points: Any, n_roads: int, chunks: list[Any], partial: bool, path: str) -> Any:
    """The rows table of a study (its ``points`` table) from chunk tables holding its runs
    (in any order, with runs of other points among them): a row per (point, road), ordered
    by point then road, the point's parameters, the metrics, ``travel_peak`` and
    ``refused``. A refused point's rows carry NaN metrics and its reason. Missing runs raise
    :class:`StoreIncompleteError` unless ``partial`` (then only the stored rows are given)."""
    import pyarrow as pa
    import pyarrow.compute as pc

    n = points.num_rows
    keys = points.column(_KEY)
    first = points.column("first_road").to_numpy()
    refused = points.column("refused").to_numpy(zero_copy_only=False).astype(str) != ""
    tables, slot_parts = [], []
    for t in chunks:
        p = pc.index_in(t.column(_KEY), value_set=keys).to_numpy(zero_copy_only=False)
        p = np.where(np.isnan(p), -1, p).astype(np.int64) if p.dtype.kind == "f" else p
        j = t.column("road").to_numpy() - np.where(p >= 0, first[np.maximum(p, 0)], 0)
        ok = (p >= 0) & (j >= 0) & (j < n_roads)
        ok &= ~refused[np.maximum(p, 0)]
        if ok.any():
            tables.append(t)
            slot_parts.append(np.where(ok, p * n_roads + j, -1))
    # in slot order (chunk files are named by content, results arrive in any order), so the
    # usual complete table is the chunks side by side, with no copy
    order = sorted(range(len(tables)), key=lambda i: int(slot_parts[i][slot_parts[i] >= 0][0]))
    tables, slot_parts = [tables[i] for i in order], [slot_parts[i] for i in order]
    # first come, first kept: the same run stored twice has the same bits
    slot_of_row = np.concatenate(slot_parts) if slot_parts else np.zeros(0, np.int64)
    want = np.flatnonzero(np.repeat(refused, n_roads))  # the refused points' slots
    stored, where = np.unique(slot_of_row, return_index=True)
    where, stored = where[stored >= 0], stored[stored >= 0]
    expected = n * n_roads - want.size
    if stored.size < expected and not partial:
        raise StoreIncompleteError(
            f"store {path!r} is incomplete: {expected - stored.size} of {expected} runs "
            "missing; re-run the same sweep to finish it, or load(..., partial=True)"
        )
    if stored.size == 0 and not (partial and want.size):
        raise StoreIncompleteError(f"store {path!r} holds no finished run yet")
    slots = np.concatenate([stored, want])
    source = np.concatenate([where, np.full(want.size, -1, np.int64)])
    order = np.argsort(slots, kind="stable")
    slots, source = slots[order], source[order]
    if tables:
        data = pa.concat_tables(tables)
    else:  # only refused points: the metric columns of the engine, empty
        data = _empty_runs()
    in_place = source.size == data.num_rows and np.array_equal(source, np.arange(source.size))
    if not in_place:
        data = data.take(pa.array(source, mask=source < 0))
    p = slots // n_roads
    take = pa.array(p)
    cols: dict[str, Any] = {
        "point": pa.array(p),
        "road": pa.array(first[p] + slots % n_roads),
    }
    for name in points.column_names:
        if name not in ("point", _KEY, "first_road", "refused"):
            cols[name] = points.column(name).take(take)
    for name in data.column_names:
        if name in (_KEY, "road"):
            continue
        col = data.column(name)
        if col.null_count:  # a refused point's rows: NaN metrics, not diverged, no labels
            if pa.types.is_boolean(col.type):
                fill: Any = False
            elif pa.types.is_string(col.type):
                fill = ""
            else:
                fill = np.nan
            col = pc.fill_null(col, fill)
        cols[name] = col
    cols["refused"] = points.column("refused").take(take)
    return pa.table(cols)


def _empty_runs() -> Any:
    import pyarrow as pa

    names = [*_native.metric_units()]
    cols = {_KEY: pa.array([], pa.string()), "road": pa.array([], pa.int64())}
    for name, _ in names:
        cols[name] = pa.array([], pa.float64())
    cols.update(comfort=pa.array([], pa.string()), diverged=pa.array([], pa.bool_()),
                divergence=pa.array([], pa.string()), travel_peak=pa.array([], pa.float64()))
    return pa.table(cols)


def summarise(points: Any, rows: Any) -> Any:
    """Per-point statistics of a rows table (Arrow), over the roads that did not diverge;
    ``points`` is the study's :func:`points_table` (or the :class:`Study`).

    One vectorised pandas group-by over the point id: ``m_mean``, ``m_std`` (ddof 1, NaN for
    fewer than two values), ``m_p95`` (linear interpolation, numpy's default) and ``m_max``
    of every floating-point metric ``m``, non-finite values left out, plus ``n_roads`` (roads
    the point was run on: 0 for a refused point), ``n_diverged`` and ``refused``. A point with
    no row yet (a partial store) has NaN statistics.
    """
    import pandas as pd
    import pyarrow as pa

    if isinstance(points, Study):  # the parameters are all a summary needs of the points
        points = points_table(points, keys=False)
    n = points.num_rows
    params = set(points.column_names) | {"point", "road", "diverged"}
    metrics = [
        c for c in rows.column_names
        if c not in params and pa.types.is_floating(rows.schema.field(c).type)
    ]  # fmt: skip
    point = rows.column("point").to_numpy()
    diverged = rows.column("diverged").to_numpy(zero_copy_only=False).astype(bool)
    ran = (rows.column("refused").to_numpy(zero_copy_only=False).astype(str) == ""
           if "refused" in rows.column_names else np.ones(len(point), bool))  # fmt: skip
    keep = ~diverged
    data = {}
    for m in metrics:  # column by column: no row-major copy of the whole table
        x = rows.column(m).to_numpy(zero_copy_only=False)
        data[m] = np.where(np.isfinite(x) & keep, x, np.nan)
    frame = pd.DataFrame(data, columns=metrics, copy=False)
    groups = frame.groupby(point, sort=True)
    all_points = pd.RangeIndex(n)
    stats = {
        "mean": groups.mean(),
        "std": groups.std(ddof=1),
        "p95": groups.quantile(0.95, interpolation="linear"),
        "max": groups.max(),
    }
    stats = {k: v.reindex(all_points) for k, v in stats.items()}
    counts = np.bincount(point, weights=ran, minlength=n)[:n]
    n_div = np.bincount(point, weights=diverged, minlength=n)[:n]
    cols: dict[str, Any] = {"point": pa.array(np.arange(n, dtype=np.int64))}
    for name in points.column_names:
        if name not in ("point", _KEY, "first_road", "refused"):
            cols[name] = points.column(name)
    cols["n_roads"] = pa.array(counts.astype(np.int64))
    cols["n_diverged"] = pa.array(n_div.astype(np.int64))
    cols["refused"] = points.column("refused")
    for m in metrics:
        for s in ("mean", "std", "p95", "max"):
            cols[f"{m}_{s}"] = pa.array(stats[s][m].to_numpy(dtype=np.float64))
    return pa.table(cols)


def load(store: str | os.PathLike[str], partial: bool = False) -> tuple[Any, Any]:
    """Read a sweep's store.

    Parameters
    ----------
    store : path
        The folder given to :func:`damperx.sweep` (``--store``).
    partial : bool
        Load an unfinished sweep's finished runs (the summary is then computed from them).

    Returns
    -------
    rows : pandas.DataFrame
        A row per (point, road), ordered by point then road (see :class:`SweepResult`).
    summary : pandas.DataFrame
        A row per point.

    Raises
    ------
    StoreIncompleteError
        When runs are missing and ``partial`` is False.
    ParameterError
        When ``store`` is not a damperx store (or one of an older format).
    """
    import pyarrow.parquet as pq

    path = os.fspath(store)
    man_path = os.path.join(path, "manifest.json")
    if not os.path.exists(man_path):
        raise param_error("store", f"{path!r} is not a damperx sweep store (no manifest.json)")
    with open(man_path) as f:
        man = json.load(f)
    if man.get("format") != FORMAT:
        raise param_error("store", f"{path!r} is not a damperx sweep store ({FORMAT}; it says "
                                   f"{man.get('format')!r})")  # fmt: skip
    points = pq.read_table(os.path.join(path, "points.parquet")).replace_schema_metadata(None)
    rows_dir = os.path.join(path, "rows")
    files = sorted(os.path.join(rows_dir, f) for f in os.listdir(rows_dir) if _CHUNK.match(f))
    rows = assemble(points, int(man["n_roads"]), _read_chunks(files), partial, path)
    summary_path = os.path.join(path, "summary.parquet")
    if man.get("complete") and os.path.exists(summary_path):
        summary = pq.read_table(summary_path).replace_schema_metadata(None)
    else:
        summary = summarise(points, rows)
    return frames(rows, summary)


def frames(rows: Any, summary: Any) -> tuple[Any, Any]:
    """The rows and summary Arrow tables as pandas frames, units in ``attrs["units"]``."""
    return label(rows.to_pandas()), label(summary.to_pandas())
