"""OpenCRG files of every form the format defines (issue 23), and binary files written from
the format's byte layout (issue 24).

Compared with: files this test writes byte by byte from the ASAM OpenCRG format description
(header sections, defaults of a minimal header, placeholders, file references, modifiers,
options), each of a surface whose heights the test knows in closed form. The binary data are
encoded here from the IEEE 754 definition (sign bit, biased exponent, fraction; big-endian
byte order) and the record layout (values filling 80-byte records row after row, the last
record padded with NaN), not with ``struct`` or numpy, so a misreading shared with the writer
of ``test_measured_roads.py`` (byte order, record layout, sign of v, placeholders) cannot
pass both. Bad files must fail naming the cause (file and line, or section and key).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import damperx
from damperx.crg import read_crg

# --- the byte layout, from the format description ---------------------------------------------


def ieee_be(value: float, width: int) -> bytes:
    """IEEE 754 binary32 (width 4) or binary64 (width 8), big-endian, from the definition:
    ``(-1)^s 1.f 2^(e - bias)``. NaN is the quiet NaN (exponent all ones, fraction MSB set).
    Exact only for values the format represents exactly (checked)."""
    exp_bits, frac_bits = (8, 23) if width == 4 else (11, 52)
    bias = 2 ** (exp_bits - 1) - 1
    if math.isnan(value):
        bits = ((2**exp_bits - 1) << frac_bits) | (1 << (frac_bits - 1))
    elif value == 0.0:
        bits = (1 << (exp_bits + frac_bits)) if math.copysign(1.0, value) < 0 else 0
    else:
        sign = 1 if value < 0 else 0
        m, e = math.frexp(abs(value))  # |value| = m 2^e, 0.5 <= m < 1, i.e. (2m) 2^(e-1)
        biased = e - 1 + bias
        assert 0 < biased < 2**exp_bits - 1, value  # a normal number
        frac = (2.0 * m - 1.0) * 2.0**frac_bits
        assert frac == int(frac), f"{value} is not exact in {width} bytes"
        bits = (sign << (exp_bits + frac_bits)) | (biased << frac_bits) | int(frac)
    return bits.to_bytes(width, "big")


def binary_records(rows: np.ndarray, width: int) -> bytes:
    """The kernel (KRBI/KDBI) data block: the values row after row, filling 80-byte records,
    the last one padded with NaN."""
    out = b"".join(ieee_be(float(v), width) for v in np.asarray(rows, dtype=float).ravel())
    while len(out) % 80:
        out += ieee_be(float("nan"), width)
    return out


def text_records(rows: np.ndarray, width: int) -> bytes:
    """The long (LRFI/LDFI) data block: each row starts an 80-byte record, fields of
    ``width`` characters, NaN written as the ``*missing*`` placeholder."""
    per = 80 // width
    recs = []
    for row in np.asarray(rows, dtype=float):
        for k in range(0, len(row), per):
            fields = []
            for v in row[k : k + per]:
                if np.isnan(v):
                    fields.append("*missing*".rjust(width))
                elif width == 10:
                    fields.append(f"{v:10.6f}")
                else:
                    fields.append(f"{v:20.12e}")
            recs.append("".join(fields))
    return ("\n".join(recs) + "\n").encode("latin-1")


def write(path, header: str, data: bytes = b"") -> str:
    path.write_bytes(header.encode("latin-1") + data)
    return str(path)


def sections_of(n_u: int, n_v: int, unit: float = 1e-3) -> np.ndarray:
    """Known section heights (m) that vary along u and across v: multiples of ``unit`` within
    5 units of 0 (1 mm: exact in 6 decimals for the text formats; 2^-10 m: exact in float32
    for the binary ones)."""
    i, j = np.meshgrid(np.arange(n_u), np.arange(n_v), indexing="ij")
    return ((i * 7 + j * 3) % 11 - 5) * unit


# --- binary files from the byte layout (issue 24) ---------------------------------------------


@pytest.mark.parametrize("with_end_u", [False, True])
def test_krbi_from_the_byte_layout(tmp_path, with_end_u):
    """KRBI: 4-byte big-endian reals, 7 channels (a slope whose first value is a NaN
    placeholder, then long sections 1..6 numbered from the right border), so rows straddle the
    20-value records; the rows come from the data size (padding) or from the header's u
    grid. Heights against the closed form, exactly: every value is exact in float32 and the
    slope sums are dyadic."""
    n_u, n_v, du = 23, 6, 0.5
    sec = sections_of(n_u, n_v, 2.0**-10)
    slope = (np.arange(n_u) % 5 - 2) * 2.0**-8
    slope[0] = np.nan  # the first row's slope is unused: the format writes a placeholder
    rows = np.column_stack([slope, sec])
    data = binary_records(rows, 4)
    assert len(data) == 9 * 80  # 161 values in 9 records of 20, 19 of them NaN padding
    end_u = f"REFERENCE_LINE_END_U = {730.0 + du * (n_u - 1)}\n" if with_end_u else ""
    header = ("$CT\nwritten from the format's byte layout\n$\n$ROAD_CRG\n"
              "REFERENCE_LINE_START_U = 730.0\n" + end_u +
              f"REFERENCE_LINE_INCREMENT = {du}\nREFERENCE_LINE_START_Z = 1.5\n"
              "LONG_SECTION_V_RIGHT = -1.25\nLONG_SECTION_V_INCREMENT = 0.5\n$\n"
              "$KD_DEFINITION\n#:KRBI\nD:reference line slope,m/m\n" +
              "".join(f"D:long section {k},m\n" for k in range(1, n_v + 1)) +
              "$\n$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$\n")  # fmt: skip
    s = read_crg(write(tmp_path / "k.crg", header, data))
    np.testing.assert_array_equal(s.u, 730.0 + du * np.arange(n_u))
    np.testing.assert_array_equal(s.v, -1.25 + 0.5 * np.arange(n_v))  # section 1 is rightmost
    z_ref = 1.5 + np.concatenate([[0.0], np.cumsum(slope[1:] * du)])
    np.testing.assert_array_equal(s.z, sec + z_ref[:, None])
    # v is positive to the left: the left track at the left border reads section 6
    road = damperx.ProfileRoad.from_crg(s.path, offset=0.0, track=2.5)
    np.testing.assert_array_equal(road.left, s.z[:, -1] - s.z[0, -1])
    np.testing.assert_array_equal(road.right, s.z[:, 0] - s.z[0, 0])
    np.testing.assert_array_equal(road.x, du * np.arange(n_u))


def test_kdbi_from_the_byte_layout(tmp_path):
    """KDBI: 8-byte big-endian doubles, 10 to a record; an explicit u channel with uneven
    spacing, a banking channel (one value per row) and 'long section at v =' channels given
    out of order. Heights against the closed form z = section + banking v, exactly."""
    n_u = 13
    u = 5.0 + np.cumsum(np.r_[0.0, np.tile([0.25, 0.5, 0.75], 4)])
    v = np.array([0.8, -0.4, 0.0, -1.2])  # the file's column order
    sec = sections_of(n_u, 4, 2.0**-10) + 0.125
    banking = (np.arange(n_u) % 3 - 1) * 2.0**-6
    data = binary_records(np.column_stack([u, banking, sec]), 8)
    assert len(data) == 8 * 80  # 78 values in 8 records of 10
    header = ("$ROAD_CRG\n$\n$KD_DEFINITION\n#:KDBI\nD:reference line u,m\n"
              "D:reference line banking,m/m\n" +
              "".join(f"D:long section at v = {vv:.3f},m\n" for vv in v) + "$\n$$$$\n")  # fmt: skip
    s = read_crg(write(tmp_path / "d.crg", header, data))
    order = np.argsort(v)
    np.testing.assert_array_equal(s.u, u)
    np.testing.assert_array_equal(s.v, v[order])
    np.testing.assert_array_equal(s.z, (sec + banking[:, None] * v[None, :])[:, order])


def test_binary_layout_errors_name_the_cause(tmp_path):
    """Truncated values, too few rows and data past the u grid are each refused by name."""
    sec = sections_of(6, 2, 2.0**-10)
    head = ("$ROAD_CRG\nREFERENCE_LINE_INCREMENT = 1.0\n{end}$\n$KD_DEFINITION\n#:KRBI\n"
            "D:long section at v = -1,m\nD:long section at v = 1,m\n$\n$$$$\n")  # fmt: skip
    data = binary_records(sec, 4)
    p = tmp_path / "b.crg"
    with pytest.raises(damperx.ParameterError, match="not a whole number of 4-byte values"):
        read_crg(write(p, head.format(end=""), data[:-3]))
    with pytest.raises(damperx.ParameterError, match="holds 6 rows of 2 channels, but .* needs 9"):
        read_crg(write(p, head.format(end="REFERENCE_LINE_END_U = 8\n"), data))
    extra = binary_records(np.vstack([sec, sec]), 4)
    with pytest.raises(damperx.ParameterError, match="holds 12 rows .* more than .* needs 6"):
        read_crg(write(p, head.format(end="REFERENCE_LINE_END_U = 5\n"), extra))


# --- the header: minimal forms and their defaults ---------------------------------------------

N_U, N_V = 23, 7
SEC = sections_of(N_U, N_V)

MINIMAL = ("$CT\n$\n$ROAD_CRG\nREFERENCE_LINE_INCREMENT = 1.0\nLONG_SECTION_V_INCREMENT = 0.50\n"
           "$\n$KD_Definition\n#:LRFI\n" +
           "".join(f"D:long section {k},m\n" for k in range(1, N_V + 1)) + "$\n$$$$\n")  # fmt: skip

FULL = ("$CT                                   ! comment text block\n"
        "the minimal file's commented twin\n"
        "$!**********************************************************************\n"
        "$ROAD_CRG                                          ! crg road parameters\n"
        "REFERENCE_LINE_START_U   = 0.0\n"
        "REFERENCE_LINE_END_U     = 22.0\n"
        "REFERENCE_LINE_INCREMENT = 1.0\n"
        "REFERENCE_LINE_START_X   = 0.0           ! plan view: read past\n"
        "LONG_SECTION_V_RIGHT     =-1.50           ! right border\n"
        "LONG_SECTION_V_LEFT      = 1.50           ! left border\n"
        "LONG_SECTION_V_INCREMENT = 0.50\n"
        "$!**********************************************************************\n"
        "$KD_Definition                        ! sequential data definition block\n"
        "#:LRFI                                 ! text, real numbers\n"
        "U:reference line u,m,0,1.0             ! virtual channel\n" +
        "".join(f"D:long section {k},m                     ! section {k}\n"
                for k in range(1, N_V + 1)) +
        "$!**********************************************************************\n"
        "* a comment line before the data\n"
        "$$$$$$$$10$$$$$$$$20$$$$$$$$30$$$$$$$$40$$$$$$$$50$$$$$$$$60$$$$$$$$70$$$$$$$$80\n")  # fmt: skip


def test_minimal_form_equals_its_full_twin(tmp_path):
    """A minimal header (the increments only, numbered sections, lone-$ terminators, no
    comments) gives the same surface and the same profile as its commented full twin: u from
    0, sections centred on the reference line (v = -1.5 .. 1.5); both against the known
    heights."""
    data = text_records(SEC, 10)
    a = read_crg(write(tmp_path / "min.crg", MINIMAL, data))
    b = read_crg(write(tmp_path / "full.crg", FULL, data))
    np.testing.assert_array_equal(a.u, np.arange(N_U, dtype=float))
    np.testing.assert_array_equal(a.v, -1.5 + 0.5 * np.arange(N_V))
    np.testing.assert_allclose(a.z, SEC, rtol=0, atol=1e-12)
    for name in ("u", "v", "z"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    ra = damperx.ProfileRoad.from_crg(a.path, offset=0.2, track=1.6)
    rb = damperx.ProfileRoad.from_crg(b.path, offset=0.2, track=1.6)
    for name in ("x", "left", "right"):
        np.testing.assert_array_equal(getattr(ra, name), getattr(rb, name))


@pytest.mark.parametrize(
    "v_keys, v0, inc",
    [
        ("LONG_SECTION_V_LEFT = 2.0\nLONG_SECTION_V_INCREMENT = 0.25\n", 0.5, 0.25),
        ("LONG_SECTION_V_RIGHT = -1.0\nLONG_SECTION_V_INCREMENT = 0.25\n", -1.0, 0.25),
        ("LONG_SECTION_V_RIGHT = -1.0\nLONG_SECTION_V_LEFT = 2.0\n", -1.0, 0.5),
    ],
)
def test_numbered_sections_from_any_two_of_right_left_increment(tmp_path, v_keys, v0, inc):
    """The v grid of numbered sections from the increment and one border, or both borders
    (closed form: v_k = right + (k - 1) increment)."""
    head = MINIMAL.replace("LONG_SECTION_V_INCREMENT = 0.50\n", v_keys)
    s = read_crg(write(tmp_path / "v.crg", head, text_records(SEC, 10)))
    np.testing.assert_allclose(s.v, v0 + inc * np.arange(N_V), rtol=0, atol=1e-12)


def test_placeholders_slope_per_interval_and_banking(tmp_path):
    """A slope channel whose first field is the **unused** placeholder (the slope belongs to
    the interval ending at its row), a banking channel and a *missing* section value, in
    LDFI (4 numbers of 20 characters to a record, so each row takes 2 records). Against
    z = section + z0 + sum of slope * increment + banking v."""
    n_u, du = 12, 0.5
    v = np.array([-1.0, 0.0, 0.5, 1.0])
    sec = sections_of(n_u, 4)
    slope = 0.001 * (np.arange(n_u) - 4.0)
    banking = 0.002 * np.arange(n_u)
    rows = np.column_stack([slope, banking, sec])
    body = text_records(rows, 20).decode("latin-1").split("\n")
    body[0] = "**unused**".rjust(20) + body[0][20:]  # the first row's slope
    head = ("$ROAD_CRG\nREFERENCE_LINE_INCREMENT = 0.5\nREFERENCE_LINE_START_Z = -3.25\n$\n"
            "$KD_DEFINITION\n#:LDFI\nD:reference line slope,m/m\nD:reference line banking,m/m\n" +
            "".join(f"D:long section at v = {vv},m\n" for vv in v) + "$\n$$$$\n")  # fmt: skip
    s = read_crg(write(tmp_path / "p.crg", head, "\n".join(body).encode("latin-1")))
    z_ref = -3.25 + np.concatenate([[0.0], np.cumsum(slope[1:] * du)])
    want = sec + z_ref[:, None] + banking[:, None] * v[None, :]
    np.testing.assert_allclose(s.z, want, rtol=0, atol=1e-12)
    # a *missing* section value under a track is refused naming its line, or filled along u
    missing = rows.copy()
    missing[5, 2 + 3] = np.nan  # the section at v = 1
    p = write(tmp_path / "m.crg", head, text_records(missing, 20))
    sep_line = head.count("\n")
    with pytest.raises(damperx.ParameterError, match=rf"line {sep_line + 1 + 5 * 2}: .*left"):
        damperx.ProfileRoad.from_crg(p, offset=0.5, track=1.0)  # left track at v = 1
    filled = damperx.ProfileRoad.from_crg(p, offset=0.5, track=1.0, missing="interpolate")
    col = sec[:, 3] + z_ref + banking
    col -= col[0]  # datum "start"
    assert filled.left[5] == pytest.approx(0.5 * (col[4] + col[6]), abs=1e-12)
    np.testing.assert_allclose(np.delete(filled.left, 5), np.delete(col, 5), rtol=0, atol=1e-12)


def test_constant_slope_and_banking_from_the_header(tmp_path):
    """Without channels, REFERENCE_LINE_START_S and _START_B are a constant slope and
    banking; an END_ value that differs, or an END_Z the slope does not reach, is refused by
    name."""
    head = MINIMAL.replace("REFERENCE_LINE_INCREMENT = 1.0\n",
                           "REFERENCE_LINE_INCREMENT = 1.0\nREFERENCE_LINE_START_S = 0.02\n"
                           "REFERENCE_LINE_START_B = -0.01\nREFERENCE_LINE_END_Z = 0.44\n")  # fmt: skip
    s = read_crg(write(tmp_path / "c.crg", head, text_records(SEC, 10)))
    v = -1.5 + 0.5 * np.arange(N_V)
    want = SEC + 0.02 * np.arange(N_U)[:, None] - 0.01 * v[None, :]
    np.testing.assert_allclose(s.z, want, rtol=0, atol=1e-12)
    for extra, pattern in (("REFERENCE_LINE_END_S = 0.03\n", "END_S = 0.03 differs"),
                           ("REFERENCE_LINE_END_B = 0.0\n", "END_B = 0 differs"),
                           ("REFERENCE_LINE_END_Z = 1.0\n", "END_Z = 1 but")):  # fmt: skip
        bad = head.replace("REFERENCE_LINE_END_Z = 0.44\n", extra)
        with pytest.raises(damperx.ParameterError, match=pattern):
            read_crg(write(tmp_path / "bad.crg", bad, text_records(SEC, 10)))


def test_separators_comments_and_record_width(tmp_path):
    """A separator of two $ with an inline comment, '$!***' section ends, comment lines,
    characters past column 72 of a header record (ignored, as the format says) and
    lower-case keys with tabs, as the format's binary samples write them."""
    head = ("$ROAD_CRG_OPTS\nwarn_curv_local\t\t =  0.0\n$\n$road_crg\n"
            "reference_line_increment =  1.0" + " " * 41 + "7\n"
            "long_section_v_increment =  5.0000000000000000e-001\n$!****\n* note\n"
            "$KD_DEFINITION\n#:LRFI\n" +
            "".join(f"D:long section {k},m\n" for k in range(1, N_V + 1)) +
            "$$ ! the data follow\n")  # fmt: skip
    s = read_crg(write(tmp_path / "s.crg", head, text_records(SEC, 10)))
    np.testing.assert_array_equal(s.u, np.arange(N_U, dtype=float))
    np.testing.assert_allclose(s.z, SEC, rtol=0, atol=1e-12)


