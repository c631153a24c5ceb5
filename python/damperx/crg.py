"""ASAM OpenCRG road surfaces: :func:`read_crg` and ``ProfileRoad.from_crg``.

An OpenCRG file (ASAM OpenCRG 1.2, "OpenCRG data format") is a text header of ``$``-sections
followed by the road data. Units are SI: u (along the reference line), v (across it,
positive to the left) and every height in m, slopes in m/m.

Header (records of at most 72 characters, more is ignored; keywords case-insensitive; ``*`` in
column 1 starts a comment line, ``!`` an inline comment; a section ends at a line starting
with a lone ``$``; the header ends at the first line starting with ``$$``):

- ``$ROAD_CRG``, ``KEY = value``: ``REFERENCE_LINE_INCREMENT`` (the u spacing; a
  ``U:reference line u,m,start,increment`` line gives it too), ``REFERENCE_LINE_START_U``
  (default 0), ``REFERENCE_LINE_END_U`` (default: from the data, checked against the rows when
  given), ``LONG_SECTION_V_RIGHT``, ``_LEFT``, ``_INCREMENT`` (the v grid of numbered long
  sections: the increment, or both borders; a missing right border is the left one minus the
  width, or, with neither, the sections are centred on the reference line, as the format's
  minimal sample says it is equivalent to its centred twin), ``REFERENCE_LINE_START_Z`` (the
  reference line's height at its start, default 0; ``_END_Z`` is checked when given), and
  ``REFERENCE_LINE_START_S``/``_END_S``, ``_START_B``/``_END_B`` (a constant slope and banking
  when there is no such channel). Positions (x, y, phi, WGS 84) and ``_OFFSET_*`` (the record
  of shifts already applied) do not change heights along u and are read past.
- ``$KD_DEFINITION``: ``#:LRFI``/``#:LDFI`` (text, 10/20-character numbers, 8/4 to an 80-byte
  record, each row starting a record, a field starting with ``*`` a missing value: ``*missing*``,
  ``**unused**``) or ``#:KRBI``/``#:KDBI`` (4/8-byte IEEE big-endian numbers filling 80-byte
  records row after row, the last record padded with NaN; KRBI when no format is given). One
  ``D:`` line per data column, in order: ``long section at v = X,m`` or ``long section K,m``
  (K = 1..n from the right), ``reference line slope,m/m`` (one value per u interval: row k is
  the slope from row k-1 to row k, so the first row's value is unused and may be a
  placeholder), ``reference line banking,m/m`` (one per row), ``reference line phi,rad`` (the
  heading: the reference line's curvature does not change the heights along u, so it is read
  past), ``reference line u,m`` (explicit u), ``reference line x,m``/``y,m`` (read past).
  ``U:`` lines are virtual channels (only ``reference line u`` is read).
- ``$ROAD_CRG_MODS`` (modifiers, applied in the order of the format's tools): ``SCALE_LENGTH``,
  ``SCALE_WIDTH`` (u and v, > 0), ``SCALE_Z_GRID``, ``SCALE_SLOPE``, ``SCALE_BANKING``
  (a factor 0, which the format says is ignored and the OpenCRG tools apply, is refused);
  ``GRID_NAN_MODE`` (0 keep, 1 zero, 2 the cross section's last valid value) with
  ``GRID_NAN_OFFSET``, on missing values at the borders of a cross section; the
  relocation by refpoint (any ``REFPOINT_`` key, ``REFPOINT_X``/``_Y``/``_PHI`` included,
  whose plan-view target is read past: every height shifted so that the surface at
  ``REFPOINT_U`` or ``_U_FRACTION``, plus ``_U_OFFSET`` (default: the start), and likewise v
  (default 0), is at ``REFPOINT_Z`` (default 0)) or by offset (``REFLINE_OFFSET_Z`` added to
  every height), not both. ``SCALE_CURVATURE`` and the plan-view offsets
  (``REFLINE_OFFSET_X``/``_Y``/``_PHI``, ``REFLINE_ROTCENTER_X``/``_Y``) do not change heights
  along u. Other keys are refused by name. A file without the section gets none (the OpenCRG tools apply default ones that move
  the reference line's start to z = 0: damperx's ``datum`` does that job).
- ``$ROAD_CRG_OPTS`` (evaluation options): ``BORDER_MODE_U`` 2 (hold the end values, the
  format's default and damperx's) or 0 (an error: ``from_crg`` then refuses a run past the end,
  ``outside="error"``); ``BORDER_MODE_V`` 0 (tracks outside the long sections are refused, the
  default here) or 2 (they take the outermost section's value plus ``BORDER_OFFSET_V``);
  ``BORDER_SMOOTH_UBEG``/``_UEND`` (every height scaled linearly from 0 over that length at the
  start/end). Modes 1 (zero), 3 (repeat), 4 (mirror) and a non-zero ``BORDER_OFFSET_U`` are
  refused by name; the reference-line search, message and check options do not change heights
  and are read past; other keys are refused.
- ``$ROAD_CRG_FILE``: a reference to the file that holds the road (one path, possibly split
  over lines, ``$NAME`` replaced by the environment variable; a relative path is taken from the
  current directory, as the format says). The referencing file's ``$ROAD_CRG_MODS`` and
  ``$ROAD_CRG_OPTS``, when present (even empty), replace the referenced file's; its other
  sections and data are ignored. A missing target, or a second reference, is refused naming
  the reference.
- ``$CT`` (comments) and ``$ROAD_CRG_MPRO`` (map projection) are read past.

The elevation at (u, v) is ``z = section(u, v) + z_ref(u) + banking(u) v``, ``z_ref`` the
reference line's height: ``REFERENCE_LINE_START_Z`` plus the sum of slope times increment
over the intervals up to u. The heights are the file's (surveyed elevations stay elevations):
``ProfileRoad.from_crg(datum=...)`` references them for driving.

Every format error is a :class:`damperx.ParameterError` (``parameter == "path"``) whose message
names the file and the line, or the section and key, that caused it.
"""

