"""Reading and writing the tool paths users bring (SPEC §6): the dispatcher.

:func:`load_path` reads a file with :func:`read_path_file` (the one place that reads its
bytes), tells the format **by content** (:func:`detect_format`; ``fmt`` forces one), hands the
text to the reader of that format and times the points:

=========  ========================================  ==========================================
format     reader                                    content that identifies it
=========  ========================================  ==========================================
``apt``    :mod:`twa_pin.paths.apt` (APT / CL, NX    ``GOTO/``, ``FEDRAT/``, ``TOOL PATH/``…
           CLSF, SolidWorks CAM…)                    records at line starts
``csv``    :mod:`twa_pin.paths.csvpath`              rows of 6 or 7 numbers, or a header
``fanuc``  :mod:`twa_pin.paths.programs` (TP .ls)    ``/PROG`` and ``/POS`` sections
``abb``    :mod:`twa_pin.paths.programs` (RAPID)     ``MODULE`` with ``robtarget`` data
``kuka``   :mod:`twa_pin.paths.programs` (KRL)       ``E6POS``, ``DEFDAT``, ``LIN {…}``
=========  ========================================  ==========================================

The file extension only breaks a tie when the content says nothing.

**Timing.** Time stamps come from a ``t`` column if present. Otherwise each move takes
``max(|Δp|, ORIENT_LEVER · Δangle) / v`` (so that pure re-orientations take time), where ``v``
is :data:`~twa_pin.paths.apt.RAPID_SPEED` for rapid and air moves, the feed in force
(``FEDRAT``, a program's speed) for process moves, ``speed`` [m/s] where none is in force yet,
else the file's first feed (reported); without any an :class:`InputError` asks for a speed.
Consecutive duplicate points are dropped. **Units** are never silent: the read report
(:mod:`twa_pin.paths.report`, in ``meta["read_report"]``) says which unit was used and why.

Every bad record raises :class:`PathFileError` naming file, 1-based line and field. Files
above :data:`MAX_BYTES` bytes or :data:`MAX_POINTS` points, binary files and non-text content
are refused. Nothing read is ever evaluated: numbers go through ``float`` only.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from ..errors import InputError, PathFileError, quote_name
from ..files import read_bounded
from ..model.frames import as_transform, parse_xyzrpy, rot_x, rot_y
from .apt import DEFAULT_CHORD_TOL, RAPID_SPEED, looks_like_apt, read_apt
from .csvpath import read_csv
from .programs import looks_like_program, read_abb, read_fanuc, read_kuka
from .reading import MOTIONS, ReadPoints
from .report import ReadReport
from .toolpath import ToolPath
from .units import length_unit

__all__ = [
    "APT_EXTENSIONS",
    "CSV_EXTENSIONS",
    "FORMATS",
    "MAX_BYTES",
    "MAX_COORDINATE",
    "MAX_POINTS",
    "ORIENT_LEVER",
    "PROGRAM_EXTENSIONS",
    "detect_format",
    "free_axis_rotation",
    "load_path",
    "parse_path",
    "parse_xyzrpy",
    "read_path_file",
    "write_path_csv",
]

#: Largest file accepted [bytes] (512 MiB).
MAX_BYTES = 512 * 1024 * 1024
#: Largest number of path points accepted.
MAX_POINTS = 5_000_000
#: Largest coordinate accepted [m]: beyond it a file is in another unit (mm, inches).
MAX_COORDINATE = 100.0
#: Lever arm [m] that turns a tool-axis rotation [rad] into a distance for timing.
ORIENT_LEVER = 0.1

CSV_EXTENSIONS = (".csv", ".txt")
APT_EXTENSIONS = (".apt", ".cl", ".cls", ".clsf", ".aptsource")
PROGRAM_EXTENSIONS = {".ls": "fanuc", ".mod": "abb", ".prg": "abb", ".src": "kuka", ".dat": "kuka"}
#: ``fmt`` names (and aliases) to reader kinds.
FORMATS = {"csv": "csv", "apt": "apt", "cl": "apt", "cls": "apt", "clsf": "apt"}
FORMATS.update({"aptsource": "apt", "fanuc": "fanuc", "ls": "fanuc", "tp": "fanuc"})
FORMATS.update({"abb": "abb", "rapid": "abb", "mod": "abb", "kuka": "kuka", "krl": "kuka"})
FORMATS.update({"src": "kuka", "auto": "auto"})
FREE_AXES = ("x", "y", "z")


# --------------------------------------------------------------------------- entry points


def load_path(
    file,
    *,
    part_frame=None,
    speed: float | None = None,
    fmt: str | None = None,
    flip_axis: bool = False,
    max_points: int = MAX_POINTS,
    units: str | None = None,
    chord_tol: float = DEFAULT_CHORD_TOL,
    skip_rapid: bool = False,
    strict: bool = False,
    free_axis: str = "z",
    fk=None,
) -> ToolPath:
    """Load a tool path: APT/CL, CSV or a robot program (FANUC TP, ABB RAPID, KUKA KRL).

    Args:
        file: path (``str`` / ``os.PathLike``) or an open file object (text or binary).
        part_frame: pose of the part frame (for robot programs: the user frame / work object /
            BASE) in the robot base frame: ``pin.SE3``, 4×4 array or ``"x y z roll pitch yaw"``
            [m, rad]; the file's coordinates are read in it. ``None``: the base frame.
        speed: TCP speed [m/s] for process moves that have no feed in force.
        fmt: a key of :data:`FORMATS` to force the format; ``None``/``"auto"``: by content.
        flip_axis: negate the tool axis (APT files whose axis points from tip to spindle).
        max_points: refuse files with more points.
        units: length unit (``m``, ``mm``, ``cm``, ``in``) of files that declare none.
        chord_tol: largest chord-to-arc distance when linearising ``CIRCLE`` [m].
        skip_rapid: drop rapid and air moves.
        strict: an unsupported record (``CYCLE``…) is a :class:`PathFileError` instead of a
            line of the read report.
        free_axis: the tool axis TWA may spin about for robot programs (``x``, ``y``, ``z``).
        fk: ``q (n,) [rad] -> (4, 4)`` TCP pose, for joint-representation robot positions.

    Returns:
        The tool path in the robot base frame; ``meta["read_report"]`` holds the read report
        (:class:`~twa_pin.paths.report.ReadReport` as a dict).

    Raises:
        PathFileError: a bad record (file, line, field named), binary/empty/huge file.
        InputError: unknown format or unit, bad ``speed`` or ``part_frame``, no time information.
    """
    source, data = read_path_file(file)
    companion = None
    if isinstance(file, str | os.PathLike) and Path(source).suffix.lower() == ".src":
        dat = Path(source).with_suffix(".dat")
        if not dat.exists():
            dat = Path(source).with_suffix(".DAT")
        if dat.exists():
            companion = _decode(read_path_file(dat)[1], str(dat))
    return parse_path(
        data,
        fmt,
        source=source,
        part_frame=part_frame,
        speed=speed,
        flip_axis=flip_axis,
        max_points=max_points,
        units=units,
        chord_tol=chord_tol,
        skip_rapid=skip_rapid,
        strict=strict,
        free_axis=free_axis,
        fk=fk,
        companion=companion,
    )


def parse_path(
    data: str | bytes,
    fmt: str | None = None,
    *,
    source: str = "<string>",
    part_frame=None,
    speed: float | None = None,
    flip_axis: bool = False,
    max_points: int = MAX_POINTS,
    units: str | None = None,
    chord_tol: float = DEFAULT_CHORD_TOL,
    skip_rapid: bool = False,
    strict: bool = False,
    free_axis: str = "z",
    fk=None,
    companion: str | None = None,
) -> ToolPath:
    """Parse tool-path text or bytes already in memory; see :func:`load_path`.

    Args:
        data: file content.
        fmt: a key of :data:`FORMATS`; ``None``/``"auto"``: detected from the content.
        source: name used in error messages.
        companion: text of a KUKA ``.dat`` that goes with a ``.src``.
    """
    if fmt is not None and (not isinstance(fmt, str) or fmt.lower().lstrip(".") not in FORMATS):
        raise InputError(f"unknown path format {fmt!r}; known: {', '.join(sorted(FORMATS))}")
    speed = _check_speed(speed)
    units = None if units is None else length_unit(units)
    if free_axis not in FREE_AXES:
        raise InputError(f"free axis must be one of x, y, z, got {free_axis!r}")
    if not (isinstance(chord_tol, int | float) and math.isfinite(chord_tol) and chord_tol > 0):
        raise InputError(f"chord tolerance must be positive [m], got {chord_tol!r}")
    frame = None if part_frame is None else as_transform(part_frame)
    text = _decode(data, source)
    kind = FORMATS.get(fmt.lower().lstrip(".")) if fmt else "auto"
    how = "--format"
    if kind == "auto":
        kind, how = detect_format(text, source)
    pts = ReadPoints(max_points=max_points, source=source, report=ReadReport(source=source))
    if kind == "csv":
        read_csv(text, pts, units)
    elif kind == "apt":
        read_apt(text, pts, units=units, chord_tol=float(chord_tol), strict=strict)
    elif kind == "fanuc":
        read_fanuc(text, pts, fk)
    elif kind == "abb":
        read_abb(text, pts)
    else:
        read_kuka(text, pts, companion, fk)
    pts.report.format = f"{pts.report.format} ({how})"
    if strict and pts.report.unsupported:
        u = pts.report.unsupported[0]
        raise PathFileError(
            source, u["line"], f"{u['why']} (unsupported under --strict-input)", field=u["record"]
        )
    if flip_axis:
        pts.e = -np.asarray(pts.e, dtype=float).reshape(-1, 3)
    _apply_free_axis(pts, free_axis)
    path = _build(pts, source, speed, skip_rapid)
    return path if frame is None else path.transformed(frame)


def detect_format(text: str, source: str = "<string>") -> tuple[str, str]:
    """The reader kind for ``text`` and how it was chosen (``"content"`` / ``"extension"``).

    Robot programs and APT/CL are recognised by their records; a file whose first data line
    holds only numbers is CSV; otherwise the extension decides.

    Raises:
        InputError: nothing in the content or the extension identifies the format.
    """
    prog = looks_like_program(text)
    if prog:
        return prog, "content"
    if looks_like_apt(text):
        return "apt", "content"
    for raw in text.splitlines()[:200]:
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        fields = [f for f in line.replace(",", " ").replace(";", " ").split() if f]
        try:
            [float(f) for f in fields]
            return "csv", "content"
        except ValueError:
            if all(
                f.strip("\"'").lower()
                in {"x", "y", "z", "i", "j", "k", "t", "nx", "ny", "nz", "ex", "ey", "ez", "time"}
                for f in fields
            ):
                return "csv", "content"
            break
    ext = Path(source).suffix.lower()
    if ext in APT_EXTENSIONS:
        return "apt", "extension"
    if ext in PROGRAM_EXTENSIONS:
        return PROGRAM_EXTENSIONS[ext], "extension"
    if ext in CSV_EXTENSIONS:
        return "csv", "extension"
    raise InputError(
        f"{source}: cannot tell the format from the content (no APT record, robot program or "
        f"numeric rows) nor from extension {ext!r}; give --format "
        f"{'|'.join(sorted(set(FORMATS.values()) - {'auto'}))}"
    )


def free_axis_rotation(free_axis: str) -> np.ndarray:
    """The rotation ``A``, shape ``(3, 3)``, whose z column is the tool's ``free_axis``.

    TWA spins the tool about its frame's z axis (SPEC §2). For a tool that works along its x
    (``A = Ry(90°)``) or y (``A = Rx(-90°)``), the TWA tool frame is ``tool · A`` and a program
    orientation ``R`` becomes ``R · A``.
    """
    if free_axis == "x":
        return rot_y(math.pi / 2)
    if free_axis == "y":
        return rot_x(-math.pi / 2)
    if free_axis == "z":
        return np.eye(3)
    raise InputError(f"free axis must be one of x, y, z, got {free_axis!r}")


def write_path_csv(path, toolpath: ToolPath, *, with_time: bool = True) -> None:
    """Write a tool path as CSV ``x,y,z,i,j,k[,t]`` with a header, [m] and [s].

    Values are written with 17 significant digits, so that :func:`load_path` reads back the
    same numbers. Positions and axes are written in the frame the path is expressed in (the
    base frame for a loaded path).

    Args:
        path: output file name.
        toolpath: the path to write.
        with_time: write the ``t`` column.
    """
    if not isinstance(toolpath, ToolPath):
        raise InputError(f"write_path_csv needs a ToolPath, got {type(toolpath).__name__}")
    from ..files import atomic_write_chunks  # written whole or not at all

    header = "x,y,z,i,j,k" + (",t" if with_time else "")
    head = (
        f"# twa_pin tool path '{toolpath.name}': metres, seconds, base frame\n"
        f"# units: m\n{header}\n"
    )
    atomic_write_chunks(path, _path_csv_chunks(toolpath, head, with_time))


def _path_csv_chunks(toolpath: ToolPath, head: str, with_time: bool, rows: int = 5_000):
    """The text of :func:`write_path_csv` in pieces of ``rows`` rows (``head`` first), so a
    million-point path never exists as one string or one ``(N, 7)`` table; one ``%``-format
    per piece (``%.17g`` is ``f"{v:.17g}"``)."""
    yield head
    width = 7 if with_time else 6
    row_fmt = ",".join(["%.17g"] * width) + "\n"
    for start in range(0, len(toolpath), rows):
        stop = start + rows
        cols = [toolpath.p[start:stop], toolpath.e[start:stop]]
        if with_time:
            cols.append(toolpath.t[start:stop, None])
        block = np.hstack(cols)
        yield (row_fmt * len(block)) % tuple(block.ravel().tolist())


# --------------------------------------------------------------------------- reading bytes


def read_path_file(file) -> tuple[str, bytes | str]:
    """``(source name, content)`` of a path file name or file object — the one place that
    reads a path file's bytes; files above :data:`MAX_BYTES` are refused."""
    if hasattr(file, "read"):
        source = str(getattr(file, "name", "<stream>"))
        data = file.read(MAX_BYTES + 1)
        if len(data) > MAX_BYTES:
            raise PathFileError(source, None, f"file larger than {MAX_BYTES} bytes")
        return source, data
    if not isinstance(file, str | os.PathLike):
        raise InputError(f"path file must be a file name or file object, got {file!r}")
    source = os.fspath(file)
    # regular files only (a FIFO or device is refused at once), size checked before reading
    return source, read_bounded(source, MAX_BYTES, error=lambda why: _read_error(source, why))


