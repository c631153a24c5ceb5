"""What every run is checked for before its first step: a fixed road the step cannot resolve
and an unstable closed loop.

Independent references, per test:
- resolution: the rule's arithmetic (``dt <= wavelength / (8 speed)``, a bump's wavelength
  twice its ramp, a profile's twice its smallest spacing) written out here; at the rule's limit
  the simulated sine response against the exact steady-state phasor of conftest's closed loop
  (MODEL.md alone) and its fourth-order convergence; ``ProfileRoad.resample`` against the
  closed-form moving average of a sine, ``sin(k x) sin(k dx/2) / (k dx/2)``;
- stability: the refused eigenvalue against ``numpy.linalg.eigvals`` of conftest's independent
  closed loop (and of the engine's ``state_space`` A), the mode's name against the physics of
  the destabilising gain (a positive-feedback heave gain makes heave grow, negative damping at
  one wheel makes that wheel hop grow ...), the lagged loop against test_actuators'
  independent 18-state model.
"""

from __future__ import annotations

import re

import numpy as np
import pytest
from conftest import closed_loop, geometry, open_loop, sine_corner_phasors
from test_actuators import lagged_loop

import damperx
from damperx import _native
from damperx.reproduce import BUMP as PAPER_BUMP
from damperx.reproduce import SINE as PAPER_SINE

SPEED = 20.0
N = damperx.MIN_STEPS_PER_PERIOD


# ------------------------------------------------------------------------------------------
# Roads the step cannot resolve
# ------------------------------------------------------------------------------------------


def test_rule_is_eight_steps_per_wavelength():
    assert N == 8.0


def test_too_fine_sine_refused_naming_dt_wavelength_speed():
    # The background case: a 3 cm sine at 20 m/s and dt = 1 ms (1.5 steps per wavelength).
    car = damperx.Vehicle()
    road = damperx.SineRoad(0.01, 0.03, 0.0)
    limit = 0.03 / (N * SPEED)
    with pytest.raises(damperx.ParameterError) as exc:
        damperx.simulate(car, damperx.Passive(), road, SPEED, 0.5, dt=1e-3)
    msg = str(exc.value)
    assert exc.value.parameter == "dt"
    assert not isinstance(exc.value, damperx.StepSizeError)  # not RK4 stability: resolution
    for part in ("0.03 m", "20 m/s", "1.50 steps", "wavelength of at least 0.16 m"):
        assert part in msg, (part, msg)
    stated = float(re.search(r"dt <= (\S+) s on this road", msg).group(1))
    assert abs(stated / limit - 1) < 1e-4, msg
    # at the limit it runs, just beyond it is refused
    damperx.simulate(car, damperx.Passive(), road, SPEED, 0.05, dt=limit)
    with pytest.raises(damperx.ParameterError):
        damperx.simulate(car, damperx.Passive(), road, SPEED, 0.05, dt=limit * (1 + 1e-6))
    # a zero-amplitude sine carries no wavelength; a flat road none
    damperx.simulate(car, damperx.Passive(), damperx.SineRoad(0.0, 0.03), SPEED, 0.05)
    damperx.simulate(car, damperx.Passive(), damperx.FlatRoad(), 300.0, 0.05, dt=2e-3)


def test_batch_checks_every_speed():
    car = damperx.Vehicle()
    road = damperx.SineRoad(0.01, 0.1, 0.0)
    dt = 5e-4  # 0.1 m: 20 steps at 10 m/s, 6.7 at 30 m/s
    kw = dict(duration=0.05, dt=dt, progress=False)
    damperx.batch(car, damperx.PD(), road, 2, speed=[10.0, 12.0], **kw)
    for speeds in ([10.0, 30.0, 12.0], [30.0]):
        with pytest.raises(damperx.ParameterError, match="at 30 m/s") as exc:
            damperx.batch(car, damperx.PD(), road, len(speeds), speed=speeds, **kw)
        assert exc.value.parameter == "dt"


