"""Robot programs as tool paths: FANUC TP (``.ls``), ABB RAPID (``.mod``), KUKA KRL.

A robot program carries a **full** tool orientation per point, in the user / work-object /
base frame the controller holds, for the tool frame the controller holds. Neither frame is
in the file: pass the user frame as ``part_frame`` (``--part-frame``, i.e. UF / wobj / BASE in
the robot base frame) and the tool as the robot's tool (``--tool``, i.e. UT / tooldata / TOOL).
The free (symmetry) axis is the tool's z unless ``free_axis`` says ``x`` or ``y`` (KUKA
tools usually work along x): see :func:`twa_pin.paths.pathio.free_axis_rotation`.

Formats:

* **FANUC TP** ``.ls``: the ``/MN`` motion lines (``J``/``L``/``C`` with ``P[n]``) give the
  order, the motion type (``J`` = air move) and the speed (``mm/sec``, ``cm/min``,
  ``inch/min``; ``%`` and registers such as ``WELD_SPEED`` carry no path speed); the ``/POS``
  records give ``X, Y, Z`` [mm] and ``W, P, R`` [deg] with ``R = Rz(R)·Ry(P)·Rx(W)``, or joint
  positions ``J1…Jn`` [deg] that go through the robot's forward kinematics (``fk``; the joint
  values are used as the model's joint angles: FANUC's J2/J3 coupling is not applied).
  ``Arc Start`` / ``Arc End`` (and ``Weld Start``/``End``) switch the process on and off:
  points between them are process points, the others air moves.
* **ABB RAPID**: ``robtarget`` data ``[[x,y,z],[q1,q2,q3,q4],…]`` [mm, quaternion w-first]
  and ``MoveL/MoveJ/MoveC/ArcL/ArcC`` instructions (by name or inline); ``vNNN`` speeds
  [mm/s]; ``MoveJ`` is an air move; ``ArcLStart … ArcLEnd`` are process.
  ``Offs(p, dx, dy, dz)`` (displaced in the work object's axes) and ``RelTool(p, dx, dy, dz)``
  (in the target's tool axes, no rotation switches) are applied when the offsets are numbers;
  offsets that are RAPID expressions are not evaluated and the move is reported.
* **KUKA KRL**: ``E6POS``/``POS``/``FRAME`` data ``{X, Y, Z, A, B, C}`` [mm, deg] with
  ``R = Rz(A)·Ry(B)·Rx(C)``, in the order of the ``LIN``/``PTP``/``CIRC`` motions (``PTP`` =
  air), or in declaration order for a ``.dat`` without motions; ``$VEL.CP`` [m/s].

Circular motions (``C``, ``MoveC``, ``CIRC``) keep their via and end points as path points (the
arc through them is not generated) and are reported.
"""

from __future__ import annotations

import math
import re

import numpy as np

from ..errors import PathFileError
from ..model.frames import rpy_to_matrix
from .reading import ReadPoints, number

__all__ = ["looks_like_program", "read_abb", "read_fanuc", "read_kuka"]

_MM = 1e-3
_DEG = math.pi / 180.0


def looks_like_program(text: str) -> str | None:
    """``"fanuc"``, ``"abb"``, ``"kuka"`` or ``None`` from the content of ``text``."""
    head = text[:200_000]
    if re.search(r"^\s*/PROG\b", head, re.M) and re.search(r"^\s*/(POS|MN)\b", head, re.M):
        return "fanuc"
    if re.search(r"\brobtarget\b", head, re.I) and re.search(
        r"^\s*(MODULE|PROC)\b", head, re.M | re.I
    ):
        return "abb"
    if re.search(r"\b(E6POS|DEFDAT)\b", head, re.I) or re.search(
        r"^\s*(LIN|PTP)\s+(\{|X?P\d)", head, re.M | re.I
    ):
        return "kuka"
    return None


def _pose(xyz_mm, rot) -> tuple[np.ndarray, np.ndarray]:
    return np.asarray(xyz_mm, dtype=float) * _MM, rot


def _add(pts: ReadPoints, line, p, rot, feed, motion, segment):
    pts.add(line, p, rot[:, 2], feed, motion, segment, x=rot[:, 0])


