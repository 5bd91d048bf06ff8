"""The fused kernels of twa_pin.twa.fast give the reference loop's numbers (no timing here)."""

from __future__ import annotations

import numpy as np
import pytest

from twa_pin.errors import InputError
from twa_pin.model.robot import load_robot
from twa_pin.paths.toolpath import ToolPath
from twa_pin.scenarios import get_scenario
from twa_pin.twa import fast
from twa_pin.twa.follow import follow_path
from twa_pin.twa.point import FollowState
from twa_pin.twa.settings import Settings

BACKENDS = ["numpy"] + (["numba"] if fast.numba_available() else [])


def _run(robot, path, q0, backend, monkeypatch, **kw):
    monkeypatch.setenv("TWA_PIN_NUMBA", "1" if backend == "numba" else "0")
    return follow_path(robot, path, q0, kernel="fast", **kw)


def _same(res, ref, tol=1e-10):
    assert res.q.shape == ref.q.shape
    assert np.abs(res.q - ref.q).max() <= tol
    assert np.array_equal(res.iterations, ref.iterations)
    assert np.abs(res.pos_error - ref.pos_error).max() <= tol
    assert np.abs(res.tilt_error - ref.tilt_error).max() <= tol
    assert np.abs(res.orient_error - ref.orient_error).max() <= tol
    assert np.abs(res.sub_norms - ref.sub_norms).max() <= tol
    assert np.allclose(res.mom, ref.mom, rtol=1e-9, atol=1e-12)
    assert np.array_equal(res.damped, ref.damped)
    assert np.array_equal(res.singular_active, ref.singular_active)


@pytest.fixture(scope="module")
def saddle():
    sc = get_scenario("m710_saddle_weld", samples=300, turns=1)
    robot = load_robot(sc.robot, tool=sc.tool)
    q0 = follow_path(robot, sc.path, None, method="twa", w=sc.w, kernel="reference").q[0]
    return sc, robot, q0


@pytest.fixture(scope="module")
def sphere():
    sc = get_scenario("m16_sphere_milling", samples_per_edge=20, turns=1)
    robot = load_robot(sc.robot, tool=sc.tool)
    q0 = follow_path(robot, sc.path, sc.q0, w=sc.w, kernel="reference").q[0]
    return sc, robot, q0


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("method", ["twa", "rmrc", "augmented"])
def test_saddle_weld_same_trajectory(saddle, method, backend, monkeypatch):
    sc, robot, q0 = saddle
    ref = follow_path(robot, sc.path, q0, method=method, w=sc.w, kernel="reference")
    res = _run(robot, sc.path, q0, backend, monkeypatch, method=method, w=sc.w)
    _same(res, ref)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("method", ["twa", "augmented"])
def test_both_redundant_step_rules_same_trajectory(saddle, method, backend, monkeypatch):
    """h on the first iteration only (the default) and on every iteration: the kernels follow
    the reference in both, the θ_Ts latch included (k > 0, ω_o low enough to act)."""
    sc, robot, q0 = saddle
    for rule in ("first", "every"):
        kw = dict(method=method, w=sc.w, k=0.01, omega_o=3.0, redundant_step=rule)
        ref = follow_path(robot, sc.path, q0, kernel="reference", **kw)
        res = _run(robot, sc.path, q0, backend, monkeypatch, **kw)
        _same(res, ref)
        if method == "twa":
            assert ref.singular_active.any()


@pytest.mark.parametrize("backend", BACKENDS)
def test_sphere_milling_with_singularity_term(sphere, backend, monkeypatch):
    """Second scenario, k > 0 (per-posture SVD and the θ_Ts latch), fixed-iteration mode."""
    sc, robot, q0 = sphere
    for kw in ({"k": 0.05, "omega_o": 1.0}, {"fixed_iterations": 3}):
        ref = follow_path(robot, sc.path, q0, w=sc.w, kernel="reference", **kw)
        res = _run(robot, sc.path, q0, backend, monkeypatch, w=sc.w, **kw)
        _same(res, ref)
    # the latch really did act in the first case
    ref = follow_path(robot, sc.path, q0, w=sc.w, k=0.05, omega_o=1.0, kernel="reference")
    assert ref.singular_active.any()


