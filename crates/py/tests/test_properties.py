"""Property tests under hypothesis: bad inputs are ValueErrors, never crashes;
trajectory ends are exact; Cartesian paths are continuous or say which joint jumps."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import rprkin

ARM = rprkin.Rpr()
LIM = ARM.limits
floats = st.floats(allow_nan=True, allow_infinity=True, width=64)


@settings(max_examples=300, deadline=None, derandomize=True)
@given(st.lists(floats, min_size=0, max_size=5))
def test_any_joint_list_is_an_answer_or_a_value_error(q):
    try:
        p = ARM.fk(q)
    except ValueError as e:
        assert isinstance(e, rprkin.KinematicsError), repr(e)
        return
    assert len(q) == 3 and np.all(np.isfinite(p))


@settings(max_examples=300, deadline=None, derandomize=True)
@given(st.lists(floats, min_size=3, max_size=3), st.lists(floats, min_size=3, max_size=3))
def test_any_ik_call_is_a_solution_or_a_value_error(point, current):
    try:
        q = ARM.ik(point, current)
    except ValueError as e:
        assert isinstance(e, rprkin.KinematicsError), repr(e)
        return
    ARM.validate(q)
    assert np.linalg.norm(ARM.fk(q) - np.array(point)) <= 1e-9 * (1 + np.linalg.norm(point))


unit3 = st.lists(st.floats(0.0, 1.0), min_size=3, max_size=3)


@settings(max_examples=200, deadline=None, derandomize=True)
@given(unit3, unit3, st.integers(2, 300), st.floats(1e-3, 1e3), st.sampled_from(["linear", "cubic", "quintic"]))
def test_trajectory_ends_are_exact(a, b, frames, duration, profile):
    q0 = LIM[:, 0] + np.array(a) * (LIM[:, 1] - LIM[:, 0])
    q1 = LIM[:, 0] + np.array(b) * (LIM[:, 1] - LIM[:, 0])
    tr = rprkin.joint_trajectory(ARM, q0, q1, frames=frames, duration=duration, profile=profile)
    assert tr.t[-1] == duration and tr.t[0] == 0.0
    assert list(tr.q[0]) == list(q0) and list(tr.q[-1]) == list(q1)
    for q in tr.q:
        ARM.validate(q)


point_in_reach = st.tuples(st.floats(-2.9, 2.9), st.floats(-2.9, 2.9), st.floats(1.0, 2.0))


@settings(max_examples=150, deadline=None, derandomize=True)
@given(point_in_reach, point_in_reach)
def test_cartesian_paths_are_continuous_or_name_the_jump(p0, p1):
    try:
        tr = rprkin.cartesian_trajectory(ARM, p0, p1, frames=40)
    except rprkin.KinematicsError as e:
        if e.sample is None:  # the start itself: no sample to name
            with pytest.raises(rprkin.KinematicsError):
                ARM.ik(p0)
        else:
            assert e.time is not None, str(e)
        return
    steps = np.abs(np.diff(tr.q, axis=0))
    # Away from the z axis (where θA may turn fast and still be continuous),
    # a step moves θA by at most 1.9 (quintic peak speed) × path/39 ÷ radius,
    # about 1.4 rad here: a 2π or π jump shows far above that.
    a, d = np.array(p0[:2]), np.array(p1[:2]) - np.array(p0[:2])
    u = np.clip(-a.dot(d) / d.dot(d), 0.0, 1.0) if d.dot(d) > 0 else 0.0
    if np.linalg.norm(a + u * d) >= 0.3:
        assert steps[:, 0].max() < math.pi / 2, tr.q
    line = np.array(p1) - np.array(p0)
    for p in tr.points:
        off = p - np.array(p0)
        if np.linalg.norm(line) > 0:
            off = off - line * off.dot(line) / line.dot(line)
        assert np.linalg.norm(off) < 1e-8
