"""Physical limits (issue 9, section 2): a unilateral tyre that lets the wheel leave the road,
a travel limit with bump stops, their metrics and the linear tyre's validity warning.

What each test compares with:
- lift-off and landing: the exact piecewise-linear solution (scipy.linalg.expm of the closed
  loop written from MODEL.md in conftest, augmented with the ramp input) and its events found by
  root-finding; energy through flight from MODEL.md's energies;
- bump stops: MODEL.md's stop force at t = 0 (accelerations from the formula), and a
  scipy ``solve_ivp`` integration (DOP853, rtol 1e-11) of a derivative written here;
- metrics: counts made with numpy on the recorded traces, and a road whose contact losses
  are known;
- absent features: the unlimited, linear run, bit for bit (and other threads / lane widths).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import closed_loop, geometry
from scipy.integrate import solve_ivp
from scipy.linalg import expm
from scipy.optimize import brentq

import damperx

G = 9.80665  # the engine's gravity (MODEL.md writes 9.81; the loads differ by 0.03 %)
V = 20.0
# Left track: flat, then down 5 cm over 0.5 m (2 m/s vertical at 20 m/s), then flat. The ramp
# starts at t = 0.1 s and ends at t = 0.125 s, both step boundaries at the dt used here, so
# the road's kinks fall between steps. The rear wheels reach it at 0.255 s.
T0, T1 = 2.0 / V, 2.5 / V
RAMP = damperx.ProfileRoad(x=[-10.0, 2.0, 2.5, 60.0], left=[0.0, 0.0, -0.05, -0.05],
                           right=[0.0, 0.0, 0.0, 0.0])  # fmt: skip
UNILATERAL = damperx.Vehicle(tyre="unilateral")


def bits(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)


def test_static_wheel_load_is_the_moment_balance() -> None:
    # compares with: MODEL.md's static loads, W_f = ms g b / (2 L) + mu g, W_r with a for b
    car = damperx.Vehicle()
    L = car.a + car.b
    wf = car.ms * G * car.b / (2 * L) + car.mu * G
    wr = car.ms * G * car.a / (2 * L) + car.mu * G
    np.testing.assert_allclose(car.static_wheel_load, [wf, wf, wr, wr], rtol=1e-14)
    assert round(wf) == 4612 and round(wr) == 3900  # MODEL.md: 4,614 and 3,902 at g = 9.81


# --- the exact solution of the ramp: contact, flight of the front-left wheel, contact ---------


class ExactRamp:
    """The passive, undamped paper car driven over RAMP, solved exactly.

    Both phases are linear: in contact the loop of MODEL.md (conftest.closed_loop); in flight
    the front-left tyre is gone, its wheel carrying -F_fl and the lost static support -W_fl.
    The inputs are linear in t between the ramp's corners, so each piece is one matrix
    exponential of the loop augmented with (1, t - t0). Events are the zeros of the total
    front-left tyre force g = W + kt (zr - zu).
    """

    def __init__(self, car: damperx.Vehicle) -> None:
        self.car = car
        cl = closed_loop(car, damperx.Passive())
        self.A, self.B = cl["A"], cl["B"]
        self.W = np.array(car.static_wheel_load)
        kt, mu = car.kt, car.mu
        self.A_fly, self.B_fly, self.c_fly = self.A.copy(), self.B.copy(), np.zeros(14)
        self.A_fly[7, 6] += kt / mu  # the tyre's -kt/mu on zu_fl removed
        self.B_fly[7, 0] = self.B_fly[7, 4] = 0.0  # and its road input
        self.c_fly[7] = -self.W[0] / mu
        self.t_lift = brentq(lambda t: self.g(self.piece(np.zeros(14), T0, t, False), t),
                             T0 + 1e-4, T1)  # fmt: skip
        self.x_lift = self.piece(np.zeros(14), T0, self.t_lift, False)
        assert self.g(self.piece(self.x_lift, self.t_lift, T1, True), T1) < 0  # still flying
        self.x_t1 = self.piece(self.x_lift, self.t_lift, T1, True)
        self.t_land = brentq(lambda t: self.g(self.piece(self.x_t1, T1, t, True), t),
                             T1, T1 + 0.05)  # fmt: skip
        self.x_land = self.piece(self.x_t1, T1, self.t_land, True)

    @staticmethod
    def road(t: float) -> tuple[float, float]:
        """Front-left road height (m) and rate (m/s); every other corner is flat until 0.255 s."""
        if t <= T0:
            return 0.0, 0.0
        if t < T1:
            return -0.1 * V * (t - T0), -0.1 * V
        return -0.05, 0.0

    def g(self, x: np.ndarray, t: float) -> float:
        return self.W[0] + self.car.kt * (self.road(t)[0] - x[6])

    def piece(self, x0: np.ndarray, t0: float, t: float, flying: bool) -> np.ndarray:
        """X(t) from X(t0) = x0, the road linear on [t0, t] (no ramp corner inside)."""
        A, B, c = (self.A_fly, self.B_fly, self.c_fly) if flying else (self.A, self.B, 0.0)
        height = self.road(t0)[0]
        rate = -0.1 * V if T0 <= t0 < T1 else 0.0
        p, q = np.zeros(14), np.zeros(14)
        p[0], p[4], q[0] = height, rate, rate
        M = np.zeros((16, 16))
        M[:14, :14] = A
        M[:14, 14] = B @ p + c
        M[:14, 15] = B @ q
        M[15, 14] = 1.0
        return (expm(M * (t - t0)) @ np.concatenate([x0, [1.0, 0.0]]))[:14]

    def state(self, t: float) -> np.ndarray:
        """The exact state at t (up to the second lift-off, ~0.2 s)."""
        if t <= T0:
            return np.zeros(14)
        if t <= self.t_lift:
            return self.piece(np.zeros(14), T0, t, False)
        if t <= T1:
            return self.piece(self.x_lift, self.t_lift, t, True)
        if t <= self.t_land:
            return self.piece(self.x_t1, T1, t, True)
        return self.piece(self.x_land, self.t_land, t, False)

    def derivative(self, t: float, flying: bool) -> np.ndarray:
        x = self.state(t)
        height, rate = self.road(t)
        w = np.zeros(14)
        w[0], w[4] = height, rate
        if flying:
            return self.A_fly @ x + self.B_fly @ w + self.c_fly
        return self.A @ x + self.B @ w

    def kink_velocity_error(self, dt: float) -> float:
        """Bound on RK4's wheel-velocity error after the lift-off and the landing.

        The tyre force is continuous but its slope jumps at a contact change, by
        J = kt |dzr - dzu| / mu in the wheel's jerk. Over the step holding the change RK4 is
        a Simpson rule on a kinked integrand: its error is at most J h^2 / 24 (h the step);
        J h^2 / 12 per event leaves a factor of 2 for the state-dependent stages. Smooth
        stretches add O(h^4), negligible here.
        """
        kt, mu = self.car.kt, self.car.mu
        j_lift = kt / mu * abs(self.road(self.t_lift)[1] - self.x_lift[7])
        j_land = kt / mu * abs(self.road(self.t_land)[1] - self.x_land[7])
        return (j_lift + j_land) * dt**2 / 12.0


@pytest.fixture(scope="module")
def exact() -> ExactRamp:
    return ExactRamp(UNILATERAL)


def crossing(t: np.ndarray, g: np.ndarray, k: int) -> float:
    """Linear interpolation of the zero of g between samples k-1 and k."""
    return float(t[k - 1] + (t[k] - t[k - 1]) * g[k - 1] / (g[k - 1] - g[k]))


@pytest.mark.parametrize("dt", [1e-3, 5e-4])
def test_liftoff_and_landing_match_the_exact_solution(exact: ExactRamp, dt: float) -> None:
    run = damperx.simulate(UNILATERAL, damperx.Passive(), RAMP, V, 0.2, dt=dt)
    W = exact.W
    total = W + run.tyre_load
    # the unilateral tyre never pulls; in the air its force is exactly zero
    assert total.min() == 0.0
    airborne = total <= 0.0
    assert not airborne[:, 1:].any(), "only the front-left wheel flies before 0.2 s"
    k = int(np.argmax(airborne[:, 0]))
    kd = k + int(np.argmax(~airborne[k:, 0]))
    # the first airborne sample is the first sample after the exact lift-off instant
    assert run.t[k - 1] < exact.t_lift <= run.t[k] + 1e-12, (run.t[k], exact.t_lift)
    # the engine's own (linear) tyre expression crosses zero where the exact one does, to the
    # interpolation error h^2 max|g''| / (8 |g'|) (a factor 2 over it allowed)
    g_lin = W[0] + exact.car.kt * (run.road[:, 0] - run.states[:, 6])
    g1 = exact.car.kt * (exact.road(exact.t_lift)[1] - exact.x_lift[7])
    g2 = max(exact.car.kt * abs(exact.derivative(exact.t_lift + s, f)[7])
             for s, f in ((-1e-9, False), (1e-9, True)))  # fmt: skip
    assert abs(crossing(run.t, g_lin, k) - exact.t_lift) <= dt**2 * g2 / (4 * abs(g1))
    # trajectory through flight and landing: within RK4's error at the two contact changes
    ref = np.array([exact.state(t) for t in run.t])
    dv = exact.kink_velocity_error(dt)
    dz = dv * (run.t[-1] - exact.t_lift)
    err = np.abs(run.states - ref).max(axis=0)
    assert err[7] <= dv, (err[7], dv)
    assert err[6] <= dz, (err[6], dz)
    # landing: the wheel is back on the road where the exact solution says, within the time
    # its position error and the interpolation take
    gd1 = exact.car.kt * abs(exact.x_land[7])
    gd2 = max(exact.car.kt * abs(exact.derivative(exact.t_land + s, f)[7])
              for s, f in ((-1e-9, True), (1e-9, False)))  # fmt: skip
    tol = dz * exact.car.kt / gd1 + dt**2 * gd2 / (4 * gd1)
    assert abs(crossing(run.t, g_lin, kd) - exact.t_land) <= tol, (exact.t_land, tol)
    # force balance at landing: the tyre takes up load from zero, no impulse; its force at the
    # first sample back on the road is the exact one, to kt times the position error
    assert abs(total[kd, 0] - exact.g(exact.state(run.t[kd]), run.t[kd])) <= exact.car.kt * dz


def energy(car: damperx.Vehicle, x: np.ndarray, zr: np.ndarray) -> np.ndarray:
    """Mechanical energy (J) of the car about static equilibrium on a unilateral tyre.

    Kinetic + suspension springs + per tyre V(y), y = zu - zr: 1/2 kt y^2 on the road
    (y <= W/kt) and W y - W^2 / (2 kt) in the air, where the wheel has lost the static support
    W, a constant force whose potential is W zu (the gravity work of the flying wheel). V is
    continuous with its slope at the contact point, so without dampers and on a road that does
    not move, this is conserved through lift-off, flight and landing.
    """
    x, zr = np.atleast_2d(x), np.atleast_2d(zr)
    lever, side, k, _ = geometry(car)
    W = np.array(car.static_wheel_load)
    kinetic = 0.5 * (car.ms * x[:, 1] ** 2 + car.iyy * x[:, 3] ** 2 + car.ixx * x[:, 5] ** 2
                     + car.mu * (x[:, 7::2] ** 2).sum(axis=1))  # fmt: skip
    d = x[:, [0]] + lever * x[:, [2]] + side * x[:, [4]] - x[:, 6::2]
    y = x[:, 6::2] - zr
    tyre = np.where(y <= W / car.kt, 0.5 * car.kt * y**2, W * y - W**2 / (2 * car.kt))
    return kinetic + 0.5 * (k * d**2).sum(axis=1) + tyre.sum(axis=1)


@pytest.mark.parametrize("dt", [1e-3, 5e-4])
def test_energy_is_conserved_through_flight_and_landing(exact: ExactRamp, dt: float) -> None:
    # From the ramp's foot (T1) no road moves until the rear axle reaches it: the flight's end
    # and the landing conserve the energy. The reference is the exact solution's energy.
    zr = np.array([-0.05, 0.0, 0.0, 0.0])
    e1 = energy(exact.car, exact.x_t1, zr)[0]
    # the exact solution keeps it, through the landing (checks the energy formula itself)
    for t in (exact.t_land, 0.15, 0.2):
        assert abs(energy(exact.car, exact.state(t), zr)[0] / e1 - 1) < 1e-9
    run = damperx.simulate(UNILATERAL, damperx.Passive(), RAMP, V, 0.2, dt=dt)
    window = run.t >= T1 - 1e-12
    assert (run.road[window] == zr).all()
    e = energy(exact.car, run.states[window], run.road[window])
    # RK4's error at a contact change leaves the wheel's velocity off by <= dv (see
    # kink_velocity_error), so the energy by <= mu |v| dv per event; the smooth stretches
    # drift by O(h^4), far below that.
    mu = exact.car.mu
    dv = exact.kink_velocity_error(dt)
    tol = mu * (abs(exact.x_lift[7]) + abs(exact.x_land[7])) * dv
    assert np.abs(e - e1).max() <= tol, (np.abs(e - e1).max(), tol, e1)
    # the tolerance is far below the gravity work of the flight, which a flying wheel without
    # its -W (or still held by its tyre) would get wrong
    work = exact.W[0] * abs(exact.x_land[6] - exact.x_lift[6])
    assert tol < 0.01 * work < 0.01 * e1


# --- bump stops ---------------------------------------------------------------------------


LIMITED = damperx.Vehicle(travel_limit=0.02)


def stop_force(car: damperx.Vehicle, d: np.ndarray) -> np.ndarray:
    """MODEL.md: -k_bs (d - d_max) past d > d_max, -k_bs (d + d_max) past d < -d_max."""
    dmax, kbs = car.travel_limit, car.bump_stop_stiffness
    return np.where(d > dmax, -kbs * (d - dmax), np.where(d < -dmax, -kbs * (d + dmax), 0.0))


def body_accel_at_rest_road(car: damperx.Vehicle, x: np.ndarray) -> np.ndarray:
    """Heave, pitch, roll accelerations from MODEL.md's plant with stops, passive, flat road."""
    lever, side, k, _ = geometry(car)
    d = x[0] + lever * x[2] + side * x[4] - x[6::2]
    F = -k * d + (stop_force(car, d) if car.travel_limit is not None else 0.0)
    return np.array([F.sum() / car.ms, (lever * F).sum() / car.iyy, (side * F).sum() / car.ixx])


