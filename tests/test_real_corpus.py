"""Every file of the real corpus (tests/data/real/README.md) solves end to end, unchanged.

Flags are the ones a user would give for a file that does not carry them (robot, tool, part
frame, package folders); nothing is edited on disk. One file's read report is checked
against a hand count, and its arcs against their analytic lengths.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from twa_pin import cli
from twa_pin.paths.apt import read_apt
from twa_pin.paths.pathio import load_path
from twa_pin.paths.reading import ReadPoints
from twa_pin.paths.report import ReadReport

REAL = Path(__file__).resolve().parent / "data" / "real"
APT = REAL / "cam" / "SlewMachine.apt"
ROTATE = REAL / "cam" / "RotateThin.apt"  # 30 full circles, clockwise arcs
TILT = REAL / "cam" / "Telemecanique-Tilt-Support1.apt"  # 6-value GOTO, tilted CSYS
RAPID = REAL / "programs" / "TowerOfHanoi_T_ROB_R.mod"  # ABB RAPID, MIT
LS = REAL / "programs" / "surface.ls"
URDF = REAL / "urdf" / "m710ic.urdf"
XACRO = REAL / "urdf" / "fanuc_m16ib_support" / "urdf" / "m16ib20.xacro"
PKG = [
    "--package-dir",
    f"fanuc_m16ib_support={REAL / 'urdf' / 'fanuc_m16ib_support'}",
    "--package-dir",
    f"fanuc_resources={REAL / 'urdf' / 'fanuc_resources'}",
]
APT_FLAGS = ["--path", str(APT), "--part-frame", "900mm -100mm 300mm 0 0 0", "--flip-axis"]


@pytest.fixture(autouse=True)
def no_plots(monkeypatch):
    import twa_pin.viz.plots

    monkeypatch.setattr(twa_pin.viz.plots, "save_standard_plots", lambda result, out: [])


def _solve(tmp_path, *argv, name="out"):
    out = tmp_path / name
    code = cli.main(["solve", *argv, "--start", "seed", "--out", str(out)])
    return code, out


CAM = ["--part-frame", "900mm -100mm 300mm 0 0 0", "--flip-axis"]
LS_TOOL = ["--tool", "0 0 100mm 0 0 0"]
ROBOTS = REAL / "robots"
#: every corpus file, solved unchanged with flags only: (id, argv, what the read must say)
CORPUS = [
    ("SlewMachine.apt", ["--robot", "fanuc_m16ib", "--path", str(APT), *CAM], "mm"),
    ("RotateThin.apt", ["--robot", "fanuc_m16ib", "--path", str(ROTATE), *CAM], "mm"),
    (
        "Telemecanique-Tilt-Support1.apt",
        ["--robot", "fanuc_m16ib", "--path", str(TILT), *CAM],
        "mm",
    ),
    ("surface.ls", ["--robot", "fanuc_m710ic50", "--path", str(LS), *LS_TOOL], "mm"),
    (
        "m710ic.urdf",
        ["--robot", str(URDF), "--flange", "tool0", "--path", str(LS), *LS_TOOL]
        + ["--part-frame", "-2.5 0 0 0 0 0"],
        "mm",
    ),
    (
        "TowerOfHanoi_T_ROB_R.mod",
        ["--robot", str(ROBOTS / "abb_irb2400.urdf"), "--flange", "tool0", "--path", str(RAPID)]
        + ["--part-frame", "700mm 0 400mm 0 0 0", *LS_TOOL],
        "mm",
    ),
    ("m16ib20.xacro", ["--robot", str(XACRO), *PKG, "--path", str(APT), *CAM], "mm"),
    (
        "abb_irb2400.urdf",
        [
            "--robot",
            str(ROBOTS / "abb_irb2400.urdf"),
            "--flange",
            "tool0",
            "--path",
            str(APT),
            *CAM,
        ],
        "mm",
    ),
    (
        "kuka_kr16_2.urdf",
        [
            "--robot",
            str(ROBOTS / "kuka_kr16_2.urdf"),
            "--flange",
            "tool0",
            "--path",
            str(APT),
            *CAM,
        ],
        "mm",
    ),
]


def test_the_corpus_table_names_every_file():
    on_disk = {p.name for p in REAL.rglob("*") if p.is_file() and p.suffix != ".md"}
    on_disk -= {"m16ib20_macro.xacro", "common_materials.xacro", "common_colours.xacro"}
    assert on_disk == {name for name, _, _ in CORPUS}


@pytest.mark.parametrize(("name", "argv", "units"), CORPUS, ids=[c[0] for c in CORPUS])
def test_every_corpus_file_solves_unchanged(name, argv, units, tmp_path, capsys):
    """Done-when of issue 14: exit 0 with flags only, the unit read from the file and said so,
    every point solved, arcs (if any) linearised within the chord tolerance."""
    code, out = _solve(tmp_path, *argv)
    printed = capsys.readouterr().out
    assert code == 0, printed
    metrics = json.loads((out / "metrics.json").read_text())
    rep = json.loads((out / "run.json").read_text())["read_report"]
    assert metrics["complete"] and metrics["max_position_error"] < 1e-5
    assert rep["units"] == units and not rep["units_assumed"]
    assert f"units {units} ({rep['units_source']})" in printed  # the unit is reported
    arcs = rep["arcs"]
    assert arcs["max_chord_error_m"] <= (arcs["chord_tol_m"] or 0.0) + 1e-12
    assert rep["records"]  # the hand count of what was used and ignored is stored


def test_cam_apt_hand_count():
    rep = load_path(APT).meta["read_report"]
    counts = {k: (v["count"], v["status"]) for k, v in rep["records"].items()}
    used = {"UNIT": 1, "LOAD": 3, "TRNTYP": 4, "CSYS": 4, "RAPID": 10, "GOTO": 42}
    used |= {"FEDRAT": 6, "CIRCLE": 10, "FINI": 1}
    ignored = {"PARTNO": 1, "INSERT": 4, "CUTTER": 3, "CSI_SET_FLUTE_LENGTH": 3}
    ignored |= {"CSI_SET_EXTENSION_LENGTH": 3, "SELECT": 2, "COOLNT": 3, "SPINDL": 4, "CUTCOM": 4}
    expected = {k: (n, "used") for k, n in used.items()}
    expected |= {k: (n, "ignored") for k, n in ignored.items()}
    expected["CYCLE"] = (6, "unsupported")  # INIT, OFF used; DRILL and DEEP2 not generated
    assert counts == expected
    assert [(u["record"], u["line"]) for u in rep["unsupported"]] == [("CYCLE", 17), ("CYCLE", 38)]
    assert rep["units"] == "mm" and rep["units_source"] == "UNIT/MM at line 2"
    assert rep["records"]["CIRCLE"]["first_line"] == 64
    assert rep["motion_counts"] == {"rapid": 10, "process": 70}  # 42 GOTO + 38 arc points
    assert rep["arcs"]["count"] == 10 and rep["arcs"]["points_added"] == 38
    assert "SolidWorks CAM" in rep["frames"]


def _analytic_arcs(text: str):
    """(start, end, centre, axis) of every CIRCLE, from the GOTO before and after it [mm]."""
    lines = text.splitlines()
    arcs = []
    for i, ln in enumerate(lines):
        if ln.startswith("CIRCLE/"):
            before = next(x for x in reversed(lines[:i]) if x.startswith("GOTO/"))
            after = next(x for x in lines[i + 1 :] if x.startswith("GOTO/"))
            s, e = ([float(v) for v in g.split("/")[1].split(",")[:3]] for g in (before, after))
            c = [float(v) for v in ln.split("/")[1].split(",")[:6]]
            arcs.append((np.array(s), np.array(e), np.array(c[:3]), np.array(c[3:6])))
    return arcs


def _arc_length_mm(s, e, c, n):
    """r·θ, θ counter-clockwise about n (right hand) from s to e, 2π when s = e; planar arcs."""
    n = n / np.linalg.norm(n)
    a, b = s - c - (s - c) @ n * n, e - c - (e - c) @ n * n
    theta = math.atan2(np.cross(a, b) @ n, a @ b) % (2 * math.pi)
    if np.allclose(s, e, atol=1e-9):
        theta = 2 * math.pi
    return np.linalg.norm(a) * theta


@pytest.mark.parametrize("apt", [APT, ROTATE], ids=["SlewMachine", "RotateThin"])
def test_cam_apt_arcs_keep_their_length(apt):
    tol = 1e-4
    text = apt.read_text()
    arcs = _analytic_arcs(text)
    p = load_path(apt, chord_tol=tol)
    rep = p.meta["read_report"]["arcs"]
    assert rep["count"] == len(arcs)
    assert rep["length_m"] == pytest.approx(sum(_arc_length_mm(*a) for a in arcs) * 1e-3)
    # each arc's polyline (start point, the points added for it, the closing GOTO): its
    # length is within the chord tolerance below r·θ
    pts = ReadPoints(source=str(apt), report=ReadReport())
    read_apt(text, pts, chord_tol=tol)
    lines, xyz = np.asarray(pts.lines), np.asarray(pts.p)
    rows = text.splitlines()
    closing = []
    for i, row in enumerate(rows):
        if row.startswith("CIRCLE/"):
            closing.append(next(k for k in range(i + 1, len(rows)) if rows[k].startswith("GOTO/")))
    full = 0
    for (s, e, c, n), k in zip(arcs, closing, strict=True):
        idx = np.flatnonzero(lines == k + 1)
        chain = xyz[np.concatenate([[idx[0] - 1], idx])]
        poly = float(np.sum(np.linalg.norm(np.diff(chain, axis=0), axis=1)))
        analytic = _arc_length_mm(s, e, c, n) * 1e-3
        assert 0 <= analytic - poly <= tol, (k + 1, analytic, poly)
        full += np.allclose(s, e)
    assert rep["full_circles"] == full


def test_cam_apt_solves_and_records_the_report(tmp_path):
    code, out = _solve(tmp_path, "--robot", "fanuc_m16ib", *APT_FLAGS)
    assert code == 0
    run = json.loads((out / "run.json").read_text())
    metrics = json.loads((out / "metrics.json").read_text())
    assert run["read_report"]["units"] == "mm"
    assert metrics["read_report"]["arcs"]["count"] == 10
    assert metrics["process_metrics"]["points"] == 70
    assert metrics["max_position_error"] < 1e-5


def test_fanuc_program_solves(tmp_path):
    code, out = _solve(
        tmp_path, "--robot", "fanuc_m710ic50", "--path", str(LS), "--tool", "0 0 100mm 0 0 0"
    )
    assert code == 0
    assert json.loads((out / "metrics.json").read_text())["complete"]


def test_xacro_robot_with_package_map_solves(tmp_path, capsys):
    code, _ = _solve(tmp_path, "--robot", str(XACRO), *PKG, *APT_FLAGS)
    assert code == 0
    code, _ = _solve(tmp_path, "--robot", str(XACRO), *APT_FLAGS, name="nomap")
    assert code == 2
    assert "--package-dir fanuc_m16ib_support=DIR" in capsys.readouterr().err


def test_urdf_with_missing_meshes_writes_the_replay_with_one_warning(tmp_path, capsys):
    argv = ["--robot", str(URDF), "--flange", "tool0", "--path", str(LS)]
    argv += ["--part-frame", "-2.5 0 0 0 0 0", "--tool", "0 0 100mm 0 0 0", "--html"]
    code, out = _solve(tmp_path, *argv)
    err = capsys.readouterr().err
    assert code == 0 and (out / "replay.html").stat().st_size > 10_000
    assert err.count("warning:") == 1 and "not found" in err and "--package-dir" in err


def test_units_never_silent(tmp_path, capsys):
    # the corpus APT with its UNIT record removed reads as metres: refused, naming --units
    f = tmp_path / "nounits.apt"
    f.write_text(APT.read_text().replace("UNIT/MM\n", ""))
    code, _ = _solve(tmp_path, "--robot", "fanuc_m16ib", "--path", str(f), name="a")
    assert code == 2 and "--units" in capsys.readouterr().err
    code, _ = _solve(
        tmp_path, "--robot", "fanuc_m16ib", "--path", str(f), "--units", "mm", "--flip-axis",
        "--part-frame", "900mm -100mm 300mm 0 0 0", name="b",
    )  # fmt: skip
    assert code == 0
    # a CSV in inches without a unit: within 100 m but far beyond 3x the robot's reach
    g = tmp_path / "inches.csv"
    g.write_text("".join(f"{40 + k},0,{30 + k},0,0,-1\n" for k in range(5)))
    code, _ = _solve(tmp_path, "--robot", "fanuc_m16ib", "--path", str(g), "--speed", "0.1",
                     name="c")  # fmt: skip
    err = capsys.readouterr().err
    assert code == 2 and "millimetres or inches" in err and "--units" in err


def test_unreachable_first_point_says_how_far(tmp_path, capsys):
    g = tmp_path / "far.csv"
    g.write_text("# units: m\n3.5,0,1.0,0,0,-1\n3.6,0,1.0,0,0,-1\n")
    code, _ = _solve(tmp_path, "--robot", "fanuc_m16ib", "--path", str(g), "--speed", "0.1")
    err = capsys.readouterr().err
    assert code == 3
    assert "beyond the reach bound" in err and "--units" in err and "--part-frame" in err


def test_solidworks_csys_is_the_setup_frame_not_a_transform():
    """The tilted setup of the corpus (CSYS z column = 10° about y): SolidWorks CAM writes its
    6-value GOTOs in the part frame with that axis, so points are not moved by [R|t] and every
    tool axis is the CSYS z column (3-value GOTOs of the drilling ops included)."""
    p = load_path(TILT)
    tilt = np.array([-math.sin(math.radians(10)), 0.0, math.cos(math.radians(10))])
    np.testing.assert_allclose(p.e, np.tile(tilt, (len(p.e), 1)), atol=2e-6)
    first = next(ln for ln in TILT.read_text().splitlines() if ln.startswith("GOTO/"))
    np.testing.assert_allclose(p.p[0], [float(v) * 1e-3 for v in first[5:].split(",")[:3]])
    assert "3 not identity" in p.meta["read_report"]["frames"]


@pytest.mark.parametrize(
    "argv",
    [["map", "--psi-step", "90", "--stride", "10"], ["adapt", "--max-evals", "2"]],
    ids=["map", "adapt"],
)
def test_map_and_adapt_print_the_read_report_as_solve_does(argv, tmp_path, capsys):
    code = cli.main([*argv, "--robot", "fanuc_m16ib", *APT_FLAGS, "--out", str(tmp_path / "o")])
    out = capsys.readouterr().out
    assert code in (0, 5)  # adapt: 5 = no better weights, still a finished run
    assert out.startswith(f"read {APT} as apt (content): units mm (UNIT/MM at line 2)")
    assert "arcs: 10 linearised" in out
