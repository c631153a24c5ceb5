"""Full-car parameters (the paper's Table 1 by default), with the physical limits of
MODEL.md's "Where the linear model stops being true": a unilateral tyre and a travel limit
with bump stops (both off by default, as in the paper)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from . import _native
from .checks import NativeHandle
from .errors import check_real, param_error
from .facts import TYRE_MODELS

__all__ = ["Vehicle", "TYRE_MODELS", "DEFAULT_BUMP_STOP_STIFFNESS"]

#: Default bump-stop stiffness, N/m: ten times the paper's rear spring, far stiffer than the
#: spring but softer than the tyre (see ``Vehicle``).
DEFAULT_BUMP_STOP_STIFFNESS: float = float(_native.DEFAULT_BUMP_STOP_STIFFNESS)


@dataclass(frozen=True)
class Vehicle(NativeHandle):
    """Parameters of the 7-DOF full car, SI units; immutable (use :meth:`replace`).

    Parameters
    ----------
    ms : float
        Sprung (body) mass, kg.
    mu : float
        Unsprung mass per corner, kg.
    ksf, ksr : float
        Front and rear suspension spring stiffness per corner, N/m.
    kt : float
        Tyre vertical stiffness, N/m.
    ixx, iyy : float
        Roll and pitch moments of inertia, kg m^2.
    a, b : float
        Distance from the centre of gravity to the front and rear axle, m.
    track : float
        Track width, m.
    csf, csr : float
        Optional passive damper rate, front and rear, N s/m (0 in the paper).
    ct : float
        Optional tyre damping, N s/m (0 in the paper).
    tyre : {"linear", "unilateral"}
        ``"linear"`` (the paper): the tyre is a spring that pulls as readily as it pushes, so
        a run in which the total tyre force (static wheel load plus dynamic) turns negative is
        outside the model's validity (batches and runs then warn, ``ModelValidityWarning``).
        ``"unilateral"``: the total force is clipped at 0, the wheel leaves the road and lands
        again.
    travel_limit : float or None
        Suspension travel allowed each way from static, m (``None``: unlimited, the paper).
    bump_stop_stiffness : float
        N/m, default ``DEFAULT_BUMP_STOP_STIFFNESS`` = 170000 (ten times the rear spring: the
        whole static corner load compresses it 2.4 cm, and on the stops the wheel mode,
        ~12.7 Hz, stays well inside RK4's range at dt = 1 ms). Past the limit the stop adds
        ``-k_bs (d - travel_limit)`` (``-k_bs (d + travel_limit)`` in compression) to the
        suspension force, ``d`` the deflection; within it, nothing. Unused without a limit.

    Raises
    ------
    ParameterError
        (a ``ValueError``) naming the first field that is not finite and positive
        (non-negative for the dampers), or an unknown ``tyre``.
    """

    ms: float = 1500.0
    mu: float = 59.0
    ksf: float = 16000.0
    ksr: float = 17000.0
    kt: float = 190000.0
    ixx: float = 460.0
    iyy: float = 2160.0
    a: float = 1.4
    b: float = 1.7
    track: float = 1.59
    csf: float = 0.0
    csr: float = 0.0
    ct: float = 0.0
    tyre: str = "linear"
    travel_limit: float | None = None
    bump_stop_stiffness: float = DEFAULT_BUMP_STOP_STIFFNESS

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if f.name == "tyre":
                if not isinstance(value, str):
                    allowed = " or ".join(repr(t) for t in TYRE_MODELS)
                    raise param_error("tyre", f"tyre = {value!r} is invalid: expected {allowed}")
            elif not (f.name == "travel_limit" and value is None):
                object.__setattr__(self, f.name, check_real(f.name, value))
        self._to_native()

    def replace(self, **changes: Any) -> Vehicle:
        """A copy with some fields changed (validated like a new vehicle)."""
        unknown = set(changes) - {f.name for f in dataclasses.fields(self)}
        if unknown:
            raise TypeError(f"Vehicle has no field(s) {sorted(unknown)}")
        return dataclasses.replace(self, **changes)

    @property
    def wheelbase(self) -> float:
        """L = a + b, m: the rear axle trails the front by this distance."""
        return self.a + self.b

    @property
    def static_wheel_load(self) -> tuple[float, float, float, float]:
        """Load each tyre carries at rest (fl, fr, rl, rr), N: the body's share from the moment
        balance about the CG plus the wheel's own weight, at the engine's g = 9.80665 m/s^2.
        The total tyre force is this plus the dynamic ``tyre_load``."""
        return tuple(self._to_native().static_wheel_load())  # type: ignore[return-value]

    def _build_native(self) -> Any:
        return _native.Vehicle(dataclasses.asdict(self))  # type: ignore[arg-type]
