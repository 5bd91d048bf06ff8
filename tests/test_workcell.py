"""The workcell (#16): scene files, coal distances against analytic values and coal's own
queries, the contact-length exclusion, the clearance task and the planner avoiding an
obstacle that rmrc and plain TWA hit, and the CLI's exits."""

from __future__ import annotations

import json
import math
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin
import pytest

from twa_pin import cli
from twa_pin.model.kinematics import tcp_kinematics
from twa_pin.paths.pathio import write_path_csv
from twa_pin.paths.toolpath import ToolPath
from twa_pin.planning.planner import plan_global
from twa_pin.scenarios import SCENARIOS, get_scenario
from twa_pin.twa.clearance import ClearanceTask, clearance_penalty, clearance_term
from twa_pin.twa.follow import follow_path
from twa_pin.workcell import (
    SceneFileError,
    Workcell,
    clearance_along,
    load_scene,
    scene_from_dict,
)


@pytest.fixture(autouse=True)
def no_plots(monkeypatch):
    """The standard plots are not what these tests are about (the clearance plot stays)."""
    import twa_pin.viz.plots

    monkeypatch.setattr(twa_pin.viz.plots, "save_standard_plots", lambda result, out: [])


@pytest.fixture(scope="module")
def puma():
    sc = get_scenario("puma_circle")
    return sc.make_robot(), sc.q0


def _flange_position(robot, q) -> np.ndarray:
    pin.framesForwardKinematics(robot.model, robot.data, q)
    return robot.data.oMf[robot.flange_frame].translation.copy()


def _pair(cell: Workcell, a: str, b: str) -> int:
    for i, name in enumerate(cell.pair_names):
        if set(name.split("|")) == {a, b}:
            return i
    raise AssertionError(f"no pair {a}|{b} in {cell.pair_names}")


# --------------------------------------------------------------------------- distances


def test_primitive_distances_match_analytic_values(puma, rng):
    """A 3 cm ball carried on the flange against a sphere, a box, a cylinder and a capsule:
    coal's signed distances through the workcell equal the closed forms, penetration
    included (negative)."""
    robot, q0 = puma
    c0 = _flange_position(robot, q0)
    rz = pin.rpy.rpyToMatrix(0.0, 0.0, 0.4)
    objects = [
        {"name": "ball", "shape": "sphere", "radius": 0.03, "frame": "flange"},
        {"name": "s", "shape": "sphere", "radius": 0.05, "pose": [*(c0 + [0.12, 0, 0]), 0, 0, 0]},
        {"name": "b", "shape": "box", "size": [0.1, 0.2, 0.06],
         "pose": [*(c0 + [0, 0.2, 0]), 0, 0, 0]},
        {"name": "c", "shape": "cylinder", "radius": 0.04, "length": 0.3,
         "pose": [*(c0 + [0, 0, -0.15]), 0, 0, 0.4]},
        {"name": "k", "shape": "capsule", "radius": 0.02, "length": 0.2,
         "pose": [*(c0 + [-0.1, -0.1, 0]), 0, 0, 0]},
    ]  # fmt: skip
    cell = Workcell(robot, scene_from_dict({"objects": objects, "tool": None}))

    def analytic(c):
        d = {"s": np.linalg.norm(c - (c0 + [0.12, 0, 0])) - 0.05 - 0.03}
        local = c - (c0 + [0, 0.2, 0])
        outside = np.maximum(np.abs(local) - [0.05, 0.1, 0.03], 0.0)
        inside = np.min([0.05, 0.1, 0.03] - np.abs(local))
        d["b"] = (np.linalg.norm(outside) if outside.any() else -inside) - 0.03
        loc = rz.T @ (c - (c0 + [0, 0, -0.15]))
        radial, axial = math.hypot(loc[0], loc[1]), abs(loc[2])
        if axial <= 0.15:
            d["c"] = (radial - 0.04 if radial >= 0.04 else -min(0.04 - radial, 0.15 - axial)) - 0.03
        else:
            d["c"] = math.hypot(max(radial - 0.04, 0.0), axial - 0.15) - 0.03
        k = c - (c0 + [-0.1, -0.1, 0])
        k[2] = max(abs(k[2]) - 0.1, 0.0)
        d["k"] = np.linalg.norm(k) - 0.02 - 0.03
        return d

    checked = 0
    for _ in range(25):
        q = q0 + rng.uniform(-0.25, 0.25, 6)
        dist = cell.distances(q)
        for name, value in analytic(_flange_position(robot, q)).items():
            got = dist[_pair(cell, "ball", name)]
            tol = 1e-6 if value > 0 else 2e-3  # EPA's penetration depth is approximate
            assert got == pytest.approx(value, abs=tol), (name, got, value)
            checked += value < 0
    assert checked > 0, "no penetrating sample: the negative branch went untested"


