"""APT / CL as CAM systems write it: arcs, frames, motion types, extras, the read report."""

from __future__ import annotations

import math

import numpy as np
import pytest

from twa_pin.errors import InputError, PathFileError
from twa_pin.paths.apt import RAPID_SPEED, linearise_arc
from twa_pin.paths.pathio import detect_format, parse_path


def _arc_part(p, first, last):
    seg = p.p[first : last + 1]
    return float(np.sum(np.linalg.norm(np.diff(seg, axis=0), axis=1)))


@pytest.mark.parametrize("tol", [1e-3, 1e-4, 1e-5])
def test_quarter_arc_keeps_its_length_within_the_chord_tolerance(tol):
    # 6-value form (centre + axis), radius 50 mm, counter-clockwise about +z: 90 degrees
    text = "UNITS/MM\nFEDRAT/600\nGOTO/50,0,0\nCIRCLE/0,0,0,0,0,1\nGOTO/0,50,0\n"
    p = parse_path(text, chord_tol=tol)
    r = 0.05
    radii = np.linalg.norm(p.p[:, :2], axis=1)
    np.testing.assert_allclose(radii, r, atol=1e-12)  # every vertex on the arc
    analytic = r * math.pi / 2
    assert 0 <= analytic - p.length <= tol
    chords = np.linalg.norm(np.diff(p.p, axis=0), axis=1)
    sagitta = r - np.sqrt(r**2 - (chords / 2) ** 2)
    assert sagitta.max() <= tol * (1 + 1e-9)
    arcs = p.meta["read_report"]["arcs"]
    assert arcs["count"] == 1 and arcs["max_chord_error_m"] <= tol
    assert arcs["length_m"] == pytest.approx(analytic)


def test_clockwise_arc_from_a_negative_axis_and_a_full_circle():
    cw = parse_path("UNITS/MM\nFEDRAT/600\nGOTO/50,0,0\nCIRCLE/0,0,0,0,0,-1\nGOTO/0,50,0\n")
    assert cw.length == pytest.approx(0.05 * 1.5 * math.pi, abs=1e-4)  # 270 degrees
    full = parse_path(
        "UNITS/MM\nFEDRAT/600\nGOTO/50,0,0\nCIRCLE/0,0,0,0,0,1,50,0.01\nGOTO/50,0,0\n"
    )
    assert full.length == pytest.approx(2 * math.pi * 0.05, abs=1e-4)
    assert full.meta["read_report"]["arcs"]["full_circles"] == 1
    assert np.ptp(full.p[:, 0]) == pytest.approx(0.1, abs=1e-4)  # the whole circle is there


def test_printed_radius_mismatch_is_noted_and_helix():
    p = parse_path("UNITS/MM\nFEDRAT/600\nGOTO/50,0,0\nCIRCLE/0,0,0,0,0,1,40\nGOTO/0,50,10\n")
    notes = p.meta["read_report"]["notes"]
    assert any("radius 40 printed" in n for n in notes)
    assert np.all(np.diff(p.p[:, 2]) > 0)  # the height grows along the arc: a helix


def test_linearise_arc_direct():
    pts, theta, r, err, length = linearise_arc(
        [1, 0, 0], [-1, 0, 0], [0, 0, 0], [0, 0, 1], chord_tol=1e-3
    )
    assert theta == pytest.approx(math.pi) and r == 1 and err <= 1e-3
    assert np.all(pts[:, 1] > 0)  # counter-clockwise about +z goes through +y


def test_csys_matrix_sets_the_tool_axis_and_leaves_points_in_the_part_frame():
    # SolidWorks CAM: CSYS is the setup frame; GOTO values are already in the part frame
    text = (
        "UNITS/MM\nFEDRAT/600\nGOTO/0,0,0,0,1,0\nGOTO/10,0,0\n"
        "TRNTYP/WORLD,0,0,0\nCSYS/0,-1,0,100,0,0,-1,0,1,0,0,50\nGOTO/10,0,0\nGOTO/20,0,0\n"
    )
    p = parse_path(text)
    np.testing.assert_allclose(p.e[1], [0, 1, 0])  # 3-value GOTO keeps the axis in force
    np.testing.assert_allclose(p.p[2], [0.01, 0.0, 0.0], atol=1e-12)  # not moved by [R|t]
    np.testing.assert_allclose(p.e[2], [0, -1, 0], atol=1e-12)  # R's z column
    np.testing.assert_allclose(p.e[3], [0, -1, 0], atol=1e-12)
    rep = p.meta["read_report"]
    assert "CSYS 12-value" in rep["frames"] and "1 not identity" in rep["frames"]


def test_msys_nx_convention():
    text = "UNITS/MM\nFEDRAT/600\nMSYS/100,0,0,0,1,0,-1,0,0\nGOTO/10,0,0,0,0,1\n"
    p = parse_path(text)
    np.testing.assert_allclose(p.p[0], [0.1, 0.01, 0.0], atol=1e-12)
    assert "NX" in p.meta["read_report"]["frames"]


