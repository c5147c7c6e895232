"""Checks an `asa export --format lerobot-v2.1` dataset with third-party readers only (pyarrow,
PyAV): the layout openpi's pinned LeRobot reads. `info.json` names v2.1 and its per-episode path
templates; `tasks.jsonl`, `episodes.jsonl` and `episodes_stats.jsonl` have a line per task and
episode; each episode's parquet has its `length` rows (frame_index 0.., timestamps k/fps, the
global index contiguous across episodes) and each video decodes to as many frames. Given a v3.0
export of the same episodes, every frame's state, action and labels are the same as there.

Prints a JSON summary; exits non-zero with the first mismatch.
Usage: check_lerobot_v21.py DATASET_DIR [V30_DATASET_DIR]
"""

import json
import sys
from pathlib import Path

import av
import numpy as np
import pyarrow.parquet as pq


def fail(msg):
    sys.exit(f"check_lerobot_v21: {msg}")


def col(table, name):
    """A column as a numpy array (a list column as rows × length)."""
    return np.array(table.column(name).to_pylist())


def jsonl(path):
    if not path.is_file():
        fail(f"missing {path}")
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


root = Path(sys.argv[1])
info = json.loads((root / "meta/info.json").read_text())
if info["codebase_version"] != "v2.1":
    fail(f"codebase_version {info['codebase_version']}")
for k in ("total_episodes", "total_frames", "total_tasks", "total_videos", "total_chunks", "chunks_size", "fps",
          "data_path", "video_path", "features", "splits"):
    if k not in info:
        fail(f"info.json has no {k}")
fps = info["fps"]
tasks = jsonl(root / "meta/tasks.jsonl")
episodes = jsonl(root / "meta/episodes.jsonl")
stats = jsonl(root / "meta/episodes_stats.jsonl")
if [t["task_index"] for t in tasks] != list(range(len(tasks))) or len(tasks) != info["total_tasks"]:
    fail("tasks.jsonl is not task_index 0.. of total_tasks")
if [e["episode_index"] for e in episodes] != list(range(info["total_episodes"])):
    fail("episodes.jsonl is not episode_index 0.. of total_episodes")
if [s["episode_index"] for s in stats] != list(range(info["total_episodes"])):
    fail("episodes_stats.jsonl is not one line per episode")
videos = [k for k, f in info["features"].items() if f["dtype"] == "video"]
if info["total_videos"] != len(videos) * len(episodes):
    fail("total_videos")
task_names = [t["task"] for t in tasks]
index, frames, decoded = 0, 0, 0
tables = []
for e in episodes:
    i, n = e["episode_index"], e["length"]
    chunk = i // info["chunks_size"]
    t = pq.read_table(root / info["data_path"].format(episode_chunk=chunk, episode_index=i))
    tables.append(t)
    if t.num_rows != n:
        fail(f"episode {i}: {t.num_rows} rows, length {n}")
    if list(col(t, "frame_index")) != list(range(n)) or set(col(t, "episode_index")) != {i}:
        fail(f"episode {i}: frame_index or episode_index")
    if list(col(t, "index")) != list(range(index, index + n)):
        fail(f"episode {i}: index not contiguous from {index}")
    if not np.allclose(col(t, "timestamp"), np.arange(n) / fps, atol=1e-4):
        fail(f"episode {i}: timestamps are not k/fps")
    used = {task_names[k] for k in set(col(t, "task_index"))}
    if used != set(e["tasks"]):
        fail(f"episode {i}: rows use tasks {sorted(used)}, episodes.jsonl says {sorted(e['tasks'])}")
    for key in videos:
        p = root / info["video_path"].format(episode_chunk=chunk, video_key=key, episode_index=i)
        with av.open(str(p)) as c:
            got = sum(1 for _ in c.decode(video=0))
        if got != n:
            fail(f"episode {i}: {key} has {got} frames, length {n}")
        decoded += got
    s = stats[i]["stats"]
    for key in ("observation.state", "action", *videos):
        if key not in s or s[key]["count"] != [n]:
            fail(f"episode {i}: stats of {key}")
    state = col(t, "observation.state")
    if not np.allclose(np.array(s["observation.state"]["mean"]), state.mean(axis=0), atol=1e-5):
        fail(f"episode {i}: the state's mean in episodes_stats.jsonl is not the rows'")
    index += n
    frames += n
if frames != info["total_frames"]:
    fail(f"{frames} frames, total_frames {info['total_frames']}")

same = None
if len(sys.argv) > 2:
    v30 = Path(sys.argv[2])
    parts = [pq.read_table(p) for p in sorted((v30 / "data").glob("*/*.parquet"))]
    for name in ("observation.state", "action", "cognitive_label", "episode_index", "frame_index", "task_index"):
        a = np.concatenate([col(t, name) for t in tables])
        b = np.concatenate([col(t, name) for t in parts])
        order = np.argsort(np.concatenate([col(t, "index") for t in parts]), kind="stable")
        if len(a) != len(b) or not np.array_equal(a, b[order]):
            fail(f"{name} differs from the v3.0 export's")
    same = True
print(json.dumps({"episodes": len(episodes), "frames": frames, "video_frames": decoded, "tasks": len(tasks),
                  "videos": videos, "same_as_v30": same}))
