"""What the ``twa-pin`` subcommands share: exit statuses, option parsing, the ``solve`` options,
and writing a result folder. Heavy modules are imported inside the functions that use them."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import InputError, quote_name

if TYPE_CHECKING:
    import numpy as np

EXIT_BAD_INPUT = 2
EXIT_UNREACHABLE = 3
EXIT_LIMITS = 4
#: ``adapt``: the requirements were not met (dynamic) or no better weights were found (self).
EXIT_NOT_ADAPTED = 5
EXIT_INTERRUPTED = 130


def parse_floats(text: str, what: str, n: int | None = None) -> np.ndarray:
    """Numbers from ``"a b c"`` or ``"a,b,c"``; :class:`InputError` naming ``what``."""
    import numpy as np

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


def signal_name(signum: int) -> str:
    """``"SIGINT"`` for 2, ``"SIGTERM"`` for 15."""
    import signal

    try:
        return signal.Signals(signum).name
    except ValueError:
        return f"signal {signum}"


def say(msg: str) -> None:
    print(msg, flush=True)


def package_map_arg(args) -> dict[str, str]:
    """``--package-dir NAME=DIR`` (repeatable) as ``{name: dir}``; :class:`InputError` on a
    malformed entry or a folder that does not exist."""
    out: dict[str, str] = {}
    for item in getattr(args, "package_dir", None) or []:
        name, sep, folder = str(item).partition("=")
        name, folder = name.strip(), folder.strip()
        if not sep or not name or not folder:
            raise InputError(
                f"--package-dir {item!r}: expected NAME=DIR (e.g. fanuc_resources=./fr)"
            )
        if not Path(folder).is_dir():
            raise InputError(f"--package-dir {item!r}: {folder!r} is not a folder")
        out[name] = str(Path(folder).resolve())
    return out


def tool_arg(args, scenario=None, robot_name: str = ""):
    """The flange → tool transform of ``--tool`` — a catalogue torch (:func:`resolve_tool`) or
    ``x y z roll pitch yaw`` in the units syntax of :func:`twa_pin.paths.units.parse_pose` —,
    the scenario's, or ``None``; turned so that its z is the free axis of ``--free-axis``."""
    import numpy as np

    from ..paths.pathio import free_axis_rotation
    from ..paths.units import parse_pose

    if args.tool is not None:
        named = resolve_tool(args.tool, robot_name)
        tool = parse_pose(args.tool, "--tool") if isinstance(named, str) else named
    elif scenario is not None:
        return scenario.tool
    else:
        tool = None
    axis = getattr(args, "free_axis", None) or "z"
    if axis != "z":
        tool = np.eye(4) if tool is None else tool
        tool = tool.copy()
        tool[:3, :3] = tool[:3, :3] @ free_axis_rotation(axis)
    return tool


