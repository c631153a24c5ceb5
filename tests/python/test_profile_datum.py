"""Measured heights from any datum (issue 23): ``ProfileRoad(datum=...)``, the profile's held
end heights, the car's start in static equilibrium on the road under it, and the scanned road
of surveyed elevations that used to launch the car 12 m.

Compared with:
- the datums: a ramp plus cross-offset plus sinusoids sampled symmetrically about the
  profile's centre over whole periods, where each datum's result is a closed form (the plane
  leaves exactly the sinusoids);
- the held ends: the road the engine reports under each wheel against numpy's clamped
  interpolation of the arrays;
- the start: the rigid placement of MODEL.md's car on the plane under it, and, for a warped
  start, the seven static force balances of MODEL.md written out here and solved with numpy;
  and the run itself, whose state does not move on a flat road (an equilibrium);
- the scanned road: its own height range (a car that follows a 10 cm road with dampers
  stays within 10 cm); shifted profiles: the unshifted one;
- IRI and the ISO 8608 fit: the same functions on the heights as given.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import damperx
from damperx.roads import fit_iso8608, iri

DAMPED = damperx.Vehicle(csf=1500.0, csr=1500.0, ct=50.0, tyre="unilateral")

# --- the four datums against closed forms ------------------------------------------------------

# x over 6 whole periods of both sinusoids, sampled symmetrically about its centre xc: the
# sinusoids (cosines about xc) are orthogonal to 1 and to x - xc over the samples.
_M, _P, _DX = 40, 6, 0.05
X = np.arange(_M * _P) * _DX
XC = X.mean()
LAM = _M * _DX
A, G, C = 2.13, 0.021, 0.04  # offset (m), grade, cross-offset left - right (m)
S_LEFT = 0.01 * np.cos(2 * np.pi * (X - XC) / LAM)
S_RIGHT = 0.006 * np.cos(4 * np.pi * (X - XC) / LAM)
LEFT = A + G * X + C / 2 + S_LEFT
RIGHT = A + G * X - C / 2 + S_RIGHT


def test_four_datums_against_the_closed_form():
    """start: minus each track's height at x = 0; mean: minus each track's mean, A + G xc
    -+ C/2 (the sinusoids have mean 0 over whole periods); plane: exactly the sinusoids;
    none: the heights as given, with a DatumWarning (2.13 m is ~300 standard deviations)."""
    road = damperx.ProfileRoad(X, LEFT, RIGHT)
    assert road.datum == "start"
    np.testing.assert_allclose(road.left, G * X + S_LEFT - S_LEFT[0], rtol=0, atol=1e-13)
    np.testing.assert_allclose(road.right, G * X + S_RIGHT - S_RIGHT[0], rtol=0, atol=1e-13)
    road = damperx.ProfileRoad(X, LEFT, RIGHT, datum="mean")
    np.testing.assert_allclose(road.left, G * (X - XC) + S_LEFT, rtol=0, atol=1e-13)
    np.testing.assert_allclose(road.right, G * (X - XC) + S_RIGHT, rtol=0, atol=1e-13)
    road = damperx.ProfileRoad(X, LEFT, RIGHT, datum="plane")
    np.testing.assert_allclose(road.left, S_LEFT, rtol=0, atol=1e-13)
    np.testing.assert_allclose(road.right, S_RIGHT, rtol=0, atol=1e-13)
    with pytest.warns(damperx.DatumWarning, match=r"mean lies 2\.\d+ m from 0, [\d.]+ times"):
        road = damperx.ProfileRoad(X, LEFT, RIGHT, datum="none")
    np.testing.assert_array_equal(road.left, LEFT)
    np.testing.assert_array_equal(road.right, RIGHT)
    # a profile starting after x = 0: the start datum is its first height (held back to 0)
    late = damperx.ProfileRoad(X + 3.0, LEFT, RIGHT)
    np.testing.assert_allclose(late.left, LEFT - LEFT[0], rtol=0, atol=1e-15)
    # inside the data, x = 0 is interpolated
    early = damperx.ProfileRoad(X - 1.025, LEFT, RIGHT)
    np.testing.assert_allclose(early.left, LEFT - 0.5 * (LEFT[20] + LEFT[21]), rtol=0, atol=1e-14)


def test_datum_none_warns_only_when_the_offset_dwarfs_the_variation():
    """No warning for heights whose mean is within DATUM_OFFSET_RATIO standard deviations
    of 0 (filterwarnings = error fails this test otherwise); a bad datum names the
    parameter."""
    std = float(S_LEFT.std())
    small = S_LEFT + 0.9 * damperx.roads.DATUM_OFFSET_RATIO * std
    damperx.ProfileRoad(X, small, S_RIGHT, datum="none")
    with pytest.warns(damperx.DatumWarning):
        damperx.ProfileRoad(X, S_LEFT + 1.1 * damperx.roads.DATUM_OFFSET_RATIO * std, S_RIGHT,
                            datum="none")  # fmt: skip
    for bad in ("zero", None, "Start"):
        with pytest.raises(damperx.ParameterError, match="datum") as e:
            damperx.ProfileRoad(X, LEFT, RIGHT, datum=bad)
        assert e.value.parameter == "datum"


def test_iri_and_the_iso8608_fit_do_not_depend_on_the_datum():
    """roads.iri and roads.fit_iso8608 of a profile's heights under each datum equal those of
    the heights as given (a generated class C road plus a 2 m offset and a 3 % grade): the IRI
    sees slopes from the start's steady state, the fit detrends each Welch segment."""
    b = damperx.batch(damperx.Vehicle(csf=1500.0, csr=1500.0), damperx.Passive(),
                      damperx.ISO8608Road("C", coherence="independent"), 1, seed=4, speed=20.0,
                      duration=12.0, record=["road"], decimate=2, progress=False)  # fmt: skip
    sel = b.t_record >= b.meta["warmup"]
    x = 20.0 * (b.t_record[sel] - b.t_record[sel][0])
    raw_left = b.traces["road"][0, sel, 0] + 2.0 + 0.03 * x
    raw_right = b.traces["road"][0, sel, 1] + 1.9 + 0.03 * x
    want_iri, want_fit = iri(x, raw_left), fit_iso8608(x, raw_left)
    for datum in ("start", "mean", "plane"):
        road = damperx.ProfileRoad(x, raw_left, raw_right, datum=datum, outside="hold")
        assert iri(road.x, road.left) == pytest.approx(want_iri, rel=1e-9), datum
        fit = fit_iso8608(road.x, road.left)
        assert fit.road_class == want_fit.road_class == "C"
        assert fit.gd_n0 == pytest.approx(want_fit.gd_n0, rel=1e-9), datum
        assert fit.waviness == pytest.approx(want_fit.waviness, rel=1e-9), datum


