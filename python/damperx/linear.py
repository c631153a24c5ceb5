"""Exact linear analysis of the closed loop, from the engine's own derivative.

Everything here is small numpy algebra on the matrices the engine exports
(:func:`state_space`): output matrices for named quantities, frequency responses to a
two-track road with the exact wheelbase delay, closed-loop modes, and the exact stationary
RMS of every output on an ISO 8608 road (a spectral integral, no simulation). Any controller
the engine linearises works unchanged, since only ``state_space`` is asked. pandas and
matplotlib are imported when a table or a figure is made (``import damperx`` stays light).

What is linearised: the model here is the car with every wheel on the road, every suspension
within its travel limit, and every damper curve (``Vehicle.damper_front``/``damper_rear``)
replaced by one rate per axle. By default that is the curve's small-signal rate, its slope at
``v = 0`` (:attr:`damperx.Damper.small_signal_rate`), and every entry point given a curve that
is not a straight line warns (:class:`~damperx.LinearisationWarning`, naming each curve and
its rate). :func:`random_response` with ``linearise="gaussian"`` instead uses each curve's
Gaussian-equivalent rate at the response's own damper velocities, iterated to a fixed point.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import _native
from .controllers import LMFC, LTI_MEASUREMENTS, PD, Controller, LTIController, Passive
from .controllers import _require_control
from .errors import DamperxError, check_real, param_error
from .roads import ISO8608Road
from .facts import (
    CORNERS,
    DEFAULT_SEAT,
    INPUT_NAMES,
    ISO8608_CLASSES,
    ISO8608_N0,
    K_PITCH,
    K_ROLL,
    STATE_NAMES,
)
from .units import current_name
from .vehicle import DAMPER_FIELDS, Vehicle, warn_linearised

__all__ = [
    "state_space",
    "eigenvalues",
    "INPUT_NAMES",
    "OUTPUT_NAMES",
    "Outputs",
    "outputs",
    "frequency_response",
    "modes",
    "RandomResponse",
    "random_response",
    "batch_grid_dx",
    "interpolation_gain",
    "footprint_gain",
    "road_gd_n0",
    "WEAK_DAMPING",
    "LINEARISE",
    "GAUSSIAN_TOLERANCE",
    "GAUSSIAN_MAX_ITERATIONS",
    "plot_frequency_response",
    "to_control",
    "wheelbase_delay",
]

_N_PLANT = len(STATE_NAMES)
_N_INPUT = len(INPUT_NAMES)

#: Every output :func:`outputs` builds, in order, with its unit (per unit of the input).
OUTPUT_NAMES = (
    ("heave", "pitch", "roll", "heave_accel", "pitch_accel", "roll_accel", "seat_accel")
    + tuple(f"travel_{c}" for c in CORNERS)
    + tuple(f"tyre_load_{c}" for c in CORNERS)
    + tuple(f"force_{c}" for c in CORNERS)
)
_UNITS = ("m", "rad", "rad", "m/s^2", "rad/s^2", "rad/s^2", "m/s^2") + ("m",) * 4 + ("N",) * 8

#: Damping ratio below which a mode is flagged weakly damped.
WEAK_DAMPING = 0.05

#: How :func:`random_response` replaces a damper curve by one rate.
LINEARISE = ("small_signal", "gaussian")
#: The Gaussian fixed point stops when no axle's rate moves by more than this share of it
#: between two iterations.
GAUSSIAN_TOLERANCE = 1e-6
#: Iterations after which a Gaussian fixed point that has not converged is an error.
GAUSSIAN_MAX_ITERATIONS = 50


def _warn_linearised(car: Any, advice: str = "") -> None:
    """``LinearisationWarning`` from the caller's caller when ``car`` has damper curves that
    are not straight lines (:func:`damperx.vehicle.warn_linearised`)."""
    if isinstance(car, Vehicle):
        warn_linearised(car, advice, stacklevel=4)


def _check_pair(vehicle: Any, controller: Any) -> None:
    if not isinstance(vehicle, Vehicle):
        raise param_error("car", f"car must be a Vehicle, got {type(vehicle).__name__}")
    if not hasattr(controller, "_to_native"):
        raise param_error(
            "controller",
            f"controller must be a damperx controller, got {type(controller).__name__}",
        )


def _positive(name: str, value: Any) -> float:
    v = check_real(name, value)
    if not (math.isfinite(v) and v > 0):
        raise param_error(name, f"{name} = {v!r} is invalid: expected a finite number > 0")
    return v


def state_space(vehicle: Vehicle, controller: Controller) -> dict[str, np.ndarray]:
    """Closed-loop ``dx = A x + B w`` and actuator forces ``f = C_force x + D_force w``.

    ``x`` is the 14-state plant of MODEL.md (plus the 3 LMFC reference-model states for LMFC,
    or the states of an :class:`~damperx.LTIController`, after the plant);
    ``w`` is given by :data:`INPUT_NAMES`: road heights (m), road vertical velocities (m/s),
    the demand and its rate. The road inputs are the road under each wheel as its tyre sees it
    (averaged over ``car.tyre_footprint``). The plant is MODEL.md's with the car's per-axle
    wheels and tyres and its anti-roll bars (``-(K / track^2) (d_i - d_j)`` on the suspension
    force of corner i, j the other corner of its axle; see :class:`damperx.Vehicle`).

    Returns
    -------
    dict with "A" (n, n), "B" (n, 14), "C_force" (4, n), "D_force" (4, 14).

    Damper curves enter at their small-signal rate (``LinearisationWarning`` unless they are
    straight lines).
    """
    _warn_linearised(vehicle)
    return _state_space(vehicle, controller)


def _state_space(vehicle: Vehicle, controller: Controller) -> dict[str, np.ndarray]:
    return dict(_native.state_space(vehicle._to_native(), controller._to_native()))


def eigenvalues(vehicle: Vehicle, controller: Controller) -> np.ndarray:
    """Closed-loop eigenvalues, rad/s (complex array); damper curves at their small-signal
    rate (``LinearisationWarning`` unless straight)."""
    _warn_linearised(vehicle)
    pairs = _native.eigenvalues(vehicle._to_native(), controller._to_native())
    return np.array([complex(re, im) for re, im in pairs])


# --------------------------------------------------------------------------------------------
# Outputs
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Outputs:
    """Named outputs ``y = C x + D w`` of the closed loop.

    Attributes
    ----------
    names : tuple of str
        Output names (see :data:`OUTPUT_NAMES`).
    units : tuple of str
        Unit of each output.
    C : ndarray, shape (n_outputs, n_states)
    D : ndarray, shape (n_outputs, 14)
        Columns in :data:`INPUT_NAMES` order.
    A, B : ndarray
        The closed-loop state matrices the outputs refer to.
    """

    names: tuple[str, ...]
    units: tuple[str, ...]
    C: np.ndarray
    D: np.ndarray
    A: np.ndarray
    B: np.ndarray

    def index(self, name: str) -> int:
        """Row of output ``name``."""
        name = current_name(name, stacklevel=4)
        try:
            return self.names.index(name)
        except ValueError:
            raise param_error(
                "outputs",
                f"outputs: {name!r} is not one of {list(self.names)}",
            ) from None

    def select(self, names: Sequence[str] | None) -> Outputs:
        """The outputs ``names`` only (all when None), in that order."""
        if names is None:
            return self
        if isinstance(names, str):
            names = [names]
        rows = [self.index(n) for n in names]
        if not rows:
            raise param_error("outputs", "outputs: needs at least one name")
        return Outputs(
            tuple(self.names[r] for r in rows),
            tuple(self.units[r] for r in rows),
            self.C[rows],
            self.D[rows],
            self.A,
            self.B,
        )


def outputs(
    car: Vehicle, controller: Controller, seat: tuple[float, float] = DEFAULT_SEAT
) -> Outputs:
    """Output matrices for the named quantities of the closed loop.

    Rows (:data:`OUTPUT_NAMES`): body heave (m), pitch and roll (rad); heave, pitch and roll
    accelerations (rows of A and B); the seat vertical acceleration
    ``heave_accel - x*pitch_accel + y*roll_accel`` (pitch is positive nose down, roll positive
    left up); suspension travel ``zb_i - zu_i`` per corner (positive extension); dynamic tyre
    load ``kt (zr_i - zu_i) + ct (dzr_i - dzu_i)`` (positive compression; ``kt``, ``ct`` of
    the corner's axle); actuator forces (the engine's C_force, D_force). All the same as the
    engine's recorded quantities. The road inputs ``zr``, ``dzr`` are the road under each
    wheel as its tyre sees it (averaged over ``car.tyre_footprint``).

    Parameters
    ----------
    car : Vehicle
    controller : a damperx controller
    seat : (float, float)
        Seat position ahead of and to the left of the centre of gravity, m.

    Returns
    -------
    Outputs
    """
    _warn_linearised(car)
    return _outputs(car, controller, seat)


def _outputs(
    car: Vehicle, controller: Controller, seat: tuple[float, float] = DEFAULT_SEAT
) -> Outputs:
    """:func:`outputs` without the warning (for the entry points that give their own)."""
    _check_pair(car, controller)
    sx, sy = check_real("seat x", seat[0]), check_real("seat y", seat[1])
    ss = _state_space(car, controller)
    A, B = np.asarray(ss["A"], float), np.asarray(ss["B"], float)
    n = A.shape[0]
    lever = np.array([-car.a, -car.a, car.b, car.b])
    side = np.array([car.track / 2, -car.track / 2, car.track / 2, -car.track / 2])
    C = np.zeros((len(OUTPUT_NAMES), n))
    D = np.zeros((len(OUTPUT_NAMES), _N_INPUT))
    C[0, 0] = C[1, 2] = C[2, 4] = 1.0
    for row, state in ((3, 1), (4, 3), (5, 5)):
        C[row], D[row] = A[state], B[state]
    C[6] = A[1] - sx * A[3] + sy * A[5]
    D[6] = B[1] - sx * B[3] + sy * B[5]
    kt, ct = car.per_corner("kt"), car.per_corner("ct")
    for i in range(4):
        r = 7 + i
        C[r, 0], C[r, 2], C[r, 4], C[r, 6 + 2 * i] = 1.0, lever[i], side[i], -1.0
        r = 11 + i
        C[r, 6 + 2 * i], C[r, 7 + 2 * i] = -kt[i], -ct[i]
        D[r, i], D[r, 4 + i] = kt[i], ct[i]
    C[15:19] = ss["C_force"]
    D[15:19] = ss["D_force"]
    return Outputs(OUTPUT_NAMES, _UNITS, C, D, A, B)




# --------------------------------------------------------------------------------------------
# Frequency response
# --------------------------------------------------------------------------------------------


def _frequencies(f: Any) -> np.ndarray:
    arr = np.asarray(f, dtype=float).reshape(-1)
    if arr.size == 0 or not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise param_error("f", "f must be a non-empty array of finite frequencies > 0 Hz")
    return arr


def _transfer(out: Outputs, f: np.ndarray) -> np.ndarray:
    """``H(j 2 pi f) = C (jwI - A)^-1 B + D``, shape (n_f, n_outputs, 14)."""
    A = out.A
    n = A.shape[0]
    s = 2j * np.pi * f
    lhs = s[:, None, None] * np.eye(n)[None] - A[None]
    X = np.linalg.solve(lhs, np.broadcast_to(out.B.astype(complex), (f.size,) + out.B.shape))
    return np.einsum("yn,fnk->fyk", out.C, X) + out.D[None]


def _track_inputs(f: np.ndarray, speed: float, wheelbase: float) -> np.ndarray:
    """Map from the two track phasors (left, right) to the 8 road inputs, shape (n_f, 8, 2).

    Front corners see the tracks, the rear ones the same delayed by L/v (exp(-jwL/v));
    velocities are jw times the heights.
    """
    w = 2 * np.pi * f
    delay = np.exp(-1j * w * wheelbase / speed)
    T = np.zeros((f.size, 4, 2), dtype=complex)
    T[:, 0, 0] = T[:, 1, 1] = 1.0
    T[:, 2, 0] = T[:, 3, 1] = delay
    return np.concatenate([T, 1j * w[:, None, None] * T], axis=1)


def _track_transfer(out: Outputs, f: np.ndarray, speed: float, wheelbase: float) -> np.ndarray:
    """Outputs per unit track height, shape (n_f, n_outputs, 2) (left, right)."""
    H = _transfer(out, f)
    return np.einsum("fyk,fkt->fyt", H[:, :, :8], _track_inputs(f, speed, wheelbase))


_EXCITATIONS = {
    "symmetric": (1.0, 1.0),
    "antisymmetric": (1.0, -1.0),
    "left": (1.0, 0.0),
    "right": (0.0, 1.0),
}


def _excitation(excitation: Any) -> np.ndarray:
    if isinstance(excitation, str):
        if excitation not in _EXCITATIONS:
            raise param_error(
                "excitation",
                f"excitation = {excitation!r} is invalid: expected one of "
                f"{sorted(_EXCITATIONS)} or a (left, right) pair of complex amplitudes",
            )
        return np.array(_EXCITATIONS[excitation], dtype=complex)
    try:
        pair = np.asarray(excitation, dtype=complex).reshape(-1)
    except (TypeError, ValueError):
        pair = np.zeros(0)
    if pair.size != 2 or not np.all(np.isfinite(pair)):
        raise param_error(
            "excitation",
            f"excitation = {excitation!r} is invalid: expected a name or a (left, right) pair "
            "of finite complex amplitudes",
        )
    return pair


def frequency_response(
    car: Vehicle,
    controller: Controller,
    f: Any,
    speed: float,
    excitation: Any = "symmetric",
    outputs: Sequence[str] | None = None,
    seat: tuple[float, float] = DEFAULT_SEAT,
) -> Any:
    """Transmissibility from a two-track road height to each output.

    The left and right tracks carry complex amplitudes ``(l, r)`` (per metre of road); the
    rear wheels see them delayed by ``L / v`` exactly (factor ``exp(-j w L/v)``) and every
    road velocity input is ``j w`` times its height. A tyre footprint of length ``l_t``
    (``car.tyre_footprint``) multiplies every response by :func:`footprint_gain`
    ``sinc(f l_t / v)``, the amplitude of the road averaged over it. The value at ``f`` is the complex
    amplitude of the steady-state output when the road is ``Re/Im((l, r) e^{j w t})``.

    Parameters
    ----------
    car : Vehicle
    controller : a damperx controller
    f : array_like
        Frequencies, Hz (> 0). At speed v a road wavelength lambda is f = v / lambda.
    speed : float
        m/s (> 0).
    excitation : str or (complex, complex)
        "symmetric" (l = r = 1: a SineRoad with phase 0), "antisymmetric" (l = 1, r = -1:
        phase 180 deg), "left", "right", or explicit amplitudes ``(l, r)`` (a SineRoad with
        phase p is ``(1, exp(-j p))``).
    outputs : sequence of str, optional
        Names from :data:`OUTPUT_NAMES`; all by default.
    seat : (float, float)
        Seat position for ``seat_accel``, m.

    Returns
    -------
    pandas.DataFrame
        Complex responses (output unit per metre of road), index ``f_hz``, one column per
        output. Damper curves enter at their small-signal rate (``LinearisationWarning``
        unless straight).
    """
    _warn_linearised(car)
    return _frequency_response(car, controller, f, speed, excitation, outputs, seat)


def _frequency_response(
    car: Vehicle,
    controller: Controller,
    f: Any,
    speed: float,
    excitation: Any,
    outputs: Sequence[str] | None,
    seat: tuple[float, float],
) -> Any:
    import pandas as pd

    out = _outputs(car, controller, seat).select(outputs)
    fr = _frequencies(f)
    v = _positive("speed", speed)
    e = _excitation(excitation)
    H = _track_transfer(out, fr, v, car.wheelbase) @ e
    H = H * footprint_gain(fr / v, car.tyre_footprint)[:, None]
    return pd.DataFrame(H, index=pd.Index(fr, name="f_hz"), columns=list(out.names))


# --------------------------------------------------------------------------------------------
# Modes
# --------------------------------------------------------------------------------------------

_BODY = {"heave": (0, 1), "pitch": (2, 3), "roll": (4, 5)}


def modes(car: Vehicle, controller: Controller, weak: float = WEAK_DAMPING) -> Any:
    """Closed-loop modes: eigenvalues, natural frequency, damping ratio and a label.

    One row per real eigenvalue and per complex-conjugate pair (the member with Im > 0).
    ``f_n = |lambda| / 2 pi`` (Hz), ``zeta = -Re(lambda) / |lambda|`` (1 for a real
    negative eigenvalue), ``f_d = Im(lambda) / 2 pi``. The label is the state group with the
    largest participation factor ``|v_k w_k|`` (right and left eigenvectors; dimensionless,
    summing to 1 over the states): "heave", "pitch", "roll" (body), "wheel hop" (the four
    wheel states; ``detail`` says which axle dominates and whether the left and right wheels
    move in phase or in anti-phase), "reference model" (LMFC's three model states) or
    "controller" (any other controller state).

    Parameters
    ----------
    car : Vehicle
    controller : a damperx controller
    weak : float
        Damping ratio below which ``weak`` is True (0.05: the paper's car has nearly
        undamped wheel hop).

    Returns
    -------
    pandas.DataFrame
        Columns ``eigenvalue`` (rad/s), ``f_n_hz``, ``f_d_hz``, ``zeta``, ``decay_time_s``
        (``1 / -Re(lambda)``; inf if not decaying), ``label``, ``detail``, ``participation``
        (share of the label's group), ``weak``; sorted by ``f_n_hz``.
    """
    import pandas as pd

    _check_pair(car, controller)
    _warn_linearised(car)
    weak = check_real("weak", weak)
    A = np.asarray(_state_space(car, controller)["A"], float)
    n = A.shape[0]
    lam, V = np.linalg.eig(A)
    try:
        W = np.linalg.inv(V)
    except np.linalg.LinAlgError:  # defective A: fall back to right-vector magnitudes
        W = np.conj(V).T
    part = np.abs(V * W.T)  # part[k, i]: participation of state k in mode i
    part = part / np.maximum(part.sum(axis=0, keepdims=True), 1e-300)
    extra_label = "reference model" if isinstance(controller, LMFC) else "controller"
    rows = []
    for i, li in enumerate(lam):
        if li.imag < 0 and abs(li.imag) > 1e-9 * max(1.0, abs(li)):
            continue
        p = part[:, i]
        groups = {name: p[list(idx)].sum() for name, idx in _BODY.items()}
        groups["wheel hop"] = p[6:_N_PLANT].sum()
        if n > _N_PLANT:
            groups[extra_label] = p[_N_PLANT:].sum()
        label = max(groups, key=groups.get)
        detail = ""
        if label == "wheel hop":
            v = V[6:_N_PLANT:2, i]  # wheel displacements fl, fr, rl, rr
            front = p[6:10].sum() >= p[10:14].sum()
            left, right = (v[0], v[1]) if front else (v[2], v[3])
            phase = "in phase" if np.real(left * np.conj(right)) >= 0 else "anti-phase"
            detail = f"{'front' if front else 'rear'} axle, {phase}"
        mag = abs(li)
        zeta = -li.real / mag if mag > 0 else 1.0
        rows.append(
            {
                "eigenvalue": complex(li.real, abs(li.imag)),
                "f_n_hz": mag / (2 * np.pi),
                "f_d_hz": abs(li.imag) / (2 * np.pi),
                "zeta": zeta,
                "decay_time_s": 1.0 / -li.real if li.real < 0 else np.inf,
                "label": label,
                "detail": detail,
                "participation": groups[label],
                "weak": zeta < weak,
            }
        )
    df = pd.DataFrame(rows).sort_values("f_n_hz", kind="stable").reset_index(drop=True)
    df.index.name = "mode"
    return df


# --------------------------------------------------------------------------------------------
# Random response (ISO 8608)
# --------------------------------------------------------------------------------------------


def interpolation_gain(n: Any, dx: float) -> np.ndarray:
    """PSD factor of a road grid of spacing ``dx`` (m) driven as its linear interpolant, at
    wavenumbers ``n`` (cycle/m): ``sinc(n dx)^4`` (the engine's rule, images above the band
    left out). :func:`random_response` applies it at the road's :attr:`ISO8608Road.grid_dx`
    and ``damperx.batch`` its square root to each line of the stationary start: one factor
    for both."""
    arr = np.ascontiguousarray(n, dtype=np.float64).reshape(-1)
    out = np.asarray(_native.interpolation_gain(arr, _positive("dx", dx)))
    return out.reshape(np.shape(n))


def footprint_gain(n: Any, length: float) -> np.ndarray:
    """Amplitude factor of a tyre footprint of ``length`` m at wavenumbers ``n`` (cycle/m):
    ``sinc(n l) = sin(pi n l) / (pi n l)``, what averaging the road over the contact length
    does to a spectral line (the engine's rule). :func:`random_response` multiplies the road
    PSD by its square, :func:`frequency_response` every response by it."""
    arr = np.ascontiguousarray(n, dtype=np.float64).reshape(-1)
    length = check_real("tyre_footprint", length)
    if not (math.isfinite(length) and length >= 0):
        raise param_error(
            "tyre_footprint",
            f"tyre_footprint = {length!r} is invalid: expected a finite number >= 0 m",
        )
    out = np.asarray(_native.footprint_gain(arr, length))
    return out.reshape(np.shape(n))


def batch_grid_dx(speed: float, dt: float, road: ISO8608Road) -> float:
    """Deprecated: the road grid no longer depends on speed or step; use
    :attr:`ISO8608Road.grid_dx`."""
    warnings.warn("batch_grid_dx is deprecated: use ISO8608Road.grid_dx (the grid is the "
                  "road's own)", DeprecationWarning, stacklevel=2)  # fmt: skip
    _positive("speed", speed)
    _positive("dt", dt)
    if not isinstance(road, ISO8608Road):
        raise param_error("road", f"road must be an ISO8608Road, got {type(road).__name__}")
    return road.grid_dx


def _coherency(road: ISO8608Road, n: np.ndarray, width: float) -> np.ndarray:
    """The engine's left/right coherency of ``road`` for tracks ``width`` m apart."""
    return np.asarray(_native.coherency(road._spec(width), np.ascontiguousarray(n, dtype=float)))


def _weighting(name: str, f: np.ndarray) -> np.ndarray:
    """|W(f)|^2 of an ISO 2631-1 weighting (the engine's exact analog response)."""
    re, im = _native.weighting_response(name, np.ascontiguousarray(f, dtype=float))
    return np.asarray(re) ** 2 + np.asarray(im) ** 2


_GL = {k: np.polynomial.legendre.leggauss(k) for k in (4, 8)}


def _breakpoints(lo: float, hi: float, lam: np.ndarray, delay_period: float) -> np.ndarray:
    """Segment ends for composite Gauss-Legendre over [lo, hi] (Hz).

    Log-spaced ends (ratio 1.02), at most delay_period/16 apart (the wheelbase delay makes
    the integrand oscillate with period v/L in f), and around every oscillatory mode of
    damped frequency f_d and half-width g = -Re(lambda)/2pi the ends f_d +- g 2^k,
    k = -3 .. until 2^k g passes f_d: each segment then spans a smooth part of the resonance
    however small g is.
    """
    pts = [np.geomspace(lo, hi, max(2, math.ceil(math.log(hi / lo) / math.log(1.02)) + 1))]
    pts.append(np.linspace(lo, hi, max(2, math.ceil(16 * (hi - lo) / delay_period) + 1)))
    for li in lam:
        if li.imag <= 0:
            continue
        fd, g = li.imag / (2 * np.pi), -li.real / (2 * np.pi)
        if not (lo < fd + 64 * g and fd - 64 * g < hi):
            continue
        k_max = max(2, math.ceil(math.log2(max(fd, 1e-300) / g)) + 1)
        offs = g * 2.0 ** np.arange(-3, k_max + 1)
        pts.append(np.concatenate([[fd], fd - offs, fd + offs]))
    x = np.concatenate(pts)
    x = np.unique(np.clip(x, lo, hi))
    keep = np.concatenate([[True], np.diff(x) > 1e-12 * hi])
    x = x[keep]
    x[-1] = hi
    return x


def _nodes(ends: np.ndarray, order: int) -> tuple[np.ndarray, np.ndarray]:
    t, w = _GL[order]
    mid = 0.5 * (ends[1:] + ends[:-1])
    half = 0.5 * np.diff(ends)
    return (mid[:, None] + half[:, None] * t[None]).ravel(), (half[:, None] * w[None]).ravel()


@dataclass(frozen=True)
class RandomResponse:
    """Exact stationary response to an ISO 8608 road (see :func:`random_response`).

    Attributes
    ----------
    rms : pandas.Series
        RMS of each output (its unit), unweighted.
    weighted : pandas.Series
        ISO 2631-1 weighted RMS: ``seat_aw`` (Wk, m/s^2), ``pitch_aw`` and ``roll_aw`` (We,
        rad/s^2) and ``vibration_total`` ``sqrt(seat_aw^2 + (0.4 pitch_aw)^2 + (0.63
        roll_aw)^2)``, for those whose acceleration is among the outputs.
    rel_error : pandas.Series
        Estimated relative quadrature error of every mean square (8- against 4-point
        Gauss-Legendre on the same segments; the 8-point value is reported).
    f : ndarray
        Quadrature nodes, Hz (sorted).
    weights : ndarray
        Quadrature weights, Hz: ``variance = sum(weights * psd)``.
    psd : pandas.DataFrame
        One-sided output PSDs at ``f`` (unit^2/Hz), unweighted.
    road_psd : ndarray
        One-sided temporal PSD of each track at ``f`` as the wheels see it, m^2/Hz (with the
        grid factor and the tyre footprint's ``sinc^2``).
    coherency : ndarray
        Left/right coherency at ``f``.
    damper_rates : dict
        The rate (N s/m) each damper curve of the car was replaced by, by field name
        (``damper_front``, ``damper_rear``; only the curves that are not straight lines):
        their small-signal or Gaussian-equivalent rates (``linearise``).
    linearise : str
        How the curves were linearised: ``"small_signal"`` or ``"gaussian"``.
    damper_mean_force : dict
        With ``linearise="gaussian"``: each curve's mean force ``E[Fd(v)]`` (N, per corner,
        the mean of the axle's two) at the fixed point, which the RMS values leave out (it
        shifts the mean position of an asymmetric damper's car). Empty otherwise.
    iterations : int
        Iterations the Gaussian fixed point took (0 otherwise).
    mean : pandas.Series or None
        With ``linearise="gaussian"``: the mean of each output (its unit), the loop's static
        response to the curves' mean forces (``damper_mean_force``, acting between body and
        wheel): an asymmetric damper stiffer in rebound pulls the body down (jacking down).
        ``rms`` is then the RMS about zero, ``sqrt(variance + mean^2)``, as ``damperx.batch``
        measures it; ``psd`` and ``weighted`` (accelerations, of mean 0) are the fluctuations.
        None otherwise (no mean).
    """

    rms: Any
    weighted: Any
    rel_error: Any
    f: np.ndarray
    weights: np.ndarray
    psd: Any
    road_psd: np.ndarray
    coherency: np.ndarray
    damper_rates: dict[str, float] = dataclasses.field(default_factory=dict)
    linearise: str = "small_signal"
    mean: Any = None
    damper_mean_force: dict[str, float] = dataclasses.field(default_factory=dict)
    iterations: int = 0

    def metrics(self) -> Any:
        """The results under ``damperx.batch`` metric names (``heave_rms``,
        ``travel_rms_fl``, ``seat_aw``, ...), to compare with ``batch(...).metrics``."""
        import pandas as pd

        out = {}
        for name, value in self.rms.items():
            head, _, corner = name.rpartition("_")
            if corner in CORNERS:
                out[f"{head}_rms_{corner}"] = value
            elif name != "seat_accel":
                out[f"{name}_rms"] = value
        out.update(self.weighted.to_dict())
        return pd.Series(out)


def random_response(
    car: Vehicle,
    controller: Controller,
    road: ISO8608Road,
    speed: float,
    outputs: Sequence[str] | None = None,
    f_max: float | None = None,
    grid_dx: float | None = None,
    seat: tuple[float, float] = DEFAULT_SEAT,
    interpolated: bool = True,
    linearise: str = "small_signal",
) -> RandomResponse:
    """Exact stationary RMS of each output on an ISO 8608 two-track road (no simulation).

    Each track has the temporal one-sided PSD ``G(f) = Gd(f/v) / v`` on
    ``[v n_min, v n_max]`` (times :func:`interpolation_gain` of the road grid, as
    ``damperx.batch`` drives it, unless ``interpolated=False``, and times
    ``footprint_gain(f/v, car.tyre_footprint)^2``, the road averaged over the tyre's contact
    length, which is exact); left and right have
    the cross-spectrum ``rho(f/v) G(f)`` (coherency 0, 1, or the isotropic
    ``2^(1-nu)/Gamma(nu) z^nu K_nu(z)``, ``z = 2 pi n B``, ``nu = w/2``, ``B`` the road's
    ``track_width`` or the car's ``track``); the rear wheels see the front delayed by
    ``L/v`` and the velocity inputs are ``j w`` times the heights. For an output with
    transfer ``(h_L, h_R)`` from the two tracks (:func:`frequency_response`), the PSD is
    ``G (|h_L|^2 + |h_R|^2 + 2 rho Re(h_L conj(h_R)))`` and its band integral the variance.

    Quadrature: composite 8-point Gauss-Legendre on segments that are log-spaced (ratio
    1.02), no wider than 1/16 of the delay's period v/L, and geometrically graded around
    every resonance down to 1/8 of its half-power half-width ``-Re(lambda)/2 pi``, so that
    the nearly undamped wheel hop of the paper's car (half-widths of ~1e-3 Hz) is resolved
    without a huge uniform grid. ``rel_error`` compares with the 4-point rule.

    Parameters
    ----------
    car : Vehicle
    controller : a damperx controller
        The closed loop must be asymptotically stable (the paper's car with ``Passive`` is
        not: it has no dampers).
    road : ISO8608Road
    speed : float
        m/s (> 0).
    outputs : sequence of str, optional
        Names from :data:`OUTPUT_NAMES`; all by default.
    f_max : float, optional
        Upper integration limit, Hz (the band ends at ``v n_max`` anyway).
    grid_dx : float, optional
        Spacing of the linearly interpolated road grid, m: the road PSD is multiplied by
        :func:`interpolation_gain` at it. Default: the road's own grid
        (:attr:`ISO8608Road.grid_dx`), which is what ``damperx.batch`` drives.
    interpolated : bool
        False: the continuous ISO 8608 spectrum, without the grid factor.
    seat : (float, float)
        Seat position for ``seat_accel`` and ``seat_aw``, m.
    linearise : {"small_signal", "gaussian"}
        How a damper curve (``car.damper_front``, ``damper_rear``) becomes one rate per axle
        (:attr:`RandomResponse.damper_rates` says which rates were used).
        ``"small_signal"`` (default): its slope at ``v = 0``; a curve that is not a straight
        line then warns (``LinearisationWarning``). ``"gaussian"``: its statistical
        (Gaussian-equivalent) linearisation ``c_eq = E[Fd'(v)]`` for a damper velocity
        ``v ~ N(0, sigma^2)`` (:meth:`damperx.Damper.gaussian_rate`), ``sigma`` the
        response's own RMS suspension velocity at that corner; an axle's rate is the mean of
        its two corners' ``c_eq``. Starting from the small-signal rates, rates and response
        are iterated to a fixed point, until no rate moves by more than
        :data:`GAUSSIAN_TOLERANCE` (1e-6) of itself, for at most
        :data:`GAUSSIAN_MAX_ITERATIONS` (50) iterations. The response is that of the linear car
        at the fixed point: the mean force an asymmetric curve adds
        (:meth:`~damperx.Damper.gaussian_mean_force`, reported in
        :attr:`RandomResponse.damper_mean_force`) shifts the car's mean position, which the
        RMS values here leave out.

    Returns
    -------
    RandomResponse

    Raises
    ------
    ParameterError
        Invalid inputs (``linearise`` not one of :data:`LINEARISE`), or a closed loop that
        is not asymptotically stable (parameter ``controller``): its stationary response does
        not exist.
    DamperxError
        ``linearise="gaussian"`` whose iteration did not converge (the message gives the last
        rates).
    """
    if linearise not in LINEARISE:
        raise param_error(
            "linearise",
            f"linearise = {linearise!r} is invalid: expected one of "
            f"{', '.join(map(repr, LINEARISE))}",
        )
    args = (road, speed, outputs, f_max, grid_dx, seat, interpolated)
    curves = car.nonlinear_dampers if isinstance(car, Vehicle) else {}
    if linearise == "small_signal" or not curves:
        if linearise == "small_signal":
            _warn_linearised(car, "; random_response(linearise='gaussian') uses the rate the "
                             "response's own damper velocities see")  # fmt: skip
        resp, _ = _random_response(car, controller, *args)
        rates = {name: d.small_signal_rate for name, d in curves.items()}
        return dataclasses.replace(resp, damper_rates=rates, linearise=linearise)
    return _gaussian_response(car, controller, curves, args)


def _gaussian_response(
    car: Vehicle, controller: Controller, curves: dict[str, Any], args: tuple[Any, ...]
) -> RandomResponse:
    """:func:`random_response` at the fixed point of the Gaussian-equivalent rates."""
    rates = {name: d.small_signal_rate for name, d in zip(DAMPER_FIELDS, car.damper_curves)}
    road, speed, _, f_max, grid_dx, seat, interpolated = args
    sigma = np.zeros(4)
    for iteration in range(1, GAUSSIAN_MAX_ITERATIONS + 1):
        lin = _with_rates(car, rates)
        _, sigma = _random_response(lin, controller, road, speed, ["heave"], f_max, grid_dx,
                                    seat, interpolated, damper_velocity=True,
                                    error_estimate=False)  # fmt: skip
        new = dict(rates)
        for name, d in curves.items():
            corners = sigma[:2] if name == "damper_front" else sigma[2:]
            new[name] = 0.5 * sum(d.gaussian_rate(float(sg)) for sg in corners)
        moved = max(abs(new[n] - rates[n]) / max(abs(new[n]), 1e-300) for n in curves)
        rates = new
        if moved <= GAUSSIAN_TOLERANCE:
            break
    else:
        shown = ", ".join(f"{n} {rates[n]:.6g} N s/m" for n in curves)
        raise DamperxError(
            f"random_response(linearise='gaussian') did not converge in "
            f"{GAUSSIAN_MAX_ITERATIONS} iterations (last rates {shown}, still moving by "
            f"{moved:.2e} of themselves): use linearise='small_signal' or damperx.batch"
        )
    lin = _with_rates(car, rates)
    resp, sigma = _random_response(lin, controller, *args, damper_velocity=True)
    # Each corner's mean damper force E[Fd(v_i)] acts between body and wheel like a constant
    # corner force -E[Fd] (positive pushing the body up): the loop's static response to it is
    # the mean of every output, which the RMS about zero (what damperx.batch reports) holds.
    curve_of = [car.damper_curves[0]] * 2 + [car.damper_curves[1]] * 2
    m = np.array([d.gaussian_mean_force(float(sg)) for d, sg in zip(curve_of, sigma)])
    mean = _static_mean(lin, controller, -m, seat).reindex(resp.rms.index)
    rms = np.sqrt(resp.rms**2 + mean**2)
    return dataclasses.replace(
        resp,
        rms=rms,
        mean=mean,
        damper_rates={n: rates[n] for n in curves},
        damper_mean_force={n: float(m[:2].mean() if n == "damper_front" else m[2:].mean())
                           for n in curves},  # fmt: skip
        linearise="gaussian",
        iterations=iteration,
    )


def _static_mean(car: Vehicle, controller: Controller, force: np.ndarray,
                 seat: tuple[float, float]) -> Any:
    """Every output's steady value (:data:`OUTPUT_NAMES`) under constant extra corner forces
    ``force`` (N, fl fr rl rr, acting between body and wheel, positive pushing the body up):
    ``x = -A^-1 Bu f`` of the closed loop and ``y = C x + Du f`` (``Du`` the accelerations'
    direct part, so they come out 0; the forces are not the actuator's)."""
    import pandas as pd

    p = _native.control_plant(car._to_native(), controller._to_native(), [])
    A, Bu = np.asarray(p["A"], float), np.asarray(p["Bu"], float)
    x = np.linalg.solve(A, -Bu @ force)
    out = _outputs(car, controller, seat)
    du = np.zeros((len(out.names), 4))
    for row, state in ((3, 1), (4, 3), (5, 5)):
        du[row] = Bu[state]
    du[6] = Bu[1] - seat[0] * Bu[3] + seat[1] * Bu[5]
    return pd.Series(out.C @ x + du @ force, index=list(out.names))


def _with_rates(car: Vehicle, rates: dict[str, float]) -> Vehicle:
    """``car`` with each damper curve replaced by the linear rate ``rates[field]``."""
    changes: dict[str, Any] = {}
    for name, rate_field in DAMPER_FIELDS.items():
        if getattr(car, name) is not None:
            changes[name] = None
            changes[rate_field] = rates[name]
    return car.replace(**changes)


def _random_response(
    car: Vehicle,
    controller: Controller,
    road: ISO8608Road,
    speed: float,
    outputs: Sequence[str] | None,
    f_max: float | None,
    grid_dx: float | None,
    seat: tuple[float, float],
    interpolated: bool,
    damper_velocity: bool = False,
    error_estimate: bool = True,
) -> tuple[RandomResponse, np.ndarray]:
    """:func:`random_response` of the linear model without the warning; with
    ``damper_velocity``, also the RMS suspension velocity of each corner (m/s). Without
    ``error_estimate`` the 4-point rule is skipped (``rel_error`` NaN): the Gaussian fixed
    point's iterations need only the values."""
    import pandas as pd

    if not isinstance(road, ISO8608Road):
        raise param_error("road", f"road must be an ISO8608Road, got {type(road).__name__}")
    full = _outputs(car, controller, seat)
    out = full.select(outputs)
    n_rates = 0
    if damper_velocity:  # d(zb_i - zu_i)/dt = dz + l_i dtheta + s_i dphi - dzu_i
        rows = np.zeros((4, out.A.shape[0]))
        lever = np.array([-car.a, -car.a, car.b, car.b])
        side = np.array([car.track / 2, -car.track / 2, car.track / 2, -car.track / 2])
        for i in range(4):
            rows[i, 1], rows[i, 3], rows[i, 5], rows[i, 7 + 2 * i] = 1.0, lever[i], side[i], -1.0
        n_rates = 4
        out = Outputs(out.names + tuple(f"damper_velocity_{c}" for c in CORNERS),
                      out.units + ("m/s",) * 4, np.vstack([out.C, rows]),
                      np.vstack([out.D, np.zeros((4, out.D.shape[1]))]), out.A, out.B)  # fmt: skip
    v = _positive("speed", speed)
    lo, hi = v * road.n_min, v * road.n_max
    if f_max is not None:
        f_max = _positive("f_max", f_max)
        if f_max <= lo:
            raise param_error(
                "f_max",
                f"f_max = {f_max} is invalid: expected > v n_min = {lo:g} Hz",
            )
        hi = min(hi, f_max)
    if grid_dx is not None:
        dx: float | None = _positive("grid_dx", grid_dx)
    else:
        dx = road.grid_dx if interpolated else None
    lam = np.linalg.eigvals(out.A)
    if np.any(lam.real >= -1e-9 * np.maximum(1.0, np.abs(lam))):
        worst = lam[np.argmax(lam.real)]
        raise param_error(
            "controller",
            f"the closed loop is not asymptotically stable (eigenvalue {worst:.4g} rad/s): "
            "there is no stationary response; add dampers (csf, csr, damper_front, "
            "damper_rear, ct) or control",
        )
    width = road.track_width if road.track_width is not None else car.track
    ends = _breakpoints(lo, hi, lam, v / car.wheelbase)

    # weighted channels, when their base output is present
    wchan = [
        (name, base, wname)
        for name, base, wname in (
            ("seat_aw", "seat_accel", "Wk"),
            ("pitch_aw", "pitch_accel", "We"),
            ("roll_aw", "roll_accel", "We"),
        )
        if base in out.names
    ]

    def mean_squares(order: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                          np.ndarray, np.ndarray]:
        f, wq = _nodes(ends, order)
        n = f / v
        G = road_gd_n0(road) * (n / ISO8608_N0) ** (-road.waviness) / v
        if dx is not None:
            G = G * interpolation_gain(n, dx)
        if car.tyre_footprint != 0.0:
            G = G * footprint_gain(n, car.tyre_footprint) ** 2
        rho = _coherency(road, n, width)
        h = _track_transfer(out, f, v, car.wheelbase)
        hl, hr = h[:, :, 0], h[:, :, 1]
        S = G[:, None] * (
            np.abs(hl) ** 2 + np.abs(hr) ** 2 + 2 * rho[:, None] * np.real(hl * np.conj(hr))
        )
        ms = wq @ S
        wms = np.array(
            [wq @ (S[:, out.names.index(base)] * _weighting(wn, f)) for _, base, wn in wchan]
        )
        return ms, wms, f, wq, S, np.stack([G, rho])

    ms8, wms8, f, wq, S, (G, rho) = mean_squares(8)
    ms4, wms4 = (mean_squares(4)[:2] if error_estimate
                 else (np.full_like(ms8, np.nan), np.full_like(wms8, np.nan)))  # fmt: skip
    keep = len(out.names) - n_rates
    sigma = np.sqrt(ms8[keep:])
    ms8, ms4, S = ms8[:keep], ms4[:keep], S[:, :keep]
    out = Outputs(out.names[:keep], out.units[:keep], out.C[:keep], out.D[:keep], out.A, out.B)
    order = np.argsort(f, kind="stable")

    def rel(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return np.abs(a - b) / np.maximum(np.abs(a), 1e-300)

    rms = pd.Series(np.sqrt(ms8), index=list(out.names))
    wnames = [c[0] for c in wchan]
    weighted = pd.Series(np.sqrt(wms8), index=wnames, dtype=float)
    err = pd.Series(
        np.concatenate([rel(ms8, ms4), rel(wms8, wms4)]), index=list(out.names) + wnames
    )
    if len(wchan) == 3:
        weighted["vibration_total"] = math.sqrt(
            wms8[0] + (K_PITCH**2) * wms8[1] + (K_ROLL**2) * wms8[2]
        )
    psd = pd.DataFrame(S[order], index=pd.Index(f[order], name="f_hz"), columns=list(out.names))
    resp = RandomResponse(rms, weighted, err, f[order], wq[order], psd, G[order], rho[order])
    return resp, sigma


def road_gd_n0(road: ISO8608Road) -> float:
    """Class geometric mean ``Gd(n0)`` of an ISO 8608 road, m^3 (A: 16e-6, x4 per class)."""
    if road.road_class not in ISO8608_CLASSES:
        raise param_error("road_class", f"road_class = {road.road_class!r}: expected A-H")
    return ISO8608_CLASSES[road.road_class]


# --------------------------------------------------------------------------------------------
# Plots
# --------------------------------------------------------------------------------------------


def plot_frequency_response(
    car: Vehicle,
    controllers: Any = None,
    speed: float = 20.0,
    outputs: Sequence[str] = ("heave", "pitch", "roll", "seat_accel"),
    excitation: Any = "symmetric",
    f: Any = None,
    phase: bool = False,
    seat: tuple[float, float] = DEFAULT_SEAT,
) -> Any:
    """Magnitude (and optionally phase) of :func:`frequency_response` for several controllers.

    Parameters
    ----------
    car : Vehicle
    controllers : dict of str to controller, or sequence of controllers, optional
        Default: Passive, PD and LMFC with the paper's gains.
    speed : float
        m/s.
    outputs : sequence of str
        One panel per output.
    excitation : str or (complex, complex)
        As for :func:`frequency_response`.
    f : array_like, optional
        Frequencies, Hz; 2000 log-spaced points from 0.1 to 30 Hz by default.
    phase : bool
        Add a phase row.
    seat : (float, float)
        Seat position, m.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure

    if controllers is None:
        controllers = {"Passive": Passive(), "PD": PD(), "LMFC": LMFC()}
    elif not isinstance(controllers, dict):
        controllers = {type(c).__name__: c for c in controllers}
    if isinstance(outputs, str):
        outputs = [outputs]
    fr = np.geomspace(0.1, 30.0, 2000) if f is None else _frequencies(f)
    rows = 2 if phase else 1
    fig = Figure(figsize=(4.0 * len(outputs), 3.2 * rows), layout="constrained")
    axes = fig.subplots(rows, len(outputs), squeeze=False, sharex=True)
    units = dict(zip(OUTPUT_NAMES, _UNITS))
    _warn_linearised(car)
    for label, ctrl in controllers.items():
        resp = _frequency_response(car, ctrl, fr, speed, excitation, list(outputs), seat)
        for j, name in enumerate(outputs):
            axes[0, j].loglog(fr, np.abs(resp[name].to_numpy()), label=label)
            if phase:
                axes[1, j].semilogx(fr, np.degrees(np.unwrap(np.angle(resp[name].to_numpy()))))
    for j, name in enumerate(outputs):
        axes[0, j].set_title(name)
        axes[0, j].set_ylabel(f"|H| ({units[name]}/m)")
        axes[0, j].grid(True, which="both", alpha=0.3)
        axes[-1, j].set_xlabel("f (Hz)")
        if phase:
            axes[1, j].set_ylabel("phase (deg)")
            axes[1, j].grid(True, which="both", alpha=0.3)
    axes[0, 0].legend()
    fig.suptitle(
        f"{excitation if isinstance(excitation, str) else 'two-track'} road, {speed:g} m/s"
    )
    return fig


# --------------------------------------------------------------------------------------------
# python-control
# --------------------------------------------------------------------------------------------

#: Input names of :func:`to_control`'s plant: the extra corner forces, then the road inputs.
CONTROL_INPUT_NAMES = tuple(f"force_{c}" for c in CORNERS) + tuple(INPUT_NAMES[:8])


def _state_labels(controller: Any, n: int) -> list[str]:
    names = list(_native.STATE_NAMES)
    if isinstance(controller, LMFC):
        names += [f"xm_{m}" for m in ("heave", "pitch", "roll")]
    names += [f"xc{k}" for k in range(n - len(names))]
    return names


def to_control(
    car: Vehicle,
    controller: Controller | None = None,
    measurements: Sequence[str] | None = None,
    seat: tuple[float, float] = (0.2, 0.37),
) -> Any:
    """damperx's exact linear model as a python-control ``StateSpace``, for designing with
    python-control's tools (``lqr``, ``lqe``, ``h2syn``, ``hinfsyn``) on the engine's model.

    The system is the car closed by ``controller`` (open loop when None: the passive car)
    with four extra corner forces as inputs, so a design on it adds to ``controller``.

    Inputs (:data:`CONTROL_INPUT_NAMES`): ``force_fl .. force_rr`` (N, added to the actuator
    command; positive pushes the body up) and the road inputs ``zr_fl .. zr_rr`` (m) and
    ``dzr_fl .. dzr_rr`` (m/s) under each corner, independent here: the rear corners see the
    front road ``L / v`` later, a delay returned separately by :func:`wheelbase_delay` (as a
    number or a Pade approximation to put in front of the road inputs).

    Outputs: the ``measurements`` (names of :data:`damperx.LTI_MEASUREMENTS`, all by default;
    noise-free), then those of :data:`OUTPUT_NAMES` not already among them (the metrics'
    signals: body motion and accelerations, ``seat_accel``, ``travel_*``, ``tyre_load_*``,
    actuator ``force_*``). A design that reads outputs named as measurements can be brought
    back with :meth:`damperx.LTIController.from_control` and run in the engine. The actuator
    is ideal (an actuator lag is not part of the exported model).

    States: the 14 plant states (``damperx.STATE_NAMES``), then LMFC's ``xm_*`` or an LTI
    controller's ``xc0 ..``.

    Raises
    ------
    ImportError
        When python-control is not installed (``pip install 'damperx[control]'``).
    """
    _require_control()
    import control

    ctrl = Passive() if controller is None else controller
    _check_pair(car, ctrl)
    _warn_linearised(car)
    known = [m for m, _ in LTI_MEASUREMENTS]
    if measurements is None:
        meas = known
    else:
        meas = [measurements] if isinstance(measurements, str) else list(measurements)
    p = _native.control_plant(car._to_native(), ctrl._to_native(), [str(m) for m in meas])
    out = _outputs(car, ctrl, seat)
    A = np.asarray(p["A"], float)
    n = A.shape[0]
    Bu, Bw = np.asarray(p["Bu"], float), np.asarray(p["B"], float)[:, :8]
    B = np.hstack([Bu, Bw])
    rows_c, rows_d, names = [np.asarray(p["C"])], [np.hstack([p["Du"], p["D"][:, :8]])], list(meas)
    # The metric signals: u moves the accelerations through dx/du (rows 1, 3, 5 of Bu) and
    # is part of the actuator force itself.
    extra = [k for k, name in enumerate(out.names) if name not in names]
    du = np.zeros((len(out.names), 4))
    for row, state in ((3, 1), (4, 3), (5, 5)):
        du[row] = Bu[state]
    sx, sy = check_real("seat x", seat[0]), check_real("seat y", seat[1])
    du[6] = Bu[1] - sx * Bu[3] + sy * Bu[5]
    du[15:19] = np.eye(4)
    rows_c.append(out.C[extra])
    rows_d.append(np.hstack([du[extra], out.D[extra][:, :8]]))
    names += [out.names[k] for k in extra]
    C, D = np.vstack(rows_c), np.vstack(rows_d)
    return control.ss(
        A, B, C, D,
        inputs=list(CONTROL_INPUT_NAMES), outputs=names, states=_state_labels(ctrl, n),
        name=f"damperx_car_{type(ctrl).__name__}",
    )  # fmt: skip


def wheelbase_delay(car: Vehicle, speed: float, pade_order: int | None = None) -> Any:
    """The time by which the rear wheels follow the front ones, ``tau = L / v`` (s), or, with
    ``pade_order``, the road-input map with that delay as a Pade approximation.

    With ``pade_order = N``: a python-control ``StateSpace`` from the two tracks under the
    front axle (inputs ``road_front_left``, ``road_front_right`` and their ``_rate``) to the
    eight corner road inputs of :func:`to_control` (outputs ``zr_fl .. dzr_rr``): the front
    corners get the tracks directly, the rear ones through the order-N Pade approximant of
    ``exp(-s tau)`` (heights and rates alike, so no derivative of it is needed). Its phase
    error stays below ~1e-3 rad up to ``omega tau ~ N``. ``control.series`` it in front
    of the plant's road inputs to design with the delay.

    Raises
    ------
    ImportError
        With ``pade_order`` when python-control is not installed.
    """
    v = _positive("speed", speed)
    tau = car.wheelbase / v
    if pade_order is None:
        return tau
    order = int(pade_order)
    if order != pade_order or order < 1:
        raise param_error("pade_order", f"pade_order = {pade_order!r}: expected an integer >= 1")
    _require_control()
    import control

    num, den = control.pade(tau, order)
    delay = control.ss(control.tf(num, den))
    # One delay per track channel (left, right, left rate, right rate).
    blocks = control.append(*([delay] * 4))
    A = blocks.A
    B = blocks.B
    C = np.zeros((8, A.shape[0]))
    D = np.zeros((8, 4))
    # outputs zr_fl zr_fr zr_rl zr_rr dzr_fl dzr_fr dzr_rl dzr_rr
    D[0, 0] = D[1, 1] = D[4, 2] = D[5, 3] = 1.0
    for out_row, ch in ((2, 0), (3, 1), (6, 2), (7, 3)):
        C[out_row] = blocks.C[ch]
        D[out_row] = blocks.D[ch]
    return control.ss(
        A, B, C, D,
        inputs=["road_front_left", "road_front_right", "road_front_left_rate",
                "road_front_right_rate"],
        outputs=list(INPUT_NAMES[:8]), name=f"wheelbase_delay_pade{order}",
    )  # fmt: skip
