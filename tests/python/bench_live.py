"""Measures `rprkin serve` on localhost: latency from a command to the first streamed
message that shows it (a joint parameter set; a /tool_target), median and p99, and how
many clients subscribed at 30 Hz each still receive >= 95 % of the messages in order.
The parameter latency is measured twice more, on Linux: with the client's ACKs
delayed as usual, and with TCP_QUICKACK set on the client's socket every millisecond
(ACKs at once). The difference is the time the server's small sends wait on the
client's delayed ACK under Nagle's algorithm (the SDK's server leaves TCP_NODELAY off).

    python tests/python/bench_live.py [path/to/rprkin]   (default target/release/rprkin)
"""

import asyncio
import signal
import socket
import statistics
import sys
import time
from pathlib import Path

from foxglove_client import FoxgloveClient, joint_positions, start_server

ROOT = Path(__file__).resolve().parents[2]


def pct(xs, p):
    xs = sorted(xs)
    return xs[min(len(xs) - 1, round(p / 100 * (len(xs) - 1)))]


async def latencies(url, n=200):
    c = await FoxgloveClient.connect(url)
    await c.subscribe("/joint_states", "/tool_pose")
    await c.next_message("/joint_states")
    param, tool = [], []
    for i in range(n):
        v = 0.001 * (i + 1)
        sent = time.monotonic()
        await c.set_parameters({"joint.theta_a": v}, f"s{i}")
        _, _, got = await c.next_message("/joint_states", where=lambda m: joint_positions(m)["theta_a"] == v)
        param.append(got - sent)
    await c.advertise("/tool_target")
    for i in range(n // 4):
        c.drain("/tool_pose")
        before = (await c.next_message("/tool_pose"))[1].pose.position
        target = {"x": 1.2 + 0.001 * (i % 50), "y": 0.3, "z": 1.3}
        sent = time.monotonic()
        await c.publish("/tool_target", target)
        _, _, got = await c.next_message("/tool_pose", where=lambda m: m.pose.position != before)
        tool.append(got - sent)
        await c.next_message("/tool_pose", timeout=10, where=lambda m: abs(m.pose.position.x - target["x"]) < 1e-9)
    await c.close()
    return param, tool


async def parameter_latency(url, quickack, n=100):
    """Parameter set -> first /joint_states showing it, with the client's ACKs at once or not."""
    c = await FoxgloveClient.connect(url)
    sock = c.ws.transport.get_extra_info("socket")
    done = asyncio.Event()

    async def ack_at_once():
        while not done.is_set():
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_QUICKACK, 1)
            await asyncio.sleep(0.001)

    acker = asyncio.create_task(ack_at_once()) if quickack else None
    await c.subscribe("/joint_states")
    await c.next_message("/joint_states")
    out = []
    for i in range(n):
        v = 0.5 * quickack + 0.001 * (i + 1)
        sent = time.monotonic()
        await c.set_parameters({"joint.theta_a": v}, f"q{i}")
        _, _, got = await c.next_message(
            "/joint_states", where=lambda m: abs(joint_positions(m)["theta_a"] - v) < 1e-12
        )
        out.append(got - sent)
    done.set()
    if acker:
        await acker
    await c.close()
    return out


async def held(url, clients, seconds=5.0):
    cs = [await FoxgloveClient.connect(url) for _ in range(clients)]
    for c in cs:
        await c.subscribe("/joint_states")
    await asyncio.sleep(1.0)
    for c in cs:
        c.drain("/joint_states")
    await asyncio.sleep(seconds)
    counts = []
    for c in cs:
        msgs = c.drain("/joint_states")
        stamps = [m[0] for m in msgs]
        counts.append(len(msgs) if stamps == sorted(set(stamps)) else 0)
    for c in cs:
        await c.close()
    return min(counts) / (seconds * 30)


def main():
    binary = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "target/release/rprkin"
    proc, url = start_server(binary, "--arm", "rpr", "--duration", "0.2")
    try:
        param, tool = asyncio.run(latencies(url))
        ms = lambda xs: f"median {statistics.median(xs) * 1e3:.2f} ms, p99 {pct(xs, 99) * 1e3:.2f} ms"
        print(f"parameter set -> first /joint_states showing it ({len(param)}): {ms(param)}")
        print(f"/tool_target -> first /tool_pose of the move ({len(tool)}): {ms(tool)}")
        if hasattr(socket, "TCP_QUICKACK"):
            for quick in (False, True):
                xs = asyncio.run(parameter_latency(url, quick))
                how = "at once (TCP_QUICKACK)" if quick else "delayed (the default)"
                print(f"parameter set, the client's ACKs {how} ({len(xs)}): {ms(xs)}")
        for n in (20, 50, 100, 200):
            frac = asyncio.run(held(url, n))
            print(f"{n} clients at 30 Hz for 5 s: the worst received {frac * 100:.1f} % of the messages")
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.wait(10)


if __name__ == "__main__":
    main()
