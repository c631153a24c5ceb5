"""ISO 2631-1 whole-body vibration for your own signals.

The frequency weightings of ISO 2631-1 Annex A (parameters of ISO 8041, see MODEL.md), the
metrics computed on a weighted signal, and the Annex C comfort scale. These are the same Rust
filters and accumulators that :func:`damperx.batch` streams per road, so a signal analysed here
gives the numbers the simulation reports for it.

Weightings: ``"Wk"`` vertical seat acceleration, ``"Wd"`` horizontal seat acceleration,
``"We"`` rotational acceleration (rad/s^2), ``"Wf"`` vertical acceleration for motion sickness.
Names are case-insensitive.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from . import _native
from .errors import check_real, param_error
from .facts import COMFORT_BAND_EDGES, COMFORT_LABELS, K_PITCH, K_ROLL, WEIGHTINGS

__all__ = [
    "WEIGHTINGS",
    "K_PITCH",
    "K_ROLL",
    "BAND_EDGES",
    "LABELS",
    "weighting",
    "apply",
    "metrics",
    "comfort_reaction",
    "vibration_total",
]

#: The Annex C band edges (m/s^2) of :func:`comfort_reaction` and the bands' labels, mildest
#: first (band ``i`` lies below ``BAND_EDGES[i]``); ``WEIGHTINGS``, ``K_PITCH`` and ``K_ROLL``
#: (m/rad) are the engine's too (:mod:`damperx.facts`).
BAND_EDGES = COMFORT_BAND_EDGES
LABELS = COMFORT_LABELS




def _name(value: Any, param: str) -> str:
    if isinstance(value, str):
        for w in WEIGHTINGS:
            if w.lower() == value.strip().lower():
                return w
    names = ", ".join(WEIGHTINGS)
    raise param_error(param, f"{param} = {value!r} is invalid: expected one of {names}")


def _signal(signal: Any) -> np.ndarray:
    try:
        x = np.asarray(signal, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise param_error("signal", f"signal: cannot be read as real numbers ({e})") from None
    if x.ndim != 1:
        x = np.squeeze(x)
        if x.ndim != 1:
            raise param_error(
                "signal",
                f"signal: needs one dimension, got shape {np.shape(signal)}",
            )
    return np.ascontiguousarray(x)


def weighting(name: str, f: Any) -> np.ndarray:
    """Complex analog response ``H(j 2 pi f)`` of an ISO 2631-1 frequency weighting.

    Parameters
    ----------
    name : {"Wk", "Wd", "We", "Wf"}
        The weighting (case-insensitive).
    f : float or array_like
        Frequencies, Hz (finite).

    Returns
    -------
    ndarray of complex
        The response, shaped like ``f`` (a 0-d array for a scalar); ``abs()`` of it is the
        weighting factor of ISO 2631-1's tables.

    Raises
    ------
    ParameterError
        Unknown ``name``; non-finite or non-numeric ``f``.
    """
    w = _name(name, "name")
    try:
        freq = np.asarray(f, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise param_error("f", f"f: cannot be read as real numbers ({e})") from None
    if not np.all(np.isfinite(freq)):
        raise param_error("f", "f: frequencies must be finite")
    re, im = _native.weighting_response(w, np.ascontiguousarray(freq.reshape(-1)))
    return (np.asarray(re) + 1j * np.asarray(im)).reshape(freq.shape)


def apply(signal: Any, fs: float, name: str = "Wk") -> np.ndarray:
    """Weight a sampled acceleration record with an ISO 2631-1 weighting.

    The digital filter (magnitude-matched second-order sections; see the Rust docs of
    ``WeightingFilter`` for its error, e.g. 0.02 % over 0.5-80 Hz at 1 kHz for Wk) starts from
    rest at the first sample, so its start-up transient (a few seconds for the 0.4 Hz
    band limit) is part of the output.

    Parameters
    ----------
    signal : array_like, shape (n,)
        Acceleration, m/s^2 (rad/s^2 for ``We``); finite samples.
    fs : float
        Sample rate, Hz: at least 250 Hz for Wk, Wd, We; 1.575 Hz for Wf.
    name : {"Wk", "Wd", "We", "Wf"}
        The weighting.

    Returns
    -------
    ndarray, shape (n,)
        The weighted signal.

    Raises
    ------
    ParameterError
        ``signal`` empty, not 1-D or with a NaN/inf sample; ``fs`` not > 0 or too low for the
        weighting; unknown ``name``.
    """
    w = _name(name, "name")
    fs = check_real("fs", fs)
    return np.asarray(_native.weighting_apply(_signal(signal), fs, w))


def metrics(signal: Any, fs: float, weighting: str = "Wk") -> dict[str, float]:
    """ISO 2631-1 metrics of an acceleration record after a frequency weighting.

    With ``a`` the weighted samples (``n`` of them, ``dt = 1/fs``): ``a_w = sqrt(mean a^2)``;
    ``vdv = (sum a^4 dt)^(1/4)`` (no division by the duration); ``mtvv`` the largest r.m.s.
    over a running window of ``round(fs)`` samples (1 s; ``a_w`` for records shorter than
    that); ``peak = max |a|``; ``crest_factor = peak / a_w`` of the **weighted** signal;
    ``msdv = (sum a^2 dt)^(1/2)`` (meaningful for ``Wf``). The filter starts at the first
    sample and its transient is included: trim or pad the record if that matters.

    Parameters
    ----------
    signal : array_like, shape (n,)
        Acceleration, m/s^2 (rad/s^2 for ``We``).
    fs : float
        Sample rate, Hz (see :func:`apply` for the minimum).
    weighting : {"Wk", "Wd", "We", "Wf"}
        The weighting.

    Returns
    -------
    dict
        ``a_w``, ``vdv``, ``mtvv``, ``crest_factor``, ``peak``, ``msdv``, ``duration`` (s).

    Raises
    ------
    ParameterError
        As for :func:`apply` (the weighting named ``weighting``).
    """
    w = _name(weighting, "weighting")
    fs = check_real("fs", fs)
    return dict(_native.weighting_metrics(_signal(signal), fs, w))


def comfort_reaction(a_v: float) -> str:
    """Likely comfort reaction (ISO 2631-1 Annex C) to a vibration total value.

    The Annex's ranges overlap; damperx takes each range's upper limit as the edge to the next
    band (``BAND_EDGES`` = 0.315, 0.63, 1.0, 1.6, 2.5 m/s^2), each band closed below:
    ``[0, 0.315)`` not uncomfortable, ``[0.315, 0.63)`` a little, ``[0.63, 1.0)`` fairly,
    ``[1.0, 1.6)`` uncomfortable, ``[1.6, 2.5)`` very, ``>= 2.5`` extremely uncomfortable.

    Parameters
    ----------
    a_v : float
        Vibration total value, m/s^2 (finite, >= 0).

    Returns
    -------
    str
        One of ``LABELS``.

    Raises
    ------
    ParameterError
        ``a_v`` negative, non-finite or not a number.
    """
    return _native.comfort_reaction(check_real("a_v", a_v))


def vibration_total(a_wz: Any, a_w_pitch: Any = 0.0, a_w_roll: Any = 0.0) -> Any:
    """Vibration total value ``a_v = sqrt(a_wz^2 + (K_PITCH a_w_pitch)^2 + (K_ROLL a_w_roll)^2)``.

    The seat's Wk-weighted vertical r.m.s. combined with the We-weighted pitch and roll r.m.s.
    (rad/s^2) through ISO 2631-1's factors ``K_PITCH = 0.4`` and ``K_ROLL = 0.63`` m/rad; the
    same combination as the ``vibration_total`` column of :func:`damperx.batch`.

    Parameters
    ----------
    a_wz : float or array_like
        Weighted vertical r.m.s., m/s^2.
    a_w_pitch, a_w_roll : float or array_like
        Weighted pitch and roll r.m.s., rad/s^2 (broadcast against ``a_wz``).

    Returns
    -------
    float or ndarray
        ``a_v``, m/s^2 (a float when every input is a scalar).

    Raises
    ------
    ParameterError
        Any input negative, non-finite or not numeric (named).
    """
    vals = []
    for name, v in (("a_wz", a_wz), ("a_w_pitch", a_w_pitch), ("a_w_roll", a_w_roll)):
        if isinstance(v, (bool, np.bool_)):
            raise param_error(name, f"{name} = {v!r} is invalid: expected a real number >= 0")
        try:
            arr = np.asarray(v, dtype=np.float64)
        except (TypeError, ValueError):
            raise param_error(
                name,
                f"{name} = {v!r} is invalid: expected a real number >= 0",
            ) from None
        if not np.all(np.isfinite(arr)) or np.any(arr < 0):
            raise param_error(name, f"{name}: expected finite values >= 0")
        vals.append(arr)
    z, p, r = vals
    out = np.sqrt(z * z + (K_PITCH * p) ** 2 + (K_ROLL * r) ** 2)
    return float(out) if out.ndim == 0 else out