def load_path_arg(args, robot=None):
    """The tool path of ``solve``/``adapt``: a built-in scenario or a file.

    ``robot`` (when given) supplies the forward kinematics of joint-representation robot
    positions and the reach that tells a path in the wrong units (exit 2 naming ``--units``).
    """
    import numpy as np

    from ..scenarios import get_scenario

    if args.scenario:
        sc = get_scenario(args.scenario)
        if args.path:
            raise InputError("give either --scenario or --path, not both")
        return sc
    if not args.path:
        raise InputError("give --path FILE (APT/CL, CSV or a robot program) or --scenario NAME")
    from ..paths.pathio import load_path
    from ..paths.units import parse_pose, parse_quantity, units_look_wrong

    part = parse_pose(args.part_frame, "--part-frame") if args.part_frame else None
    chord = getattr(args, "chord_tol", None)
    chord_tol = 1e-4 if chord is None else parse_quantity(str(chord), "length", "--chord-tol")
    if chord_tol <= 0:
        raise InputError(f"--chord-tol {chord!r} must be positive")
    fk = None
    if robot is not None:
        from ..model.kinematics import tcp_pose
        from ..paths.pathio import free_axis_rotation

        undo = free_axis_rotation(getattr(args, "free_axis", None) or "z").T

        def fk(q):  # the controller's tool frame: the TWA tool turned back from --free-axis
            m = np.array(tcp_pose(robot, np.asarray(q, dtype=float)).homogeneous)
            m[:3, :3] = m[:3, :3] @ undo
            return m

    fmt = getattr(args, "path_format", None)
    path = load_path(
        args.path,
        part_frame=part,
        speed=args.speed,
        flip_axis=getattr(args, "flip_axis", False),
        fmt=None if fmt in (None, "auto") else fmt,
        units=getattr(args, "units", None),
        chord_tol=chord_tol,
        skip_rapid=getattr(args, "skip_rapid", False),
        strict=getattr(args, "strict_input", False),
        free_axis=getattr(args, "free_axis", None) or "z",
        fk=fk,
    )
    rep = path.meta.get("read_report", {})
    if robot is not None and rep.get("units_assumed"):
        why = units_look_wrong(
            path.meta["file_extent_m"], path.meta["file_max_radius_m"], robot.reach
        )
        if why:
            raise InputError(
                f"{args.path}: the file names no length unit and, read in metres, {why}: it "
                "looks like millimetres or inches — give --units mm or --units in"
            )
    return path


def check_robot_for_task(robot) -> None:
    """Refuse a robot the solvers cannot use: one joint cannot follow a 5-DOF tool path."""
    if robot.n < 2:
        raise InputError(
            f"robot {quote_name(robot.source or robot.name)} has {robot.n} joint: a 5-DOF tool "
            "path needs at least 2 (5 to follow it exactly)"
        )


def resolve_tool(text: str, robot_name: str):
    """``--tool``: a catalogue name as a ``(4, 4)`` transform
    (:func:`twa_pin.scenarios.named_tool`), or the text as given (numbers, parsed by
    :func:`tool_arg`)."""
    from ..scenarios import named_tool

    tool = named_tool(text, robot_name)
    return text if tool is None else tool


def say_read_summary(path) -> None:
    """Print the read report's short block (a path file only; scenarios have none)."""
    for line in path.meta.get("read_summary", []):
        say(line)


def solve_inputs(args):
    """Robot, path, q0 and settings overrides from the common options."""
    from ..model.robot import load_robot
    from ..scenarios import get_scenario

    if args.scenario and args.path:
        raise InputError("give either --scenario or --path, not both")
    scenario = get_scenario(args.scenario) if args.scenario else None
    robot_name = args.robot or (scenario.robot if scenario else None)
    if robot_name is None:
        raise InputError("give --robot NAME|URDF|XACRO")
    tool = tool_arg(args, scenario, robot_name)
    robot = load_robot(
        robot_name, tool=tool, flange=args.flange, package_map=package_map_arg(args) or None
    )
    check_robot_for_task(robot)
    loaded = load_path_arg(args, robot)
    path = scenario.full_path() if scenario else loaded
    overrides = {"method": args.method}
    if scenario is not None and args.robot is None:
        robot = robot.with_limits(scenario.joint_limits)
        overrides.update(scenario.follow_options())
    if args.w is not None:
        overrides["w"] = parse_floats(args.w, "--w", robot.n)
    if args.k is not None:
        overrides["k"] = parse_floats(args.k, "--k", robot.n)
    if args.max_iter is not None:
        overrides["max_iter"] = args.max_iter
    if args.tol is not None:
        overrides["tol_pos"] = overrides["tol_tilt"] = args.tol
    if getattr(args, "redundant_step", None) is not None:
        overrides["redundant_step"] = args.redundant_step
    q0 = None
    if args.q0 is not None:
        q0 = parse_floats(args.q0, "--q0", robot.n)
        if q0.size != robot.n:
            raise InputError(f"--q0: expected {robot.n} numbers")
    elif scenario is not None and scenario.q0 is not None:
        q0 = scenario.q0
    return robot, path, q0, overrides


