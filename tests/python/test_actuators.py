"""Real actuators and sensors: force lag, saturation, rate limit and seeded sensor noise.

Independent references, per test:
- lag: the closed loop of conftest.open_loop / conftest.controller_law (MODEL.md alone) with four
  lag states ``dfa = w (f_cmd - fa)``, ``w = 2 pi bandwidth``, solved exactly on a sine road
  (steady-state phasor + expm transient) and compared with damperx.simulate; the ideal run as
  the bandwidth grows; the RK4 limit |h lambda| <= 2.5 at the lag pole -w;
- saturation: max |f| against the limit itself, and the batch saturation columns recomputed
  with numpy from a replayed run's force trace;
- rate limit: the finite differences of the recorded forces (RK4's update is a convex
  combination of four clamped stage slopes, so |dF| <= R dt holds to rounding; no stage slack
  is needed and only 1e-9 relative is allowed);
- noise: superposition/linearity of the linear loop; the noise recovered from the force
  feed-through ``f - C x = -pinv(M) g k n`` against the PSD SensorNoise states (variance and
  autocorrelation from its Wiener-Khinchin integral, Welch PSD); the exact first-order-hold
  discretisation of the loop with the noise linear over each step; the ensemble at dt 1 ms
  vs 0.5 ms; the exact stationary heave variance from a Lyapunov equation of the loop and
  the stated noise filter.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import (
    allocation_matrix,
    closed_loop,
    controller_law,
    geometry,
    open_loop,
    sine_corner_phasors,
    tyre_pulls,
)
from scipy.linalg import expm

import damperx
from damperx import _native
from damperx.actuator import Actuator
from damperx.spec import hardware_spec

SPEED = 20.0
BUMP = damperx.BumpRoad(height=0.05, ramp=0.5, top=1.0, start=2.0)
NOISE_NAMES = ("heave", "heave_rate", "pitch", "pitch_rate", "roll", "roll_rate")
CORNERS = ("fl", "fr", "rl", "rr")


def lagged_loop(v: damperx.Vehicle, ctrl, bandwidth: float) -> tuple[np.ndarray, np.ndarray]:
    """Independent 18-state loop: plant + the four lagged forces fa, f = fa.

    ``dx = A0 x + Bw w + Bf fa``, ``dfa = w (Cf x + Df w - fa)``, ``w = 2 pi bandwidth``;
    ``ctrl`` is a PD (conftest's law) or a (4, 14) gain K (``Cf = -K``, ``Df = 0``).
    """
    A0, Bw, Bf = open_loop(v)
    if isinstance(ctrl, np.ndarray):
        Cf, Df = -ctrl, np.zeros((4, Bw.shape[1]))
    else:
        Cf, Df, _, _ = controller_law(v, ctrl)
    om = 2 * np.pi * bandwidth
    A = np.block([[A0, Bf], [om * Cf, -om * np.eye(4)]])
    B = np.vstack([Bw, om * Df])
    return A, B


def modal_gain_column(v: damperx.Vehicle, channel: int, kp: float, kd: float) -> np.ndarray:
    """Force per unit noise on measured channel ``channel`` under PD: -pinv(M) g_m (kp or kd)."""
    P = np.linalg.pinv(allocation_matrix(v))
    g = (v.ms, v.iyy, v.ixx)[channel // 2]
    return -P[:, channel // 2] * g * (kd if channel % 2 else kp)


# ------------------------------------------------------------------------------------------
# Actuator lag
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("kind", ["pd", "skyhook", "state_feedback"])
def test_lag_state_space_matches_model(damped_car, kind):
    lever, side, _, _ = geometry(damped_car)
    if kind == "pd":
        ctrl, law = damperx.PD(kp=15.0, kd=4.0), damperx.PD(kp=15.0, kd=4.0)
    elif kind == "skyhook":
        # f_i = -c (dz + l_i dtheta + s_i dphi): K from MODEL.md's levers and sides
        law = np.zeros((4, 14))
        law[:, 1], law[:, 3], law[:, 5] = 2000.0, 2000.0 * lever, 2000.0 * side
        ctrl = damperx.Skyhook(2000.0)
    else:
        law = np.random.default_rng(3).normal(scale=500.0, size=(4, 14))
        ctrl = damperx.StateFeedback(law)
    A_ref, B_ref = lagged_loop(damped_car, law, 4.0)
    ss = _native.state_space(damped_car._to_native(), ctrl._to_native(),
                            hardware_spec(Actuator(bandwidth=4.0), None))
    assert ss["A"].shape == (18, 18)
    np.testing.assert_allclose(ss["A"], A_ref, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(ss["B"], B_ref, rtol=1e-12, atol=1e-9)


@pytest.mark.parametrize("bandwidth", [2.0, 8.0])
def test_lag_run_matches_exact_linear_solution(damped_car, bandwidth):
    # Exact solution on a two-track sine road from rest: x(t) = xss(t) - e^{At} xss(0), with
    # xss(t) = Im(X e^{jwt}), X = (jw - A)^-1 B W and W the corner phasors (zr and dzr = jw zr).
    ctrl = damperx.PD()
    road = damperx.SineRoad(amplitude=0.02, wavelength=8.0, phase_deg=90.0)
    dt, T = 1e-3, 2.0
    run = damperx.simulate(
        damped_car, ctrl, road, SPEED, T, dt=dt, actuator=damperx.Actuator(bandwidth=bandwidth)
    )
    A, B = lagged_loop(damped_car, ctrl, bandwidth)
    w = 2 * np.pi * SPEED / road.wavelength
    Z = sine_corner_phasors(road, damped_car, SPEED)
    W = np.concatenate([Z, 1j * w * Z, np.zeros(6)])
    X = np.linalg.solve(1j * w * np.eye(18) - A, B @ W)
    t = run.t
    xss = np.imag(X[None, :] * np.exp(1j * w * t)[:, None])
    step = expm(A * dt)
    trans = np.empty((t.size, 18))
    trans[0] = xss[0]
    for k in range(1, t.size):
        trans[k] = step @ trans[k - 1]
    x = xss - trans
    # the lag matters here: forces differ clearly from the ideal actuator's
    ideal = damperx.simulate(damped_car, ctrl, road, SPEED, T, dt=dt)
    scale_f = np.max(np.abs(x[:, 14:]))
    assert np.max(np.abs(ideal.forces - x[:, 14:])) > 0.05 * scale_f
    for name, got, want in (("states", run.states, x[:, :14]), ("forces", run.forces, x[:, 14:])):
        err = np.max(np.abs(got - want)) / np.max(np.abs(want))
        # RK4 truncation: measured 2.5e-7 (states) at dt = 1e-3, falling 16x per halving of dt
        assert err < 1e-6, f"{name}: lagged run vs exact linear solution, rel. error {err:.3g}"


@tyre_pulls
def test_lag_approaches_ideal_as_bandwidth_grows(paper_car):
    dt = 2.5e-4  # lets the lag pole reach 2 pi 1591 rad/s inside RK4's limit
    ideal = damperx.simulate(paper_car, damperx.PD(), BUMP, SPEED, 1.0, dt=dt)
    scale = np.max(np.abs(ideal.forces))
    errs = []
    for bw in (20.0, 100.0, 500.0):
        act = damperx.Actuator(bandwidth=bw)
        run = damperx.simulate(paper_car, damperx.PD(), BUMP, SPEED, 1.0, dt=dt, actuator=act)
        errs.append(np.max(np.abs(run.forces - ideal.forces)) / scale)
    # first-order lag: force error ~ tau df/dt, tau = 1/(2 pi B): 5x the bandwidth -> ~1/5
    assert errs[1] < 0.3 * errs[0] and errs[2] < 0.3 * errs[1], f"errors {errs}"
    assert errs[2] < 0.02, f"500 Hz lag still {errs[2]:.3g} of the peak force from ideal"


def test_lag_too_fast_for_step(paper_car):
    bw = 1000.0
    limit = 2.5 / (2 * np.pi * bw)  # RK4 |h lambda| <= 2.5 at the lag pole
    with pytest.raises(damperx.StepSizeError) as exc:
        damperx.simulate(
            paper_car, damperx.PD(), BUMP, SPEED, 0.05, dt=1.05 * limit,
            actuator=damperx.Actuator(bandwidth=bw),
        )
    assert "actuator-lag" in str(exc.value)
    assert exc.value.parameter == "dt"
    damperx.simulate(
        paper_car, damperx.PD(), BUMP, SPEED, 0.05, dt=0.95 * limit,
        actuator=damperx.Actuator(bandwidth=bw),
    )


# ------------------------------------------------------------------------------------------
# Saturation
# ------------------------------------------------------------------------------------------


@tyre_pulls
@pytest.mark.parametrize("bandwidth", [None, 10.0])
def test_saturation_clamps_exactly(paper_car, bandwidth):
    S = 250.0
    free = damperx.simulate(
        paper_car, damperx.PD(), BUMP, SPEED, 2.0, actuator=damperx.Actuator(bandwidth=bandwidth)
    )
    assert np.max(np.abs(free.forces)) > S * 1.2  # the limit will bite
    run = damperx.simulate(
        paper_car, damperx.PD(), BUMP, SPEED, 2.0,
        actuator=damperx.Actuator(saturation=S, bandwidth=bandwidth),
    )
    assert np.max(np.abs(run.forces)) == S
    # a limit above the peak changes nothing
    loose = damperx.simulate(
        paper_car, damperx.PD(), BUMP, SPEED, 2.0,
        actuator=damperx.Actuator(saturation=2 * np.max(np.abs(free.forces)), bandwidth=bandwidth),
    )
    np.testing.assert_array_equal(loose.forces, free.forces)
    np.testing.assert_array_equal(loose.states, free.states)


def saturation_stats(f: np.ndarray, S: float, k0: int, dt: float) -> dict[str, np.ndarray]:
    """numpy recomputation: fraction of samples k >= k0 with |f| >= S, longest run (s), runs."""
    at = np.abs(f[k0:]) >= S
    out = {"fraction": at.mean(axis=0), "longest": np.zeros(4), "events": np.zeros(4)}
    for c in range(4):
        padded = np.concatenate([[0], at[:, c].astype(int), [0]])
        starts = np.flatnonzero(np.diff(padded) == 1)
        ends = np.flatnonzero(np.diff(padded) == -1)
        out["events"][c] = starts.size
        out["longest"][c] = (ends - starts).max() * dt if starts.size else 0.0
    return out


@tyre_pulls
def test_saturation_metrics_match_replay(paper_car):
    S, dt, warmup = 120.0, 1e-3, 0.1
    b = damperx.batch(
        paper_car, damperx.PD(), damperx.SineRoad(amplitude=0.03, wavelength=6.0, phase_deg=90.0),
        n_roads=3, speed=[12.0, 16.0, 20.0], duration=1.5, dt=dt, warmup=warmup, progress=False,
        actuator=damperx.Actuator(saturation=S),
    )
    k0 = int(round(warmup / dt))
    saturated_somewhere = False
    for road in range(3):
        run = b.replay(road)
        ref = saturation_stats(run.forces, S, k0, dt)
        row = b.metrics.loc[road]
        for c, name in enumerate(CORNERS):
            got = (
                row[f"saturation_fraction_{name}"],
                row[f"saturation_longest_{name}"],
                row[f"saturation_events_{name}"],
            )
            want = (ref["fraction"][c], ref["longest"][c], ref["events"][c])
            np.testing.assert_allclose(got, want, rtol=1e-12, atol=0, err_msg=f"road {road} {name}")
        saturated_somewhere |= bool(np.any(ref["events"] > 1))
        assert row["force_peak"] <= S
    assert saturated_somewhere  # several separate events, so the counting is exercised


@tyre_pulls
@pytest.mark.parametrize("actuator", [None, damperx.Actuator(bandwidth=5.0)])
def test_saturation_metrics_zero_without_limit(paper_car, actuator):
    b = damperx.batch(
        paper_car, damperx.PD(), BUMP, n_roads=2, speed=[15.0, 20.0], duration=1.0,
        progress=False, actuator=actuator,
    )
    cols = [f"saturation_{q}_{c}" for q in ("fraction", "longest", "events") for c in CORNERS]
    assert (b.metrics[cols].to_numpy() == 0.0).all()
    assert (b.metrics["force_peak"] > 0).all()


# ------------------------------------------------------------------------------------------
# Rate limit
# ------------------------------------------------------------------------------------------


@tyre_pulls
@pytest.mark.parametrize("saturation", [None, 450.0])
def test_rate_limit_bounds_force_slope(paper_car, saturation):
    R, dt = 2000.0, 1e-3
    free = damperx.simulate(
        paper_car, damperx.PD(), BUMP, SPEED, 1.5, dt=dt, actuator=damperx.Actuator(bandwidth=20.0)
    )
    assert np.max(np.abs(np.diff(free.forces, axis=0))) / dt > 2 * R  # the limit will bite
    run = damperx.simulate(
        paper_car, damperx.PD(), BUMP, SPEED, 1.5, dt=dt,
        actuator=damperx.Actuator(bandwidth=20.0, rate_limit=R, saturation=saturation),
    )
    slope = np.max(np.abs(np.diff(run.forces, axis=0))) / dt
    # no RK4 stage slack: the step is dt/6 (k1 + 2k2 + 2k3 + k4) of slopes each within R
    assert slope <= R * (1 + 1e-9), f"max |dF/dt| = {slope} N/s > rate_limit {R}"
    assert slope >= 0.99 * R, f"rate limit never reached: max |dF/dt| = {slope}"


def test_rate_limit_needs_bandwidth():
    with pytest.raises(damperx.ParameterError) as exc:
        damperx.Actuator(rate_limit=1000.0)
    assert exc.value.parameter == "rate_limit"


# ------------------------------------------------------------------------------------------
# Sensor noise
# ------------------------------------------------------------------------------------------


def noisy(car, noise, seed, road=None, ctrl=None, duration=1.0, **kw):
    return damperx.simulate(
        car, ctrl or damperx.PD(), road or damperx.FlatRoad(), SPEED, duration,
        sensor_noise=noise, noise_seed=seed, **kw,
    )


@tyre_pulls
def test_noise_seeded(paper_car):
    n = damperx.SensorNoise(heave=1e-3, pitch_rate=1e-3, roll=1e-4)
    a, b, c = noisy(paper_car, n, 3), noisy(paper_car, n, 3), noisy(paper_car, n, 4)
    np.testing.assert_array_equal(a.forces, b.forces)
    np.testing.assert_array_equal(a.states, b.states)
    assert np.max(np.abs(a.forces - c.forces)) > 0.1 * np.std(a.forces)
    # zero noise is the noiseless run, bit for bit
    z = noisy(paper_car, damperx.SensorNoise(), 3, road=BUMP)
    clean = damperx.simulate(paper_car, damperx.PD(), BUMP, SPEED, 1.0)
    np.testing.assert_array_equal(z.forces, clean.forces)


@tyre_pulls
def test_noise_is_linear_in_std_and_superposes(damped_car):
    # The loop is linear: the force response scales with the noise std (same seed, same
    # normal draws) and adds to the road response.
    s1, s2 = 1e-4, 3e-4
    f1 = noisy(damped_car, damperx.SensorNoise(heave=s1), 11, duration=2.0).forces
    f2 = noisy(damped_car, damperx.SensorNoise(heave=s2), 11, duration=2.0).forces
    ratio = np.std(f2) / np.std(f1)
    assert abs(ratio - s2 / s1) < 1e-9 * s2 / s1, f"force std ratio {ratio} vs {s2 / s1}"
    np.testing.assert_allclose(f2, (s2 / s1) * f1, rtol=0, atol=1e-9 * np.max(np.abs(f2)))
    bump_noise = noisy(damped_car, damperx.SensorNoise(heave=s1), 11, road=BUMP, duration=2.0)
    bump = damperx.simulate(damped_car, damperx.PD(), BUMP, SPEED, 2.0)
    want = bump.forces + f1
    np.testing.assert_allclose(bump_noise.forces, want, rtol=0, atol=1e-9 * np.max(np.abs(want)))


def noise_of_run(run, v, channel, kp, kd):
    """The noise sample n_k of a PD run (no lag) at every step, from the force feed-through
    ``f - C x = -pinv(M) g (kp | kd) n`` of the independent loop; checked equal at every
    corner that has a gain (corners without see none)."""
    C = closed_loop(v, damperx.PD(kp=kp, kd=kd))["C_force"]
    resid = run.forces - run.states @ C.T
    col = modal_gain_column(v, channel, kp, kd)
    use = np.abs(col) > 1e-9 * np.max(np.abs(col))
    est = resid[:, use] / col[use]
    scale = np.max(np.abs(est))
    np.testing.assert_allclose(est, np.broadcast_to(est[:, [0]], est.shape), rtol=0,
                               atol=1e-9 * scale)  # fmt: skip
    np.testing.assert_allclose(resid[:, ~use], 0.0, atol=1e-9 * np.max(np.abs(resid)))
    return est[:, 0]


def stated_autocorrelation(noise: damperx.SensorNoise, channel: int, lags: np.ndarray):
    """R(tau) = int_0^inf G(f) cos(2 pi f tau) df of the PSD stated in SensorNoise's docs (the
    Wiener-Khinchin pair of a one-sided PSD), integrated numerically with scipy's QAWF."""
    from scipy.integrate import quad

    g = lambda f: noise.psd(f)[channel]  # noqa: E731
    out = []
    for tau in lags:
        if tau == 0:
            out.append(quad(g, 0, np.inf)[0])
        else:
            out.append(quad(g, 0, np.inf, weight="cos", wvar=2 * np.pi * tau)[0])
    return np.array(out)