def _read_error(source: str, why: str) -> InputError:
    if why.startswith("file is "):
        return PathFileError(source, None, why.replace("more than", "exceeds"))
    return InputError(f"{quote_name(source)}: {why}")


def _check_speed(speed) -> float | None:
    if speed is None:
        return None
    try:
        v = float(speed)
    except (TypeError, ValueError):
        raise InputError(f"speed must be a number [m/s], got {speed!r}") from None
    if not math.isfinite(v) or v <= 0:
        raise InputError(f"speed must be positive and finite [m/s], got {speed!r}")
    return v


def _decode(data: str | bytes, source: str) -> str:
    """Text of the file; binary content (NUL bytes, many control bytes) is refused."""
    if isinstance(data, bytes | bytearray):
        if len(data) > MAX_BYTES:
            raise PathFileError(source, None, f"content larger than {MAX_BYTES} bytes")
        nul = data.find(b"\x00")
        if nul >= 0:
            line = data.count(b"\n", 0, nul) + 1
            raise PathFileError(source, line, "binary content (NUL byte): not a text path file")
        try:
            text = data.decode("utf-8")  # (utf-8-sig's codec keeps a second copy)
            if text.startswith("\ufeff"):
                text = text[1:]
        except UnicodeDecodeError:
            text = data.decode("latin-1")
    elif isinstance(data, str):
        text = data
    else:
        raise InputError(f"path data must be str or bytes, got {type(data).__name__}")
    if "\x00" in text:
        line = text.count("\n", 0, text.index("\x00")) + 1
        raise PathFileError(source, line, "binary content (NUL character): not a text path file")
    head = text[:8192]
    ctrl = sum(1 for ch in head if ord(ch) < 32 and ch not in "\t\r\n\f\v")
    if head and ctrl > 0.1 * len(head):
        raise PathFileError(source, None, "binary content (control bytes): not a text path file")
    if not text.strip():
        raise PathFileError(source, None, "empty file: no path points")
    return text


