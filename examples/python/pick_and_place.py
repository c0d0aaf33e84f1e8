"""A pick-and-place cycle for the four-joint arm: above the part, down, up, across, down,
up, home, as tool points with the tool pitched down; each leg a straight tool line
(IK at every sample), and the velocities and accelerations of the whole cycle.

rprkin has no via-point trajectories yet (issue 16): each leg here starts and stops at
rest, so the cycle's velocity is continuous (zero) at every via point, but the arm stops there.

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
    legs, q = [], None
    for a, b in zip(via, via[1:]):
        leg = rprkin.cartesian_trajectory(arm, a, b, pitch=(DOWN, DOWN), current=q, duration=0.6, fps=50.0)
        legs.append(leg)
        q = leg.q[-1]
    t = np.concatenate([leg.t + 0.6 * k for k, leg in enumerate(legs)])
    qs = np.concatenate([leg.q for leg in legs])
    qd = np.concatenate([leg.qd for leg in legs])
    qdd = np.concatenate([leg.qdd for leg in legs])
    pts = arm.fk_batch(qs)
    for k, (leg, b) in enumerate(zip(legs, via[1:])):
        assert np.linalg.norm(arm.fk(leg.q[-1]) - b) < 1e-9, k
    print(f"{len(legs)} legs, {len(t)} samples over {t[-1]:.2f} s; tool within 1e-9 m of every via point")
    print(f"largest joint speed {np.abs(qd).max():.3f} rad/s, acceleration {np.abs(qdd).max():.2f} rad/s²")
    print(f"tool height from {pts[:, 2].min():.3f} to {pts[:, 2].max():.3f} m")
    if out_dir:
        for k, leg in enumerate(legs):
            rprkin.record_mcap(arm, leg, f"{out_dir}/leg{k}.mcap")
        print(f"wrote {len(legs)} MCAP recordings into {out_dir}")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else None)
