"""Write the notebooks of twa_pin (outputs stripped). Run: python notebooks/make_notebooks.py

The notebooks are committed without outputs; tests/test_notebooks.py executes every one.
"""

from __future__ import annotations

from pathlib import Path

import nbformat
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

HERE = Path(__file__).resolve().parent


def md(text):
    return new_markdown_cell(text.strip())


def code(text):
    return new_code_cell(text.strip())


QUICKSTART = [
    md("""
# twa_pin quickstart

A Fanuc M-710iC/50 welds the saddle curve where two pipes meet (thesis §3.5). The torch may
spin freely about its axis: the Twist Decomposition Approach (TWA) uses that spin to keep the
joints inside their limits. This notebook solves the weld without and with TWA, compares the
numbers, plots the joints and replays both trajectories side by side, inside the notebook.
"""),
    code("""
%matplotlib inline
import numpy as np
import twa_pin
from twa_pin.twa.follow import follow_path
from twa_pin.twa.result import results_table
from twa_pin.model.robot import catalogue, load_robot
from twa_pin.scenarios import get_scenario
from twa_pin.viz import plots

for name, text in catalogue().items():
    print(f"{name:16s} {text[:70]}")
"""),
    md(
        "The scenario gives the robot, the tool (flange → TCP, metres) and the tool path "
        "in the robot base frame; a coarser sampling keeps this notebook quick. A robot and "
        "a path show themselves as tables: the joints with their limits, the path's length "
        "and duration."
    ),
    code("""
sc = get_scenario("m710_saddle_weld", spacing=0.004)
path = sc.full_path()
robot = load_robot(sc.robot, tool=sc.tool)
print(sc.description[:400], "...")
robot
"""),
    code("""
path
"""),
    md(
        "`rmrc` (eq. 2.24) follows the full pose, the tool's x axis along the path; TWA "
        "(eq. 3.8) leaves the spin about the torch axis free. Several results side by side: "
        "`results_table`; one result alone shows the same table (`results['twa']`)."
    ),
    code("""
results = {m: follow_path(robot, path, sc.q0, method=m, w=sc.w) for m in ("rmrc", "twa")}
assert results["twa"].metrics()["within_limits"]
results_table(list(results.values()))
"""),
    md(
        "Joint 6 under `rmrc` winds up turn after turn and leaves its limits (red bands); "
        "TWA keeps every joint inside."
    ),
    code("""
plots.plot_joints(list(results.values()))
"""),
    md(
        "The replays, side by side in one output (meshcat's viewer, offline: the page is "
        "inside the notebook). Open *Open Controls → Animations* in a pane to play, pause "
        "and scrub; drag to orbit. Orange spheres: a joint within 5 % of a limit; blue line: "
        "the path; green: the TCP trace. One result alone: `results['twa'].show()`."
    ),
    code("""
from twa_pin.viz.meshcat import show_results

show_results([results["rmrc"], results["twa"]], height=440)
"""),
    md(
        "The same replay as a file to open in any browser: `export_html`; the live viewer "
        "for interactive work: `from twa_pin.viz.meshcat import replay; viewer = "
        "replay(robot, results['twa'])` starts meshcat on 127.0.0.1 and prints its URL; "
        "`viewer.close()` stops it."
    ),
    code("""
from twa_pin.viz.meshcat import export_html
html = export_html(robot, results["twa"], "quickstart_replay.html", max_frames=120)
print("wrote", html)
"""),
    md("""
## From plan to robot

Export the TWA trajectory for a controller: a ROS 2 bag holding one
`trajectory_msgs/JointTrajectory` (MCAP, joint names from the model) and the FANUC TP program
for this M-710iC/50, timed against the data-sheet joint speeds (re-timed along the path only
where a joint could not follow). Then read the bag back with `rosbags`. On the command line:
`twa-pin export DIR --to ros2-bag --out BAG` for a folder written by `twa-pin solve`.
"""),
    code("""
from twa_pin.export import export_solved, from_robot
from twa_pin.export.ros2 import read_bag

twa = results["twa"]
solved = from_robot(robot, twa.t, twa.q)
bag = export_solved(solved, "ros2-bag", "saddle_bag", force=True)
ls = export_solved(solved, "fanuc-ls", "saddle.ls", force=True)
tm = bag.timed
print(f"timing: {tm.mode}, {tm.duration:.1f} s (slowdown x{tm.slowdown:.2f}), "
      f"peak joint speed {tm.peaks[0]:.1%} of the limit")
msg = read_bag("saddle_bag")[0]
back = np.array([p.positions for p in msg.points])
print(msg.joint_names, back.shape, f"max |bag - solved| = {np.abs(back - twa.q).max():.1e} rad")
assert np.abs(back - twa.q).max() <= 1e-9
print(open("saddle.ls").read()[:300])
"""),
]