# --- file references -----------------------------------------------------------------------------


def _target(folder, mods: str = "") -> str:
    folder.mkdir(exist_ok=True)
    return write(folder / "road.crg", MINIMAL.replace("$CT\n$\n", "$CT\n$\n" + mods),
                 text_records(SEC, 10))  # fmt: skip


def test_file_reference_forms(tmp_path, monkeypatch):
    """$ROAD_CRG_FILE: an absolute path split over two lines, a path relative to the current
    directory (as the format says), and one through an environment variable. The target's
    modifiers apply unless the referencing file has a modifier section (even empty), which
    replaces them; the referencing file's own road data are ignored."""
    target = _target(tmp_path / "data", "$ROAD_CRG_MODS\nSCALE_Z_GRID = 2.0\n$\n")
    half = len(target) // 2
    ref = ("$CT\nroad data elsewhere\n$\n$ROAD_CRG_FILE          ! crg file reference\n"
           f"{target[:half]}\n{target[half:]}\n$\n")  # fmt: skip
    s = read_crg(write(tmp_path / "abs.crg", ref + MINIMAL[4:], text_records(SEC * 0, 10)))
    np.testing.assert_allclose(s.z, 2.0 * SEC, rtol=0, atol=1e-12)  # the target's data, mods
    assert s.files == (str(tmp_path / "abs.crg"), target)
    # relative to the current directory, with an empty modifier section: no modifiers
    (tmp_path / "run").mkdir()
    monkeypatch.chdir(tmp_path / "run")
    rel = "$ROAD_CRG_FILE\n  ../data/road.crg   ! relative path\n$\n$ROAD_CRG_MODS\n$\n"
    s = read_crg(write(tmp_path / "rel.crg", rel))
    np.testing.assert_allclose(s.z, SEC, rtol=0, atol=1e-12)
    assert s.modifiers == {}
    # an environment variable, and the referencing file's own modifiers
    monkeypatch.setenv("DAMPERX_TEST_CRG", str(tmp_path / "data"))
    env = "$ROAD_CRG_FILE\n$DAMPERX_TEST_CRG/road.crg\n$\n$ROAD_CRG_MODS\nSCALE_Z_GRID = 3\n$\n"
    s = read_crg(write(tmp_path / "env.crg", env))
    np.testing.assert_allclose(s.z, 3.0 * SEC, rtol=0, atol=1e-12)
    road = damperx.ProfileRoad.from_crg(tmp_path / "env.crg", track=1.0, datum="none")
    np.testing.assert_allclose(road.left, 3.0 * SEC[:, 4], rtol=0, atol=1e-12)


