"""Loads an `asa export --format lerobot-v2.1` dataset with LeRobot's own v2.1 dataset class.

Outside `make test` (it needs torch): LeRobot 0.3.3, the last PyPI release whose
`CODEBASE_VERSION` is v2.1 (openpi pins a git commit of the same format), with the `datasets`
3.6 it pins, laid over the LeRobot venv:

    .venv-lerobot/bin/pip install --no-deps --target OVERLAY lerobot==0.3.3 datasets==3.6.0
    HF_HUB_OFFLINE=1 PYTHONPATH=OVERLAY .venv-lerobot/bin/python tests/python/load_lerobot_v21.py DATASET

Prints one JSON object: the version read, episode and frame counts, the first item's keys and
shapes, and its task.
"""

import json
import sys

from lerobot.datasets.lerobot_dataset import LeRobotDataset

ds = LeRobotDataset("local/asa", root=sys.argv[1])
first, last = ds[0], ds[len(ds) - 1]
print(json.dumps({
    "codebase_version": ds.meta.info["codebase_version"],
    "episodes": ds.num_episodes,
    "frames": ds.num_frames,
    "keys": sorted(first.keys()),
    "image": list(first["observation.images.head"].shape),
    "state": list(first["observation.state"].shape),
    "task": first["task"],
    "last_episode_index": int(last["episode_index"]),
}))