@pytest.mark.parametrize("channel", range(6))
def test_noise_sequence_matches_stated_psd(paper_car, channel):
    # The noise recovered from the forces at every step of a 60 s run, against the PSD the
    # docs state (independent closed forms): its variance and autocorrelation at several lags
    # against the Wiener-Khinchin integral of G(f), and its Welch PSD against G(f) itself.
    from scipy.signal import welch

    sigma = [2e-3, 1e-2, 1e-3, 5e-3, 1e-3, 5e-3][channel]
    kp, kd, dt, fb = 20.0, 5.0, 1e-3, 40.0
    noise = damperx.SensorNoise(**{NOISE_NAMES[channel]: sigma}, bandwidth=fb)
    run = noisy(paper_car, noise, 21 + channel, ctrl=damperx.PD(kp=kp, kd=kd), duration=60.0)
    n = noise_of_run(run, paper_car, channel, kp, kd)
    N = n.size
    lags = np.arange(0, 400)
    R = stated_autocorrelation(noise, channel, lags * dt)
    assert abs(R[0] / sigma**2 - 1) < 1e-6  # the stated PSD integrates to rms^2
    rho = R / R[0]
    got = np.array([np.mean(n[: N - h] * n[h:]) for h in lags[:40]])
    # Bartlett: var of a lag-h sample autocovariance ~ (1/N) sum_k R_k^2 + R_{k+h} R_{k-h}
    full = np.concatenate([R[:0:-1], R])
    for h in (0, 1, 2, 5, 10, 20, 39):
        shifted = np.concatenate([np.zeros(h), full[: full.size - h]])
        back = np.concatenate([full[h:], np.zeros(h)])
        se = np.sqrt(np.sum(full**2 + shifted * back) / N)
        assert abs(got[h] - R[h]) < 4 * se, f"lag {h}: {got[h] / R[0]:.4f} vs {rho[h]:.4f}"
    assert abs(np.mean(n)) < 4 * np.sqrt(np.sum(full) / N), f"noise mean {np.mean(n)}"
    # Welch PSD (Hann, 2048-sample segments) averaged over octave bands up to 3.2 f_b, where
    # aliasing of the 1 kHz sampling adds < 0.1 %. A band of b bins over N/2048 segments has a
    # relative standard error of at most 1/sqrt(b N/2048); allow 4 of them.
    nper = 2048
    f, p = welch(n, fs=1 / dt, nperseg=nper)
    for lo in (2.0, 4.0, 8.0, 16.0, 32.0, 64.0):
        band = (f >= lo) & (f < 2 * lo)
        ratio = np.mean(p[band]) / np.mean(noise.psd(f[band])[:, channel])
        tol = 4 / np.sqrt(band.sum() * N / nper)
        assert abs(ratio - 1) < tol, f"{lo}-{2 * lo} Hz: Welch / stated PSD = {ratio:.3f}"