def test_file_reference_errors_name_the_reference(tmp_path, monkeypatch):
    """A missing target names the reference, its line and where it was looked for (and where
    it does exist); an unset variable, an empty section and a reference to a reference are
    each refused by name; a file with neither data nor a reference says both."""
    _target(tmp_path / "data")
    monkeypatch.chdir(tmp_path)
    p = write(tmp_path / "data" / "ref.crg", "$CT\n$\n$ROAD_CRG_FILE\n./road.crg\n$\n")
    with pytest.raises(damperx.ParameterError) as e:
        read_crg(p)
    msg = str(e.value)
    assert e.value.parameter == "path" and p in msg and "line 4" in msg
    assert "no road data of its own" in msg and "'./road.crg'" in msg
    assert str(tmp_path / "road.crg") in msg and "current directory" in msg
    assert f"at {tmp_path / 'data' / './road.crg'}" in msg  # where it does exist
    monkeypatch.delenv("DAMPERX_NO_SUCH_DIR", raising=False)
    p = write(tmp_path / "env.crg", "$ROAD_CRG_FILE\n$DAMPERX_NO_SUCH_DIR/road.crg\n$\n")
    with pytest.raises(damperx.ParameterError, match=r"uses \$DAMPERX_NO_SUCH_DIR, which is not"):
        read_crg(p)
    p = write(tmp_path / "empty.crg", "$ROAD_CRG_FILE\n* nothing\n$\n")
    with pytest.raises(damperx.ParameterError, match="line 1: the \\$ROAD_CRG_FILE section names"):
        read_crg(p)
    write(tmp_path / "hop.crg", "$ROAD_CRG_FILE\ndata/road.crg\n$\n")
    p = write(tmp_path / "twice.crg", "$ROAD_CRG_FILE\nhop.crg\n$\n")
    with pytest.raises(damperx.ParameterError, match="'hop.crg' is itself a reference"):
        read_crg(p)
    p = write(tmp_path / "none.crg", MINIMAL.replace("$$$$\n", ""))
    with pytest.raises(damperx.ParameterError, match="no separator line.*no \\$ROAD_CRG_FILE"):
        read_crg(p)