from __future__ import annotations

import dataclasses
import os
import re
from typing import Any

import numpy as np

from .errors import param_error

__all__ = ["CRGSurface", "read_crg"]

_FORMATS = {"LRFI": ("text", 10), "LDFI": ("text", 20), "KRBI": (">f4", 4), "KDBI": (">f8", 8)}
_RECORD = 80  # bytes of a data record
_HEADER_WIDTH = 72  # characters of a header record; the rest of a line is ignored
_SECTIONS = ("CT", "ROAD_CRG", "ROAD_CRG_MPRO", "KD_DEFINITION", "ROAD_CRG_OPTS",
             "ROAD_CRG_MODS", "ROAD_CRG_FILE")  # fmt: skip
_SECTION_AT = re.compile(r"^long section at v\s*=\s*([-+0-9.eE]+)$", re.I)
_SECTION_K = re.compile(r"^long section\s+(\d+)$", re.I)
_ENV = re.compile(r"\$(\w+)")

# $ROAD_CRG_MODS keys that do not change heights along u (plan-view placement, curvature)
_MODS_PLAN = ("SCALE_CURVATURE", "REFLINE_OFFSET_X", "REFLINE_OFFSET_Y", "REFLINE_OFFSET_PHI",
              "REFLINE_ROTCENTER_X", "REFLINE_ROTCENTER_Y")  # fmt: skip
# ... and those that do (REFPOINT_X/_Y/_PHI through the refpoint relocation they select)
_MODS_HEIGHT = ("SCALE_LENGTH", "SCALE_WIDTH", "SCALE_Z_GRID", "SCALE_SLOPE", "SCALE_BANKING",
                "GRID_NAN_MODE", "GRID_NAN_OFFSET", "REFPOINT_U", "REFPOINT_U_FRACTION",
                "REFPOINT_U_OFFSET", "REFPOINT_V", "REFPOINT_V_FRACTION", "REFPOINT_V_OFFSET",
                "REFPOINT_Z", "REFPOINT_X", "REFPOINT_Y", "REFPOINT_PHI",
                "REFLINE_OFFSET_Z")  # fmt: skip
# $ROAD_CRG_OPTS keys that do not change heights (reference-line search, messages, checks)
_OPTS_READ_PAST = ("REFLINE_CONTINUATION", "REFLINE_SEARCH_FAR", "REFLINE_SEARCH_CLOSE",
                   "REFLINE_SEARCH_U", "REFLINE_SEARCH_UFRAC", "WARN_MSGS", "WARN_CURV_LOCAL",
                   "WARN_CURV_GLOBAL", "LOG_MSGS", "LOG_EVAL", "LOG_EVAL_FREQ", "LOG_HIST",
                   "LOG_HIST_FREQ", "LOG_STAT", "LOG_STAT_FREQ", "CHECK_EPS", "CHECK_INC",
                   "CHECK_TOL", "CHECK_PRO", "CHECK_WGS")  # fmt: skip
_OPTS_HEIGHT = ("BORDER_MODE_U", "BORDER_OFFSET_U", "BORDER_MODE_V", "BORDER_OFFSET_V",
                "BORDER_SMOOTH_UBEG", "BORDER_SMOOTH_UEND")  # fmt: skip
_BORDER_MODES = {0: "an error", 1: "zero", 2: "the last value", 3: "repeated data",
                 4: "mirrored data"}  # fmt: skip


