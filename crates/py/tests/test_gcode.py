"""G-code programs through Python: the same interpreter and checks as `rprkin animate --gcode`."""

import math
from pathlib import Path

import numpy as np
import pytest

import rprkin

EXAMPLES = Path(__file__).resolve().parents[3] / "examples" / "gcode"


def test_a_file_and_text_give_the_same_trajectory():
    arm = rprkin.Arm4()
    path = EXAMPLES / "square.nc"
    a = rprkin.gcode_trajectory(arm, path, pitch=math.radians(-10))
    b = rprkin.gcode_trajectory(arm, path.read_text(), pitch=math.radians(-10))
    assert np.array_equal(a.q, b.q)
    assert a.t[-1] == pytest.approx(0.16 / (1200 / 60 / 1000))
    # Every frame on the square's outline, at the default origin, pitch held.
    origin = np.array([0.35, 0.0, 0.25])
    for q, p in zip(a.q, a.points):
        assert np.allclose(arm.fk(q), p, atol=1e-12)
        x, y, z = np.asarray(p) - origin
        edge = min(abs(x), abs(x - 0.04), abs(y), abs(y - 0.04))
        assert edge <= 1e-4 + 1e-12 and abs(z) < 1e-9
        assert q[1] + q[2] + q[3] == pytest.approx(math.radians(-10), abs=1e-9)


def test_a_circle_on_a_wall_stays_within_the_tolerance():
    arm = rprkin.Rpr()
    tol = 2e-4
    traj = rprkin.gcode_trajectory(
        arm, "G0 X0 Y20\nG2 X0 Y20 I20 J0 F3000\n", origin=(1.6, 0.0, 1.3), plane="xz", tolerance=tol
    )
    pts = np.asarray(traj.points) - np.array([1.6, 0.0, 1.3])
    # Program (X, Y) is world (x, z); the circle is about X20 Y20 (mm).
    on_circle = np.abs(np.hypot(pts[:, 0] - 0.02, pts[:, 2] - 0.02) - 0.02)
    approach = np.where((pts[:, 2] <= 0.02 + 1e-12) & (np.abs(pts[:, 0]) < 1e-12), 0.0, np.inf)
    assert np.all(np.minimum(on_circle, approach) <= tol + 1e-12)
    assert np.allclose(pts[:, 1], 0.0, atol=1e-12)


def test_errors_name_the_line_and_subclass_value_error():
    with pytest.raises(ValueError) as e:
        rprkin.gcode_trajectory(rprkin.Rpr(), "G1 X10 F600\n  G28\n")
    assert e.value.line == 2 and e.value.column == 3
    assert e.value.file == "<string>"
    assert "G28 is not supported" in str(e.value)
    with pytest.raises(ValueError, match="the tool point"):
        rprkin.gcode_trajectory(rprkin.Rpr(), "G1 X3000 F6000\n")
    with pytest.raises(ValueError, match="no tool pitch"):
        rprkin.gcode_trajectory(rprkin.Rpr(), "G1 X1 F60\n", pitch=0.1)
    with pytest.raises(ValueError, match="plane"):
        rprkin.gcode_trajectory(rprkin.Rpr(), "G1 X1 F60\n", plane="zz")


def test_joint_limits_slow_the_program_and_the_samples_keep_within_them():
    arm = rprkin.Arm4()
    star = EXAMPLES / "star.nc"
    free = rprkin.gcode_trajectory(arm, star)
    v = 0.5 * np.abs(free.qd).max(axis=0)  # rad/s: half of what the feed asks
    a = np.radians([30.0] * 4)  # rad/s²
    slow = rprkin.gcode_trajectory(arm, star, max_velocity=v, max_acceleration=a)
    assert slow.t[-1] > free.t[-1]
    assert (np.abs(slow.qd) <= v * 1.01).all() and (np.abs(slow.qd) / v).max() > 0.9
    assert (np.abs(slow.qdd) <= a * 1.01).all()
    # Same path: the start and the end stay where the program puts them.
    np.testing.assert_allclose(slow.points[[0, -1]], free.points[[0, -1]], atol=1e-12)
    with pytest.raises(ValueError, match="max velocity"):
        rprkin.gcode_trajectory(arm, star, max_velocity=[1.0, 1.0])


ARMS = {
    "rpr": (rprkin.Rpr, {}),
    "arm4": (rprkin.Arm4, {}),
    "mesh_arm": (
        lambda: rprkin.SerialChain.from_urdf(
            EXAMPLES.parents[1] / "assets/mesh_arm/urdf/mesh_arm.urdf"
        ),
        {"origin": (-0.8, 0.0, 0.6), "plane": "xz"},
    ),
}


@pytest.mark.parametrize("example", ["square.nc", "circle.nc", "star.nc"])
@pytest.mark.parametrize("name", list(ARMS))
def test_every_example_runs_on_every_arm_with_and_without_limits(name, example):
    make, kw = ARMS[name]
    arm = make()
    free = rprkin.gcode_trajectory(arm, EXAMPLES / example, **kw)
    assert len(free) >= 2
    np.testing.assert_allclose(free.points, arm.fk_batch(free.q), atol=1e-12)
    v = 0.5 * np.abs(free.qd).max(axis=0) + 1e-3
    a = 0.2 * np.abs(free.qdd).max(axis=0) + 1e-3
    slow = rprkin.gcode_trajectory(arm, EXAMPLES / example, max_velocity=v, max_acceleration=a, **kw)
    assert slow.t[-1] > free.t[-1]
    assert (np.abs(slow.qd) <= v * 1.01).all() and (np.abs(slow.qdd) <= a * 1.01).all()
    # The same path: the slowed frames lie on the free run's polyline within the tolerance
    # (both sample the programmed path within 0.1 mm).
    seg_a, seg_b = free.points[:-1], free.points[1:]
    for p in slow.points[:: max(1, len(slow) // 200)]:
        ab = seg_b - seg_a
        t = np.clip(((p - seg_a) * ab).sum(axis=1) / np.maximum((ab * ab).sum(axis=1), 1e-30), 0, 1)
        d = np.linalg.norm(seg_a + t[:, None] * ab - p, axis=1).min()
        assert d <= 2e-4 + 1e-9, d
