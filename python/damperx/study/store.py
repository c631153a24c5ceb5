"""The persistent, resumable result store of a sweep, and :func:`load`.

Layout of a store folder::

    manifest.json              study config, its hash, damperx version, chunking
    rows/chunk-000000.parquet  a row per (point, road), one file per chunk
    summary.parquet            a row per point (written when every chunk is in)

Every file is written to a temporary name, flushed to disk, then renamed into place
(``os.replace``), so a sweep killed at any moment leaves only whole chunks; a re-run computes
the chunks whose file is missing. Each chunk file also carries the config hash in its Parquet
metadata, and a lock file keeps two sweeps from writing one store at once.

pyarrow and pandas are imported where a table is written or read (``import damperx`` stays
light); ``fcntl`` where the lock is taken (POSIX only).
"""

from __future__ import annotations

import json
import math
import os
import re
import hashlib
from typing import Any

import numpy as np

from .. import _native
from ..errors import DamperxError, param_error, ParameterError
from ..run import CORNERS
from ..units import label
from .study import Study

__all__ = ["load", "StoreMismatchError", "StoreIncompleteError", "FORMAT"]

#: Store format tag, in the manifest.
FORMAT = "damperx-sweep/1"
_CHUNK = re.compile(r"^chunk-(\d{6,})\.parquet$")


