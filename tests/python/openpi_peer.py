"""An openpi websocket policy peer in Python, for ASA's interop tests (policy/tests/python_peer.rs).

Speaks the openpi serving protocol the way openpi's own code does: a plain websocket, binary
msgpack frames, numpy arrays as maps with **bin** keys
({b"__ndarray__": True, b"data": raw C-order bytes, b"dtype": dtype.str, b"shape": shape}),
numpy scalars as {b"__npgeneric__": True, b"data": item, b"dtype": dtype.str}, the metadata
frame first, errors as a text frame (the traceback) followed by close code 1011, and
`GET /healthz` answered 200 on the same port.

The PyPI package `openpi-client` (0.1.1 and 0.1.2) requires numpy<2, which cannot be installed
next to the numpy the other interop checks pin, so the codec and the client here follow
`openpi_client.msgpack_numpy` and `openpi_client.websocket_client_policy.WebsocketClientPolicy`
using `msgpack` and `websockets` directly; the server follows openpi's WebsocketPolicyServer.

Usage:
  openpi_peer.py serve               prints `PORT <n>` on the first line, serves until stdin closes
  openpi_peer.py serve --dataset DIR [--episode N]
                                     the same, replaying an `asa export` dataset episode's actions
  openpi_peer.py client --port N     runs the checks against ws://127.0.0.1:N, prints one JSON object
"""

import argparse
import asyncio
import http
import json
from pathlib import Path
import sys
import time
import traceback
import urllib.request

import msgpack
import numpy as np
import websockets
import websockets.asyncio.server
import websockets.sync.client

HORIZON, DIM = 30, 29


# --- msgpack-numpy, as openpi_client.msgpack_numpy encodes it: the hooks of ASA's LeRobot server
# (scripts/lerobot_policy_server.py, which imports nothing heavy at module level).
sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "scripts"))
from lerobot_policy_server import pack_default as _pack_default, unpack_hook as _unpack_hook  # noqa: E402


try:
    # The real peer's codec where openpi-client is installed (.venv-openpi: it pins numpy<2).
    from openpi_client import msgpack_numpy as _openpi

    CODEC = "openpi_client.msgpack_numpy"

    def packb(obj):
        return _openpi.packb(obj)

    def unpackb(data):
        return _openpi.unpackb(data)
except ImportError:
    CODEC = "msgpack + the same hooks"

    def packb(obj):
        return msgpack.packb(obj, default=_pack_default)

    def unpackb(data):
        return msgpack.unpackb(data, object_hook=_unpack_hook)


def describe(value):
    """A JSON-able account of a decoded value, so the Rust side can check what numpy saw."""
    if isinstance(value, np.ndarray):
        return {"ndarray": True, "dtype": value.dtype.str, "shape": list(value.shape),
                "sum": float(value.astype(np.float64).sum()), "first": value.reshape(-1)[:4].tolist()}
    if isinstance(value, np.generic):
        return {"npgeneric": True, "dtype": value.dtype.str, "value": value.item()}
    if isinstance(value, dict):
        return {str(k): describe(v) for k, v in value.items()}
    if isinstance(value, (bytes, bytearray)):
        return {"bytes": len(value)}
    return value


# --- server: openpi's WebsocketPolicyServer behaviour --------------------------------------

REPLAY = None  # [frames, 29] actions of a dataset episode, with `serve --dataset`


def load_replay(dataset, episode):
    """An `asa export` dataset's episode actions, read with pyarrow."""
    import glob

    import pyarrow.parquet as pq
    table = pq.read_table(sorted(glob.glob(f"{dataset}/data/*/*.parquet")))
    rows = table.to_pydict()
    actions = [a for a, e in zip(rows["action"], rows["episode_index"]) if e == episode]
    if not actions:
        raise SystemExit(f"{dataset} has no episode {episode}")
    return np.array(actions, dtype=np.float32)


def replay_infer(obs):
    step = int(obs["asa/step"])
    idx = np.minimum(np.arange(step, step + HORIZON), len(REPLAY) - 1)
    return {"actions": REPLAY[idx], "cognitive": np.float32(0.0), "policy_timing": {"infer_ms": 0.0}}