@pytest.mark.parametrize(
    "x0",
    [
        [0.03, 0, 0, 0, 0, 0] + [0] * 8,  # every corner 1 cm past the extension limit
        [-0.025, 0, 0, 0, 0, 0] + [0] * 8,  # 0.5 cm past the compression limit
        [0.0, 0, 0.015, 0, 0.01, 0] + [0.001, 0, -0.002, 0, 0.0, 0, 0.003, 0],  # mixed
    ],
)
def test_bump_stop_force_is_the_model_formula(x0: list[float]) -> None:
    # compares with: MODEL.md's suspension and stop forces, through the accelerations at t = 0
    x0 = np.array(x0, dtype=float)
    lever, side, _, _ = geometry(LIMITED)
    d = x0[0] + lever * x0[2] + side * x0[4] - x0[6::2]
    assert (np.abs(d) > LIMITED.travel_limit).any()
    run = damperx.simulate(LIMITED, damperx.Passive(), damperx.FlatRoad(), V, 0.01,
                           initial_state=x0)  # fmt: skip
    want = body_accel_at_rest_road(LIMITED, x0)
    np.testing.assert_allclose(run.body_accel[0], want, rtol=1e-13, atol=1e-12)
    free = body_accel_at_rest_road(damperx.Vehicle(), x0)
    assert np.abs(want - free).max() > 1.0  # the stop's share is not lost in rounding


