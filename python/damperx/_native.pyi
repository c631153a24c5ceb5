"""Type stubs of damperx's private native module (the thin PyO3 binding of the Rust engine).

Specs are the TypedDicts below, built by the public classes (``_spec()``); a car, a
controller and a fixed road become native handles (``Vehicle``, ``Controller``, ``Road``),
validated once when the Python object is made and passed to every later call. Every engine
error is raised as a ``damperx.errors`` exception. ``python -m mypy.stubtest damperx._native``
checks these stubs against the module.
"""

from collections.abc import Callable, Sequence
from typing import Any, Literal, TypedDict, final

import numpy as np
import numpy.typing as npt

F64 = npt.NDArray[np.float64]
C128 = npt.NDArray[np.complex128]

# The module's runtime names; the TypedDicts and aliases below exist only for type checkers
# (listed in .ci/stubtest-allowlist).
__all__ = [
    "Vehicle", "Controller", "Road", "Damper",
    "road_grid", "coherency", "road_lines", "check_actuator", "check_sensor_noise", "check_reference",
    "simulate", "check_batch", "batch", "replay", "interpolation_gain", "footprint_gain",
    "state_space", "eigenvalues", "force_input", "control_plant",
    "comfort_labels", "metric_units", "metric_groups", "comfort_reaction", "weighting_response",
    "weighting_apply", "weighting_metrics", "comfort_of_accels", "build_info",
    "__version__", "STATE_NAMES", "STATE_UNITS", "CORNERS", "INPUT_NAMES", "DEFAULT_SEAT",
    "DEFAULT_WARMUP",
    "RECORDABLE", "WEIGHTINGS", "K_PITCH", "K_ROLL", "COMFORT_BAND_EDGES", "DEFAULT_ROAD_LENGTH", "GRID_PER_WAVELENGTH",
    "NONSTATIONARY_SHARE", "MIN_STEPS_PER_PERIOD", "DEFAULT_NOISE_BANDWIDTH",
    "STABILITY_TOLERANCE", "TYRE_MODELS", "DEFAULT_BUMP_STOP_STIFFNESS", "ISO8608_CLASSES",
    "ISO8608_N0", "ISO8608_DEFAULT_WAVINESS", "ISO8608_DEFAULT_N_MIN", "ISO8608_DEFAULT_N_MAX", "LTI_MEASUREMENTS", "LTI_MAX_ORDER",
]  # fmt: skip

__version__: str
STATE_NAMES: list[str]
STATE_UNITS: list[str]
CORNERS: list[str]
INPUT_NAMES: list[str]
DEFAULT_SEAT: tuple[float, float]
DEFAULT_WARMUP: float
RECORDABLE: list[tuple[str, int]]
WEIGHTINGS: list[str]
K_PITCH: float
K_ROLL: float
COMFORT_BAND_EDGES: list[float]
DEFAULT_ROAD_LENGTH: float
GRID_PER_WAVELENGTH: float
NONSTATIONARY_SHARE: float
MIN_STEPS_PER_PERIOD: float
DEFAULT_NOISE_BANDWIDTH: float
STABILITY_TOLERANCE: float
TYRE_MODELS: list[str]
DEFAULT_BUMP_STOP_STIFFNESS: float
ISO8608_CLASSES: list[tuple[str, float]]
ISO8608_N0: float
LTI_MEASUREMENTS: list[tuple[str, str]]
LTI_MAX_ORDER: int
ISO8608_DEFAULT_WAVINESS: float
ISO8608_DEFAULT_N_MIN: float
ISO8608_DEFAULT_N_MAX: float

# ----- specs ----------------------------------------------------------------------------------

class VehicleSpec(TypedDict):
    """``dataclasses.asdict(damperx.Vehicle(...))``, SI units."""

    ms: float
    mu: float | tuple[float, float]
    ksf: float
    ksr: float
    kt: float | tuple[float, float]
    ixx: float
    iyy: float
    a: float
    b: float
    track: float
    csf: float
    csr: float
    ct: float | tuple[float, float]
    tyre: str
    travel_limit: float | None
    bump_stop_stiffness: float
    arb_front: float
    arb_rear: float
    tyre_footprint: float
    damper_front: DamperSpec | None
    damper_rear: DamperSpec | None

