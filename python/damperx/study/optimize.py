"""Gain optimisation over a fixed set of seeded roads: :func:`optimize`, :func:`pareto`.

The objective and constraints are ensemble statistics over roads ``0..n_roads-1`` of one
seed (common random numbers), so they are deterministic functions of the gains and any
scipy optimiser sees a reproducible problem. Designs the engine refuses (an unstable LMFC,
a step size RK4 cannot take) and roads that diverge are penalties, not crashes.

Note: with no demand (r = 0) the LMFC reference model stays at rest (xm = 0), so LMFC acts
as a PD with gains scaled by ``s = km - am*kd/kp`` (``kp_eff = s*kp``, ``kd_eff = s*kd``);
ride-comfort LMFC optima therefore form a family, reported through ``effective_pd``.

Passive damper coefficients can be searched too, alone (``controller_type="passive"``) or with
the gains: parameters named as the sweep's ``[vehicle]`` keys, ``damper_front_c_rebound``,
``damper_rear_c_compression``, ... (``damperx.Damper.bilinear``'s parameters per axle), each
evaluation running the car with that axle's ``Damper.bilinear`` (in place of ``csf``/``csr``).

Any other family is the user's: ``controller_factory`` maps a dict of named parameters to a
damperx controller (for example a ``damperx.LTIController`` whose matrices depend on a gain
and a corner frequency), with ``params``, ``x0`` and ``bounds`` naming the search.

pandas and scipy are imported when a search runs (``import damperx`` stays light).
"""

from __future__ import annotations

import dataclasses
import inspect
import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from ..batch import batch
from ..controllers import LMFC, PD, Passive, _ControlLaw
from ..damper import Damper
from ..errors import check_real, param_error, ParameterError
from ..roads import ISO8608Road
from ..run import CORNERS
from ..seeding import master_seed
from ..units import current_name, metric_unit
from ..vehicle import DAMPER_FIELDS, Vehicle
from .schema import _DAMPER_KEYS, _DAMPER_PARAMS

__all__ = ["optimize", "pareto", "evaluate", "OptimizeResult", "DEFAULT_BOUNDS", "TABLE2"]

#: The paper's Table 2 design (bm = -am).
TABLE2 = {"kp": 20.0, "kd": 5.0, "am": -80.0, "km": -17.1}

#: Search box per gain: (low, high, log-scaled).
DEFAULT_BOUNDS: dict[str, tuple[float, float, bool]] = {
    "kp": (0.1, 5000.0, True),
    "kd": (0.1, 2000.0, True),
    "am": (-500.0, -2.0, False),
    "km": (-50.0, 50.0, False),
    # passive dampers (per axle, damper_front_* and damper_rear_*)
    **{k: ((0.01, 1.0, True) if k.endswith("knee_velocity") else (50.0, 20000.0, True))
       for k in _DAMPER_KEYS},
}
_PARAMS = {"pd": ("kp", "kd"), "lmfc": ("kp", "kd", "am", "km"), "passive": ()}
_STATS = ("mean", "max", "p95")
_METHODS = ("nelder-mead", "powell", "cobyla", "differential_evolution")
#: Columns of :attr:`OptimizeResult.history` besides the parameters (so no parameter's name).
_HISTORY = ("objective", "force", "travel", "diverged", "penalty", "feasible", "status")




def _stat(x: np.ndarray, how: str) -> float:
    if how == "mean":
        return float(np.mean(x))
    if how == "max":
        return float(np.max(x))
    return float(np.percentile(x, 95))


def _controller(kind: str, gains: Mapping[str, float]) -> Any:
    if kind == "passive":
        return Passive()
    if kind == "pd":
        return PD(kp=gains["kp"], kd=gains["kd"])
    return LMFC(kp=gains["kp"], kd=gains["kd"], am=gains["am"], bm=-gains["am"], km=gains["km"])


