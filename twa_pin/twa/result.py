"""The result of following a tool path: joint trajectory, errors, indices, and its metrics.

A :class:`Result` is what every planner returns (TWA and its baselines, the global planner),
what the plots and the meshcat replay read, and what ``metrics.json`` summarises.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ..display import HTMLOutput, fmt, html_table, text_headline, viewer
from ..paths.toolpath import ToolPath

if TYPE_CHECKING:
    from ..model.robot import Robot

SUB_DISPLACEMENTS = ("task", "joint_limits", "singularity")


@dataclass
class Result:
    """A solved joint trajectory along a tool path (``N`` points, ``n`` joints).

    Attributes:
        robot: robot name.
        method: solver name (``twa``, ``rmrc``, ``augmented``, ``gpm``, ``global`` …).
        path: the tool path that was followed (base frame).
        t: time stamps, shape ``(N,)`` [s].
        q: joint positions, shape ``(N, n)`` [rad] / [m].
        qd: joint velocities by finite differences of ``q`` over ``t``, shape ``(N, n)``.
        iterations: iterations of Algorithm 3.1 spent on each point, shape ``(N,)``.
        pos_error: position error ‖p_d − p‖ per point, eq. (3.19), shape ``(N,)`` [m].
        tilt_error: angle between the desired and reached tool axes, shape ``(N,)`` [rad]
            (the task's orientation error, SPEC §2).
        orient_error: ``e_o`` of eq. (3.22): the full orientation error ``vect(QᵀQ_d)``
            projected normal to ``e``, shape ``(N,)`` [rad]; equals the tilt for small errors.
        mom: ω_mom per point, eq. (4.4), shape ``(N,)``.
        cond: ω_cond per point, eq. (4.5), shape ``(N,)``.
        ps: ω_ps per point, eq. (4.6), shape ``(N,)``.
        sub_norms: norms of the three sub-displacements of eq. (4.10) summed over the
            iterations of each point, shape ``(N, 3)`` [rad]: task, joint-limit, singularity.
        tcp: reached TCP positions, shape ``(N, 3)`` [m].
        axis: reached tool axes, shape ``(N, 3)``.
        lower: joint lower limits, shape ``(n,)``.
        upper: joint upper limits, shape ``(n,)``.
        wall_time: time spent solving [s].
        damped: per point, whether a damped (singular) step was taken, shape ``(N,)``.
        singular_active: per point, whether the singularity term was active, shape ``(N,)``.
        weights: per point joint-limit weights w, shape ``(N, n)`` (constant unless adapted).
        kweights: per point singularity weights k, shape ``(N, n)``.
        params: solver settings (for reports).
        events: notes on what happened (damped steps, stops), one string each.
        complete: ``False`` when the solver stopped before the end (see ``events``).
        robot_ref: the :class:`~twa_pin.model.robot.Robot` the result was solved for, kept by
            the planners so that :meth:`show` can replay it; ``None`` when unknown (a result
            built by hand). Not part of equality, ``repr`` or ``metrics``.
    """

    robot: str
    method: str
    path: ToolPath
    t: np.ndarray
    q: np.ndarray
    iterations: np.ndarray
    pos_error: np.ndarray
    tilt_error: np.ndarray
    orient_error: np.ndarray
    mom: np.ndarray
    cond: np.ndarray
    ps: np.ndarray
    sub_norms: np.ndarray
    tcp: np.ndarray
    axis: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    wall_time: float = 0.0
    damped: np.ndarray | None = None
    singular_active: np.ndarray | None = None
    weights: np.ndarray | None = None
    kweights: np.ndarray | None = None
    params: dict = field(default_factory=dict)
    events: list[str] = field(default_factory=list)
    complete: bool = True
    robot_ref: Robot | None = field(default=None, repr=False, compare=False)

    def __len__(self) -> int:
        return int(self.q.shape[0])

    @property
    def qd(self) -> np.ndarray:
        """Joint velocities, shape ``(N, n)`` [rad/s], by ``np.gradient`` over ``t``."""
        if len(self) < 2:
            return np.zeros_like(self.q)
        return np.gradient(self.q, self.t, axis=0)

    def qd_blocks(self, rows: int = 8_192):
        """:attr:`qd` in consecutive blocks of at most ``rows`` points: ``(start, (m, n))``
        pairs, each block a new array equal to ``self.qd[start:start + m]`` (the same
        ``np.gradient`` formula on the block and its two neighbours), so a long trajectory's
        speeds are reduced without one ``(N, n)`` array [rad/s]."""
        n_points = len(self)
        if n_points < 2:
            yield 0, np.zeros_like(self.q)
            return
        for start in range(0, n_points, rows):
            stop = min(start + rows, n_points)
            lo, hi = max(start - 1, 0), min(stop + 1, n_points)  # hi - lo >= 2
            grad = np.gradient(self.q[lo:hi], self.t[lo:hi], axis=0)
            yield start, grad[start - lo : start - lo + (stop - start)]

    def distance_to_limits(self) -> np.ndarray:
        """Signed distance of each joint to its nearer limit, shape ``(N, n)`` (> 0 inside)."""
        return np.minimum(self.q - self.lower, self.upper - self.q)

    def within_limits(self, tol: float = 1e-9) -> bool:
        """Whether every point of the trajectory respects every joint limit."""
        # distance_to_limits() >= -tol, one side at a time (no three (N, n) temporaries)
        return bool(np.all(self.q - self.lower >= -tol) and np.all(self.upper - self.q >= -tol))

    def metrics(self, speed_limit: np.ndarray | float | None = None) -> dict:
        """The summary written to ``metrics.json`` (JSON-ready, SI units).

        Args:
            speed_limit: joint-speed bound(s) [rad/s]; when given, ``within_speed_limits``
                is reported.
        """
        # speeds and limit distances block by block: no (N, n) temporary for a long path
        speed_max = np.zeros(self.q.shape[1])
        dist_min = math.inf
        within_speed = True
        bound = None
        if speed_limit is not None:
            bound = np.broadcast_to(np.asarray(speed_limit, dtype=float), (self.q.shape[1],))
        for start, qd in self.qd_blocks():
            np.abs(qd, out=qd)
            np.maximum(speed_max, qd.max(axis=0), out=speed_max)
            if bound is not None:
                within_speed = within_speed and bool(np.all(qd <= bound[None, :] + 1e-12))
            q = self.q[start : start + len(qd)]
            dist_min = min(dist_min, float(np.min(q - self.lower)), float(np.min(self.upper - q)))
        out = {
            "robot": self.robot,
            "method": self.method,
            "points": len(self),
            "complete": bool(self.complete),
            "within_limits": self.within_limits(),
            "joint_min": _list(self.q.min(axis=0)),
            "joint_max": _list(self.q.max(axis=0)),
            "joint_range": _list(self.q.max(axis=0) - self.q.min(axis=0)),
            "min_distance_to_limits": _num(dist_min),
            "min_omega_mom": _num(np.min(self.mom)),
            "max_omega_cond": _num(np.max(self.cond)),
            "max_omega_ps": _num(np.max(self.ps)),
            "max_joint_speed": _num(speed_max.max()),
            "max_joint_speed_per_joint": _list(speed_max),
            "mean_position_error": _num(np.mean(self.pos_error)),
            "max_position_error": _num(np.max(self.pos_error)),
            "mean_tilt_error": _num(np.mean(self.tilt_error)),
            "max_tilt_error": _num(np.max(self.tilt_error)),
            "mean_orientation_error_eq_3_22": _num(np.mean(self.orient_error)),
            "iterations": int(np.sum(self.iterations)),
            "max_iterations_per_point": int(np.max(self.iterations)),
            "damped_steps": int(np.sum(self.damped)) if self.damped is not None else 0,
            "wall_time": float(self.wall_time),
            "events": list(self.events),
        }
        if bound is not None:
            out["speed_limit"] = _list(bound)
            out["within_speed_limits"] = within_speed
        return out

    def truncated(self, stop: int) -> Result:
        """The first ``stop`` points of this result (marked incomplete)."""
        sl = slice(0, stop)

        def cut(a):
            return None if a is None else a[sl]

        return Result(
            robot=self.robot,
            method=self.method,
            path=self.path,
            t=self.t[sl],
            q=self.q[sl],
            iterations=self.iterations[sl],
            pos_error=self.pos_error[sl],
            tilt_error=self.tilt_error[sl],
            orient_error=self.orient_error[sl],
            mom=self.mom[sl],
            cond=self.cond[sl],
            ps=self.ps[sl],
            sub_norms=self.sub_norms[sl],
            tcp=self.tcp[sl],
            axis=self.axis[sl],
            lower=self.lower,
            upper=self.upper,
            wall_time=self.wall_time,
            damped=cut(self.damped),
            singular_active=cut(self.singular_active),
            weights=cut(self.weights),
            kweights=cut(self.kweights),
            params=dict(self.params),
            events=list(self.events),
            complete=False,
            robot_ref=self.robot_ref,
        )

    # ----------------------------------------------------------------------- display

    def headline(self) -> list[tuple[str, str]]:
        """The numbers a reader looks at first, as ``(label with unit, text)`` pairs.

        Robot, method, path, points, whether within the joint limits, the smallest distance
        to a limit, the ω indices (eqs 4.4–4.6), the largest joint speed, the largest position
        and tilt errors, the wall time. Shared by ``repr`` and ``_repr_html_``.
        """
        rows = [
            ("robot", self.robot),
            ("method", self.method),
            ("path", self.path.name),
            ("points", f"{len(self)}" + ("" if self.complete else " (incomplete)")),
        ]
        if len(self) == 0:
            return rows
        m = self.metrics()
        rows += [
            ("within limits", fmt(m["within_limits"])),
            ("min distance to limits [rad]", fmt(m["min_distance_to_limits"])),
            ("min ω_mom", fmt(m["min_omega_mom"])),
            ("max ω_cond", fmt(m["max_omega_cond"])),
            ("max ω_ps", fmt(m["max_omega_ps"])),
            ("max joint speed [rad/s]", fmt(m["max_joint_speed"])),
            ("max position error [m]", fmt(m["max_position_error"])),
            ("max tilt error [rad]", fmt(m["max_tilt_error"])),
            ("wall time [s]", fmt(m["wall_time"], 3)),
        ]
        return rows

    def __repr__(self) -> str:
        rows = self.headline()
        title = " · ".join(v for _, v in rows[:3])
        return text_headline("Result", title, rows[3:])

    def _repr_html_(self) -> str:
        rows = self.headline()
        out = html_table(rows, caption="twa_pin Result")
        if self.events:
            out += html_table([[e] for e in self.events], header=["events"])
        return out

    def show(
        self,
        robot: Robot | None = None,
        *,
        width: int | str = "100%",
        height: int = 420,
        max_frames: int = 300,
        **options,
    ) -> HTMLOutput:
        """The replay of this trajectory as a notebook cell output (works offline).

        An ``<iframe srcdoc=…>`` holding the self-contained meshcat page of
        :func:`twa_pin.viz.meshcat.export_html` (meshcat's script inlined, animation controls
        under "Animations"). The live viewer stays :func:`twa_pin.viz.meshcat.replay`.

        Args:
            robot: the robot the result was solved for; default :attr:`robot_ref`.
            width: iframe width, CSS (``"100%"``) or pixels.
            height: iframe height [px].
            max_frames: keyframe cap (long trajectories are subsampled evenly).
            **options: more options of :func:`twa_pin.viz.meshcat.show_results`
                (``fps``, ``speed``, ``play``, ``margin``, ``omega_o`` …).

        Raises:
            InputError: no robot given and none kept.
        """
        return viewer("replay")(
            [self],
            robots=None if robot is None else [robot],
            width=width,
            height=height,
            max_frames=max_frames,
            **options,
        )


def results_table(results: Sequence[Result], labels: Sequence[str] | None = None) -> HTMLOutput:
    """The headlines of several results side by side: one column per result.

    Args:
        results: the results to compare (e.g. ``rmrc`` and ``twa`` on the same path).
        labels: column titles; default each result's ``method``.
    """
    items = list(results)
    names = [r.method for r in items] if labels is None else [str(x) for x in labels]
    heads = [r.headline() for r in items]
    keys = [k for k, _ in max(heads, key=len)] if heads else []
    rows = [[k] + [dict(h).get(k, "—") for h in heads] for k in keys]
    text = "\n".join(repr(r) for r in items)
    return HTMLOutput(html_table(rows, header=["", *names]), text)


def _num(x) -> float | None:
    """A JSON-safe float: ``inf``/``nan`` become ``None`` (JSON has neither)."""
    x = float(x)
    return x if math.isfinite(x) else None


def _list(a) -> list:
    return [_num(v) for v in np.asarray(a).reshape(-1)]