def rapid_indices(path) -> list[int]:
    """Indices of the points reached by a rapid or air move (the reader's motion types): what
    ``twa-pin export`` times time-optimally."""
    import numpy as np

    motion = getattr(path, "motion", None)
    if motion is None:
        return []
    return [int(i) for i in np.flatnonzero(np.asarray(motion) != "process")]


def robot_record(robot, args) -> dict:
    """How ``run.json`` names the robot: the catalogue name, or for a file robot its resolved
    path and the SHA-256 of its bytes (``replay`` refuses a file that changed)."""
    from ..model.robot import EXTERNAL_ROBOTS, builtin_tables

    given = args.robot or robot.name
    record = {"robot": given}
    known = set(builtin_tables()) | set(EXTERNAL_ROBOTS)
    if given not in known and Path(given).is_file():
        from ..files import sha256_file
        from ..model.dh import MAX_FILE_BYTES
        from ..model.urdf import MAX_URDF_BYTES

        resolved = Path(given).resolve()
        record["robot"] = str(resolved)
        record["robot_sha256"] = sha256_file(resolved, max(MAX_FILE_BYTES, MAX_URDF_BYTES))
    return record


def write_run_record(out, robot, args, path) -> list[Path]:
    """``run.json`` and ``path.csv``: what ``twa-pin replay DIR`` needs to rebuild the run and
    ``twa-pin export DIR`` needs to write it for a controller (joint names, vendor, the indices
    of the points reached by an APT ``RAPID`` move)."""
    from ..paths.pathio import write_path_csv
    from ..twa.output import write_json

    record = robot_record(robot, args)
    record.update({"tool": robot.tool.tolist(), "flange": args.flange, "method": args.method})
    # what `twa-pin export` needs: the model's joint names (a ROS trajectory names its
    # joints), the maker (which robot language applies) and the air moves (APT RAPID)
    record.update({"joint_names": robot.joint_names, "vendor": robot.vendor})
    record["rapid"] = rapid_indices(path)
    if robot.package_map:
        record["package_map"] = dict(robot.package_map)
    if path.meta.get("read_report"):
        record["read_report"] = path.meta["read_report"]
    write_path_csv(Path(out) / "path.csv", path)  # atomic
    return [write_json(Path(out) / "run.json", record), Path(out) / "path.csv"]


def read_extra(path, result) -> dict:
    """What ``metrics.json`` adds for a path read from a file: the read report and, when the
    path has rapid / air moves, the metrics over the process points only (the speeds of the
    moves *into* process points)."""
    import numpy as np

    out = {}
    if path.meta.get("read_report"):
        out["read_report"] = path.meta["read_report"]
    motion = getattr(path, "motion", None)
    if motion is None or len(result) < 2 or bool(np.all(motion == "process")):
        return out
    mask = np.asarray(motion[: len(result)] == "process")
    qd = np.abs(np.asarray(result.qd))
    keep = mask.copy()
    keep[0] = False  # no move into the first point
    proc = {"points": int(mask.sum())}
    if keep.any():
        proc["max_joint_speed"] = float(qd[keep].max())
        proc["max_joint_speed_per_joint"] = qd[keep].max(axis=0).tolist()
    if mask.any():
        proc["max_position_error"] = float(np.max(np.asarray(result.pos_error)[mask]))
        proc["max_tilt_error"] = float(np.max(np.asarray(result.tilt_error)[mask]))
    out["process_metrics"] = proc
    return out


def check_meshes(robot) -> None:
    """Refuse (exit 2) a robot whose mesh references escape its folders, before anything is
    solved or written (``--html``)."""
    from ..model.urdf import confine_meshes

    roots = list(robot.package_dirs) + list(robot.package_map.values())
    confine_meshes(robot.urdf_text, roots, robot.source or robot.name)


