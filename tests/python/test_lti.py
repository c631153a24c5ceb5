"""LTIController (issue 11): a user's linear output feedback in the engine's kernel.

What each test compares with is said in its docstring: the built-in controllers' own runs
(with the LTI matrices written here from MODEL.md's control laws, not taken from the engine),
the engine's conversion of those laws (from_controller) against the same matrices, the exact
matrix exponential of a closed loop assembled here from MODEL.md's plant (conftest.open_loop)
and a hand-written lag filter, the exported plant's matrices against the plant written here
from MODEL.md, and python-control's evaluation of it against damperx.linear.frequency_response.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

import conftest
import damperx
from damperx import linear

BODY = ["heave", "heave_rate", "pitch", "pitch_rate", "roll", "roll_rate"]
DEMAND = ["r_heave", "r_pitch", "r_roll", "r_heave_rate", "r_pitch_rate", "r_roll_rate"]


def damped() -> damperx.Vehicle:
    return damperx.Vehicle(csf=1500.0, csr=1400.0)


def pd_lti(car: damperx.Vehicle, kp: float = 20.0, kd: float = 5.0) -> damperx.LTIController:
    """MODEL.md's PD, u_j = g_j (kp (0 - y_j) + kd (0 - dy_j)), g = (ms, Iyy, Ixx): order 0."""
    g = [car.ms, car.iyy, car.ixx]
    D = np.zeros((3, 6))
    for j in range(3):
        D[j, 2 * j], D[j, 2 * j + 1] = -g[j] * kp, -g[j] * kd
    return damperx.LTIController(
        np.zeros((0, 0)), np.zeros((0, 6)), np.zeros((3, 0)), D, BODY, "modes", name="PD-LTI"
    )


def lmfc_lti(car: damperx.Vehicle, kp=20.0, kd=5.0, am=-80.0, bm=80.0, km=-17.1):
    """MODEL.md's LMFC (eq. 26-27) with xc = xm: dxm = am xm + bm r, yref = ku r + km xm +
    kpm y, dyref = ku dr + km dxm + kpm dy, u = g (kp (yref - y) + kd (dyref - dy))."""
    b1 = kp / kd
    ku, kpm = bm / b1, -km + (am + b1) / b1
    g = [car.ms, car.iyy, car.ixx]
    A = am * np.eye(3)
    B = np.zeros((3, 12))
    C = np.zeros((3, 3))
    D = np.zeros((3, 12))
    for j in range(3):
        B[j, 6 + j] = bm
        C[j, j] = g[j] * (kp * km + kd * km * am)
        D[j, 2 * j] = g[j] * kp * (kpm - 1)
        D[j, 2 * j + 1] = g[j] * kd * (kpm - 1)
        D[j, 6 + j] = g[j] * (kp * ku + kd * km * bm)
        D[j, 9 + j] = g[j] * kd * ku
    return damperx.LTIController(A, B, C, D, BODY + DEMAND, "modes", name="LMFC-LTI")


def skyhook_lti(car: damperx.Vehicle, c_sky: float) -> damperx.LTIController:
    """Skyhook f_i = -c dzb_i = -c (dz + l_i dtheta + s_i dphi): corner forces, order 0."""
    lever, side, _, _ = conftest.geometry(car)
    D = -c_sky * np.column_stack([np.ones(4), lever, side])
    return damperx.LTIController(
        np.zeros((0, 0)), np.zeros((0, 3)), np.zeros((4, 0)), D,
        ["heave_rate", "pitch_rate", "roll_rate"], "forces",
    )  # fmt: skip


def rel_close(got: np.ndarray, want: np.ndarray, rel: float) -> None:
    scale = np.abs(want).max()
    assert scale > 0
    assert np.abs(got - want).max() <= rel * scale, np.abs(got - want).max() / scale


