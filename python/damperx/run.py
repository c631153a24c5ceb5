"""Single runs: :func:`simulate` and the :class:`Run` it returns. pandas is imported when a
table is asked for (``import damperx`` stays light)."""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np

from . import _native
from .controllers import CONTROL_LAWS, Controller, Reference
from .actuator import ACTUATORS, Actuator, SemiActiveDamper, SensorNoise
from .errors import DivergenceError, ModelValidityWarning, check_int, check_real, param_error
from .roads import BumpRoad, FlatRoad, ISO8608Road, ProfileRoad, SineRoad
from .facts import CORNERS, DEFAULT_SEAT, STATE_NAMES
from .labelled import attrs_of, dataset, state_units
from .seeding import SeedLike
from .spec import _expect, batch_spec, divergence_text, hardware_spec, naming_dt
from .vehicle import Vehicle

__all__ = ["simulate", "Run", "STATE_NAMES", "CORNERS"]


Road = FlatRoad | SineRoad | BumpRoad | ProfileRoad | ISO8608Road


class Run:
    """Every sample of one simulated run (read-only numpy arrays).

    Attributes
    ----------
    t : ndarray, shape (n+1,)
        Sample times, s.
    states : ndarray, shape (n+1, 14)
        Plant states in MODEL.md's order (see ``damperx.STATE_NAMES``): heave m, pitch and
        roll rad, wheel displacements m, and their rates.
    reference_model : ndarray, shape (n+1, 3)
        LMFC reference-model states (zeros for other controllers).
    forces : ndarray, shape (n+1, 4)
        Actuator force at fl, fr, rl, rr, N (positive pushes the body up).
    road : ndarray, shape (n+1, 4)
        Road height under each corner, m.
    body_accel : ndarray, shape (n+1, 3)
        Heave acceleration m/s^2, pitch and roll accelerations rad/s^2.
    suspension_travel : ndarray, shape (n+1, 4)
        Body-to-wheel deflection at each corner, m (positive extension).
    tyre_load : ndarray, shape (n+1, 4)
        Dynamic tyre load, N (positive compression beyond static): the force the tyre exerts,
        so on a ``tyre="unilateral"`` car never below ``-vehicle.static_wheel_load`` (the
        wheel in the air). The total tyre force is ``static_wheel_load + tyre_load``.
    controller_states : ndarray, shape (n+1, order)
        States of an :class:`~damperx.LTIController` (width 0 for the built-in controllers).
    """

    def __init__(self, data: dict[str, np.ndarray], meta: dict[str, Any]) -> None:
        for key, arr in data.items():
            arr.flags.writeable = False
            setattr(self, key, arr)
        self.meta = meta

    t: np.ndarray
    states: np.ndarray
    reference_model: np.ndarray
    forces: np.ndarray
    road: np.ndarray
    body_accel: np.ndarray
    suspension_travel: np.ndarray
    tyre_load: np.ndarray
    controller_states: np.ndarray

    @property
    def tire_force(self) -> np.ndarray:
        """Deprecated name of :attr:`tyre_load` (one spelling per concept, the engine's)."""
        warnings.warn("Run.tire_force is deprecated: it is now Run.tyre_load", DeprecationWarning,
                      stacklevel=2)  # fmt: skip
        return self.tyre_load

    @property
    def heave(self) -> np.ndarray:
        """Body heave at the CG, m (view of ``states[:, 0]``)."""
        return self.states[:, 0]

    @property
    def pitch(self) -> np.ndarray:
        """Pitch, rad, positive nose down (view of ``states[:, 2]``)."""
        return self.states[:, 2]

    @property
    def roll(self) -> np.ndarray:
        """Roll, rad, positive left side up (view of ``states[:, 4]``)."""
        return self.states[:, 4]

    @property
    def wheels(self) -> np.ndarray:
        """Wheel displacements fl, fr, rl, rr, m (view, shape (n+1, 4))."""
        return self.states[:, 6::2]

    def to_dataframe(self) -> Any:
        """All traces as a pandas DataFrame indexed by time ``t`` (s); units in
        ``attrs["units"]``."""
        import pandas as pd

        cols: dict[str, np.ndarray] = {}
        for i, name in enumerate(STATE_NAMES):
            cols[name] = self.states[:, i]
        for j, name in enumerate(("heave", "pitch", "roll")):
            cols[f"{name}_accel"] = self.body_accel[:, j]
            cols[f"xm_{name}"] = self.reference_model[:, j]
        for i, c in enumerate(CORNERS):
            cols[f"force_{c}"] = self.forces[:, i]
            cols[f"road_{c}"] = self.road[:, i]
            cols[f"travel_{c}"] = self.suspension_travel[:, i]
            cols[f"tyre_load_{c}"] = self.tyre_load[:, i]
        df = pd.DataFrame(cols, index=pd.Index(self.t, name="t"))
        units = dict(zip(STATE_NAMES, state_units(STATE_NAMES)))
        for j, name in enumerate(("heave", "pitch", "roll")):
            units[f"{name}_accel"] = "m/s^2" if j == 0 else "rad/s^2"
            units[f"xm_{name}"] = "m" if j == 0 else "rad"
        for c in CORNERS:
            units.update({f"force_{c}": "N", f"road_{c}": "m", f"travel_{c}": "m",
                          f"tyre_load_{c}": "N"})  # fmt: skip
        df.attrs["units"] = {k: units[k] for k in df.columns}
        return df

    def to_xarray(self) -> Any:
        """Every trace as a labelled ``xarray.Dataset``: dims ``time`` (s), ``corner``,
        ``state``, SI units in each variable's ``attrs["units"]`` (see
        :mod:`damperx.labelled`); a batch road or seeded random road also has the scalar
        coordinate ``road`` (its number), so ``xarray.concat(runs, "road")`` stacks runs as
        ``Batch.traces()`` does.

        Raises
        ------
        MissingDependencyError
            When xarray is not installed (``pip install 'damperx[xarray]'``).
        """
        arrays = {q: getattr(self, q) for q in ("states", "forces", "road", "body_accel",
                                                 "suspension_travel", "tyre_load",
                                                 "reference_model") if hasattr(self, q)}  # fmt: skip
        keep = ("controller", "road", "speed", "duration", "dt", "seed", "actuator",
                "sensor_noise", "warmup", "seat")  # fmt: skip
        meta = {k: self.meta.get(k) for k in keep}
        if isinstance(meta["road"], int):  # a replayed road's number: the `road` coordinate
            meta.pop("road")
        ds = dataset(arrays, self.t, None, STATE_NAMES, attrs_of(meta))
        if "road_index" in self.meta:
            ds = ds.assign_coords(road=int(self.meta["road_index"]))
            ds["road"].attrs.update(units="1", long_name="road number in the seeded sequence")
        return ds

    def comfort(
        self, seat: tuple[float, float] | None = None, warmup: float | None = None
    ) -> dict[str, Any]:
        """ISO 2631-1 comfort of this run, as the comfort columns of :func:`damperx.batch`.

        The body accelerations are fed to the same Rust code the batch streams: the seat
        vertical acceleration ``heave_accel - x pitch_accel + y roll_accel`` weighted by Wk
        (and by Wf for the MSDV), pitch and roll accelerations by We, the filters running from
        t = 0 (from rest, or for a random road started stationary from the stationary state
        ``meta["filter_start"]`` holds) and the statistics from the end of the warm-up. For a
        replayed batch road, with the batch's seat and warm-up, the result is bit-identical to
        its row of ``batch.metrics``.

        Parameters
        ----------
        seat : (float, float), optional
            Seat position ahead of and to the left of the CG, m; ``meta["seat"]`` when the run
            carries one, else the driver's seat ``damperx.DEFAULT_SEAT`` = (0.2, 0.37), the
            batch default.
        warmup : float, optional
            Time excluded from the statistics, s (rounded to whole steps);
            ``meta["warmup"]`` for a replayed batch road (the batch's warm-up), else 0.

        Returns
        -------
        dict
            ``seat_aw``, ``seat_vdv``, ``seat_mtvv``, ``seat_crest_factor``, ``seat_peak``
            (m/s^2; VDV m/s^1.75), ``pitch_aw``, ``roll_aw`` (rad/s^2), ``vibration_total``
            (m/s^2), ``msdv`` (m/s^1.5), ``comfort_level`` (band index) and ``comfort`` (the
            ISO 2631-1 Annex C label; see ``damperx.comfort.comfort_reaction``).

        Raises
        ------
        ParameterError
            ``seat`` not two finite numbers; ``warmup`` negative or non-finite.
        """
        if seat is None:
            seat = self.meta.get("seat", DEFAULT_SEAT)
        if warmup is None:
            warmup = self.meta.get("warmup", 0.0)
        try:
            pos = (check_real("seat", seat[0]), check_real("seat", seat[1]))
            ok = len(seat) == 2 and all(np.isfinite(pos))
        except (TypeError, IndexError, KeyError):
            ok = False
        if not ok:
            raise param_error("seat", f"seat = {seat!r} is invalid: expected (x, y), finite, in m")
        with naming_dt(float(self.meta["dt"])):
            out = dict(
                _native.comfort_of_accels(
                    self.body_accel, float(self.meta["dt"]), pos, check_real("warmup", warmup),
                    self.meta.get("filter_start"),
                )
            )
        labels = _native.comfort_labels()
        level = out["comfort_level"]
        out["comfort"] = labels[int(level)] if np.isfinite(level) else ""
        return out

    def __repr__(self) -> str:
        return (
            f"Run({self.meta.get('controller', '?')}, {self.t.size} samples, "
            f"t = 0..{self.t[-1]:g} s)"
        )