# --- modifiers and options ----------------------------------------------------------------------

V4 = np.array([-1.0, 0.0, 0.5, 1.0])
N4 = 11
SEC4 = sections_of(N4, 4)
SLOPE4 = 0.004 * (np.arange(N4) % 3 - 1.0)
BANK4 = 0.01 + 0.001 * np.arange(N4)
BASE4 = ("$ROAD_CRG\nREFERENCE_LINE_START_U = 2.0\nREFERENCE_LINE_INCREMENT = 0.5\n"
         "REFERENCE_LINE_START_Z = 0.3\n$\n{blocks}$KD_DEFINITION\n#:LRFI\n"
         "D:reference line slope,m/m\nD:reference line banking,m/m\n" +
         "".join(f"D:long section at v = {v},m\n" for v in V4) + "$\n$$$$\n")  # fmt: skip


def _surface4(tmp_path, blocks: str, sec: np.ndarray = SEC4):
    rows = np.column_stack([SLOPE4, BANK4, sec])
    return read_crg(write(tmp_path / "m.crg", BASE4.format(blocks=blocks), text_records(rows, 10)))


def _closed4(z_scale=1.0, s_scale=1.0, b_scale=1.0, u_scale=1.0, v_scale=1.0, sec=SEC4):
    """z = z_scale section + z0 + sum(s_scale slope * u_scale du) + b_scale banking v_scale v."""
    z_ref = 0.3 + np.concatenate([[0.0], np.cumsum(s_scale * SLOPE4[1:] * 0.5 * u_scale)])
    return z_scale * sec + z_ref[:, None] + b_scale * BANK4[:, None] * (v_scale * V4)[None, :]