def _cube_stl(path: Path, half: float) -> Path:
    """An ASCII STL of an axis-aligned cube of side ``2 half`` centred at 0."""
    v = np.array([[x, y, z] for x in (-half, half) for y in (-half, half) for z in (-half, half)])
    faces = [
        (0, 1, 3), (0, 3, 2), (4, 6, 7), (4, 7, 5), (0, 4, 5), (0, 5, 1),
        (2, 3, 7), (2, 7, 6), (0, 2, 6), (0, 6, 4), (1, 5, 7), (1, 7, 3),
    ]  # fmt: skip
    lines = ["solid cube"]
    for f in faces:
        lines += ["facet normal 0 0 0", "outer loop"]
        lines += [f"vertex {v[i][0]} {v[i][1]} {v[i][2]}" for i in f]
        lines += ["endloop", "endfacet"]
    path.write_text("\n".join(lines + ["endsolid cube"]) + "\n")
    return path


def test_link_to_mesh_distance_equals_coal_direct_query(puma, tmp_path, rng):
    """Robot link ↔ mesh pair of the workcell = coal.distance on the same geometries placed
    from Pinocchio's joint placements; and the mesh cube = the box of the same size."""
    robot, q0 = puma
    _cube_stl(tmp_path / "cube.stl", 0.5)
    c0 = _flange_position(robot, q0) + [0.0, 0.0, 0.15]
    pose = [float(x) for x in c0] + [0.0, 0.0, 0.0]
    scene = tmp_path / "cell.yaml"
    scene.write_text(
        "objects:\n"
        f"  - {{name: m, shape: mesh, file: cube.stl, scale: 0.1, pose: {pose}}}\n"
        f"  - {{name: b, shape: box, size: [0.1, 0.1, 0.1], pose: {pose}}}\n"
        "tool: false\n"
    )
    cell = Workcell(robot, load_scene(scene))
    objs = cell.geom_model.geometryObjects
    for _ in range(10):
        q = q0 + rng.uniform(-0.3, 0.3, 6)
        dist = cell.distances(q)
        pin.forwardKinematics(robot.model, robot.data, q)
        for link in ("link_3_0", "link_4_0", "link_6_0"):
            go = objs[cell.geom_model.getGeometryId(link)]
            mesh = objs[cell.geom_model.getGeometryId("m")]
            m1 = robot.data.oMi[go.parentJoint] * go.placement
            req, res = coal.DistanceRequest(), coal.DistanceResult()
            direct = coal.distance(
                go.geometry,
                coal.Transform3s(m1.rotation, m1.translation),
                mesh.geometry,
                coal.Transform3s(mesh.placement.rotation, mesh.placement.translation),
                req,
                res,
            )
            got = dist[_pair(cell, link, "m")]
            assert got == pytest.approx(direct, abs=1e-6)  # GJK tolerance
            if direct > 1e-3:
                assert got == pytest.approx(dist[_pair(cell, link, "b")], abs=1e-6)


def test_dh_urdfs_carry_collision_bars(thesis_robots):
    for name, robot in thesis_robots.items():
        geom = pin.buildGeomFromUrdfString(robot.model, robot.urdf_text, pin.COLLISION)
        links = {o.name.rsplit("_", 1)[0] for o in geom.geometryObjects}
        assert {"base_link", "link_2", "link_3", "link_4"} <= links, name
        assert all(isinstance(o.geometry, coal.Cylinder) for o in geom.geometryObjects)


def test_self_pairs_exclude_adjacent_links_and_are_clear_at_mid_range(thesis_robots):
    for name, robot in thesis_robots.items():
        cell = Workcell(robot.with_tool([0, 0, 0.2, 0, 0, 0]), scene_from_dict({}))
        assert cell.n_pairs > 0 and set(cell.pair_kind) == {"self"}
        for pair in cell.pair_names:
            a, b = pair.split("|")
            assert {a, b} not in ({"link_2_0", "link_3_0"}, {"link_3_0", "link_4_0"}), name
        assert cell.clearance(robot.mid).self > 0, name


# --------------------------------------------------------------------------- contact


