#!/usr/bin/env bash
# The lab loop with LeRobot, run for real on this machine's CPU:
#   asa collect -> asa export -> lerobot-train (ACT) -> asa policy serve --lerobot -> asa eval,
# and the same ACT exported to ONNX (scripts/lerobot_act_to_onnx.py) and run in-process by
# `asa eval --policy onnx:`, beside `asa train`'s policy on the same data and trials.
# Prints what each step gave and writes WORK/summary.json.
#
# Usage: scripts/lerobot_loop.sh [WORK]   (default: lerobot-loop; an earlier WORK is replaced)
# Settings (environment): ASA (the asa binary; default: target/release/asa, built if missing),
#   EPISODES (20), STEPS (lerobot-train steps, 3000), TRIALS (per config, 10), EVAL_SEED (30000),
#   RANDOMIZATION (tight), IMAGE_SIZE (the export's frames, 96), ASA_TRAIN (1: also asa train),
#   ASA_TRAIN_STEPS (asa train's steps; default: its recipe's).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
WORK=$(realpath -m "${1:-lerobot-loop}")
EPISODES=${EPISODES:-20} STEPS=${STEPS:-3000} TRIALS=${TRIALS:-10} EVAL_SEED=${EVAL_SEED:-30000}
RANDOMIZATION=${RANDOMIZATION:-tight} IMAGE_SIZE=${IMAGE_SIZE:-96} ASA_TRAIN=${ASA_TRAIN:-1}
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-/tmp/asa-runtime-$(id -u)} HF_HUB_OFFLINE=1 HF_DATASETS_OFFLINE=1
mkdir -p -m 700 "$XDG_RUNTIME_DIR"
cd "$root"
bash scripts/setup.sh lerobot
PY="$root/.venv-lerobot/bin/python"
if [ -z "${ASA:-}" ]; then
  ASA="$root/target/release/asa"
  [ -x "$ASA" ] || { (cd client_web && npm run --silent build) && cargo build --release --locked -p asa-server --bin asa; }
fi
rm -rf "$WORK"; mkdir -p "$WORK"; cd "$WORK"
say() { printf '\n== %s\n' "$*"; }
clock() { date +%s; }

say "collect: $EPISODES croissant_search episodes by the scripted expert ($RANDOMIZATION)"
t=$(clock)
"$ASA" collect --task croissant_search --episodes "$EPISODES" --seed 6000 --randomization "$RANDOMIZATION" \
  --data data > collect.log 2>&1
collect_s=$(( $(clock) - t )); tail -n 1 collect.log

say "export: LeRobot v3.0 at $IMAGE_SIZE px"
t=$(clock)
"$ASA" export --data data --out dataset --image-size "$IMAGE_SIZE" > export.log 2>&1
export_s=$(( $(clock) - t )); head -n 1 export.log

say "lerobot-train --policy.type=act: $STEPS steps on the CPU"
t=$(clock)
"$root/.venv-lerobot/bin/lerobot-train" --dataset.repo_id=local/asa --dataset.root="$WORK/dataset" \
  --policy.type=act --policy.device=cpu --policy.push_to_hub=false --policy.pretrained_backbone_weights=null \
  --policy.chunk_size=30 --policy.n_action_steps=10 --policy.dim_model=256 --policy.dim_feedforward=1024 \
  --policy.n_encoder_layers=2 --policy.n_decoder_layers=1 --policy.use_vae=false \
  --steps="$STEPS" --batch_size=8 --num_workers=0 --save_freq="$STEPS" --log_freq=100 \
  --wandb.enable=false --output_dir="$WORK/act" > train_act.log 2>&1
act_s=$(( $(clock) - t )); grep -o 'step:[0-9K]* .*loss:[0-9.]*' train_act.log | tail -n 1 || true
ckpt="$WORK/act/checkpoints/last/pretrained_model"

if [ "$ASA_TRAIN" = 1 ]; then
  say "asa train on the same dataset (its default recipe)"
  t=$(clock)
  "$ASA" train --dataset dataset --out asa_policy --task croissant_search ${ASA_TRAIN_STEPS:+--steps "$ASA_TRAIN_STEPS"} \
    > train_asa.log 2>&1
  asa_train_s=$(( $(clock) - t )); tail -n 1 train_asa.log
fi

# How the ACT is deployed, on both paths: its n_action_steps of each chunk, no history (ACT reads
# the present alone), the rest ASA's recipe (the ONNX sidecar's deploy block says the same).
printf '{"execute": 10, "history_length": 0}\n' > act_deploy.json

say "the ACT hosted by asa policy serve --lerobot, driven by asa eval"
"$ASA" policy serve --lerobot "$ckpt" --python "$PY" --port 0 > serve.log 2>&1 &
server=$!
trap 'kill $server 2>/dev/null || true' EXIT
for _ in $(seq 120); do grep -q '^serving ws://' serve.log && break; sleep 1; done
url=$(grep -o '^serving ws://[^ ]*' serve.log | cut -d' ' -f2)
[ -n "$url" ] || { cat serve.log; exit 1; }
"$ASA" eval --task croissant_search --policy "$url" --deploy act_deploy.json --trials "$TRIALS" \
  --seed "$EVAL_SEED" --randomization "$RANDOMIZATION" --json > eval_served.json 2> eval_served.log
kill $server; trap - EXIT

say "the same ACT in ONNX, run in-process by rten"
"$PY" "$root/scripts/lerobot_act_to_onnx.py" "$ckpt" act.onnx > onnx.json 2> onnx.log
cat onnx.json
(cd "$root" && ASA_LEROBOT_ONNX="$WORK/act.onnx" cargo test --locked -p asa-policy --test lerobot_onnx \
  -- --ignored --nocapture 2>&1 | grep -E 'rten vs|test result' | tee "$WORK/rten_check.log")
"$ASA" eval --task croissant_search --policy onnx:act.onnx --trials "$TRIALS" --seed "$EVAL_SEED" \
  --randomization "$RANDOMIZATION" --json > eval_onnx.json 2> eval_onnx.log
if [ "$ASA_TRAIN" = 1 ]; then
  "$ASA" eval --task croissant_search --policy model:asa_policy --trials "$TRIALS" --seed "$EVAL_SEED" \
    --randomization "$RANDOMIZATION" --json > eval_asa.json 2> eval_asa.log
fi

"$PY" - "$WORK" "$collect_s" "$export_s" "$act_s" "${asa_train_s:-}" <<'PY'
import json, os, sys
work, collect_s, export_s, act_s, asa_s = sys.argv[1:]
def ev(name):
    p = os.path.join(work, name)
    if not os.path.exists(p):
        return None
    r = json.load(open(p))
    r = r[0] if isinstance(r, list) else r
    return {k: r.get(k) for k in ("trials", "successes", "success_rate", "success_ci95", "inference")}
out = {"collect_s": int(collect_s), "export_s": int(export_s), "lerobot_train_s": int(act_s),
       "asa_train_s": int(asa_s) if asa_s else None, "onnx": json.load(open(os.path.join(work, "onnx.json"))),
       "eval": {"lerobot_served": ev("eval_served.json"), "lerobot_onnx": ev("eval_onnx.json"), "asa_train": ev("eval_asa.json")}}
json.dump(out, open(os.path.join(work, "summary.json"), "w"), indent=2)
print(json.dumps(out, indent=2))
PY
