"""Shared independent references for the damperx proof suite.

Everything here is written from MODEL.md's equations alone; nothing calls damperx.linear or the
engine.  The helpers are plain functions (imported by the test modules as ``conftest`` via
pytest's rootdir-relative import of this directory).
"""

from __future__ import annotations

import numpy as np
import pytest

import damperx

#: Marks a test of the linear model that drives the paper's undamped car (linear tyre) where its
#: tyre pulls: a rough road, a bump, a sine road that starts off the car's rest position, a
#: violent demand. There damperx rightly warns (ModelValidityWarning: outside the linear model's
#: validity) and the test is about the model as written, so that warning, and only it, is
#: expected; any other warning still fails the test (filterwarnings = error).
tyre_pulls = pytest.mark.filterwarnings("ignore::damperx.ModelValidityWarning")

N_PLANT = 14
N_INPUT = 14  # zr(4), dzr(4), r(3), dr(3) -- MODEL.md / damperx.linear.INPUT_NAMES order


def geometry(v: damperx.Vehicle) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Levers l, side offsets s, spring rates k and damper rates c per corner (fl, fr, rl, rr)."""
    a, b, w = v.a, v.b, v.track
    lever = np.array([-a, -a, b, b])
    side = np.array([w / 2, -w / 2, w / 2, -w / 2])
    k = np.array([v.ksf, v.ksf, v.ksr, v.ksr])
    c = np.array([v.csf, v.csf, v.csr, v.csr])
    return lever, side, k, c


def per_corner(value: object) -> np.ndarray:
    """A per-axle Vehicle field (one number, or a (front, rear) pair) at each corner."""
    front, rear = value if isinstance(value, tuple) else (value, value)
    return np.array([front, front, rear, rear], dtype=float)


def allocation_matrix(v: damperx.Vehicle) -> np.ndarray:
    """M of MODEL.md eq. 28-29: u = M f."""
    a, b, w = v.a, v.b, v.track
    return np.array([[1.0, 1.0, 1.0, 1.0], [-a, -a, b, b], [w / 2, -w / 2, w / 2, -w / 2]])


def open_loop(v: damperx.Vehicle) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Plant ``dx = A0 x + Bw0 w + Bf f`` (14 states) straight from MODEL.md's plant equations,
    with its "Real suspension hardware": per-axle wheels and tyres (mu, kt, ct) and anti-roll
    bars, ``F_i += -(K_axle / w^2) (d_i - d_j)``, ``d_i = zb_i - zu_i``, j the other corner of
    i's axle.

    w is (zr_1..4, dzr_1..4, r, dr) -- the r/dr columns are zero for the plant.
    """
    lever, side, k, c = geometry(v)
    mu, kt, ct = per_corner(v.mu), per_corner(v.kt), per_corner(v.ct)
    bar = np.array([v.arb_front, v.arb_front, v.arb_rear, v.arb_rear]) / v.track**2
    A0 = np.zeros((N_PLANT, N_PLANT))
    Bw = np.zeros((N_PLANT, N_INPUT))
    Bf = np.zeros((N_PLANT, 4))
    # Rows of the corner suspension force F_i as linear maps of x, w and f.
    Fx = np.zeros((4, N_PLANT))
    Ff = np.eye(4)
    for i in range(4):
        # zb_i = z + l_i theta + s_i phi, dzb_i likewise with the rates
        zb = np.zeros(N_PLANT)
        zb[0], zb[2], zb[4] = 1.0, lever[i], side[i]
        dzb = np.zeros(N_PLANT)
        dzb[1], dzb[3], dzb[5] = 1.0, lever[i], side[i]
        zu = np.zeros(N_PLANT)
        zu[6 + 2 * i] = 1.0
        dzu = np.zeros(N_PLANT)
        dzu[7 + 2 * i] = 1.0
        Fx[i] = -k[i] * (zb - zu) - c[i] * (dzb - dzu)
    d = np.zeros((4, N_PLANT))  # travel rows d_i
    for i in range(4):
        d[i, 0], d[i, 2], d[i, 4], d[i, 6 + 2 * i] = 1.0, lever[i], side[i], -1.0
    for i in range(4):
        Fx[i] -= bar[i] * (d[i] - d[i ^ 1])
    # kinematic rows
    for j in range(7):
        A0[2 * j, 2 * j + 1] = 1.0
    # body: ms ddz = sum F, Iyy ddtheta = sum l F, Ixx ddphi = sum s F
    for row, weights, inertia in ((1, np.ones(4), v.ms), (3, lever, v.iyy), (5, side, v.ixx)):
        A0[row] += weights @ Fx / inertia
        Bf[row] += weights @ Ff / inertia
    # wheels: mu ddzu_i = -F_i - kt (zu_i - zr_i) - ct (dzu_i - dzr_i)
    for i in range(4):
        row = 7 + 2 * i
        A0[row] += -Fx[i] / mu[i]
        Bf[row] += -Ff[i] / mu[i]
        A0[row, 6 + 2 * i] += -kt[i] / mu[i]
        A0[row, 7 + 2 * i] += -ct[i] / mu[i]
        Bw[row, i] += kt[i] / mu[i]
        Bw[row, 4 + i] += ct[i] / mu[i]
    return A0, Bw, Bf


