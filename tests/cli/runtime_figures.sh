#!/usr/bin/env bash
# info and eval report what a pack costs the runtime players: the GPU bytes are the texture plan's,
# memory_to_file is (GPU + CPU) / file, a pack with more components reads more per frame and is
# modelled slower on every device class, and the text output names the measured/modelled lines.
set -euo pipefail
source "$(dirname "$0")/lib/common.bash" "$@"

tiny_project "$tmp/tiny.json" 32 12 36 28 \
  '{ "cell_size": 10, "storage": "fp16", "budget": { "mode": "fixed-k", "k": 2 } }'
"$eigenpack" render "$tmp/tiny.json" -o "$tmp/views" > /dev/null 2>&1
"$eigenpack" bake "$tmp/views" -o "$tmp/k2.epk" --k 2 > /dev/null 2>&1
"$eigenpack" bake "$tmp/views" -o "$tmp/k8.epk" --k 8 > /dev/null 2>&1
"$eigenpack" info "$tmp/k2.epk" --json > "$tmp/k2.json"
"$eigenpack" info "$tmp/k8.epk" --json > "$tmp/k8.json"
"$eigenpack" eval "$tmp/k8.epk" --views "$tmp/views" --json > "$tmp/eval.json" 2>/dev/null
"$eigenpack" info "$tmp/k8.epk" > "$tmp/info.txt"
grep -q "^runtime  player textures" "$tmp/info.txt"
grep -q "x the file" "$tmp/info.txt"
grep -q "mid-range phone" "$tmp/info.txt"

python3 - "$tmp" <<'PY'
import json, os, sys
tmp = sys.argv[1]
k2 = json.load(open(os.path.join(tmp, "k2.json")))["runtime"]
k8 = json.load(open(os.path.join(tmp, "k8.json")))["runtime"]
ev = json.load(open(os.path.join(tmp, "eval.json")))["runtime"]
for r, name in ((k2, "k2.epk"), (k8, "k8.epk")):
    assert r["file_bytes"] == os.path.getsize(os.path.join(tmp, name)), r
    assert r["gpu_bytes"] > 0 and r["cpu_bytes"] > 0 and r["bytes_per_frame"] > 0, r
    ratio = (r["gpu_bytes"] + r["cpu_bytes"]) / r["file_bytes"]
    assert abs(ratio - r["memory_to_file"]) < 1e-9, (ratio, r["memory_to_file"])
    assert r["gpu_format"] in ("fp16", "snorm8", "nibble4") and r["other_format"]["gpu_format"] != r["gpu_format"], r
    assert r["measured"] is None, "measured only with --player-bench"
assert k8["bytes_per_frame"] > k2["bytes_per_frame"], (k2["bytes_per_frame"], k8["bytes_per_frame"])
for a, b in zip(k2["modelled"], k8["modelled"]):
    assert a["device"] == b["device"] and b["ms"] > a["ms"], (a, b)
assert ev == k8, "eval and info report the same runtime figures"
PY
echo "runtime figures: ok"
