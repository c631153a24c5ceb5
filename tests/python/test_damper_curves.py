"""damperx.Damper and the cars that carry one (issue 25 items 1 and 6).

What each test compares with is in its docstring: the table interpolated by numpy, the normal
expectations by scipy quadrature, a car with csf/csr, matrices with rates put in by hand, and
the step limit of a loop written with the steep rate.
"""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
import pytest
from scipy import integrate, stats

from conftest import tyre_pulls

import damperx
from damperx import Damper, linear

KNEE = Damper.bilinear(1000.0, 3000.0, knee_velocity=0.1, c_compression_high=400.0,
                       c_rebound_high=1200.0)  # fmt: skip


def test_table_force_is_numpys_interpolation_with_linear_ends() -> None:
    """Compared with: numpy.interp inside the table and the end segments' lines outside."""
    v = (-0.6, -0.1, 0.0, 0.05, 0.3)
    f = (-900.0, -200.0, 0.0, 150.0, 500.0)
    d = Damper(v, f)
    assert d.velocity == v and d.force == f
    x = np.linspace(-0.59, 0.29, 177)
    np.testing.assert_allclose(d.force_at(x), np.interp(x, v, f), rtol=1e-12, atol=1e-9)
    # past the ends, along the first and last segments
    lo = f[0] + (f[1] - f[0]) / (v[1] - v[0]) * (-1.0 - v[0])
    hi = f[-1] + (f[-1] - f[-2]) / (v[-1] - v[-2]) * (1.0 - v[-1])
    assert d.force_at(-1.0) == pytest.approx(lo, rel=1e-12)
    assert d.force_at(1.0) == pytest.approx(hi, rel=1e-12)
    assert d.force_at(np.zeros((2, 3))).shape == (2, 3)
    assert isinstance(d.force_at(0.1), float)


def test_constructors_are_the_usual_shapes() -> None:
    """Compared with: the slopes written out by hand for linear and bilinear dampers."""
    lin = Damper.linear(1500.0)
    assert lin.is_linear and lin.small_signal_rate == 1500.0
    assert lin.force_at(-0.3) == pytest.approx(-450.0)
    asym = Damper.bilinear(1000.0, 3000.0)
    assert not asym.is_linear
    assert asym.force_at(0.2) == pytest.approx(600.0) and asym.force_at(-0.2) == pytest.approx(-200.0)
    assert asym.small_signal_rate == 2000.0
    # with a knee: low-speed slopes to 0.1 m/s, then the high-speed ones
    assert KNEE.force_at(0.3) == pytest.approx(3000 * 0.1 + 1200 * 0.2)
    assert KNEE.force_at(-0.3) == pytest.approx(-(1000 * 0.1 + 400 * 0.2))
    assert KNEE.max_slope == 3000.0
    assert KNEE.bilinear_parameters() == pytest.approx(
        {"c_compression": 1000.0, "c_rebound": 3000.0, "knee_velocity": 0.1,
         "c_compression_high": 400.0, "c_rebound_high": 1200.0})  # fmt: skip
    assert Damper((-1.0, 0.0, 0.2, 0.5, 1.0), (-1.0, 0.0, 1.0, 2.0, 4.0)).bilinear_parameters() is None
    # frozen, hashable, equal by table
    assert Damper.bilinear(1000.0, 3000.0) == Damper((-1.0, 0.0, 1.0), (-1000.0, 0.0, 3000.0))
    assert len({KNEE, KNEE}) == 1
    with pytest.raises(AttributeError):
        KNEE.velocity = (0.0, 1.0)  # type: ignore[misc]


