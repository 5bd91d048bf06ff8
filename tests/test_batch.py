"""Batch runs: local processes, a failing job among good ones, a local Dask cluster."""

from __future__ import annotations

import pytest

from twa_pin.batch import Job, as_job, run_batch, run_job
from twa_pin.errors import InputError

SMALL = {"samples": 60, "turns": 1}


@pytest.fixture(autouse=True)
def _numpy_kernel(monkeypatch):
    """Spawned workers inherit the environment: skip numba's start-up in short jobs."""
    monkeypatch.setenv("TWA_PIN_NUMBA", "0")


def jobs():
    return [
        {"name": "saddle-twa", "scenario": "m710_saddle_weld", "params": SMALL},
        Job(name="saddle-rmrc", scenario="m710_saddle_weld", params=SMALL, method="rmrc"),
        {
            "name": "sphere",
            "scenario": "m16_sphere_milling",
            "params": {"samples_per_edge": 8, "turns": 1},
            "settings": {"max_iter": 80},
        },
        # fails: a path point the PUMA cannot reach (its scenario moved 5 m away)
        {
            "name": "bad",
            "scenario": "m710_saddle_weld",
            "params": {
                **SMALL,
                "part_frame": [[1, 0, 0, 5.0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]],
            },  # fmt: skip
        },
    ]


def _key(table):
    cols = ["name", "status", "points", "iterations", "max_position_error", "max_tilt_error"]
    return table[cols].fillna(-1).to_dict("records")


def test_local_processes_keep_the_good_jobs():
    res = run_batch(jobs(), workers=2, progress=False)
    t = res.table
    assert list(t["name"]) == ["saddle-twa", "saddle-rmrc", "sphere", "bad"]
    assert list(t["status"]) == ["ok", "ok", "ok", "error"]
    assert res.failed == 1
    bad = t.iloc[3]
    assert bad["error_type"] == "UnreachablePoint" and "\n" not in bad["error"]
    # 60 samples (30 mm steps) with the calibrated TCP 0.3 m off axis 6: some points stop at
    # max_iter a few um off; the 1 mm default path stays at 1e-7 m
    assert (t["points"][:3] > 0).all() and (t["max_position_error"][:3] < 1e-4).all()


def test_run_job_in_process_matches_the_pool():
    row = run_job(jobs()[0], 0)
    res = run_batch(jobs()[:1], workers=1, progress=False)
    assert row["status"] == "ok"
    assert row["iterations"] == res.rows[0]["iterations"]
    assert row["max_position_error"] == pytest.approx(res.rows[0]["max_position_error"])


def test_dask_local_cluster_gives_the_same_table():
    distributed = pytest.importorskip("dask.distributed")
    local = run_batch(jobs(), workers=2, progress=False)
    with distributed.LocalCluster(
        n_workers=2, processes=False, threads_per_worker=1, dashboard_address=None
    ) as cluster:
        res = run_batch(jobs(), scheduler=cluster.scheduler_address, progress=False)
    assert _key(res.table) == _key(local.table)


def test_bad_specs_are_refused_before_running():
    with pytest.raises(InputError, match="unknown key"):
        as_job({"scenario": "m710_saddle_weld", "speeed": 1}, 3)
    with pytest.raises(InputError, match="exactly one"):
        as_job({"robot": "puma500"})
    with pytest.raises(InputError, match="unknown method"):
        as_job({"scenario": "m710_saddle_weld", "method": "magic"})
    with pytest.raises(InputError, match="unknown setting"):
        as_job({"scenario": "m710_saddle_weld", "settings": {"max_iters": 3}})
    with pytest.raises(InputError, match="workers"):
        run_batch(jobs()[:1], workers=0, progress=False)


def test_write_csv(tmp_path):
    res = run_batch(jobs()[:1], workers=1, progress=False)
    files = res.write(tmp_path)
    assert files[0].name == "batch.csv"
    text = files[0].read_text()
    assert text.splitlines()[0].startswith("job,name,robot,scenario,path,method,status")


def test_tool_and_part_frame_as_the_cli_takes_them():
    """A job's ``tool`` may be a catalogue torch name or pose text with units, and its
    ``part_frame`` pose text, exactly as ``--tool`` / ``--part-frame`` take them."""
    import numpy as np

    from twa_pin.batch import _inputs
    from twa_pin.model.tools import tool_transform
    from twa_pin.paths.units import parse_pose
    from twa_pin.scenarios import M710_TORCH_FLIP

    real = "tests/data/real/cam/SlewMachine.apt"
    base = {"path": real, "robot": "fanuc_m16ib", "part_frame": "900mm -100mm 300mm 0 0 0"}
    robot, path, _, _ = _inputs(as_job({**base, "tool": "torch22"}, 0))
    np.testing.assert_allclose(robot.tool, tool_transform("torch22"))
    np.testing.assert_allclose(path.p[0], [0.9, -0.1 + 0.175, 0.3 + 0.025])  # GOTO/0,175.,25.
    robot, _, _, _ = _inputs(as_job({**base, "tool": "0 0 150mm 0 0 90deg"}, 0))
    np.testing.assert_allclose(robot.tool, parse_pose("0 0 0.15 0 0 1.5707963267948966"))
    m710 = {"scenario": "m710_saddle_weld", "params": SMALL, "tool": "torch22"}
    robot, _, _, _ = _inputs(as_job(m710, 0))
    np.testing.assert_allclose(robot.tool, M710_TORCH_FLIP @ tool_transform("torch22"))
    with pytest.raises(InputError, match="torch"):
        _inputs(as_job({**base, "tool": "blowtorch"}, 0))