@dataclasses.dataclass(frozen=True)
class CRGSurface:
    """A road surface read from an OpenCRG file, modifiers applied.

    Attributes
    ----------
    u : ndarray, shape (n_u,)
        Distances along the reference line, m (increasing).
    v : ndarray, shape (n_v,)
        Lateral positions of the long sections, m, positive to the left (increasing).
    z : ndarray, shape (n_u, n_v)
        Elevation, m, slope, banking and modifiers applied; NaN where the file marks a value
        missing.
    data_lines : ndarray of int, shape (n_u,)
        The file line (1-based) where each row's data starts (for text formats; for the
        binary ones, the separator line).
    header : dict
        The ``$ROAD_CRG`` parameters as read (values as text).
    path : str
        The file read (the one holding the data when ``files`` has two).
    files : tuple of str
        Every file read: the one asked for, then the one it references, if any.
    modifiers, options : dict
        The ``$ROAD_CRG_MODS`` and ``$ROAD_CRG_OPTS`` in effect (values as text).
    outside : {None, "error"}
        ``"error"`` when the options say a query past the ends is an error
        (``BORDER_MODE_U = 0``); None when they leave it to the reader.
    border_v : {"error", "hold"}
        What a track beyond the outermost long section gets: refused, or that section's
        value plus ``border_offset_v`` (m) (``BORDER_MODE_V = 2``).
    """

    u: np.ndarray
    v: np.ndarray
    z: np.ndarray
    data_lines: np.ndarray
    header: dict[str, str]
    path: str
    files: tuple[str, ...] = ()
    modifiers: dict[str, str] = dataclasses.field(default_factory=dict)
    options: dict[str, str] = dataclasses.field(default_factory=dict)
    outside: str | None = None
    border_v: str = "error"
    border_offset_v: float = 0.0

    def tracks(self, v_left: float, v_right: float, missing: str = "error") -> tuple[Any, Any]:
        """Elevation along u at the lateral positions ``v_left`` and ``v_right`` (m), each by
        linear interpolation between the neighbouring long sections.

        ``missing="error"`` refuses a missing value the tracks need, naming its line;
        ``"interpolate"`` fills it linearly along u from the nearest values present. A track
        beyond the outermost long section is refused (naming ``offset``) unless the file's
        options hold the border (``BORDER_MODE_V = 2``).
        """
        out = []
        for name, vv in (("left", v_left), ("right", v_right)):
            shift = 0.0
            if not self.v[0] <= vv <= self.v[-1]:
                if self.border_v != "hold":
                    raise param_error(
                        "offset",
                        f"{self.path}: the {name} track at v = {vv:g} m is outside the long "
                        f"sections (v = {self.v[0]:g} .. {self.v[-1]:g} m); choose offset "
                        "and track inside",
                    )  # fmt: skip
                vv, shift = min(max(vv, self.v[0]), self.v[-1]), self.border_offset_v
            if self.v.size == 1:
                cols, w = [0], 0.0
            else:
                j = min(int(np.searchsorted(self.v, vv, side="right")) - 1, self.v.size - 2)
                w = (vv - self.v[j]) / (self.v[j + 1] - self.v[j])
                cols = [j] if w == 0.0 else [j + 1] if w == 1.0 else [j, j + 1]
            used = self.z[:, cols]
            z = used[:, 0] if len(cols) == 1 else (1.0 - w) * used[:, 0] + w * used[:, 1]
            bad = ~np.isfinite(used).all(axis=1)
            if bad.any():
                if missing != "interpolate":
                    k = int(np.flatnonzero(bad)[0])
                    raise param_error(
                        "path",
                        f"{self.path} line {int(self.data_lines[k])}: a value the {name} "
                        f"track (v = {vv:g} m) needs is missing at u = {self.u[k]:g} m; "
                        "from_crg(..., missing='interpolate') fills gaps along u",
                    )  # fmt: skip
                good = ~bad
                if not good.any():
                    raise param_error(
                        "path",
                        f"{self.path}: every value of the {name} track is missing",
                    )
                z = np.interp(self.u, self.u[good], z[good])
            out.append(np.asarray(z + shift, dtype=np.float64))
        return out[0], out[1]


# --- the header ---------------------------------------------------------------------------------


@dataclasses.dataclass
class _Section:
    path: str
    line: int  # where its keyword is
    entries: list[tuple[int, str]]  # (line, text without comments), in order


@dataclasses.dataclass
class _Header:
    path: str
    sections: dict[str, _Section]
    data: bytes | None  # after the separator line; None without one
    separator_line: int


def _parse_header(path: str, raw: bytes) -> _Header:
    """The sections of a file's header and the bytes after its separator line."""
    sections: dict[str, _Section] = {}
    current: _Section | None = None
    pos, line_no = 0, 0
    while pos < len(raw):
        end = raw.find(b"\n", pos)
        end = len(raw) if end < 0 else end
        line_no += 1
        line = raw[pos:end].decode("latin-1").rstrip("\r")[:_HEADER_WIDTH]
        pos = end + 1
        if line.startswith("$$"):
            return _Header(path, sections, raw[pos:], line_no)
        if line.startswith("*"):
            continue
        if line.startswith("$"):
            name = line[1:].split("!")[0].strip().upper()
            if current is not None and current is sections.get("ROAD_CRG_FILE") and name \
                    and name not in _SECTIONS:  # fmt: skip
                # a path that starts with an environment variable, not a section keyword
                current.entries.append((line_no, line.split("!")[0].strip()))
                continue
            if not name:
                current = None  # a lone "$" (or "$!****") ends the section
                continue
            if name in sections:
                raise param_error(
                    "path",
                    f"{path} line {line_no}: ${name} appears twice (also line "
                    f"{sections[name].line}); each section is unique",
                )  # fmt: skip
            current = sections[name] = _Section(path, line_no, [])
            continue
        text = line.split("!")[0].strip()
        if text and current is not None:
            current.entries.append((line_no, text))
    return _Header(path, sections, None, line_no)


def _pairs(section: _Section | None) -> dict[str, tuple[str, int]]:
    """``KEY = value`` entries of a section: key (upper case) -> (value text, line)."""
    out: dict[str, tuple[str, int]] = {}
    if section is None:
        return out
    for line, text in section.entries:
        if "=" not in text:
            raise param_error(
                "path",
                f"{section.path} line {line}: expected KEY = value, got {text!r}",
            )
        key, value = (s.strip() for s in text.split("=", 1))
        key = key.upper()
        if key in out:
            raise param_error(
                "path",
                f"{section.path} line {line}: {key} is given twice (also line {out[key][1]})",
            )
        out[key] = (value, line)
    return out


class _Params:
    """Typed access to one section's ``KEY = value`` pairs, errors naming key and line."""

    def __init__(self, section: _Section | None, title: str) -> None:
        self.pairs = _pairs(section)
        self.path = section.path if section is not None else ""
        self.title = title

    def __contains__(self, key: str) -> bool:
        return key in self.pairs

    def line(self, key: str) -> int:
        return self.pairs[key][1]

    def where(self, key: str) -> str:
        return f"{self.path} line {self.line(key)}: {self.title} {key}"

    def real(self, key: str, default: float | None = None) -> float | None:
        if key not in self.pairs:
            return default
        value, line = self.pairs[key]
        try:
            out = float(value)
        except ValueError:
            raise param_error(
                "path",
                f"{self.path} line {line}: {key} = {value!r} is not a number",
            ) from None
        if not np.isfinite(out):
            raise param_error("path", f"{self.path} line {line}: {key} = {value!r} is not finite")
        return out

    def mode(self, key: str, allowed: tuple[int, ...], default: int) -> int:
        value = self.real(key)
        if value is None:
            return default
        if value != round(value) or int(value) not in allowed:
            raise param_error(
                "path",
                f"{self.where(key)} = {self.pairs[key][0]} is not one of "
                f"{', '.join(map(str, allowed))}",
            )  # fmt: skip
        return int(value)


