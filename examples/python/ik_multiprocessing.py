"""IK over a dataset of poses in parallel: a URDF chain (it pickles) is sent to a
multiprocessing pool, each worker solves its share with `ik_batch` (itself on all the
worker's cores, without the GIL), and every answer is checked with FK.

    python examples/python/ik_multiprocessing.py [poses] [workers]
"""

import multiprocessing as mp
import sys

import numpy as np

import rprkin


def solve(args):
    chain, poses, seed = args
    return chain.ik_batch(poses, rng_seed=seed)


def main(n: int = 2000, workers: int = 2) -> None:
    chain = rprkin.SerialChain.from_urdf_string(rprkin.Arm4().to_urdf())
    poses = chain.fk_pose_batch(chain.random_configuration(np.random.default_rng(1), n=n))
    parts = np.array_split(poses, workers * 4)
    with mp.get_context("spawn").Pool(workers) as pool:
        results = pool.map(solve, [(chain, p, 1000 * k) for k, p in enumerate(parts)])
    q = np.concatenate([r[0] for r in results])
    ok = np.concatenate([r[1] for r in results])
    err = np.abs(chain.fk_pose_batch(q[ok]) - poses[ok]).max()
    print(f"{ok.sum()} of {n} poses solved in {workers} processes; largest pose error {err:.1e}")
    assert ok.mean() > 0.99 and err < 1e-8


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:3]))
