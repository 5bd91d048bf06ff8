"""The ``twa-pin`` command.

Exit status (each case is listed with its test in ``docs/robustness.md``):

* **0** — success. Also for ``solve`` without ``--strict`` when the trajectory leaves a joint
  limit or the ``--speed-limit`` bound: ``metrics.json`` then says so (``within_limits``,
  ``within_speed_limits``), and a path through a singularity that was solved with damped
  steps (``damped_steps``, ``events`` in ``metrics.json``).
* **2** — bad input, one line ``twa-pin: error: <file>:<line>: field '<f>': <what>``: DH
  tables, URDFs (DTD/entities refused), CSV and APT/CL files that are truncated, binary,
  huge, NaN/inf-laden, in a wrong unit or missing records; bad option values; a non-empty
  output folder without ``--force``; unknown robot or scenario. Nothing is written.
* **3** — a path point the robot cannot reach: the message names the point (index, time,
  position) and its distance from reach [m]; ``joints.csv`` and ``metrics.json`` (with
  ``stopped_at_point``) are written for the points solved before it.
* **4** — ``solve --strict`` only: the solved trajectory violates a joint limit or the
  ``--speed-limit`` bound (files are written).
* **130** — interrupted (Ctrl-C); every file already written is complete (atomic writes).

No traceback is printed for these; ``TWA_PIN_DEBUG=1`` shows one.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from pathlib import Path

import numpy as np

from .errors import InputError, TwaPinError, UnreachablePoint
from .start_posture import add_start_option, resolve_start

EXIT_BAD_INPUT = 2
EXIT_UNREACHABLE = 3
EXIT_LIMITS = 4
EXIT_INTERRUPTED = 130
#: Subcommands defined in ``twa_pin/cli_<name>.py``, each with ``register(subparsers)``.
PLUGIN_COMMANDS = ("reproduce", "adapt", "replay", "batch", "map")


# --------------------------------------------------------------------------- helpers


def _floats(text: str, what: str, n: int | None = None) -> np.ndarray:
    """Numbers from ``"a b c"`` or ``"a,b,c"``; :class:`InputError` naming ``what``."""
    parts = text.replace(",", " ").split()
    try:
        vals = np.array([float(p) for p in parts])
    except ValueError:
        raise InputError(f"{what}: {text!r} is not a list of numbers") from None
    if n is not None and vals.size not in (1, n):
        raise InputError(f"{what}: expected 1 or {n} numbers, got {vals.size}")
    if not np.all(np.isfinite(vals)):
        raise InputError(f"{what}: {text!r} has a non-finite value")
    return vals


def _say(msg: str) -> None:
    print(msg, flush=True)


# --------------------------------------------------------------------------- commands


def cmd_robots(args) -> int:
    from .robot import catalogue

    for name, desc in catalogue().items():
        _say(f"{name:16s} {desc}")
    return 0


def cmd_scenarios(args) -> int:
    from .scenarios import SCENARIOS, get_scenario

    for name in SCENARIOS:
        sc = get_scenario(name)
        headline = sc.description.split(". ")[0]
        _say(f"{name:20s} {sc.robot:15s} {len(sc.path):5d} pts/turn x{sc.turns}  {headline}")
        if args.verbose:
            _say(f"    {sc.description}\n")
    return 0


def cmd_urdf(args) -> int:
    from .urdf import write_builtin_urdfs

    for path in write_builtin_urdfs(args.out):
        _say(f"wrote {path}")
    return 0


def _load_path_arg(args):
    """The tool path of ``solve``/``adapt``: a built-in scenario or a file."""
    from .scenarios import get_scenario

    if args.scenario:
        sc = get_scenario(args.scenario)
        if args.path:
            raise InputError("give either --scenario or --path, not both")
        return sc
    if not args.path:
        raise InputError("give --path FILE (CSV or APT/CL) or --scenario NAME")
    from .frames import parse_xyzrpy
    from .pathio import load_path

    part = parse_xyzrpy(args.part_frame) if args.part_frame else None
    return load_path(
        args.path, part_frame=part, speed=args.speed, flip_axis=getattr(args, "flip_axis", False)
    )


def _solve_inputs(args):
    """Robot, path, q0 and settings overrides from the common options."""
    from .robot import load_robot

    loaded = _load_path_arg(args)
    scenario = loaded if hasattr(loaded, "path") and hasattr(loaded, "robot") else None
    path = scenario.full_path() if scenario else loaded
    robot_name = args.robot or (scenario.robot if scenario else None)
    if robot_name is None:
        raise InputError("give --robot NAME|URDF")
    tool = args.tool if args.tool is not None else (scenario.tool if scenario else None)
    robot = load_robot(robot_name, tool=tool, flange=args.flange)
    overrides = {"method": args.method}
    if scenario is not None and args.robot is None:
        robot = robot.with_limits(scenario.joint_limits)
        overrides.update(scenario.follow_options())
    if args.w is not None:
        overrides["w"] = _floats(args.w, "--w", robot.n)
    if args.k is not None:
        overrides["k"] = _floats(args.k, "--k", robot.n)
    if args.max_iter is not None:
        overrides["max_iter"] = args.max_iter
    if args.tol is not None:
        overrides["tol_pos"] = overrides["tol_tilt"] = args.tol
    q0 = None
    if args.q0 is not None:
        q0 = _floats(args.q0, "--q0", robot.n)
        if q0.size != robot.n:
            raise InputError(f"--q0: expected {robot.n} numbers")
    elif scenario is not None and scenario.q0 is not None:
        q0 = scenario.q0
    return robot, path, q0, overrides


def _write_run_record(out, robot, args, path) -> list[Path]:
    """``run.json`` and ``path.csv``: what ``twa-pin replay DIR`` needs to rebuild the run."""
    from .output import write_json
    from .pathio import write_path_csv

    record = {"robot": args.robot or robot.name, "tool": robot.tool.tolist()}
    record.update({"flange": args.flange, "method": args.method})
    write_path_csv(Path(out) / "path.csv", path)  # atomic
    return [write_json(Path(out) / "run.json", record), Path(out) / "path.csv"]


def _write_outputs(out, robot, result, html: bool, extra=None, speed_limit=None) -> list[Path]:
    from .output import write_result

    files = write_result(out, result, extra, speed_limit=speed_limit)
    try:
        from .plots import save_standard_plots
    except ImportError:  # pragma: no cover - plots module is part of the package
        save_standard_plots = None
    if save_standard_plots is not None:
        files += save_standard_plots(result, out)
    if html:
        from .viz import export_html

        files.append(export_html(robot, result, Path(out) / "replay.html"))
    return files


def cmd_solve(args) -> int:
    from .follow import follow_path
    from .output import prepare_out_dir

    robot, path, q0, overrides = _solve_inputs(args)
    q0 = resolve_start(args, robot, path, q0, overrides)  # --start (thesis §7.3)
    speed_limit = None
    if getattr(args, "speed_limit", None) is not None:
        speed_limit = _floats(args.speed_limit, "--speed-limit", robot.n)
        if np.any(speed_limit <= 0):
            raise InputError(f"--speed-limit: {args.speed_limit!r} must be positive [rad/s]")
    out = prepare_out_dir(args.out, args.force)
    _write_run_record(out, robot, args, path)
    try:
        result = follow_path(robot, path, q0, **overrides)
    except UnreachablePoint as exc:
        if exc.partial is not None:
            extra = {"stopped_at_point": exc.index, "stopped_distance": float(exc.distance)}
            files = _write_outputs(out, robot, exc.partial, False, extra, speed_limit)
            _say(f"wrote {len(files)} files for the {len(exc.partial)} points solved to {out}")
        raise
    files = _write_outputs(out, robot, result, args.html, speed_limit=speed_limit)
    m = result.metrics(speed_limit=speed_limit)
    _say(
        f"{robot.name} {result.method}: {len(result)} points, within limits: "
        f"{m['within_limits']}, max position error {m['max_position_error']:.3g} m, "
        f"max tilt error {m['max_tilt_error']:.3g} rad, {m['wall_time']:.3f} s"
    )
    for f in files:
        _say(f"wrote {f}")
    if m["damped_steps"]:
        _say(f"note: {m['damped_steps']} points took damped steps near a singularity")
    broken = [] if m["within_limits"] else ["a joint limit"]
    if not m.get("within_speed_limits", True):
        broken.append("the speed limit")
    if broken:
        msg = f"trajectory violates {' and '.join(broken)} (see metrics.json)"
        if args.strict:
            print(f"twa-pin: {msg}", file=sys.stderr)
            return EXIT_LIMITS
        _say(f"warning: {msg}")
    return 0


def demo_table(rows: list[tuple[str, dict]]) -> str:
    """Side-by-side markdown table of metrics dicts (one column per method)."""

    def fmt(v, spec):
        return "n/a" if v is None else format(v, spec)

    keys = [
        ("within joint limits", lambda m: "yes" if m["within_limits"] else "NO"),
        ("min distance to limits [rad]", lambda m: fmt(m["min_distance_to_limits"], ".3f")),
        ("joint ranges [rad]", lambda m: " ".join(f"{r:.2f}" for r in m["joint_range"])),
        ("min ω_mom", lambda m: fmt(m["min_omega_mom"], ".4f")),
        ("max ω_cond", lambda m: fmt(m["max_omega_cond"], ".1f")),
        ("max ω_ps", lambda m: fmt(m["max_omega_ps"], ".1f")),
        ("max joint speed [deg/s]", lambda m: fmt(np.degrees(m["max_joint_speed"]), ".1f")),
        ("max position error [m]", lambda m: fmt(m["max_position_error"], ".2e")),
        ("max tilt error [rad]", lambda m: fmt(m["max_tilt_error"], ".2e")),
        ("iterations", lambda m: str(m["iterations"])),
        ("wall time [s]", lambda m: fmt(m["wall_time"], ".3f")),
    ]
    head = "| metric | " + " | ".join(name for name, _ in rows) + " |"
    sep = "|---|" + "---|" * len(rows)
    body = [f"| {k} | " + " | ".join(f(m) for _, m in rows) + " |" for k, f in keys]
    return "\n".join([head, sep, *body])


def cmd_demo(args) -> int:
    """The thesis's M-710iC/50 saddle weld: RMRC, TWA and TWA with self-adapted weights."""
    from .adapt.self_adaptation import self_adapt
    from .adapt.task import AdaptTask, subsample
    from .follow import follow_path
    from .output import atomic_write_text, prepare_out_dir, write_json
    from .robot import load_robot
    from .scenarios import get_scenario

    out = prepare_out_dir(args.out, force=True)  # the demo refreshes its own folder
    sc = get_scenario("m710_saddle_weld")
    robot = load_robot(sc.robot, tool=sc.tool)
    full = sc.full_path()
    _say(f"twa-pin demo: {sc.robot}, saddle weld, {len(full)} points, {full.duration:.0f} s")
    k0 = 0.01 if sc.k is None else sc.k
    # Algorithm 4.1 on every 5th point of the path, then the adapted weights on all of it
    adapted = self_adapt(
        AdaptTask(robot, subsample(sc.path, 5, sc.turns), sc.q0, sc.w, k0), progress=False
    )
    runs = {
        "rmrc": dict(method="rmrc"),
        "twa": dict(method="twa", w=sc.w),
        "twa_adapted": dict(method="twa", w=adapted.w, k=adapted.k),
    }
    rows = []
    for label, opts in runs.items():
        res = follow_path(robot, full, sc.q0, **opts)
        rows.append((label, res.metrics()))
        sub = out / label
        sub.mkdir(exist_ok=True)
        _write_outputs(sub, robot, res, html=(label == "twa"))
    write_json(
        out / "twa_adapted" / "weights.json",
        {"w": adapted.w.tolist(), "k": adapted.k.tolist(), "search": adapted.message},
    )
    table = demo_table(rows)
    _say(table)
    _say(f"self-adaptation: {adapted.message}; w = {adapted.w.tolist()}, k = {adapted.k.tolist()}")
    atomic_write_text(out / "summary.md", f"# twa-pin demo: {sc.name}\n\n{table}\n")
    _say(f"wrote results, plots and the replay {out.resolve() / 'twa' / 'replay.html'}")
    return 0