def _random_urdf(rng, path):
    """A random serial 6R arm as URDF text: random link offsets and joint axes."""
    links = ['<link name="base"/>']
    joints = []
    parent = "base"
    for j in range(6):
        xyz = rng.uniform(-0.3, 0.3, 3)
        xyz[2] = abs(xyz[2]) + 0.05
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        name = f"l{j + 1}"
        links.append(f'<link name="{name}"/>')
        joints.append(
            f'<joint name="j{j + 1}" type="revolute"><parent link="{parent}"/>'
            f'<child link="{name}"/><origin xyz="{xyz[0]} {xyz[1]} {xyz[2]}" rpy="0 0 0"/>'
            f'<axis xyz="{axis[0]} {axis[1]} {axis[2]}"/>'
            f'<limit lower="-3" upper="3" effort="1" velocity="1"/></joint>'
        )
        parent = name
    links.append('<link name="flange"/>')
    joints.append(
        f'<joint name="jf" type="fixed"><parent link="{parent}"/><child link="flange"/>'
        '<origin xyz="0 0 0.1" rpy="0 0 0"/></joint>'
    )
    path.write_text(f'<robot name="rand">{"".join(links)}{"".join(joints)}</robot>')
    return path


@pytest.mark.parametrize("backend", BACKENDS)
def test_random_robots_same_trajectory(rng, tmp_path, backend, monkeypatch):
    """Random 6R arms, a small circle around the TCP of a random posture, random weights."""
    done = 0
    for i in range(12):
        urdf = _random_urdf(rng, tmp_path / f"r{i}.urdf")
        robot = load_robot(str(urdf), tool=[0.0, 0.0, 0.05, 0.0, 0.0, 0.0], flange="flange")
        q0 = rng.uniform(-1.5, 1.5, 6)
        from twa_pin.model.kinematics import tcp_pose

        pose = tcp_pose(robot, q0)
        n = 40
        s = np.linspace(0, 2 * np.pi, n)
        u, v = pose.rotation[:, 0], pose.rotation[:, 1]
        p = pose.translation + 0.01 * (np.outer(np.cos(s) - 1, u) + np.outer(np.sin(s), v))
        e = np.tile(pose.rotation[:, 2], (n, 1))
        path = ToolPath(np.linspace(0, 4, n), p, e, name="rand")
        w = rng.uniform(0, 0.05, 6)
        for method in ("twa", "rmrc", "augmented"):
            try:
                ref = follow_path(robot, path, q0, method=method, w=w, kernel="reference")
            except Exception:  # unreachable / singular random arm: not a kernel question
                continue
            if np.any(ref.iterations >= 50):
                # a near-singular arm whose point stops at the iteration cap, above tolerance:
                # the solvers' rounding (LU here, SVD there), amplified by ~1/σ_min over 50
                # non-converging corrections, decides the rest of the run; not a kernel question
                continue
            res = _run(robot, path, q0, backend, monkeypatch, method=method, w=w)
            _same(res, ref, tol=1e-9)
            done += 1
    assert done >= 12


def test_kernel_setting_and_dispatch(saddle, monkeypatch):
    sc, robot, q0 = saddle
    path = sc.path
    with pytest.raises(InputError, match="kernel"):
        Settings(kernel="turbo").check()

    def kernel(**kw):
        return fast.make_kernel(FollowState(robot, path, Settings(**kw).check()))

    assert kernel(kernel="reference") is None
    assert kernel() is not None  # auto
    # gpm has no fused kernel: auto falls back to the reference, fast says why
    assert kernel(method="gpm") is None
    with pytest.raises(InputError, match="no fused kernel"):
        kernel(method="gpm", kernel="fast")
    with pytest.raises(InputError, match="spin-free"):
        kernel(task="full_pose", kernel="fast")
    monkeypatch.setenv("TWA_PIN_NUMBA", "0")
    assert kernel().backend == "numpy"


