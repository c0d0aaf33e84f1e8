"""The Python API of rprkin: both closed-form arms, a URDF arm, exceptions,
shapes, NaN/inf, threads, and the README's and docstrings' examples."""

import doctest
import math
import os
import re
import threading
from pathlib import Path

import numpy as np
import pytest

import rprkin

ROOT = Path(__file__).resolve().parents[3]
IIWA = ROOT / "crates/kin/tests/data/iiwa14.urdf"
TOL = 1e-9


def rpr_formula(q, l1=1.5, l2=0.5):
    ta, sa, tb = q
    reach = sa + l2 * math.cos(tb)
    return np.array([math.cos(ta) * reach, math.sin(ta) * reach, l1 - l2 * math.sin(tb)])


def random_q(arm, n, seed=1):
    rng = np.random.default_rng(seed)
    lim = np.clip(arm.limits, -math.pi, math.pi)
    return rng.uniform(lim[:, 0], lim[:, 1], size=(n, arm.dof))


def test_rpr_fk_matches_the_formula_and_ik_round_trips():
    arm = rprkin.Rpr()
    assert arm.dof == 3 and arm.joint_names == ["theta_a", "s_a", "theta_b"]
    np.testing.assert_allclose(arm.limits, [[-math.pi, math.pi], [0, 2.5], [-math.pi / 2, math.pi / 2]])
    for q in random_q(arm, 200):
        c = arm.fk(q)
        assert c.shape == (3,)
        np.testing.assert_allclose(c, rpr_formula(q), atol=1e-14)
        sols = arm.ik_all(c)
        assert sols and all(np.linalg.norm(arm.fk(s) - c) < TOL for s in sols)
        near = arm.ik(c, current=q)
        np.testing.assert_allclose(near, q, atol=1e-6)


def test_poses_frames_jacobian_and_batches():
    arm = rprkin.Rpr()
    q = [0.3, 1.2, -0.2]
    pose = arm.fk_pose(q)
    assert pose.shape == (4, 4) and pose.flags["C_CONTIGUOUS"]
    np.testing.assert_allclose(pose[:3, 3], arm.fk(q))
    np.testing.assert_allclose(pose[3], [0, 0, 0, 1])
    frames = arm.fk_frames(q)
    assert frames.shape == (5, 4, 4)
    np.testing.assert_allclose(frames[-1], pose, atol=1e-12)
    j = arm.jacobian(q)
    assert j.shape == (6, 3)
    h = 1e-6
    for i in range(3):
        dq = np.zeros(3)
        dq[i] = h
        np.testing.assert_allclose(j[:3, i], (arm.fk(q + dq) - arm.fk(q - dq)) / (2 * h), atol=1e-6)
    qs = random_q(arm, 1000)
    pts = arm.fk_batch(qs)
    assert pts.shape == (1000, 3)
    np.testing.assert_allclose(pts[17], arm.fk(qs[17]))
    Q, ok = arm.ik_batch(pts)
    assert Q.shape == (1000, 3) and ok.dtype == bool and ok.all()
    np.testing.assert_allclose(arm.fk_batch(Q), pts, atol=TOL)
    Q, ok = arm.ik_batch([[1.0, 0.0, 5.0], [1.5, 0.0, 1.5]])
    assert list(ok) == [False, True] and np.isnan(Q[0]).all()


def test_arm4_branches_and_pitch():
    arm = rprkin.Arm4()
    assert arm.dof == 4
    q = np.array([0.3, 2.4, 0.2, -0.5])  # reaching backwards over the top
    p = arm.fk(q)
    sols = arm.ik_all(p, q[1] + q[2] + q[3])
    assert any(np.allclose(s, q, atol=1e-9) for s in sols)
    near = arm.ik(p, q[1] + q[2] + q[3], current=q)
    np.testing.assert_allclose(near, q, atol=1e-9)
    Q, ok = arm.ik_batch([p, p], [q[1] + q[2] + q[3]] * 2, current=q)
    assert ok.all()
    np.testing.assert_allclose(Q[0], q, atol=1e-9)


