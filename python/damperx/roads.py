"""Two-track roads. Front wheels see a track at ``x = v t``, the rear wheels at ``x - L``."""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import _native
from .checks import NativeHandle
from .crg import read_crg
from .errors import DatumWarning, check_int, check_real, param_error
from .facts import ISO8608_DEFAULT_N_MAX, ISO8608_DEFAULT_N_MIN, ISO8608_DEFAULT_WAVINESS
# Roughness of measured profiles (numpy/scipy statistics, in their own module), shown here.
from .roughness import ISO8608Fit, fit_iso8608, iri
from .seeding import SeedLike, master_seed

__all__ = [
    "FlatRoad", "SineRoad", "BumpRoad", "ProfileRoad", "RoadExtentWarning", "ISO8608Road", "RoadLines",
    "iri", "fit_iso8608", "ISO8608Fit", "DATUM_OFFSET_RATIO",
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
    """A measured two-track profile, linearly interpolated, holding its end heights before its
    first and past its last point.

    Its shortest wavelength is twice its smallest sample spacing (the Nyquist wavelength of
    the interpolant), and a run must cross that in at least ``damperx.MIN_STEPS_PER_PERIOD``
    = 8 steps: ``dx_min >= 4 speed dt``, else the run is refused (``ParameterError`` naming
    ``dt``). :meth:`resample` turns a finer profile into a drivable one.

    Every state of a run is a deviation from the car's equilibrium on a road of height 0, so
    the heights are first referenced to a ``datum``: a profile of surveyed elevations (a road
    scan 2.1 m above its survey datum) would otherwise be driven as a road 2.1 m above the
    car. Before ``x[0]`` and past ``x[-1]`` the road is flat at the first and last heights
    (after the datum), so neither axle meets a step the road does not have, and a run from
    rest starts with the car in static equilibrium on the heights under its wheels (0 under
    both axles with ``datum="start"``; else the car is placed on them, and a controller that
    feeds back body position then acts on that offset from t = 0).

    Parameters
    ----------
    x : array_like, shape (n,)
        Strictly increasing distances, m (n >= 2). The front wheels are at ``x = 0`` at
        ``t = 0``, the rear wheels a wheelbase behind.
    left, right : array_like, shape (n,)
        Track heights at ``x``, m, from any datum.
    outside : {"warn", "hold", "error"}, optional
        What a run that drives the front wheels past ``x[-1]`` gets: the road holds its last
        heights there in every case; ``"warn"`` (default) says so with a
        :class:`RoadExtentWarning`, ``"hold"`` accepts it silently (a profile followed by flat
        road), ``"error"`` refuses the run with a ``ParameterError`` naming ``duration``.
        (``"zero"``, its old name, still works, with a ``DeprecationWarning``.)
    datum : {"start", "mean", "plane", "none"}, optional
        What the heights are measured from: ``"start"`` (default) each track's height at
        ``x = 0``, where the front wheels start (the first height when the profile starts
        later); ``"mean"`` each track's mean over the samples; ``"plane"`` the least-squares
        plane through both tracks, ``a + g x`` on the mean of the tracks plus half the
        constant cross-offset ``c`` on the left and minus it on the right (grade and
        cross-slope, which a linear ride model should not see as excitation); ``"none"`` the
        heights as given, with a :class:`damperx.DatumWarning` when their mean lies more than
        :data:`DATUM_OFFSET_RATIO` standard deviations from 0. :attr:`left` and
        :attr:`right` hold the heights after the datum. :func:`iri` and
        :func:`fit_iso8608` do not depend on it (the IRI sees slopes relative to their
        start, the PSD fit detrends).
    """

    def __init__(self, x: Any, left: Any, right: Any, outside: str = "warn",
                 datum: str = "start") -> None:  # fmt: skip
        self._setup(x, left, right, outside, datum, stacklevel=3)

    def _setup(self, x: Any, left: Any, right: Any, outside: str, datum: str,
               stacklevel: int) -> None:  # fmt: skip
        x = np.ascontiguousarray(x, dtype=np.float64).reshape(-1)
        left = np.ascontiguousarray(left, dtype=np.float64).reshape(-1)
        right = np.ascontiguousarray(right, dtype=np.float64).reshape(-1)
        self.outside = _outside(outside, stacklevel + 1)
        if datum not in _DATUMS:
            raise param_error(
                "datum",
                f"datum = {datum!r} is invalid: expected one of {_DATUMS}",
            )
        self.datum = datum
        # The engine checks the arrays (shape, finite, increasing x) and names the bad entry,
        # before the datum mixes the entries.
        _native.Road({"kind": "profile", "x": x, "left": left, "right": right})
        self.x = x
        self.left, self.right = _referenced(x, left, right, datum)
        if datum == "none":
            _warn_offset(left, right, stacklevel + 1)
        self._to_native()

    @classmethod
    def _of_heights(cls, x: Any, left: Any, right: Any, outside: str, datum: str) -> ProfileRoad:
        """A profile of heights already referenced to ``datum`` (a study worker's copy, a
        resampled profile): the arrays are taken as they are, bit for bit."""
        road = cls.__new__(cls)
        road.x = np.ascontiguousarray(x, dtype=np.float64).reshape(-1)
        road.left = np.ascontiguousarray(left, dtype=np.float64).reshape(-1)
        road.right = np.ascontiguousarray(right, dtype=np.float64).reshape(-1)
        road.outside = _outside(outside, 3)
        road.datum = datum
        road._to_native()
        return road

    @classmethod
    def from_crg(
        cls,
        path: Any,
        offset: float = 0.0,
        track: float = 1.59,
        outside: str | None = None,
        missing: str = "error",
        datum: str = "start",
    ) -> ProfileRoad:
        """The two wheel tracks of an ASAM OpenCRG road surface (see :mod:`damperx.crg`).

        The tracks run along the file's reference line at lateral positions
        ``offset + track/2`` (left) and ``offset - track/2`` (right), m, v positive to the
        left, each interpolated linearly between the long sections; ``x`` is the distance
        along the reference line from the file's first row (so the front wheels start there).
        The reference line's curvature (its ``phi`` channel) does not change the heights
        along it: a car following the line drives the distance u, whatever its heading.

        Parameters
        ----------
        path : str or PathLike
            An OpenCRG file (LRFI, LDFI, KRBI or KDBI data, or a ``$ROAD_CRG_FILE`` reference
            to one).
        offset : float
            Lateral position of the car's centre line, m.
        track : float
            Distance between the wheel tracks, m (the paper's car: 1.59).
        outside : {None, "warn", "hold", "error"}
            As for :class:`ProfileRoad`; None (default) is ``"error"`` when the file's
            options make a query past the ends an error (``BORDER_MODE_U = 0``), else
            ``"warn"``.
        missing : {"error", "interpolate"}
            A missing value (``*`` / NaN) under a track is refused naming its line, or filled
            linearly along the reference line.
        datum : {"start", "mean", "plane", "none"}
            As for :class:`ProfileRoad`: OpenCRG heights are elevations, e.g. 2.1 m above the
            survey datum for the format's measured Belgian block.

        Raises
        ------
        ParameterError
            A malformed file (naming the file and line), tracks outside the surface (naming
            ``offset``), bad ``track``, ``missing`` or ``datum``.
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
        if datum not in _DATUMS:
            raise param_error("datum", f"datum = {datum!r} is invalid: expected one of {_DATUMS}")
        surface = read_crg(path)
        left, right = surface.tracks(offset + track / 2, offset - track / 2, missing)
        if outside is None:
            outside = surface.outside or "warn"
        road = cls.__new__(cls)
        road._setup(surface.u - surface.u[0], left, right, outside, datum, stacklevel=3)
        return road

    def _spec(self) -> dict[str, Any]:
        return {"kind": "profile", "x": self.x, "left": self.left, "right": self.right}

    def resample(self, dx: float) -> ProfileRoad:
        """This profile averaged over a moving window of ``dx`` m and resampled every ``dx`` m.

        Each new height, at ``x[0] + k dx`` up to the first point at or past ``x[-1]``, is the
        exact mean of this profile (its linear interpolant, holding its end heights outside
        the extent) over the window of length ``dx`` centred there. The average passes a
        wavelength ``lambda`` by ``sinc(dx / lambda)``: 0.9 at ``4 dx``, 0.64 at the new
        grid's Nyquist wavelength ``2 dx``, 0 at ``dx``, so detail the new grid cannot carry is
        smoothed, not aliased. To drive it at ``speed`` with step ``dt``, take
        ``dx >= 4 speed dt``.

        Returns
        -------
        ProfileRoad
            With the same ``outside`` and ``datum``; its heights are the averages of this
            profile's (already referenced) heights, taken as they are.
        """
        dx = check_real("dx", dx)
        x, left, right = self._to_native().resample(dx)
        return ProfileRoad._of_heights(x, left, right, self.outside, self.datum)

    def _check_extent(self, distance: float, stacklevel: int) -> None:
        """Apply ``outside`` to a run whose front wheels travel ``distance`` m."""
        end = float(self.x[-1])
        if distance <= end or self.outside == "hold":
            return
        msg = (f"the run drives the front wheels to {distance:g} m but the profile ends at "
               f"{end:g} m: the road holds its last heights beyond it")  # fmt: skip
        if self.outside == "error":
            raise param_error("duration", f"duration: {msg} (ProfileRoad(outside='error'))")
        warnings.warn(f"{msg}; ProfileRoad(outside='hold') accepts this silently",
                      RoadExtentWarning, stacklevel=stacklevel)  # fmt: skip

    def __repr__(self) -> str:
        return (f"ProfileRoad(n={self.x.size}, x=[{self.x[0]:g}, {self.x[-1]:g}] m, "
                f"datum={self.datum!r})")  # fmt: skip


class RoadExtentWarning(UserWarning):
    """A run drives past the end of a measured :class:`ProfileRoad`."""


_OUTSIDE = ("warn", "hold", "error")
_DATUMS = ("start", "mean", "plane", "none")

#: ``ProfileRoad(datum="none")`` warns (:class:`damperx.DatumWarning`) when the larger of the
#: tracks' mean heights lies more than this many of their (larger) standard deviations from 0.
DATUM_OFFSET_RATIO = 10.0


def _outside(outside: Any, stacklevel: int) -> str:
    """The checked ``outside`` setting (the old ``"zero"`` read as ``"hold"``, warning)."""
    if outside == "zero":
        warnings.warn("outside='zero' is deprecated: it is now 'hold' (past its end a profile "
                      "holds its last heights)", DeprecationWarning,
                      stacklevel=stacklevel)  # fmt: skip
        return "hold"
    if outside not in _OUTSIDE:
        raise param_error(
            "outside",
            f"outside = {outside!r} is invalid: expected one of {_OUTSIDE}",
        )
    return str(outside)


def _referenced(x: np.ndarray, left: np.ndarray, right: np.ndarray,
                datum: str) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """``(left, right)`` measured from ``datum`` (see :class:`ProfileRoad`).

    The datum is removed once, when the road is made, with numpy (its least squares for the
    plane): this shapes the input the engine then receives as fixed arrays, so it is part of
    validating the road, not of the numerics of a run, and moves no bit of a run's
    arithmetic."""
    if datum == "none":
        return left.copy(), right.copy()
    if datum == "start":
        return left - np.interp(0.0, x, left), right - np.interp(0.0, x, right)
    if datum == "mean":
        return left - left.mean(), right - right.mean()
    # plane: left = a + g x + c/2, right = a + g x - c/2, least squares over both tracks
    xc = x - x.mean()  # centred, for the conditioning of the fit
    ones = np.ones_like(x)
    design = np.block([[ones[:, None], xc[:, None], 0.5 * ones[:, None]],
                       [ones[:, None], xc[:, None], -0.5 * ones[:, None]]])  # fmt: skip
    (a, g, c), *_ = np.linalg.lstsq(design, np.concatenate([left, right]), rcond=None)
    trend = a + g * xc
    return left - (trend + 0.5 * c), right - (trend - 0.5 * c)


def _warn_offset(left: np.ndarray, right: np.ndarray, stacklevel: int) -> None:
    """The :class:`damperx.DatumWarning` of ``datum="none"`` heights far from 0."""
    offset = max(abs(float(left.mean())), abs(float(right.mean())))
    spread = max(float(left.std()), float(right.std()))
    if offset > DATUM_OFFSET_RATIO * spread and offset > 0.0:
        ratio = f"{offset / spread:.3g} times" if spread > 0 else "infinitely many times"
        warnings.warn(
            f"ProfileRoad(datum='none'): the heights' mean lies {offset:.4g} m from 0, "
            f"{ratio} their standard deviation ({spread:.3g} m): the run measures every state "
            f"from a road of height 0, so body heave, its metrics and a controller that feeds "
            f"back body position see the car {offset:.4g} m from its equilibrium; "
            "datum='start' (the default), 'mean' or 'plane' references the heights to the road",
            DatumWarning, stacklevel=stacklevel,
        )  # fmt: skip


_COHERENCES = ("isotropic", "independent", "identical")


@dataclass(frozen=True)
class RoadLines:
    """One random road's comb of spectral lines (:meth:`ISO8608Road.lines`): every line of
    the comb, zero outside the road's band.

    Attributes
    ----------
    wavenumber : numpy.ndarray
        Wavenumber of each line, ``(k + offset) / length``, cycle/m.
    left, right : numpy.ndarray
        Complex amplitude of each line on the left and the right track, m.
    offset : float
        The road's comb offset, in [-1/2, 1/2) line spacings.
    """

    wavenumber: np.ndarray
    left: np.ndarray
    right: np.ndarray
    offset: float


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

    def lines(self, seed: SeedLike = 0, road: int = 0, track: float | None = None) -> RoadLines:
        """The spectral lines of road ``road`` of master ``seed``, exactly as the engine draws
        them: the road that ``damperx.batch(..., seed=seed)`` drives as row ``road`` (with
        ``first_road=0``) is ``h(x) = Re sum_k Z_k exp(2 pi i n_k x)`` per track, the car seeing
        its grid's linear interpolant (see the class docs).

        ``track`` (m) is the distance between the wheel tracks for the isotropic coherence
        when the road gives no ``track_width`` (the car's ``track`` in a batch); needed only
        then. Each amplitude is ``sqrt(Gd(n_k) / length)`` times a standard complex Gaussian
        (real and imaginary parts independent standard normals), the right track's mixed
        with an independent one by the coherence.
        """
        road = check_int("road", road, 0, 2**64)
        if self.coherence == "isotropic" and self.track_width is None and track is None:
            raise param_error(
                "track",
                "track is needed: this isotropic road has no track_width; give the distance "
                "between the wheel tracks, m (the car's track)",
            )
        width = None if track is None else check_real("track", track)
        offset, n, left, right = _native.road_lines(self._spec(width), master_seed(seed), road)
        return RoadLines(n, left, right, offset)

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
