"""The Python side of `asa bench teleop` (peer method in shared/design/benchmark-baselines.md).

Modes:
  client   one websocket operator for both servers: sends the messages of --messages in a
           loop at --hz (CONTROLLER_MOVE with a `probe` field stamped with time.monotonic_ns()
           just before the send, each followed by a HEAD_MOVE), for --seconds, while
           --viewers extra sockets (observers, in a child process) take the camera stream.
  viewers  those observers.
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


MASK = b"\x37\xfa\x21\x3d"


def masked_frame(payload):
    """A client websocket frame (FIN, binary, masked) around `payload`, and its header length."""
    n = len(payload)
    if n < 126:
        header = bytes([0x82, 0x80 | n])
    elif n < 1 << 16:
        header = bytes([0x82, 0x80 | 126]) + struct.pack(">H", n)
    else:
        header = bytes([0x82, 0x80 | 127]) + struct.pack(">Q", n)
    key = (MASK * (n // 4 + 1))[:n]
    masked = (int.from_bytes(payload, "big") ^ int.from_bytes(key, "big")).to_bytes(n, "big")
    return bytearray(header + MASK + masked), len(header) + 4


def client(a):
    """The operator: the handshake through `websockets`, then pre-built masked frames written
    straight to the socket, so the client's own cost between stamp and kernel is ~µs for
    both servers. The library's reader thread drains what the server sends."""
    import subprocess

    import msgpack
    from websockets.sync.client import connect

    sys.setswitchinterval(1e-4)  # the reader thread must not hold the sender off for 5 ms
    msgs = read_messages(a.messages)
    controllers, heads = [], []
    for m in msgs:
        off = probe_offset(m)
        buf, header = masked_frame(m)
        if off is None:
            heads.append(bytes(buf))
        else:
            controllers.append((buf, header + off, off))
    if not controllers:
        sys.exit("no CONTROLLER_MOVE with a probe in the messages file")
    sep = "&" if "?" in a.url else "?"
    viewers = None
    if a.viewers:
        viewers = subprocess.Popen(
            [sys.executable, __file__, "viewers", "--url", f"{a.url}{sep}role=observer",
             "--n", str(a.viewers), "--seconds", str(a.seconds + 1.0)],
            stdout=subprocess.PIPE,
        )
        time.sleep(1.0)  # the viewers connect first
    ws = connect(a.url, max_size=None, compression=None)
    ws.send(msgpack.packb({"etype": "INIT", "ts": time.time() * 1e3}))
    sock = ws.socket
    import socket

    # Nagle would hold each HEAD_MOVE (and the next CONTROLLER_MOVE behind it) for an ACK.
    sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    period = 1.0 / a.hz
    t0 = time.monotonic()
    n = 0
    while time.monotonic() - t0 < a.seconds:
        due = t0 + n * period
        delay = due - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        buf, at, off = controllers[n % len(controllers)]
        probe = time.monotonic_ns().to_bytes(8, "big")
        for i in range(8):
            buf[at + i] = probe[i] ^ MASK[(off + i) % 4]
        sock.sendall(buf)
        if heads:
            sock.sendall(heads[n % len(heads)])
        n += 1
    time.sleep(0.3)  # let the last commands go out before the server is asked
    frames = []
    if viewers is not None:
        out, _ = viewers.communicate(timeout=30)
        frames = json.loads(out.decode() or "{}").get("frames", [])
    sock.close()
    print(json.dumps({"sent": n, "viewer_frames": frames}))


async def viewers(a):
    """Clients that take the camera stream (observers), counting frames."""
    import websockets

    socks = [await websockets.connect(a.url, max_size=None) for _ in range(a.n)]
    frames = [0] * a.n

    async def drain(k):
        try:
            async for _ in socks[k]:
                frames[k] += 1
        except Exception:
            pass

    tasks = [asyncio.create_task(drain(k)) for k in range(a.n)]
    await asyncio.sleep(a.seconds)
    for t in tasks:
        t.cancel()
    print(json.dumps({"frames": frames}))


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
    w = sub.add_parser("viewers")
    w.add_argument("--url", required=True)
    w.add_argument("--n", type=int, default=3)
    w.add_argument("--seconds", type=float, default=30.0)
    v = sub.add_parser("vuer")
    v.add_argument("--port", type=int, required=True)
    v.add_argument("--seconds", type=float, required=True)
    v.add_argument("--out", required=True)
    d = sub.add_parser("decode")
    d.add_argument("--messages", required=True)
    d.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    if a.mode == "client":
        client(a)
    elif a.mode == "viewers":
        asyncio.run(viewers(a))
    elif a.mode == "vuer":
        vuer_server(a)
    else:
        decode(a)


if __name__ == "__main__":
    main()