def _reference(header: _Header) -> tuple[str, str, int]:
    """The file a ``$ROAD_CRG_FILE`` section names: (resolved path, the reference as written,
    its first line)."""
    section = header.sections["ROAD_CRG_FILE"]
    if not section.entries:
        raise param_error(
            "path",
            f"{header.path} line {section.line}: the $ROAD_CRG_FILE section names no file",
        )
    written = "".join(text for _, text in section.entries)
    line = section.entries[0][0]

    def env(m: re.Match[str]) -> str:
        value = os.environ.get(m.group(1))
        if value is None:
            raise param_error(
                "path",
                f"{header.path} line {line}: the $ROAD_CRG_FILE reference {written!r} uses "
                f"${m.group(1)}, which is not set in the environment",
            )  # fmt: skip
        return value

    target = os.path.expanduser(_ENV.sub(env, written))
    resolved = os.path.abspath(target)  # relative to the current directory, as the format says
    if not os.path.isfile(resolved):
        hint = ""
        beside = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(header.path)),
                                               target))  # fmt: skip
        if not os.path.isabs(target) and os.path.isfile(beside):
            hint = (f"; it exists relative to the referencing file, at {beside}: run from "
                    f"{os.path.dirname(os.path.abspath(header.path))} or make the reference "
                    "absolute")  # fmt: skip
        raise param_error(
            "path",
            f"{header.path} line {line}: the file has no road data of its own; its "
            f"$ROAD_CRG_FILE reference {written!r} points to {resolved}, which does not "
            "exist (a relative reference is taken from the current directory, as the "
            f"OpenCRG format says{hint})",
        )  # fmt: skip
    return resolved, written, line


def read_crg(path: str | os.PathLike[str]) -> CRGSurface:
    """Read an OpenCRG file (see the module docs for what is supported).

    Raises
    ------
    ParameterError
        For a malformed or unsupported file, naming the file and the line.
    OSError
        When the file cannot be read.
    """
    path = os.fspath(path)
    with open(path, "rb") as f:
        raw = f.read()
    first = _parse_header(path, raw)
    files = (path,)
    base = first
    if "ROAD_CRG_FILE" in first.sections:
        target, written, line = _reference(first)
        with open(target, "rb") as f:
            base = _parse_header(target, f.read())
        if "ROAD_CRG_FILE" in base.sections:
            raise param_error(
                "path",
                f"{path} line {line}: the $ROAD_CRG_FILE reference {written!r} is itself a "
                f"reference ({target} line {base.sections['ROAD_CRG_FILE'].line}); give the "
                "file that holds the road data",
            )  # fmt: skip
        files = (path, target)
        if base.data is None:
            raise param_error(
                "path",
                f"{target}: no road data (no separator line starting with $$ ends its "
                f"header), referenced by {path} line {line}",
            )  # fmt: skip
    elif first.data is None:
        raise param_error(
            "path",
            f"{path}: no road data: no separator line starting with $$ ends the header, and "
            "no $ROAD_CRG_FILE section references a file that has it (is this an OpenCRG "
            "file?)",
        )  # fmt: skip
    # the first file's modifiers and options, when present (even empty), replace the target's
    mods = first.sections.get("ROAD_CRG_MODS", base.sections.get("ROAD_CRG_MODS"))
    opts = first.sections.get("ROAD_CRG_OPTS", base.sections.get("ROAD_CRG_OPTS"))
    return _surface(base, _Params(mods, "$ROAD_CRG_MODS"), _Params(opts, "$ROAD_CRG_OPTS"),
                    files)  # fmt: skip


# --- the surface --------------------------------------------------------------------------------


def _channels(h: _Header) -> tuple[str, list[tuple[str, str, int]], tuple[float, float, int] | None]:
    """The data format, the ``D:`` channels (name, unit, line) and the ``U:reference line u``
    virtual channel's (start, increment, line), if any."""
    section = h.sections.get("KD_DEFINITION")
    if section is None:
        raise param_error("path", f"{h.path}: no $KD_DEFINITION section before the data")
    fmt, channels, virtual_u = "KRBI", [], None
    for line, text in section.entries:
        if text.startswith("#:"):
            fmt = text[2:].strip().upper()
            if fmt not in _FORMATS:
                raise param_error(
                    "path",
                    f"{h.path} line {line}: data format {fmt!r} is not one of "
                    f"{', '.join(_FORMATS)}",
                )  # fmt: skip
        elif text.startswith("D:"):
            if "," not in text:
                raise param_error(
                    "path",
                    f"{h.path} line {line}: a channel needs 'D:name,unit', got {text!r}",
                )
            name, unit = (s.strip() for s in text[2:].split(",", 1))
            channels.append((" ".join(name.split()), unit.split(",")[0].strip(), line))
        elif text.startswith("U:"):
            parts = [s.strip() for s in text[2:].split(",")]
            if " ".join(parts[0].split()).lower() == "reference line u" and len(parts) >= 4:
                try:
                    virtual_u = (float(parts[2]), float(parts[3]), line)
                except ValueError:
                    raise param_error(
                        "path",
                        f"{h.path} line {line}: 'U:reference line u,m,start,increment' needs "
                        f"two numbers, got {text!r}",
                    ) from None  # fmt: skip
        else:
            raise param_error(
                "path",
                f"{h.path} line {line}: unexpected line in $KD_DEFINITION: {text!r}",
            )
    if not channels:
        raise param_error("path", f"{h.path} line {section.line}: $KD_DEFINITION has no D: channel")
    return fmt, channels, virtual_u


