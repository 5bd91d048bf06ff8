"""twa-pin export: every format written and read back within its stated rounding, the
structure each vendor's language requires, and bad input → exit 2, one line, nothing written."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
import yaml

from twa_pin.cli import main
from twa_pin.export import FORMATS, export_result
from twa_pin.export.abb import read_rapid
from twa_pin.export.fanuc import read_ls
from twa_pin.export.kuka import read_krl
from twa_pin.export.ros2 import GOAL_TYPE, goal_message, read_bag, typestore
from twa_pin.export.urscript import read_urscript
from twa_pin.model.robot import CATALOGUE_SPECS, catalogue, load_robot
from twa_pin.twa.output import read_joints_csv

ROBOTS = Path(__file__).parent / "data" / "real" / "robots"
ABB = str(ROBOTS / "abb_irb2400.urdf")
KUKA = str(ROBOTS / "kuka_kr16_2.urdf")


def write_result(folder: Path, robot_name: str, n_pts: int = 60, duration: float = 6.0) -> Path:
    """A small result folder as `twa-pin solve` writes it: a smooth joint loop around the
    robot's mid-range posture (``joints.csv``) and ``run.json`` with names and vendor."""
    robot = load_robot(robot_name)
    t = np.linspace(0.0, duration, n_pts)
    span = 0.1 * (robot.upper - robot.lower)
    q = robot.mid + span * np.sin(2 * np.pi * t[:, None] / duration + np.arange(robot.n))
    folder.mkdir(parents=True)
    header = "t," + ",".join(f"q{i + 1}" for i in range(robot.n))
    rows = [",".join(repr(float(v)) for v in row) for row in np.column_stack([t, q])]
    (folder / "joints.csv").write_text("\n".join([header, *rows]) + "\n")
    run = {
        "robot": robot_name,
        "tool": np.eye(4).tolist(),
        "flange": None,
        "method": "twa",
        "joint_names": robot.joint_names,
        "vendor": robot.vendor,
        "rapid": [],
    }
    (folder / "run.json").write_text(json.dumps(run))
    return folder


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    base = tmp_path_factory.mktemp("results")
    names = {"m710": "fanuc_m710ic50", "ur5": "ur5", "abb": ABB, "kuka": KUKA, "panda": "panda"}
    return {key: write_result(base / key, name) for key, name in names.items()}


def test_every_catalogue_robot_has_a_vendor_and_cited_limits():
    for name in catalogue():
        spec = CATALOGUE_SPECS[name]
        assert spec.vendor and spec.source
        assert load_robot(name).vendor == spec.vendor
        if spec.velocity_deg_s is not None:
            assert len(spec.velocity_deg_s) == load_robot(name).n
    assert load_robot(ABB).vendor == "abb" and load_robot(KUKA).vendor == "kuka"


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_bag_reads_back_equal_to_joints_csv(results, tmp_path, storage):
    folder = results["m710"]
    out = tmp_path / "bag"
    topic = "/weld/joint_trajectory"
    rc = main(["export", str(folder), "--to", "ros2-bag", "--out", str(out), "--storage", storage,
               "--topic", topic])  # fmt: skip
    assert rc == 0
    meta = (out / "metadata.yaml").read_text()
    assert ("mcap" if storage == "mcap" else "sqlite3") in meta
    msgs = read_bag(out, topic)
    assert len(msgs) == 1
    msg = msgs[0]
    t, q = read_joints_csv(folder / "joints.csv")
    assert list(msg.joint_names) == load_robot("fanuc_m710ic50").joint_names
    got = np.array([p.positions for p in msg.points])
    assert got.shape == q.shape and np.max(np.abs(got - q)) <= 1e-9
    tfs = np.array([p.time_from_start.sec + 1e-9 * p.time_from_start.nanosec for p in msg.points])
    assert np.max(np.abs(tfs - (t - t[0]))) <= 1e-9  # path timing: the path's own times
    assert read_bag(out, "/other") == []