def test_modifiers_that_act_on_heights_and_the_grid(tmp_path):
    """$ROAD_CRG_MODS scaling, offset and refpoint relocation, each against the closed form;
    curvature and plan-view placement change no height."""
    s = _surface4(tmp_path, "")
    np.testing.assert_allclose(s.z, _closed4(), rtol=0, atol=1e-12)
    cases = [
        ("SCALE_Z_GRID = 2\nSCALE_SLOPE = 0.5\nSCALE_BANKING = 3\n",
         _closed4(z_scale=2, s_scale=0.5, b_scale=3)),
        ("SCALE_LENGTH = 2\nSCALE_WIDTH = 1.5\n", _closed4(u_scale=2, v_scale=1.5)),
        ("REFLINE_OFFSET_Z = 0.7\nREFLINE_OFFSET_X = 5\nREFLINE_OFFSET_PHI = 1.0\n",
         _closed4() + 0.7),
        ("SCALE_CURVATURE = 0.0\nREFLINE_ROTCENTER_X = 3\n", _closed4()),
    ]  # fmt: skip
    for mods, want in cases:
        s = _surface4(tmp_path, f"$ROAD_CRG_MODS\n{mods}$\n")
        np.testing.assert_allclose(s.z, want, rtol=0, atol=1e-12, err_msg=mods)
    s = _surface4(tmp_path, "$ROAD_CRG_MODS\nSCALE_LENGTH = 2\n$\n")
    np.testing.assert_allclose(s.u, 2.0 + 2 * 0.5 * np.arange(N4), rtol=0, atol=1e-12)
    # refpoint: the surface at u = start + 0.5 length + 0.5, v = 0.25 moves to z = -1
    z = _closed4()
    u = 2.0 + 0.5 * np.arange(N4)
    pu = 2.0 + 0.5 * (u[-1] - u[0]) + 0.5
    across = np.array([np.interp(pu, u, z[:, j]) for j in range(4)])
    shift = -1.0 - np.interp(0.25, V4, across)
    mods = ("$ROAD_CRG_MODS\nREFPOINT_U_FRACTION = 0.5\nREFPOINT_U_OFFSET = 0.5\n"
            "REFPOINT_V = 0.25\nREFPOINT_Z = -1.0\nREFPOINT_PHI = 0.3\n$\n")  # fmt: skip
    np.testing.assert_allclose(_surface4(tmp_path, mods).z, z + shift, rtol=0, atol=1e-12)
    # REFPOINT_X alone selects the relocation by refpoint: (start, v = 0) moves to z = 0
    s = _surface4(tmp_path, "$ROAD_CRG_MODS\nREFPOINT_X = 10\n$\n")
    np.testing.assert_allclose(s.z, z - z[0, 1], rtol=0, atol=1e-12)


