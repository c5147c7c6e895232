"""A LeRobot checkpoint served over the openpi websocket protocol, for ASA.

`asa policy serve --lerobot PRETRAINED_DIR` runs this script in LeRobot's own environment
(`scripts/setup.sh lerobot`: .venv-lerobot). It loads the checkpoint with LeRobot's
`from_pretrained` and the pre- and post-processors saved beside it, maps each observation ASA
sends to the policy's input features by name, and answers each request with the whole action
chunk the policy predicts (unnormalised by its post-processor).

The wire format is openpi's: a plain websocket, binary msgpack frames with numpy arrays as
maps with bin keys (msgpack-numpy), the metadata frame first, an error as a text frame followed
by close code 1011. Nothing is unpickled: a client cannot make the server run code.

The mapping file is a JSON object from each input feature of the checkpoint to the ASA
observation key it is taken from (`null`: leave the feature out, for one the policy does not
read). The default fits datasets written by `asa export`:

    {"observation.images.head": "observation/image", "observation.state": "observation/state",
     "observation.joints": "observation/joints", "task": "prompt"}

A feature the map does not name, or names from a key ASA does not send, and an action that is
not 29-D are errors at start, before the port opens.

Usage: lerobot_policy_server.py PRETRAINED_DIR [--host H] [--port P] [--map FILE] [--device D]
Prints `serving ws://HOST:PORT` once listening.
"""

import argparse
import asyncio
import http
import json
import sys
import time
import traceback

import msgpack
import numpy as np

# torch, LeRobot and websockets are imported where they are used, so that the mapping's checks
# (plan_mapping) can be tested without them.

ACTION_DIM = 29

DEFAULT_MAP = {
    "observation.images.head": "observation/image",
    "observation.state": "observation/state",
    "observation.joints": "observation/joints",
    "task": "prompt",
}

# What ASA's observation holds under its default keys (policy/src/deploy.rs): an image key, an
# array key, or the prompt.
ASA_IMAGES = {"observation/image"}
ASA_ARRAYS = {"observation/state", "observation/joints"}
ASA_TEXT = {"prompt"}


def pack_default(obj):
    """msgpack-numpy's encoding, as openpi_client.msgpack_numpy writes it (bin keys)."""
    if isinstance(obj, (np.ndarray, np.generic)) and obj.dtype.kind in ("V", "O", "c"):
        raise ValueError(f"unsupported dtype {obj.dtype}")
    if isinstance(obj, np.ndarray):
        return {b"__ndarray__": True, b"data": obj.tobytes(), b"dtype": obj.dtype.str, b"shape": obj.shape}
    if isinstance(obj, np.generic):
        return {b"__npgeneric__": True, b"data": obj.item(), b"dtype": obj.dtype.str}
    return obj


def unpack_hook(obj):
    """The inverse of pack_default."""
    if b"__ndarray__" in obj:
        return np.ndarray(buffer=obj[b"data"], dtype=np.dtype(obj[b"dtype"]), shape=obj[b"shape"])
    if b"__npgeneric__" in obj:
        return np.dtype(obj[b"dtype"]).type(obj[b"data"])
    return obj


class MappingError(Exception):
    pass


def plan_mapping(config, mapping):
    """(feature, ASA key, kind, shape) for each input feature; a clear error for one that does not fit."""
    plan = []
    for name, feature in config.input_features.items():
        if name not in mapping:
            raise MappingError(
                f"the checkpoint's input feature {name!r} is not in the mapping; name the ASA observation key "
                f"it comes from (or null to leave it out) in a --map file"
            )
        key = mapping[name]
        if key is None:
            continue
        kind = str(feature.type.name if hasattr(feature.type, "name") else feature.type)
        shape = tuple(feature.shape)
        if kind == "VISUAL":
            if key not in ASA_IMAGES:
                raise MappingError(f"{name!r} is an image; ASA sends images as {sorted(ASA_IMAGES)}, not {key!r}")
        elif key not in ASA_ARRAYS:
            raise MappingError(f"{name!r} ({kind}, shape {list(shape)}) cannot come from {key!r}; ASA sends {sorted(ASA_ARRAYS)}")
        elif key == "observation/state" and shape != (ACTION_DIM,):
            raise MappingError(f"{name!r} has shape {list(shape)}; observation/state is [{ACTION_DIM}]")
        plan.append((name, key, kind, shape))
    task_key = mapping.get("task")
    if task_key is not None and task_key not in ASA_TEXT:
        raise MappingError(f"the task (the instruction) comes from {sorted(ASA_TEXT)}, not {task_key!r}")
    action = config.output_features.get("action")
    if action is None or tuple(action.shape) != (ACTION_DIM,):
        shape = None if action is None else list(action.shape)
        raise MappingError(f"the checkpoint's action is {shape}, not ASA's {ACTION_DIM}-D action")
    return plan, task_key