@pytest.mark.parametrize(
    "kind", ["pd", "lmfc", pytest.param("lmfc_levelling", marks=conftest.tyre_pulls), "skyhook"]
)
def test_builtin_laws_as_lti_reproduce_traces(kind):
    """PD, LMFC-PD and skyhook written as LTIControllers (matrices from MODEL.md above) against
    the built-in controllers' simulate traces: 1e-12 relative, with sensor noise and a lagged,
    saturating actuator (they apply to every controller alike)."""
    car = damped()
    builtin, lti = {
        "pd": (damperx.PD(), pd_lti(car)),
        "lmfc": (damperx.LMFC(), lmfc_lti(car)),
        "lmfc_levelling": (damperx.LMFC(), lmfc_lti(car)),
        "skyhook": (damperx.Skyhook(2500.0), skyhook_lti(car, 2500.0)),
    }[kind]
    kw = dict(speed=15.0, duration=3.0, dt=1e-3)
    if kind == "lmfc_levelling":
        kw["reference"] = damperx.Reference.step(0.5, heave=0.03, pitch=0.01, roll=-0.01)
    else:
        kw["actuator"] = damperx.Actuator(bandwidth=20.0, saturation=1500.0)
        kw["sensor_noise"] = damperx.SensorNoise(heave=1e-3, heave_rate=1e-2, pitch_rate=1e-3)
    road = damperx.SineRoad(0.005, 8.0, 90.0)
    want = damperx.simulate(car, builtin, road, **kw)
    got = damperx.simulate(car, lti, road, **kw)
    for q in ("states", "forces", "body_accel", "suspension_travel", "tyre_load"):
        rel_close(getattr(got, q), getattr(want, q), 1e-12)
    if kind == "lmfc_levelling":
        rel_close(got.controller_states, want.reference_model, 1e-12)
    assert want.controller_states.shape == (want.t.size, 0)


@conftest.tyre_pulls
def test_batch_metrics_and_compare_match():
    """LMFC against LMFC-as-LTI on the canonical case (paper car, class C, 20 m/s, 10 s, the
    stationary start): every batch metric to 1e-12 relative, except the signed mean powers and
    the MSDV, small results of large signals whose condition number (~1e3) lifts the rounding
    of the law's sums to ~1e-10: those to 1e-9."""
    car = damperx.Vehicle()
    road = damperx.ISO8608Road("C")
    cmp = damperx.compare(
        {"LMFC": damperx.LMFC(), "LTI": lmfc_lti(car)}, car, road, n_roads=8, seed=5,
        progress=False,
    )  # fmt: skip
    want, got = cmp.batches["LMFC"].metrics, cmp.batches["LTI"].metrics
    cols = [c for c in want.columns if want[c].dtype == np.float64]
    for c in cols:
        w, g = want[c].to_numpy(), got[c].to_numpy()
        rel = 1e-9 if (c.startswith("power_mean") or c == "msdv") else 1e-12
        np.testing.assert_allclose(g, w, rtol=rel, atol=0, err_msg=c)


def by_name(lti: damperx.LTIController) -> dict[str, np.ndarray]:
    """The law's B and D columns keyed by measurement name, with A, C, the outputs."""
    out = {"A": np.asarray(lti.A), "C": np.asarray(lti.C), "outputs": lti.outputs}
    for k, m in enumerate(lti.measurements):
        out[f"B:{m}"] = np.asarray(lti.B)[:, k]
        out[f"D:{m}"] = np.asarray(lti.D)[:, k]
    return out


def same_law(got: damperx.LTIController, want: damperx.LTIController, rel: float) -> None:
    """Equal matrices once the measurement columns are matched by name (a column one law lacks
    must be zero in the other)."""
    g, w = by_name(got), by_name(want)
    assert g["outputs"] == w["outputs"]
    for key in sorted((set(g) | set(w)) - {"outputs"}):
        a, b = g.get(key), w.get(key)
        if a is None or b is None:
            present = a if b is None else b
            assert np.all(present == 0), f"{key} is only in one law and not zero"
            continue
        assert a.shape == b.shape, key
        scale = max(np.abs(b).max(initial=0.0), 1e-300)
        assert np.abs(a - b).max(initial=0.0) <= rel * scale, key