class StoreMismatchError(ParameterError):
    """A store folder made by a different study (or damperx version) than the one given.

    Attributes
    ----------
    differences : list of str
        Each differing key, with the store's value and the given one.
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


class Store:
    """An open store folder (created if needed), locked for the duration of a sweep."""

    def __init__(self, path: str, study: Study) -> None:
        self.path = path
        self.study = study
        self.rows_dir = os.path.join(path, "rows")
        self.manifest_path = os.path.join(path, "manifest.json")
        self.chunk_roads: int | None = None
        self._lock: Any = None
        self._existing: dict[str, Any] | None = None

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
        if not os.path.exists(self.manifest_path):
            stray = [f for f in os.listdir(self.rows_dir) if _CHUNK.match(f)]
            if stray:
                raise param_error(
                    "store",
                    f"store {self.path!r} has chunk files but no manifest.json",
                )
            return
        with open(self.manifest_path) as f:
            man = json.load(f)
        if man.get("format") != FORMAT:
            raise param_error(
                "store",
                f"store {self.path!r} is not a damperx sweep store ({FORMAT})",
            )
        diffs = []
        if man.get("damperx_version") != _version():
            diffs.append(
                f"damperx version: {man.get('damperx_version')} in the store, {_version()} now"
            )
        if man.get("engine") != _engine():
            diffs.append(f"engine build: {man.get('engine')} in the store, {_engine()} now")
        if man.get("config_hash") != self.study.hash:
            diffs.extend(_diff(man.get("config"), self.study.config))
            if man.get("sampler") != self.study.sampler:
                diffs.append(f"sampler: {man.get('sampler')!r} in the store, "
                             f"{self.study.sampler!r} now")  # fmt: skip
            if not diffs:
                diffs.append("config hash differs" + (
                    " (the contents of a road.file profile changed)" if self.study._profiles
                    else ""))  # fmt: skip
        if diffs:
            err = param_error(
                "store",
                f"store {self.path!r} was made by a different study; refusing to mix results "
                "(use a new store folder). Differences: " + "; ".join(diffs),
                StoreMismatchError,
            )
            err.differences = diffs
            raise err
        self._existing = man
        self.chunk_roads = int(man["chunk_roads"])

    def begin(self, chunk_roads: int) -> None:
        """Write the manifest (new store) and clear temporary files of a killed run."""
        for f in os.listdir(self.rows_dir):
            if f.startswith(".") and ".tmp-" in f:
                os.unlink(os.path.join(self.rows_dir, f))
        if self._existing is not None:
            if chunk_roads != self.chunk_roads:
                raise param_error(
                    "chunk_roads",
                    f"chunk_roads = {chunk_roads} but the store {self.path!r} was written with "
                    f"chunk_roads = {self.chunk_roads}",
                )  # fmt: skip
            return
        self.chunk_roads = chunk_roads
        total = self.study.n_points * self.study.n_roads
        man = {
            "format": FORMAT,
            "damperx_version": _version(),
            "engine": _engine(),
            "config_hash": self.study.hash,
            "config": self.study.config,
            "sampler": self.study.sampler,
            "base_dir": os.path.abspath(self.study.base_dir),
            "n_points": self.study.n_points,
            "n_roads": self.study.n_roads,
            "chunk_roads": chunk_roads,
            "n_chunks": math.ceil(total / chunk_roads),
            "complete": False,
        }
        _atomic_write(self.manifest_path, lambda f: f.write(json.dumps(man, indent=1).encode()))
        self._existing = man

    def _chunk_path(self, c: int) -> str:
        return os.path.join(self.rows_dir, f"chunk-{c:06d}.parquet")

    def done_chunks(self) -> set[int]:
        """Chunks whose file is in place and was written for this study."""
        import pyarrow.parquet as pq

        done = set()
        for f in os.listdir(self.rows_dir):
            m = _CHUNK.match(f)
            if not m:
                continue
            try:
                meta = pq.read_schema(os.path.join(self.rows_dir, f)).metadata or {}
            except Exception:  # noqa: BLE001 - an unreadable file is recomputed
                continue
            if meta.get(b"damperx.config_hash", b"").decode() == self.study.hash:
                done.add(int(m.group(1)))
        return done

    def write_chunk(self, c: int, table: Any) -> None:
        import pyarrow.parquet as pq

        table = table.replace_schema_metadata(
            {**(table.schema.metadata or {}), b"damperx.config_hash": self.study.hash.encode(),
             b"damperx.version": _version().encode(), b"damperx.chunk": str(c).encode()}
        )  # fmt: skip
        _atomic_write(self._chunk_path(c), lambda f: pq.write_table(table, f))

    def finish(self, n_chunks: int) -> tuple[Any, Any]:
        """Write the per-point summary and mark the store complete; return both tables."""
        import pyarrow.parquet as pq

        rows = _read_rows(self.rows_dir, n_chunks, partial=False, path=self.path)
        summary = summarise(self.study, rows)
        _atomic_write(os.path.join(self.path, "summary.parquet"),
                      lambda f: pq.write_table(summary, f))  # fmt: skip
        man = dict(self._existing or {}, complete=True)
        _atomic_write(self.manifest_path, lambda f: f.write(json.dumps(man, indent=1).encode()))
        return frames(rows, summary)

    def close(self) -> None:
        if self._lock is not None:
            self._lock.close()
            self._lock = None




def chunk_table(study: Study, task: dict[str, Any], result: dict[str, Any]) -> Any:
    """The Arrow table of one computed chunk: ids, the points' parameters, the metrics."""
    import pyarrow as pa

    slots = np.arange(task["start"], task["stop"])
    points = slots // study.n_roads
    roads = np.array([study.road_index(s) for s in slots], dtype=np.int64)
    cols: dict[str, Any] = {"point": pa.array(points, pa.int64()), "road": pa.array(roads)}
    for name in study.parameter_columns:
        values = [study.points[p][name] for p in points]
        cols[name] = _param_array(name, study, values)
    res = result["columns"]
    for name in result["names"]:
        v = res[name]
        if name in ("comfort", "divergence"):
            cols[name] = pa.array([str(x) for x in v], pa.string())
        elif name == "diverged":
            cols[name] = pa.array(np.asarray(v, dtype=bool))
        else:
            cols[name] = pa.array(np.asarray(v, dtype=np.float64))
    travel = np.column_stack([res[f"travel_peak_{c}"] for c in CORNERS])
    cols["travel_peak"] = pa.array(travel.max(axis=1))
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