def evaluate(
    car: Any,
    controller: Any,
    road: Any,
    n_roads: int = 16,
    seed: Any = 0,
    speed: float = 20.0,
    duration: float = 10.0,
    dt: float = 1e-3,
    objective: str = "seat_aw",
    objective_stat: str = "mean",
    constraint_stat: str = "max",
    threads: int | None = None,
) -> dict[str, Any]:
    """Ensemble statistics of one design on roads ``0..n_roads-1`` of ``seed``.

    Returns
    -------
    dict
        ``objective`` (``objective_stat`` of ``objective`` over the roads), ``force``
        (``constraint_stat`` of the per-road peak actuator force, N), ``travel`` (same for the
        peak suspension travel over the four corners, m), ``diverged`` (roads that diverged).
    """
    m = batch(car, controller, road, n_roads=n_roads, seed=seed, speed=speed,
              duration=duration, dt=dt, progress=False, threads=threads).metrics  # fmt: skip
    objective = current_name(objective)
    if objective not in m.columns:
        raise param_error("objective", f"{objective!r} is not a damperx metric", keyed=True)
    travel = m[[f"travel_peak_{c}" for c in CORNERS]].max(axis=1).to_numpy()
    return {
        "objective": _stat(m[objective].to_numpy(), objective_stat),
        "force": _stat(m["force_peak"].to_numpy(), constraint_stat),
        "travel": _stat(travel, constraint_stat),
        "diverged": int(m["diverged"].sum()),
    }


@dataclasses.dataclass
class OptimizeResult:
    """The outcome of :func:`optimize`.

    Attributes
    ----------
    gains : dict
        The best feasible design found (``bm = -am`` for LMFC); with a
        ``controller_factory``, every parameter it was called with (``x0``'s keys); and the
        damper parameters searched (``damper_front_c_rebound`` ...), if any.
    controller : Passive, PD, LMFC or the factory's controller
    objective, force, travel : float
        Its ensemble objective and constraint statistics.
    feasible : bool
        Whether it meets every limit.
    effective_pd : dict
        For LMFC, the PD gains it equals when r = 0 (see the module note); empty for a
        ``controller_factory``.
    n_evaluations : int
    history : pandas.DataFrame
        Every evaluation: gains, objective, force, travel, penalty, status.
    scipy : scipy.optimize.OptimizeResult
    """

    gains: dict[str, float]
    controller: Any
    objective: float
    force: float
    travel: float
    feasible: bool
    effective_pd: dict[str, float]
    n_evaluations: int
    history: Any
    scipy: Any
    car: Any = None
    """The car the best design ran on: ``car`` with the searched dampers."""


def _damper_start(car: Vehicle, names: Sequence[str]) -> dict[str, float]:
    """Starting values of the damper parameters of every axle ``names`` touches: each axle's
    curve read as ``Damper.bilinear`` (``csf``/``csr`` as a linear one), when it has that
    shape."""
    start: dict[str, float] = {}
    for axle, curve in zip(DAMPER_FIELDS, car.damper_curves):
        if any(n.startswith(f"{axle}_") for n in names):
            params = curve.bilinear_parameters() or {}
            start.update({f"{axle}_{k}": v for k, v in params.items()})
    return start


def _with_dampers(car: Vehicle, g: Mapping[str, float]) -> Vehicle:
    """``car`` with each axle whose damper parameters ``g`` holds on ``Damper.bilinear``."""
    changes: dict[str, Any] = {}
    for axle, rate in DAMPER_FIELDS.items():
        params = {k: g[f"{axle}_{k}"] for k in _DAMPER_PARAMS if f"{axle}_{k}" in g}
        if params:
            changes[axle] = Damper.bilinear(**params)
            changes[rate] = 0.0
    return car.replace(**changes) if changes else car


