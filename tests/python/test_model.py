"""The model itself: closed-loop matrices, eigenvalues/natural frequencies, Run layout.

Independent references: conftest.closed_loop (numpy matrices built from MODEL.md's equations),
closed-form 2-DOF natural frequencies derived by hand for a symmetric car, and frequencies
measured from free-vibration runs.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import closed_loop, geometry, match_eigenvalues, tyre_pulls

import damperx

CONTROLLERS = [
    damperx.Passive(),
    damperx.PD(),
    damperx.PD(kp=35.0, kd=9.0),
    damperx.LMFC(),
    damperx.LMFC(kp=30.0, kd=3.0, am=-50.0, bm=40.0, km=-2.0),
]
VEHICLES = [
    damperx.Vehicle(),
    damperx.Vehicle(csf=1500.0, csr=1800.0, ct=100.0),
    damperx.Vehicle(ms=1200, mu=45, ksf=21000, ksr=14000, kt=210000, ixx=520, iyy=1900,
                    a=1.1, b=1.6, track=1.5, csf=900, csr=1300, ct=50),
]


@pytest.mark.parametrize("vehicle", VEHICLES, ids=["paper", "damped", "other"])
@pytest.mark.parametrize("ctrl", CONTROLLERS, ids=lambda c: repr(c))
def test_state_space_matches_independent_matrices(vehicle, ctrl):
    """damperx.linear.state_space vs numpy matrices written from MODEL.md (conftest)."""
    got = damperx.linear.state_space(vehicle, ctrl)
    want = closed_loop(vehicle, ctrl)
    for key in ("A", "B", "C_force", "D_force"):
        g, w = np.asarray(got[key]), want[key]
        assert g.shape == w.shape, key
        scale = max(np.max(np.abs(w)), 1e-300)
        err = np.max(np.abs(g - w)) / scale
        assert err < 1e-12, f"{key}: max relative difference {err:.3e}"


# ---------------------------------------------------------------------------------------------
# Hand-derived natural frequencies of a symmetric car (a = b, ksf = ksr = k, no dampers).
#
# With a = b and equal springs the modes decouple into four 2-DOF / 1-DOF problems:
#   heave: body q = z (mass ms, 4 springs), all wheels zu:
#       (4k - ms W)(k + kt - mu W) - 4 k^2 = 0               W = omega^2
#   pitch: theta (Iyy), wheels zu_f = -p, zu_r = +p (lever a):
#       (4k a^2 - Iyy W)(k + kt - mu W) - 4 k^2 a^2 = 0
#   roll:  phi (Ixx), wheels zu_left = +p, zu_right = -p (lever w/2): as pitch with a -> w/2
#   warp:  wheels (+, -, -, +), body still:  W = (k + kt)/mu
# Each quadratic: ms mu W^2 - (ms (k+kt) + 4 k mu L^2 ... ) W + 4 k kt L^2 = 0, solved below.
# ---------------------------------------------------------------------------------------------

SYM = damperx.Vehicle(a=1.5, b=1.5, ksf=16500.0, ksr=16500.0)


def two_dof_roots(inertia: float, lever: float, k: float, kt: float, mu: float) -> np.ndarray:
    """Roots W of (4 k L^2 - I W)(k + kt - mu W) - 4 k^2 L^2 = 0 (L = 1 for heave)."""
    kb = 4 * k * lever**2
    # I mu W^2 - (I (k + kt) + kb mu) W + kb (k + kt) - 4 k^2 L^2 = 0
    c2 = inertia * mu
    c1 = -(inertia * (k + kt) + kb * mu)
    c0 = kb * (k + kt) - 4 * k**2 * lever**2
    disc = np.sqrt(c1**2 - 4 * c2 * c0)
    return np.array([(-c1 - disc) / (2 * c2), (-c1 + disc) / (2 * c2)])


def hand_frequencies(v: damperx.Vehicle) -> dict[str, np.ndarray]:
    k, kt, mu = v.ksf, v.kt, v.mu
    return {
        "heave": np.sqrt(two_dof_roots(v.ms, 1.0, k, kt, mu)),
        "pitch": np.sqrt(two_dof_roots(v.iyy, v.a, k, kt, mu)),
        "roll": np.sqrt(two_dof_roots(v.ixx, v.track / 2, k, kt, mu)),
        "warp": np.array([np.sqrt((k + kt) / mu)]),
    }


def test_symmetric_free_plant_eigenvalues_match_hand_derivation():
    """linear.eigenvalues(Passive) of the undamped symmetric car: purely imaginary, and the
    seven positive imaginary parts equal the hand-derived closed-form frequencies."""
    ev = damperx.linear.eigenvalues(SYM, damperx.Passive())
    assert ev.shape == (14,)
    assert np.max(np.abs(ev.real)) < 1e-9 * np.max(np.abs(ev))
    got = np.sort(ev.imag[ev.imag > 0])
    want = np.sort(np.concatenate(list(hand_frequencies(SYM).values())))
    assert got.shape == (7,)
    np.testing.assert_allclose(got, want, rtol=1e-10)


def zero_crossing_frequency(t: np.ndarray, y: np.ndarray) -> float:
    """Angular frequency from linearly interpolated zero crossings (first to last)."""
    s = np.sign(y)
    idx = np.nonzero(s[:-1] * s[1:] < 0)[0]
    tc = t[idx] - y[idx] * (t[idx + 1] - t[idx]) / (y[idx + 1] - y[idx])
    assert tc.size >= 5, "too few zero crossings"
    half_periods = tc.size - 1
    return np.pi * half_periods / (tc[-1] - tc[0])


def mode_initial_state(v: damperx.Vehicle, mode: str, which: int) -> tuple[np.ndarray, int]:
    """Exact initial state of one hand-derived normal mode, and the state index to watch."""
    freqs = hand_frequencies(v)
    x0 = np.zeros(14)
    k, kt, mu = v.ksf, v.kt, v.mu
    if mode == "warp":
        x0[6::2] = 0.01 * np.array([1.0, -1.0, -1.0, 1.0])
        return x0, 6
    W = freqs[mode][which] ** 2
    # second row of the 2x2 problem: -k L q + (k + kt - mu W) p = 0 -> p = k L q / (k+kt-mu W)
    lever = {"heave": 1.0, "pitch": v.a, "roll": v.track / 2}[mode]
    q = 0.01 if mode == "heave" else 0.005
    p = k * lever * q / (k + kt - mu * W)
    if mode == "heave":
        x0[0] = q
        x0[6::2] = p
        return x0, 0
    if mode == "pitch":  # zu_f = -p, zu_r = +p
        x0[2] = q
        x0[6::2] = p * np.array([-1.0, -1.0, 1.0, 1.0])
        return x0, 2
    x0[4] = q  # roll: zu_left = +p, zu_right = -p
    x0[6::2] = p * np.array([1.0, -1.0, 1.0, -1.0])
    return x0, 4


@tyre_pulls
@pytest.mark.parametrize(
    "mode,which",
    [("heave", 0), ("heave", 1), ("pitch", 0), ("pitch", 1), ("roll", 0), ("roll", 1),
     ("warp", 0)],
)
def test_free_vibration_frequency_matches_hand_derivation(mode, which):
    """A simulate() run started in a hand-derived normal mode oscillates at that mode's
    hand-derived frequency (zero crossings), within 0.5 %; the run also stays in the mode."""
    x0, idx = mode_initial_state(SYM, mode, which)
    want = hand_frequencies(SYM)[mode][which]
    duration = 12 * 2 * np.pi / want
    run = damperx.simulate(SYM, damperx.Passive(), damperx.FlatRoad(), 20.0, duration,
                           dt=1e-3, initial_state=x0)
    y = run.states[:, idx]
    got = zero_crossing_frequency(run.t, y)
    assert abs(got - want) / want < 5e-3, f"{mode}[{which}]: {got:.5f} vs {want:.5f} rad/s"
    # amplitude is preserved (undamped) -- a pure mode, no beating
    assert np.max(np.abs(y)) == pytest.approx(abs(x0[idx]), rel=1e-3)


@pytest.mark.parametrize("ctrl", [damperx.PD(), damperx.LMFC()], ids=["PD", "LMFC"])
def test_paper_car_closed_loop_eigenvalues(paper_car, ctrl):
    """linear.eigenvalues for the paper's car vs numpy.linalg.eigvals of the independent A."""
    got = damperx.linear.eigenvalues(paper_car, ctrl)
    want = np.linalg.eigvals(closed_loop(paper_car, ctrl)["A"])
    assert match_eigenvalues(got, want) < 1e-8
    # the closed loop is stable (every real part negative): MODEL.md's controllers regulate
    assert np.max(got.real) < 0


