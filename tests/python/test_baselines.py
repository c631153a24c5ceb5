"""Baseline controllers: skyhook, full-state feedback and its LQR design.

Independent references, per test:
- the closed-loop A, B and force map of the engine (damperx.linear.state_space) against the
  plant ``conftest.open_loop`` written from MODEL.md alone, closed with ``f = -K x`` where K is
  built here by hand (skyhook: rows from the corner levers and side offsets);
- skyhook in simulation: the recorded forces against ``-c_sky * dzb_i`` recomputed with numpy
  from the run's own states (MODEL.md's body-point kinematics);
- a StateFeedback whose K is PD's modal law written out (``K = pinv(M) diag(g) [kp, kd]``, from
  conftest.controller_law) against damperx's own PD: the two code paths share no gains;
- lqr: scipy.linalg.solve_continuous_are on conftest's A and B with the Q written here from the
  documented default weights; closed-loop eigenvalues of A - B K; heave RMS against passive.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import controller_law, geometry, open_loop, tyre_pulls
from scipy.linalg import solve_continuous_are

import damperx
from damperx import linear

SPEED = 20.0
BUMP = damperx.BumpRoad(height=0.05, ramp=0.5, top=1.0, start=2.0)


def skyhook_gain(v: damperx.Vehicle, c_sky: float) -> np.ndarray:
    """K of f = -K x for f_i = -c_sky (dz + l_i dtheta + s_i dphi) (MODEL.md kinematics)."""
    lever, side, _, _ = geometry(v)
    K = np.zeros((4, 14))
    K[:, 1] = c_sky
    K[:, 3] = c_sky * lever
    K[:, 5] = c_sky * side
    return K


def feedback_loop(v: damperx.Vehicle, K: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Independent closed loop dx = (A0 - Bf K) x + Bw w from MODEL.md's plant."""
    A0, Bw, Bf = open_loop(v)
    return A0 - Bf @ K, Bw


def pd_as_state_feedback(v: damperx.Vehicle, kp: float, kd: float) -> np.ndarray:
    """PD's modal law ``f = pinv(M) diag(ms, Iyy, Ixx) (-kp y - kd dy)`` as f = -K x."""
    Cf, _, _, _ = controller_law(v, damperx.PD(kp=kp, kd=kd))
    return -Cf


def default_q() -> np.ndarray:
    """Q of lqr's documented defaults: body 1e5, body rates 1e3, wheels 1e2, wheel rates 1."""
    return np.diag([1e5, 1e3, 1e5, 1e3, 1e5, 1e3] + [1e2, 1.0] * 4)


def rel_err(got: np.ndarray, want: np.ndarray) -> float:
    return float(np.max(np.abs(got - want)) / max(np.max(np.abs(want)), 1e-300))


