"""The paper's comparison of PD and LMFC-PD (Figs. 4-6, 8-9), reproduced.

Road dimensions are not given in the paper's text; damperx uses a 5 cm trapezoidal bump
(0.5 m ramps, 1 m top, starting 2 m ahead) and a 5 cm, 20 m sinusoidal two-track road with
the right track lagging 90 degrees, both at the paper's 20 m/s (rear delay L/v = 0.155 s). matplotlib is imported when the
figures are drawn.
"""

from __future__ import annotations

import csv
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .batch import batch
from .controllers import LMFC, PD
from .errors import ModelValidityWarning, NonStationaryWarning
from .linear import random_response
from .roads import BumpRoad, ISO8608Road, SineRoad
from .run import CORNERS, Run, simulate
from .vehicle import Vehicle

__all__ = ["reproduce", "comparison_table"]

SPEED = 20.0
DT = 1e-3
BUMP = BumpRoad(height=0.05, ramp=0.5, top=1.0, start=2.0)
SINE = SineRoad(amplitude=0.05, wavelength=20.0, phase_deg=90.0)


@dataclass(frozen=True)
class Case:
    name: str
    road: BumpRoad | SineRoad
    duration: float


CASES = (Case("bump", BUMP, 5.0), Case("sine90", SINE, 10.0))
MODES = (("heave", "m"), ("pitch", "rad"), ("roll", "rad"))


def _runs(case: Case) -> dict[str, Run]:
    car = Vehicle()
    return {
        name: simulate(car, ctrl, case.road, speed=SPEED, duration=case.duration, dt=DT)
        for name, ctrl in (("PD", PD(kp=20.0, kd=5.0)), ("LMFC", LMFC()))
    }


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x))))


def comparison_table(runs_by_case: dict[str, dict[str, Run]]) -> list[dict[str, object]]:
    """Rows of (road, quantity, PD, LMFC, LMFC/PD) over each whole run."""
    rows: list[dict[str, object]] = []
    for case, runs in runs_by_case.items():
        for mode, unit in MODES:
            for stat, fn in (("peak", lambda v: float(np.max(np.abs(v)))), ("rms", _rms)):
                pd_v, lm_v = fn(getattr(runs["PD"], mode)), fn(getattr(runs["LMFC"], mode))
                if pd_v == 0.0 and lm_v == 0.0:
                    continue  # e.g. roll on a bump under both tracks: identically zero
                rows.append(
                    {
                        "road": case,
                        "quantity": f"{stat} {mode} ({unit})",
                        "PD": pd_v,
                        "LMFC": lm_v,
                        "LMFC/PD": lm_v / pd_v if pd_v else float("nan"),
                    }
                )
        pd_f = float(np.max(np.abs(runs["PD"].forces)))
        lm_f = float(np.max(np.abs(runs["LMFC"].forces)))
        rows.append(
            {
                "road": case,
                "quantity": "peak actuator force (N)",
                "PD": pd_f,
                "LMFC": lm_f,
                "LMFC/PD": lm_f / pd_f,
            }
        )
    return rows