# --------------------------------------------------------------------------- FANUC


_FANUC_MOVE = re.compile(r"^\s*\d*\s*:\s*([JLCA])\s+P\[\s*(\d+)\s*(?::[^\]]*)?\]\s*(.*)$", re.I)
_FANUC_VIA = re.compile(r"^\s*:\s*P\[\s*(\d+)\s*(?::[^\]]*)?\]\s*(.*)$", re.I)
_FANUC_SPEED = re.compile(r"(\d+(?:\.\d*)?)\s*(mm/sec|cm/min|inch/min|mm/min)", re.I)
_FANUC_SPEED_SI = {
    "mm/sec": 1e-3,
    "cm/min": 1e-2 / 60,
    "inch/min": 0.0254 / 60,
    "mm/min": 1e-3 / 60,
}
_FANUC_POS = re.compile(r"P\[\s*(\d+)\s*(?::[^\]]*)?\]\s*\{(.*?)\}\s*;", re.S)
_FANUC_FIELD = re.compile(r"\b(X|Y|Z|W|P|R|J\d)\s*=\s*([-+0-9.eE]+)\s*(mm|deg)?", re.I)


def read_fanuc(text: str, pts: ReadPoints, fk=None) -> ReadPoints:
    """Fill ``pts`` from a FANUC TP ``.ls`` program (see the module docstring).

    Args:
        text: program text.
        pts: the accumulator.
        fk: ``q [rad] (n,) -> (4, 4)`` TCP pose for joint-representation positions; ``None``:
            such positions are an error naming ``--robot``.
    """
    source, rep = pts.source, pts.report
    rep.format = "fanuc"
    rep.units, rep.units_source, rep.units_assumed = "mm", "FANUC /POS fields (mm, deg)", False
    lines = text.splitlines()
    # positions, by number, with the line of their record
    positions: dict[int, tuple[int, dict]] = {}
    pos_start = next(
        (i for i, ln in enumerate(lines) if ln.strip().upper().startswith("/POS")), None
    )
    if pos_start is None:
        raise PathFileError(source, None, "no /POS section: no positions in this TP program")
    body = "\n".join(lines[pos_start:])
    frames_used: set[str] = set()
    for m in _FANUC_POS.finditer(body):
        line = pos_start + body.count("\n", 0, m.start()) + 1
        block = m.group(2)
        gp1 = re.split(r"\bGP[2-9]\s*:", block)[0]
        if len(gp1) != len(block):
            rep.record("GP2+ (other motion groups)", line, "ignored")
        fields = {k.upper(): (float(v), (u or "").lower()) for k, v, u in _FANUC_FIELD.findall(gp1)}
        uf = re.search(r"UF\s*:\s*(\d+)", gp1)
        ut = re.search(r"UT\s*:\s*(\d+)", gp1)
        frames_used.add(f"UF {uf.group(1) if uf else '?'} / UT {ut.group(1) if ut else '?'}")
        positions[int(m.group(1))] = (line, fields)
    process_switch = any(re.search(r"\b(Arc|Weld)\s+Start\b", ln, re.I) for ln in lines)
    in_process = False
    segment, seg_points = 0, 0
    pending_via = False
    end = pos_start
    for i, raw in enumerate(lines[:end], start=1):
        s = raw.strip()
        if re.search(r"\b(Arc|Weld)\s+Start\b", s, re.I):
            in_process, segment = True, segment + (1 if seg_points else 0)
            seg_points = 0
            rep.record("Arc Start", i)
            continue
        if re.search(r"\b(Arc|Weld)\s+End\b", s, re.I):
            in_process, segment = False, segment + (1 if seg_points else 0)
            seg_points = 0
            rep.record("Arc End", i)
            continue
        if re.search(r"\b(UFRAME_NUM|UTOOL_NUM)\b", s, re.I):
            rep.record(re.search(r"(UFRAME_NUM|UTOOL_NUM)", s, re.I).group(1).upper(), i)
            continue
        m = _FANUC_MOVE.match(raw)
        via = _FANUC_VIA.match(raw) if (m is None and pending_via) else None
        if m is None and via is None:
            stmt = re.sub(r"^\s*\d*\s*:", "", raw).strip().rstrip(";").strip()
            if re.match(r"^\s*\d*\s*:", raw) and stmt:
                word = re.split(r"[\s\[=(]", stmt, maxsplit=1)[0]
                rep.record(word[:24] or "?", i, "ignored")
            continue
        if m is not None:
            kind, num, rest = m.group(1).upper(), int(m.group(2)), m.group(3)
            pending_via = kind in ("C", "A") and kind == "C"
            rep.record(f"{kind} move", i)
            if kind == "C":
                rep.unsupported_record(
                    "C move",
                    i,
                    "circular move: via and end points kept, arc not generated",
                    counted=True,
                )
        else:
            kind, num, rest = "C", int(via.group(1)), via.group(2)
            pending_via = False
        sp = _FANUC_SPEED.search(rest)
        feed = float(sp.group(1)) * _FANUC_SPEED_SI[sp.group(2).lower()] if sp else None
        if kind == "J":
            motion = "air"
        elif process_switch:
            motion = "process" if in_process else "air"
        else:
            motion = "process"
        if num not in positions:
            raise PathFileError(source, i, f"P[{num}] is not defined in /POS", field="P")
        if re.search(r"\b(Tool_)?Offset\s*,\s*PR\[", rest, re.I):
            rep.unsupported_record(
                "Offset,PR[]",
                i,
                "offset by a position register (held on the controller) not applied",
            )
        pline, f = positions[num]
        p, rot = _fanuc_pose(f, source, pline, fk)
        _add(pts, i, p, rot, feed, motion, segment)
        seg_points += 1
    if not pts.p:  # a program whose /MN we could not read: positions in order
        for num in sorted(positions):
            pline, f = positions[num]
            p, rot = _fanuc_pose(f, source, pline, fk)
            _add(pts, pline, p, rot, None, "process", 0)
        rep.note("no motion instruction read from /MN: the /POS positions are used in order")
    if len(frames_used) > 1:
        rep.note(
            f"positions use several frames ({', '.join(sorted(frames_used))}); one "
            "--part-frame/--tool applies to all"
        )
    rep.frames = (
        "user/tool frames on the controller: "
        + ", ".join(sorted(frames_used))
        + " → --part-frame / --tool"
    )
    return pts


