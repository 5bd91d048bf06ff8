"""Future-work examples (SPEC §5): Panda (n > 6), UR5 (coupled wrist), IWS on both, and the
symmetric part in pick-and-place."""

from __future__ import annotations

import math

import numpy as np
import pytest
from future_work import (
    methods_table,
    null_space_motion,
    panda_weld_example,
    part_spin,
    part_tool_transform,
    pick_and_place_example,
    ur5_weld_example,
    weld_circle,
)

from twa_pin.model.kinematics import tcp_jacobian, tcp_pose
from twa_pin.model.robot import load_robot
from twa_pin.twa.projectors import task_projector

TOL = 1e-6  # [m] and [rad]: the solver's 1e-7 tolerance with margin


@pytest.fixture(scope="module")
def panda():
    return panda_weld_example(points_per_turn=60)


@pytest.fixture(scope="module")
def ur5():
    return ur5_weld_example(points_per_turn=60)


@pytest.fixture(scope="module")
def pick():
    return pick_and_place_example()


def test_weld_circle_is_closed_after_every_turn():
    path = weld_circle([0.4, 0, 0.2], 0.1, [0, 0, -2.0], points_per_turn=10, turns=2)
    assert (
        len(path) == 21
        and np.allclose(path.p[10], path.p[0])
        and np.allclose(path.p[-1], path.p[0])
    )
    assert np.allclose(path.e, [0, 0, -1.0])


def test_panda_twa_keeps_the_task_and_uses_the_null_space(panda):
    twa, rmrc = panda.runs["twa"], panda.runs["rmrc"]
    assert panda.robot.n == 7
    assert twa.stopped_at is None and twa.metrics["within_limits"]
    assert twa.metrics["max_position_error"] < TOL and twa.metrics["max_tilt_error"] < TOL
    # the intrinsic redundancy moves: (1 − J⁺J)h is in the step; RMRC (J⁺t) has none to 1st order
    assert twa.null_space > 0.05
    assert rmrc.null_space < 0.1 * twa.null_space
    assert not rmrc.metrics["within_limits"]  # the full frame winds joint 7 up


def test_generalised_step_is_the_spin_free_step_plus_null_space_motion(panda):
    """One step of the solver, rebuilt by hand: J Δθ keeps T t, the rest is redundant."""
    from twa_pin.twa.solvers import twa_step

    robot = panda.robot
    q = panda.runs["twa"].result.q[5]
    jac = tcp_jacobian(robot, q)
    e = tcp_pose(robot, q).rotation[:, 2]
    t = np.r_[1e-3, -2e-3, 0.5e-3, 1e-3 * np.cross(e, [1.0, 0, 0])]
    proj = task_projector("spin_free", e)
    h = 0.01 * (robot.mid - q)
    step = twa_step(jac, t, proj, h, np.zeros(7))
    assert np.allclose(proj @ (jac @ step.dq), proj @ t, atol=1e-10)
    null = step.dq - np.linalg.pinv(jac) @ (jac @ step.dq)
    assert np.linalg.norm(null) > 1e-6  # null-space share of h is there


def test_ur5_twa_within_limits_where_full_pose_winds_joint_6(ur5):
    twa = ur5.runs["twa"]
    assert twa.metrics["within_limits"] and twa.metrics["max_position_error"] < TOL
    for m in ("rmrc", "gpm"):
        assert not ur5.runs[m].metrics["within_limits"]
        assert ur5.runs[m].metrics["joint_range"][5] > 4 * math.pi * 0.9
    assert np.allclose(null_space_motion(ur5.robot, twa.result.q), 0.0, atol=1e-9)


def test_iws_picks_joints_on_ur5_and_panda(ur5, panda):
    for ex in (ur5, panda):
        assert ex.iws is not None
        joints, shares = ex.iws
        assert len(joints) == 2 and len(set(joints)) == 2
        assert shares.shape == (ex.robot.n,)
        assert abs(shares.sum() - 1.0) < 1e-9
        assert joints[0] == int(np.argmax(shares)) + 1
    assert ur5.iws[0][0] == 6  # the UR5's spin about a tool axis along its flange is joint 6


def test_part_frame_is_the_tcp_and_off_the_flange_axis():
    robot = load_robot("panda", tool=part_tool_transform(radius=0.04, height=0.1))
    tool = robot.tool
    assert np.allclose(tool[:3, 2] @ [0, 0, 1.0], -1.0)  # part axis opposite the flange z
    off_axis = np.linalg.norm(tool[:2, 3])
    assert abs(off_axis - 0.04) < 1e-12  # held by the rim: 4 cm off the flange axis
    assert tool[2, 3] == pytest.approx(0.1034 + 0.1)


def test_pick_and_place_spin_free_stays_within_limits_where_full_pose_does_not(pick):
    twa = pick.runs["twa"]
    assert twa.stopped_at is None and twa.metrics["within_limits"]
    assert twa.metrics["min_distance_to_limits"] > 0.3
    assert twa.metrics["max_position_error"] < TOL and twa.metrics["max_tilt_error"] < TOL
    # the part axis is vertical at the part's reference point all along
    for q, p in zip(twa.result.q[::20], pick.path.p[::20], strict=True):
        pose = tcp_pose(pick.robot, q)
        assert np.allclose(pose.rotation[:, 2], [0, 0, 1.0], atol=TOL)
        assert np.allclose(pose.translation, p, atol=TOL)
    for m in ("rmrc", "gpm"):
        run = pick.runs[m]
        assert run.stopped_at is None, "the full-pose runs reach every point..."
        assert not run.metrics["within_limits"], "...but outside the joint limits"
    # TWA uses the spin (the part turns about its axis); the full-pose runs keep it
    # (16° with h once per point, the default; 30°+ with h at every iteration)
    assert np.ptp(part_spin(pick, "twa")) > math.radians(10)
    assert np.ptp(part_spin(pick, "rmrc")) < 1e-3
    assert "pick" in pick.name and "| within joint limits | yes | NO | NO |" in methods_table(pick)