def test_no_stop_force_within_the_limit() -> None:
    # compares with: the unlimited car, bit for bit, with the limit just above the run's peak
    car = damperx.Vehicle(csf=1500.0, csr=1500.0, tyre="unilateral")
    road = damperx.BumpRoad(0.05, 0.5, 1.0, 2.0)
    free = damperx.simulate(car, damperx.PD(), road, V, 1.0)
    peak = np.abs(free.suspension_travel).max()
    assert peak > 0.01
    within = damperx.simulate(car.replace(travel_limit=1.001 * peak), damperx.PD(), road, V, 1.0)
    for q in ("states", "forces", "body_accel", "suspension_travel", "tyre_load"):
        assert (bits(getattr(within, q)) == bits(getattr(free, q))).all(), q
    hit = damperx.simulate(car.replace(travel_limit=0.9 * peak), damperx.PD(), road, V, 1.0)
    assert np.abs(hit.suspension_travel).max() < peak  # past the limit the stop pushes back


def bump(x: float, height: float, ramp: float, top: float, start: float) -> tuple[float, float]:
    """The trapezoid of MODEL.md (paper Fig. 4): height (m) and slope at x."""
    u = x - start
    if u <= 0 or u >= 2 * ramp + top:
        return 0.0, 0.0
    if u < ramp:
        return height * u / ramp, height / ramp
    if u <= ramp + top:
        return height, 0.0
    return height * (2 * ramp + top - u) / ramp, -height / ramp


