"""Real robots nobody here wrote: every URDF of the example-robot-data package
(BSD-3-Clause, installed from PyPI by ./test.sh) is loaded for each of its
tip links, and forward kinematics and Jacobians (of the tool and of every link
frame Pinocchio also names) are checked against Pinocchio
(PyPI `pin`), an independent implementation, on random in-limit configurations.
"""

from __future__ import annotations

import math
import pathlib
import sysconfig
from typing import Iterator

import numpy as np
import pinocchio as pin
import pytest

import rprkin

ROBOTS = (
    pathlib.Path(sysconfig.get_paths()["purelib"])
    / "cmeel.prefix"
    / "share"
    / "example-robot-data"
    / "robots"
)

# Agreement with Pinocchio: positions in metres, rotation entries, Jacobian entries.
TOLERANCE = 1e-12
CONFIGURATIONS = 25
MAX_TIPS = 4


def urdf_files() -> list[pathlib.Path]:
    files = sorted(ROBOTS.glob("*/*/*.urdf"))
    assert len(files) >= 60, f"example-robot-data not found under {ROBOTS}"
    return files


def leaf_links(path: pathlib.Path) -> list[str]:
    """The tips to try: the first leaf links of the URDF tree."""
    text = path.read_text()
    import xml.etree.ElementTree as ET

    root = ET.fromstring(text)
    parents = {j.find("parent").attrib["link"] for j in root.findall("joint")}
    links = [l.attrib["name"] for l in root.findall("link")]
    leaves = [l for l in links if l not in parents]
    return leaves[:MAX_TIPS]


def pin_configuration(
    model: pin.Model, chain: rprkin.SerialChain, q: np.ndarray
) -> np.ndarray:
    """Pinocchio's configuration for our joint vector: our joints and our
    mimic joints set, every other joint of the tree at its neutral value."""
    x = pin.neutral(model)
    values = dict(zip(chain.joint_names, q))
    for name, index, mult, offset in chain.mimic_joints:
        values[name] = mult * q[index] + offset
    for name, v in values.items():
        j = model.joints[model.getJointId(name)]
        if j.nq == 2:  # continuous: cos, sin
            x[j.idx_q], x[j.idx_q + 1] = math.cos(v), math.sin(v)
        else:
            x[j.idx_q] = v
    return x


def pin_jacobian_columns(
    model: pin.Model, chain: rprkin.SerialChain, jac: np.ndarray
) -> np.ndarray:
    """Pinocchio's 6 × nv frame Jacobian reduced to our joint vector (mimic columns summed in)."""
    out = np.zeros((6, chain.dof))
    for k, name in enumerate(chain.joint_names):
        out[:, k] += jac[:, model.joints[model.getJointId(name)].idx_v]
    for name, index, mult, _ in chain.mimic_joints:
        out[:, index] += mult * jac[:, model.joints[model.getJointId(name)].idx_v]
    return out


def cases() -> Iterator[tuple[pathlib.Path, str, pin.Model | None]]:
    """Every (file, tip) with Pinocchio's model of the file (None where Pinocchio refuses the file)."""
    for path in urdf_files():
        try:
            model = pin.buildModelFromUrdf(str(path))
        except ValueError:
            model = None
        for tip in leaf_links(path):
            yield path, tip, model


def random_q(chain: rprkin.SerialChain, rng: np.random.Generator) -> np.ndarray:
    lim = chain.limits
    lo = np.where(np.isfinite(lim[:, 0]), lim[:, 0], -math.pi)
    hi = np.where(np.isfinite(lim[:, 1]), lim[:, 1], math.pi)
    return rng.uniform(lo, hi)


