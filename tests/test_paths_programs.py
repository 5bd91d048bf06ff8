"""Robot programs as paths: FANUC TP, ABB RAPID, KUKA KRL — full orientation, free axis.

The FANUC file is real (tests/data/real/programs/surface.ls), and so is one ABB module
(tests/data/real/programs/TowerOfHanoi_T_ROB_R.mod, MIT): a pick-and-place program whose
moves are mostly ``Offs(...)`` of two robtargets with offsets computed at run time. No KUKA
program with a licence that allows copying was found (tests/data/real/README.md): the KRL
reader, and the RAPID forms the real module lacks, are tested here on short programs written
for the test, which are syntax examples, not corpus files.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from twa_pin.errors import PathFileError
from twa_pin.model.frames import rpy_to_matrix
from twa_pin.paths.pathio import free_axis_rotation, load_path, parse_path

REAL = Path(__file__).resolve().parent / "data" / "real"


def test_fanuc_real_program_hand_count():
    p = load_path(REAL / "programs" / "surface.ls")
    rep = p.meta["read_report"]
    # /MN: UFRAME_NUM, UTOOL_NUM, one J move to P[1], seventeen L moves to P[2]..P[18]
    assert rep["records"]["J move"] == {"count": 1, "first_line": 24, "status": "used"}
    assert rep["records"]["L move"]["count"] == 17
    assert rep["records"]["UFRAME_NUM"]["first_line"] == 20
    assert rep["units"] == "mm" and not rep["units_assumed"]
    assert [u["record"] for u in rep["unsupported"]] == ["Offset,PR[]"] * 18
    # 18 moves, one to the position just reached: 17 points, the first an air move
    assert len(p) == 17 and list(p.motion[:2]) == ["air", "process"]
    np.testing.assert_allclose(p.p[0], [1.680081761, -0.315778136, 0.423048370])
    # W = 180 deg, P = R = 0: tool z points down, tool x along base x
    np.testing.assert_allclose(p.e, np.tile([0, 0, -1.0], (17, 1)), atol=1e-12)
    np.testing.assert_allclose(p.x_ref, np.tile([1.0, 0, 0], (17, 1)), atol=1e-12)
    # 200 mm/sec between process points
    seg = np.linalg.norm(np.diff(p.p[1:], axis=0), axis=1)
    np.testing.assert_allclose(np.diff(p.t[1:]), seg / 0.2, rtol=1e-9)


FANUC_JOINTS = """/PROG J
/MN
   1:J P[1] 100% FINE ;
   2:L P[2] 50mm/sec FINE ;
/POS
P[1]{
   GP1:
	UF : 0, UT : 1,
	J1 = 0.0 deg, J2 = 10.0 deg, J3 = -20.0 deg, J4 = 0.0 deg, J5 = -45.0 deg, J6 = 30.0 deg
};
P[2]{
   GP1:
	UF : 0, UT : 1, CONFIG : 'N U T, 0, 0, 0',
	X = 800.0 mm, Y = 0.0 mm, Z = 500.0 mm, W = 180.0 deg, P = 0.0 deg, R = 90.0 deg
};
/END
"""


def test_fanuc_joint_positions_go_through_fk():
    target = np.eye(4)
    target[:3, 3] = [0.9, 0.1, 0.6]

    def fk(q):
        assert q == pytest.approx(np.radians([0, 10, -20, 0, -45, 30]))
        return target

    p = parse_path(FANUC_JOINTS, fk=fk)
    np.testing.assert_allclose(p.p[0], [0.9, 0.1, 0.6])
    np.testing.assert_allclose(p.p[1], [0.8, 0.0, 0.5])
    r = rpy_to_matrix(math.pi, 0, math.pi / 2)
    np.testing.assert_allclose(p.x_ref[1], r[:, 0], atol=1e-12)
    with pytest.raises(PathFileError, match="--robot"):
        parse_path(FANUC_JOINTS)


ABB = """MODULE Weld
  CONST robtarget p10:=[[600,0,400],[0,0,1,0],[0,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]];
  CONST robtarget p20:=[[700,0,400],[0,0,1,0],[0,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]];
  PROC main()
    MoveJ p10, v1000, z50, tool0;
    MoveL p20, v100, fine, tool0\\WObj:=table;  ! comment
    MoveL [[700,100,400],[0.7071068,0,0.7071068,0],[0,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]],
      v100, fine, tool0;
  ENDPROC
