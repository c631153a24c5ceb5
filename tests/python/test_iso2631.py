"""ISO 2631-1 weightings, metrics and comfort labels (damperx.comfort, Run.comfort, batch columns).

Independent references, named at each test:
* the analog weighting H(s) = Hh Hl Ht Hs written out below with numpy from MODEL.md's formula
  and table (Wf's row from ISO 2631-1 Table A.2 / ISO 8041, which MODEL.md does not list);
* ISO 2631-1's tabulated weighting factors (Table 3: Wk 0.418 at 0.5 Hz, 0.482 at 1 Hz,
  1.054 at 6.3 Hz; Wd 1.011 at 1 Hz);
* closed forms for a steady sine of weighted amplitude Aw over whole periods: r.m.s.
  Aw/sqrt 2, integral of a^4 = 3/8 Aw^4 T (discrete sums over whole periods are exact too);
* the metric definitions of MODEL.md re-implemented with numpy (sliding-window r.m.s. by
  cumulative sums, max|a|/a_w on the weighted signal) applied to the weighted signal;
* the Annex C band rule (edges 0.315, 0.63, 1.0, 1.6, 2.5 m/s^2, closed below) and the
  labels written out here.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import damperx
from damperx import comfort as iso2631  # the module is damperx.comfort (formerly iso2631)

FS = 1000.0

# MODEL.md's table (f in Hz); Wf from ISO 2631-1 Table A.2 (f3 = inf: no zero in Ht).
PARAMS = {
    "Wk": dict(f1=0.4, f2=100.0, f3=12.5, f4=12.5, q4=0.63, step=(2.37, 0.91, 3.35, 0.91)),
    "Wd": dict(f1=0.4, f2=100.0, f3=2.0, f4=2.0, q4=0.63, step=None),
    "We": dict(f1=0.4, f2=100.0, f3=1.0, f4=1.0, q4=0.63, step=None),
    "Wf": dict(f1=0.08, f2=0.63, f3=math.inf, f4=0.25, q4=0.86, step=(0.0625, 0.80, 0.1, 0.80)),
}
LABELS = [
    "not uncomfortable",
    "a little uncomfortable",
    "fairly uncomfortable",
    "uncomfortable",
    "very uncomfortable",
    "extremely uncomfortable",
]
EDGES = [0.315, 0.63, 1.0, 1.6, 2.5]


def analog(name: str, f: np.ndarray) -> np.ndarray:
    """H(j 2 pi f) from MODEL.md: Hh * Hl * Ht * Hs, Q1 = Q2 = 1/sqrt(2)."""
    p = PARAMS[name]
    s = 2j * np.pi * np.asarray(f, dtype=float)
    w = lambda fk: 2 * np.pi * fk  # noqa: E731
    q = 1 / np.sqrt(2)
    w1, w2, w4 = w(p["f1"]), w(p["f2"]), w(p["f4"])
    hh = s**2 / (s**2 + w1 * s / q + w1**2)
    hl = w2**2 / (s**2 + w2 * s / q + w2**2)
    zero = 0.0 if math.isinf(p["f3"]) else 1 / w(p["f3"])
    ht = (1 + s * zero) / (1 + s / (p["q4"] * w4) + s**2 / w4**2)
    hs = 1.0
    if p["step"] is not None:
        f5, q5, f6, q6 = p["step"]
        w5, w6 = w(f5), w(f6)
        num = 1 + s / (q5 * w5) + s**2 / w5**2
        hs = num / (1 + s / (q6 * w6) + s**2 / w6**2) * (w5 / w6) ** 2
    return hh * hl * ht * hs


def sine(amp: float, f: float, seconds: float, fs: float = FS) -> np.ndarray:
    t = np.arange(int(round(seconds * fs))) / fs
    return amp * np.sin(2 * np.pi * f * t)


def check_param(exc_info, name: str) -> None:
    err = exc_info.value
    assert isinstance(err, damperx.ParameterError) and isinstance(err, ValueError)
    assert err.parameter == name, (err.parameter, str(err))


# ---------------------------------------------------------------------------------------------
# Analog weightings


@pytest.mark.parametrize("name", ["Wk", "Wd", "We"])
def test_weighting_matches_model_formula(name):
    # Reference: MODEL.md's H(s) evaluated with numpy, 0.5-80 Hz (complex, so phase too).
    f = np.geomspace(0.5, 80.0, 200)
    got = iso2631.weighting(name, f)
    assert got.dtype == np.complex128 and got.shape == f.shape
    np.testing.assert_allclose(got, analog(name, f), rtol=1e-12)


def test_wf_matches_iso_formula():
    # Reference: the same formula with ISO 2631-1's Wf parameters, over its band 0.02-2 Hz.
    f = np.geomspace(0.02, 2.0, 100)
    np.testing.assert_allclose(iso2631.weighting("Wf", f), analog("Wf", f), rtol=1e-12)


@pytest.mark.parametrize(
    "name, f, table",
    [("Wk", 0.5, 0.418), ("Wk", 1.0, 0.482), ("Wk", 6.3, 1.054), ("Wd", 1.0, 1.011)],
)
def test_weighting_iso_table_values(name, f, table):
    # Reference: ISO 2631-1 Table 3 (factors given to three decimals, so half a unit of the
    # last digit is the tolerance).
    assert abs(abs(iso2631.weighting(name, f)) - table) <= 0.0005 + 1e-12


def test_weighting_shapes_and_case():
    assert iso2631.weighting("wk", 1.0).shape == ()
    grid = np.ones((2, 3))
    assert iso2631.weighting(" WK ", grid).shape == (2, 3)
    assert iso2631.weighting("Wk", 1.0) == iso2631.weighting("wk", [1.0])[0]


# ---------------------------------------------------------------------------------------------
# Digital filter on sines


@pytest.mark.parametrize("name", ["Wk", "Wd", "We"])
@pytest.mark.parametrize("f", [1.0, 4.0, 6.3, 16.0, 50.0])
def test_apply_sine_gain(name, f):
    # Reference: steady-state amplitude A |W(f)| of MODEL.md's analog H; the r.m.s. over whole
    # periods after 10 s (the slowest mode, 0.4 Hz with Q 0.71, has decayed by e^-17) is
    # A / sqrt(2) |W(f)|. Tolerance 5e-4: the filter's documented worst error at 1 kHz is
    # 0.03 % (Wk 0.019 %, We 0.029 %).
    amp = 1.7
    x = sine(amp, f, 20.0)
    y = iso2631.apply(x, FS, name)
    assert y.shape == x.shape
    tail = y[10000:]  # 10 s, a whole number of periods for every f above
    want = amp / np.sqrt(2) * abs(analog(name, f))
    assert abs(np.sqrt(np.mean(tail**2)) / want - 1) < 5e-4


def _tail_difference(x_short, x_long, fs, weighting="Wk"):
    """Metrics of two records that agree on their common start: the long one's extra samples
    contribute exactly the difference of the additive sums (the filter is causal)."""
    m1 = iso2631.metrics(x_short, fs, weighting)
    m2 = iso2631.metrics(x_long, fs, weighting)
    n1, n2 = len(x_short), len(x_long)
    return m1, m2, n2 - n1


@pytest.mark.parametrize("f", [2.0, 6.3, 20.0])
def test_metrics_aw_vdv_msdv_of_sine_closed_forms(f):
    # Reference: for a steady sine of weighted amplitude Aw = A |Wk(f)| over T2 = n dt whole
    # periods: sum a^2 dt = Aw^2 T2 / 2 and sum a^4 dt = 3/8 Aw^4 T2. The records differ only
    # after t = 10 s (filter transient gone), so the differences of the additive sums of the
    # two metrics dicts must equal these closed forms. VDV is (sum a^4 dt)^(1/4), NOT divided
    # by T: the long record's VDV must grow as T^(1/4).
    amp, dt = 0.8, 1 / FS
    short, long = sine(amp, f, 10.0), sine(amp, f, 30.0)
    m1, m2, n_tail = _tail_difference(short, long, FS)
    t2 = n_tail * dt
    aw = amp * abs(analog("Wk", f))
    sum2 = m2["a_w"] ** 2 * len(long) - m1["a_w"] ** 2 * len(short)
    assert abs(sum2 / (n_tail * aw**2 / 2) - 1) < 1e-3  # 2 x the 5e-4 amplitude tolerance
    vdv4 = m2["vdv"] ** 4 - m1["vdv"] ** 4
    assert abs(vdv4 / (3 / 8 * aw**4 * t2) - 1) < 2e-3  # 4 x
    # Steady-state VDV of the long record against (3/8 Aw^4 T)^(1/4) for its own length:
    # the 10 s transient's share is below 0.05 % (measured), 0.5 % allowed; an implementation
    # that divides by T would be off by a factor T^(1/4) = 2.3.
    assert abs(m2["vdv"] / (3 / 8 * aw**4 * len(long) * dt) ** 0.25 - 1) < 5e-3
    assert m2["duration"] == pytest.approx(30.0)


@pytest.mark.parametrize("fs", [10.0, 100.0])
@pytest.mark.parametrize("f", [0.1, 0.2, 0.5])
def test_msdv_of_sine_closed_form(f, fs):
    # Reference: MSDV^2 = sum a^2 dt; for a steady Wf-weighted sine over T2 whole periods it
    # grows by (A |Wf(f)|)^2 T2 / 2. Wf's slowest modes (0.08 Hz high-pass, 0.1 Hz step, Q
    # 0.7-0.8) decay with ~3 s time constants, so the records differ only after 60 s. The
    # filter's documented error is 0.09 % at dt = 0.1 s, far less at 0.01 s: 2e-3 on the square.
    amp = 1.3
    short, long = sine(amp, f, 60.0, fs), sine(amp, f, 160.0, fs)
    m1, m2, n_tail = _tail_difference(short, long, fs, "Wf")
    awf = amp * abs(analog("Wf", f))
    grow = m2["msdv"] ** 2 - m1["msdv"] ** 2
    assert abs(grow / (awf**2 * n_tail / fs / 2) - 1) < 2e-3


def _running_rms_max(y: np.ndarray, n: int) -> float:
    c = np.concatenate([[0.0], np.cumsum(y * y)])
    return float(np.sqrt(np.max(c[n:] - c[:-n]) / n))


def test_mtvv_of_sine_with_burst():
    # Reference: a 20 s sine with a 1 s burst of 3x the amplitude, aligned to whole periods.
    # Closed form: the 1 s running r.m.s. peaks at 3 A |Wk(f)| / sqrt 2 when the window covers
    # the burst. The filter's response needs ~0.1 s to follow each amplitude step (step
    # section at 3.35 Hz, Q 0.91), which lowers the window's mean square by about 1 %; hence
    # 1.5 %. Exactly: numpy's sliding window (cumulative sums, N = 1000 samples) on the
    # weighted signal.
    f, amp = 8.0, 0.5
    t = np.arange(int(20 * FS)) / FS
    x = np.where((t >= 10.0) & (t < 11.0), 3.0, 1.0) * amp * np.sin(2 * np.pi * f * t)
    m = iso2631.metrics(x, FS)
    want = 3 * amp * abs(analog("Wk", f)) / np.sqrt(2)
    assert abs(m["mtvv"] / want - 1) < 0.015
    y = iso2631.apply(x, FS)
    assert m["mtvv"] == pytest.approx(_running_rms_max(y, 1000), rel=1e-12)
    # MTVV exceeds a_w here (the burst), and for a record shorter than the 1 s window it is
    # defined as a_w.
    assert m["mtvv"] > 1.5 * m["a_w"]
    short = iso2631.metrics(x[:500], FS)
    assert short["mtvv"] == short["a_w"]


def test_crest_factor_is_of_the_weighted_signal():
    # Reference: MODEL.md's crest factor max|a_w| / a_w with a_w the *weighted* signal,
    # computed by numpy on iso2631.apply's output. A one-sample spike has most of its energy
    # above the Wk band, so the unweighted crest factor is much larger: the test fails for an
    # implementation using the raw signal.
    x = sine(1.0, 4.0, 20.0)
    x[12345] += 40.0
    m = iso2631.metrics(x, FS)
    y = iso2631.apply(x, FS)
    assert m["peak"] == pytest.approx(np.max(np.abs(y)), rel=1e-15)
    assert m["a_w"] == pytest.approx(np.sqrt(np.mean(y**2)), rel=1e-12)
    assert m["crest_factor"] == pytest.approx(np.max(np.abs(y)) / np.sqrt(np.mean(y**2)), rel=1e-12)
    raw = np.max(np.abs(x)) / np.sqrt(np.mean(x**2))
    assert raw > 2 * m["crest_factor"]
    # Without the spike, the steady tail has the sine's crest factor sqrt 2 (closed form).
    clean = iso2631.apply(sine(1.0, 4.0, 20.0), FS)[10000:]
    assert np.max(np.abs(clean)) / np.sqrt(np.mean(clean**2)) == pytest.approx(np.sqrt(2), rel=1e-4)


# ---------------------------------------------------------------------------------------------
# Streamed (batch, Run.comfort) against offline


def _seat(body_accel: np.ndarray, seat) -> np.ndarray:
    # MODEL.md: a point x ahead of and y to the left of the CG moves by z - x theta + y phi.
    return body_accel[..., 0] - seat[0] * body_accel[..., 1] + seat[1] * body_accel[..., 2]


def _iso_batch(start=None):
    seat = (0.55, -0.3)
    return damperx.batch(
        damperx.Vehicle(csf=1500.0, csr=1500.0, ct=100.0),
        damperx.PD(20.0, 5.0),
        damperx.ISO8608Road("C"),
        n_roads=4,
        seed=11,
        duration=4.0,
        warmup=0.75,
        seat=seat,
        record=["seat_accel", "body_accel"],
        start=start,
        progress=False,
    ), seat


@pytest.fixture(scope="module")
def iso_batch():
    return _iso_batch()


@pytest.fixture(scope="module")
def iso_batch_rest():
    # from rest, where the streamed filters start as iso2631.apply's do (started stationary
    # they start in their stationary state: tests/python/test_warmup.py)
    return _iso_batch("rest")


@pytest.mark.filterwarnings("ignore::damperx.NonStationaryWarning")  # arithmetic is tested
def test_batch_streamed_equals_offline_after_warmup(iso_batch_rest):
    # Reference: iso2631.apply on the recorded traces from t = 0 (where the streamed filters
    # start too), then MODEL.md's definitions with numpy on the samples from the warm-up on.
    b, seat = iso_batch_rest
    k0 = int(round(0.75 / b.meta["dt"]))
    fs = 1 / b.meta["dt"]
    for i in range(b.n_roads):
        row = b.metrics.loc[i]
        acc = b.traces["body_accel"][i]
        s = b.traces["seat_accel"][i, :, 0]
        np.testing.assert_allclose(s, _seat(acc, seat), rtol=1e-13, atol=1e-15)
        y = iso2631.apply(s, fs, "Wk")[k0:]
        aw = np.sqrt(np.mean(y**2))
        assert row["seat_aw"] == pytest.approx(aw, rel=1e-12)
        assert row["seat_vdv"] == pytest.approx(np.sum(y**4 / fs) ** 0.25, rel=1e-12)
        assert row["seat_mtvv"] == pytest.approx(_running_rms_max(y, 1000), rel=1e-12)
        assert row["seat_peak"] == pytest.approx(np.max(np.abs(y)), rel=1e-15)
        assert row["seat_crest_factor"] == pytest.approx(np.max(np.abs(y)) / aw, rel=1e-12)
        yf = iso2631.apply(s, fs, "Wf")[k0:]
        assert row["msdv"] == pytest.approx(np.sqrt(np.sum(yf**2) / fs), rel=1e-12)
        pw = iso2631.apply(acc[:, 1], fs, "We")[k0:]
        rw = iso2631.apply(acc[:, 2], fs, "We")[k0:]
        assert row["pitch_aw"] == pytest.approx(np.sqrt(np.mean(pw**2)), rel=1e-12)
        assert row["roll_aw"] == pytest.approx(np.sqrt(np.mean(rw**2)), rel=1e-12)
        # a_v with MODEL.md's k factors (0.4 pitch, 0.63 roll), written out here.
        z, p, r = row["seat_aw"], row["pitch_aw"], row["roll_aw"]
        av = math.sqrt(z**2 + (0.4 * p) ** 2 + (0.63 * r) ** 2)
        assert row["vibration_total"] == pytest.approx(av, rel=1e-14)
        assert iso2631.vibration_total(z, p, r) == pytest.approx(av, rel=1e-14)
        band = sum(av >= e for e in EDGES)
        assert row["comfort"] == LABELS[band]


def test_replayed_run_comfort_equals_batch_row_exactly(iso_batch):
    # Same Rust code path (LaneMetrics fed the replayed body accelerations): bit-identical.
    b, seat = iso_batch
    for i in (0, 3):
        run = b.replay(i)
        got = run.comfort(seat=seat)  # warm-up from run.meta, the batch's
        row = b.metrics.loc[i]
        for key in ["seat_aw", "seat_vdv", "seat_mtvv", "seat_crest_factor", "seat_peak",
                    "pitch_aw", "roll_aw", "vibration_total", "msdv", "comfort_level"]:
            assert got[key] == row[key], key
        assert got["comfort"] == row["comfort"]
        # An explicit warm-up of 0 includes the start: a different (larger-sample) answer.
        assert run.comfort(seat=seat, warmup=0.0)["seat_aw"] != row["seat_aw"]


def test_batch_without_warmup_equals_iso2631_metrics():
    # Reference: iso2631.metrics on the recorded seat trace. With no warm-up the streamed and
    # offline paths see the same samples from the same filter start; the compensated-sum
    # accumulators make them agree to rounding (bit-identical except MSDV's plain sum).
    seat = (0.2, 0.37)
    road = damperx.SineRoad(amplitude=0.01, wavelength=8.0, phase_deg=90.0)
    b = damperx.batch(
        damperx.Vehicle(), damperx.LMFC(20, 5, -80, 80, -17.1), road, n_roads=1,
        duration=3.0, record=["seat_accel"], progress=False,
    )
    assert b.meta["warmup"] == 0.0
    s = b.traces["seat_accel"][0, :, 0]
    m = iso2631.metrics(s, 1 / b.meta["dt"])
    row = b.metrics.loc[0]
    assert row["seat_aw"] == pytest.approx(m["a_w"], rel=1e-14)
    assert row["seat_vdv"] == pytest.approx(m["vdv"], rel=1e-14)
    assert row["seat_mtvv"] == pytest.approx(m["mtvv"], rel=1e-14)
    assert row["seat_crest_factor"] == pytest.approx(m["crest_factor"], rel=1e-14)
    assert row["seat_peak"] == m["peak"]
    mf = iso2631.metrics(s, 1 / b.meta["dt"], "Wf")
    assert row["msdv"] == pytest.approx(mf["msdv"], rel=1e-12)
    # A simulate() run of the same case gives the same comfort through Run.comfort.
    run = damperx.simulate(damperx.Vehicle(), damperx.LMFC(20, 5, -80, 80, -17.1), road, 20.0, 3.0)
    c = run.comfort(seat=seat)
    assert c["seat_aw"] == pytest.approx(m["a_w"], rel=1e-12)
    assert c["vibration_total"] == pytest.approx(row["vibration_total"], rel=1e-12)


# ---------------------------------------------------------------------------------------------
# Comfort labels


def test_comfort_labels_at_band_edges():
    # Reference: the Annex C rule written out above (upper limit of each range is the edge).
    assert list(iso2631.LABELS) == LABELS
    assert iso2631.comfort_reaction(0.0) == LABELS[0]
    assert iso2631.comfort_reaction(100.0) == LABELS[-1]
    for i, e in enumerate(EDGES):
        assert iso2631.comfort_reaction(np.nextafter(e, 0.0)) == LABELS[i]
        assert iso2631.comfort_reaction(e) == LABELS[i + 1]
        assert iso2631.comfort_reaction(np.nextafter(e, 10.0)) == LABELS[i + 1]
    assert iso2631.BAND_EDGES == tuple(EDGES)


def test_vibration_total_k_factors():
    # Reference: MODEL.md, a_v = sqrt(sum k^2 a^2), k = 1 (z), 0.4 (pitch), 0.63 (roll).
    assert iso2631.vibration_total(3.0, 0.0, 0.0) == 3.0
    assert iso2631.vibration_total(0.0, 1.0, 0.0) == pytest.approx(0.4, rel=1e-15)
    assert iso2631.vibration_total(0.0, 0.0, 1.0) == pytest.approx(0.63, rel=1e-15)
    a = iso2631.vibration_total(np.array([0.3, 0.0]), 0.5, np.array([0.2, 1.0]))
    want = np.sqrt([0.09 + 0.04 + 0.63**2 * 0.04, 0.04 + 0.63**2])
    np.testing.assert_allclose(a, want, rtol=1e-15)


# ---------------------------------------------------------------------------------------------
# Bad input


@pytest.mark.parametrize(
    "call, name",
    [
        (lambda: iso2631.metrics([], FS), "signal"),
        (lambda: iso2631.apply(np.array([]), FS), "signal"),
        (lambda: iso2631.metrics([0.0, 1.0, math.nan, 2.0], FS), "signal"),
        (lambda: iso2631.apply([0.0, math.inf], FS, "Wd"), "signal"),
        (lambda: iso2631.metrics(np.zeros((3, 4)), FS), "signal"),
        (lambda: iso2631.metrics(["a", "b"], FS), "signal"),
        (lambda: iso2631.metrics(np.zeros(100), 200.0), "fs"),  # Wk needs >= 250 Hz
        (lambda: iso2631.apply(np.zeros(100), 249.0, "We"), "fs"),
        (lambda: iso2631.metrics(np.zeros(100), 1.0, "Wf"), "fs"),  # Wf needs >= 1.575 Hz
        (lambda: iso2631.metrics(np.zeros(100), 0.0), "fs"),
        (lambda: iso2631.metrics(np.zeros(100), -FS), "fs"),
        (lambda: iso2631.metrics(np.zeros(100), math.nan), "fs"),
        (lambda: iso2631.metrics(np.zeros(100), "1000"), "fs"),
        (lambda: iso2631.metrics(np.zeros(100), FS, "Wz"), "weighting"),
        (lambda: iso2631.metrics(np.zeros(100), FS, None), "weighting"),
        (lambda: iso2631.apply(np.zeros(100), FS, "W k"), "name"),
        (lambda: iso2631.weighting("Wx", 1.0), "name"),
        (lambda: iso2631.weighting("Wk", [1.0, math.nan]), "f"),
        (lambda: iso2631.weighting("Wk", "one"), "f"),
        (lambda: iso2631.comfort_reaction(-0.1), "a_v"),
        (lambda: iso2631.comfort_reaction(math.nan), "a_v"),
        (lambda: iso2631.comfort_reaction("0.5"), "a_v"),
        (lambda: iso2631.vibration_total(0.1, -1.0, 0.0), "a_w_pitch"),
        (lambda: iso2631.vibration_total(math.inf, 0.0, 0.0), "a_wz"),
        (lambda: iso2631.vibration_total(0.1, 0.0, [0.1, math.nan]), "a_w_roll"),
    ],
)
def test_bad_input(call, name):
    with pytest.raises(damperx.ParameterError) as exc:
        call()
    check_param(exc, name)


def test_minimum_sample_rate_is_accepted():
    # The documented limits themselves are accepted (2.5 f2: 250 Hz, 1.575 Hz).
    assert iso2631.metrics(np.zeros(10), 250.0)["a_w"] == 0.0
    assert iso2631.metrics(np.zeros(10), 1.575, "Wf")["a_w"] == 0.0


def test_run_comfort_bad_input():
    run = damperx.simulate(damperx.Vehicle(), damperx.PD(20, 5), damperx.FlatRoad(), 20.0, 0.1)
    for seat in [(0.1,), "driver", (0.1, math.nan), (0.1, "x")]:
        with pytest.raises(damperx.ParameterError) as exc:
            run.comfort(seat=seat)
        check_param(exc, "seat")
    for w in [-1.0, math.inf, "1"]:
        with pytest.raises(damperx.ParameterError) as exc:
            run.comfort(warmup=w)
        check_param(exc, "warmup")
    c = run.comfort()
    assert c["seat_aw"] == 0.0 and c["comfort"] == LABELS[0]