def disagreement(
    path: pathlib.Path,
    chain: rprkin.SerialChain,
    model: pin.Model,
    tip: str,
    rng: np.random.Generator,
) -> float:
    """The largest difference from Pinocchio in tool position, rotation and
    Jacobian over random in-limit configurations."""
    data = model.createData()
    fid = model.getFrameId(tip)
    worst = 0.0
    for _ in range(CONFIGURATIONS):
        q = random_q(chain, rng)
        x = pin_configuration(model, chain, q)
        pin.forwardKinematics(model, data, x)
        pin.updateFramePlacements(model, data)
        ref = data.oMf[fid]
        pose = chain.fk_pose(q)
        dp = np.abs(pose[:3, 3] - ref.translation).max()
        dr = np.abs(pose[:3, :3] - ref.rotation).max()
        dj = 0.0
        for ours, theirs in [
            ("local_world_aligned", pin.LOCAL_WORLD_ALIGNED),
            ("world", pin.WORLD),
            ("local", pin.LOCAL),
        ]:
            jac = pin.computeFrameJacobian(model, data, x, fid, theirs)
            dj = max(dj, np.abs(chain.jacobian(q, reference=ours) - pin_jacobian_columns(model, chain, jac)).max())
        # Every frame by name, where Pinocchio has a link (BODY) frame of that name.
        assert sum(model.existFrame(n, pin.BODY) for n in chain.link_names) >= 2, chain.link_names
        for name in chain.link_names:
            if model.existFrame(name, pin.BODY):
                ref_f = data.oMf[model.getFrameId(name, pin.BODY)]
                f = chain.fk_pose(q, frame=name)
                dp = max(dp, np.abs(f[:3, 3] - ref_f.translation).max())
                dr = max(dr, np.abs(f[:3, :3] - ref_f.rotation).max())
                fid_n = model.getFrameId(name, pin.BODY)
                for ours, theirs in [
                    ("local_world_aligned", pin.LOCAL_WORLD_ALIGNED),
                    ("world", pin.WORLD),
                    ("local", pin.LOCAL),
                ]:
                    jac = pin.computeFrameJacobian(model, data, x, fid_n, theirs)
                    mine = chain.jacobian(q, frame=name, reference=ours)
                    dj = max(dj, np.abs(mine - pin_jacobian_columns(model, chain, jac)).max())
        assert max(dp, dr, dj) < TOLERANCE, (
            f"{path.name} tip {tip}: |Δp| {dp:.2e}, |ΔR| {dr:.2e}, |ΔJ| {dj:.2e} at q={q.tolist()}"
        )
        worst = max(worst, dp, dr, dj)
    return worst


def test_every_public_urdf_loads_and_agrees_with_pinocchio() -> None:
    rng = np.random.default_rng(7)
    checked = refused = 0
    worst = 0.0
    refusals: list[str] = []
    pin_refused: set[str] = set()
    for path, tip, model in cases():
        try:
            chain = rprkin.SerialChain.from_urdf(path, tip)
        except rprkin.UrdfError as e:
            # Only joint types a serial chain cannot hold are refused (floating, planar).
            assert "which a serial chain does not support" in str(e), f"{path.name} {tip}: {e}"
            refused += 1
            refusals.append(f"{path.name}:{tip}")
            continue
        if chain.dof == 0:
            continue  # a leaf fixed to the root: nothing to compare
        if model is None:
            pin_refused.add(path.name)  # rprkin loads it; Pinocchio does not
            continue
        worst = max(worst, disagreement(path, chain, model, tip, rng))
        checked += 1
    print(
        f"\n{checked} chains agree with Pinocchio to {worst:.1e}; {refused} refused by rprkin: "
        f"{refusals}; files Pinocchio refuses: {sorted(pin_refused)}"
    )
    assert checked >= 150
    assert refused <= 10