def test_noise_channel_independent_of_the_others(paper_car):
    # Each channel has its own stream: the heave noise is the same sequence whether or not
    # the roll-rate channel is on. Both are recovered from the feed-through f - C x, which is
    # col_heave n_heave + col_roll_rate n_roll_rate (independent corner patterns).
    kp, kd = 20.0, 5.0
    ctrl = damperx.PD(kp=kp, kd=kd)
    C = closed_loop(paper_car, ctrl)["C_force"]
    cols = np.c_[modal_gain_column(paper_car, 0, kp, kd), modal_gain_column(paper_car, 5, kp, kd)]
    seqs = []
    for extra in (0.0, 1e-2):
        run = noisy(paper_car, damperx.SensorNoise(heave=1e-3, roll_rate=extra), 9, ctrl=ctrl)
        n, *_ = np.linalg.lstsq(cols, (run.forces - run.states @ C.T).T, rcond=None)
        seqs.append(n)
    np.testing.assert_allclose(seqs[1][0], seqs[0][0], rtol=0, atol=1e-9 * 1e-3)
    assert np.max(np.abs(seqs[0][1])) < 1e-9 * 1e-2 < np.std(seqs[1][1])


def test_noise_linear_within_each_step(damped_car):
    # The noise is sampled exactly at the steps and linear in between, so the exact
    # first-order-hold map x_{k+1} = e^{A dt} x_k + G1 n_k + G2 (n_{k+1} - n_k)/dt (from the
    # matrix exponential of the loop augmented with n and its ramp) predicts the run up to
    # RK4's O((|lambda| dt)^5) error; a sample held over the step would not.
    kp, kd, dt = 20.0, 5.0, 1e-3
    ctrl = damperx.PD(kp=kp, kd=kd)
    run = noisy(damped_car, damperx.SensorNoise(heave_rate=1e-2), 5, ctrl=ctrl, duration=1.0, dt=dt)
    cl = closed_loop(damped_car, ctrl)
    _, _, Bf = open_loop(damped_car)
    n = noise_of_run(run, damped_car, 1, kp, kd)
    aug = np.zeros((16, 16))
    aug[:14, :14] = cl["A"]
    aug[:14, 14] = Bf @ modal_gain_column(damped_car, 1, kp, kd)
    aug[14, 15] = 1.0
    E = expm(aug * dt)
    slope = np.diff(n) / dt
    pred = run.states[:-1] @ E[:14, :14].T + np.outer(n[:-1], E[:14, 14]) + np.outer(slope, E[:14, 15])
    step = np.max(np.abs(run.states[1:] - run.states[:-1]), axis=0)
    moving = step > 0  # heave noise moves heave and wheels only (pinv(M)'s heave column)
    assert moving[1] and moving[7]

    def worst(p):
        return np.max(np.max(np.abs(p - run.states[1:]), axis=0)[moving] / step[moving])

    err = worst(pred)
    assert err < 1e-4, f"first-order-hold prediction error / step size: {err:.3g}"
    # the alternative (n_k held over the step) is clearly worse
    held = run.states[:-1] @ E[:14, :14].T + np.outer(n[:-1], E[:14, 14])
    assert worst(held) > 100 * err


