"""Algorithm 3.1 along paths: tolerance kept, only the spin used, stops and modes."""

from __future__ import annotations

import numpy as np
import pytest

from twa_pin.errors import InputError, UnreachablePoint
from twa_pin.model.kinematics import tcp_pose
from twa_pin.model.robot import load_robot
from twa_pin.paths.toolpath import ToolPath
from twa_pin.twa.follow import follow_path
from twa_pin.twa.settings import Settings
from twa_pin.twa.task_error import tilt_vector


def circle_path(centre, radius=0.1, n=200, period=20.0, tilt=0.3):
    """A horizontal circle, tool axis tilted `tilt` rad from straight down toward the centre."""
    s = np.linspace(0, 2 * np.pi, n)
    p = np.column_stack(
        [centre[0] + radius * np.cos(s), centre[1] + radius * np.sin(s), np.full(n, centre[2])]
    )
    radial = np.column_stack([np.cos(s), np.sin(s), np.zeros(n)])
    e = np.array([0, 0, -1.0]) * np.cos(tilt) - radial * np.sin(tilt)
    return ToolPath(np.linspace(0, period, n), p, e, name="circle")


@pytest.fixture(scope="module")
def m16():
    return load_robot("fanuc_m16ib", tool=[0.0, 0.0, 0.15, 0.0, 0.0, 0.0])


@pytest.fixture(scope="module")
def path():
    return circle_path((1.1, 0.0, 0.4))


def test_twa_reaches_every_point_within_tolerance(m16, path):
    res = follow_path(m16, path, method="twa", tol_pos=1e-8, tol_tilt=1e-8)
    assert res.complete and len(res) == len(path)
    assert res.pos_error.max() <= 1e-8 and res.tilt_error.max() <= 1e-8
    for i in range(0, len(path), 37):  # independent check through FK
        pose = tcp_pose(m16, res.q[i])
        assert np.linalg.norm(pose.translation - path.p[i]) < 1e-8
        assert np.linalg.norm(tilt_vector(pose.rotation[:, 2], path.e[i])) < 1e-8
    assert res.sub_norms[:, 1].max() > 0  # the joint-limit term did act


def test_twa_redundant_motion_is_the_spin(m16, path):
    """With zero task error the TWA step only spins the tool: TCP and axis stay put."""
    q = follow_path(m16, path, method="twa").q[0]
    one = ToolPath(path.t[:1], path.p[:1], path.e[:1])
    before = tcp_pose(m16, q).copy()
    res = follow_path(m16, one, q, method="twa", fixed_iterations=1, w=0.5)
    after = tcp_pose(m16, res.q[0])
    assert np.linalg.norm(res.q[0] - q) > 1e-4  # it moved
    assert np.linalg.norm(after.translation - before.translation) < 1e-5
    e0, e1 = before.rotation[:, 2], after.rotation[:, 2]
    assert np.linalg.norm(np.cross(e0, e1)) < 1e-5


def test_rmrc_holds_the_full_frame(m16, path):
    res = follow_path(m16, path, method="rmrc")
    rots = path.rotations()
    for i in (0, 50, 150):
        pose = tcp_pose(m16, res.q[i])
        np.testing.assert_allclose(pose.rotation, rots[i], atol=1e-6)


@pytest.mark.parametrize("method", ["augmented", "householder", "gpm"])
def test_other_methods_follow(m16, path, method):
    res = follow_path(m16, path, method=method)
    assert res.pos_error.max() < 1e-6 and res.tilt_error.max() < 1e-6


def test_fixed_iteration_mode(m16, path):
    res = follow_path(m16, path, method="twa", fixed_iterations=3)
    assert np.all(res.iterations[1:] == 3)
    # the start posture is a seed: the first point is solved to tolerance, not 3 iterations
    assert res.pos_error[0] < 1e-6


def test_unreachable_point_stops_with_partial(m16, path):
    p = path.p.copy()
    p[120] = [5.0, 0.0, 0.4]  # 5 m away: out of reach
    bad = ToolPath(path.t, p, path.e)
    with pytest.raises(UnreachablePoint) as info:
        follow_path(m16, bad, method="twa", max_iter=30)
    assert info.value.index == 120
    assert info.value.partial is not None and len(info.value.partial) == 120
    assert not info.value.partial.complete
    assert "path point 120" in str(info.value)


