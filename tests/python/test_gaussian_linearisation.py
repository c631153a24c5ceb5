"""``linear.random_response(..., linearise="gaussian")`` (issue 25 item 6): the statistical
linearisation of damper curves, against ensembles the engine simulates with the curves
themselves, and its fixed point against its own definition."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import tyre_pulls

import damperx
from damperx import Damper, linear

SPEED = 20.0
ROAD = damperx.ISO8608Road("C")
#: The ensemble: class C at 20 m/s, stationary start, the paper car's Passive loop.
N_ROADS, DURATION = 2000, 4.0
#: A softening knee, the same both ways: 2500 N s/m to 0.1 m/s, 800 beyond.
SYMMETRIC = Damper.bilinear(2500.0, 2500.0, 0.1, 800.0, 800.0)
#: 3:1 rebound to compression with the same knee and high-speed ratio.
ASYMMETRIC = Damper.bilinear(1250.0, 3750.0, 0.1, 400.0, 1200.0)
TRAVEL = [f"travel_rms_{c}" for c in damperx.CORNERS]


def _ensemble(car: damperx.Vehicle) -> dict[str, float]:
    """The stationary RMS of seat a_w and travel over the ensemble (root of the mean of each
    road's mean square), with the standard error of the mean square."""
    m = damperx.batch(car, damperx.Passive(), ROAD, N_ROADS, seed=25, duration=DURATION,
                      start="stationary", progress=False).metrics  # fmt: skip
    out = {}
    for col in ("seat_aw", *TRAVEL):
        sq = m[col].to_numpy() ** 2
        out[col] = float(np.sqrt(sq.mean()))
        out[col + "_se"] = float(sq.std(ddof=1) / np.sqrt(sq.size) / (2 * out[col]))
    return out


def _errors(car: damperx.Vehicle, how: str) -> dict[str, float]:
    rr = linear.random_response(car, damperx.Passive(), ROAD, SPEED, linearise=how)
    return rr, rr.metrics()


# the linear tyre (the model linearised) pulls on ~6 % of the roads, ~0.5 % of the time
@tyre_pulls
def test_gaussian_fixed_point_matches_the_ensemble_on_a_symmetric_knee() -> None:
    """Compared with: a 2000-road damperx.batch of the car with the curves themselves (the
    kernel evaluates them), class C at 20 m/s, stationary start, 4 s: seat a_w and RMS travel
    within 5 % (issue 25); the small-signal rate, which the knee leaves far above the rate the
    ensemble's velocities see, misses by much more."""
    car = damperx.Vehicle(damper_front=SYMMETRIC, damper_rear=SYMMETRIC)
    ens = _ensemble(car)
    rr, gauss = _errors(car, "gaussian")
    with pytest.warns(damperx.LinearisationWarning):
        _, small = _errors(car, "small_signal")
    for col in ("seat_aw", *TRAVEL):
        err = gauss[col] / ens[col] - 1
        assert abs(err) < 0.05, f"{col}: gaussian {gauss[col]:.4g} vs batch {ens[col]:.4g}"
        assert abs(small[col] / ens[col] - 1) > 2 * abs(err), col
    assert rr.linearise == "gaussian" and set(rr.damper_rates) == {"damper_front", "damper_rear"}
    assert all(800.0 < c < 2500.0 for c in rr.damper_rates.values())
    # an odd curve has no mean force, so no mean
    assert all(abs(f) < 1e-9 for f in rr.damper_mean_force.values())
    assert np.abs(rr.mean.to_numpy()).max() < 1e-12


# the linear tyre (the model linearised) pulls on ~6 % of the roads, ~0.5 % of the time
@tyre_pulls
def test_gaussian_fixed_point_on_a_3_to_1_damper_error_is_bounded() -> None:
    """Compared with: the same 2000-road ensemble for a 3:1 rebound:compression knee damper.
    Measured (docs/hardware.md): seat a_w -1.7 %, RMS travel -3.2 to -4.1 %, with the mean
    the curves' mean force gives (the body pulled down ~1 cm: jacking down); without that mean
    the travel would miss by over 20 %. Bounded here at 3 % (seat) and 6 % (travel)."""
    car = damperx.Vehicle(damper_front=ASYMMETRIC, damper_rear=ASYMMETRIC)
    ens = _ensemble(car)
    rr, gauss = _errors(car, "gaussian")
    assert abs(gauss["seat_aw"] / ens["seat_aw"] - 1) < 0.03
    for c, col in zip(damperx.CORNERS, TRAVEL):
        assert abs(gauss[col] / ens[col] - 1) < 0.06, f"{col}: {gauss[col]:.4g} vs {ens[col]:.4g}"
        fluctuation = np.sqrt(gauss[col] ** 2 - rr.mean[f"travel_{c}"] ** 2)
        assert fluctuation / ens[col] - 1 < -0.15, col
        assert rr.mean[f"travel_{c}"] < -0.005  # the body sits lower: rebound is stiffer
    assert all(f > 0 for f in rr.damper_mean_force.values())
    assert abs(rr.mean["seat_accel"]) < 1e-9 and abs(rr.mean["tyre_load_fl"]) < 1e-6


def test_fixed_point_is_its_own_definition_and_orders_as_the_curve_bends() -> None:
    """Compared with: Damper.gaussian_rate at the RMS damper velocity of a separate
    random_response of the car with those rates put in by hand (csf, csr); a softening knee's
    rate lies below its small-signal rate and falls as the road gets rougher, a stiffening
    one's rises."""
    car = damperx.Vehicle(damper_front=SYMMETRIC, damper_rear=SYMMETRIC)
    rr = linear.random_response(car, damperx.Passive(), ROAD, SPEED, linearise="gaussian")
    cf, cr = rr.damper_rates["damper_front"], rr.damper_rates["damper_rear"]
    by_hand = damperx.Vehicle(csf=cf, csr=cr)
    out = linear.outputs(by_hand, damperx.Passive())
    # suspension velocity rows written here: d(zb_i - zu_i)/dt
    lever = [-car.a, -car.a, car.b, car.b]
    side = [car.track / 2, -car.track / 2] * 2
    sig = []
    resp = linear.random_response(by_hand, damperx.Passive(), ROAD, SPEED, outputs=["heave"])
    f, w = resp.f, resp.weights
    H = linear._track_transfer(out, f, SPEED, car.wheelbase)  # (f, outputs, 2)
    for i in range(4):
        row = np.zeros(out.A.shape[0])
        row[1], row[3], row[5], row[7 + 2 * i] = 1.0, lever[i], side[i], -1.0
        # velocity transfer = row . (jw I - A)^-1 B_road, from the state transfer
        X = np.linalg.solve(2j * np.pi * f[:, None, None] * np.eye(out.A.shape[0]) - out.A,
                            np.broadcast_to(out.B.astype(complex), (f.size,) + out.B.shape))
        h = np.einsum("n,fnk->fk", row, X)[:, :8]
        h2 = np.einsum("fk,fkt->ft", h, linear._track_inputs(f, SPEED, car.wheelbase))
        G, rho = resp.road_psd, resp.coherency
        S = G * (np.abs(h2[:, 0]) ** 2 + np.abs(h2[:, 1]) ** 2
                 + 2 * rho * np.real(h2[:, 0] * np.conj(h2[:, 1])))  # fmt: skip
        sig.append(np.sqrt(w @ S))
    del H
    want_f = 0.5 * (SYMMETRIC.gaussian_rate(sig[0]) + SYMMETRIC.gaussian_rate(sig[1]))
    want_r = 0.5 * (SYMMETRIC.gaussian_rate(sig[2]) + SYMMETRIC.gaussian_rate(sig[3]))
    assert cf == pytest.approx(want_f, rel=1e-5) and cr == pytest.approx(want_r, rel=1e-5)
    assert 0 < rr.iterations < linear.GAUSSIAN_MAX_ITERATIONS
    # ordering: softening below small-signal, lower on a rougher road; stiffening above
    assert cf < SYMMETRIC.small_signal_rate
    rough = linear.random_response(car, damperx.Passive(), damperx.ISO8608Road("D"), SPEED,
                                   outputs=["heave"], linearise="gaussian")  # fmt: skip
    assert rough.damper_rates["damper_front"] < cf
    stiff = Damper.bilinear(1200.0, 1200.0, 0.1, 3000.0, 3000.0)
    st = linear.random_response(damperx.Vehicle(damper_front=stiff, damper_rear=stiff),
                                damperx.Passive(), ROAD, SPEED, outputs=["heave"],
                                linearise="gaussian")  # fmt: skip
    assert st.damper_rates["damper_front"] > stiff.small_signal_rate


def test_a_fixed_point_that_does_not_converge_is_an_error(monkeypatch) -> None:
    """Compared with: the contract (a clear DamperxError naming the linearisation and the last
    rates, never a silent result)."""
    monkeypatch.setattr(linear, "GAUSSIAN_MAX_ITERATIONS", 1)
    car = damperx.Vehicle(damper_front=SYMMETRIC, damper_rear=SYMMETRIC)
    with pytest.raises(damperx.DamperxError, match="did not converge in 1 iterations"):
        linear.random_response(car, damperx.Passive(), ROAD, SPEED, linearise="gaussian")
    # a car without curves has nothing to iterate
    plain = linear.random_response(damperx.Vehicle(csf=1500.0, csr=1500.0), damperx.Passive(),
                                   ROAD, SPEED, outputs=["heave"], linearise="gaussian")  # fmt: skip
    assert plain.damper_rates == {} and plain.iterations == 0