def test_arm4_ik_batch_has_the_bits_of_one_call_a_row():
    """The four-joint batch (four rows to a group of SIMD lanes) against
    `ik` row by row: the same bits where a row has a solution, NaN and False
    where `ik` raises (out of reach, outside the limits, a NaN target)."""
    arm = rprkin.Arm4()
    rng = np.random.default_rng(13)
    qs = random_q(arm, 3001, seed=13)
    pts = arm.fk_batch(qs)
    pitches = qs[:, 1] + qs[:, 2] + qs[:, 3]
    pts[::7] = rng.uniform(-0.7, 0.7, size=pts[::7].shape)  # most out of reach
    pts[5::11, 1] = 0.0  # t1 = 0 or pi: on the bounds of a full turn
    pitches[3::13] += 2 * math.pi
    pts[100, 0] = np.nan
    current = np.array([0.3, 0.4, -0.5, 0.2])
    Q, ok = arm.ik_batch(pts, pitches, current=current)
    assert Q.shape == (3001, 4) and ok.dtype == bool
    assert 1500 < ok.sum() < 3001
    for k in range(len(pts)):
        try:
            want = arm.ik(pts[k], pitches[k], current=current)
        except ValueError:
            assert not ok[k] and np.isnan(Q[k]).all(), k
            continue
        assert ok[k], k
        assert Q[k].tobytes() == want.tobytes(), (k, Q[k], want)


def test_urdf_arm_and_numeric_ik():
    chain = rprkin.SerialChain.from_urdf(str(IIWA))
    assert chain.dof == 7
    q = [0.3, -0.5, 0.8, 1.1, -0.4, 0.6, 0.2]
    goal = chain.fk_pose(q)
    sol = chain.ik(goal, seed=[0.0] * 7)
    chain.validate(sol)
    np.testing.assert_allclose(chain.fk_pose(sol), goal, atol=1e-8)
    p = chain.ik(goal[:3, 3], position_only=True)
    np.testing.assert_allclose(chain.fk(p), goal[:3, 3], atol=1e-9)
    # The built-in arms' URDF loads back and agrees with the closed form.
    for arm in (rprkin.Rpr(), rprkin.Arm4()):
        c = rprkin.SerialChain.from_urdf_string(arm.to_urdf())
        for q in random_q(arm, 50):
            np.testing.assert_allclose(c.fk_pose(q), arm.fk_pose(q), atol=1e-12)
            np.testing.assert_allclose(c.jacobian(q), arm.jacobian(q), atol=1e-12)


def test_dh_chain_equals_the_ur5_urdf():
    rows = [
        (0.0, math.pi / 2, 0.089159, 0.0, -2 * math.pi, 2 * math.pi),
        (-0.425, 0.0, 0.0, 0.0, -2 * math.pi, 2 * math.pi),
        (-0.39225, 0.0, 0.0, 0.0, -2 * math.pi, 2 * math.pi),
        (0.0, math.pi / 2, 0.10915, 0.0, -2 * math.pi, 2 * math.pi),
        (0.0, -math.pi / 2, 0.09465, 0.0, -2 * math.pi, 2 * math.pi),
        {"a": 0.0, "alpha": 0.0, "d": 0.0823, "lower": -2 * math.pi, "upper": 2 * math.pi, "name": "wrist_3"},
    ]
    dh = rprkin.SerialChain.from_dh(rows)
    urdf = rprkin.SerialChain.from_urdf(str(ROOT / "crates/kin/tests/data/ur5.urdf"))
    for q in random_q(dh, 50):
        np.testing.assert_allclose(dh.fk_pose(q), urdf.fk_pose(q), atol=1e-12)


