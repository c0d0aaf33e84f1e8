"""The same dataset of poses as a Dask array: `map_blocks` runs `ik_batch` on every block,
the way IK scales past one machine (a distributed scheduler runs the same graph).

    python examples/python/ik_dask.py [poses] [block]
"""

import sys

import dask.array as da
import numpy as np

import rprkin


def main(n: int = 4000, block: int = 500) -> None:
    chain = rprkin.SerialChain.from_urdf_string(rprkin.Arm4().to_urdf())
    poses = chain.fk_pose_batch(chain.random_configuration(np.random.default_rng(2), n=n))
    targets = da.from_array(poses, chunks=(block, 4, 4))
    q = targets.map_blocks(
        lambda b: chain.ik_batch(b)[0], drop_axis=2, chunks=(block, chain.dof), dtype=float
    ).compute()
    ok = ~np.isnan(q).any(axis=1)
    err = np.abs(chain.fk_pose_batch(q[ok]) - poses[ok]).max()
    print(f"{ok.sum()} of {n} poses solved in {targets.numblocks[0]} Dask blocks; largest pose error {err:.1e}")
    assert ok.mean() > 0.99 and err < 1e-8


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:3]))