def test_sine_response_at_the_limit_is_accurate(damped_car):
    # At 8 steps per wavelength the wheels' steady-state response to the sine matches the exact
    # phasor solution X = (jw - A)^-1 B W of the independent loop to < 0.1 % (RK4 reads the
    # road exactly at its stages); at 16 steps it is over 8x closer (RK4's error ~ dt^4).
    ctrl = damperx.PD()
    cl = closed_loop(damped_car, ctrl)
    dt = 1e-3
    errs = {}
    for steps in (8, 16):
        lam = steps * SPEED * dt
        road = damperx.SineRoad(0.01, lam, 90.0)
        w = 2 * np.pi * SPEED / lam
        Z = sine_corner_phasors(road, damped_car, SPEED)
        W = np.concatenate([Z, 1j * w * Z, np.zeros(6)])
        X = np.linalg.solve(1j * w * np.eye(cl["A"].shape[0]) - cl["A"], cl["B"] @ W)
        run = damperx.simulate(damped_car, ctrl, road, SPEED, 3.0, dt=dt)
        sel = run.t >= 1.0  # transient gone (wheel hop decays in ~0.1 s on the damped car)
        t = run.t[sel]
        M = np.c_[np.sin(w * t), np.cos(w * t), np.ones(t.size)]
        errs[steps] = []
        for k in (6, 7, 8, 10, 12):  # wheel states (zu_fl, dzu_fl, zu_fr, zu_rl, zu_rr)
            c, *_ = np.linalg.lstsq(M, run.states[sel, k], rcond=None)
            errs[steps].append(abs(c[0] + 1j * c[1] - X[k]) / abs(X[k]))
    assert max(errs[8]) < 1e-3, errs
    assert max(errs[16]) < max(errs[8]) / 8, errs


def test_bump_ramp_is_half_a_wavelength():
    car = damperx.Vehicle()
    dt = 1e-3
    ramp_min = N * SPEED * dt / 2  # 2 ramp >= 8 v dt: 0.08 m at 20 m/s and 1 ms
    damperx.simulate(car, damperx.PD(), damperx.BumpRoad(ramp=ramp_min), SPEED, 0.05, dt=dt)
    with pytest.raises(damperx.ParameterError, match="ramps of at least 0.08") as exc:
        damperx.simulate(car, damperx.PD(), damperx.BumpRoad(ramp=0.99 * ramp_min), SPEED, 0.05)
    assert exc.value.parameter == "dt"
    # however short, the flat top sets no wavelength; a zero-height bump none at all
    damperx.simulate(car, damperx.PD(), damperx.BumpRoad(ramp=0.5, top=1e-4), SPEED, 0.05)
    damperx.simulate(car, damperx.PD(), damperx.BumpRoad(height=0.0, ramp=1e-3), SPEED, 0.05)
    # a zero-length ramp (a step) has no wavelength any step resolves: refused on its own
    with pytest.raises(damperx.ParameterError, match="step") as exc:
        damperx.BumpRoad(ramp=0.0)
    assert exc.value.parameter == "ramp"


@pytest.mark.filterwarnings("ignore::damperx.ModelValidityWarning")  # the paper car pulls its tyres; not the subject
def test_paper_reproduce_roads_pass():
    # The paper's case: 0.5 m ramps and a 20 m sine at 20 m/s, dt = 1 ms (25 and 1000 steps).
    car = damperx.Vehicle()
    for road in (PAPER_BUMP, PAPER_SINE):
        damperx.simulate(car, damperx.LMFC(), road, SPEED, 0.1, dt=1e-3)


@pytest.mark.filterwarnings("ignore::damperx.ModelValidityWarning")  # the paper car pulls its tyres; not the subject
def test_profile_spacing_rule_and_resample():
    car = damperx.Vehicle()
    x = np.arange(0.0, 30.0, 0.01)
    h = 0.01 * np.sin(2 * np.pi * x / 2.0)
    prof = damperx.ProfileRoad(x, h, -h)
    with pytest.raises(damperx.ParameterError, match="resample") as exc:
        damperx.simulate(car, damperx.PD(), prof, SPEED, 0.5)
    assert exc.value.parameter == "dt"
    assert "spacing 0.01 m" in str(exc.value) and "spacing of at least 0.08 m" in str(exc.value)
    # the smallest spacing counts: one close pair in a coarse profile refuses it too
    xs = np.array([0.0, 1.0, 1.05, 2.0, 3.0])
    with pytest.raises(damperx.ParameterError, match="spacing 0.05 m"):
        damperx.simulate(car, damperx.PD(), damperx.ProfileRoad(xs, 0.01 * xs, xs * 0), SPEED, 0.1)
    # resampled at 4 v dt it runs
    coarse = prof.resample(N * SPEED * 1e-3 / 2)
    damperx.simulate(car, damperx.PD(), coarse, SPEED, 0.5)


