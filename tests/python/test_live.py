"""`rprkin serve` as Foxglove meets it: a WebSocket client (subprotocol foxglove.sdk.v1)
checks the advertised channels and schemas, decodes the stream with Foxglove's published
protobuf schemas, steers the arm through parameters and client-published JSON, sends bad
commands, records, and loads the server with many clients. Localhost only, bounded in time."""

import asyncio
import math
import signal
import subprocess
import time

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from foxglove_client import PUBLISHED, FoxgloveClient, joint_positions, start_server
from test_mcap import rpr_formula, world_poses

TOL = 1e-9  # metres: the streamed tool point against the target and the closed form
LATENCY = 0.2  # seconds: a parameter set to the first streamed pose that shows it


def stop(proc: subprocess.Popen, sig=signal.SIGTERM) -> str:
    proc.send_signal(sig)
    rc = proc.wait(10)
    err = proc.stderr.read()
    assert rc == 0, err
    return err


def cli_message(rprkin_bin, *args) -> str:
    """The command line's message for the same mistake (its `rprkin: ` prefix removed)."""
    proc = subprocess.run([str(rprkin_bin), *args], capture_output=True, text=True, check=False)
    assert proc.returncode == 2, proc.stderr
    return proc.stderr.strip().removeprefix("rprkin: ")


def position(p):
    return np.array([p.x, p.y, p.z])


def test_channels_schemas_and_the_stream_match_the_kinematics(rprkin_bin):
    proc, url = start_server(rprkin_bin, "--arm", "rpr")

    async def run():
        c = await FoxgloveClient.connect(url)
        assert {"clientPublish", "parameters"} <= set(c.info["capabilities"])
        assert c.info["supportedEncodings"] == ["json"]
        for topic, cls in PUBLISHED.items():
            ch = c.channels[topic]
            assert ch["encoding"] == "protobuf" and ch["schemaEncoding"] == "protobuf"
            assert ch["schemaName"] == cls.DESCRIPTOR.full_name
        await c.subscribe(*PUBLISHED)
        _, scene, _ = await c.next_message("/scene")
        assert [e.id for e in scene.entities] == [t.child_frame_id for t in (await c.next_message("/tf"))[1].transforms]
        _, js, _ = await c.next_message("/joint_states")
        q = joint_positions(js)
        assert q == {"theta_a": 0.0, "s_a": 0.0, "theta_b": 0.0}  # the home pose
        # Twenty samples: /tf composes to /tool_pose and to the closed form.
        for _ in range(20):
            _, tf, _ = await c.next_message("/tf")
            _, tool, _ = await c.next_message("/tool_pose")
            tip = world_poses(tf)[tf.transforms[-1].child_frame_id][0]
            assert np.linalg.norm(tip - position(tool.pose.position)) < TOL
            assert np.linalg.norm(tip - rpr_formula(0.0, 0.0, 0.0)) < TOL
        stamps = [m[0] for m in c.drain("/joint_states")]
        assert stamps == sorted(stamps)
        await c.close()

    asyncio.run(run())
    stop(proc)