NOISE_RUN = dict(n_roads=48, duration=8.0, warmup=2.0, progress=False, lanes=8)


def noise_only_metrics(car, ctrl, noise, dt, seed=5):
    """Noise-driven metrics on a flat road: ``seed`` seeds the sensor noise (the road has no
    randomness), so batches of different seeds are independent draws."""
    b = damperx.batch(car, ctrl, damperx.FlatRoad(), dt=dt, sensor_noise=noise, seed=seed,
                      **NOISE_RUN)  # fmt: skip
    return b.metrics


def test_noise_driven_metrics_converge_in_dt(damped_car):
    """The same stated noise at dt = 1 ms and 0.5 ms, drawn independently (noise seeds 5 and
    6): the ensemble means of noise-driven metrics agree within 3 standard errors of the
    difference of two independent means, sqrt(s_a^2 + s_b^2) / sqrt(n). (With one seed the
    two runs share their noise stream and correlate, rho ~0.3-0.5, so that error would be the
    wrong one.) The comparison is sharp enough to see the sqrt(2) change that per-step white
    noise of a fixed std, the old model, makes between these steps."""
    noise = damperx.SensorNoise(heave=1e-3, heave_rate=1e-2, pitch_rate=1e-2, roll=1e-3)
    ctrl = damperx.PD()
    a = noise_only_metrics(damped_car, ctrl, noise, 1e-3, seed=5)
    b = noise_only_metrics(damped_car, ctrl, noise, 5e-4, seed=6)
    for col in ("heave_rms", "pitch_rms", "roll_rms", "heave_accel_rms", "force_rms_fl",
                "travel_rms_rr"):  # fmt: skip
        ma, mb = a[col].mean(), b[col].mean()
        se = np.hypot(a[col].std(), b[col].std()) / np.sqrt(len(a))
        assert abs(ma - mb) < 3 * se, f"{col}: {ma:.6g} (1 ms) vs {mb:.6g} (0.5 ms), se {se:.3g}"
        assert se < 0.05 * ma  # the comparison is sharp enough to see a sqrt(2) change


