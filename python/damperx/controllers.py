"""Controllers: passive, PD (paper eq. 20-22) and LMFC-PD (eq. 26-27), plus the demand input.
scipy is imported by :func:`lqr` when it designs."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import _native
from .checks import NativeHandle
from .errors import check_real, param_error
from .facts import STATE_NAMES

__all__ = [
    "Passive", "PD", "LMFC", "Skyhook", "Groundhook", "Hybrid", "StateFeedback", "lqr", "Reference", "Controller",
    "LTIController", "LTI_MEASUREMENTS", "LTI_MAX_ORDER", "CONTROL_LAWS",
]  # fmt: skip


class _ControlLaw(NativeHandle):
    """A control law: its spec (``_spec()``, the engine's ``{"kind": ..., gains}``) and the
    engine's validated twin built from it."""

    __slots__ = ()

    def _spec(self) -> dict[str, Any]:
        raise NotImplementedError

    def _build_native(self) -> Any:
        return _native.Controller(self._spec())


@dataclass(frozen=True)
class Passive(_ControlLaw):
    """No actuator force: the springs (and optional dampers) alone."""

    def _spec(self) -> dict[str, Any]:
        return {"kind": "passive"}


@dataclass(frozen=True)
class PD(_ControlLaw):
    """PD regulation of heave, pitch and roll about zero, the paper's inner loop.

    ``u_mode = g_mode * (kp * (0 - y) + kd * (0 - dy))`` with ``g = (ms, Iyy, Ixx)``, the modal
    demands allocated to the four actuators by the pseudo-inverse of eq. 29.

    Parameters
    ----------
    kp : float
        Proportional gain, 1/s^2 (the same on every mode), >= 0.
    kd : float
        Derivative gain, 1/s, >= 0.
    """

    kp: float = 20.0
    kd: float = 5.0

    def __post_init__(self) -> None:
        for name in ("kp", "kd"):
            object.__setattr__(self, name, check_real(name, getattr(self, name)))
        self._to_native()

    def _spec(self) -> dict[str, Any]:
        return {"kind": "pd", "kp": self.kp, "kd": self.kd}


@dataclass(frozen=True)
class LMFC(_ControlLaw):
    """Linear model-following control on top of the PD inner loop (paper section 3).

    Per body mode the reference model ``dxm = am*xm + bm*r`` is followed through
    ``y_ref = ku*r + km*xm + kpm*y``. The user gives ``kp, kd, am, bm, km``; damperx derives
    ``ku = bm/b1`` and ``kpm = -km + (am - a1)/b1`` with ``b1 = kp/kd``, ``a1 = -b1``
    (MODEL.md), and refuses designs with ``am - b1*km >= 0``.

    Parameters
    ----------
    kp, kd : float
        Inner PD gains, 1/s^2 and 1/s, > 0.
    am : float
        Reference-model pole, 1/s, < 0.
    bm : float
        Reference-model input gain, 1/s (``bm = -am`` gives unit DC gain).
    km : float
        Model-state gain; stability needs ``km > am*kd/kp``.
    ku, kpm : float, optional
        If given, they must equal the derived values (a consistency check of a published
        design such as the paper's Table 2).

    Raises
    ------
    UnstableDesignError
        When the reference-model error dynamics are not Hurwitz.
    ParameterError
        For non-finite or out-of-range gains, or ``ku``/``kpm`` inconsistent with the rest.
    """

    kp: float = 20.0
    kd: float = 5.0
    am: float = -80.0
    bm: float = 80.0
    km: float = -17.1
    ku: float = field(default=float("nan"))
    kpm: float = field(default=float("nan"))

    def __post_init__(self) -> None:
        for name in ("kp", "kd", "am", "bm", "km"):
            object.__setattr__(self, name, check_real(name, getattr(self, name)))
        derived = self._to_native().lmfc_law()
        assert derived is not None
        ku, kpm = derived[0][0], derived[1][0]
        for name, given, value in (("ku", self.ku, ku), ("kpm", self.kpm, kpm)):
            given = check_real(name, given)
            if not np.isnan(given) and not np.isclose(given, value, rtol=1e-9, atol=1e-12):
                raise param_error(
                    name,
                    f"{name} = {given} is inconsistent with kp, kd, am, bm, km: "
                    f"the design relations give {name} = {value}",
                )
            object.__setattr__(self, name, float(value))

    def _spec(self) -> dict[str, Any]:
        return {
            "kind": "lmfc",
            "kp": self.kp,
            "kd": self.kd,
            "am": self.am,
            "bm": self.bm,
            "km": self.km,
        }


@dataclass(frozen=True)
class Skyhook(_ControlLaw):
    """Skyhook damping: each actuator pushes against the absolute vertical velocity of the body
    point above its corner, ``f_i = -c_sky * dzb_i``.

    Parameters
    ----------
    c_sky : float
        Skyhook damping rate per corner, N s/m (>= 0).
    """

    c_sky: float = 2000.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "c_sky", check_real("c_sky", self.c_sky))
        self._to_native()

    def _spec(self) -> dict[str, Any]:
        return {"kind": "skyhook", "c_sky": self.c_sky}


