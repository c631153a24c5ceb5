"""ISO 8608 random roads as the car sees them in a batch (issue 3): statistics, not self-checks.

The road under each corner is recorded (``record=["road"]``) and compared with the model of
MODEL.md, computed here independently:

- the displacement PSD ``Gd(n) = Gd(n0) (n/n0)^-2``, ``n0 = 0.1`` cycle/m, with the class
  geometric means ``Gd(n0) = 16e-6 * 4**k`` m^3 for classes A..H (k = 0..7), band
  [0.011, 2.83] cycle/m;
- what the car sees: the road's grid spacing is ``dx = 1000 / 23040`` m for a 1 km road (23040
  the smallest 2^a 3^b 5^c at or above ``1000 * 8 * n_max``, written out here), whatever the
  speed and step, and the car samples the linear interpolant every ``v dt = 0.02`` m, at
  positions that sweep every phase of the grid. The phase-averaged PSD of a linear
  interpolant is the grid's times ``sinc^4(n dx)`` (the triangle kernel's amplitude response
  is ``sinc^2``);
- the Welch estimator's own expectation: the model PSD convolved with the Hann window's
  spectral kernel (so the leakage bias of the steep n^-2 spectrum at low n is accounted for,
  not hidden in the tolerance);
- the two-track coherence of an isotropic surface for w = 2, ``rho(n) = z K1(z)``,
  ``z = 2 pi n B`` (Kamash & Robson 1978), B the track width.

Tolerances are statistical: each band ratio is averaged over the roads and must be within four
standard errors (estimated from the road-to-road spread) plus 1 % of its expectation; the
standard errors themselves are checked to be small, so the test stays sharp.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import tyre_pulls
from scipy import signal, special

import damperx

V = 20.0  # m/s
DT = 1e-3  # s
DX_GRID = 1000.0 / 23040  # m, the grid of a 1 km road with n_max = 2.83 (see module doc)
STEP = V * DT  # m between recorded samples
FS = 1.0 / STEP  # samples per metre
WARMUP = 1.0  # s, default for random roads (a start from rest fades the road in inside it)
SKIP = round(WARMUP / DT)
N_MIN, N_MAX, N0 = 0.011, 2.83, 0.1
NPERSEG = 4096  # 82 m segments: 0.0122 cycle/m resolution
BAND_EDGES = np.array([0.05, 0.08, 0.125, 0.2, 0.32, 0.5, 0.8, 1.25, 2.0])
CAR = damperx.Vehicle()
# The car only carries the road recorder; on 16 s of class C its undamped linear tyre pulls,
# which damperx rightly warns about and which these road tests do not concern.
pytestmark = tyre_pulls


def gd_n0(road_class: str) -> float:
    """Class geometric mean Gd(n0), m^3: A 16e-6, x4 per class (MODEL.md; ISO 8608 Table)."""
    return 16e-6 * 4.0 ** "ABCDEFGH".index(road_class)


def cell_mean_psd(nu: np.ndarray, width: float, road_class: str, w: float = 2.0) -> np.ndarray:
    """Mean of the one-sided model Gd over cells [nu - width/2, nu + width/2] cut to the band."""
    lo = np.clip(np.abs(nu) - width / 2, N_MIN, N_MAX)
    hi = np.clip(np.abs(nu) + width / 2, N_MIN, N_MAX)
    c = gd_n0(road_class) * N0**w
    if w == 1.0:
        integral = c * np.log(hi / lo)
    else:
        integral = c * (hi ** (1 - w) - lo ** (1 - w)) / (1 - w)
    return integral / width


def seen_by_car(n: np.ndarray) -> np.ndarray:
    """Power response of the linear interpolant sampled at every phase of the grid."""
    return np.sinc(n * DX_GRID) ** 4


def test_grid_is_the_roads_own():
    # compares with: the spacing written out in the module doc, for any speed (it no longer
    # follows v dt)
    assert damperx.ISO8608Road().grid_dx == pytest.approx(DX_GRID, rel=1e-15)
    assert damperx.ISO8608Road(length=2000.0).grid_dx <= 1 / (8 * N_MAX)


def expected_welch(road_class: str, factor=None) -> tuple[np.ndarray, np.ndarray]:
    """E[welch(...)] of the recorded road: the model PSD (times the interpolation response, and
    times ``factor(n)`` if given, e.g. the coherency for a cross-spectrum) circularly convolved
    with |W(f)|^2 of the periodic Hann window, normalised as scipy's 'density' scaling
    (E[P1(f)] = 1/(fs sum w^2) * integral S1(|nu|) |W(f - nu)|^2 dnu)."""
    over = 16
    m = NPERSEG * over
    width = FS / m
    nu = np.fft.fftfreq(m, d=1.0 / FS)  # fine frequency grid over one period, both signs
    s1 = cell_mean_psd(nu, width, road_class) * seen_by_car(np.abs(nu))
    if factor is not None:
        s1 = s1 * factor(np.abs(nu))
    win = signal.get_window("hann", NPERSEG)
    kernel = np.abs(np.fft.fft(win, m)) ** 2
    conv = np.real(np.fft.ifft(np.fft.fft(s1) * np.fft.fft(kernel))) * width
    e = conv / (FS * np.sum(win**2))
    f = np.arange(NPERSEG // 2 + 1) * FS / NPERSEG
    return f, e[::over][: NPERSEG // 2 + 1]


def isotropic_rho(n: np.ndarray, track: float) -> np.ndarray:
    """Coherency of two tracks ``track`` apart on an isotropic surface with w = 2: z K1(z)."""
    z = 2 * np.pi * np.maximum(n, 1e-12) * track
    return z * special.kv(1, z)


def record_roads(n_roads: int, seed: int, chunk: int = 40, **road_kw) -> np.ndarray:
    """Recorded road heights (n_roads, n_samples, 4) after the warm-up, in chunks of roads
    (first_road offsets, so the result is one seeded sequence) to bound memory."""
    road = damperx.ISO8608Road(**road_kw)
    out = []
    for first in range(0, n_roads, chunk):
        b = damperx.batch(
            CAR,
            damperx.LMFC(),
            road,
            n_roads=min(chunk, n_roads - first),
            seed=seed,
            speed=V,
            duration=16.0,
            dt=DT,
            warmup=WARMUP,
            progress=False,
            record=["road"],
            first_road=first,
        )
        out.append(np.array(b.traces["road"][:, SKIP:, :]))
    return np.concatenate(out)


def band_ratios(p: np.ndarray, f: np.ndarray, e: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per band: mean over roads of sum(P)/sum(E) and its standard error."""
    means, ses = [], []
    for lo, hi in zip(BAND_EDGES[:-1], BAND_EDGES[1:]):
        sel = (f >= lo) & (f < hi)
        r = p[:, sel].sum(axis=1) / e[sel].sum()
        means.append(r.mean())
        ses.append(r.std(ddof=1) / np.sqrt(r.size))
    return np.array(means), np.array(ses)


