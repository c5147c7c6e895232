"""Checks an `asa export --format lerobot` dataset with third-party readers only.

pyarrow reads the parquet files, PyAV the video, `mcap-ros2-support` the source episodes. The
29-D state is recomputed here from each source MCAP, independently of ASA's Rust code, from
the paper's equations: the grid t_k = t_0 + k/fps, each stream interpolated at t_k (positions
linearly, rotations by SLERP, yaw the short way round), the episode base frame
T_B^O = T_C^O(0)·[I | (0, 0, z_fixed)], the composite viewpoint Rz(ψ_C + ψ_H)·Ry(θ_H) at
(x_C, y_C, z_fixed), the TCPs T_B^O⁻¹·T_C^O·T_i^C·T_{TCP→L}, 6D = R's first two columns, grips
= width / w_max. Cognitive labels are recomputed from the recorded marks.

Prints a JSON summary; exits non-zero with the first mismatch.
Usage: check_lerobot.py DATASET_DIR
"""

import io
import json
import sys
from pathlib import Path

import av
import numpy as np
import pyarrow.parquet as pq
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

Z_FIXED = 0.40 + 1.05 + 0.10  # waist + neck + head pitch offset of Monte02
W_MAX = 0.1
R_TCP_TO_L = np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])
TOL = 1e-6
CATALOG = {t["name"]: t["subtasks"]
           for t in json.loads((Path(__file__).resolve().parents[2] / "assets/tasks/catalog.json").read_text())["tasks"]}


def fail(msg):
    sys.exit(f"check_lerobot: {msg}")


def rz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def ry(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def quat_to_matrix(q):  # (x, y, z, w)
    x, y, z, w = q / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def slerp(q0, q1, s):
    q0, q1 = q0 / np.linalg.norm(q0), q1 / np.linalg.norm(q1)
    d = float(np.dot(q0, q1))
    if d < 0:
        q1, d = -q1, -d
    # The angle from the chord and the sum (exact near 0, where arccos of a dot near 1 is not).
    th = 2.0 * np.arctan2(np.linalg.norm(q1 - q0), np.linalg.norm(q1 + q0))
    if th < 1e-12:
        return q0
    return (np.sin((1 - s) * th) * q0 + np.sin(s * th) * q1) / np.sin(th)


def wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


def bracket(times, t):
    """The samples around t and the fraction between them. Times are integer nanoseconds: as
    float64, Unix times near 1.8e18 ns are only good to 256 ns."""
    i = int(np.searchsorted(times, t, side="right"))
    if i == 0:
        return 0, 0, 0.0
    if i >= len(times):
        return len(times) - 1, len(times) - 1, 0.0
    a, b = i - 1, i
    ta, tb = int(times[a]), int(times[b])
    return a, b, (int(t) - ta) / (tb - ta) if tb > ta else 0.0


W_MAX = 0.1


def grip_commands(path):
    """(time, [left, right]) gripper widths of /joint_command, in time order."""
    out = []
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _s, _c, message, m in reader.iter_decoded_messages(topics=["/joint_command"], log_time_order=False):
            named = dict(zip(m.name, m.position))
            if "joint_l_gripper" in named and "joint_r_gripper" in named:
                out.append((message.publish_time, [named["joint_l_gripper"], named["joint_r_gripper"]]))
    out.sort(key=lambda x: x[0])
    return out


def read_streams(path):
    joints, odom, tcps = [], [], []
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _s, channel, message, m in reader.iter_decoded_messages(log_time_order=False):
            t = message.publish_time
            if channel.topic == "/joint_states":
                joints.append((t, dict(zip(m.name, m.position))))
            elif channel.topic == "/odom":
                p, q = m.pose.pose.position, m.pose.pose.orientation
                yaw = np.arctan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))
                odom.append((t, np.array([p.x, p.y]), yaw))
            elif channel.topic == "/tf":
                tf = {x.child_frame_id: x.transform for x in m.transforms}
                if "link_l_tcp" in tf and "link_r_tcp" in tf:
                    def pose(x):
                        return (np.array([x.translation.x, x.translation.y, x.translation.z]),
                                np.array([x.rotation.x, x.rotation.y, x.rotation.z, x.rotation.w]))
                    tcps.append((t, pose(tf["link_l_tcp"]), pose(tf["link_r_tcp"])))
    for s in (joints, odom, tcps):
        s.sort(key=lambda x: x[0])
    return joints, odom, tcps