def test_goal_yaml_is_a_follow_joint_trajectory_goal(results, tmp_path):
    folder = results["ur5"]
    out = tmp_path / "goal.yaml"
    assert main(["export", str(folder), "--to", "ros2-goal", "--out", str(out)]) == 0
    goal = yaml.safe_load(out.read_text())
    assert set(goal) == {
        "trajectory",
        "multi_dof_trajectory",
        "path_tolerance",
        "component_path_tolerance",
        "goal_tolerance",
        "component_goal_tolerance",
        "goal_time_tolerance",
    }
    t, q = read_joints_csv(folder / "joints.csv")
    got = np.array([p["positions"] for p in goal["trajectory"]["points"]])
    assert np.max(np.abs(got - q)) <= 1e-9
    assert goal["trajectory"]["joint_names"] == load_robot("ur5").joint_names
    # the registered control_msgs type round-trips the goal through CDR
    store = typestore()
    report = export_result(folder, "ros2-goal", tmp_path / "again.yaml")
    msg = goal_message(report.result.joint_names, report.timed)
    back = store.deserialize_cdr(store.serialize_cdr(msg, GOAL_TYPE), GOAL_TYPE)
    np.testing.assert_array_equal(np.array([p.positions for p in back.trajectory.points]), q)


def test_fanuc_ls_structure_and_read_back(results, tmp_path):
    folder = results["m710"]
    out = tmp_path / "weld1.ls"
    assert main(["export", str(folder), "--to", "fanuc-ls", "--out", str(out), "--cnt", "50"]) == 0
    text = out.read_text()
    sections = [ln for ln in text.splitlines() if ln.startswith("/")]
    assert sections == ["/PROG  WELD1", "/ATTR", "/MN", "/POS", "/END"]
    mn = text.split("/MN\n")[1].split("/POS\n")[0].splitlines()
    count = int(re.search(r"LINE_COUNT\t= (\d+);", text).group(1))
    t, q = read_joints_csv(folder / "joints.csv")
    assert count == len(mn) == len(t)
    assert [int(ln.split(":")[0]) for ln in mn] == list(range(1, len(t) + 1))
    assert mn[0].endswith("FINE    ;") and mn[-1].endswith("FINE    ;") and "CNT50" in mn[1]
    assert text.count("GP1:") == len(t) and text.count("UF : 0, UT : 1,") == len(t)
    for block in re.findall(r"P\[\d+\]\{(.*?)\};", text, flags=re.S):
        assert re.findall(r"(J\d)=", block) == [f"J{j}" for j in range(1, 7)]
    t_back, q_back = read_ls(text)
    assert np.max(np.abs(np.degrees(q_back - q))) <= 5e-4 + 1e-9  # 0.001 deg
    assert np.max(np.abs(t_back - (t - t[0]))) <= 5e-4 + 1e-9  # msec, cumulative


@pytest.mark.parametrize("mode", ["servoj", "movej"])
def test_urscript_read_back(results, tmp_path, mode):
    folder = results["ur5"]
    out = tmp_path / f"weld_{mode}.script"
    args = ["export", str(folder), "--to", "urscript", "--out", str(out), "--urscript-mode", mode]
    assert main(args) == 0
    text = out.read_text()
    lines = text.splitlines()
    assert lines[0] == f"def weld_{mode}():"
    assert lines[-2] == "end" and lines[-1] == f"weld_{mode}()"
    t, q = read_joints_csv(folder / "joints.csv")
    t_back, q_back = read_urscript(text)
    if mode == "servoj":
        assert "servoj(" in text and "dt = 0.008" in text
        np.testing.assert_array_equal(q_back, q)
    else:
        moves = [ln for ln in lines if ln.strip().startswith("movej(")]
        assert len(moves) == len(t) and moves[-1].endswith("r=0.0)") and "r=0.001" in moves[1]
        np.testing.assert_array_equal(q_back, q)
    assert np.max(np.abs(t_back - (t - t[0]))) <= 1e-9


def test_rapid_structure_and_read_back(results, tmp_path):
    folder = results["abb"]
    out = tmp_path / "weld.mod"
    assert main(["export", str(folder), "--to", "rapid", "--out", str(out), "--zone", "5"]) == 0
    text = out.read_text()
    lines = text.splitlines()
    assert lines[0] == "MODULE weld" and lines[-1] == "ENDMODULE"
    assert lines.count("  PROC main()") == 1 and lines.count("  ENDPROC") == 1
    t, q = read_joints_csv(folder / "joints.csv")
    assert text.count("CONST jointtarget") == len(t) and text.count("MoveAbsJ") == len(t)
    assert "\\T:=" in text and ", z5, tool0;" in text and lines[-3].endswith(", fine, tool0;")
    t_back, q_back = read_rapid(text)
    assert np.max(np.abs(np.degrees(q_back - q))) <= 5e-5 + 1e-9
    assert np.max(np.abs(t_back - (t - t[0]))) <= 5e-4 + 1e-9


