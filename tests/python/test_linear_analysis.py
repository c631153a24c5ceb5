"""Exact linear analysis (damperx.linear): outputs, frequency responses, modes, random response.

Independent references, per test:
- frequency_response: the steady state of damperx.simulate on a SineRoad, fitted by least squares
  (the simulator shares no code with the numpy transfer function but the engine derivative);
- modes: eigenvalues of conftest.closed_loop (written from MODEL.md alone), and for a
  symmetric car (a = b, equal springs) the hand-derived quarter-car quartics of the heave,
  pitch and roll modes plus the wheel-only warp mode;
- random_response: (i) scipy.integrate.quad_vec (adaptive Gauss-Kronrod) on an integrand built
  from conftest.closed_loop, MODEL.md's Wk formula and a closed-form coherence, (ii) Monte-Carlo
  damperx.batch means of squares with their 95 % confidence interval.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import closed_loop, match_eigenvalues, tyre_pulls

import damperx
from damperx import linear

SPEED = 20.0
CORNERS = ("fl", "fr", "rl", "rr")


# ------------------------------------------------------------------------------------------
# outputs / frequency_response vs simulation
# ------------------------------------------------------------------------------------------


def kind(name: str) -> str:
    """Outputs of one physical kind share a unit and a scale."""
    if name in ("heave", "pitch", "roll"):
        return "position"
    if name.endswith("_accel"):
        return "accel"
    return name.rsplit("_", 1)[0]  # travel, tyre_load, force


def settle_time(car, ctrl) -> float:
    sigma = -np.max(np.linalg.eigvals(closed_loop(car, ctrl)["A"]).real)
    return 22.0 / sigma  # slowest mode decayed by e^-22


@tyre_pulls
@pytest.mark.parametrize("ctrl", [damperx.PD(), damperx.LMFC()], ids=["PD", "LMFC"])
@pytest.mark.parametrize(
    "wavelength, phase", [(20.0, 0.0), (8.0, 90.0), (2.5, 180.0), (5.0, 37.0)]
)
def test_frequency_response_matches_simulated_steady_state(damped_car, ctrl, wavelength, phase):
    # Road: left A sin(wt), right A sin(wt - p) -> excitation (1, e^{-jp}); the steady state of
    # every recorded output must be A (Re H sin wt + Im H cos wt).
    amp = 0.01
    road = damperx.SineRoad(amplitude=amp, wavelength=wavelength, phase_deg=phase)
    w = 2 * np.pi * SPEED / wavelength
    f = w / (2 * np.pi)
    excitation = {0.0: "symmetric", 180.0: "antisymmetric"}.get(
        phase, (1.0, np.exp(-1j * np.deg2rad(phase)))
    )
    seat = (0.3, -0.4)
    H = linear.frequency_response(damped_car, ctrl, [f], SPEED, excitation, seat=seat).iloc[0]
    dt = 1e-3
    period = 1.0 / f
    spp = round(period / dt)
    assert abs(spp * dt - period) < 1e-12
    n_per = max(1, round(1.0 / period))
    duration = np.ceil((settle_time(damped_car, ctrl) + n_per * period) / period) * period
    run = damperx.simulate(damped_car, ctrl, road, SPEED, duration, dt=dt)
    m = n_per * spp
    t = run.t[-m:]
    basis = np.column_stack([np.sin(w * t), np.cos(w * t)])
    sim = {
        "heave": run.states[:, 0],
        "pitch": run.states[:, 2],
        "roll": run.states[:, 4],
        "heave_accel": run.body_accel[:, 0],
        "pitch_accel": run.body_accel[:, 1],
        "roll_accel": run.body_accel[:, 2],
        "seat_accel": run.body_accel[:, 0]
        - seat[0] * run.body_accel[:, 1]
        + seat[1] * run.body_accel[:, 2],
    }
    for i, c in enumerate(CORNERS):
        sim[f"travel_{c}"] = run.suspension_travel[:, i]
        sim[f"tyre_load_{c}"] = run.tyre_load[:, i]
        sim[f"force_{c}"] = run.forces[:, i]
    assert set(sim) == set(linear.OUTPUT_NAMES)
    for name, series in sim.items():
        coef, *_ = np.linalg.lstsq(basis, series[-m:], rcond=None)
        got = coef[0] + 1j * coef[1]
        want = amp * H[name]
        # scale: the largest response of the same kind (roll is ~0 on a symmetric road)
        scale = max(abs(amp * H[k]) for k in linear.OUTPUT_NAMES if kind(k) == kind(name))
        assert abs(got - want) <= 2e-3 * abs(want) + 1e-8 * scale, (
            f"{name}: simulated {got:.6e}, H gives {want:.6e}"
        )


def test_outputs_rows_are_the_engine_quantities(damped_car):
    # Accelerations are rows of A and B: applying C, D to an arbitrary (x, w) must equal the
    # derivative of conftest's independent closed loop at that point.
    rng = np.random.default_rng(3)
    ctrl = damperx.LMFC()
    out = linear.outputs(damped_car, ctrl, seat=(0.25, 0.5))
    ref = closed_loop(damped_car, ctrl)
    x = rng.normal(size=ref["A"].shape[0])
    w = rng.normal(size=14)
    y = dict(zip(out.names, out.C @ x + out.D @ w))
    dx = ref["A"] @ x + ref["B"] @ w
    assert y["seat_accel"] == pytest.approx(dx[1] - 0.25 * dx[3] + 0.5 * dx[5], rel=1e-9)
    assert y["pitch_accel"] == pytest.approx(dx[3], rel=1e-9)
    v = damped_car
    lever = [-v.a, -v.a, v.b, v.b]
    side = [v.track / 2, -v.track / 2, v.track / 2, -v.track / 2]
    for i, c in enumerate(CORNERS):
        travel = x[0] + lever[i] * x[2] + side[i] * x[4] - x[6 + 2 * i]
        tyre = v.kt * (w[i] - x[6 + 2 * i]) + v.ct * (w[4 + i] - x[7 + 2 * i])
        force = ref["C_force"][i] @ x + ref["D_force"][i] @ w
        assert y[f"travel_{c}"] == pytest.approx(travel, rel=1e-12)
        assert y[f"tyre_load_{c}"] == pytest.approx(tyre, rel=1e-12)
        assert y[f"force_{c}"] == pytest.approx(force, rel=1e-9)


# ------------------------------------------------------------------------------------------
# modes
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("ctrl", [damperx.Passive(), damperx.PD(), damperx.LMFC()],
                         ids=["Passive", "PD", "LMFC"])
def test_modes_agree_with_independent_eigenvalues(damped_car, ctrl):
    lam = np.linalg.eigvals(closed_loop(damped_car, ctrl)["A"])
    df = linear.modes(damped_car, ctrl)
    # one row per real eigenvalue and per conjugate pair
    full = np.concatenate(
        [df.eigenvalue.to_numpy(), np.conj(df.eigenvalue[df.f_d_hz > 0].to_numpy())]
    )
    assert match_eigenvalues(full, lam) < 1e-8
    ev = df.eigenvalue.to_numpy()
    np.testing.assert_allclose(df.f_n_hz, np.abs(ev) / (2 * np.pi), rtol=1e-12)
    np.testing.assert_allclose(df.zeta, -ev.real / np.abs(ev), rtol=1e-12)
    assert np.all(df.weak == (df.zeta < 0.05))


def quarter_car_roots(M, mu, k, c, kt, ct):
    """Roots of det[[M s^2 + cs + k, -(cs + k)], [-(cs + k), mu s^2 + (c + ct)s + k + kt]]."""
    p1 = np.array([M, c, k])
    p2 = np.array([mu, c + ct, k + kt])
    coupling = np.array([c, k])
    return np.roots(np.polysub(np.polymul(p1, p2), np.polymul(coupling, coupling)))


def test_modes_of_symmetric_car_match_hand_derivation():
    # a = b and equal corners decouple heave, pitch and roll: each is a quarter car with body
    # mass ms/4, Iyy/(4 a^2), Ixx/w^2 (per corner), and the warp mode (fl, rr up; fr, rl down)
    # moves the wheels alone: mu s^2 + (c + ct) s + (k + kt).
    car = damperx.Vehicle(a=1.5, b=1.5, ksf=18000.0, ksr=18000.0, csf=1200.0, csr=1200.0,
                          ct=150.0)
    k, c, kt, ct, mu = 18000.0, 1200.0, car.kt, 150.0, car.mu
    masses = {"heave": car.ms / 4, "pitch": car.iyy / (4 * 1.5**2), "roll": car.ixx / car.track**2}
    df = linear.modes(car, damperx.Passive())
    assert len(df) == 7  # all oscillatory: 3 body + 4 wheel
    for label, M in masses.items():
        roots = quarter_car_roots(M, mu, k, c, kt, ct)
        body = roots[np.argmin(np.abs(roots))]  # slow root is the body mode
        body = complex(body.real, abs(body.imag))
        row = df[df.label == label]
        assert len(row) == 1, df
        assert abs(row.eigenvalue.iloc[0] - body) < 1e-8 * abs(body)
        assert row.zeta.iloc[0] == pytest.approx(-body.real / abs(body), rel=1e-9)
        hop = roots[np.argmax(np.abs(roots))]
        assert np.min(np.abs(df.eigenvalue.to_numpy() - complex(hop.real, abs(hop.imag)))) < 1e-7 * abs(hop)
    wn = np.sqrt((k + kt) / mu)
    zeta = (c + ct) / (2 * np.sqrt((k + kt) * mu))
    hops = df[df.label == "wheel hop"]
    assert len(hops) == 4
    warp = hops.iloc[np.argmin(np.abs(hops.f_n_hz - wn / (2 * np.pi)))]
    assert warp.f_n_hz == pytest.approx(wn / (2 * np.pi), rel=1e-9)
    assert warp.zeta == pytest.approx(zeta, rel=1e-9)
    assert "anti-phase" in warp.detail


def test_paper_car_wheel_hop_is_flagged_weak():
    # MODEL.md: with no passive dampers the wheel hop (~9.4 Hz) is damped only through the body
    # feedback, with decay times of seconds to tens of seconds.
    for ctrl in (damperx.PD(), damperx.LMFC()):
        df = linear.modes(damperx.Vehicle(), ctrl)
        hop = df[df.label == "wheel hop"]
        assert len(hop) == 4 and hop.weak.all()
        assert np.all(np.abs(hop.f_n_hz - 9.4) < 0.1)
        assert hop.decay_time_s.max() > 20.0
        assert not df[df.label.isin(["heave", "pitch", "roll"])].weak.any()
    lm = linear.modes(damperx.Vehicle(), damperx.LMFC())
    ref = lm[lm.label == "reference model"]
    assert len(ref) == 3 and np.allclose(ref.eigenvalue, -80.0)


# ------------------------------------------------------------------------------------------
# random_response vs an independent adaptive quadrature
# ------------------------------------------------------------------------------------------


def wk_sq(f):
    """|Wk|^2 from MODEL.md's ISO 2631-1 formula (not the engine's)."""
    s = 2j * np.pi * np.asarray(f)
    w = lambda fc: 2 * np.pi * fc  # noqa: E731
    q = 1 / np.sqrt(2)
    hh = s**2 / (s**2 + w(0.4) * s / q + w(0.4) ** 2)
    hl = w(100) ** 2 / (s**2 + w(100) * s / q + w(100) ** 2)
    ht = (1 + s / w(12.5)) / (1 + s / (0.63 * w(12.5)) + s**2 / w(12.5) ** 2)
    hs = ((1 + s / (0.91 * w(2.37)) + s**2 / w(2.37) ** 2)
          / (1 + s / (0.91 * w(3.35)) + s**2 / w(3.35) ** 2) * (w(2.37) / w(3.35)) ** 2)
    return np.abs(hh * hl * ht * hs) ** 2


@pytest.mark.parametrize(
    "car, ctrl, waviness",
    [
        (damperx.Vehicle(csf=1500.0, csr=1500.0, ct=100.0), damperx.LMFC(), 3.0),
        (damperx.Vehicle(), damperx.PD(), 3.0),  # the stiff case: wheel hop zeta ~ 4e-4
        (damperx.Vehicle(csf=800.0, csr=900.0), damperx.PD(kp=30.0, kd=4.0), 1.0),
    ],
    ids=["damped-LMFC", "paper-PD", "w1-PD"],
)
def test_random_response_matches_adaptive_quadrature(car, ctrl, waviness):
    from scipy.integrate import quad_vec

    road = damperx.ISO8608Road("D", waviness=waviness, track_width=1.4)
    ref = closed_loop(car, ctrl)
    A, B = ref["A"], ref["B"]
    n = A.shape[0]
    L, v, width = car.wheelbase, SPEED, 1.4
    gd0 = 1024e-6  # class D (MODEL.md: 16, 64, 256, 1024 ... x1e-6)
    # closed-form isotropic coherency: w = 3 -> (1 + z) e^-z, w = 1 -> e^-z (src/road/iso8608/coherency.rs docs)
    rho_fn = {3.0: lambda z: (1 + z) * np.exp(-z), 1.0: lambda z: np.exp(-z)}[waviness]
    seat = (0.2, 0.37)

    def integrand(f):
        s = 2j * np.pi * f
        X = np.linalg.solve(s * np.eye(n) - A, B[:, :8].astype(complex))
        dX = A @ X + B[:, :8]  # derivative rows
        e = np.exp(-s * L / v)
        E = np.zeros((8, 2), complex)
        E[0, 0] = E[1, 1] = 1
        E[2, 0] = E[3, 1] = e
        E[4:] = s * E[:4]
        h_heave = X[0] @ E
        h_seat = (dX[1] - seat[0] * dX[3] + seat[1] * dX[5]) @ E
        h_tyre = (car.kt * (E[2] - X[10] @ E) + car.ct * (E[6] - X[11] @ E))  # rear left
        nn = f / v
        G = gd0 * (nn / 0.1) ** (-waviness) / v
        rho = rho_fn(2 * np.pi * nn * width)
        out = []
        for h in (h_heave, h_seat, h_tyre):
            out.append(G * (abs(h[0]) ** 2 + abs(h[1]) ** 2 + 2 * rho * np.real(h[0] * np.conj(h[1]))))
        out.append(out[1] * wk_sq(f))
        return np.array(out)

    lam = np.linalg.eigvals(A)
    lo, hi = v * road.n_min, v * road.n_max
    pts = sorted({float(x.imag / (2 * np.pi)) for x in lam if lo < x.imag / (2 * np.pi) < hi})
    want, _ = quad_vec(integrand, lo, hi, points=pts, epsrel=1e-10, epsabs=0, limit=4000)
    got = linear.random_response(car, ctrl, road, SPEED, seat=seat, interpolated=False)
    have = np.array([got.rms["heave"], got.rms["seat_accel"], got.rms["tyre_load_rl"],
                     got.weighted["seat_aw"]]) ** 2
    np.testing.assert_allclose(have, want, rtol=1e-6)
    assert got.rel_error.max() < 1e-5


def test_random_response_grid_factor_and_band(damped_car):
    road = damperx.ISO8608Road("B", coherence="identical")
    base = linear.random_response(damped_car, damperx.PD(), road, SPEED, outputs=["heave"])
    # heave on identical tracks: the variance of a sum; a heavily coarse grid lowers it by the
    # interpolant's sinc^4 factor (written out here with numpy) integrated over the band,
    # checked against direct weighting of the continuous PSD
    cont = linear.random_response(damped_car, damperx.PD(), road, SPEED, outputs=["heave"],
                                  interpolated=False)
    dx = 2.0
    g = linear.random_response(damped_car, damperx.PD(), road, SPEED, outputs=["heave"],
                               grid_dx=dx)
    ratio = np.sum(cont.weights * cont.psd["heave"] * np.sinc(cont.f / SPEED * dx) ** 4)
    assert g.rms["heave"] ** 2 == pytest.approx(ratio, rel=1e-6)
    # by default the road's own grid, which lowers the variance a little
    ratio = np.sum(cont.weights * cont.psd["heave"] * np.sinc(cont.f / SPEED * road.grid_dx) ** 4)
    assert base.rms["heave"] ** 2 == pytest.approx(ratio, rel=1e-6)
    assert base.rms["heave"] < cont.rms["heave"]
    # f_max cuts the band: monotone, and tends to the full value
    part = linear.random_response(damped_car, damperx.PD(), road, SPEED, outputs=["heave"],
                                  f_max=2.0)
    assert part.rms["heave"] < base.rms["heave"]
    assert list(base.weighted.index) == []  # no acceleration outputs -> no weighted values


def test_batch_grid_dx_is_the_roads_grid_and_deprecated():
    road = damperx.ISO8608Road()
    # the grid no longer follows v dt: every speed and step drives the road's own grid
    for v, dt in ((20.0, 1e-3), (100.0, 1e-3), (7.0, 2e-4)):
        with pytest.warns(DeprecationWarning, match="grid_dx"):
            assert linear.batch_grid_dx(v, dt, road) == road.grid_dx
    # the engine's factor against sinc^4 written with numpy
    n = np.array([0.0, 0.3, 1.0, 2.83])
    np.testing.assert_allclose(linear.interpolation_gain(n, 0.05), np.sinc(n * 0.05) ** 4,
                               rtol=1e-13)  # fmt: skip


# ------------------------------------------------------------------------------------------
# random_response vs Monte-Carlo batch
# ------------------------------------------------------------------------------------------

MC_COLUMNS = ["heave_rms", "pitch_rms", "roll_rms", "heave_accel_rms", "seat_aw", "pitch_aw",
              "roll_aw", "travel_rms_fl", "tyre_load_rms_rl", "force_rms_fl", "vibration_total"]


@tyre_pulls
@pytest.mark.parametrize("ctrl", [damperx.PD(), damperx.LMFC()], ids=["PD", "LMFC"])
def test_random_response_matches_batch_mean(damped_car, ctrl):
    # 400 class-C isotropic roads (seed 7), 10 s measured after a 2 s warm-up (the fade-in
    # transient of this damped car has decayed), dt 1e-3; theory with the batch's road grid.
    # Every metric's mean of squares lies within its 95 % CI (heave, seat a_w: the brief's
    # check) or 99.9 % (the others: many comparisons); measured |z| < 1.2 everywhere.
    n = 400
    road = damperx.ISO8608Road("C")
    b = damperx.batch(damped_car, ctrl, road, n, seed=7, duration=10.0, warmup=2.0,
                      progress=False)
    th = linear.random_response(damped_car, ctrl, road, SPEED).metrics()
    wrong = linear.random_response(damped_car, ctrl, damperx.ISO8608Road("C", coherence="independent"),
                                   SPEED).metrics()
    for col in MC_COLUMNS:
        sq = b.metrics[col].to_numpy() ** 2
        mean, se = sq.mean(), sq.std(ddof=1) / np.sqrt(n)
        z = (mean - th[col] ** 2) / se
        limit = 1.96 if col in ("heave_rms", "seat_aw") else 3.29
        assert abs(z) < limit, f"{col}: batch {mean:.5g} +- {1.96 * se:.3g}, theory {th[col] ** 2:.5g}"
    # power: the wrong coherence model is rejected by the same data
    sq = b.metrics["heave_rms"].to_numpy() ** 2
    assert abs(sq.mean() - wrong["heave_rms"] ** 2) > 5 * sq.std(ddof=1) / np.sqrt(n)


@tyre_pulls
def test_paper_car_needs_long_runs_to_reach_the_stationary_response():
    # The paper's car (no dampers) under PD, started from rest: wheel-hop decay times up to
    # ~40 s. After a 150 s warm-up (e^-7 of the slowest mode's energy left) 64 roads agree with
    # the stationary theory within the 99 % CI; a 2 s warm-up gives a seat a_w far below it
    # (the wheel hop has not built up), which is why rest-start metrics of this car depend on
    # the run length and warn. (The default stationary start removes this: test_stationary.)
    car, ctrl = damperx.Vehicle(), damperx.PD()
    road = damperx.ISO8608Road("C", length=4000.0)
    th = linear.random_response(car, ctrl, road, SPEED).metrics()
    n = 64
    long = damperx.batch(car, ctrl, road, n, seed=11, duration=10.0, warmup=150.0,
                         start="rest", progress=False)  # fmt: skip
    for col in ("seat_aw", "travel_rms_fl", "roll_aw"):
        sq = long.metrics[col].to_numpy() ** 2
        z = (sq.mean() - th[col] ** 2) / (sq.std(ddof=1) / np.sqrt(n))
        assert abs(z) < 2.58, f"{col}: z = {z:.2f}"
    with pytest.warns(damperx.NonStationaryWarning, match="starts at rest"):
        short = damperx.batch(car, ctrl, road, n, seed=11, duration=10.0, warmup=2.0,
                              start="rest", progress=False)  # fmt: skip
    assert np.sqrt(np.mean(short.metrics["seat_aw"] ** 2)) < 0.6 * th["seat_aw"]


# ------------------------------------------------------------------------------------------
# bad input, plots
# ------------------------------------------------------------------------------------------


def test_bad_input_names_the_parameter(damped_car):
    road = damperx.ISO8608Road()
    cases = [
        (lambda: linear.frequency_response(damped_car, damperx.PD(), [1.0], -1.0), "speed"),
        (lambda: linear.frequency_response(damped_car, damperx.PD(), [0.0], 20.0), "f"),
        (lambda: linear.frequency_response(damped_car, damperx.PD(), [1.0], 20.0, "diagonal"),
         "excitation"),
        (lambda: linear.frequency_response(damped_car, damperx.PD(), [1.0], 20.0, (1, 2, 3)),
         "excitation"),
        (lambda: linear.frequency_response(damped_car, damperx.PD(), [1.0], 20.0,
                                           outputs=["yaw"]), "outputs"),
        (lambda: linear.frequency_response("car", damperx.PD(), [1.0], 20.0), "car"),
        (lambda: linear.modes(damped_car, object()), "controller"),
        (lambda: linear.random_response(damped_car, damperx.PD(), damperx.FlatRoad(), 20.0),
         "road"),
        (lambda: linear.random_response(damped_car, damperx.PD(), road, 20.0, f_max=0.1),
         "f_max"),
        (lambda: linear.random_response(damped_car, damperx.PD(), road, 20.0, grid_dx=0.0),
         "grid_dx"),
        # no dampers, no control: undamped, no stationary response
        (lambda: linear.random_response(damperx.Vehicle(), damperx.Passive(), road, 20.0),
         "controller"),
    ]
    for call, name in cases:
        with pytest.raises(damperx.ParameterError) as err:
            call()
        assert err.value.parameter == name, (name, str(err.value))


def test_plot_frequency_response_returns_figure(damped_car):
    from matplotlib.figure import Figure

    fig = linear.plot_frequency_response(damped_car, speed=20.0, outputs=["heave", "seat_accel"],
                                         f=np.geomspace(0.5, 20, 50), phase=True)
    assert isinstance(fig, Figure)
    axes = fig.get_axes()
    assert len(axes) == 4
    assert [ln.get_label() for ln in axes[0].get_lines()] == ["Passive", "PD", "LMFC"]
    # plotted values are the frequency response
    want = np.abs(linear.frequency_response(damped_car, damperx.PD(), [0.5], 20.0)["heave"].iloc[0])
    assert axes[0].get_lines()[1].get_ydata()[0] == pytest.approx(want)