FROM_CONTROLLER = {
    "pd": (lambda car: damperx.PD(), pd_lti),
    "lmfc": (lambda car: damperx.LMFC(), lmfc_lti),
    "skyhook": (lambda car: damperx.Skyhook(2500.0), lambda car: skyhook_lti(car, 2500.0)),
}


@pytest.mark.parametrize("kind", list(FROM_CONTROLLER))
def test_from_controller_is_the_model_md_law(kind):
    """LTIController.from_controller (the engine's Controller::to_lti) against the matrices
    written above from MODEL.md (pd_lti, lmfc_lti, skyhook_lti), the measurements matched by
    name: 1e-14 of each matrix. Then in batch, the converted law against the built-in one on
    the same 4 class C roads from the stationary start: every metric to 1e-12 relative (the
    signed mean powers and MSDV, ill-conditioned, to 1e-9)."""
    car = damped()
    make, written = FROM_CONTROLLER[kind]
    builtin = make(car)
    got = damperx.LTIController.from_controller(car, builtin)
    same_law(got, written(car), 1e-14)
    kw = dict(n_roads=4, seed=3, duration=2.0, progress=False)
    road = damperx.ISO8608Road("C")
    want = damperx.batch(car, builtin, road, **kw)
    conv = damperx.batch(car, got, road, **kw)
    assert want.meta["start"] == conv.meta["start"] == "stationary"
    cols = [c for c in want.metrics.columns if want.metrics[c].dtype == np.float64]
    for c in cols:
        rel = 1e-9 if (c.startswith("power_mean") or c == "msdv") else 1e-12
        np.testing.assert_allclose(conv.metrics[c].to_numpy(), want.metrics[c].to_numpy(),
                                   rtol=rel, atol=0, err_msg=c)  # fmt: skip


def lag_controller(car, a=3.0, b=2.0, c=-400.0):
    """Hand-solvable law: xc' = -a xc + b dz (a first-order lag on heave rate), u_heave = c xc
    (a heave force N, allocated by eq. 29)."""
    return damperx.LTIController([[-a]], [[b]], [[c], [0.0], [0.0]], np.zeros((3, 1)),
                                 ["heave_rate"], "modes")  # fmt: skip


def test_first_order_lag_matches_matrix_exponential():
    """A lag filter on heave rate, from an initial heave on a flat road, against
    x(t) = expm(A_cl t) x0 with A_cl assembled here from MODEL.md's plant (conftest.open_loop),
    the allocation pinv(M) and the lag: the engine's state_space to 1e-12, the RK4 run
    converging to it at fourth order (error / 16 per halving of dt), 2e-9 relative at
    dt = 0.25 ms."""
    car = damped()
    a, b, c = 3.0, 2.0, -400.0
    lti = lag_controller(car, a, b, c)
    A0, _, Bf = conftest.open_loop(car)
    alloc = np.linalg.pinv(conftest.allocation_matrix(car))
    A = np.zeros((15, 15))
    A[:14, :14] = A0
    A[:14, 14] = Bf @ alloc[:, 0] * c
    A[14, 1] = b
    A[14, 14] = -a
    ss = linear.state_space(car, lti)
    np.testing.assert_allclose(ss["A"], A, rtol=0, atol=1e-12 * np.abs(A).max())
    x0 = np.zeros(14)
    x0[0], x0[3] = 0.02, 0.1
    errs = []
    for dt in (1e-3, 5e-4, 2.5e-4):
        run = damperx.simulate(car, lti, damperx.FlatRoad(), speed=10.0, duration=2.0, dt=dt,
                               initial_state=x0)  # fmt: skip
        want = np.array([scipy.linalg.expm(A * t) @ np.append(x0, 0.0) for t in run.t[::50]])
        got = np.hstack([run.states, run.controller_states])[::50]
        errs.append(np.abs(got - want).max() / np.abs(want).max())
    assert errs[-1] < 2e-9, errs
    for coarse, fine in zip(errs, errs[1:]):
        assert 12 < coarse / fine < 22, errs  # 2^4 = 16: RK4's order