def check_band_ratios(means, ses, target=1.0, max_se=0.05):
    assert (ses < max_se * target).all(), f"too few roads for a sharp test: SE {ses}"
    err = np.abs(means - target)
    tol = 4 * ses + 0.01 * target
    assert (err <= tol).all(), f"band ratios {means} vs {target} (tolerance {tol})"


@pytest.fixture(scope="module")
def class_c():
    # 160 roads x 16 s (320 m each after the warm-up): ~7 Welch segments per road
    return record_roads(160, seed=2024, road_class="C")


def test_fixture_geometry(class_c):
    # the front wheels are at x = v t: 20 m/s, 1 ms -> 0.02 m per sample; 16 s measured
    assert class_c.shape == (160, round(16.0 / DT) + 1, 4)
    assert np.isfinite(class_c).all()


def test_psd_matches_iso8608_class_c(class_c):
    # compares with: Gd(n) of class C (256e-6 m^3 at 0.1 cycle/m, n^-2) as seen through the
    # interpolation, windowed like the estimator, over 0.05 .. 2 cycle/m in 8 bands
    f, e = expected_welch("C")
    for track in (0, 1):  # front left, front right
        _, p = signal.welch(class_c[:, :, track], fs=FS, nperseg=NPERSEG, axis=-1)
        means, ses = band_ratios(p, f, e)
        check_band_ratios(means, ses)
    # the class upper bound (2x the geometric mean, a common error) would be far outside
    assert abs(means.mean() - 2.0) > 0.5


def test_psd_slope_is_waviness_2(class_c):
    # compares with: w = 2: a least-squares fit of log P against log n over 0.1 .. 1 cycle/m
    # (expected-Welch-corrected) gives slope -2
    f, e = expected_welch("C")
    _, p = signal.welch(class_c[:, :, 0], fs=FS, nperseg=NPERSEG, axis=-1)
    sel = (f >= 0.1) & (f <= 1.0)
    model = gd_n0("C") * (f[sel] / N0) ** -2.0
    corrected = p.mean(axis=0)[sel] * model / e[sel]  # remove window + interpolation effects
    slope = np.polyfit(np.log(f[sel]), np.log(corrected), 1)[0]
    assert abs(slope + 2.0) < 0.05, slope


