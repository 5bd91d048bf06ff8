"""``twa-pin map``: the redundancy map of a tool path (:mod:`twa_pin.planning.redundancy_map`).

Takes the ``solve`` options (robot, tool, ``--path FILE`` or ``--scenario NAME`` — one turn of
a scenario — weights, ``--q0``) and writes into ``--out``:

* ``redundancy_map_<field>.png`` — the field (``feasible``, ``limit_distance`` [rad] or
  ``ps``) over path index × ψ [deg], with the ψ followed by the TWA trajectory
  (``--with-twa``) and by the global plan (``--with-global``) drawn on it;
* ``redundancy_map.npz`` — the arrays: ``psi`` ``(S,)`` [rad], ``feasible``, ``limit_distance``
  [rad], ``ps`` ``(N, S)`` (NaN where infeasible), ``t`` ``(N,)`` [s], and ``twa_psi`` /
  ``global_psi`` ``(N,)`` [rad] when drawn;
* ``map.json`` — a summary (sizes, share of feasible cells, the trajectories' metrics).

Example::

    twa-pin map --scenario m710_saddle_weld --psi-step 10 --field limit_distance \\
        --out map_saddle --with-twa --with-global
"""

from __future__ import annotations

import io
import math
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import InputError, UnreachablePoint

if TYPE_CHECKING:
    import numpy as np

NPZ_FILE = "redundancy_map.npz"
#: Largest map computed (path points x psi samples): 20 million cells, a few GB at most.
MAX_CELLS = 20_000_000
SUMMARY_FILE = "map.json"


def register(subparsers) -> None:
    """Add the ``map`` subcommand (picked up by :func:`twa_pin.cli.build_parser`)."""
    from ..planning.choices import MAP_FIELDS as FIELDS
    from .common import add_progress_options, add_solve_options

    p = subparsers.add_parser("map", help="redundancy map over path index x spin psi")
    add_solve_options(p)
    add_progress_options(p)
    p.add_argument("--psi-step", type=float, default=5.0, help="psi sampling step [deg] [5]")
    p.add_argument("--field", choices=FIELDS, default="limit_distance",
                   help="field drawn [limit_distance]")  # fmt: skip
    p.add_argument("--with-twa", action="store_true", help="draw the TWA trajectory's psi")
    p.add_argument("--with-global", action="store_true", help="draw the global plan's psi")
    p.add_argument("--stride", type=int, default=1, help="use every N-th path point [1]")
    p.set_defaults(func=cmd_map)


def _npz_bytes(arrays: dict[str, np.ndarray]) -> bytes:
    import numpy as np

    buf = io.BytesIO()
    np.savez(buf, **arrays)
    return buf.getvalue()


def cmd_map(args) -> int:
    """Compute the map, draw it with the requested trajectories, write the files."""
    from ..adapt.task import subsample
    from ..rundir import RunDir
    from .common import Phases, say, say_read_summary, solve_inputs

    if not (math.isfinite(args.psi_step) and 0 < args.psi_step <= 360):
        raise InputError(f"--psi-step: {args.psi_step!r} must be in (0, 360] deg")
    if args.stride < 1:
        raise InputError(f"--stride: {args.stride!r} must be an integer >= 1")
    phases = Phases(getattr(args, "verbose", False))
    with phases("inputs (scenario/path, robot)"):
        robot, path, q0, overrides = solve_inputs(args)
        path = subsample(path, args.stride)
    say_read_summary(path)
    cells = len(path) * math.ceil(360.0 / args.psi_step)
    if cells > MAX_CELLS:
        raise InputError(
            f"--psi-step: {args.psi_step!r} deg gives {len(path)} points x "
            f"{math.ceil(360.0 / args.psi_step)} samples = {cells} cells, more than {MAX_CELLS}: "
            "use a larger --psi-step or --stride"
        )
    with RunDir(args.out, args.force, "map") as run:
        files = _map(args, robot, path, q0, overrides, run, phases)
    say(files.pop(0))
    for f in files:
        say(f"wrote {f}")
    phases.summary()
    return 0


def _map(args, robot, path, q0, overrides, run, phases) -> list:
    """The map's computation and files into ``run``'s staging folder; returns the summary
    line then the files written."""
    import numpy as np

    from ..files import atomic_write_bytes
    from ..planning.planner import plan_global
    from ..planning.redundancy_map import redundancy_map, trajectory_psi
    from ..rundir import held_signals
    from ..twa.follow import follow_path
    from ..twa.output import write_json
    from ..viz.plots import plot_redundancy_map, save_figure
    from .common import progress_bar, say

    out = run.path
    step = math.radians(args.psi_step)
    stages = 2 + bool(args.with_twa) + bool(args.with_global)
    bar = progress_bar(args, stages, "twa-pin map", unit="stage")
    bar.set_postfix_str("redundancy map (IK of every point × psi)")
    with phases("redundancy map (IK of every point x psi)"):
        rmap = redundancy_map(robot, path, psi_step=step)
    bar.update()
    arrays = {
        "psi": rmap.psi,
        "feasible": rmap.feasible,
        "limit_distance": rmap.limit_distance,
        "ps": rmap.ps,
        "mom": rmap.mom,
        "t": path.t,
    }
    summary = {
        "robot": robot.name,
        "points": len(path),
        "psi_samples": int(len(rmap.psi)),
        "psi_step_deg": args.psi_step,
        "field": args.field,
        "feasible_share": float(np.mean(rmap.feasible)),
        "points_without_feasible_psi": int(np.sum(~rmap.feasible.any(axis=1))),
    }
    trajectories = {}
    if args.with_twa:
        overrides = {**overrides, "method": "twa"}
        bar.set_postfix_str("TWA")
        try:
            with phases("TWA (follow_path)"):
                res = follow_path(robot, path, q0, **overrides)
        except UnreachablePoint as exc:
            summary["twa"] = {"stopped_at_point": exc.index}
            say(f"warning: TWA stops at point {exc.index}; not drawn")
        else:
            trajectories["TWA"] = res
            arrays["twa_psi"] = trajectory_psi(robot, res)
            summary["twa"] = res.metrics()
        bar.update()
    if args.with_global:
        bar.set_postfix_str("global plan")
        try:
            with phases("global plan (IK ladder + search)"):
                plan = plan_global(robot, path, psi_step=step)
        except UnreachablePoint as exc:
            summary["global"] = {"stopped_at_point": exc.index}
            say(f"warning: the global planner finds no trajectory ({exc}); not drawn")
        else:
            trajectories["global"] = plan.result
            arrays["global_psi"] = trajectory_psi(robot, plan.result)
            summary["global"] = plan.result.metrics()
        bar.update()
    bar.set_postfix_str("figure and files")
    with phases("outputs (figure, npz, json)"):
        fig = plot_redundancy_map(rmap, trajectories, field=args.field)
        with held_signals():
            save_figure(fig, Path(out) / f"redundancy_map_{args.field}.png")
            atomic_write_bytes(Path(out) / NPZ_FILE, _npz_bytes(arrays))
            write_json(Path(out) / SUMMARY_FILE, summary)
            files = run.commit()
    bar.update()
    bar.close()
    line = (
        f"{robot.name}: redundancy map of {len(path)} points x {len(rmap.psi)} psi samples, "
        f"{100 * summary['feasible_share']:.0f}% feasible"
    )
    return [line, *files]