def test_linear_analysis_carries_controller_states():
    """modes and random_response include the LTI states: LMFC-as-LTI gives LMFC's eigenvalues
    (plant + reference model) and stationary RMS; the lag's own mode is labelled "controller".
    (The stationary start's controller states are checked road by road against the loop
    driven from far back, with an LTI law and the rear preview, in tests/stationary.rs.)"""
    car = damped()
    ev_want = np.sort_complex(linear.eigenvalues(car, damperx.LMFC()))
    ev_got = np.sort_complex(linear.eigenvalues(car, lmfc_lti(car)))
    np.testing.assert_allclose(ev_got, ev_want, rtol=1e-9)
    road = damperx.ISO8608Road("C")
    rr_want = linear.random_response(car, damperx.LMFC(), road, 20.0, ["seat_accel", "travel_rl"])
    rr_got = linear.random_response(car, lmfc_lti(car), road, 20.0, ["seat_accel", "travel_rl"])
    np.testing.assert_allclose(rr_got.rms.to_numpy(), rr_want.rms.to_numpy(), rtol=1e-9)
    m = linear.modes(car, lag_controller(car))
    assert "controller" in set(m["label"])
    ss = linear.state_space(car, lag_controller(car))
    assert ss["A"].shape == (15, 15)


@pytest.mark.parametrize(
    "args,parameter",
    [
        (dict(A=np.zeros((1, 2))), "A"),
        (dict(B=np.zeros((1, 3))), "B"),
        (dict(C=np.zeros((3, 1))), "C"),
        (dict(D=np.zeros((4, 3))), "D"),
        (dict(B=[[np.nan, 0.0]]), "B[0, 0]"),
        (dict(measurements=["heave", "yaw_rate"]), "measurements"),
        (dict(measurements=["heave", "heave"]), "measurements"),
        (dict(outputs="torques"), "outputs"),
        (dict(measurements=["heave", "heave_accel"], D=[[0, 1.0]] * 4), "D[:, 1]"),
        (dict(A=np.eye(25), B=np.zeros((25, 2)), C=np.zeros((4, 25))), "A"),
        (dict(A=[1.0, 2.0]), "A"),
    ],
)
def test_bad_matrices_are_refused_naming_the_argument(args, parameter):
    """Shapes, NaN, unknown or repeated measurements, outputs, an algebraic loop through an
    acceleration and an order above the maximum: ParameterError with .parameter."""
    kw = dict(A=[[-1.0]], B=np.zeros((1, 2)), C=np.zeros((4, 1)), D=np.zeros((4, 2)),
              measurements=["heave", "pitch"], outputs="forces")  # fmt: skip
    kw.update(args)
    with pytest.raises(damperx.ParameterError) as e:
        damperx.LTIController(**kw)
    assert e.value.parameter == parameter


def test_unstable_closed_loop_is_refused():
    """Positive heave feedback (a negative spring beyond the suspension's) is refused before
    any run, naming the controller and the heave mode."""
    car = damped()
    bad = damperx.LTIController(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((3, 0)),
                                [[1e6], [0.0], [0.0]], ["heave"], "modes")  # fmt: skip
    with pytest.raises(damperx.UnstableDesignError) as e:
        damperx.simulate(car, bad, damperx.FlatRoad(), speed=10.0, duration=0.1)
    assert e.value.parameter == "controller"
    assert "heave" in e.value.mode


