"""Performance a user feels (issue 15): whole commands, cost per path point, the start search,
scale and memory, the planner against a compiled baseline. Called by ``benchmarks/run.py``
(same process, same run, ratios only between figures of this run); ``python
benchmarks/bench_user.py`` prints them alone.

Definitions (each figure says what it includes):

* **floor**: ``computeJointJacobians`` + ``updateFramePlacements`` + ``getFrameJacobian`` of the
  TCP frame in ``LOCAL_WORLD_ALIGNED``, same robot, same process (µs per posture).
* **cost per path point**: the whole ``follow_path`` of a scenario with its own settings
  (``k`` included) from a given start, divided by its points: iterations, singular values,
  indices, records, the Result — everything but the start posture search.
* **end to end**: CPU time (user + sys, ``/usr/bin/time``) of the command as a child process,
  numba cache warm (the solve is run once before), against ``python -c "import pinocchio,
  numpy"`` in the same run; best of ``repeat``. Peak RSS from the same ``/usr/bin/time``.
* **start search**: CPU time of :func:`twa_pin.planning.start_posture.best_start_run` (seed IK,
  three candidates scored on the first turn, the global plan, the winner finished) against
  one ``follow_path`` of the whole path with the same settings.
* **scale**: ``twa-pin solve`` on a CSV saddle weld (the scenario's turn repeated, 1 mm) with
  ``--start seed``, every output written (CSV, JSON, four PNGs); measured at two sizes and
  extrapolated linearly to 1e6 points, the peak RSS phase by phase (:func:`scale`; the 1e6 run
  itself is too heavy for the shared machine).
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))
from harness import best_of, floor_us  # noqa: E402

SADDLE_TOOL = "0 0 -0.2 3.141592653589793 0 0"  # the scenario's tool as x y z roll pitch yaw


def _cpu(fn, repeat):
    """Best CPU time [s] of ``repeat`` calls (:func:`harness.best_of` on ``process_time``)."""
    return best_of(fn, repeat, time.process_time)


def cost_per_point(repeat=3) -> dict:
    """The saddle weld with its own settings: µs per path point with numba and with the numpy
    backend, and the floor, all CPU time in this process."""
    from twa_pin.scenarios import get_scenario
    from twa_pin.twa.follow import follow_path

    sc = get_scenario("m710_saddle_weld")
    robot = sc.make_robot()
    path = sc.full_path()
    opts = sc.follow_options()
    ref = follow_path(robot, path, None, **opts)
    q0 = ref.q[0]
    qs = np.vstack([q0, ref.q[:-1]])[:: max(1, len(path) // 400)]
    out = {"floor_us": floor_us(robot, qs, repeat * 3, time.process_time), "points": len(path)}
    out["iterations_per_point"] = float(ref.iterations.mean())
    env = os.environ.get("TWA_PIN_NUMBA")
    try:
        for backend, flag in (("numba", "1"), ("numpy", "0")):
            os.environ["TWA_PIN_NUMBA"] = flag
            follow_path(robot, path, q0, **opts)  # warm
            t = _cpu(lambda: follow_path(robot, path, q0, **opts), repeat)
            out[f"{backend}_us_per_point"] = t / len(path) * 1e6
            out[f"{backend}_vs_floor"] = out[f"{backend}_us_per_point"] / out["floor_us"]
    finally:
        if env is None:
            os.environ.pop("TWA_PIN_NUMBA", None)
        else:
            os.environ["TWA_PIN_NUMBA"] = env
    print(
        f"  saddle weld, own settings (k = {opts.get('k')}), {len(path)} points, "
        f"{out['iterations_per_point']:.2f} iterations/point: numba "
        f"{out['numba_us_per_point']:.1f} µs/pt = {out['numba_vs_floor']:.1f}× floor, numpy "
        f"{out['numpy_us_per_point']:.1f} µs/pt = {out['numpy_vs_floor']:.1f}× floor "
        f"(floor {out['floor_us']:.2f} µs)"
    )
    return out


def child(argv: list[str], cwd=None) -> dict:
    """CPU (user + sys) [s], wall [s] and peak RSS [MiB] of one child process, measured by
    ``/usr/bin/time`` (a fork of this big process would count its pages in the child's peak
    RSS; ``time`` is small)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    t0 = time.perf_counter()
    proc = subprocess.run(
        ["/usr/bin/time", "-f", "TWA_TIME %U %S %M", sys.executable, *argv], cwd=cwd, env=env,
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, check=False,
    )  # fmt: skip
    wall = time.perf_counter() - t0
    err = proc.stderr.decode()
    if proc.returncode not in (0, 4):
        raise RuntimeError(f"{argv} exited {proc.returncode}: {err[-400:]}")
    user, sys_, rss = err.rsplit("TWA_TIME", 1)[1].split()[:3]
    return {"cpu_s": float(user) + float(sys_), "wall_s": wall, "rss_mib": float(rss) / 1024}