def test_run_on_the_stops_matches_an_independent_integration() -> None:
    # compares with: scipy's DOP853 (rtol 1e-11) of MODEL.md's plant + PD + stops, written here
    car = damperx.Vehicle(csf=1000.0, csr=1000.0, travel_limit=0.02)
    ctrl = damperx.PD()
    # on the left track only (heave, pitch and roll all move); its corners reach the axles at
    # multiples of the steps, so the road's own kinks fall between steps
    shape = (0.03, 1.0, 1.0, 2.0)
    road = damperx.BumpRoad(*shape, right=False)
    T = 1.5
    cl = closed_loop(car, ctrl)
    A, B = cl["A"], cl["B"]
    lever, side, _, _ = geometry(car)

    def f(t: float, x: np.ndarray) -> np.ndarray:
        w = np.zeros(14)
        front, rear = bump(V * t, *shape), bump(V * t - car.wheelbase, *shape)
        w[:4] = [front[0], 0.0, rear[0], 0.0]
        w[4:8] = [V * front[1], 0.0, V * rear[1], 0.0]
        dx = A @ x + B @ w
        stop = stop_force(car, x[0] + lever * x[2] + side * x[4] - x[6::2])
        dx[1] += stop.sum() / car.ms
        dx[3] += (lever * stop).sum() / car.iyy
        dx[5] += (side * stop).sum() / car.ixx
        dx[7::2] -= stop / car.mu  # equal and opposite on the wheel
        return dx

    sol = solve_ivp(f, (0.0, T), np.zeros(14), method="DOP853", rtol=1e-11, atol=1e-13,
                    dense_output=True, max_step=1e-3)  # fmt: skip
    assert sol.success
    errs = []
    for dt in (1e-3, 2.5e-4):
        run = damperx.simulate(car, ctrl, road, V, T, dt=dt)
        ref = sol.sol(run.t).T
        assert (np.abs(run.suspension_travel) > car.travel_limit).mean() > 0.02  # on the stops
        assert (np.array(car.static_wheel_load) + run.tyre_load).min() > 0  # tyres loaded
        errs.append((np.abs(run.states - ref).max(axis=0) / np.abs(ref).max(axis=0)).max())
    # The stops put kinks in the force, so RK4 is second order at each engagement
    # (kink_velocity_error): a quarter of the step must cut the error by well over 4 (~16 for
    # a clean second order); a different stop law would leave a difference that does not
    # shrink with the step.
    assert errs[0] < 5e-4, errs
    assert errs[1] < errs[0] / 4, errs