def test_bad_settings_and_q0(m16, path):
    with pytest.raises(InputError, match="unknown method"):
        follow_path(m16, path, method="magic")
    with pytest.raises(InputError, match="q0 has 3 values"):
        follow_path(m16, path, [0, 0, 0])
    with pytest.raises(InputError, match="w has 2 values"):
        follow_path(m16, path, w=[0.1, 0.2])
    with pytest.raises(InputError, match="max_iter"):
        follow_path(m16, path, max_iter=0)
    with pytest.raises(InputError, match="profile has shape"):
        follow_path(m16, path, w=np.zeros((3, 6)))


def test_weight_profile_and_callback(m16, path):
    prof = np.full((len(path), 6), 0.01)
    a = follow_path(m16, path, w=prof)
    b = follow_path(m16, path, w=0.01)
    np.testing.assert_allclose(a.q, b.q, atol=1e-12)
    calls = []

    def weights_fn(i, q, ps, w, k):
        calls.append(ps)
        return w * 2, k

    c = follow_path(m16, path, weights_fn=weights_fn)
    assert len(calls) == len(path) and np.all(np.isfinite(calls))
    np.testing.assert_allclose(c.weights, 0.02)


def test_redundant_step_first_is_one_rate_step_per_point(m16, path):
    """With h on the first iteration only, the self-motion of a point does not depend on how
    many task corrections it needs: a tolerance 1000x tighter gives the same trajectory to
    within the tolerance. With h at every iteration it does not (each correction moves the
    spin again)."""

    def spread(rule):
        a = follow_path(m16, path, w=0.05, redundant_step=rule, tol_pos=1e-7, tol_tilt=1e-7)
        b = follow_path(m16, path, w=0.05, redundant_step=rule, tol_pos=1e-10, tol_tilt=1e-10)
        assert b.iterations.sum() > a.iterations.sum()
        return float(np.abs(a.q - b.q).max())

    assert spread("first") < 1e-5
    assert spread("every") > 100 * spread("first")
    with pytest.raises(InputError, match="unknown redundant_step"):
        follow_path(m16, path, redundant_step="sometimes")


def test_saddle_weld_has_no_joint_jump():
    """The calibrated saddle weld (TCP off joint 6's axis, eq 4.9 on): with h once per point
    no joint jumps; with h at every iteration the points where the latch lets go take 50
    corrections and joint 6 jumps by tens of degrees in one 0.07 s sample."""
    from twa_pin.scenarios import get_scenario

    sc = get_scenario("m710_saddle_weld")
    robot, full = sc.make_robot(), sc.full_path()

    def peak(rule):
        r = follow_path(robot, full, sc.q0, w=sc.w, k=sc.k, redundant_step=rule)
        return float(np.degrees(np.abs(np.diff(r.q, axis=0)).max(1) / np.diff(r.t)).max())

    assert peak("first") < 30.0
    assert peak("every") > 300.0


def test_settings_defaults_are_the_thesis_ones():
    s = Settings()
    assert s.w == 0.01 and s.omega_o == 5.0 and s.method == "twa"


def test_follow_run_in_pieces_equals_one_run(m16, path):
    from twa_pin.twa.follow import FollowRun

    whole = follow_path(m16, path, method="twa", k=0.01)
    run = FollowRun(m16, path, method="twa", k=0.01)
    run.advance(37)
    assert run.done == 37 and len(run.result()) == 37
    run.advance(120).advance()
    pieces = run.result()
    assert run.stopped is None and len(pieces) == len(path)
    np.testing.assert_array_equal(pieces.q, whole.q)
    np.testing.assert_array_equal(pieces.ps, whole.ps)
    np.testing.assert_array_equal(pieces.sub_norms, whole.sub_norms)
    assert pieces.events == whole.events


def test_indices_from_sigma_rows_equal_the_scalar_rule():
    from twa_pin.model.kinematics import indices_from_sigma, indices_from_sigma_rows

    rng = np.random.default_rng(5)
    sig = -np.sort(-rng.uniform(0.0, 2.0, size=(50, 6)), axis=1)
    sig[3, -1] = 0.0  # exactly singular
    mom, cond, ps = indices_from_sigma_rows(sig)
    for i, row in enumerate(sig):
        ref = indices_from_sigma(row)
        assert (mom[i], cond[i], ps[i]) == pytest.approx((ref.mom, ref.cond, ref.ps))
    assert np.isinf(cond[3]) and np.isinf(ps[3])
