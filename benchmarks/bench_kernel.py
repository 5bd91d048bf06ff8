"""Cost per path point of the saddle weld, kernel by kernel (issue 15, target 1), with the
floor in the same process: ``python benchmarks/bench_kernel.py [--quick]``.

Rows (CPU time, best of repeats, the whole ``follow_path`` of ``m710_saddle_weld`` with its own
settings w = k = 0.01 from a fixed start, divided by its points; the start search excluded):

* **numba, compiled chain** (the default with numba): the stretch core evaluates the serial
  chain's kinematics itself, one compiled call per 256 points;
* **numba, Pinocchio pass** (``TWA_PIN_CHAIN=0``): the point core called once per iteration,
  ``computeFrameJacobian`` + ``updateFramePlacement`` from Python between calls;
* **numpy** (``TWA_PIN_NUMBA=0``): the python-float core, LAPACK through numpy.linalg.

Where the time goes: each row is also run with w = k = 0 at exactly 2 and 4 iterations a
point: neither takes singular values per iteration (the latch stays off), so the two give the
cost of an iteration without them and the fixed cost of a point
(``cost = fixed + per_iteration × iterations``); the remainder of the own-settings run is the
singular values and latch of its iterations. Iterations: 2.00 a point with the secondary term
on the first iteration only (``redundant_step="first"``, the default); with it at every
iteration (``"every"``) the saddle took 5.17 — the redundant spin of every correction (about
1e-3 rad) moves the TCP, 0.30 m off joint 6's axis, by a second-order ≈ ½ s² · 0.3 m ≈ 1e-7 m
= ``tol_pos``, so the error stalled at the tolerance until the net redundant step shrank.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from harness import best_of, floor_us  # noqa: E402

ROWS = (
    ("numba, compiled chain", {"TWA_PIN_NUMBA": "1", "TWA_PIN_CHAIN": "1"}),
    ("numba, Pinocchio pass", {"TWA_PIN_NUMBA": "1", "TWA_PIN_CHAIN": "0"}),
    ("numpy (no numba)", {"TWA_PIN_NUMBA": "0", "TWA_PIN_CHAIN": "1"}),
)


def _with_env(env: dict, fn):
    old = {k: os.environ.get(k) for k in env}
    os.environ.update(env)
    try:
        return fn()
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def kernel_costs(repeat: int = 3, quick: bool = False) -> dict:
    """µs per path point of each row of :data:`ROWS`, with and without the redundant term,
    the floor, iterations per point, and the fixed / per-iteration split."""
    from twa_pin.scenarios import get_scenario
    from twa_pin.twa.follow import follow_path

    sc = get_scenario("m710_saddle_weld")
    robot = sc.make_robot()
    path = sc.full_path()
    opts = sc.follow_options()
    bare = {**opts, "w": 0.0, "k": 0.0}
    first = follow_path(robot, path, None, **opts)
    q0 = first.q[0]
    qs = np.vstack([q0, first.q[:-1]])[:: max(1, len(path) // 400)]
    out = {"points": len(path), "floor_us": floor_us(robot, qs, repeat * 3, time.process_time)}
    own = follow_path(robot, path, q0, **opts)
    free = follow_path(robot, path, q0, **bare)
    out["iterations"] = {
        "own": float(own.iterations.mean()),
        "w=k=0": float(free.iterations.mean()),
    }
    out["iterations"]["k=0"] = float(
        follow_path(robot, path, q0, **{**opts, "k": 0.0}).iterations.mean()
    )
    out["histogram_own"] = np.bincount(own.iterations).tolist()
    rows = {}
    for name, env in ROWS:
        if quick and name.startswith("numba, Pin"):
            continue

        def measure(o=opts):
            follow_path(robot, path, q0, **o)  # warm (numba compile cache, imports)
            return best_of(lambda: follow_path(robot, path, q0, **o), repeat, time.process_time)

        t_own = _with_env(env, measure) / len(path) * 1e6
        t_k0 = _with_env(env, lambda: measure({**opts, "k": 0.0})) / len(path) * 1e6
        t_free = _with_env(env, lambda: measure(bare)) / len(path) * 1e6
        n1 = out["iterations"]["own"]
        # w = k = 0 at exactly 2 and 4 iterations a point (no singular values per iteration,
        # the latch off): the cost of an iteration without them and the fixed cost of a point
        # (one SVD for its record, the record, the Result); the rest of the own-settings run
        # is the singular values and latch of its iterations. (With h once per point every
        # run here takes 2.00 iterations a point, so the k = 0 / w = k = 0 runs cannot split it.)
        t_2 = _with_env(env, lambda: measure({**bare, "fixed_iterations": 2})) / len(path) * 1e6
        t_4 = _with_env(env, lambda: measure({**bare, "fixed_iterations": 4})) / len(path) * 1e6
        per_it = (t_4 - t_2) / 2.0
        fixed = t_2 - 2.0 * per_it
        rows[name] = {
            "us_per_point": t_own,
            "vs_floor": t_own / out["floor_us"],
            "us_per_point_k0": t_k0,
            "us_per_point_w0k0": t_free,
            "us_per_iteration_no_svd": per_it,
            "fixed_us_per_point": fixed,
            "svd_latch_us_per_point": t_own - fixed - per_it * n1,
        }
    out["rows"] = rows
    return out


def print_rows(out: dict) -> None:
    fl = out["floor_us"]
    it = out["iterations"]
    print(f"floor (computeJointJacobians + updateFramePlacements + getFrameJacobian LWA): "
          f"{fl:.3f} µs")  # fmt: skip
    print(f"iterations per point: own settings {it['own']:.2f}, k = 0 {it['k=0']:.2f}, "
          f"w = k = 0 {it['w=k=0']:.2f}")  # fmt: skip
    print(f"histogram (own settings, index = iterations): {out['histogram_own']}")
    print(f"{'kernel':24s} {'µs/pt':>7s} {'× floor':>7s} {'k=0':>7s} {'w=k=0':>7s} "
          f"{'µs/iter':>7s} {'fixed':>7s} {'SVD+latch':>9s}")  # fmt: skip
    for name, r in out["rows"].items():
        print(f"{name:24s} {r['us_per_point']:7.2f} {r['vs_floor']:7.1f} "
              f"{r['us_per_point_k0']:7.2f} {r['us_per_point_w0k0']:7.2f} "
              f"{r['us_per_iteration_no_svd']:7.2f} {r['fixed_us_per_point']:7.2f} "
              f"{r['svd_latch_us_per_point']:9.2f}")  # fmt: skip
    print("(µs/pt of the own settings, of k = 0 and of w = k = 0; µs/iter: an iteration without "
          "singular values; fixed: per point (its record's SVD, the record, the Result); "
          "SVD+latch: the own run's remainder per point)")  # fmt: skip


def markdown(out: dict) -> list[str]:
    """The RESULTS.md section of these rows."""
    it = out["iterations"]
    md = [
        "",
        "## Cost per path point by kernel (issue 15, benchmarks/bench_kernel.py)",
        "",
        "The saddle weld's whole `follow_path` (own settings w = k = 0.01, fixed start), CPU "
        "µs per point, best of repeats, the floor in the same process "
        f"({out['floor_us']:.2f} µs). Iterations per point: {it['own']:.2f} (own), "
        f"{it['k=0']:.2f} (k = 0), {it['w=k=0']:.2f} (w = k = 0). *µs/iter*: an iteration "
        "without singular values (w = k = 0 at 2 and 4 fixed iterations a point); *fixed*: "
        "per point (the record's SVD, the record, the Result); *SVD + latch*: the rest of "
        "the own run. "
        "*compiled chain*: the stretch core evaluates the arm's kinematics itself (from the "
        "Pinocchio model's numbers, pinned to Pinocchio by tests); *Pinocchio pass*: "
        "`TWA_PIN_CHAIN=0`, Pinocchio called from Python at every iteration.",
        "",
        "| kernel | µs / point | × floor | µs / iter | fixed µs / point | SVD + latch µs / point |",
        "|---|---|---|---|---|---|",
    ]
    for name, r in out["rows"].items():
        md.append(
            f"| {name} | {r['us_per_point']:.1f} | {r['vs_floor']:.1f} | "
            f"{r['us_per_iteration_no_svd']:.2f} | {r['fixed_us_per_point']:.1f} | "
            f"{r['svd_latch_us_per_point']:.1f} |"
        )
    return md


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    quick = "--quick" in argv
    print(f"load average {os.getloadavg()}")
    print_rows(kernel_costs(2 if quick else 3, quick))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