def optimize(
    car: Any = None,
    road: Any = None,
    controller_type: str | None = None,
    n_roads: int = 16,
    seed: Any = 0,
    speed: float = 20.0,
    duration: float = 10.0,
    dt: float = 1e-3,
    objective: str = "seat_aw",
    objective_stat: str = "mean",
    max_force: float | None = 2000.0,
    max_travel: float | None = None,
    constraint_stat: str = "max",
    params: Sequence[str] | None = None,
    x0: Mapping[str, float] | None = None,
    bounds: Mapping[str, tuple[float, float]] | None = None,
    method: str = "nelder-mead",
    maxiter: int | None = None,
    tol: float = 1e-4,
    popsize: int = 10,
    de_seed: int = 0,
    penalty: float = 100.0,
    rng: Any = None,
    threads: int | None = None,
    controller_factory: Callable[[dict[str, float]], Any] | None = None,
) -> OptimizeResult:
    """Choose PD or LMFC gains that minimise a comfort objective under force/travel limits.

    Parameters
    ----------
    car : Vehicle, optional
        The paper's car by default.
    road : road, optional
        ``ISO8608Road("C")`` by default; random roads are ``0..n_roads-1`` of ``seed``.
    controller_type : {"lmfc", "pd", "passive"}, optional
        LMFC (the default) optimises kp, kd, am, km with ``bm = -am``; PD optimises kp, kd;
        ``"passive"`` has no gains (give damper parameters in ``params``). Not with
        ``controller_factory``.
    n_roads, seed, speed, duration, dt
        The fixed ensemble (common random numbers: the objective is deterministic); ``seed``
        may be a SeedSequence or Generator, mapped once to the master seed.
    objective : str
        A damperx metric (default ``seat_aw``, ISO 2631 weighted seat RMS, m/s^2).
    objective_stat : {"mean", "max", "p95"}
        Ensemble statistic of the objective (default the mean).
    max_force : float or None
        Limit on the ``constraint_stat`` of the per-road peak actuator force, N (2000 N, the
        paper's figure); None for no limit.
    max_travel : float or None
        Limit on the ``constraint_stat`` of per-road peak suspension travel, m.
    constraint_stat : {"max", "p95"}
        Ensemble statistic the limits apply to: the worst road (default) or the 95th
        percentile over roads.
    params : sequence of str, optional
        The gains to vary (default all of the type's); the others stay at ``x0``.
        Required with ``controller_factory``. May also name passive-damper coefficients,
        ``damper_front_c_compression``, ``damper_front_c_rebound``,
        ``damper_front_knee_velocity``, ``damper_front_c_compression_high``,
        ``damper_front_c_rebound_high`` and the same ``damper_rear_*`` (N s/m, the knee in
        m/s): the car then runs each such axle on ``Damper.bilinear`` of that axle's
        parameters, those not searched taken from ``x0`` or else read off the car's curve
        (``csf``/``csr`` count as a linear curve). Default boxes: 50 to 20000 N s/m and 0.01
        to 1 m/s, log-scaled.
    x0 : mapping, optional
        Starting gains (default the paper's Table 2: kp 20, kd 5, am -80, km -17.1). With
        ``controller_factory``, required: a value for every one of ``params``, and its other
        keys are fixed parameters passed to the factory as they are.
    bounds : mapping, optional
        ``gain -> (low, high)`` or ``(low, high, log)``, overriding ``DEFAULT_BOUNDS`` (a
        log-scaled default stays log-scaled when ``low > 0``). With ``controller_factory``,
        required for every one of ``params`` (linear unless ``log`` is true).
    method : {"nelder-mead", "powell", "cobyla", "differential_evolution"}
        A scipy.optimize method; the search runs in box-scaled coordinates (log for kp, kd).
    maxiter : int, optional
        Iteration cap (scipy's default when None).
    tol : float
        Convergence tolerance in the scaled coordinates (``xatol``/``rhoend``/``tol``).
    popsize, de_seed : int
        For differential evolution (``de_seed`` seeds the search when ``rng`` is None).
    rng : int, numpy.random.SeedSequence or Generator, optional
        The search's randomness (the sample of the box that replaces a refused start, and
        differential evolution's), as scipy names it (SPEC 7); the roads stay those of
        ``seed``.
    penalty : float
        Weight of a relative constraint violation, in units of the start's objective; refused
        and diverging designs score ``penalty * (10 + distance)``.
    threads : int, optional
        Engine threads per evaluation.
    controller_factory : callable, optional
        A user-parameterised family: ``controller_factory(p)`` gets a dict of every
        parameter (``x0``'s keys, ``params`` at the search's values) and returns a damperx
        controller, e.g. ``lambda p: damperx.LTIController(A=[[-p["wc"]]], ...)``. A
        ``ParameterError`` it raises (or the engine raises for its design) marks that design
        refused, as an unstable LMFC is.

    Returns
    -------
    OptimizeResult

    Raises
    ------
    ParameterError
        For invalid settings (named), or when no feasible design was found at all.
    """
    import pandas as pd
    import scipy.optimize as so

    objective = current_name(objective)
    car = Vehicle() if car is None else car
    road = ISO8608Road("C") if road is None else road
    user = controller_factory is not None
    if user:
        if not callable(controller_factory):
            raise param_error(
                "controller_factory",
                f"{controller_factory!r} is not callable (a function of a parameter dict "
                "returning a damperx controller)",
                keyed=True,
            )  # fmt: skip
        if controller_type is not None:
            raise param_error(
                "controller_type",
                "give controller_type or controller_factory, not both",
                keyed=True,
            )
        for key, val in (("params", params), ("x0", x0), ("bounds", bounds)):
            if val is None:
                raise param_error(key, "is required with controller_factory", keyed=True)
        if isinstance(params, str):
            params = [params]
        names = tuple(params)  # type: ignore[arg-type]
        for p in names:
            if not isinstance(p, str) or p in _HISTORY:
                raise param_error(
                    "params",
                    f"{p!r} cannot be a parameter name (a string, none of {_HISTORY})",
                    keyed=True,
                )
            if p in _DAMPER_KEYS:  # started from the car's curve, in a default box
                continue
            if p not in x0:  # type: ignore[operator]
                raise param_error(f"x0.{p}", "is required: a start for every one of params",
                                  keyed=True)  # fmt: skip
            if p not in bounds:  # type: ignore[operator]
                raise param_error(f"bounds.{p}", "is required: (low, high) for every one of "
                                  "params", keyed=True)  # fmt: skip
        if len(set(names)) != len(names):
            raise param_error("params", f"{list(names)} repeats a name", keyed=True)
    else:
        controller_type = "lmfc" if controller_type is None else controller_type
        if controller_type not in _PARAMS:
            raise param_error(
                "controller_type",
                f"{controller_type!r} is not one of {list(_PARAMS)}",
                keyed=True,
            )
        if isinstance(params, str):
            params = [params]
        names = tuple(params) if params is not None else _PARAMS[controller_type]
        for p in names:
            if p not in _PARAMS[controller_type] and p not in _DAMPER_KEYS:
                raise param_error(
                    "params",
                    f"{p!r} is not a {controller_type} gain {_PARAMS[controller_type]} nor a "
                    f"damper parameter ({', '.join(sorted(_DAMPER_KEYS))})",
                    keyed=True,
                )
    if not names:
        raise param_error("params", "nothing to optimise", keyed=True)
    for key, val, allowed in (("objective_stat", objective_stat, _STATS),
                              ("constraint_stat", constraint_stat, ("max", "p95")),
                              ("method", method, _METHODS)):  # fmt: skip
        if val not in allowed:
            raise param_error(key, f"{val!r} is not one of {allowed}", keyed=True)
    limits = {}
    for key, val in (("max_force", max_force), ("max_travel", max_travel)):
        if val is not None:
            v = check_real(key, val)
            if not v > 0:
                raise param_error(key, f"{v} is invalid: expected > 0", keyed=True)
            limits[key] = v
    start = {} if user else dict(TABLE2)
    dampers = [p for p in names if p in _DAMPER_KEYS]
    start.update(_damper_start(car, dampers))
    for k, v in (x0 or {}).items():
        if k not in start and not user and k not in _DAMPER_KEYS:
            raise param_error(f"x0.{k}", "unknown gain", keyed=True)
        start[k] = check_real(f"x0.{k}", v)
    for p in dampers:
        if p not in start:
            raise param_error(f"x0.{p}", "is required: the car's curve on that axle is not a "
                              "Damper.bilinear to start from", keyed=True)  # fmt: skip
    box: dict[str, tuple[float, float, bool]] = {}
    for p in names:
        lo, hi, log = ((math.nan, math.nan, False) if user and p not in _DAMPER_KEYS
                       else DEFAULT_BOUNDS[p])  # fmt: skip
        if bounds and p in bounds:
            given = bounds[p]
            if not isinstance(given, (tuple, list)) or len(given) not in (2, 3):
                raise param_error(f"bounds.{p}", f"{given!r} is not (low, high) or "
                                  "(low, high, log)", keyed=True)  # fmt: skip
            lo, hi = (check_real(f"bounds.{p}", b) for b in given[:2])
            log = bool(given[2]) if len(given) == 3 else log and lo > 0
            if log and not lo > 0:
                raise param_error(f"bounds.{p}", f"a log scale needs low > 0, got {lo}",
                                  keyed=True)  # fmt: skip
        if not lo < hi:
            raise param_error(f"bounds.{p}", f"low {lo} must be below high {hi}", keyed=True)
        box[p] = (lo, hi, log)
    for k in (bounds or {}):
        if k not in names:
            raise param_error(
                f"bounds.{k}",
                f"{k!r} is not optimised (params = {list(names)})",
                keyed=True,
            )

    def to_gains(u: np.ndarray) -> dict[str, float]:
        g = dict(start)
        for p, ui in zip(names, np.clip(u, 0.0, 1.0)):
            lo, hi, log = box[p]
            v = (math.exp(math.log(lo) + ui * (math.log(hi) - math.log(lo))) if log
                 else lo + ui * (hi - lo))  # fmt: skip
            g[p] = float(min(max(v, lo), hi))  # exp/log rounding must not leave the box
        return g

    def to_u(g: Mapping[str, float]) -> np.ndarray:
        out = []
        for p in names:
            lo, hi, log = box[p]
            v = min(max(g[p], lo), hi)
            out.append((math.log(v) - math.log(lo)) / (math.log(hi) - math.log(lo)) if log
                       else (v - lo) / (hi - lo))  # fmt: skip
        return np.array(out)

    # one master seed for every evaluation (common random numbers): a Generator is drawn
    # from once here, not once per design
    seed = master_seed(seed)
    search = np.random.default_rng(de_seed if rng is None else rng)
    kwargs = dict(n_roads=n_roads, seed=seed, speed=speed, duration=duration, dt=dt,
                  objective=objective, objective_stat=objective_stat,
                  constraint_stat=constraint_stat, threads=threads)  # fmt: skip
    history: list[dict[str, Any]] = []
    cache: dict[tuple[float, ...], float] = {}
    scale = [1.0]

    def make(g: Mapping[str, float]) -> Any:
        if not user:
            return _controller(controller_type, g)  # type: ignore[arg-type]
        ctrl = controller_factory(dict(g))  # type: ignore[misc]
        if not isinstance(ctrl, _ControlLaw):
            # a wrong factory, not a refused design: re-raised by score, never a penalty
            raise param_error("controller_factory", f"returned {type(ctrl).__name__}, not a "
                              "damperx controller", keyed=True)  # fmt: skip
        return ctrl

    def score(u: np.ndarray) -> float:
        u = np.clip(np.asarray(u, dtype=float), 0.0, 1.0)
        key = tuple(u.tolist())
        if key in cache:
            return cache[key]
        g = to_gains(u)
        row: dict[str, Any] = dict(g)
        try:
            ev = evaluate(_with_dampers(car, g), make(g), road, **kwargs)
        except ParameterError as e:  # UnstableDesignError, StepSizeError, ...
            if e.parameter == "controller_factory":
                raise
            ev = None
            row.update(objective=math.nan, force=math.nan, travel=math.nan,
                       status=f"{type(e).__name__}: {e}")  # fmt: skip
        if ev is None or ev["diverged"] or not math.isfinite(ev["objective"]):
            dist = float(np.linalg.norm(u - anchor[0]))
            f = penalty * scale[0] * (10.0 + dist)
            if ev is not None:
                row.update(ev, status="diverged")
            row.update(penalty=f, feasible=False)
        else:
            viol = 0.0
            if "max_force" in limits:
                viol += max(0.0, ev["force"] / limits["max_force"] - 1.0)
            if "max_travel" in limits:
                viol += max(0.0, ev["travel"] / limits["max_travel"] - 1.0)
            f = ev["objective"] + penalty * scale[0] * viol
            row.update(ev, penalty=f - ev["objective"], feasible=viol == 0.0, status="ok")
        history.append(row)
        cache[key] = f
        return f

    # A start the engine refuses (or that diverges) is replaced by the best valid design of
    # the box centre and a seeded sample of the box, so the search begins somewhere valid.
    anchor = [to_u(start)]
    score(anchor[0])
    if history[-1]["status"] != "ok":
        trial = [np.full(len(names), 0.5), *search.random((20 * len(names), len(names)))]
        for u in trial:
            score(u)
            if history[-1]["status"] == "ok":
                break
        ok = [r for r in history if r["status"] == "ok"]
        if ok:
            best0 = min(ok, key=lambda r: r["objective"] + r["penalty"])
            anchor[0] = to_u(best0)
    valid = [r for r in history if r["status"] == "ok"]
    if valid:
        scale[0] = max(valid[-1]["objective"], 1e-12)
        cache.clear()
    u0 = anchor[0]
    opts: dict[str, Any] = {}
    if method == "nelder-mead":
        if maxiter:
            opts["maxiter"] = maxiter
        res = so.minimize(score, u0, method="Nelder-Mead", bounds=[(0.0, 1.0)] * len(names),
                          options={"xatol": tol, "fatol": tol * scale[0], **opts})  # fmt: skip
    elif method == "powell":
        if maxiter:
            opts["maxiter"] = maxiter
        res = so.minimize(score, u0, method="Powell", bounds=[(0.0, 1.0)] * len(names),
                          options={"xtol": tol, "ftol": tol, **opts})  # fmt: skip
    elif method == "cobyla":
        if maxiter:
            opts["maxiter"] = maxiter
        res = so.minimize(score, u0, method="COBYLA", bounds=[(0.0, 1.0)] * len(names),
                          options={"rhobeg": 0.1, "tol": tol, **opts})  # fmt: skip
    else:
        # scipy >= 1.15 takes the Generator as rng= (SPEC 7), older versions as seed=
        key = ("rng" if "rng" in inspect.signature(so.differential_evolution).parameters
               else "seed")  # fmt: skip
        # without rng, de_seed exactly as before (an int seed=, scipy's legacy stream)
        given = {"seed": de_seed} if rng is None else {key: search}
        res = so.differential_evolution(score, [(0.0, 1.0)] * len(names), popsize=popsize,
                                        tol=tol, maxiter=maxiter or 100, x0=u0, polish=False,
                                        **given)  # fmt: skip
    hist = pd.DataFrame(history)
    feasible = hist[hist["feasible"]]
    if feasible.empty:
        ok = hist[hist["status"] == "ok"]
        key = "params"
        if not ok.empty:
            worst = ok.loc[ok["penalty"].idxmin()]
            key = ("max_travel" if "max_travel" in limits
                   and worst["travel"] > limits["max_travel"] else "max_force")  # fmt: skip
        raise param_error(
            key,
            f"no feasible design found in {len(hist)} evaluations: every one broke "
            f"a limit ({limits}) or was refused/diverged; loosen it or change x0/bounds",
            keyed=True,
        )
    best = feasible.loc[feasible["objective"].idxmin()]
    kept = start if user else (*_PARAMS[controller_type], *(k for k in start if k in _DAMPER_KEYS))
    gains = {p: float(best[p]) for p in kept}
    if user:
        eff: dict[str, float] = {}
    elif controller_type == "lmfc":
        gains["bm"] = -gains["am"]
        s = gains["km"] - gains["am"] * gains["kd"] / gains["kp"]
        eff = {"kp": s * gains["kp"], "kd": s * gains["kd"]}
    elif controller_type == "pd":
        eff = {"kp": gains["kp"], "kd": gains["kd"]}
    else:
        eff = {}
    return OptimizeResult(
        gains=gains,
        controller=make(gains),
        objective=float(best["objective"]),
        force=float(best["force"]),
        travel=float(best["travel"]),
        feasible=True,
        effective_pd=eff,
        n_evaluations=len(hist),
        history=hist,
        scipy=res,
        car=_with_dampers(car, gains),
    )