@dataclass(frozen=True)
class Groundhook(_ControlLaw):
    """Groundhook damping: each actuator pushes against the absolute vertical velocity of its
    wheel, so the force on the wheel is ``-c_ground * dzu_i`` and on the body
    ``f_i = c_ground * dzu_i``: it trades comfort for road holding. On a
    :class:`~damperx.SemiActiveDamper` it is the semi-active groundhook law (the demand clipped
    to what the damper can produce).

    Parameters
    ----------
    c_ground : float
        Groundhook damping rate per corner, N s/m (>= 0).
    """

    c_ground: float = 2000.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "c_ground", check_real("c_ground", self.c_ground))
        self._to_native()

    def _spec(self) -> dict[str, Any]:
        return {"kind": "groundhook", "c_ground": self.c_ground}


@dataclass(frozen=True)
class Hybrid(_ControlLaw):
    """The sky- and groundhook blend: ``f_i = -alpha c_sky dzb_i + (1 - alpha) c_ground dzu_i``
    (``dzb_i`` the body point above corner i, ``dzu_i`` its wheel, both absolute velocities).
    ``alpha = 1`` is :class:`Skyhook` (c_sky), ``alpha = 0`` :class:`Groundhook` (c_ground).

    Parameters
    ----------
    c_sky, c_ground : float
        Damping rates per corner, N s/m (>= 0).
    alpha : float
        Share of the skyhook term, 0 <= alpha <= 1.
    """

    c_sky: float = 2000.0
    c_ground: float = 2000.0
    alpha: float = 0.5

    def __post_init__(self) -> None:
        for name in ("c_sky", "c_ground", "alpha"):
            object.__setattr__(self, name, check_real(name, getattr(self, name)))
        self._to_native()

    def _spec(self) -> dict[str, Any]:
        return {
            "kind": "hybrid",
            "c_sky": self.c_sky,
            "c_ground": self.c_ground,
            "alpha": self.alpha,
        }


class StateFeedback(_ControlLaw):
    """Full-state feedback on the 14 plant states, ``f = -K x`` (forces fl fr rl rr, N).

    Parameters
    ----------
    K : array_like, shape (4, 14)
        Gains in N per state unit, states in MODEL.md's order. :func:`lqr` designs one.
    """

    def __init__(self, K: Any) -> None:
        k = np.ascontiguousarray(K, dtype=np.float64)
        if k.shape != (4, 14):
            raise param_error("K", f"K must have shape (4, 14), got {k.shape}")
        k.flags.writeable = False
        self.K = k
        self._to_native()

    def _spec(self) -> dict[str, Any]:
        return {"kind": "state_feedback", "k": self.K}

    def __eq__(self, other: object) -> bool:
        return isinstance(other, StateFeedback) and bool(np.array_equal(self.K, other.K))

    def __hash__(self) -> int:
        return hash(self.K.tobytes())

    def __repr__(self) -> str:
        return f"StateFeedback(K with |K|max = {np.abs(self.K).max():.4g})"


