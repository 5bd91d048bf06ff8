"""The ``twa-pin`` command on singular, unreachable and limit-breaking paths, its exit codes,
and the local meshcat service (docs/robustness.md lists every case with its test)."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from _synthetic import fk_path

from twa_pin import cli
from twa_pin.model.kinematics import tcp_kinematics
from twa_pin.model.robot import load_robot
from twa_pin.paths.pathio import write_path_csv
from twa_pin.paths.toolpath import ToolPath

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(autouse=True)
def no_plots(monkeypatch):
    """These tests are about exit codes and metrics: skip the (slow) standard plots."""
    import twa_pin.viz.plots

    monkeypatch.setattr(twa_pin.viz.plots, "save_standard_plots", lambda result, out: [])


@pytest.fixture(scope="module")
def m16():
    return load_robot("fanuc_m16ib")


def wrist_singular_curve(n: int = 30) -> np.ndarray:
    """An M-16iB joint curve with q5 = 0 throughout (joints 4 and 6 aligned: σ_min = 0)."""
    s = np.linspace(0.0, 1.0, n)
    q = np.zeros((n, 6))
    q[:, 0] = 0.3 * s
    q[:, 1] = 0.2 + 0.1 * s
    q[:, 2] = -0.3
    q[:, 3] = 0.4 * s
    q[:, 5] = 0.2
    return q


def q_arg(q) -> str:
    return " ".join(repr(float(v)) for v in q)


def run(argv, capsys):
    code = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


# --------------------------------------------------------------------------- unreachable


def test_unreachable_point_exits_3_naming_point_and_distance(m16, tmp_path, capsys):
    q = wrist_singular_curve(12)
    q[:, 4] = 0.5  # away from the wrist singularity
    good = fk_path(m16, q, 2.0)
    p = np.vstack([good.p, [[5.0, 0.0, 0.5]]])  # 5 m from the base: M-16iB reaches ~1.9 m
    e = np.vstack([good.e, good.e[-1:]])
    path = ToolPath(np.append(good.t, 2.5), p, e)
    csv = tmp_path / "far.csv"
    write_path_csv(csv, path)
    out = tmp_path / "out"
    code, stdout, err = run(
        ["solve", "--robot", "fanuc_m16ib", "--path", csv, "--q0", q_arg(q[0]), "--out", out],
        capsys,
    )
    assert code == 3
    assert err.count("\n") == 1 and "Traceback" not in err
    assert "path point 12" in err and "[5.0, 0.0, 0.5]" in err and " m and " in err
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["points"] == 12 and metrics["complete"] is False
    assert metrics["stopped_at_point"] == 12 and metrics["stopped_distance"] > 2.0
    assert any("stopped at point 12" in ev for ev in metrics["events"])
    rows = (out / "joints.csv").read_text().splitlines()
    assert rows[0] == "t,q1,q2,q3,q4,q5,q6" and len(rows) == 13


def test_unreachable_first_point_exits_3_without_files(tmp_path, capsys):
    csv = tmp_path / "far.csv"
    csv.write_text("x,y,z,i,j,k,t\n5,0,0.5,0,0,-1,0\n5,0.1,0.5,0,0,-1,1\n")
    out = tmp_path / "out"
    code, _, err = run(
        ["solve", "--robot", "fanuc_m16ib", "--path", csv, "--q0", "0 0 0 0 -1 0", "--out", out],
        capsys,
    )
    assert code == 3 and "path point 0" in err and "Traceback" not in err
    assert not (out / "joints.csv").exists()


# --------------------------------------------------------------------------- singular


def test_wrist_singular_path_is_damped_not_nan(m16, tmp_path, capsys):
    q = wrist_singular_curve()
    path = fk_path(m16, q, 3.0)
    np.testing.assert_allclose(np.linalg.svd(tcp_kinematics(m16, q[0])[1])[1][-1], 0, atol=1e-12)
    csv = tmp_path / "singular.csv"
    write_path_csv(csv, path)
    out = tmp_path / "out"
    code, stdout, err = run(
        ["solve", "--robot", "fanuc_m16ib", "--path", csv, "--q0", q_arg(q[0]), "--out", out],
        capsys,
    )
    assert code == 0, err
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["damped_steps"] > 0
    assert any("damped steps near a singularity" in ev for ev in metrics["events"])
    assert metrics["max_position_error"] < 1e-6 and metrics["max_tilt_error"] < 1e-6
    joints = np.loadtxt(out / "joints.csv", delimiter=",", skiprows=1)
    assert joints.shape == (30, 7) and np.all(np.isfinite(joints))
    assert "damped steps" in stdout


# --------------------------------------------------------------------------- limits, speed


@pytest.fixture(scope="module")
def fast_path_csv(m16, tmp_path_factory):
    """A reachable path whose joint curve moves q1 by 1 rad in 1 s (fast for a 0.1 rad/s bound)."""
    s = np.linspace(0.0, 1.0, 25)
    q = np.column_stack([s, 0.2 + 0 * s, -0.3 + 0 * s, 0 * s, 0.6 + 0 * s, 0 * s])
    f = tmp_path_factory.mktemp("paths") / "fast.csv"
    write_path_csv(f, fk_path(m16, q, 1.0))
    return f, q[0]


def test_speed_limit_reported_in_metrics(fast_path_csv, tmp_path, capsys):
    f, q0 = fast_path_csv
    base = ["solve", "--robot", "fanuc_m16ib", "--path", f, "--q0", q_arg(q0)]
    code, stdout, _ = run([*base, "--out", tmp_path / "a", "--speed-limit", "0.1"], capsys)
    assert code == 0 and "warning: trajectory violates the speed limit" in stdout
    m = json.loads((tmp_path / "a" / "metrics.json").read_text())
    assert m["within_speed_limits"] is False and m["speed_limit"] == [0.1] * 6
    code, _, _ = run([*base, "--out", tmp_path / "b", "--speed-limit", "100"], capsys)
    assert code == 0
    assert json.loads((tmp_path / "b" / "metrics.json").read_text())["within_speed_limits"]
    code, _, _ = run([*base, "--out", tmp_path / "c"], capsys)
    assert "within_speed_limits" not in json.loads((tmp_path / "c" / "metrics.json").read_text())


def test_strict_exits_4_on_speed_limit(fast_path_csv, tmp_path, capsys):
    f, q0 = fast_path_csv
    argv = ["solve", "--robot", "fanuc_m16ib", "--path", f, "--q0", q_arg(q0), "--strict"]
    code, _, err = run([*argv, "--out", tmp_path / "a", "--speed-limit", "0.1"], capsys)
    assert code == 4 and "speed limit" in err and (tmp_path / "a" / "metrics.json").exists()
    code, _, _ = run([*argv, "--out", tmp_path / "b", "--speed-limit", "100"], capsys)
    assert code == 0


def test_strict_exits_4_on_joint_limit(m16, tmp_path, capsys):
    # start just inside q5's upper limit and follow a path that pushes it out (TWA's spin
    # cannot keep a 5-axis tilt that needs q5 beyond 2.4435 rad)
    s = np.linspace(0.0, 1.0, 20)
    q = np.column_stack([0 * s, 0.2 + 0 * s, -0.3 + 0 * s, 0 * s, 2.40 + 0.2 * s, 0 * s])
    csv = tmp_path / "limit.csv"
    write_path_csv(csv, fk_path(m16, q, 2.0))
    argv = ["solve", "--robot", "fanuc_m16ib", "--path", csv, "--q0", q_arg(q[0]), "--w", "0"]
    code, stdout, _ = run([*argv, "--out", tmp_path / "a"], capsys)
    m = json.loads((tmp_path / "a" / "metrics.json").read_text())
    assert code == 0 and m["within_limits"] is False and "joint limit" in stdout
    code, _, err = run([*argv, "--out", tmp_path / "b", "--strict"], capsys)
    assert code == 4 and "violates a joint limit" in err


@pytest.mark.parametrize("value", ["0", "-1", "fast", "1 2", "nan"])
def test_bad_speed_limit_exits_2(fast_path_csv, tmp_path, capsys, value):
    f, q0 = fast_path_csv
    argv = ["solve", "--robot", "fanuc_m16ib", "--path", f, "--q0", q_arg(q0)]
    code, _, err = run([*argv, "--out", tmp_path / "o", "--speed-limit", value], capsys)
    assert code == 2 and err.startswith("twa-pin: error: --speed-limit") and err.count("\n") == 1
    assert not (tmp_path / "o").exists()


# --------------------------------------------------------------------------- interrupt


def test_interrupt_exits_130_with_no_partial_file(fast_path_csv, tmp_path, capsys, monkeypatch):
    import twa_pin.twa.follow

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(twa_pin.twa.follow.FollowRun, "advance", interrupted)
    f, q0 = fast_path_csv
    out = tmp_path / "o"
    argv = ["solve", "--robot", "fanuc_m16ib", "--path", f, "--q0", q_arg(q0), "--out", out]
    code, _, err = run(argv, capsys)
    assert code == 130 and "interrupted" in err and "Traceback" not in err
    # nothing solved: nothing written (the folder this run created is gone again)
    assert not out.exists()


def test_module_docstring_lists_every_exit_status():
    doc = cli.__doc__
    for code in ("**0**", "**2**", "**3**", "**4**", "**130**"):
        assert code in doc
    assert (cli.EXIT_BAD_INPUT, cli.EXIT_UNREACHABLE, cli.EXIT_LIMITS) == (2, 3, 4)


# --------------------------------------------------------------------------- service


def _listening(port: int) -> set[str]:
    """Local addresses in state LISTEN on ``port`` (from /proc/net/tcp and tcp6)."""
    out = set()
    for name in ("tcp", "tcp6"):
        table = Path("/proc/net") / name
        if table.exists():
            for line in table.read_text().splitlines()[1:]:
                fields = line.split()
                addr, hexport = fields[1].split(":")
                if fields[3] == "0A" and int(hexport, 16) == port:
                    out.add(addr)
    return out


def test_live_viewer_is_local_on_free_ports_and_stops(m16):
    viz = pytest.importorskip("twa_pin.viz.meshcat")
    if not hasattr(viz, "replay"):
        pytest.skip("twa_pin.viz.meshcat has no live server (replay) yet")
    if not Path("/proc/net/tcp").exists():
        pytest.skip("needs /proc/net/tcp to read the listening addresses")
    from twa_pin.twa.follow import follow_path

    q = wrist_singular_curve(8)
    q[:, 4] = 0.5
    result = follow_path(m16, fk_path(m16, q, 1.0), q[0])
    with pytest.raises(RuntimeError, match="inside"):
        with viz.replay(m16, result, max_frames=5) as handle:
            web = int(handle.url.rsplit(":", 1)[1].split("/")[0])
            cmd = int(handle.zmq_url.rsplit(":", 1)[1])
            assert _listening(web) == {"0100007F"} and _listening(cmd) == {"0100007F"}
            proc = handle.process
            raise RuntimeError("error inside the with block")
    assert proc.poll() is not None  # stopped even though the block raised
    deadline = time.monotonic() + 5.0
    while (_listening(web) or _listening(cmd)) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not _listening(web) and not _listening(cmd)


def test_cli_replay_command_is_local_and_stops_its_server(m16, tmp_path, capsys, monkeypatch):
    """``twa-pin replay DIR``: the server listens on 127.0.0.1 only (free ports) while the
    command runs, and is gone when it returns."""
    parser = cli.build_parser()
    choices = next(a for a in parser._actions if a.dest == "command").choices
    if "replay" not in choices:
        pytest.skip("no 'twa-pin replay' command yet (twa_pin/cli_replay.py)")
    if not Path("/proc/net/tcp").exists():
        pytest.skip("needs /proc/net/tcp to read the listening addresses")
    import twa_pin.viz.meshcat

    q = wrist_singular_curve(8)
    q[:, 4] = 0.5
    csv = tmp_path / "p.csv"
    write_path_csv(csv, fk_path(m16, q, 1.0))
    out = tmp_path / "out"
    argv = ["solve", "--robot", "fanuc_m16ib", "--path", csv, "--q0", q_arg(q[0]), "--out", out]
    assert run(argv, capsys)[0] == 0
    seen = {}
    real_replay = twa_pin.viz.meshcat.replay

    def watched(*args, **kwargs):
        handle = real_replay(*args, **kwargs)
        seen["web"] = int(handle.url.rsplit(":", 1)[1].split("/")[0])
        seen["cmd"] = int(handle.zmq_url.rsplit(":", 1)[1])
        seen["addresses"] = _listening(seen["web"]) | _listening(seen["cmd"])
        seen["process"] = handle.process
        return handle

    monkeypatch.setattr(twa_pin.viz.meshcat, "replay", watched)
    code, stdout, _ = run(["replay", out, "--seconds", "0.3"], capsys)
    assert code == 0 and "replay server stopped" in stdout
    assert seen["addresses"] == {"0100007F"}  # 127.0.0.1 only, for both sockets
    assert seen["process"].poll() is not None
    assert not _listening(seen["web"]) and not _listening(seen["cmd"])


# --------------------------------------------------------------------------- subprocess


def test_subprocess_bad_input_prints_one_line_no_traceback(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("x,y,z,i,j,k,t\n0.5,0,0.5,0,0,1,0\n0.6,0,nan,0,0,1,1\n")
    proc = subprocess.run(
        [sys.executable, "-m", "twa_pin.cli", "solve", "--robot", "fanuc_m16ib",
         "--path", str(bad), "--out", str(tmp_path / "o")],
        capture_output=True, text=True, cwd=ROOT, timeout=120,
    )  # fmt: skip
    assert proc.returncode == 2
    assert proc.stderr == f"twa-pin: error: {bad}:3: field 'z': 'nan' is not finite\n"
    good = tmp_path / "good.csv"
    good.write_text("x,y,z,i,j,k,t\n0.5,0,0.5,0,0,1,0\n0.6,0,0.5,0,0,1,1\n")
    # passes twa_pin's own checks, fails in urdfdom, which prints to file descriptor 2
    two_roots = tmp_path / "two_roots.urdf"
    two_roots.write_text('<robot name="r"><link name="a"/><link name="b"/></robot>')
    proc = subprocess.run(
        [sys.executable, "-m", "twa_pin.cli", "solve", "--robot", str(two_roots),
         "--path", str(good), "--out", str(tmp_path / "o")],
        capture_output=True, text=True, cwd=ROOT, timeout=120,
    )  # fmt: skip
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1, proc.stderr
    assert proc.stderr.startswith(f"twa-pin: error: {two_roots}: Pinocchio cannot build")
    assert "Two root links" in proc.stderr and "Traceback" not in proc.stderr


# --------------------------------------------------------------------------- demo


def test_redundant_step_option_reaches_the_run(fast_path_csv, tmp_path, capsys):
    f, q0 = fast_path_csv
    base = ["solve", "--robot", "fanuc_m16ib", "--path", f, "--q0", q_arg(q0), "--no-plots"]
    joints = {}
    for rule in ("first", "every"):
        out = tmp_path / rule
        code, _, _ = run([*base, "--out", out, "--w", "0.3", "--redundant-step", rule], capsys)
        assert code == 0
        joints[rule] = np.loadtxt(out / "joints.csv", delimiter=",", skiprows=1)
    # each correction moves the spin again under "every": a different trajectory
    assert np.abs(joints["every"] - joints["first"]).max() > 1e-6
    with pytest.raises(SystemExit) as info:  # argparse's own one-line usage error
        run([*base, "--out", tmp_path / "x", "--redundant-step", "often"], capsys)
    assert info.value.code == 2


def test_demo_writes_the_side_by_side_and_the_replay(tmp_path, capsys):
    out = tmp_path / "demo"
    assert cli.main(["demo", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "| metric | rmrc | twa | twa_adapted |" in text
    assert "| within joint limits | NO | yes | yes |" in text  # rmrc winds joint 6 past 2π
    for sub in ("rmrc", "twa", "twa_adapted"):
        assert (out / sub / "metrics.json").is_file()  # plots are stubbed out in this file
    assert (out / "twa" / "replay.html").stat().st_size > 100_000
    assert (out / "twa_adapted" / "weights.json").is_file()
    for sub in ("twa", "twa_adapted"):  # no joint jump (h once per point; with h at every
        m = json.loads((out / sub / "metrics.json").read_text())  # iteration: 129, 416 deg/s)
        assert np.degrees(m["max_joint_speed"]) < 60.0, (sub, m["max_joint_speed"])
    assert cli.main(["demo", "--out", str(out)]) == 0  # reruns into its own folder


def test_flip_axis_negates_the_file_axis(tmp_path, capsys):
    """Classic APT writes i,j,k from the tip toward the spindle: --flip-axis turns it."""
    f = tmp_path / "up.csv"
    f.write_text("x,y,z,i,j,k,t\n1.1,0,0.4,0,0,1,0\n1.1,0.01,0.4,0,0,1,1\n")
    out = tmp_path / "o"
    argv = ["solve", "--robot", "fanuc_m16ib", "--tool", "0 0 0.15 0 0 0", "--path", str(f)]
    code = cli.main([*argv, "--flip-axis", "--out", str(out)])
    assert code == 0, capsys.readouterr().err
    rows = [r for r in (out / "path.csv").read_text().splitlines() if r[:1].isdigit()]
    assert all(float(r.split(",")[5]) == -1.0 for r in rows)  # k of the solved path


@pytest.mark.parametrize("robot", ["fanuc_m16ib", "fanuc_m710ic50"])
def test_tool_catalogue_name_is_accepted_where_a_tool_is(tmp_path, capsys, robot):
    from twa_pin.model.tools import tool_transform
    from twa_pin.scenarios import M710_TORCH_FLIP

    f = tmp_path / "p.csv"
    f.write_text("x,y,z,i,j,k,t\n1.1,0,0.4,0,0,-1,0\n1.1,0.01,0.4,0,0,-1,1\n")
    out = tmp_path / "o"
    argv = ["solve", "--robot", robot, "--tool", "torch22", "--path", str(f), "--out", str(out)]
    assert cli.main(argv) in (0, 3), capsys.readouterr().err
    tool = np.array(json.loads((out / "run.json").read_text())["tool"])
    want = tool_transform("torch22")
    if robot == "fanuc_m710ic50":  # its flange z points into the wrist: the flip first
        want = M710_TORCH_FLIP @ want
    np.testing.assert_allclose(tool, want, atol=1e-12)


def test_unknown_tool_name_exits_2_listing_the_catalogue(tmp_path, capsys):
    f = tmp_path / "p.csv"
    f.write_text("x,y,z,i,j,k,t\n1.1,0,0.4,0,0,-1,0\n1.1,0.01,0.4,0,0,-1,1\n")
    argv = ["solve", "--robot", "fanuc_m16ib", "--tool", "torch99", "--path", str(f)]
    assert cli.main([*argv, "--out", str(tmp_path / "o")]) == 2
    assert "torch22, torch45" in capsys.readouterr().err


def test_readme_solve_example_runs(tmp_path, capsys):
    """docs/examples/weld.csv, the file README's `twa-pin solve --path` line points at."""
    weld = Path(__file__).resolve().parents[1] / "docs" / "examples" / "weld.csv"
    out = tmp_path / "out"
    argv = ["solve", "--robot", "fanuc_m16ib", "--tool", "0 0 0.15 0 0 0", "--path", str(weld)]
    assert cli.main([*argv, "--out", str(out)]) == 0, capsys.readouterr().err
    assert (out / "joints.csv").read_text().startswith("t,q1,q2,q3,q4,q5,q6\n")


