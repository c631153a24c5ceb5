"""The engine's facts, as Python values: names, units and constants that the Rust engine
defines and ``_native`` exports (none is written out in Python). Every module that needs one
imports it from here, so each has one Python name."""

from __future__ import annotations

from . import _native

__all__ = [
    "STATE_NAMES", "STATE_UNITS", "CORNERS", "INPUT_NAMES", "DEFAULT_SEAT", "RECORDABLE",
    "WEIGHTINGS", "K_PITCH", "K_ROLL", "COMFORT_BAND_EDGES", "COMFORT_LABELS", "ISO8608_N0",
    "ISO8608_CLASSES", "ISO8608_DEFAULT_WAVINESS", "ISO8608_DEFAULT_N_MIN", "ISO8608_DEFAULT_N_MAX",
    "TYRE_MODELS", "DEFAULT_WARMUP", "METRIC_NAMES", "METRIC_GROUPS",
]  # fmt: skip

#: The 14 plant states in MODEL.md's order and their SI units (m, m/s, rad, rad/s).
STATE_NAMES: tuple[str, ...] = tuple(_native.STATE_NAMES)
STATE_UNITS: tuple[str, ...] = tuple(_native.STATE_UNITS)
#: Corner names in the engine's order: every per-corner array and column follows it.
CORNERS: tuple[str, ...] = tuple(_native.CORNERS)
#: The closed loop's inputs ``w`` in order: road heights and vertical velocities (m, m/s) per
#: corner, the demands (heave m, pitch and roll rad) and their rates.
INPUT_NAMES: tuple[str, ...] = tuple(_native.INPUT_NAMES)
#: Driver's seat of a left-hand-drive saloon, m ahead of and to the left of the CG.
DEFAULT_SEAT: tuple[float, float] = (float(_native.DEFAULT_SEAT[0]),
                                     float(_native.DEFAULT_SEAT[1]))  # fmt: skip
#: The warm-up, s, of a batch on a random road whose runs may hold a start-up transient (from
#: rest, or a non-linear car); none where every run starts exactly stationary.
DEFAULT_WARMUP: float = float(_native.DEFAULT_WARMUP)
#: The engine's metric columns in row order, and the group each is streamed in (``body``,
#: ``corners``, ``power``, ``comfort``, ``saturation``, ``limits``, ``dampers``): a batch given
#: ``metrics=[...]`` streams only its columns' groups (and ``limits``, which the model-validity
#: check reads).
METRIC_GROUPS: dict[str, str] = dict(_native.metric_groups())
METRIC_NAMES: tuple[str, ...] = tuple(METRIC_GROUPS)
#: Quantities ``record=`` accepts, with their widths.
RECORDABLE: dict[str, int] = dict(_native.RECORDABLE)
#: ISO 2631-1 frequency weightings, by their canonical names.
WEIGHTINGS: tuple[str, ...] = tuple(_native.WEIGHTINGS)
#: ISO 2631-1 multiplying factors for pitch and roll in the vibration total value, m/rad.
K_PITCH: float = float(_native.K_PITCH)
K_ROLL: float = float(_native.K_ROLL)
#: Edges (m/s^2) between the ISO 2631-1 Annex C comfort bands, and the bands' labels
#: (mildest first: band ``i`` lies below ``COMFORT_BAND_EDGES[i]``).
COMFORT_BAND_EDGES: tuple[float, ...] = tuple(_native.COMFORT_BAND_EDGES)
COMFORT_LABELS: tuple[str, ...] = tuple(_native.comfort_labels())
#: ISO 8608's reference wavenumber n0, cycle/m, and each class's Gd(n0), m^3; the default
#: waviness and band (cycle/m) of a random road.
ISO8608_N0: float = float(_native.ISO8608_N0)
ISO8608_DEFAULT_WAVINESS: float = float(_native.ISO8608_DEFAULT_WAVINESS)
ISO8608_DEFAULT_N_MIN: float = float(_native.ISO8608_DEFAULT_N_MIN)
ISO8608_DEFAULT_N_MAX: float = float(_native.ISO8608_DEFAULT_N_MAX)
ISO8608_CLASSES: dict[str, float] = dict(_native.ISO8608_CLASSES)
#: Tyre models ``Vehicle(tyre=...)`` accepts.
TYRE_MODELS: tuple[str, ...] = tuple(_native.TYRE_MODELS)