def test_noise_driven_heave_matches_stationary_lyapunov(damped_car):
    # Exact stationary heave variance of the independent linear loop (conftest, MODEL.md) driven
    # by the stated noise: each channel's PSD is that of white noise of two-sided PSD G0/2
    # through the Butterworth filter w^2 / (s^2 + sqrt2 w s + w^2), so the augmented state's
    # covariance solves A P + P A^T + B (G0/2) B^T = 0. The batch's mean heave_rms^2 (the
    # window mean of z^2, after a warm-up) must agree within 3 standard errors.
    from scipy.linalg import solve_continuous_lyapunov

    kp, kd = 20.0, 5.0
    ctrl = damperx.PD(kp=kp, kd=kd)
    noise = damperx.SensorNoise(heave=2e-3, heave_rate=1e-2, bandwidth=30.0)
    cl = closed_loop(damped_car, ctrl)
    _, _, Bf = open_loop(damped_car)
    w = 2 * np.pi * noise.bandwidth
    g0 = noise.psd(0.0)
    channels = [0, 1]
    m = 14 + 2 * len(channels)
    A = np.zeros((m, m))
    A[:14, :14] = cl["A"]
    Q = np.zeros((m, m))
    for c, ch in enumerate(channels):
        i = 14 + 2 * c  # filter states (y, dy): ddy = -w^2 y - sqrt2 w dy + w^2 xi
        A[i, i + 1] = 1.0
        A[i + 1, i] = -(w**2)
        A[i + 1, i + 1] = -np.sqrt(2) * w
        Q[i + 1, i + 1] = w**4 * g0[ch] / 2
        A[:14, i] += Bf @ modal_gain_column(damped_car, ch, kp, kd)
    P = solve_continuous_lyapunov(A, -Q)
    for c, ch in enumerate(channels):  # the filter states carry the stated variance
        i = 14 + 2 * c
        assert abs(P[i, i] / [2e-3, 1e-2][c] ** 2 - 1) < 1e-9
    want = P[0, 0]
    got = noise_only_metrics(damped_car, ctrl, noise, 1e-3)["heave_rms"] ** 2
    se = got.std() / np.sqrt(len(got))
    assert abs(got.mean() - want) < 3 * se, f"heave variance {got.mean():.4g} vs {want:.4g}"
    assert se < 0.05 * want


