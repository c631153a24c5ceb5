"""Parameter studies: a base scenario plus axes (:class:`Study`), run as a resumable sweep
(:func:`sweep`) into a Parquet store (:func:`load`), and gain optimisation on seeded roads
(:func:`optimize`, :func:`pareto`).

One module per concept, each importing only from those below it: ``schema`` (the study TOML's
sections, keys and their normalisation) over ``sampling`` (seeded draws of ranges);
``workers`` (what runs one chunk); ``study`` (:class:`Study`: points, checks, plan); ``store``
(the persistent store); ``driver`` (:func:`sweep`) and ``optimize``. ``damperx.sweep``,
``damperx.load``, ``damperx.optimize`` ... are these same objects.
"""

from .driver import SweepInterrupted, SweepResult, sweep
from .optimize import TABLE2, OptimizeResult, evaluate, optimize, pareto
from .schema import EXAMPLE_STUDY, config_help
from .store import StoreIncompleteError, StoreMismatchError, load
from .study import Study, read_study

__all__ = [
    "Study",
    "read_study",
    "sweep",
    "SweepResult",
    "SweepInterrupted",
    "load",
    "StoreMismatchError",
    "StoreIncompleteError",
    "optimize",
    "pareto",
    "evaluate",
    "OptimizeResult",
    "TABLE2",
    "EXAMPLE_STUDY",
    "config_help",
]
