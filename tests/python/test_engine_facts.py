"""Engine facts reach Python from the engine alone (issue 10), and they are the right facts.

Compared with: scipy's Bessel function for the isotropic coherency (an implementation
independent of the engine's trapezoidal K_nu), and the published tables for the constants:
ISO 8608 Table 1 (Gd(n0) = 16e-6 m^3 for class A, x4 per class, n0 = 0.1 cycle/m), ISO 2631-1
(k = 0.4 pitch, 0.63 roll; Annex C band edges), MODEL.md's state order and units."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.special import gamma, kv

import damperx
from damperx import _native, facts, linear


@pytest.mark.parametrize("waviness", [1.5, 2.0, 3.0])
@pytest.mark.parametrize("width", [1.0, 1.59])
def test_isotropic_coherency_matches_scipy(waviness: float, width: float) -> None:
    road = damperx.ISO8608Road("C", waviness=waviness, track_width=width)
    n = np.geomspace(0.011, 2.83, 200)
    nu, z = waviness / 2, 2 * np.pi * n * width
    want = 2.0 ** (1 - nu) / gamma(nu) * z**nu * kv(nu, z)
    np.testing.assert_allclose(_native.coherency(road._spec(), n), want, rtol=1e-10, atol=1e-14)


def test_independent_and_identical_coherency() -> None:
    n = np.linspace(0.01, 3.0, 7)
    assert np.all(_native.coherency(damperx.ISO8608Road(coherence="independent")._spec(1.5), n) == 0)
    assert np.all(_native.coherency(damperx.ISO8608Road(coherence="identical")._spec(1.5), n) == 1)


def test_iso8608_table() -> None:
    assert facts.ISO8608_N0 == 0.1
    for k, cls in enumerate("ABCDEFGH"):
        assert facts.ISO8608_CLASSES[cls] == pytest.approx(16e-6 * 4.0**k, rel=1e-15)
        assert linear.road_gd_n0(damperx.ISO8608Road(cls)) == facts.ISO8608_CLASSES[cls]
    road = damperx.ISO8608Road()
    assert (road.waviness, road.n_min, road.n_max) == (2.0, 0.011, 2.83)


def test_iso2631_constants() -> None:
    assert (facts.K_PITCH, facts.K_ROLL) == (0.4, 0.63)
    assert facts.COMFORT_BAND_EDGES == (0.315, 0.63, 1.0, 1.6, 2.5)
    assert len(facts.COMFORT_LABELS) == len(facts.COMFORT_BAND_EDGES) + 1
    assert facts.WEIGHTINGS == ("Wk", "Wd", "We", "Wf")
    # the vibration total value uses the same factors
    assert damperx.comfort.vibration_total(1.0, 1.0, 1.0) == pytest.approx(
        np.sqrt(1 + 0.4**2 + 0.63**2), rel=1e-15)  # fmt: skip


def test_state_names_and_units_follow_model_md() -> None:
    body = ["heave", "heave_rate", "pitch", "pitch_rate", "roll", "roll_rate"]
    wheels = [f"wheel_{c}{r}" for c in ("fl", "fr", "rl", "rr") for r in ("", "_rate")]
    assert list(facts.STATE_NAMES) == body + wheels
    for name, unit in zip(facts.STATE_NAMES, facts.STATE_UNITS):
        base = "rad" if name.startswith(("pitch", "roll")) else "m"
        assert unit == base + ("/s" if name.endswith("_rate") else "")
    assert facts.CORNERS == ("fl", "fr", "rl", "rr")
    assert damperx.CORNERS == facts.CORNERS and damperx.STATE_NAMES == facts.STATE_NAMES


def test_default_seat_and_recordable() -> None:
    assert damperx.DEFAULT_SEAT == (0.2, 0.37)  # README: the driver's seat, m
    assert damperx.RECORDABLE == {"states": 14, "forces": 4, "road": 4, "body_accel": 3,
                                  "suspension_travel": 4, "tyre_load": 4, "seat_accel": 1}  # fmt: skip
    assert linear.INPUT_NAMES[:4] == tuple(f"zr_{c}" for c in facts.CORNERS)