def limit_warning(result, speed_limit=None) -> str | None:
    """``"trajectory violates a joint limit …"`` when it does (``None`` when it does not)."""
    m = result.metrics(speed_limit=speed_limit)
    broken = [] if m["within_limits"] else ["a joint limit"]
    if not m.get("within_speed_limits", True):
        broken.append("the speed limit")
    if not broken:
        return None
    what = "trajectory violates" if result.complete else f"the {len(result)} points solved violate"
    return f"{what} {' and '.join(broken)} (see metrics.json)"


def write_outputs(
    out,
    robot,
    result,
    html: bool,
    extra=None,
    speed_limit=None,
    cell=None,
    colliding=None,
    plots: bool = True,
) -> list[Path]:
    """``joints.csv``, ``metrics.json``, the standard PNG figures (unless ``plots`` is false)
    and, with ``html``, the replay page (showing ``cell`` and its ``colliding`` points when
    given, #16) of a result into ``out``."""
    from ..twa.output import write_result

    files = write_result(out, result, extra, speed_limit=speed_limit)
    save_standard_plots = None
    if plots:  # matplotlib is imported only when figures are written
        from ..viz.plots import save_standard_plots
    if save_standard_plots is not None:
        files += save_standard_plots(result, out)
    if html:
        from ..viz.meshcat import export_html

        page = Path(out) / "replay.html"
        files.append(export_html(robot, result, page, cell=cell, colliding=colliding))
    return files


class MethodChoices:
    """``--method``'s choices: the registered methods (:func:`twa_pin.twa.solvers.method_names`,
    read when argparse checks a value or formats a subcommand's help, not when the parser is
    built: ``twa-pin --help`` loads no numpy) and ``extra``."""

    def __init__(self, extra: tuple[str, ...] = ()):
        self.extra = tuple(extra)

    def _names(self) -> tuple[str, ...]:
        from ..twa.solvers import method_names

        return (*method_names(), *self.extra)

    def __iter__(self):
        return iter(self._names())

    def __contains__(self, name) -> bool:
        return name in self._names()

    def __len__(self) -> int:
        return len(self._names())


def add_solve_options(p: argparse.ArgumentParser, extra_methods: tuple[str, ...] = ()) -> None:
    """The options ``solve``, ``adapt`` and ``map`` share; ``extra_methods`` are added to
    ``--method``'s choices (``solve``'s ``global``, #16)."""
    p.add_argument("--robot", help="catalogue name (twa-pin robots) or URDF/DH file")
    p.add_argument(
        "--tool",
        help="flange→tool 'x y z roll pitch yaw': bare numbers are m and rad, or give units "
        "per value, e.g. '0 0 150mm 0 0 90deg' (UT / tooldata / TOOL of a robot program); "
        "or a catalogue torch: torch22, torch45 (twa_pin/model/tools.py)",
    )
    p.add_argument("--flange", help="frame the tool is mounted on (URDF robots)")
    p.add_argument(
        "--path",
        help="tool path file: APT/CL (NX CLSF, CAM APT), CSV x,y,z,i,j,k[,t], or a robot program "
        "(FANUC .ls, ABB RAPID, KUKA KRL); the format is told from the content",
    )
    p.add_argument("--scenario", help="a built-in thesis scenario instead of --path")
    p.add_argument(
        "--part-frame",
        help="part frame (robot programs: user frame / work object / BASE) in the base frame "
        "'x y z roll pitch yaw', units as for --tool",
    )
    p.add_argument(
        "--speed", type=float, help="tool speed [m/s] for process moves with no feed in force"
    )
    p.add_argument(
        "--units",
        choices=("m", "mm", "cm", "in"),
        help="length unit of a path file that names none (APT without UNITS, CSV without "
        "'# units: mm'); a file's own declaration wins",
    )
    p.add_argument(
        "--format",
        dest="path_format",
        choices=("auto", "apt", "csv", "fanuc", "abb", "kuka"),
        default="auto",
        help="force the path format [default: told from the content]",
    )
    p.add_argument(
        "--chord-tol",
        default="0.1mm",
        help="largest chord-to-arc distance when linearising APT CIRCLE records (bare: m) [0.1mm]",
    )
    p.add_argument(
        "--skip-rapid", action="store_true", help="drop RAPID / air moves instead of solving them"
    )
    p.add_argument(
        "--strict-input",
        action="store_true",
        help="exit 2 on a record the reader does not reproduce (CYCLE…) instead of reporting it",
    )
    p.add_argument(
        "--free-axis",
        choices=("x", "y", "z"),
        default="z",
        help="the tool axis TWA spins about (KUKA tools work along x) [z]",
    )
    p.add_argument(
        "--package-dir",
        action="append",
        default=[],
        metavar="NAME=DIR",
        help="folder of ROS package NAME, for xacro $(find NAME) and package://NAME meshes "
        "(repeatable)",
    )
    p.add_argument(
        "--flip-axis",
        action="store_true",
        help="the file's i,j,k points from the tool tip to the spindle (classic APT): flip it",
    )
    p.add_argument(
        "--method",
        default="twa",
        choices=MethodChoices(extra_methods),
        metavar="METHOD",  # a metavar: argparse would list the choices when the parser is built
        help="%(choices)s [default: %(default)s]",
    )
    p.add_argument("--w", help="joint-limit weights (1 or n numbers) [default 0.01]")
    p.add_argument("--k", help="singularity weights (1 or n numbers) [default 0]")
    p.add_argument("--q0", help="start posture (n numbers, rad)")
    p.add_argument("--max-iter", type=int, help="iterations per point [50]")
    p.add_argument("--tol", type=float, help="position [m] / tilt [rad] tolerance [1e-7]")
    p.add_argument(
        "--redundant-step",
        choices=("first", "every"),
        help="iterations of a point that carry the secondary term: the first (one rate step "
        "per point) or every one (Algorithm 3.1's line 9 literally) [first]",
    )
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--force", action="store_true", help="write into a non-empty output folder")


