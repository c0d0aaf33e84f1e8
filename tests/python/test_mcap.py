"""Reads rprkin's MCAP recordings back with the Python mcap reader, decodes every
message with Foxglove's published protobuf schemas, and checks topics, counts,
timestamps and that the transforms reproduce the kinematics."""

import math
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from conftest import ROOT, record
from foxglove_client import PUBLISHED

TOL = 1e-9  # metres: composed transforms against the tool pose and the closed form


def quat_mul(a, b):
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    )


def rotate(q, v):
    x, y, z, w = q
    u = np.array([x, y, z])
    v = np.asarray(v, dtype=float)
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def read_all(path: Path):
    messages = []
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()], validate_crcs=True)
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            # The published schema classes parse the same bytes to the same message.
            published = PUBLISHED[channel.topic].FromString(message.data)
            assert published.SerializeToString() == decoded.SerializeToString()
            assert schema.encoding == "protobuf" and channel.message_encoding == "protobuf"
            messages.append((channel.topic, message.log_time, published))
        f.seek(0)
        attachments = list(reader.iter_attachments())
        metadata = list(reader.iter_metadata())
    return messages, attachments, metadata


def world_poses(tf):
    """Each child frame's pose in `world`, composing the parent chain."""
    poses = {"world": (np.zeros(3), (0.0, 0.0, 0.0, 1.0))}
    for t in tf.transforms:
        p, q = poses[t.parent_frame_id]
        tr = (t.translation.x, t.translation.y, t.translation.z)
        r = (t.rotation.x, t.rotation.y, t.rotation.z, t.rotation.w)
        poses[t.child_frame_id] = (p + rotate(q, tr), quat_mul(q, r))
    return poses


def rpr_formula(ta, sa, tb, l1=1.5, l2=0.5):
    reach = sa + l2 * math.cos(tb)
    return np.array([math.cos(ta) * reach, math.sin(ta) * reach, l1 - l2 * math.sin(tb)])


@pytest.mark.parametrize(
    "name,args,frames",
    [
        ("rpr", ["--frames", "20"], 20),
        ("arm4", ["--arm", "arm4", "--frames", "12", "--path", "cartesian"], 12),
        (
            "iiwa14",
            [
                "--urdf",
                str(ROOT / "crates/kin/tests/data/iiwa14.urdf"),
                "--from-joints",
                "0,10,0,-30,0,20,0",
                "--to-joints",
                "40,40,10,-70,5,60,-20",
                "--frames",
                "9",
            ],
            9,
        ),
    ],
)
def test_recording_decodes_and_reproduces_the_kinematics(rprkin_bin, tmp_path, name, args, frames):
    path = record(rprkin_bin, tmp_path, *args)
    assert path.name == f"{name}.mcap"
    messages, attachments, metadata = read_all(path)

    by_topic = {}
    for topic, log_time, msg in messages:
        by_topic.setdefault(topic, []).append((log_time, msg))
    assert set(by_topic) == set(PUBLISHED)
    assert {t: len(v) for t, v in by_topic.items()} == {
        "/tf": frames,
        "/tool_pose": frames,
        "/joint_states": frames,
        "/scene": 1,
        "/tool_path": 1,
    }
    for topic, items in by_topic.items():
        times = [t for t, _ in items]
        assert times == sorted(times), topic
        if len(times) > 1:
            assert len(set(times)) == len(times), f"{topic} repeats a timestamp"

    scene = by_topic["/scene"][0][1]
    assert all(e.frame_locked for e in scene.entities)
    # Boxes of the built-in arms; for the iiwa test URDF (no visuals) a bar a link, as the pictures draw it.
    assert sum(len(e.cubes) for e in scene.entities) >= (7 if name == "iiwa14" else 3)
    path_msg = by_topic["/tool_path"][0][1]
    assert len(path_msg.poses) == frames

    for (t_tf, tf), (t_pose, tool), (t_js, js) in zip(by_topic["/tf"], by_topic["/tool_pose"], by_topic["/joint_states"]):
        assert t_tf == t_pose == t_js
        assert tf.transforms[0].parent_frame_id == "world"
        poses = world_poses(tf)
        last = tf.transforms[-1].child_frame_id
        p, q = poses[last]
        want = np.array([tool.pose.position.x, tool.pose.position.y, tool.pose.position.z])
        assert np.linalg.norm(p - want) < TOL
        o = tool.pose.orientation
        dot = abs(sum(a * b for a, b in zip(q, (o.x, o.y, o.z, o.w))))
        assert dot > 1 - 1e-12
        if name == "rpr":
            ta, sa, tb = (j.position for j in js.joints)
            assert [j.name for j in js.joints] == ["theta_a", "s_a", "theta_b"]
            assert np.linalg.norm(p - rpr_formula(ta, sa, tb)) < TOL

    (att,) = attachments
    assert att.name == f"{name}.urdf" and b"<robot" in att.data
    (meta,) = metadata
    assert meta.name == "rprkin" and meta.metadata["samples"] == str(frames)
    if name == "rpr":
        assert meta.metadata["l1_m"] == "1.5"


