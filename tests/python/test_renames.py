"""One name per concept (issue 10): the renamed names keep working for one release, each with
a DeprecationWarning, and give the very objects or values the new names give.

Compared with: the new names themselves (the alias must be the same object or the same array),
and the engine's metric columns (every old ``tire_*`` column maps to a ``tyre_*`` column that
exists)."""

from __future__ import annotations

import importlib
import sys

import numpy as np
import pytest

import damperx


def test_old_module_attributes_are_the_renamed_modules() -> None:
    with pytest.warns(DeprecationWarning, match="damperx.comfort"):
        assert damperx.iso2631 is damperx.comfort
    with pytest.warns(DeprecationWarning, match="damperx.actuator"):
        assert damperx.hardware is damperx.actuator


@pytest.mark.parametrize("old, new", [("iso2631", "comfort"), ("hardware", "actuator")])
def test_importing_an_old_module_warns_and_reexports_everything(old: str, new: str) -> None:
    sys.modules.pop(f"damperx.{old}", None)
    with pytest.warns(DeprecationWarning, match=f"damperx.{new}"):
        mod = importlib.import_module(f"damperx.{old}")
    target = importlib.import_module(f"damperx.{new}")
    assert mod.__all__ == target.__all__
    for name in target.__all__:
        assert getattr(mod, name) is getattr(target, name)
    sys.modules.pop(f"damperx.{old}", None)  # the next import warns again


def test_run_tire_force_is_tyre_load() -> None:
    run = damperx.simulate(damperx.Vehicle(), damperx.PD(), damperx.BumpRoad(height=0.01), speed=20.0,
                           duration=0.5)  # fmt: skip
    with pytest.warns(DeprecationWarning, match="tyre_load"):
        old = run.tire_force
    assert old is run.tyre_load


def test_old_record_name_and_trace_key() -> None:
    kw = dict(n_roads=2, seed=1, duration=0.2, progress=False)
    new = damperx.batch(damperx.Vehicle(), damperx.PD(), damperx.BumpRoad(height=0.01),
                        record=["tyre_load"], **kw)  # fmt: skip
    with pytest.warns(DeprecationWarning, match="'tire_force' is deprecated"):
        old = damperx.batch(damperx.Vehicle(), damperx.PD(), damperx.BumpRoad(height=0.01),
                            record=["tire_force"], **kw)  # fmt: skip
    assert list(old.traces) == ["tyre_load"]
    with pytest.warns(DeprecationWarning):
        np.testing.assert_array_equal(old.traces["tire_force"], new.traces["tyre_load"])


def test_every_old_metric_name_maps_to_an_engine_column() -> None:
    b = damperx.batch(damperx.Vehicle(), damperx.PD(), damperx.BumpRoad(height=0.01),
                      n_roads=1, duration=0.2, progress=False)  # fmt: skip
    old = [k for k in damperx.RENAMED if k.startswith("tire_load_") and k.count("_") == 3]
    assert len(old) == 12  # rms, peak, ratio at four corners
    for name in old:
        assert damperx.RENAMED[name] in b.metrics.columns
        assert name not in b.metrics.columns
        with pytest.warns(DeprecationWarning, match=name):
            assert damperx.metric_unit(name) == damperx.metric_unit(damperx.RENAMED[name])
    renamed_back = b.metrics.rename(columns={v: k for k, v in damperx.RENAMED.items()})
    assert "tire_load_rms_fl" in renamed_back.columns  # the documented way back


def test_old_linear_output_name() -> None:
    out = damperx.linear.outputs(damperx.Vehicle(), damperx.PD())
    with pytest.warns(DeprecationWarning, match="tyre_load_rl"):
        assert out.index("tire_load_rl") == out.index("tyre_load_rl")
