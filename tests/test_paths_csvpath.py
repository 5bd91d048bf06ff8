"""The CSV fast reader (numpy) and the line reader give the same points, lines, report and
tool path on every file the fast reader accepts, and the same error on every file it refuses
(it hands those to the line reader)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import twa_pin.paths.csvpath as csvpath
from twa_pin.errors import InputError
from twa_pin.paths.pathio import load_path, parse_path, write_path_csv
from twa_pin.paths.reading import ReadPoints
from twa_pin.paths.report import ReadReport

APT = Path(__file__).resolve().parent / "data" / "real" / "cam" / "SlewMachine.apt"


def _rows(rng, n, t=False, fmt="{:.6f}", sep=",", size=1.0):
    s = np.linspace(0.0, 3.0, n)
    cols = [size * (400 + 80 * np.cos(s)), size * 80 * np.sin(s), size * (300 + s)]
    cols += [0.2 * np.cos(s), 0.3 * s, -np.ones(n)]
    cols = [c + 1e-3 * rng.standard_normal(n) for c in cols]
    if t:
        cols.append(np.cumsum(0.01 + rng.random(n)))
    table = np.column_stack(cols).tolist()
    return "".join(sep.join(fmt.format(v) for v in row) + "\n" for row in table)


def _varied(rng):
    """(name, text, units) of plain files in the forms users and writers produce."""
    r = _rows(rng, 40)
    return [
        ("bare", r, "mm"),
        ("bare_m", _rows(rng, 5, fmt="{:.9f}", size=1e-3), None),
        ("header", "x,y,z,i,j,k\n" + r, "mm"),
        ("header_aliases_reordered", "nz,X,y,Z,nx,ny\n" + r, "mm"),
        ("time", "x,y,z,i,j,k,t\n" + _rows(rng, 30, t=True), "mm"),
        ("time_positional", _rows(rng, 30, t=True), "mm"),
        ("units_comment", "# made by a CAM script\n# units: mm\n\nx,y,z,i,j,k\n" + r, None),
        ("units_inch", "#units=in\n" + _rows(rng, 12, fmt="{:.4f}"), "mm"),
        ("crlf", ("x,y,z,i,j,k\n" + r).replace("\n", "\r\n"), "mm"),
        ("spaces", "x, y, z, i, j, k\n" + r.replace(",", " , "), "mm"),
        ("scientific", _rows(rng, 25, fmt="{:.15e}"), "mm"),
        ("repr_floats", _rows(rng, 25, fmt="{!r}"), "mm"),
        ("trailing_blank_lines", r + "\n\n  \n", "mm"),
        ("no_final_newline", r.rstrip("\n"), "mm"),
        ("one_row", r.splitlines()[0] + "\n", "mm"),
        ("negative_zero_axis", "0,0,0,-0.0,0,1\n1,0,0,0,-0.0,-1\n", "mm"),
        ("duplicates", r.splitlines()[3] + "\n" + r, "mm"),
    ]


def _read(text, units, fast):
    pts = ReadPoints(source="f.csv", report=ReadReport(source="f.csv"))
    csvpath.read_csv(text, pts, units, fast=fast)
    return pts


def _same_points(a: ReadPoints, b: ReadPoints):
    for name in ("p", "e", "lines", "segment"):
        np.testing.assert_array_equal(np.asarray(getattr(a, name)), np.asarray(getattr(b, name)))
    assert list(np.asarray(a.motion)) == list(np.asarray(b.motion))
    assert (a.t is None) == (b.t is None)
    if a.t is not None:
        np.testing.assert_array_equal(np.asarray(a.t), np.asarray(b.t))
    assert a.report.as_dict() == b.report.as_dict()


def _real_csv(tmp_path):
    """The corpus CAM file (SolidWorks APT, mm, arcs) as twa-pin writes it to CSV."""
    f = tmp_path / "slew.csv"
    write_path_csv(f, load_path(APT))
    return f.read_text()


def test_fast_and_line_reader_agree_on_varied_files(tmp_path):
    rng = np.random.default_rng(7)
    cases = _varied(rng) + [("real_apt_as_csv", _real_csv(tmp_path), None)]
    for name, text, units in cases:
        fast, slow = _read(text, units, True), _read(text, units, False)
        assert isinstance(fast.p, np.ndarray), f"{name}: the fast reader did not take it"
        assert isinstance(slow.p, list)
        _same_points(fast, slow)


def test_load_path_is_the_same_with_either_reader(tmp_path, monkeypatch):
    rng = np.random.default_rng(11)
    cases = _varied(rng) + [("real_apt_as_csv", _real_csv(tmp_path), None)]
    for flip in (False, True):
        for name, text, units in cases:
            kw = {"units": units, "speed": 0.01, "flip_axis": flip, "source": name + ".csv"}
            fast = parse_path(text, **kw)
            with monkeypatch.context() as m:
                m.setattr(csvpath, "_read_csv_fast", lambda *a: False)
                slow = parse_path(text, **kw)
            for attr in ("t", "p", "e"):
                np.testing.assert_array_equal(getattr(fast, attr), getattr(slow, attr), name)
            np.testing.assert_array_equal(fast.motion, slow.motion)
            np.testing.assert_array_equal(fast.segment, slow.segment)
            assert fast.meta == slow.meta, name


BAD = [
    ("1,2,3,0,0,1\n4,5,x,0,0,1\n", "'x' is not a number"),
    ("1,2,3,0,0,1\n4,5,,0,0,1\n", "empty value"),
    ("1,2,3,0,0,1\n4,5,6,0,0,0\n", "is zero"),
    ("1,2,3,0,0,1\n4,5,nan,0,0,1\n", "not finite"),
    ("1,2,3,0,0,1\n4,5,6,1e200,0,0\n", "too large to normalise"),
    ("1,2,3,0,0,1\n4,5,6,0,0,1,7\n", "7 columns, expected 6"),
    ("1,2,3,0,0,1,2\n4,5,6,0,0,1,1\n", "does not increase"),
    ("1,2,3\n", "3 columns; expected 6"),
    ("x,y,z,i,j,q\n1,2,3,0,0,1\n", "unknown column"),
    ("# units: furlong\n1,2,3,0,0,1\n", "unknown length unit"),
    ("# only a comment\n", "no data rows"),
]


@pytest.mark.parametrize(("text", "why"), BAD)
def test_refused_files_get_the_line_readers_error(text, why, monkeypatch):
    pts = ReadPoints(source="bad.csv", report=ReadReport(source="bad.csv"))
    assert csvpath._read_csv_fast(text, pts, None) is False
    assert pts.p == [] and pts.report.records == {}  # untouched
    with pytest.raises(InputError) as fast:
        parse_path(text, source="bad.csv", speed=0.01)
    monkeypatch.setattr(csvpath, "_read_csv_fast", lambda *a: False)
    with pytest.raises(InputError) as slow:
        parse_path(text, source="bad.csv", speed=0.01)
    assert str(fast.value) == str(slow.value) and why in str(fast.value)


def test_files_beyond_the_plain_form_take_the_line_reader():
    rng = np.random.default_rng(3)
    r = _rows(rng, 6)
    for text in (
        r.replace("\n", " # note\n", 1),  # a trailing comment
        "x,y,z,i,j,k # units: mm\n" + r,  # units named on the header line
        r.replace("\n", "\n\n", 2),  # a blank line inside the data
        r.replace(",", ";"),  # another separator
        r.replace(",", " "),
        r.replace("\n", "\x0c\n", 1),  # a line break only str.splitlines() sees
    ):
        pts = ReadPoints(source="f.csv", report=ReadReport(source="f.csv"))
        assert csvpath._read_csv_fast(text, pts, "mm") is False
        _same_points(_read(text, "mm", True), _read(text, "mm", False))


def test_fast_reader_in_pieces_equals_one_loadtxt():
    """The fast reader parses in pieces cut at line ends (no whole-file StringIO, issue 15):
    any piece size gives the array one ``np.loadtxt`` gives; ragged rows still raise."""
    import io

    import numpy as np

    from twa_pin.paths.csvpath import _loadtxt_pieces

    rng = np.random.default_rng(3)
    rows = rng.normal(size=(500, 7))
    body = "\n".join(",".join(repr(v) for v in r) for r in rows.tolist())
    whole = np.loadtxt(io.StringIO(body), delimiter=",", comments=None, ndmin=2, dtype=float)
    for size in (1, 37, 1000, 1 << 20):
        np.testing.assert_array_equal(_loadtxt_pieces(body, size), whole)
    with pytest.raises(ValueError):
        _loadtxt_pieces("1,2,3\n4,5\n6,7,8", 2)
