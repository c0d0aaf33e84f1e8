"""Benchmark of the rprkin Python package (a script, not a test).

    python crates/py/bench/bench.py

Prints a table of per-call times and batch rates for the RPR and four-joint
arms; when Pinocchio or Robotics Toolbox for Python are installed it times
them on the same arms (loaded from the URDF rprkin exports) in the same run.
Then the 7-joint iiwa (crates/kin/tests/data/iiwa14.urdf): one FK call, and
numeric IK on the same random full-pose targets from the same random starts,
against Robotics Toolbox's C++ Levenberg-Marquardt (`ik_LM`) when installed.
Each solver's answer is counted as solved only when it is inside the limits
and rprkin's FK of it is within 1e-9 m and 1e-9 rad of the target.
"""

import math
import os
import platform
import tempfile
import time
import timeit
import warnings
from operator import attrgetter
from pathlib import Path

import numpy as np

import rprkin


def per_call(fn, number=20000, repeat=5):
    """Best-of-`repeat` seconds per call."""
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number


def rate(fn, n, repeat=5):
    """Best-of-`repeat` items per second of a batch call over n items."""
    return n / min(timeit.repeat(fn, number=1, repeat=repeat))


def row(name, value, unit):
    print(f"| {name:<68} | {value:>14} | {unit:<14} |")


def main():
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, numpy {np.__version__}, rprkin {rprkin.__version__}")
    print(f"| {'what':<68} | {'measured':>14} | {'unit':<14} |")
    print(f"|{'-' * 70}|{'-' * 16}|{'-' * 16}|")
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
    iiwa()


def compare(label, arm, q, qs):
    with tempfile.NamedTemporaryFile("w", suffix=".urdf", delete=False) as f:
        f.write(arm.to_urdf())
        urdf = f.name
    try:
        pin_fk = pinocchio_fk(urdf, "tool", q, attrgetter("translation"))
        np.testing.assert_allclose(pin_fk(), arm.fk(q), atol=1e-12)
        row(f"{label}: Pinocchio framesForwardKinematics, one call", f"{per_call(pin_fk) * 1e6:.3f}", "µs")
        row(f"{label}: Pinocchio in a loop over 20,000", f"{rate(lambda: [pin_fk() for _ in qs], len(qs)) / 1e6:.2f}", "million/s")
    except ImportError:
        row(f"{label}: Pinocchio", "not installed", "")
    try:
        robot = rtb_robot(urdf)
        row(f"{label}: Robotics Toolbox fkine, one call", f"{per_call(lambda: robot.fkine(q), number=2000) * 1e6:.3f}", "µs")
    except ImportError:
        row(f"{label}: Robotics Toolbox", "not installed", "")
    finally:
        os.unlink(urdf)


def pinocchio_fk(urdf, frame, q, part):
    """A call of Pinocchio's FK at q returning part(frame's placement) (ImportError when not installed)."""
    import pinocchio as pin

    model = pin.buildModelFromUrdf(urdf)
    data = model.createData()
    tip = model.getFrameId(frame)

    def fk():
        pin.framesForwardKinematics(model, data, q)
        return part(data.oMf[tip])

    return fk


def rtb_robot(urdf):
    """Robotics Toolbox's robot from a URDF file (ImportError when not installed)."""
    import roboticstoolbox as rtb

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # Robot.URDF: still its one-file loader
        return rtb.Robot.URDF(urdf)


def pose_error(arm, q, goal):
    """Position (m) and orientation (rad) error of arm's pose at q against goal."""
    t = arm.fk_pose(q)
    dp = float(np.linalg.norm(t[:3, 3] - goal[:3, 3]))
    r = t[:3, :3].T @ goal[:3, :3]
    c = min(1.0, max(-1.0, (np.trace(r) - 1.0) / 2.0))
    # acos loses precision near 0: take the angle from the skew part there.
    w = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]]) / 2.0
    da = float(np.arcsin(min(1.0, np.linalg.norm(w)))) if c > 0 else float(np.arccos(c))
    return dp, da


def solved(arm, q, goal, tol=1e-9):
    lim = arm.limits
    inside = bool(np.all(q >= lim[:, 0]) and np.all(q <= lim[:, 1]))
    dp, da = pose_error(arm, q, goal)
    return inside and dp <= tol and da <= tol


def summary(label, times, ok, n):
    t = np.array(times) * 1e6
    row(f"{label}: median / p90 per solve", f"{np.median(t):.1f} / {np.percentile(t, 90):.1f}", "µs")
    row(f"{label}: solved to 1e-9 m and rad", f"{ok}/{n}", "")


def iiwa(n=300):
    path = Path(__file__).resolve().parents[3] / "crates/kin/tests/data/iiwa14.urdf"
    arm = rprkin.SerialChain.from_urdf(str(path))
    rng = np.random.default_rng(2026)
    goals = [arm.fk_pose(q) for q in arm.random_configuration(rng, n)]
    starts = arm.random_configuration(rng, n)
    q = starts[0]
    row("iiwa: fk_pose(q), one call", f"{per_call(lambda: arm.fk_pose(q)) * 1e6:.3f}", "µs")
    times, ok = [], 0
    for goal, start in zip(goals, starts):
        t = time.perf_counter()
        try:
            sol = arm.ik(goal, seed=start)
        except rprkin.NotConvergedError:
            sol = None
        times.append(time.perf_counter() - t)
        ok += sol is not None and solved(arm, sol, goal)
    summary("iiwa: rprkin ik, full pose, 1e-9", times, ok, n)
    try:
        pin_fk = pinocchio_fk(str(path), "iiwa_link_ee", q, attrgetter("homogeneous"))
        np.testing.assert_allclose(pin_fk(), arm.fk_pose(q), atol=1e-12)
        row("iiwa: Pinocchio framesForwardKinematics, one call", f"{per_call(pin_fk) * 1e6:.3f}", "µs")
    except ImportError:
        row("iiwa: Pinocchio", "not installed", "")
    try:
        robot = rtb_robot(str(path))
    except ImportError:
        row("iiwa: Robotics Toolbox", "not installed", "")
        return
    np.testing.assert_allclose(robot.fkine(q).A, arm.fk_pose(q), atol=1e-12)
    # ik_LM stops when E = 0.5 e'e < tol; 1e-20 asks for |e| < 1.4e-10, so
    # that an answer it calls converged also meets the 1e-9 check above.
    times, ok = [], 0
    for goal, start in zip(goals, starts):
        t = time.perf_counter()
        sol = robot.ik_LM(goal, q0=start, tol=1e-20, joint_limits=True)
        times.append(time.perf_counter() - t)
        ok += bool(sol.success) and solved(arm, np.asarray(sol.q), goal)
    summary("iiwa: Robotics Toolbox ik_LM (C++), 1e-9", times, ok, n)


if __name__ == "__main__":
    main()