def test_tool_into_part_is_reported_at_the_right_point_and_time(puma):
    """The TCP pushes along its axis through a plate (a workpiece): the last 10 mm of the tool
    may touch it, so the first collision is the first point deeper than 10 mm, not the first
    touch; with a zero contact length it is the first touch."""
    robot, q0 = puma
    pose, _ = tcp_kinematics(robot, q0)
    p0, rot = pose.translation.copy(), pose.rotation.copy()
    e = rot[:, 2]
    s = np.linspace(0.0, 0.05, 51)  # 1 mm steps along the tool axis
    path = ToolPath(s * 100.0, p0 + s[:, None] * e, np.tile(e, (51, 1)), name="plunge")
    result = follow_path(robot, path, q0, w=0.0)
    surface = 0.0205  # plate face 20.5 mm ahead of the first TCP, normal to the tool axis
    plate = np.eye(4)
    plate[:3, :3] = rot
    plate[:3, 3] = p0 + (surface + 0.01) * e
    objects = [{"name": "plate", "shape": "box", "size": [0.2, 0.2, 0.02], "pose": plate}]
    objects[0]["workpiece"] = True
    scene = scene_from_dict({"objects": objects, "tool": {"radius": 0.01}})
    report = clearance_along(Workcell(robot, scene, part_frame=np.eye(4)), result.q, result.t)
    m = report.metrics()
    first = int(np.ceil((surface + 0.01) / 0.001 + 1e-9))  # TCP 10 mm past the face
    assert m["first_collision"]["point"] == first
    assert m["first_collision"]["t"] == pytest.approx(result.t[first])
    assert m["first_collision"]["pair"].startswith("tool_body")
    assert m["collisions"] == 51 - first
    no_contact = Workcell(robot, scene, contact_length=0.0)
    m0 = clearance_along(no_contact, result.q, result.t).metrics()
    assert m0["first_collision"]["point"] == int(np.ceil(surface / 0.001))
    # a fixture (not a workpiece) may not touch the contact length either
    fixture = scene_from_dict(
        {"objects": [{**objects[0], "workpiece": False}], "tool": {"radius": 0.01}}
    )
    m1 = clearance_along(Workcell(robot, fixture), result.q, result.t).metrics()
    assert m1["first_collision"]["point"] == int(np.ceil(surface / 0.001))


# --------------------------------------------------------------------------- avoidance