def test_gaussian_rate_and_mean_force_are_the_normal_expectations() -> None:
    """Compared with: scipy.integrate.quad of Fd'(v) and Fd(v) against scipy's normal pdf,
    segment by segment."""
    edges = (-np.inf, -0.1, 0.0, 0.1, np.inf)
    slopes = (400.0, 1000.0, 3000.0, 1200.0)
    for sigma in (0.03, 0.1, 0.4):
        pdf = stats.norm(scale=sigma).pdf
        rate = sum(s * integrate.quad(pdf, a, b)[0] for s, a, b in zip(slopes, edges, edges[1:]))
        mean = sum(integrate.quad(lambda v: KNEE.force_at(v) * pdf(v), a, b)[0]
                   for a, b in zip(edges, edges[1:]))  # fmt: skip
        assert KNEE.gaussian_rate(sigma) == pytest.approx(rate, rel=1e-9)
        assert KNEE.gaussian_mean_force(sigma) == pytest.approx(mean, rel=1e-7)
    assert KNEE.gaussian_rate(0.0) == KNEE.small_signal_rate == 2000.0
    assert Damper.bilinear(1500.0, 1500.0, 0.1, 500.0, 500.0).gaussian_mean_force(0.2) == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize(
    "make, name, words",
    [
        (lambda: Damper((0.0, 0.5, 1.0), (0.0, 2.0, 1.5)), "force", ("point 2", "energy")),
        (lambda: Damper((0.0, 1.0), (10.0, 20.0)), "force", ("(0, 0)",)),
        (lambda: Damper((0.0, 0.0), (0.0, 1.0)), "velocity", ("point 1", "increasing")),
        (lambda: Damper((0.0, 1.0), (0.0, 1.0, 2.0)), "force", ("one force per velocity",)),
        (lambda: Damper(tuple(np.linspace(-1, 1, 18)), tuple(np.linspace(-1, 1, 18))),
         "velocity", ("16 segments",)),
        (lambda: Damper((0.0, math.nan), (0.0, 1.0)), "velocity", ("finite",)),
        (lambda: Damper("fast", (0.0, 1.0)), "velocity", ("sequence",)),
        (lambda: Damper(((0.0, 1.0),), (0.0, 1.0)), "velocity", ("sequence",)),
        (lambda: Damper.linear(-5.0), "c", (">= 0",)),
        (lambda: Damper.bilinear(1000.0, True), "c_rebound", ("real number",)),
        (lambda: Damper.bilinear(1000.0, 2000.0, knee_velocity=0.0), "knee_velocity", ("> 0",)),
        (lambda: Damper.bilinear(1000.0, 2000.0, c_rebound_high=500.0), "c_rebound_high",
         ("knee_velocity",)),
        (lambda: KNEE.gaussian_rate(-0.1), "sigma", (">= 0",)),
    ],
)
def test_bad_tables_name_the_parameter_and_point(make, name, words) -> None:
    """Compared with: the contract (ParameterError naming the parameter; the point where one
    is at fault)."""
    with pytest.raises(damperx.ParameterError) as e:
        make()
    assert e.value.parameter == name, e.value
    for w in words:
        assert w in str(e.value), e.value


def test_vehicle_takes_curves_and_refuses_a_curve_with_a_rate() -> None:
    """Compared with: the contract (a Damper or None; a curve and csf on one axle names
    both); replace keeps validating."""
    car = damperx.Vehicle(damper_front=KNEE)
    assert car.damper_rear is None and car.nonlinear_dampers == {"damper_front": KNEE}
    assert car.replace(damper_rear=KNEE).damper_rear == KNEE
    assert damperx.Vehicle().damper_curves == (Damper.linear(0.0), Damper.linear(0.0))
    assert not damperx.Vehicle().has_dampers and damperx.Vehicle(csr=10.0).has_dampers
    # compares with: each axle's curve (damper_curves, built) and its own max_slope
    for car in (damperx.Vehicle(), damperx.Vehicle(csr=10.0), damperx.Vehicle(csf=5.0),
                damperx.Vehicle(damper_front=KNEE), damperx.Vehicle(damper_rear=Damper.linear(0.0)),
                damperx.Vehicle(damper_front=KNEE, damper_rear=Damper.linear(1500.0))):  # fmt: skip
        assert car.damped_axles == tuple(d.max_slope > 0 for d in car.damper_curves), car
    assert damperx.Vehicle(damper_rear=Damper.linear(1500.0)).nonlinear_dampers == {}
    with pytest.raises(damperx.ParameterError) as e:
        damperx.Vehicle(damper_front=KNEE, csf=1000.0)
    assert e.value.parameter == "damper_front" and "csf" in str(e.value)
    with pytest.raises(damperx.ParameterError) as e:
        car.replace(csr=500.0, damper_rear=Damper.linear(1.0))
    assert e.value.parameter == "damper_rear" and "csr" in str(e.value)
    with pytest.raises(damperx.ParameterError) as e:
        damperx.Vehicle(damper_rear=1500.0)  # type: ignore[arg-type]
    assert e.value.parameter == "damper_rear"
    with pytest.raises(damperx.ParameterError) as e:
        damperx.Vehicle(damper_rear={"velocity": [0, 1]})  # type: ignore[arg-type]
    assert e.value.parameter == "damper_rear"
    # dataclasses.asdict's form round-trips
    sedan = damperx.Vehicle.sedan()
    assert damperx.Vehicle(**dataclasses.asdict(sedan)) == sedan


@tyre_pulls
def test_linear_damper_curve_runs_bit_identically_to_csf_csr() -> None:
    """Compared with: the same car with csf/csr (issue 25: to the bit, in simulate traces and
    in batch metrics)."""
    rate = dict(csf=1400.0, csr=1600.0)
    curve = dict(damper_front=Damper.linear(1400.0), damper_rear=Damper.linear(1600.0))
    a, b = damperx.Vehicle(**rate), damperx.Vehicle(**curve)
    road = damperx.BumpRoad()
    ra = damperx.simulate(a, damperx.LMFC(), road, speed=10.0, duration=1.5)
    rb = damperx.simulate(b, damperx.LMFC(), road, speed=10.0, duration=1.5)
    np.testing.assert_array_equal(ra.states, rb.states)
    iso = damperx.ISO8608Road("C")
    ma = damperx.batch(a, damperx.Passive(), iso, n_roads=3, seed=4, duration=2.0,
                       progress=False).metrics  # fmt: skip
    mb = damperx.batch(b, damperx.Passive(), iso, n_roads=3, seed=4, duration=2.0,
                       progress=False).metrics  # fmt: skip
    num = ma.select_dtypes("number").columns
    np.testing.assert_array_equal(ma[num].to_numpy(), mb[num].to_numpy())


