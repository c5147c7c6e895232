"""The Python side of `asa bench teleop` (peer method in shared/design/benchmark-baselines.md).

Modes:
  client   one websocket operator for both servers: sends the messages of --messages in a
           loop at --hz (CONTROLLER_MOVE with a `probe` field stamped with time.monotonic_ns()
           just before the send, each followed by a HEAD_MOVE), for --seconds, while
           --viewers extra sockets (observers) take the camera stream.
  vuer     the peer server: a PyPI `vuer` 0.1.6 app whose CONTROLLER_MOVE handler turns both
           matrices into numpy arrays and records monotonic_ns() - probe (send -> handler).
           Writes the samples to --out and exits when <out>.stop appears (or after --seconds).
  decode   in-process decode of the same messages: msgpack.unpackb +
           vuer.events.ClientEvent._deserialize + the handler's numpy conversion.

Messages file: u32 little-endian length + msgpack bytes, repeated (written by the Rust side).
Every CONTROLLER_MOVE there carries `probe` as a msgpack uint64 (0xcf + 8 bytes), patched in
place at send time, so stamping costs no re-encoding.
"""

import argparse
import asyncio
import json
import os
import struct
import sys
import time


def read_messages(path):
    data = open(path, "rb").read()
    out, i = [], 0
    while i + 4 <= len(data):
        (n,) = struct.unpack_from("<I", data, i)
        out.append(data[i + 4 : i + 4 + n])
        i += 4 + n
    if not out:
        sys.exit(f"no messages in {path}")
    return out


PROBE_KEY = b"\xa5probe\xcf"  # fixstr "probe" then uint64 marker


def probe_offset(msg):
    at = msg.find(PROBE_KEY)
    return at + len(PROBE_KEY) if at >= 0 else None


def percentiles(samples_us):
    s = sorted(samples_us)
    if not s:
        return None, None
    pick = lambda q: s[round((len(s) - 1) * q)]
    return pick(0.5), pick(0.99)


async def client(a):
    import websockets

    msgs = read_messages(a.messages)
    controllers = [(bytearray(m), probe_offset(m)) for m in msgs if probe_offset(m) is not None]
    heads = [m for m in msgs if probe_offset(m) is None]
    if not controllers:
        sys.exit("no CONTROLLER_MOVE with a probe in the messages file")
    sep = "&" if "?" in a.url else "?"
    viewers = [await websockets.connect(f"{a.url}{sep}role=observer", max_size=None) for _ in range(a.viewers)]
    frames = [0] * len(viewers)

    async def drain(ws, k=None):
        try:
            async for _ in ws:
                if k is not None:
                    frames[k] += 1
        except Exception:
            pass

    tasks = [asyncio.create_task(drain(v, k)) for k, v in enumerate(viewers)]
    async with websockets.connect(a.url, max_size=None) as ws:
        tasks.append(asyncio.create_task(drain(ws)))
        import msgpack

        await ws.send(msgpack.packb({"etype": "INIT", "ts": time.time() * 1e3}))
        period = 1.0 / a.hz
        t0 = time.monotonic()
        n = 0
        while time.monotonic() - t0 < a.seconds:
            due = t0 + n * period
            delay = due - time.monotonic()
            if delay > 0:
                await asyncio.sleep(delay)
            buf, off = controllers[n % len(controllers)]
            struct.pack_into(">Q", buf, off, time.monotonic_ns())
            await ws.send(bytes(buf))
            if heads:
                await ws.send(heads[n % len(heads)])
            n += 1
        await asyncio.sleep(0.3)  # let the last commands go out before the server is asked
    for v in viewers:
        await v.close()
    for t in tasks:
        t.cancel()
    print(json.dumps({"sent": n, "viewer_frames": frames}))


def vuer_server(a):
    import numpy as np
    from vuer import Vuer, VuerSession
    from vuer.schemas import MotionControllers

    samples = []
    app = Vuer(host="127.0.0.1", port=a.port, free_port=True)

    @app.add_handler("CONTROLLER_MOVE")
    async def on_controllers(event, session):
        v = event.value
        right = np.array(v["right"], dtype=np.float64).reshape(4, 4, order="F")
        left = np.array(v["left"], dtype=np.float64).reshape(4, 4, order="F")
        probe = getattr(event, "probe", None)
        if probe is not None and right.shape == left.shape:
            samples.append(time.monotonic_ns() - probe)

    def finish():
        with open(a.out, "w") as f:
            json.dump({"samples_ns": samples}, f)
        os._exit(0)

    import threading

    stop_file = os.path.splitext(a.out)[0] + ".stop"

    def watch():
        deadline = time.monotonic() + a.seconds
        while time.monotonic() < deadline and not os.path.exists(stop_file):
            time.sleep(0.05)
        finish()

    threading.Thread(target=watch, daemon=True).start()

    # start=True runs the server right here, at decoration time.
    @app.spawn(start=True)
    async def main(session: VuerSession):
        session.upsert @ MotionControllers(key="motionControllers", stream=True, left=True, right=True)
        while True:  # a spawn function that returns closes the socket (benchmark-baselines.md)
            await asyncio.sleep(1)


def decode(a):
    import msgpack
    import numpy as np
    from vuer.events import ClientEvent

    msgs = [m for m in read_messages(a.messages) if probe_offset(m) is not None]
    times = []
    for rep in range(a.repeat):
        for m in msgs:
            t = time.perf_counter_ns()
            ev = ClientEvent._deserialize(**msgpack.unpackb(m, raw=False))
            v = ev.value
            np.array(v["right"], dtype=np.float64).reshape(4, 4, order="F")
            np.array(v["left"], dtype=np.float64).reshape(4, 4, order="F")
            dt = time.perf_counter_ns() - t
            if rep > 0:  # the first pass warms caches and imports
                times.append(dt / 1e3)
    p50, p99 = percentiles(times)
    print(json.dumps({"decode_p50_us": p50, "decode_p99_us": p99, "n": len(times)}))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="mode", required=True)
    c = sub.add_parser("client")
    c.add_argument("--url", required=True)
    c.add_argument("--messages", required=True)
    c.add_argument("--seconds", type=float, default=30.0)
    c.add_argument("--hz", type=float, default=90.0)
    c.add_argument("--viewers", type=int, default=0)
    v = sub.add_parser("vuer")
    v.add_argument("--port", type=int, required=True)
    v.add_argument("--seconds", type=float, required=True)
    v.add_argument("--out", required=True)
    d = sub.add_parser("decode")
    d.add_argument("--messages", required=True)
    d.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    if a.mode == "client":
        asyncio.run(client(a))
    elif a.mode == "vuer":
        vuer_server(a)
    else:
        decode(a)


if __name__ == "__main__":
    main()
