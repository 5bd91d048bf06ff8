"""``twa-pin replay DIR``: serve a solved result live in meshcat (127.0.0.1 only).

``twa-pin solve`` writes ``run.json`` (robot, tool, flange) and ``path.csv`` (the tool path in
the base frame) beside ``joints.csv`` (and ``scene.json``, the workcell, when it had one);
this command rebuilds the robot and the trajectory (and the cell) from them, starts a local
meshcat server on a free port, prints its URL and serves until Ctrl-C (or ``--seconds``),
then stops the server.
"""

from __future__ import annotations

import time
from pathlib import Path

from ..errors import FileFormatError, InputError, quote_name


def __getattr__(name: str):
    """``read_joints_csv`` (part of this module's API, with :func:`load_solved`) is
    :func:`twa_pin.twa.output.read_joints_csv`, imported on first use: building the parser
    (``twa-pin --help``) loads no numpy."""
    if name == "read_joints_csv":
        from ..twa.output import read_joints_csv

        return read_joints_csv
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


RUN_FILE = "run.json"
PATH_FILE = "path.csv"
JOINTS_FILE = "joints.csv"


def read_run_record(run_file: str | Path) -> dict:
    """The checked ``run.json`` of a solved folder.

    Keys: ``robot`` (catalogue name or resolved file path), ``robot_sha256`` (file robots),
    ``tool`` (the flange → tool transform, 4×4, or 6 numbers ``x y z roll pitch yaw``),
    ``flange`` (a frame name or null), ``method``.

    Raises:
        FileFormatError: not a bounded regular file, not UTF-8 JSON, not an object, a key
            missing or of the wrong type.
        InputError: the robot file changed since the run (SHA-256 mismatch).
    """
    import numpy as np

    from ..files import MAX_RUN_BYTES, parse_json, read_bounded

    run_file = Path(run_file)

    def error(why: str):
        if why == "no such file":
            return InputError(
                f"{quote_name(run_file)}: no such file (not a `twa-pin solve` output?)"
            )
        return FileFormatError(run_file, None, why)

    run, _ = parse_json(read_bounded(run_file, MAX_RUN_BYTES, error=error), str(run_file))
    if not isinstance(run, dict):
        raise FileFormatError(run_file, None, f"expected an object, got {type(run).__name__}")
    robot = run.get("robot")
    if not isinstance(robot, str) or not robot or "\x00" in robot:
        raise FileFormatError(run_file, None, "missing or not a robot name/path", "robot")
    tool = run.get("tool")
    if tool is not None:
        try:
            arr = np.asarray(tool, dtype=float)
        except (TypeError, ValueError, OverflowError):
            arr = np.zeros(0)
        if arr.shape not in ((6,), (4, 4)) or not np.all(np.isfinite(arr)):
            raise FileFormatError(
                run_file, None, "expected a 4x4 transform or 6 finite numbers", "tool"
            )
    for key in ("flange", "method", "robot_sha256"):
        if run.get(key) is not None and not isinstance(run[key], str):
            raise FileFormatError(run_file, None, "expected a string", key)
    digest = run.get("robot_sha256")
    if digest is not None:
        from ..files import sha256_file
        from ..model.dh import MAX_FILE_BYTES
        from ..model.urdf import MAX_URDF_BYTES

        now = sha256_file(robot, max(MAX_FILE_BYTES, MAX_URDF_BYTES))
        if now != digest:
            raise InputError(
                f"{quote_name(robot)}: the robot file changed since the run "
                f"(sha256 {now[:12]}… != {digest[:12]}… in {quote_name(run_file)})"
            )
    return run


def load_solved(out_dir: str | Path):
    """Robot and Result of a solved folder (see the module docstring)."""
    import numpy as np

    from ..model.robot import load_robot
    from ..paths.pathio import load_path
    from ..twa.evaluate import evaluate_trajectory

    out_dir = Path(out_dir)
    run = read_run_record(out_dir / RUN_FILE)
    tool = None if run.get("tool") is None else np.array(run["tool"], dtype=float)
    robot = load_robot(
        run["robot"], tool=tool, flange=run.get("flange"), package_map=run.get("package_map")
    )
    path = load_path(out_dir / PATH_FILE)
    from ..twa.output import read_joints_csv

    t, q = read_joints_csv(out_dir / JOINTS_FILE)
    if len(t) != len(path):
        raise InputError(f"{out_dir}: joints.csv has {len(t)} rows, path.csv {len(path)} points")
    if q.shape[1] != robot.n:
        raise InputError(
            f"{quote_name(out_dir)}: joints.csv has {q.shape[1]} joints, {robot.name} {robot.n}"
        )
    return robot, evaluate_trajectory(robot, path, q, run.get("method", "twa"))


def cmd_replay(args) -> int:
    from ..viz.meshcat import replay
    from .cell import read_cell_record

    robot, result = load_solved(args.dir)
    cell = read_cell_record(args.dir, robot)  # the workcell, when solve had one (#16)
    colliding = None
    if cell is not None:
        from ..workcell.report import clearance_along

        colliding = clearance_along(cell, result.q, result.t).colliding
    with replay(
        robot, result, open=args.open, port=args.port, cell=cell, colliding=colliding
    ) as viewer:
        print(f"meshcat replay of {args.dir} at {viewer.url} (Ctrl-C to stop)", flush=True)
        deadline = None if args.seconds is None else time.monotonic() + args.seconds
        while deadline is None or time.monotonic() < deadline:
            time.sleep(0.2)
    print("replay server stopped", flush=True)
    return 0


def register(sub) -> None:
    """Add ``replay`` to the ``twa-pin`` subcommands."""
    p = sub.add_parser("replay", help="serve a solved result live in meshcat (127.0.0.1)")
    p.add_argument("dir", help="output folder of `twa-pin solve`")
    p.add_argument("--port", type=int, help="web port [a free one]")
    p.add_argument("--open", action="store_true", help="open the default browser")
    p.add_argument("--seconds", type=float, help="stop after this many seconds [Ctrl-C]")
    p.set_defaults(func=cmd_replay)