def test_parameters_move_the_arm_and_bad_commands_are_refused_while_it_streams(rprkin_bin):
    proc, url = start_server(rprkin_bin, "--arm", "rpr", "--duration", "0.5")

    async def run():
        c = await FoxgloveClient.connect(url)
        await c.subscribe("/joint_states", "/tool_pose")
        await c.next_message("/joint_states")
        assert await c.get_parameters() == {"joint.theta_a": 0.0, "joint.s_a": 0.0, "joint.theta_b": 0.0}

        # A parameter moves the arm there: streamed within 200 ms, read back.
        sent = time.monotonic()
        await c.set_parameters({"joint.theta_a": 0.5, "joint.s_a": 1.0})
        _, js, received = await c.next_message(
            "/joint_states", where=lambda m: joint_positions(m) == {"theta_a": 0.5, "s_a": 1.0, "theta_b": 0.0}
        )
        assert received - sent < LATENCY
        assert await c.get_parameters(["joint.theta_a"], "one") == {"joint.theta_a": 0.5}

        # A tool target: IK from the current pose, the tool point arrives exactly.
        await c.advertise("/tool_target", "/joint_target")
        target = np.array([1.0, 0.5, 1.2])
        await c.publish("/tool_target", dict(zip("xyz", target.tolist())))
        _, tool, _ = await c.next_message(
            "/tool_pose", timeout=5, where=lambda m: np.linalg.norm(position(m.pose.position) - target) < TOL
        )
        await asyncio.sleep(0.1)
        c.drain("/joint_states")
        _, js, _ = await c.next_message("/joint_states")
        q = joint_positions(js)
        assert np.linalg.norm(rpr_formula(q["theta_a"], q["s_a"], q["theta_b"]) - target) < TOL

        # A joint target moves in joint space.
        await c.publish("/joint_target", {"joints": [-0.25, 2.0, 0.5]})
        await c.next_message(
            "/joint_states", timeout=5, where=lambda m: joint_positions(m) == {"theta_a": -0.25, "s_a": 2.0, "theta_b": 0.5}
        )
        held = await c.get_parameters()

        # Bad commands: a warning each, with the command line's message; the arm stays; the stream goes on.
        bad = [
            (c.set_parameters({"joint.theta_b": math.radians(400)}, "bad"),
             cli_message(rprkin_bin, "validate", "--arm", "rpr", "--joints", f"{math.degrees(-0.25)},2,400")),
            (c.set_parameters({"joint.elbow": 0.1}, "unknown"), 'unknown parameter "joint.elbow"'),
            (c.publish("/tool_target", b"{not json"), "/tool_target: malformed JSON"),
            (c.publish("/tool_target", {"x": 9.0, "y": 0.0, "z": 1.0}),
             cli_message(rprkin_bin, "ik", "--arm", "rpr", "--point", "9,0,1")),
            (c.publish("/tool_target", {"x": 1.0, "y": 0.5}), '"z" is missing'),
            (c.publish("/joint_target", {"joints": [0.0, 1.0]}), "has 2 values, expected 3"),
            (c.publish("/joint_target", {"joints": [0.0, 3.0, 0.0]}), 'joint "s_a" (index 1) = 3.000 m outside'),
        ]
        for send, expected in bad:
            await send
            status = await c.next_status()
            assert status["level"] == 1, status
            assert expected in status["message"], (expected, status)
        c.drain("/joint_states")
        for _ in range(3):
            _, js, _ = await c.next_message("/joint_states")
            assert joint_positions(js) == {k.removeprefix("joint."): v for k, v in held.items()}
        assert await c.get_parameters() == held
        await c.close()

    asyncio.run(run())
    err = stop(proc, signal.SIGINT)
    assert "refused" in err and "panicked" not in err


def test_a_looping_motion_plays_at_real_time_and_the_recording_holds_what_was_sent(rprkin_bin, tmp_path):
    rec = tmp_path / "live.mcap"
    proc, url = start_server(
        rprkin_bin, "--arm", "arm4", "--from-joints", "0,0,0,0", "--to-joints", "90,30,-30,0",
        "--duration", "1", "--record", str(rec),
    )

    async def run():
        c = await FoxgloveClient.connect(url)
        await c.subscribe("/joint_states", "/tool_path")
        _, path, _ = await c.next_message("/tool_path")
        assert len(path.poses) == 31  # 1 s at 30 frames/s, both ends
        await asyncio.sleep(2.5)
        msgs = c.drain("/joint_states")
        await c.close()
        return msgs

    msgs = asyncio.run(run())
    assert not rec.exists()  # committed when the server stops
    stop(proc)
    # Real time at 30 Hz; the loop passes the start again.
    span = (msgs[-1][0] - msgs[0][0]) / 1e9
    assert abs(len(msgs) - (span * 30 + 1)) <= 0.05 * len(msgs) + 2
    t1 = [joint_positions(m)["t1"] for _, m, _ in msgs]
    assert max(t1) > 1.4 and min(t1) < 0.1 and any(b < a for a, b in zip(t1, t1[1:]))
    with open(rec, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()], validate_crcs=True)
        topics = [ch.topic for _, ch, _, _ in reader.iter_decoded_messages()]
        f.seek(0)
        (meta,) = list(reader.iter_metadata())
    assert set(topics) == set(PUBLISHED) and topics.count("/joint_states") >= 60
    assert meta.metadata["arm"] == "arm4" and meta.metadata["mode"].startswith("live")


