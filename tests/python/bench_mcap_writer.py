"""Python peer of `asa bench record`: the reference `mcap` (PyPI) Writer writing the same
messages as the Rust side (same sizes, count, chunk size and compression), into the same
directory, timed over the same span (first message -> file closed). Prints one JSON object:
{"mb_s", "seconds", "bytes", "messages", "file_bytes"}. The output file is removed.

Payloads are distinct slices of a random pool (with the message number stamped in), so no
compressor can profit from repeated buffers; the pool is built before timing starts.
"""

import argparse
import json
import os
import struct
import time

from mcap.writer import CompressionType, Writer

ap = argparse.ArgumentParser()
ap.add_argument("--dir", required=True)
ap.add_argument("--ticks", type=int, required=True)
ap.add_argument("--cameras", type=int, default=3)
ap.add_argument("--frame-bytes", type=int, default=60000)
ap.add_argument("--state-bytes", type=int, default=600)
ap.add_argument("--chunk-size", type=int, default=1 << 20)
ap.add_argument("--compression", choices=["none", "lz4", "zstd"], default="none")
ap.add_argument("--rate-hz", type=float, default=30.0)
ap.add_argument("--keep", action="store_true")
a = ap.parse_args()

comp = {"none": CompressionType.NONE, "lz4": CompressionType.LZ4, "zstd": CompressionType.ZSTD}[a.compression]
pool = os.urandom(32 << 20)
mv = memoryview(pool)
span = len(pool) - max(a.frame_bytes, a.state_bytes)
cams = ["/head_camera/image/compressed", "/left_wrist_camera/image/compressed", "/right_wrist_camera/image/compressed"]
path = os.path.join(a.dir, "python.mcap")
period = int(1e9 / a.rate_hz)
base = time.time_ns()

with open(path, "wb") as f:
    w = Writer(f, chunk_size=a.chunk_size, compression=comp)
    w.start(profile="ros2", library="python mcap bench")
    img = w.register_schema("sensor_msgs/msg/CompressedImage", "ros2msg",
                            b"std_msgs/Header header\nstring format\nuint8[] data\n")
    js = w.register_schema("sensor_msgs/msg/JointState", "ros2msg",
                           b"std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n")
    chans = [w.register_channel(t, "cdr", img) for t in cams[: a.cameras]]
    chans.append(w.register_channel("/joint_states", "cdr", js))
    sizes = [a.frame_bytes] * a.cameras + [a.state_bytes]
    seqs = [0] * len(chans)
    n = 0
    total = 0
    t0 = time.perf_counter()
    for tick in range(a.ticks):
        t = base + tick * period
        for k, ch in enumerate(chans):
            size = sizes[k]
            off = (n * 0x9E3779B9) % span
            # One copy per payload, as the Rust producer makes; the message number makes it distinct.
            data = bytearray(mv[off : off + size])
            struct.pack_into("<Q", data, 0, n)
            w.add_message(ch, log_time=t, data=data, publish_time=t, sequence=seqs[k])
            seqs[k] += 1
            n += 1
            total += size
    w.finish()
    f.flush()
    os.fsync(f.fileno())
seconds = time.perf_counter() - t0
file_bytes = os.path.getsize(path)
if not a.keep:
    os.remove(path)
print(json.dumps({"mb_s": total / seconds / 1e6, "seconds": seconds, "bytes": total, "messages": n, "file_bytes": file_bytes}))