def test_one_pinocchio_pass_per_iteration(saddle, monkeypatch):
    """The last posture of a point is the first of the next: not evaluated twice."""
    sc, robot, q0 = saddle
    monkeypatch.setenv("TWA_PIN_NUMBA", "0")
    s = Settings(w=sc.w).check()
    kernel = fast.make_kernel(FollowState(robot, sc.path, s))
    q, iters = q0, 0
    w, k = np.asarray(sc.w, dtype=float), np.zeros(6)
    for i in range(len(sc.path)):
        rec = kernel.solve_point(i, q, w, k)
        q, iters = rec.q, iters + rec.iterations
    assert kernel.evaluations == iters + 1


def test_damped_fallback_matches_reference(monkeypatch):
    """Through a wrist singularity (joint 5 at 0) the damped fallback gives the reference's
    numbers, and flags the same points."""
    robot = load_robot("fanuc_m16ib", tool=[0.0, 0.0, 0.15, 0.0, 0.0, 0.0])
    from twa_pin.model.kinematics import tcp_pose

    q0 = np.array([0.0, 0.3, -0.2, 0.0, 0.02, 0.0])
    n = 30
    ps, es = [], []
    for t in np.linspace(0, 1, n):
        q = q0 + t * np.array([0.0, 0.0, 0.0, 0.0, -0.04, 0.0])
        pose = tcp_pose(robot, q)
        ps.append(pose.translation)
        es.append(pose.rotation[:, 2])
    path = ToolPath(np.linspace(0, 3, n), np.array(ps), np.array(es), name="through-wrist")
    damping = (2.0, 0.05)  # a wide damping band: the guard trips
    ref = follow_path(robot, path, q0, kernel="reference", damping=damping)
    assert ref.damped.any()
    for backend in BACKENDS:
        res = _run(robot, path, q0, backend, monkeypatch, damping=damping)
        _same(res, ref)


def test_reference_iteration_fallback_is_exact(saddle, monkeypatch):
    """Every other core call handed to the reference iteration: same numbers."""
    sc, robot, q0 = saddle
    monkeypatch.setenv("TWA_PIN_NUMBA", "0")
    calls = {"n": 0}
    step = fast._step_py  # the numpy backend's step: None hands the iteration over

    def flaky(*args):
        calls["n"] += 1
        return None if calls["n"] % 2 else step(*args)

    monkeypatch.setattr(fast, "_step_py", flaky)
    ref = follow_path(robot, sc.path, q0, w=sc.w, kernel="reference")
    res = follow_path(robot, sc.path, q0, w=sc.w, kernel="fast")
    assert calls["n"] > len(sc.path)
    _same(res, ref)


def _random_case(rng, singular=False):
    """A random Jacobian, TCP pose, posture and parameter vector for the twa cores."""
    from scipy.spatial.transform import Rotation

    jac = rng.normal(size=(6, 6))
    if singular:
        jac[:, 5] = jac[:, 4] * (1 + 1e-9)  # σ_min ≈ 0
    hom = np.eye(4)
    hom[:3, :3] = Rotation.from_rotvec(rng.normal(size=3)).as_matrix()
    hom[:3, 3] = rng.normal(size=3)
    q = rng.uniform(-2, 2, size=6)
    prm = np.zeros(fast.P_SIZE)
    prm[[fast.TOL_POS, fast.TOL_TILT, fast.EPS, fast.MAX_STEP]] = [1e-7, 1e-7, 1e-3, 0.3]
    prm[fast.MID : fast.MID + 6] = rng.uniform(-1, 1, size=6)
    prm[fast.W : fast.W + 6] = rng.uniform(0, 0.05, size=6)
    prm[fast.PD : fast.PD + 3] = hom[:3, 3] + 0.01 * rng.normal(size=3)
    e_d = hom[:3, 2] + 0.05 * rng.normal(size=3)
    prm[fast.ED : fast.ED + 3] = e_d / np.linalg.norm(e_d)
    prm[fast.HS : fast.HS + 6] = 0.01 * rng.normal(size=6)
    return jac, hom, q, prm