def controller_law(
    v: damperx.Vehicle, ctrl: object
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Actuator force ``f = Cf X + Df w`` and reference-model dynamics ``dxm = Am xm + Bm w``.

    X is the full closed-loop state (14 plant + 3 xm for LMFC).  PD:
    ``u = g (kp (y_ref - y) + kd (dy_ref - dy))``, g = (ms, Iyy, Ixx), ``f = pinv(M) u``;
    LMFC: ``y_ref = ku r + km xm + kpm y``, ``dy_ref = ku dr + km dxm + kpm dy``.
    """
    n = N_PLANT + (3 if isinstance(ctrl, damperx.LMFC) else 0)
    Y = np.zeros((3, n))
    dY = np.zeros((3, n))
    for j in range(3):
        Y[j, 2 * j] = 1.0
        dY[j, 2 * j + 1] = 1.0
    G = np.diag([v.ms, v.iyy, v.ixx])
    P = np.linalg.pinv(allocation_matrix(v))
    if isinstance(ctrl, damperx.Passive):
        return np.zeros((4, n)), np.zeros((4, N_INPUT)), np.zeros((0, 0)), np.zeros((0, N_INPUT))
    kp, kd = ctrl.kp, ctrl.kd
    if isinstance(ctrl, damperx.PD):
        ux = G @ (kp * (-Y) + kd * (-dY))
        return P @ ux, np.zeros((4, N_INPUT)), np.zeros((0, 0)), np.zeros((0, N_INPUT))
    assert isinstance(ctrl, damperx.LMFC)
    # independent design relations (MODEL.md)
    b1 = kp / kd
    a1 = -b1
    ku = ctrl.bm / b1
    kpm = -ctrl.km + (ctrl.am - a1) / b1
    Xm = np.zeros((3, n))
    Xm[:, N_PLANT:] = np.eye(3)
    R = np.zeros((3, N_INPUT))
    R[:, 8:11] = np.eye(3)
    dR = np.zeros((3, N_INPUT))
    dR[:, 11:14] = np.eye(3)
    # dxm = am xm + bm r
    Am = ctrl.am * np.eye(3)
    Bm = ctrl.bm * R
    dxm_x = ctrl.am * Xm
    dxm_w = ctrl.bm * R
    yref_x = ctrl.km * Xm + kpm * Y
    yref_w = ku * R
    dyref_x = ctrl.km * dxm_x + kpm * dY
    dyref_w = ku * dR + ctrl.km * dxm_w
    ux = G @ (kp * (yref_x - Y) + kd * (dyref_x - dY))
    uw = G @ (kp * yref_w + kd * dyref_w)
    return P @ ux, P @ uw, Am, Bm


def closed_loop(v: damperx.Vehicle, ctrl: object) -> dict[str, np.ndarray]:
    """Independent closed-loop ``dX = A X + B w``, ``f = C_force X + D_force w``."""
    A0, Bw0, Bf = open_loop(v)
    Cf, Df, Am, Bm = controller_law(v, ctrl)
    n = Cf.shape[1]
    A = np.zeros((n, n))
    B = np.zeros((n, N_INPUT))
    A[:N_PLANT, :N_PLANT] = A0
    B[:N_PLANT] = Bw0
    A[:N_PLANT] += Bf @ Cf
    B[:N_PLANT] += Bf @ Df
    if n > N_PLANT:
        A[N_PLANT:, N_PLANT:] = Am
        B[N_PLANT:] = Bm
    return {"A": A, "B": B, "C_force": Cf, "D_force": Df}


def sine_corner_phasors(road: damperx.SineRoad, v: damperx.Vehicle, speed: float) -> np.ndarray:
    """Complex amplitudes Z_i of the corner heights, zr_i(t) = Im(Z_i e^{j w t}).

    front left A, front right A e^{-j phase}; rear = front times e^{-j w L/v} (MODEL.md roads).
    """
    w = 2 * np.pi * speed / road.wavelength
    ph = np.deg2rad(road.phase_deg)
    front = road.amplitude * np.array([1.0, np.exp(-1j * ph)])
    rear = front * np.exp(-1j * w * v.wheelbase / speed)
    return np.concatenate([front, rear])


def sine_road_formula(road: damperx.SineRoad, v: damperx.Vehicle, speed: float, t: np.ndarray):
    """Corner heights (n, 4) from the sine formula, rear at x - L."""
    k = 2 * np.pi / road.wavelength
    ph = np.deg2rad(road.phase_deg)
    x = speed * np.asarray(t)
    xr = x - v.wheelbase
    A = road.amplitude
    return np.column_stack(
        [A * np.sin(k * x), A * np.sin(k * x - ph), A * np.sin(k * xr), A * np.sin(k * xr - ph)]
    )


def match_eigenvalues(got: np.ndarray, want: np.ndarray) -> float:
    """Largest |got - want| / max(1, |want|) after an optimal one-to-one pairing."""
    from scipy.optimize import linear_sum_assignment

    assert got.shape == want.shape
    cost = np.abs(got[:, None] - want[None, :])
    ri, ci = linear_sum_assignment(cost)
    return float(np.max(cost[ri, ci] / np.maximum(1.0, np.abs(want[ci]))))


@pytest.fixture
def paper_car() -> damperx.Vehicle:
    return damperx.Vehicle()


@pytest.fixture
def damped_car() -> damperx.Vehicle:
    return damperx.Vehicle(csf=1500.0, csr=1500.0, ct=100.0)