CH3 = [
    md("""
# Chapter 3 — the Twist Decomposition Approach

Twist projectors (eq. 3.6, Table 3.6) in `[v; ω]` order, and the three line-9 solvers of
Algorithm 3.1 on the PUMA 500 pipe weld (§3.3): RMRC (eq. 2.24), the augmented / virtual-joint
method (eqs 2.76–2.79) and TWA (eq. 3.8).
"""),
    code("""
%matplotlib inline
import numpy as np
from twa_pin.twa.projectors import TASKS, task_projector, twist_projector

e = np.array([0.0, 0.6, 0.8])
T = task_projector("spin_free", e)          # 3-D position + 2-D orientation: arc welding
perp = np.eye(6) - T
print("symmetric", np.allclose(T, T.T), " idempotent", np.allclose(T @ T, T),
      " T T⊥ = 0", np.allclose(T @ perp, 0), " rank", np.linalg.matrix_rank(T))
print(len({(t.rot_dim, t.trans_dim) for t in TASKS.values()}), "cases of Table 3.6")
"""),
    code("""
from twa_pin.twa.follow import follow_path
from twa_pin.twa.result import results_table
from twa_pin.model.robot import load_robot
from twa_pin.scenarios import get_scenario
from twa_pin.viz import plots

sc = get_scenario("puma_circle")
path = sc.full_path()
robot = load_robot(sc.robot, tool=sc.tool)
# eq. 3.17: the joint-limit term pulls toward θ0 of eq. 3.18 with W of eq. 3.10; h at every
# iteration (line 9 read literally), as the reproduction pages (docs/conventions.md): with the
# default, h once per point, these weights stop the circle at point 146 inside the limits
opts = dict(w=sc.w, q_ref=sc.q_ref, redundant_step="every")
runs = {m: follow_path(robot, path, sc.q0, method=m, **opts) for m in ("rmrc", "augmented", "twa")}
results_table(list(runs.values()))
"""),
    code("""
plots.plot_joints(list(runs.values()), labels=list(runs))
"""),
    md(
        "The three trajectories replayed side by side (offline, inside the notebook; "
        "*Open Controls → Animations* to play and scrub)."
    ),
    code("""
from twa_pin.viz.meshcat import show_results

show_results(list(runs.values()), height=380, max_frames=150)
"""),
    md(
        "Table 3.2's measurement: a fixed number of iterations per segment (20), then the "
        "mean position and orientation errors (eqs 3.19–3.23)."
    ),
    code("""
for m in ("augmented", "twa"):
    r = follow_path(robot, path, sc.q0, method=m, fixed_iterations=20, **opts)
    print(f"{m:10s} mean e_p {r.pos_error.mean():.3e} m   mean e_o {r.orient_error.mean():.3e} rad")
"""),
]

CH4 = [
    md("""
# Chapter 4 — joint limits and singularities

ω_mom, ω_cond and ω_ps (eqs 4.4–4.6), the singularity term with the θ_Ts latch (eq. 4.9),
and — beyond the thesis — the self-motion gradient of log ω_mom as the spin rate.
"""),
    code("""
%matplotlib inline
import numpy as np
from twa_pin.twa.follow import follow_path
from twa_pin.twa.result import results_table
from twa_pin.model.kinematics import singularity_indices, tcp_kinematics
from twa_pin.model.robot import load_robot
from twa_pin.scenarios import get_scenario
from twa_pin.viz import plots

from twa_pin.reproduce.ch3_4 import TOOL_CELL_CH4  # the 60° tool's cell of ch. 4's comparison

sc = get_scenario("m710_tool60", spacing=0.004, **TOOL_CELL_CH4)
path = sc.full_path()
robot = load_robot(sc.robot, tool=sc.tool)
idx = singularity_indices(tcp_kinematics(robot, robot.mid + 0.3)[1])
print(f"at mid-range + 0.3 rad: ω_mom {idx.mom:.3f}, ω_cond {idx.cond:.1f}, ω_ps {idx.ps:.2f}")
"""),
    code("""
cases = {
    "joint limits only": dict(k=0.0),
    "eq. 4.9 (θ_Ts pull)": dict(k=0.01),
    "grad log ω_mom": dict(k=0.2, singularity_task="grad_log_mom"),
}
runs = {
    label: follow_path(robot, path, sc.q0, method="twa", w=0.01, **kw)
    for label, kw in cases.items()
}
results_table(list(runs.values()), labels=list(runs))
"""),
    code("""
plots.plot_indices(list(runs.values()), labels=list(runs))
"""),
    code("""
plots.plot_sub_displacements(runs["eq. 4.9 (θ_Ts pull)"])
"""),
]