# --------------------------------------------------------------------------- parser


def _add_solve_options(p: argparse.ArgumentParser) -> None:
    from .solvers import METHODS

    p.add_argument("--robot", help="catalogue name (twa-pin robots) or URDF/DH file")
    p.add_argument("--tool", help="flange→tool 'x y z roll pitch yaw' [m, rad]")
    p.add_argument("--flange", help="frame the tool is mounted on (URDF robots)")
    p.add_argument("--path", help="tool path file: CSV x,y,z,i,j,k[,t] or APT/CL GOTO records")
    p.add_argument("--scenario", help="a built-in thesis scenario instead of --path")
    p.add_argument("--part-frame", help="part frame in the base frame 'x y z roll pitch yaw'")
    p.add_argument("--speed", type=float, help="tool speed [m/s] for paths without times")
    p.add_argument(
        "--flip-axis",
        action="store_true",
        help="the file's i,j,k points from the tool tip to the spindle (classic APT): flip it",
    )
    p.add_argument("--method", default="twa", choices=METHODS)
    p.add_argument("--w", help="joint-limit weights (1 or n numbers) [default 0.01]")
    p.add_argument("--k", help="singularity weights (1 or n numbers) [default 0]")
    p.add_argument("--q0", help="start posture (n numbers, rad)")
    p.add_argument("--max-iter", type=int, help="iterations per point [50]")
    p.add_argument("--tol", type=float, help="position [m] / tilt [rad] tolerance [1e-7]")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--force", action="store_true", help="write into a non-empty output folder")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="twa-pin",
        description="Joint-motion planning of functionally redundant robot tasks (TWA).",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("robots", help="list the robot catalogue")
    p.set_defaults(func=cmd_robots)
    p = sub.add_parser("scenarios", help="list the thesis scenarios (--scenario NAME)")
    p.add_argument("-v", "--verbose", action="store_true", help="print what was reconstructed")
    p.set_defaults(func=cmd_scenarios)
    p = sub.add_parser("urdf", help="regenerate the URDFs of the thesis robots")
    p.add_argument("--out", default="urdf", help="folder [urdf]")
    p.set_defaults(func=cmd_urdf)
    p = sub.add_parser("solve", help="solve a tool path")
    _add_solve_options(p)
    add_start_option(p)
    p.add_argument("--html", action="store_true", help="also write replay.html")
    p.add_argument(
        "--speed-limit",
        help="joint-speed bound(s) [rad/s], 1 or n numbers: reported in metrics.json",
    )
    p.add_argument(
        "--strict", action="store_true", help="exit 4 if a joint limit or the speed limit is broken"
    )
    p.set_defaults(func=cmd_solve)
    p = sub.add_parser("demo", help="the M-710iC/50 saddle weld: RMRC vs TWA")
    p.add_argument("--out", default="twa_pin_demo", help="output folder [twa_pin_demo]")
    p.set_defaults(func=cmd_demo)
    for name in PLUGIN_COMMANDS:
        try:
            module = importlib.import_module(f"twa_pin.cli_{name}")
        except ModuleNotFoundError as exc:
            if exc.name != f"twa_pin.cli_{name}":
                raise
            continue
        module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``twa-pin``; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except TwaPinError as exc:
        if os.environ.get("TWA_PIN_DEBUG"):
            raise
        print(f"twa-pin: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print("twa-pin: interrupted; files already written are complete", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