def test_noise_step_must_resolve_bandwidth(paper_car):
    # dt <= 1 / (8 bandwidth): the boundary runs, beyond it simulate and batch refuse naming dt
    fb = 100.0
    noise = damperx.SensorNoise(heave=1e-3, bandwidth=fb)
    limit = 1 / (damperx.MIN_STEPS_PER_PERIOD * fb)
    noisy(paper_car, noise, 1, duration=0.05, dt=limit)
    for call in (
        lambda: noisy(paper_car, noise, 1, duration=0.05, dt=1.01 * limit),
        lambda: damperx.batch(paper_car, damperx.PD(), BUMP, 2, duration=0.05, dt=1.01 * limit,
                              sensor_noise=noise, progress=False),  # fmt: skip
    ):
        with pytest.raises(damperx.ParameterError, match="bandwidth 100 Hz") as exc:
            call()
        assert exc.value.parameter == "dt"
    # zero noise has no band to resolve
    noisy(paper_car, damperx.SensorNoise(bandwidth=fb), 1, duration=0.05, dt=2 * limit)


@tyre_pulls
def test_batch_noise_independent_of_threads_and_lanes(paper_car):
    noise = damperx.SensorNoise(heave=1e-3, heave_rate=1e-2, roll_rate=1e-2)
    common = dict(n_roads=9, seed=17, duration=0.5, progress=False, sensor_noise=noise)
    a = damperx.batch(paper_car, damperx.PD(), BUMP, threads=1, lanes=1, **common)
    b = damperx.batch(paper_car, damperx.PD(), BUMP, threads=2, lanes=8, **common)
    num = a.metrics.select_dtypes("number").columns
    np.testing.assert_array_equal(a.metrics[num].to_numpy(), b.metrics[num].to_numpy())
    # every road has its own noise stream; another seed gives other noise
    assert a.metrics["force_rms_fl"].nunique() == 9
    c = damperx.batch(paper_car, damperx.PD(), BUMP, **dict(common, seed=18))
    assert not np.array_equal(a.metrics["force_rms_fl"], c.metrics["force_rms_fl"])
    # road i's stream is (seed, first_road + i): a later slice reproduces the same rows
    d = damperx.batch(
        paper_car, damperx.PD(), BUMP, **dict(common, n_roads=3, first_road=4), lanes=2
    )
    np.testing.assert_array_equal(d.metrics[num].to_numpy(), a.metrics[num].to_numpy()[4:7])
    # a replay carries the same noise
    run = a.replay(6)
    got = np.array([run.metrics[k] for k in num])
    np.testing.assert_array_equal(got, a.metrics.loc[6, num].to_numpy(dtype=float))


