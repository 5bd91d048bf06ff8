"""CSV tool paths: one point a line, ``x,y,z,i,j,k[,t]``.

Fields are separated by commas (or, on a line without commas, by spaces, tabs or
semicolons). ``#`` starts a comment (whole line or trailing); blank lines are skipped. An
optional header row names the columns (``x y z i j k t``; aliases ``nx ny nz``, ``ex ey ez``,
``time``) in any order; without it the columns are positional and the first data row fixes
whether a ``t`` column is present.

**Units**: a comment before the data naming them — ``# units: mm`` (also ``m``, ``cm``,
``in``) — sets the length unit of x, y, z; otherwise ``--units`` (``units=``) does, else
metres are assumed and the read report says so. Time is in seconds.

**Two readers, one result.** A plain file — leading comment lines, an optional header row,
then only comma-separated numbers, one row a line, with no comment, blank line or odd line
break among them — is read by numpy's C parser (:func:`_read_csv_fast`, ~10x faster for a
million rows). Anything else, and any file the fast reader finds fault with (a bad number, a
zero axis, times that do not increase, a wrong column count), is read line by line by
:func:`_read_csv_lines`, which gives the error with its file, line and value. Both fill the
same :class:`~twa_pin.paths.reading.ReadPoints` and read report, bit for bit
(``tests/test_pathio.py`` pins them equal).
"""

from __future__ import annotations

import io
import re
import warnings

import numpy as np

from ..errors import PathFileError, TwaPinError
from .reading import ReadPoints, number, unit_axis
from .units import LENGTH_UNITS, length_unit

_CSV_ALIASES = {
    "x": "x",
    "y": "y",
    "z": "z",
    "i": "i",
    "j": "j",
    "k": "k",
    "nx": "i",
    "ny": "j",
    "nz": "k",
    "ex": "i",
    "ey": "j",
    "ez": "k",
    "t": "t",
    "time": "t",
}
_UNITS_COMMENT = re.compile(r"#\s*units?\s*[:=]\s*([A-Za-z]+)", re.IGNORECASE)


def _fields(line: str) -> list[str]:
    if "," in line:
        return [f.strip() for f in line.split(",")]
    return [f for f in re.split(r"[\s;]+", line.strip()) if f]


def _header(fields: list[str], source: str, line: int) -> list[str]:
    names = []
    for f in fields:
        key = _CSV_ALIASES.get(f.strip().strip("\"'").lower())
        if key is None:
            raise PathFileError(
                source, line, f"unknown column {f[:40]!r}; expected x,y,z,i,j,k[,t]", field=f[:40]
            )
        if key in names:
            raise PathFileError(source, line, f"column {f!r} given twice", field=f[:40])
        names.append(key)
    missing = [c for c in "xyzijk" if c not in names]
    if missing:
        raise PathFileError(source, line, f"header lacks column(s) {','.join(missing)}")
    return names


def read_csv(
    text: str, pts: ReadPoints, units: str | None = None, *, fast: bool = True
) -> ReadPoints:
    """Fill ``pts`` from CSV text (see the module docstring).

    Args:
        text: the file text.
        pts: the accumulator (its ``source`` and ``report`` are used).
        units: length unit of files that name none (``--units``); ``None``: metres, reported
            as assumed.
        fast: try the numpy reader first (``False``: the line reader only, for tests).
    """
    if fast and _read_csv_fast(text, pts, units):
        return pts
    return _read_csv_lines(text, pts, units)


# Line breaks str.splitlines() honours besides "\n" (and "\r\n"): with one of them in the
# body the fast reader's line numbers would differ from the line reader's.
_ODD_BREAKS = "\r\v\f\x1c\x1d\x1e\x85\u2028\u2029"


def _loadtxt_pieces(body: str, size: int = 1 << 20) -> np.ndarray:
    """``np.loadtxt`` of ``body`` (comma-separated rows, no comments) in pieces of about
    ``size`` characters cut at line ends: the same array, but ``io.StringIO`` (4 bytes a
    character) holds one piece at a time, not a copy of the whole file (issue 15: reading was
    the peak phase of a 1e6-point solve). Rows of different widths raise ``ValueError`` as one
    ``loadtxt`` would (``np.concatenate``)."""
    parts, start = [], 0
    while start < len(body):
        stop = body.find("\n", start + size)
        stop = len(body) if stop < 0 else stop
        piece = io.StringIO(body[start:stop])
        parts.append(np.loadtxt(piece, delimiter=",", comments=None, ndmin=2, dtype=float))
        start = stop + 1
    return parts[0] if len(parts) == 1 else np.concatenate(parts)


