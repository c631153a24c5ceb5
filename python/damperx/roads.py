"""Two-track roads. Front wheels see a track at ``x = v t``, the rear wheels at ``x - L``."""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import _native
from .checks import NativeHandle
from .crg import read_crg
from .errors import check_real, param_error
from .facts import ISO8608_DEFAULT_N_MAX, ISO8608_DEFAULT_N_MIN, ISO8608_DEFAULT_WAVINESS
# Roughness of measured profiles (numpy/scipy statistics, in their own module), shown here.
from .roughness import ISO8608Fit, fit_iso8608, iri

__all__ = [
    "FlatRoad", "SineRoad", "BumpRoad", "ProfileRoad", "RoadExtentWarning", "ISO8608Road",
    "iri", "fit_iso8608", "ISO8608Fit",
]  # fmt: skip


class _FixedRoad(NativeHandle):
    """A road the same for every run: its spec (``_spec()``, the engine's ``{"kind": ...}``)
    and the engine's validated twin built from it."""

    __slots__ = ()

    def _spec(self) -> dict[str, Any]:
        raise NotImplementedError

    def _build_native(self) -> Any:
        return _native.Road(self._spec())


@dataclass(frozen=True)
class FlatRoad(_FixedRoad):
    """A perfectly flat road."""

    def _spec(self) -> dict[str, Any]:
        return {"kind": "flat"}


@dataclass(frozen=True)
class SineRoad(_FixedRoad):
    """Sinusoidal two-track road: ``left = A sin(2 pi x / wavelength)``,
    ``right = A sin(2 pi x / wavelength - phase)``.

    Parameters
    ----------
    amplitude : float
        A, m (>= 0).
    wavelength : float
        m (> 0).
    phase_deg : float
        Phase lag of the right track, degrees: 0 symmetric (heave), 180 anti-symmetric (roll).
    """

    amplitude: float = 0.05
    wavelength: float = 20.0
    phase_deg: float = 90.0

    def __post_init__(self) -> None:
        for name in ("amplitude", "wavelength", "phase_deg"):
            object.__setattr__(self, name, check_real(name, getattr(self, name)))
        self._to_native()

    def _spec(self) -> dict[str, Any]:
        return {
            "kind": "sine",
            "amplitude": self.amplitude,
            "wavelength": self.wavelength,
            "phase_deg": self.phase_deg,
        }


@dataclass(frozen=True)
class BumpRoad(_FixedRoad):
    """Isolated trapezoidal bump (paper Fig. 4), metres.

    Rises linearly over ``ramp`` from ``start``, stays at ``height`` for ``top``, falls over
    ``ramp``. On both tracks unless ``left`` or ``right`` is False.

    Parameters
    ----------
    height : float
        m (negative for a pothole).
    ramp : float
        Length of each ramp, m (> 0).
    top : float
        Length of the flat top, m (>= 0).
    start : float
        Position of the bump's foot, m; the front axle starts at x = 0.
    left, right : bool
        Which tracks carry the bump.
    """

    height: float = 0.05
    ramp: float = 0.5
    top: float = 1.0
    start: float = 2.0
    left: bool = True
    right: bool = True

    def __post_init__(self) -> None:
        for name in ("height", "ramp", "top", "start"):
            object.__setattr__(self, name, check_real(name, getattr(self, name)))
        object.__setattr__(self, "left", bool(self.left))
        object.__setattr__(self, "right", bool(self.right))
        self._to_native()

    def _spec(self) -> dict[str, Any]:
        return {
            "kind": "bump",
            "height": self.height,
            "ramp": self.ramp,
            "top": self.top,
            "start": self.start,
            "left": self.left,
            "right": self.right,
        }


