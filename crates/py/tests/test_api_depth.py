"""Frames by name, Jacobian reference frames, manipulability and configurations, checked
against independent formulas (finite differences, the closed form); the Pinocchio
comparisons of the same quantities on public URDFs are in test_real_robots.py."""

import math
import pathlib

import numpy as np
import pytest

import rprkin

ARMS = [rprkin.Rpr(), rprkin.Arm4(), rprkin.SerialChain.from_urdf_string(rprkin.Arm4().to_urdf())]


def twist_rows(arm, q, h=1e-6, frame=None):
    """Central-difference Jacobian of a frame's origin and rotation (LOCAL_WORLD_ALIGNED)."""
    cols = []
    for k in range(arm.dof):
        dq = np.zeros(arm.dof)
        dq[k] = h
        a, b = arm.fk_pose(q - dq, frame=frame), arm.fk_pose(q + dq, frame=frame)
        v = (b[:3, 3] - a[:3, 3]) / (2 * h)
        dr = (b[:3, :3] - a[:3, :3]) / (2 * h) @ arm.fk_pose(q, frame=frame)[:3, :3].T
        w = np.array([dr[2, 1], dr[0, 2], dr[1, 0]])
        cols.append(np.concatenate([v, w]))
    return np.array(cols).T


@pytest.mark.parametrize("arm", ARMS, ids=lambda a: a.__class__.__name__)
def test_jacobian_references_have_pinocchios_meanings(arm):
    rng = np.random.default_rng(3)
    for q in arm.random_configuration(rng, n=50):
        lwa = arm.jacobian(q)
        np.testing.assert_allclose(lwa, twist_rows(arm, q), atol=1e-6)
        pose = arm.fk_pose(q)
        R, p = pose[:3, :3], pose[:3, 3]
        world = arm.jacobian(q, reference="world")
        np.testing.assert_allclose(world[3:], lwa[3:], atol=1e-12)
        np.testing.assert_allclose(world[:3], lwa[:3] + np.cross(p, lwa[3:].T).T, atol=1e-12)
        local = arm.jacobian(q, reference="local")
        np.testing.assert_allclose(local, np.vstack([R.T @ lwa[:3], R.T @ lwa[3:]]), atol=1e-12)
    tool = arm.link_names[-1]
    np.testing.assert_allclose(arm.jacobian(q, frame=tool), arm.jacobian(q), atol=1e-12)
    # Every other frame: the velocity of its origin, against finite differences of its pose;
    # the joints after it have zero columns.
    for k, name in enumerate(arm.link_names):
        jf = arm.jacobian(q, frame=name)
        np.testing.assert_allclose(jf, twist_rows(arm, q, frame=name), atol=1e-6)
        f = arm.fk_pose(q, frame=name)
        local = arm.jacobian(q, frame=name, reference="local")
        np.testing.assert_allclose(local[3:], f[:3, :3].T @ jf[3:], atol=1e-12)
    assert not arm.jacobian(q, frame=arm.link_names[0]).any()
    with pytest.raises(ValueError, match='frame "hand" is not one of'):
        arm.jacobian(q, frame="hand")
    with pytest.raises(ValueError, match="reference"):
        arm.jacobian(q, reference="body")


@pytest.mark.parametrize("arm", ARMS, ids=lambda a: a.__class__.__name__)
def test_every_frame_by_name(arm):
    q = arm.random_configuration(7)
    frames = arm.fk_frames(q)
    for name, f in zip(arm.link_names, frames):
        np.testing.assert_array_equal(arm.fk_pose(q, frame=name), f)
    np.testing.assert_allclose(arm.fk_pose(q, frame=arm.link_names[-1]), arm.fk_pose(q), atol=1e-12)  # two FK paths
    with pytest.raises(ValueError, match='frame "hand" is not one of') as e:
        arm.fk_pose(q, frame="hand")
    assert arm.link_names[0] in str(e.value)