# --- held ends and the start ---------------------------------------------------------------------


def test_profile_holds_its_end_heights():
    """Before x[0] and past x[-1] the road under each wheel is the first and last height (the
    engine's road trace against numpy's clamped interpolation), so neither axle meets a step
    at the start or the end; outside='hold' drives past the end silently, the old 'zero' is
    read as 'hold' with a DeprecationWarning, and the warning names the held heights."""
    x = np.array([2.0, 3.0, 4.0, 6.0])
    left, right = np.array([0.0, 0.03, -0.01, 0.02]), np.array([0.0, -0.02, 0.01, 0.04])
    road = damperx.ProfileRoad(x, left, right, outside="hold")
    run = damperx.simulate(DAMPED, damperx.Passive(), road, 5.0, 2.0)
    xf = 5.0 * run.t
    for c, (xs, zs) in enumerate(((xf, left), (xf, right), (xf - DAMPED.wheelbase, left),
                                  (xf - DAMPED.wheelbase, right))):  # fmt: skip
        np.testing.assert_allclose(run.road[:, c], np.interp(xs, x, zs), rtol=0, atol=1e-15)
    assert run.road[-1, 0] == 0.02 and run.road[-1, 1] == 0.04  # held past x = 6 m (10 m)
    with pytest.warns(DeprecationWarning, match="'zero' is deprecated: it is now 'hold'"):
        assert damperx.ProfileRoad(x, left, right, outside="zero").outside == "hold"
    with pytest.warns(damperx.RoadExtentWarning, match="holds its last heights beyond it"):
        damperx.simulate(DAMPED, damperx.Passive(), damperx.ProfileRoad(x, left, right), 5.0, 2.0)


