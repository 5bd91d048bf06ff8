"""The read report: what a path reader used, ignored and assumed, so nothing is silent.

Every reader (:mod:`~twa_pin.paths.apt`, :mod:`~twa_pin.paths.csvpath`,
:mod:`~twa_pin.paths.programs`) fills one :class:`ReadReport`; :func:`~twa_pin.paths.pathio.
load_path` stores it as ``ToolPath.meta["read_report"]`` (a JSON-ready dict) and ``twa-pin
solve`` prints :meth:`ReadReport.summary` as one short block and writes the dict into
``run.json`` and ``metrics.json``.

What it holds:

* ``units``: the length unit and where it came from (a file record with its line, a CSV
  header comment, ``--units``, or ``"assumed m"`` when nothing said);
* ``records``: for every record kind met, its count, first line and status — ``used``,
  ``ignored`` (no meaning for a robot path: ``SPINDL``, ``COOLNT``…) or ``unsupported`` (a
  motion the reader does not expand: ``CYCLE``; these are also listed in ``unsupported`` with
  their line, and are exit 2 under ``strict``);
* ``arcs``: arcs linearised, full circles, points added and the largest chord error [m];
* ``segments``: the path cut at tool changes and process on/off, each with its kind
  (``process``/``rapid``/``air``), first and last point and first line;
* ``frames``: the convention used for frame records (``CSYS``/``MSYS``), by CAM system;
* ``extras``: values beyond those read (e.g. ``GOTO`` with 8 values) — count and first line.
"""

from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ["ReadReport"]


@dataclass
class ReadReport:
    """What one path file read gave, used and ignored (see the module docstring)."""

    source: str = "<string>"
    format: str = ""
    units: str = "m"
    units_source: str = "assumed m (the file names no unit)"
    units_assumed: bool = True
    records: dict = field(default_factory=dict)
    unsupported: list = field(default_factory=list)
    notes: list = field(default_factory=list)
    arcs: dict = field(
        default_factory=lambda: {
            "count": 0,
            "full_circles": 0,
            "points_added": 0,
            "max_chord_error_m": 0.0,
            "chord_tol_m": None,
            "length_m": 0.0,
        }
    )
    segments: list = field(default_factory=list)
    frames: str = "none"
    extras: dict = field(default_factory=dict)
    motion_counts: dict = field(default_factory=dict)
    free_axis: str = "z"

    def record(self, kind: str, line: int, status: str = "used") -> None:
        """Count one record of ``kind`` met at ``line`` with ``status`` used/ignored/unsupported."""
        entry = self.records.get(kind)
        if entry is None:
            self.records[kind] = {"count": 1, "first_line": line, "status": status}
        else:
            entry["count"] += 1
            if status == "unsupported" or (status == "used" and entry["status"] == "ignored"):
                entry["status"] = status

    def unsupported_record(self, kind: str, line: int, why: str, *, counted: bool = False) -> None:
        """A record whose meaning the reader does not reproduce: counted (unless the reader
        already counted this record with :meth:`record`: ``counted=True``) and listed."""
        if counted:
            self.records[kind]["status"] = "unsupported"
        else:
            self.record(kind, line, "unsupported")
        self.unsupported.append({"line": line, "record": kind, "why": why})

    def extra_values(self, kind: str, line: int, count: int) -> None:
        """``count`` values of a ``kind`` record beyond those used, ignored."""
        entry = self.extras.setdefault(kind, {"records": 0, "values": 0, "first_line": line})
        entry["records"] += 1
        entry["values"] += count

    def note(self, text: str) -> None:
        """A sentence for the report (an assumption or a choice the reader made)."""
        if text not in self.notes:
            self.notes.append(text)

    def as_dict(self) -> dict:
        """JSON-ready copy."""
        return {
            "source": self.source,
            "format": self.format,
            "units": self.units,
            "units_source": self.units_source,
            "units_assumed": self.units_assumed,
            "records": {k: dict(v) for k, v in self.records.items()},
            "unsupported": list(self.unsupported),
            "notes": list(self.notes),
            "arcs": dict(self.arcs),
            "segments": [dict(s) for s in self.segments],
            "frames": self.frames,
            "extras": {k: dict(v) for k, v in self.extras.items()},
            "motion_counts": dict(self.motion_counts),
            "free_axis": self.free_axis,
        }

    def summary(self, width: int = 100) -> list[str]:
        """A short block of lines for the terminal (at most about ten)."""
        used = [k for k, v in self.records.items() if v["status"] == "used"]
        ignored = [k for k, v in self.records.items() if v["status"] == "ignored"]
        out = [f"read {self.source} as {self.format}: units {self.units} ({self.units_source})"]
        if used:
            out.append("  used: " + _join(used, self.records, width - 8))
        if ignored:
            out.append("  ignored: " + _join(ignored, self.records, width - 11))
        groups: dict[str, list[dict]] = {}
        for u in self.unsupported:
            groups.setdefault(u["record"], []).append(u)
        for kind, items in list(groups.items())[:4]:
            lines = ", ".join(str(u["line"]) for u in items[:4]) + (", …" if len(items) > 4 else "")
            out.append(f"  not reproduced: {kind}×{len(items)} at line {lines} ({items[0]['why']})")
        a = self.arcs
        if a["count"]:
            out.append(
                f"  arcs: {a['count']} linearised ({a['full_circles']} full circles, "
                f"+{a['points_added']} points, chord error ≤ {a['max_chord_error_m'] * 1e3:.3g} mm"
                f", {a['length_m']:.4g} m of arc)"
            )
        if self.motion_counts:
            motions = ", ".join(f"{n} {k}" for k, n in self.motion_counts.items())
            out.append(f"  points: {motions}; {len(self.segments)} segments")
        if self.frames != "none":
            out.append(f"  frames: {self.frames}")
        for k, v in self.extras.items():
            out.append(
                f"  {k}: {v['values']} extra values in {v['records']} records ignored "
                f"(first at line {v['first_line']})"
            )
        out += [f"  note: {n}" for n in self.notes[:3]]
        return out


def _join(kinds: list[str], records: dict, width: int) -> str:
    parts = [f"{k}×{records[k]['count']}" for k in kinds]
    text = ", ".join(parts)
    return text if len(text) <= width else text[: width - 1] + "…"