# ---------------------------------------------------------------------------------------------
# Run layout sanity
# ---------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def sample_run():
    v = damperx.Vehicle(csf=800.0, csr=900.0, ct=60.0)
    return damperx.simulate(v, damperx.PD(), damperx.SineRoad(0.03, 12.0, 90.0), 15.0, 2.0,
                            dt=1e-3)


@tyre_pulls
def test_run_shapes(sample_run):
    """Shapes documented in run.Run (reference: the docstring / brief)."""
    r = sample_run
    n1 = 2001
    assert r.t.shape == (n1,)
    np.testing.assert_allclose(r.t, np.arange(n1) * 1e-3, rtol=0, atol=1e-12)
    assert r.states.shape == (n1, 14)
    assert r.reference_model.shape == (n1, 3)
    for name in ("forces", "road", "suspension_travel", "tyre_load"):
        assert getattr(r, name).shape == (n1, 4), name
    assert r.body_accel.shape == (n1, 3)


@tyre_pulls
def test_views_equal_states(sample_run):
    """heave/pitch/roll/wheels are views of states columns 0, 2, 4, 6::2."""
    r = sample_run
    for prop, col in (("heave", 0), ("pitch", 2), ("roll", 4)):
        arr = getattr(r, prop)
        assert np.shares_memory(arr, r.states)
        np.testing.assert_array_equal(arr, r.states[:, col])
    np.testing.assert_array_equal(r.wheels, r.states[:, 6::2])