def _rigid(vehicle, zl, zr):
    """MODEL.md's car placed on a plane of heights zl (left) and zr (right), nothing
    deflected: heave the mean, roll (zl - zr) / w (left up positive), wheels on the road."""
    s = np.zeros(14)
    s[0], s[4] = 0.5 * (zl + zr), (zl - zr) / vehicle.track
    s[[6, 10]], s[[8, 12]] = zl, zr
    return s


@pytest.mark.parametrize("datum", ["mean", "none"])
def test_a_run_from_rest_starts_in_equilibrium_on_the_road(datum):
    """A profile flat for its first 30 m at heights that the datum leaves non-zero: the car
    starts placed on them (the closed form), and since that is an equilibrium its state does
    not move while both axles are on the flat part (to 1e-12 m); simulate and batch agree.
    (Passive: a controller that feeds back body position acts on the placed body.)"""
    x = np.arange(0.0, 60.0, 0.1)
    left = np.where(x < 30.0, 0.03, 0.03 - 0.05 * np.minimum(x - 30.0, 5.0) / 5.0)
    right = np.where(x < 30.0, -0.01, 0.02)
    road = damperx.ProfileRoad(x, left, right, datum=datum)
    zl, zr = road.left[0], road.right[0]
    assert abs(zl) > 0.01 and abs(zr) > 0.005 and zl != zr
    run = damperx.simulate(DAMPED, damperx.Passive(), road, 10.0, 2.0)
    want = _rigid(DAMPED, zl, zr)
    np.testing.assert_allclose(run.states[0], want, rtol=0, atol=1e-14)
    flat = 10.0 * run.t < 29.9  # the front axle still on the flat part
    np.testing.assert_allclose(run.states[flat], np.broadcast_to(want, run.states[flat].shape),
                               rtol=0, atol=1e-12)  # fmt: skip
    b = damperx.batch(DAMPED, damperx.Passive(), road, 1, speed=10.0, duration=2.0,
                      progress=False)  # fmt: skip
    np.testing.assert_array_equal(b.replay(0).states, run.states)
    # datum="start" puts 0 under both axles: the start is the flat road's rest, bit for bit
    assert not damperx.simulate(DAMPED, damperx.PD(), damperx.ProfileRoad(x, left, right), 10.0,
                                0.1).states[0].any()  # fmt: skip