@pytest.fixture(scope="module")
def obstacle_case(puma):
    """A straight PUMA line with a fixed tool orientation, and a 3 cm post where the flange
    passes at mid-path (rmrc and TWA without the clearance task follow the same postures)."""
    robot, q0 = puma
    pose, _ = tcp_kinematics(robot, q0)
    n = 41
    s = np.linspace(0.0, 1.0, n)
    rot = pose.rotation
    path = ToolPath(
        s * 20.0,
        pose.translation + s[:, None] * np.array([0.2, -0.1, 0.0]),
        np.tile(rot[:, 2], (n, 1)),
        np.tile(rot[:, 0], (n, 1)),
        name="line",
    )
    plain = follow_path(robot, path, q0, w=0.0)
    centre = _flange_position(robot, plain.q[n // 2])
    objects = [{"name": "post", "shape": "sphere", "radius": 0.03, "pose": [*centre, 0, 0, 0]}]
    scene = scene_from_dict({"objects": objects, "tool": {"radius": 0.01}})
    return robot, q0, path, Workcell(robot, scene), plain


def test_rmrc_and_plain_twa_collide_and_the_clearance_task_avoids(obstacle_case):
    robot, q0, path, cell, plain = obstacle_case
    rmrc = follow_path(robot, path, q0, method="rmrc")
    for result in (rmrc, plain):
        m = clearance_along(cell, result.q, result.t).metrics()
        assert m["collisions"] > 5, result.method
        assert m["first_collision"]["pair"].endswith("|post")
    task = ClearanceTask(cell, margin=0.05, weight=10.0)
    avoided = follow_path(robot, path, q0, w=0.0, clearance=task)
    m = clearance_along(cell, avoided.q, avoided.t).metrics()
    assert m["collisions"] == 0
    assert m["min_clearance"]["per_object"]["post"] > 0.01
    assert avoided.metrics()["max_position_error"] < 1e-6  # the task is kept
    assert np.max(np.abs(avoided.tilt_error)) < 1e-6


def test_global_plan_with_clearance_avoids_the_obstacle(obstacle_case):
    robot, _, path, cell, _ = obstacle_case
    plan = plan_global(robot, path, clearance=ClearanceTask(cell, margin=0.05, weight=10.0))
    m = clearance_along(cell, plan.result.q, plan.result.t).metrics()
    assert m["collisions"] == 0
    assert plan.stats.extra["clearance_pruned"] > 0
    assert plan.result.metrics()["max_position_error"] < 1e-6


def test_clearance_term_moves_along_the_spin_only(obstacle_case):
    robot, q0, path, cell, plain = obstacle_case
    near = [q for q in plain.q if 0.01 < cell.min_distance(q) < 0.08]
    assert near
    q = near[0]
    pose, jac = tcp_kinematics(robot, q)
    task = ClearanceTask(cell, margin=0.08, weight=10.0)
    h, d = clearance_term(task, q, jac, pose.rotation[:, 2])
    assert 0 < d < 0.08 and np.linalg.norm(h) > 0
    twist = jac @ h
    assert np.linalg.norm(twist[:3]) < 1e-9 * max(1.0, np.linalg.norm(h))  # TCP still
    assert np.linalg.norm(np.cross(twist[3:], pose.rotation[:, 2])) < 1e-9  # ω ∥ e
    # a small step along h lowers the penalty
    before = clearance_penalty(cell.distances(q), 0.08)
    assert clearance_penalty(cell.distances(q + 1e-3 * h / np.linalg.norm(h)), 0.08) < before
    far = ClearanceTask(cell, margin=1e-4, weight=10.0)
    assert not np.any(clearance_term(far, q, jac, pose.rotation[:, 2])[0])


# --------------------------------------------------------------------------- scenarios


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_every_scenario_carries_its_cell(name):
    sc = get_scenario(name)
    robot = sc.make_robot()
    cell = Workcell(robot, sc.scene, part_frame=sc.part_frame)
    kinds = set(cell.pair_kind)
    assert {"robot", "tool", "self"} <= kinds
    assert "floor" in sc.scene.names()
    assert any(o.workpiece for o in sc.scene.objects)
    assert sc.scene.tool is not None and cell.contact_length > 0


def test_saddle_cell_pipes_follow_the_scenario_parameters():
    sc = get_scenario("m710_saddle_weld", inclination=math.radians(80.0), samples=40)
    objs = {o.name: o for o in sc.scene.objects}
    assert objs["main_pipe"].dims["radius"] == 0.4 and objs["branch_pipe"].dims["radius"] == 0.25
    axis = objs["branch_pipe"].pose[:3, 2]
    assert axis == pytest.approx([math.cos(math.radians(80)), 0, math.sin(math.radians(80))])
    # the weld lies on both pipe surfaces: the tool contact touches, the body stays clear
    cell = Workcell(sc.make_robot(), sc.scene, part_frame=sc.part_frame)
    p = sc.path.p[0]
    local = np.linalg.inv(sc.part_frame) @ np.append(p, 1.0)
    assert math.hypot(local[1], local[2]) == pytest.approx(0.4, abs=1e-6)
    assert cell.contact_length == 0.02


# --------------------------------------------------------------------------- scene files


def _write(tmp_path: Path, text: str, name: str = "cell.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    "body, field, words",
    [
        ("  - {name: post, shape: cone, radius: 0.1}\n", "objects[0].shape", "unknown shape"),
        ("  - {name: part, shape: mesh, file: nope.stl}\n", "objects[0].file", "not found"),
        (
            "  - {name: post, shape: sphere, radius: 0.1, pose: '0 0 nan 0 0 0'}\n",
            "objects[0].pose",
            "not finite",
        ),
        (
            "  - {name: ok, shape: sphere, radius: 0.1}\n"
            "  - {name: post, shape: cylinder, radius: -0.1, length: 1}\n",
            "objects[1].radius",
            "> 0",
        ),
        ("  - {name: post, shape: box, size: [1, 2]}\n", "objects[0].size", "3 numbers"),
        ("  - {name: post, shape: sphere, radius: 0.1, frame: moon}\n", "objects[0].frame", ""),
        ("  - {name: post, shape: sphere, radius: 0.1, colour: red}\n", "objects[0].colour", ""),
    ],
)
def test_bad_scene_files_name_file_object_and_field(tmp_path, body, field, words):
    path = _write(tmp_path, "objects:\n" + body)
    with pytest.raises(SceneFileError) as info:
        load_scene(path)
    msg = str(info.value)
    assert str(path) in msg and f"field '{field}'" in msg and words in msg
    assert "'post'" in msg or "'part'" in msg
    assert f"{path}:{2 + body.count(chr(10)) - 1}" in msg  # the object's line


def test_json_scene_and_yaml_scene_read_the_same(tmp_path):
    data = {
        "contact_length": 0.015,
        "tool": {"radius": 0.02, "via": ["0 0 0.1"]},
        "objects": [
            {"name": "p", "shape": "capsule", "radius": 0.1, "length": 0.5, "frame": "part"},
            {"name": "f", "shape": "box", "size": [1, 1, 0.1], "pose": "0 0 -1 0 0 0.5"},
        ],
    }
    js = load_scene(_write(tmp_path, json.dumps(data), "cell.json"))
    import yaml

    ym = load_scene(_write(tmp_path, yaml.safe_dump(data), "cell.yaml"))
    for a, b in zip(js.objects, ym.objects, strict=True):
        assert a.name == b.name and np.allclose(a.pose, b.pose) and a.workpiece == b.workpiece
    assert js.objects[0].workpiece and not js.objects[1].workpiece
    assert js.contact_length == 0.015 and js.tool.via.tolist() == [[0.0, 0.0, 0.1]]


# --------------------------------------------------------------------------- CLI


def _cli_case(obstacle_case, tmp_path):
    robot, q0, path, cell, _ = obstacle_case
    csv = tmp_path / "line.csv"
    write_path_csv(csv, path)
    post = cell.scene.objects[0]
    scene = _write(
        tmp_path,
        "tool: {radius: 0.01}\nobjects:\n"
        f"  - {{name: post, shape: sphere, radius: 0.03, pose: {_pose_text(post.pose)}}}\n",
    )
    q_text = " ".join(repr(float(v)) for v in q0)
    base = ["solve", "--robot", "puma500", "--tool", " ".join(map(repr, _xyzrpy(robot.tool)))]
    return base + ["--path", csv, "--q0", q_text, "--scene", scene, "--w", "0"]


def _pose_text(m: np.ndarray) -> str:
    return "'" + " ".join(repr(float(v)) for v in m[:3, 3]) + " 0 0 0'"


def _xyzrpy(m: np.ndarray) -> list[float]:
    return [*map(float, m[:3, 3]), *map(float, pin.rpy.matrixToRpy(m[:3, :3]))]


def _run(argv, capsys):
    code = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_strict_exits_4_on_collision_and_the_clearance_task_clears_it(
    obstacle_case, tmp_path, capsys
):
    argv = _cli_case(obstacle_case, tmp_path)
    code, _, err = _run([*argv, "--out", tmp_path / "a", "--strict"], capsys)
    assert code == 4 and "collision" in err
    m = json.loads((tmp_path / "a" / "metrics.json").read_text())
    assert m["collisions"] > 0 and m["first_collision"]["pair"].endswith("|post")
    assert (tmp_path / "a" / "clearance.png").is_file()
    code, out, _ = _run(
        [*argv, "--out", tmp_path / "b", "--strict", "--clearance-weight", "10",
         "--min-clearance", "0.05"],
        capsys,
    )  # fmt: skip
    assert code == 0, out
    m = json.loads((tmp_path / "b" / "metrics.json").read_text())
    assert m["collisions"] == 0 and m["min_clearance"]["per_object"]["post"] > 0.01
    code, out, _ = _run(
        [*argv, "--out", tmp_path / "c", "--method", "global", "--clearance-weight", "10"], capsys
    )
    assert code == 0, out
    m = json.loads((tmp_path / "c" / "metrics.json").read_text())
    assert m["method"] == "global" and m["collisions"] == 0


def test_cli_bad_scene_exits_2_and_writes_nothing(obstacle_case, tmp_path, capsys):
    argv = _cli_case(obstacle_case, tmp_path)
    bad = _write(tmp_path, "objects:\n  - {name: post, shape: sphere, radius: -1}\n", "bad.yaml")
    i = argv.index("--scene")
    argv[i + 1] = bad
    code, _, err = _run([*argv, "--out", tmp_path / "out"], capsys)
    assert code == 2
    assert str(bad) in err and "'post'" in err and "objects[0].radius" in err
    assert "Traceback" not in err
    assert not (tmp_path / "out").exists()


def test_cli_scenario_reports_its_clearance(tmp_path, capsys):
    # the thesis's PUMA weights finish the circle only with h at every iteration (with h once
    # per point they stop it at point 146: docs/conventions.md)
    argv = ["solve", "--scenario", "puma_circle", "--redundant-step", "every"]
    code, out, _ = _run([*argv, "--out", tmp_path / "r"], capsys)
    m = json.loads((tmp_path / "r" / "metrics.json").read_text())
    assert code == 0 and "clearance:" in out
    assert set(m["min_clearance"]["per_object"]) == {"pipe", "bride", "floor"}
    assert m["workcell"]["contact_length_m"] == 0.02
    assert m["collisions"] == 0 and 0 < m["min_clearance"]["overall"] < 0.02
    # scene.json lets `twa-pin replay DIR` rebuild the same cell
    from twa_pin.cli.cell import read_cell_record
    from twa_pin.cli.replay import load_solved

    robot, result = load_solved(tmp_path / "r")
    cell = read_cell_record(tmp_path / "r", robot)
    sc = get_scenario("puma_circle")
    direct = Workcell(sc.make_robot(), sc.scene, part_frame=sc.part_frame)
    for q in result.q[::100]:
        assert np.allclose(cell.distances(q), direct.distances(q), atol=1e-12)


def test_scene_to_dict_round_trips(tmp_path, rng):
    """What ``solve`` keeps in ``scene.json`` reads back into the same cell."""
    from twa_pin.workcell.scene import scene_to_dict

    _cube_stl(tmp_path / "cube.stl", 0.5)
    scene = load_scene(
        _write(
            tmp_path,
            "contact_length: 0.004\ntool: {radius: 0.02, via: ['0 0.05 0.2']}\nobjects:\n"
            "  - {name: m, shape: mesh, file: cube.stl, scale: [0.1, 0.2, 0.1],"
            " pose: '0.3 0.5 -0.4 0 0 0.3', frame: part, color: [1, 0, 0, 1]}\n"
            "  - {name: k, shape: capsule, radius: 0.05, length: 0.3, pose: '0 0.6 -0.2 1 0 0'}\n",
        )
    )
    again = scene_from_dict(scene_to_dict(scene))
    assert again.names() == scene.names() and again.contact_length == 0.004
    assert np.allclose(again.tool.via, scene.tool.via)
    robot = get_scenario("puma_circle").make_robot()
    a = Workcell(robot, scene, part_frame=np.eye(4))
    b = Workcell(robot, again, part_frame=np.eye(4))
    for _ in range(5):
        q = robot.mid + rng.uniform(-0.5, 0.5, 6)
        assert np.allclose(a.distances(q), b.distances(q), atol=1e-12)


def test_readme_scene_example_runs(tmp_path, capsys):
    """docs/examples/cell.yaml with docs/examples/weld.csv, the README's workcell line."""
    docs = Path(__file__).resolve().parents[1] / "docs" / "examples"
    argv = ["solve", "--robot", "fanuc_m16ib", "--tool", "0 0 0.15 0 0 0"]
    argv += ["--path", docs / "weld.csv", "--scene", docs / "cell.yaml", "--strict"]
    code, out, err = _run([*argv, "--out", tmp_path / "seam"], capsys)
    assert code == 0, err
    m = json.loads((tmp_path / "seam" / "metrics.json").read_text())
    assert m["collisions"] == 0
    assert set(m["min_clearance"]["per_object"]) == {"plate", "clamp", "post", "floor"}
    # the torch's contact length touches the plate; the body clears it by its tilt
    assert 0 < m["min_clearance"]["tool"] < 0.01


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_srdf_disabled_pairs_are_not_checked(name, monkeypatch):
    """example-robot-data's SRDF removes self pairs beyond the adjacent ones."""
    import twa_pin.workcell.cell as cell_module
    from twa_pin.model.robot import load_robot

    robot = load_robot(name)
    with_srdf = Workcell(robot, scene_from_dict({"tool": None}))
    disabled = with_srdf._srdf_disabled()
    assert disabled and not any(tuple(p.split("|")) in disabled for p in with_srdf.pair_names)
    monkeypatch.setattr(cell_module, "_SRDF", {})
    without = Workcell(robot, scene_from_dict({"tool": None}))
    assert without.n_pairs > with_srdf.n_pairs
    assert with_srdf.clearance(robot.mid).self > 0


def test_fast_kernel_refuses_the_clearance_task(obstacle_case):
    robot, q0, path, cell, _ = obstacle_case
    from twa_pin.errors import InputError

    with pytest.raises(InputError, match="clearance"):
        follow_path(robot, path, q0, kernel="fast", clearance=ClearanceTask(cell))
    with pytest.raises(InputError, match="margin"):
        follow_path(robot, path, q0, clearance=ClearanceTask(cell, margin=-1.0))