def _fanuc_pose(f: dict, source: str, line: int, fk):
    if all(k in f for k in "XYZWPR"):
        w, p_, r = (f[k][0] * _DEG for k in "WPR")
        return _pose([f["X"][0], f["Y"][0], f["Z"][0]], rpy_to_matrix(w, p_, r))
    joints = sorted((k for k in f if k.startswith("J")), key=lambda k: int(k[1:]))
    if joints:
        if fk is None:
            raise PathFileError(
                source,
                line,
                "joint-representation position needs the robot's forward kinematics: give --robot",
                field="J1",
            )
        q = np.array([f[k][0] * (_DEG if f[k][1] != "mm" else _MM) for k in joints])
        m = np.asarray(fk(q))
        return m[:3, 3], m[:3, :3]
    raise PathFileError(source, line, "position has neither X,Y,Z,W,P,R nor J1..Jn", field="P")


# --------------------------------------------------------------------------- ABB RAPID


_ABB_TARGET = re.compile(
    r"\b(?:CONST|PERS|VAR)\s+robtarget\s+(\w+)\s*(?:\{[^}]*\})?\s*:=\s*(\[[^;]*\])\s*;", re.I
)
_ABB_MOVE = re.compile(
    r"^\s*(MoveL|MoveJ|MoveC|ArcL|ArcC|ArcLStart|ArcLEnd|ArcCStart|ArcCEnd"
    r"|MoveLDO|MoveJDO|TriggL|TriggJ|SearchL|MoveAbsJ)\b\s*(.*)$",
    re.I | re.S,
)
_NUM = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"