def _warn_liftoff(fraction: Any, where: Any, stacklevel: int, car: Any = None,
                  study: bool = False) -> None:  # fmt: skip
    """Warn (:class:`ModelValidityWarning`) if a linear tyre pulled.

    ``fraction`` is ``(n, 4)``, the share of time each corner's total tyre force was <= 0, of
    runs on a linear tyre; ``where`` names each run (``"road 3"``), or is None for one run.
    ``car`` is the Vehicle of the run, or a callable giving that of run i: passive dampers
    are advised only where the worst run's car lacks them. ``study`` words the remedies as a
    study's keys (``[vehicle] tyre``) instead of ``Vehicle(...)`` arguments.
    """
    frac = np.asarray(fraction, dtype=float).reshape(-1, 4)
    if frac.size == 0 or not np.any(frac > 0):  # NaN (diverged) rows compare False
        return
    pulled = np.nan_to_num(frac, nan=0.0)
    row, corner = np.unravel_index(int(np.argmax(pulled)), pulled.shape)
    worst = f"liftoff_fraction_{CORNERS[corner]} = {pulled[row, corner]:.3g}"
    if where is None:
        at = f"{worst} of the run"
    else:
        n = int(np.count_nonzero(np.any(pulled > 0, axis=1)))
        at = f"{worst} on {where[row]} (the worst of {n} run(s) where it pulls)"
    vehicle = car(int(row)) if callable(car) else car
    missing = []
    if vehicle is not None:  # an axle whose damper curve (damper_front/rear) damps has dampers
        front, rear = vehicle.damped_axles
        missing = [k for k, zero in (("csf", not front), ("csr", not rear),
                                     ("ct", vehicle.ct == 0)) if zero]  # fmt: skip
    if study:
        remedy = 'let the wheel leave the road with tyre = "unilateral" in [vehicle]'
    else:
        remedy = 'let the wheel leave the road with Vehicle(..., tyre="unilateral")'
    if missing:
        remedy += f", or keep it down with passive dampers ({', '.join(missing)}, now 0)"
    warnings.warn(
        f"the linear tyre pulls the wheel onto the road, outside the model's validity: {at}; "
        f"{remedy}",
        ModelValidityWarning,
        stacklevel=stacklevel + 1,
    )


