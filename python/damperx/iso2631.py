"""Deprecated alias of :mod:`damperx.comfort` (the engine's name for ISO 2631 comfort); it
will be removed in the next release. Importing it warns (``DeprecationWarning``)."""

import warnings

from .comfort import *  # noqa: F403 - the whole renamed module, as it was
from .comfort import __all__  # noqa: F401

warnings.warn("damperx.iso2631 is deprecated: it is now damperx.comfort", DeprecationWarning,
              stacklevel=2)  # fmt: skip