def test_manipulability_matches_the_closed_form_and_rtbs_conventions():
    arm = rprkin.Rpr()
    rng = np.random.default_rng(5)
    for q in arm.random_configuration(rng, n=200):
        _, s, tb = q
        want = 0.5 * abs(math.cos(tb)) * abs(s + 0.5 * math.cos(tb))  # |det J_v|, l2 = 0.5
        assert arm.manipulability(q, axes="trans") == pytest.approx(want, abs=1e-12)
        assert arm.manipulability(q) == 0.0  # three joints: J J^T (6 x 6) is singular
    arm4 = rprkin.Arm4()
    for q in arm4.random_configuration(rng, n=50):
        j = arm4.jacobian(q)[:3]
        assert arm4.manipulability(q, axes="trans") == pytest.approx(
            math.sqrt(max(np.linalg.det(j @ j.T), 0.0)), abs=1e-9
        )
    with pytest.raises(ValueError, match="axes"):
        arm.manipulability([0, 1, 0], axes="xyz")


@pytest.mark.parametrize("arm", ARMS, ids=lambda a: a.__class__.__name__)
def test_configurations_are_inside_the_limits_and_reproducible(arm):
    lim = arm.limits
    neutral = arm.neutral()
    assert neutral.shape == (arm.dof,)
    arm.validate(neutral)
    np.testing.assert_array_equal(neutral, np.clip(0.0, lim[:, 0], lim[:, 1]))
    qs = arm.random_configuration(np.random.default_rng(1), n=10_000)
    assert qs.shape == (10_000, arm.dof)
    for q in qs[:500]:
        arm.validate(q)
    assert (qs >= lim[:, 0]).all() and (qs <= lim[:, 1]).all()
    np.testing.assert_array_equal(arm.random_configuration(42, n=3), arm.random_configuration(42, n=3))
    assert arm.random_configuration().shape == (arm.dof,)
    # They spread over the whole range: every joint's samples reach both ends' tenths.
    span = lim[:, 1] - lim[:, 0]
    assert (qs.min(axis=0) < lim[:, 0] + 0.1 * span).all() and (qs.max(axis=0) > lim[:, 1] - 0.1 * span).all()