ENDMODULE
"""


def test_abb_robtargets_quaternions_and_speeds():
    p = parse_path(ABB, source="weld.mod")
    assert p.meta["format"] == "abb" and len(p) == 3
    np.testing.assert_allclose(p.p, [[0.6, 0, 0.4], [0.7, 0, 0.4], [0.7, 0.1, 0.4]])
    # q = [0, 0, 1, 0] (w first): 180 deg about y, tool z points down
    np.testing.assert_allclose(p.e[0], [0, 0, -1], atol=1e-12)
    np.testing.assert_allclose(p.e[2], [1, 0, 0], atol=1e-6)  # 90 deg about y
    assert list(p.motion) == ["air", "process", "process"]
    # v100 = 0.1 m/s; the last move also turns the tool by 90 deg (ORIENT_LEVER = 0.1 m)
    np.testing.assert_allclose(np.diff(p.t), [0.1 / 0.1, 0.1 * (math.pi / 2) / 0.1])
    assert "table" in p.meta["read_report"]["frames"]


KUKA = """DEF seam()
$VEL.CP=0.05
PTP XP1
LIN XP2
LIN {X 900, Y 100, Z 500, A 0, B 90, C 0}
END
"""
KUKA_DAT = """DEFDAT seam
DECL E6POS XP1={X 800,Y 0,Z 500,A 0,B 90,C 0,S 2,T 10,E1 0.0}
DECL E6POS XP2={X 900,Y 0,Z 500,A 0,B 90,C 0,S 2,T 10,E1 0.0}
ENDDAT
"""


def test_kuka_e6pos_with_free_axis_x(tmp_path):
    (tmp_path / "seam.src").write_text(KUKA)
    (tmp_path / "seam.dat").write_text(KUKA_DAT)
    p = load_path(tmp_path / "seam.src")
    assert len(p) == 3 and list(p.motion) == ["air", "process", "process"]
    # A B C = 0 90 0: R = Ry(90): tool z along base -x... x along base -z
    r = rpy_to_matrix(0, math.pi / 2, 0)
    np.testing.assert_allclose(p.e[1], r[:, 2], atol=1e-12)
    q = load_path(tmp_path / "seam.src", free_axis="x")
    np.testing.assert_allclose(q.e[1], r[:, 0], atol=1e-12)  # the tool's x is the free axis
    np.testing.assert_allclose((r @ free_axis_rotation("x"))[:, 2], r[:, 0], atol=1e-12)
    assert np.diff(p.t)[1] == pytest.approx(0.1 / 0.05)
    dat_only = load_path(tmp_path / "seam.dat", speed=0.1)  # declarations carry no speed
    assert len(dat_only) == 2


def test_abb_real_module_hand_count():
    """The real RAPID module, counted by hand: 2 robtargets (lines 67, 68); MoveJ Target_INIT
    (87); 11 MoveL Offs(Target_GRASP, …) (95 … 157) whose offsets are RAPID expressions
    (reported, not evaluated); a MoveAbsJ (163); Path_Init's MoveL Target_INIT (267, equal to
    the point before: dropped) and MoveL Target_GRASP (268)."""
    p = load_path(REAL / "programs" / "TowerOfHanoi_T_ROB_R.mod")
    rep = p.meta["read_report"]
    assert rep["records"]["robtarget"] == {"count": 2, "first_line": 67, "status": "used"}
    assert rep["records"]["MoveJ"] == {"count": 1, "first_line": 87, "status": "used"}
    assert rep["records"]["MoveL"] == {"count": 13, "first_line": 95, "status": "unsupported"}
    assert rep["records"]["MoveAbsJ"]["count"] == 1
    offs = [u for u in rep["unsupported"] if u["record"] == "MoveL"]
    assert [u["line"] for u in offs] == [95, 114, 118, 119, 126, 127, 128, 129, 136, 149, 157]
    assert all("Offs(Target_GRASP, …)" in u["why"] for u in offs)
    assert "expressions" in offs[0]["why"]
    np.testing.assert_allclose(p.p * 1e3, [[63.216469094, -163.494541756, 161.324792507],
                                           [457.32, -57.631690972, 48.054366948]])  # fmt: skip
    assert list(p.motion) == ["air", "process"]
    # the grasp orientation [0.5,-0.866025404,0,0]: 120° about x, so the tool z is (0, -s, c)
    c, s = math.cos(math.radians(120)), math.sin(math.radians(120))
    np.testing.assert_allclose(p.e[1], [0, s, c], atol=1e-8)


def test_abb_offs_and_reltool_with_numbers():
    text = (
        "MODULE M\n  CONST robtarget p1:=[[100,0,500],[0,0,1,0],[0,0,0,0],"
        "[9E9,9E9,9E9,9E9,9E9,9E9]]"
        ";\n  PROC main()\n    MoveL p1, v100, fine, tool0;\n"
        "    MoveL Offs(p1, 10, 0, -20), v100, fine, tool0;\n"
        "    MoveL RelTool(p1, 0, 0, 30), v100, fine, tool0;\n"
        "    MoveL Offs(p1, dx, 0, 0), v100, fine, tool0;\n  ENDPROC\nENDMODULE\n"
    )
    p = parse_path(text, fmt="abb")
    # q = [0,0,1,0]: 180° about y, tool z = -z of the work object, so RelTool +30 goes down
    np.testing.assert_allclose(p.p * 1e3, [[100, 0, 500], [110, 0, 480], [100, 0, 470]], atol=1e-9)
    (u,) = p.meta["read_report"]["unsupported"]
    assert u["line"] == 7 and "Offs(p1, …): offsets are RAPID expressions" in u["why"]


def test_kuka_time_block_and_joint_positions_are_reported_not_dropped(tmp_path):
    src = (
        "DEF job( )\n  $VEL.CP = 0.05\n  SPTP XHOME\n  SPLINE\n    TIME_BLOCK START\n"
        "    SLIN XP1\n    TIME_BLOCK PART = 40.0\n    SLIN XP2\n    TIME_BLOCK PART = 60.0\n"
        "    TIME_BLOCK END = 2.0\n  ENDSPLINE\nEND\n"
    )
    dat = (
        "DEFDAT job\nDECL E6AXIS XHOME={A1 0,A2 -90,A3 90,A4 0,A5 0,A6 0}\n"
        "DECL E6POS XP1={X 900,Y 0,Z 500,A 0,B 90,C 0}\n"
        "DECL E6POS XP2={X 900,Y 100,Z 500,A 0,B 90,C 0}\nENDDAT\n"
    )
    (tmp_path / "job.src").write_text(src)
    (tmp_path / "job.dat").write_text(dat)
    rep = load_path(tmp_path / "job.src").meta["read_report"]
    assert rep["records"]["TIME_BLOCK"]["count"] == 4
    lines = {u["record"]: (u["line"], u["why"]) for u in rep["unsupported"]}
    assert lines["TIME_BLOCK"][0] == 5 and "not applied" in lines["TIME_BLOCK"][1]
    assert lines["SPTP"] == (3, "E6AXIS XHOME is a joint position: not converted")
    # a program of joint positions only (as twa-pin export writes KRL) says why it has no point
    (tmp_path / "joints.src").write_text("DEF joints( )\n  SPTP XHOME\nEND\n")
    (tmp_path / "joints.dat").write_text(dat.split("DECL E6POS")[0] + "ENDDAT\n")
    with pytest.raises(PathFileError, match="1 E6AXIS/AXIS joint positions"):
        load_path(tmp_path / "joints.src")