def test_krl_structure_and_read_back(results, tmp_path):
    folder = results["kuka"]
    out = tmp_path / "weld.src"
    assert main(["export", str(folder), "--to", "krl", "--out", str(out)]) == 0
    src, dat = out.read_text(), out.with_suffix(".dat").read_text()
    src_lines, dat_lines = src.splitlines(), dat.splitlines()
    assert src_lines[2] == "DEF weld( )" and src_lines[-1] == "END"
    assert dat_lines[2] == "DEFDAT weld" and dat_lines[-1] == "ENDDAT"
    t, q = read_joints_csv(folder / "joints.csv")
    assert src.count("PTP_SPLINE") == 1 and src.count("ENDSPLINE") == 1
    assert src.count("TIME_BLOCK START") == 1 and src.count("TIME_BLOCK END") == 1
    assert src.count("TIME_BLOCK PART") == len(t) - 1 and src.count("SPTP XP") == len(t)
    e6 = re.findall(r"DECL E6AXIS XP\d+=\{(.*)\}", dat)
    assert len(e6) == len(t)
    for fields in e6:
        names = [f.split(" ")[0] for f in fields.split(",")]
        assert names == [f"A{j}" for j in range(1, 7)] + [f"E{j}" for j in range(1, 7)]
    t_back, q_back = read_krl(src, dat)
    assert np.max(np.abs(np.degrees(q_back - q))) <= 5e-5 + 1e-9
    assert np.max(np.abs(t_back - (t - t[0]))) <= 1e-4  # 1e-4 s grid and 1e-6 % shares
    # the program reads back as a tool path: its E6AXIS points through the robot's FK
    from twa_pin.model.kinematics import tcp_pose
    from twa_pin.paths.pathio import load_path

    robot = load_robot(KUKA)
    path = load_path(out, fk=lambda qq: tcp_pose(robot, qq).homogeneous, speed=0.05)
    assert len(path) == len(t)
    tcp = np.array([tcp_pose(robot, qi).translation for qi in q])
    assert np.max(np.linalg.norm(path.p - tcp, axis=1)) < 1e-5  # 5e-5° per axis


def test_a_solved_abb_result_exports(tmp_path):
    """The chain from a tool path: solve on the ROS-Industrial IRB 2400, export, read back."""
    from twa_pin.model.kinematics import tcp_kinematics

    robot = load_robot(ABB)
    pose, _ = tcp_kinematics(robot, np.array([0.0, 0.3, 0.2, 0.0, 1.0, 0.0]))
    c, e = np.array(pose.translation), np.array(pose.rotation[:, 2])
    th = np.linspace(0.0, 2 * np.pi, 30)
    u = np.cross(e, [0.0, 0.0, 1.0])
    u /= np.linalg.norm(u)
    p = c + 0.05 * (np.outer(np.cos(th) - 1, u) + np.outer(np.sin(th), np.cross(e, u)))
    csv = tmp_path / "circle.csv"
    rows = [",".join(repr(float(v)) for v in [*pi, *e, ti]) for pi, ti in zip(p, th, strict=True)]
    csv.write_text("x,y,z,i,j,k,t\n" + "\n".join(rows) + "\n")
    solved = tmp_path / "solved"
    assert main(["solve", "--robot", ABB, "--path", str(csv), "--out", str(solved)]) == 0
    run = json.loads((solved / "run.json").read_text())
    assert run["joint_names"] == robot.joint_names and run["vendor"] == "abb"
    out = tmp_path / "circle.mod"
    assert main(["export", str(solved), "--to", "rapid", "--out", str(out)]) == 0
    t, q = read_joints_csv(solved / "joints.csv")
    _, q_back = read_rapid(out.read_text())
    assert np.max(np.abs(np.degrees(q_back - q))) <= 5e-5 + 1e-9