BEYOND = [
    md("""
# Beyond the thesis

The thesis's future work (§7.3, SPEC §5) in one notebook: the global planner over the free
spin ψ and the redundancy map it lives on, the choice of the start posture, TWA on a 7-DOF
Panda (intrinsic + functional redundancy) and on a UR5 (no spherical wrist), IWS on both, and
a symmetric part in pick-and-place, where the free axis belongs to the part. Coarse samples
keep it under a minute.
"""),
    code("""
%matplotlib inline
import math
import numpy as np
from IPython.display import Markdown
from twa_pin.twa.follow import follow_path
from twa_pin.planning.planner import plan_global
from twa_pin.planning.redundancy_map import redundancy_map
from twa_pin.viz.plots import plot_redundancy_map
from twa_pin.model.robot import load_robot
from twa_pin.scenarios import get_scenario

sc = get_scenario("m710_saddle_weld", spacing=0.02, turns=1)
robot = load_robot(sc.robot, tool=sc.tool)
path = sc.path
twa = follow_path(robot, path, sc.q0, method="twa", w=sc.w)
plan = plan_global(robot, path, psi_step=math.radians(15))
for name, res in (("TWA", twa), ("global", plan.result)):
    m = res.metrics()
    print(f"{name:7s} within limits {m['within_limits']}  min distance to limits "
          f"{m['min_distance_to_limits']:.3f} rad  max joint speed "
          f"{math.degrees(m['max_joint_speed']):.1f} deg/s")
plan
"""),
    md(
        "The redundancy map: for every path point and spin ψ, the best distance to the joint "
        "limits over the IK branches; the lines are the ψ that TWA and the global plan follow "
        "(`twa-pin map … --with-twa --with-global` writes the same figure)."
    ),
    code("""
rmap = redundancy_map(robot, path, psi_step=math.radians(15))
plot_redundancy_map(rmap, {"TWA": twa, "global": plan.result}, field="limit_distance")
"""),
    md(
        "Where to start (thesis §7.3): the 5-DOF IK seed search, the posture after one turn, "
        "the global plan's start — each scored by the TWA trajectory it leads to "
        "(`twa_pin.planning.start_posture`, the ranking rule is in its docstring)."
    ),
    code("""
from twa_pin.planning.start_posture import compare_start_postures

two_turns = get_scenario("m710_saddle_weld", spacing=0.02).full_path()
cmp_ = compare_start_postures(robot, two_turns, w=sc.w, global_points=60,
                              global_psi_step=math.radians(15))
Markdown(cmp_.markdown())
"""),
    md(
        "A 7-DOF Panda welds a circle with a tilted torch: TWA's generalised step adds the "
        "null-space motion `(1 − J⁺J)h` of the intrinsic redundancy; the full-pose baselines "
        "wind joint 7 up. The last row measures the self-motion actually used."
    ),
    code("""
import sys
from pathlib import Path
import twa_pin
# the future-work examples live in examples/ beside the package (a source checkout)
sys.path.insert(0, str(Path(twa_pin.__file__).resolve().parents[1] / "examples"))
from future_work import (methods_table, panda_weld_example, part_spin,
                         pick_and_place_example, ur5_weld_example)

panda = panda_weld_example(points_per_turn=40)
print("IWS (J⁺[0; e]) picks joints", panda.iws[0])
Markdown(methods_table(panda))
"""),
    code("""
ur5 = ur5_weld_example(points_per_turn=40)
print("IWS (J⁺[0; e]) picks joints", ur5.iws[0])
Markdown(methods_table(ur5))
"""),
    md(
        "Pick-and-place of a cylinder held by its rim: the robot's TCP frame is the part "
        "frame (`load_robot('panda', tool=part_tool_transform())`), so TWA's twist projector "
        "leaves the spin about the **part** axis free. The full-pose baselines carry the part "
        "without turning it and leave the joint limits."
    ),
    code("""
pick = pick_and_place_example(points=61)
for m in pick.runs:
    print(f"{m:5s} part spin range {math.degrees(np.ptp(part_spin(pick, m))):6.1f} deg")
Markdown(methods_table(pick))
"""),
    code("""
from twa_pin.viz import plots
plots.plot_joints([r.result for r in pick.runs.values()], labels=list(pick.runs))
"""),
]