# ------------------------------------------------------------------------------------------
# Skyhook
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("car", ["paper_car", "damped_car"])
def test_skyhook_state_space_matches_model(car, request):
    v = request.getfixturevalue(car)
    c_sky = 2500.0
    K = skyhook_gain(v, c_sky)
    A_ref, B_ref = feedback_loop(v, K)
    ss = linear.state_space(v, damperx.Skyhook(c_sky))
    assert ss["A"].shape == (14, 14)
    np.testing.assert_allclose(ss["A"], A_ref, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(ss["B"], B_ref, rtol=1e-12, atol=1e-9)
    # forces f = -K x, no feed-through from the road
    np.testing.assert_allclose(ss["C_force"], -K, rtol=1e-12, atol=1e-9)
    np.testing.assert_array_equal(ss["D_force"], 0.0)


def test_skyhook_forces_in_simulation(damped_car):
    # Independent: f_i = -c_sky * (dz + l_i dtheta + s_i dphi) from the run's recorded states.
    c_sky = 3000.0
    road = damperx.SineRoad(amplitude=0.02, wavelength=10.0, phase_deg=90.0)
    run = damperx.simulate(damped_car, damperx.Skyhook(c_sky), road, SPEED, 1.0, dt=1e-3)
    lever, side, _, _ = geometry(damped_car)
    s = run.states
    dzb = s[:, [1]] + s[:, [3]] * lever + s[:, [5]] * side
    want = -c_sky * dzb
    assert np.max(np.abs(want)) > 10.0  # the test exercises real forces
    np.testing.assert_allclose(run.forces, want, rtol=0, atol=1e-9 * np.max(np.abs(want)))


@tyre_pulls
def test_skyhook_zero_is_passive(damped_car):
    a = damperx.simulate(damped_car, damperx.Skyhook(0.0), BUMP, SPEED, 1.0)
    b = damperx.simulate(damped_car, damperx.Passive(), BUMP, SPEED, 1.0)
    np.testing.assert_array_equal(a.forces, 0.0)
    np.testing.assert_allclose(a.states, b.states, rtol=0, atol=1e-15)


# ------------------------------------------------------------------------------------------
# StateFeedback
# ------------------------------------------------------------------------------------------


def test_state_feedback_state_space_matches_model(damped_car):
    rng = np.random.default_rng(7)
    K = rng.normal(scale=1e3, size=(4, 14))
    A_ref, B_ref = feedback_loop(damped_car, K)
    ss = linear.state_space(damped_car, damperx.StateFeedback(K))
    np.testing.assert_allclose(ss["A"], A_ref, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(ss["B"], B_ref, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(ss["C_force"], -K, rtol=1e-12, atol=1e-12)


def test_force_input_matches_model(paper_car, damped_car):
    # _native.force_input (what lqr designs on) vs MODEL.md's dx/df.
    from damperx import _native

    # rtol 1e-10: the engine takes the columns as a difference of two derivative evaluations
    # (with and without the force), which cancels the spring terms (~ksf/mu) and leaves
    # ~1e-12 relative rounding on the wheel rows.
    for v in (paper_car, damped_car):
        _, _, Bf = open_loop(v)
        np.testing.assert_allclose(_native.force_input(v._to_native()), Bf, rtol=1e-10, atol=1e-15)


@tyre_pulls
def test_state_feedback_reproduces_pd(paper_car):
    # K written from PD's modal law (pinv(M) diag(g) [kp, kd]) must give PD's run exactly.
    kp, kd = 20.0, 5.0
    K = pd_as_state_feedback(paper_car, kp, kd)
    # structure check of the hand-built K: columns are pinv(M) g kp / g kd per mode
    P = np.linalg.pinv(
        np.array(
            [
                [1, 1, 1, 1],
                [-paper_car.a, -paper_car.a, paper_car.b, paper_car.b],
                [paper_car.track / 2, -paper_car.track / 2] * 2,
            ]
        )
    )
    g = np.array([paper_car.ms, paper_car.iyy, paper_car.ixx])
    np.testing.assert_allclose(K[:, 0:6:2], P * g * kp, rtol=1e-12)
    np.testing.assert_allclose(K[:, 1:6:2], P * g * kd, rtol=1e-12)
    np.testing.assert_array_equal(K[:, 6:], 0.0)

    sf = damperx.simulate(paper_car, damperx.StateFeedback(K), BUMP, SPEED, 2.0)
    pd = damperx.simulate(paper_car, damperx.PD(kp=kp, kd=kd), BUMP, SPEED, 2.0)
    for name in ("states", "forces", "body_accel", "tyre_load"):
        got, want = getattr(sf, name), getattr(pd, name)
        scale = np.max(np.abs(want))
        assert scale > 0
        err = np.max(np.abs(got - want)) / scale
        assert err <= 1e-12, f"{name}: StateFeedback vs PD relative difference {err:.3g}"


# ------------------------------------------------------------------------------------------
# LQR
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("car", ["paper_car", "damped_car"])
def test_lqr_default_matches_scipy(car, request):
    v = request.getfixturevalue(car)
    A0, _, Bf = open_loop(v)
    r = 1e-4
    P = solve_continuous_are(A0, Bf, default_q(), r * np.eye(4))
    K_ref = Bf.T @ P / r
    K = damperx.lqr(v).K
    assert K.shape == (4, 14)
    err = rel_err(K, K_ref)
    assert err < 1e-7, f"lqr K vs independent CARE: relative difference {err:.3g}"
    # closed loop stable (independent A - B K)
    ev = np.linalg.eigvals(A0 - Bf @ K)
    assert np.max(ev.real) < -1e-3, f"LQR closed loop not stable: max Re = {np.max(ev.real)}"
    # engine closed loop agrees with the independent one
    ss = linear.state_space(v, damperx.StateFeedback(K))
    np.testing.assert_allclose(ss["A"], A0 - Bf @ K, rtol=1e-12, atol=1e-8)


def test_lqr_custom_weights_matches_scipy(damped_car):
    w = {"heave": 3e6, "pitch_rate": 10.0, "wheel": 5e3, "wheel_fl": 7e3, "wheel_rr_rate": 20.0}
    q = np.diag([3e6, 1e3, 1e5, 10.0, 1e5, 1e3, 7e3, 1.0, 5e3, 1.0, 5e3, 1.0, 5e3, 20.0])
    r = 3e-5
    A0, _, Bf = open_loop(damped_car)
    P = solve_continuous_are(A0, Bf, q, r * np.eye(4))
    K_ref = Bf.T @ P / r
    K = damperx.lqr(damped_car, weights=w, r=r).K
    err = rel_err(K, K_ref)
    assert err < 1e-7, f"lqr(custom weights) K vs independent CARE: relative difference {err:.3g}"


@tyre_pulls
def test_lqr_beats_passive_on_bump(damped_car):
    sf = damperx.lqr(damped_car)
    run = damperx.simulate(damped_car, sf, BUMP, SPEED, 3.0)
    pas = damperx.simulate(damped_car, damperx.Passive(), BUMP, SPEED, 3.0)
    rms_lqr = np.sqrt(np.mean(run.heave**2))
    rms_pas = np.sqrt(np.mean(pas.heave**2))
    # measured ratio ~0.73 on this car and bump; 0.9 asks for a clear win, not a tie
    assert rms_lqr < 0.9 * rms_pas, f"LQR heave RMS {rms_lqr:.4g} m vs passive {rms_pas:.4g} m"
    # the run really used f = -K x: forces from the recorded states
    want = -run.states @ sf.K.T
    np.testing.assert_allclose(run.forces, want, rtol=0, atol=1e-9 * np.max(np.abs(want)))


@pytest.mark.parametrize(
    "kwargs, parameter",
    [
        ({"weights": {"heav": 1.0}}, "weights"),
        ({"weights": {"heave": -1.0}}, "weights"),
        ({"weights": {"wheel": float("nan")}}, "weights"),
        ({"r": -1e-4}, "r"),
        ({"r": 0.0}, "r"),
        ({"r": float("nan")}, "r"),
        ({"r": float("inf")}, "r"),
    ],
)
def test_lqr_bad_input(paper_car, kwargs, parameter):
    with pytest.raises(damperx.ParameterError) as exc:
        damperx.lqr(paper_car, **kwargs)
    assert exc.value.parameter is not None and exc.value.parameter.startswith(parameter), (
        f"expected parameter {parameter!r}, got {exc.value.parameter!r}"
    )


# ------------------------------------------------------------------------------------------
# Bad input
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "K",
    [np.zeros((3, 14)), np.zeros((4, 13)), np.zeros(56), np.zeros((14, 4))],
)
def test_state_feedback_bad_shape(K):
    with pytest.raises(damperx.ParameterError) as exc:
        damperx.StateFeedback(K)
    assert exc.value.parameter == "K"


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -float("inf")])
def test_state_feedback_non_finite(bad):
    K = np.zeros((4, 14))
    K[2, 5] = bad
    with pytest.raises(damperx.ParameterError) as exc:
        damperx.StateFeedback(K)
    assert exc.value.parameter is not None and exc.value.parameter.startswith("K")


@pytest.mark.parametrize("c_sky", [-1.0, float("nan"), float("inf")])
def test_skyhook_bad_c_sky(c_sky):
    with pytest.raises(damperx.ParameterError) as exc:
        damperx.Skyhook(c_sky)
    assert exc.value.parameter == "c_sky"


def test_skyhook_c_sky_not_a_number():
    with pytest.raises(damperx.ParameterError) as exc:
        damperx.Skyhook("2000")  # type: ignore[arg-type]
    assert exc.value.parameter == "c_sky"
