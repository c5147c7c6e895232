"""A LeRobot ACT checkpoint exported to ONNX with the sidecar ASA's in-process host reads.

`asa eval --policy onnx:OUT.onnx` and `asa serve --policy onnx:OUT.onnx` then run it in rten,
with no Python at run time. The graph takes ASA's ONNX inputs (`policy/src/onnx.rs`):

- `image`: the current head frame, float32 [1, 3, S, S] in [0, 1];
- `proprio`: the 29-D states oldest first, float32 [1, 1, 29] (ACT reads the current one);

and gives `actions`, float32 [1, K, 29]: the chunk in ASA's action space. The checkpoint's
own normalisation (its pre-processor's mean/std for the image and the state, its
post-processor's for the action) is inside the graph, so the graph's actions are what LeRobot's
`preprocessor -> predict_action_chunk -> postprocessor` gives.

The sidecar's deploy block executes the checkpoint's `n_action_steps` of each chunk and keeps no
history (ACT reads the present alone); the other fields keep ASA's recipe defaults.

It also runs a few inputs through LeRobot's own pipeline and through onnxruntime, writes both
next to the model (`OUT.reference.json`) and prints the largest difference.

Usage: lerobot_act_to_onnx.py PRETRAINED_DIR OUT.onnx [--references N]
"""

import argparse
import json
import sys

import numpy as np
import torch


def step_stats(pipeline, key):
    """The (mean, std, eps) a pipeline's (un)normaliser holds for `key`."""
    for step in pipeline.steps:
        stats = getattr(step, "_tensor_stats", None)
        if stats and key in stats:
            s = stats[key]
            return s["mean"].float(), s["std"].float(), float(getattr(step, "eps", 1e-8))
    raise SystemExit(f"no normalisation statistics for {key!r} in the checkpoint's processors")


class Exported(torch.nn.Module):
    def __init__(self, policy, pre, post, image_key):
        super().__init__()
        self.model = policy.model
        m, s, e = step_stats(pre, image_key)
        self.register_buffer("img_mean", m.reshape(-1, 1, 1))
        self.register_buffer("img_den", (s + e).reshape(-1, 1, 1))
        m, s, e = step_stats(pre, "observation.state")
        self.register_buffer("state_mean", m)
        self.register_buffer("state_den", s + e)
        m, s, _ = step_stats(post, "action")
        self.register_buffer("act_mean", m)
        self.register_buffer("act_std", s)

    def forward(self, image, proprio):
        state = (proprio[:, -1, :] - self.state_mean) / self.state_den
        img = (image - self.img_mean) / self.img_den
        actions = self.model({"observation.state": state, "observation.images": [img]})[0]
        return actions * self.act_std + self.act_mean


def inputs(k, s):
    """The k-th reference input: a patterned image and a state, both reproducible anywhere."""
    i = np.arange(s * s * 3, dtype=np.int64)
    rgb = ((i * 7919 + k * 104729) % 256).astype(np.uint8).reshape(s, s, 3)
    state = np.sin(np.arange(29, dtype=np.float32) * 0.3 + k).astype(np.float32) * 0.5
    return rgb, state


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("pretrained")
    ap.add_argument("out")
    ap.add_argument("--references", type=int, default=3)
    a = ap.parse_args()

    from lerobot.configs.policies import PreTrainedConfig
    from lerobot.policies.factory import get_policy_class, make_pre_post_processors

    config = PreTrainedConfig.from_pretrained(a.pretrained)
    if config.type != "act":
        sys.exit(f"{a.pretrained}: a {config.type} policy; this exporter takes ACT")
    images = [k for k, f in config.input_features.items() if str(getattr(f.type, "name", f.type)) == "VISUAL"]
    if len(images) != 1:
        sys.exit(f"{a.pretrained}: {len(images)} image features {images}; ASA's ONNX host feeds one (the head)")
    image_key = images[0]
    _, h, w = config.input_features[image_key].shape
    if h != w:
        sys.exit(f"{a.pretrained}: {image_key} is {h}x{w}; ASA's ONNX host feeds square frames")
    if tuple(config.output_features["action"].shape) != (29,):
        sys.exit(f"{a.pretrained}: the action is {list(config.output_features['action'].shape)}, not 29-D")
    policy = get_policy_class("act").from_pretrained(a.pretrained)
    policy.eval()
    over = {"device_processor": {"device": "cpu"}}
    pre, post = make_pre_post_processors(
        policy.config, pretrained_path=a.pretrained, preprocessor_overrides=over, postprocessor_overrides=over
    )
    net = Exported(policy, pre, post, image_key).eval()
    s = h
    dummy = (torch.zeros(1, 3, s, s), torch.zeros(1, 1, 29))
    torch.onnx.export(
        net, dummy, a.out, input_names=["image", "proprio"], output_names=["actions"], opset_version=17, dynamo=False
    )
    k = int(config.chunk_size)
    sidecar = {
        "inputs": {"image": "image", "proprio": "proprio"},
        "outputs": {"actions": "actions"},
        "image_size": int(s),
        "proprio_history": 1,
        "chunk_length": k,
        "deploy": {"execute": int(min(config.n_action_steps, k)), "history_length": 0},
    }
    side = a.out[: -len(".onnx")] + ".json" if a.out.endswith(".onnx") else a.out + ".json"
    with open(side, "w") as f:
        json.dump(sidecar, f, indent=2)

    import onnxruntime as ort

    sess = ort.InferenceSession(a.out, providers=["CPUExecutionProvider"])
    refs, worst = [], 0.0
    with torch.no_grad():
        for r in range(a.references):
            rgb, state = inputs(r, s)
            image = torch.from_numpy(rgb).permute(2, 0, 1).float().div(255.0).unsqueeze(0)
            batch = pre({image_key: image, "observation.state": torch.from_numpy(state).unsqueeze(0)})
            chunk = policy.predict_action_chunk(batch)
            lerobot = torch.stack([post(chunk[:, i, :]) for i in range(chunk.shape[1])], dim=1)[0].numpy()
            onnx = sess.run(None, {"image": image.numpy(), "proprio": state.reshape(1, 1, 29)})[0][0]
            worst = max(worst, float(np.abs(onnx - lerobot).max()))
            refs.append({"k": r, "state": state.tolist(), "lerobot_actions": lerobot.reshape(-1).tolist()})
    ref_path = a.out[: -len(".onnx")] + ".reference.json" if a.out.endswith(".onnx") else a.out + ".reference.json"
    with open(ref_path, "w") as f:
        json.dump({"image_formula": "((i * 7919 + k * 104729) % 256) for i in 0..S*S*3", "image_size": int(s),
                   "chunk_length": k, "references": refs, "onnxruntime_vs_lerobot_max_abs": worst}, f)
    print(json.dumps({"onnx": a.out, "sidecar": side, "references": ref_path, "chunk_length": k,
                      "image_size": int(s), "onnxruntime_vs_lerobot_max_abs": worst}))


if __name__ == "__main__":
    main()