def _best(argv, repeat, cwd=None) -> dict:
    rows = [child(argv, cwd) for _ in range(repeat)]
    return min(rows, key=lambda r: r["cpu_s"])


#: The bare import every end-to-end ratio is taken against, and the scenario's solve.
BARE_NAME = "bare import (python -c 'import pinocchio, numpy')"
SOLVE = ["-m", "twa_pin.cli", "solve", "--scenario", "m710_saddle_weld", "--force"]


def e2e_cases(tmp: Path) -> dict[str, list[str]]:
    """The commands of the end-to-end rows (argv after ``python``), outputs under ``tmp``."""
    return {
        BARE_NAME: ["-c", "import pinocchio, numpy"],
        "twa-pin --help": ["-m", "twa_pin.cli", "--help"],
        "solve --scenario m710_saddle_weld (plots)": [*SOLVE, "--out", str(tmp / "a")],
        "solve --scenario m710_saddle_weld --no-plots": [
            *SOLVE,
            "--out",
            str(tmp / "b"),
            "--no-plots",
        ],  # fmt: skip
    }


def print_ratios(out: dict) -> None:
    """Add ``x_import`` (CPU / the bare import's) to every row of ``out`` and print it."""
    base = out[BARE_NAME]["cpu_s"]
    for name, row in out.items():
        row["x_import"] = row["cpu_s"] / base
        print(
            f"  {name}: {row['cpu_s']:.2f} s CPU = {row['x_import']:.2f}× the bare import "
            f"({row['wall_s']:.2f} s wall, peak RSS {row['rss_mib']:.0f} MiB)"
        )


def end_to_end(repeat=2) -> dict:
    """Whole commands against the bare import (module docstring)."""
    cases = e2e_cases(Path(tempfile.mkdtemp(prefix="twa_e2e_")))
    child(cases["solve --scenario m710_saddle_weld (plots)"])  # warm the numba cache
    out = {name: _best(argv, repeat) for name, argv in cases.items()}
    print_ratios(out)
    return out


def start_search(repeat=2) -> dict:
    """CPU of the start search against one TWA run of the whole path (module docstring)."""
    from twa_pin.planning.start_posture import best_start_run
    from twa_pin.scenarios import get_scenario
    from twa_pin.twa.follow import follow_path

    sc = get_scenario("m710_saddle_weld")
    robot, path, opts = sc.make_robot(), sc.full_path(), {"method": "twa"}
    opts.update(sc.follow_options())
    q0, _ = best_start_run(robot, path, None, **opts)  # warm
    search = _cpu(lambda: best_start_run(robot, path, None, **opts), repeat)
    one = _cpu(lambda: follow_path(robot, path, q0, **opts), repeat)
    from twa_pin.planning.start_posture import global_start

    plan = _cpu(lambda: global_start(robot, path), repeat)
    row = {"search_s": search, "one_run_s": one, "global_plan_s": plan, "ratio": search / one}
    print(
        f"  start search {search:.3f} s CPU (of which the global plan {plan:.3f} s) = "
        f"{row['ratio']:.1f}× one TWA run of the whole path ({one:.3f} s)"
    )
    return row