def test_scenarios_lists_every_scenario(capsys):
    from twa_pin.scenarios import SCENARIOS

    assert cli.main(["scenarios"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [line.split()[0] for line in lines] == list(SCENARIOS)
    assert "fanuc_m710ic50" in lines[2] and "§3.5" in lines[2]


def test_map_of_the_demo_scenario_has_structure_along_the_spin(tmp_path, capsys):
    """At most path points ω_mom varies along ψ by more than 10 % of its mean: the bent torch's
    spin reshapes the arm (with a TCP on axis 6 the map would be vertical stripes)."""
    out = tmp_path / "map"
    argv = ["map", "--scenario", "m710_saddle_weld_torch22", "--stride", "40"]
    assert cli.main([*argv, "--psi-step", "15", "--field", "mom", "--out", str(out)]) == 0
    mom = np.load(out / "redundancy_map.npz")["mom"]
    rows = np.isfinite(mom).sum(axis=1) >= 2
    mean = np.nanmean(mom[rows], axis=1)
    spread = np.nanmax(mom[rows], axis=1) - np.nanmin(mom[rows], axis=1)
    assert rows.sum() >= 0.8 * len(mom)
    assert np.mean(spread > 0.1 * mean) > 0.5


# --------------------------------------------------------------------------- phases, plots


def test_no_plots_and_verbose_phase_times(fast_path_csv, tmp_path, capsys):
    """--no-plots writes no figure; -v prints each phase's CPU and wall time (saying what they
    measure) to stderr, not stdout; the bar is off without a TTY (stderr holds no bar)."""
    f, q0 = fast_path_csv
    argv = ["solve", "--robot", "fanuc_m16ib", "--path", f, "--q0", q_arg(q0), "--no-plots"]
    code, stdout, err = run([*argv, "--out", tmp_path / "a", "-v"], capsys)
    assert code == 0
    assert not list((tmp_path / "a").glob("*.png"))
    assert (tmp_path / "a" / "joints.csv").exists()
    phases = [line for line in err.splitlines() if line.startswith("phase ")]
    assert len(phases) == 4 and all("s CPU (user+sys of this process)" in p for p in phases)
    assert all("s wall" in p and "peak RSS" in p for p in phases)
    assert "total:" in err and "phase" not in stdout and "\r" not in err
    assert "wall (the chosen start's run only)" in stdout
    code, _, err = run([*argv, "--out", tmp_path / "b", "--quiet"], capsys)
    assert code == 0 and err == ""


def test_verbose_phases_say_what_their_time_and_peak_measure(capsys):
    """--verbose: each phase line names its CPU clock, its wall time and whose peak RSS it is
    (the phase's own where the kernel lets the peak be reset, else the process's so far)."""
    import re

    from twa_pin.cli.common import Phases, _reset_peak_rss

    phases = Phases(verbose=True)
    with phases("big"):
        block = np.ones(40 * 2**20 // 8)  # 40 MiB touched inside the phase
        del block
    with phases("small"):
        pass
    err = capsys.readouterr().err.splitlines()
    pat = r"phase (\w+): [0-9.]+ s CPU \(user\+sys of this process\), [0-9.]+ s wall, peak RSS "
    pat += r"(of this phase|of the process so far) ([0-9]+) MiB"
    rows = [re.fullmatch(pat, line) for line in err]
    assert all(rows) and [r.group(1) for r in rows] == ["big", "small"]
    if _reset_peak_rss():  # Linux: the second phase does not carry the first one's peak
        assert rows[0].group(2) == "of this phase"
        assert phases.peaks["small"] < phases.peaks["big"] - 20


def test_bar_callbacks_show_the_stage_and_move_by_points():
    from twa_pin.cli.common import bar_callbacks

    class Bar:
        n, postfix = 0, ""

        def update(self, k):
            self.n += k

        def set_postfix_str(self, text):
            self.postfix = text

    bar = Bar()
    stage, point = bar_callbacks(bar, "start search: ")
    stage("seed run")
    assert bar.postfix == "start search: seed run"
    for i in range(1, 1001):
        point(i, 1000)
    assert bar.n == 1000