def test_measurement_list_comes_from_the_engine():
    """The documented vocabulary: every family the issue names is there, with SI units."""
    names = dict(damperx.LTI_MEASUREMENTS)
    for n in ["heave", "pitch_rate", "roll_accel", "travel_fl", "travel_rate_rr", "wheel_rl",
              "wheel_rl_rate", "tyre_deflection_fr", "r_heave", "r_roll_rate",
              "road_front_left", "road_front_right_rate"]:  # fmt: skip
        assert n in names
    assert names["road_front_left_rate"] == "m/s" and names["pitch_accel"] == "rad/s^2"
    assert damperx.LTI_MAX_ORDER >= 24


# ----- python-control -------------------------------------------------------------------------


def test_without_control_the_functions_name_the_extra(monkeypatch):
    """With python-control not importable, both directions raise ImportError naming the extra."""
    import sys

    monkeypatch.setitem(sys.modules, "control", None)
    with pytest.raises(ImportError, match=r"damperx\[control\]"):
        linear.to_control(damped())
    with pytest.raises(ImportError, match=r"damperx\[control\]"):
        damperx.LTIController.from_control(object())


def test_to_control_frequency_response_equals_damperx():
    """The exported closed-loop plant evaluated by python-control, combined with the exact
    wheelbase delay on the corner road inputs, against linear.frequency_response: 1e-10."""
    control = pytest.importorskip("control")
    car = damped()
    speed = 20.0
    f = np.geomspace(0.2, 25.0, 40)
    for ctrl in (damperx.PD(), lmfc_lti(car)):
        sys = linear.to_control(car, ctrl)
        assert isinstance(sys, control.StateSpace)
        want = linear.frequency_response(car, ctrl, f, speed, excitation=(1.0, 0.4j))
        H = sys(2j * np.pi * f)  # (outputs, inputs, f)
        w = 2 * np.pi * f
        e = np.exp(-1j * w * car.wheelbase / speed)
        left, right = 1.0, 0.4j
        corner = np.array([left, right, left * e, right * e], dtype=object)
        for name in want.columns:
            k = sys.output_labels.index(name)
            h = sum(
                H[k, 4 + i] * corner[i] + H[k, 8 + i] * 1j * w * corner[i] for i in range(4)
            )
            got = np.asarray(h, dtype=complex)
            np.testing.assert_allclose(got, want[name].to_numpy(), rtol=1e-10,
                                       atol=1e-10 * np.abs(want[name]).max(), err_msg=name)  # fmt: skip


def model_md_control_plant(car, ctrl, meas, seat):
    """to_control's system written from MODEL.md: the closed loop of conftest.closed_loop with
    the four extra corner forces u entering as the actuator forces do (conftest.open_loop's
    Bf: the ideal actuator's force is the command plus u), inputs (u, zr, dzr). Outputs are
    the measurements, then the metric signals, each written from its definition: body
    motion, rates and accelerations (rows of the state equation); the seat's vertical
    acceleration at (x ahead, y left), heave - x pitch + y roll accelerations; travel
    zb_i - zu_i, zb_i = z + l_i theta + s_i phi, and its rate; the wheel states; tyre
    deflection zr_i - zu_i; dynamic tyre load kt (zr_i - zu_i) + ct (dzr_i - dzu_i); the
    actuator force f_i + u_i; the road under the front wheels and its rate."""
    cl = conftest.closed_loop(car, ctrl)
    _, _, Bf = conftest.open_loop(car)
    lever, side, _, _ = conftest.geometry(car)
    A = cl["A"]
    n = A.shape[0]
    Bu = np.zeros((n, 4))
    Bu[:14] = Bf
    B = np.hstack([Bu, cl["B"][:, :8]])
    corner = {c: i for i, c in enumerate(damperx.CORNERS)}
    body = {"heave": 0, "pitch": 2, "roll": 4}
    sx, sy = seat

    def state(k):
        row = np.zeros(n + 12)
        row[k] = 1.0
        return row

    def signal(name):
        full = np.hstack([A, B])  # a row over (x, u, zr, dzr): the derivative
        if name in body:
            return state(body[name])
        if name.endswith("_rate") and name[:-5] in body:
            return state(body[name[:-5]] + 1)
        if name.endswith("_accel") and name[:-6] in body:
            return full[body[name[:-6]] + 1]
        if name == "seat_accel":
            return full[1] - sx * full[3] + sy * full[5]
        for prefix, rate in (("travel_rate_", 1), ("travel_", 0)):
            if name.startswith(prefix):
                i = corner[name[len(prefix):]]
                return (state(0 + rate) + lever[i] * state(2 + rate) + side[i] * state(4 + rate)
                        - state(6 + 2 * i + rate))  # fmt: skip
        if name.startswith("wheel_"):
            c, _, rate = name[6:].partition("_")
            return state(6 + 2 * corner[c] + (1 if rate else 0))
        if name.startswith("tyre_deflection_"):
            i = corner[name[16:]]
            return state(n + 4 + i) - state(6 + 2 * i)
        if name.startswith("tyre_load_"):
            i = corner[name[10:]]
            return car.kt * (state(n + 4 + i) - state(6 + 2 * i)) + car.ct * (
                state(n + 8 + i) - state(7 + 2 * i))  # fmt: skip
        if name.startswith("force_"):
            i = corner[name[6:]]
            return np.hstack([cl["C_force"][i], np.eye(4)[i], cl["D_force"][i, :8]])
        if name.startswith("road_front_"):
            s, _, rate = name[11:].partition("_")
            return state(n + 4 + (4 if rate else 0) + ["left", "right"].index(s))
        raise AssertionError(name)

    names = list(meas) + [o for o in linear.OUTPUT_NAMES if o not in meas]
    rows = np.array([signal(o) for o in names])
    return A, B, rows[:, :n], rows[:, n:], names