def test_grid_nan_modes(tmp_path):
    """GRID_NAN_MODE 1 and 2 with GRID_NAN_OFFSET fill missing values at a cross section's
    borders (0, or the nearest valid value, plus the offset) before the reference line is
    added; mode 0 keeps them missing."""
    sec = SEC4.copy()
    sec[3, 0] = np.nan  # right border
    sec[6, 2:] = np.nan  # left border, two values
    want1, want2 = sec.copy(), sec.copy()
    want1[3, 0] = want1[6, 2] = want1[6, 3] = 0.05
    want2[3, 0] = sec[3, 1] + 0.05
    want2[6, 2] = want2[6, 3] = sec[6, 1] + 0.05
    for mode, want in ((1, want1), (2, want2)):
        mods = f"$ROAD_CRG_MODS\nGRID_NAN_MODE = {mode}\nGRID_NAN_OFFSET = 0.05\n$\n"
        s = _surface4(tmp_path, mods, sec)
        np.testing.assert_allclose(s.z, _closed4(sec=want), rtol=0, atol=1e-12)
    s = _surface4(tmp_path, "$ROAD_CRG_MODS\nGRID_NAN_MODE = 0\n$\n", sec)
    assert np.isnan(s.z[3, 0]) and np.isnan(s.z[6, 3])