def test_resample_is_the_moving_average():
    # Moving average of A sin(k x) over a window dx centred at c: A sin(k c) sin(k dx/2)/(k dx/2)
    # (closed form). The 1 mm source profile is the sine's linear interpolant, whose mean over
    # each segment is off by at most A k^2 h^2 / 12 = 3.9e-8 m.
    k, amp, h = 2 * np.pi / 1.3, 0.02, 1e-3
    x = np.linspace(0.0, 20.0, 20001)
    tol = 1.05 * amp * k**2 * h**2 / 12
    prof = damperx.ProfileRoad(x, amp * np.sin(k * x), amp * np.cos(k * x), outside="hold",
                               datum="none")  # fmt: skip
    dx = 0.25
    r = prof.resample(dx)
    np.testing.assert_allclose(r.x, np.arange(81) * dx, rtol=0, atol=1e-12)
    gain = np.sin(k * dx / 2) / (k * dx / 2)
    inner = slice(1, -1)  # the end windows reach past the extent, where the road holds
    np.testing.assert_allclose(r.left[inner], amp * gain * np.sin(k * r.x[inner]), rtol=0, atol=tol)
    np.testing.assert_allclose(r.right[inner], amp * gain * np.cos(k * r.x[inner]), rtol=0, atol=tol)
    # the first window is half before the start, where the road holds its first height A:
    # (A dx/2 + the integral of A cos over [0, dx/2]) / dx
    want0 = amp / 2 + amp * np.sin(k * dx / 2) / k / dx
    assert abs(r.right[0] - want0) < tol
    assert r.outside == "hold" and r.datum == "none"
    with pytest.raises(damperx.ParameterError) as exc:
        prof.resample(0.0)
    assert exc.value.parameter == "dx"


@pytest.mark.filterwarnings("ignore::damperx.ModelValidityWarning")  # the paper car pulls its tyres; not the subject
def test_sweep_refuses_unresolved_road_point_before_running():
    study = {"controller": {"type": "pd"}, "road": {"type": "sine", "wavelength": [20.0, 0.1]},
             "run": {"n_roads": 1, "duration": 0.5, "speed": 20.0}}  # fmt: skip
    with pytest.raises(damperx.ParameterError, match=r"at point 1") as exc:
        damperx.sweep(study, progress=False, on_refused="error")
    assert exc.value.parameter == "run.dt"
    # by default the point is recorded as refused, before any run, and the others run
    res = damperx.sweep(study, progress=False)
    assert res.summary["refused"].str.startswith("ParameterError (run.dt): ").tolist() == [
        False, True]  # fmt: skip


# ------------------------------------------------------------------------------------------
# Unstable closed loops, refused up front
# ------------------------------------------------------------------------------------------


def fastest_growing(A: np.ndarray) -> complex:
    """numpy's eigenvalue of largest real part, of a conjugate pair the one with Im >= 0."""
    ev = np.linalg.eigvals(A)
    z = ev[np.argmax(ev.real)]
    return complex(z.real, abs(z.imag))


def feedback_loop(v: damperx.Vehicle, K: np.ndarray) -> np.ndarray:
    """Independent closed loop of f = -K x: conftest's plant (MODEL.md), A0 - Bf K."""
    A0, _, Bf = open_loop(v)
    return A0 - Bf @ K


def gain(col: int, per_corner) -> np.ndarray:
    k = np.zeros((4, 14))
    k[:, col] = per_corner
    return k


def destabilising_gains(v: damperx.Vehicle) -> dict[str, np.ndarray]:
    """State-feedback gains f = -K x that make one known mode grow, by its physics."""
    lever, side, _, _ = geometry(v)
    warp = np.array([1.0, -1.0, -1.0, 1.0])
    fl = np.zeros((4, 14))
    fl[0, 7] = 300.0  # f_fl = -300 dzu_fl: the wheel feels +300 dzu_fl, negative damping
    return {
        # positive feedback stiffer than the springs (4 x 20 kN/m > 66 kN/m): heave diverges
        "heave": gain(0, -20000.0),
        # a pitch moment sum_i l_i f_i = +g sum l_i^2 theta beyond the springs' restoring one
        "pitch": gain(2, -40000.0 * lever),
        "roll": gain(4, -40000.0 * side),
        "wheel hop (fl)": fl,
        # negative damping in the warp pattern only (M's null space: no net body force)
        "wheel hop (warp)": _warp_gain(warp, 200.0),
    }


def _warp_gain(pattern: np.ndarray, c: float) -> np.ndarray:
    """f = -c p (p . dzu): the wheels feel negative damping in the pattern p alone."""
    k = np.zeros((4, 14))
    for i in range(4):
        for j in range(4):
            k[i, 7 + 2 * j] = c * pattern[i] * pattern[j]
    return k