def policy_infer(obs):
    if REPLAY is not None:
        return replay_infer(obs)
    if "asa/fail" in obs:
        raise ValueError(f"asa/fail requested (asa/fail={obs['asa/fail']})")
    step = int(obs.get("asa/step", 0))
    rows = np.arange(HORIZON, dtype=np.float32)[:, None] * np.float32(0.01)
    cols = np.arange(DIM, dtype=np.float32)[None, :] * np.float32(0.0001)
    actions = np.zeros((HORIZON, DIM), np.float32) + np.float32(step) + rows + cols
    return {
        "actions": actions,
        "cognitive": np.full((HORIZON,), step * 0.5, np.float32),
        "policy_timing": {"infer_ms": 1.25},
        "np_float": np.float64(2.5),
        "np_int": np.int64(-3),
        "np_bool": np.bool_(True),
        "seen": json.dumps({str(k): describe(v) for k, v in obs.items()}),
    }


async def handle(websocket):
    await websocket.send(packb({"policy": "python-peer", "action_dim": DIM, "horizon": np.int64(HORIZON)}))
    while True:
        try:
            obs = unpackb(await websocket.recv())
            sleep_ms = obs.get("asa/sleep_ms")
            if sleep_ms:
                await asyncio.sleep(float(sleep_ms) / 1000.0)
            start = time.monotonic()
            reply = policy_infer(obs)
            reply["server_timing"] = {"infer_ms": (time.monotonic() - start) * 1000.0}
            await websocket.send(packb(reply))
        except websockets.ConnectionClosed:
            break
        except Exception:
            await websocket.send(traceback.format_exc())
            await websocket.close(code=websockets.frames.CloseCode.INTERNAL_ERROR,
                                  reason="Internal server error. Traceback included in previous frame.")
            break


def health_check(connection, request):
    if request.path == "/healthz":
        return connection.respond(http.HTTPStatus.OK, "OK\n")
    return None


async def serve():
    async with websockets.asyncio.server.serve(handle, "127.0.0.1", 0, compression=None, max_size=None,
                                               process_request=health_check) as server:
        port = server.sockets[0].getsockname()[1]
        print(f"PORT {port}", flush=True)
        print(f"CODEC {CODEC}", flush=True)
        # Serve until the test closes our stdin (or exits).
        await asyncio.get_running_loop().run_in_executor(None, sys.stdin.read)


# --- client: openpi_client.WebsocketClientPolicy behaviour --------------------------------

class WebsocketClientPolicy:
    def __init__(self, host, port):
        self._ws = websockets.sync.client.connect(f"ws://{host}:{port}", compression=None, max_size=None)
        self.metadata = unpackb(self._ws.recv())

    def infer(self, obs):
        self._ws.send(packb(obs))
        response = self._ws.recv()
        if isinstance(response, str):
            raise RuntimeError(f"Error in inference server:\n{response}")
        return unpackb(response)


def client(port):
    out = {}
    with urllib.request.urlopen(f"http://127.0.0.1:{port}/healthz", timeout=5) as r:
        out["healthz"] = {"status": r.status, "body": r.read().decode()}

    policy = WebsocketClientPolicy("127.0.0.1", port)
    out["metadata"] = describe(policy.metadata)
    image = (np.arange(224 * 224 * 3, dtype=np.int64) % 251).astype(np.uint8).reshape(224, 224, 3)
    obs = {
        "observation/image": image,
        "observation/state": (np.arange(DIM, dtype=np.float32) * np.float32(0.5)).reshape(1, DIM),
        "prompt": "stack the blocks",
        "asa/step": 4,
        "np_scalar": np.float32(1.5),
    }
    out["image_sum"] = int(image.astype(np.int64).sum())
    started = time.monotonic()
    reply = policy.infer(obs)
    out["round_trip_ms"] = (time.monotonic() - started) * 1000.0
    out["reply"] = describe(reply)
    out["actions"] = reply["actions"].tolist()

    try:
        policy.infer({"asa/fail": 1})
        out["error"] = None
    except RuntimeError as e:
        out["error"] = str(e)
    try:
        policy._ws.recv(timeout=5)
        out["close_code"] = None
    except websockets.ConnectionClosed as e:
        out["close_code"] = e.rcvd.code if e.rcvd is not None else None
    print(json.dumps(out))


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("mode", choices=["serve", "client"])
    parser.add_argument("--port", type=int)
    parser.add_argument("--dataset", help="serve: replay this `asa export` dataset's episode")
    parser.add_argument("--episode", type=int, default=0)
    args = parser.parse_args()
    if args.mode == "serve":
        global REPLAY
        if args.dataset:
            REPLAY = load_replay(args.dataset, args.episode)
        asyncio.run(serve())
    else:
        if args.port is None:
            parser.error("client needs --port")
        client(args.port)


if __name__ == "__main__":
    main()
