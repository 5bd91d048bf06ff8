"""The global plan's quality before and after its continuous ψ refinement (#15, target 5).

One table, two scenarios, each trajectory scored by the same code (:meth:`Result.metrics`):

* **(a) milling** — ``m16_sphere_milling`` with ``turns=1`` (M-16iB, the thesis's sphere-edge
  milling, one turn of 200 points at 0.25 s). TWA from the scenario's start (the posture
  reaching the first point nearest θ₀ = 0, as the thesis) leaves the joint limits there. The
  two-turn default has **no** grid plan within the model's joint-speed limits (3.14 rad/s):
  the dynamic programme finds no rung reachable at point 225, where the second turn would have
  to unwind joint 4; the one-turn task is the milling where a plan exists. Criterion: the
  refined plan within limits, and its smallest distance to the limits ≥ 0.8 × the grid plan's.
  Beside it, **TWA from the refined plan's start**: a "refinement" that reruns TWA from there
  leaves the limits, so it would fail (a).
* **(b) saddle** — ``m710_saddle_weld`` as the scenario has it (two turns, 1 mm spacing).
  TWA twice: with the scenario's w and k = 0.01 (its singularity latch makes joint 6 jump,
  522 deg/s for one step) and with k = 0 (no jump: the stricter baseline). Criterion: the
  refined plan's largest joint speed and joint-6 range ≤ 1.1 × the better TWA row's, metric by
  metric.

Columns: largest joint speed [deg/s] (:meth:`Result.metrics`, central differences), joint-6
range max − min [rad], smallest distance to a joint limit [rad], within limits, largest ω_ps
(eq. 4.6), wall time [s]: TWA ``follow_path``; the grid plan ``plan_global(refine=False)``
(IK ladder + search); the refined plan that plus ``refine_plan`` (the refinement alone in
brackets). Plans: ψ every 5°, the model's joint-speed limits.

A sensitivity block reruns the refinement alone on the saddle's grid plan with the
singularity weight ν ∈ {0, 1e-3 (default), 1e-2}: ν = 0 reaches the lowest speeds and joint-6
range but slides toward the wrist singularity (ω_ps far above TWA's); the default was picked
from these rows (the ν = 1e-2 row misses (b)'s joint-6 bound), which is said in the output.

Run: ``python benchmarks/bench_refine.py`` (about two minutes: the saddle's grid plan is most
of it); ``--quick``: the saddle at 1 cm spacing and ψ every 10°.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from twa_pin.errors import UnreachablePoint
from twa_pin.planning.planner import plan_global, refine_plan
from twa_pin.scenarios import get_scenario
from twa_pin.twa.follow import follow_path
from twa_pin.twa.posture import initial_posture


def _twa(robot, path, q0, sc, singularity=True):
    opts = sc.follow_options()
    if not singularity:
        opts.pop("k", None)
    t0 = time.perf_counter()
    try:
        res = follow_path(robot, path, q0, method="twa", **opts)
    except UnreachablePoint as exc:
        res = exc.partial
    return res, time.perf_counter() - t0


def _row(scenario, label, res, seconds, note=""):
    m = res.metrics()
    return {
        "scenario": scenario,
        "planner": label,
        "points": len(res),
        "max_joint_speed_deg_s": math.degrees(m["max_joint_speed"]),
        "joint6_range_rad": float(np.ptp(res.q[:, 5])),
        "min_distance_to_limits_rad": m["min_distance_to_limits"],
        "within_limits": bool(m["within_limits"]),
        "max_omega_ps": float(np.max(res.ps)),
        "time_s": seconds,
        "note": note,
    }


def _case(scenario, params, psi_step, with_twa_from_plan):
    sc = get_scenario(scenario, **params)
    robot = sc.make_robot()
    path = sc.full_path()
    q0 = sc.q0 if sc.q0 is not None else initial_posture(robot, path)
    twa, t_twa = _twa(robot, path, q0, sc)
    twa_rows = [_row(scenario, "TWA", twa, t_twa, "the scenario's w, k")]
    if sc.k is not None:  # the singularity term's latch costs TWA a joint-6 spike: both rows
        res, t = _twa(robot, path, q0, sc, singularity=False)
        twa_rows.append(_row(scenario, "TWA, k = 0", res, t, "the scenario's w, no k"))
    t0 = time.perf_counter()
    plan = plan_global(robot, path, psi_step=psi_step, refine=False)
    t_plan = time.perf_counter() - t0
    ref = refine_plan(robot, path, plan)
    info = ref.stats.extra["refine"]
    rows = [
        *twa_rows,
        _row(scenario, "grid plan", plan.result, t_plan, f"{plan.stats.nodes} rungs"),
        _row(
            scenario,
            "refined plan",
            ref.result,
            t_plan + info["time"],
            f"(+{info['time']:.2f} s) {info['iterations']} it., {info['reason']}",
        ),
    ]
    if with_twa_from_plan:
        res, t = _twa(robot, path, ref.result.q[0], sc)
        rows.append(_row(scenario, "TWA from the refined start", res, t, "a rerun, not a plan"))
    return rows, (robot, path, plan)


def _sensitivity(robot, path, plan, weights=(0.0, 1e-3, 1e-2)):
    rows = []
    for nu in weights:
        ref = refine_plan(robot, path, plan, singularity_weight=nu)
        info = ref.stats.extra["refine"]
        rows.append(_row("m710_saddle_weld", f"refined, ν = {nu:g}", ref.result, info["time"],
                         f"refinement only, {info['iterations']} it."))  # fmt: skip
    return rows


def _print(rows):
    head = (
        f"{'scenario':20s} {'planner':28s} {'pts':>5s} {'max speed':>10s} {'J6 range':>9s} "
        f"{'min dist':>9s} {'within':>6s} {'max ω_ps':>9s} {'time [s]':>9s}  note"
    )
    print(head)
    print(f"{'':20s} {'':28s} {'':5s} {'[deg/s]':>10s} {'[rad]':>9s} {'[rad]':>9s}")
    for r in rows:
        print(
            f"{r['scenario']:20s} {r['planner']:28s} {r['points']:5d} "
            f"{r['max_joint_speed_deg_s']:10.2f} {r['joint6_range_rad']:9.3f} "
            f"{r['min_distance_to_limits_rad']:9.4f} {str(r['within_limits']):>6s} "
            f"{r['max_omega_ps']:9.2f} {r['time_s']:9.2f}  {r['note']}"
        )


def criteria(rows) -> list[str]:
    """The two criteria of target 5, each a line that says met / MISSED with its numbers."""
    by = {(r["scenario"], r["planner"]): r for r in rows}
    out = []
    mill = "m16_sphere_milling"
    twa, plan, ref = (by[(mill, k)] for k in ("TWA", "grid plan", "refined plan"))
    ratio = ref["min_distance_to_limits_rad"] / plan["min_distance_to_limits_rad"]
    ok = ref["within_limits"] and not twa["within_limits"] and ratio >= 0.8
    out.append(
        f"(a) milling: TWA within limits {twa['within_limits']}, refined {ref['within_limits']}, "
        f"refined/grid min distance {ratio:.2f} (≥ 0.80): {'met' if ok else 'MISSED'}"
    )
    rerun = by.get((mill, "TWA from the refined start"))
    if rerun is not None:
        out.append(
            f"    TWA rerun from the refined start: within limits {rerun['within_limits']} "
            f"({'would fail' if not rerun['within_limits'] else 'would pass'} (a))"
        )
    sad = "m710_saddle_weld"
    twas = [r for r in rows if r["scenario"] == sad and r["planner"].startswith("TWA")]
    ref = by[(sad, "refined plan")]
    # against the better TWA row on each metric
    rs = ref["max_joint_speed_deg_s"] / min(r["max_joint_speed_deg_s"] for r in twas)
    r6 = ref["joint6_range_rad"] / min(r["joint6_range_rad"] for r in twas)
    ok = rs <= 1.1 and r6 <= 1.1
    out.append(
        f"(b) saddle: refined / best TWA row: max joint speed {rs:.2f}, joint-6 range {r6:.2f} "
        f"(each ≤ 1.10): {'met' if ok else 'MISSED'}"
    )
    return out


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="saddle at 1 cm, ψ every 10°")
    args = ap.parse_args(argv)
    step = math.radians(10.0 if args.quick else 5.0)
    rows, _ = _case("m16_sphere_milling", {"turns": 1}, step, True)
    saddle_params = {"spacing": 0.01} if args.quick else {}
    more, (robot, path, plan) = _case("m710_saddle_weld", saddle_params, step, False)
    rows += more
    _print(rows)
    lines = criteria(rows)
    for line in lines:
        print(line)
    print("\nsensitivity: the refinement's singularity weight ν on the saddle's grid plan")
    sens = _sensitivity(robot, path, plan)
    _print(sens)
    print("the default ν = 1e-3 was chosen from these rows")
    return {"rows": rows, "criteria": lines, "sensitivity": sens}


if __name__ == "__main__":
    main()
