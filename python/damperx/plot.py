"""Plots for ride studies (matplotlib).

Every function builds a new :class:`matplotlib.figure.Figure` (without pyplot, so no global
figure state and any backend), returns it, and saves it as PNG when ``path`` is given.

* :func:`seat_psd`: power spectral density of the seat vertical acceleration for several
  controllers (from runs, or from batches that recorded ``seat_accel``).
* :func:`comfort_distribution`: histogram and empirical CDF of a metric across an ensemble,
  with the ISO 2631-1 comfort band edges marked.
* :func:`traces`: time traces of one run (e.g. a replayed road).

matplotlib and pandas are imported when a figure is made (``import damperx`` stays light).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from . import comfort
from .batch import Batch
from .compare import Comparison
from .errors import param_error
from .facts import CORNERS, DEFAULT_SEAT, STATE_NAMES
from .run import Run
from .units import current_name

__all__ = ["seat_psd", "comfort_distribution", "traces", "welch"]

_LABEL_COLUMNS = ("comfort", "divergence", "diverged")
_MS2_COLUMNS = ("vibration_total", "seat_aw", "seat_mtvv", "seat_peak")
_DEFAULT_TRACES = ("road", "seat_accel", "heave", "pitch", "roll", "forces", "suspension_travel")




def _figure(nrows: int = 1, ncols: int = 1, height: float = 3.2, width: float = 7.5, **kw: Any):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height * nrows), layout="constrained")
    axes = fig.subplots(nrows, ncols, squeeze=False, **kw)
    return fig, axes


def _save(fig: Any, path: str | Path | None) -> Any:
    if path is not None:
        fig.savefig(Path(path), dpi=120, format="png")
    return fig


def _is_run(obj: Any) -> bool:
    return isinstance(obj, Run)


def _is_batch(obj: Any) -> bool:
    return isinstance(obj, Batch)


def _is_comparison(obj: Any) -> bool:
    return isinstance(obj, Comparison)


def _named(obj: Any, param: str) -> dict[str, Any]:
    """``{label: item}`` from a mapping, a Comparison, a single item or a sequence of items."""
    if _is_comparison(obj):
        return dict(obj.batches)
    if isinstance(obj, Mapping):
        if not obj:
            raise param_error(param, f"{param}: nothing to plot")
        return {str(k): v for k, v in obj.items()}
    if _is_run(obj) or _is_batch(obj):
        obj = [obj]
    if isinstance(obj, Sequence) and not isinstance(obj, str) and len(obj) > 0:
        out = {}
        for i, it in enumerate(obj):
            ctrl = getattr(it, "meta", {}).get("controller")
            label = type(ctrl).__name__ if ctrl is not None else f"#{i}"
            if label in out:
                label = f"{label} #{i}"
            out[label] = it
        return out
    raise param_error(
        param,
        f"{param}: expected a Run, a Batch, a Comparison, or a dict/list of them",
    )


def welch(x: Any, fs: float, nperseg: int) -> tuple[np.ndarray, np.ndarray]:
    """One-sided Welch PSD estimate (periodic Hann window, 50 % overlap, mean removed per
    segment, density scaling), as ``scipy.signal.welch`` computes it with its defaults.

    Parameters
    ----------
    x : array_like, shape (n,)
        Samples.
    fs : float
        Sample rate, Hz.
    nperseg : int
        Segment length (shortened to ``n`` for a shorter record).

    Returns
    -------
    f : ndarray
        Frequencies, Hz.
    pxx : ndarray
        PSD, units of ``x`` squared per Hz.
    """
    x = np.asarray(x, dtype=np.float64)
    if x.ndim != 1 or x.size < 2:
        raise param_error("signal", "signal: needs at least two samples in one dimension")
    if not np.all(np.isfinite(x)):
        raise param_error("signal", "signal: has non-finite samples")
    nperseg = int(min(nperseg, x.size))
    step = nperseg - nperseg // 2
    win = 0.5 - 0.5 * np.cos(2.0 * np.pi * np.arange(nperseg) / nperseg)
    starts = np.arange(0, x.size - nperseg + 1, step)
    segs = x[starts[:, None] + np.arange(nperseg)[None, :]]
    segs = segs - segs.mean(axis=1, keepdims=True)
    spec = np.abs(np.fft.rfft(segs * win, axis=1)) ** 2
    pxx = spec.mean(axis=0) / (fs * np.sum(win * win))
    if nperseg % 2 == 0:
        pxx[1:-1] *= 2.0
    else:
        pxx[1:] *= 2.0
    return np.fft.rfftfreq(nperseg, 1.0 / fs), pxx


def _seat_signal(body_accel: np.ndarray, seat: tuple[float, float]) -> np.ndarray:
    # The seat point's vertical acceleration, as the engine forms it (MODEL.md: a point x ahead
    # of and y to the left of the CG moves by z - x theta + y phi).
    return body_accel[:, 0] - seat[0] * body_accel[:, 1] + seat[1] * body_accel[:, 2]


def _run_seat(run: Any, seat: Any, warmup: Any) -> tuple[list[np.ndarray], float]:
    s = run.meta.get("seat", DEFAULT_SEAT) if seat is None else seat
    w = run.meta.get("warmup", 0.0) if warmup is None else warmup
    dt = float(run.meta["dt"])
    sig = _seat_signal(np.asarray(run.body_accel), s)
    return [sig[int(round(w / dt)) :]], 1.0 / dt


def _batch_seat(b: Any, label: str, warmup: Any) -> tuple[list[np.ndarray], float]:
    if b.traces is None or "seat_accel" not in b.traces:
        raise param_error(
            "runs_or_batches",
            f"runs_or_batches: batch {label!r} has no seat_accel trace; run it with "
            "record=['seat_accel'] or pass replayed runs (batch.replay(i))",
        )
    t = np.asarray(b.t_record)
    w = b.meta.get("warmup", 0.0) if warmup is None else warmup
    keep = t >= w - 1e-12
    ok = ~b.metrics["diverged"].to_numpy(dtype=bool)
    arr = b.traces["seat_accel"][:, :, 0]
    fs = 1.0 / (t[1] - t[0]) if t.size > 1 else 1.0 / float(b.meta["dt"])
    return [arr[i, keep] for i in np.flatnonzero(ok)], fs


def seat_psd(
    runs_or_batches: Any,
    seat: tuple[float, float] | None = None,
    warmup: float | None = None,
    resolution: float = 0.25,
    frange: tuple[float, float] = (0.5, 80.0),
    weighted: bool = False,
    ax: Any = None,
    path: str | Path | None = None,
) -> Any:
    """Welch PSD of the seat vertical acceleration, one curve per controller.

    Parameters
    ----------
    runs_or_batches : Run, Batch, Comparison, or dict/list of them
        A dict's keys label the curves (otherwise the controller class). A Run (from
        :func:`damperx.simulate` or ``batch.replay(i)``) gives one record; a Batch must have
        been run with ``record=["seat_accel"]`` and contributes the mean PSD over its
        non-diverged roads.
    seat : (float, float), optional
        Seat position for runs, m (``run.meta["seat"]`` or the driver's seat (0.2, 0.37));
        a batch's trace already holds its own seat.
    warmup : float, optional
        Leading time dropped, s; the run's or batch's ``meta["warmup"]`` (0 when absent).
    resolution : float
        Frequency resolution, Hz: Welch segments of ``fs / resolution`` samples.
    frange : (float, float)
        Frequency axis limits, Hz.
    weighted : bool
        Multiply by ``|Wk(f)|^2`` (ISO 2631-1, analog) to show the weighted PSD, whose
        integral is about ``a_w^2``. Unweighted curves are labelled with the record's
        r.m.s. (time domain).
    ax : matplotlib Axes, optional
        Draw into it instead of a new figure.
    path : str or Path, optional
        Save the figure there as PNG.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ParameterError
        Nothing usable to plot, a batch without the seat trace, bad ``resolution``.
    """
    items = _named(runs_or_batches, "runs_or_batches")
    if not (isinstance(resolution, (int, float)) and np.isfinite(resolution) and resolution > 0):
        raise param_error(
            "resolution",
            f"resolution = {resolution!r} is invalid: expected a number > 0",
        )
    if ax is None:
        fig, axes = _figure()
        ax = axes[0, 0]
    else:
        fig = ax.figure
    for label, obj in items.items():
        if _is_run(obj):
            records, fs = _run_seat(obj, seat, warmup)
        elif _is_batch(obj):
            records, fs = _batch_seat(obj, label, warmup)
        else:
            raise param_error(
                "runs_or_batches",
                f"runs_or_batches: {label!r} is not a Run or a Batch",
            )
        records = [r for r in records if r.size >= 2]
        if not records:
            raise param_error(
                "runs_or_batches",
                f"runs_or_batches: {label!r} has no samples after warm-up",
            )
        nper = max(8, int(round(fs / resolution)))
        psds = [welch(r, fs, nper) for r in records]
        f = psds[0][0]
        pxx = np.mean([p for ff, p in psds if ff.size == f.size], axis=0)
        if weighted:
            pxx = pxx * np.abs(comfort.weighting("Wk", f)) ** 2
        sel = (f >= frange[0]) & (f <= frange[1]) & (pxx > 0)
        if weighted:
            text = label
        else:
            rms = float(np.sqrt(np.mean(np.concatenate(records) ** 2)))
            text = f"{label} (r.m.s. {rms:.3g} m/s$^2$)"
        ax.loglog(f[sel], pxx[sel], label=text)
    ax.set_xlim(*frange)
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel(("Wk-weighted " if weighted else "") + "seat acceleration PSD ((m/s$^2$)$^2$/Hz)")
    ax.set_title("Seat vertical acceleration")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize="small")
    return _save(fig, path)


def _metric_frames(obj: Any) -> dict[str, Any]:
    import pandas as pd

    if _is_comparison(obj):
        return dict(obj.metrics)
    if _is_batch(obj):
        ctrl = obj.meta.get("controller")
        return {type(ctrl).__name__ if ctrl is not None else "batch": obj.metrics}
    if isinstance(obj, pd.DataFrame):
        return {"batch": obj}
    if isinstance(obj, Mapping) and obj:
        out = {}
        for k, v in obj.items():
            if _is_batch(v):
                out[str(k)] = v.metrics
            elif isinstance(v, pd.DataFrame):
                out[str(k)] = v
            else:
                raise param_error("data", f"data: {k!r} is not a Batch")
        return out
    raise param_error("data", "data: expected a Batch, a Comparison or a dict of batches")


def comfort_distribution(
    data: Any,
    metric: str = "vibration_total",
    bins: int = 30,
    bands: bool | None = None,
    path: str | Path | None = None,
) -> Any:
    """Distribution of a metric across an ensemble: histogram and empirical CDF.

    Parameters
    ----------
    data : Batch, Comparison, or dict of name to Batch
        One distribution per batch (per controller for a Comparison). Diverged roads are
        left out.
    metric : str
        A numeric column of ``batch.metrics``.
    bins : int
        Histogram bins (shared by all batches).
    bands : bool, optional
        Mark the ISO 2631-1 Annex C band edges 0.315, 0.63, 1.0, 1.6, 2.5 m/s^2 and name the
        bands; by default on for the m/s^2 comfort values (``vibration_total``, ``seat_aw``,
        ``seat_mtvv``).
    path : str or Path, optional
        Save the figure there as PNG.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ParameterError
        Unknown ``metric``, no finite values, bad ``data``.
    """
    frames = _metric_frames(data)
    values = {}
    for name, df in frames.items():
        if not isinstance(metric, str) or metric not in df.columns or metric in _LABEL_COLUMNS:
            raise param_error(
                "metric",
                f"metric = {metric!r} is invalid: expected a numeric column of batch.metrics",
            )
        v = df.loc[~df["diverged"].astype(bool), metric].to_numpy(dtype=np.float64)
        values[name] = np.sort(v[np.isfinite(v)])
    allv = np.concatenate(list(values.values()))
    if allv.size == 0:
        raise param_error("data", "data: no finite values to plot")
    if isinstance(bins, bool) or not isinstance(bins, (int, np.integer)) or bins < 1:
        raise param_error("bins", f"bins = {bins!r} is invalid: expected an integer >= 1")
    if bands is None:
        bands = metric in ("vibration_total", "seat_aw", "seat_mtvv")
    lo, hi = float(allv.min()), float(allv.max())
    span = hi - lo if hi > lo else max(abs(hi), 1.0) * 0.1
    xlim = (max(0.0, lo - 0.08 * span) if lo >= 0 else lo - 0.08 * span, hi + 0.08 * span)
    edges = np.linspace(xlim[0], xlim[1], int(bins) + 1)
    fig, axes = _figure(2, 1, height=2.8, sharex=True)
    hax, cax = axes[0, 0], axes[1, 0]
    for name, v in values.items():
        hax.hist(v, bins=edges, histtype="step", linewidth=1.5, label=f"{name} (n = {v.size})")
        cax.step(v, np.arange(1, v.size + 1) / v.size, where="post", label=name)
    if bands:
        shown = [e for e in comfort.BAND_EDGES if xlim[0] < e < xlim[1]]
        for e in shown:
            for a in (hax, cax):
                a.axvline(e, color="0.35", linestyle="--", linewidth=0.9)
        # Name the bands that are on screen, at the middle of their visible part.
        bounds = (0.0,) + comfort.BAND_EDGES + (np.inf,)
        for i, label in enumerate(comfort.LABELS):
            a0, a1 = max(bounds[i], xlim[0]), min(bounds[i + 1], xlim[1])
            if a1 - a0 > 0.06 * (xlim[1] - xlim[0]):
                hax.text(
                    0.5 * (a0 + a1), 0.97, label, ha="center", va="top", fontsize="x-small",
                    color="0.3", transform=hax.get_xaxis_transform(),
                    rotation=90 if a1 - a0 < 0.2 * (xlim[1] - xlim[0]) else 0,
                )
    hax.set_xlim(*xlim)
    hax.set_ylabel("roads")
    note = " (ISO 2631-1 comfort bands dashed)" if bands else ""
    hax.set_title(f"{metric} across the ensemble{note}")
    cax.legend(fontsize="small", loc="upper left")
    hax.set_ylim(0, hax.get_ylim()[1] * (1.45 if bands else 1.0))
    cax.set_ylim(0, 1.02)
    cax.set_ylabel("fraction of roads")
    unit = " (m/s$^2$)" if metric in _MS2_COLUMNS else ""
    cax.set_xlabel(metric + unit)
    for a in (hax, cax):
        a.grid(True, alpha=0.3)
    return _save(fig, path)


_UNITS = {
    "heave": "m",
    "pitch": "rad",
    "roll": "rad",
    "heave_rate": "m/s",
    "pitch_rate": "rad/s",
    "roll_rate": "rad/s",
    "heave_accel": "m/s$^2$",
    "pitch_accel": "rad/s$^2$",
    "roll_accel": "rad/s$^2$",
    "seat_accel": "m/s$^2$",
    "seat_accel_wk": "m/s$^2$",
    "forces": "N",
    "road": "m",
    "suspension_travel": "m",
    "tyre_load": "N",
    "wheels": "m",
}
_CORNER_ARRAYS = ("forces", "road", "suspension_travel", "tyre_load", "wheels")


def _quantity(run: Any, q: str, seat: Any) -> tuple[np.ndarray, list[str]]:
    q = current_name(q, stacklevel=4)
    if q in ("seat_accel", "seat_accel_wk"):
        s = run.meta.get("seat", DEFAULT_SEAT) if seat is None else seat
        sig = _seat_signal(np.asarray(run.body_accel), s)
        if q == "seat_accel_wk":
            sig = comfort.apply(sig, 1.0 / float(run.meta["dt"]), "Wk")
            return sig[:, None], ["Wk-weighted seat"]
        return sig[:, None], ["seat"]
    if q in STATE_NAMES:
        return np.asarray(run.states)[:, STATE_NAMES.index(q), None], [q]
    accel = ("heave_accel", "pitch_accel", "roll_accel")
    if q in accel:
        return np.asarray(run.body_accel)[:, accel.index(q), None], [q]
    if q in _CORNER_ARRAYS:
        return np.asarray(getattr(run, q)), list(CORNERS)
    raise param_error(
        "quantities",
        f"quantities: {q!r} is not one of seat_accel, seat_accel_wk, heave_accel, pitch_accel, "
        f"roll_accel, {', '.join(_CORNER_ARRAYS)} or a state name",
    )


def traces(
    run: Any,
    quantities: Sequence[str] = _DEFAULT_TRACES,
    t_range: tuple[float, float] | None = None,
    seat: tuple[float, float] | None = None,
    path: str | Path | None = None,
) -> Any:
    """Time traces of one run, one panel per quantity.

    Parameters
    ----------
    run : Run
        From :func:`damperx.simulate` or ``batch.replay(i)``.
    quantities : sequence of str
        Panels, top to bottom: a state name (``damperx.STATE_NAMES``), ``heave_accel``,
        ``pitch_accel``, ``roll_accel``, a per-corner array (``forces``, ``road``,
        ``suspension_travel``, ``tyre_load``, ``wheels``), ``seat_accel`` (vertical seat
        acceleration) or ``seat_accel_wk`` (the same, Wk-weighted from t = 0).
    t_range : (float, float), optional
        Time window, s (everything by default).
    seat : (float, float), optional
        Seat position for the seat quantities, m (``run.meta["seat"]`` or (0.2, 0.37)).
    path : str or Path, optional
        Save the figure there as PNG.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ParameterError
        ``run`` not a Run; an unknown quantity; an empty time window.
    """
    if not _is_run(run):
        raise param_error("run", f"run: expected a damperx Run, got {type(run).__name__}")
    if isinstance(quantities, str):
        quantities = [quantities]
    quantities = list(quantities)
    if not quantities:
        raise param_error("quantities", "quantities: nothing to plot")
    t = np.asarray(run.t)
    sel = np.ones(t.size, dtype=bool)
    if t_range is not None:
        sel = (t >= t_range[0]) & (t <= t_range[1])
        if not sel.any():
            raise param_error("t_range", f"t_range = {t_range!r} holds no sample")
    data = [(q, *_quantity(run, q, seat)) for q in quantities]
    fig, axes = _figure(len(data), 1, height=1.7, sharex=True)
    warm = float(run.meta.get("warmup", 0.0) or 0.0)
    for ax, (q, arr, labels) in zip(axes[:, 0], data):
        if warm > 0 and t[sel][0] < warm:
            ax.axvspan(t[sel][0], min(warm, t[sel][-1]), color="0.5", alpha=0.12, linewidth=0)
        for j, lab in enumerate(labels):
            ax.plot(t[sel], arr[sel, j], linewidth=0.9, label=lab)
        ax.set_ylabel(f"{q}\n({_UNITS.get(q, '')})", fontsize="small")
        ax.grid(True, alpha=0.3)
        if len(labels) > 1:
            ax.legend(fontsize="x-small", ncol=len(labels), loc="upper right")
    axes[-1, 0].set_xlabel("t (s)")
    ctrl = run.meta.get("controller")
    road = run.meta.get("road")
    cname = type(ctrl).__name__ if ctrl is not None else "run"
    if isinstance(road, int):
        title = f"{cname}, replayed road {road}"
    else:
        title = f"{cname} on {type(road).__name__ if road is not None else 'a road'}"
    if warm > 0:
        title += f" (shaded: {warm:g} s warm-up, outside the metrics)"
    axes[0, 0].set_title(title)
    return _save(fig, path)