def _saddle_csv(n: int, folder: Path) -> Path:
    from twa_pin.paths.pathio import write_path_csv
    from twa_pin.paths.toolpath import ToolPath
    from twa_pin.scenarios import get_scenario

    sc = get_scenario("m710_saddle_weld")
    turns = math.ceil(n / len(sc.path)) + 1
    p = sc.path.repeated(turns)
    f = folder / f"saddle_{n}.csv"
    write_path_csv(f, ToolPath(p.t[:n], p.p[:n], p.e[:n], None, "saddle"))
    return f


def scale(sizes=(20_000, 100_000)) -> dict:
    """``twa-pin solve`` on CSV saddle welds of ``sizes`` points, extrapolated to 1e6.

    The peak RSS is extrapolated phase by phase (:func:`bench_e2e.scale`: ``--verbose``
    reports each phase's own peak) and the largest phase is the estimate: a straight line
    through the whole process's two peaks misses a phase — reading the file — whose peak grows
    faster than the others' but is not the largest at the sizes measured."""
    import bench_e2e

    out = bench_e2e.scale(sizes)
    rows = []
    for n, _, row in out["runs"]:
        rows.append({**row, "points": n})
    a, b = rows[0], rows[-1]
    per = {k: (b[k] - a[k]) / (b["points"] - a["points"]) for k in ("cpu_s", "rss_mib")}
    worst = max(out["phases_1e6"], key=lambda k: out["phases_1e6"][k]["peak_mib"])
    extra = {"cpu_s": out["cpu_1e6_s"], "rss_mib": out["peak_1e6_mib"], "peak_phase": worst}
    return {
        "rows": rows,
        "per_point": per,
        "extrapolated_1e6": extra,
        "phases_1e6": out["phases_1e6"],
    }


def map_memory() -> dict:
    """Peak RSS of ``twa-pin map --scenario m710_saddle_weld --with-twa --with-global``."""
    tmp = Path(tempfile.mkdtemp(prefix="twa_map_"))
    argv = ["-m", "twa_pin.cli", "map", "--scenario", "m710_saddle_weld", "--with-twa",
            "--with-global", "--out", str(tmp / "m"), "--force"]  # fmt: skip
    try:
        row = child(argv)
    except RuntimeError as exc:
        print(f"  map: {exc}")
        return {"error": str(exc)[:200]}
    print(
        f"  map --with-twa --with-global: {row['cpu_s']:.1f} s CPU, peak RSS "
        f"{row['rss_mib']:.0f} MiB"
    )
    return row


def planner_vs_baseline() -> list[dict]:
    """The project's ladder search against benchmarks/baseline_ladder.py, same ladders."""
    import bench_planner
    from baseline_ladder import compare

    from twa_pin.scenarios import get_scenario

    rows = [compare(bench_planner.m710(), bench_planner.saddle_like_weld(720),
                    math.radians(5), 3, "720 points × 72 ψ (bench_planner's weld)")]  # fmt: skip
    sc = get_scenario("m710_saddle_weld")
    rows.append(compare(sc.make_robot(), sc.full_path(), math.radians(5), 1,
                        "m710_saddle_weld, full (3659 points × 72 ψ)"))  # fmt: skip
    return rows


def measure_all(quick=False) -> dict:
    sys.path.insert(0, str(HERE))
    out = {}
    print("\n== cost per path point (whole follow_path, own settings) ==")
    out["cost_per_point"] = cost_per_point(2 if quick else 3)
    print("\n== end to end (CPU of the command as a process, numba cache warm) ==")
    out["end_to_end"] = end_to_end(1 if quick else 2)
    print("\n== start posture search ==")
    out["start_search"] = start_search(1 if quick else 2)
    print("\n== scale (CSV saddle weld, --start seed, all outputs) ==")
    out["scale"] = scale((5_000, 20_000) if quick else (20_000, 100_000))
    print("\n== map memory ==")
    out["map"] = map_memory()
    print("\n== planner search against a compiled baseline (same ladder, IK shared) ==")
    out["planner_baseline"] = planner_vs_baseline()
    return out


if __name__ == "__main__":
    measure_all("--quick" in sys.argv)