def test_comment_ending_in_dollar_does_not_continue():
    text = "UNITS/MM\nFEDRAT/600\n$$ a comment that ends in $\nGOTO/0,0,0\nGOTO/10,0,0 $$ x $\n"
    p = parse_path(text)
    assert len(p) == 2 and p.meta["read_report"]["records"]["GOTO"]["first_line"] == 4


def test_goto_with_extra_values_and_cycle_reported_or_strict():
    text = (
        "UNITS/MM\nFEDRAT/600\nGOTO/0,0,0,0,0,1,7,8\nCYCLE/DRILL,FEDTO,5,MMPM,100\n"
        "GOTO/10,0,0\nCYCLE/OFF\n"
    )
    p = parse_path(text)
    rep = p.meta["read_report"]
    assert rep["extras"]["GOTO"] == {"records": 1, "values": 2, "first_line": 3}
    assert rep["unsupported"][0]["line"] == 4 and rep["unsupported"][0]["record"] == "CYCLE"
    with pytest.raises(PathFileError, match="strict") as exc:
        parse_path(text, strict=True)
    assert exc.value.line == 4


def test_rapid_is_a_motion_type_timed_at_rapid_speed_or_skipped():
    text = "UNITS/MM\nFROM/0,0,100\nRAPID\nGOTO/0,0,10\nFEDRAT/MMPM,600\nGOTO/0,0,0\nGOTO/10,0,0\n"
    p = parse_path(text)
    assert list(p.motion) == ["rapid", "rapid", "process", "process"]
    np.testing.assert_allclose(np.diff(p.t)[:1], 0.09 / RAPID_SPEED)
    np.testing.assert_allclose(np.diff(p.t)[1:], [1.0, 1.0])
    assert not p.process_mask[:2].any() and p.process_mask[2:].all()
    q = parse_path(text, skip_rapid=True)
    assert len(q) == 2 and list(q.motion) == ["process", "process"]


def test_moves_before_the_first_fedrat():
    text = "UNITS/MM\nGOTO/0,0,0\nGOTO/10,0,0\nFEDRAT/MMPM,600\nGOTO/20,0,0\n"
    p = parse_path(text)  # timed at the first feed, and said so
    np.testing.assert_allclose(p.t, [0, 1, 2])
    assert any("before the first feed" in n for n in p.meta["read_report"]["notes"])
    q = parse_path(text, speed=0.005)
    np.testing.assert_allclose(q.t, [0, 2, 3])
    with pytest.raises(InputError, match="--speed"):
        parse_path("UNITS/MM\nGOTO/0,0,0\nGOTO/10,0,0\n")


def test_tool_changes_and_rapids_cut_segments():
    text = (
        "UNITS/MM\nLOAD/TOOL,1\nFEDRAT/600\nGOTO/0,0,0\nGOTO/10,0,0\nRAPID\nGOTO/10,0,50\n"
        "LOAD/TOOL,2\nGOTO/20,0,0\nGOTO/30,0,0\n"
    )
    segs = parse_path(text).meta["read_report"]["segments"]
    assert [(s["kind"], s["group"], s["first_point"], s["last_point"]) for s in segs] == [
        ("process", 0, 0, 1),
        ("rapid", 0, 2, 2),
        ("process", 1, 3, 4),
    ]


def test_units_record_variants_and_units_option():
    assert parse_path("UNIT/MM\nFEDRAT/600\nGOTO/1000,0,0\n").p[0, 0] == pytest.approx(1.0)
    p = parse_path("FEDRAT/600\nGOTO/1000,0,0\nGOTO/1000,5,0\n", units="mm")
    assert p.p[0, 0] == pytest.approx(1.0)
    rep = p.meta["read_report"]
    assert rep["units_source"] == "--units" and not rep["units_assumed"]
    q = parse_path("FEDRAT/600\nGOTO/1,0,0\nGOTO/1,0.1,0\n")
    assert q.meta["read_report"]["units_assumed"]
    r = parse_path("x,y,z,i,j,k\n# units: mm\n1000,0,0,0,0,1\n", speed=1.0)
    assert r.p[0, 0] == pytest.approx(1.0) and r.meta["units"] == "mm"


def test_format_by_content_not_extension():
    assert detect_format("TOOL PATH/X,TOOL,MILL\nGOTO/1,2,3\n", "job.txt") == ("apt", "content")
    assert detect_format("0,0,0,0,0,1\n", "job.apt") == ("csv", "content")
    assert detect_format("/PROG A\n/MN\n/POS\n/END\n", "a.txt")[0] == "fanuc"
    p = parse_path("GOTO/0,0,0\nGOTO/1,0,0\n", source="cl.txt", speed=1.0)
    assert p.meta["format"] == "apt"
    with pytest.raises(PathFileError, match="columns"):
        parse_path("GOTO/0,0,0\n", "csv", source="cl.txt")