#: Default LQR state weights: body motion dominates, wheels lightly weighted.
LQR_DEFAULT_WEIGHTS = {
    "heave": 1e5,
    "pitch": 1e5,
    "roll": 1e5,
    "heave_rate": 1e3,
    "pitch_rate": 1e3,
    "roll_rate": 1e3,
    "wheel": 1e2,
    "wheel_rate": 1.0,
}


def lqr(car: Any, weights: dict[str, float] | None = None, r: float = 1e-4) -> StateFeedback:
    """Design full-state feedback by LQR on the engine's linear plant model.

    Minimises ``integral x' Q x + f' R f dt`` with ``Q`` diagonal and ``R = r I`` by solving
    the continuous algebraic Riccati equation (scipy). The plant matrices come from the engine
    (``linear.state_space(car, Passive())`` and the force-input matrix), so design and
    simulation use one model.

    Parameters
    ----------
    car : Vehicle
    weights : dict, optional
        State weights by name: any of ``damperx.STATE_NAMES``, or ``"wheel"`` /
        ``"wheel_rate"`` for all four wheels. Unlisted states take ``LQR_DEFAULT_WEIGHTS``.
    r : float
        Force weight, 1/N^2 (> 0).

    Returns
    -------
    StateFeedback
    """
    from scipy.linalg import solve_continuous_are

    r = check_real("r", r)
    if not (np.isfinite(r) and r > 0):
        raise param_error("r", f"r = {r} is invalid: expected a finite number > 0")
    w = dict(LQR_DEFAULT_WEIGHTS)
    for key, val in (weights or {}).items():
        if key not in w and key not in STATE_NAMES:
            raise param_error("weights", f"weights: unknown state {key!r}")
        w[key] = check_real(f"weights[{key}]", val)
        if not (np.isfinite(w[key]) and w[key] >= 0):
            raise param_error(
                "weights",
                f"weights[{key}] = {val} is invalid: expected a finite number >= 0",
            )
    q = np.empty(14)
    for i, name in enumerate(STATE_NAMES):
        generic = "wheel_rate" if name.endswith("_rate") and name.startswith("wheel") else (
            "wheel" if name.startswith("wheel") else name
        )
        q[i] = w.get(name, w[generic]) if name in w else w[generic]
    a = _native.state_space(car._to_native(), Passive()._to_native())["A"]
    b = _native.force_input(car._to_native())
    p = solve_continuous_are(a, b, np.diag(q), r * np.eye(4))
    return StateFeedback(b.T @ p / r)


#: The signals an :class:`LTIController` can measure, with their SI units (engine facts).
LTI_MEASUREMENTS: tuple[tuple[str, str], ...] = tuple(
    (str(n), str(u)) for n, u in _native.LTI_MEASUREMENTS
)
#: Highest order (number of states) of an :class:`LTIController`.
LTI_MAX_ORDER: int = int(_native.LTI_MAX_ORDER)


def _matrix(name: str, value: Any, rows: int | None, cols: int | None) -> np.ndarray:
    """A 2-D float array; an empty value of a zero dimension takes the shape it must have."""
    arr = np.asarray(value, dtype=np.float64)
    if arr.size == 0 and rows is not None and cols is not None and 0 in (rows, cols):
        arr = np.zeros((rows, cols))
    if arr.ndim != 2:
        raise param_error(name, f"{name} must be a 2-D array, got shape {arr.shape}")
    arr = np.ascontiguousarray(arr)
    arr.flags.writeable = False
    return arr