_ABB_BLOCK = re.compile(
    r"^\s*(LOCAL\s+)?(MODULE|ENDMODULE|PROC|ENDPROC|FUNC|ENDFUNC|TRAP|ENDTRAP|IF|ENDIF|ELSE|"
    r"WHILE|ENDWHILE|FOR|ENDFOR|TEST|ENDTEST|ELSEIF)\b",
    re.I,
)
_ABB_LABEL = re.compile(r"^\s*(?:CASE\b[^:;]*|DEFAULT\s*):(?!=)", re.I)


def _abb_statements(text: str):
    """``(line, statement)`` with ``!`` comments removed, split at ``;``."""
    buf, start = [], 1
    for lineno, raw in enumerate(text.splitlines(), start=1):
        line = _ABB_LABEL.sub("", raw.split("!", 1)[0])  # "CASE 1:" labels a statement
        if not "".join(buf).strip() and ";" not in line and _ABB_BLOCK.match(line):
            continue  # MODULE / PROC main() / ENDPROC … lines carry no statement
        if not "".join(buf).strip():
            if not line.strip():
                continue  # blank or comment-only: a statement starts on its first text line
            buf, start = [], lineno
        buf.append(line)
        joined = " ".join(buf)
        if ";" in line:
            parts = joined.split(";")
            for part in parts[:-1]:
                if part.strip():
                    yield start, part.strip()
            buf = [parts[-1]] if parts[-1].strip() else []
            start = lineno


def _abb_target(lit: str, source: str, line: int):
    nums = re.findall(_NUM, lit)
    if len(nums) < 7:
        raise PathFileError(source, line, f"robtarget {lit[:60]!r} lacks position and quaternion")
    x, y, z, q1, q2, q3, q4 = (number(v, source, line, "robtarget") for v in nums[:7])
    qn = math.sqrt(q1 * q1 + q2 * q2 + q3 * q3 + q4 * q4)
    if qn < 1e-9:
        raise PathFileError(source, line, "robtarget quaternion is zero", field="q")
    w, a, b, c = q1 / qn, q2 / qn, q3 / qn, q4 / qn
    rot = np.array(
        [
            [1 - 2 * (b * b + c * c), 2 * (a * b - c * w), 2 * (a * c + b * w)],
            [2 * (a * b + c * w), 1 - 2 * (a * a + c * c), 2 * (b * c - a * w)],
            [2 * (a * c - b * w), 2 * (b * c + a * w), 1 - 2 * (a * a + b * b)],
        ]
    )
    return _pose([x, y, z], rot)


def read_abb(text: str, pts: ReadPoints) -> ReadPoints:
    """Fill ``pts`` from an ABB RAPID module (see the module docstring)."""
    source, rep = pts.source, pts.report
    rep.format = "abb"
    rep.units, rep.units_source, rep.units_assumed = (
        "mm",
        "RAPID robtarget (mm by definition)",
        False,
    )
    targets: dict[str, tuple[int, str]] = {}
    for line, st in _abb_statements(text):
        m = _ABB_TARGET.search(st + ";")
        if m:
            targets[m.group(1).lower()] = (line, m.group(2))
            rep.record("robtarget", line)
    segment, seg_points = 0, 0
    wobjs: set[str] = set()
    for line, st in _abb_statements(text):
        m = _ABB_MOVE.match(st)
        if not m:
            continue
        instr, rest = m.group(1), m.group(2)
        rep.record(instr, line)
        lo = instr.lower()
        if lo == "moveabsj":
            rep.unsupported_record(instr, line, "joint target not converted", counted=True)
            continue
        args = _split_args(rest)
        shifted = _abb_displaced(args[0], targets, source, line) if args else None
        if isinstance(shifted, str):
            rep.unsupported_record(instr, line, shifted, counted=True)
            continue
        targets_here = [a for a in args[:2] if a.startswith("[") or a.lower() in targets]
        if shifted is None and not targets_here:
            rep.unsupported_record(
                instr,
                line,
                f"target {args[0][:30] if args else ''!r} is not a robtarget of this module",
                counted=True,
            )
            continue
        if lo in ("movec", "arcc", "arccstart", "arccend"):
            rep.unsupported_record(
                instr, line, "circular move: via and end points kept", counted=True
            )
        else:
            targets_here = targets_here[:1]
        sp = next((a for a in args if re.fullmatch(r"v\d+(\.\d*)?", a, re.I)), None)
        feed = float(sp[1:]) * _MM if sp else None
        wo = re.search(r"\\WObj\s*:=\s*(\w+)", rest, re.I)
        wobjs.add(wo.group(1) if wo else "wobj0")
        motion = "air" if lo.startswith("movej") else "process"
        if shifted is not None:
            targets_here = []
            _add(pts, line, *shifted, feed, motion, segment)
            seg_points += 1
        for tgt in targets_here:
            tline, lit = (line, tgt) if tgt.startswith("[") else targets[tgt.lower()]
            p, rot = _abb_target(lit, source, tline)
            _add(pts, line, p, rot, feed, motion, segment)
            seg_points += 1
        if lo.endswith("end"):
            segment, seg_points = segment + 1, 0
    if not pts.p:
        for tline, lit in targets.values():
            p, rot = _abb_target(lit, source, tline)
            _add(pts, tline, p, rot, None, "process", 0)
        if pts.p:
            rep.note("no Move instruction read: the robtargets are used in declaration order")
    if not pts.p:
        raise PathFileError(source, None, "no robtarget and no Move instruction: no path points")
    rep.frames = (
        "work object on the controller: "
        + ", ".join(sorted(wobjs) or ["wobj0"])
        + " → --part-frame; tooldata → --tool"
    )
    return pts


