"""Benchmark of the rprkin Python package (a script, not a test).

    python crates/py/bench/bench.py

Prints a table of per-call times and batch rates for the RPR and four-joint
arms; when Pinocchio or Robotics Toolbox for Python are installed it times
them on the same arms (loaded from the URDF rprkin exports) in the same run.
"""

import math
import os
import platform
import tempfile
import timeit

import numpy as np

import rprkin


def per_call(fn, number=20000, repeat=5):
    """Best-of-`repeat` seconds per call."""
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number


def rate(fn, n, repeat=5):
    """Best-of-`repeat` items per second of a batch call over n items."""
    return n / min(timeit.repeat(fn, number=1, repeat=repeat))


def row(name, value, unit):
    print(f"| {name:<58} | {value:>14} | {unit:<14} |")


def main():
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, numpy {np.__version__}, rprkin {rprkin.__version__}")
    print(f"| {'what':<58} | {'measured':>14} | {'unit':<14} |")
    print(f"|{'-' * 60}|{'-' * 16}|{'-' * 16}|")
    rng = np.random.default_rng(0)
    arms = {
        "RPR": (rprkin.Rpr(), np.array([0.4, 1.2, -0.3]), None),
        "four-joint": (rprkin.Arm4(), np.array([0.4, 1.0, -0.6, 0.3]), 0.7),
    }
    n = 1_000_000
    for label, (arm, q, pitch) in arms.items():
        lim = np.clip(arm.limits, -math.pi, math.pi)
        qs = rng.uniform(lim[:, 0], lim[:, 1], size=(n, arm.dof))
        row(f"{label}: fk(q), one call (q a numpy array)", f"{per_call(lambda: arm.fk(q)) * 1e6:.3f}", "µs")
        row(f"{label}: fk_batch, {n:,} configurations", f"{rate(lambda: arm.fk_batch(qs), n) / 1e6:.1f}", "million/s")
        row(f"{label}: fk_pose_batch, {n:,} configurations", f"{rate(lambda: arm.fk_pose_batch(qs), n, repeat=3) / 1e6:.1f}", "million/s")
        row(f"{label}: jacobian_batch, {n:,} configurations", f"{rate(lambda: arm.jacobian_batch(qs), n, repeat=3) / 1e6:.1f}", "million/s")
        pts = arm.fk_batch(qs)
        p = arm.fk(q)
        if pitch is None:
            row(f"{label}: ik(point), one call", f"{per_call(lambda: arm.ik(p)) * 1e6:.3f}", "µs")
            row(f"{label}: ik_batch, {n:,} targets", f"{rate(lambda: arm.ik_batch(pts), n) / 1e6:.1f}", "million/s")
        else:
            phis = qs[:, 1] + qs[:, 2] + qs[:, 3]
            ph = float(q[1] + q[2] + q[3])
            row(f"{label}: ik(point, pitch), one call", f"{per_call(lambda: arm.ik(p, ph)) * 1e6:.3f}", "µs")
            row(f"{label}: ik_batch, {n:,} targets", f"{rate(lambda: arm.ik_batch(pts, phis), n) / 1e6:.1f}", "million/s")
        compare(label, arm, q, qs[:20000])


def compare(label, arm, q, qs):
    with tempfile.NamedTemporaryFile("w", suffix=".urdf", delete=False) as f:
        f.write(arm.to_urdf())
        urdf = f.name
    try:
        import pinocchio as pin

        model = pin.buildModelFromUrdf(urdf)
        data = model.createData()
        tool = model.getFrameId("tool")

        def pin_fk():
            pin.framesForwardKinematics(model, data, q)
            return data.oMf[tool].translation

        np.testing.assert_allclose(pin_fk(), arm.fk(q), atol=1e-12)
        row(f"{label}: Pinocchio framesForwardKinematics, one call", f"{per_call(pin_fk) * 1e6:.3f}", "µs")
        row(f"{label}: Pinocchio in a loop over 20,000", f"{rate(lambda: [pin_fk() for _ in qs], len(qs)) / 1e6:.2f}", "million/s")
    except ImportError:
        row(f"{label}: Pinocchio", "not installed", "")
    try:
        import roboticstoolbox as rtb

        robot = rtb.Robot.URDF(urdf)
        row(f"{label}: Robotics Toolbox fkine, one call", f"{per_call(lambda: robot.fkine(q), number=2000) * 1e6:.3f}", "µs")
    except ImportError:
        row(f"{label}: Robotics Toolbox", "not installed", "")
    finally:
        os.unlink(urdf)


if __name__ == "__main__":
    main()