def _run_liftoff(run: Run) -> Any:
    """Share of a run's samples in which each corner's total tyre force is <= 0."""
    load = np.asarray(run.meta["vehicle"].static_wheel_load)
    return np.mean(load + run.tyre_load <= 0.0, axis=0)


def simulate(
    vehicle: Vehicle,
    controller: Controller,
    road: Road,
    speed: float,
    duration: float,
    dt: float = 1e-3,
    reference: Reference | None = None,
    initial_state: Any = None,
    actuator: Actuator | SemiActiveDamper | None = None,
    sensor_noise: SensorNoise | None = None,
    noise_seed: SeedLike = 0,
    seed: SeedLike = 0,
    road_index: int = 0,
    start: str | None = None,
) -> Run:
    """Simulate one run of the full car at constant speed with fixed-step RK4.

    Parameters
    ----------
    vehicle : Vehicle
    controller : Passive, PD or LMFC
    road : FlatRoad, SineRoad, BumpRoad, ProfileRoad or ISO8608Road
        The rear axle sees the same tracks delayed by ``vehicle.wheelbase / speed``. A random
        road is road ``road_index`` of master seed ``seed``, the very road
        ``damperx.batch(..., seed=seed)`` drives as row ``road_index``.
    speed : float
        Forward speed, m/s (> 0).
    duration : float
        Simulated time, s (> 0); rounded up to whole steps.
    dt : float
        RK4 step, s. Refused when outside RK4's stability region for the fastest
        closed-loop mode (the wheel hop, ~9.4 Hz, for the paper's car), when the car crosses
        the road's shortest wavelength in fewer than ``MIN_STEPS_PER_PERIOD`` = 8 steps
        (``dt <= wavelength / (8 speed)``; a bump's wavelength is twice its ramp, a profile's
        twice its smallest spacing), and when it does not resolve the sensor-noise band
        (``dt <= 1 / (8 bandwidth)``).
    reference : Reference, optional
        Heave/pitch/roll demand that LMFC follows (ignored by the PD and passive laws).
    initial_state : array_like, shape (14,), optional
        Initial deviation from static equilibrium on a road of height 0; by default zeros, and
        on a :class:`~damperx.ProfileRoad` the car's static equilibrium on the heights under
        its wheels at t = 0 (zeros with its default ``datum="start"``).
    actuator : Actuator or SemiActiveDamper, optional
        Force saturation, lag and rate limit; the paper's ideal actuator by default.
    sensor_noise : SensorNoise, optional
        Band-limited noise on the measured body states, seeded by ``noise_seed`` (on a random road:
        stream ``road_index`` of ``noise_seed``, so ``noise_seed=seed`` is a batch's row).
    seed : int, numpy.random.SeedSequence or Generator, optional
    road_index : int, optional
        Master seed (as :func:`damperx.batch` takes it, see :mod:`damperx.seeding`) and road
        number of an ``ISO8608Road`` (refused for fixed roads, which have no randomness to
        seed). The run has no warm-up: it equals ``batch(..., seed=seed,
        first_road=road_index, warmup=0, start=start).replay(road_index)``.
    start : {None, "stationary", "rest"}
        Initial state, as in :func:`damperx.batch`: on a random road None means stationary
        where every closed-loop mode decays (rest otherwise); on a fixed road None means
        rest, and ``"stationary"`` is the periodic steady state of a sine road (rest on a flat
        one; refused for bumps and measured profiles, which have none).

    Returns
    -------
    Run

    Raises
    ------
    ParameterError
        Any invalid input, named; ``StepSizeError`` for too large a step, ``TooLargeError``
        when the traces would not fit in memory, ``UnstableDesignError`` for a closed loop
        with a growing mode (checked before any step).
    DivergenceError
        If the state becomes non-finite or leaves every plausible bound.

    Warns
    -----
    ModelValidityWarning
        On a ``tyre="linear"`` car whose total tyre force (static wheel load plus
        ``tyre_load``) is <= 0 at some sample: the linear tyre pulled, so the run is outside
        the model's validity. The message names the worst corner's share of the run.
    """
    _expect("vehicle", vehicle, (Vehicle,))
    _expect("controller", controller, CONTROL_LAWS)
    if actuator is not None:
        _expect("actuator", actuator, ACTUATORS)
    if sensor_noise is not None:
        _expect("sensor_noise", sensor_noise, (SensorNoise,))
    _expect("road", road, (FlatRoad, SineRoad, BumpRoad, ProfileRoad, ISO8608Road))
    if isinstance(road, ISO8608Road):
        run = _random_road_run(vehicle, controller, road, speed, duration, dt, reference,
                               initial_state, actuator, sensor_noise, noise_seed, seed,
                               road_index, start)  # fmt: skip
        if vehicle.tyre == "linear":
            _warn_liftoff(_run_liftoff(run), None, stacklevel=2, car=vehicle)
        return run
    if start not in (None, "stationary", "rest"):
        raise param_error(
            "start",
            f"start = {start!r} is invalid: expected 'stationary', 'rest' or None",
        )
    for name, value in (("seed", seed), ("road_index", road_index)):
        if not (isinstance(value, (int, np.integer)) and value == 0):
            raise param_error(
                name,
                f"{name} = {value!r} is invalid: only an ISO8608Road is seeded (got {road!r})",
            )
    if reference is not None:
        _expect("reference", reference, (Reference,))
    speed = check_real("speed", speed)
    duration = check_real("duration", duration)
    dt = check_real("dt", dt)
    if isinstance(road, ProfileRoad):
        road._check_extent(speed * duration, stacklevel=4)
    init = None
    if initial_state is not None:
        init = np.ascontiguousarray(initial_state, dtype=np.float64).reshape(-1)
    with naming_dt(dt):
        data = _native.simulate(
            vehicle._to_native(),
            controller._to_native(),
            road._to_native(),
            speed,
            duration,
            dt,
            None if reference is None else reference._to_native(),
            init,
            hardware_spec(actuator, sensor_noise, noise_seed),
            "rest" if start is None else start,
        )
    meta = {
        "vehicle": vehicle,
        "controller": controller,
        "road": road,
        "speed": speed,
        "duration": duration,
        "dt": dt,
        "actuator": actuator,
        "sensor_noise": sensor_noise,
    }
    run = Run(data, meta)
    if vehicle.tyre == "linear":
        _warn_liftoff(_run_liftoff(run), None, stacklevel=2, car=vehicle)
    return run