def test_class_d_is_four_times_class_c(class_c):
    # compares with: the class table (each class 4x the previous): an independent set of
    # class D roads (other seed) has 4x the class C band power
    d = record_roads(80, seed=99, road_class="D")
    f, e = expected_welch("C")
    _, p = signal.welch(d[:, :, 0], fs=FS, nperseg=NPERSEG, axis=-1)
    means, ses = band_ratios(p, f, e)
    check_band_ratios(means, ses, target=4.0, max_se=0.07)
    # and with the same seed, road i of class D is road i of class C scaled by 2 exactly
    # (sqrt of the PSD ratio): the generator's random stream does not depend on the class
    c_same = record_roads(2, seed=2024, road_class="C")
    d_same = record_roads(2, seed=2024, road_class="D")
    np.testing.assert_allclose(d_same, 2.0 * c_same, rtol=1e-12, atol=1e-15)
    np.testing.assert_array_equal(c_same, class_c[:2])


def road_spectra(x: np.ndarray, y: np.ndarray):
    """Per-road Welch auto- and cross-spectra of two tracks (n_roads, n_freq)."""
    f, pxy = signal.csd(x, y, fs=FS, nperseg=NPERSEG, axis=-1)
    _, pxx = signal.welch(x, fs=FS, nperseg=NPERSEG, axis=-1)
    _, pyy = signal.welch(y, fs=FS, nperseg=NPERSEG, axis=-1)
    return f, pxy, pxx, pyy


def pooled_coherency(x: np.ndarray, y: np.ndarray):
    """Cross-spectrum pooled over roads: real coherency and magnitude-squared coherence."""
    f, pxy, pxx, pyy = road_spectra(x, y)
    sxy, sxx, syy = pxy.mean(axis=0), pxx.mean(axis=0), pyy.mean(axis=0)
    return f, np.real(sxy) / np.sqrt(sxx * syy), np.abs(sxy) ** 2 / (sxx * syy)


