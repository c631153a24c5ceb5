"""Roughness of measured profiles: :func:`iri` (ASTM E1926) and :func:`fit_iso8608` (ISO 8608).

Both take one longitudinal profile, heights ``z`` (m) at equally spaced distances ``x`` (m),
and are re-exported as ``damperx.roads.iri`` and ``damperx.roads.fit_iso8608``.

**IRI** (International Roughness Index, ASTM E1926; Sayers 1995): the reference quarter car
("Golden Car", per unit sprung mass: tyre ``k1 = 653 s^-2``, spring ``k2 = 63.3 s^-2``,
damper ``c = 6.0 s^-1``, unsprung mass ratio ``mu = 0.15``) driven at 80 km/h over the profile
smoothed by a 250 mm moving average; the IRI is the mean rectified suspension velocity
divided by the speed, i.e. the mean ``|zs' - zu'|`` of the slopes, reported in m/km (= mm/m).
The car is written in the slope form of the standard: its input is the smoothed profile slope,
piecewise constant between samples (the slope of the linearly interpolated profile), so the
exact zero-order-hold discretisation at ``dt = dx / v`` (``scipy.signal.cont2discrete``,
a matrix exponential) is the exact response; the states start at the steady state of the
mean slope over the first 11 m, as the standard does.

**ISO 8608 fit**: the displacement PSD is estimated by Welch's method (Hann windows, 50 %
overlap, linear detrending; ``scipy.signal.welch``), averaged in third-octave bands, and
``log10 Gd(n) = log10 Gd(n0) - w log10(n / n0)`` (n0 = 0.1 cycle/m) is fitted to the band
values by weighted least squares (weights: PSD bins per band); the 95 % confidence intervals
come from the fit's residual scatter (Student's t). The class is the ISO 8608 class whose
range (half to twice its geometric mean, the engine's class table) holds ``Gd(n0)``.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from .errors import param_error
from .facts import ISO8608_CLASSES, ISO8608_DEFAULT_N_MAX, ISO8608_DEFAULT_N_MIN, ISO8608_N0

__all__ = ["iri", "fit_iso8608", "ISO8608Fit", "GOLDEN_CAR", "IRI_SPEED", "IRI_BASE_LENGTH"]

#: ASTM E1926 reference quarter car, per unit sprung mass: k1 (tyre) and k2 (spring) in 1/s^2,
#: c (damper) in 1/s, mu (unsprung / sprung mass).
GOLDEN_CAR = {"k1": 653.0, "k2": 63.3, "c": 6.0, "mu": 0.15}
#: Simulated speed, m/s (80 km/h).
IRI_SPEED = 80.0 / 3.6
#: Moving-average base length of the profile smoothing, m.
IRI_BASE_LENGTH = 0.25
#: Length over which the initial slope is taken, m.
IRI_INIT_LENGTH = 11.0


def _profile(x: Any, z: Any) -> tuple[np.ndarray, np.ndarray, float]:
    """Checked ``x``, ``z`` and their spacing."""
    x = np.asarray(x, dtype=np.float64).reshape(-1)
    z = np.asarray(z, dtype=np.float64).reshape(-1)
    if x.size != z.size or x.size < 3:
        raise param_error("z", f"x and z need the same length >= 3, got {x.size} and {z.size}")
    if not np.isfinite(x).all():
        raise param_error(
            "x",
            f"x has a non-finite value at index {int(np.argmin(np.isfinite(x)))}",
        )
    if not np.isfinite(z).all():
        raise param_error(
            "z",
            f"z has a non-finite value at index {int(np.argmin(np.isfinite(z)))}",
        )
    d = np.diff(x)
    dx = (x[-1] - x[0]) / (x.size - 1)
    if not dx > 0 or np.max(np.abs(d - dx)) > 1e-6 * dx + 1e-12:
        raise param_error(
            "x",
            "x must be equally spaced and increasing (resample the profile, "
            "e.g. with numpy.interp)",
        )  # fmt: skip
    return x, z, float(dx)


def _golden_car_slope_form() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, C) of the Golden Car with states (zs', d zs'/dt, zu', d zu'/dt), input the
    profile slope and output zs' - zu'."""
    k1, k2, c, mu = (GOLDEN_CAR[k] for k in ("k1", "k2", "c", "mu"))
    A = np.array([[0.0, 1.0, 0.0, 0.0],
                  [-k2, -c, k2, c],
                  [0.0, 0.0, 0.0, 1.0],
                  [k2 / mu, c / mu, -(k1 + k2) / mu, -c / mu]])  # fmt: skip
    B = np.array([[0.0], [0.0], [0.0], [k1 / mu]])
    C = np.array([[1.0, 0.0, -1.0, 0.0]])
    return A, B, C


