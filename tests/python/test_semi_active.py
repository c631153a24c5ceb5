"""Semi-active dampers (issue 25, item 5): the clipped law under every controller, its lag,
the groundhook and hybrid laws, the damper columns and the bad inputs.

What each test compares with is in its docstring: the dissipation bounds of MODEL.md's
"Real suspension hardware" checked on recorded samples, the demand of each law recomputed
here from the recorded states (PD through its own pseudo-inverse allocation, groundhook and
skyhook from the wheel and body velocities) and clipped here, and the batch columns recomputed
from recorded traces.
"""

from __future__ import annotations

import numpy as np
import pytest

import damperx
from damperx import (
    LMFC, PD, Groundhook, Hybrid, ISO8608Road, ParameterError, SemiActiveDamper, Skyhook,
    Vehicle,
)  # fmt: skip

# These tests check identities at every sample, not stationary statistics: the start-up
# transient a semi-active loop may keep (it starts from its linear part's state, which
# NonStationaryWarning says) does not matter to them.
pytestmark = pytest.mark.filterwarnings("ignore::damperx.NonStationaryWarning")

CAR = Vehicle(csf=1200.0, csr=1200.0, ct=100.0)
ROAD = ISO8608Road("C")


def _geometry(car: Vehicle) -> tuple[np.ndarray, np.ndarray]:
    lever = np.array([-car.a, -car.a, car.b, car.b])
    side = np.array([car.track, -car.track, car.track, -car.track]) / 2
    return lever, side


def _rates(car: Vehicle, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Absolute velocity of the body point above each corner, and the extension rate."""
    lever, side = _geometry(car)
    dzb = states[:, [1]] + lever * states[:, [3]] + side * states[:, [5]]
    return dzb, dzb - states[:, 7::2]


def _clip(u: np.ndarray, v: np.ndarray, dev: SemiActiveDamper) -> np.ndarray:
    a, b = -dev.c_min * v, -dev.c_max * v
    return np.clip(u, np.minimum(a, b), np.maximum(a, b))


@pytest.mark.parametrize("response_time", [0.0, 0.015])
def test_the_force_only_dissipates_within_the_coefficient_range(response_time: float) -> None:
    """MODEL.md: f_i = -c v_i with c_min <= c <= c_max, so f_i v_i <= 0 and
    c_min |v_i| <= |f_i| <= c_max |v_i| at every recorded sample of LMFC on class C."""
    dev = SemiActiveDamper(300.0, 3000.0, response_time=response_time)
    lmfc = LMFC()
    run = damperx.simulate(CAR, lmfc, ROAD, speed=20.0, duration=3.0, actuator=dev, seed=4)
    _, v = _rates(CAR, run.states)
    f = run.forces
    scale = 1e-9 * (1 + np.abs(f))
    assert np.all(f * v <= scale * np.abs(v))
    assert np.all(np.abs(f) <= dev.c_max * np.abs(v) + scale)
    assert np.all(np.abs(f) >= dev.c_min * np.abs(v) - scale)
    # The law is active: the force is neither always at c_min nor always at c_max.
    c = np.abs(f[np.abs(v) > 1e-3]) / np.abs(v[np.abs(v) > 1e-3])
    assert c.min() < 0.5 * (dev.c_min + dev.c_max) < c.max()


@pytest.mark.parametrize(
    "controller",
    [PD(), Groundhook(c_ground=2500.0), Skyhook(c_sky=3000.0)],
    ids=["pd", "groundhook", "skyhook"],
)
def test_without_lag_the_force_is_the_clipped_demand(controller: object) -> None:
    """Compared with: each law's demand recomputed here from the recorded states (PD with the
    pseudo-inverse allocation M^T (M M^T)^-1 built with numpy, groundhook u_i = c_g dzu_i,
    skyhook u_i = -c_sky dzb_i), clipped here to the band between -c_min v_i and -c_max v_i."""
    dev = SemiActiveDamper(200.0, 3500.0)
    run = damperx.simulate(CAR, controller, ROAD, speed=20.0, duration=2.0, actuator=dev, seed=7)
    x = run.states
    dzb, v = _rates(CAR, x)
    if isinstance(controller, PD):
        lever, side = _geometry(CAR)
        m = np.vstack([np.ones(4), lever, side])
        alloc = m.T @ np.linalg.inv(m @ m.T)
        gains = np.array([CAR.ms, CAR.iyy, CAR.ixx])
        kp, kd = np.asarray(controller.kp), np.asarray(controller.kd)
        modal = gains * (kp * -x[:, [0, 2, 4]] + kd * -x[:, [1, 3, 5]])
        u = modal @ alloc.T
    elif isinstance(controller, Groundhook):
        u = controller.c_ground * x[:, 7::2]
    else:
        u = -controller.c_sky * dzb
    want = _clip(u, v, dev)
    np.testing.assert_allclose(run.forces, want, rtol=1e-9, atol=1e-9 * np.abs(u).max())
    clipped = np.abs(u - want) > 1e-9 * np.abs(u).max()
    assert 0.05 < clipped.mean() < 0.95, "the test should see both clipped and met demands"


def test_the_damper_columns_are_the_recorded_traces_statistics() -> None:
    """Compared with: clip_fraction_* and damper_power_* recomputed from the forces and states
    a batch records at every sample (the demand of skyhook recomputed here; the passive
    damper's power c v^2 plus the semi-active's -f v)."""
    dev = SemiActiveDamper(300.0, 3000.0)
    sky = Skyhook(c_sky=2500.0)
    b = damperx.batch(CAR, sky, ROAD, n_roads=3, seed=2, duration=1.0, warmup=0.5,
                      actuator=dev, record=["states", "forces"])  # fmt: skip
    measured = b.t_record >= 0.5 - 1e-9  # the statistics start after the warm-up
    for i in range(3):
        states = np.asarray(b.traces["states"][i])[measured]
        forces = np.asarray(b.traces["forces"][i])[measured]
        dzb, v = _rates(CAR, states)
        u = -sky.c_sky * dzb
        nearest = _clip(u, v, dev)
        clip = (np.abs(u - nearest) > 0).mean(axis=0)
        c_passive = np.array([CAR.csf, CAR.csf, CAR.csr, CAR.csr])
        power = (c_passive * v * v - forces * v).mean(axis=0)
        row = b.metrics.iloc[i]
        for j, c in enumerate(damperx.CORNERS):
            assert row[f"clip_fraction_{c}"] == pytest.approx(clip[j], abs=1e-12)
            assert row[f"damper_power_{c}"] == pytest.approx(power[j], rel=1e-9)
            assert row[f"damper_power_{c}"] > 0
    assert damperx.metric_unit("damper_power_fl") == "W"
    assert damperx.metric_unit("clip_fraction_rr") == "1"


def test_hybrid_at_its_ends_is_skyhook_and_groundhook() -> None:
    """Compared with: Skyhook(c_sky) and Groundhook(c_ground) themselves, bit for bit (alpha 1
    and 0 leave exactly one term, the other multiplied by an exact zero)."""
    kw = dict(n_roads=2, seed=3, duration=0.5, actuator=SemiActiveDamper(300.0, 3000.0))
    cols = ["seat_aw", "force_rms_fl", "tyre_load_ratio_rl", "clip_fraction_fl"]
    run = lambda c: damperx.batch(CAR, c, ROAD, **kw).metrics[cols].to_numpy()  # noqa: E731
    np.testing.assert_array_equal(
        run(Hybrid(c_sky=2000.0, c_ground=900.0, alpha=1.0)), run(Skyhook(c_sky=2000.0))
    )
    np.testing.assert_array_equal(
        run(Hybrid(c_sky=2000.0, c_ground=900.0, alpha=0.0)), run(Groundhook(c_ground=900.0))
    )


def test_compare_takes_an_actuator_per_entry() -> None:
    """Compared with: the same batch run alone (the finding's set-ups are one compare call)."""
    dev = SemiActiveDamper(300.0, 3000.0)
    lmfc = LMFC()
    cmp = damperx.compare(
        {"ideal": lmfc, "semi": {"controller": lmfc, "actuator": dev},
         "saturated": {"controller": lmfc, "actuator": damperx.Actuator(1050.0)}},
        CAR, ROAD, n_roads=2, seed=5, duration=0.5,
    )  # fmt: skip
    alone = damperx.batch(CAR, lmfc, ROAD, n_roads=2, seed=5, duration=0.5, actuator=dev)
    np.testing.assert_array_equal(
        cmp.metrics["semi"]["seat_aw"].to_numpy(), alone.metrics["seat_aw"].to_numpy()
    )
    assert (cmp.metrics["semi"]["clip_fraction_fl"] > 0).all()
    assert (cmp.metrics["ideal"]["clip_fraction_fl"] == 0).all()


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"c_min": 500.0, "c_max": 400.0}, "c_max"),
        ({"c_min": -1.0}, "c_min"),
        ({"c_max": 0.0}, "c_max"),
        ({"response_time": -0.01}, "response_time"),
        ({"c_max": float("nan")}, "c_max"),
    ],
)
def test_bad_semi_active_settings_name_the_parameter(kwargs: dict, name: str) -> None:
    with pytest.raises(ParameterError) as e:
        SemiActiveDamper(**kwargs)
    assert e.value.parameter == name