def test_to_control_matrices_are_the_model_md_plant():
    """linear.to_control's A, B, C, D and labels against the plant written here from MODEL.md
    (model_md_control_plant: conftest's closed loop plus the force input and each signal's
    definition), for PD and LMFC on the damped car: 1e-12 of each matrix's largest entry."""
    pytest.importorskip("control")
    car = damped()
    seat = (0.2, 0.37)
    meas = ["heave", "pitch_rate", "roll_accel", "travel_rl", "travel_rate_fr", "wheel_fl",
            "wheel_rr_rate", "tyre_deflection_fr", "road_front_left", "road_front_right_rate"]  # fmt: skip
    for ctrl in (damperx.PD(), damperx.LMFC()):
        sys = linear.to_control(car, ctrl, meas, seat=seat)
        A, B, C, D, names = model_md_control_plant(car, ctrl, meas, seat)
        assert list(sys.input_labels) == [f"force_{c}" for c in damperx.CORNERS] + [
            f"{q}_{c}" for q in ("zr", "dzr") for c in damperx.CORNERS]  # fmt: skip
        assert list(sys.output_labels) == names
        for what, got, want in (("A", sys.A, A), ("B", sys.B, B), ("C", sys.C, C), ("D", sys.D, D)):
            got = np.asarray(got)
            assert got.shape == want.shape, what
            np.testing.assert_allclose(got, want, rtol=0, atol=1e-12 * np.abs(want).max(),
                                       err_msg=f"{type(ctrl).__name__} {what}")  # fmt: skip


def test_wheelbase_delay_pade():
    """The Pade road map: front outputs are the tracks, rear ones match exp(-jw L/v) to the
    approximant's accuracy (order 8, w tau < 4: 1e-6)."""
    pytest.importorskip("control")
    car = damped()
    assert linear.wheelbase_delay(car, 20.0) == pytest.approx(car.wheelbase / 20.0, rel=1e-15)
    d = linear.wheelbase_delay(car, 20.0, pade_order=8)
    tau = car.wheelbase / 20.0
    w = np.linspace(0.1, 4.0 / tau, 30)
    H = d(1j * w)
    np.testing.assert_allclose(H[0, 0], 1.0)
    np.testing.assert_allclose(H[2, 0], np.exp(-1j * w * tau), atol=1e-6)
    np.testing.assert_allclose(H[7, 3], np.exp(-1j * w * tau), atol=1e-6)