class DamperSpec(TypedDict):
    """``dataclasses.asdict(damperx.Damper(...))``: the table, m/s and N."""

    velocity: list[float] | tuple[float, ...]
    force: list[float] | tuple[float, ...]

class PassiveSpec(TypedDict):
    kind: Literal["passive"]

class PDSpec(TypedDict):
    kind: Literal["pd"]
    kp: float
    kd: float

class LMFCSpec(TypedDict):
    kind: Literal["lmfc"]
    kp: float
    kd: float
    am: float
    bm: float
    km: float

class SkyhookSpec(TypedDict):
    kind: Literal["skyhook"]
    c_sky: float

class StateFeedbackSpec(TypedDict):
    kind: Literal["state_feedback"]
    k: F64

class LTISpec(TypedDict):
    """``damperx.LTIController``: dxc = a xc + b y, u = c xc + d y."""

    kind: Literal["lti"]
    a: F64
    b: F64
    c: F64
    d: F64
    measurements: list[str]
    outputs: Literal["forces", "modes"]

ControllerSpec = PassiveSpec | PDSpec | LMFCSpec | SkyhookSpec | StateFeedbackSpec | LTISpec

class FlatSpec(TypedDict):
    kind: Literal["flat"]

class SineSpec(TypedDict):
    kind: Literal["sine"]
    amplitude: float
    wavelength: float
    phase_deg: float

class BumpSpec(TypedDict):
    kind: Literal["bump"]
    height: float
    ramp: float
    top: float
    start: float
    left: bool
    right: bool

class ProfileSpec(TypedDict):
    kind: Literal["profile"]
    x: F64
    left: F64
    right: F64

RoadSpec = FlatSpec | SineSpec | BumpSpec | ProfileSpec

class ISO8608Spec(TypedDict):
    """An ISO 8608 random road; ``track_width`` NaN when none is given."""

    kind: Literal["iso8608"]
    road_class: str
    waviness: float
    n_min: float
    n_max: float
    coherence: str
    track_width: float
    length: float

class ActuatorSpec(TypedDict):
    saturation: float | None
    bandwidth: float | None
    rate_limit: float | None

class _SensorNoiseRequired(TypedDict):
    std: list[float]
    bandwidth: float

class SensorNoiseSpec(_SensorNoiseRequired, total=False):
    seed: int

class HardwareSpec(TypedDict):
    actuator: ActuatorSpec | None
    sensor_noise: SensorNoiseSpec | None

class _BatchRequired(TypedDict):
    vehicles: list[Vehicle]
    controllers: list[Controller]
    speeds: list[float]
    road: Road | ISO8608Spec
    seed: int
    n_roads: int
    first_road: int
    duration: float
    dt: float
    warmup: float | None
    start: str
    seat: tuple[float, float]
    record: list[str]
    decimate: int
    lanes: int

class BatchSpec(_BatchRequired, total=False):
    hardware: HardwareSpec | None
    resolved_start: str
    metrics: list[str] | None

class NonStationary(TypedDict):
    re: float
    im: float
    time_constant: float
    frequency: float
    share: float
    reason: str
    mode: str

class _BatchNotesRequired(TypedDict):
    start: str
    warmup: float
    metric_groups: list[str]
    nonstationary: NonStationary | None
    distance: float

class BatchNotes(_BatchNotesRequired, total=False):
    road_length: float
    grid_dx: float

# ----- native handles -------------------------------------------------------------------------

@final
class Vehicle:
    def __new__(cls, spec: VehicleSpec) -> Vehicle: ...
    def static_wheel_load(self) -> list[float]: ...