def test_every_exception_type_and_message():
    arm = rprkin.Rpr()
    with pytest.raises(rprkin.JointLimitError, match=r'joint "theta_b" \(index 2\) = 1\.700 rad outside \[-1\.571, 1\.571\] rad'):
        arm.fk([0.0, 1.0, 1.7])
    with pytest.raises(rprkin.UnreachableError, match=r"0\.500000 m outside the workspace") as e:
        arm.ik([1.0, 0.0, 2.5])
    assert e.value.distance == pytest.approx(0.5)
    with pytest.raises(rprkin.UnreachableError, match=r'needs joint "s_a"'):
        arm.ik([3.5, 0.0, 1.5])
    chain = rprkin.SerialChain.from_urdf(str(IIWA))
    with pytest.raises(rprkin.NotConvergedError, match="did not converge") as e:
        chain.ik([3.0, 0.0, 0.5], max_attempts=2)
    assert e.value.best_q.shape == (7,) and e.value.position_error > 1.0
    chain.validate(e.value.best_q)
    with pytest.raises(rprkin.UrdfError, match=r"URDF <string> line 2: malformed XML"):
        rprkin.SerialChain.from_urdf_string('<robot name="r">\n<link name="a"></robot>')
    with pytest.raises(rprkin.UrdfError, match="cannot read the file"):
        rprkin.SerialChain.from_urdf("/no/such.urdf")
    with pytest.raises(rprkin.KinematicsError, match=r'parameter "l2" = -1 is invalid'):
        rprkin.Rpr(l2=-1.0)
    with pytest.raises(rprkin.KinematicsError, match=r"sample 6 at t = 0\.600 s"):
        rprkin.cartesian_trajectory(arm, [1.5, 0, 1.5], [1.5, 0, 2.5], frames=11, duration=1.0, profile="linear")
    for cls in (rprkin.KinematicsError, rprkin.JointLimitError, rprkin.UnreachableError, rprkin.NotConvergedError, rprkin.UrdfError):
        assert issubclass(cls, ValueError)
    assert issubclass(rprkin.RenderError, RuntimeError)


def test_shapes_and_non_finite_values():
    arm = rprkin.Rpr()
    with pytest.raises(ValueError, match=r"q must have shape \(3,\), got \(2,\)"):
        arm.fk([0.0, 1.0])
    with pytest.raises(ValueError, match=r"Q must have shape \(N, 3\), got \(5, 2\)"):
        arm.fk_batch(np.zeros((5, 2)))
    with pytest.raises(ValueError, match=r"point must have shape \(3,\), got \(2, 2\)"):
        arm.ik(np.zeros((2, 2)))
    # Lists, tuples, integer and float32 arrays are all accepted.
    np.testing.assert_allclose(arm.fk((0, 1, 0)), arm.fk(np.array([0, 1, 0], dtype=np.float32)))
    for bad in (math.nan, math.inf, -math.inf):
        with pytest.raises(rprkin.KinematicsError, match="is not a finite number"):
            arm.fk([0.0, bad, 0.0])
        with pytest.raises(rprkin.KinematicsError, match="is not a finite number"):
            arm.ik([bad, 0.0, 1.0])
        with pytest.raises(rprkin.KinematicsError, match=r"row 1: .*not a finite number"):
            arm.fk_batch([[0, 1, 0], [0, bad, 0]])


def test_trajectories():
    arm = rprkin.Rpr()
    tr = rprkin.joint_trajectory(arm, [0, 1, 0], [1, 2, 0.5], frames=11, duration=2.0)
    assert len(tr) == 11 and tr.t.shape == (11,) and tr.q.shape == (11, 3) and tr.points.shape == (11, 3)
    np.testing.assert_allclose(tr.q[5], [0.5, 1.5, 0.25])
    tr = rprkin.joint_trajectory(arm, [0, 1, 0], [1, 2, 0.5], profile="trapezoidal", duration=3.0, max_velocity=[1, 1, 1], max_acceleration=[2, 2, 2])
    np.testing.assert_allclose(tr.q[-1], [1, 2, 0.5], atol=1e-12)
    tr = rprkin.cartesian_trajectory(arm, [1.5, 0, 1.5], [0, 2, 1.2], frames=30)
    line = np.array([0, 2, 1.2]) - np.array([1.5, 0, 1.5])
    for p in tr.points:
        d = np.linalg.norm(np.cross(p - [1.5, 0, 1.5], line)) / np.linalg.norm(line)
        assert d < 1e-9
    with pytest.raises(rprkin.KinematicsError, match='profile "smooth" is not one of: linear, cubic, quintic, trapezoidal'):
        rprkin.joint_trajectory(arm, [0, 1, 0], [1, 2, 0.5], profile="smooth")