def _read_csv_fast(text: str, pts: ReadPoints, units: str | None) -> bool:
    """Read a plain CSV (module docstring) with numpy into ``pts``; ``False`` — and ``pts``
    untouched — for any other file or any fault, which the line reader then reports.

    Fills exactly what :func:`_read_csv_lines` fills: positions [m] ``(n, 3)``, unit axes
    ``(n, 3)`` (normalised as :func:`~twa_pin.paths.reading.unit_axis` does, same rounding),
    1-based lines, ``t`` [s] if a ``t`` column exists, the units and record counts of the
    report. Arrays instead of lists of tuples: no Python object per value.
    """
    source, rep = pts.source, pts.report
    pos, lineno, scale, unit_rec = 0, 1, None, None
    while True:  # leading blank and comment lines; the first units comment counts
        nl = text.find("\n", pos)
        if nl < 0:
            return False
        raw = text[pos:nl]
        stripped = raw.strip()
        if stripped and not stripped.startswith("#"):
            break
        if scale is None:
            m = _UNITS_COMMENT.search(raw)
            if m:
                try:
                    key = length_unit(m.group(1), f"{source}:{lineno} units comment")
                except TwaPinError:  # the line reader raises it with its words
                    return False
                scale, unit_rec = LENGTH_UNITS[key], (key, lineno)
        pos, lineno = nl + 1, lineno + 1
    if "#" in raw:  # a trailing comment (may name units): the line reader's case
        return False
    fields = _fields(stripped)
    header_line = None
    if any(f.strip().strip("\"'").lower() in _CSV_ALIASES for f in fields):
        try:
            names = _header(fields, source, lineno)
        except PathFileError:
            return False
        header_line, body, first = lineno, text[nl + 1 :], lineno + 1
    else:
        if len(fields) not in (6, 7):
            return False
        names = list("xyzijk") + (["t"] if len(fields) == 7 else [])
        body, first = text[pos:], lineno
    body = body.rstrip()  # trailing blank lines hold no data and shift no line number
    if "\r" in body:
        body = body.replace("\r\n", "\n")
    if not body or "#" in body or any(c in body for c in _ODD_BREAKS):
        return False
    rows = body.count("\n") + 1
    if rows > pts.max_points:
        return False
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            data = _loadtxt_pieces(body)
    except ValueError:
        return False
    if data.shape != (rows, len(names)) or not np.all(np.isfinite(data)):
        return False  # a blank line (numpy skips it, the line reader counts it), inf, nan
    col = {name: data[:, k] for k, name in enumerate(names)}
    a, b, c = col["i"], col["j"], col["k"]
    with np.errstate(over="ignore"):
        norm = np.sqrt(a**2 + b**2 + c**2)
    if not np.all(np.isfinite(norm) & (norm >= 1e-12)):
        return False
    t = col.get("t")
    if t is not None and rows > 1 and not np.all(np.diff(t) > 0):
        return False
    # ---- the file is good: fill the accumulator and the report as the line reader would
    rep.format = "csv"
    if unit_rec is not None:
        key, ln = unit_rec
        rep.units, rep.units_source, rep.units_assumed = key, f"header comment line {ln}", False
        rep.record("# units", ln)
    else:
        key = units or "m"
        scale = LENGTH_UNITS[key]
        rep.units = key
        if units:
            rep.units_source, rep.units_assumed = "--units", False
    if header_line is not None:
        rep.record("header", header_line)
    rep.records["row"] = {"count": rows, "first_line": first, "status": "used"}
    pts.lines = np.arange(first, first + rows)
    pts.p = np.column_stack([col["x"] * scale, col["y"] * scale, col["z"] * scale])
    pts.e = np.column_stack([a / norm, b / norm, c / norm])
    pts.feed = np.full(rows, np.nan)
    pts.motion = np.full(rows, "process")
    pts.segment = np.zeros(rows, dtype=int)
    pts.t = None if t is None else t.copy()
    return True


def _read_csv_lines(text: str, pts: ReadPoints, units: str | None) -> ReadPoints:
    """The line-by-line reader: every file, the exact error (file, line, value)."""
    source, rep = pts.source, pts.report
    rep.format = "csv"
    scale = None
    names: list[str] | None = None
    for lineno, raw in enumerate(text.splitlines(), start=1):
        if scale is None:
            m = _UNITS_COMMENT.search(raw)
            if m:
                key = length_unit(m.group(1), f"{source}:{lineno} units comment")
                scale = LENGTH_UNITS[key]
                rep.units, rep.units_source, rep.units_assumed = (
                    key,
                    f"header comment line {lineno}",
                    False,
                )
                rep.record("# units", lineno)
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        fields = _fields(line)
        if names is None:
            if any(f.strip().strip("\"'").lower() in _CSV_ALIASES for f in fields):
                names = _header(fields, source, lineno)
                rep.record("header", lineno)
                continue
            if len(fields) not in (6, 7):
                raise PathFileError(
                    source,
                    lineno,
                    f"{len(fields)} columns; expected 6 (x,y,z,i,j,k) or 7 (x,y,z,i,j,k,t) — "
                    "if this is an APT/CL or robot program, give --format",
                )
            names = list("xyzijk") + (["t"] if len(fields) == 7 else [])
        if scale is None:
            key = units or "m"
            scale = LENGTH_UNITS[key]
            rep.units = key
            if units:
                rep.units_source, rep.units_assumed = "--units", False
        if len(fields) != len(names):
            raise PathFileError(
                source, lineno, f"{len(fields)} columns, expected {len(names)} ({','.join(names)})"
            )
        vals = {n: number(f, source, lineno, n) for n, f in zip(names, fields, strict=True)}
        rep.record("row", lineno)
        pts.add(
            lineno,
            (vals["x"] * scale, vals["y"] * scale, vals["z"] * scale),
            unit_axis([vals["i"], vals["j"], vals["k"]], source, lineno),
        )
        if "t" in vals:
            if pts.t is None:
                pts.t = []
            if pts.t and vals["t"] <= pts.t[-1]:
                raise PathFileError(
                    source,
                    lineno,
                    f"time {vals['t']!r} s does not increase (previous {pts.t[-1]!r} s)",
                    field="t",
                )
            pts.t.append(vals["t"])
    if not pts.p:
        raise PathFileError(source, None, "no data rows (only header, comments or blanks)")
    return pts
