"""A pick-and-place cycle for the four-joint arm through via points: above the part, down,
up, across, down, up, with the tool pitched down. IK gives the joints at each via point
(nearest the previous one), and one joint-space motion passes through all of them without
stopping (velocity and acceleration continuous), at rest only at both ends.

    python examples/python/pick_and_place.py [out_dir]
"""

import math
import sys

import numpy as np

import rprkin

DOWN = -math.pi / 2  # tool pitch: pointing straight down


def main(out_dir=None) -> None:
    arm = rprkin.Arm4()
    pick, place = np.array([0.25, -0.12, 0.05]), np.array([0.22, 0.15, 0.05])
    lift = np.array([0.0, 0.0, 0.08])
    via = [pick + lift, pick, pick + lift, place + lift, place, place + lift]
    qs, q = [], None
    for p in via:
        q = arm.ik(p, DOWN, current=q)
        qs.append(q)
    traj = rprkin.joint_trajectory(arm, np.array(qs), duration=3.0, fps=50.0)
    for p in via:  # every via point is a sample of the motion
        assert min(np.linalg.norm(traj.points - p, axis=1)) < 1e-9
    jumps = np.abs(np.diff(traj.qd, axis=0)).max()
    print(f"{len(via)} via points, {len(traj)} samples over {traj.t[-1]:.2f} s; tool within 1e-9 m of every via point")
    print(f"largest joint speed {np.abs(traj.qd).max():.3f} rad/s; largest change of speed between samples {jumps:.4f} rad/s")
    print(f"at rest at both ends: |qd| {np.abs(traj.qd[0]).max():.1e} and {np.abs(traj.qd[-1]).max():.1e} rad/s")
    if out_dir:
        rprkin.record_mcap(arm, traj, f"{out_dir}/pick_and_place.mcap")
        print(f"wrote {out_dir}/pick_and_place.mcap")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else None)