# --------------------------------------------------------------------------- building


def _apply_free_axis(pts: ReadPoints, free_axis: str) -> None:
    """Robot programs carry ``x`` and ``e`` (= tool z): turn them into the TWA frame."""
    pts.report.free_axis = free_axis
    if pts.x is None or free_axis == "z":
        return
    a = free_axis_rotation(free_axis)
    new_e, new_x = [], []
    for x, z in zip(pts.x, pts.e, strict=True):
        x, z = np.asarray(x), np.asarray(z)
        r = np.column_stack([x, np.cross(z, x), z]) @ a
        new_x.append(tuple(r[:, 0]))
        new_e.append(tuple(r[:, 2]))
    pts.x, pts.e = new_x, new_e


def _segment_lengths(p: np.ndarray, e: np.ndarray) -> np.ndarray:
    dp = np.linalg.norm(np.diff(p, axis=0), axis=1)
    cosang = np.clip(np.sum(e[1:] * e[:-1], axis=1), -1.0, 1.0)
    return np.maximum(dp, ORIENT_LEVER * np.arccos(cosang))


def _check_magnitudes(p: np.ndarray, lines: list[int], source: str, units: str) -> None:
    """Refuse coordinates no robot reaches: above :data:`MAX_COORDINATE` metres the file is
    almost surely in another unit."""
    a = np.abs(p)
    if a.size == 0 or a.max() <= MAX_COORDINATE:
        return
    row, col = np.unravel_index(int(np.argmax(a > MAX_COORDINATE)), a.shape)
    raise PathFileError(
        source,
        int(lines[row]),
        f"coordinate {p[row, col]:.6g} m is beyond {MAX_COORDINATE:g} m read in {units}: wrong "
        "unit? give --units mm|in (or UNITS/MM in an APT file, '# units: mm' in a CSV)",
        field="xyz"[col],
    )


