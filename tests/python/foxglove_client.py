"""A small Foxglove WebSocket client (subprotocol foxglove.sdk.v1) for the tests and
the live benchmark: what Foxglove does when it connects to `rprkin serve`, written
from the protocol's specification (JSON text frames for control, binary frames for data)."""

import asyncio
import json
import struct
import subprocess
import time
from pathlib import Path

import websockets
from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
from foxglove_schemas_protobuf.JointStates_pb2 import JointStates
from foxglove_schemas_protobuf.PoseInFrame_pb2 import PoseInFrame
from foxglove_schemas_protobuf.PosesInFrame_pb2 import PosesInFrame
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate

SUBPROTOCOL = "foxglove.sdk.v1"
PUBLISHED = {
    "/tf": FrameTransforms,
    "/scene": SceneUpdate,
    "/tool_pose": PoseInFrame,
    "/tool_path": PosesInFrame,
    "/joint_states": JointStates,
}
MESSAGE_DATA = 0x01  # server binary opcode
CLIENT_MESSAGE_DATA = 0x01  # client binary opcode


def start_server(rprkin_bin: Path, *args: str, env=None) -> tuple[subprocess.Popen, str]:
    """Starts `rprkin serve --port 0 ARGS` and returns the process and its ws:// URL
    (read from its first line on standard output)."""
    proc = subprocess.Popen(
        [str(rprkin_bin), "serve", "--port", "0", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    line = proc.stdout.readline()
    if not line.startswith("listening on ws://"):
        proc.kill()
        raise AssertionError(f"no listening line: {line!r} {proc.stderr.read()}")
    return proc, line.split()[-1]


class FoxgloveClient:
    """One connection: the server's info, advertised channels, decoded messages and statuses."""

    def __init__(self, ws):
        self.ws = ws
        self.info = None
        self.channels = {}  # topic -> advertised channel
        self.by_sub = {}  # subscription id -> topic
        # topic -> queue of (log_time_ns, decoded message, monotonic time received)
        self.messages = {t: asyncio.Queue() for t in PUBLISHED}
        self.statuses = asyncio.Queue()
        self.parameters = asyncio.Queue()
        self.advertised = asyncio.Event()
        self._next_sub = 1
        self._reader = None

    @classmethod
    async def connect(cls, url: str, read: bool = True) -> "FoxgloveClient":
        ws = await websockets.connect(url, subprotocols=[SUBPROTOCOL], max_size=None)
        c = cls(ws)
        if read:
            c._reader = asyncio.create_task(c._read())
            await asyncio.wait_for(c.advertised.wait(), 10)
        return c

    async def _read(self):
        try:
            async for frame in self.ws:
                if isinstance(frame, bytes):
                    if frame[0] == MESSAGE_DATA:
                        sub, log_time = struct.unpack_from("<IQ", frame, 1)
                        topic = self.by_sub.get(sub)
                        if topic is not None:
                            msg = PUBLISHED[topic].FromString(frame[13:])
                            self.messages[topic].put_nowait((log_time, msg, time.monotonic()))
                    continue
                m = json.loads(frame)
                op = m.get("op")
                if op == "serverInfo":
                    self.info = m
                elif op == "advertise":
                    for ch in m["channels"]:
                        self.channels[ch["topic"]] = ch
                    if all(t in self.channels for t in PUBLISHED):
                        self.advertised.set()
                elif op == "status":
                    self.statuses.put_nowait(m)
                elif op == "parameterValues":
                    self.parameters.put_nowait(m)
        except websockets.ConnectionClosed:
            pass

    async def subscribe(self, *topics: str):
        subs = []
        for t in topics:
            sid = self._next_sub
            self._next_sub += 1
            self.by_sub[sid] = t
            subs.append({"id": sid, "channelId": self.channels[t]["id"]})
        await self.ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))

    async def advertise(self, *topics: str, schema_names: dict | None = None, encoding: str = "json"):
        """Advertises client channels on `topics` (schema name: `schema_names[topic]`, or the topic)."""
        names = schema_names or {}
        chans = [
            {"id": i + 1, "topic": t, "encoding": encoding, "schemaName": names.get(t, t.strip("/"))}
            for i, t in enumerate(topics)
        ]
        self.client_channels = {t: i + 1 for i, t in enumerate(topics)}
        await self.ws.send(json.dumps({"op": "advertise", "channels": chans}))

    async def publish(self, topic: str, payload):
        data = payload if isinstance(payload, bytes) else json.dumps(payload).encode()
        header = struct.pack("<BI", CLIENT_MESSAGE_DATA, self.client_channels[topic])
        await self.ws.send(header + data)

    async def set_parameters(self, values: dict, request_id: str = "set"):
        params = [{"name": k, "value": v, "type": "float64"} for k, v in values.items()]
        await self.ws.send(json.dumps({"op": "setParameters", "parameters": params, "id": request_id}))

    async def get_parameters(self, names=(), request_id: str = "get") -> dict:
        await self.ws.send(json.dumps({"op": "getParameters", "parameterNames": list(names), "id": request_id}))
        while True:
            m = await asyncio.wait_for(self.parameters.get(), 5)
            if m.get("id") == request_id:
                return {p["name"]: p["value"] for p in m["parameters"]}

    async def next_message(self, topic: str, timeout: float = 5.0, where=lambda m: True):
        """The next message on `topic` that `where` accepts: (log_time_ns, message, received)."""
        deadline = time.monotonic() + timeout
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError(f"no {topic} message within {timeout} s")
            log_time, msg, received = await asyncio.wait_for(self.messages[topic].get(), left)
            if where(msg):
                return log_time, msg, received

    async def next_status(self, timeout: float = 5.0) -> dict:
        return await asyncio.wait_for(self.statuses.get(), timeout)

    def drain(self, topic: str) -> list:
        """Every message on `topic` received so far and not yet taken."""
        out = []
        while not self.messages[topic].empty():
            out.append(self.messages[topic].get_nowait())
        return out

    async def close(self):
        await self.ws.close()
        if self._reader:
            await self._reader


def joint_positions(js: JointStates) -> dict:
    return {j.name: j.position for j in js.joints}