def test_many_clients_get_the_stream_in_order_and_a_stalled_one_slows_none(rprkin_bin):
    """20 clients subscribed for 10 s at 30 Hz each receive >= 95 % of the messages in
    order, while one more client subscribes and never reads; the server's memory stays flat."""
    proc, url = start_server(rprkin_bin, "--arm", "rpr")
    clients, seconds = 20, 10.0

    def rss_kib():
        for line in open(f"/proc/{proc.pid}/status"):
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
        return 0

    async def run():
        stalled = await FoxgloveClient.connect(url)
        await stalled.subscribe(*PUBLISHED)
        stalled._reader.cancel()  # it stops reading: its socket and queue fill
        cs = [await FoxgloveClient.connect(url) for _ in range(clients)]
        for c in cs:
            await c.subscribe("/joint_states")
        await asyncio.sleep(1.0)
        rss0 = rss_kib()
        for c in cs:
            c.drain("/joint_states")
        await asyncio.sleep(seconds)
        rss1 = rss_kib()
        got = [c.drain("/joint_states") for c in cs]
        for c in cs:
            await c.close()
        await stalled.ws.close()
        return got, rss0, rss1

    got, rss0, rss1 = asyncio.run(run())
    stop(proc)
    for msgs in got:
        stamps = [m[0] for m in msgs]
        assert stamps == sorted(set(stamps))  # in order, no repeats
        assert len(msgs) >= 0.95 * seconds * 30, len(msgs)
    assert rss1 - rss0 < 8 * 1024, (rss0, rss1)  # KiB: flat, not growing with the messages sent


def test_bad_server_arguments_are_errors_before_listening(rprkin_bin):
    for args, expected in [
        (["--arm", "rpr", "--from-joints", "0,0,400", "--to-joints", "0,0,0"], 'joint "theta_b" (index 2) = 400.000°'),
        (["--arm", "rpr", "--fps", "0"], "fps"),
        (["--arm", "rpr", "--from-pitch", "10"], "--from-point"),
    ]:
        proc = subprocess.run([str(rprkin_bin), "serve", "--port", "0", *args], capture_output=True, text=True, timeout=30)
        assert proc.returncode == 2 and expected in proc.stderr, (args, proc.stderr)
        assert "listening" not in proc.stdout
    busy, url = start_server(rprkin_bin, "--arm", "rpr")
    port = url.rsplit(":", 1)[1]
    proc = subprocess.run([str(rprkin_bin), "serve", "--port", port], capture_output=True, text=True, timeout=30)
    assert proc.returncode == 1 and port in proc.stderr, proc.stderr
    stop(busy)