@pytest.mark.parametrize(
    "mods, pattern",
    [
        ("REFSCALE = 2", r"line \d+: \$ROAD_CRG_MODS REFSCALE is not a modifier damperx knows"),
        ("SCALE_LENGTH = -1", "SCALE_LENGTH = -1 must be > 0"),
        ("SCALE_Z_GRID = 0", "SCALE_Z_GRID = 0 is ambiguous"),
        ("SCALE_SLOPE = x", "SCALE_SLOPE = 'x' is not a number"),
        ("GRID_NAN_MODE = 3", "GRID_NAN_MODE = 3 is not one of 0, 1, 2"),
        ("GRID_NAN_OFFSET = 1", "GRID_NAN_OFFSET needs GRID_NAN_MODE 1 or 2"),
        ("REFPOINT_U = 3\nREFPOINT_U_FRACTION = 0.5", "REFPOINT_U and REFPOINT_U_FRACTION"),
        ("REFPOINT_V_FRACTION = 2", "REFPOINT_V_FRACTION = 2 must be in"),
        ("REFPOINT_U = 100", "refpoint .* is outside the surface"),
        ("REFLINE_OFFSET_Z = 1\nREFPOINT_Z = 0", "relocate the road twice"),
        ("SCALE_WIDTH = 2\nSCALE_WIDTH = 3", "SCALE_WIDTH is given twice"),
    ],
)
def test_modifier_errors_name_the_key(tmp_path, mods, pattern):
    with pytest.raises(damperx.ParameterError, match=pattern) as e:
        _surface4(tmp_path, f"$ROAD_CRG_MODS\n{mods}\n$\n")
    assert str(tmp_path / "m.crg") in str(e.value) and e.value.parameter == "path"


def test_border_options(tmp_path):
    """$ROAD_CRG_OPTS: BORDER_MODE_U = 0 makes from_crg refuse a run past the end
    (outside='error', an explicit outside= wins); BORDER_MODE_V = 2 gives a track past the
    outermost section that section's value plus BORDER_OFFSET_V (0 refuses it);
    BORDER_SMOOTH_UBEG/UEND scale every height linearly from 0 (closed form); the
    reference-line search, message and check options change nothing."""
    s = _surface4(tmp_path, "$ROAD_CRG_OPTS\nBORDER_MODE_U = 0\n$\n")
    assert s.outside == "error"
    assert damperx.ProfileRoad.from_crg(s.path, track=1.0).outside == "error"
    assert damperx.ProfileRoad.from_crg(s.path, track=1.0, outside="hold").outside == "hold"
    assert damperx.ProfileRoad.from_crg(_surface4(tmp_path, "").path, track=1.0).outside == "warn"
    s = _surface4(tmp_path, "$ROAD_CRG_OPTS\nBORDER_MODE_V = 2\nBORDER_OFFSET_V = 0.25\n$\n")
    z = _closed4()
    left, right = s.tracks(1.4, 0.5)
    np.testing.assert_allclose(left, z[:, 3] + 0.25, rtol=0, atol=1e-12)
    np.testing.assert_allclose(right, z[:, 2], rtol=0, atol=1e-12)
    s = _surface4(tmp_path, "$ROAD_CRG_OPTS\nBORDER_MODE_V = 0\n$\n")
    with pytest.raises(damperx.ParameterError, match="outside the long sections") as e:
        s.tracks(1.4, 0.5)
    assert e.value.parameter == "offset"
    s = _surface4(tmp_path, "$ROAD_CRG_OPTS\nBORDER_SMOOTH_UBEG = 2.0\nBORDER_SMOOTH_UEND = 1.5\n"
                            "CHECK_EPS = 1e-6\nLOG_EVAL = 20\nREFLINE_SEARCH_FAR = 1.5\n$\n")  # fmt: skip
    du = 0.5 * np.arange(N4)
    ramp = np.clip(du / 2.0, 0, 1) * np.clip((du[-1] - du) / 1.5, 0, 1)
    np.testing.assert_allclose(s.z, z * ramp[:, None], rtol=0, atol=1e-12)


