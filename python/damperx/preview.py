"""Wheelbase preview: the rear wheels meet the road the front wheels measured ``L / v`` earlier.

:func:`rear_feedforward` adds to a feedback design a feedforward at the rear corners computed
from the road under the front wheels (the ``road_front_*`` measurements of
:class:`~damperx.LTIController`), delayed by the wheelbase.

Derivation
----------
At rear corner i the suspension pushes the body with (MODEL.md)

    F_i = -k_r (zb_i - zu_i) - c_r (dzb_i - dzu_i) + f_i.

The road reaches the body only through the wheel terms ``k_r zu_i + c_r dzu_i``. Below the
wheel-hop band (~9 Hz on the paper's car) the tyre, ``kt / k_r ~ 11`` times stiffer than the
spring, keeps the wheel on the road, ``zu_i ~ zr_i``; the actuator force

    f_i = -(k_r zr_i + c_r dzr_i)

then cancels what the rear road transmits to the body, leaving ``F_i = -k_r zb_i - c_r dzb_i
+ (feedback)``: the body is suspended on the rear corners as if the road were flat. The rear
road is the front road delayed: ``zr_rear(t) = zr_front(t - tau)``, ``tau = L / v``, so the
law needs no look-ahead sensor beyond the front wheels' road (in a car: the front wheels'
travel and tyre states, or a road scanner). The delay ``exp(-s tau)`` is realised by its
order-N Pade approximant, and the feedforward is low-passed by a second-order Butterworth
filter at ``bandwidth`` (Hz): above it the wheel no longer follows the road (the cancellation
would be wrong there) and the Pade phase error grows (``omega tau`` beyond ~N). The filter's
own lag, its low-frequency group delay ``tau_g = sqrt(2) / (2 pi bandwidth)``, is paid from
the preview: the delay realised is ``tau - tau_g`` (0 if the preview is shorter), so in the
body band the feedforward arrives in phase with the rear road. Per side (left, right) the
added law is

    f_rear = -LP(s) * Pade_N(s (tau - tau_g)) * (k_r zr_front + c_r dzr_front),

2 (N + 2) states in all. The feedback design is unchanged; a modal one (PD, LMFC) is turned
into corner forces through the same pseudo-inverse allocation (eq. 29) first, so the sum can
act on the rear corners alone.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .controllers import LTI_MAX_ORDER, LTIController
from .errors import check_real
from .errors import param_error
from .vehicle import Vehicle, warn_linearised

__all__ = ["rear_feedforward", "pade"]


def pade(tau: float, order: int) -> tuple[np.ndarray, np.ndarray]:
    """Numerator and denominator (highest power first) of the order-N Pade approximant of
    ``exp(-s tau)``: ``sum_k (-1)^k c_k (s tau)^k / sum_k c_k (s tau)^k`` with
    ``c_k = (2N - k)! N! / ((2N)! k! (N - k)!)``."""
    n = int(order)
    c = np.array(
        [
            math.factorial(2 * n - k)
            * math.factorial(n)
            / (math.factorial(2 * n) * math.factorial(k) * math.factorial(n - k))
            for k in range(n + 1)
        ]
    )
    powers = tau ** np.arange(n + 1)
    den = (c * powers)[::-1]
    num = (c * powers * (-1.0) ** np.arange(n + 1))[::-1]
    return num, den


def _filter(tau: float, order: int, bandwidth: float) -> tuple[np.ndarray, ...]:
    """State-space (A, B, C, D) of LP(s) Pade_N(s tau), balanced (scipy.linalg.matrix_balance)."""
    # scipy where a filter is made: scipy.signal takes seconds to import, which every
    # `import damperx` (each sweep worker's) would pay
    import scipy.linalg
    import scipy.signal

    w = 2 * np.pi * bandwidth
    num, den = pade(tau, order)
    lp_den = np.array([1.0, math.sqrt(2.0) * w, w * w])
    a, b, c, d = scipy.signal.tf2ss(np.polymul(num, [w * w]), np.polymul(den, lp_den))
    _, (scale, _) = scipy.linalg.matrix_balance(a, permute=False, separate=True)
    t = np.diag(scale)
    ti = np.diag(1.0 / scale)
    return ti @ a @ t, ti @ b, c @ t, d


def rear_feedforward(
    car: Vehicle,
    controller: Any,
    speed: float,
    pade_order: int = 8,
    bandwidth: float = 4.0,
    name: str | None = None,
) -> LTIController:
    """``controller`` plus a rear-axle wheelbase-preview feedforward (see the module docs).

    Parameters
    ----------
    car : Vehicle
    controller : a damperx controller
        The feedback design to keep (PD, LMFC, skyhook, state feedback or an LTIController).
    speed : float
        m/s (> 0): the preview delay is ``car.wheelbase / speed``; the controller is for
        that speed.
    pade_order : int
        Order N of the delay's Pade approximant (>= 1; the result has the controller's order
        plus 2 (N + 2) states, at most ``damperx.LTI_MAX_ORDER``).
    bandwidth : float
        Corner of the feedforward's second-order Butterworth low-pass, Hz (> 0; well below
        wheel hop).
    name : str, optional

    Returns
    -------
    LTIController
        Outputs corner forces; measures the controller's signals and ``road_front_left``,
        ``road_front_right`` (and their rates when the rear has dampers).
    """
    if not isinstance(car, Vehicle):
        raise param_error("car", f"car must be a Vehicle, got {type(car).__name__}")
    v = check_real("speed", speed)
    if not (math.isfinite(v) and v > 0):
        raise param_error("speed", f"speed = {speed!r} is invalid: expected a finite number > 0")
    bw = check_real("bandwidth", bandwidth)
    if not (math.isfinite(bw) and bw > 0):
        raise param_error(
            "bandwidth", f"bandwidth = {bandwidth!r} is invalid: expected a finite number > 0 Hz"
        )
    n = int(pade_order) if float(pade_order) == int(pade_order) else -1
    base = LTIController.from_controller(car, controller)
    n_max = (LTI_MAX_ORDER - base.order) // 2 - 2
    if not 1 <= n <= n_max:
        raise param_error(
            "pade_order",
            f"pade_order = {pade_order!r} is invalid: expected an integer in 1..{n_max} (the "
            f"controller has {base.order} states of at most {LTI_MAX_ORDER})",
        )
    C0, D0 = base.C, base.D
    if base.outputs == "modes":
        M = np.array([[1.0, 1.0, 1.0, 1.0], [-car.a, -car.a, car.b, car.b],
                      [car.track / 2, -car.track / 2, car.track / 2, -car.track / 2]])  # fmt: skip
        alloc = np.linalg.pinv(M)
        C0, D0 = alloc @ C0, alloc @ D0
    tau = car.wheelbase / v
    # The low-pass delays what passes it by its group delay sqrt(2)/w at low frequency: the
    # preview pays for it (the Pade delay is shortened by as much, down to 0).
    lag = math.sqrt(2.0) / (2 * np.pi * bw)
    fa, fb, fc, fd = _filter(max(tau - lag, 0.0), n, bw)
    m = fa.shape[0]
    sides = ["left", "right"]
    # The rear dampers' rate (a curve's small-signal rate, which warns: the feedforward
    # cancels the road's force through it as if the curve were that straight line).
    c_rear = car.damper_curves[1].small_signal_rate
    warn_linearised(car)
    with_rates = c_rear != 0.0
    extra = [f"road_front_{s}" for s in sides]
    if with_rates:
        extra += [f"road_front_{s}_rate" for s in sides]
    meas = list(base.measurements)
    for e in extra:
        if e not in meas:
            meas.append(e)
    n0, ny = base.order, len(meas)
    order = n0 + 2 * m
    A = np.zeros((order, order))
    B = np.zeros((order, ny))
    C = np.zeros((4, order))
    D = np.zeros((4, ny))
    A[:n0, :n0] = base.A
    B[:n0, : len(base.measurements)] = base.B
    C[:, :n0] = C0
    D[:, : len(base.measurements)] = D0
    for s, side in enumerate(sides):
        rows = slice(n0 + s * m, n0 + (s + 1) * m)
        A[rows, rows] = fa
        q = {meas.index(f"road_front_{side}"): car.ksr}
        if with_rates:
            q[meas.index(f"road_front_{side}_rate")] = c_rear
        corner = 2 + s  # rl, rr
        for k, gain in q.items():
            B[rows, k] += fb[:, 0] * gain
            D[corner, k] -= fd[0, 0] * gain
        C[corner, rows] = -fc[0]
    label = name if name is not None else f"{base.name or 'controller'} + rear preview"
    return LTIController(A, B, C, D, meas, "forces", name=label)
