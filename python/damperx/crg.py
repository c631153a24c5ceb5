"""ASAM OpenCRG road surfaces: :func:`read_crg` and ``ProfileRoad.from_crg``.

An OpenCRG file is a text header of ``$``-blocks followed by a data block:

- ``$ROAD_CRG``: ``KEY = value`` road parameters; used here: ``REFERENCE_LINE_START_U``,
  ``REFERENCE_LINE_END_U``, ``REFERENCE_LINE_INCREMENT`` (the u grid, m),
  ``REFERENCE_LINE_START_Z`` (m, default 0) and ``LONG_SECTION_V_RIGHT``,
  ``LONG_SECTION_V_LEFT``, ``LONG_SECTION_V_INCREMENT`` (the v grid when the channels are
  numbered, ``D:long section K,m``);
- ``$KD_Definition``: the data format (``#:LRFI``, ``#:LDFI`` text; ``#:KRBI``, ``#:KDBI``
  big-endian binary; KRBI when absent) and the channels, one ``D:`` line per data column:
  ``long section at v = X,m`` or ``long section K,m`` (elevation at lateral position v, m,
  positive to the left of the reference line), ``reference line slope,m/m``, ``reference line
  banking,m/m``, ``reference line phi,rad`` (heading, which a straight-line profile does not
  need), ``reference line u,m`` (explicit u);
- ``$CT`` (comment text), ``$ROAD_CRG_OPTS`` (evaluation options) and ``$ROAD_CRG_MPRO`` (map
  projection) are read past; ``$ROAD_CRG_MODS`` (modifiers) and ``$ROAD_CRG_FILE`` (a reference
  to another file) are refused rather than silently ignored;
- the data after the ``$$$$`` separator line: in the text formats each row of channels starts a
  new 80-byte record of 10-character (LRFI, 8 per record) or 20-character (LDFI, 4 per record)
  numbers, a field starting with ``*`` being a missing value; in the binary formats the values
  (4- or 8-byte IEEE big-endian) follow each other row by row, the last record padded with NaN.

Comments: ``*`` in column 1 and ``!`` to the end of a header line. The elevation at (u, v) is
``z = section(u, v) + z_ref(u) + banking(u) v`` with ``z_ref(u) = REFERENCE_LINE_START_Z +``
the trapezoidal integral of the slope along u. The reference line's curvature is not needed:
a car following it drives the distance u.

Every format error is a :class:`damperx.ParameterError` (``parameter == "path"``) whose message
names the file and the line.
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
_SECTION_AT = re.compile(r"^long section at v\s*=\s*([-+0-9.eE]+)$", re.I)
_SECTION_K = re.compile(r"^long section\s+(\d+)$", re.I)
_SEPARATOR = b"$$$$"


@dataclasses.dataclass(frozen=True)
class CRGSurface:
    """A road surface read from an OpenCRG file.

    Attributes
    ----------
    u : ndarray, shape (n_u,)
        Distances along the reference line, m (increasing).
    v : ndarray, shape (n_v,)
        Lateral positions of the long sections, m, positive to the left (increasing).
    z : ndarray, shape (n_u, n_v)
        Elevation, m, slope and banking applied; NaN where the file marks a value missing.
    data_lines : ndarray of int, shape (n_u,)
        The file line (1-based) where each row's data starts (for text formats; for the
        binary ones, the separator line).
    header : dict
        The ``$ROAD_CRG`` parameters as read (values as text).
    path : str
    """

    u: np.ndarray
    v: np.ndarray
    z: np.ndarray
    data_lines: np.ndarray
    header: dict[str, str]
    path: str

    def tracks(self, v_left: float, v_right: float, missing: str = "error") -> tuple[Any, Any]:
        """Elevation along u at the lateral positions ``v_left`` and ``v_right`` (m), each by
        linear interpolation between the neighbouring long sections.

        ``missing="error"`` refuses a missing value the tracks need, naming its line;
        ``"interpolate"`` fills it linearly along u from the nearest values present.
        """
        out = []
        for name, vv in (("left", v_left), ("right", v_right)):
            if not self.v[0] <= vv <= self.v[-1]:
                raise param_error(
                    "offset",
                    f"{self.path}: the {name} track at v = {vv:g} m is outside the long "
                    f"sections (v = {self.v[0]:g} .. {self.v[-1]:g} m); choose offset "
                    "and track inside",
                )  # fmt: skip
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
            out.append(np.asarray(z, dtype=np.float64))
        return out[0], out[1]




def _real(path: str, line: int, key: str, text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise param_error("path", f"{path} line {line}: {key} = {text!r} is not a number") from None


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
    # the data block starts after the first line that begins with $$$$
    sep = None
    pos = 0
    n_header = 0
    while pos < len(raw):
        end = raw.find(b"\n", pos)
        end = len(raw) if end < 0 else end
        n_header += 1
        if raw.startswith(_SEPARATOR, pos):
            sep = end + 1
            break
        pos = end + 1
    if sep is None:
        raise param_error(
            "path",
            f"{path}: no road data: the $$$$ separator line before the data block is "
            "missing (is this an OpenCRG file?)",
        )  # fmt: skip
    header_text = raw[:pos].decode("latin-1").splitlines()
    params: dict[str, tuple[str, int]] = {}
    channels: list[tuple[str, str, int]] = []
    fmt, fmt_line = "KRBI", 0
    block = None
    seen_blocks = set()
    for i, line in enumerate(header_text, start=1):
        if line.startswith("*"):
            continue
        if line.startswith("$"):
            name = line[1:].split("!")[0].strip().upper()
            if name.startswith("!") or not name:
                continue  # "$!****" separator comment, or a bare "$" ending a block
            block = name
            seen_blocks.add(name)
            if name in ("ROAD_CRG_MODS", "ROAD_CRG_FILE"):
                what = "modifiers" if name == "ROAD_CRG_MODS" else "a reference to another file"
                raise param_error(
                    "path",
                    f"{path} line {i}: ${name} ({what}) is not supported; apply it with "
                    "the OpenCRG tools and save the result",
                )  # fmt: skip
            continue
        text = line.split("!")[0].strip()
        if not text or block in (None, "CT", "ROAD_CRG_OPTS", "ROAD_CRG_MPRO"):
            continue
        if block == "ROAD_CRG":
            if "=" not in text:
                raise param_error(
                    "path",
                    f"{path} line {i}: expected KEY = value in $ROAD_CRG, got {text!r}",
                )
            key, value = (s.strip() for s in text.split("=", 1))
            params[key.upper()] = (value, i)
        elif block == "KD_DEFINITION":
            if text.startswith("#:"):
                fmt, fmt_line = text[2:].strip().upper(), i
                if fmt not in _FORMATS:
                    raise param_error(
                        "path",
                        f"{path} line {i}: data format {fmt!r} is not one of "
                        f"{', '.join(_FORMATS)}",
                    )  # fmt: skip
            elif text.startswith("D:"):
                if "," not in text:
                    raise param_error(
                        "path",
                        f"{path} line {i}: a channel needs 'D:name,unit', got {text!r}",
                    )
                name, unit = (s.strip() for s in text[2:].split(",", 1))
                channels.append((" ".join(name.split()), unit.split(",")[0].strip(), i))
            elif text.startswith("U:"):
                continue  # a virtual channel, for viewing only
            else:
                raise param_error(
                    "path",
                    f"{path} line {i}: unexpected line in $KD_Definition: {text!r}",
                )
    if "KD_DEFINITION" not in seen_blocks or not channels:
        raise param_error(
            "path",
            f"{path}: no $KD_Definition block with D: channels before the data",
        )
    del fmt_line

    def param(key: str, default: float | None = None) -> float | None:
        if key not in params:
            return default
        value, line = params[key]
        return _real(path, line, key, value)

    # channel roles
    v_list: list[float] = []
    section_cols: list[int] = []
    role: dict[str, int] = {}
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
                v = _real(path, line, "v", m_at.group(1))
            else:
                right, inc = param("LONG_SECTION_V_RIGHT"), param("LONG_SECTION_V_INCREMENT")
                if right is None or inc is None:
                    raise param_error(
                        "path",
                        f"{path} line {line}: numbered long sections need "
                        "LONG_SECTION_V_RIGHT and LONG_SECTION_V_INCREMENT in $ROAD_CRG",
                    )  # fmt: skip
                v = right + (int(m_k.group(1)) - 1) * inc
            v_list.append(v)
            section_cols.append(c)
        elif low in ("reference line slope", "reference line banking", "reference line u",
                     "reference line phi", "reference line x", "reference line y"):  # fmt: skip
            role[low.split()[-1]] = c
        else:
            raise param_error("path", f"{path} line {line}: unknown channel {name!r}")
    if not section_cols:
        raise param_error("path", f"{path}: no long section channel (D:long section ...,m)")
    v_arr = np.array(v_list)
    order = np.argsort(v_arr, kind="stable")
    if np.any(np.diff(v_arr[order]) <= 0):
        raise param_error("path", f"{path}: two long sections at the same v")

    # data block
    nch = len(channels)
    kind, width = _FORMATS[fmt]
    data = raw[sep:]
    start_u, end_u = param("REFERENCE_LINE_START_U", 0.0), param("REFERENCE_LINE_END_U")
    inc_u = param("REFERENCE_LINE_INCREMENT")
    expect = None
    if end_u is not None and inc_u is not None:
        if not inc_u > 0:
            raise param_error(
                "path",
                f"{path} line {params['REFERENCE_LINE_INCREMENT'][1]}: "
                f"REFERENCE_LINE_INCREMENT = {inc_u:g} must be > 0",
            )  # fmt: skip
        expect = int(round((end_u - start_u) / inc_u)) + 1
    if kind == "text":
        values, lines = _text_rows(path, data, nch, width, n_header + 1)
    else:
        flat = np.frombuffer(data[: len(data) // width * width], dtype=kind).astype(np.float64)
        n_rows = flat.size // nch
        values = flat[: n_rows * nch].reshape(n_rows, nch)
        if expect is not None:
            if n_rows < expect:
                raise param_error(
                    "path",
                    f"{path} line {n_header}: the binary data holds {n_rows} rows of "
                    f"{nch} channels, the header's u grid needs {expect}",
                )  # fmt: skip
            values = values[:expect]
        else:  # the last record is padded with NaN
            while len(values) and np.isnan(values[-1]).all():
                values = values[:-1]
        lines = np.full(len(values), n_header)
    if expect is not None and kind == "text" and len(values) != expect:
        raise param_error(
            "path",
            f"{path} line {n_header + 1}: {len(values)} data rows, but the header's u "
            f"grid ({start_u:g} .. {end_u:g} m by {inc_u:g} m) has {expect}",
        )  # fmt: skip
    if len(values) < 2:
        raise param_error(
            "path",
            f"{path}: the data block needs at least 2 rows, got {len(values)}",
        )
    if "u" in role:
        u = values[:, role["u"]]
    elif inc_u is not None:
        u = start_u + inc_u * np.arange(len(values))
    else:
        raise param_error(
            "path",
            f"{path}: no u grid: give REFERENCE_LINE_INCREMENT in $ROAD_CRG or a "
            "D:reference line u,m channel",
        )  # fmt: skip
    if not (np.isfinite(u).all() and np.all(np.diff(u) > 0)):
        k = int(np.argmax(~np.isfinite(u[1:]) | (np.diff(u) <= 0))) + 1
        raise param_error("path", f"{path} line {int(lines[k])}: u must increase, got u = {u[k]!r}")
    z = values[:, section_cols][:, order]
    z_ref = np.full(len(u), param("REFERENCE_LINE_START_Z", 0.0))
    if "slope" in role:
        s = values[:, role["slope"]]
        if not np.isfinite(s).all():
            k = int(np.flatnonzero(~np.isfinite(s))[0])
            raise param_error(
                "path",
                f"{path} line {int(lines[k])}: the reference line slope is missing",
            )
        z_ref = z_ref + np.concatenate([[0.0], np.cumsum(0.5 * (s[1:] + s[:-1]) * np.diff(u))])
    z = z + z_ref[:, None]
    if "banking" in role:
        b = values[:, role["banking"]]
        if not np.isfinite(b).all():
            k = int(np.flatnonzero(~np.isfinite(b))[0])
            raise param_error(
                "path",
                f"{path} line {int(lines[k])}: the reference line banking is missing",
            )
        z = z + b[:, None] * v_arr[order][None, :]
    return CRGSurface(u=np.ascontiguousarray(u), v=v_arr[order], z=np.ascontiguousarray(z),
                      data_lines=np.asarray(lines, dtype=np.int64),
                      header={k: v for k, (v, _) in params.items()}, path=path)  # fmt: skip


def _text_rows(
    path: str, data: bytes, nch: int, width: int, first_line: int
) -> tuple[np.ndarray, np.ndarray]:
    """Rows of the LRFI/LDFI data block: every row starts a new 80-byte record, fixed-width
    fields, ``*`` marking a missing value."""
    per = 80 // width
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