def _build(pts: ReadPoints, source: str, speed: float | None, skip_rapid: bool) -> ToolPath:
    with np.errstate(over="ignore", invalid="ignore"):
        return _build_checked(pts, source, speed, skip_rapid)


def _build_checked(pts: ReadPoints, source: str, speed, skip_rapid: bool) -> ToolPath:
    rep = pts.report
    p_all = np.asarray(pts.p, dtype=float).reshape(-1, 3)
    lines_all = np.asarray(pts.lines, dtype=int)
    _check_magnitudes(p_all, lines_all, source, rep.units)
    motion_all = np.asarray(pts.motion, dtype=str)
    idx = slice(None)  # every point (no copy)
    if skip_rapid:
        keep = motion_all == "process"
        if not keep.any():
            raise PathFileError(source, None, "--skip-rapid leaves no process point")
        rep.note(f"--skip-rapid: {int((~keep).sum())} rapid/air points dropped")
        idx = np.flatnonzero(keep)
    p, e = p_all[idx], np.asarray(pts.e, dtype=float).reshape(-1, 3)[idx]
    x = None if pts.x is None else np.asarray(pts.x, dtype=float)[idx]
    motion = motion_all[idx]
    segment = np.asarray(pts.segment, dtype=int)[idx]
    lines = lines_all[idx]
    feeds = _feed_array(pts.feed)[idx]
    meta = {"source": source, "format": rep.format.split()[0], "units": rep.units}
    extent = float(np.linalg.norm(p_all.max(axis=0) - p_all.min(axis=0)))
    meta["file_extent_m"] = extent
    meta["file_max_radius_m"] = float(np.max(np.linalg.norm(p_all, axis=1)))
    if pts.t is not None:
        t = np.asarray(pts.t)[idx]
        meta["time_source"] = "t column"
    else:
        if len(p) > 1:
            same = np.all(np.abs(np.diff(p, axis=0)) < 1e-12, axis=1) & np.all(
                np.abs(np.diff(e, axis=0)) < 1e-12, axis=1
            )
            k = np.concatenate([[True], ~same])
        else:
            k = np.ones(len(p), dtype=bool)
        meta["duplicates_dropped"] = int((~k).sum())
        if meta["duplicates_dropped"]:
            rep.note(f"{meta['duplicates_dropped']} points equal to the one before dropped")
        p, e, motion, segment = p[k], e[k], motion[k], segment[k]
        x = None if x is None else x[k]
        lines, feeds = lines[k], feeds[k]
        first = pts.first_feed
        if first is None:
            given = np.flatnonzero(~np.isnan(feeds) & (feeds != 0))
            first = (float(feeds[given[0]]), int(lines[given[0]])) if len(given) else None
        t = _times(p, e, motion, feeds, lines, speed, first, rep, source)
        meta["time_source"] = _time_source(feeds, motion, speed)
        if speed is not None:
            meta["speed_m_per_s"] = speed
    rep.motion_counts = _motion_counts(motion)
    rep.segments = _segments(motion, segment, lines)
    meta["n_points"] = int(len(p))
    meta["length_m"] = float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1)))
    meta["rapid"] = [int(i) for i in np.flatnonzero(motion != "process")]
    meta["ignored"] = {k: v["count"] for k, v in rep.records.items() if v["status"] == "ignored"}
    meta["read_report"] = rep.as_dict()
    meta["read_summary"] = rep.summary()
    try:
        return ToolPath(t, p, e, x, Path(source).stem or "path", meta, motion, segment)
    except InputError as exc:  # e.g. time stamps too close to be distinct in floating point
        raise PathFileError(source, None, str(exc)) from None