def add_start_option(parser: argparse.ArgumentParser) -> None:
    """``--start seed|turn|global|best`` (thesis §7.3; :mod:`twa_pin.planning.start_posture`)."""
    from ..planning.choices import STARTS

    parser.add_argument(
        "--start",
        choices=STARTS,
        default=None,
        help="start posture: 5-DOF IK seed search, the posture after one turn, the global "
        "plan's, or the best of them by the TWA trajectory [default: --q0 or the scenario's "
        "q0 if given, else best]",
    )


def resolve_start(args, robot, path, q0, overrides: dict):
    """The start posture ``twa-pin solve`` uses, ``(n,)`` [rad]: ``q0`` (``--q0`` or the
    scenario's) if given and ``--start`` is not; else
    :func:`~twa_pin.planning.start_posture.start_posture` with ``--start`` (default ``best``,
    where a given ``q0`` is one more candidate). The baselines (``--method`` other than twa)
    without ``--start`` keep their own default."""
    return resolve_start_run(args, robot, path, q0, overrides)[0]


def resolve_start_run(args, robot, path, q0, overrides: dict, bar=None):
    """:func:`resolve_start` and, when the search ran TWA from the chosen posture over the
    whole path with these ``overrides`` (``best``), that run
    (:class:`~twa_pin.twa.follow.FollowRun`), else ``None``: ``(q0, run)``. ``bar`` (a tqdm
    bar of ``len(path)`` points, :func:`progress_bar`) shows the search's stage and the
    winner's points as its run is finished."""
    start = getattr(args, "start", None)
    if start is None and q0 is not None:
        return q0, None
    if overrides.get("method", "twa") != "twa" and start is None:
        return q0, None  # the baselines keep their own default (posture.initial_posture)
    from ..planning.start_posture import start_posture_run

    stage = point = None
    if bar is not None:
        stage, point = bar_callbacks(bar, "start search: ")
    return start_posture_run(
        robot, path, start or "best", q0, progress=stage, point_progress=point, **overrides
    )


