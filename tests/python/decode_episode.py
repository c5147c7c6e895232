"""Decodes every message of an ASA episode with two third-party ROS 2 stacks.

1. `mcap-ros2-support`: the decoder Foxglove's Python tooling uses, driven by the schemas
   stored in the file.
2. `rosbags`: its ROS 2 Humble type store, i.e. the real ROS 2 message definitions, so a
   message whose CDR or schema name differs from ROS 2's fails here.

Prints JSON: per-topic counts from each stack, the episode events, and a few decoded values
the Rust test checks. Exits non-zero on the first message either stack cannot decode.
Usage: decode_episode.py EPISODE.mcap
"""

import json
import sys

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.typesys import Stores, get_typestore


def main(path: str) -> None:
    out = {"mcap_ros2": {}, "rosbags": {}, "events": [], "joint_names": 0, "jpeg_frames": 0, "tf_children": []}
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _schema, channel, _message, decoded in reader.iter_decoded_messages(log_time_order=False):
            topic = channel.topic
            out["mcap_ros2"][topic] = out["mcap_ros2"].get(topic, 0) + 1
            if topic == "/episode/events":
                out["events"].append(json.loads(decoded.data))
            elif topic == "/joint_states":
                out["joint_names"] = len(decoded.name)
            elif topic.endswith("/image/compressed") and bytes(decoded.data[:2]) == b"\xff\xd8":
                out["jpeg_frames"] += 1
            elif topic == "/tf" and not out["tf_children"]:
                out["tf_children"] = [t.child_frame_id for t in decoded.transforms]

    store = get_typestore(Stores.ROS2_HUMBLE)
    with open(path, "rb") as f:
        reader = make_reader(f)
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            try:
                store.deserialize_cdr(message.data, schema.name)
            except Exception as e:  # report which message, then fail
                sys.exit(f"rosbags could not decode {channel.topic} ({schema.name}): {e}")
            out["rosbags"][channel.topic] = out["rosbags"].get(channel.topic, 0) + 1
    print(json.dumps(out))


if __name__ == "__main__":
    main(sys.argv[1])