def test_render_and_record(tmp_path):
    arm = rprkin.Rpr()
    tr = rprkin.joint_trajectory(arm, [0, 1, 0], [1, 2, 0.5], frames=4)
    written = rprkin.render(arm, tr, tmp_path / "out", size=(160, 120))
    assert len(written) == 6 and all(Path(p).is_file() for p in written)
    assert written[-2].endswith("rpr.gif") and written[-1].endswith("rpr_joints.png")
    rprkin.plot_joints(arm, tr, tmp_path / "joints.png")
    assert (tmp_path / "joints.png").read_bytes() == Path(written[-1]).read_bytes()
    with pytest.raises(ValueError):
        rprkin.plot_joints(arm, tr, tmp_path / "joints.txt")
    rprkin.record_mcap(arm, tr, tmp_path / "rpr.mcap")
    assert (tmp_path / "rpr.mcap").stat().st_size > 1000
    with pytest.raises(ValueError, match="image size 0"):
        rprkin.render(arm, tr, tmp_path / "bad", size=(0, 10))
    # One sample a pixel: the same files, drawn without anti-aliasing.
    hard = rprkin.render(arm, tr, tmp_path / "hard", size=(160, 120), gif=False, plot=False, msaa=1)
    assert len(hard) == 4 and Path(hard[0]).read_bytes() != Path(written[0]).read_bytes()
    with pytest.raises(ValueError, match="msaa = 2 is invalid: 1 or 4 samples per pixel"):
        rprkin.render(arm, tr, tmp_path / "msaa", msaa=2)
    with pytest.raises(ValueError):
        rprkin.render(arm, tr, tmp_path / "msaa", msaa=-1)
    assert not (tmp_path / "msaa").exists()


def test_one_device_or_two_draw_the_same_files(tmp_path):
    # 20 frames: enough for the renderer to open a second device by itself
    # on lavapipe; 2 asks for one anywhere, 1 keeps to one.
    arm = rprkin.Rpr()
    tr = rprkin.joint_trajectory(arm, [0, 1, 0], [1, 2, 0.5], frames=20)
    files = {}
    for devices in (0, 1, 2):
        out = rprkin.render(arm, tr, tmp_path / f"on{devices}", size=(96, 72), plot=False, devices=devices)
        assert len(out) == 21
        files[devices] = [Path(p).read_bytes() for p in out]
    assert files[0] == files[1] == files[2]
    assert files[1][0] != files[1][19]
    with pytest.raises(ValueError, match="devices = 3 is invalid: 0 \\(chosen by the renderer\\), 1 or 2 devices"):
        rprkin.render(arm, tr, tmp_path / "three", devices=3)
    assert not (tmp_path / "three").exists()