def test_a_warped_start_is_the_static_force_balance():
    """With data behind the car the four wheels stand on heights no plane holds: the start is
    the solution of MODEL.md's seven static balances (body heave, pitch, roll; each wheel),
    written here with numpy."""
    v = DAMPED
    x = np.array([-5.0, -v.wheelbase, 0.0, 20.0])
    road = damperx.ProfileRoad(x, [0.0, 0.02, 0.01, 0.01], [0.0, -0.01, 0.03, 0.03],
                               datum="none")  # fmt: skip
    zr = np.array([0.01, 0.03, 0.02, -0.01])  # fl fr rl rr
    lever = np.array([-v.a, -v.a, v.b, v.b])
    side = np.array([v.track, -v.track, v.track, -v.track]) / 2
    k = np.array([v.ksf, v.ksf, v.ksr, v.ksr])
    # unknowns q = (z, theta, phi, zu_fl, zu_fr, zu_rl, zu_rr); F_i = -k_i (zb_i - zu_i)
    body = np.column_stack([np.ones(4), lever, side])  # zb = body @ (z, theta, phi)
    kmat = np.zeros((7, 7))
    rhs = np.zeros(7)
    for i in range(4):
        row = np.zeros(7)
        row[:3], row[3 + i] = -k[i] * body[i], k[i]  # F_i as a row over q
        kmat[0] += row
        kmat[1] += lever[i] * row
        kmat[2] += side[i] * row
        kmat[3 + i] = -row
        kmat[3 + i, 3 + i] -= v.kt
        rhs[3 + i] = -v.kt * zr[i]
    q = np.linalg.solve(kmat, rhs)
    run = damperx.simulate(v, damperx.Passive(), road, 10.0, 0.01)
    np.testing.assert_allclose(run.states[0, ::2], q, rtol=0, atol=1e-13)
    assert not run.states[0, 1::2].any()


# --- the scanned road of issue 23 ----------------------------------------------------------------


def _scan(tmp_path, elevation: float):
    """A KRBI OpenCRG file like the format's measured Belgian block: elevations ~2.1 m above
    the survey datum, 5 cm spacing over 80 m, five sections 0.5 m apart, a NaN first heading,
    and a road of 10 cm range."""
    u = np.arange(0.0, 80.0 + 1e-9, 0.05)
    v = np.linspace(-1.0, 1.0, 5)
    z = (elevation + 0.03 * np.sin(2 * np.pi * u[:, None] / 23.0 + v[None, :])
         + 0.02 * np.sin(2 * np.pi * u[:, None] / 2.7 + 2 * v[None, :]))  # fmt: skip
    phi = np.full(u.size, 2.65)
    phi[0] = np.nan
    rows = np.column_stack([phi, z]).ravel()
    rows = np.concatenate([rows, np.full(-rows.size % 20, np.nan)]).astype(">f4")  # records
    head = ("$ROAD_CRG\nreference_line_start_u = 730.0\n"
            f"reference_line_end_u = {730.0 + u[-1]}\nreference_line_increment = 0.05\n"
            "long_section_v_right = -1.0\nlong_section_v_left = 1.0\n"
            "long_section_v_increment = 0.5\n$\n$KD_DEFINITION\n#:KRBI\n"
            "D:reference line phi,rad\n" +
            "".join(f"D:long section {k},m\n" for k in range(1, 6)) + "$\n$$$$$$$$\n")  # fmt: skip
    path = tmp_path / f"scan_{elevation}.crg"
    path.write_bytes(head.encode() + rows.tobytes())
    return path


def test_scanned_road_of_surveyed_elevations_does_not_launch_the_car(tmp_path):
    """A damped, unilateral-tyre car at 10 m/s over a scan 2.1 m above its datum: with the
    default datum its peak heave stays within the road's own 10 cm range (it reached 12 m
    when the heights were driven as deviations from a road of height 0)."""
    road = damperx.ProfileRoad.from_crg(_scan(tmp_path, 2.1), track=1.5)
    span = max(np.ptp(road.left), np.ptp(road.right))
    assert 0.08 < span <= 0.1
    run = damperx.simulate(DAMPED, damperx.Passive(), road, 10.0, 7.5)
    heave = run.states[:, 0]
    assert np.abs(heave).max() < span and np.ptp(heave) < span, (np.abs(heave).max(), span)
    total = np.asarray(DAMPED.static_wheel_load) + run.tyre_load
    assert total.min() > 0.0  # the wheels never left the road


