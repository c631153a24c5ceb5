"""Design an LQG controller with python-control on damperx's exact model, run it with the
paper's LMFC and PD over the same random roads, and save a comfort-vs-force plot.

    pip install 'damperx[control]'
    python examples/lqg_vs_lmfc.py [n_roads] [out.png]      # 1000 roads, lqg_vs_lmfc.png

The plant is ``damperx.linear.to_control(car, measurements=...)``: the paper's car (no
dampers) with the four corner forces and the eight corner road inputs as inputs. The LQR
weighs the seat, pitch and roll accelerations, the four suspension travels and the forces
(cross terms included, as the accelerations feed through the forces); the Kalman filter sees
the six body signals and the four travels with the road heights as process noise. The
resulting order-14 ``LTIController`` runs in the engine's SIMD kernel like the built-in laws.
"""

from __future__ import annotations

import sys
import warnings

import control
import numpy as np

import damperx
from damperx import linear

MEASUREMENTS = ["heave", "heave_rate", "pitch", "pitch_rate", "roll", "roll_rate"] + [
    f"travel_{c}" for c in damperx.CORNERS
]


def lqg(car: damperx.Vehicle, travel_weight: float = 2e3) -> damperx.LTIController:
    """LQG on to_control's plant (see the module docs)."""
    plant = linear.to_control(car, None, MEASUREMENTS)
    A, B, C, D = plant.A, plant.B, plant.C, plant.D
    Bu, Bw = B[:, :4], B[:, 4:]
    out = list(plant.output_labels)
    z = [out.index(n) for n in ["seat_accel", "pitch_accel", "roll_accel"]]
    z += [out.index(f"travel_{c}") for c in damperx.CORNERS]
    Cz, Dz = C[z], D[z, :4]
    W = np.diag([1.0, 1.0, 1.0] + [travel_weight] * 4)
    Q = Cz.T @ W @ Cz + 1e-2 * np.eye(A.shape[0])
    R = Dz.T @ W @ Dz + 1e-9 * np.eye(4)
    K, _, _ = control.lqr(A, Bu, (Q + Q.T) / 2, (R + R.T) / 2, Cz.T @ W @ Dz)
    Cy = C[: len(MEASUREMENTS)]
    L, _, _ = control.lqe(A, Bw[:, :4], Cy, 1e-2 * np.eye(4), 1e-8 * np.eye(len(MEASUREMENTS)))
    design = control.ss(A - Bu @ K - L @ Cy, L, -K, np.zeros((4, len(MEASUREMENTS))),
                        inputs=MEASUREMENTS)  # fmt: skip
    return damperx.LTIController.from_control(design, outputs="forces", name="LQG")


def main(n_roads: int = 1000, path: str = "lqg_vs_lmfc.png") -> None:
    # The paper's car has no dampers and a linear tyre, which pulls on class C roads: damperx
    # warns; this compares the linear model as written.
    warnings.simplefilter("ignore", damperx.ModelValidityWarning)
    car = damperx.Vehicle()
    ctrls = {"PD": damperx.PD(), "LMFC": damperx.LMFC(), "LQG": lqg(car)}
    cmp = damperx.compare(ctrls, car, damperx.ISO8608Road("C"), n_roads=n_roads, seed=2026,
                          speed=20.0, progress=False)  # fmt: skip
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.0, 4.5), layout="constrained")
    ax = fig.subplots()
    for name, b in cmp.batches.items():
        m = b.metrics
        force = m[[f"force_rms_{c}" for c in damperx.CORNERS]].mean(axis=1)
        ax.scatter(force, m["seat_aw"], s=4, alpha=0.4, label=name)
        print(f"{name:5s} seat a_w {m['seat_aw'].mean():.4f} m/s^2, "
              f"force rms {force.mean():7.1f} N, travel rms rl {m['travel_rms_rl'].mean():.4f} m")  # fmt: skip
    ax.set_xlabel("actuator force RMS, mean of the corners (N)")
    ax.set_ylabel("seat a_w (m/s^2, ISO 2631-1 Wk)")
    ax.set_title(f"{n_roads} class C roads, 20 m/s, paper car")
    ax.legend(markerscale=4)
    fig.savefig(path, dpi=120)
    print(f"saved {path}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 1000,
         sys.argv[2] if len(sys.argv) > 2 else "lqg_vs_lmfc.png")  # fmt: skip