@pytest.mark.parametrize(
    "urdf,tip,dof,mimic",
    [
        ("ur_description/urdf/ur5_robot.urdf", "tool0", 6, 0),
        ("panda_description/urdf/panda.urdf", "panda_rightfinger", 8, 0),
        ("tiago_description/robots/tiago.urdf", "arm_tool_link", 8, 0),
        ("talos_data/robots/talos_left_arm.urdf", "gripper_left_fingertip_1_link", 6, 0),
        ("pr2_description/urdf/pr2.urdf", "r_gripper_l_finger_tip_link", 9, 1),
        ("kinova_description/robots/kinova.urdf", "j2s6s200_end_effector", 6, 0),
    ],
)
def test_real_arms_have_their_joints_and_all_their_meshes(
    urdf: str, tip: str, dof: int, mimic: int
) -> None:
    chain = rprkin.SerialChain.from_urdf(ROBOTS / urdf, tip)
    assert chain.dof == dof
    assert len(chain.mimic_joints) == mimic
    # Mimic joints coupled as Pinocchio's model of the same file moves them.
    model = pin.buildModelFromUrdf(str(ROBOTS / urdf))
    assert disagreement(ROBOTS / urdf, chain, model, tip, np.random.default_rng(3)) < TOLERANCE
    # Every mesh is found (package:// resolved from the folders above the file) and read.
    assert not [w for w in chain.warnings if "mesh" in w], chain.warnings


def test_missing_meshes_are_warnings_and_explicit_packages_are_searched(
    tmp_path: pathlib.Path,
) -> None:
    text = (ROBOTS / "ur_description/urdf/ur5_robot.urdf").read_text()
    chain = rprkin.SerialChain.from_urdf_string(text, "tool0")
    # From text there is no file to search above: every mesh is a warning naming link and URI.
    missing = [w for w in chain.warnings if "is not drawn" in w]
    assert len(missing) == 7 and "package://example-robot-data/robots/ur_description" in missing[0]
    found = rprkin.SerialChain.from_urdf_string(
        text, "tool0", package_paths={"example-robot-data": ROBOTS.parent}
    )
    assert not found.warnings
    # Rendering falls back to bars for the links whose mesh is missing.
    traj = rprkin.joint_trajectory(chain, np.zeros(6), np.full(6, 0.3), frames=2)
    assert len(rprkin.render(chain, traj, tmp_path / "out", gif=False, plot=False)) == 2
    with pytest.raises(TypeError):
        rprkin.SerialChain.from_urdf_string(text, "tool0", package_paths={"a": 3})


def test_pose_targets_must_be_rigid_transforms() -> None:
    chain = rprkin.SerialChain.from_urdf(ROBOTS / "ur_description/urdf/ur5_robot.urdf", "tool0")
    good = chain.fk_pose(np.full(6, 0.4))
    assert np.abs(chain.fk_pose(chain.ik(good)) - good).max() < 1e-8
    mirrored = good.copy()
    mirrored[:3, 2] *= -1
    sheared = good.copy()
    sheared[0, 1] += 1e-6
    bottom = good.copy()
    bottom[3, 0] = 0.5
    nan = good.copy()
    nan[1, 1] = np.nan
    for bad, words in [
        (mirrored, "determinant"),
        (sheared, "orthonormality"),
        (bottom, "bottom row"),
        (nan, "not a finite number"),
    ]:
        with pytest.raises(rprkin.KinematicsError, match=words) as e:
            chain.ik(bad)
        assert isinstance(e.value, ValueError)
        assert not isinstance(e.value, rprkin.NotConvergedError)


def test_urdf_chains_pickle_with_their_mesh_packages(tmp_path: pathlib.Path) -> None:
    import pickle

    text = (ROBOTS / "ur_description/urdf/ur5_robot.urdf").read_text()
    chain = rprkin.SerialChain.from_urdf_string(
        text, "tool0", package_paths={"example-robot-data": ROBOTS.parent}
    )
    copy = pickle.loads(pickle.dumps(chain))
    assert copy.joint_names == chain.joint_names and not copy.warnings
    from_file = pickle.loads(
        pickle.dumps(rprkin.SerialChain.from_urdf(ROBOTS / "ur_description/urdf/ur5_robot.urdf", "tool0"))
    )
    assert not from_file.warnings
