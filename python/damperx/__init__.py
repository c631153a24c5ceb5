"""damperx: fast, trustworthy simulation of active vehicle suspension.

The 7-DOF full car of "Active Damper Control System Based on LMFC" (MODEL.md), integrated by
RK4 in a Rust engine, with passive, PD and LMFC-PD control over two-track roads.
"""

from . import crg, iso2631, labelled, linear, plot, roads, roughness, seeding, units
from .compare import Comparison, compare
from .batch import DEFAULT_SEAT, RECORDABLE, Batch, Traces, batch
from .units import METRIC_UNITS, metric_unit
from ._native import DEFAULT_NOISE_BANDWIDTH, MIN_STEPS_PER_PERIOD, STABILITY_TOLERANCE, __version__
from .controllers import LMFC, PD, Passive, Reference, Skyhook, StateFeedback, lqr
from .hardware import Actuator, SensorNoise
from .errors import (
    DamperxError,
    DivergenceError,
    NonStationaryWarning,
    ModelValidityWarning,
    MissingDependencyError,
    ParameterError,
    StepSizeError,
    TooLargeError,
    UnstableDesignError,
)
from .roads import BumpRoad, FlatRoad, ISO8608Road, ProfileRoad, RoadExtentWarning, SineRoad
from .run import CORNERS, STATE_NAMES, Run, simulate
from .vehicle import Vehicle

__all__ = [
    "__version__",
    "MIN_STEPS_PER_PERIOD",
    "DEFAULT_NOISE_BANDWIDTH",
    "STABILITY_TOLERANCE",
    "Vehicle",
    "Passive",
    "PD",
    "LMFC",
    "Reference",
    "Skyhook",
    "StateFeedback",
    "lqr",
    "Actuator",
    "SensorNoise",
    "FlatRoad",
    "SineRoad",
    "BumpRoad",
    "ProfileRoad",
    "ISO8608Road",
    "RoadExtentWarning",
    "NonStationaryWarning",
    "batch",
    "Batch",
    "DEFAULT_SEAT",
    "RECORDABLE",
    "metric_unit",
    "METRIC_UNITS",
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
    "iso2631",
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
    "MissingDependencyError",
]
from .optimize import OptimizeResult, evaluate, optimize, pareto
from .store import StoreIncompleteError, StoreMismatchError, load
from .sweep import Study, SweepResult, read_study, sweep

__all__ += [
    "sweep",
    "Study",
    "SweepResult",
    "read_study",
    "load",
    "StoreMismatchError",
    "StoreIncompleteError",
    "optimize",
    "pareto",
    "evaluate",
    "OptimizeResult",
]

# The SIMD path batches run on, chosen at run time (DAMPERX_SIMD forces one; issue 12).
from ._native import build_info

__all__ += ["build_info"]
