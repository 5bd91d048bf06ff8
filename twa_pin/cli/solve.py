"""``twa-pin solve``: one tool path, one method, a result folder."""

from __future__ import annotations

import sys

from ..errors import InputError, Interrupted, UnreachablePoint
from .cell import add_cell_options, cell_outputs, clearance_task, load_cell, write_cell_record
from .common import (
    EXIT_LIMITS,
    Phases,
    add_progress_options,
    add_solve_options,
    add_start_option,
    bar_callbacks,
    check_meshes,
    limit_warning,
    parse_floats,
    progress_bar,
    read_extra,
    resolve_start_run,
    say,
    say_read_summary,
    signal_name,
    solve_inputs,
    write_outputs,
    write_run_record,
)


def register(sub) -> None:
    """Add ``solve`` to the subcommands."""
    p = sub.add_parser("solve", help="solve a tool path")
    add_solve_options(p, extra_methods=("global",))  # global: the planner's plan (#16)
    add_start_option(p)
    add_cell_options(p)
    add_progress_options(p)
    p.add_argument("--no-plots", action="store_true", help="write no PNG figures")
    p.add_argument(
        "--no-refine",
        action="store_true",
        help="with --method global: the planner's ψ-grid plan, without its continuous refinement",
    )
    p.add_argument("--html", action="store_true", help="also write replay.html")
    p.add_argument(
        "--speed-limit",
        help="joint-speed bound(s) [rad/s], 1 or n numbers: reported in metrics.json",
    )
    p.add_argument(
        "--strict",
        action="store_true",
        help="exit 4 if a joint limit or the speed limit is broken, or a point is in collision",
    )
    p.set_defaults(func=cmd_solve)


def _follow(robot, path, q0, overrides, run, args, task, bar):
    """The trajectory from ``q0``.

    ``--method global``: the global planner's plan itself (#16), its ψ refined continuously
    (#15, :mod:`twa_pin.planning.refine`) unless ``--no-refine``. With the clearance task on
    (its weight positive): a new run that carries it. Otherwise the start search's own run
    when it made one (``run``, finished, not rerun), else a new
    :class:`~twa_pin.twa.follow.FollowRun` shown on ``bar`` (:func:`progress_bar`).

    Raises:
        UnreachablePoint, Interrupted: with the points solved so far as ``partial``.
    """
    if args.method == "global":
        from ..planning.planner import plan_global

        refine = not getattr(args, "no_refine", False)
        return plan_global(robot, path, clearance=task, refine=refine).result
    from ..twa.follow import FollowRun

    clearance = task if task is not None and task.weight > 0 else None
    if run is not None and clearance is None:
        return run.finish()
    run = FollowRun(robot, path, q0, clearance=clearance, **overrides)
    bar.reset(total=len(path))
    stage, point = bar_callbacks(bar)
    stage("solving the path")
    return run.finish(point)


