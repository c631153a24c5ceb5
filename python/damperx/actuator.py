"""Real actuators and sensors (optional; the paper's ideal actuator and exact measurements by
default)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from . import _native
from .errors import check_real

__all__ = ["Actuator", "SemiActiveDamper", "SensorNoise", "ACTUATORS"]


@dataclass(frozen=True)
class Actuator:
    """Actuator limits, the same at the four corners.

    Parameters
    ----------
    saturation : float, optional
        Largest force magnitude each actuator delivers, N (e.g. 1050 N, the "reduced comfort
        boundary" the paper cites, or 2000 N). None: unlimited.
    bandwidth : float, optional
        -3 dB bandwidth of a first-order force lag, Hz. None: the force follows the command
        instantly. Adds four states.
    rate_limit : float, optional
        Largest rate of change of force, N/s, applied to the lagged force (needs ``bandwidth``).

    Batches report, per corner, the fraction of time at the saturation limit, the longest
    saturated stretch (s) and the number of saturation events.
    """

    saturation: float | None = None
    bandwidth: float | None = None
    rate_limit: float | None = None

    def __post_init__(self) -> None:
        for name in ("saturation", "bandwidth", "rate_limit"):
            v = getattr(self, name)
            if v is not None:
                object.__setattr__(self, name, check_real(name, v))
        _native.check_actuator(self._spec())

    def _spec(self) -> dict[str, Any]:
        return {
            "saturation": self.saturation,
            "bandwidth": self.bandwidth,
            "rate_limit": self.rate_limit,
        }


@dataclass(frozen=True)
class SemiActiveDamper:
    """A semi-active (continuously variable: CDC valve, MR fluid) damper at each corner, passed
    as ``actuator=`` in place of :class:`Actuator`.

    It can only resist the motion: its force is ``f_i = -c v_i`` with ``c_min <= c <= c_max``
    and ``v_i`` the extension rate of the travel ``d_i = zb_i - zu_i``, so it lies in the band
    between ``-c_min v_i`` and ``-c_max v_i``. Every controller's force demand (PD, LMFC,
    skyhook, groundhook, hybrid, LQR, ``LTIController``) becomes the achievable force nearest
    to it: the "clipped" law. With a ``response_time`` tau, the damping coefficient follows its
    command (the coefficient whose force is nearest the demand) through a first-order lag,
    ``dc/dt = (c* - c) / tau``, starting at ``c_min``. The car's passive dampers (``csf``,
    ``damper_front``, ...) act in parallel with it.

    Batches report the force actually realised (``force_*``, ``power_*``), the power the
    corner's dampers dissipate (``damper_power_*``, W) and the share of samples whose demand
    lay outside the achievable band (``clip_fraction_*``). The loop is not linear:
    ``damperx.linear`` describes the car without it, and a stationary start begins from the
    stationary state of the car with the valve held at ``c_min`` and no control (the
    dissipation the damper always gives; a controller's own states start at 0), which the
    warning on stationarity names.

    Parameters
    ----------
    c_min, c_max : float
        Softest and hardest damping coefficient, N s/m (0 <= c_min <= c_max, c_max > 0).
    response_time : float
        Time constant of the coefficient's first-order lag, s (>= 0; 0: instant). Real valves
        answer in 10-20 ms.
    """

    c_min: float = 300.0
    c_max: float = 4000.0
    response_time: float = 0.0

    def __post_init__(self) -> None:
        for name in ("c_min", "c_max", "response_time"):
            object.__setattr__(self, name, check_real(name, getattr(self, name)))
        _native.check_actuator(self._spec())

    def _spec(self) -> dict[str, Any]:
        return {
            "saturation": None,
            "bandwidth": None,
            "rate_limit": None,
            "semi_active": {
                "c_min": self.c_min,
                "c_max": self.c_max,
                "response_time": self.response_time,
            },
        }


#: What ``actuator=`` takes.
ACTUATORS = (Actuator, SemiActiveDamper)


@dataclass(frozen=True)
class SensorNoise:
    """Band-limited measurement noise on the body states the controller reads.

    Each channel is a stationary Gaussian process with the given RMS and the one-sided PSD of
    white noise through a second-order Butterworth low-pass of cut-off ``bandwidth`` f_b::

        G(f) = G0 / (1 + (f / f_b)**4),   G0 = 2 sqrt(2) rms**2 / (pi f_b)

    flat up to f_b and falling at 40 dB/decade beyond (the variance ``rms**2`` is spread over
    the equivalent noise bandwidth ``pi f_b / (2 sqrt 2)`` = 1.11 f_b); its autocorrelation is
    ``rms**2 exp(-w|tau|/sqrt2) (cos(w tau/sqrt2) + sin(w|tau|/sqrt2))``, ``w = 2 pi f_b``.
    None of this depends on ``dt``: the process is sampled exactly at every step (started in
    its stationary state) and is linear between samples for RK4's middle stages, so results
    converge as ``dt`` shrinks. The step must resolve the band, ``dt <= 1 / (8 f_b)``
    (``damperx.MIN_STEPS_PER_PERIOD`` = 8); a coarser step is a ``ParameterError`` naming
    ``dt``. Each run draws from a ChaCha8 stream of its own (``noise_seed`` of
    :func:`simulate`; in a batch, road i's stream of the batch seed), so results are
    reproducible for any thread count or lane width. Wheel states are measured without noise.

    Parameters
    ----------
    heave, pitch, roll : float
        RMS, m, rad, rad (>= 0).
    heave_rate, pitch_rate, roll_rate : float
        RMS, m/s, rad/s, rad/s (>= 0).
    bandwidth : float
        Cut-off f_b of every channel, Hz (> 0); default ``damperx.DEFAULT_NOISE_BANDWIDTH``
        = 50 Hz, above the wheel hop and every body mode, resolved by steps up to 2.5 ms.
    """

    heave: float = 0.0
    heave_rate: float = 0.0
    pitch: float = 0.0
    pitch_rate: float = 0.0
    roll: float = 0.0
    roll_rate: float = 0.0
    bandwidth: float = _native.DEFAULT_NOISE_BANDWIDTH

    def __post_init__(self) -> None:
        for name in ("heave", "heave_rate", "pitch", "pitch_rate", "roll", "roll_rate",
                     "bandwidth"):  # fmt: skip
            object.__setattr__(self, name, check_real(name, getattr(self, name)))
        _native.check_sensor_noise(self._spec())

    def _std(self) -> list[float]:
        return [self.heave, self.heave_rate, self.pitch, self.pitch_rate, self.roll, self.roll_rate]

    def _spec(self, seed: int = 0) -> dict[str, Any]:
        return {"std": self._std(), "bandwidth": self.bandwidth, "seed": seed}

    def psd(self, f: Any) -> Any:
        """One-sided PSD ``G(f)`` of each channel at ``f`` Hz: array of shape ``(..., 6)`` in
        the order heave, heave_rate, pitch, pitch_rate, roll, roll_rate (unit^2/Hz)."""
        f = np.asarray(f, dtype=float)[..., None]
        rms = np.asarray(self._std())
        g0 = 2 * np.sqrt(2) * rms**2 / (np.pi * self.bandwidth)
        return g0 / (1 + (f / self.bandwidth) ** 4)