@pytest.mark.parametrize("mode", ["heave", "pitch", "roll", "wheel hop (fl)", "wheel hop (warp)"])
def test_unstable_state_feedback_refused_naming_mode_and_eigenvalue(paper_car, mode):
    K = destabilising_gains(paper_car)[mode]
    ctrl = damperx.StateFeedback(K)
    # independent: numpy's eigenvalues of conftest's closed loop (MODEL.md), and of the
    # engine's own A
    worst = fastest_growing(feedback_loop(paper_car, K))
    assert worst.real > 0
    ev_engine = np.linalg.eigvals(damperx.linear.state_space(paper_car, ctrl)["A"])
    for call in (
        lambda: damperx.simulate(paper_car, ctrl, damperx.FlatRoad(), SPEED, 1.0),
        lambda: damperx.batch(paper_car, ctrl, damperx.FlatRoad(), 3, duration=1.0,
                              progress=False),  # fmt: skip
        lambda: damperx.simulate(paper_car, ctrl, damperx.ISO8608Road("C"), SPEED, 1.0),
    ):
        with pytest.raises(damperx.UnstableDesignError) as exc:
            call()
        e = exc.value
        assert isinstance(e, damperx.ParameterError) and e.parameter == "controller"
        assert e.mode == mode, str(e)
        assert abs(e.eigenvalue - worst) < 1e-8 * abs(worst), (e.eigenvalue, worst)
        assert np.min(np.abs(ev_engine - e.eigenvalue)) < 1e-8 * abs(worst)
        assert e.eigenvalue.imag >= 0
        assert f"the {mode} mode" in str(e) and f"{e.eigenvalue.real:.6f}" in str(e)


def test_actuator_lag_destabilising_a_high_gain_loop(damped_car):
    # PD(400, 40) is stable with the ideal actuator; a 1 Hz force lag's phase makes it grow.
    # Independent: test_actuators' 18-state lagged loop written from MODEL.md.
    ctrl = damperx.PD(kp=400.0, kd=40.0)
    damperx.simulate(damped_car, ctrl, damperx.FlatRoad(), SPEED, 0.1)
    A, _ = lagged_loop(damped_car, ctrl, 1.0)
    worst = fastest_growing(A)
    assert worst.real > 0
    act = damperx.Actuator(bandwidth=1.0)
    with pytest.raises(damperx.UnstableDesignError) as exc:
        damperx.simulate(damped_car, ctrl, damperx.FlatRoad(), SPEED, 0.1, actuator=act)
    assert abs(exc.value.eigenvalue - worst) < 1e-8 * abs(worst)
    assert "actuator bandwidth" in str(exc.value)
    # a faster lag keeps the loop stable
    damperx.simulate(damped_car, ctrl, damperx.FlatRoad(), SPEED, 0.1,
                     actuator=damperx.Actuator(bandwidth=20.0))  # fmt: skip


@pytest.mark.filterwarnings("ignore::damperx.ModelValidityWarning")  # the paper car pulls its tyres; not the subject
def test_marginal_paper_car_still_runs(paper_car):
    # The paper's undamped passive car: every eigenvalue on the imaginary axis (conservative
    # springs and masses, no damping), so it is not refused.
    ev = np.linalg.eigvals(closed_loop(paper_car, damperx.Passive())["A"])
    assert np.max(np.abs(ev.real)) < 1e-9 * np.max(np.abs(ev))
    run = damperx.simulate(paper_car, damperx.Passive(), PAPER_BUMP, SPEED, 2.0)
    assert np.all(np.isfinite(run.states))
    # it runs (from rest: it has no stationary state, which the batch says)
    with pytest.warns(damperx.NonStationaryWarning):
        damperx.batch(paper_car, damperx.Passive(), damperx.ISO8608Road("C"), 2, duration=0.5,
                      progress=False)  # fmt: skip
    assert 0 < damperx.STABILITY_TOLERANCE <= 1e-6


def test_sweep_refuses_unstable_point_naming_it():
    study = {"vehicle": {"csf": 1500.0, "csr": 1500.0},
             "controller": {"type": "pd", "kp": 400.0, "kd": 40.0},
             "road": {"type": "flat"}, "actuator": {"bandwidth": [20.0, 1.0]},
             "run": {"n_roads": 1, "duration": 0.5}}  # fmt: skip
    with pytest.raises(damperx.UnstableDesignError, match="at point 1") as exc:
        damperx.sweep(study, progress=False, on_refused="error")
    assert exc.value.parameter == "controller"
    assert list(damperx.Study(study).refused) == [1]  # recorded by default
    assert exc.value.mode is not None and exc.value.eigenvalue.real > 0


def test_linear_analysis_still_describes_unstable_designs(paper_car):
    # refusing runs must not stop the analysis that explains them
    ctrl = damperx.StateFeedback(destabilising_gains(paper_car)["heave"])
    ev = np.array(_native.eigenvalues(paper_car._to_native(), ctrl._to_native()))
    assert ev[:, 0].max() > 0
    modes = damperx.linear.modes(paper_car, ctrl)
    assert modes.loc[modes["eigenvalue"].map(lambda z: z.real).idxmax(), "label"] == "heave"