_ABB_SHIFT = re.compile(r"^(Offs|RelTool)\s*\((.*)\)\s*$", re.I | re.S)


def _abb_displaced(arg: str, targets: dict, source: str, line: int):
    """``Offs(p, dx, dy, dz)`` / ``RelTool(p, dx, dy, dz)`` as ``(position [m], rotation)``;
    ``None`` when ``arg`` is neither; a reason (str) when it cannot be applied."""
    m = _ABB_SHIFT.match(arg)
    if not m:
        return None
    func, inner = m.group(1), _split_args(m.group(2))
    name = inner[0] if inner else ""
    shown = f"{func}({name}, …)"
    if len(inner) != 4 or not (name.startswith("[") or name.lower() in targets):
        return f"{shown}: not a robtarget of this module with three offsets (not applied)"
    if not all(re.fullmatch(_NUM, d.strip()) for d in inner[1:]):
        return f"{shown}: offsets are RAPID expressions, not evaluated"
    tline, lit = (line, name) if name.startswith("[") else targets[name.lower()]
    p, rot = _abb_target(lit, source, tline)
    d = np.array([float(v) for v in inner[1:]]) * _MM
    return (p + d, rot) if func.lower() == "offs" else (p + rot @ d, rot)


def _split_args(rest: str) -> list[str]:
    out, depth, cur = [], 0, []
    for ch in rest:
        if ch in "[({":
            depth += 1
        elif ch in "])}":
            depth -= 1
        if ch == "," and depth == 0:
            out.append("".join(cur).strip())
            cur = []
        else:
            cur.append(ch)
    if "".join(cur).strip():
        out.append("".join(cur).strip())
    return out


# --------------------------------------------------------------------------- KUKA KRL


_KUKA_DECL = re.compile(r"\b(?:DECL\s+)?(E6POS|POS|FRAME)\s+(\w+)\s*=\s*\{([^}]*)\}", re.I)
_KUKA_MOVE = re.compile(
    r"^\s*(LIN|PTP|CIRC|SLIN|SPTP|SCIRC)\s+(\{[^}]*\}|\w+)(?:\s*,\s*(\w+))?", re.I
)
_KUKA_FIELD = re.compile(r"\b([XYZABC])\s+(" + _NUM + ")", re.I)
_KUKA_VEL = re.compile(r"\$VEL\.CP\s*=\s*(" + _NUM + ")", re.I)
_KUKA_AXIS_DECL = re.compile(r"\b(?:DECL\s+)?(E6AXIS|AXIS)\s+(\w+)\s*=\s*\{", re.I)
_KUKA_TIME_BLOCK = re.compile(r"^\s*TIME_BLOCK\s+(START|PART|END)\b", re.I)


