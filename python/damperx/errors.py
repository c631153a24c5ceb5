"""The damperx exception hierarchy.

Every error the engine reports arrives as one of these. Errors about inputs are also
``ValueError`` so generic code can catch them; each carries ``parameter``, the name of the
offending input (or ``None``).
"""

from __future__ import annotations

import importlib
import numbers
from typing import Any

__all__ = [
    "DamperxError",
    "ParameterError",
    "UnstableDesignError",
    "StepSizeError",
    "TooLargeError",
    "DivergenceError",
    "NonStationaryWarning",
    "ModelValidityWarning",
    "LinearisationWarning",
    "DatumWarning",
    "MissingDependencyError",
]


class DamperxError(Exception):
    """Base class of every damperx error."""

    parameter: str | None = None


class ParameterError(DamperxError, ValueError):
    """An input outside its allowed range, of the wrong shape, or inconsistent with another."""


class UnstableDesignError(ParameterError):
    """A design that cannot be run because it is unstable, refused before any step.

    Either LMFC gains whose reference-model error dynamics are not Hurwitz (``parameter`` is
    ``"km"``), or a closed loop (plant, controller, actuator lag) with an eigenvalue of
    positive real part (``parameter`` is ``"controller"``); the latter also carries ``mode``,
    the name of the growing mode in the vocabulary of :func:`damperx.linear.modes` ("heave",
    "pitch", "roll", "wheel hop (fl)", "wheel hop (warp)", "wheel hop (front axle, in phase)",
    "reference model (heave)", "actuator lag" ...), and ``eigenvalue``, its eigenvalue
    (complex, rad/s, the one with Im >= 0 of a conjugate pair). Eigenvalues on the imaginary
    axis (the paper's undamped passive car) are not refused: a mode counts as growing when
    ``Re > damperx.STABILITY_TOLERANCE * max |eigenvalue|``.
    """

    mode: str | None = None
    eigenvalue: complex | None = None


class StepSizeError(ParameterError):
    """A time step outside RK4's stability region for the fastest closed-loop mode."""


class TooLargeError(ParameterError):
    """What was asked for (a run's traces, a batch's rows) would not fit in memory."""


class DivergenceError(DamperxError, ArithmeticError):
    """The simulated state left every plausible bound or became non-finite."""


class NonStationaryWarning(UserWarning):
    """Random-road statistics that may still hold a start-up transient: the slowest
    closed-loop mode decays too slowly for the warm-up and window (the message names the mode,
    its time constant and the window)."""


class ModelValidityWarning(UserWarning):
    """A result computed outside the model's range of validity (e.g. a linear tyre that
    pulls the wheel onto the road): the numbers are those of the model, not of a car."""


class LinearisationWarning(UserWarning):
    """A linear analysis (``damperx.linear``) of a car with a damper curve that is not a
    straight line: the curve was replaced by one rate, which the message names with its value
    (the small-signal slope at ``v = 0``), so the result describes the car only for damper
    velocities small enough to stay on the curve's middle segments."""


class DatumWarning(UserWarning):
    """Road heights kept on a datum far from the road (``ProfileRoad(datum="none")`` of
    surveyed elevations): every state is a deviation from the car's equilibrium on a road of
    height 0, so body heave, its metrics and a controller that feeds back body position see
    the offset as if the car stood that far above its equilibrium."""


class MissingDependencyError(DamperxError, ImportError):
    """A feature needs an optional dependency that is not installed; the message names the
    pip extra that brings it (``pip install 'damperx[xarray]'``)."""


def require(module: str, extra: str, what: str) -> Any:
    """``module`` imported, or :class:`MissingDependencyError` naming the extra to install."""
    try:
        return importlib.import_module(module)
    except ImportError:
        raise MissingDependencyError(
            f"{what} needs {module}, an optional dependency: pip install 'damperx[{extra}]'"
        ) from None


def param_error(
    name: str, msg: str, cls: type[ParameterError] = ParameterError, *, keyed: bool = False
) -> ParameterError:
    """The one way damperx builds an input error: a ``cls`` (a :class:`ParameterError`) with
    message ``msg`` (``"name: msg"`` when ``keyed``, as a study's ``section.key`` errors read)
    whose ``parameter`` names the input ``name``."""
    err = cls(f"{name}: {msg}" if keyed else msg)
    err.parameter = name
    return err


def check_int(name: str, value: Any, lo: int, hi: int | None = None) -> int:
    """``value`` as an int, at least ``lo`` (and below ``hi`` when given), refusing bools,
    floats and other non-integers by name."""
    if (isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < lo
            or (hi is not None and value >= hi)):  # fmt: skip
        want = f">= {lo}" if hi is None else f"in [{lo}, {hi})"
        raise param_error(name, f"{name} = {value!r} is invalid: expected an integer {want}")
    return int(value)


def check_real(name: str, value: object) -> float:
    """``value`` as a float, refusing bools, strings and other non-numbers by name."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise param_error(name, f"{name} = {value!r} is invalid: expected a real number")
    return float(value)
