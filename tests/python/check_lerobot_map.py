"""The LeRobot server's feature mapping (scripts/lerobot_policy_server.py plan_mapping), checked
without LeRobot or torch: a checkpoint's features as `asa export` datasets give them map by
default, and one that does not fit is refused with a message naming it. Prints one JSON object."""

import json
import sys
from pathlib import Path
from types import SimpleNamespace as NS

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "scripts"))
import lerobot_policy_server as server  # noqa: E402


def feature(kind, *shape):
    return NS(type=NS(name=kind), shape=list(shape))


def config(inputs, action_dim=29):
    return NS(input_features=inputs, output_features={"action": feature("ACTION", action_dim)})


ours = {
    "observation.images.head": feature("VISUAL", 3, 96, 96),
    "observation.state": feature("STATE", 29),
    "observation.joints": feature("STATE", 23),
}
plan, task = server.plan_mapping(config(ours), server.DEFAULT_MAP)
assert [(n, k) for n, k, _, _ in plan] == [
    ("observation.images.head", "observation/image"),
    ("observation.state", "observation/state"),
    ("observation.joints", "observation/joints"),
], plan
assert task == "prompt"

errors = {}
def refused(name, cfg, mapping=server.DEFAULT_MAP):
    try:
        server.plan_mapping(cfg, mapping)
    except server.MappingError as e:
        errors[name] = str(e)
        return
    raise AssertionError(f"{name}: accepted")

refused("unmapped", config({**ours, "observation.images.wrist": feature("VISUAL", 3, 96, 96)}))
assert "observation.images.wrist" in errors["unmapped"], errors
refused("action", config(ours, action_dim=14))
assert "[14]" in errors["action"] and "29" in errors["action"], errors
refused("image_from_state", config(ours), {**server.DEFAULT_MAP, "observation.images.head": "observation/state"})
assert "image" in errors["image_from_state"], errors
refused("state_shape", config({**ours, "observation.state": feature("STATE", 14)}))
assert "[14]" in errors["state_shape"], errors
# A feature mapped to null is left out.
plan, _ = server.plan_mapping(config(ours), {**server.DEFAULT_MAP, "observation.joints": None})
assert [n for n, _, _, _ in plan] == ["observation.images.head", "observation.state"], plan
print(json.dumps({"ok": True, "errors": errors}))