@tyre_pulls
def test_body_accel_is_derivative_of_rates(sample_run):
    """body_accel columns vs a central finite difference of heave/pitch/roll rates."""
    r = sample_run
    for j in range(3):
        rate = r.states[:, 2 * j + 1]
        fd = np.gradient(rate, r.t)[1:-1]
        acc = r.body_accel[1:-1, j]
        err = np.max(np.abs(fd - acc)) / np.max(np.abs(acc))
        assert err < 2e-3, f"mode {j}: {err:.2e}"


@tyre_pulls
def test_derived_traces_follow_model(sample_run):
    """suspension_travel = zb - zu, tyre_load = kt (zr - zu) + ct (dzr - dzu), body_accel and
    forces consistent with the plant equations (MODEL.md), all from the recorded states."""
    r = sample_run
    v = r.meta["vehicle"]
    lever, side, k, c = geometry(v)
    x = r.states
    zb = x[:, [0]] + x[:, [2]] * lever + x[:, [4]] * side
    dzb = x[:, [1]] + x[:, [3]] * lever + x[:, [5]] * side
    zu, dzu = x[:, 6::2], x[:, 7::2]
    travel = zb - zu
    np.testing.assert_allclose(r.suspension_travel, travel, rtol=0,
                               atol=1e-12 * np.max(np.abs(travel)))
    F = -k * travel - c * (dzb - dzu) + r.forces
    accel = np.column_stack([F.sum(1) / v.ms, F @ lever / v.iyy, F @ side / v.ixx])
    np.testing.assert_allclose(r.body_accel / np.max(np.abs(accel), axis=0),
                               accel / np.max(np.abs(accel), axis=0), rtol=0, atol=1e-9)
    dzr = np.gradient(r.road, r.t, axis=0)
    tyre = v.kt * (r.road - zu) + v.ct * (dzr - dzu)
    scale = np.max(np.abs(tyre))
    assert np.max(np.abs(r.tyre_load - tyre)[1:-1]) < 1e-4 * scale


def test_state_names_follow_model_md():
    # MODEL.md: [z, dz, theta, dtheta, phi, dphi, zu_fl, dzu_fl, zu_fr, dzu_fr, zu_rl, dzu_rl,
    # zu_rr, dzu_rr]; the engine's names (exported to Python) must label that order.
    model_md = ["z", "dz", "theta", "dtheta", "phi", "dphi"] + [
        f"{d}zu_{c}" for c in ("fl", "fr", "rl", "rr") for d in ("", "d")
    ]
    rename = {"z": "heave", "theta": "pitch", "phi": "roll"}
    want = []
    for s in model_md:
        rate = s.startswith("d")
        base = s[1:] if rate else s
        name = rename.get(base, base.replace("zu_", "wheel_"))
        want.append(name + ("_rate" if rate else ""))
    assert list(damperx.STATE_NAMES) == want
