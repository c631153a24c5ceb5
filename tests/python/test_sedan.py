"""``damperx.Vehicle.sedan()`` (issue 25 item 7): its rules checked independently of the
numbers written in it."""

from __future__ import annotations

import math

import numpy as np
import pytest

import damperx
from damperx import linear

TABLE1 = damperx.Vehicle()


def test_sedan_is_the_paper_body_with_the_stated_hardware() -> None:
    """Compared with: Table 1 (the paper's car, unchanged as Vehicle()) and the issue's list."""
    car = damperx.Vehicle.sedan()
    for f in ("ms", "mu", "ksf", "ksr", "kt", "ixx", "iyy", "a", "b", "track", "csf", "csr"):
        assert getattr(car, f) == getattr(TABLE1, f), f
    assert TABLE1.damper_front is None and TABLE1.arb_front == 0.0 and TABLE1.tyre == "linear"
    assert (car.tyre, car.travel_limit, car.tyre_footprint) == ("unilateral", 0.1, 0.2)
    for d in (car.damper_front, car.damper_rear):
        p = d.bilinear_parameters()
        assert set(p) == {"c_compression", "c_rebound"}  # no knee
        assert p["c_rebound"] / p["c_compression"] == pytest.approx(3.0)


def test_sedan_heave_damping_ratio_is_about_0_3() -> None:
    """Compared with: the rule's quarter-car estimate (tyre in series) computed here from
    Table 1, within 0.5 % of 0.3, and the full car's heave mode from linear.modes (the
    eigenvalues of the engine's state space at the dampers' mean rates, pitch coupled),
    within 0.3 +- 0.01."""
    car = damperx.Vehicle.sedan()
    k = np.array([TABLE1.ksf] * 2 + [TABLE1.ksr] * 2)
    series = TABLE1.kt / (k + TABLE1.kt)
    k_ride = float(np.sum(k * series))
    c = np.array([car.damper_front.small_signal_rate] * 2 + [car.damper_rear.small_signal_rate] * 2)
    zeta_est = float(np.sum(c * series**2)) / (2 * math.sqrt(k_ride * TABLE1.ms))
    assert zeta_est == pytest.approx(0.3, rel=5e-3)
    with pytest.warns(damperx.LinearisationWarning, match="small-signal rate 1690 N s/m"):
        m = linear.modes(car, damperx.Passive())
    heave = m[m.label == "heave"]
    assert len(heave) == 1
    assert float(heave.zeta.iloc[0]) == pytest.approx(0.3, abs=0.01)


def test_sedan_puts_60_percent_of_the_roll_stiffness_at_the_front() -> None:
    """Compared with: the roll moment each axle's suspension puts on the body for a pure body
    roll with the wheels held, read from the engine's state space (the wheel rows give each
    corner's force, the roll row the total); the total is twice the springs' alone, k w^2 / 2
    per axle written here from Table 1."""
    car = damperx.Vehicle.sedan()
    with pytest.warns(damperx.LinearisationWarning):
        A = linear.state_space(car, damperx.Passive())["A"]
    mu, w = TABLE1.mu, TABLE1.track
    side = np.array([w / 2, -w / 2, w / 2, -w / 2])
    # pure roll phi = 1 rad: mu ddzu_i = -F_i, so F_i = -mu A[wheel_i rate, roll]
    force = np.array([-mu * A[7 + 2 * i, 4] for i in range(4)])
    front, rear = side[:2] @ force[:2], side[2:] @ force[2:]
    assert (front + rear) == pytest.approx(TABLE1.ixx * A[5, 4], rel=1e-12)
    assert front / (front + rear) == pytest.approx(0.60, abs=0.002)
    springs = (TABLE1.ksf + TABLE1.ksr) * w**2 / 2
    assert -(front + rear) == pytest.approx(2 * springs, rel=2e-3)