def _kuka_pose(body: str, source: str, line: int):
    f = {k.upper(): float(v) for k, v in _KUKA_FIELD.findall(body)}
    if not all(k in f for k in "XYZ"):
        raise PathFileError(source, line, f"position {{{body[:60]}}} lacks X, Y or Z")
    a, b, c = (f.get(k, 0.0) * _DEG for k in "ABC")
    return _pose([f["X"], f["Y"], f["Z"]], rpy_to_matrix(c, b, a))


def read_kuka(text: str, pts: ReadPoints, companion: str | None = None) -> ReadPoints:
    """Fill ``pts`` from KUKA KRL text (``.src`` and/or ``.dat``; see the module docstring).

    Args:
        companion: text of the same-stem ``.dat`` beside a ``.src``, for its declarations.
    """
    source, rep = pts.source, pts.report
    rep.format = "kuka"
    rep.units, rep.units_source, rep.units_assumed = (
        "mm",
        "KRL positions (mm, deg by definition)",
        False,
    )
    decls: dict[str, tuple[int, str]] = {}
    for body_text, where in ((companion or "", "dat"), (text, "")):
        for m in _KUKA_DECL.finditer(body_text):
            line = body_text.count("\n", 0, m.start()) + 1 if where == "" else 0
            decls[m.group(2).upper()] = (line, m.group(3))
            if where == "":
                rep.record(m.group(1).upper(), line)
    joint_decls = {
        m.group(2).upper(): m.group(1).upper()
        for body_text in (companion or "", text)
        for m in _KUKA_AXIS_DECL.finditer(body_text)
    }
    feed = None
    for i, raw in enumerate(text.splitlines(), start=1):
        s = raw.split(";", 1)[0]
        tb = _KUKA_TIME_BLOCK.match(s)
        if tb:
            rep.record("TIME_BLOCK", i)
            if tb.group(1).upper() == "START":
                rep.unsupported_record(
                    "TIME_BLOCK",
                    i,
                    "spline time block: its time shares are not applied (moves timed by "
                    "$VEL.CP, else --speed)",
                    counted=True,
                )
            continue
        v = _KUKA_VEL.search(s)
        if v:
            feed = number(v.group(1), source, i, "$VEL.CP")
            rep.record("$VEL.CP", i)
            continue
        m = _KUKA_MOVE.match(s)
        if not m:
            continue
        kind = m.group(1).upper()
        rep.record(kind, i)
        refs = [m.group(2)] + ([m.group(3)] if m.group(3) else [])
        if kind in ("CIRC", "SCIRC"):
            rep.unsupported_record(kind, i, "circular move: via and end points kept", counted=True)
        else:
            refs = refs[:1]
        for ref in refs:
            if ref.startswith("{"):
                p, rot = _kuka_pose(ref[1:-1], source, i)
            else:
                key = ref.upper()
                if key not in decls and "X" + key in decls:
                    key = "X" + key
                if key not in decls:
                    jkey = key if key in joint_decls else "X" + key
                    why = (
                        f"{joint_decls[jkey]} {ref} is a joint position: not converted"
                        if jkey in joint_decls
                        else f"position {ref} not declared in the file(s)"
                    )
                    rep.unsupported_record(kind, i, why, counted=True)
                    continue
                p, rot = _kuka_pose(decls[key][1], source, i)
            _add(pts, i, p, rot, feed, "air" if kind.endswith("PTP") else "process", 0)
    if not pts.p:
        for line, body in decls.values():
            p, rot = _kuka_pose(body, source, line)
            _add(pts, line, p, rot, None, "process", 0)
        if pts.p:
            rep.note("no LIN/PTP motion read: the declared positions are used in order")
    if not pts.p:
        extra = (
            f" ({len(joint_decls)} E6AXIS/AXIS joint positions, which are not converted)"
            if joint_decls
            else ""
        )
        raise PathFileError(source, None, f"no E6POS/POS/FRAME position{extra}: no path points")
    rep.frames = "BASE and TOOL on the controller → --part-frame / --tool"
    return pts