def band_coherency(x: np.ndarray, y: np.ndarray, groups: int = 8):
    """Band means of the pooled real coherency and their standard errors, the latter from the
    spread between ``groups`` disjoint sets of roads (each pooled on its own)."""
    f, pxy, pxx, pyy = road_spectra(x, y)

    def bands(sl):
        sxy, sxx, syy = pxy[sl].mean(0), pxx[sl].mean(0), pyy[sl].mean(0)
        c = np.real(sxy) / np.sqrt(sxx * syy)
        return np.array(
            [c[(f >= lo) & (f < hi)].mean() for lo, hi in zip(BAND_EDGES[:-1], BAND_EDGES[1:])]
        )

    n = x.shape[0]
    parts = np.array([bands(slice(g * n // groups, (g + 1) * n // groups)) for g in range(groups)])
    return bands(slice(None)), parts.std(axis=0, ddof=1) / np.sqrt(groups)


def test_isotropic_coherence(class_c):
    # compares with: rho(n) = z K1(z), z = 2 pi n B, B = the car's track (1.59 m), the
    # two-track coherency of an isotropic surface with w = 2 (scipy.special.kv for K1).
    # The estimator averages over the Hann kernel (+-2 bins, 0.024 cycle/m), weighted by the
    # steep n^-2 PSD, which lifts the estimate where rho falls fast (+0.02 at 0.05 cycle/m):
    # the expectation is E[Sxy] / E[Sxx] with both convolved with the kernel. Band means
    # (8 bands over 0.05 .. 2 cycle/m) must be within 4 standard errors + 0.01 of it, the
    # standard errors (from 8 groups of 20 roads) below 0.03.
    x, y = class_c[:, :, 0], class_c[:, :, 1]
    got, se = band_coherency(x, y)
    f, sxx = expected_welch("C")
    _, sxy = expected_welch("C", lambda n: isotropic_rho(n, CAR.track))
    want = []
    for lo, hi in zip(BAND_EDGES[:-1], BAND_EDGES[1:]):
        sel = (f >= lo) & (f < hi)
        want.append(np.mean(sxy[sel] / sxx[sel]))
        # the smoothing correction is small: the plain formula is within 0.03 of it
        assert np.max(np.abs(sxy[sel] / sxx[sel] - isotropic_rho(f[sel], CAR.track))) < 0.03
    want = np.array(want)
    assert (se < 0.03).all(), se
    assert (np.abs(got - want) <= 4 * se + 0.01).all(), (got, want, se)
    # at long wavelengths the tracks are strongly correlated, at short ones hardly at all
    f, coh_re, coh_sq = pooled_coherency(x, y)
    assert coh_re[np.argmin(np.abs(f - 0.05))] > 0.7
    assert np.mean(coh_sq[(f > 0.5) & (f < 2.0)]) < 0.01


def test_independent_tracks_are_incoherent():
    # compares with: 0 (independent tracks); the pooled estimate over 40 roads x 7 segments
    # has a standard deviation of about 1/sqrt(280) ~ 0.06 per bin, averaged here over bands
    r = record_roads(40, seed=5, road_class="C", coherence="independent")
    f, coh_re, coh_sq = pooled_coherency(r[:, :, 0], r[:, :, 1])
    for lo, hi in zip(BAND_EDGES[:-1], BAND_EDGES[1:]):
        sel = (f >= lo) & (f < hi)
        assert abs(np.mean(coh_re[sel])) < 0.1, (lo, np.mean(coh_re[sel]))
    sel = (f >= 0.05) & (f <= 2.0)
    assert np.mean(coh_sq[sel]) < 0.02
    # isotropic at the same seed would be strongly coherent at 0.05 cycle/m: not so here
    assert abs(coh_re[np.argmin(np.abs(f - 0.05))]) < 0.3


def test_identical_tracks():
    # compares with: left == right exactly, and both with the class C PSD
    r = record_roads(40, seed=6, road_class="C", coherence="identical")
    np.testing.assert_array_equal(r[:, :, 0], r[:, :, 1])
    np.testing.assert_array_equal(r[:, :, 2], r[:, :, 3])
    f, e = expected_welch("C")
    _, p = signal.welch(r[:, :, 0], fs=FS, nperseg=NPERSEG, axis=-1)
    means, ses = band_ratios(p, f, e)
    check_band_ratios(means, ses, max_se=0.08)


def test_rear_wheels_see_front_track_delayed(class_c):
    # compares with: the front track L/v earlier: L = 3.1 m, v = 20 m/s -> 155 samples exactly
    lag = round(CAR.wheelbase / STEP)
    assert abs(lag * STEP - CAR.wheelbase) < 1e-12
    front, rear = class_c[:, :-lag, :2], class_c[:, lag:, 2:]
    scale = np.max(np.abs(front))
    np.testing.assert_allclose(rear, front, rtol=0, atol=1e-12 * scale)


@pytest.mark.filterwarnings("ignore::damperx.NonStationaryWarning")
def test_fade_in_and_same_seed_same_road():
    # started from rest, the road fades in over the first half of the warm-up: at t = 0 every
    # corner is at 0 and the front corners' heights grow smoothly; the same seed gives the
    # same road bit for bit (the undamped Passive car's warning is not the subject here)
    kw = dict(speed=V, duration=1.0, dt=DT, progress=False, record=["road"], n_roads=3, seed=8,
              start="rest")
    a = damperx.batch(CAR, damperx.Passive(), damperx.ISO8608Road(), **kw)
    b = damperx.batch(CAR, damperx.LMFC(), damperx.ISO8608Road(), threads=1, lanes=1, **kw)
    np.testing.assert_array_equal(a.traces["road"], b.traces["road"])
    r = a.traces["road"]
    # (the grid is faded, the car sees its interpolant: x = 0 is a grid point, faded to 0)
    assert np.abs(r[:, 0, :]).max() < 1e-6
    fade = round(0.5 * WARMUP / DT)  # first half of the warm-up: x = 0 .. 10 m
    # inside the fade the envelope rises: the first 10 % of it is tiny compared with the rest
    early = np.abs(r[:, 1 : fade // 10, :2]).max()
    later = np.abs(r[:, fade:, :2]).max()
    assert early < 0.05 * later
    # the rear axle starts at x = -L, before the fade: zero until the front has covered L
    lag = round(CAR.wheelbase / STEP)
    assert np.all(r[:, : lag - 1, 2:] == 0.0)
    c = damperx.batch(CAR, damperx.Passive(), damperx.ISO8608Road(), **dict(kw, seed=9))
    assert not np.array_equal(c.traces["road"], a.traces["road"])