def test_every_linear_entry_point_warns_what_it_linearised() -> None:
    """Compared with: the matrices of the same car with csf/csr set by hand to each curve's
    small-signal rate (the slope at 0, the mean of rebound 3000 and compression 1000); the
    warning names the curve and that rate, once per call."""
    car = damperx.Vehicle(damper_front=KNEE, damper_rear=Damper.bilinear(800.0, 2400.0))
    by_hand = damperx.Vehicle(csf=2000.0, csr=1600.0)
    ctrl = damperx.PD()
    calls = {
        "state_space": lambda c: linear.state_space(c, ctrl)["A"],
        "eigenvalues": lambda c: np.sort_complex(linear.eigenvalues(c, ctrl)),
        "outputs": lambda c: linear.outputs(c, ctrl).C,
        "frequency_response": lambda c: linear.frequency_response(c, ctrl, [1.0, 3.0], 20.0).to_numpy(),
        "modes": lambda c: linear.modes(c, ctrl)["f_n_hz"].to_numpy(),
        "random_response": lambda c: linear.random_response(c, ctrl, damperx.ISO8608Road("C"), 20.0,
                                                            outputs=["heave"]).rms.to_numpy(),
    }  # fmt: skip
    for name, call in calls.items():
        with warnings.catch_warnings(record=True) as got:
            warnings.simplefilter("always")
            value = call(car)
        lin = [w for w in got if issubclass(w.category, damperx.LinearisationWarning)]
        assert len(lin) == 1 and len(got) == 1, (name, [str(w.message) for w in got])
        msg = str(lin[0].message)
        assert "damper_front at its small-signal rate 2000 N s/m" in msg, msg
        assert "damper_rear at its small-signal rate 1600 N s/m" in msg, msg
        assert lin[0].filename == __file__, (name, lin[0].filename)
        # only random_response has a linearise= to advise
        assert ("linearise='gaussian'" in msg) == (name == "random_response"), msg
        np.testing.assert_allclose(value, call(by_hand), rtol=1e-12, atol=1e-12)
    # straight curves are exact: no warning
    linear.state_space(damperx.Vehicle(damper_front=Damper.linear(900.0)), ctrl)


def test_random_response_refuses_an_unknown_linearisation_by_name() -> None:
    """Compared with: the contract (ParameterError naming linearise and the allowed values)."""
    with pytest.raises(damperx.ParameterError) as e:
        linear.random_response(damperx.Vehicle(csf=1000.0, csr=1000.0), damperx.Passive(),
                               damperx.ISO8608Road("C"), 20.0, linearise="harmonic")  # fmt: skip
    assert e.value.parameter == "linearise" and "'gaussian'" in str(e.value)


def test_step_check_tries_each_curve_at_its_steepest_slope() -> None:
    """Compared with: RK4's limit |h lambda| <= 2.5 on the loop with csf set to the curve's
    steepest slope by hand (the eigenvalues from numpy): a dt between the small-signal loop's
    limit and the steep loop's passes the first and is refused for the curve, naming it."""
    steep = 60000.0  # N s/m past a 0.2 m/s knee: a wheel mode far faster than the body's
    curve = Damper.bilinear(1500.0, 1500.0, 0.2, steep, steep)
    car = damperx.Vehicle(damper_front=curve)

    def max_dt(c: damperx.Vehicle) -> float:
        lam = linear.eigenvalues(c, damperx.Passive())
        return 2.5 / np.abs(lam).max()

    dt_small, dt_steep = max_dt(damperx.Vehicle(csf=1500.0)), max_dt(damperx.Vehicle(csf=steep))
    assert dt_steep < 0.7 * dt_small
    dt = 0.5 * (dt_small + dt_steep)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", damperx.LinearisationWarning)
        linear.eigenvalues(car, damperx.Passive())
    with pytest.raises(damperx.ParameterError) as e:
        damperx.simulate(car, damperx.Passive(), damperx.FlatRoad(), speed=20.0, duration=0.1, dt=dt)
    assert e.value.parameter == "damper_front", e.value
    limit = float(str(e.value).split("needs dt <= ")[1].split(" s")[0])
    assert "steepest slope" in str(e.value) and limit == pytest.approx(dt_steep, rel=1e-3)
    # the same dt on the car with the small-signal rate alone is fine
    damperx.simulate(damperx.Vehicle(csf=1500.0), damperx.Passive(), damperx.FlatRoad(),
                     speed=20.0, duration=0.1, dt=dt)  # fmt: skip
    damperx.simulate(car, damperx.Passive(), damperx.FlatRoad(), speed=20.0, duration=0.1,
                     dt=0.9 * dt_steep)  # fmt: skip
