#!/usr/bin/env bash
# bake --alpha separate end to end: with every component it reconstructs RGB and alpha (near)
# exactly; under a byte budget it keeps alpha (eval's alpha figures) where --alpha drop does not,
# and --alpha-weight / per-channel / --render-stream misuse are one-line errors.
set -euo pipefail
source "$(dirname "$0")/lib/common.bash" "$@"

tiny_project "$tmp/tiny.json" 32 12 36 28 \
  '{ "cell_size": 10, "storage": "fp16", "budget": { "mode": "explained-variance", "explained_variance": 0.99 } }'
"$eigenpack" render "$tmp/tiny.json" -o "$tmp/views" > /dev/null 2>&1

for w in 0 0.5; do
  "$eigenpack" bake "$tmp/views" -o "$tmp/full$w.epk" --k 100000 --max-k 100000 --storage fp32 \
    --alpha separate --alpha-weight $w > "$tmp/full$w.txt" 2>&1
  grep -q "joint RGBA, alpha separate" "$tmp/full$w.txt"
  "$eigenpack" eval "$tmp/full$w.epk" --views "$tmp/views" --json > "$tmp/full$w.json" 2>/dev/null
done
"$eigenpack" bake "$tmp/views" -o "$tmp/sep.epk" --bytes 20000 --alpha separate > /dev/null 2>&1
"$eigenpack" eval "$tmp/sep.epk" --views "$tmp/views" --json > "$tmp/sep.json" 2>/dev/null
"$eigenpack" bake "$tmp/views" -o "$tmp/drop.epk" --bytes 20000 --alpha drop > /dev/null 2>&1
"$eigenpack" eval "$tmp/drop.epk" --views "$tmp/views" --json > "$tmp/drop.json" 2>/dev/null

expect_error() { # expect_error TEXT COMMAND...
  local text=$1
  shift
  if "$@" > "$tmp/err.txt" 2>&1; then
    echo "expected failure: $*"
    exit 1
  fi
  grep -q -- "$text" "$tmp/err.txt" || { cat "$tmp/err.txt"; exit 1; }
}
expect_error "alpha-weight must be >= 0" "$eigenpack" bake "$tmp/views" -o "$tmp/x.epk" --alpha separate --alpha-weight -1
expect_error "joint RGBA" "$eigenpack" bake "$tmp/views" -o "$tmp/x.epk" --alpha separate --channels per-channel
expect_error "render-stream" "$eigenpack" bake "$tmp/tiny.json" -o "$tmp/x.epk" --alpha separate --render-stream
test ! -e "$tmp/x.epk"

python3 - "$tmp" <<'PY'
import json, os, sys
tmp = sys.argv[1]
for w in ("0", "0.5"):
    full = json.load(open(f"{tmp}/full{w}.json"))
    # Renders stored as half EXR: "exact" at half precision of the input.
    assert full["psnr_worst"] is None or full["psnr_worst"] > 80, (w, full["psnr_worst"])
    a = full["alpha"]
    assert a["max_error"] < 1e-3 and a["coverage_agreement"] == 1.0, (w, a)
sep = json.load(open(f"{tmp}/sep.json"))
drop = json.load(open(f"{tmp}/drop.json"))
assert sep["pack_bytes"] <= 20000 and sep["pack_bytes"] == os.path.getsize(f"{tmp}/sep.epk")
assert sep["alpha"]["psnr"] > drop["alpha"]["psnr"] + 10, (sep["alpha"], drop["alpha"])
assert sep["alpha"]["coverage_agreement"] > 0.95, sep["alpha"]
print("ok", sep["psnr"], sep["alpha"], drop["psnr"])
PY