def _reference_twa(jac, hom, q, prm, use_hs):
    """The same iteration through the one home of each rule (task_error, joint_limit_term,
    twa_step with the spin-free projector, step_scale)."""
    import pinocchio as pin

    from twa_pin.twa.iteration import step_scale
    from twa_pin.twa.projectors import get_task, task_projector
    from twa_pin.twa.secondary import joint_limit_term
    from twa_pin.twa.solvers import Damping, twa_step
    from twa_pin.twa.task_error import task_error

    pose = pin.SE3(hom)
    t, ep, eo = task_error(pose, prm[fast.PD : fast.PD + 3], prm[fast.ED : fast.ED + 3], None)
    e = hom[:3, 2]
    h_j = joint_limit_term(q, prm[fast.MID : fast.MID + 6], prm[fast.W : fast.W + 6])
    h_s = prm[fast.HS : fast.HS + 6] if use_hs else np.zeros(6)
    proj = task_projector(get_task("spin_free"), e)
    st = twa_step(jac, t, proj, h_j, h_s, Damping(eps=prm[fast.EPS]))
    scale = step_scale(st.dq, prm[fast.MAX_STEP])
    return q + scale * st.dq, scale * st.parts, st.damped, ep, eo


@pytest.mark.parametrize("backend", BACKENDS)
def test_twa_cores_equal_the_one_home_of_each_rule_on_random_inputs(backend, rng):
    """The compiled / float copies of the tilt, h_J, the step, the scaling and the guard inside
    the twa cores give the reference functions' numbers (the blocks that stay repeated)."""
    core = fast._numba_core() if backend == "numba" else fast._twa_core_py
    steps = fallbacks = 0
    for trial in range(200):
        jac, hom, q, prm = _random_case(rng, singular=trial % 10 == 9)
        use_hs = trial % 2 == 0
        out = np.empty(6)
        status = core(jac, hom, prm, q, out, fast.USE_HS if use_hs else 0)
        q_ref, parts, damped, ep, eo = _reference_twa(jac, hom, q, prm, use_hs)
        assert prm[fast.EP] == pytest.approx(ep, rel=1e-12, abs=1e-15)
        assert prm[fast.EO] == pytest.approx(eo, rel=1e-12, abs=1e-15)
        if status == fast._STEP:
            steps += 1
            assert not damped  # the guard passed where the reference did not damp
            assert np.allclose(out, q_ref, rtol=1e-9, atol=1e-11)
            assert np.allclose(prm[fast.PARTS : fast.PARTS + 3], parts, rtol=1e-9, atol=1e-12)
        else:
            assert status == fast._FALLBACK
            fallbacks += 1
            assert damped  # the reference damps where the core hands over
        prm[fast.PARTS : fast.PARTS + 3] = 0.0
    assert steps >= 150 and fallbacks >= 10


@pytest.mark.parametrize("backend", BACKENDS)
def test_core_stop_rule_equals_should_stop(backend, rng):
    """MUST_STOP / CAN_CONV of the cores are iteration.should_stop split in two."""
    from twa_pin.twa.iteration import should_stop

    core = fast._numba_core() if backend == "numba" else fast._twa_core_py
    for _ in range(100):
        jac, hom, q, prm = _random_case(rng)
        if rng.random() < 0.5:  # a converged point
            prm[fast.PD : fast.PD + 3] = hom[:3, 3]
            prm[fast.ED : fast.ED + 3] = hom[:3, 2]
        it, cap = int(rng.integers(0, 4)), int(rng.integers(1, 4))
        fixed = None if rng.random() < 0.5 else cap
        kernel = object.__new__(fast.FastKernel)
        flags = fast.FastKernel._flags(kernel, it, cap, fixed)
        status = core(jac, hom, prm, q, np.empty(6), flags | fast.ERROR_ONLY)
        expected = should_stop(it, cap, fixed, prm[fast.EP], prm[fast.EO], 1e-7, 1e-7)
        assert (status == fast._STOP) == expected


@pytest.mark.parametrize("compiled", [False, True])
def test_jacobi_singular_values_equal_lapack_on_random_inputs(compiled, rng):
    """The point core's singular values (one-sided Jacobi) are LAPACK's to rounding, also
    near a singularity (σ_min ≈ 0) and for rank-deficient matrices."""
    if compiled and not fast.numba_available():
        pytest.skip("numba not installed")
    jacobi = fast.compiled_jacobi_sv() if compiled else None
    for trial in range(300):
        j = rng.normal(size=(6, 6)) * rng.uniform(0.01, 3.0, size=6)
        if trial % 5 == 0:
            j[:, 5] = j[:, 4] * (1 + 10.0 ** -rng.integers(3, 12))
        if trial % 17 == 0:
            j[:, 3] = 0.0
        ref = np.linalg.svd(j, compute_uv=False)
        if compiled:
            got = np.empty(6)
            jacobi(j, got)
        else:
            got = fast._jacobi_sv_py(j)
        assert np.all(np.diff(got) <= 0)
        assert np.allclose(got, ref, rtol=0, atol=1e-13 * ref[0])