def test_threads_share_arms():
    arm = rprkin.Rpr()
    qs = random_q(arm, 20_000, seed=5)
    want = arm.fk_batch(qs)
    results = [None] * 4
    errors = []

    def work(k):
        try:
            pts = arm.fk_batch(qs)
            Q, ok = arm.ik_batch(pts)
            assert ok.all()
            results[k] = arm.fk_batch(Q)
        except Exception as e:  # noqa: BLE001 - reported below
            errors.append(e)

    threads = [threading.Thread(target=work, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    for r in results:
        np.testing.assert_allclose(r, want, atol=TOL)


def test_docstring_examples():
    failures, tried = doctest.testmod(rprkin, verbose=False)
    assert tried > 0 and failures == 0


def test_readme_python_examples():
    readme = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", readme, re.S)
    assert blocks, "the README has a Python example"
    for block in blocks:
        exec(compile(block, "README.md", "exec"), {"__name__": "readme"})


def test_urdf_paths_and_text_are_told_apart_by_the_call(tmp_path):
    text = rprkin.Rpr().to_urdf()
    # A byte-order mark and leading white space are text, never a file name.
    chain = rprkin.SerialChain.from_urdf_string("\ufeff\n  " + text.lstrip("\ufeff"))
    assert chain.dof == 3
    path = tmp_path / "rpr.urdf"
    path.write_text(text)
    assert rprkin.SerialChain.from_urdf(path).joint_names == chain.joint_names
    assert rprkin.SerialChain.from_urdf(str(path)).dof == 3
    with pytest.raises(rprkin.UrdfError, match="not a regular file"):
        rprkin.SerialChain.from_urdf(tmp_path)


def test_python_and_the_program_write_the_same_outputs(tmp_path):
    """The same request from Python and from `rprkin animate` gives byte-identical frames, GIF and MCAP."""
    import subprocess

    exe = os.environ.get("RPRKIN_BIN") or str(ROOT / "target/debug/rprkin")
    cli_out = tmp_path / "cli"
    subprocess.run(
        [exe, "animate", "--arm", "rpr", "--radians", "--from-joints", "0,1,0", "--to-joints", "1,2,0.5",
         "--frames", "5", "--size", "160x120", "--out", str(cli_out), "--start-time", "1700000000.25"],
        check=True, capture_output=True,
    )
    arm = rprkin.Rpr()
    tr = rprkin.joint_trajectory(arm, [0, 1, 0], [1, 2, 0.5], frames=5)
    py_out = tmp_path / "py"
    rprkin.render(arm, tr, py_out, size=(160, 120))
    rprkin.record_mcap(arm, tr, py_out / "rpr.mcap", start_time=1700000000.25)
    cli_files = sorted(p.relative_to(cli_out) for p in cli_out.rglob("*") if p.is_file())
    py_files = sorted(p.relative_to(py_out) for p in py_out.rglob("*") if p.is_file())
    assert cli_files == py_files and len(cli_files) == 8  # 5 frames, GIF, MCAP, joint plot
    for rel in cli_files:
        assert (cli_out / rel).read_bytes() == (py_out / rel).read_bytes(), rel


def test_recordings_start_at_the_wall_clock_and_trajectories_end_exactly(tmp_path):
    import time

    from mcap.reader import make_reader

    arm = rprkin.Rpr()
    tr = rprkin.joint_trajectory(arm, [0, 1, 0], [1, 2, 0.5], frames=4, duration=0.1)
    assert tr.t[-1] == 0.1 and list(tr.q[-1]) == [1.0, 2.0, 0.5] and list(tr.q[0]) == [0.0, 1.0, 0.0]
    before = time.time_ns()
    rprkin.record_mcap(arm, tr, tmp_path / "r.mcap")
    with open(tmp_path / "r.mcap", "rb") as f:
        times = [m.log_time for _, _, m in make_reader(f).iter_messages()]
    assert before - 10**9 <= min(times) <= time.time_ns()
    assert max(times) - min(times) == 100_000_000


def _raise_joint_limit(_: int) -> None:
    rprkin.Rpr().fk([0.0, 3.0, 0.0])


def _fk_in_worker(arm):
    return arm.fk(np.zeros(arm.dof) if arm.dof != 3 else [0.0, 1.0, 0.0])


def test_everything_pickles_and_copies(tmp_path):
    import copy
    import multiprocessing
    import pickle

    rows = [(0.0, math.pi / 2, 0.3, 0.0), {"a": 0.4, "alpha": 0.0, "d": 0.0, "name": "elbow"}]
    arms = [
        rprkin.Rpr(l1=1.2),
        rprkin.Arm4(),
        rprkin.SerialChain.from_urdf(IIWA),
        rprkin.SerialChain.from_dh(rows),
    ]
    for arm in arms:
        for twin in (pickle.loads(pickle.dumps(arm)), copy.copy(arm), copy.deepcopy(arm)):
            assert type(twin) is type(arm) and twin.joint_names == arm.joint_names
            q = np.clip(np.full(arm.dof, 0.3), arm.limits[:, 0], arm.limits[:, 1])
            np.testing.assert_array_equal(twin.fk_pose(q), arm.fk_pose(q))
    tr = rprkin.joint_trajectory(arms[0], [0, 1, 0], [1, 2, 0.5], frames=7, profile="cubic")
    tr2 = pickle.loads(pickle.dumps(tr))
    np.testing.assert_array_equal(tr2.q, tr.q)
    np.testing.assert_array_equal(tr2.points, tr.points)
    # The same outputs from the copy as from the original.
    rprkin.record_mcap(arms[0], tr, tmp_path / "a.mcap", start_time=1.0)
    rprkin.record_mcap(arms[0], tr2, tmp_path / "b.mcap", start_time=1.0)
    assert (tmp_path / "a.mcap").read_bytes() == (tmp_path / "b.mcap").read_bytes()
    # Exceptions keep their class and data across a process boundary.
    try:
        _raise_joint_limit(0)
    except rprkin.JointLimitError as e:
        e2 = pickle.loads(pickle.dumps(e))
        assert type(e2) is rprkin.JointLimitError and str(e2) == str(e)
        assert (e2.joint, e2.index, e2.value, e2.upper, e2.unit) == ("s_a", 1, 3.0, 2.5, "m")
    ctx = multiprocessing.get_context("spawn")
    with ctx.Pool(2) as pool:
        with pytest.raises(rprkin.JointLimitError, match='joint "s_a"'):
            pool.map(_raise_joint_limit, [0])
        out = pool.map(_fk_in_worker, arms[:1])
        np.testing.assert_allclose(out[0], arms[0].fk([0.0, 1.0, 0.0]))


def test_exception_attributes_and_edge_shapes():
    arm = rprkin.Rpr()
    with pytest.raises(rprkin.JointLimitError) as e:
        arm.validate([0.0, 1.0, 1.7])
    assert (e.value.joint, e.value.index, e.value.unit) == ("theta_b", 2, "rad")
    assert e.value.lower == pytest.approx(-math.pi / 2) and e.value.sample is None
    with pytest.raises(rprkin.UnreachableError) as u:
        arm.ik([3.5, 0.0, 1.5])
    # Only the limits stand in the way: the distance is that of the branch clamped into them.
    assert u.value.distance == pytest.approx(0.5) and u.value.joint == "s_a" and u.value.target == (3.5, 0.0, 1.5)
    with pytest.raises(rprkin.JointLimitError) as b:
        arm.fk_batch([[0, 1, 0], [0, 1, 0], [0, 9, 0]])
    assert b.value.row == 2 and str(b.value).startswith("row 2: ")
    with pytest.raises(rprkin.KinematicsError) as t:
        rprkin.cartesian_trajectory(arm, [1.5, 0, 1.5], [1.5, 0, 2.5], frames=11, duration=1.0, profile="linear")
    assert t.value.sample == 6 and t.value.time == pytest.approx(0.6)
    # A chain with no joints (tip = base link) answers batches of zero-wide rows.
    chain = rprkin.SerialChain.from_urdf(IIWA, tip="iiwa_link_0")
    assert chain.dof == 0
    P = chain.fk_batch(np.zeros((5, 0)))
    assert P.shape == (5, 3)
    # Shapes and unknown DH keys are KinematicsErrors.
    with pytest.raises(rprkin.KinematicsError, match="unknown key"):
        rprkin.SerialChain.from_dh([{"a": 0.1, "alpha": 0.0, "d": 0.0, "lenght": 1.0}])
    with pytest.raises(rprkin.KinematicsError, match="must be unique"):
        rprkin.SerialChain.from_dh([{"a": 0.1, "alpha": 0, "d": 0, "name": "j"}, {"a": 0.1, "alpha": 0, "d": 0, "name": "j"}])
    # Options that do not apply, and sizes that cannot be, are refused before anything is allocated.
    with pytest.raises(rprkin.KinematicsError, match="only the trapezoidal profile takes limits"):
        rprkin.joint_trajectory(arm, [0, 1, 0], [1, 2, 0.5], max_velocity=[1, 1, 1])
    with pytest.raises(rprkin.KinematicsError, match="takes a position"):
        rprkin.cartesian_trajectory(arm, [1.5, 0, 1.5], [0, 2, 1.2], pitch=(0.0, 0.1))
    for kw in ({"duration": 1e9}, {"frames": 10**12}, {"fps": 1e9}):
        with pytest.raises(rprkin.KinematicsError):
            rprkin.joint_trajectory(arm, [0, 1, 0], [1, 2, 0.5], **kw)
    with pytest.raises(rprkin.KinematicsError):
        rprkin.cartesian_trajectory(arm, [1.5, 0, 1.5], [0, 2, 1.2], duration=1e9)


def test_user_code_reading_the_exceptions_type_checks_strictly(tmp_path):
    import subprocess
    import sys

    code = tmp_path / "user.py"
    code.write_text(
        "import rprkin\n"
        "def limit_of(q: list[float]) -> tuple[str, int, float, float, float, str]:\n"
        "    try:\n"
        "        rprkin.Rpr().validate(q)\n"
        "    except rprkin.JointLimitError as e:\n"
        "        return (e.joint, e.index, e.value, e.lower, e.upper, e.unit)\n"
        "    return ('', 0, 0.0, 0.0, 0.0, '')\n"
        "def distance(p: list[float]) -> float | None:\n"
        "    try:\n"
        "        rprkin.Rpr().ik(p)\n"
        "    except rprkin.UnreachableError as e:\n"
        "        return e.distance\n"
        "    return 0.0\n"
    )
    proc = subprocess.run([sys.executable, "-m", "mypy", "--strict", str(code)], capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_inputs_are_strict_real_numbers():
    import datetime

    arm = rprkin.Rpr()
    bad = [
        ["0", "1", "0"],
        [True, 1.0, 0.0],
        np.array([True, True, False]),
        np.array([0, 1, 0], dtype=complex),
        [0, 1j, 0],
        np.array(["2020-01-01"] * 3, dtype="datetime64[D]"),
        "010",
        [datetime.date.today(), 1.0, 0.0],
    ]
    for q in bad:
        with pytest.raises(TypeError, match="expected real numbers"):
            arm.fk(q)
    # Ints, floats of any width, numpy scalars and nested tuples are fine.
    np.testing.assert_allclose(arm.fk([np.int64(0), np.float32(1.0), 0]), arm.fk([0.0, 1.0, 0.0]))
    arm.fk_batch(((0, 1, 0), (0.1, 1.2, 0.0)))
    # Counts: negative or huge ints are ValueErrors (KinematicsError), not OverflowError.
    for frames in (-1, 10**30):
        with pytest.raises(rprkin.KinematicsError):
            rprkin.joint_trajectory(arm, [0, 1, 0], [1, 2, 0.5], frames=frames)
    with pytest.raises(TypeError):
        rprkin.joint_trajectory(arm, [0, 1, 0], [1, 2, 0.5], frames=True)
    tr = rprkin.joint_trajectory(arm, [0, 1, 0], [1, 2, 0.5], frames=3)
    with pytest.raises(rprkin.KinematicsError):
        rprkin.render(arm, tr, "out-never", size=(-5, 10))
    with pytest.raises(rprkin.KinematicsError, match="must name a folder"):
        rprkin.render(arm, tr, "")
    with pytest.raises(rprkin.KinematicsError, match="too large"):
        rprkin.render(arm, tr, "out-never", size=(16384, 16384))
    chain = rprkin.SerialChain.from_urdf(IIWA)
    for kw in ({"max_attempts": -1}, {"max_iterations": 10**30}, {"rng_seed": -5}):
        with pytest.raises(rprkin.KinematicsError):
            chain.ik([0.4, 0.0, 0.6], **kw)


def test_too_little_memory_for_an_image_is_a_memory_error(tmp_path):
    """Under a 1.5 GB address-space limit an 8192 × 4096 render is refused up
    front with MemoryError (not an abort of the interpreter)."""
    import subprocess
    import sys

    code = (
        "import resource, sys, numpy as np, rprkin\n"
        "resource.setrlimit(resource.RLIMIT_AS, (1_500_000_000, resource.RLIM_INFINITY))\n"
        "arm = rprkin.Rpr()\n"
        "tr = rprkin.joint_trajectory(arm, [0, 1, 0], [1, 2, 0.5], frames=2)\n"
        "try:\n"
        "    rprkin.render(arm, tr, sys.argv[1], size=(8192, 4096))\n"
        "except MemoryError as e:\n"
        "    print('MemoryError:', e)\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code, str(tmp_path / "out")], capture_output=True, text=True, check=False
    )
    assert proc.returncode == 0, proc.stderr
    assert "MemoryError: not enough memory for 8192 × 4096 px images" in proc.stdout, proc.stdout + proc.stderr
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


def test_view_options_match_the_program(tmp_path):
    import subprocess

    exe = os.environ.get("RPRKIN_BIN") or str(ROOT / "target/debug/rprkin")
    cli_out = tmp_path / "cli"
    subprocess.run(
        [exe, "animate", "--arm", "rpr", "--radians", "--from-joints", "0,1,0", "--to-joints", "1,2,0.5",
         "--frames", "3", "--size", "160x120", "--out", str(cli_out), "--no-mcap", "--no-gif",
         "--view", "30,20", "--zoom", "1.5", "--triads", "--no-path"],
        check=True, capture_output=True,
    )
    arm = rprkin.Rpr()
    tr = rprkin.joint_trajectory(arm, [0, 1, 0], [1, 2, 0.5], frames=3)
    py_out = tmp_path / "py"
    rprkin.render(arm, tr, py_out, size=(160, 120), gif=False, view="30,20", zoom=1.5, triads=True, path=False)
    for k in range(3):
        rel = f"rpr_frames/frame_{k:04}.png"
        assert (cli_out / rel).read_bytes() == (py_out / rel).read_bytes(), rel
    with pytest.raises(ValueError, match='view "sideways" is not one of'):
        rprkin.render(arm, tr, tmp_path / "bad", view="sideways")
    with pytest.raises(ValueError, match="zoom"):
        rprkin.render(arm, tr, tmp_path / "bad", zoom=0.0)


def test_render_writes_a_video_through_ffmpeg(tmp_path):
    import shutil
    import subprocess

    arm = rprkin.Rpr()
    tr = rprkin.joint_trajectory(arm, [0, 1, 0], [1, 2, 0.5], frames=6)
    with pytest.raises(ValueError, match='video format "avi" is not one of: mp4, webm'):
        rprkin.render(arm, tr, tmp_path / "bad", video="avi")
    if shutil.which("ffprobe") is None:
        assert not os.environ.get("RPRKIN_REQUIRE_FFMPEG"), "ffmpeg is required here"
        pytest.skip("ffmpeg is not installed")
    written = rprkin.render(arm, tr, tmp_path / "out", size=(160, 120), video="mp4", gif=False, plot=False)
    assert written[-1].endswith("rpr.mp4")
    probe = subprocess.run(
        ["ffprobe", "-v", "error", "-count_frames", "-select_streams", "v:0",
         "-show_entries", "stream=nb_read_frames,r_frame_rate", "-of", "csv=p=0", written[-1]],
        capture_output=True, text=True, check=True,
    )
    assert probe.stdout.strip() == "30/1,6"


@pytest.mark.parametrize("make", ["rpr", "arm4"])
def test_batches_read_any_layout_and_the_same_rows_give_the_same_points(make):
    """C-contiguous float64 batches are read in place, every other layout is copied: same results."""
    arm = rprkin.Rpr() if make == "rpr" else rprkin.Arm4()
    qs = random_q(arm, 5000, seed=11)
    want = arm.fk_batch(qs)
    wide = np.zeros((5000, 2 * arm.dof))
    wide[:, ::2] = qs
    for layout in (np.asfortranarray(qs), wide[:, ::2], qs[::-1][::-1], qs.tolist()):
        np.testing.assert_array_equal(arm.fk_batch(layout), want)
    before = qs.copy()
    arm.fk_batch(qs)
    np.testing.assert_array_equal(qs, before)  # read, never written
    bad = qs.copy()
    bad[4321, 0] = np.nan
    with pytest.raises(rprkin.KinematicsError) as e:
        arm.fk_batch(bad)
    assert e.value.row == 4321
