"""Full-car parameters (the paper's Table 1 by default), with the physical limits of
MODEL.md's "Where the linear model stops being true" (a unilateral tyre and a travel limit
with bump stops) and the hardware of its "Real suspension hardware" (damper curves, anti-roll
bars, wheels and tyres that differ front to rear, a tyre footprint), all off by default as in
the paper; :meth:`Vehicle.sedan` is a realistic car built on the paper's body and wheels."""

from __future__ import annotations

import dataclasses
import warnings
from dataclasses import dataclass
from collections.abc import Mapping
from typing import Any

import numpy as np

from . import _native
from .checks import NativeHandle
from .damper import Damper
from .errors import LinearisationWarning, check_real, param_error
from .facts import TYRE_MODELS

__all__ = [
    "Vehicle", "TYRE_MODELS", "DEFAULT_BUMP_STOP_STIFFNESS", "PER_AXLE", "DAMPER_FIELDS",
    "warn_linearised",
]  # fmt: skip

#: A value per axle: one number for both, or a ``(front, rear)`` pair.
PerAxle = float | tuple[float, float]

#: The fields that take a value per axle.
PER_AXLE = ("mu", "kt", "ct")

#: The fields that take a :class:`~damperx.Damper` curve (or None), and the linear rate each
#: one replaces.
DAMPER_FIELDS = {"damper_front": "csf", "damper_rear": "csr"}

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
    mu : float or (float, float)
        Unsprung mass per corner, kg: one value for every wheel, or a ``(front, rear)`` pair.
    ksf, ksr : float
        Front and rear suspension spring stiffness per corner, N/m.
    kt : float or (float, float)
        Tyre vertical stiffness, N/m, for both axles or ``(front, rear)``.
    ixx, iyy : float
        Roll and pitch moments of inertia, kg m^2.
    a, b : float
        Distance from the centre of gravity to the front and rear axle, m.
    track : float
        Track width, m.
    csf, csr : float
        Optional passive damper rate, front and rear, N s/m (0 in the paper).
    damper_front, damper_rear : Damper or None
        The front and rear dampers' force-velocity curve (:class:`damperx.Damper`, per
        corner), in place of ``csf`` / ``csr`` (None: the linear rate); a mapping
        ``{"velocity": ..., "force": ...}`` (``dataclasses.asdict``'s form) is made a Damper. The kernel evaluates
        the curve exactly; ``damperx.linear`` uses its small-signal rate (and warns,
        ``LinearisationWarning``, when the curve is not a straight line) or, in
        ``random_response(linearise="gaussian")``, its Gaussian-equivalent rate. A curve and a
        nonzero ``csf`` (``csr``) on one axle is an error naming both.
    ct : float or (float, float)
        Optional tyre damping, N s/m (0 in the paper), for both axles or ``(front, rear)``.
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
    arb_front, arb_rear : float
        Roll stiffness of the front and rear anti-roll bar, N m/rad (0: none, the paper). In
        MODEL.md's form, the bar of an axle adds ``-(K / track^2) (d_l - d_r)`` to its left
        corner's suspension force on the body and ``+(K / track^2) (d_l - d_r)`` to its right
        one's, ``d_i = zb_i - zu_i`` the travel:
        ``F_i = -k_i d_i - c_i v_i - (K / track^2) (d_i - d_j) + f_i`` (``j`` the other corner
        of the axle). For body roll ``phi`` with the wheels held it is the roll moment
        ``-K phi``. The bar is linear: ``damperx.linear`` (state space, modes, frequency and
        random response) and the stationary start include it.
    tyre_footprint : float
        Length of the tyre's contact with the road, m (0: point contact, the paper). Each wheel
        sees the road averaged over ``[x - l/2, x + l/2]``: an ISO 8608 road's spectral lines,
        and a sine's amplitude, times ``sinc(n l) = sin(pi n l) / (pi n l)`` (n in cycle/m),
        so ``damperx.linear`` and the stationary start stay exact; a bump or a measured
        profile exactly averaged. The road a run records (``road``) is the averaged one, and
        the road-resolution rule (``dt``) applies to it: a footprint only makes a road easier
        to resolve, so any finite length >= 0 is accepted.

    Raises
    ------
    ParameterError
        (a ``ValueError``) naming the first field that is not finite and positive
        (non-negative for the dampers, anti-roll bars and footprint), a per-axle value that is
        not a number or a pair of numbers, an unknown ``tyre``, a damper curve that is not a
        ``Damper``, or a curve given with a nonzero ``csf``/``csr`` for the same axle.
    """

    ms: float = 1500.0
    mu: PerAxle = 59.0
    ksf: float = 16000.0
    ksr: float = 17000.0
    kt: PerAxle = 190000.0
    ixx: float = 460.0
    iyy: float = 2160.0
    a: float = 1.4
    b: float = 1.7
    track: float = 1.59
    csf: float = 0.0
    csr: float = 0.0
    ct: PerAxle = 0.0
    tyre: str = "linear"
    travel_limit: float | None = None
    bump_stop_stiffness: float = DEFAULT_BUMP_STOP_STIFFNESS
    arb_front: float = 0.0
    arb_rear: float = 0.0
    tyre_footprint: float = 0.0
    damper_front: Damper | None = None
    damper_rear: Damper | None = None

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if f.name in DAMPER_FIELDS:
                # the table as dataclasses.asdict gives it, so Vehicle(**asdict(car)) is car
                if isinstance(value, Mapping) and set(value) == {"velocity", "force"}:
                    object.__setattr__(self, f.name, Damper(value["velocity"], value["force"]))
                elif value is not None and not isinstance(value, Damper):
                    raise param_error(
                        f.name,
                        f"{f.name} = {value!r} is invalid: expected a damperx.Damper or None",
                    )
            elif f.name in PER_AXLE and isinstance(value, (tuple, list, np.ndarray)):
                pair = tuple(value.tolist() if isinstance(value, np.ndarray) else value)
                if len(pair) != 2:
                    raise param_error(
                        f.name,
                        f"{f.name} = {value!r} is invalid: expected a number or a (front, rear) "
                        "pair",
                    )
                object.__setattr__(self, f.name, tuple(check_real(f.name, v) for v in pair))
            elif f.name == "tyre":
                if not isinstance(value, str):
                    allowed = " or ".join(repr(t) for t in TYRE_MODELS)
                    raise param_error("tyre", f"tyre = {value!r} is invalid: expected {allowed}")
            elif not (f.name == "travel_limit" and value is None):
                object.__setattr__(self, f.name, check_real(f.name, value))
        self._to_native()

    @classmethod
    def sedan(cls) -> Vehicle:
        """A realistic passenger car on the paper's body and wheels (Table 1): passive
        asymmetric dampers, anti-roll bars, a unilateral tyre, a travel limit and a tyre
        footprint. ``Vehicle()`` stays the paper's car.

        Every number follows from Table 1 (ms 1500 kg, ksf 16000 N/m, ksr 17000 N/m,
        kt 190000 N/m, track w 1.59 m) and a stated rule:

        - **Dampers**, ``Damper.bilinear(845, 2535)`` on both axles (N s/m, compression and
          rebound, no knee). Rule: a body-heave damping ratio ``zeta = 0.3``, with one mean
          rate ``c = (c_c + c_r) / 2`` at every corner, by the quarter-car estimate with the
          tyre in series, ``zeta = sum_i c_i (kt / (k_i + kt))^2 / (2 sqrt(K_ride ms))``,
          ``K_ride = sum_i k_i kt / (k_i + kt) = 2 (14757.3 + 15603.9) = 60722 N/m``. (In the
          body's heave mode the wheel follows the body by ``k_i / (k_i + kt)`` of its motion,
          so the damper sees ``kt / (k_i + kt)`` of the body's velocity and acts on the body
          with that factor squared, 0.8507 front and 0.8425 rear; MODEL.md's estimate without
          it would read 0.35 here.) So ``c = 0.3 * 2 sqrt(60722 * 1500) / (2 (0.8507 +
          0.8425)) = 5726.3 / 3.3864 = 1691.0``, rounded to 1690; rebound to compression 3:1
          gives ``c_c = c / 2 = 845`` and ``c_r = 3 c / 2 = 2535``. The full car's heave mode
          (``damperx.linear.modes``, dampers at their mean rate, pitch coupled) has
          ``zeta = 0.303``.
        - **Anti-roll bars**, ``arb_front = 29800`` and ``arb_rear = 11900`` N m/rad. Rule:
          the bars double the roll stiffness the springs alone give, and 60 % of the total
          (springs plus bars, tyres taken rigid) is at the front. The total, not the bars'
          own split, is what shares the lateral load transfer between the axles (the car's
          handling balance), so it is the share that is set. The springs' roll stiffness
          per axle is ``k w^2 / 2``: 20224.8 front, 21488.9 rear, 41713.7 N m/rad together;
          the total is 83427.3, its 60 % 50056.4 at the front, so ``arb_front = 50056.4 -
          20224.8 = 29831.6`` and ``arb_rear = 33371.0 - 21488.9 = 11882.1``, each rounded
          to three figures (front share 59.97 %).
        - ``tyre = "unilateral"``, ``travel_limit = 0.1`` m each way, ``tyre_footprint =
          0.2`` m (a passenger-car contact patch), the default bump stops.
        """
        return cls(
            damper_front=Damper.bilinear(845.0, 2535.0),
            damper_rear=Damper.bilinear(845.0, 2535.0),
            arb_front=29800.0,
            arb_rear=11900.0,
            tyre="unilateral",
            travel_limit=0.1,
            tyre_footprint=0.2,
        )

    def replace(self, **changes: Any) -> Vehicle:
        """A copy with some fields changed (validated like a new vehicle)."""
        unknown = set(changes) - {f.name for f in dataclasses.fields(self)}
        if unknown:
            raise TypeError(f"Vehicle has no field(s) {sorted(unknown)}")
        return dataclasses.replace(self, **changes)

    @property
    def damper_curves(self) -> tuple[Damper, Damper]:
        """The dampers' curve on each axle, ``(front, rear)``: the given one, or the linear
        ``csf`` / ``csr`` as a :meth:`Damper.linear`."""
        return (
            self.damper_front or Damper.linear(self.csf),
            self.damper_rear or Damper.linear(self.csr),
        )

    @property
    def damped_axles(self) -> tuple[bool, bool]:
        """Whether each axle's dampers damp, ``(front, rear)``: a curve with a slope > 0
        somewhere, or a rate ``csf`` / ``csr`` > 0 (read without building the curve, which a
        one-road batch's validity check would pay on every call)."""
        return (
            self.damper_front.max_slope > 0.0 if self.damper_front is not None else self.csf > 0.0,
            self.damper_rear.max_slope > 0.0 if self.damper_rear is not None else self.csr > 0.0,
        )

    @property
    def has_dampers(self) -> bool:
        """Whether the car has passive suspension damping on some axle (a rate or a curve with
        a slope > 0 somewhere)."""
        return any(self.damped_axles)

    @property
    def nonlinear_dampers(self) -> dict[str, Damper]:
        """The damper curves that are not straight lines, by field name: those
        ``damperx.linear`` has to linearise."""
        return {name: d for name in DAMPER_FIELDS
                if (d := getattr(self, name)) is not None and not d.is_linear}  # fmt: skip

    def axles(self, name: str) -> tuple[float, float]:
        """The ``(front, rear)`` values of the per-axle field ``name`` (``mu``, ``kt``,
        ``ct``), whether it was given as one number or as a pair."""
        if name not in PER_AXLE:
            raise param_error("name", f"name = {name!r} is invalid: expected one of {PER_AXLE}")
        v = getattr(self, name)
        return (v[0], v[1]) if isinstance(v, tuple) else (v, v)

    def per_corner(self, name: str) -> tuple[float, float, float, float]:
        """The per-axle field ``name`` at each corner (fl, fr, rl, rr)."""
        front, rear = self.axles(name)
        return front, front, rear, rear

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


def warn_linearised(car: Vehicle, advice: str = "", stacklevel: int = 3) -> None:
    """``LinearisationWarning`` when ``car`` has damper curves that are not straight lines,
    naming each with the small-signal rate a linear model puts in its place; ``advice`` ends
    the message (what the caller can do instead, if anything)."""
    curves = car.nonlinear_dampers
    if not curves:
        return
    parts = [f"{name} at its small-signal rate {d.small_signal_rate:.6g} N s/m"
             for name, d in curves.items()]  # fmt: skip
    warnings.warn(
        f"linearised {' and '.join(parts)} (the slope at v = 0): the linear model describes "
        f"the car only while its damper velocities stay on the curve's middle segments{advice}",
        LinearisationWarning,
        stacklevel=stacklevel,
    )