def _numba_only():
    if not fast.numba_available():
        pytest.skip("numba not installed")


def test_point_core_stretches_equal_the_reference(saddle, monkeypatch):
    """The compiled point core (whole stretches of points) gives the reference's numbers with
    a singularity weight, in the fixed-iteration mode and with a weight profile."""
    _numba_only()
    sc, robot, q0 = saddle
    monkeypatch.setenv("TWA_PIN_NUMBA", "1")
    calls = {"n": 0}
    original = fast.FastKernel.advance_twa

    def counted(self, *args, **kwargs):
        calls["n"] += 1
        return original(self, *args, **kwargs)

    monkeypatch.setattr(fast.FastKernel, "advance_twa", counted)
    n = len(sc.path)
    w_prof = np.tile(np.asarray(sc.w, dtype=float), (n, 1)) * np.linspace(0.5, 2, n)[:, None]
    for kw in ({"k": 0.05}, {"fixed_iterations": 3}, {"w": w_prof, "k": 0.02, "omega_o": 2.0}):
        kw = {"w": sc.w, **kw}
        ref = follow_path(robot, sc.path, q0, kernel="reference", **kw)
        res = follow_path(robot, sc.path, q0, kernel="fast", **kw)
        _same(res, ref)
        assert res.events == ref.events
    assert calls["n"] >= 3


def test_point_core_stops_where_the_reference_stops(saddle, monkeypatch):
    """An out-of-reach point: the same UnreachablePoint and partial result."""
    from twa_pin.errors import UnreachablePoint

    _numba_only()
    sc, robot, q0 = saddle
    monkeypatch.setenv("TWA_PIN_NUMBA", "1")
    p = sc.path.p.copy()
    p[150] += [3.0, 0.0, 0.0]
    bad = ToolPath(sc.path.t, p, sc.path.e)
    errors = []
    for kernel in ("reference", "fast"):
        with pytest.raises(UnreachablePoint) as info:
            follow_path(robot, bad, q0, kernel=kernel, w=sc.w)
        errors.append(info.value)
    ref, res = errors
    assert res.index == ref.index == 150 and str(res) == str(ref)
    _same(res.partial, ref.partial)


def test_warm_started_jacobi_equals_lapack_along_a_drifting_matrix(rng):
    """The point core's warm-started Jacobi (the right singular vectors of the last call as a
    start, reset every V_RESET calls) stays LAPACK's to rounding along a slowly moving J, as a
    path gives it, through near-singular stretches."""
    _numba_only()
    warm = fast.compiled_jacobi_sv_warm()
    p = np.zeros(fast.P2_SIZE)
    j = rng.normal(size=(6, 6))
    drift = rng.normal(size=(6, 6))
    got = np.empty(6)
    for step in range(2 * fast.V_RESET + 50):
        j = j + 1e-3 * np.sin(0.01 * step) * drift + 1e-4 * rng.normal(size=(6, 6))
        if 300 <= step < 320:
            j[:, 5] = j[:, 4] * (1 + 1e-8)
        warm(j, got, p)
        ref = np.linalg.svd(j, compute_uv=False)
        assert np.allclose(got, ref, rtol=0, atol=1e-13 * ref[0])
    assert 0 < p[fast.VCOUNT] <= fast.V_RESET


