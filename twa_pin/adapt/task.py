"""The task an adaptation works on: robot, tool path, start posture and solver settings.

Both adaptations (chapters 5 and 6) run TWA many times on the same task with different
weights. :class:`AdaptTask` fixes everything else once — in particular the start posture,
solved once by :func:`twa_pin.twa.posture.initial_posture`, so that two trials differ only by
their weights and their scores can be compared.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InputError
from ..model.robot import Robot
from ..paths.toolpath import ToolPath
from ..twa.follow import follow_path
from ..twa.result import Result
from ..twa.secondary import as_weights
from ..twa.settings import Settings

__all__ = ["AdaptTask", "robot_with_limits", "subsample"]


def subsample(path: ToolPath, stride: int = 1, turns: int = 1) -> ToolPath:
    """Every ``stride``-th point of ``path`` (the last point always kept), run ``turns`` times.

    Used to keep tests and searches short: the search runs on a coarse copy of the path and
    the reproduction evaluates the adapted weights on the full one. ``meta["stride"]`` records
    the stride (composed over repeated subsampling): :meth:`AdaptTask.run` scales the weights
    by it so that their gain per metre of path is the full path's.
    """
    if int(stride) != stride or stride < 1:
        raise InputError(f"stride must be an integer >= 1, got {stride!r}")
    idx = np.arange(0, len(path), int(stride))
    if idx[-1] != len(path) - 1:
        idx = np.append(idx, len(path) - 1)
    x_ref = None if path.x_ref is None else path.x_ref[idx]
    meta = {**path.meta, "stride": int(path.meta.get("stride", 1)) * int(stride)}
    short = ToolPath(path.t[idx], path.p[idx], path.e[idx], x_ref, path.name, meta)
    return short.repeated(turns) if turns > 1 else short


def robot_with_limits(robot: Robot, limits: dict[int, tuple[float, float]] | None) -> Robot:
    """:meth:`twa_pin.model.robot.Robot.with_limits` (kept under this name for the adapt API)."""
    return robot.with_limits(limits)


@dataclass
class AdaptTask:
    """What stays fixed while the weights are adapted.

    Attributes:
        robot: the robot with its tool.
        path: the tool path (base frame).
        q0: start posture ``(n,)`` [rad]; ``None`` is solved once in :meth:`ready`.
        w0: initial joint-limit weights ``(n,)`` (eq. 5.5: 0.01).
        k0: initial singularity weights ``(n,)`` (eq. 5.5: 0.01).
        overrides: other :class:`twa_pin.twa.follow.Settings` fields (``omega_o``, ``max_iter`` …).
    """

    robot: Robot
    path: ToolPath
    q0: np.ndarray | None = None
    w0: ArrayLike | float = 0.01
    k0: ArrayLike | float = 0.01
    overrides: dict = field(default_factory=dict)

    def __post_init__(self):
        self.w0 = as_weights(self.w0, self.robot.n, "w0")
        self.k0 = as_weights(self.k0, self.robot.n, "k0")
        self.overrides = {
            k: v for k, v in dict(self.overrides).items() if k not in ("w", "k", "method")
        }

    def ready(self) -> AdaptTask:
        """Solve the start posture once (if not given); returns ``self``."""
        if self.q0 is None:
            from ..twa.posture import initial_posture

            s = Settings().with_overrides(**{**self.overrides, "w": self.w0})
            self.q0 = initial_posture(self.robot, self.path, s)
        else:
            self.q0 = self.robot.check_q(self.q0, "q0")
        return self

    def run(self, w: ArrayLike, k: ArrayLike, **extra) -> Result:
        """TWA along the path with these weights (``(n,)`` or ``(N, n)`` profiles).

        On a subsampled path (``path.meta["stride"]`` = s > 1) with the secondary term once per
        point (``redundant_step="first"``), the run applies ``s·w`` and ``s·k``: one point of
        the subsample stands for s of the full path, so the weights keep the full path's gain
        per metre and the adapted ones transfer to it (the result records what was applied).

        Raises:
            UnreachablePoint: as :func:`twa_pin.twa.follow.follow_path`.
        """
        self.ready()
        opts = {**self.overrides, **extra}
        scale = self.weight_scale(opts)
        if scale != 1.0:
            w, k = scale * np.asarray(w, dtype=float), scale * np.asarray(k, dtype=float)
        return follow_path(self.robot, self.path, self.q0, method="twa", w=w, k=k, **opts)

    def weight_scale(self, overrides: dict | None = None) -> float:
        """The factor :meth:`run` applies to the weights: 1 but on a subsample with the
        first-iteration rule, and 1 with a ``weights_fn`` (chapter 6's per-point weights are
        the function's, applied as it returns them)."""
        opts = self.overrides if overrides is None else overrides
        if opts.get("weights_fn") is not None:
            return 1.0
        names = {f.name for f in fields(Settings)}
        rule = (
            Settings()
            .with_overrides(**{k: v for k, v in opts.items() if k in names})
            .redundant_step
        )
        return float(self.path.meta.get("stride", 1)) if rule == "first" else 1.0