def stream_times(streams):
    """The three streams' timestamps as arrays: built once per episode and passed to every
    `sample` of its grid (rebuilt per grid frame, the work grows with the episode's square)."""
    return tuple(np.array([x[0] for x in stream], dtype=np.int64) for stream in streams)


def sample(streams, t, times=None):
    joints, odom, tcps = streams
    jt, ot, tt = times if times is not None else stream_times(streams)
    a, b, s = bracket(jt, t)
    q = {k: joints[a][1][k] + (joints[b][1][k] - joints[a][1][k]) * s for k in joints[a][1]}
    a, b, s = bracket(ot, t)
    xy = odom[a][1] + (odom[b][1] - odom[a][1]) * s
    yaw = odom[a][2] + wrap(odom[b][2] - odom[a][2]) * s
    a, b, s = bracket(tt, t)
    hands = []
    for side in (1, 2):
        (pa, qa), (pb, qb) = tcps[a][side], tcps[b][side]
        hands.append((pa + (pb - pa) * s, quat_to_matrix(slerp(qa, qb, s))))
    return q, xy, yaw, hands


def planar(xy, yaw, z=0.0):
    t = np.eye(4)
    t[:3, :3] = rz(yaw)
    t[:3, 3] = [xy[0], xy[1], z]
    return t


def block(t):
    return list(t[:3, 3]) + list(t[:3, 0]) + list(t[:3, 1])


def state_of(base_inv, s):
    q, xy, yaw, hands = s
    view = np.eye(4)
    view[:3, :3] = rz(yaw + q["joint_h1_head_yaw"]) @ ry(q["joint_h2_head_pitch"])
    view[:3, 3] = [xy[0], xy[1], Z_FIXED]
    out = block(base_inv @ view)
    chassis = planar(xy, yaw)
    for p, r in hands:
        tcp = np.eye(4)
        tcp[:3, :3] = r @ R_TCP_TO_L
        tcp[:3, 3] = p
        out += block(base_inv @ chassis @ tcp)
    out += [min(max(q["joint_l_gripper"] / W_MAX, 0.0), 1.0), min(max(q["joint_r_gripper"] / W_MAX, 0.0), 1.0)]
    return np.array(out)


def marks_of(path):
    with open(path, "rb") as f:
        reader = make_reader(f)
        meta = None
        for m in reader.iter_metadata():
            if m.name == "asa_episode":
                meta = json.loads(m.metadata["json"])
    return meta


HEAD = "observation.images.head"
WRISTS = {"observation.images.left_wrist": "/left_wrist_camera/image/compressed",
          "observation.images.right_wrist": "/right_wrist_camera/image/compressed"}
TOPICS = {HEAD: "/head_camera/image/compressed", **WRISTS}