class LTIController(_ControlLaw):
    """A user's linear controller: continuous-time dynamic output feedback

    ``dxc/dt = A xc + B y``,  ``u = C xc + D y``,

    run in the engine's SIMD kernel (``simulate``, ``batch``, ``compare``, sweeps) with its
    states ``xc`` integrated by the same RK4 step as the car.

    Parameters
    ----------
    A : array_like, shape (n, n)
        State matrix, n = order (0 <= n <= :data:`LTI_MAX_ORDER`; 0 is a static gain).
    B : array_like, shape (n, len(measurements))
    C : array_like, shape (n_u, n)
    D : array_like, shape (n_u, len(measurements))
        ``n_u`` is 4 for ``outputs="forces"`` (fl fr rl rr, N, added to the actuator command)
        or 3 for ``outputs="modes"`` (heave force N, pitch and roll moments N m, allocated to
        the corners by the paper's pseudo-inverse, eq. 29).
    measurements : sequence of str
        What ``y`` holds, in order, from :data:`LTI_MEASUREMENTS`: ``heave pitch roll`` and
        ``*_rate`` (with the sensor noise of ``hardware``, as every controller sees them);
        ``*_accel`` (body accelerations; only with a zero column of ``D``, as ``u`` cannot
        feed through the acceleration it causes); ``travel_fl`` ... and ``travel_rate_fl``
        ... (suspension deflection ``zb - zu``, m, positive extending); ``wheel_fl`` ... and
        ``wheel_fl_rate`` ...; ``tyre_deflection_fl`` ... (``zr - zu``, m, positive
        compressed); the demand ``r_heave r_pitch r_roll`` and ``r_*_rate``; and
        ``road_front_left``, ``road_front_right`` (+ ``_rate``): height (m) and vertical
        velocity (m/s) of the road under the front wheels, which the rear wheels meet
        ``L / v`` later (wheelbase preview, see :mod:`damperx.preview`).
    outputs : "forces" or "modes"
    name : str, optional
        A label for tables and plots.

    The states start at zero (``start="rest"``) or at the loop's stationary state
    (``start="stationary"`` / ``"auto"`` on random and sine roads). A closed loop with a
    growing mode is refused before any run (``UnstableDesignError``, parameter
    ``"controller"``); bad matrices raise ``ParameterError`` naming ``A``, ``B``, ``C``,
    ``D``, ``measurements`` or ``outputs``.
    """

    def __init__(
        self,
        A: Any,
        B: Any,
        C: Any,
        D: Any,
        measurements: Any = (),
        outputs: str = "forces",
        name: str | None = None,
    ) -> None:
        if isinstance(measurements, str):
            measurements = [measurements]
        meas = tuple(str(m) for m in measurements)
        if not isinstance(outputs, str):
            raise param_error("outputs", f'outputs must be "forces" or "modes", got {outputs!r}')
        n_u = {"forces": 4, "modes": 3}.get(outputs)
        a = _matrix("A", A, None, None)
        n = a.shape[0]
        self.A = a
        self.B = _matrix("B", B, n, len(meas))
        self.C = _matrix("C", C, n_u, n)
        self.D = _matrix("D", D, n_u, len(meas))
        self.measurements = meas
        self.outputs = outputs
        self.name = name
        self._to_native()

    @property
    def order(self) -> int:
        """Number of controller states."""
        return int(self.A.shape[0])

    def _spec(self) -> dict[str, Any]:
        return {
            "kind": "lti",
            "a": self.A,
            "b": self.B,
            "c": self.C,
            "d": self.D,
            "measurements": list(self.measurements),
            "outputs": self.outputs,
        }

    @classmethod
    def from_controller(cls, car: Any, controller: Any, name: str | None = None) -> LTIController:
        """A built-in controller written as an LTI law on ``car`` (the engine's conversion):
        PD and LMFC as modal demands from the six body signals (LMFC's reference model as
        three states fed by the demand), skyhook and state feedback as corner forces. Runs
        the same as the original to rounding; the starting point for extending a design
        (e.g. :func:`damperx.preview.rear_feedforward`)."""
        if isinstance(controller, LTIController):
            return controller
        if not isinstance(controller, _ControlLaw):
            raise param_error(
                "controller",
                f"controller must be a damperx controller, got {type(controller).__name__}",
            )
        d = controller._to_native().to_lti(car._to_native())
        label = name if name is not None else type(controller).__name__
        return cls(d["a"], d["b"], d["c"], d["d"], d["measurements"], d["outputs"], label)

    @classmethod
    def from_control(
        cls,
        sys: Any,
        measurements: Any = None,
        outputs: str = "forces",
        name: str | None = None,
    ) -> LTIController:
        """A python-control ``StateSpace`` design as an LTI controller (continuous time).

        ``sys`` maps the measurements (its inputs, in order) to ``u`` (its outputs: 4 forces
        or 3 modal demands). ``measurements`` defaults to ``sys``'s input labels when they
        are all measurement names (as :func:`damperx.linear.to_control` labels them).

        Raises
        ------
        ImportError
            When python-control is not installed (``pip install 'damperx[control]'``).
        """
        _require_control()
        import control

        if not isinstance(sys, control.StateSpace):
            try:
                sys = control.ss(sys)
            except Exception as exc:  # noqa: BLE001 - any conversion failure is the user's input
                raise param_error("sys", f"sys must be a python-control system: {exc}") from None
        if not control.isctime(sys, strict=False) or (sys.dt not in (0, None)):
            raise param_error("sys", f"sys must be continuous-time, got dt = {sys.dt}")
        if measurements is None:
            labels = list(getattr(sys, "input_labels", []))
            known = {m for m, _ in LTI_MEASUREMENTS}
            if not labels or any(lab not in known for lab in labels):
                raise param_error(
                    "measurements",
                    "measurements: sys's input labels are not measurement names; pass "
                    "measurements=[...] (see damperx.LTI_MEASUREMENTS)",
                )
            measurements = labels
        return cls(sys.A, sys.B, sys.C, sys.D, measurements, outputs, name)

    def __eq__(self, other: object) -> bool:
        return (
            isinstance(other, LTIController)
            and self.measurements == other.measurements
            and self.outputs == other.outputs
            and all(
                np.array_equal(getattr(self, k), getattr(other, k)) for k in ("A", "B", "C", "D")
            )
        )

    def __hash__(self) -> int:
        return hash(
            (self.measurements, self.outputs)
            + tuple(getattr(self, k).tobytes() for k in ("A", "B", "C", "D"))
        )

    def __repr__(self) -> str:
        label = f"{self.name!r}, " if self.name else ""
        return (
            f"LTIController({label}order={self.order}, outputs={self.outputs!r}, "
            f"measurements={list(self.measurements)})"
        )