def test_serial_chain_equals_pinocchio_on_random_postures(rng, tmp_path):
    """The stretch core's own kinematics (:func:`fast.serial_chain`) are Pinocchio's TCP
    Jacobian (LOCAL_WORLD_ALIGNED) and pose to rounding, for the catalogue's arms with their
    scenario tools and random 6R URDF arms."""
    _numba_only()
    import pinocchio as pin

    from twa_pin.model.kinematics import LWA

    robots = [
        get_scenario(name).make_robot()
        for name in ("puma_circle", "m16_sphere_milling", "m710_saddle_weld")
    ]
    for i in range(4):
        urdf = _random_urdf(rng, tmp_path / f"c{i}.urdf")
        robots.append(load_robot(str(urdf), tool=[0.01, 0.0, 0.05, 0.3, 0.0, 0.0], flange="flange"))
    kin = fast.compiled_chain_kin()
    j, h = np.empty((6, 6)), np.empty((4, 4))
    for robot in robots:
        chain = fast.serial_chain(robot)
        assert chain is not None, robot.name
        for _ in range(50):
            q = rng.uniform(-np.pi, np.pi, 6)
            jac = pin.computeFrameJacobian(robot.model, robot.data, q, robot.tcp_frame, LWA)
            hom = pin.updateFramePlacement(robot.model, robot.data, robot.tcp_frame).homogeneous
            kin(chain, q, j, h)
            assert np.abs(j - jac).max() <= 1e-13
            assert np.abs(h - hom).max() <= 1e-13


def test_serial_chain_refuses_what_it_does_not_evaluate(saddle):
    """A prismatic joint, or a TCP frame on the universe: no compiled chain (the Pinocchio
    pass per iteration stays)."""
    import pinocchio as pin

    _, robot, _ = saddle

    class Fake:
        pass

    model = pin.Model()
    parent = 0
    for k in range(6):
        joint = pin.JointModelPZ() if k == 2 else pin.JointModelRZ()
        parent = model.addJoint(parent, joint, pin.SE3.Identity(), f"j{k}")
    fake = Fake()
    fake.model = model
    fake.tcp_frame = model.addFrame(
        pin.Frame("tcp", parent, 0, pin.SE3.Identity(), pin.FrameType.OP_FRAME)
    )
    assert fast.serial_chain(fake) is None
    fake.model, fake.tcp_frame = robot.model.copy(), 0  # frame 0: the universe
    assert fast.serial_chain(fake) is None


@pytest.mark.parametrize("kw", [{"k": 0.05}, {"k": 0.02, "omega_o": 2.0}, {"fixed_iterations": 3}])
def test_compiled_chain_equals_the_pinocchio_stretch(saddle, monkeypatch, kw):
    """The stretch core with its own kinematics gives the numbers of the point core driven by
    Pinocchio passes (TWA_PIN_CHAIN=0), iteration counts and latch included."""
    _numba_only()
    sc, robot, q0 = saddle
    monkeypatch.setenv("TWA_PIN_NUMBA", "1")
    runs = []
    for flag in ("0", "1"):
        monkeypatch.setenv("TWA_PIN_CHAIN", flag)
        runs.append(follow_path(robot, sc.path, q0, kernel="fast", w=sc.w, **kw))
    _same(runs[1], runs[0])
    assert runs[1].events == runs[0].events


def test_weyl_bound_never_hides_a_latch(rng):
    """Where the point core skips the SVD (ω_ps < ω_o proven from the last Jacobian whose
    singular values it computed), LAPACK's ω_ps is below ω_o; and the bound does skip for a
    nearby, well-conditioned Jacobian."""
    _numba_only()
    from twa_pin.model.kinematics import indices_from_sigma

    cannot_fire = fast.compiled_latch_cannot_fire()
    p = np.zeros(fast.P2_SIZE)
    skipped = 0
    for trial in range(2000):
        j0 = rng.normal(size=(6, 6)) * rng.uniform(0.05, 2.0, size=6)
        j = j0 + 10.0 ** rng.uniform(-6, -1) * rng.normal(size=(6, 6))
        omega_o = rng.uniform(1.0, 8.0)
        p[fast.OMEGA_O] = omega_o
        p[fast.SIG0 : fast.SIG0 + 6] = np.linalg.svd(j0, compute_uv=False)
        p[fast.J0 : fast.J0 + 36] = j0.ravel()
        p[fast.KEEP] = 1.0 if trial else 0.0
        if cannot_fire(j, p):
            skipped += 1
            assert indices_from_sigma(np.linalg.svd(j, compute_uv=False)).ps < omega_o
        if trial == 0:
            assert not cannot_fire(j, p)  # nothing kept yet
    assert skipped > 100


