"""Anti-roll bars, per-axle wheels and tyres, and the tyre footprint (issue 25, items 2-4).

What each test compares with:
- state space: conftest.closed_loop, MODEL.md's plant written out independently with the bar
  term ``-(K / w^2) (d_i - d_j)`` and per-axle mu, kt, ct;
- the roll mode: a 3-degree-of-freedom eigenproblem (body roll and the two axles' anti-phase
  wheel motions) written here from the kinetic, potential and dissipation energies;
- static loads: MODEL.md's moment balance with each axle's unsprung mass;
- a sine under a footprint: the engine's run on the sine of amplitude ``A sinc(l / lambda)``
  without one, and a measured profile of that sine averaged by the engine against the same
  formula within the linear interpolant's error bound;
- a bump under a footprint: the moving average of the bump formula by scipy.integrate.quad;
- the ISO 8608 road the wheel sees: Welch PSD (scipy.signal.welch) against
  ``Gd(n) sinc^2(n l)`` written here (times the grid's interpolation factor);
- random_response on a car with all three: the mean of squares of a stationary-started batch,
  within 3 standard errors (and the same data rejecting the response without the footprint);
- a sine's stationary start with bars and footprint: one period later the state repeats,
  and the roll amplitude is frequency_response's (its footprint factor included);
- the sweep keys: the vehicles a study builds, against damperx.Vehicle of the same values.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import closed_loop, match_eigenvalues, tyre_pulls

import damperx
from damperx import linear

SPEED = 20.0
G = 9.80665


def hardware_car(**kw):
    """The damped car with anti-roll bars and wheels/tyres that differ front to rear."""
    base = dict(a=1.25, b=1.6, csf=1400.0, csr=1250.0, mu=(62.0, 51.0), kt=(2.1e5, 1.75e5),
                ct=(120.0, 90.0), arb_front=21000.0, arb_rear=9000.0)  # fmt: skip
    base.update(kw)
    return damperx.Vehicle(**base)


# ------------------------------------------------------------------------------------------
# linear model
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("ctrl", [damperx.Passive(), damperx.PD(), damperx.LMFC()],
                         ids=["Passive", "PD", "LMFC"])  # fmt: skip
def test_state_space_with_bars_and_per_axle_tyres_is_model_md(ctrl):
    # Every entry of A, B, C_force, D_force against conftest's MODEL.md plant with the bar
    # term, relative to its row's largest entry; the bars really are in it (a car without
    # them differs in the roll and wheel rows by far more).
    car = hardware_car()
    ss = linear.state_space(car, ctrl)
    ref = closed_loop(car, ctrl)
    for key in ("A", "B", "C_force", "D_force"):
        got, want = np.asarray(ss[key]), ref[key]
        scale = np.maximum(np.abs(want).max(axis=1, keepdims=True), 1e-300)
        assert np.max(np.abs(got - want) / scale) < 1e-12, key
    no_bars = closed_loop(hardware_car(arb_front=0.0, arb_rear=0.0), ctrl)["A"]
    assert np.max(np.abs(no_bars[5] - ref["A"][5])) > 10.0  # roll acceleration row


def roll_eigenproblem(car: damperx.Vehicle) -> np.ndarray:
    """Eigenvalues of the anti-symmetric motions q = (phi, u_f, u_r), zu_fl = -zu_fr = u_f,
    zu_rl = -zu_rr = u_r: travels d_fl = -d_fr = (w/2) phi - u_f (rear alike), so per axle
    V = (k + 2 K / w^2) d^2 + kt u^2 (springs of both corners, the bar's (K / w^2)(2 d)^2 / 2,
    both tyres), R = c d'^2 + ct u'^2, T = Ixx phi'^2 / 2 + mu u'^2."""
    w = car.track
    axles = [(car.ksf, car.csf, car.arb_front, 0), (car.ksr, car.csr, car.arb_rear, 1)]
    mu = [car.mu[i] if isinstance(car.mu, tuple) else car.mu for i in (0, 1)]
    kt = [car.kt[i] if isinstance(car.kt, tuple) else car.kt for i in (0, 1)]
    ct = [car.ct[i] if isinstance(car.ct, tuple) else car.ct for i in (0, 1)]
    M = np.diag([car.ixx, 2 * mu[0], 2 * mu[1]])
    K = np.zeros((3, 3))
    C = np.zeros((3, 3))
    for k, c, bar, i in axles:
        s = k + 2 * bar / w**2
        a = 1 + i  # index of u_axle in q
        K[0, 0] += s * w**2 / 2
        K[0, a] = K[a, 0] = -s * w
        K[a, a] = 2 * (s + kt[i])
        C[0, 0] += c * w**2 / 2
        C[0, a] = C[a, 0] = -c * w
        C[a, a] = 2 * (c + ct[i])
    Minv = np.linalg.inv(M)
    first_order = np.block([[np.zeros((3, 3)), np.eye(3)], [-Minv @ K, -Minv @ C]])
    return np.linalg.eigvals(first_order)


@pytest.mark.parametrize("bars", [(21000.0, 9000.0), (0.0, 30000.0), (0.0, 0.0)])
def test_roll_mode_is_the_roll_eigenproblem(bars):
    # The passive car's mode labelled "roll" against the slowest pair of the 3-DOF roll
    # eigenproblem, and all six of its eigenvalues among the car's; the bars stiffen roll.
    car = hardware_car(arb_front=bars[0], arb_rear=bars[1])
    lam = roll_eigenproblem(car)
    modes = linear.modes(car, damperx.Passive())
    roll = modes[modes.label == "roll"].eigenvalue.to_numpy()
    assert roll.size == 1
    body = lam[np.argmin(np.abs(lam))]
    body = complex(body.real, abs(body.imag))
    assert abs(roll[0] - body) < 1e-9 * abs(body)
    full = linear.eigenvalues(car, damperx.Passive())
    nearest = [np.min(np.abs(full - x)) / abs(x) for x in lam]
    assert max(nearest) < 1e-9
    if bars == (0.0, 0.0):
        return
    stiff = modes[modes.label == "roll"].f_n_hz.iloc[0]
    soft = linear.modes(hardware_car(arb_front=0.0, arb_rear=0.0), damperx.Passive())
    assert stiff > 1.1 * soft[soft.label == "roll"].f_n_hz.iloc[0]


@tyre_pulls
def test_per_axle_static_loads_and_one_value_for_both_axles():
    # MODEL.md: W_f = ms g b / (2 L) + mu_f g, W_r = ms g a / (2 L) + mu_r g per wheel. And one
    # number is the same car as the pair of it: state space and a batch's metrics to the bit.
    car = damperx.Vehicle(mu=(65.0, 48.0))
    L = car.wheelbase
    wf = car.ms * G * car.b / (2 * L) + 65.0 * G
    wr = car.ms * G * car.a / (2 * L) + 48.0 * G
    np.testing.assert_allclose(car.static_wheel_load, [wf, wf, wr, wr], rtol=1e-14)
    assert car.axles("mu") == (65.0, 48.0) and car.per_corner("kt") == (190000.0,) * 4
    one, pair = damperx.Vehicle(), damperx.Vehicle(mu=(59.0, 59.0), kt=[190000.0] * 2,
                                                   ct=np.array([0.0, 0.0]))  # fmt: skip
    assert pair.mu == (59.0, 59.0) and pair.ct == (0.0, 0.0)
    for key in ("A", "B"):
        assert np.array_equal(linear.state_space(one, damperx.LMFC())[key],
                              linear.state_space(pair, damperx.LMFC())[key])  # fmt: skip
    road = damperx.ISO8608Road("C")
    runs = [damperx.batch(c, damperx.LMFC(), road, n_roads=4, seed=2, duration=1.0,
                          progress=False).metrics for c in (one, pair)]  # fmt: skip
    num = [c for c in runs[0].columns if runs[0][c].dtype.kind == "f"]
    assert np.array_equal(runs[0][num].to_numpy(), runs[1][num].to_numpy())


# ------------------------------------------------------------------------------------------
# tyre footprint
# ------------------------------------------------------------------------------------------


def test_a_sine_under_a_footprint_is_the_sine_times_sinc():
    # The damped car under PD with a 0.5 m footprint on a 4 mm x 2 m sine (90 degree phase, so
    # roll and heave both move) against the same car with none on the sine of amplitude
    # A sinc(l / lambda) (np.sinc, 0.90 here): every state and the road the wheels see.
    amp, lam, l = 0.004, 2.0, 0.5
    road = damperx.SineRoad(amplitude=amp, wavelength=lam, phase_deg=90.0)
    car = hardware_car(tyre_footprint=l)
    seen = damperx.SineRoad(amplitude=amp * np.sinc(l / lam), wavelength=lam, phase_deg=90.0)
    a = damperx.simulate(car, damperx.PD(), road, speed=SPEED, duration=1.0)
    b = damperx.simulate(car.replace(tyre_footprint=0.0), damperx.PD(), seen, speed=SPEED,
                         duration=1.0)  # fmt: skip
    scale = np.abs(b.states).max(axis=0)
    np.testing.assert_allclose(a.states, b.states, rtol=0, atol=1e-12 * scale.max())
    np.testing.assert_allclose(a.road, b.road, rtol=0, atol=1e-15)
    assert np.abs(a.road).max() == pytest.approx(amp * np.sinc(l / lam), rel=1e-3)


def test_a_measured_profile_under_a_footprint_is_averaged_exactly():
    # A 2 m sine sampled every 2.5 cm as a ProfileRoad: under a 0.25 m footprint the road the
    # front-left wheel records is A sinc(l / lambda) sin(2 pi x / lambda) to within the linear
    # interpolant's own error, A (2 pi / lambda)^2 dx^2 / 8 (7.7e-4 A), far below the 2.6 %
    # the footprint takes off.
    amp, lam, l, dx, v = 0.02, 2.0, 0.25, 0.025, 10.0
    x = np.arange(-5.0, 30.0 + dx / 2, dx)
    h = amp * np.sin(2 * np.pi * x / lam)
    road = damperx.ProfileRoad(x, h, h)
    car = hardware_car(tyre_footprint=l)
    run = damperx.simulate(car, damperx.PD(), road, speed=v, duration=2.0)
    xf = v * run.t
    want = amp * np.sinc(l / lam) * np.sin(2 * np.pi * xf / lam)
    bound = amp * (2 * np.pi / lam) ** 2 * dx**2 / 8
    assert np.max(np.abs(run.road[:, 0] - want)) <= bound * 1.001
    assert np.max(np.abs(run.road[:, 0] - h.max() * np.sin(2 * np.pi * xf / lam))) > 20 * bound


@tyre_pulls  # the 8 cm bump lifts the wheels: the road they are given is what is tested
def test_a_bump_under_a_footprint_is_its_moving_average():
    # The paper-style bump (8 cm, 0.5 m ramps, 0.3 m top) under a 0.2 m footprint: the road the
    # wheels record against quad's mean of the trapezoid over [x - l/2, x + l/2].
    from scipy.integrate import quad

    bump = damperx.BumpRoad(height=0.08, ramp=0.5, top=0.3, start=2.0)
    l, v = 0.2, 10.0

    def trapezoid(u: float) -> float:
        s = u - bump.start
        return bump.height * float(np.clip(min(s, 2 * bump.ramp + bump.top - s) / bump.ramp, 0, 1))

    run = damperx.simulate(hardware_car(tyre_footprint=l), damperx.PD(), bump, speed=v,
                           duration=0.5)  # fmt: skip
    for k in range(0, run.t.size, 7):
        x = v * run.t[k]
        kinks = [p for p in (2.0, 2.5, 2.8, 3.3) if abs(p - x) < l / 2]
        want = quad(trapezoid, x - l / 2, x + l / 2, points=kinks or None)[0] / l
        assert run.road[k, 0] == pytest.approx(want, abs=1e-12)


@pytest.mark.slow
def test_iso_road_under_a_footprint_has_psd_gd_times_sinc_squared():
    # Welch PSD of the front-left height a car with a 0.3 m footprint drives (40 roads x 20 s
    # at 1 kHz, stationary start, no fade) against Gd(n) sinc^2(n l) / v written here (n =
    # f / v, class C: Gd(n0) = 256e-6 m^3, w = 2), times the grid's interpolation factor:
    # within 8 % around 1, 5, 20, 40 and 50 Hz, where sinc^2 is 0.9997 .. 0.098 (measured:
    # 0.97 to 1.02; against Gd alone, 0.26 at 40 Hz).
    from scipy.signal import welch

    l, dt = 0.3, 1e-3
    car = hardware_car(tyre_footprint=l)
    road = damperx.ISO8608Road("C")
    b = damperx.batch(car, damperx.PD(), road, n_roads=40, seed=3, duration=20.0, warmup=0.0,
                      record=["road"], progress=False)  # fmt: skip
    assert b.meta["start"] == "stationary"
    f, p = welch(b.traces["road"][:, :, 0], fs=1 / dt, nperseg=8192, axis=-1)
    p = p.mean(axis=0)
    n = f[1:] / SPEED
    gd = 256e-6 * (n / 0.1) ** -2.0 * linear.interpolation_gain(n, road.grid_dx)
    model = np.concatenate([[np.nan], gd * np.sinc(n * l) ** 2 / SPEED])
    for fc in (1.0, 5.0, 20.0, 40.0, 50.0):
        sel = (f > fc * 0.9) & (f < fc * 1.1)
        ratio = p[sel].mean() / model[sel].mean()
        assert abs(ratio - 1) < 0.08, f"{fc} Hz: {ratio:.3f}"
    sel = (f > 36.0) & (f < 44.0)
    assert p[sel].mean() / (model[sel] / np.sinc(f[sel] / SPEED * l) ** 2).mean() < 0.5
    # the road response random_response integrates is that PSD too
    rr = linear.random_response(car, damperx.PD(), road, SPEED, outputs=["heave"])
    n_rr = rr.f / SPEED
    want = (256e-6 * (n_rr / 0.1) ** -2.0 * linear.interpolation_gain(n_rr, road.grid_dx)
            * np.sinc(n_rr * l) ** 2 / SPEED)  # fmt: skip
    np.testing.assert_allclose(rr.road_psd, want, rtol=1e-12)


@tyre_pulls
def test_random_response_with_bars_tyres_and_footprint_matches_batch():
    # The paper's car (undamped wheels: a rest start would be far from stationary over 10 s)
    # with bars, per-axle tyres and a 0.3 m footprint under Table 2 LMFC: 400 class-C roads,
    # stationary start, 10 s. Each metric's mean of squares within 3 standard errors of
    # random_response; and on the same roads without the footprint, the paired change of each
    # mean square within 3 standard errors of random_response's change, which the data
    # resolve (the tyre loads' change is many standard errors from 0).
    car = damperx.Vehicle(mu=(62.0, 54.0), kt=(2.0e5, 1.8e5), arb_front=18000.0,
                          arb_rear=8000.0, tyre_footprint=0.3)  # fmt: skip
    point = car.replace(tyre_footprint=0.0)
    ctrl = damperx.LMFC()
    road = damperx.ISO8608Road("C")
    n = 400
    b = damperx.batch(car, ctrl, road, n, seed=13, duration=10.0, progress=False)
    b0 = damperx.batch(point, ctrl, road, n, seed=13, duration=10.0, progress=False)
    assert b.meta["start"] == "stationary"
    th = linear.random_response(car, ctrl, road, SPEED).metrics()
    th0 = linear.random_response(point, ctrl, road, SPEED).metrics()
    resolved = {}
    for col in ("heave_rms", "roll_rms", "seat_aw", "roll_aw", "travel_rms_fl",
                "travel_rms_rr", "tyre_load_rms_fl", "tyre_load_rms_rl", "force_rms_fr"):
        sq = b.metrics[col].to_numpy() ** 2
        z = (sq.mean() - th[col] ** 2) / (sq.std(ddof=1) / np.sqrt(n))
        assert abs(z) < 3.0, f"{col}: z = {z:.2f}"
        d = sq - b0.metrics[col].to_numpy() ** 2
        se = d.std(ddof=1) / np.sqrt(n)
        z = (d.mean() - (th[col] ** 2 - th0[col] ** 2)) / se
        assert abs(z) < 3.0, f"{col}: paired change z = {z:.2f}"
        resolved[col] = abs(d.mean()) / se
    assert min(resolved["tyre_load_rms_fl"], resolved["tyre_load_rms_rl"]) > 10.0, resolved


def test_sine_stationary_start_with_bars_and_footprint():
    # A 10 m sine with a 90 degree phase under a 0.4 m footprint, bars and per-axle tyres:
    # started stationary the state repeats after one period from t = 0, and roll follows
    # A Im(H e^{jwt}) with H from frequency_response (which carries sinc(f l / v) = 0.9974).
    car = hardware_car(tyre_footprint=0.4)
    road = damperx.SineRoad(amplitude=0.02, wavelength=10.0, phase_deg=90.0)
    run = damperx.simulate(car, damperx.PD(), road, speed=SPEED, duration=1.0, start="stationary")
    period = round(10.0 / SPEED / 1e-3)
    s = run.states
    scale = np.abs(s).max(axis=0) + 1e-12
    assert np.max(np.abs(s[period : 2 * period] - s[:period]) / scale) < 1e-5
    f = SPEED / 10.0
    H = linear.frequency_response(car, damperx.PD(), [f], SPEED,
                                  excitation=(1.0, np.exp(-0.5j * np.pi)),
                                  outputs=["roll", "heave"]).iloc[0]  # fmt: skip
    H0 = linear.frequency_response(car.replace(tyre_footprint=0.0), damperx.PD(), [f], SPEED,
                                   excitation=(1.0, np.exp(-0.5j * np.pi)),
                                   outputs=["roll"]).iloc[0]  # fmt: skip
    assert H["roll"] / H0["roll"] == pytest.approx(np.sinc(0.4 / 10.0), rel=1e-12)
    for name, col in (("roll", 4), ("heave", 0)):
        want = 0.02 * np.imag(H[name] * np.exp(2j * np.pi * f * run.t))
        np.testing.assert_allclose(s[:, col], want, atol=1e-6 * np.abs(want).max(), rtol=0)


# ------------------------------------------------------------------------------------------
# bad input, sweeps
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("kw, name", [
    ({"tyre_footprint": -0.1}, "tyre_footprint"),
    ({"tyre_footprint": math.nan}, "tyre_footprint"),
    ({"tyre_footprint": math.inf}, "tyre_footprint"),
    ({"arb_front": -1.0}, "arb_front"),
    ({"arb_rear": math.inf}, "arb_rear"),
    ({"mu": (60.0, 50.0, 40.0)}, "mu"),
    ({"mu": (60.0, 0.0)}, "mu"),
    ({"kt": (2e5, "soft")}, "kt"),
    ({"ct": (-1.0, 0.0)}, "ct"),
    ({"kt": "2e5"}, "kt"),
])  # fmt: skip
def test_bad_hardware_names_the_parameter(kw, name):
    with pytest.raises(damperx.ParameterError) as e:
        damperx.Vehicle(**kw)
    assert e.value.parameter == name
    assert name in str(e.value)


def test_footprint_gain_is_sinc_and_checks_its_length():
    n = np.array([0.0, 0.5, 1.0, 2.83])
    np.testing.assert_allclose(linear.footprint_gain(n, 0.3), np.sinc(n * 0.3), rtol=1e-15)
    with pytest.raises(damperx.ParameterError) as e:
        linear.footprint_gain(n, -0.3)
    assert e.value.parameter == "tyre_footprint"


def test_sweep_takes_bars_footprint_and_per_axle_keys():
    # A study over arb_front with a footprint and per-axle tyres builds the same cars as
    # damperx.Vehicle of those values, its result rows are those of a batch of that car, and
    # the new columns carry units; a field given both ways is refused naming it.
    from damperx.units import metric_unit

    cfg = {"vehicle": {"arb_front": [0.0, 20000.0], "arb_rear": 8000.0,
                       "tyre_footprint": 0.2, "kt_front": 2.0e5, "mu_rear": 52.0,
                       "csf": 1500.0, "csr": 1500.0},
           "controller": {"type": "pd"}, "road": {"type": "iso8608", "class": "C"},
           "run": {"n_roads": 2, "duration": 0.5, "seed": 4}}  # fmt: skip
    st = damperx.Study(cfg)
    assert st.n_points == 2
    cars = [obj[0] for obj in st.objects]
    for car, arb in zip(cars, (0.0, 20000.0)):
        assert car == damperx.Vehicle(arb_front=arb, arb_rear=8000.0, tyre_footprint=0.2,
                                      kt=(2.0e5, 190000.0), mu=(59.0, 52.0), csf=1500.0,
                                      csr=1500.0)  # fmt: skip
    cols = st.parameter_columns
    for c in ("arb_front", "arb_rear", "tyre_footprint", "kt_front", "kt_rear", "mu_front",
              "mu_rear"):
        assert c in cols, c
        assert metric_unit(c) in ("N m/rad", "m", "N/m", "kg")
    assert "kt" not in cols and "mu" not in cols and "ct" in cols
    assert st.points[1]["kt_rear"] == 190000.0 and st.points[1]["arb_front"] == 20000.0
    rows, _ = damperx.sweep(cfg, progress=False)
    direct = damperx.batch(cars[1], damperx.PD(), damperx.ISO8608Road("C"), n_roads=2, seed=4,
                           duration=0.5, progress=False).metrics  # fmt: skip
    got = rows[rows.point == 1].sort_values("road")
    for col in ("seat_aw", "tyre_load_rms_fl", "roll_rms"):
        np.testing.assert_array_equal(got[col].to_numpy(), direct[col].to_numpy())
    for bad, key in (({"kt": 2e5, "kt_rear": 1.8e5}, "vehicle.kt"),
                     ({"ct_front": -5.0}, "vehicle.ct_front"),
                     ({"mu_front": 60.0, "mu_rear": -1.0}, "vehicle.mu_rear"),
                     ({"tyre_footprint": -0.2}, "vehicle.tyre_footprint")):  # fmt: skip
        with pytest.raises(damperx.ParameterError) as e:
            damperx.Study({**cfg, "vehicle": bad})
        assert e.value.parameter == key, (bad, e.value.parameter)
    # a Vehicle object standing for the section gives the per-axle keys
    st2 = damperx.Study({**cfg, "vehicle": cars[1]})
    assert st2.objects[0][0] == cars[1]
    assert "kt_front" in st2.parameter_columns and "arb_front" in st2.parameter_columns