# ------------------------------------------------------------------------------------------
# Bad input
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["saturation", "bandwidth"])
@pytest.mark.parametrize("value", [-1.0, 0.0, float("nan")])
def test_actuator_bad_values(name, value):
    with pytest.raises(damperx.ParameterError) as exc:
        damperx.Actuator(**{name: value})
    assert exc.value.parameter == name


@pytest.mark.parametrize("value", [-1.0, 0.0, float("nan")])
def test_actuator_bad_rate_limit(value):
    with pytest.raises(damperx.ParameterError) as exc:
        damperx.Actuator(bandwidth=10.0, rate_limit=value)
    assert exc.value.parameter == "rate_limit"


def test_actuator_not_a_number():
    with pytest.raises(damperx.ParameterError) as exc:
        damperx.Actuator(saturation="1050")  # type: ignore[arg-type]
    assert exc.value.parameter == "saturation"


@pytest.mark.parametrize("name", NOISE_NAMES)
@pytest.mark.parametrize("value", [-1e-3, float("nan"), float("inf")])
def test_noise_bad_std(name, value):
    with pytest.raises(damperx.ParameterError) as exc:
        damperx.SensorNoise(**{name: value})
    assert exc.value.parameter == name


@pytest.mark.parametrize("value", [-1.0, 0.0, float("nan"), float("inf")])
def test_noise_bad_bandwidth(value):
    with pytest.raises(damperx.ParameterError) as exc:
        damperx.SensorNoise(heave=1e-3, bandwidth=value)
    assert exc.value.parameter == "bandwidth"


def test_hardware_wrong_types(paper_car):
    for kw, name in (({"actuator": 1050.0}, "actuator"), ({"sensor_noise": 1e-3}, "sensor_noise")):
        with pytest.raises(damperx.ParameterError) as exc:
            damperx.simulate(paper_car, damperx.PD(), BUMP, SPEED, 0.1, **kw)
        assert exc.value.parameter == name
        with pytest.raises(damperx.ParameterError) as exc:
            damperx.batch(paper_car, damperx.PD(), BUMP, 1, duration=0.1, progress=False, **kw)
        assert exc.value.parameter == name


def test_noise_seed_negative(paper_car):
    with pytest.raises(damperx.ParameterError) as exc:
        noisy(paper_car, damperx.SensorNoise(heave=1e-3), -1, duration=0.1)
    assert exc.value.parameter == "noise_seed"