def _require_control() -> None:
    """python-control, or an ImportError that names the extra."""
    try:
        import control  # noqa: F401
    except ImportError as exc:
        raise ImportError(
            "this needs python-control: pip install 'damperx[control]' (or pip install control)"
        ) from exc


Controller = (
    Passive | PD | LMFC | Skyhook | Groundhook | Hybrid | StateFeedback | LTIController
)

#: Every controller class, for the checks that name the ``controller`` parameter.
CONTROL_LAWS = (Passive, PD, LMFC, Skyhook, Groundhook, Hybrid, StateFeedback, LTIController)


class Reference:
    """Demanded heave (m), pitch and roll (rad) over time, e.g. a levelling step.

    Piecewise linear through ``(t, values)``, held before the first and after the last time;
    repeat a time to make a step (its Dirac rate is not applied).

    Parameters
    ----------
    t : array_like, shape (n,)
        Non-decreasing times, s.
    values : array_like, shape (n, 3)
        Heave, pitch, roll demand at each time.
    """

    def __init__(self, t: Any, values: Any) -> None:
        t_arr = np.ascontiguousarray(t, dtype=np.float64).reshape(-1)
        v_arr = np.ascontiguousarray(values, dtype=np.float64)
        if v_arr.ndim != 2 or v_arr.shape[1] != 3 or v_arr.shape[0] != t_arr.shape[0]:
            raise param_error(
                "reference",
                f"reference values must have shape ({t_arr.shape[0]}, 3), got {v_arr.shape}",
            )
        _native.check_reference(t_arr, v_arr)
        self.t = t_arr
        self.values = v_arr

    @classmethod
    def step(
        cls, time: float, heave: float = 0.0, pitch: float = 0.0, roll: float = 0.0
    ) -> Reference:
        """A step from zero to (heave m, pitch rad, roll rad) at ``time`` s."""
        vals = [check_real(n, v) for n, v in (("heave", heave), ("pitch", pitch), ("roll", roll))]
        return cls([time, time], [[0.0, 0.0, 0.0], vals])

    def _to_native(self) -> tuple[np.ndarray, np.ndarray]:
        return self.t, self.values