@final
class Damper:
    def __new__(cls, velocity: list[float], force: list[float]) -> Damper: ...
    @staticmethod
    def linear(c: float) -> Damper: ...
    @staticmethod
    def bilinear(
        c_compression: float,
        c_rebound: float,
        knee_velocity: float | None = None,
        c_compression_high: float | None = None,
        c_rebound_high: float | None = None,
    ) -> Damper: ...
    @property
    def velocity(self) -> list[float]: ...
    @property
    def force(self) -> list[float]: ...
    def force_at(self, v: F64) -> F64: ...
    def small_signal_rate(self) -> float: ...
    def gaussian_rate(self, sigma: float) -> float: ...
    def gaussian_mean_force(self, sigma: float) -> float: ...
    def is_linear(self) -> bool: ...
    def max_slope(self) -> float: ...
    def hinges(self) -> tuple[float, float, list[tuple[float, float]], list[tuple[float, float]]]: ...

@final
class Controller:
    def __new__(cls, spec: ControllerSpec) -> Controller: ...
    def lmfc_law(self) -> tuple[list[float], list[float]] | None: ...
    def to_lti(self, vehicle: Vehicle) -> LTISpec: ...
    @property
    def order(self) -> int: ...

@final
class Road:
    def __new__(cls, spec: RoadSpec) -> Road: ...
    def resample(self, dx: float) -> tuple[F64, F64, F64]: ...

# ----- entry points ---------------------------------------------------------------------------

def check_reference(t: F64, values: F64) -> None: ...
def check_actuator(actuator: ActuatorSpec) -> None: ...
def check_sensor_noise(sensor_noise: SensorNoiseSpec) -> None: ...
def road_grid(road: ISO8608Spec) -> tuple[float, int]: ...
def coherency(road: ISO8608Spec, n: F64) -> F64: ...
def road_lines(road: ISO8608Spec, seed: int, road_index: int) -> tuple[float, F64, C128, C128]: ...
def check_batch(spec: BatchSpec) -> BatchNotes: ...
def simulate(
    vehicle: Vehicle,
    controller: Controller,
    road: Road,
    speed: float,
    duration: float,
    dt: float,
    reference: tuple[F64, F64] | None = None,
    initial_state: F64 | None = None,
    hardware: HardwareSpec | None = None,
    start: str = "rest",
) -> dict[str, F64]: ...
def state_space(
    vehicle: Vehicle, controller: Controller, hardware: HardwareSpec | None = None
) -> dict[str, F64]: ...
def eigenvalues(
    vehicle: Vehicle, controller: Controller, hardware: HardwareSpec | None = None
) -> list[tuple[float, float]]: ...
def force_input(vehicle: Vehicle) -> F64: ...
def control_plant(
    vehicle: Vehicle, controller: Controller, measurements: list[str]
) -> dict[str, F64]: ...
def interpolation_gain(n: F64, dx: float) -> F64: ...
def footprint_gain(n: F64, length: float) -> F64: ...
def batch(
    spec: BatchSpec, threads: int | None = None, progress: Callable[[int], None] | None = None
) -> dict[str, Any]: ...
def replay(spec: BatchSpec, road: int) -> dict[str, Any]: ...
def comfort_labels() -> list[str]: ...
def metric_units() -> list[tuple[str, str | None]]: ...
def metric_groups() -> list[tuple[str, str]]: ...
def comfort_reaction(a_v: float) -> str: ...
def weighting_response(name: str, f: F64) -> tuple[list[float], list[float]]: ...
def weighting_apply(signal: F64, fs: float, name: str) -> F64: ...
def weighting_metrics(signal: F64, fs: float, name: str) -> dict[str, float]: ...
def comfort_of_accels(
    body_accel: F64,
    dt: float,
    seat: tuple[float, float],
    warmup: float,
    filter_start: Sequence[float] | None = None,
) -> dict[str, float]: ...

class BuildInfo(TypedDict):
    simd: Literal["sse2", "avx2", "avx512"]
    simd_supported: list[str]
    simd_env: str | None
    lanes: int
    version: str
    target_arch: str
    compiled_features: list[str]

def build_info() -> BuildInfo: ...