def iri(x: Any, z: Any) -> float:
    """International Roughness Index of a profile (ASTM E1926), m/km.

    Parameters
    ----------
    x : array_like, shape (n,)
        Equally spaced distances, m, covering at least 11 m (the standard's initialisation
        length) plus the 250 mm smoothing base.
    z : array_like, shape (n,)
        Profile heights, m. For a sample interval dx below 0.25 m the profile is smoothed by
        the standard's moving average over ``k = round(0.25 / dx)`` samples (its slope is
        ``(z[i+k] - z[i]) / (k dx)``); coarser profiles are used as they are.

    Returns
    -------
    float
        IRI in m/km (numerically mm/m).

    Raises
    ------
    ParameterError
        Non-finite values, unequal spacing, or a profile shorter than 11 m (naming x or z).
    """
    from scipy import signal

    x, z, dx = _profile(x, z)
    length = x[-1] - x[0]
    if length < IRI_INIT_LENGTH + IRI_BASE_LENGTH:
        raise param_error(
            "x",
            f"the profile is {length:g} m long; the IRI needs at least "
            f"{IRI_INIT_LENGTH + IRI_BASE_LENGTH:g} m",
        )  # fmt: skip
    # 250 mm moving average: its slope is the mean slope over the base (k samples)
    k = max(1, int(round(IRI_BASE_LENGTH / dx))) if dx < IRI_BASE_LENGTH else 1
    slope = (z[k:] - z[:-k]) / (k * dx)
    a = int(round(IRI_INIT_LENGTH / dx))
    s0 = (z[a] - z[0]) / (a * dx)
    A, B, C = _golden_car_slope_form()
    Ad, Bd, *_ = signal.cont2discrete((A, B, C, np.zeros((1, 1))), dx / IRI_SPEED, method="zoh")
    # output after each update: r_k = C x_{k+1} = C Ad x_k + C Bd u_k, from the steady state
    # of the initial slope (deviation states 0, since a constant slope moves no spring)
    sos = signal.zpk2sos(*signal.ss2zpk(Ad, Bd, C @ Ad, C @ Bd))
    r = signal.sosfilt(sos, slope - s0)
    return float(np.mean(np.abs(r)) * 1000.0)


@dataclasses.dataclass(frozen=True)
class ISO8608Fit:
    """An ISO 8608 description of a measured profile (:func:`fit_iso8608`).

    Attributes
    ----------
    gd_n0 : float
        Displacement PSD at n0 = 0.1 cycle/m, m^3.
    gd_n0_ci95 : (float, float)
        Its 95 % confidence interval, m^3.
    waviness : float
        w, the negative log-log slope of the PSD.
    waviness_ci95 : (float, float)
        Its 95 % confidence interval (equal to the fixed value when given).
    road_class : str
        ISO 8608 class "A" .. "H" of ``gd_n0``.
    n : ndarray
        Centre spatial frequencies of the bands fitted, cycle/m.
    psd : ndarray
        Band-averaged displacement PSD, m^3.
    band : (float, float)
        Spatial-frequency band fitted, cycle/m.
    """

    gd_n0: float
    gd_n0_ci95: tuple[float, float]
    waviness: float
    waviness_ci95: tuple[float, float]
    road_class: str
    n: np.ndarray
    psd: np.ndarray
    band: tuple[float, float]

    def model(self, n: Any) -> np.ndarray:
        """The fitted PSD ``Gd(n0) (n / n0)^-w`` at ``n`` (cycle/m), m^3."""
        return self.gd_n0 * (np.asarray(n, dtype=np.float64) / ISO8608_N0) ** -self.waviness


def iso8608_class(gd_n0: float) -> str:
    """The ISO 8608 class whose range (half to twice its geometric mean) holds ``gd_n0``;
    "A" below, "H" above the table."""
    for name, g in ISO8608_CLASSES.items():
        if gd_n0 < 2.0 * g:
            return str(name)
    return list(ISO8608_CLASSES)[-1]