def image_tensor(hwc, shape):
    """uint8 HWC -> float32 [1, C, H, W] in [0, 1], resized to the feature's H and W."""
    import torch

    if hwc.ndim != 3 or hwc.shape[2] != 3:
        raise ValueError(f"an image of shape {list(hwc.shape)}, not [H, W, 3]")
    t = torch.from_numpy(np.ascontiguousarray(hwc)).permute(2, 0, 1).float().div_(255.0).unsqueeze(0)
    _, h, w = shape
    if t.shape[2:] != (h, w):
        t = torch.nn.functional.interpolate(t, size=(h, w), mode="area")
    return t


class Served:
    def __init__(self, pretrained, mapping, device):
        from lerobot.configs.policies import PreTrainedConfig
        from lerobot.policies.factory import get_policy_class, make_pre_post_processors

        config = PreTrainedConfig.from_pretrained(pretrained)
        self.plan, self.task_key = plan_mapping(config, mapping)
        self.policy = get_policy_class(config.type).from_pretrained(pretrained)
        self.policy.to(device)
        self.policy.eval()
        over = {"device_processor": {"device": device}}
        self.pre, self.post = make_pre_post_processors(
            self.policy.config, pretrained_path=pretrained, preprocessor_overrides=over, postprocessor_overrides=over
        )
        self.config = config
        self.metadata = {
            "asa/policy": f"lerobot {config.type}",
            "asa/pretrained": str(pretrained),
            "chunk_length": int(getattr(config, "chunk_size", 0) or getattr(config, "n_action_steps", 0) or 0),
            "n_action_steps": int(getattr(config, "n_action_steps", 0) or 0),
        }

    def batch(self, obs):
        import torch

        b = {}
        for name, key, kind, shape in self.plan:
            if key not in obs:
                raise ValueError(f"the observation has no {key!r} (for {name!r})")
            v = np.asarray(obs[key])
            if kind == "VISUAL":
                b[name] = image_tensor(v, shape)
            else:
                v = v.astype(np.float32).reshape(-1)
                if v.shape != shape:
                    raise ValueError(f"{key!r} has {v.shape[0]} values; {name!r} takes {list(shape)}")
                b[name] = torch.from_numpy(v).unsqueeze(0)
        if self.task_key is not None:
            b["task"] = [str(obs.get(self.task_key, ""))]
        return b

    def infer(self, obs):
        import torch

        t = time.perf_counter()
        with torch.no_grad():
            batch = self.pre(self.batch(obs))
            chunk = self.policy.predict_action_chunk(batch)
            if chunk.ndim == 2:
                chunk = chunk.unsqueeze(0)
            actions = torch.stack([self.post(chunk[:, i, :]) for i in range(chunk.shape[1])], dim=1)
        actions = actions.squeeze(0).detach().cpu().numpy().astype(np.float32)
        ms = (time.perf_counter() - t) * 1e3
        return {"actions": actions, "policy_timing": {"infer_ms": ms}}


async def handler(served, ws):
    await ws.send(msgpack.packb(served.metadata, default=pack_default))
    async for message in ws:
        try:
            if isinstance(message, str):
                raise ValueError("a text frame; observations are binary msgpack")
            obs = msgpack.unpackb(message, object_hook=unpack_hook, raw=False)
            if not isinstance(obs, dict):
                raise ValueError("an observation must be a map")
            reply = served.infer(obs)
            await ws.send(msgpack.packb(reply, default=pack_default))
        except Exception:
            await ws.send(traceback.format_exc())
            await ws.close(code=1011, reason="policy error")
            return


def health(connection, request):
    if request.path == "/healthz":
        return connection.respond(http.HTTPStatus.OK, "OK\n")
    return None


async def main():
    import torch
    import websockets.asyncio.server

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("pretrained")
    ap.add_argument("--host", default="127.0.0.1")
    ap.add_argument("--port", type=int, default=8000)
    ap.add_argument("--map", default=None, help="JSON mapping of input features to ASA observation keys")
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--threads", type=int, default=1, help="torch threads (1: the robot's other work keeps a core)")
    a = ap.parse_args()
    torch.set_num_threads(a.threads)
    mapping = dict(DEFAULT_MAP)
    if a.map:
        with open(a.map) as f:
            given = json.load(f)
        if not isinstance(given, dict):
            sys.exit(f"{a.map}: the mapping must be a JSON object")
        mapping.update(given)
    try:
        served = Served(a.pretrained, mapping, a.device)
    except MappingError as e:
        sys.exit(f"{a.pretrained}: {e}")
    async with websockets.asyncio.server.serve(
        lambda ws: handler(served, ws), a.host, a.port, max_size=None, compression=None, process_request=health
    ) as server:
        port = server.sockets[0].getsockname()[1]
        print(f"serving ws://{a.host}:{port}", flush=True)
        print(f"{served.metadata['asa/policy']} from {a.pretrained}: inputs "
              + ", ".join(f"{n} <- {k}" for n, k, _, _ in served.plan), flush=True)
        await server.serve_forever()


if __name__ == "__main__":
    asyncio.run(main())