def test_bump_stop_fraction_is_the_share_of_samples_past_the_limit() -> None:
    # compares with: numpy's count over the recorded travel after the warm-up
    car = damperx.Vehicle(csf=1000.0, csr=1000.0, travel_limit=0.02, tyre="unilateral")
    road = damperx.SineRoad(0.03, 20.0, 90.0)
    b = damperx.batch([car, car.replace(travel_limit=None)], damperx.PD(), road, n_roads=2,
                      duration=2.0, warmup=0.3, record=["suspension_travel"],
                      progress=False)  # fmt: skip
    skip = 300
    d = b.traces["suspension_travel"][0, skip:]
    for i, c in enumerate(damperx.CORNERS):
        want = np.mean(np.abs(d[:, i]) > car.travel_limit)
        assert b.metrics.loc[0, f"bump_stop_fraction_{c}"] == want, c
        assert b.metrics.loc[1, f"bump_stop_fraction_{c}"] == 0.0  # no limit, no stop
    assert b.metrics.loc[0, [f"bump_stop_fraction_{c}" for c in damperx.CORNERS]].max() > 0.1
    assert damperx.metric_unit("bump_stop_fraction_fl") == "1"


# --- lift-off metrics and the linear tyre's warning ---------------------------------------

# Three 5 cm drops on the left track, 10 m (0.5 s) apart; the right track is flat.
_X = [-10.0, 4.0, 4.5, 14.0, 14.5, 24.0, 24.5, 80.0]
_Z = [0.0, 0.0, -0.05, -0.05, -0.10, -0.10, -0.15, -0.15]
DROPS = damperx.ProfileRoad(x=_X, left=_Z, right=[0.0] * len(_X))
# Suspension dampers settle each landing within the half second to the next drop
DAMPED = damperx.Vehicle(tyre="unilateral", csf=1500.0, csr=1500.0)


def airborne_of(car: damperx.Vehicle, tyre_load: np.ndarray) -> np.ndarray:
    return np.array(car.static_wheel_load) + tyre_load <= 0.0


def test_liftoff_events_count_the_flights_of_a_known_road() -> None:
    # compares with: the road's design (one flight per drop, on the left wheels only) and
    # numpy's counts over the recorded tyre force
    b = damperx.batch(DAMPED, damperx.Passive(), DROPS, n_roads=1, duration=2.0,
                      record=["tyre_load"], progress=False)  # fmt: skip
    m = b.metrics.loc[0]
    assert [m[f"liftoff_events_{c}"] for c in damperx.CORNERS] == [3.0, 0.0, 3.0, 0.0]
    air = airborne_of(DAMPED, b.traces["tyre_load"][0])
    for i, c in enumerate(damperx.CORNERS):
        assert m[f"liftoff_fraction_{c}"] == air[:, i].mean(), c
        starts = np.flatnonzero(air[1:, i] & ~air[:-1, i])
        assert m[f"liftoff_events_{c}"] == len(starts), c
    # each flight lasts tens of milliseconds: a real flight, not a flicker at the contact point
    assert 0.01 < m["liftoff_fraction_fl"] < 0.1
    assert damperx.metric_unit("liftoff_events_fl") == "1"  # counts are dimensionless, as saturation_events
    assert damperx.metric_unit("liftoff_fraction_fl") == "1"