def _rows(h: _Header, fmt: str, nch: int, expect: int | None) -> tuple[np.ndarray, np.ndarray]:
    """The data block as rows of ``nch`` values, and the line of each row."""
    kind, width = _FORMATS[fmt]
    data = h.data or b""
    if kind == "text":
        values, lines = _text_rows(h.path, data, nch, width, h.separator_line + 1)
        if expect is not None and len(values) != expect:
            raise param_error(
                "path",
                f"{h.path} line {h.separator_line + 1}: {len(values)} data rows, but the "
                f"header's u grid has {expect}",
            )  # fmt: skip
        return values, lines
    if len(data) % width:
        raise param_error(
            "path",
            f"{h.path} line {h.separator_line}: the binary data ({len(data)} bytes after the "
            f"separator line) is not a whole number of {width}-byte values",
        )  # fmt: skip
    # NaN is the format's missing value and padding; numpy's vectorised cast of a NaN can raise
    # the invalid-operation flag, though the value passes through exactly
    with np.errstate(invalid="ignore"):
        flat = np.frombuffer(data, dtype=kind).astype(np.float64)
    # the rows end with the last value that is not the NaN padding of the last record
    real = np.flatnonzero(~np.isnan(flat))
    n_rows = -(-(int(real[-1]) + 1) // nch) if real.size else 0
    if expect is not None and n_rows != expect:
        more = "more than" if n_rows > expect else "but"
        raise param_error(
            "path",
            f"{h.path} line {h.separator_line}: the binary data holds {n_rows} rows of "
            f"{nch} channels, {more} the header's u grid needs {expect}",
        )  # fmt: skip
    if n_rows * nch > flat.size:
        raise param_error(
            "path",
            f"{h.path} line {h.separator_line}: the binary data ends inside a row "
            f"({flat.size} values for rows of {nch} channels)",
        )  # fmt: skip
    values = flat[: n_rows * nch].reshape(n_rows, nch)
    return values, np.full(n_rows, h.separator_line, dtype=np.int64)


def _surface(h: _Header, mods: _Params, opts: _Params, files: tuple[str, ...]) -> CRGSurface:
    path = h.path
    road = _Params(h.sections.get("ROAD_CRG"), "$ROAD_CRG")
    fmt, channels, virtual_u = _channels(h)

    def param(key: str, default: float | None = None) -> float | None:
        return road.real("REFERENCE_LINE_" + key, default)

    # the u grid: the header, or the virtual u channel where the header says nothing
    start_u, inc_u = param("START_U"), param("INCREMENT")
    if virtual_u is not None:
        for key, given, virtual in (("START_U", start_u, virtual_u[0]),
                                    ("INCREMENT", inc_u, virtual_u[1])):  # fmt: skip
            if given is not None and abs(given - virtual) > 1e-9 * max(1.0, abs(given)):
                raise param_error(
                    "path",
                    f"{path} line {road.line('REFERENCE_LINE_' + key)}: REFERENCE_LINE_{key} "
                    f"= {given:g} but the U:reference line u channel (line {virtual_u[2]}) "
                    f"says {virtual:g}",
                )  # fmt: skip
        start_u = virtual_u[0] if start_u is None else start_u
        inc_u = virtual_u[1] if inc_u is None else inc_u
    start_u = 0.0 if start_u is None else start_u
    if inc_u is not None and not inc_u > 0:
        raise param_error(
            "path",
            f"{path} line {road.line('REFERENCE_LINE_INCREMENT')}: REFERENCE_LINE_INCREMENT = "
            f"{inc_u:g} must be > 0",
        )  # fmt: skip
    end_u = param("END_U")
    expect = None
    if end_u is not None and inc_u is not None:
        expect = int(round((end_u - start_u) / inc_u)) + 1
        if expect < 2:
            raise param_error(
                "path",
                f"{path} line {road.line('REFERENCE_LINE_END_U')}: REFERENCE_LINE_END_U = "
                f"{end_u:g} leaves fewer than 2 rows after REFERENCE_LINE_START_U = "
                f"{start_u:g}",
            )  # fmt: skip

    # channel roles
    at_v: list[tuple[float, int, int]] = []  # (v, column, line)
    numbered: list[tuple[int, int, int]] = []  # (K, column, line)
    role: dict[str, tuple[int, int]] = {}
    units = {"slope": "m/m", "banking": "m/m", "phi": "rad", "u": "m", "x": "m", "y": "m"}
    for c, (name, unit, line) in enumerate(channels):
        low = name.lower()
        m_at, m_k = _SECTION_AT.match(low), _SECTION_K.match(low)
        if m_at or m_k:
            if unit != "m":
                raise param_error(
                    "path",
                    f"{path} line {line}: long sections are in m, got unit {unit!r}",
                )
            if m_at:
                try:
                    at_v.append((float(m_at.group(1)), c, line))
                except ValueError:
                    raise param_error(
                        "path",
                        f"{path} line {line}: v = {m_at.group(1)!r} is not a number",
                    ) from None
            else:
                numbered.append((int(m_k.group(1)), c, line))
            continue
        kind = low[len("reference line "):] if low.startswith("reference line ") else None
        if kind not in units:
            raise param_error("path", f"{path} line {line}: unknown channel {name!r}")
        if unit != units[kind]:
            raise param_error(
                "path",
                f"{path} line {line}: the reference line {kind} is in {units[kind]}, got "
                f"unit {unit!r}",
            )  # fmt: skip
        if kind in role:
            raise param_error(
                "path",
                f"{path} line {line}: a second reference line {kind} channel (first: line "
                f"{role[kind][1]})",
            )  # fmt: skip
        role[kind] = (c, line)
    if at_v and numbered:
        raise param_error(
            "path",
            f"{path} line {numbered[0][2]}: numbered long sections mixed with 'long section at "
            f"v =' ones (line {at_v[0][2]}); use one kind",
        )  # fmt: skip
    if not (at_v or numbered):
        raise param_error("path", f"{path}: no long section channel (D:long section ...,m)")
    if numbered:
        ks = sorted(k for k, _, _ in numbered)
        if ks != list(range(1, len(ks) + 1)):
            raise param_error(
                "path",
                f"{path} line {numbered[0][2]}: numbered long sections must be 1..{len(ks)}, "
                f"each once; got {ks}",
            )  # fmt: skip
        v_list = _numbered_v(path, road, len(ks), numbered[0][2])
        by_k = {k: c for k, c, _ in numbered}
        cols = [by_k[k] for k in range(1, len(ks) + 1)]
    else:
        v_list = [v for v, _, _ in at_v]
        cols = [c for _, c, _ in at_v]
    v_arr = np.asarray(v_list, dtype=np.float64)
    order = np.argsort(v_arr, kind="stable")
    v_arr, cols = v_arr[order], [cols[i] for i in order]
    if np.any(np.diff(v_arr) <= 0):
        raise param_error("path", f"{path}: two long sections at the same v")

    values, lines = _rows(h, fmt, len(channels), expect)
    if len(values) < 2:
        raise param_error(
            "path",
            f"{path}: the data block needs at least 2 rows, got {len(values)}",
        )
    if "u" in role:
        u = values[:, role["u"][0]].copy()
    elif inc_u is not None:
        u = start_u + inc_u * np.arange(len(values))
    else:
        raise param_error(
            "path",
            f"{path}: no u grid: give REFERENCE_LINE_INCREMENT in $ROAD_CRG, a "
            "U:reference line u,m,start,increment line or a D:reference line u,m channel",
        )  # fmt: skip
    if not (np.isfinite(u).all() and np.all(np.diff(u) > 0)):
        k = int(np.argmax(~np.isfinite(u[1:]) | (np.diff(u) <= 0))) + 1
        raise param_error("path", f"{path} line {int(lines[k])}: u must increase, got u = {u[k]!r}")
    sections = values[:, cols].copy()

    # the reference line: slope per u interval (the first row's value unused), banking per row
    if "slope" in role:
        slope = values[1:, role["slope"][0]].copy()
        bad = ~np.isfinite(slope)
        if bad.any():
            k = int(np.flatnonzero(bad)[0]) + 1
            raise param_error(
                "path",
                f"{path} line {int(lines[k])}: the reference line slope from u = "
                f"{u[k - 1]:g} to {u[k]:g} m is missing",
            )  # fmt: skip
    else:
        s0, s1 = param("START_S", 0.0), param("END_S")
        if s1 is not None and abs(s1 - s0) > 1e-12:
            raise param_error(
                "path",
                f"{path} line {road.line('REFERENCE_LINE_END_S')}: REFERENCE_LINE_END_S = "
                f"{s1:g} differs from the start slope {s0:g}, and no D:reference line slope "
                "channel says how it changes",
            )  # fmt: skip
        slope = np.full(len(u) - 1, s0)
    if "banking" in role:
        banking = values[:, role["banking"][0]].copy()
        bad = ~np.isfinite(banking)
        if bad.any():
            k = int(np.flatnonzero(bad)[0])
            raise param_error(
                "path",
                f"{path} line {int(lines[k])}: the reference line banking at u = {u[k]:g} m "
                "is missing",
            )  # fmt: skip
    else:
        b0, b1 = param("START_B", 0.0), param("END_B")
        if b1 is not None and abs(b1 - b0) > 1e-12:
            raise param_error(
                "path",
                f"{path} line {road.line('REFERENCE_LINE_END_B')}: REFERENCE_LINE_END_B = "
                f"{b1:g} differs from the start banking {b0:g}, and no D:reference line "
                "banking channel says how it changes",
            )  # fmt: skip
        banking = np.full(len(u), b0)

    # modifiers: scaling, missing values at the borders, then the relocation
    for key in mods.pairs:
        if key not in _MODS_HEIGHT and key not in _MODS_PLAN:
            raise param_error(
                "path",
                f"{mods.where(key)} is not a modifier damperx knows (it applies "
                f"{', '.join(_MODS_HEIGHT)} and reads past {', '.join(_MODS_PLAN)})",
            )  # fmt: skip
    for key in ("SCALE_LENGTH", "SCALE_WIDTH"):
        f = mods.real(key)
        if f is not None and not f > 0:
            raise param_error("path", f"{mods.where(key)} = {f:g} must be > 0")
    for key in ("SCALE_Z_GRID", "SCALE_SLOPE", "SCALE_BANKING"):
        f = mods.real(key)
        if f == 0.0:
            raise param_error(
                "path",
                f"{mods.where(key)} = 0 is ambiguous (the format says a factor 0 is ignored, "
                "the OpenCRG tools apply it): give 1, or the factor meant",
            )  # fmt: skip
    u = start_u + mods.real("SCALE_LENGTH", 1.0) * (u - start_u)
    v_arr = mods.real("SCALE_WIDTH", 1.0) * v_arr
    sections = mods.real("SCALE_Z_GRID", 1.0) * sections
    slope = mods.real("SCALE_SLOPE", 1.0) * slope
    banking = mods.real("SCALE_BANKING", 1.0) * banking
    nan_mode = mods.mode("GRID_NAN_MODE", (0, 1, 2), 0)
    nan_offset = mods.real("GRID_NAN_OFFSET")
    if nan_offset is not None and nan_mode == 0:
        raise param_error(
            "path",
            f"{mods.where('GRID_NAN_OFFSET')} needs GRID_NAN_MODE 1 or 2 (values to offset)",
        )
    if nan_mode:
        _fill_borders(sections, nan_mode, 0.0 if nan_offset is None else nan_offset)

    z_ref = np.concatenate([[0.0], np.cumsum(slope * np.diff(u))]) + param("START_Z", 0.0)
    end_z = param("END_Z")
    if end_z is not None:
        tol = max(1e-6 * (u[-1] - u[0]), 1e-4)  # the OpenCRG tools' consistency tolerance
        if abs(z_ref[-1] - end_z) > tol:
            raise param_error(
                "path",
                f"{path} line {road.line('REFERENCE_LINE_END_Z')}: REFERENCE_LINE_END_Z = "
                f"{end_z:g} but the start height and the slopes put the reference line's end "
                f"at {z_ref[-1]:g} m",
            )  # fmt: skip
    z = sections + z_ref[:, None] + banking[:, None] * v_arr[None, :]

    # any REFPOINT_ key relocates by refpoint, whose target height REFPOINT_Z defaults to 0
    by_ref = [k for k in mods.pairs if k.startswith("REFPOINT_")]
    by_off = [k for k in mods.pairs if k.startswith(("REFLINE_OFFSET_", "REFLINE_ROTCENTER_"))]
    if by_ref and by_off:
        raise param_error(
            "path",
            f"{mods.where(by_off[0])} and {by_ref[0]} (line {mods.line(by_ref[0])}) "
            "relocate the road twice (by offset and by refpoint); give one",
        )  # fmt: skip
    if by_ref:
        z = z + _refpoint_shift(mods, u, v_arr, z)
    z = z + mods.real("REFLINE_OFFSET_Z", 0.0)

    # options
    for key in opts.pairs:
        if key not in _OPTS_HEIGHT and key not in _OPTS_READ_PAST:
            raise param_error(
                "path",
                f"{opts.where(key)} is not an option damperx knows (it applies "
                f"{', '.join(_OPTS_HEIGHT)} and reads past the reference-line search, "
                "message and check options)",
            )  # fmt: skip
    outside = None
    for axis in ("U", "V"):
        key = f"BORDER_MODE_{axis}"
        mode = opts.mode(key, tuple(_BORDER_MODES), 2 if axis == "U" else 0)
        if mode not in (0, 2):
            what = "beyond the ends" if axis == "U" else "beyond the outermost long sections"
            raise param_error(
                "path",
                f"{opts.where(key)} = {mode} ({_BORDER_MODES[mode]} {what}) is not supported: "
                "damperx holds the last value (mode 2) or refuses (mode 0)",
            )  # fmt: skip
        if axis == "U":
            outside = "error" if mode == 0 else None
            off = opts.real("BORDER_OFFSET_U", 0.0)
            if off != 0.0 and mode == 2:
                raise param_error(
                    "path",
                    f"{opts.where('BORDER_OFFSET_U')} = {off:g} is not supported: it puts a "
                    "step at each end of the road; damperx holds the end values",
                )  # fmt: skip
        else:
            border_v = "hold" if mode == 2 else "error"
            border_offset_v = opts.real("BORDER_OFFSET_V", 0.0)
    length = u[-1] - u[0]
    ramp = np.ones(len(u))
    for key, dist in (("BORDER_SMOOTH_UBEG", u - u[0]), ("BORDER_SMOOTH_UEND", u[-1] - u)):
        w = opts.real(key, 0.0)
        if not 0.0 <= w <= length:
            raise param_error(
                "path",
                f"{opts.where(key)} = {w:g} must be in [0, {length:g}] m (the road's length)",
            )
        if w > 0:
            ramp = ramp * np.clip(dist / w, 0.0, 1.0)
    if (ramp != 1.0).any():
        z = z * ramp[:, None]

    return CRGSurface(
        u=np.ascontiguousarray(u), v=v_arr, z=np.ascontiguousarray(z),
        data_lines=np.asarray(lines, dtype=np.int64),
        header={k: v for k, (v, _) in road.pairs.items()}, path=path, files=files,
        modifiers={k: v for k, (v, _) in mods.pairs.items()},
        options={k: v for k, (v, _) in opts.pairs.items()},
        outside=outside, border_v=border_v, border_offset_v=border_offset_v,
    )  # fmt: skip


def _numbered_v(path: str, road: _Params, n: int, line: int) -> list[float]:
    """The v of numbered long sections 1..n from ``LONG_SECTION_V_RIGHT``, ``_LEFT``,
    ``_INCREMENT``: the increment, or both borders; the right border from the left one, or
    centred on the reference line when neither is given."""
    right = road.real("LONG_SECTION_V_RIGHT")
    left = road.real("LONG_SECTION_V_LEFT")
    inc = road.real("LONG_SECTION_V_INCREMENT")
    if inc is None:
        if right is None or left is None or n < 2:
            raise param_error(
                "path",
                f"{path} line {line}: numbered long sections need LONG_SECTION_V_INCREMENT, "
                "or both LONG_SECTION_V_RIGHT and LONG_SECTION_V_LEFT, in $ROAD_CRG",
            )  # fmt: skip
        inc = (left - right) / (n - 1)
    if not inc > 0:
        raise param_error(
            "path",
            f"{path} line {line}: the long sections' spacing {inc:g} m must be > 0 (from "
            "LONG_SECTION_V_INCREMENT, or LONG_SECTION_V_LEFT > LONG_SECTION_V_RIGHT)",
        )  # fmt: skip
    if right is None:
        right = -0.5 * (n - 1) * inc if left is None else left - (n - 1) * inc
    width = (n - 1) * inc
    if left is not None and abs(right + width - left) > 1e-6 * max(width, 1e-3):
        raise param_error(
            "path",
            f"{path} line {road.line('LONG_SECTION_V_LEFT')}: LONG_SECTION_V_LEFT = {left:g} "
            f"but {n} sections {inc:g} m apart from LONG_SECTION_V_RIGHT = {right:g} end at "
            f"{right + width:g}",
        )  # fmt: skip
    return [right + k * inc for k in range(n)]


def _fill_borders(sections: np.ndarray, mode: int, offset: float) -> None:
    """``GRID_NAN_MODE`` 1 or 2 in place: missing values at the left and right borders of each
    cross section become 0 (mode 1) or the nearest valid value of that cross section (mode 2),
    plus ``offset``. Missing values between valid ones stay missing."""
    for row in sections:
        valid = np.flatnonzero(np.isfinite(row))
        if valid.size == 0:
            if mode == 1:
                row[:] = offset
            continue
        lo, hi = valid[0], valid[-1]
        row[:lo] = (0.0 if mode == 1 else row[lo]) + offset
        row[hi + 1 :] = (0.0 if mode == 1 else row[hi]) + offset


def _refpoint_shift(mods: _Params, u: np.ndarray, v: np.ndarray, z: np.ndarray) -> float:
    """The height shift that puts the refpoint (``REFPOINT_U``/``_U_FRACTION`` plus
    ``_U_OFFSET``, likewise v) at ``REFPOINT_Z``."""
    point = []
    for axis, grid, default in (("U", u, u[0]), ("V", v, 0.0)):
        key, frac = f"REFPOINT_{axis}", f"REFPOINT_{axis}_FRACTION"
        if key in mods and frac in mods:
            raise param_error(
                "path",
                f"{mods.where(key)} and {frac} (line {mods.line(frac)}) both place the "
                "refpoint; give one",
            )  # fmt: skip
        f = mods.real(frac)
        if f is not None and not 0.0 <= f <= 1.0:
            raise param_error("path", f"{mods.where(frac)} = {f:g} must be in [0, 1]")
        at = grid[0] + f * (grid[-1] - grid[0]) if f is not None else mods.real(key, default)
        point.append(at + mods.real(f"REFPOINT_{axis}_OFFSET", 0.0))
    pu, pv = point
    if not (u[0] <= pu <= u[-1] and v[0] <= pv <= v[-1]):
        raise param_error(
            "path",
            f"{mods.path}: the $ROAD_CRG_MODS refpoint (u = {pu:g}, v = {pv:g} m) is outside "
            f"the surface (u = {u[0]:g} .. {u[-1]:g}, v = {v[0]:g} .. {v[-1]:g} m)",
        )  # fmt: skip
    across = np.array([np.interp(pu, u, z[:, j]) for j in range(v.size)])
    height = float(np.interp(pv, v, across)) if v.size > 1 else float(across[0])
    if not np.isfinite(height):
        raise param_error(
            "path",
            f"{mods.path}: the surface is missing at the $ROAD_CRG_MODS refpoint (u = {pu:g}, "
            f"v = {pv:g} m)",
        )  # fmt: skip
    return mods.real("REFPOINT_Z", 0.0) - height


def _text_rows(
    path: str, data: bytes, nch: int, width: int, first_line: int
) -> tuple[np.ndarray, np.ndarray]:
    """Rows of the LRFI/LDFI data block: every row starts a new 80-byte record, fixed-width
    fields, ``*`` marking a missing value."""
    per = _RECORD // width
    recs = data.decode("latin-1").splitlines()
    while recs and not recs[-1].strip():
        recs.pop()
    per_row = -(-nch // per)
    if len(recs) % per_row:
        raise param_error(
            "path",
            f"{path} line {first_line + len(recs) - 1}: the data ends inside a row "
            f"({nch} channels take {per_row} records per row)",
        )  # fmt: skip
    rows = np.empty((len(recs) // per_row, nch))
    lines = np.empty(len(rows), dtype=np.int64)
    for r in range(len(rows)):
        lines[r] = first_line + r * per_row
        c = 0
        for k in range(per_row):
            rec = recs[r * per_row + k].rstrip("\r\n")
            n_here = min(per, nch - c)
            if len(rec.rstrip()) > n_here * width:
                raise param_error(
                    "path",
                    f"{path} line {first_line + r * per_row + k}: more than {n_here} "
                    f"numbers of {width} characters",
                )  # fmt: skip
            for j in range(n_here):
                field = rec[j * width : (j + 1) * width].strip()
                if field.startswith("*"):
                    rows[r, c] = np.nan
                else:
                    try:
                        rows[r, c] = float(field)
                    except ValueError:
                        raise param_error(
                            "path",
                            f"{path} line {first_line + r * per_row + k}: field {j + 1} "
                            f"({field!r}) is not a number of {width} characters",
                        ) from None  # fmt: skip
                c += 1
    return rows, lines