def _motion_counts(motion: np.ndarray) -> dict[str, int]:
    """Points per motion type, in the order the types first appear."""
    found = []
    for kind in MOTIONS:
        hit = motion == kind
        if hit.any():
            found.append((int(np.argmax(hit)), kind, int(hit.sum())))
    if sum(n for _, _, n in found) != len(motion):  # a kind beyond MOTIONS
        kinds, first_at, n_of = np.unique(motion, return_index=True, return_counts=True)
        found = [(int(a), str(k), int(n)) for k, a, n in zip(kinds, first_at, n_of, strict=True)]
    return {kind: n for _, kind, n in sorted(found)}


def _feed_array(feed) -> np.ndarray:
    """Feeds [m/s] as floats, ``NaN`` where none is in force (``None`` in a list)."""
    if isinstance(feed, np.ndarray):
        return feed.astype(float)
    return np.array([np.nan if f is None else f for f in feed], dtype=float)


def _time_source(feeds, motion, speed) -> str:
    used_feed = bool(np.any(~np.isnan(feeds[1:])))
    src = "feed in the file" if used_feed else ("speed" if speed is not None else "first feed")
    if np.any(motion[1:] != "process"):
        src += f", rapid/air moves at {RAPID_SPEED:g} m/s"
    return src


def _times(p, e, motion, feeds, lines, speed, first_feed, rep, source) -> np.ndarray:
    """Time stamps [s] ``(n,)``: each move's length (:func:`_segment_lengths`) over its speed —
    the feed in force at its end point, :data:`RAPID_SPEED` for rapid/air moves, ``speed`` (else
    the file's first feed) for process moves with none."""
    if len(p) < 2:
        return np.zeros(1)
    seg = _segment_lengths(p, e)
    process = motion[1:] == "process"
    f = feeds[1:]
    missing = process & np.isnan(f)
    before = int(missing.sum())
    fill = np.nan
    if before:
        if speed is not None:
            fill = speed
        elif first_feed is not None:
            fill = first_feed[0]
        else:
            d = int(np.flatnonzero(missing)[0]) + 1
            raise InputError(
                f"{source}:{lines[d]}: this move has no feed (no FEDRAT or program speed "
                "before it, none in the file): give a speed [m/s] (option --speed)"
            )
    v = np.where(process, np.where(missing, fill, f), RAPID_SPEED)
    if before:
        if speed is not None:
            rep.note(
                f"{before} process moves without a feed in force timed at --speed {speed:g} m/s"
            )
        else:
            rep.note(
                f"{before} process moves before the first feed timed at that feed "
                f"({first_feed[0] * 60e3:.4g} mm/min, line {first_feed[1]})"
            )
    return np.concatenate([[0.0], np.cumsum(seg / v)])


def _segments(motion, segment, lines) -> list[dict]:
    """Runs of equal (motion, segment) as dicts: kind, group, first/last point, first line."""
    n = len(motion)
    if n == 0:
        return []
    starts = np.concatenate(
        [[0], np.flatnonzero((motion[1:] != motion[:-1]) | (segment[1:] != segment[:-1])) + 1]
    )
    ends = np.concatenate([starts[1:] - 1, [n - 1]])
    return [
        {
            "kind": str(motion[a]),
            "group": int(segment[a]),
            "first_point": int(a),
            "last_point": int(b),
            "first_line": int(lines[a]),
        }
        for a, b in zip(starts, ends, strict=True)
    ]