class ProfileRoad(_FixedRoad):
    """A measured two-track profile, linearly interpolated, zero outside its extent.

    Its shortest wavelength is twice its smallest sample spacing (the Nyquist wavelength of
    the interpolant), and a run must cross that in at least ``damperx.MIN_STEPS_PER_PERIOD``
    = 8 steps: ``dx_min >= 4 speed dt``, else the run is refused (``ParameterError`` naming
    ``dt``). :meth:`resample` turns a finer profile into a drivable one.

    Parameters
    ----------
    x : array_like, shape (n,)
        Strictly increasing distances, m (n >= 2). The front wheels are at ``x = 0`` at
        ``t = 0``; the rear wheels, a wheelbase behind, see zero before ``x[0]``.
    left, right : array_like, shape (n,)
        Track heights at ``x``, m.
    outside : {"warn", "zero", "error"}, optional
        What a run that drives the front wheels past ``x[-1]`` gets: the road is 0 there in
        every case; ``"warn"`` (default) says so with a :class:`RoadExtentWarning`, ``"zero"``
        accepts it silently (a profile followed by flat road), ``"error"`` refuses the run
        with a ``ParameterError`` naming ``duration``.
    """

    def __init__(self, x: Any, left: Any, right: Any, outside: str = "warn") -> None:
        self.x = np.ascontiguousarray(x, dtype=np.float64).reshape(-1)
        self.left = np.ascontiguousarray(left, dtype=np.float64).reshape(-1)
        self.right = np.ascontiguousarray(right, dtype=np.float64).reshape(-1)
        if outside not in _OUTSIDE:
            raise param_error(
                "outside",
                f"outside = {outside!r} is invalid: expected one of "
                f"{_OUTSIDE}",
            )  # fmt: skip
        self.outside = outside
        self._to_native()

    @classmethod
    def from_crg(
        cls,
        path: Any,
        offset: float = 0.0,
        track: float = 1.59,
        outside: str = "warn",
        missing: str = "error",
    ) -> ProfileRoad:
        """The two wheel tracks of an ASAM OpenCRG road surface (see :mod:`damperx.crg`).

        The tracks run along the file's reference line at lateral positions
        ``offset + track/2`` (left) and ``offset - track/2`` (right), m, v positive to the
        left, each interpolated linearly between the long sections; ``x`` is the distance
        along the reference line from the file's first row (so the front wheels start there).

        Parameters
        ----------
        path : str or PathLike
            An OpenCRG file (LRFI, LDFI, KRBI or KDBI data).
        offset : float
            Lateral position of the car's centre line, m.
        track : float
            Distance between the wheel tracks, m (the paper's car: 1.59).
        outside : {"warn", "zero", "error"}
            As for :class:`ProfileRoad`.
        missing : {"error", "interpolate"}
            A missing value (``*`` / NaN) under a track is refused naming its line, or filled
            linearly along the reference line.

        Raises
        ------
        ParameterError
            A malformed file (naming the file and line), tracks outside the surface (naming
            ``offset``), bad ``track`` or ``missing``.
        """
        offset, track = check_real("offset", offset), check_real("track", track)
        if not (np.isfinite(offset) and np.isfinite(track) and track > 0):
            raise param_error(
                "track" if np.isfinite(offset) else "offset",
                f"offset = {offset!r}, track = {track!r}: expected finite, "
                "track > 0 (m)",
            )  # fmt: skip
        if missing not in ("error", "interpolate"):
            raise param_error(
                "missing",
                f"missing = {missing!r} is invalid: expected 'error' "
                "or 'interpolate'",
            )  # fmt: skip
        surface = read_crg(path)
        left, right = surface.tracks(offset + track / 2, offset - track / 2, missing)
        return cls(surface.u - surface.u[0], left, right, outside=outside)

    def _spec(self) -> dict[str, Any]:
        return {"kind": "profile", "x": self.x, "left": self.left, "right": self.right}

    def resample(self, dx: float) -> ProfileRoad:
        """This profile averaged over a moving window of ``dx`` m and resampled every ``dx`` m.

        Each new height, at ``x[0] + k dx`` up to the first point at or past ``x[-1]``, is the
        exact mean of this profile (its linear interpolant, zero outside the extent) over the
        window of length ``dx`` centred there. The average passes a wavelength ``lambda`` by
        ``sinc(dx / lambda)``: 0.9 at ``4 dx``, 0.64 at the new grid's Nyquist wavelength
        ``2 dx``, 0 at ``dx``, so detail the new grid cannot carry is smoothed, not aliased.
        To drive it at ``speed`` with step ``dt``, take ``dx >= 4 speed dt``.

        Returns
        -------
        ProfileRoad
            With the same ``outside`` setting.
        """
        dx = check_real("dx", dx)
        x, left, right = self._to_native().resample(dx)
        return ProfileRoad(x, left, right, outside=self.outside)

    def _check_extent(self, distance: float, stacklevel: int) -> None:
        """Apply ``outside`` to a run whose front wheels travel ``distance`` m."""
        end = float(self.x[-1])
        if distance <= end or self.outside == "zero":
            return
        msg = (f"the run drives the front wheels to {distance:g} m but the profile ends at "
               f"{end:g} m: the road is 0 beyond it")  # fmt: skip
        if self.outside == "error":
            raise param_error("duration", f"duration: {msg} (ProfileRoad(outside='error'))")
        warnings.warn(f"{msg}; ProfileRoad(outside='zero') accepts this silently",
                      RoadExtentWarning, stacklevel=stacklevel)  # fmt: skip

    def __repr__(self) -> str:
        return f"ProfileRoad(n={self.x.size}, x=[{self.x[0]:g}, {self.x[-1]:g}] m)"