@pytest.mark.parametrize(
    "opts, pattern",
    [
        ("BORDER_MODE_U = 1", r"BORDER_MODE_U = 1 \(zero beyond the ends\) is not supported"),
        ("BORDER_MODE_U = 3", r"BORDER_MODE_U = 3 \(repeated data beyond the ends\)"),
        ("BORDER_MODE_V = 4", r"BORDER_MODE_V = 4 \(mirrored data beyond the outermost"),
        ("BORDER_MODE_U = 7", "BORDER_MODE_U = 7 is not one of 0, 1, 2, 3, 4"),
        ("BORDER_OFFSET_U = 1.0", "BORDER_OFFSET_U = 1 is not supported: it puts a step"),
        ("BORDER_SMOOTH_UEND = 99", r"BORDER_SMOOTH_UEND = 99 must be in \[0, 5\] m"),
        ("SPEED_LIMIT = 3", r"\$ROAD_CRG_OPTS SPEED_LIMIT is not an option damperx knows"),
    ],
)
def test_option_errors_name_the_key(tmp_path, opts, pattern):
    with pytest.raises(damperx.ParameterError, match=pattern) as e:
        _surface4(tmp_path, f"$ROAD_CRG_OPTS\n{opts}\n$\n")
    assert e.value.parameter == "path"


@pytest.mark.parametrize(
    "change, pattern",
    [
        (("$KD_DEFINITION\n", "$ROAD_CRG\n$\n$KD_DEFINITION\n"), r"line \d+: \$ROAD_CRG appears twice"),
        (("REFERENCE_LINE_INCREMENT = 0.5\n", "REFERENCE_LINE_INCREMENT = 0.5\nREFERENCE_LINE_INCREMENT = 0.5\n"),
         "line 4: REFERENCE_LINE_INCREMENT is given twice"),
        (("REFERENCE_LINE_INCREMENT = 0.5\n", "REFERENCE_LINE_INCREMENT   0.5\n"), "line 3: expected KEY = value"),
        (("REFERENCE_LINE_INCREMENT = 0.5\n", "REFERENCE_LINE_INCREMENT = -0.5\n"), "INCREMENT = -0.5 must be > 0"),
        (("REFERENCE_LINE_INCREMENT = 0.5\n", ""), "no u grid: give REFERENCE_LINE_INCREMENT"),
        (("D:reference line slope,m/m", "D:reference line slope,%"), "slope is in m/m, got unit '%'"),
        (("D:reference line slope,m/m", "D:reference line curvature,1/m"), "unknown channel 'reference line curvature'"),
        (("D:long section at v = -1.0,m", "D:long section 1,m"), "numbered long sections mixed"),
        (("#:LRFI", "#:LRBI"), "data format 'LRBI' is not one of"),
        (("$KD_DEFINITION\n#:LRFI\n", "$KD_DEFINITION\n#:LRFI\nQ:what\n"), "unexpected line in \\$KD_DEFINITION"),
    ],
)  # fmt: skip
def test_header_errors_name_the_cause(tmp_path, change, pattern):
    rows = np.column_stack([SLOPE4, BANK4, SEC4])
    head = BASE4.format(blocks="").replace(*change)
    with pytest.raises(damperx.ParameterError, match=pattern) as e:
        read_crg(write(tmp_path / "h.crg", head, text_records(rows, 10)))
    assert str(tmp_path / "h.crg") in str(e.value) and e.value.parameter == "path"


def test_numbered_sections_without_a_v_grid_are_refused(tmp_path):
    head = MINIMAL.replace("LONG_SECTION_V_INCREMENT = 0.50\n", "LONG_SECTION_V_RIGHT = -1\n")
    with pytest.raises(damperx.ParameterError, match="need LONG_SECTION_V_INCREMENT, or both"):
        read_crg(write(tmp_path / "n.crg", head, text_records(SEC, 10)))
    head = MINIMAL.replace("LONG_SECTION_V_INCREMENT = 0.50\n", "LONG_SECTION_V_INCREMENT = 0.5\n"
                           "LONG_SECTION_V_RIGHT = -1\nLONG_SECTION_V_LEFT = 1\n")  # fmt: skip
    with pytest.raises(damperx.ParameterError, match="LONG_SECTION_V_LEFT = 1 but 7 sections"):
        read_crg(write(tmp_path / "n.crg", head, text_records(SEC, 10)))
    head = MINIMAL.replace("D:long section 7,m", "D:long section 9,m")
    with pytest.raises(damperx.ParameterError, match=r"must be 1\.\.7, each once"):
        read_crg(write(tmp_path / "n.crg", head, text_records(SEC, 10)))