def _write_tables(rows: list[dict[str, object]], out: Path) -> None:
    keys = ["road", "quantity", "PD", "LMFC", "LMFC/PD"]
    with open(out / "comparison.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    lines = ["| road | quantity | PD | LMFC | LMFC/PD |", "|---|---|---:|---:|---:|"]
    for r in rows:
        lines.append(
            f"| {r['road']} | {r['quantity']} | {r['PD']:.4g} | {r['LMFC']:.4g} | "
            f"{r['LMFC/PD']:.3f} |"
        )
    (out / "comparison.md").write_text("\n".join(lines) + "\n")


def _plot_modes(runs: dict[str, Run], title: str, path: Path) -> None:
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(7, 7), sharex=True)
    for ax, (mode, unit) in zip(axes, MODES):
        for name, style in (("PD", "--"), ("LMFC", "-")):
            run = runs[name]
            ax.plot(run.t, getattr(run, mode), style, label=name)
        ax.set_ylabel(f"{mode} ({unit})")
        ax.grid(True, alpha=0.3)
    axes[0].legend()
    axes[0].set_title(title)
    axes[-1].set_xlabel("time (s)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _plot_forces(runs: dict[str, Run], title: str, path: Path) -> None:
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(8, 6), sharex=True, sharey=True)
    for i, (ax, corner) in enumerate(zip(axes.flat, CORNERS)):
        for name, style in (("PD", "--"), ("LMFC", "-")):
            ax.plot(runs[name].t, runs[name].forces[:, i], style, label=name)
        ax.set_title(f"actuator {corner}")
        ax.grid(True, alpha=0.3)
    axes[0, 0].legend()
    for ax in axes[1]:
        ax.set_xlabel("time (s)")
    for ax in axes[:, 0]:
        ax.set_ylabel("force (N)")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _plot_bump_road(path: Path) -> None:
    import matplotlib.pyplot as plt

    run = simulate(Vehicle(), PD(), BUMP, speed=SPEED, duration=0.4, dt=DT)
    x = run.t * SPEED
    fig, ax = plt.subplots(figsize=(7, 3))
    ax.plot(x, run.road[:, 0], label="front wheels")
    ax.plot(x, run.road[:, 2], "--", label="rear wheels (same track, L behind)")
    ax.set_xlabel("distance travelled by the front axle (m)")
    ax.set_ylabel("road height (m)")
    ax.set_title("Fig. 4: isolated trapezoidal bump")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def reproduce(out: str | Path = "reproduce_out") -> list[dict[str, object]]:
    """Run the paper's comparison, write its figures (PNG) and table (CSV, Markdown).

    Parameters
    ----------
    out : path
        Folder for fig4_bump_road.png, fig5_bump_response.png, fig6_bump_forces.png,
        fig8_sine_response.png, fig9_sine_forces.png, fig_stationary_window.png (mean seat
        a_w against the measured window for both starts), comparison.csv, comparison.md.

    Returns
    -------
    list of dict
        The comparison table rows.
    """
    import matplotlib

    matplotlib.use("Agg")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    runs = {c.name: _runs(c) for c in CASES}
    _plot_bump_road(out / "fig4_bump_road.png")
    _plot_modes(runs["bump"], "Fig. 5: PD vs LMFC, isolated bump, 20 m/s", out / "fig5_bump_response.png")
    _plot_forces(runs["bump"], "Fig. 6: actuator forces, isolated bump", out / "fig6_bump_forces.png")
    _plot_modes(
        runs["sine90"], "Fig. 8: PD vs LMFC, sinusoidal road, 90 deg phase", out / "fig8_sine_response.png"
    )
    _plot_forces(runs["sine90"], "Fig. 9: actuator forces, sinusoidal road", out / "fig9_sine_forces.png")
    rows = comparison_table(runs)
    _write_tables(rows, out)
    _plot_stationarity(out / "fig_stationary_window.png")
    return rows


def _plot_stationarity(path: Path, n_roads: int = 48) -> None:
    """Mean seat a_w of the paper's car with Table 2 LMFC on class C roads at 20 m/s against
    the measured window, started at rest and stationary, with the exact stationary value."""
    import matplotlib.pyplot as plt

    car, ctrl = Vehicle(), LMFC()
    road = ISO8608Road("C", length=3000.0)
    windows = [2.0, 5.0, 10.0, 20.0, 40.0, 80.0]
    means: dict[str, list[float]] = {"rest": [], "stationary": []}
    with warnings.catch_warnings():
        # the rest start's transient is what this figure shows; the paper car's linear tyre
        # pulls on class C (see the README)
        warnings.simplefilter("ignore", NonStationaryWarning)
        warnings.simplefilter("ignore", ModelValidityWarning)
        for start, vals in means.items():
            for w in windows:
                b = batch(car, ctrl, road, n_roads=n_roads, seed=1, duration=w, start=start,
                          progress=False)  # fmt: skip
                vals.append(float(np.sqrt(np.mean(b.metrics["seat_aw"] ** 2))))
    exact = float(random_response(car, ctrl, road, 20.0).weighted["seat_aw"])
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(windows, means["rest"], "o-", label='start="rest"')
    ax.plot(windows, means["stationary"], "s-", label='start="stationary" (default)')
    ax.axhline(exact, color="k", ls="--", label="exact stationary (random_response)")
    ax.set_xscale("log")
    ax.set_xlabel("measured window (s; from t = 0 stationary, after a 1 s warm-up from rest)")
    ax.set_ylabel("RMS over roads of seat a_w (m/s^2)")
    ax.set_title(f"Paper car, Table 2 LMFC, class C, 20 m/s, {n_roads} roads")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