def lqg_design(car):
    """An LQG design with python-control on to_control's plant: LQR on seat acceleration,
    body motion, suspension travel and force; a Kalman filter on body signals and travel with
    the road heights as process noise."""
    control = pytest.importorskip("control")
    meas = BODY + [f"travel_{c}" for c in damperx.CORNERS]
    sys = linear.to_control(car, None, meas)
    A, B, C = sys.A, sys.B, sys.C
    Bu, Bw = B[:, :4], B[:, 4:]
    out = list(sys.output_labels)
    rows = [out.index(n) for n in ["seat_accel", "pitch_accel", "roll_accel"]]
    rows_t = [out.index(f"travel_{c}") for c in damperx.CORNERS]
    Cz = np.vstack([C[rows], C[rows_t]])
    Dz = np.vstack([sys.D[rows, :4], sys.D[rows_t, :4]])
    W = np.diag([1.0, 1.0, 1.0] + [2e3] * 4)
    Q = Cz.T @ W @ Cz + 1e-2 * np.eye(A.shape[0])
    R = Dz.T @ W @ Dz + 1e-9 * np.eye(4)
    N = Cz.T @ W @ Dz
    K, _, _ = control.lqr(A, Bu, (Q + Q.T) / 2, (R + R.T) / 2, N)
    Cy = C[: len(meas)]
    # Road heights as the process noise (the paper car has no tyre damping: the road rates
    # do not enter).
    L, _, _ = control.lqe(A, Bw[:, :4], Cy, 1e-2 * np.eye(4), 1e-8 * np.eye(len(meas)))
    Ac = A - Bu @ K - L @ Cy
    ctrl = control.ss(Ac, L, -K, np.zeros((4, len(meas))), inputs=meas)
    return damperx.LTIController.from_control(ctrl, outputs="forces", name="LQG")


@conftest.tyre_pulls
def test_lqg_from_python_control_beats_pd_on_seat_aw():
    """An LQG design on the exported plant, run through batch, against PD on the same 16
    class C roads: lower seat a_w on average, and lower on most roads."""
    pytest.importorskip("control")
    car = damperx.Vehicle()
    lqg = lqg_design(car)
    assert lqg.order == 14
    road = damperx.ISO8608Road("C")
    cmp = damperx.compare({"PD": damperx.PD(), "LQG": lqg}, car, road, n_roads=16, seed=11,
                          duration=5.0, progress=False)  # fmt: skip
    pd_aw = cmp.batches["PD"].metrics["seat_aw"].to_numpy()
    lqg_aw = cmp.batches["LQG"].metrics["seat_aw"].to_numpy()
    assert lqg_aw.mean() < 0.9 * pd_aw.mean(), (lqg_aw.mean(), pd_aw.mean())
    assert (lqg_aw < pd_aw).mean() > 0.8


def test_from_control_round_trip_and_labels():
    """from_control takes measurement names from the system's input labels and refuses a
    system whose labels are not measurements, or a discrete-time one."""
    control = pytest.importorskip("control")
    sys = control.ss([[-2.0]], [[1.0]], [[5.0], [0], [0]], [[0.0], [0], [0]], inputs=["heave_rate"])
    lti = damperx.LTIController.from_control(sys, outputs="modes")
    assert lti.measurements == ("heave_rate",) and lti.order == 1
    np.testing.assert_array_equal(lti.C, [[5.0], [0.0], [0.0]])
    with pytest.raises(damperx.ParameterError) as e:
        damperx.LTIController.from_control(control.ss([[-1.0]], [[1.0]], [[1.0]] * 4, [[0.0]] * 4))
    assert e.value.parameter == "measurements"
    with pytest.raises(damperx.ParameterError) as e:
        damperx.LTIController.from_control(
            control.ss([[0.5]], [[1.0]], [[1.0]] * 4, [[0.0]] * 4, dt=0.01), ["heave"]
        )
    assert e.value.parameter == "sys"


