"""A random road's spectral lines (ISO8608Road.lines): the normals behind them against scipy's
standard normal, the amplitudes against the ISO 8608 table, and the road a batch drives
against the lines summed here."""

import warnings

import numpy as np
import pytest
from scipy import stats

import damperx

#: ISO 8608 class C: Gd(n0) = 256e-6 m^3 at n0 = 0.1 cycle/m, waviness 2, band 0.011-2.83.
GD_C, N0 = 256e-6, 0.1


def _normals(seed: int, roads: int) -> np.ndarray:
    """The four standard normals of every in-band line of ``roads`` independent-track roads,
    ``(lines, 4)``: each amplitude divided by sqrt(Gd(n) / length), Gd written out from the
    ISO table (not the engine's)."""
    road = damperx.ISO8608Road("C", coherence="independent")
    out = []
    for r in range(roads):
        lines = road.lines(seed=seed, road=r)
        n = lines.wavenumber
        band = (n >= road.n_min) & (n <= road.n_max)
        scale = np.sqrt(GD_C * (n[band] / N0) ** -2.0 / road.length)
        zl, zr = lines.left[band] / scale, lines.right[band] / scale
        out.append(np.stack([zl.real, zl.imag, zr.real, zr.imag], axis=1))
        assert not lines.left[~band].any() and not lines.right[~band].any()
    return np.concatenate(out)


def test_line_normals_are_standard_normal_by_kolmogorov_smirnov() -> None:
    # compares with: scipy.stats.norm, by scipy's Kolmogorov-Smirnov test: each of the four
    # normals of a line apart (56,000 each) and all pooled (225,000; p = 0.43 today); at this
    # size a scale off by 2 % gives p ~ 1e-7, by 1 % p ~ 0.002. Also no correlation
    # between a line's four normals, nor between neighbouring lines (|r| < 5 / sqrt(N)).
    z = _normals(seed=11, roads=20)
    for j in range(4):
        assert stats.kstest(z[:, j], "norm").pvalue > 1e-3, j
    assert stats.kstest(z.ravel(), "norm").pvalue > 1e-3
    bound = 5.0 / np.sqrt(len(z))
    c = np.corrcoef(z.T)
    assert np.abs(c[np.triu_indices(4, 1)]).max() < bound, c
    lag = np.corrcoef(z[:-1, 0], z[1:, 0])[0, 1]
    assert abs(lag) < bound, lag
    # the tails, where a ziggurat's layers end: P(|x| > 3) and P(|x| > 3.6542) (its base
    # layer's edge), binomial standard errors, 5 of them
    x = np.abs(z.ravel())
    for edge in (3.0, 3.6541528853610088):
        p = 2 * stats.norm.sf(edge)
        assert abs(np.mean(x > edge) - p) < 5 * np.sqrt(p * (1 - p) / x.size), edge


def test_lines_are_the_road_a_batch_drives() -> None:
    # compares with: h(x) = Re sum_k Z_k exp(2 pi i n_k x) of the lines, summed here, at the
    # front wheels' positions x = v t of a recorded batch (front axle at x = 0 at t = 0); the
    # batch drives the grid's linear interpolant, 8 points per shortest wavelength, so the
    # two differ by the interpolation error (< 1 % of the road's rms, ~0.2 % here).
    road = damperx.ISO8608Road("C", track_width=1.5)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", damperx.ModelValidityWarning)
        b = damperx.batch(damperx.Vehicle(), damperx.LMFC(), road, n_roads=2, seed=7,
                          first_road=4, speed=20.0, duration=2.0, record=["road"],
                          progress=False)  # fmt: skip
    x = 20.0 * b.t_record
    for i in range(2):
        lines = road.lines(seed=7, road=4 + i)
        phase = np.exp(2j * np.pi * np.outer(x, lines.wavenumber))
        for track, amps in ((0, lines.left), (1, lines.right)):
            want = (phase @ amps).real
            got = b.traces["road"][i, :, track]
            err = np.sqrt(np.mean((got - want) ** 2)) / np.sqrt(np.mean(want**2))
            assert err < 0.01, (i, track, err)


def test_lines_refuse_what_they_cannot_draw() -> None:
    road = damperx.ISO8608Road("C")
    with pytest.raises(damperx.ParameterError) as e:
        road.lines()
    assert e.value.parameter == "track" and "track_width" in str(e.value)
    for bad in (-1, 2**64, 1.5, True):
        with pytest.raises(damperx.ParameterError) as e:
            road.lines(road=bad, track=1.5)
        assert e.value.parameter == "road"
    with pytest.raises(damperx.ParameterError) as e:
        road.lines(seed=-3, track=1.5)
    assert e.value.parameter == "seed"
    # the isotropic coherence takes the given track: a wider one correlates the tracks less
    near = road.lines(seed=1, track=0.5)
    far = road.lines(seed=1, track=3.0)
    assert np.array_equal(near.left, far.left) and not np.array_equal(near.right, far.right)
