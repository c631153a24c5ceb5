"""Roads as the car sees them: the rear delay L/v, and ProfileRoad vs SineRoad.

Independent references: the sine formula of MODEL.md evaluated here at x = v t (front) and
x = v t - L (rear); linear-interpolation error bound A k^2 dx^2 / 8 for a sampled sine; the
trapezoid bump's geometry.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import sine_road_formula, tyre_pulls

import damperx

SPEED = 20.0


@tyre_pulls
@pytest.mark.parametrize("phase", [0.0, 90.0, 180.0, 37.0])
def test_sine_road_columns_follow_formula(phase):
    """run.road == A sin(k x) / A sin(k x - phase) with x = v t front, v t - L rear: the rear
    columns are the front ones delayed by exactly L/v."""
    v = damperx.Vehicle()
    road = damperx.SineRoad(0.05, 20.0, phase)
    run = damperx.simulate(v, damperx.Passive(), road, SPEED, 2.0, dt=1e-3)
    want = sine_road_formula(road, v, SPEED, run.t)
    np.testing.assert_allclose(run.road, want, rtol=0, atol=1e-13)
    # delay form: rear(t) = front(t - L/v), front evaluated by the formula at shifted time
    front_delayed = sine_road_formula(road, v, SPEED, run.t - v.wheelbase / SPEED)[:, :2]
    np.testing.assert_allclose(run.road[:, 2:], front_delayed, rtol=0, atol=1e-13)


@tyre_pulls
def test_profile_road_equals_sine_road():
    """A ProfileRoad sampled from the sine every 1.37 cm (covering the rear axle's x = -L start)
    gives the same road (to A k^2 dx^2/8 ~ 6e-8 m) and the same response as SineRoad (with
    ct = 0 the road rate does not enter, so states agree to the same relative order)."""
    v = damperx.Vehicle()
    sine = damperx.SineRoad(0.05, 20.0, 90.0)
    duration = 3.0
    dx = 0.0137  # not commensurate with v dt = 3 mm, so RK4 stages fall between samples
    # 8 steps per 2 dx, the profile's shortest wavelength (damperx refuses a coarser step)
    dt = 1.5e-4
    x = np.arange(-v.wheelbase - 1.0, SPEED * duration + 1.0, dx)
    k = 2 * np.pi / sine.wavelength
    # the sine's own heights (datum "none"), and the sine road's start (every state 0), not
    # the static equilibrium on the heights under the wheels a profile run starts from
    prof = damperx.ProfileRoad(x, 0.05 * np.sin(k * x), 0.05 * np.sin(k * x - np.pi / 2),
                               datum="none")  # fmt: skip
    for ctrl in (damperx.Passive(), damperx.PD(), damperx.LMFC()):
        rs = damperx.simulate(v, ctrl, sine, SPEED, duration, dt=dt)
        rp = damperx.simulate(v, ctrl, prof, SPEED, duration, dt=dt, initial_state=np.zeros(14))
        bound = sine.amplitude * k**2 * dx**2 / 8
        assert np.max(np.abs(rp.road - rs.road)) <= bound * 1.01 + 1e-15
        rel = np.max(np.abs(rp.states - rs.states), axis=0) / np.max(np.abs(rs.states), axis=0)
        assert np.max(rel) < 1e-5, f"{ctrl}: {rel}"


def test_profile_road_holds_outside_and_interpolates():
    """Outside its extent a ProfileRoad holds its end heights; inside it is linear between
    samples (against numpy's interpolation, which clamps to the ends)."""
    v = damperx.Vehicle(csf=1000.0, csr=1000.0)
    xs, left, right = [1.0, 2.0, 3.0], [0.01, 0.04, -0.02], [0.005, 0.02, 0.0]
    prof = damperx.ProfileRoad(xs, left, right, outside="hold", datum="none")  # drives 10 m
    run = damperx.simulate(v, damperx.Passive(), prof, 10.0, 1.0, dt=1e-3)
    xf = 10.0 * run.t
    np.testing.assert_allclose(run.road[:, 0], np.interp(xf, xs, left), atol=1e-15)
    np.testing.assert_allclose(run.road[:, 1], np.interp(xf, xs, right), atol=1e-15)
    np.testing.assert_allclose(run.road[:, 2], np.interp(xf - v.wheelbase, xs, left), atol=1e-15)
    assert run.road[0, 2] == 0.01 and run.road[-1, 0] == -0.02


@tyre_pulls
def test_bump_road_geometry():
    """Trapezoid: ramp up over `ramp` from `start`, flat `top`, ramp down (paper Fig. 4)."""
    v = damperx.Vehicle()
    bump = damperx.BumpRoad(height=0.05, ramp=0.5, top=1.0, start=2.0)
    run = damperx.simulate(v, damperx.Passive(), bump, 10.0, 1.0, dt=1e-3)
    xs = [2.0, 2.5, 3.5, 4.0]
    want = np.interp(10.0 * run.t, xs, [0.0, 0.05, 0.05, 0.0], left=0.0, right=0.0)
    np.testing.assert_allclose(run.road[:, 0], want, atol=1e-15)
    np.testing.assert_allclose(run.road[:, 1], want, atol=1e-15)
    want_r = np.interp(10.0 * run.t - v.wheelbase, xs, [0.0, 0.05, 0.05, 0.0], left=0, right=0)
    np.testing.assert_allclose(run.road[:, 2], want_r, atol=1e-15)


def test_profile_road_end_is_not_passed_silently():
    """Driving past a measured profile warns by default, refuses with outside='error'."""
    v = damperx.Vehicle()
    pts = ([0.0, 5.0, 10.0], [0.0, 0.01, 0.0], [0.0, 0.01, 0.0])
    with pytest.warns(damperx.RoadExtentWarning, match="to 20 m but the profile ends at 10 m"):
        damperx.simulate(v, damperx.Passive(), damperx.ProfileRoad(*pts), 10.0, 2.0)
    with pytest.warns(damperx.RoadExtentWarning, match="to 30 m"):  # warm-up counts
        damperx.batch(v, damperx.Passive(), damperx.ProfileRoad(*pts), 2, speed=[5.0, 10.0],
                      duration=2.0, warmup=1.0, progress=False)  # fmt: skip
    with pytest.raises(damperx.ParameterError, match="profile ends at 10 m") as exc:
        damperx.simulate(v, damperx.Passive(), damperx.ProfileRoad(*pts, outside="error"),
                         10.0, 2.0)  # fmt: skip
    assert exc.value.parameter == "duration"
    # within the extent: no warning (filterwarnings = error would fail this test)
    damperx.simulate(v, damperx.Passive(), damperx.ProfileRoad(*pts), 10.0, 1.0)
    with pytest.raises(damperx.ParameterError, match="outside") as exc:
        damperx.ProfileRoad(*pts, outside="holds")
    assert exc.value.parameter == "outside"