def test_start_datum_metrics_do_not_depend_on_a_constant_shift(tmp_path):
    """The metrics of a profile under datum='start' equal those of the same profile shifted by
    a constant (per track, too), to the rounding of the shifted heights: arrays shifted by
    2.1 m, by (-7.5, 40) m and by 1000 m (float64: 1e-13 m of rounding at 1000 m), and the
    scan written at 2.1 m against the same scan at 0 m (its float32 heights round to 1.2e-7 m
    at 2.1 m)."""
    base = damperx.ProfileRoad.from_crg(_scan(tmp_path, 0.0), track=1.5)
    kw = dict(speed=10.0, duration=6.0, progress=False)
    want = damperx.batch(DAMPED, damperx.LMFC(), base, 1, **kw).metrics
    cols = [c for c in want.columns if want[c].dtype.kind == "f"]
    for (dl, dr), rtol in (((2.1, 2.1), 1e-9), ((-7.5, 40.0), 1e-8), ((1e3, 1e3), 1e-6)):
        shifted = damperx.ProfileRoad(base.x, base.left + dl, base.right + dr)
        got = damperx.batch(DAMPED, damperx.LMFC(), shifted, 1, **kw).metrics
        np.testing.assert_allclose(got[cols].to_numpy(), want[cols].to_numpy(), rtol=rtol,
                                   atol=1e-12, err_msg=f"shift {dl}, {dr}")  # fmt: skip
    scan = damperx.ProfileRoad.from_crg(_scan(tmp_path, 2.1), track=1.5)
    got = damperx.batch(DAMPED, damperx.LMFC(), scan, 1, **kw).metrics
    np.testing.assert_allclose(got[cols].to_numpy(), want[cols].to_numpy(), rtol=1e-3, atol=1e-9)
    assert math.isfinite(float(got["heave_rms"].iloc[0]))


def test_resample_keeps_the_datum_and_averages_the_held_ends():
    """resample's end windows average the held heights (closed form for a linear profile:
    the window over the last point holds half the line and half its end height)."""
    x = np.arange(0.0, 10.0 + 1e-9, 0.1)
    road = damperx.ProfileRoad(x, 0.01 * x, 0.02 * x, datum="start", outside="hold")
    r = road.resample(0.5)
    assert r.datum == "start" and r.outside == "hold"
    last = (0.01 * (10.0**2 - 9.75**2) / 2 + 0.25 * 0.1) / 0.5
    assert r.left[-1] == pytest.approx(last, abs=1e-15)
    assert r.left[0] == pytest.approx(0.01 * 0.25**2 / 2 / 0.5, abs=1e-17)


def test_a_study_profile_takes_the_datum(tmp_path):
    """A study's profile road takes datum= as ProfileRoad does: its rows equal damperx.batch
    on ProfileRoad(x, left, right, datum="mean") of the same CSV exactly (workers receive the
    referenced heights bit for bit), and the datum is a result column."""
    x = np.linspace(0.0, 60.0, 601)
    left = 2.0 + 0.02 * np.sin(2 * np.pi * x / 15.0)
    right = 2.1 + 0.02 * np.cos(2 * np.pi * x / 9.0)
    np.savetxt(tmp_path / "road.csv", np.c_[x, left, right], delimiter=",",
               header="x,left,right", comments="")  # fmt: skip
    config = {"vehicle": {"csf": 1500.0, "csr": 1500.0}, "controller": {"type": "pd"},
              "road": {"type": "profile", "file": str(tmp_path / "road.csv"), "datum": "mean"},
              "run": {"n_roads": 1, "duration": 2.0, "speed": 20.0}}  # fmt: skip
    res = damperx.sweep(config, progress=False)
    road = damperx.ProfileRoad(x, left, right, datum="mean")
    b = damperx.batch(damperx.Vehicle(csf=1500.0, csr=1500.0), damperx.PD(), road, 1,
                      speed=20.0, duration=2.0, progress=False)  # fmt: skip
    assert res.rows["seat_aw"].iloc[0] == b.metrics["seat_aw"].iloc[0]
    assert res.rows["heave_rms"].iloc[0] == b.metrics["heave_rms"].iloc[0]
    assert set(res.rows["profile_datum"]) == {"mean"}