class RoadExtentWarning(UserWarning):
    """A run drives past the end of a measured :class:`ProfileRoad`."""


_OUTSIDE = ("warn", "zero", "error")


_COHERENCES = ("isotropic", "independent", "identical")


@dataclass(frozen=True)
class ISO8608Road:
    """Random two-track road of ISO 8608, generated per road from (seed, road number).

    Displacement PSD ``Gd(n) = Gd(n0) (n / n0)^-waviness`` (one-sided, n in cycle/m,
    n0 = 0.1) between ``n_min`` and ``n_max``, ``Gd(n0)`` the class geometric mean
    (A: 16e-6 ... H: 262144e-6 m^3). Left and right tracks are Gaussian, with the PSD each,
    and correlated by ``coherence``:

    - ``"isotropic"`` (default): the coherence of an isotropic surface (Dodds & Robson 1973;
      Kamash & Robson 1978) for tracks ``track_width`` apart, ``rho(n) = 2^(1-nu)/Gamma(nu)
      z^nu K_nu(z)``, ``z = 2 pi n B``, ``nu = waviness/2``;
    - ``"independent"``: uncorrelated tracks; ``"identical"``: the same track twice.

    A road is fixed by the master seed, its road number, these parameters and its
    ``length``, never by the car, speed, step or duration: every point of a study drives the
    same roads, sampled wherever its car needs them. Each road is a comb of spectral lines
    ``1 / length`` apart with complex Gaussian amplitudes and one random offset of the comb per
    road, so ensemble statistics equal those of the continuous spectrum exactly; the engine
    synthesises it on a grid of spacing :attr:`grid_dx` and the car drives the grid's linear
    interpolant (PSD factor :func:`damperx.linear.interpolation_gain`). The rear wheels see
    the front's tracks delayed by L/v, as for every road. A batch started from rest fades
    the road in (raised cosine) over the first half of the warm-up; started stationary (the
    default where the loop is stable) it drives the road as it is from t = 0.

    Parameters
    ----------
    road_class : str
        "A" (very good) to "H" (very poor).
    waviness : float
        w, in [1, 4]; 2 by default.
    n_min, n_max : float
        Band, cycle/m (0.011 to 2.83 by default).
    coherence : str
        "isotropic", "independent" or "identical".
    track_width : float, optional
        Distance between the wheel tracks, m, for the isotropic coherence; the car's
        ``track`` when None.
    length : float
        Length of each road, m (1000 by default, at least ``4 / n_min``). A run that drives
        farther sees the road's lines again (it repeats, phase-rotated): a batch warns
        (``RoadExtentWarning``).
    """

    road_class: str = "C"
    waviness: float = ISO8608_DEFAULT_WAVINESS
    n_min: float = ISO8608_DEFAULT_N_MIN
    n_max: float = ISO8608_DEFAULT_N_MAX
    coherence: str = "isotropic"
    track_width: float | None = None
    length: float = _native.DEFAULT_ROAD_LENGTH

    def __post_init__(self) -> None:
        if not isinstance(self.road_class, str):
            raise param_error(
                "road_class",
                f"road_class = {self.road_class!r} is invalid: expected A-H",
            )
        object.__setattr__(self, "road_class", self.road_class.upper())
        for name in ("waviness", "n_min", "n_max", "length"):
            object.__setattr__(self, name, check_real(name, getattr(self, name)))
        if self.coherence not in _COHERENCES:
            raise param_error(
                "coherence",
                f"coherence = {self.coherence!r} is invalid: expected one of {_COHERENCES}",
            )
        if self.track_width is not None:
            object.__setattr__(self, "track_width", check_real("track_width", self.track_width))
        # the road's grid checks the spec and the length at once
        _native.road_grid(self._spec(1.59 if self.track_width is None else None))

    @property
    def grid_dx(self) -> float:
        """Spacing of the grid the engine synthesises this road on, m (set by ``n_max`` and
        ``length`` alone)."""
        return float(_native.road_grid(self._spec(1.59))[0])

    def _spec(self, track: float | None = None) -> dict[str, Any]:
        """The engine's spec of this road for a car of track ``track`` (m): random roads stay
        a spec, not a native handle, since the isotropic coherence takes the car's track."""
        width = self.track_width if self.track_width is not None else track
        return {
            "kind": "iso8608",
            "road_class": self.road_class,
            "waviness": self.waviness,
            "n_min": self.n_min,
            "n_max": self.n_max,
            "coherence": self.coherence,
            "track_width": float("nan") if width is None else float(width),
            "length": self.length,
        }