def test_the_scene_carries_meshes_cylinders_spheres_and_boxes(rprkin_bin, tmp_path):
    """The mesh arm's /scene: meshes as indexed triangle lists in metres, cylinders
    and spheres as themselves, boxes as cubes, each on its link's frame."""
    urdf = ROOT / "assets/mesh_arm/urdf/mesh_arm.urdf"
    path = record(
        rprkin_bin, tmp_path, "--urdf", str(urdf),
        "--from-joints", "0,20,30,0", "--to-joints", "90,60,-60,40", "--frames", "3",
    )
    messages, _, _ = read_all(path)
    (scene,) = [m for t, _, m in messages if t == "/scene"]
    by_link = {e.frame_id: e for e in scene.entities}
    assert len(by_link["base_link"].cylinders) == 1
    assert len(by_link["tool"].cubes) == 1
    assert len(by_link["forearm"].spheres) == 1
    for link in ("shoulder", "upper_arm", "forearm"):
        (tris,) = by_link[link].triangles
        assert len(tris.indices) % 3 == 0 and len(tris.indices) >= 3 * 24
        assert max(tris.indices) < len(tris.points)
        xs = [p.x for p in tris.points] + [p.z for p in tris.points]
        assert 0.2 < max(xs) < 0.6  # metres, as the mesh files have them
    # Colours come from the URDF materials.
    assert abs(by_link["upper_arm"].triangles[0].color.b - 0.80) < 1e-6


def test_a_gcode_recording_draws_the_programmed_path(rprkin_bin, tmp_path):
    """`animate --gcode` puts the program's path on /scene as a line in the world
    frame (entity `program_path`): the 40 mm square's corners from the program's
    zero at the RPR arm's demo start point (1.5, 0, 1.5) m, its G1 feed corners
    included even where no frame falls on them."""
    path = record(
        rprkin_bin, tmp_path, "--arm", "rpr", "--gcode", str(ROOT / "examples/gcode/square.nc"),
        "--max-velocity", "20,0.05,20", "--max-acceleration", "40,0.2,40",
    )
    messages, _, _ = read_all(path)
    (scene,) = [m for t, _, m in messages if t == "/scene"]
    (program,) = [e for e in scene.entities if e.id == "program_path"]
    assert program.frame_id == "world"
    (line,) = program.lines
    pts = np.array([[p.x, p.y, p.z] for p in line.points])
    pts = pts[np.r_[True, np.abs(np.diff(pts, axis=0)).max(axis=1) > 0]]  # `G0 X0 Y0` moves nowhere
    corners = np.array([[0, 0, 0], [0.04, 0, 0], [0.04, 0.04, 0], [0, 0.04, 0], [0, 0, 0]]) + [1.5, 0, 1.5]
    np.testing.assert_allclose(pts, corners, atol=1e-12)
    # The arm follows it: every /tool_pose within the 0.1 mm tolerance of the square.
    for t, _, m in messages:
        if t == "/tool_pose":
            p = np.array([m.pose.position.x, m.pose.position.y, m.pose.position.z]) - [1.5, 0, 1.5]
            edge = min(abs(p[0]), abs(p[0] - 0.04), abs(p[1]), abs(p[1] - 0.04))
            assert edge <= 1e-4 + 1e-9 and abs(p[2]) < 1e-9
