"""Damper curves: a passive damper's force as a piecewise-linear function of its velocity.

:class:`Damper` is a table of points ``(velocity[k], force[k])``, m/s and N, joined by
straight segments and extrapolated past its two ends along its first and last segments; at
most 16 segments (17 points). It is the curve ``Fd(v)`` of MODEL.md's "Real suspension
hardware": ``velocity`` is the extension rate ``v_i = dd_i/dt`` of the travel
``d_i = zb_i - zu_i``, positive in rebound (the suspension extending), and ``force`` is the
damper's resisting force, of the same sign as the velocity, so it enters the suspension force
on the body as ``F_i = -k_i d_i - Fd(v_i) + ...`` where a linear damper has ``c v_i``.

A table is accepted only when it can never put energy into the car: velocities strictly
increasing, forces non-decreasing (every slope, the extrapolated ones too, >= 0) and the
curve through ``(0, 0)``; then ``Fd(v) v >= 0`` for every ``v``. The engine validates it and
evaluates it (the SIMD kernel, branch-free), and computes its linearisations: this module only
holds the table and shapes the calls.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from . import _native
from .checks import NativeHandle
from .errors import check_real, param_error

__all__ = ["Damper"]


def _floats(name: str, values: Any) -> tuple[float, ...]:
    """``values`` as a tuple of floats, refusing anything but a flat sequence of numbers."""
    try:
        arr = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError):
        arr = None
    if isinstance(values, (str, bytes)) or arr is None or arr.ndim != 1:
        raise param_error(name, f"{name} = {values!r} is invalid: expected a sequence of numbers")
    return tuple(float(v) for v in arr)


@dataclass(frozen=True)
class Damper(NativeHandle):
    """A piecewise-linear damper curve ``Fd(v)``, validated by the engine when made.

    Parameters
    ----------
    velocity : sequence of float
        The table's velocities, m/s, strictly increasing: the extension rate of the
        suspension travel ``d = zb - zu``, positive in rebound (extension), negative in
        compression. 2 to 17 points (1 to 16 segments).
    force : sequence of float
        The damper's resisting force at each velocity, N, non-decreasing, of the sign of the
        velocity, and 0 at ``v = 0`` (the curve passes through ``(0, 0)``, between two points
        or at one).

    Past the first and last points the curve continues along its first and last segments
    (linear extrapolation), so a two-point table ``(0, 0), (1, c)`` is the linear damper
    ``c v`` for every ``v``.

    Raises
    ------
    ParameterError
        Naming ``velocity`` or ``force`` and the offending point: a table that is not
        monotone non-decreasing through ``(0, 0)`` (it would put energy into the car),
        velocities not strictly increasing, non-finite values, lengths that differ, or more
        than 16 segments.

    Examples
    --------
    >>> d = Damper.bilinear(1000.0, 3000.0, knee_velocity=0.2, c_rebound_high=1200.0)
    >>> float(d.force_at(0.3))  # 3000 * 0.2 + 1200 * 0.1
    720.0
    """

    velocity: tuple[float, ...]
    force: tuple[float, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "velocity", _floats("velocity", self.velocity))
        object.__setattr__(self, "force", _floats("force", self.force))
        self._to_native()

    def _build_native(self) -> Any:
        return _native.Damper(list(self.velocity), list(self.force))

    @classmethod
    def _of(cls, native: Any) -> Damper:
        return cls(tuple(native.velocity), tuple(native.force))

    @classmethod
    def linear(cls, c: float) -> Damper:
        """The linear damper ``Fd(v) = c v``, ``c`` in N s/m (>= 0): the table
        ``(0, 0), (1, c)``. On a car it runs bit-identically to ``csf``/``csr = c``."""
        return cls._of(_native.Damper.linear(check_real("c", c)))

    @classmethod
    def bilinear(
        cls,
        c_compression: float,
        c_rebound: float,
        knee_velocity: float | None = None,
        c_compression_high: float | None = None,
        c_rebound_high: float | None = None,
    ) -> Damper:
        """The usual asymmetric damper, rates in N s/m (>= 0), velocities in m/s.

        Slope ``c_compression`` for ``v < 0`` and ``c_rebound`` for ``v > 0``; with a
        ``knee_velocity`` (> 0, a blow-off valve), past ``|v| = knee_velocity`` the slopes
        ``c_compression_high`` and ``c_rebound_high`` (each defaulting to its low-speed rate).
        Without a knee the table is ``(-1, -c_compression), (0, 0), (1, c_rebound)``; with
        one it has points at ``0, +-knee_velocity, +-2 knee_velocity``. A high-speed rate
        without a knee is refused (``ParameterError`` naming it)."""
        opt = {
            k: None if v is None else check_real(k, v)
            for k, v in (("knee_velocity", knee_velocity),
                         ("c_compression_high", c_compression_high),
                         ("c_rebound_high", c_rebound_high))
        }  # fmt: skip
        low = check_real("c_compression", c_compression), check_real("c_rebound", c_rebound)
        return cls._of(_native.Damper.bilinear(*low, **opt))

    def force_at(self, v: Any) -> Any:
        """``Fd(v)``, N, at velocities ``v`` (m/s, a number or an array of any shape)."""
        arr = np.asarray(v, dtype=np.float64)
        out = np.asarray(self._to_native().force_at(np.ascontiguousarray(arr.reshape(-1))))
        return out.reshape(arr.shape) if arr.ndim else float(out[0])

    @property
    def is_linear(self) -> bool:
        """Whether the curve is one straight line through zero (one rate both ways): then
        linear analysis holds it exactly and does not warn."""
        return bool(self._to_native().is_linear())

    @property
    def small_signal_rate(self) -> float:
        """The slope at ``v = 0``, N s/m (the mean of the two sides where rebound and
        compression differ there): the rate ``damperx.linear`` uses by default."""
        return float(self._to_native().small_signal_rate())

    @property
    def max_slope(self) -> float:
        """The steepest slope anywhere on the curve (extrapolation included), N s/m: the
        rate the step check (RK4 at ``dt``) also tries."""
        return float(self._to_native().max_slope())

    def bilinear_parameters(self) -> dict[str, float] | None:
        """The :meth:`bilinear` parameters that give this curve (``knee_velocity`` and the
        high-speed rates only when it has a knee), or None when it is not of that shape (at
        most one knee each side of zero, at the same ``|v|``). Read off the engine's hinge
        form, so equal to the given ones up to rounding."""
        rebound, compression, above, below = self._to_native().hinges()
        out = {"c_compression": float(compression), "c_rebound": float(rebound)}
        if len(above) > 1 or len(below) > 1:
            return None
        knees = {abs(b) for b, _ in (*above, *below)}
        if len(knees) > 1:
            return None
        if knees:
            out["knee_velocity"] = float(knees.pop())
            out["c_compression_high"] = float(compression + (below[0][1] if below else 0.0))
            out["c_rebound_high"] = float(rebound + (above[0][1] if above else 0.0))
        return out

    def gaussian_rate(self, sigma: float) -> float:
        """The Gaussian-equivalent (statistical) rate ``E[Fd'(v)]``, N s/m, for a velocity
        ``v ~ N(0, sigma^2)``, ``sigma`` in m/s (>= 0; 0 gives :attr:`small_signal_rate`):
        ``sum_k slope_k P(v in segment k)``. For a Gaussian ``v`` it is also the rate that
        minimises ``E[(Fd(v) - E[Fd] - c v)^2]``."""
        return float(self._to_native().gaussian_rate(check_real("sigma", sigma)))

    def gaussian_mean_force(self, sigma: float) -> float:
        """The mean force ``E[Fd(v)]``, N, for ``v ~ N(0, sigma^2)`` (m/s): 0 for a curve odd
        about zero, > 0 (a net pull of the body down) where rebound is the stiffer side."""
        return float(self._to_native().gaussian_mean_force(check_real("sigma", sigma)))
