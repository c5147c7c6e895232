"""The Python peer of `asa bench export`: the same conversion as `asa export --format lerobot`,
done the way a Python user would with the usual packages — the MCAP read and decoded with
`mcap` + `mcap-ros2-support`, the 30 Hz grid and the 29-D state computed with numpy (the same
equations as check_lerobot.py), the JPEGs decoded and resized and the mp4 encoded with PyAV
(libx264 ultrafast, g = 2, crf 23, one thread, as ours), the parquet written with pyarrow, the
stats with numpy.

Prints JSON: frames converted and the conversion's own time (imports and interpreter start
excluded, in the peer's favour).
Usage: bench_export.py OUT_DIR EPISODE.mcap...
"""

import io
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import av  # noqa: E402
import numpy as np  # noqa: E402
import pyarrow as pa  # noqa: E402
import pyarrow.parquet as pq  # noqa: E402
from mcap.reader import make_reader  # noqa: E402
from mcap_ros2.decoder import DecoderFactory  # noqa: E402

from check_lerobot import (  # noqa: E402
    CATALOG, W_MAX, Z_FIXED, grip_commands, marks_of, planar, read_streams, sample, state_of, stream_times,
)

FPS = 30
SIZE = 224


CAMERAS = ["/head_camera/image/compressed", "/left_wrist_camera/image/compressed", "/right_wrist_camera/image/compressed"]


def cameras(path):
    """Each camera's (capture time, JPEG) in time order, for the cameras the file has."""
    out = {}
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _s, channel, message, m in reader.iter_decoded_messages(topics=CAMERAS, log_time_order=False):
            out.setdefault(channel.topic, []).append((message.publish_time, bytes(m.data)))
    for v in out.values():
        v.sort(key=lambda x: x[0])
    return out


def open_video(path):
    container = av.open(str(path), "w")
    stream = container.add_stream("libx264", rate=FPS)
    stream.width = stream.height = SIZE
    stream.pix_fmt = "yuv420p"
    stream.options = {"preset": "ultrafast", "g": "2", "crf": "23"}
    stream.codec_context.thread_count = 1
    return container, stream


def stats(a):
    a = np.asarray(a, dtype=np.float64).reshape(len(a), -1)
    return {"min": a.min(0).tolist(), "max": a.max(0).tolist(), "mean": a.mean(0).tolist(), "std": a.std(0).tolist(),
            "count": [len(a)], **{f"q{int(q * 100):02d}": np.quantile(a, q, axis=0).tolist() for q in (0.01, 0.1, 0.5, 0.9, 0.99)}}


def main(out, files):
    out = Path(out)
    (out / "data").mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    videos = {}
    columns = {k: [] for k in ("observation.state", "action", "cognitive_label", "timestamp", "frame_index", "episode_index", "index", "task_index")}
    tasks, frames, ep_stats = [], 0, []
    for e, path in enumerate(files):
        meta = marks_of(path)
        subtasks = CATALOG[meta["task"]]
        streams = read_streams(path)
        cams = cameras(path)
        first = max([streams[0][0][0], streams[1][0][0], streams[2][0][0]] + [c[0][0] for c in cams.values()])
        last = min(streams[0][-1][0], streams[1][-1][0], streams[2][-1][0])
        n = int((last - first) * FPS // 1e9) + 1
        grid = [first + round(k * 1e9 / FPS) for k in range(n)]
        times = stream_times(streams)
        s0 = sample(streams, grid[0], times)
        base_inv = np.linalg.inv(planar(s0[1], s0[2], Z_FIXED))
        states = np.array([state_of(base_inv, sample(streams, t, times)) for t in grid])
        marks, end = meta["timestamps"]["marks_ns"], meta["timestamps"]["end_ns"]
        bounds = marks + [end] if len(marks) == len(subtasks) - 1 else marks
        which = [next((k for k, b in enumerate(bounds) if t < b), len(bounds) - 1) for t in grid]
        labels = np.zeros(n, dtype=np.float32)
        for k in range(len(bounds)):
            # The last 90 frames, at most a third of the sub-task (rounded up); the final
            # sub-task runs to the episode's end.
            members = [i for i in range(len(grid)) if which[i] == k]
            window = min(90, -(-len(members) // 3))
            labels[members[len(members) - window:]] = 1.0
        labels[[i for i, t in enumerate(grid) if t >= bounds[-1]]] = 1.0
        for topic, cam in cams.items():
            if topic not in videos:
                videos[topic] = open_video(out / f"{topic.strip('/').split('/')[0]}.mp4")
            container, stream = videos[topic]
            times = np.array([c[0] for c in cam])
            last_index, image = None, None
            for t in grid:
                j = int(np.searchsorted(times, t, side="right")) - 1
                if j != last_index:
                    with av.open(io.BytesIO(cam[j][1]), format="mjpeg") as c:
                        decoded = next(c.decode(video=0))
                    image = decoded.reformat(width=SIZE, height=SIZE, format="rgb24", interpolation="AREA")
                    last_index = j
                out_frame = av.VideoFrame.from_ndarray(image.to_ndarray(), format="rgb24")
                for packet in stream.encode(out_frame):
                    container.mux(packet)
        for k, w in enumerate(which):
            if subtasks[w] not in tasks:
                tasks.append(subtasks[w])
        columns["observation.state"] += states.astype(np.float32).tolist()
        nxt = np.vstack([states[1:], states[-1:]])
        commands = grip_commands(path)
        if commands:
            ct = np.array([c[0] for c in commands], dtype=np.int64)
            for i in range(n):
                j = int(np.searchsorted(ct, grid[min(i + 1, n - 1)], side="right")) - 1
                if j >= 0:
                    nxt[i, 27:29] = np.clip(np.array(commands[j][1]) / W_MAX, 0.0, 1.0)
        columns["action"] += nxt.astype(np.float32).tolist()
        columns["cognitive_label"] += labels.tolist()
        columns["timestamp"] += [i / FPS for i in range(n)]
        columns["frame_index"] += list(range(n))
        columns["episode_index"] += [e] * n
        columns["index"] += list(range(frames, frames + n))
        columns["task_index"] += [tasks.index(subtasks[w]) for w in which]
        ep_stats.append({"observation.state": stats(states), "cognitive_label": stats(labels)})
        frames += n
    for container, stream in videos.values():
        for packet in stream.encode():
            container.mux(packet)
        container.close()
    schema = pa.schema([("observation.state", pa.list_(pa.float32(), 29)), ("action", pa.list_(pa.float32(), 29)),
                        ("cognitive_label", pa.float32()), ("timestamp", pa.float32()), ("frame_index", pa.int64()),
                        ("episode_index", pa.int64()), ("index", pa.int64()), ("task_index", pa.int64())])
    pq.write_table(pa.table(columns, schema=schema), out / "data/file-000.parquet", compression="snappy")
    pq.write_table(pa.table({"task_index": list(range(len(tasks))), "task": tasks}), out / "tasks.parquet")
    (out / "stats.json").write_text(json.dumps(ep_stats))
    seconds = time.perf_counter() - t0
    print(json.dumps({"frames": frames, "seconds": seconds, "frames_s": frames / seconds, "videos": len(videos)}))


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2:])