def fit_iso8608(
    x: Any,
    z: Any,
    band: tuple[float, float] | None = None,
    waviness: float | None = None,
    segment_length: float | None = None,
) -> ISO8608Fit:
    """Estimate ISO 8608's ``Gd(n0)``, waviness and class of a measured profile from its PSD.

    Parameters
    ----------
    x, z : array_like, shape (n,)
        Equally spaced distances and heights, m.
    band : (float, float), optional
        Spatial frequencies to fit, cycle/m; by default ISO 8608's 0.011 .. 2.83 cut to what
        the profile resolves (4 / segment_length .. a quarter of the sampling rate).
    waviness : float, optional
        Fix w (ISO 8608's simplified classification uses 2) and fit ``Gd(n0)`` alone.
    segment_length : float, optional
        Welch segment length, m; an eighth of the profile by default.

    Returns
    -------
    ISO8608Fit

    Raises
    ------
    ParameterError
        Bad profile (naming x or z), a band with fewer than 3 third-octave bands (naming
        ``band``), or bad ``waviness`` / ``segment_length``.
    """
    from scipy import signal, stats

    x, z, dx = _profile(x, z)
    length = x[-1] - x[0]
    seg = length / 8.0 if segment_length is None else float(segment_length)
    if not (np.isfinite(seg) and 8 * dx <= seg <= length):
        raise param_error(
            "segment_length",
            f"segment_length = {seg!r} is invalid: expected "
            f"{8 * dx:g} .. {length:g} m",
        )  # fmt: skip
    nperseg = int(seg / dx)
    n, G = signal.welch(z, fs=1.0 / dx, window="hann", nperseg=nperseg, noverlap=nperseg // 2,
                        detrend="linear", scaling="density")  # fmt: skip
    lo_default = max(ISO8608_DEFAULT_N_MIN, 4.0 / (nperseg * dx))
    hi_default = min(ISO8608_DEFAULT_N_MAX, 0.25 / dx)
    lo, hi = band if band is not None else (lo_default, hi_default)
    if not (np.isfinite(lo) and np.isfinite(hi) and 0 < lo < hi <= 0.5 / dx):
        raise param_error(
            "band",
            f"band = {band!r} is invalid: expected 0 < low < high <= "
            f"{0.5 / dx:g} cycle/m (the Nyquist frequency)",
        )  # fmt: skip
    n0 = ISO8608_N0
    # third-octave bands centred on n0 * 2^(k/3)
    k = np.arange(np.ceil(3 * np.log2(lo / n0)), np.floor(3 * np.log2(hi / n0)) + 1)
    centres = n0 * 2.0 ** (k / 3.0)
    edges_lo, edges_hi = centres * 2 ** (-1 / 6), centres * 2 ** (1 / 6)
    keep, values, weights = [], [], []
    for c, a, b in zip(centres, edges_lo, edges_hi):
        sel = (n >= max(a, lo)) & (n < min(b, hi)) & (n > 0)
        if sel.sum() >= 1:
            keep.append(c)
            values.append(G[sel].mean())
            weights.append(float(sel.sum()))
    if len(keep) < 3:
        raise param_error(
            "band",
            f"the band {lo:g} .. {hi:g} cycle/m holds {len(keep)} "
            "third-octave bands with PSD estimates; the fit needs 3: a "
            "longer profile or a wider band",
        )  # fmt: skip
    nc, Gb, wts = np.array(keep), np.array(values), np.array(weights)
    X = np.log10(nc / n0)
    Y = np.log10(Gb)
    W = wts / wts.sum()
    if waviness is None:
        design = np.column_stack([np.ones_like(X), -X])
    else:
        wv = float(waviness)
        if not (np.isfinite(wv) and 0 < wv <= 6):
            raise param_error(
                "waviness",
                f"waviness = {waviness!r} is invalid: expected 0 < w <= 6",
            )
        design = np.ones((X.size, 1))
        Y = Y + wv * X
    sw = np.sqrt(W)
    coef, *_ = np.linalg.lstsq(design * sw[:, None], Y * sw, rcond=None)
    resid = (Y - design @ coef) * sw
    dof = X.size - design.shape[1]
    cov = np.linalg.inv((design * W[:, None]).T @ design) * (resid @ resid) / max(dof, 1)
    t = float(stats.t.ppf(0.975, max(dof, 1)))
    se = np.sqrt(np.diag(cov))
    log_g = coef[0]
    g = 10.0**log_g
    g_ci = (10.0 ** (log_g - t * se[0]), 10.0 ** (log_g + t * se[0]))
    if waviness is None:
        w, w_ci = float(coef[1]), (float(coef[1] - t * se[1]), float(coef[1] + t * se[1]))
    else:
        w, w_ci = float(waviness), (float(waviness), float(waviness))
    return ISO8608Fit(gd_n0=float(g), gd_n0_ci95=(float(g_ci[0]), float(g_ci[1])), waviness=w,
                      waviness_ci95=w_ci, road_class=iso8608_class(g), n=nc, psd=Gb,
                      band=(float(lo), float(hi)))  # fmt: skip
