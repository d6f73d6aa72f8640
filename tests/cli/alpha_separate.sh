#!/usr/bin/env bash
# bake --alpha separate end to end: with every component it reconstructs RGB and alpha (near)
# exactly (weight 0: alpha fitted on every RGB component's scores, which span the few views);
# under a byte budget it keeps alpha (eval's alpha figures) where --alpha drop does not; a
# project's bake.alpha "separate" is the flag's, rendered in memory or in bands (the same bytes);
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
expect_error "needs joint-rgba" "$eigenpack" bake "$tmp/views" -o "$tmp/x.epk" --alpha separate --channels per-channel
expect_error "render-stream" "$eigenpack" bake "$tmp/tiny.json" -o "$tmp/x.epk" --alpha separate --alpha-weight 0.5 --render-stream
expect_error "alpha-weight needs --alpha separate" "$eigenpack" bake "$tmp/views" -o "$tmp/x.epk" --alpha-weight 0.5
test ! -e "$tmp/x.epk"

# The project setting: rendered in memory, rendered in bands and the flag on the same project
# give one file.
python3 - "$tmp/tiny.json" "$tmp/tiny-separate.json" <<'PY'
import json, sys
p = json.load(open(sys.argv[1]))
p["bake"]["alpha"] = "separate"
json.dump(p, open(sys.argv[2], "w"))
PY
"$eigenpack" bake "$tmp/tiny-separate.json" -o "$tmp/p-mem.epk" --bytes 20000 > "$tmp/p-mem.txt" 2>&1
grep -q "joint RGBA, alpha separate" "$tmp/p-mem.txt"
"$eigenpack" bake "$tmp/tiny-separate.json" -o "$tmp/p-stream.epk" --bytes 20000 --render-stream > /dev/null 2>&1
"$eigenpack" bake "$tmp/tiny.json" -o "$tmp/p-flag.epk" --bytes 20000 --alpha separate > /dev/null 2>&1
cmp "$tmp/p-mem.epk" "$tmp/p-stream.epk"
cmp "$tmp/p-mem.epk" "$tmp/p-flag.epk"
"$eigenpack" bake "$tmp/tiny.json" -o "$tmp/p-keep.epk" --bytes 20000 > /dev/null 2>&1
! cmp -s "$tmp/p-mem.epk" "$tmp/p-keep.epk"

python3 - "$tmp" <<'PY'
import json, os, sys
tmp = sys.argv[1]
for w in ("0", "0.5"):
    full = json.load(open(f"{tmp}/full{w}.json"))
    # Renders stored as half EXR: "exact" at half precision of the input.
    assert full["psnr_worst"] is None or full["psnr_worst"] > 80, (w, full["psnr_worst"])
    a = full["alpha"]
    if w == "0":  # alpha is the fit on the RGB components' scores: near, not exactly, the views'
        assert a["psnr"] > 60 and a["max_error"] < 0.02 and a["coverage_agreement"] == 1.0, (w, a)
    else:
        assert a["max_error"] < 1e-3 and a["coverage_agreement"] == 1.0, (w, a)
sep = json.load(open(f"{tmp}/sep.json"))
drop = json.load(open(f"{tmp}/drop.json"))
assert sep["pack_bytes"] <= 20000 and sep["pack_bytes"] == os.path.getsize(f"{tmp}/sep.epk")
assert sep["alpha"]["psnr"] > drop["alpha"]["psnr"] + 10, (sep["alpha"], drop["alpha"])
assert sep["alpha"]["coverage_agreement"] > 0.95, sep["alpha"]
print("ok", sep["psnr"], sep["alpha"], drop["psnr"])
PY
