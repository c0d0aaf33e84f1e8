"""The peer for rprkin's frame rate: the lab reports' way, in matplotlib.

    python crates/py/bench/matplotlib_peer.py [FRAMES] [RPRKIN_BINARY ...]

Draws the RPR arm as three shaded boxes (`Poly3DCollection`, the `fill3` of
the MATLAB reports) with a floor grid, FRAMES poses (default 600) of the
default motion at 640 × 480, each saved as a PNG file, the figure reused
between frames. Then, for each RPRKIN_BINARY given (two builds compared
against the same matplotlib figure), times `RPRKIN_BINARY animate --frames
FRAMES --no-gif --no-mcap` (whole process, 640 × 480, 4 samples a pixel) and
`--msaa 1` in the same run, and prints the rates. A benchmark script, not a test: it needs matplotlib
(`pip install matplotlib`), which the test suite does not install.
"""

import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402

L1, L2 = 1.5, 0.5  # the RPR arm's column height and link length (m)


def box(centre, size, rot):
    """The six faces of a box (4 corners each), turned by `rot` about the origin."""
    c = np.array(centre)
    h = np.array(size) / 2
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * h
    faces = [[0, 1, 3, 2], [4, 5, 7, 6], [0, 1, 5, 4], [2, 3, 7, 6], [0, 2, 6, 4], [1, 3, 7, 5]]
    pts = (corners @ rot.T) + c @ rot.T
    return [pts[f] for f in faces]


def rz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def arm_faces(theta_a, s_a, theta_b):
    """The column, the slider bar and the link of the RPR arm at (θA, S_A, θB)."""
    r = rz(theta_a)
    faces = box([0, 0, L1 / 2], [0.1, 0.1, L1], np.eye(3))
    faces += box([s_a / 2, 0, L1], [max(s_a, 0.05), 0.1, 0.1], r)
    tip = np.array([s_a, 0, L1])
    end = tip + np.array([L2 * math.cos(theta_b), 0, -L2 * math.sin(theta_b)])
    mid = (tip + end) / 2
    link = box([0, 0, 0], [L2, 0.1, 0.1], np.array([[math.cos(theta_b), 0, math.sin(theta_b)], [0, 1, 0], [-math.sin(theta_b), 0, math.cos(theta_b)]]))
    faces += [f + mid @ r.T for f in [face @ r.T for face in link]]
    return faces


def matplotlib_rate(frames, out):
    fig = plt.figure(figsize=(6.4, 4.8), dpi=100)
    ax = fig.add_subplot(projection="3d")
    start = time.perf_counter()
    for k in range(frames):
        u = k / max(frames - 1, 1)
        u = u * u * (3 - 2 * u)  # a smooth start and stop
        q = (math.radians(-30 + 90 * u), 1.0 + 0.8 * u, math.radians(-20 + 60 * u))
        ax.cla()
        ax.set_xlim(-2.5, 2.5)
        ax.set_ylim(-2.5, 2.5)
        ax.set_zlim(0, 2.5)
        for x in np.arange(-2.5, 2.51, 0.5):
            ax.plot([x, x], [-2.5, 2.5], [0, 0], color="0.7", linewidth=0.5)
            ax.plot([-2.5, 2.5], [x, x], [0, 0], color="0.7", linewidth=0.5)
        ax.add_collection3d(Poly3DCollection(arm_faces(*q), facecolors=["tab:blue"] * 6 + ["tab:orange"] * 6 + ["tab:green"] * 6, edgecolors="k", linewidths=0.3))
        ax.set_title(f"frame {k + 1}/{frames}  θA {math.degrees(q[0]):.1f}°  S_A {q[1]:.2f} m  θB {math.degrees(q[2]):.1f}°", fontsize=8)
        fig.savefig(out / f"frame_{k:04d}.png")
    return frames / (time.perf_counter() - start)


def rprkin_rate(binary, frames, out, *extra):
    start = time.perf_counter()
    subprocess.run([binary, "animate", "--frames", str(frames), "--no-gif", "--no-mcap", "--out", str(out), *extra], check=True, stdout=subprocess.DEVNULL)
    return frames / (time.perf_counter() - start)


def main():
    frames = int(sys.argv[1]) if len(sys.argv) > 1 else 600
    binaries = sys.argv[2:]
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        (tmp / "mpl").mkdir()
        mpl = matplotlib_rate(frames, tmp / "mpl")
        print(f"matplotlib {matplotlib.__version__}, {frames} frames 640 × 480 into PNG files: {mpl:.1f} frames/s")
        for binary in binaries:
            for label, extra in [("4 samples a pixel", ()), ("--msaa 1", ("--msaa", "1"))]:
                r = rprkin_rate(binary, frames, tmp / "rprkin", *extra)
                print(f"{binary}, the same, whole process, {label}: {r:.1f} frames/s, {r / mpl:.1f} × matplotlib")


if __name__ == "__main__":
    main()
