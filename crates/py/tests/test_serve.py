"""rprkin.serve from Python: non-blocking, a handle with port, url and stop(), the same
server as `rprkin serve` (a raw Foxglove WebSocket client checks what it says)."""

import asyncio
import json

import pytest
import websockets

import rprkin


async def first_frames(url: str, n: int):
    async with websockets.connect(url, subprotocols=["foxglove.sdk.v1"]) as ws:
        frames = [json.loads(await asyncio.wait_for(ws.recv(), 10)) for _ in range(n)]
        await ws.send(json.dumps({"op": "getParameters", "parameterNames": [], "id": "p"}))
        while True:
            m = json.loads(await asyncio.wait_for(ws.recv(), 10))
            if m.get("op") == "parameterValues":
                return frames, {p["name"]: p["value"] for p in m["parameters"]}


def test_serve_returns_at_once_and_stop_ends_it(tmp_path):
    arm = rprkin.Arm4()
    traj = rprkin.joint_trajectory(arm, [0, 0, 0, 0], [1.0, 0.5, -0.5, 0], duration=0.5)
    rec = tmp_path / "live.mcap"
    with rprkin.serve(arm, traj, port=0, record=rec) as server:
        assert server.running and server.port > 0
        assert server.url == f"ws://127.0.0.1:{server.port}"
        frames, params = asyncio.run(first_frames(server.url, 2))
        assert frames[0]["op"] == "serverInfo" and frames[0]["name"] == "rprkin arm4"
        topics = {c["topic"] for c in frames[1]["channels"]}
        assert topics == {"/tf", "/scene", "/tool_pose", "/tool_path", "/joint_states"}
        assert set(params) == {f"joint.{j}" for j in arm.joint_names}
        assert not rec.exists()
    assert not server.running and rec.stat().st_size > 0
    assert server.stop() is None  # twice: nothing more to do
    with pytest.raises(ValueError, match="4 values, expected 3"):
        rprkin.serve(rprkin.Rpr(), traj, port=0)  # another arm's motion


def test_serve_holds_a_start_pose_and_refuses_bad_arguments():
    arm = rprkin.Rpr()
    server = rprkin.serve(arm, port=0, start=[0.25, 1.0, 0.0])
    try:
        _, params = asyncio.run(first_frames(server.url, 1))
        assert params == {"joint.theta_a": 0.25, "joint.s_a": 1.0, "joint.theta_b": 0.0}
        with pytest.raises(OSError, match=str(server.port)):
            rprkin.serve(arm, port=server.port)
    finally:
        server.stop()
    with pytest.raises(rprkin.JointLimitError, match="theta_b"):
        rprkin.serve(arm, port=0, start=[0.0, 1.0, 3.0])
    with pytest.raises(ValueError, match="fps"):
        rprkin.serve(arm, port=0, fps=0.0)
    with pytest.raises(ValueError, match="path"):
        rprkin.serve(arm, port=0, path="curvy")
