"""Controllers: passive, PD (paper eq. 20-22) and LMFC-PD (eq. 26-27), plus the demand input."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import _native
from .checks import NativeHandle
from .errors import ParameterError, check_real

#: The 14 plant states in MODEL.md's order, as the engine names them.
STATE_NAMES: tuple[str, ...] = tuple(_native.STATE_NAMES)

__all__ = ["Passive", "PD", "LMFC", "Skyhook", "StateFeedback", "lqr", "Reference", "Controller"]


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
                err = ParameterError(
                    f"{name} = {given} is inconsistent with kp, kd, am, bm, km: "
                    f"the design relations give {name} = {value}"
                )
                err.parameter = name
                raise err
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
            err = ParameterError(f"K must have shape (4, 14), got {k.shape}")
            err.parameter = "K"
            raise err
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
        err = ParameterError(f"r = {r} is invalid: expected a finite number > 0")
        err.parameter = "r"
        raise err
    w = dict(LQR_DEFAULT_WEIGHTS)
    for key, val in (weights or {}).items():
        if key not in w and key not in STATE_NAMES:
            err = ParameterError(f"weights: unknown state {key!r}")
            err.parameter = "weights"
            raise err
        w[key] = check_real(f"weights[{key}]", val)
        if not (np.isfinite(w[key]) and w[key] >= 0):
            err = ParameterError(f"weights[{key}] = {val} is invalid: expected a finite number >= 0")
            err.parameter = "weights"
            raise err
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


Controller = Passive | PD | LMFC | Skyhook | StateFeedback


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
            err = ParameterError(
                f"reference values must have shape ({t_arr.shape[0]}, 3), got {v_arr.shape}"
            )
            err.parameter = "reference"
            raise err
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