@pytest.mark.parametrize("arm", ARMS, ids=lambda a: a.__class__.__name__)
def test_pose_and_jacobian_batches_equal_the_per_row_calls(arm):
    qs = arm.random_configuration(9, n=3000)
    poses = arm.fk_pose_batch(qs)
    assert poses.shape == (3000, 4, 4)
    for reference in ("local_world_aligned", "world", "local"):
        jacs = arm.jacobian_batch(qs, reference=reference)
        assert jacs.shape == (3000, 6, arm.dof)
        for k in range(0, 3000, 97):
            np.testing.assert_array_equal(jacs[k], arm.jacobian(qs[k], reference=reference))
        # Any frame, as the per-row call gives it.
        name = arm.link_names[len(arm.link_names) // 2]
        jf = arm.jacobian_batch(qs, frame=name, reference=reference)
        for k in range(0, 3000, 97):
            np.testing.assert_array_equal(jf[k], arm.jacobian(qs[k], frame=name, reference=reference))
    with pytest.raises(ValueError, match='frame "hand"'):
        arm.jacobian_batch(qs, frame="hand")
    for k in range(0, 3000, 97):
        np.testing.assert_array_equal(poses[k], arm.fk_pose(qs[k]))
    bad = qs.copy()
    bad[2345, -1] = 1e3
    for f in (arm.fk_pose_batch, arm.jacobian_batch):
        with pytest.raises(rprkin.JointLimitError) as e:
            f(bad)
        assert e.value.row == 2345
    with pytest.raises(ValueError, match=r"shape \(N, %d\)" % arm.dof):
        arm.fk_pose_batch(np.zeros((4, arm.dof + 1)))


def rot_z(a, t=(0.0, 0.0, 0.0)):
    c, s = math.cos(a), math.sin(a)
    m = np.eye(4)
    m[:2, :2] = [[c, -s], [s, c]]
    m[:3, 3] = t
    return m


def test_tool_and_base_offsets_enter_fk_jacobian_and_ik(tmp_path):
    import pickle

    urdf = rprkin.Arm4().to_urdf()
    plain = rprkin.SerialChain.from_urdf_string(urdf)
    base, tool = rot_z(0.7, (0.3, -0.2, 0.5)), rot_z(-0.4, (0.05, 0.0, 0.1))
    chain = rprkin.SerialChain.from_urdf_string(urdf, base=base, tool=tool)
    np.testing.assert_allclose(chain.base, base, atol=1e-15)  # through a unit quaternion
    np.testing.assert_allclose(chain.tool, tool, atol=1e-15)
    for q in plain.random_configuration(4, n=100):
        np.testing.assert_allclose(chain.fk_pose(q), base @ plain.fk_pose(q) @ tool, atol=1e-12)
        frames = chain.fk_frames(q)
        np.testing.assert_allclose(frames, base @ plain.fk_frames(q), atol=1e-12)
        np.testing.assert_allclose(chain.jacobian(q), twist_rows(chain, q), atol=1e-6)
    # IK reaches a pose of the offset tool, and FK of the answer is that pose.
    q0 = plain.random_configuration(5)
    goal = chain.fk_pose(q0)
    sol = chain.ik(goal[:3, 3], position_only=True)
    assert np.linalg.norm(chain.fk(sol) - goal[:3, 3]) < 1e-9
    # Changed later (a new chain), pickled with them, refused when not rigid.
    moved = plain.with_offsets(tool=tool)
    np.testing.assert_array_equal(moved.base, np.eye(4))
    np.testing.assert_allclose(moved.fk_pose(q0), plain.fk_pose(q0) @ tool, atol=1e-12)
    both = moved.with_offsets(base=base)
    np.testing.assert_allclose(both.fk_pose(q0), chain.fk_pose(q0), atol=1e-12)
    again = pickle.loads(pickle.dumps(both))
    np.testing.assert_array_equal(again.fk_pose(q0), both.fk_pose(q0))
    np.testing.assert_array_equal(again.tool, both.tool)
    with pytest.raises(ValueError, match="tool"):
        plain.with_offsets(tool=np.diag([1.0, 1.0, -1.0, 1.0]))
    with pytest.raises(ValueError, match=r"base must be a \(4, 4\)"):
        plain.with_offsets(base=np.eye(3))
    dh = rprkin.SerialChain.from_dh([(0.0, 0.0, 0.3, 0.0), (0.4, 0.0, 0.0, 0.0)], tool=tool)
    np.testing.assert_allclose(dh.fk_pose([0.1, 0.2]), rprkin.SerialChain.from_dh([(0.0, 0.0, 0.3, 0.0), (0.4, 0.0, 0.0, 0.0)]).fk_pose([0.1, 0.2]) @ tool, atol=1e-12)


def test_chain_ik_batch_equals_the_per_row_calls():
    chain = rprkin.SerialChain.from_urdf_string(rprkin.Arm4().to_urdf())
    qs = chain.random_configuration(8, n=60)
    poses = chain.fk_pose_batch(qs)
    points = poses[:, :3, 3].copy()
    points[7] = [9.0, 9.0, 9.0]  # out of reach: that row fails, the rest go on
    q, ok = chain.ik_batch(points, seeds=qs[::-1].copy())
    assert q.shape == (60, 4) and ok.dtype == bool and not ok[7] and np.isnan(q[7]).all()
    assert ok.sum() >= 55, ok
    for r in range(0, 60, 3):
        if ok[r]:
            want = chain.ik(points[r], seed=qs[::-1][r], rng_seed=r)
            np.testing.assert_array_equal(q[r], want)
            assert np.linalg.norm(chain.fk(q[r]) - points[r]) < 1e-9
        else:
            with pytest.raises(rprkin.KinematicsError):
                chain.ik(points[r], seed=qs[::-1][r], rng_seed=r)
    q2, ok2 = chain.ik_batch(poses[:10])  # full poses, mid-limit seeds
    assert ok2.all()
    np.testing.assert_allclose(chain.fk_pose_batch(q2), poses[:10], atol=1e-8)
    with pytest.raises(ValueError, match=r"shape \(N, 3\) or \(N, 4, 4\)"):
        chain.ik_batch(np.zeros((5, 2)))
    bad = poses.copy()
    bad[3, 3, 3] = 2.0
    with pytest.raises(ValueError) as e:
        chain.ik_batch(bad)
    assert e.value.row == 3
    with pytest.raises(ValueError, match="seeds has 2 rows"):
        chain.ik_batch(points, seeds=qs[:2])


def test_ik_weights_are_rtbs_mask():
    import sysconfig

    erd = pathlib.Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix/share/example-robot-data/robots"
    chain = rprkin.SerialChain.from_urdf(erd / "ur_description/urdf/ur5_robot.urdf", "tool0")
    goal = chain.fk_pose(chain.random_configuration(2))
    q = chain.ik(goal, weights=[0, 0, 0, 1, 1, 1])  # orientation alone
    np.testing.assert_allclose(chain.fk_pose(q)[:3, :3], goal[:3, :3], atol=1e-8)
    q = chain.ik(goal, weights=[1, 1, 1, 0, 0, 0])  # position alone, as position_only=True
    assert np.linalg.norm(chain.fk(q) - goal[:3, 3]) < 1e-9
    qb, ok = chain.ik_batch(goal[None], weights=[0, 0, 0, 1, 1, 1])
    assert ok.all()
    with pytest.raises(ValueError, match="weights"):
        chain.ik(goal, weights=[0, 0, 0, 0, 0, 0])
    with pytest.raises(ValueError, match="weights"):
        chain.ik(goal, weights=[1, 1, 1])
    # orientation_only is the mask [0, 0, 0, 1, 1, 1]: the same answer.
    np.testing.assert_array_equal(chain.ik(goal, orientation_only=True), chain.ik(goal, weights=[0, 0, 0, 1, 1, 1]))
    with pytest.raises(ValueError, match="both"):
        chain.ik(goal, position_only=True, orientation_only=True)
    with pytest.raises(ValueError, match="one or the other"):
        chain.ik(goal, orientation_only=True, weights=[1] * 6)
    # A point has no orientation to solve for: refused, in a batch too (not rows of False).
    with pytest.raises(ValueError, match="needs a pose target"):
        chain.ik(goal[:3, 3], orientation_only=True)
    with pytest.raises(ValueError, match="needs a pose target"):
        chain.ik_batch(goal[None, :3, 3], orientation_only=True)
    with pytest.raises(ValueError, match="position_tolerance"):
        chain.ik_batch(goal[None], position_tolerance=-1.0)


def test_ik_limit_margins_keep_answers_off_the_limits():
    chain = rprkin.SerialChain.from_urdf(
        pathlib.Path(__file__).parents[3] / "crates/kin/tests/data/iiwa14.urdf"
    )
    m = 0.2
    lim = chain.limits
    qs = chain.random_configuration(5, n=40)
    q, ok = chain.ik_batch(chain.fk_pose_batch(qs), angular_margin=m)
    assert ok.sum() >= 30, ok
    assert (q[ok] >= lim[:, 0] + m - 1e-12).all() and (q[ok] <= lim[:, 1] - m + 1e-12).all()
    np.testing.assert_allclose(chain.fk_pose_batch(q[ok]), chain.fk_pose_batch(qs[ok]), atol=1e-8)
    # A seed on a limit is moved inside the margin first; the answer stays inside it.
    seed = lim[:, 1].copy()
    one = chain.ik(chain.fk_pose(qs[0]), seed=seed, angular_margin=m)
    assert (one <= lim[:, 1] - m + 1e-12).all()
    with pytest.raises(ValueError, match='angular_margin.*joint "iiwa_joint_1"'):
        chain.ik(chain.fk_pose(qs[0]), angular_margin=3.0)
    with pytest.raises(ValueError, match="linear_margin"):
        chain.ik_batch(chain.fk_pose_batch(qs[:2]), linear_margin=-1.0)


def test_trajectory_velocities_and_accelerations_follow_the_profile():
    arm = rprkin.Rpr()
    q0, q1 = np.array([0.0, 1.0, 0.0]), np.array([1.2, 2.0, -0.5])
    lin = rprkin.joint_trajectory(arm, q0, q1, frames=50, duration=2.0, profile="linear")
    np.testing.assert_allclose(lin.qd, np.tile((q1 - q0) / 2.0, (50, 1)), atol=1e-12)
    np.testing.assert_allclose(lin.qdd, 0.0, atol=1e-9)
    T, n = 2.0, 2001
    quintic = rprkin.joint_trajectory(arm, q0, q1, frames=n, duration=T, profile="quintic")
    tau = quintic.t / T
    sd = (30 * tau**2 - 60 * tau**3 + 30 * tau**4) / T
    sdd = (60 * tau - 180 * tau**2 + 120 * tau**3) / T**2
    inner = slice(2, -2)  # central differences inside; one-sided at the ends
    np.testing.assert_allclose(quintic.qd[inner], np.outer(sd, q1 - q0)[inner], atol=1e-5)
    np.testing.assert_allclose(quintic.qdd[inner], np.outer(sdd, q1 - q0)[inner], atol=1e-4)
    assert quintic.qd.shape == quintic.qdd.shape == (n, 3)


def test_via_points_are_samples_and_the_motion_does_not_stop_at_them():
    arm = rprkin.Rpr()
    via = np.array([[0.0, 1.0, 0.0], [0.6, 1.6, 0.3], [1.2, 1.2, 0.5], [0.4, 2.0, -0.2]])
    tr = rprkin.joint_trajectory(arm, via, frames=301, duration=3.0)
    assert len(tr) == 301 and tr.t[-1] == 3.0
    hits = [int(np.argmin(np.abs(tr.q - v).max(axis=1))) for v in via]
    for v, i in zip(via, hits):
        np.testing.assert_array_equal(tr.q[i], v)
    assert hits == sorted(hits) and hits[0] == 0 and hits[-1] == 300
    qd = tr.qd
    np.testing.assert_allclose(qd[[0, -1]], 0.0, atol=0.02)  # at rest at the ends (one-sided differences)
    # theta_a passes its middle via points moving (it turns only at the third one).
    assert abs(qd[hits[1], 0]) > 0.1
    assert np.abs(np.diff(qd, axis=0)).max() < 0.05  # no jump in velocity anywhere
    with pytest.raises(ValueError, match="own blend"):
        rprkin.joint_trajectory(arm, via, profile="linear")
    with pytest.raises(rprkin.JointLimitError) as e:
        rprkin.joint_trajectory(arm, [[0.0, 1.0, 0.0], [0.0, 3.0, 0.0]])
    assert e.value.sample == 59
    with pytest.raises(ValueError, match="at least 2"):
        rprkin.joint_trajectory(arm, [[0.0, 1.0, 0.0]])


def ur5():
    import sysconfig

    erd = pathlib.Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix/share/example-robot-data/robots"
    return rprkin.SerialChain.from_urdf(erd / "ur_description/urdf/ur5_robot.urdf", "tool0")


def test_trajectories_from_arrays_resample_and_concatenate(tmp_path):
    import pickle

    arm = rprkin.Rpr()
    t = np.array([100.0, 100.2, 100.5, 101.5])  # uneven, not from 0
    q = np.array([[0.0, 1.0, 0.0], [0.3, 1.1, 0.1], [0.5, 1.4, 0.1], [0.5, 2.0, -0.3]])
    tr = rprkin.Trajectory(arm, t, q)
    np.testing.assert_allclose(tr.t, t - t[0], atol=1e-12)
    np.testing.assert_array_equal(tr.q, q)
    np.testing.assert_allclose(tr.points, arm.fk_batch(q), atol=1e-12)
    assert len(pickle.loads(pickle.dumps(tr))) == 4
    # Resampled evenly: numpy's own linear interpolation of every joint.
    r = tr.resample(arm, frames=16)
    np.testing.assert_allclose(r.t, np.linspace(0.0, 1.5, 16), atol=1e-12)
    for j in range(3):
        np.testing.assert_allclose(r.q[:, j], np.interp(r.t, tr.t, q[:, j]), atol=1e-12)
    r30 = tr.resample(arm, fps=30)
    assert len(r30) == 46 and abs(r30.t[1] - 1 / 30) < 1e-12
    # Concatenated after a planned motion that ends where the samples start.
    lead = rprkin.joint_trajectory(arm, [0.0, 1.0, -0.5], q[0], frames=11, duration=1.0)
    both = rprkin.Trajectory.concatenate(arm, [lead, tr])
    assert len(both) == 11 + 4 - 1
    np.testing.assert_allclose(both.t[10:], 1.0 + tr.t, atol=1e-12)
    np.testing.assert_allclose(both.q[10:], q, atol=1e-12)
    # A user trajectory writes the same outputs as a planned one.
    rprkin.record_mcap(arm, both, tmp_path / "joined.mcap")
    assert (tmp_path / "joined.mcap").stat().st_size > 1000
    # Every bad input is an error naming it.
    with pytest.raises(ValueError, match=r"t\[2\].*increase strictly"):
        rprkin.Trajectory(arm, [0.0, 1.0, 1.0, 2.0], q)
    with pytest.raises(ValueError, match=r"t must have shape \(4,\)"):
        rprkin.Trajectory(arm, [0.0, 1.0], q)
    bad = q.copy()
    bad[2, 2] = 2.0
    with pytest.raises(rprkin.JointLimitError, match="sample 2"):
        rprkin.Trajectory(arm, t, bad)
    with pytest.raises(ValueError, match='would jump'):
        rprkin.Trajectory.concatenate(arm, [tr, lead])
    with pytest.raises(ValueError, match="not both"):
        tr.resample(arm, frames=10, fps=30)
    with pytest.raises(ValueError, match="3 values, expected 4"):
        tr.resample(rprkin.Arm4())  # another arm's trajectory


def quat(R):
    """Unit quaternion (w, x, y, z) of a rotation matrix (Shepperd's method)."""
    w = math.sqrt(max(0.0, 1 + R[0, 0] + R[1, 1] + R[2, 2])) / 2
    x = math.copysign(math.sqrt(max(0.0, 1 + R[0, 0] - R[1, 1] - R[2, 2])) / 2, R[2, 1] - R[1, 2])
    y = math.copysign(math.sqrt(max(0.0, 1 - R[0, 0] + R[1, 1] - R[2, 2])) / 2, R[0, 2] - R[2, 0])
    z = math.copysign(math.sqrt(max(0.0, 1 - R[0, 0] - R[1, 1] + R[2, 2])) / 2, R[1, 0] - R[0, 1])
    return np.array([w, x, y, z])


def test_pose_paths_slerp_the_orientation():
    chain = ur5()
    qa = np.array([0.3, -1.2, 1.1, -0.4, 1.2, 0.2])
    qb = np.array([0.6, -1.0, 0.9, -0.9, 1.0, 0.7])
    T0, T1 = chain.fk_pose(qa), chain.fk_pose(qb)
    tr = rprkin.cartesian_trajectory(chain, T0, T1, current=qa, frames=31, duration=1.5)
    a, b = quat(T0[:3, :3]), quat(T1[:3, :3])
    if a @ b < 0:
        b = -b
    omega = math.acos(min(1.0, a @ b))
    for t, q in zip(tr.t, tr.q):
        tau = t / 1.5
        s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5  # the quintic profile
        want = (math.sin((1 - s) * omega) * a + math.sin(s * omega) * b) / math.sin(omega)
        got = chain.fk_pose(q)
        np.testing.assert_allclose(got[:3, 3], (1 - s) * T0[:3, 3] + s * T1[:3, 3], atol=1e-9)
        g = quat(got[:3, :3])
        assert min(np.abs(g - want).max(), np.abs(g + want).max()) < 1e-9
    np.testing.assert_allclose(tr.q[0], qa, atol=1e-6)
    assert np.abs(np.diff(tr.q, axis=0)).max() <= 0.1 + 1e-12
    with pytest.raises(ValueError, match="leave pitch out"):
        rprkin.cartesian_trajectory(chain, T0, T1, pitch=(0.0, 0.0))
    with pytest.raises(ValueError, match="sample 0"):
        rprkin.cartesian_trajectory(rprkin.Rpr(), np.eye(4), np.eye(4))