def cmd_solve(args) -> int:
    import numpy as np

    from ..rundir import RunDir, held_signals

    phases = Phases(getattr(args, "verbose", False))
    with phases("inputs (scenario/path, robot)"):
        robot, path, q0, overrides = solve_inputs(args)
    say_read_summary(path)
    speed_limit = None
    if getattr(args, "speed_limit", None) is not None:
        speed_limit = parse_floats(args.speed_limit, "--speed-limit", robot.n)
        if np.any(speed_limit <= 0):
            raise InputError(f"--speed-limit: {args.speed_limit!r} must be positive [rad/s]")
    if args.html:
        check_meshes(robot)  # an escaping mesh is exit 2 before anything is solved or written
    cell = load_cell(args, robot)  # #16: read and checked before anything is written
    task = clearance_task(args, cell)
    plots = not getattr(args, "no_plots", False)
    with RunDir(args.out, args.force, "solve") as run_dir:
        try:
            with progress_bar(args, len(path), "twa-pin solve") as bar:
                with phases("start posture (--start search, winner's run reused)"):
                    # thesis §7.3
                    q0, run = resolve_start_run(args, robot, path, q0, overrides, bar)
                with phases("solving the path (the part the start search did not run)"):
                    result = _follow(robot, path, q0, overrides, run, args, task, bar)
        except (UnreachablePoint, Interrupted) as exc:
            if exc.partial is not None:  # what was solved so far, complete: false
                _write_partial(run_dir, robot, args, path, exc, cell, speed_limit, plots)
            raise
        extra, colliding = read_extra(path, result), None
        with phases("outputs (CSV, JSON" + (", plots" if plots else "") + ")"), held_signals():
            write_run_record(run_dir.path, robot, args, path)
            if cell is not None:
                write_cell_record(run_dir.path, cell)  # scene.json, for `twa-pin replay DIR`
                cell_extra, _, report = cell_outputs(
                    cell, result, args.min_clearance, run_dir.path if plots else None
                )
                extra.update(cell_extra)
                colliding = report.colliding
            write_outputs(
                run_dir.path, robot, result, args.html, extra, speed_limit, cell=cell,
                colliding=colliding, plots=plots,
            )  # fmt: skip
            files = run_dir.commit()
    m = result.metrics(speed_limit=speed_limit)
    say(
        f"{robot.name} {result.method}: {len(result)} points, within limits: "
        f"{m['within_limits']}, max position error {m['max_position_error']:.3g} m, "
        f"max tilt error {m['max_tilt_error']:.3g} rad, path solved in {m['wall_time']:.3f} s "
        "wall (the chosen start's run only)"
    )
    for f in files:
        say(f"wrote {f}")
    if m["damped_steps"]:
        say(f"note: {m['damped_steps']} points took damped steps near a singularity")
    phases.summary()
    warning = _warning(result, speed_limit, extra)
    if warning:
        if args.strict:
            print(f"twa-pin: {warning}", file=sys.stderr)
            return EXIT_LIMITS
        say(f"warning: {warning}")
    return 0


def _write_partial(run_dir, robot, args, path, exc, cell, speed_limit, plots) -> None:
    """The points solved before an unreachable point or an interrupt, ``complete: false``."""
    from ..rundir import held_signals

    extra = {"complete": False}
    if isinstance(exc, UnreachablePoint):
        extra.update(stopped_at_point=exc.index, stopped_distance=float(exc.distance))
    else:
        extra["interrupted_by"] = signal_name(exc.signum)
    extra.update(read_extra(path, exc.partial))
    if cell is not None:
        extra.update(cell_outputs(cell, exc.partial, args.min_clearance)[0])
    with held_signals():
        write_run_record(run_dir.path, robot, args, path)
        if cell is not None:
            write_cell_record(run_dir.path, cell)
        write_outputs(run_dir.path, robot, exc.partial, False, extra, speed_limit, plots=plots)
        files = run_dir.commit()
    n_done = len(exc.partial)
    say(f"wrote {len(files)} files for the {n_done} points solved to {run_dir.out}")
    warning = limit_warning(exc.partial, speed_limit)
    if warning:
        say(f"warning: {warning}")


def _warning(result, speed_limit, extra: dict) -> str | None:
    """The one warning line: joint or speed limits broken, points in collision."""
    warning = limit_warning(result, speed_limit)
    if "min_clearance" not in extra:
        return warning
    c = extra["min_clearance"]
    say(
        f"clearance: min {_mm(c['overall'])} (robot {_mm(c['robot'])}, tool "
        f"{_mm(c['tool'])}, self {_mm(c['self'])}), {extra['collisions']} points in collision"
    )
    if not extra["collisions"]:
        return warning
    first = extra["first_collision"]
    collision = (
        f"the workcell's clearance ({extra['collisions']} points in collision, first: "
        f"point {first['point']} at t = {first['t']:.6g} s, {first['pair']})"
    )
    if warning is None:
        return f"trajectory violates {collision} (see metrics.json)"
    return warning.replace(" (see metrics.json)", f" and {collision} (see metrics.json)")


def _mm(v) -> str:
    return "n/a" if v is None else f"{1000 * v:.1f} mm"