def _random_road_run(
    vehicle: Vehicle,
    controller: Controller,
    road: ISO8608Road,
    speed: Any,
    duration: Any,
    dt: Any,
    reference: Any,
    initial_state: Any,
    actuator: Any,
    sensor_noise: Any,
    noise_seed: Any,
    seed: Any,
    road_index: Any,
    start: Any,
) -> Run:
    """One generated road, run through the batch engine's replay (the road generator lives
    there), so it is bit-identical to that road's row of a batch."""
    road_index = check_int("road_index", road_index, 0)

    for name, value in (("reference", reference), ("initial_state", initial_state)):
        if value is not None:
            raise param_error(
                name,
                f"{name}: not supported on an ISO8608Road run (random roads start at rest "
                "or stationary, with no demand); use a ProfileRoad of the generated tracks "
                "instead",
            )
    spec, *_ = batch_spec(vehicle, controller, road, 1, seed, speed, duration, dt,
                           [], 1, 0.0, DEFAULT_SEAT, 1, road_index, actuator,
                           sensor_noise, noise_seed, start, 4)  # fmt: skip
    with naming_dt(spec["dt"]):
        data = _native.replay(spec, 0)
    data.pop("metrics")
    diverged = divergence_text(data.pop("diverged"))
    if diverged:
        raise DivergenceError(f"simulation {diverged}")
    filter_start = data.pop("filter_start", None)
    meta = {
        "vehicle": vehicle,
        "controller": controller,
        "road": road,
        "speed": spec["speeds"][0],
        "duration": spec["duration"],
        "dt": spec["dt"],
        "actuator": actuator,
        "sensor_noise": sensor_noise,
        "seed": spec["seed"],
        "road_index": spec["first_road"],
        "start": spec["resolved_start"],
    }
    if filter_start is not None:  # its comfort filters' stationary start (Run.comfort)
        meta["filter_start"] = tuple(filter_start)
    return Run(data, meta)