def test_retimed_export_keeps_the_limits(results, tmp_path):
    folder = results["kuka"]
    report = export_result(folder, "ros2-bag", tmp_path / "bag", max_velocity=0.05,
                           max_acceleration=0.5)  # fmt: skip
    tm = report.timed
    assert tm.mode == "retimed" and tm.slowdown > 1.0 and tm.path_peaks[0] > 1.0
    msg = read_bag(tmp_path / "bag")[0]
    qd = np.array([p.velocities for p in msg.points])
    qdd = np.array([p.accelerations for p in msg.points])
    assert np.max(np.abs(qd)) <= 0.05 * (1 + 1e-6) and np.max(np.abs(qdd)) <= 0.5 * (1 + 1e-6)
    _, q = read_joints_csv(folder / "joints.csv")
    assert np.max(np.abs(np.array([p.positions for p in msg.points]) - q)) <= 1e-9


def _seven_joint_kuka(tmp_path) -> str:
    """The KR 16-2 URDF with one more revolute joint after A6 (a 7-axis 'kuka' arm)."""
    text = Path(KUKA).read_text()
    extra = (
        '<link name="link_7"/><joint name="joint_a7" type="revolute">'
        '<origin xyz="0.1 0 0"/><parent link="link_6"/><child link="link_7"/>'
        '<axis xyz="1 0 0"/><limit effort="0" lower="-3" upper="3" velocity="2"/></joint>'
    )
    text = text.replace('<parent link="link_6"/>\n    <child link="tool0"/>',
                        '<parent link="link_7"/>\n    <child link="tool0"/>')  # fmt: skip
    text = text.replace("</robot>", extra + "</robot>")
    path = tmp_path / "kuka_seven.urdf"
    path.write_text(text)
    return str(path)


def _fails(capsys, argv, out: Path, match: str):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and match in err[0], err
    assert not out.exists() and not out.with_suffix(".dat").exists()
    assert not list(out.parent.glob(f".{out.name}*"))  # no temporary left behind


def test_bad_input_exits_2_with_one_line_and_writes_nothing(results, tmp_path, capsys):
    out = tmp_path / "o" / "x.ls"
    empty = tmp_path / "empty"
    empty.mkdir()
    _fails(capsys, ["export", str(empty), "--to", "fanuc-ls", "--out", str(out)], out, "run.json")
    _fails(capsys, ["export", str(tmp_path / "none"), "--to", "krl", "--out", str(out)], out,
           "no such result folder")  # fmt: skip
    m710 = str(results["m710"])
    _fails(capsys, ["export", m710, "--to", "gcode", "--out", str(out)], out, "unknown export")
    for fmt, wrong in (("urscript", "fanuc"), ("rapid", "fanuc"), ("krl", "fanuc")):
        _fails(capsys, ["export", m710, "--to", fmt, "--out", str(out)], out, f"is {wrong}")
    _fails(capsys, ["export", str(results["abb"]), "--to", "fanuc-ls", "--out", str(out)], out,
           "this result's robot is abb")  # fmt: skip
    panda = str(results["panda"])
    _fails(capsys, ["export", panda, "--to", "krl", "--out", str(out.with_suffix(".src"))],
           out.with_suffix(".src"), "is franka")  # fmt: skip
    seven = write_result(tmp_path / "seven", _seven_joint_kuka(tmp_path))
    src = tmp_path / "o" / "seven.src"
    _fails(capsys, ["export", str(seven), "--to", "krl", "--out", str(src)], src,
           "7 joints, its point type holds 6")  # fmt: skip
    mod = tmp_path / "o" / "x.mod"
    _fails(capsys, ["export", str(results["abb"]), "--to", "rapid", "--out", str(mod), "--zone",
                    "7"], mod, "--zone 7")  # fmt: skip
    bag = tmp_path / "o" / "bag"
    _fails(capsys, ["export", m710, "--to", "ros2-bag", "--out", str(bag), "--storage", "db3"],
           bag, "--storage")  # fmt: skip
    _fails(capsys, ["export", m710, "--to", "ros2-bag", "--out", str(bag), "--timing", "fast"],
           bag, "timing 'fast'")  # fmt: skip
    _fails(capsys, ["export", m710, "--to", "ros2-goal", "--out", str(out), "--cnt", "50"], out,
           "takes no option cnt")  # fmt: skip
    _fails(capsys, ["export", m710, "--to", "ros2-bag", "--out", str(bag), "--max-velocity",
                    "1 2"], bag, "--max-velocity")  # fmt: skip
    # an existing output is not overwritten without --force
    assert not (tmp_path / "o").exists()  # not even the folder
    (tmp_path / "o").mkdir()
    existing = tmp_path / "o" / "keep.ls"
    existing.write_text("keep")
    assert main(["export", m710, "--to", "fanuc-ls", "--out", str(existing)]) == 2
    assert existing.read_text() == "keep" and "--force" in capsys.readouterr().err
    assert main(["export", m710, "--to", "fanuc-ls", "--out", str(existing), "--force"]) == 0
    assert existing.read_text().startswith("/PROG  KEEP")


