"""Numeric IK on real robots (a script, not a test).

    python crates/py/bench/ik_corpus.py [--targets N] [--position]

For every chain of the example-robot-data corpus (each URDF's first leaf
links with at least 3 joints), solves N pose targets (or position targets with
--position) made by forward kinematics of random in-limit configurations,
from the middle of the limits, at the default tolerances (1e-9 m, 1e-9 rad).
Every answer is re-checked by forward kinematics and against the limits.
Prints a Markdown table: success rate, median and 90th-percentile time per call.
"""

from __future__ import annotations

import argparse
import math
import os
import pathlib
import platform
import sysconfig
import time
import xml.etree.ElementTree as ET

import numpy as np

import rprkin

ROBOTS = (
    pathlib.Path(sysconfig.get_paths()["purelib"])
    / "cmeel.prefix"
    / "share"
    / "example-robot-data"
    / "robots"
)


def chains(max_tips: int = 4):
    for path in sorted(ROBOTS.glob("*/*/*.urdf")):
        root = ET.fromstring(path.read_text())
        parents = {j.find("parent").attrib["link"] for j in root.findall("joint")}
        leaves = [l.attrib["name"] for l in root.findall("link") if l.attrib["name"] not in parents]
        for tip in leaves[:max_tips]:
            try:
                chain = rprkin.SerialChain.from_urdf(path, tip)
            except rprkin.UrdfError:
                continue
            if chain.dof >= 3:
                yield f"{path.parent.parent.name}/{path.stem}:{tip}", chain


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--targets", type=int, default=200)
    ap.add_argument("--position", action="store_true")
    args = ap.parse_args()
    print(
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}, rprkin {rprkin.__version__}; "
        f"{args.targets} {'position' if args.position else 'pose'} targets per chain"
    )
    print("| chain | dof | success | median µs | p90 µs |")
    print("|---|---|---|---|---|")
    rng = np.random.default_rng(1)
    worst = 100.0
    for name, chain in chains():
        lim = chain.limits
        lo = np.where(np.isfinite(lim[:, 0]), lim[:, 0], -math.pi)
        hi = np.where(np.isfinite(lim[:, 1]), lim[:, 1], math.pi)
        ok = 0
        times = []
        for _ in range(args.targets):
            q = rng.uniform(lo, hi)
            target = chain.fk(q) if args.position else chain.fk_pose(q)
            t0 = time.perf_counter()
            try:
                sol = chain.ik(target)
            except rprkin.NotConvergedError:
                times.append(time.perf_counter() - t0)
                continue
            times.append(time.perf_counter() - t0)
            pose = chain.fk_pose(sol)
            want = target if args.position else target[:3, 3]
            inside = np.all(sol >= lo - 1e-12) and np.all(sol <= hi + 1e-12)
            on_target = np.linalg.norm(pose[:3, 3] - want) <= 1e-9 * (1 + 1e-6)
            if not args.position:
                r = pose[:3, :3].T @ target[:3, :3]
                # Small angles from the skew part (acos of the trace loses half the digits).
                skew = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
                angle = math.asin(min(1.0, 0.5 * np.linalg.norm(skew)))
                on_target = on_target and angle <= 1e-9 * (1 + 1e-3)
            ok += bool(inside and on_target)
        rate = 100.0 * ok / args.targets
        worst = min(worst, rate)
        t = np.array(times) * 1e6
        print(
            f"| {name} | {chain.dof} | {rate:.1f} % | {np.median(t):.1f} | {np.percentile(t, 90):.1f} |"
        )
    print(f"\nlowest success rate: {worst:.1f} %")


if __name__ == "__main__":
    main()