def summarise(study: Study, rows: Any) -> Any:
    """Per-point statistics of a rows table (Arrow), over the roads that did not diverge.

    One vectorised pandas group-by over the point id: ``m_mean``, ``m_std`` (ddof 1, NaN for
    fewer than two values), ``m_p95`` (linear interpolation, numpy's default) and ``m_max``
    of every floating-point metric ``m``, non-finite values left out, plus ``n_roads`` (rows
    of the point) and ``n_diverged``. A point with no row (a partial store) has NaN
    statistics and null parameters.
    """
    import pandas as pd
    import pyarrow as pa

    n = study.n_points
    params = set(study.parameter_columns) | {"point", "road", "diverged"}
    metrics = [
        c for c in rows.column_names
        if c not in params and pa.types.is_floating(rows.schema.field(c).type)
    ]  # fmt: skip
    point = rows.column("point").to_numpy()
    diverged = rows.column("diverged").to_numpy(zero_copy_only=False).astype(bool)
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
    counts = np.bincount(point, minlength=n)[:n]
    n_div = np.bincount(point, weights=diverged, minlength=n)[:n]
    # the parameters of each point from its first row (null for a point with none)
    order = np.argsort(point, kind="stable")
    starts = np.minimum(np.searchsorted(point[order], np.arange(n)), len(order) - 1)
    first = np.where(counts > 0, order[starts], -1)
    take = pa.array(first, mask=first < 0)
    cols: dict[str, Any] = {"point": pa.array(np.arange(n, dtype=np.int64))}
    for name in study.parameter_columns:
        cols[name] = rows.column(name).take(take)
    cols["n_roads"] = pa.array(counts.astype(np.int64))
    cols["n_diverged"] = pa.array(n_div.astype(np.int64))
    for m in metrics:
        for s in ("mean", "std", "p95", "max"):
            cols[f"{m}_{s}"] = pa.array(stats[s][m].to_numpy(dtype=np.float64))
    return pa.table(cols)


def _read_rows(rows_dir: str, n_chunks: int, partial: bool, path: str) -> Any:
    import pyarrow as pa
    import pyarrow.parquet as pq

    present = {}
    for f in os.listdir(rows_dir):
        m = _CHUNK.match(f)
        if m:
            present[int(m.group(1))] = os.path.join(rows_dir, f)
    missing = [c for c in range(n_chunks) if c not in present]
    if missing and not partial:
        raise StoreIncompleteError(
            f"store {path!r} is incomplete: {len(missing)} of {n_chunks} chunks missing; "
            "re-run the same sweep to finish it, or load(..., partial=True)"
        )
    tables = [pq.read_table(present[c]) for c in sorted(present) if c < n_chunks]
    if not tables:
        raise StoreIncompleteError(f"store {path!r} holds no finished chunk yet")
    return pa.concat_tables([t.replace_schema_metadata(None) for t in tables])


def load(store: str | os.PathLike[str], partial: bool = False) -> tuple[Any, Any]:
    """Read a sweep's store.

    Parameters
    ----------
    store : path
        The folder given to :func:`damperx.sweep` (``--store``).
    partial : bool
        Load an unfinished sweep's finished chunks (the summary is then computed from them).

    Returns
    -------
    rows : pandas.DataFrame
        A row per (point, road), ordered by point then road (see :class:`SweepResult`).
    summary : pandas.DataFrame
        A row per point.

    Raises
    ------
    StoreIncompleteError
        When chunks are missing and ``partial`` is False.
    ParameterError
        When ``store`` is not a damperx store.
    """
    import pyarrow.parquet as pq

    path = os.fspath(store)
    man_path = os.path.join(path, "manifest.json")
    if not os.path.exists(man_path):
        raise param_error("store", f"{path!r} is not a damperx sweep store (no manifest.json)")
    with open(man_path) as f:
        man = json.load(f)
    if man.get("format") != FORMAT:
        raise param_error("store", f"{path!r} is not a damperx sweep store ({FORMAT})")
    rows = _read_rows(os.path.join(path, "rows"), int(man["n_chunks"]), partial, path)
    summary_path = os.path.join(path, "summary.parquet")
    if man.get("complete") and os.path.exists(summary_path):
        summary = pq.read_table(summary_path).replace_schema_metadata(None)
    else:
        summary = summarise(Study(man["config"], base_dir=man.get("base_dir", ".")), rows)
    return frames(rows, summary)


def frames(rows: Any, summary: Any) -> tuple[Any, Any]:
    """The rows and summary Arrow tables as pandas frames, units in ``attrs["units"]``."""
    return label(rows.to_pandas()), label(summary.to_pandas())