def test_the_readme_serve_commands_run_and_the_layout_names_what_the_server_has(rprkin_bin, tmp_path):
    import json
    import shlex

    from conftest import ROOT

    readme = (ROOT / "README.md").read_text()
    block = next(b for b in readme.split("```sh")[1:] if "rprkin serve" in b.split("```")[0]).split("```")[0]
    commands = [shlex.split(l)[1:] for l in block.splitlines() if l.startswith("rprkin serve")]
    assert len(commands) >= 2
    for args in commands:
        args = args[1:]  # "serve" is added by start_server
        if "--record" in args:
            i = args.index("--record") + 1
            args[i] = str(tmp_path / args[i])
            (tmp_path / args[i]).parent.mkdir(parents=True, exist_ok=True)
        proc, url = start_server(rprkin_bin, *args)

        async def check():
            c = await FoxgloveClient.connect(url)
            await c.subscribe("/joint_states")
            await c.next_message("/joint_states")
            await c.close()

        asyncio.run(check())
        stop(proc)
        if "--record" in args:
            assert (tmp_path / args[args.index("--record") + 1]).stat().st_size > 0

    layout = json.loads((ROOT / "docs/foxglove-live-layout.json").read_text())
    kinds = {k.split("!")[0] for k in layout["configById"]}
    assert {"3D", "Parameters", "Publish", "Plot"} <= kinds
    published = {c["topicName"] for k, c in layout["configById"].items() if k.startswith("Publish!")}
    assert published == {"/tool_target", "/joint_target"}
    topics = set(layout["configById"]["3D!rprkin-live"]["topics"])
    assert topics <= set(PUBLISHED)
    # Every panel in the tree is configured, and every configured panel is in the tree.
    def leaves(node):
        return [node] if isinstance(node, str) else leaves(node["first"]) + leaves(node["second"])

    assert sorted(leaves(layout["layout"])) == sorted(layout["configById"])


# What Foxglove Studio does with the layout's panels, from its source (foxglove/studio,
# MPL-2.0, the last public version; not run here): the Publish panel registers a
# publisher only when its config names a datatype (hooks/usePublisher: `topic &&
# schemaName`), advertises it with the first of the server's supportedEncodings it
# knows (FoxgloveWebSocketPlayer: json, ros1, cdr), refuses a message that is not a
# JSON object, and sends JSON.stringify of the parsed text.
STUDIO_PUBLICATION_ENCODINGS = ["json", "ros1", "cdr"]


def test_the_layouts_panels_work_as_foxglove_studio_drives_them(rprkin_bin):
    import json

    from conftest import ROOT

    layout = json.loads((ROOT / "docs/foxglove-live-layout.json").read_text())
    panels = layout["configById"]
    publish = {c["topicName"]: c for k, c in panels.items() if k.startswith("Publish!")}
    proc, url = start_server(rprkin_bin, "--arm", "rpr")

    async def run():
        c = await FoxgloveClient.connect(url)
        encoding = next(e for e in c.info["supportedEncodings"] if e in STUDIO_PUBLICATION_ENCODINGS)
        for topic, config in publish.items():
            assert config["datatype"], f"{topic}: Studio advertises nothing without a datatype"
            assert isinstance(json.loads(config["value"]), dict), f"{topic}: Studio sends only objects"
        await c.advertise(*publish, schema_names={t: p["datatype"] for t, p in publish.items()}, encoding=encoding)
        await c.subscribe("/tool_pose", "/joint_states")
        await c.next_message("/joint_states")

        # The tool panel's message: the tool point arrives there.
        msg = json.loads(publish["/tool_target"]["value"])
        await c.publish("/tool_target", json.dumps(msg).encode())
        target = np.array([msg["x"], msg["y"], msg["z"]])
        await c.next_message(
            "/tool_pose", timeout=5, where=lambda m: np.linalg.norm(position(m.pose.position) - target) < TOL
        )
        # The joints panel's message: the joints arrive there.
        msg = json.loads(publish["/joint_target"]["value"])
        await c.publish("/joint_target", json.dumps(msg).encode())
        _, js, _ = await c.next_message(
            "/joint_states", timeout=5, where=lambda m: list(joint_positions(m).values()) == msg["joints"]
        )
        assert c.statuses.empty(), c.statuses.get_nowait()

        # The plot's message paths name fields of /joint_states' schema, one series per joint index.
        fields = {f.name: f for f in PUBLISHED["/joint_states"].DESCRIPTOR.fields}
        series = [p["value"] for p in panels["Plot!rprkin-live"]["paths"]]
        for k, path in enumerate(series):
            assert path == f"/joint_states.joints[{k}].position", path
        assert "position" in {f.name for f in fields["joints"].message_type.fields}
        assert all(len(js.joints) > k for k in range(3))
        await c.close()

    try:
        asyncio.run(run())
    finally:
        stop(proc)
