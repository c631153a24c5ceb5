"""damperx: fast, trustworthy simulation of active vehicle suspension.

The 7-DOF full car of "Active Damper Control System Based on LMFC" (MODEL.md), integrated by
RK4 in a Rust engine, with passive, PD and LMFC-PD control over two-track roads.
"""

import warnings

from . import (
    actuator,
    comfort,
    crg,
    damper,
    facts,
    labelled,
    linear,
    plot,
    preview,
    roads,
    roughness,
    seeding,
    units,
)
from .compare import Comparison, compare
from .batch import Batch, Traces, batch
from .facts import DEFAULT_SEAT, DEFAULT_WARMUP, METRIC_GROUPS, METRIC_NAMES, RECORDABLE
from .units import METRIC_UNITS, RENAMED, metric_unit
from ._native import DEFAULT_NOISE_BANDWIDTH, MIN_STEPS_PER_PERIOD, STABILITY_TOLERANCE, __version__
from .controllers import LMFC, PD, Groundhook, Hybrid, Passive, Reference, Skyhook, StateFeedback, lqr
from .controllers import LTI_MAX_ORDER, LTI_MEASUREMENTS, LTIController
from .actuator import Actuator, SemiActiveDamper, SensorNoise
from .errors import (
    DamperxError,
    DatumWarning,
    DivergenceError,
    NonStationaryWarning,
    ModelValidityWarning,
    LinearisationWarning,
    MissingDependencyError,
    ParameterError,
    StepSizeError,
    TooLargeError,
    UnstableDesignError,
)
from .roads import (
    BumpRoad, FlatRoad, ISO8608Road, ProfileRoad, RoadExtentWarning, RoadLines, SineRoad,
)  # fmt: skip
from .run import CORNERS, STATE_NAMES, Run, simulate
from .vehicle import Vehicle
from .damper import Damper

__all__ = [
    "__version__",
    "MIN_STEPS_PER_PERIOD",
    "DEFAULT_NOISE_BANDWIDTH",
    "STABILITY_TOLERANCE",
    "Vehicle",
    "Damper",
    "Passive",
    "PD",
    "LMFC",
    "Reference",
    "Skyhook",
    "Groundhook",
    "Hybrid",
    "StateFeedback",
    "lqr",
    "LTIController",
    "LTI_MEASUREMENTS",
    "LTI_MAX_ORDER",
    "Actuator",
    "SemiActiveDamper",
    "SensorNoise",
    "FlatRoad",
    "SineRoad",
    "BumpRoad",
    "ProfileRoad",
    "ISO8608Road",
    "RoadLines",
    "RoadExtentWarning",
    "NonStationaryWarning",
    "batch",
    "Batch",
    "DEFAULT_SEAT",
    "DEFAULT_WARMUP",
    "RECORDABLE",
    "METRIC_NAMES",
    "METRIC_GROUPS",
    "metric_unit",
    "METRIC_UNITS",
    "RENAMED",
    "Traces",
    "seeding",
    "units",
    "labelled",
    "roads",
    "crg",
    "roughness",
    "simulate",
    "Run",
    "STATE_NAMES",
    "CORNERS",
    "linear",
    "comfort",
    "actuator",
    "facts",
    "plot",
    "compare",
    "Comparison",
    "DamperxError",
    "ParameterError",
    "UnstableDesignError",
    "StepSizeError",
    "TooLargeError",
    "DivergenceError",
    "ModelValidityWarning",
    "LinearisationWarning",
    "DatumWarning",
    "MissingDependencyError",
]
from . import study
from .study import (
    OptimizeResult, Study, StoreIncompleteError, StoreMismatchError, SweepInterrupted,
    SweepResult, evaluate, load, optimize, pareto, read_study, sweep,
)  # fmt: skip

__all__ += [
    "study",
    "sweep",
    "Study",
    "SweepResult",
    "SweepInterrupted",
    "read_study",
    "load",
    "StoreMismatchError",
    "StoreIncompleteError",
    "optimize",
    "pareto",
    "evaluate",
    "OptimizeResult",
]


# Names renamed to one name per concept (the engine's); the old ones still work for one release.
_RENAMED_MODULES = {"iso2631": "comfort", "hardware": "actuator"}


def __getattr__(name: str) -> object:
    """``damperx.iso2631`` and ``damperx.hardware``: deprecated aliases of the renamed modules."""
    if name in _RENAMED_MODULES:
        new = _RENAMED_MODULES[name]
        warnings.warn(f"damperx.{name} is deprecated: it is now damperx.{new}", DeprecationWarning,
                      stacklevel=2)  # fmt: skip
        return globals()[new]
    raise AttributeError(f"module 'damperx' has no attribute {name!r}")

# The SIMD path batches run on, chosen at run time (DAMPERX_SIMD forces one; issue 12).
from ._native import build_info

__all__ += ["build_info"]
