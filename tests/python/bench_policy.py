"""The Python peer of `asa bench policy`: openpi-client's own WebsocketClientPolicy (the client
openpi's users run) sending the same observation to the same server, N times, one at a time.

Timed per request: building the observation dict from arrays already in memory, `infer`
(msgpack-numpy pack, send, wait, receive, unpack) and taking the actions as a float32 array
— the same steps ours times. Prints JSON with the timings in µs and the payload it sent.
Usage: bench_policy.py PORT REQUESTS [images|state-only]
  images (the default): the head frame and its 5 history frames, states, prompt, step, sub-task;
  state-only: the same without the two image arrays, as `asa bench policy`'s state-only row
  sends them.
"""

import json
import sys
import time

import numpy as np
from openpi_client.websocket_client_policy import WebsocketClientPolicy


def main(port, requests, payload):
    if payload not in ("images", "state-only"):
        raise SystemExit(f"payload must be images or state-only, not {payload!r}")
    rng = np.random.default_rng(7)
    image = rng.integers(0, 256, (224, 224, 3), dtype=np.uint8)
    history = rng.integers(0, 256, (5, 224, 224, 3), dtype=np.uint8)
    state = rng.standard_normal(29).astype(np.float32)
    state_history = rng.standard_normal((5, 29)).astype(np.float32)
    policy = WebsocketClientPolicy("127.0.0.1", port)
    times = []
    for step in range(requests + 20):
        t = time.perf_counter_ns()
        obs = {
            "observation/state": state,
            "observation/state_history": state_history,
            "prompt": "Search the table for the croissant.",
            "asa/step": step,
            "asa/subtask_index": 0,
        }
        if payload == "images":
            obs["observation/image"] = image
            obs["observation/history_images"] = history
        reply = policy.infer(obs)
        actions = np.asarray(reply["actions"], dtype=np.float32)
        if actions.shape != (30, 29):
            raise SystemExit(f"reply shape {actions.shape}")
        if step >= 20:
            times.append((time.perf_counter_ns() - t) / 1e3)
    times.sort()
    print(json.dumps({"requests": len(times), "payload": payload, "keys": sorted(obs),
                      "p50_us": times[len(times) // 2],
                      "p99_us": times[min(len(times) - 1, int(len(times) * 0.99))],
                      "client": "openpi_client.websocket_client_policy.WebsocketClientPolicy",
                      "numpy": np.__version__}))


if __name__ == "__main__":
    main(int(sys.argv[1]), int(sys.argv[2]), sys.argv[3] if len(sys.argv) > 3 else "images")
