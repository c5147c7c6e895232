"""A small ONNX policy for ASA's in-process host (`--policy onnx:PATH`), built with `onnx.helper`
(random weights: what it does is not the point, that it loads, runs and matches onnxruntime is).

Writes OUT/policy.onnx, its sidecar OUT/policy.json (asa_policy::onnx), and onnxruntime's
outputs for fixed inputs as OUT/reference.json, so the Rust side can check its runtime.
Usage: make_onnx_policy.py OUT_DIR
"""

import json
import sys
from pathlib import Path

import numpy as np
import onnx
import onnxruntime as ort
from onnx import TensorProto as T
from onnx import helper as h
from onnx import numpy_helper as nh

S, H, D, K, HIDDEN = 224, 6, 29, 30, 64


def weight(rng, name, *shape, scale=None):
    fan_in = int(np.prod(shape[1:])) if len(shape) > 1 else shape[0]
    s = scale if scale is not None else (2.0 / fan_in) ** 0.5
    return nh.from_array((rng.standard_normal(shape) * s).astype(np.float32), name)


def build():
    rng = np.random.default_rng(0)
    inits = [
        weight(rng, "c1_w", 8, 3, 16, 16), weight(rng, "c1_b", 8, scale=0.1),
        weight(rng, "emb", 8, 8, scale=1.0),
        weight(rng, "fc1_w", HIDDEN, 8 * 14 * 14 + H * D + 8), weight(rng, "fc1_b", HIDDEN, scale=0.1),
        weight(rng, "fc2_w", K * D + 1, HIDDEN, scale=0.01), weight(rng, "fc2_b", K * D + 1, scale=0.01),
        nh.from_array(np.array([0], np.int64), "s0"), nh.from_array(np.array([K * D], np.int64), "sa"),
        nh.from_array(np.array([K * D + 1], np.int64), "sb"), nh.from_array(np.array([1], np.int64), "ax1"),
        nh.from_array(np.array([-1, K, D], np.int64), "act_shape"),
    ]
    nodes = [
        h.make_node("Conv", ["image", "c1_w", "c1_b"], ["c1"], kernel_shape=[16, 16], strides=[16, 16]),
        h.make_node("Relu", ["c1"], ["r1"]),
        h.make_node("Flatten", ["r1"], ["f_img"], axis=1),
        h.make_node("Flatten", ["proprio"], ["f_pro"], axis=1),
        h.make_node("Gather", ["emb", "task"], ["f_task"], axis=0),
        h.make_node("Concat", ["f_img", "f_pro", "f_task"], ["feat"], axis=1),
        h.make_node("Gemm", ["feat", "fc1_w", "fc1_b"], ["g1"], transB=1),
        h.make_node("Relu", ["g1"], ["h1"]),
        h.make_node("Gemm", ["h1", "fc2_w", "fc2_b"], ["g2"], transB=1),
        h.make_node("Slice", ["g2", "s0", "sa", "ax1"], ["a_flat"]),
        h.make_node("Reshape", ["a_flat", "act_shape"], ["actions"]),
        h.make_node("Slice", ["g2", "sa", "sb", "ax1"], ["s_raw"]),
        h.make_node("Sigmoid", ["s_raw"], ["score"]),
    ]
    g = h.make_graph(
        nodes, "asa_test_policy",
        [h.make_tensor_value_info("image", T.FLOAT, [1, 3, S, S]),
         h.make_tensor_value_info("proprio", T.FLOAT, [1, H, D]),
         h.make_tensor_value_info("task", T.INT32, [1])],
        [h.make_tensor_value_info("actions", T.FLOAT, [1, K, D]), h.make_tensor_value_info("score", T.FLOAT, [1, 1])],
        inits)
    m = h.make_model(g, opset_imports=[h.make_opsetid("", 17)], producer_name="asa-tests")
    m.ir_version = 8
    onnx.checker.check_model(m, full_check=True)
    return m


def main(out):
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    onnx.save(build(), out / "policy.onnx")
    (out / "policy.json").write_text(json.dumps({
        "inputs": {"image": "image", "proprio": "proprio", "subtask": "task"},
        "outputs": {"actions": "actions", "cognitive": "score"},
        "image_size": S, "proprio_history": H}))
    rgb = ((np.arange(S * S * 3, dtype=np.int64) * 7919) % 256).astype(np.uint8)
    proprio = np.sin(np.arange(H * D, dtype=np.float32) * 0.1).reshape(1, H, D).astype(np.float32)
    image = (rgb.reshape(S, S, 3).astype(np.float32) / 255.0).transpose(2, 0, 1)[None].copy()
    s = ort.InferenceSession(str(out / "policy.onnx"), providers=["CPUExecutionProvider"])
    actions, score = s.run(None, {"image": image, "proprio": proprio, "task": np.array([1], np.int32)})
    (out / "reference.json").write_text(json.dumps({
        "rgb_formula": "(i * 7919) % 256 for i in 0..S*S*3", "proprio": proprio.reshape(-1).tolist(), "subtask": 1,
        "actions": actions.reshape(-1).tolist(), "score": float(score.reshape(-1)[0]), "onnxruntime": ort.__version__}))


if __name__ == "__main__":
    main(sys.argv[1])
