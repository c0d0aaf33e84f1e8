"""Workspace sampling: random in-limit configurations of the four-joint arm, their tool
points in one batch call, and histograms of the reach and the height.

    python examples/python/workspace_histogram.py [samples]
"""

import sys

import numpy as np

import rprkin


def main(samples: int = 200_000) -> None:
    arm = rprkin.Arm4()
    q = arm.random_configuration(np.random.default_rng(0), n=samples)
    p = arm.fk_batch(q)  # (samples, 3), all cores, no copy of q
    reach = np.hypot(p[:, 0], p[:, 1])
    for name, values in [("reach from the z axis (m)", reach), ("height z (m)", p[:, 2])]:
        counts, edges = np.histogram(values, bins=12)
        print(f"{name}: {values.min():.3f} to {values.max():.3f}")
        for c, lo, hi in zip(counts, edges, edges[1:]):
            print(f"  {lo:7.3f} .. {hi:7.3f} | {'#' * round(60 * c / counts.max())}")
    m = np.array([arm.manipulability(qi, axes="trans") for qi in q[:1000]])
    print(f"translational manipulability over 1000 samples: median {np.median(m):.4f}, max {m.max():.4f}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 200_000)
