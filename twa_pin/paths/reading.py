"""What every path reader shares: the point accumulator and the checked number parsers.

A reader turns text into :class:`ReadPoints` — positions [m] and tool axes in the file's own
frame (the part frame), per-point feed, motion type and segment — and fills a
:class:`~twa_pin.paths.report.ReadReport`. :mod:`twa_pin.paths.pathio` then times the points
and builds the :class:`~twa_pin.paths.toolpath.ToolPath`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..errors import PathFileError
from .report import ReadReport

#: Motion types a point can carry: cutting/welding, a rapid (machine traverse), or an air
#: move of a robot program (joint move or a move outside the process).
MOTIONS = ("process", "rapid", "air")


@dataclass
class ReadPoints:
    """Points gathered by a reader, in metres, before timing.

    Attributes:
        lines: 1-based source line of each point.
        p: positions [m], file frame.
        e: unit tool axes (tool z, or the free axis for robot programs), file frame.
        x: optional tool x axes (robot programs carry a full orientation), file frame.
        t: time stamps [s] if the file has them.
        feed: speed in force at each point [m/s] or ``None``.
        motion: one of :data:`MOTIONS` per point.
        segment: segment number per point (a new one at each tool change / process on-off).
        report: the read report being filled.
        first_feed: the file's first feed [m/s] and its line, for motion before it.

    A reader that reads a whole file at once (the CSV fast reader) may store numpy arrays
    instead of lists: ``p``, ``e`` ``(n, 3)``, ``lines``, ``segment`` ``(n,)`` int,
    ``motion`` ``(n,)`` str and ``feed`` ``(n,)`` float with ``NaN`` for "none in force";
    :func:`~twa_pin.paths.pathio.load_path` accepts both.
    """

    lines: list[int] = field(default_factory=list)
    p: list[tuple[float, float, float]] = field(default_factory=list)
    e: list[tuple[float, float, float]] = field(default_factory=list)
    x: list[tuple[float, float, float]] | None = None
    t: list[float] | None = None
    feed: list[float | None] = field(default_factory=list)
    motion: list[str] = field(default_factory=list)
    segment: list[int] = field(default_factory=list)
    report: ReadReport = field(default_factory=ReadReport)
    max_points: int = 5_000_000
    source: str = "<string>"
    first_feed: tuple[float, int] | None = None

    def add(self, line, p, e, feed=None, motion="process", segment=0, x=None) -> None:
        """Append one point (positions already in metres)."""
        if len(self.p) >= self.max_points:
            raise PathFileError(
                self.source, line, f"more than {self.max_points} points: file too large"
            )
        self.lines.append(line)
        self.p.append(tuple(float(v) for v in p))
        self.e.append(tuple(float(v) for v in e))
        self.feed.append(feed)
        self.motion.append(motion)
        self.segment.append(segment)
        if x is not None:
            if self.x is None:
                self.x = []
            self.x.append(tuple(float(v) for v in x))


def number(tok: str, source: str, line: int, name: str) -> float:
    """A finite float from a token, or a :class:`PathFileError` naming line and field."""
    tok = tok.strip()
    if not tok:
        raise PathFileError(source, line, "empty value", field=name)
    try:
        v = float(tok)
    except ValueError:
        raise PathFileError(source, line, f"{tok[:40]!r} is not a number", field=name) from None
    if not math.isfinite(v):
        raise PathFileError(source, line, f"{tok[:40]!r} is not finite", field=name)
    return v


def unit_axis(vals, source: str, line: int, what: str = "i,j,k") -> tuple[float, float, float]:
    """``vals[:3]`` normalised; a zero vector, or one whose squares overflow (components
    beyond ~1e154), is a :class:`PathFileError`.

    The norm is ``sqrt(a² + b² + c²)``; the CSV fast reader computes the same, same rounding."""
    try:
        n = math.sqrt(vals[0] ** 2 + vals[1] ** 2 + vals[2] ** 2)
    except OverflowError:
        raise PathFileError(
            source, line, f"direction {list(vals[:3])} is too large to normalise", field=what
        ) from None
    if not math.isfinite(n) or n < 1e-12:
        raise PathFileError(
            source, line, f"direction {list(vals[:3])} is zero: cannot normalise", field=what
        )
    return (vals[0] / n, vals[1] / n, vals[2] / n)
