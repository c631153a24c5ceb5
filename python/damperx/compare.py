"""Controllers side by side on the same roads: :func:`compare` and its :class:`Comparison`
(the statistics are :mod:`damperx.summary`'s). pandas is imported when a table is made."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .errors import param_error
from .seeding import master_seed
from .batch import batch
from .summary import NOT_METRICS, column_stats
from .units import current_name, label, metric_unit

__all__ = ["compare", "Comparison", "DEFAULT_METRICS"]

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




class Comparison:
    """Several controllers run by :func:`compare` on the same roads.

    Attributes
    ----------
    batches : dict of str to Batch
        The batch of each controller, in the order given.
    metrics : dict of str to pandas.DataFrame
        ``batches[name].metrics`` for each controller (rows = roads, the same roads for all).
    names : list of str
        Controller names; the first is the default base of :meth:`table`.
    """

    def __init__(self, batches: dict[str, Any]) -> None:
        self.batches = dict(batches)
        self.metrics = {k: b.metrics for k, b in self.batches.items()}
        self.names = list(self.batches)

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
        """Roads on which none of ``names`` (default: every controller) diverged."""
        ok = np.ones(len(self.metrics[self.names[0]]), dtype=bool)
        for name in self.names if names is None else names:
            ok &= ~self.metrics[name]["diverged"].to_numpy(dtype=bool)
        return ok

    def paired(self, metric: str, base: str | None = None, other: str | None = None) -> Any:
        """Per-road values of ``metric`` for two controllers, their difference and ratio.

        Parameters
        ----------
        metric : str
            A numeric column of ``batch.metrics``, e.g. ``"vibration_total"``.
        base, other : str, optional
            Controller names; by default the first and the second given to :func:`compare`.

        Returns
        -------
        pandas.DataFrame
            Indexed by road (roads on which either controller diverged are left out), columns
            ``base`` and ``other`` (the values), ``difference = other - base`` and
            ``ratio = other / base``.

        Raises
        ------
        ParameterError
            Unknown ``metric``, ``base`` or ``other``, or fewer than two controllers.
        """
        import pandas as pd

        if len(self.names) < 2 and (base is None or other is None):
            raise param_error("other", "other: a paired comparison needs two controllers")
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
        """Means per controller and paired differences against a base controller.

        Statistics use the roads on which no controller diverged (``n`` of them). For every
        metric and controller: the mean; the mean paired difference ``controller - base`` with
        its 95 % confidence interval (Student's t on the per-road differences, normal 1.96
        without scipy); and the mean of the per-road ratios ``controller / base``. The base
        rows carry difference 0 and ratio 1.

        Parameters
        ----------
        metrics : sequence of str, optional
            Columns of ``batch.metrics``; ``DEFAULT_METRICS`` (comfort, road holding,
            travel, effort) when omitted.
        base : str, optional
            The reference controller; the first given to :func:`compare` by default.

        Returns
        -------
        pandas.DataFrame
            Index (``metric``, ``controller``); columns ``mean``, ``difference``,
            ``ci95_low``, ``ci95_high``, ``ratio``, ``n``.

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
        idx = pd.MultiIndex.from_tuples(index, names=["metric", "controller"])
        return label(pd.DataFrame(rows, index=idx), metrics)  # units: metric -> unit

    def __repr__(self) -> str:
        n = len(self.metrics[self.names[0]])
        return f"Comparison({', '.join(self.names)} on {n} roads)"


def compare(
    controllers: Mapping[str, Any],
    car: Any,
    road: Any,
    n_roads: int,
    seed: Any = 0,
    **batch_kwargs: Any,
) -> Comparison:
    """Run every controller on the same roads and compare them road by road.

    Each controller gets its own :func:`damperx.batch` with the same car(s), road, seed and
    options, so road ``i`` is the same profile for all of them and the per-road differences
    are paired (their spread excludes the road-to-road variation).

    Parameters
    ----------
    controllers : mapping of str to controller or (controller, actuator)
        Names and set-ups: a controller (any :func:`damperx.batch` accepts), or a pair of a
        controller and the actuator it drives (an :class:`~damperx.Actuator`, a
        :class:`~damperx.SemiActiveDamper` or None), e.g. ``{"passive": Passive(),
        "LMFC semi-active": (lmfc, SemiActiveDamper(300, 4000)), "LMFC": lmfc}``; the first
        is the base of the comparisons. An entry without an actuator takes ``actuator`` from
        ``batch_kwargs`` (the ideal actuator if none).
    car : Vehicle or sequence of Vehicle
    road : ISO8608Road, SineRoad, BumpRoad, ProfileRoad or FlatRoad
    n_roads : int
    seed : int, numpy.random.SeedSequence or Generator
        Mapped once to the master seed every controller's batch uses (see
        :mod:`damperx.seeding`), so all controllers drive the same roads.
    **batch_kwargs
        Passed to :func:`damperx.batch` (``speed``, ``duration``, ``dt``, ``warmup``,
        ``seat``, ``record``, ``threads``, ...).

    Returns
    -------
    Comparison

    Raises
    ------
    ParameterError
        ``controllers`` not a non-empty mapping with string keys, an entry's pair not
        ``(controller, actuator)``, ``actuator`` given both in an entry and in
        ``batch_kwargs``; anything :func:`damperx.batch` refuses.
    """
    if not isinstance(controllers, Mapping) or len(controllers) == 0:
        raise param_error(
            "controllers",
            "controllers: needs a non-empty dict of name -> controller",
        )
    for k in controllers:
        if not isinstance(k, str):
            raise param_error("controllers", f"controllers: names must be strings, got {k!r}")
    for bad in ("controller", "n_roads", "seed", "car", "road"):
        if bad in batch_kwargs:
            raise param_error(bad, f"{bad}: given twice (compare sets it for every controller)")
    # one master seed for every controller: a Generator is drawn from once, not once each,
    # so all controllers drive the same roads
    seed = master_seed(seed)
    batches = {}
    for name, entry in controllers.items():
        kwargs = dict(batch_kwargs)
        if isinstance(entry, tuple):
            if len(entry) != 2:
                raise param_error(
                    "controllers",
                    f"controllers[{name!r}]: expected a controller or a (controller, actuator) "
                    f"pair, got a tuple of {len(entry)}",
                )
            if "actuator" in batch_kwargs:
                raise param_error(
                    "actuator",
                    f"actuator: given both in controllers[{name!r}] and to compare",
                )
            entry, kwargs["actuator"] = entry
        batches[name] = batch(car, entry, road, n_roads=n_roads, seed=seed, **kwargs)
    return Comparison(batches)