def write(name: str, cells) -> Path:
    nb = new_notebook(cells=cells)
    for i, cell in enumerate(nb.cells):
        cell["id"] = f"{Path(name).stem}-{i}"  # stable ids: regeneration does not churn git
    nb.metadata["kernelspec"] = {
        "name": "python3",
        "display_name": "Python 3",
        "language": "python",
    }
    path = HERE / name
    nbformat.write(nb, str(path))
    return path


CH5 = [
    md("""
# Chapter 5 — self-adaptation of the weights

Algorithm 4.1: identify the two most sensitive weights (IWS, §5.3.2), score a trajectory
(JTPEA, Fig. 5.1) and search the two weights by the 2-D direct search of §5.3.4 (LSM).
"""),
    code("""
%matplotlib inline
import numpy as np
from twa_pin.adapt import jtpea, lsm
from twa_pin.adapt.iws import iws
from twa_pin.adapt.self_adaptation import self_adapt
from twa_pin.scenarios import scenario_task

# IWS: the angle between the tool axis and e6 decides which joints matter (three cases)
for name in ("m710_rectangle_perp", "m710_saddle_weld", "m16_tilted_tool"):
    task, sc = scenario_task(name, stride=20, turns=1)
    rep = iws(task.robot)
    angle = np.degrees(rep.angle)
    print(f"{name:20s} {rep.case:13s} angle {angle:5.1f} deg -> joints {rep.joints}")
"""),
    md("LSM on a known convex function: it must land on the minimum."),
    code("""
res = lsm.line_search_2d(lambda x: (x[0] - 0.3) ** 2 + 2 * (x[1] - 0.1) ** 2, [0.05, 0.05])
print(res.x, res.stopped, res.evals, "evaluations")
"""),
    md("Algorithm 4.1 end to end on the M-16iB with the tilted tool (every 10th point)."),
    code("""
task, sc = scenario_task("m16_tilted_tool", stride=10, turns=1)
adapted = self_adapt(task, progress=False)
adapted
"""),
    md("The trial log (`adapted.trials_csv()`) has one row per TWA run of the search."),
    code("""
print("\\n".join(adapted.trials_csv().splitlines()[:4]))
"""),
]

CH6 = [
    md("""
# Chapter 6 — dynamic adaptation of the weights

The weights follow the posture along the path: δ, the distance to the nearer limit
(eq. 6.1), and β, the angle between each joint axis and the tool axis (eq. 6.2), feed the
adapting functions of eqs 6.9–6.12, which give w and k at every point (eqs 6.7–6.8).
"""),
    code("""
%matplotlib inline
import numpy as np
from twa_pin.adapt import dynamic
from twa_pin.scenarios import scenario_task
from twa_pin.viz import plots

task, sc = scenario_task("m710_tool60", stride=8, turns=1)
task.ready()
print(sc.description[:300], "...")
lower, upper = task.robot.lower, task.robot.upper
print("δ at the start posture:", np.round(dynamic.delta_distances(task.q0, lower, upper), 3))
"""),
    code("""
out = dynamic.dynamic_adapt(task, max_rounds=2)
res = out.result
assert np.all(np.isfinite(res.weights)) and np.all(res.weights >= 0)
print("w along the path: min", res.weights.min(), "max", res.weights.max())
out
"""),
    code("""
plots.plot_sub_displacements(res)
"""),
    md("The adapted trajectory, replayed inside the notebook (the result keeps its robot)."),
    code("""
res.show(max_frames=150)
"""),
]