@pytest.mark.parametrize(
    ("make", "name"),
    [
        (lambda: Groundhook(c_ground=-1.0), "c_ground"),
        (lambda: Hybrid(alpha=1.5), "alpha"),
        (lambda: Hybrid(c_sky=float("inf")), "c_sky"),
    ],
)
def test_bad_hook_laws_name_the_parameter(make: object, name: str) -> None:
    with pytest.raises(ParameterError) as e:
        make()  # type: ignore[operator]
    assert e.value.parameter == name


def test_a_c_max_too_stiff_for_the_step_is_refused_by_name() -> None:
    """Compared with: RK4's stability limit for the wheel damped by c_max (c/mu * dt well
    past 2.8): the run is refused before it starts, naming c_max."""
    with pytest.raises(ParameterError) as e:
        damperx.simulate(CAR, Skyhook(), ROAD, speed=20.0, duration=0.1, dt=1e-3,
                         actuator=SemiActiveDamper(300.0, 400_000.0))  # fmt: skip
    assert e.value.parameter == "c_max"


def test_a_replay_is_its_row_with_a_lagged_valve() -> None:
    """Compared with: the batch's own row (the replay contract, here through the lagged
    coefficient states and the clip statistics), and the lane width (lanes=1 against 8)."""
    dev = SemiActiveDamper(300.0, 3000.0, response_time=0.015)
    kw = dict(n_roads=3, seed=9, duration=0.5, actuator=dev)
    b = damperx.batch(CAR, LMFC(), ROAD, **kw)
    one = damperx.batch(CAR, LMFC(), ROAD, lanes=1, **kw)
    cols = [c for c in b.metrics.columns if c not in ("comfort", "divergence")]
    np.testing.assert_array_equal(b.metrics[cols].to_numpy(float), one.metrics[cols].to_numpy(float))
    run = b.replay(1)
    for c in ("seat_aw", "clip_fraction_fl", "damper_power_rr", "force_rms_fl"):
        assert run.metrics[c] == b.metrics.loc[1, c]