def test_formats_registry_matches_the_cli():
    from twa_pin.cli.export import FORMAT_NAMES

    assert tuple(FORMATS) == FORMAT_NAMES


def test_air_moves_of_an_apt_file_are_timed_time_optimally(tmp_path):
    """APT ``RAPID`` records → ``run.json``'s ``rapid`` → air segments faster than the feed."""
    from twa_pin.model.kinematics import tcp_kinematics

    robot = load_robot(ABB)
    pose, _ = tcp_kinematics(robot, np.array([0.0, 0.3, 0.2, 0.0, 1.0, 0.0]))
    c, e = np.array(pose.translation) * 1000.0, np.array(pose.rotation[:, 2])
    lines = ["UNITS/MM", "FEDRAT/600"]
    for k in range(40):  # a straight weld, then a rapid retreat along -e in 10 steps
        if k >= 30:
            lines.append("RAPID")
        p = c + [2.0 * min(k, 29), 0.0, 0.0] - (k - 29 if k >= 30 else 0) * 5.0 * e
        lines.append("GOTO/" + ",".join(f"{v:.4f}" for v in [*p, *e]))
    apt = tmp_path / "weld.apt"
    apt.write_text("\n".join(lines) + "\n")
    solved = tmp_path / "solved"
    assert main(["solve", "--robot", ABB, "--path", str(apt), "--out", str(solved)]) == 0
    run = json.loads((solved / "run.json").read_text())
    assert run["rapid"] == list(range(30, 40))
    report = export_result(solved, "rapid", tmp_path / "weld.mod")
    tm = report.timed
    assert tm.mode == "air"
    t, _ = read_joints_csv(solved / "joints.csv")
    stretch = np.diff(tm.t) / np.diff(t)
    assert stretch[5:25].min() >= 1.0 - 1e-6  # the weld keeps its feed
    # the retreat (5 mm steps; 0.5 s each at the 600 mm/min feed) is timed within the joint
    # limits, not at the feed: the reader already times RAPID at its rapid speed, the export
    # then re-times those segments time-optimally
    assert np.diff(tm.t)[30:].max() < 0.1 * 0.5


def test_vendor_of_a_urdf_robot_without_a_telling_name(tmp_path, capsys):
    """A URDF whose names tell no brand needs --vendor; --vendor cannot contradict a known one."""
    text = Path(ABB).read_text().replace('name="abb_irb2400"', 'name="cell_arm"')
    urdf = tmp_path / "cell_arm.urdf"
    urdf.write_text(text)
    folder = write_result(tmp_path / "cell", str(urdf))
    out = tmp_path / "arm.mod"
    _fails(capsys, ["export", str(folder), "--to", "rapid", "--out", str(out)], out,
           "this result's robot is an unknown vendor")  # fmt: skip
    assert main(["export", str(folder), "--to", "rapid", "--out", str(out), "--vendor", "abb"]) == 0
    assert out.read_text().startswith("MODULE arm")
    abb = write_result(tmp_path / "abb", ABB)
    src = tmp_path / "arm.src"
    _fails(capsys, ["export", str(abb), "--to", "krl", "--out", str(src), "--vendor", "kuka"], src,
           "--vendor kuka: this result's robot is abb")  # fmt: skip