@pytest.mark.parametrize("backend", BACKENDS)
def test_antiparallel_start_axis_takes_the_reference_iteration(backend, monkeypatch):
    """A first point whose desired axis is the tool axis reversed: the fused kernel hands
    those iterations to the reference (its tilt_vector), same numbers."""
    robot = load_robot("fanuc_m16ib", tool=[0.0, 0.0, 0.15, 0.0, 0.0, 0.0])
    from twa_pin.model.kinematics import tcp_pose

    q0 = np.array([0.2, 0.3, -0.2, 0.4, -0.8, 0.3])
    pose = tcp_pose(robot, q0)
    n = 8
    p = pose.translation + np.outer(np.linspace(0, 0.01, n), pose.rotation[:, 0])
    e = np.tile(-pose.rotation[:, 2], (n, 1))
    path = ToolPath(np.linspace(0, 1, n), p, e, name="flip")
    ref = follow_path(robot, path, q0, kernel="reference", w=0.01)
    calls = {"n": 0}
    original = fast.FastKernel._reference_iteration

    def counted(self, *args):
        calls["n"] += 1
        return original(self, *args)

    monkeypatch.setattr(fast.FastKernel, "_reference_iteration", counted)
    res = _run(robot, path, q0, backend, monkeypatch, w=0.01)
    _same(res, ref)
    assert calls["n"] >= 1


def test_python_weyl_bound_never_hides_a_latch_and_equals_the_compiled_one(rng):
    """The numpy backend's copy of the bound (:meth:`FastKernel._cannot_fire`): where it skips
    the SVD, LAPACK's ω_ps < ω_o; and it decides as the point core's compiled copy does."""
    from types import SimpleNamespace

    from twa_pin.model.kinematics import indices_from_sigma

    compiled = fast.compiled_latch_cannot_fire() if fast.numba_available() else None
    kernel = object.__new__(fast.FastKernel)
    p = np.zeros(fast.P2_SIZE)
    skipped = 0
    for _ in range(1000):
        j0 = rng.normal(size=(6, 6)) * rng.uniform(0.05, 2.0, size=6)
        j = j0 + 10.0 ** rng.uniform(-6, -1) * rng.normal(size=(6, 6))
        omega_o = rng.uniform(1.0, 8.0)
        kernel.state = SimpleNamespace(settings=SimpleNamespace(omega_o=omega_o))
        kernel._kin, kernel._j0 = (j, np.eye(4)), j0
        kernel._s0 = np.linalg.svd(j0, compute_uv=False).tolist()
        skip = kernel._cannot_fire()
        if skip:
            skipped += 1
            assert indices_from_sigma(np.linalg.svd(j, compute_uv=False)).ps < omega_o
        if compiled is not None:
            p[fast.OMEGA_O], p[fast.KEEP] = omega_o, 1.0
            p[fast.SIG0 : fast.SIG0 + 6] = kernel._s0
            p[fast.J0 : fast.J0 + 36] = j0.ravel()
            assert compiled(j, p) == skip
    assert skipped > 50


@pytest.mark.skipif(not fast.numba_available(), reason="numba not installed")
def test_backend_by_run_length_and_search_not_by_history(monkeypatch):
    """numpy for a single short run, numba from NUMBA_BREAK_EVEN_POINTS points or inside a
    search of many runs, whatever ran before; TWA_PIN_NUMBA=1 / 0 force one."""
    monkeypatch.delenv("TWA_PIN_NUMBA", raising=False)
    n = fast.NUMBA_BREAK_EVEN_POINTS
    assert fast.choose_backend(n - 1) == "numpy"
    assert fast.choose_backend(n) == "numba"
    assert fast.choose_backend(n - 1) == "numpy"  # not turned by the run before
    with fast.compiled_runs():
        assert fast.choose_backend(10) == "numba"
    assert fast.choose_backend(10) == "numpy"
    assert fast.compiled_runs()(lambda: fast.choose_backend(10))() == "numba"  # as decorator
    monkeypatch.setenv("TWA_PIN_NUMBA", "1")
    assert fast.choose_backend(10) == "numba"
    monkeypatch.setenv("TWA_PIN_NUMBA", "0")
    assert fast.choose_backend(10 * n) == "numpy"