def test_a_flight_begun_in_the_warmup_is_not_an_event() -> None:
    # compares with: the first flight's samples in the recorded trace, split by the warm-up
    full = damperx.batch(DAMPED, damperx.Passive(), DROPS, n_roads=1, duration=2.0,
                         record=["tyre_load"], progress=False)  # fmt: skip
    air = airborne_of(DAMPED, full.traces["tyre_load"][0])[:, 0]
    first = int(np.argmax(air))
    last = first + int(np.argmax(~air[first:]))  # first sample back on the road
    mid = (first + last) // 2
    warm = damperx.batch(DAMPED, damperx.Passive(), DROPS, n_roads=1, duration=2.0 - mid * 1e-3,
                         warmup=mid * 1e-3, progress=False)  # fmt: skip
    m = warm.metrics.loc[0]
    assert m["liftoff_events_fl"] == 2.0  # the one under way at the warm-up's end is not new
    assert m["liftoff_fraction_fl"] == air[mid:].mean()  # but its remaining samples count


def test_linear_tyre_liftoff_is_the_time_it_pulls_and_warns() -> None:
    # compares with: numpy's share of replayed samples where W + tyre_load <= 0
    car = damperx.Vehicle(csf=1500.0, csr=1500.0)  # linear tyre
    with pytest.warns(damperx.ModelValidityWarning) as rec:
        b = damperx.batch([car, DAMPED, car], damperx.Passive(), DROPS, n_roads=3, duration=2.0,
                          speed=[20.0, 20.0, 25.0], progress=False)  # fmt: skip
    assert len(rec) == 1
    msg = str(rec[0].message)
    frac = b.metrics[[f"liftoff_fraction_{c}" for c in damperx.CORNERS]]
    linear = frac.loc[[0, 2]].to_numpy()  # road 1 is the unilateral car's: its flights are fine
    row, corner = np.unravel_index(np.argmax(linear), linear.shape)
    worst, road = linear[row, corner], [0, 2][row]
    assert f"liftoff_fraction_{damperx.CORNERS[corner]} = {worst:.3g} on road {road}" in msg, msg
    # the remedies that apply to that car: its dampers csf, csr are there, ct is not
    assert 'tyre="unilateral"' in msg and "passive dampers (ct, now 0)" in msg and "csf" not in msg
    run = b.replay(0)
    pulls = airborne_of(car, run.tyre_load)
    np.testing.assert_array_equal(frac.loc[0].to_numpy(), pulls.mean(axis=0))
    assert run.tyre_load[:, 0].min() < -car.static_wheel_load[0] - 100.0  # it really pulls
    assert (frac.loc[0] > 0).sum() == 2  # the left wheels


def test_simulate_warns_for_a_pulling_linear_tyre_only() -> None:
    # compares with: the recorded tyre force of the same run
    car = damperx.Vehicle()
    with pytest.warns(damperx.ModelValidityWarning, match=r"liftoff_fraction_fl = \S+ of the run"):
        run = damperx.simulate(car, damperx.Passive(), RAMP, V, 0.2)
    assert airborne_of(car, run.tyre_load)[:, 0].any()
    damperx.simulate(UNILATERAL, damperx.Passive(), RAMP, V, 0.2)  # flies: no warning
    damperx.simulate(car, damperx.Passive(), damperx.SineRoad(0.001, 20.0, 0.0), V, 0.2)


def test_a_batch_that_stays_on_the_road_does_not_warn() -> None:
    # a damped car on a smooth class A road keeps every tyre loaded (filterwarnings = error)
    car = damperx.Vehicle(csf=1500.0, csr=1500.0, ct=100.0)
    b = damperx.batch(car, damperx.LMFC(), damperx.ISO8608Road("A"), n_roads=4, duration=1.0,
                      progress=False)  # fmt: skip
    assert (b.metrics[[f"liftoff_fraction_{c}" for c in damperx.CORNERS]] == 0).all().all()
    assert (b.metrics[[f"bump_stop_fraction_{c}" for c in damperx.CORNERS]] == 0).all().all()


# --- absent features are free; determinism -------------------------------------------------


