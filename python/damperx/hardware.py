"""Deprecated alias of :mod:`damperx.actuator` (the engine's name for actuators and sensors);
it will be removed in the next release. Importing it warns (``DeprecationWarning``)."""

import warnings

from .actuator import *  # noqa: F403 - the whole renamed module, as it was
from .actuator import __all__  # noqa: F401

warnings.warn("damperx.hardware is deprecated: it is now damperx.actuator", DeprecationWarning,
              stacklevel=2)  # fmt: skip
