"""The thesis's reference tasks as ready-made tool paths (SPEC §3).

Each generator returns a :class:`Scenario`: the robot (catalogue name), the tool transform
``A_tool`` (flange → tool, 4×4, [m]), one turn of the tool path **in the robot base frame**
(already mapped through the part frame), default weights ``w`` and ``k`` of the secondary
task ``h = diag(w)(θ̄ − θ) + K ω_ps (θ_Ts − θ)`` (eqs 3.31, 4.9) and the number of turns the
thesis runs. The thesis leaves much out (CATIA paths, tool lengths, part sizes); every
generator says what was reconstructed, and why, in ``Scenario.description``.

All paths are deterministic functions of their parameters. Conventions: SI units, tool axis
``e`` = z axis of the tool frame (SPEC §2), ``x_ref`` only used by the non-redundant baseline.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

if TYPE_CHECKING:
    from .adapt.task import AdaptTask

from .errors import InputError, UnreachablePoint
from .model.dh import builtin_tables, load_dh
from .model.frames import as_transform, rot_x, rot_y, rot_z, transform
from .paths.toolpath import ToolPath
from .twa.secondary import range_normalised_weights

__all__ = [
    "PUMA_LIMITS",
    "PUMA_TABLE_3_2_START",
    "PUMA_THETA0",
    "SPHERE_MILLING_FIT",
    "TILTED_TOOL_FIT",
    "TOOL60_FIT",
    "puma_limits_centred",
    "scenario_task",
    "M710_TORCH_FLIP",
    "SADDLE_DEFAULT_INCLINATION",
    "SADDLE_DEFAULT_YAW",
    "SADDLE_FIT",
    "SADDLE_UNCALIBRATED",
    "TORCH22_MOUNT",
    "SADDLE_PRINTED_LENGTH",
    "SCENARIOS",
    "Scenario",
    "get_scenario",
    "named_tool",
    "m16_sphere_milling",
    "m16_tilted_tool",
    "m710_rectangle_perp",
    "m710_saddle_weld",
    "m710_saddle_weld_torch22",
    "m710_tool60",
    "puma_circle",
    "restart_closed_path",
    "saddle_curve",
    "saddle_inclination_for_length",
    "saddle_length",
    "sphere_conic",
    "sphere_polygon",
]

#: Length of the saddle weld Λ₃ printed at L1654 [m].
SADDLE_PRINTED_LENGTH = 1.829
#: Inclination between the two cylinder axes [rad] that gives the printed 1829 mm
#: (radii 400/250 mm); found with :func:`saddle_inclination_for_length`, ≈ 52.833°.
SADDLE_DEFAULT_INCLINATION = 0.9221091506
#: Period of one saddle turn [s]: the near-singular instants 61 s and 194 s (L1680, eq 3.33)
#: are one turn apart.
SADDLE_DEFAULT_PERIOD = 133.0
#: Part frame of the saddle weld in the M-710iC/50 base frame, eq 3.30 (mm → m).
M710_PART_FRAME = transform(None, [1.150, 0.200, -0.200])
#: Default yaw of the saddle part about its z axis [rad]: 270°, the only one of the four
#: horizontal orientations that the Table 3.5 arm follows within its limits for two turns with
#: the outward torch (see :func:`m710_saddle_weld`).
SADDLE_DEFAULT_YAW = 1.5 * math.pi
#: Test I calibration of what the thesis does not print (TCP offset from joint 6's axis and
#: torch length along it [m], part yaw [rad], start phase (fraction of a turn), travel direction,
#: start IK branch and spin [rad]): fitted by ``twa-pin reproduce calibrate``
#: (:func:`twa_pin.reproduce.calibrate.calibrate`, see ``docs/reproduce_calibrate.md``) and
#: stored here as the defaults of :func:`m710_saddle_weld`; rerun that command to regenerate.
SADDLE_FIT = {
    "tool_offset": 0.3003783766036478,
    "tool_length": 0.10000894093380011,
    "yaw": 2.3606729283909114,
    "phase": 0.00977525055833726,
    "direction": -1,
    "start_branch": 0,
    "start_spin": 4.718288708591834,
}
#: The saddle's unprinted parameters before the Test I calibration (yaw 270° chosen by
#: reachability, TCP on axis 6, start at φ = 0, counter-clockwise, closest-to-mid start):
#: the placement :func:`m710_tool60` keeps for its own reconstruction.
SADDLE_UNCALIBRATED = {
    "yaw": SADDLE_DEFAULT_YAW,
    "phase": 0.0,
    "direction": 1,
    "start_branch": None,
}
#: Flange → "outward" frame of the M-710iC/50: ``Rx(π)``. Table 3.5 as printed has α₆ = 180°,
#: so the flange z axis points back INTO the wrist (at q = 0 the forearm and b₆ run along −x₀
#: while flange z = +x₀); a torch mounted on the flange face leaves it along −(flange z).
#: Every M-710 tool is this flip followed by the tool's own geometry.
M710_TORCH_FLIP = transform(rot_x(math.pi), [0.0, 0.0, 0.0])


def named_tool(text: str, robot_name: str) -> np.ndarray | None:
    """A catalogue torch by name (``torch22``, ``torch45``: :mod:`twa_pin.model.tools`) as the
    flange → tool ``(4, 4)`` transform, or ``None`` when ``text`` is not a name (numbers).

    A catalogue torch is given for a flange whose z axis points out of the wrist; on the
    M-710iC/50 (Table 3.5's α₆ = 180° points it back in) :data:`M710_TORCH_FLIP` is composed
    first, as its scenarios do. One rule for ``--tool`` and for batch jobs' ``tool``.

    Raises:
        InputError: a word that is no catalogue name (the message lists the catalogue).
    """
    from .model.tools import TOOLS, tool_transform

    name = text.strip()
    if name not in TOOLS:
        if name and name[0].isalpha():
            tool_transform(name)  # raises InputError listing the catalogue
        return None
    tool = tool_transform(name)
    return M710_TORCH_FLIP @ tool if str(robot_name) == "fanuc_m710ic50" else tool


_M710_FLIP_NOTE = (
    "Tool direction: Table 3.5 is kept exactly as printed, but its alpha6 = 180 deg makes the "
    "flange z axis point back into the wrist (at q = 0 the forearm and b6 run along -x0 while "
    "flange z = +x0), so a plain Tz(L) would put the TCP inside the forearm, next to the wrist "
    "centre. The torch therefore leaves the flange outward: A_tool = [Rx(pi), 0] composed with "
    "the tool's own geometry (tool z = -flange z for a straight torch)."
)


@dataclass(frozen=True)
class Scenario:
    """One reference task: robot, tool, path and default weights.

    Attributes:
        name: registry name, e.g. ``"puma_circle"``.
        robot: robot catalogue name: ``"puma500"``, ``"fanuc_m16ib"`` or ``"fanuc_m710ic50"``.
        tool: ``A_tool``, flange → tool homogeneous transform, shape ``(4, 4)`` [m]; its z
            column is the tool symmetry axis ``e`` in flange coordinates.
        path: **one turn** of the tool path in the robot base frame (part frame applied);
            use :meth:`full_path` for ``turns`` turns back to back.
        part_frame: pose of the part frame in the robot base frame, shape ``(4, 4)`` [m].
        w: default joint-limit weights, shape ``(6,)``, or ``None`` (the solver's default).
        k: default singularity weights, shape ``(6,)``, or ``None`` (no singularity term).
        q0: suggested start / reference posture, shape ``(6,)`` [rad], or ``None``.
        turns: number of consecutive turns the thesis runs.
        description: what was taken from the thesis, what was reconstructed and why.
        joint_limits: per-joint limit overrides ``{joint index 1..6: (min, max)}`` [rad] that
            the thesis uses for this task only, or ``None`` (use the robot's table).
    """

    name: str
    robot: str
    tool: np.ndarray
    path: ToolPath
    part_frame: np.ndarray
    w: np.ndarray | None
    k: np.ndarray | None
    q0: np.ndarray | None
    turns: int
    description: str
    joint_limits: dict[int, tuple[float, float]] | None = field(default=None)
    q_ref: np.ndarray | None = field(default=None)

    def make_robot(self):
        """The scenario's robot with its tool and joint-limit overrides (a new model)."""
        from .model.robot import load_robot

        return load_robot(self.robot, tool=self.tool).with_limits(self.joint_limits)

    def follow_options(self) -> dict:
        """The :func:`twa_pin.twa.follow.follow_path` overrides the scenario prescribes
        (``w``, ``q_ref``, ``k`` where given)."""
        opts = {"w": self.w, "q_ref": self.q_ref, "k": self.k}
        return {key: v for key, v in opts.items() if v is not None}

    def full_path(self) -> ToolPath:
        """The path run ``turns`` times back to back (:meth:`ToolPath.repeated`)."""
        return self.path.repeated(self.turns) if self.turns > 1 else self.path

    @property
    def scene(self):
        """The scenario's workcell (#16): part, fixtures, floor and the tool's geometry, a
        :class:`twa_pin.workcell.scene.Scene` built from this scenario's own parameters
        (:func:`scenario_scene`)."""
        return scenario_scene(self)


# --------------------------------------------------------------------------- helpers


def _positive(value: float, what: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{what} must be a number, got {value!r}") from None
    if not math.isfinite(v) or v <= 0:
        raise InputError(f"{what} must be positive and finite, got {value!r}")
    return v


def _count(value: int, what: str, minimum: int) -> int:
    if isinstance(value, bool) or int(value) != value or int(value) < minimum:
        raise InputError(f"{what} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def _uniform_parameter(curve: Callable[[np.ndarray], np.ndarray], count: int) -> np.ndarray:
    """Parameters ``φ`` in [0, 2π] of ``count`` equal arc-length steps of a closed curve.

    ``curve(φ)`` maps angles ``(M,)`` to points ``(M, 3)``; the arc length is measured on a
    dense polyline (20000 steps) and inverted by interpolation, so the returned points
    ``curve(φ)`` lie exactly on the curve. Returns ``(count + 1,)`` with ``φ[-1] = 2π``.
    """
    phi = np.linspace(0.0, 2.0 * math.pi, 20001)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(curve(phi), axis=0), axis=1))])
    return np.interp(np.linspace(0.0, s[-1], count + 1), s, phi)


def _constant_speed_times(p: np.ndarray, speed: float) -> np.ndarray:
    seg = np.linalg.norm(np.diff(p, axis=0), axis=1)
    return np.concatenate([[0.0], np.cumsum(seg)]) / speed


def restart_closed_path(path: ToolPath, phase: float = 0.0, reverse: bool = False) -> ToolPath:
    """A closed one-turn path started elsewhere on the curve and/or run the other way.

    The samples (last = first) are cyclically shifted by ``round(phase / 2π · M)`` of the
    ``M`` segments, then reversed if asked; the time stamps are kept (for the constant-speed
    and equal-arc-length paths of this module the speed profile is unchanged). Used to fit
    the unprinted start point and travel direction of a seam (thesis §6.3).

    Args:
        path: one closed turn, shape ``(M + 1,)`` samples with ``p[-1] == p[0]``.
        phase: start point as a share of the turn, in radians of a full turn [rad].
        reverse: travel the curve the other way.

    Returns:
        A new path of the same length, closed again, ``x_ref`` dropped (tangent default).

    Raises:
        InputError: the path is not closed or ``phase`` is not finite.
    """
    phase = float(phase)
    if not math.isfinite(phase):
        raise InputError(f"phase must be a finite angle [rad], got {phase!r}")
    if len(path) < 3 or not np.allclose(path.p[0], path.p[-1], atol=1e-9):
        raise InputError("restart_closed_path needs a closed path (last point = first)")
    m = len(path) - 1
    shift = int(round(phase / (2.0 * math.pi) * m)) % m
    idx = (np.arange(m) + shift) % m
    if reverse:
        idx = (shift - np.arange(m)) % m
    idx = np.append(idx, idx[0])
    return ToolPath(path.t, path.p[idx], path.e[idx], None, path.name, dict(path.meta))


# --------------------------------------------------------------------------- PUMA 500


#: Readings of the PUMA joint limits (:func:`puma_circle`): the published PUMA 560 ranges of
#: the DH file (SPEC §3.1), or the same widths centred on θ₀ of eq 3.18, "the mean-joint
#: position" (L1471).
PUMA_LIMITS = ("puma560", "centred")


def puma_limits_centred(theta0: ArrayLike | None = None) -> dict[int, tuple[float, float]]:
    """The PUMA 560 range widths centred on ``theta0`` (default θ₀ of eq 3.18) [rad].

    Returns:
        ``{joint 1..6: (θ₀ − span/2, θ₀ + span/2)}``, the ``joint_limits`` override.
    """
    table = load_dh(builtin_tables()["puma500"])
    th = PUMA_THETA0 if theta0 is None else np.asarray(theta0, dtype=float).reshape(6)
    half = 0.5 * (table.upper - table.lower)
    return {j + 1: (float(th[j] - half[j]), float(th[j] + half[j])) for j in range(6)}


#: Start posture and limit reading of Table 3.2's runs. ``python -m
#: twa_pin.reproduce.fit_ch3_5_6 ch3`` (:func:`twa_pin.reproduce.fit_ch3_5_6.fit_ch3_puma`)
#: searches θ₀ and the 48 distinct closed-form IK postures of the first point under both
#: limit readings for one whose one-turn TWA and augmented runs stay within the limits; it
#: finds **none** for TWA (its elbow passes the stretched posture from every start), so
#: Table 3.2 stays on θ₀ (eq 3.18) with the published PUMA 560 ranges.
PUMA_TABLE_3_2_START: dict = {"limits": "puma560", "q0": None}

#: θ₀ of eq 3.18 [rad]: start and reference posture of the PUMA weld.
PUMA_THETA0 = np.array([math.pi / 2, -math.pi / 3, math.pi, math.pi / 4, math.pi / 3, math.pi])


def puma_circle(
    period: float = 285.0,
    samples: int = 285,
    turns: int = 2,
    limits: str = "puma560",
    q0: ArrayLike | None = None,
    axis: str = "tool",
) -> Scenario:
    """PUMA 500 pipe-to-bride weld, trajectory Λ₁ (§3.3, L1390–1500).

    Tool ``A_tool`` of eq 3.14 (Rx(π/6), offset (0, 0.1, 0.501) m); position of eq 3.15,
    ``p = [0.1 cos ωt, 0.6 + 0.1 sin ωt, −0.59]`` [m], orientation ``Q = Rz(α) Rx(β)``
    with ``α = π/2 + ωt``, ``β = −3π/4``, ``ω = 2π/T`` (SPEC §2 fixes the typo of L1445).
    The tool axis is ``e = Q k`` (z of the desired tool frame) and ``x_ref`` is Q's x column.

    Args:
        period: T, duration of one turn [s] (eq 3.15: 285 s).
        samples: number of segments per turn (``samples + 1`` points, last = first).
        turns: consecutive turns (the thesis runs two, Figs 3.2–3.4).
        limits: ``"puma560"`` (the published ranges, SPEC) or ``"centred"`` (the same widths
            centred on θ₀, :func:`puma_limits_centred`); w = eq 3.10's W is the same for both.
        q0: start posture [rad] ``(6,)``; ``None``: θ₀ of eq 3.18 (also the reference
            posture of h, eq 3.17, whatever the start).
        axis: reading of the free axis ``e``: ``"tool"`` (SPEC §2, the headline: z of the
            tool frame, ``e = Q k``) or ``"flange"`` (eq 3.16 as printed, ``e = Q₁…Q₆ k``: the
            flange z through the same TCP, desired ``e = Q Rx(−π/6) k``; a sensitivity).

    Returns:
        The scenario; ``q_ref`` is θ₀ of eq 3.18.
    """
    if limits not in PUMA_LIMITS:
        raise InputError(f"limits must be one of {', '.join(PUMA_LIMITS)}, got {limits!r}")
    start = PUMA_THETA0 if q0 is None else np.asarray(q0, dtype=float).reshape(-1)
    if start.shape != (6,) or not np.all(np.isfinite(start)):
        raise InputError(f"q0 must be 6 finite angles [rad], got {q0!r}")
    period = _positive(period, "period")
    samples = _count(samples, "samples", 3)
    turns = _count(turns, "turns", 1)
    t = np.linspace(0.0, period, samples + 1)
    wt = 2.0 * math.pi / period * t
    p = np.stack([0.1 * np.cos(wt), 0.6 + 0.1 * np.sin(wt), np.full_like(wt, -0.59)], axis=1)
    q = np.stack([rot_z(math.pi / 2 + a) @ rot_x(-3.0 * math.pi / 4) for a in wt])
    if axis not in ("tool", "flange"):
        raise InputError(f"axis must be 'tool' or 'flange', got {axis!r}")
    tool = transform(rot_x(math.pi / 6), [0.0, 0.1, 0.501])
    if axis == "flange":
        # same TCP point, frame = flange: the desired flange frame is Q · Rx(π/6)ᵀ
        q = q @ rot_x(-math.pi / 6)
        tool = transform(None, [0.0, 0.1, 0.501])
    path = ToolPath(
        t,
        p,
        q[:, :, 2],
        q[:, :, 0],
        name="puma_circle",
        meta={
            "scenario": "puma_circle",
            "period_s": period,
            "samples": samples,
            "radius_m": 0.1,
            "length_m": 2 * math.pi * 0.1,
            "beta_rad": -3 * math.pi / 4,
            "equations": "3.14, 3.15 (Q = Rz(alpha) Rx(beta)), 3.18",
            "limits": limits,
            "axis": axis,
        },
    )
    description = (
        "PUMA 500 pipe weld, thesis §3.3 (L1390-1500). Tool: eq 3.14. Path: circle of eq 3.15, "
        "radius 0.1 m centred (0, 0.6, -0.59) m in the base frame, T = 285 s per turn, two "
        "turns. Orientation Q = Rz(alpha) Rx(beta), alpha = pi/2 + w t, beta = -3pi/4: the "
        "printed Q23 = cos(a)cos(b) (L1445) is a typo for -cos(a)sin(b) (SPEC §2). Tool axis "
        "e = Q k (z of the tool frame, SPEC §2, not the flange z of eq 3.16); x_ref = Q's x "
        "column so the non-redundant baseline (eq 2.24) tracks the full printed Q. q0 = theta_0 "
        "of eq 3.18 (also the reference posture of h, eq 3.17). The thesis gives no PUMA "
        "joint limits and no numeric W (eq 3.10 needs limits): w is eq 3.10's "
        "W = 1/(θmax − θmin) with the published PUMA 560 limits of the DH file, and q_ref = θ0 "
        "(eq 3.17 pulls toward θ0, not toward mid-range). "
        + (
            "Limits: the PUMA 560 range widths centred on theta_0 (limits='centred'; the "
            "thesis calls theta_0 'the mean-joint position', L1471)."
            if limits == "centred"
            else "Limits: the published PUMA 560 ranges (limits='puma560')."
        )
        + (
            " Free axis: the FLANGE z (axis='flange', eq 3.16 as printed; a sensitivity): "
            "tool frame = flange, TCP offset (0, 0.1, 0.501) m, desired e = Q Rx(-pi/6) k."
            if axis == "flange"
            else ""
        )
    )
    table = load_dh(builtin_tables()["puma500"])
    theta0 = PUMA_THETA0.copy()
    return Scenario(
        name="puma_circle",
        robot="puma500",
        tool=tool,
        path=path,
        part_frame=np.eye(4),
        w=range_normalised_weights(table.lower, table.upper),
        k=None,
        q0=start.copy(),
        turns=turns,
        description=description,
        joint_limits=puma_limits_centred(theta0) if limits == "centred" else None,
        q_ref=theta0,
    )


# --------------------------------------------------------------------------- M-16iB sphere


def _unit_from_angles(polar: float, azimuth: float) -> np.ndarray:
    return np.array(
        [
            math.sin(polar) * math.cos(azimuth),
            math.sin(polar) * math.sin(azimuth),
            math.cos(polar),
        ]
    )


def _slerp(n0: np.ndarray, n1: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Great-circle interpolation between unit vectors, ``s`` in [0, 1] → ``(len(s), 3)``."""
    omega = math.acos(max(-1.0, min(1.0, float(n0 @ n1))))
    if omega < 1e-12:
        return np.tile(n0, (len(s), 1))
    a = np.sin((1.0 - s) * omega) / math.sin(omega)
    b = np.sin(s * omega) / math.sin(omega)
    return a[:, None] * n0 + b[:, None] * n1


DEFAULT_SPHERE_CORNERS = tuple((0.6, math.radians(a)) for a in (45.0, 135.0, 225.0, 315.0))


def sphere_polygon(
    centre: ArrayLike,
    radius: float,
    corners: Sequence[tuple[float, float]],
    period: float,
    samples_per_edge: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A closed spherical polygon with great-circle edges and a sine speed profile.

    Along each edge the arc-length fraction is ``s(τ) = (1 − cos πτ)/2`` for ``τ`` in [0, 1]
    uniform in time, i.e. the speed ``∝ sin πτ`` is zero at the corners and largest mid-edge
    (L1592). Edge durations are proportional to their arc lengths (equal peak speeds).

    Args:
        centre: sphere centre, shape ``(3,)`` [m].
        radius: sphere radius [m].
        corners: ``(polar, azimuth)`` [rad] of each corner, measured from the sphere's +z pole
            (polar) and about z from +x (azimuth); at least 3.
        period: duration of one turn [s].
        samples_per_edge: time steps per edge.

    Returns:
        ``(t, p, n, corner_index)``: times ``(N,)`` [s], positions ``(N, 3)`` [m], outward unit
        normals ``(N, 3)`` and the sample index of each corner ``(len(corners) + 1,)``; the
        last sample repeats the first.
    """
    c = np.asarray(centre, dtype=float).reshape(3)
    units = [_unit_from_angles(float(pa), float(az)) for pa, az in corners]
    units.append(units[0])
    arcs = np.array(
        [math.acos(np.clip(a @ b, -1.0, 1.0)) for a, b in zip(units[:-1], units[1:], strict=True)]
    )
    if np.any(arcs < 1e-9) or np.any(arcs > math.pi - 1e-6):
        raise InputError("sphere corners: consecutive corners must be distinct, not antipodal")
    durations = period * arcs / arcs.sum()
    tau = np.arange(samples_per_edge) / samples_per_edge
    s = 0.5 * (1.0 - np.cos(math.pi * tau))
    ts, ns, idx, t0 = [], [], [], 0.0
    for i, dur in enumerate(durations):
        idx.append(i * samples_per_edge)
        ts.append(t0 + dur * tau)
        ns.append(_slerp(units[i], units[i + 1], s))
        t0 += dur
    idx.append(len(durations) * samples_per_edge)
    t = np.concatenate(ts + [[period]])
    n = np.vstack(ns + [units[0][None, :]])
    return t, c + radius * n, n, np.array(idx)


#: The sphere placement as fitted by ``python -m twa_pin.reproduce.fit_ch3_5_6 ch3m16``
#: (:func:`twa_pin.reproduce.fit_ch3_5_6.fit_ch3_m16`) on Fig. 3.6(b) (the augmented method's
#: joint 4 leaves its limit from about 30 s, L1628): sphere centre [m] and corners
#: ``(polar, azimuth)`` [rad].
SPHERE_MILLING_FIT = {
    "centre": (0.9, 0.2, -0.1),
    "corners": tuple((1.0, math.radians(a)) for a in (45.0, 135.0, 225.0, 315.0)),
}


def m16_sphere_milling(
    centre: ArrayLike = SPHERE_MILLING_FIT["centre"],
    radius: float = 0.2,
    corners: Sequence[tuple[float, float]] = SPHERE_MILLING_FIT["corners"],
    period: float = 50.0,
    samples_per_edge: int = 50,
    turns: int = 2,
    q0: ArrayLike | None = None,
) -> Scenario:
    """Fanuc M-16iB sphere-edge milling, trajectory Λ₂ (§3.4, L1544–1632).

    Tool of eq 3.26 (``Ry(−β)`` with β = −0.4398 rad, offset (−0.0785, 0, 0.154) m); a
    spherical polygon (the CATIA path is not printed) on a sphere in front of the robot, the
    tool axis along the inward surface normal ``e = (c − p)/r`` (a milling tool pressed on a
    convex part), sine speed profile per edge, T = 50 s per turn; W of eq 3.28, θ₀ = 0.

    Args:
        centre: sphere centre in the base frame [m] (default the fitted
            :data:`SPHERE_MILLING_FIT`: 0.9 m in front, 0.2 m aside, 0.1 m below the base,
            i.e. 0.625 m below the shoulder (b₁ = 0.525 m, Table 3.3)).
        radius: sphere radius [m].
        corners: ``(polar, azimuth)`` [rad] of the corners from the sphere's top (+z) pole;
            default (fitted) a spherical square 1.0 rad (57°) from the top at azimuths 45°,
            135°…
        period: duration of one turn [s].
        samples_per_edge: time steps per edge.
        turns: consecutive turns (two in Fig. 3.6).
        q0: start posture [rad] ``(6,)``; ``None``: solved by ``initial_posture`` (the first
            point reached nearest θ₀ = 0, off the singular q = 0). θ̄ stays θ₀ = 0 either way.

    ``centre`` and ``corners`` default to :data:`SPHERE_MILLING_FIT` (a documented fit, rerun
    with ``python -m twa_pin.reproduce.fit_ch3_5_6 ch3m16``).
    """
    centre = np.asarray(centre, dtype=float).reshape(-1)
    if centre.shape != (3,) or not np.all(np.isfinite(centre)):
        raise InputError(f"centre must be 3 finite numbers [m], got {centre.tolist()}")
    start = None if q0 is None else np.asarray(q0, dtype=float).reshape(-1)
    if start is not None and (start.shape != (6,) or not np.all(np.isfinite(start))):
        raise InputError(f"q0 must be 6 finite angles [rad], got {q0!r}")
    radius = _positive(radius, "radius")
    period = _positive(period, "period")
    samples_per_edge = _count(samples_per_edge, "samples_per_edge", 2)
    turns = _count(turns, "turns", 1)
    corners = tuple((float(a), float(b)) for a, b in corners)
    if len(corners) < 3:
        raise InputError(f"corners: a polygon needs at least 3 corners, got {len(corners)}")
    t, p, n, idx = sphere_polygon(centre, radius, corners, period, samples_per_edge)
    beta = -0.4398
    tool = transform(rot_y(-beta), [-0.0785, 0.0, 0.154])
    path = ToolPath(
        t,
        p,
        -n,
        name="m16_sphere_milling",
        meta={
            "scenario": "m16_sphere_milling",
            "centre_m": centre.tolist(),
            "radius_m": radius,
            "corners_rad": [list(c) for c in corners],
            "corner_index": idx.tolist(),
            "period_s": period,
            "samples_per_edge": samples_per_edge,
            "length_m": float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1))),
            "tool_beta_rad": beta,
            "equations": "3.26, 3.28, 3.29",
        },
    )
    description = (
        "Fanuc M-16iB sphere-edge milling, thesis §3.4 (L1544-1632). Tool: eq 3.26, "
        "beta = -0.4398 rad (tool axis 25.2 deg from the flange z). The CATIA path (Fig. 3.5) "
        "is not printed: reconstructed as a spherical polygon with great-circle edges on a "
        f"sphere of radius {radius} m centred {centre.tolist()} m in the base frame, corners "
        f"(polar, azimuth from the top pole) {[tuple(round(x, 4) for x in c) for c in corners]} "
        "rad. The tool axis is the inward surface normal (into the sphere, as a milling tool "
        "on a convex part), 'always normal to the sphere surface' (L1590). Speed follows a "
        "sine per edge (L1592): s(tau) = (1 - cos(pi tau))/2, zero speed at corners. "
        f"T = {period} s per turn (L1590), edge times proportional to arc length. The sphere "
        f"sits {centre[0]:g} m in front, {centre[1]:g} m aside and "
        f"{0.525 - centre[2]:.3g} m below the shoulder, within reach of the M-16iB (upper arm "
        "0.77 m, forearm 0.747 m) with the wrist above the part. w = W of eq 3.28, "
        "reference posture theta_bar = theta_0 = 0 (eq 3.29, the mid-range of Table 3.3), "
        "two turns (Fig. 3.6). Start posture: not q = 0 itself, which is exactly singular "
        "(sigma_min 4e-18, the wrist and arm stretched) and does not reach the first point, "
        "but the posture that reaches the first point nearest theta_0 (initial_posture; the "
        "thesis calls theta_0 the mid-joint position, L1615). Placement (centre, corners): "
        "SPHERE_MILLING_FIT, fitted on Fig. 3.6(b) by python -m twa_pin.reproduce.fit_ch3_5_6 "
        "ch3m16."
    )
    return Scenario(
        name="m16_sphere_milling",
        robot="fanuc_m16ib",
        tool=tool,
        path=path,
        part_frame=np.eye(4),
        w=np.array([0.10, 0.12, 0.10, 0.10, 0.10, 0.10]),
        k=None,
        q0=start,
        turns=turns,
        description=description,
    )