# ----- wheelbase preview ----------------------------------------------------------------------


def test_rear_feedforward_is_the_delayed_inverse():
    """The added path from road_front_left to the rl force, evaluated from the controller's
    matrices, against the formula of damperx.preview written out here:
    -k_r LP(jw) exp(-jw (tau - tau_g)), LP the 2nd-order Butterworth at the bandwidth and tau_g
    its group delay; 1e-6 relative (the Pade approximant's error) up to 3 Hz at 20 m/s. The
    right track does not reach rl, the left does not reach the front corners."""
    from damperx import preview

    car = damped()
    bw, speed = 4.0, 20.0
    ctrl = preview.rear_feedforward(car, damperx.PD(), speed, pade_order=8, bandwidth=bw)
    assert ctrl.order == 2 * (8 + 2) and ctrl.outputs == "forces"
    k = ctrl.measurements.index("road_front_left")
    kr = ctrl.measurements.index("road_front_right")
    f = np.linspace(0.1, 3.0, 12)
    s = 2j * np.pi * f
    H = np.array([ctrl.C @ np.linalg.solve(si * np.eye(ctrl.order) - ctrl.A, ctrl.B) + ctrl.D
                  for si in s])  # fmt: skip
    w = 2 * np.pi * bw
    lag = np.sqrt(2) / w
    tau = car.wheelbase / speed
    want = -car.ksr * w**2 / (s**2 + np.sqrt(2) * w * s + w**2) * np.exp(-s * (tau - lag))
    np.testing.assert_allclose(H[:, 2, k], want, rtol=1e-6)
    rate = ctrl.measurements.index("road_front_left_rate")  # the rear has a damper here
    np.testing.assert_allclose(H[:, 2, rate], want * car.csr / car.ksr, rtol=1e-6)
    assert np.abs(H[:, 2, kr]).max() == 0 and np.abs(H[:, :2, k]).max() == 0


@conftest.tyre_pulls
def test_rear_preview_keeps_the_feedback_and_lowers_pitch():
    """On a flat road with a levelling step, LMFC + preview runs as LMFC (the feedback part is
    kept; 1e-9, the modal law now allocated in Python); on 16 class C roads at 20 m/s it lowers
    the mean pitch a_w against LMFC on the same roads."""
    from damperx import preview

    car = damperx.Vehicle()
    pv = preview.rear_feedforward(car, damperx.LMFC(), 20.0)
    step = damperx.Reference.step(0.2, heave=0.02, pitch=0.01)
    kw = dict(speed=20.0, duration=1.0, reference=step)
    a = damperx.simulate(car, damperx.LMFC(), damperx.FlatRoad(), **kw)
    b = damperx.simulate(car, pv, damperx.FlatRoad(), **kw)
    rel_close(b.states, a.states, 1e-9)
    cmp = damperx.compare({"LMFC": damperx.LMFC(), "preview": pv}, car,
                          damperx.ISO8608Road("C"), n_roads=16, seed=4, duration=5.0,
                          progress=False)  # fmt: skip
    base = cmp.batches["LMFC"].metrics["pitch_aw"].mean()
    assert cmp.batches["preview"].metrics["pitch_aw"].mean() < 0.95 * base


def test_rear_feedforward_refuses_bad_input():
    """pade_order beyond what the order limit leaves, a bad bandwidth or speed: named."""
    from damperx import preview

    car = damped()
    for kw, name in ((dict(pade_order=11), "pade_order"), (dict(pade_order=0), "pade_order"),
                     (dict(bandwidth=-1.0), "bandwidth"), (dict(speed=0.0), "speed")):  # fmt: skip
        args = dict(speed=20.0) | kw
        with pytest.raises(damperx.ParameterError) as e:
            preview.rear_feedforward(car, damperx.LMFC(), **args)
        assert e.value.parameter == name