def pareto(
    force_limits: Sequence[float],
    car: Any = None,
    road: Any = None,
    controller_type: str | None = None,
    **kwargs: Any,
) -> Any:
    """The comfort vs peak-force Pareto front: :func:`optimize` under each force limit.

    Limits run from the loosest to the tightest, each warm-started from the previous optimum.

    Parameters
    ----------
    force_limits : sequence of float
        Peak-force limits, N.
    car, road, controller_type, **kwargs
        As for :func:`optimize` (``max_force`` is taken from ``force_limits``).

    Returns
    -------
    pandas.DataFrame
        One row per limit: ``max_force``, ``objective``, ``force``, ``travel``, the gains,
        ``n_evaluations``; sorted by ``max_force``; units in ``attrs["units"]``.
    """
    import pandas as pd

    if "max_force" in kwargs:
        raise param_error("max_force", "pareto takes the limits from force_limits", keyed=True)
    limits = sorted((check_real("force_limits", f) for f in force_limits), reverse=True)
    if not limits:
        raise param_error("force_limits", "give at least one limit", keyed=True)
    rows = []
    x0 = kwargs.pop("x0", None)
    for lim in limits:
        r = optimize(car, road, controller_type, max_force=lim, x0=x0, **kwargs)
        rows.append({"max_force": lim, "objective": r.objective, "force": r.force,
                     "travel": r.travel, **r.gains, "n_evaluations": r.n_evaluations})  # fmt: skip
        x0 = {k: v for k, v in r.gains.items()
              if k != "bm" or kwargs.get("controller_factory") is not None}  # fmt: skip
    out = pd.DataFrame(rows).sort_values("max_force").reset_index(drop=True)
    objective = kwargs.get("objective", "seat_aw")
    out.attrs["units"] = {c: metric_unit(c) for c in out.columns
                          if c not in ("max_force", "objective", "force", "travel")}  # fmt: skip
    out.attrs["units"].update(max_force="N", objective=metric_unit(objective), force="N",
                              travel="m")  # fmt: skip
    return out