def test_unilateral_tyre_that_never_lifts_is_the_linear_run() -> None:
    # compares with: the linear car, bit for bit (in contact the kernel keeps the linear sum)
    car = damperx.Vehicle(csf=1500.0, csr=1500.0, ct=100.0)
    road = damperx.SineRoad(0.01, 20.0, 90.0)
    lin = damperx.simulate(car, damperx.LMFC(), road, V, 2.0)
    uni = damperx.simulate(car.replace(tyre="unilateral"), damperx.LMFC(), road, V, 2.0)
    assert (np.array(car.static_wheel_load) + lin.tyre_load).min() > 1000.0
    for q in ("states", "forces", "body_accel", "suspension_travel", "tyre_load"):
        assert (bits(getattr(uni, q)) == bits(getattr(lin, q))).all(), q


@pytest.mark.filterwarnings("ignore::damperx.NonStationaryWarning")  # equality, not stationarity, is tested
def test_limits_bit_identical_across_threads_and_lanes() -> None:
    # compares with: the same sweep on other threads / lane widths, and each car alone
    base = damperx.Vehicle()
    cars = [base, UNILATERAL, UNILATERAL.replace(travel_limit=0.03),
            base.replace(travel_limit=0.03, bump_stop_stiffness=5e4), DAMPED]  # fmt: skip
    per_road = [c for c in cars for _ in range(3)]
    road = damperx.ISO8608Road("D")
    # one window for both batches (by default the paper car's own batch, all its runs
    # exactly stationary, would have none)
    kw = dict(n_roads=len(per_road), seed=5, duration=1.0, warmup=1.0, progress=False)
    runs = {}
    for threads, lanes in ((1, 1), (2, 8), (2, 4)):
        with pytest.warns(damperx.ModelValidityWarning):  # the linear cars pull on class D
            runs[threads, lanes] = damperx.batch(per_road, damperx.LMFC(), road, threads=threads,
                                                 lanes=lanes, **kw).metrics  # fmt: skip
    cols = [c for c in runs[1, 1].columns if c not in ("comfort", "diverged", "divergence")]
    ref = runs[1, 1][cols].to_numpy(dtype=float)
    for key, m in runs.items():
        assert (bits(m[cols].to_numpy(dtype=float)) == bits(ref)).all(), key
    flights = ref[:, [cols.index(f"liftoff_events_{c}") for c in damperx.CORNERS]]
    stops = ref[:, [cols.index(f"bump_stop_fraction_{c}") for c in damperx.CORNERS]]
    assert flights[3:9].sum() > 0 and stops[6:12].max() > 0  # the features were exercised
    # the paper car's rows ran next to lanes with a unilateral tyre and stops: they equal the
    # paper car's own batch, where no lane has either (the flags off, the kernel unchanged)
    with pytest.warns(damperx.ModelValidityWarning):
        alone = damperx.batch(base, damperx.LMFC(), road, lanes=8, **dict(kw, n_roads=3))
    assert (bits(alone.metrics[cols].to_numpy(dtype=float)) == bits(ref[:3])).all()


# --- bad input ----------------------------------------------------------------------------


@pytest.mark.parametrize(
    "kw, parameter",
    [
        (dict(travel_limit=-0.1), "travel_limit"),
        (dict(travel_limit=0.0), "travel_limit"),
        (dict(travel_limit=math.nan), "travel_limit"),
        (dict(travel_limit=math.inf), "travel_limit"),
        (dict(travel_limit="5 cm"), "travel_limit"),
        (dict(bump_stop_stiffness=0.0), "bump_stop_stiffness"),
        (dict(bump_stop_stiffness=-1e5), "bump_stop_stiffness"),
        (dict(bump_stop_stiffness=math.nan), "bump_stop_stiffness"),
        (dict(tyre="rubber"), "tyre"),
        (dict(tyre="Linear"), "tyre"),
        (dict(tyre=1), "tyre"),
        (dict(tyre=None), "tyre"),
    ],
)
def test_bad_limits_name_the_parameter(kw: dict, parameter: str) -> None:
    with pytest.raises(damperx.ParameterError) as e:
        damperx.Vehicle(**kw)
    assert isinstance(e.value, ValueError)
    assert e.value.parameter == parameter, str(e.value)
    assert parameter in str(e.value)
    if parameter == "tyre":
        assert "linear" in str(e.value) and "unilateral" in str(e.value)