WORKCELL = [
    md("""
# The workcell — the saddle weld with its pipes (#16)

The torch welds where two pipes meet; nothing in the thesis knows the pipes. Here the
scenario's cell (`Scenario.scene`: the 400 mm and 250 mm pipes, the floor, the torch) is
checked at every point with Pinocchio's `GeometryModel` and coal: robot ↔ scene, tool ↔ scene,
self. Then a small obstacle case shows the clearance task of TWA and the global planner
avoiding what RMRC and plain TWA hit.
"""),
    code("""
import numpy as np
from twa_pin.scenarios import get_scenario
from twa_pin.twa.follow import follow_path
from twa_pin.viz import plots
from twa_pin.workcell import Workcell, clearance_along

sc = get_scenario("m710_saddle_weld", spacing=0.01, turns=1)
robot = sc.make_robot()
cell = Workcell(robot, sc.scene, part_frame=sc.part_frame)
print(cell.describe())
result = follow_path(robot, sc.path, sc.q0, **sc.follow_options())
report = clearance_along(cell, result.q, result.t, margin=0.02)
m = report.metrics()
print("min clearance [m]:", {k: v for k, v in m["min_clearance"].items() if k != "per_object"})
print("per object [m]:", m["min_clearance"]["per_object"])
print(m["collisions"], "of", len(result), "points in collision; first:", m["first_collision"])
"""),
    md(
        "As reconstructed, the M-710's forearm passes through the branch pipe for part of the "
        "turn: the failure the workcell exists to catch. The TCP is on axis 6, so the spin "
        "moves joint 6 only and cannot move the forearm away."
    ),
    code("""
plots.plot_clearance(report, title="saddle weld: clearance")
"""),
    code("""
from twa_pin.viz.meshcat import export_html
page = export_html(robot, result, "workcell_replay.html", max_frames=120, cell=cell,
                   colliding=report.colliding)
print("open", page, "in a browser: the pipes, and red markers where the arm collides")
"""),
    md("An obstacle the spin can avoid: a 3 cm post where the PUMA's flange passes."),
    code("""
from twa_pin.model.kinematics import tcp_kinematics
from twa_pin.paths.toolpath import ToolPath
from twa_pin.planning.planner import plan_global
from twa_pin.twa.clearance import ClearanceTask
from twa_pin.workcell import scene_from_dict
import pinocchio as pin

puma = get_scenario("puma_circle")
probot = puma.make_robot()
pose, _ = tcp_kinematics(probot, puma.q0)
s = np.linspace(0.0, 1.0, 41)
line = ToolPath(20 * s, pose.translation + s[:, None] * [0.2, -0.1, 0.0],
                np.tile(pose.rotation[:, 2], (41, 1)), np.tile(pose.rotation[:, 0], (41, 1)))
plain = follow_path(probot, line, puma.q0, w=0.0)
pin.framesForwardKinematics(probot.model, probot.data, plain.q[20])
centre = probot.data.oMf[probot.flange_frame].translation
post = {"name": "post", "shape": "sphere", "radius": 0.03, "pose": [*centre, 0, 0, 0]}
pcell = Workcell(probot, scene_from_dict({"objects": [post], "tool": {"radius": 0.01}}))
task = ClearanceTask(pcell, margin=0.05, weight=10.0)
runs = {
    "rmrc": follow_path(probot, line, puma.q0, method="rmrc"),
    "twa": plain,
    "twa + clearance": follow_path(probot, line, puma.q0, w=0.0, clearance=task),
    "global + clearance": plan_global(probot, line, clearance=task).result,
}
for name, r in runs.items():
    mm = clearance_along(pcell, r.q, r.t).metrics()
    print(f"{name:18s} collisions {mm['collisions']:2d}   min clearance to the post "
          f"{1000 * mm['min_clearance']['per_object']['post']:+6.1f} mm")
"""),
]


NOTEBOOKS = {
    "quickstart.ipynb": QUICKSTART,
    "ch3_twa.ipynb": CH3,
    "ch4_singularities.ipynb": CH4,
    "ch5_self_adaptation.ipynb": CH5,
    "ch6_dynamic_adaptation.ipynb": CH6,
    "beyond_thesis.ipynb": BEYOND,
    "workcell.ipynb": WORKCELL,
}

if __name__ == "__main__":
    for name, cells in NOTEBOOKS.items():
        print("wrote", write(name, cells))