def bar_callbacks(bar, prefix: str = ""):
    """``(stage(text), point(i, N))`` callbacks that show a stage as the bar's postfix and
    move a bar of ``N`` points to ``i`` (at most 200 updates a run)."""

    def stage(text: str) -> None:
        bar.set_postfix_str(prefix + text)

    def point(i: int, total: int) -> None:
        if i == total or i - bar.n >= max(1, total // 200):
            bar.update(i - bar.n)

    return stage, point


# --------------------------------------------------------------------------- progress and timing


def add_progress_options(
    p: argparse.ArgumentParser,
    *,
    no_progress_alias: bool = False,
    quiet_help: str = "no progress bar (it is off anyway without a TTY)",
) -> None:
    """``--quiet`` (no progress bar, ``args.quiet``; also ``--no-progress`` where a command
    had that name first) and ``--verbose`` (the time of each phase)."""
    flags = ("--no-progress", "-q", "--quiet") if no_progress_alias else ("-q", "--quiet")
    p.add_argument(*flags, dest="quiet", action="store_true", help=quiet_help)
    p.add_argument(
        "-v",
        "--verbose",
        action="store_true",
        help="print the CPU and wall time of each phase (to stderr)",
    )


def progress_bar(args, total: int | None, desc: str, unit: str = "point"):
    """A tqdm bar on stderr, off with ``--quiet`` or when stderr is not a terminal."""
    import sys

    from tqdm import tqdm

    disable = bool(getattr(args, "quiet", False)) or not sys.stderr.isatty()
    return tqdm(total=total, desc=desc, unit=unit, disable=disable, file=sys.stderr, leave=False)


def _reset_peak_rss() -> bool:
    """Reset the process's peak RSS (Linux: ``5`` into ``/proc/self/clear_refs``) so the next
    :func:`_peak_rss_mib` is the peak of what follows; ``False`` where that is not possible."""
    try:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")
        return True
    except OSError:
        return False


def _peak_rss_mib() -> float:
    """Peak RSS [MiB]: ``VmHWM`` of ``/proc/self/status`` (since the last reset), else the
    process's ``ru_maxrss`` (since it started)."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return float(line.split()[1]) / 1024  # kB → MiB
    except OSError:
        pass
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # KiB → MiB


class Phases:
    """Times the phases of a command: ``with phases("solve"): ...``; with ``verbose`` each
    phase prints ``phase <name>: <cpu> s CPU (user+sys of this process), <wall> s wall, peak
    RSS <m> MiB`` to stderr when it ends — the peak of that phase alone where the kernel lets
    the peak be reset (Linux), else of the process so far (the line says which) — and
    :meth:`summary` the total."""

    def __init__(self, verbose: bool):
        self.verbose = verbose
        self.times: dict[str, tuple[float, float]] = {}
        self.peaks: dict[str, float] = {}

    def __call__(self, name: str):
        import contextlib
        import time

        @contextlib.contextmanager
        def phase():
            own = self.verbose and _reset_peak_rss()
            c0, w0 = time.process_time(), time.perf_counter()
            try:
                yield
            finally:
                cpu, wall = time.process_time() - c0, time.perf_counter() - w0
                old = self.times.get(name, (0.0, 0.0))
                self.times[name] = (old[0] + cpu, old[1] + wall)
                if self.verbose:
                    import sys

                    rss = _peak_rss_mib()
                    self.peaks[name] = max(rss, self.peaks.get(name, 0.0))
                    whose = "of this phase" if own else "of the process so far"
                    print(
                        f"phase {name}: {cpu:.3f} s CPU (user+sys of this process), "
                        f"{wall:.3f} s wall, peak RSS {whose} {rss:.0f} MiB",
                        file=sys.stderr,
                        flush=True,
                    )

        return phase()

    def summary(self) -> None:
        """With ``verbose``: the CPU time of the whole process so far (imports included)."""
        if self.verbose:
            import sys
            import time

            print(
                f"total: {time.process_time():.3f} s CPU of the whole process so far "
                "(Python start-up and imports included)",
                file=sys.stderr,
                flush=True,
            )
