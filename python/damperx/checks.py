"""Checks shared by every layer, and the native-handle contract of damperx's input objects.

A car, a controller and a fixed road are validated by the engine itself when they are made:
the engine builds its own object from them (``_native.Vehicle``, ``_native.Controller``,
``_native.Road``) and every later call (a run, a batch, a state space) is handed that object,
so nothing is parsed or checked twice. :class:`NativeHandle` keeps it beside the Python fields.
"""

from __future__ import annotations

from typing import Any

__all__ = ["NativeHandle"]


class NativeHandle:
    """Mixin of the objects that carry an engine-side twin.

    Subclasses define ``_build_native()`` (the engine object of their fields; raising the
    engine's error for invalid ones) and call :meth:`_to_native` once when made, so bad input
    fails there. The twin is not part of equality, hashing or the repr (it is no dataclass
    field), and a pickle leaves it out: it is rebuilt from the fields on first use after
    loading (a process pool or Dask worker gets plain Python objects).
    """

    __slots__ = ()

    def _build_native(self) -> Any:
        raise NotImplementedError

    def _to_native(self) -> Any:
        """The engine's validated object for this value (built on first use, then kept)."""
        state = self.__dict__
        handle = state.get("_native")
        if handle is None:
            handle = state["_native"] = self._build_native()
        return handle

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        state.pop("_native", None)
        return state
