"""APT / CL data as CAM systems write it (NX CLSF, SolidWorks CAM / CAMWorks, hyperMILL…).

Records are ``MAJOR/arg,arg,...``, case-insensitive. ``$$`` starts a comment (to the end of
the line); a line whose text (comment removed) ends in ``$`` continues on the next, and the
record is named by its first line. Records and what they mean here:

* ``GOTO/x,y,z[,i,j,k[,extra…]]``: a path point. Values beyond the sixth (hyperMILL writes 8)
  are ignored and counted in the read report; with three values the tool axis in force is
  kept (the last ``i,j,k``, ``TLAXIS``, or the local +z of the frame in force).
* ``FROM/x,y,z[,i,j,k]``, ``GOHOME/…``: the start / home point, kept as a **rapid** point.
* ``RAPID``: the next motion is a rapid — a motion type of its own, timed at
  :data:`RAPID_SPEED` (a robot has no machine rapid rate), excluded from the process metrics
  and dropped altogether with ``skip_rapid``.
* ``FEDRAT/f[,IPM|MMPM|IPR|MMPR]`` (either order): the feed, in file length units per minute
  unless ``IPM``/``MMPM`` say otherwise. Per-revolution feeds (``IPR``/``MMPR``) have no time
  meaning for a robot and are refused. Motion before the first ``FEDRAT`` is timed
  at ``speed`` (``--speed``) if given, else at the file's first feed, and the report says so.
* ``UNITS/MM|INCHES|METERS`` and ``UNIT/MM`` (SolidWorks CAM): the length unit of what follows.
  A file without one is read in ``units`` (``--units``) or, failing that, metres — reported as
  assumed.
* ``CIRCLE/xc,yc,zc,i,j,k[,r[,tol,…]]``: the next ``GOTO`` is reached along an arc about the
  centre and axis, counter-clockwise about ``i,j,k`` (right hand), from the current point; the
  radius is the start point's distance from the axis (a printed ``r`` is checked against it).
  Start = end is a full circle. The arc is linearised so that no chord leaves the arc by more
  than ``chord_tol`` [m] and the polyline is shorter than the arc by at most ``chord_tol``; a
  change of height along the axis makes a helix.
* ``MULTAX/ON|OFF``, ``TLAXIS/i,j,k``: noted / the tool axis for three-value GOTOs.
* Frame records, by CAM system (named in the report):

  - ``CSYS/`` with 12 values (SolidWorks CAM / CAMWorks): a row-major 3×4 matrix ``[R | t]``,
    the setup's local machining frame in the part frame. The ``GOTO``/``CIRCLE`` values that
    follow stay **in the part frame** (SolidWorks CAM writes them there: in the corpus's
    tilted file every 6-value ``GOTO`` axis equals ``R``'s z column, as the post-processor
    of the same repository checks); the record sets the tool axis of 3-value ``GOTO`` records to
    that z column ``R[:, 2]``;
  - ``MSYS/ox,oy,oz,xi,xj,xk,yi,yj,yk`` (Siemens NX CLSF): the machine coordinate system's
    origin and x, y axes in the part frame; the coordinates that follow are in it and are
    mapped into the part frame, ``p_part = R p + o`` (o in file units), and the tool axis is
    reset to its local +z;
  - ``TRNTYP/WORLD,…``: the following ``CSYS`` is relative to the world (part) frame — the
    only form supported; others are reported as unsupported.

* Tool changes (``LOAD/TOOL``, ``LOADTL``, ``TOOL PATH``, ``TLDATA``) start a new segment.
* ``CYCLE/…`` (canned drilling cycles), ``GODLTA``, ``CALSUB``, spline motion and other motion
  records the reader does not expand are **reported with their line** (``strict``: exit 2);
  the points inside a cycle are kept as points, the plunges are not generated.
* Everything else (``PARTNO``, ``CUTTER``, ``SPINDL``, ``COOLNT``, ``PAINT``, ``INSERT``…) has
  no meaning for a robot path and is counted as ignored.

``i,j,k`` is the direction of the tool frame's z axis, normalised on reading (use
``flip_axis`` for files whose axis points from the tip to the spindle). Nothing read is ever
evaluated: numbers go through ``float`` only.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import PathFileError
from .reading import ReadPoints, number, unit_axis
from .units import LENGTH_UNITS, length_unit

__all__ = ["DEFAULT_CHORD_TOL", "RAPID_SPEED", "apt_records", "looks_like_apt", "read_apt"]

#: Default largest distance between an arc and its chords [m] (0.1 mm).
DEFAULT_CHORD_TOL = 1e-4
#: TCP speed of rapid / air moves [m/s]: a robot has no machine rapid rate.
RAPID_SPEED = 0.25

_APT_UNITS = {"MM": "mm", "MILLIMETERS": "mm", "INCHES": "in", "INCH": "in", "IN": "in"}
_APT_UNITS.update({"METERS": "m", "M": "m", "CM": "cm", "CENTIMETERS": "cm"})
_TOOL_CHANGE = {"LOAD", "LOADTL", "TOOL PATH", "TLDATA", "TOOLNO"}
_UNSUPPORTED_MOTION = {
    "GODLTA": "incremental move not applied",
    "CALSUB": "subroutine call not expanded",
    "CALLSUB": "subroutine call not expanded",
    "NURBS": "spline motion not expanded",
    "BSPLINE": "spline motion not expanded",
    "MOVARC": "arc motion record not expanded",
    "GOFWD": "surface-driven motion not expanded",
    "INDIRV": "surface-driven motion not expanded",
}
_USED = {"GOTO", "FROM", "GOHOME", "RAPID", "FEDRAT", "UNITS", "UNIT", "TLAXIS", "MULTAX"}
_USED |= {"CIRCLE", "CSYS", "MSYS", "TRNTYP", "END-OF-PATH", "FINI"}
#: Record words that mark a file as APT/CL when they start a line.
_APT_WORDS = ("GOTO", "FEDRAT", "RAPID", "TOOL PATH", "TLDATA", "MSYS", "CSYS", "UNITS", "UNIT")
_APT_WORDS += ("MULTAX", "PARTNO", "CUTTER", "LOADTL", "FROM", "CIRCLE", "TLAXIS", "SPINDL")


def looks_like_apt(text: str) -> bool:
    """Whether the first records of ``text`` are APT/CL records (content-based detection)."""
    hits = 0
    for n, (_line, record) in enumerate(apt_records(text[:65536])):
        head = record.split("/", 1)[0].strip().upper()
        if "/" in record and head in _APT_WORDS or head in ("RAPID", "FINI", "END-OF-PATH"):
            hits += 1
            if hits >= 2 or head == "GOTO":
                return True
        if n > 200:
            break
    return False


def apt_records(text: str):
    """Yield ``(first line number, record text)``: ``$$`` comments removed, ``$``
    continuations joined."""
    buf: list[str] = []
    start = 0
    for lineno, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("$$", 1)[0].rstrip()
        if not buf:
            start = lineno
        if line.endswith("$"):
            buf.append(line[:-1])
            continue
        buf.append(line)
        record = " ".join(buf).strip()
        buf = []
        if record:
            yield start, record
    if buf and " ".join(buf).strip():
        yield start, " ".join(buf).strip()


def _is_number(tok: str) -> bool:
    try:
        float(tok)
    except ValueError:
        return False
    return True


def _args(arg: str) -> list[str]:
    return [a.strip() for a in arg.split(",")] if arg.strip() else []


class _Arc:
    """A pending ``CIRCLE``: centre and axis in file units and the local frame."""

    def __init__(self, center, axis, radius, line):
        self.center = np.asarray(center, dtype=float)
        self.axis = np.asarray(axis, dtype=float)
        self.radius = radius
        self.line = line


def linearise_arc(start, end, center, axis, chord_tol: float):
    """Points strictly between ``start`` and ``end`` along the arc (see module docstring).

    Args:
        start, end: arc end points, shape ``(3,)`` [m].
        center: a point of the arc axis, shape ``(3,)`` [m].
        axis: unit arc axis; the arc runs counter-clockwise about it.
        chord_tol: largest chord-to-arc distance [m].

    Returns:
        ``(points (k, 3), sweep [rad], radius [m], chord error [m], arc length [m])``; start =
        end (within 1e-9 of the radius) is a full circle.
    """
    n = np.asarray(axis, dtype=float)
    c = np.asarray(center, dtype=float)
    s, e = np.asarray(start, dtype=float) - c, np.asarray(end, dtype=float) - c
    hs, he = float(s @ n), float(e @ n)
    sp, ep = s - hs * n, e - he * n
    rs, re_ = float(np.linalg.norm(sp)), float(np.linalg.norm(ep))
    if rs < 1e-12:
        return np.zeros((0, 3)), 0.0, 0.0, 0.0, float(np.linalg.norm(e - s))
    theta = math.atan2(float(np.cross(sp, ep) @ n), float(sp @ ep))
    if theta <= 0.0:
        theta += 2.0 * math.pi
    if np.linalg.norm(e - s) <= 1e-9 * max(rs, 1.0):
        theta = 2.0 * math.pi
    r = max(rs, re_)
    dmax = 2.0 * math.acos(max(-1.0, 1.0 - chord_tol / r)) if chord_tol < r else math.pi / 2
    nseg = max(1, min(100_000, math.ceil(theta / max(dmax, 1e-9))))
    # and the polyline no shorter than the arc by more than chord_tol
    while nseg < 100_000 and r * theta - 2 * r * nseg * math.sin(theta / (2 * nseg)) > chord_tol:
        nseg = min(100_000, math.ceil(nseg * 1.2) + 1)
    u = sp / rs
    w = np.cross(n, u)
    k = np.arange(1, nseg)
    phi = theta * k / nseg
    rad = rs + (re_ - rs) * k / nseg
    h = hs + (he - hs) * k / nseg
    pts = (
        c[None, :]
        + h[:, None] * n[None, :]
        + rad[:, None] * (np.cos(phi)[:, None] * u[None, :] + np.sin(phi)[:, None] * w[None, :])
    )
    err = r * (1.0 - math.cos(theta / nseg / 2.0))
    length = math.hypot(0.5 * (rs + re_) * theta, he - hs)
    return pts, theta, r, err, length


def _slerp(a, b, f):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    dot = float(np.clip(a @ b, -1.0, 1.0))
    if dot > 1 - 1e-12:
        return a
    ang = math.acos(dot)
    v = (math.sin((1 - f) * ang) * a + math.sin(f * ang) * b) / math.sin(ang)
    return v / np.linalg.norm(v)


def _frame_csys(vals, source, line) -> np.ndarray:
    m = np.eye(4)
    m[:3, :] = np.asarray(vals, dtype=float).reshape(3, 4)
    return _check_rotation(m, source, line, "CSYS")


def _frame_msys(vals, source, line) -> np.ndarray:
    o, x, y = np.asarray(vals[0:3]), np.asarray(vals[3:6]), np.asarray(vals[6:9])
    m = np.eye(4)
    z = np.cross(x, y)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = x, y, z, o
    return _check_rotation(m, source, line, "MSYS")


def _check_rotation(m, source, line, what) -> np.ndarray:
    r = m[:3, :3]
    if not np.allclose(r.T @ r, np.eye(3), atol=2e-4) or np.linalg.det(r) < 0:
        raise PathFileError(
            source, line, "the axes are not an orthonormal right-handed frame", what
        )
    u, _, vt = np.linalg.svd(r)  # clean the printed digits
    m[:3, :3] = u @ vt
    return m


def read_apt(
    text: str,
    pts: ReadPoints,
    *,
    units: str | None = None,
    chord_tol: float = DEFAULT_CHORD_TOL,
    strict: bool = False,
) -> ReadPoints:
    """Fill ``pts`` from APT/CL text (see the module docstring).

    Args:
        text: the file text.
        pts: the accumulator (its ``source`` and ``report`` are used).
        units: length unit of files that declare none (``--units``); ``None``: metres, reported.
        chord_tol: chord tolerance for ``CIRCLE`` [m].
        strict: raise :class:`PathFileError` at the first unsupported record.
    """
    source, rep = pts.source, pts.report
    rep.format = "apt"
    rep.arcs["chord_tol_m"] = chord_tol
    if units:
        rep.units, rep.units_source, rep.units_assumed = units, "--units", False
    scale = LENGTH_UNITS[units or "m"]
    feed, rapid_next, per_rev = None, False, False
    axis_local = np.array([0.0, 0.0, 1.0])
    frame = np.eye(4)
    frames_seen: dict[str, list[int]] = {}
    segment, points_in_segment = 0, 0
    arc: _Arc | None = None
    last_local = None
    first_feed = None

    def unsupported(kind, line, why):
        if strict:
            raise PathFileError(
                source, line, f"{why} (unsupported; drop --strict-input to go on)", field=kind
            )
        rep.unsupported_record(kind, line, why)

    def to_part(p_local):
        return frame[:3, :3] @ (np.asarray(p_local) * scale) + frame[:3, 3] * scale

    for lineno, record in apt_records(text):
        major, slash, arg = record.partition("/")
        major = " ".join(major.split()).upper()
        args = _args(arg)
        kind = major if major == "TOOL PATH" else (major.split()[0] if major else "?")[:24]
        if major == "GOHOME" and (len(args) < 3 or not all(_is_number(a) for a in args[:3])):
            unsupported(major, lineno, "GOHOME without a position: the home point is not known")
            continue
        if major in ("GOTO", "FROM", "GOHOME"):
            if len(args) < 3:
                raise PathFileError(
                    source, lineno, f"{major} has {len(args)} values; expected x,y,z[,i,j,k]", major
                )
            nvals = 6 if len(args) >= 6 else 3
            names = ("x", "y", "z", "i", "j", "k")[:nvals]
            vals = [number(a, source, lineno, n) for a, n in zip(args[:nvals], names, strict=True)]
            if len(args) > nvals:
                rep.extra_values(major, lineno, len(args) - nvals)
            if nvals == 6:
                axis_local = np.asarray(unit_axis(vals[3:], source, lineno))
            rep.record(major, lineno)
            motion = "rapid" if (rapid_next or major != "GOTO") else "process"
            rapid_next = False
            p_part = to_part(vals[:3])
            e_part = frame[:3, :3] @ axis_local
            if arc is not None:
                if last_local is None:
                    unsupported("CIRCLE", arc.line, "arc without a start point")
                else:
                    start = frame[:3, :3] @ (last_local * scale) + frame[:3, 3] * scale
                    c = frame[:3, :3] @ (arc.center * scale) + frame[:3, 3] * scale
                    n = frame[:3, :3] @ arc.axis
                    inner, theta, r, err, length = linearise_arc(start, p_part, c, n, chord_tol)
                    if arc.radius is not None and abs(r - arc.radius * scale) > max(
                        10 * chord_tol, 1e-3 * r
                    ):
                        rep.note(
                            f"CIRCLE at line {arc.line}: radius {arc.radius:g} printed, "
                            f"{r / scale:.6g} from the start point (the start point is used)"
                        )
                    e0 = np.asarray(pts.e[-1])
                    for kk, q in enumerate(inner):
                        f = (kk + 1) / (len(inner) + 1)
                        pts.add(lineno, q, _slerp(e0, e_part, f), feed, motion, segment)
                    a = rep.arcs
                    a["count"] += 1
                    a["full_circles"] += int(theta > 2 * math.pi - 1e-9)
                    a["points_added"] += len(inner)
                    a["max_chord_error_m"] = max(a["max_chord_error_m"], err)
                    a["length_m"] += length
                arc = None
            pts.add(lineno, p_part, e_part, feed, motion, segment)
            points_in_segment += 1
            last_local = np.asarray(vals[:3], dtype=float)
        elif major == "RAPID":
            rapid_next = True
            rep.record(major, lineno)
        elif major == "FEDRAT":
            value, fscale = None, scale
            for a in args:
                word = a.upper()
                if word in ("IPM", "INCHPM"):
                    fscale = LENGTH_UNITS["in"]
                elif word in ("MMPM",):
                    fscale = LENGTH_UNITS["mm"]
                elif word in ("IPR", "MMPR", "PERREV", "REV"):
                    per_rev = True
                elif word and value is None:
                    value = number(a, source, lineno, "FEDRAT")
            if per_rev:
                raise PathFileError(
                    source,
                    lineno,
                    "per-revolution feed has no time meaning for a robot: "
                    "write the feed per minute (IPM/MMPM)",
                    "FEDRAT",
                )
            if value is None or value <= 0:
                raise PathFileError(
                    source, lineno, f"FEDRAT needs a positive feed, got {arg!r}", "FEDRAT"
                )
            feed = value * fscale / 60.0
            if first_feed is None:
                first_feed = (feed, lineno)
            rep.record(major, lineno)
        elif major in ("UNITS", "UNIT"):
            word = args[0].upper() if args else ""
            if word not in _APT_UNITS:
                raise PathFileError(
                    source, lineno, f"unknown unit {word[:40]!r}; use MM, INCHES or METERS", major
                )
            key = length_unit(_APT_UNITS[word])
            if units and key != units and rep.units_source == "--units":
                rep.note(f"--units {units} ignored: the file says {major}/{word} at line {lineno}")
            scale = LENGTH_UNITS[key]
            if rep.units_assumed or rep.units_source == "--units":
                rep.units, rep.units_source = key, f"{major}/{word} at line {lineno}"
            elif rep.units != key:
                rep.note(f"units change to {key} at line {lineno}")
            rep.units_assumed = False
            rep.record(major, lineno)
        elif major == "TLAXIS" and len(args) >= 3:
            try:
                vals = [float(a) for a in args[:3]]
            except ValueError:
                rep.record(major, lineno, "ignored")
                continue
            axis_local = np.asarray(unit_axis(vals, source, lineno))
            rep.record(major, lineno)
        elif major == "MULTAX":
            rep.record(major, lineno)
        elif major == "CIRCLE":
            if len(args) < 6:
                unsupported(major, lineno, f"CIRCLE with {len(args)} values (need ≥ 6)")
                continue
            vals = [number(a, source, lineno, "CIRCLE") for a in args[:7]]
            arc = _Arc(
                vals[:3],
                unit_axis(vals[3:6], source, lineno),
                vals[6] if len(vals) > 6 else None,
                lineno,
            )
            rep.record(major, lineno)
        elif major in ("CSYS", "MSYS"):
            try:
                vals = [float(a) for a in args]
            except ValueError:
                vals = []
            if major == "CSYS" and len(vals) == 12:
                given = _frame_csys(vals, source, lineno)
                new_frame, new_axis = np.eye(4), given[:3, 2].copy()
                name = (
                    "CSYS 12-value [R|t] = setup frame, points stay in the part frame, tool "
                    "axis R[:,2] (SolidWorks CAM / CAMWorks)"
                )
            elif major == "MSYS" and len(vals) == 9:
                given = new_frame = _frame_msys(vals, source, lineno)
                new_axis = np.array([0.0, 0.0, 1.0])
                name = "MSYS origin + x + y axes local→part (Siemens NX CLSF)"
            else:
                unsupported(major, lineno, f"{major} with {len(args)} values: convention unknown")
                continue
            frames_seen.setdefault(name, []).append(int(not np.allclose(given, np.eye(4))))
            if last_local is not None and not np.array_equal(new_frame, frame):
                last_local = _relocal(pts, new_frame, scale)
            frame, axis_local = new_frame, new_axis
            rep.record(major, lineno)
        elif major == "TRNTYP":
            if args and args[0].upper() == "WORLD":
                rep.record(major, lineno)
            else:
                unsupported(
                    major, lineno, f"TRNTYP/{args[0] if args else ''}: only WORLD supported"
                )
        elif major in _TOOL_CHANGE:
            if points_in_segment:
                segment += 1
                points_in_segment = 0
            rep.record(major, lineno)
        elif major.startswith("CYCLE") and major != "CYCLE":
            unsupported(major, lineno, f"{major}: controller cycle not generated")
        elif major == "CYCLE":
            if args and args[0].upper() in ("OFF", "INIT"):
                rep.record(major, lineno)
            else:
                unsupported(
                    major,
                    lineno,
                    f"CYCLE/{args[0] if args else ''}: canned cycle "
                    "motion not generated, its points are kept",
                )
        elif major in _UNSUPPORTED_MOTION:
            unsupported(major, lineno, _UNSUPPORTED_MOTION[major])
        elif major in ("END-OF-PATH", "FINI"):
            rep.record(major, lineno)
        else:
            rep.record(kind, lineno, "ignored")
    if not pts.p:
        raise PathFileError(source, None, "no GOTO record: no path points")
    if arc is not None:
        unsupported("CIRCLE", arc.line, "CIRCLE not followed by a GOTO end point")
    if frames_seen:
        rep.frames = "; ".join(
            f"{name}: {len(v)} records, {sum(v)} not identity" for name, v in frames_seen.items()
        )
    pts.first_feed = first_feed  # used by the timing step
    return pts


def _relocal(pts: ReadPoints, frame: np.ndarray, scale: float):
    """The last point expressed in the new local frame (file units), for an arc after a
    frame change."""
    p = np.asarray(pts.p[-1])
    return frame[:3, :3].T @ (p - frame[:3, 3] * scale) / scale