def picks_of(ep):
    return sorted({0, ep["length"] // 2, ep["length"] - 1})


def check_images(key, images, episodes, sources):
    """A few frames of each episode against the JPEG the sources say it shows, decoded and
    resized here (x264 at crf 23 is lossy: a mean difference of a few levels; another camera's
    image differs by tens)."""
    for ep in episodes:
        src = sources[ep["episode_index"]]
        shown = src["camera_messages"] if key == HEAD else src.get("wrist_camera_messages", {}).get(key)
        if shown is None or len(shown) != ep["length"]:
            fail(f"episode {ep['episode_index']}: asa_sources has no {key} messages for every frame")
        picks = picks_of(ep)
        wanted = {shown[k] for k in picks}
        jpegs = {}
        with open(src["source"], "rb") as f:
            reader = make_reader(f, decoder_factories=[DecoderFactory()])
            index = 0
            for _s, _c, _m, m in reader.iter_decoded_messages(topics=[TOPICS[key]], log_time_order=False):
                if index in wanted:
                    jpegs[index] = bytes(m.data)
                index += 1
        for k in picks:
            with av.open(io.BytesIO(jpegs[shown[k]]), format="mjpeg") as c:
                got = images[ep["dataset_from_index"] + k]
                ref = next(c.decode(video=0)).reformat(width=got.shape[1], height=got.shape[0],
                                                       format="rgb24", interpolation="AREA").to_ndarray()
            diff = np.abs(ref.astype(np.int16) - got.astype(np.int16)).mean()
            if diff > 6.0:
                fail(f"{key}: frame {k} of episode {ep['episode_index']} differs from its JPEG by {diff:.1f} levels")


def main(root):
    root = Path(root)
    info = json.loads((root / "meta/info.json").read_text())
    if info["codebase_version"] != "v3.0":
        fail(f"codebase_version {info['codebase_version']}")
    fps = info["fps"]
    feats = info["features"]
    for k, dtype, shape in [("observation.images.head", "video", None), ("observation.state", "float32", [29]),
                            ("action", "float32", [29]), ("cognitive_label", "float32", [1]),
                            ("timestamp", "float32", [1]), ("frame_index", "int64", [1]), ("episode_index", "int64", [1]),
                            ("index", "int64", [1]), ("task_index", "int64", [1])]:
        if feats.get(k, {}).get("dtype") != dtype or (shape and feats[k]["shape"] != shape):
            fail(f"feature {k}: {feats.get(k)}")
    video_keys = [k for k, f in feats.items() if f.get("dtype") == "video"]
    if video_keys[0] != HEAD or any(k not in (HEAD, *WRISTS) for k in video_keys):
        fail(f"video features {video_keys}")
    if len(feats["action"]["names"]) != 29 or any(feats[k]["names"] != ["height", "width", "channel"] for k in video_keys):
        fail("feature names")
    data = pq.read_table(sorted(root.glob("data/*/*.parquet")))
    episodes = pq.read_table(sorted(root.glob("meta/episodes/*/*.parquet"))).to_pylist()
    tasks = pq.read_table(root / "meta/tasks.parquet")
    if b"pandas" not in (tasks.schema.metadata or {}):
        fail("tasks.parquet lacks the pandas index metadata")
    task_names = tasks.column("task").to_pylist()
    if tasks.column("task_index").to_pylist() != list(range(len(task_names))):
        fail("task_index is not the row order")
    schema = data.schema
    if str(schema.field("observation.state").type) != "fixed_size_list<item: float>[29]":
        fail(f"observation.state is {schema.field('observation.state').type}")
    if str(schema.field("cognitive_label").type) != "float":
        fail(f"cognitive_label is {schema.field('cognitive_label').type}")
    if data.num_rows != info["total_frames"] or len(episodes) != info["total_episodes"] or len(task_names) != info["total_tasks"]:
        fail("totals do not match the files")
    rows = data.to_pydict()
    if rows["index"] != list(range(data.num_rows)):
        fail("index is not the global row number")
    sources = json.loads((root / "meta/asa_sources.json").read_text())["episodes"]
    worst = 0.0
    video_frames = 0
    in_file = {}
    for ep in episodes:
        e = ep["episode_index"]
        lo, hi = ep["dataset_from_index"], ep["dataset_to_index"]
        if hi - lo != ep["length"]:
            fail(f"episode {e}: length")
        fi = rows["frame_index"][lo:hi]
        if fi != list(range(ep["length"])) or set(rows["episode_index"][lo:hi]) != {e}:
            fail(f"episode {e}: frame or episode indexes")
        ts = np.array(rows["timestamp"][lo:hi], dtype=np.float32)
        if not np.array_equal(ts, (np.arange(ep["length"]) / fps).astype(np.float32)):
            fail(f"episode {e}: timestamps off the {fps} Hz grid")
        src = sources[e]
        streams = read_streams(src["source"])
        t0 = src["first_time_ns"]
        grid = [t0 + round(k * 1e9 / fps) for k in range(ep["length"])]
        times = stream_times(streams)
        s0 = sample(streams, grid[0], times)
        base = planar(s0[1], s0[2], Z_FIXED)
        base_inv = np.linalg.inv(base)
        states = np.array([state_of(base_inv, sample(streams, t, times)) for t in grid])
        stored = np.array(rows["observation.state"][lo:hi], dtype=np.float64)
        actions = np.array(rows["action"][lo:hi], dtype=np.float64)
        err = np.abs(stored - states).max()
        worst = max(worst, float(err))
        if err > TOL:
            k = int(np.abs(stored - states).max(axis=1).argmax())
            j = int(np.abs(stored[k] - states[k]).argmax())
            fail(f"episode {e}: state entry {j} differs by {err:.3g} at frame {k}: {stored[k][j]!r} vs {states[k][j]!r}")
        nxt = np.vstack([states[1:], states[-1:]])
        # The grips: the widths commanded at the next grid time, over w_max.
        commands = grip_commands(src["source"])
        if commands:
            ct = np.array([c[0] for c in commands], dtype=np.int64)
            for i in range(len(grid)):
                j = int(np.searchsorted(ct, grid[min(i + 1, len(grid) - 1)], side="right")) - 1
                if j >= 0:
                    nxt[i, 27:29] = np.clip(np.array(commands[j][1]) / W_MAX, 0.0, 1.0)
        if np.abs(actions - nxt).max() > TOL:
            k = int(np.abs(actions - nxt).max(axis=1).argmax())
            fail(f"episode {e}: action {k} is not the next frame's state with the commanded grips: {actions[k]} vs {nxt[k]}")
        meta = marks_of(src["source"])
        marks, end = meta["timestamps"]["marks_ns"], meta["timestamps"]["end_ns"]
        subtasks = CATALOG[meta["task"]]
        bounds = marks + [end] if len(marks) == len(subtasks) - 1 else marks
        which = [next((k for k, b in enumerate(bounds) if t < b), len(bounds) - 1) for t in grid]
        labels = np.zeros(len(grid), dtype=np.float32)
        for k in range(len(bounds)):
            # The last 90 frames, at most a third of the sub-task (rounded up); the final
            # sub-task runs to the episode's end.
            members = [i for i in range(len(grid)) if which[i] == k]
            window = min(90, -(-len(members) // 3))
            labels[members[len(members) - window:]] = 1.0
        labels[[i for i, t in enumerate(grid) if t >= bounds[-1]]] = 1.0
        if not np.array_equal(labels, np.array(rows["cognitive_label"][lo:hi], dtype=np.float32)):
            fail(f"episode {e}: cognitive labels differ from the marks")
        instructions = [task_names[i] for i in rows["task_index"][lo:hi]]
        if instructions != [subtasks[k] for k in which]:
            fail(f"episode {e}: a frame's task is not its sub-task's instruction")
        for key in video_keys:
            at = (ep[f"videos/{key}/chunk_index"], ep[f"videos/{key}/file_index"])
            v = ep[f"videos/{key}/from_timestamp"]
            if abs(v - in_file.get((key, at), 0) / fps) > 1e-9:
                fail(f"episode {e}: {key} from_timestamp {v}")
            in_file[(key, at)] = in_file.get((key, at), 0) + ep["length"]
        video_frames += ep["length"]
    # Each video: every frame there, 224×224, on the grid, showing its own camera's images.
    counts, off = {}, 0.0
    needed = {ep["dataset_from_index"] + k for ep in episodes for k in picks_of(ep)}
    for key in video_keys:
        images, count = {}, 0
        for path in sorted(root.glob(f"videos/{key}/*/*.mp4")):
            with av.open(str(path)) as c:
                stream = c.streams.video[0]
                tb = stream.time_base
                w, h = stream.codec_context.width, stream.codec_context.height
                first = count
                for f in c.decode(stream):
                    off = max(off, abs(float(f.pts * tb) - (count - first) / fps))
                    if count in needed:
                        images[count] = f.to_ndarray(format="rgb24")
                    count += 1
        if count != video_frames:
            fail(f"{key}: the videos have {count} frames, the data {video_frames}")
        if off > 1e-4:
            fail(f"{key}: video frame times off the grid by {off}")
        check_images(key, images, episodes, sources)
        counts[key] = count
    print(json.dumps({"episodes": len(episodes), "frames": data.num_rows, "video_frames": counts[HEAD],
                      "videos": counts, "size": [w, h], "tasks": task_names, "max_state_error": worst,
                      "max_video_time_error": off}))


if __name__ == "__main__":
    main(sys.argv[1])
