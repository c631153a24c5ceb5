"""Samplers of a study's ranges: ``(n, d)`` seeded points in the unit cube from numpy's
generator or a ``scipy.stats.qmc`` engine, mapped to uniform or log-uniform draws per range.
scipy is imported when a qmc sampler is asked for."""

from __future__ import annotations

import inspect
import warnings
from typing import Any

import numpy as np

__all__ = ["SAMPLERS"]

#: ``[sample] method`` values: numpy's generator or a ``scipy.stats.qmc`` engine.
SAMPLERS = ("random", "lhs", "sobol", "halton")


def _sampler_id(method: str) -> str:
    """What makes a sampler's points: its algorithm and, for scipy's, scipy's version."""
    if method == "random":
        return "numpy.random.default_rng(seed).random"
    import scipy

    name = {"lhs": "LatinHypercube", "sobol": "Sobol", "halton": "Halton"}[method]
    return f"scipy.stats.qmc.{name}(scramble=True) scipy {scipy.__version__}"


def _unit_samples(n: int, d: int, seed: int, method: str) -> np.ndarray:
    """``(n, d)`` points in the unit cube."""
    rng = np.random.default_rng(seed)
    if method == "random":
        return rng.random((n, d))
    from scipy.stats import qmc

    cls = {"lhs": qmc.LatinHypercube, "sobol": qmc.Sobol, "halton": qmc.Halton}[method]
    # scipy >= 1.15 names the generator rng= (SPEC 7); older versions take it as seed=
    key = "rng" if "rng" in inspect.signature(cls).parameters else "seed"
    engine = cls(d, **{key: rng})
    with warnings.catch_warnings():
        # Sobol' points keep their balance properties for n a power of 2 only; other n are
        # valid samples, documented, not an error
        warnings.filterwarnings("ignore", message=".*balance properties.*", category=UserWarning)
        return engine.random(n)


def _draw(ranges: list[dict[str, Any]], n: int, seed: int, method: str) -> np.ndarray:
    """``(n, len(ranges))`` seeded samples, uniform (or log-uniform) per range."""
    u = _unit_samples(n, len(ranges), seed, method)
    lo = np.array([r["min"] for r in ranges])
    hi = np.array([r["max"] for r in ranges])
    log = np.array([r["log"] for r in ranges], dtype=bool)
    span_lo = np.where(log, np.log(np.where(log, lo, 1.0)), lo)
    span_hi = np.where(log, np.log(np.where(log, hi, 1.0)), hi)
    x = span_lo + u * (span_hi - span_lo)
    out = x.copy()
    out[:, log] = np.exp(x[:, log])
    return out