# --------------------------------------------------------------------------- M-710 saddle


def _saddle_axes(inclination: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Axis ``a₁`` of the 400 mm cylinder (part x), axis ``a₂`` of the 250 mm branch and two
    unit vectors ``u, v`` completing ``a₂`` to a right-handed frame (``u`` in the x–z plane)."""
    a1 = np.array([1.0, 0.0, 0.0])
    ci, si = math.cos(inclination), math.sin(inclination)
    a2 = np.array([ci, 0.0, si])
    u = np.array([-si, 0.0, ci])
    v = np.cross(a2, u)
    return a1, a2, u, v


def saddle_curve(
    phi: ArrayLike, inclination: float, r_main: float = 0.4, r_branch: float = 0.25
) -> np.ndarray:
    """Points of the intersection of two cylinders whose axes meet at P = 0 (part frame).

    The main cylinder (radius ``r_main``) has its axis ``a₁`` along the part x axis; the
    branch (radius ``r_branch`` < ``r_main``) has its axis ``a₂ = (cos γ, 0, sin γ)`` in the
    part x–z plane, at ``γ = inclination`` from ``a₁``, leaning toward +x (away from the
    robot for the eq 3.30 part frame) when γ < 90°; ``u = (−sin γ, 0, cos γ)``,
    ``v = a₂ × u``. A branch point ``q = s a₂ + r_b (cos φ u + sin φ v)`` lies on the main
    cylinder when ``|q − (q·a₁) a₁| = r_m``, a quadratic in ``s``; the upper root
    (``s > 0``, the branch side) is taken.

    Args:
        phi: angles about the branch axis from ``u`` toward ``v = a₂ × u`` [rad], ``(M,)``.
        inclination: γ, angle between the two cylinder axes [rad], in (0, π/2].
        r_main: radius of the main cylinder [m] (400 mm, L1637).
        r_branch: radius of the branch cylinder [m] (250 mm).

    Returns:
        Points in the part frame, shape ``(M, 3)`` [m].

    Raises:
        InputError: ``r_branch >= r_main`` (the curve would split or touch).
    """
    if not 0.0 < r_branch < r_main:
        raise InputError(f"saddle: need 0 < r_branch < r_main, got {r_branch}, {r_main}")
    phi = np.asarray(phi, dtype=float).reshape(-1)
    a1, a2, u, v = _saddle_axes(inclination)
    radial = r_branch * (np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * v)
    a2p = a2 - (a2 @ a1) * a1
    radp = radial - (radial @ a1)[:, None] * a1
    qa = float(a2p @ a2p)
    qb = radp @ a2p
    qc = np.sum(radp * radp, axis=1) - r_main**2
    s = (-qb + np.sqrt(qb * qb - qa * qc)) / qa
    return s[:, None] * a2 + radial


def saddle_length(
    inclination: float, r_main: float = 0.4, r_branch: float = 0.25, samples: int = 20000
) -> float:
    """Length of the saddle curve [m] for an inclination γ [rad] (polyline, ``samples`` steps)."""
    q = saddle_curve(np.linspace(0.0, 2 * math.pi, samples + 1), inclination, r_main, r_branch)
    return float(np.sum(np.linalg.norm(np.diff(q, axis=0), axis=1)))


def saddle_inclination_for_length(
    length: float = SADDLE_PRINTED_LENGTH, r_main: float = 0.4, r_branch: float = 0.25
) -> float:
    """The inclination γ [rad] in (0, π/2] whose saddle curve is ``length`` [m] long.

    The length decreases monotonically from ∞ (γ → 0) to its value at 90° (1618 mm for the
    thesis radii); solved by bisection.

    Raises:
        InputError: ``length`` shorter than the 90° curve.
    """
    length = _positive(length, "length")
    lo, hi = 1e-3, math.pi / 2
    if length < saddle_length(hi, r_main, r_branch):
        raise InputError(
            f"saddle length {length} m is shorter than the 90-degree curve "
            f"({saddle_length(hi, r_main, r_branch):.4f} m)"
        )
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if saddle_length(mid, r_main, r_branch) > length:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def _saddle_path(
    inclination: float,
    speed: float | None,
    period: float,
    samples: int | None,
    spacing: float,
    name: str,
    phase: float = 0.0,
    direction: int = 1,
) -> tuple[ToolPath, dict]:
    """One turn of the saddle weld in the part frame, constant speed, axis toward P, starting
    at arc-length fraction ``phase`` of the turn and running ``direction`` = ±1 (+1: φ grows)."""
    inclination = _positive(inclination, "inclination")
    if inclination > math.pi / 2 + 1e-12:
        raise InputError(f"inclination must be in (0, pi/2] rad, got {inclination}")
    dense = saddle_curve(np.linspace(0.0, 2 * math.pi, 20001), inclination)
    length = float(np.sum(np.linalg.norm(np.diff(dense, axis=0), axis=1)))
    if samples is None:
        samples = max(8, int(math.ceil(length / _positive(spacing, "spacing"))))
    samples = _count(samples, "samples", 8)
    if speed is None:
        speed = length / _positive(period, "period")
    speed = _positive(speed, "speed")
    curve = lambda phi: saddle_curve(phi, inclination)  # noqa: E731
    p = curve(_shifted_parameter(curve, samples, phase, direction))
    p[-1] = p[0]
    t = _constant_speed_times(p, speed)
    e = -p / np.linalg.norm(p, axis=1)[:, None]
    meta = {
        "inclination_rad": inclination,
        "inclination_deg": math.degrees(inclination),
        "r_main_m": 0.4,
        "r_branch_m": 0.25,
        "speed_m_per_s": speed,
        "period_s": float(t[-1]),
        "samples": samples,
        "length_m": length,
        "phase": phase,
        "direction": direction,
    }
    return ToolPath(t, p, e, name=name, meta=meta), meta


def _shifted_parameter(
    curve: Callable[[np.ndarray], np.ndarray], count: int, phase: float, direction: int
) -> np.ndarray:
    """:func:`_uniform_parameter` started at arc-length fraction ``phase`` ∈ [0, 1) of the
    closed curve and run forward (``direction = 1``, φ growing) or backward (``-1``).
    Returns ``(count + 1,)`` angles [rad]; the first and last give the same point."""
    phi = np.linspace(0.0, 2.0 * math.pi, 20001)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(curve(phi), axis=0), axis=1))])
    frac = phase + direction * np.linspace(0.0, 1.0, count + 1)
    return np.interp(np.mod(frac, 1.0) * s[-1], s, phi)


def m710_saddle_frame(yaw: float = SADDLE_DEFAULT_YAW, part_frame: ArrayLike | None = None):
    """Part frame of the saddle weld: ``part_frame · Rz(yaw)`` (default eq 3.30's translation).

    Args:
        yaw: rotation of the part about its own z axis [rad].
        part_frame: 4×4 frame in the base frame before the yaw; default eq 3.30.

    Returns:
        The part frame, shape ``(4, 4)`` [m].
    """
    yaw = float(yaw)
    if not math.isfinite(yaw):
        raise InputError(f"yaw must be a finite angle [rad], got {yaw!r}")
    frame = M710_PART_FRAME if part_frame is None else as_transform(part_frame)
    return frame @ transform(rot_z(yaw), [0.0, 0.0, 0.0])


def m710_saddle_weld(
    inclination: float = SADDLE_DEFAULT_INCLINATION,
    tool_length: float = SADDLE_FIT["tool_length"],
    speed: float | None = None,
    period: float = SADDLE_DEFAULT_PERIOD,
    samples: int | None = None,
    spacing: float = 0.001,
    turns: int = 2,
    part_frame: ArrayLike | None = None,
    yaw: float = SADDLE_FIT["yaw"],
    tool_offset: float = SADDLE_FIT["tool_offset"],
    phase: float = SADDLE_FIT["phase"],
    direction: int = SADDLE_FIT["direction"],
    start_branch: int | None = SADDLE_FIT["start_branch"],
    start_spin: float = SADDLE_FIT["start_spin"],
) -> Scenario:
    """Fanuc M-710iC/50 saddle weld, trajectory Λ₃ (§3.5 L1633–1700, §4.3, §5.4.2).

    Intersection of a 400 mm and a 250 mm cylinder whose axes meet at P (part-frame origin),
    tool axis always toward P, ``e_t ∥ e₆``, part frame eq 3.30 turned by ``yaw`` about its
    z axis, constant speed, w = k = 0.01 (eqs 3.32, 4.13).

    **The defaults of the unprinted parameters** (``tool_length``, ``tool_offset``, ``yaw``,
    ``phase``, ``direction``, ``start_branch``, ``start_spin``) are the Test I calibration
    stored in :data:`SADDLE_FIT`, regenerated by ``twa-pin reproduce calibrate``
    (``docs/reproduce_calibrate.md``: search space, misfit, residuals); Tests II–IV are
    predictions on them.

    The torch leaves the flange outward: ``A_tool = [Rx(π), (tool_offset, 0, −tool_length)]``
    (:data:`M710_TORCH_FLIP`; Table 3.5's α₆ = 180° makes flange z point into the wrist), so
    the tool z is −flange z, still ∥ e₆.

    Args:
        inclination: γ between the cylinder axes [rad]; default ≈ 52.83° gives the printed
            1829 mm (90° gives 1618 mm).
        tool_length: flange → TCP distance along the torch (−flange z) [m] (not printed;
            calibrated).
        speed: TCP speed [m/s]; ``None``: ``length / period``.
        period: duration of one turn [s] when ``speed`` is ``None`` (133 s: see description).
        samples: segments per turn; ``None``: ``ceil(length / spacing)``.
        spacing: target point spacing [m] when ``samples`` is ``None``.
        turns: consecutive turns (two in the thesis).
        part_frame: part frame in the base frame (4×4) before the yaw; default eq 3.30.
        yaw: rotation of the part about its own z axis [rad] (not printed; calibrated).
        tool_offset: lateral TCP offset from axis 6 along flange x [m] (not printed;
            calibrated). With 0 the TCP is on axis 6 and the spin about e moves joint 6 only, so
            J's singular values would not depend on the spin; the thesis's Tests I–III rule
            that out (L1915, L1935, L2157; SPEC §3.3).
        phase: start of the weld as a fraction of the turn's arc length, in [0, 1) (0: φ = 0).
        direction: +1 runs the seam with φ growing (counter-clockwise seen from the branch's
            end), −1 the other way.
        start_branch: closed-form IK branch ``k = 4·i1 + 2·i3 + i5`` of the start posture
            (:func:`twa_pin.model.ik.analytic_ik_batch`), each joint moved by 2π to the copy
            within limits closest to mid-range; ``None``: ``q0 = None`` (the solver's
            closest-to-mid start, :func:`twa_pin.twa.posture.initial_posture`).
        start_spin: spin of the start posture's tool frame about ``e`` [rad], from the path
            tangent (only with ``start_branch``).
    """
    tool_length = _positive(tool_length, "tool_length")
    tool_offset = float(tool_offset)
    if not math.isfinite(tool_offset):
        raise InputError(f"tool_offset must be a finite length [m], got {tool_offset!r}")
    turns = _count(turns, "turns", 1)
    frame = m710_saddle_frame(yaw, part_frame)
    if direction not in (1, -1):
        raise InputError(f"direction must be 1 or -1, got {direction!r}")
    phase = float(phase)
    if not (math.isfinite(phase) and 0.0 <= phase < 1.0):
        raise InputError(f"phase must be a fraction of the turn in [0, 1), got {phase!r}")
    local, meta = _saddle_path(
        inclination, speed, period, samples, spacing, "m710_saddle_weld", phase, direction
    )
    path = local.transformed(frame)
    tool = M710_TORCH_FLIP @ transform(None, [tool_offset, 0.0, tool_length])
    q0 = _saddle_start("fanuc_m710ic50", tool, path, start_branch, start_spin)
    meta.update(
        start_branch=start_branch,
        start_spin_rad=float(start_spin),
        scenario="m710_saddle_weld",
        tool_length_m=tool_length,
        tool_offset_m=tool_offset,
        yaw_rad=float(yaw),
        yaw_deg=math.degrees(float(yaw)),
        thesis_length_m=SADDLE_PRINTED_LENGTH,
        thesis_speed_printed_mm_per_min=75.0,
        test_III_weights={"w": [0.01] * 5 + [0.03], "k": [0.01] * 5 + [0.05]},
        test_IV_weights={"w": [0.01] * 5 + [0.0483], "k": [0.01] * 5 + [0.0256]},
        equations="3.30, 3.32, 4.13, 5.8, 5.9",
    )
    path = ToolPath(path.t, path.p, path.e, None, path.name, meta)
    return Scenario(
        name="m710_saddle_weld",
        robot="fanuc_m710ic50",
        tool=tool,
        path=path,
        part_frame=frame,
        w=np.full(6, 0.01),
        k=np.full(6, 0.01),
        q0=q0,
        turns=turns,
        description=_saddle_description(meta, tool_length, tool_offset),
    )


#: Mounting of ``torch22`` on the M-710 flange in :func:`m710_saddle_weld_torch22`: the neck
#: turned by this angle about joint 6's axis [rad]. Chosen by reachability, not to match a
#: number: of the four quarter turns 0°, 90°, 180°, 270° (in that order) the first with which
#: TWA (printed weights w = k = 0.01) follows the two calibrated turns within the Table 3.5
#: limits (0° and 270° push joint 2 past its limit; 90° and 180° stay inside).
TORCH22_MOUNT = 0.5 * math.pi


def m710_saddle_weld_torch22(torch_mount: float = TORCH22_MOUNT, **params) -> Scenario:
    """The calibrated saddle weld (:func:`m710_saddle_weld`, same part, seam, phase and
    direction) done with a realistic bent torch: ``torch22`` of :mod:`twa_pin.model.tools`
    (22° neck, TCP 0.41 m from the flange and 45 mm off joint 6's axis), mounted through
    :data:`M710_TORCH_FLIP`. The tool axis is then 22° from e₆, so the spin about e moves the
    whole wrist and arm, not joint 6 alone: this is the demo's task (``twa-pin demo``). Start
    at the solver's closest-to-mid posture (the fitted start branch belongs to the straight
    torch). ``torch_mount``: the neck's turn about joint 6's axis [rad]
    (:data:`TORCH22_MOUNT`, chosen by reachability); ``params``: those of
    :func:`m710_saddle_weld` except the tool's.

    Raises:
        InputError: a tool parameter (``tool_length``, ``tool_offset``, ``start_*``) is given.
    """
    from .model.tools import TOOLS

    bad = sorted(set(params) & {"tool_length", "tool_offset", "start_branch", "start_spin"})
    if bad:
        raise InputError(f"m710_saddle_weld_torch22 fixes the tool and start; drop {bad}")
    mount = float(torch_mount)
    if not math.isfinite(mount):
        raise InputError(f"torch_mount must be a finite angle [rad], got {torch_mount!r}")
    base = m710_saddle_weld(**params)
    torch = TOOLS["torch22"]
    meta = dict(
        base.path.meta, scenario="m710_saddle_weld_torch22", tool="torch22", torch_mount_rad=mount
    )
    path = ToolPath(base.path.t, base.path.p, base.path.e, None, "m710_saddle_weld_torch22", meta)
    description = (
        "The calibrated M-710iC/50 saddle weld (m710_saddle_weld: part, seam, yaw, phase and "
        "direction of its Test I fit) with a bent arc-welding torch instead of the thesis's "
        f"e_t || e6 torch: torch22 ({torch.neck_deg:g} deg neck, body {torch.body} m, neck "
        f"{torch.neck} m: TCP {torch.reach:.3f} m from the flange, {torch.off_axis * 1000:.0f} mm "
        "off axis 6; twa_pin/model/tools.py), mounted outward ([Rx(pi), 0] first) with the "
        f"neck turned {math.degrees(mount):g} deg about axis 6 (TORCH22_MOUNT: chosen by "
        "reachability, the first of 0/90/180/270 deg with which TWA and the printed weights "
        "stay within the limits for two turns; 0 and 270 push joint 2 out). Not in the "
        "thesis: the project's demo task, where the spin about e reshapes the whole arm. Start "
        "at the solver's closest-to-mid posture; w = k = 0.01 (eqs 3.32, 4.13)."
    )
    return Scenario(
        name="m710_saddle_weld_torch22",
        robot=base.robot,
        tool=M710_TORCH_FLIP @ transform(rot_z(mount), [0.0, 0.0, 0.0]) @ torch.transform(),
        path=path,
        part_frame=base.part_frame,
        w=base.w,
        k=base.k,
        q0=None,
        turns=base.turns,
        description=description,
    )


def _saddle_start(
    robot_name: str, tool: np.ndarray, path: ToolPath, branch: int | None, spin: float
) -> np.ndarray | None:
    """Start posture on closed-form IK branch ``branch`` at the first path point, the tool
    frame turned by ``spin`` [rad] about ``e`` from the path tangent; ``None`` if no branch.

    Raises:
        InputError: a bad ``branch`` or ``spin``.
        UnreachablePoint: the branch does not reach the first point within the limits.
    """
    if branch is None:
        return None
    from .model.ik import analytic_ik_batch, multi_turn
    from .model.robot import load_robot

    if isinstance(branch, bool) or int(branch) != branch or not 0 <= int(branch) < 8:
        raise InputError(f"start_branch must be an integer 0..7 or None, got {branch!r}")
    spin = float(spin)
    if not math.isfinite(spin):
        raise InputError(f"start_spin must be a finite angle [rad], got {spin!r}")
    robot = load_robot(robot_name, tool=tool)
    pose = np.eye(4)
    pose[:3, :3] = path.rotations()[0] @ rot_z(spin)
    pose[:3, 3] = path.p[0]
    q = analytic_ik_batch(robot, pose)[0, int(branch)]
    copies = multi_turn(robot, q[None, :]) if np.all(np.isfinite(q)) else np.empty((0, 6))
    if len(copies) == 0:
        raise UnreachablePoint(
            0,
            float("nan"),
            f"path point 0 (t=0 s, p={np.round(path.p[0], 6).tolist()} m): start_branch "
            f"{branch} (spin {spin:.4g} rad) does not reach it within the joint limits; "
            "start_branch=None lets the solver pick its own start",
        )
    span = robot.upper - robot.lower
    return copies[int(np.argmin(np.sum(((copies - robot.mid) / span) ** 2, axis=1)))]


def _saddle_description(meta: dict, tool_length: float, tool_offset: float = 0.0) -> str:
    offset = (
        "TCP on axis 6 (tool_offset = 0)"
        if tool_offset == 0.0
        else f"TCP {tool_offset:.4f} m off axis 6 along flange x (tool_offset, not printed)"
    )
    return (
        "Fanuc M-710iC/50 saddle weld, thesis §3.5 (L1633-1700), Tests I-III (§4.3) and IV "
        "(§5.4.2). Two cylinders, radii 400 and 250 mm, axes meeting at P = part-frame origin; "
        "the weld is their intersection (upper branch). Reconstructed orientation (Fig. 3.7 is "
        "not legible in the text): in the part's own axes the 400 mm cylinder lies along x and "
        "the 250 mm branch rises in the x-z plane, axis (cos g, 0, sin g); the part is turned "
        f"by yaw = {meta['yaw_deg']:.2f} deg about its z axis. The unprinted parameters "
        "(TCP offset from axis 6 and torch length, yaw, start phase and direction, start "
        "posture) default to the Test I calibration (SADDLE_FIT, `twa-pin reproduce "
        "calibrate`, docs/reproduce_calibrate.md). Inclination g = "
        f"{meta['inclination_deg']:.3f} deg: the printed length 1829 mm (L1654) is not "
        "reached with perpendicular axes (1618 mm), g = 52.833 deg gives it (computed "
        f"numerically; this path: {meta['length_m'] * 1000:.1f} mm). Part frame eq 3.30 "
        "(1150, 200, -200) mm translation (unless part_frame is given), then the yaw. Tool "
        "axis e = (P - p)/|P - p|; e_t || e6: a straight torch of "
        f"{tool_length:.4f} m (not printed), {offset}. " + _M710_FLIP_NOTE + " Speed: the printed "
        "75 mm/min would make one turn last 24 min, but "
        "the near-singular instants 61 s and 194 s (eq 3.33, L1680; 64/197 s in Test II) are "
        f"one turn apart, so one turn takes about 133 s: {meta['speed_m_per_s'] * 1000:.2f} "
        f"mm/s ({meta['speed_m_per_s'] * 60000:.0f} mm/min), {meta['samples']} segments per "
        f"turn. Start at {meta['phase']:.4f} of the turn from phi = 0 (in part axes the "
        "branch point on the x-z plane at -x), travelling "
        + ("counter-clockwise" if meta["direction"] == 1 else "clockwise")
        + " seen from the branch's end (about +a2). "
        "w = k = 0.01 (eqs 3.32, 4.13); "
        "Test III / IV weights (eqs 4.15-4.16, 5.8-5.9) are in path.meta. Two turns."
    )


# --------------------------------------------------------------------------- ch. 5-6 paths


def _rounded_rectangle(length: float, width: float, fillet: float, spacing: float) -> np.ndarray:
    """Closed rounded rectangle centred at 0 in the x-y plane, counter-clockwise, starting
    in the middle of the −y side; ``ceil(perimeter / spacing)`` equal arc-length steps.

    Returns:
        Positions, shape ``(N, 3)`` [m], the last equal to the first.
    """
    hx, hy, r = 0.5 * length - fillet, 0.5 * width - fillet, fillet
    # pieces: (kind, data, length); lines from a to b, arcs (centre, start angle)
    pieces = [
        ("line", (np.array([0.0, -hy - r]), np.array([hx, -hy - r])), hx),
        ("arc", (np.array([hx, -hy]), -0.5 * math.pi), 0.5 * math.pi * r),
        ("line", (np.array([hx + r, -hy]), np.array([hx + r, hy])), 2 * hy),
        ("arc", (np.array([hx, hy]), 0.0), 0.5 * math.pi * r),
        ("line", (np.array([hx, hy + r]), np.array([-hx, hy + r])), 2 * hx),
        ("arc", (np.array([-hx, hy]), 0.5 * math.pi), 0.5 * math.pi * r),
        ("line", (np.array([-hx - r, hy]), np.array([-hx - r, -hy])), 2 * hy),
        ("arc", (np.array([-hx, -hy]), math.pi), 0.5 * math.pi * r),
        ("line", (np.array([-hx, -hy - r]), np.array([0.0, -hy - r])), hx),
    ]
    ends = np.cumsum([pc[2] for pc in pieces])
    total = float(ends[-1])
    s_all = np.linspace(0.0, total, max(8, int(math.ceil(total / spacing))) + 1)
    out = np.zeros((len(s_all), 3))
    for j, s in enumerate(s_all):
        i = min(int(np.searchsorted(ends, s, side="right")), len(pieces) - 1)
        kind, data, plen = pieces[i]
        f = 0.0 if plen <= 0 else (s - (ends[i] - plen)) / plen
        if kind == "line":
            a, b = data
            out[j, :2] = a + min(max(f, 0.0), 1.0) * (b - a)
        else:
            c, a0 = data
            ang = a0 + 0.5 * math.pi * min(max(f, 0.0), 1.0)
            out[j, :2] = c + r * np.array([math.cos(ang), math.sin(ang)])
    out[-1] = out[0]
    return out


def m710_rectangle_perp(
    length: float = 0.6,
    width: float = 0.4,
    fillet: float = 0.02,
    tool_body: float = 0.15,
    tool_tip: float = 0.1,
    speed: float = 0.02,
    spacing: float = 0.002,
    turns: int = 2,
    part_frame: ArrayLike | None = None,
) -> Scenario:
    """Fanuc M-710iC/50 tracing a rectangle with a tool ``e_t ⊥ e₆`` (§5.4.1, eqs 5.5–5.7).

    The thesis shows only a picture (Fig. 5.3): the rectangle, its size and the tool are
    reconstructed. A right-angle tool: a body ``tool_body`` out of the flange (−flange z), then
    the tip ``tool_tip`` along flange x, tool z = flange x (``A_tool = Rx(π) · [Ry(π/2),
    (tool_tip, 0, tool_body)]``, :data:`M710_TORCH_FLIP`). The rectangle (rounded corners so
    that the baseline's tangent-based ``x_ref`` is continuous) lies in the part x–y plane,
    centred at the part origin, tool axis down (−z of the part frame, into the part).

    Args:
        length: rectangle side along part x [m].
        width: rectangle side along part y [m].
        fillet: corner radius [m] (> 0).
        tool_body: tool length along flange z [m].
        tool_tip: tip length along the tool axis (flange x) [m].
        speed: constant TCP speed [m/s].
        spacing: point spacing [m].
        turns: consecutive turns.
        part_frame: 4×4 part frame in the base frame; default eq 3.30 (the saddle's cell).
    """
    length, width = _positive(length, "length"), _positive(width, "width")
    fillet, speed = _positive(fillet, "fillet"), _positive(speed, "speed")
    spacing = _positive(spacing, "spacing")
    turns = _count(turns, "turns", 1)
    if 2 * fillet >= min(length, width):
        raise InputError(f"fillet {fillet} m is too large for a {length} x {width} m rectangle")
    frame = M710_PART_FRAME if part_frame is None else as_transform(part_frame)
    p = _rounded_rectangle(length, width, fillet, spacing)
    t = _constant_speed_times(p, speed)
    e = np.tile([0.0, 0.0, -1.0], (len(p), 1))
    meta = {
        "scenario": "m710_rectangle_perp",
        "length_m": float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1))),
        "size_m": [length, width],
        "fillet_m": fillet,
        "speed_m_per_s": speed,
        "period_s": float(t[-1]),
        "tool_body_m": _positive(tool_body, "tool_body"),
        "tool_tip_m": _positive(tool_tip, "tool_tip"),
        "thesis_adapted_weights": {
            "w": [0.01, 0.01, 0.01, 0.0807, 0.0167, 0.01],
            "k": [0.01, 0.01, 0.01, 0.073, 0.0128, 0.01],
        },
        "thesis_joint4_range_rad": {"initial": [-1.047, 1.05], "adapted": [-0.2437, 0.2445]},
        "equations": "5.5, 5.6, 5.7",
    }
    path = ToolPath(t, p, e, name="m710_rectangle_perp", meta=meta).transformed(frame)
    tool = M710_TORCH_FLIP @ transform(rot_y(math.pi / 2), [tool_tip, 0.0, tool_body])
    description = (
        "Fanuc M-710iC/50, tool axis perpendicular to joint 6 (e_t ⊥ e6), rectangular part, "
        "thesis §5.4.1 (eqs 5.5-5.7, Figs 5.3-5.5). Not printed, reconstructed: a right-angle "
        f"tool (body {tool_body} m out of the flange along -flange z, then tip {tool_tip} m "
        "along flange x; tool z = flange x). "
        + _M710_FLIP_NOTE
        + f" Part: a {length} x {width} m rectangle with {fillet} m corner fillets in the "
        "part x-y plane centred at the part origin, traced counter-clockwise from the middle "
        "of the -y side, tool axis vertical down into the part; the part frame of eq 3.30 "
        f"(same cell as the saddle weld); constant speed {speed} m/s. w = k = 0.01 (eq 5.5). "
        "The thesis gives joint 4 limits of +-0.78 rad for this example (L2121), not Table "
        "3.5's +-360 deg: joint_limits carries that override. Thesis results (adapted "
        "weights eqs 5.6-5.7, joint-4 ranges) are in path.meta."
    )
    return Scenario(
        name="m710_rectangle_perp",
        robot="fanuc_m710ic50",
        tool=tool,
        path=ToolPath(path.t, path.p, path.e, None, path.name, meta),
        part_frame=frame,
        w=np.full(6, 0.01),
        k=np.full(6, 0.01),
        q0=None,
        turns=turns,
        description=description,
        joint_limits={4: (-0.78, 0.78)},
    )


#: The Table 5.1 milling cell as fitted by ``python -m twa_pin.reproduce.fit_ch3_5_6 ch5``
#: (:func:`twa_pin.reproduce.fit_ch3_5_6.fit_ch5`) on the initial run of §5.4.3 (joints 4
#: and 5 out of their limits, L2206; min ω_mom 0.197): sphere centre [m], radius [m], pole
#: tilt and yaw [rad], semi-angles of the path around the pole [rad].
TILTED_TOOL_FIT = {
    "centre": (1.1, 0.0, 0.0),
    "radius": 0.2,
    "tilt": math.radians(60.0),
    "yaw": 0.0,
    "semi_angles": (0.9, 0.5),
}


def sphere_conic(
    radius: float, semi_angles: tuple[float, float], count: int
) -> tuple[np.ndarray, np.ndarray]:
    """A closed curve on a sphere around its +z pole (sphere centre = origin).

    The outward normal is ``n(φ) = normalise(k + tan α cos φ i + tan β sin φ j)``: the central
    projection onto the sphere of an ellipse on the tangent plane at the pole, so the normal
    swings ±α about y and ±β about x along one turn. Sampled at ``count`` equal arc-length
    steps (last = first).

    Args:
        radius: sphere radius [m].
        semi_angles: ``(α, β)`` [rad], each in (0, π/2).
        count: number of segments.

    Returns:
        ``(p, n)``: points ``(count + 1, 3)`` [m] and outward unit normals ``(count + 1, 3)``.
    """
    ta, tb = (math.tan(a) for a in semi_angles)

    def normal(phi: np.ndarray) -> np.ndarray:
        v = np.column_stack([ta * np.cos(phi), tb * np.sin(phi), np.ones_like(phi)])
        return v / np.linalg.norm(v, axis=1)[:, None]

    n = normal(_uniform_parameter(lambda phi: radius * normal(phi), count))
    n[-1] = n[0]
    return radius * n, n


def m16_tilted_tool(
    centre: ArrayLike = TILTED_TOOL_FIT["centre"],
    radius: float = TILTED_TOOL_FIT["radius"],
    tilt: float = TILTED_TOOL_FIT["tilt"],
    yaw: float = TILTED_TOOL_FIT["yaw"],
    semi_angles: tuple[float, float] = TILTED_TOOL_FIT["semi_angles"],
    speed: float = 0.02,
    spacing: float = 0.002,
    turns: int = 2,
) -> Scenario:
    """Fanuc M-16iB with a tool neither ∥ nor ⊥ ``e₆`` (§5.4.3, Table 5.1, eqs 5.10–5.13).

    The part and path of Figs 5.8–5.9 are not printed. Reconstructed as a milling pass on a
    convex sphere (as the chapter-3 milling of the same robot): a closed curve around the
    part's pole (:func:`sphere_conic`), the tool axis along the inward surface normal, so it
    swings by ±``semi_angles`` along the turn; constant speed. Part frame: origin at the
    sphere centre, z = the pole, turned by ``tilt`` about base y (pole leaning toward the
    robot, −x) then ``yaw`` about base z. The tool is eq 3.26's (β = −0.4398 rad, 25.2° from
    e₆): the M-16iB tool the thesis does print, and neither ∥ nor ⊥ e₆.

    The defaults of ``centre``, ``radius``, ``tilt``, ``yaw`` and ``semi_angles`` are a fit
    (:data:`TILTED_TOOL_FIT`), not thesis data: rerun it with ``python -m
    twa_pin.reproduce.fit_ch3_5_6 ch5``.

    Args:
        centre: sphere centre = part-frame origin, base frame [m].
        radius: sphere radius [m].
        tilt: pole tilt about base y [rad]; positive leans the pole toward the robot (−x).
        yaw: rotation of the tilted pole about base z [rad].
        semi_angles: swing ``(α, β)`` of the tool axis about the pole [rad].
        speed: constant TCP speed [m/s].
        spacing: point spacing [m].
        turns: consecutive turns.
    """
    radius = _positive(radius, "radius")
    speed, spacing = _positive(speed, "speed"), _positive(spacing, "spacing")
    turns = _count(turns, "turns", 1)
    sa = tuple(float(a) for a in semi_angles)
    if len(sa) != 2 or not all(0.0 < a < 0.5 * math.pi for a in sa):
        raise InputError(f"semi_angles must be two angles in (0, pi/2) rad, got {semi_angles!r}")
    centre = np.asarray(centre, dtype=float).reshape(-1)
    if centre.shape != (3,) or not np.all(np.isfinite(centre)):
        raise InputError(f"centre must be 3 finite numbers [m], got {centre.tolist()}")
    tilt, yaw = float(tilt), float(yaw)
    if not (math.isfinite(tilt) and math.isfinite(yaw)):
        raise InputError(f"tilt and yaw must be finite angles [rad], got {tilt!r}, {yaw!r}")
    frame = transform(rot_z(yaw) @ rot_y(-tilt), centre)
    rough, _ = sphere_conic(radius, sa, 64)
    perimeter = float(np.sum(np.linalg.norm(np.diff(rough, axis=0), axis=1)))
    p, n = sphere_conic(radius, sa, max(8, int(math.ceil(perimeter / spacing))))
    perimeter = float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1)))
    t = _constant_speed_times(p, speed)
    e = -n
    meta = {
        "scenario": "m16_tilted_tool",
        "radius_m": radius,
        "semi_angles_rad": list(sa),
        "tilt_rad": tilt,
        "yaw_rad": yaw,
        "centre_m": centre.tolist(),
        "speed_m_per_s": speed,
        "period_s": float(t[-1]),
        "length_m": perimeter,
        "tool_beta_rad": -0.4398,
        "thesis_table_5_1": {
            "min_mom": {"initial": 0.197, "test1": 0.3098, "test2": 0.4075},
            "out_of_limit": {"initial": "4th and 5th", "test1": "none", "test2": "none"},
        },
        "thesis_weights": {
            "test1": {
                "w": [0.01] * 3 + [0.017, 0.0279, 0.01],
                "k": [0.01] * 3 + [0.034, 0.0987, 0.01],
            },
            "test2": {
                "w": [0.01] * 3 + [0.01, 0.0354, 0.0291],
                "k": [0.01] * 3 + [0.01, 0.1167, 0.0213],
            },
        },
        "equations": "3.26, 5.5, 5.10-5.13",
    }
    path = ToolPath(t, p, e, name="m16_tilted_tool", meta=meta).transformed(frame)
    description = (
        "Fanuc M-16iB, tool axis neither parallel nor perpendicular to joint 6, thesis §5.4.3 "
        "(Table 5.1, eqs 5.10-5.13). Not printed, reconstructed: the tool is eq 3.26's "
        "(beta = -0.4398 rad, the only M-16 tool the thesis prints, 25.2 deg from e6); the "
        f"part is a sphere of radius {radius} m centred {centre.tolist()} m, its pole tilted "
        f"{math.degrees(tilt):.1f} deg about base y toward the robot and turned "
        f"{math.degrees(yaw):.1f} deg about base z; the path is a closed curve around the "
        "pole (central projection of an ellipse, sphere_conic) along which the tool axis, "
        f"the inward surface normal, swings +-{math.degrees(sa[0]):.1f} / "
        f"+-{math.degrees(sa[1]):.1f} deg, as in the thesis's milling; constant speed "
        f"{speed} m/s. Cell values fitted (TILTED_TOOL_FIT, python -m "
        "twa_pin.reproduce.fit_ch3_5_6 ch5) so that the initial run breaks the J4 and J5 "
        "limits as L2206 says; the Tests are then predicted, not tuned. w = k = 0.01 (eq "
        "5.5, 'initially set as in eq. 5.5'); Table 5.1 and the tuned weights of Tests 1-2 "
        "are in path.meta for comparison."
    )
    return Scenario(
        name="m16_tilted_tool",
        robot="fanuc_m16ib",
        tool=transform(rot_y(0.4398), [-0.0785, 0.0, 0.154]),
        path=ToolPath(path.t, path.p, path.e, None, path.name, meta),
        part_frame=frame,
        w=np.full(6, 0.01),
        k=np.full(6, 0.01),
        q0=None,
        turns=turns,
        description=description,
    )


#: The 60° tool's cell as fitted by ``python -m twa_pin.reproduce.fit_ch3_5_6 ch6``
#: (:func:`twa_pin.reproduce.fit_ch3_5_6.fit_ch6`) on Test A's and Test B's printed numbers
#: (§6.3): part yaw [rad], start phase [rad of a turn], reverse travel, torch body and tip [m],
#: start posture [rad] (``None``: :func:`twa_pin.twa.posture.initial_posture`).
TOOL60_FIT = {
    "yaw": math.radians(75.0),
    "phase": math.pi,
    "reverse": True,
    "tool_body": 0.2,
    "tool_tip": 0.15,
    "q0": (
        0.5681185399381058,
        0.5731253775210143,
        3.804156937551884,
        -3.0042569250285256,
        1.7218381359194062,
        2.3318425047849685,
    ),
}


def m710_tool60(
    tool_angle: float = math.radians(60.0),
    tool_body: float = TOOL60_FIT["tool_body"],
    tool_tip: float = TOOL60_FIT["tool_tip"],
    base_path: str = "saddle",
    turns: int = 2,
    yaw: float | None = None,
    phase: float | None = None,
    reverse: bool | None = None,
    q0: ArrayLike | None | str = "fit",
    **path_params,
) -> Scenario:
    """Fanuc M-710iC/50 with a tool at 60° to ``e₆`` (§6.3, Tests A–C, Table 6.1).

    §6.3 reuses "the same task of arc-welding path" with a new tool whose axis is 60° from
    e₆ "instead of 0 deg": 0° is the saddle weld of §5.4.2 (the text says §5.4.1, whose tool
    is at 90°), so the default ``base_path`` is the saddle; ``"rectangle"`` takes §5.4.1's.
    Tool (not printed): a bent torch, body ``tool_body`` out of the flange (−flange z, see
    :data:`M710_TORCH_FLIP`), then ``tool_tip`` along the tool axis ``Ry(tool_angle) k`` of
    that flipped frame: ``A_tool = Rx(π) · [Ry(α), body k + tip Ry(α) k]``.

    Args:
        tool_angle: angle between e_t and e₆ [rad] (60°).
        tool_body: straight part of the torch along flange z [m].
        tool_tip: bent part along the tool axis [m].
        base_path: ``"saddle"`` (default) or ``"rectangle"``.
        turns: consecutive turns.
        yaw: saddle only: part yaw about the z axis of eq 3.30's frame [rad]; ``None``: the
            fitted :data:`TOOL60_FIT` value (the saddle weld's own default is not used, so
            this cell does not move when that scenario is recalibrated).
        phase: start point along one turn [rad of the turn] (:func:`restart_closed_path`);
            ``None``: :data:`TOOL60_FIT`'s on the saddle, 0 on the rectangle.
        reverse: travel the path the other way; ``None``: as ``phase``.
        q0: start posture [rad] ``(6,)``; ``"fit"``: :data:`TOOL60_FIT`'s (saddle path with
            the fitted cell only, else ``None``); ``None``: solved by ``initial_posture``.
        **path_params: passed to :func:`m710_saddle_weld` / :func:`m710_rectangle_perp`.

    The defaults of ``yaw``, ``phase``, ``reverse``, ``tool_body``, ``tool_tip`` and ``q0``
    are a fit, not thesis data: rerun it with ``python -m twa_pin.reproduce.fit_ch3_5_6 ch6``.
    """
    tool_angle = float(tool_angle)
    if not math.isfinite(tool_angle) or not 0.0 <= tool_angle <= math.pi:
        raise InputError(f"tool_angle must be in [0, pi] rad, got {tool_angle}")
    body, tip = _positive(tool_body, "tool_body"), _positive(tool_tip, "tool_tip")
    bases = {"saddle": m710_saddle_weld, "rectangle": m710_rectangle_perp}
    if base_path not in bases:
        raise InputError(f"base_path must be 'saddle' or 'rectangle', got {base_path!r}")
    if base_path == "saddle":
        path_params = {"yaw": TOOL60_FIT["yaw"] if yaw is None else yaw, **path_params}
        phase = TOOL60_FIT["phase"] if phase is None else phase
        reverse = TOOL60_FIT["reverse"] if reverse is None else reverse
    elif yaw is not None:
        raise InputError("m710_tool60: yaw applies to base_path='saddle' only")
    phase = 0.0 if phase is None else phase
    reverse = False if reverse is None else reverse
    _check_params(f"m710_tool60 (base_path={base_path!r})", bases[base_path], path_params)
    call_params = path_params
    if base_path == "saddle":
        # the 60 deg tool's cell keeps the saddle's placement from before the Test I fit
        # (SADDLE_FIT belongs to the e_t || e6 torch), at TOOL60_FIT's own yaw, phase and
        # direction; pass yaw= etc. to change it
        call_params = {**SADDLE_UNCALIBRATED, **path_params}
    base = bases[base_path](turns=turns, **call_params)
    one_turn = restart_closed_path(base.path, phase, bool(reverse))
    # the fitted start posture belongs to the fitted cell only (the default one)
    cell = (base_path, path_params, float(phase), bool(reverse), body, tip, tool_angle)
    fitted = ("saddle", {"yaw": TOOL60_FIT["yaw"]}, TOOL60_FIT["phase"], TOOL60_FIT["reverse"],
              TOOL60_FIT["tool_body"], TOOL60_FIT["tool_tip"], math.radians(60.0))  # fmt: skip
    fitted_cell = cell == fitted
    if isinstance(q0, str):
        if q0 != "fit":
            raise InputError(f"q0 must be 6 angles [rad], None or 'fit', got {q0!r}")
        q0 = TOOL60_FIT["q0"] if fitted_cell else None
    q_start = None if q0 is None else np.asarray(q0, dtype=float).reshape(-1)
    if q_start is not None and (q_start.shape != (6,) or not np.all(np.isfinite(q_start))):
        raise InputError(f"q0 must be 6 finite angles [rad], got {q0!r}")
    r = rot_y(tool_angle)
    tool = M710_TORCH_FLIP @ transform(r, np.array([0.0, 0.0, body]) + tip * r[:, 2])
    meta = dict(base.path.meta)
    meta.update(
        scenario="m710_tool60",
        base_path=base_path,
        tool_angle_rad=tool_angle,
        tool_body_m=body,
        tool_tip_m=tip,
        start_phase_rad=float(phase),
        reverse=bool(reverse),
        thesis_tests={
            "A": "initial weights eq 5.5: J5 max 134 deg, J6 max 417 deg (limits 120, 360)",
            "B": "c_joint = c_sing = 0: J5 97 deg, J6 130 deg; J4/J6 speeds 102/74 deg/s near 84 s",
            "C": "c_sing = -0.5 on 54-114 s: J4/J6 speeds 27/13 deg/s",
        },
    )
    description = (
        "Fanuc M-710iC/50 with a welding tool whose axis is 60 deg from joint 6, thesis §6.3 "
        "(Tests A-C, Table 6.1, whose numbers are not printed). The path is 'the same task of "
        f"arc-welding path' (L2452); base_path = {base_path!r}: the saddle weld by default, "
        "because the tool replaces one at '0 deg' (e_t || e6, §5.4.2), although the text "
        "cites §5.4.1. Not printed, reconstructed: a bent torch, body "
        f"{body} m out of the flange (-flange z) then {tip} m along the tool axis "
        f"Ry({math.degrees(tool_angle):.0f} deg) k of the flipped frame: A_tool = Rx(pi) "
        "[Ry(a), body k + tip Ry(a) k], because Table 3.5's flange z points into the wrist. "
        "Initial weights w = k = 0.01 (eq 5.5). "
        f"Start {math.degrees(float(phase)):.0f} deg of a turn along the path, "
        f"{'reversed' if reverse else 'forward'} travel"
        + (f", part yaw {math.degrees(path_params['yaw']):.0f} deg" if "yaw" in path_params else "")
        + (
            "; this cell (yaw, start, direction, torch, start posture) is TOOL60_FIT, fitted "
            "on Test A and Test B's printed numbers by python -m twa_pin.reproduce.fit_ch3_5_6 "
            "ch6; Test C is predicted. "
            if fitted_cell
            else ". "
        )
        + "Test A's J5 limit is quoted as 120 "
        "deg, Table 3.5 says 125 deg. Base path: " + base.description
    )
    return Scenario(
        name="m710_tool60",
        robot="fanuc_m710ic50",
        tool=tool,
        path=ToolPath(one_turn.t, one_turn.p, one_turn.e, None, "m710_tool60", meta),
        part_frame=base.part_frame,
        w=np.full(6, 0.01),
        k=np.full(6, 0.01),
        q0=q_start,
        turns=turns,
        description=description,
        joint_limits=base.joint_limits,
    )


# --------------------------------------------------------------------------- registry

SCENARIOS: dict[str, Callable[..., Scenario]] = {
    "puma_circle": puma_circle,
    "m16_sphere_milling": m16_sphere_milling,
    "m710_saddle_weld": m710_saddle_weld,
    "m710_saddle_weld_torch22": m710_saddle_weld_torch22,
    "m710_rectangle_perp": m710_rectangle_perp,
    "m16_tilted_tool": m16_tilted_tool,
    "m710_tool60": m710_tool60,
}


def get_scenario(name: str, **params) -> Scenario:
    """Build a registered scenario by name.

    Args:
        name: a key of :data:`SCENARIOS`.
        **params: keyword arguments of that generator.

    Raises:
        InputError: unknown name (the message lists the known ones) or unknown parameter.

    Example:
        >>> sc = get_scenario("m710_saddle_weld")
        >>> sc.robot, sc.turns
        ('fanuc_m710ic50', 2)
    """
    try:
        factory = SCENARIOS[name]
    except (KeyError, TypeError):
        raise InputError(
            f"unknown scenario {name!r}; known scenarios: {', '.join(sorted(SCENARIOS))}"
        ) from None
    _check_params(name, factory, params)
    return factory(**params)


def _check_params(name: str, factory: Callable[..., Scenario], params: dict) -> None:
    """Raise InputError naming the accepted parameters when ``params`` do not fit."""
    sig = inspect.signature(factory)
    try:
        sig.bind(**params)
    except TypeError:
        accepted = [n for n, p in sig.parameters.items() if p.kind != p.VAR_KEYWORD]
        raise InputError(
            f"scenario {name!r}: bad parameters {sorted(params)}; accepted: {', '.join(accepted)}"
        ) from None


def scenario_task(
    name: str, *, stride: int = 1, turns: int | None = None, **overrides
) -> tuple[AdaptTask, Scenario]:
    """An :class:`AdaptTask` for a registered scenario (read at run time), with the
    scenario's joint-limit overrides applied; returns ``(task, scenario)``.

    Args:
        name: scenario name (:func:`get_scenario`).
        stride: keep every ``stride``-th path point (:func:`subsample`).
        turns: turns of the path; ``None``: the scenario's.
        **overrides: :class:`twa_pin.twa.follow.Settings` fields.
    """
    from .adapt.task import AdaptTask, subsample

    sc = get_scenario(name)
    robot = sc.make_robot()
    path = subsample(sc.path, stride, sc.turns if turns is None else turns)
    w0 = 0.01 if sc.w is None else sc.w
    k0 = 0.01 if sc.k is None else sc.k
    return AdaptTask(robot, path, sc.q0, w0, k0, overrides), sc


# --------------------------------------------------------------------------- workcells (#16)
#
# One function per scenario builds its cell from the scenario's own data (part frame, path
# meta, tool), so a recalibrated parameter moves the cell with it. Not in the thesis, so
# reconstructed: part lengths, plate sizes, stands, the floor height and the tool radius.

#: Radius of every scenario tool's body [m] (a 20 mm torch nozzle / end mill; not printed).
SCENARIO_TOOL_RADIUS = 0.01
#: Height of the floor's top face in the base frame when the part does not rest lower [m].
SCENARIO_FLOOR_Z = -0.5


def _obj(name: str, shape: str, pose: np.ndarray, frame: str = "base", **dims) -> dict:
    return {"name": name, "shape": shape, "pose": np.asarray(pose).tolist(), "frame": frame, **dims}


def _floor(top_z: float, centre_xy=(0.0, 0.0)) -> dict:
    """A 4 x 4 x 0.05 m floor slab whose top face is at ``top_z`` [m] (base frame)."""
    return _obj(
        "floor",
        "box",
        transform(None, [centre_xy[0], centre_xy[1], top_z - 0.025]),
        size=[4.0, 4.0, 0.05],
        workpiece=False,
    )


#: Contact length of the weld torches [m]: the wire stick-out of a fillet weld. With the
#: default 10 mm, the 10 mm-radius nozzle held at 45° into a 90° corner would touch both walls
#: (it clears them 14 mm from the tip); a torch's stick-out is 15-20 mm.
WELD_CONTACT_LENGTH = 0.02


def _scene(sc: Scenario, objects: list[dict], tip: float | None = None, contact=None):
    from .workcell.scene import DEFAULT_TOOL_TIP, scene_from_dict

    tool = {"radius": SCENARIO_TOOL_RADIUS, "tip": DEFAULT_TOOL_TIP if tip is None else tip}
    data = {"objects": objects, "tool": tool}
    if contact is not None:
        data["contact_length"] = contact
    return scene_from_dict(data, source=f"scenario {sc.name}", base_dir=None)


def _puma_cell(sc: Scenario):
    """The pipe-to-bride weld of eq 3.15: a vertical pipe (radius = the weld circle's 0.1 m,
    0.3 m tall) standing on a flange plate (bride, radius 0.25 m, 20 mm thick) whose top face is
    the weld plane z = −0.59 m; both workpieces; the floor under the plate."""
    r = float(sc.path.meta.get("radius_m", 0.1))
    c = sc.path.p.mean(axis=0)
    z = float(sc.path.p[:, 2].mean())
    objects = [
        _obj("pipe", "cylinder", transform(None, [c[0], c[1], z + 0.15]), radius=r, length=0.3),
        _obj(
            "bride", "cylinder", transform(None, [c[0], c[1], z - 0.01]), radius=0.25, length=0.02
        ),
        _floor(min(z - 0.02, SCENARIO_FLOOR_Z)),
    ]
    for o in objects[:2]:
        o["workpiece"] = True
    return _scene(sc, objects, contact=WELD_CONTACT_LENGTH)


def _sphere_cell(sc: Scenario):
    """The milled sphere (centre and radius of the path's meta), on a 0.05 m post down to the
    floor."""
    centre = np.asarray(sc.path.meta["centre_m"], dtype=float)
    radius = float(sc.path.meta["radius_m"])
    floor = min(centre[2] - radius, SCENARIO_FLOOR_Z)
    post = max(centre[2] - radius - floor, 1e-3)
    objects = [
        _obj("sphere", "sphere", transform(None, centre), radius=radius, workpiece=True),
        _obj(
            "stand",
            "cylinder",
            transform(None, [centre[0], centre[1], floor + 0.5 * post]),
            radius=0.05,
            length=post,
        ),
        _floor(floor, centre[:2] / 2),
    ]
    return _scene(sc, objects)


def _saddle_objects(sc: Scenario) -> list[dict]:
    """The two pipes of the saddle weld in the part frame (eq 3.30 turned by the yaw): the
    400 mm main pipe along part x (1.4 m long, centred on P) and the 250 mm branch along
    ``a₂`` (0.8 m from P); the floor under the main pipe."""
    meta = sc.path.meta
    gamma = float(meta["inclination_rad"])
    r_main, r_branch = float(meta.get("r_main_m", 0.4)), float(meta.get("r_branch_m", 0.25))
    a2 = np.array([math.cos(gamma), 0.0, math.sin(gamma)])
    bottom = float((sc.part_frame @ np.array([0.0, 0.0, -r_main, 1.0]))[2])
    return [
        _obj(
            "main_pipe",
            "cylinder",
            transform(rot_y(math.pi / 2), [0.0, 0.0, 0.0]),
            "part",
            radius=r_main,
            length=1.4,
        ),
        _obj(
            "branch_pipe",
            "cylinder",
            transform(rot_y(math.pi / 2 - gamma), 0.4 * a2),
            "part",
            radius=r_branch,
            length=0.8,
        ),
        _floor(min(bottom, SCENARIO_FLOOR_Z), sc.part_frame[:2, 3] / 2),
    ]


def _plate_objects(sc: Scenario, size_xy) -> list[dict]:
    """A 20 mm plate under the path (top face = the part x-y plane), 0.1 m wider than the path
    on every side, and the floor."""
    size = [float(size_xy[0]) + 0.2, float(size_xy[1]) + 0.2, 0.02]
    corners = (
        sc.part_frame
        @ np.array(
            [[sx * size[0] / 2, sy * size[1] / 2, -0.02, 1.0] for sx in (-1, 1) for sy in (-1, 1)]
        ).T
    )
    return [
        _obj("plate", "box", transform(None, [0.0, 0.0, -0.01]), "part", size=size),
        _floor(min(float(corners[2].min()), SCENARIO_FLOOR_Z), sc.part_frame[:2, 3] / 2),
    ]


def _saddle_cell(sc: Scenario):
    return _scene(sc, _saddle_objects(sc), contact=WELD_CONTACT_LENGTH)


def _rectangle_cell(sc: Scenario):
    return _scene(sc, _plate_objects(sc, sc.path.meta["size_m"]), sc.path.meta.get("tool_tip_m"))


def _tilted_cell(sc: Scenario):
    """Table 5.1's part: the milled sphere of the fitted pass (:data:`TILTED_TOOL_FIT`) on its
    post, or the planar ellipse's plate (``semi_axes_m``) of the older reconstruction."""
    if "semi_axes_m" in sc.path.meta:
        ax, ay = sc.path.meta["semi_axes_m"]
        return _scene(sc, _plate_objects(sc, (2 * ax, 2 * ay)))
    return _sphere_cell(sc)


def _tool60_cell(sc: Scenario):
    meta = sc.path.meta
    if meta.get("base_path") == "rectangle":
        objects = _plate_objects(sc, meta["size_m"])
    else:
        objects = _saddle_objects(sc)
    return _scene(sc, objects, meta.get("tool_tip_m"), contact=WELD_CONTACT_LENGTH)


_CELLS = {
    "puma_circle": _puma_cell,
    "m16_sphere_milling": _sphere_cell,
    "m710_saddle_weld": _saddle_cell,
    "m710_saddle_weld_torch22": _saddle_cell,
    "m710_rectangle_perp": _rectangle_cell,
    "m16_tilted_tool": _tilted_cell,
    "m710_tool60": _tool60_cell,
}


def scenario_scene(sc: Scenario):
    """The workcell of a built-in scenario (:attr:`Scenario.scene`); a scenario without a
    registered cell gets the tool alone.

    Returns:
        A :class:`twa_pin.workcell.scene.Scene`; ``frame: part`` objects are placed with
        ``sc.part_frame``.
    """
    build = _CELLS.get(sc.name)
    return build(sc) if build is not None else _scene(sc, [])