def test_a_stop_too_stiff_for_the_step_names_its_stiffness() -> None:
    # On its stops the wheel rings at sqrt((k + kt + k_bs) / mu): 1e9 N/m is 4100 rad/s, past
    # RK4's limit (|h lambda| <= 2.5) at 1 ms. Refused before running, for runs and batches.
    car = damperx.Vehicle(travel_limit=0.05, bump_stop_stiffness=1e9)
    for call in (
        lambda: damperx.simulate(car, damperx.PD(), damperx.FlatRoad(), V, 0.1),
        lambda: damperx.batch(car, damperx.PD(), damperx.FlatRoad(), n_roads=1, duration=0.1,
                              progress=False),  # fmt: skip
    ):
        with pytest.raises(damperx.ParameterError) as e:
            call()
        assert e.value.parameter == "bump_stop_stiffness", str(e.value)
        assert "dt" in str(e.value)
    # the same stop at a step RK4 can take runs
    damperx.simulate(car, damperx.PD(), damperx.FlatRoad(), V, 0.01, dt=2e-4)
    # and without a travel limit the stiffness is unused
    damperx.simulate(car.replace(travel_limit=None), damperx.PD(), damperx.FlatRoad(), V, 0.01)


def test_defaults_are_the_paper() -> None:
    car = damperx.Vehicle()
    assert car.tyre == "linear" and car.travel_limit is None
    assert car.bump_stop_stiffness == damperx.vehicle.DEFAULT_BUMP_STOP_STIFFNESS == 170000.0
    assert set(damperx.vehicle.TYRE_MODELS) == {"linear", "unilateral"}


# --- sweeps -------------------------------------------------------------------------------


def test_sweep_axis_over_the_limits_equals_plain_batches() -> None:
    # compares with: one plain damperx.batch per point, bit for bit
    car = damperx.Vehicle(tyre="unilateral", csf=1500.0, csr=1500.0)
    road = damperx.BumpRoad(0.05, 0.5, 1.0, 2.0)
    res = damperx.sweep({"vehicle": car, "controller": damperx.PD(), "road": road,
                         "run": {"duration": 1.0}},
                        axes={"vehicle.travel_limit": [0.02, math.inf]}, n_roads=1,
                        progress=False)  # fmt: skip
    assert list(res.rows["travel_limit"]) == [0.02, math.inf]
    assert list(res.rows["tyre"]) == ["unilateral"] * 2
    for i, limit in enumerate((0.02, None)):
        one = damperx.batch(car.replace(travel_limit=limit), damperx.PD(), road, n_roads=1,
                            duration=1.0, progress=False).metrics  # fmt: skip
        cols = [c for c in one.columns if c not in ("comfort", "diverged", "divergence")]
        got = res.rows.loc[i, cols].to_numpy(dtype=float)
        assert (bits(got) == bits(one.loc[0, cols].to_numpy(dtype=float))).all(), limit
    assert res.rows.loc[0, "bump_stop_fraction_fl"] > 0 == res.rows.loc[1, "bump_stop_fraction_fl"]


def test_a_study_of_the_paper_car_keeps_its_hash() -> None:
    # A Vehicle() section lists the limits only when they differ from the defaults, so a
    # study (and its store) made before the limits existed is the same study now.
    classic = {k: getattr(damperx.Vehicle(), k) for k in
               ("ms", "mu", "ksf", "ksr", "kt", "ixx", "iyy", "a", "b", "track", "csf", "csr",
                "ct")}  # fmt: skip
    run = {"duration": 1.0, "n_roads": 2}
    a = damperx.Study({"vehicle": damperx.Vehicle(), "road": damperx.FlatRoad(), "run": run})
    b = damperx.Study({"vehicle": classic, "road": damperx.FlatRoad(), "run": run})
    assert a.hash == b.hash
    c = damperx.Study({"vehicle": damperx.Vehicle(tyre="unilateral"), "road": damperx.FlatRoad(),
                       "run": run})  # fmt: skip
    assert c.hash != a.hash
    with pytest.raises(damperx.ParameterError) as e:
        damperx.Study({"vehicle": {"tyre": "slick"}, "road": damperx.FlatRoad(), "run": run})
    assert e.value.parameter == "vehicle.tyre"


def test_a_study_with_a_stop_too_stiff_names_the_vehicle_key() -> None:
    # the sweep's up-front probe refuses the point before any work, naming the study's key
    study = {"vehicle": {"travel_limit": 0.05, "bump_stop_stiffness": [1e5, 1e9]},
             "controller": {"type": "pd"}, "road": {"type": "flat"},
             "run": {"n_roads": 1, "duration": 0.1}}  # fmt: skip
    with pytest.raises(damperx.ParameterError) as e:
        damperx.Study({**study, "run": {**study["run"], "on_refused": "error"}})
    assert e.value.parameter == "vehicle.bump_stop_stiffness", str(e.value)
    assert "point 1" in str(e.value)
    # recorded by default (issue 26): the point is refused alone, naming the key
    refused = damperx.Study(study).refused
    assert list(refused) == [1] and "(vehicle.bump_stop_stiffness)" in refused[1]
