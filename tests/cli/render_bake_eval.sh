#!/usr/bin/env bash
# End to end: a tiny phantom project through render -> bake -> info -> eval -> extract.
# Invariants: a pack with every component in fp32 reconstructs the renders (near) exactly (so
# does one with alpha dropped, in fewer bytes: PSNR is on RGB); info's
# pack_bytes is the file size; a smaller budget gives a smaller pack and a lower PSNR.
set -euo pipefail
source "$(dirname "$0")/lib/common.bash" "$@"

tiny_project "$tmp/tiny.json" 32 12 36 28 \
  '{ "cell_size": 10, "storage": "fp16", "budget": { "mode": "explained-variance", "explained_variance": 0.99 } }'

"$eigenpack" render "$tmp/tiny.json" -o "$tmp/views" --sheet 9 > "$tmp/render.txt" 2>&1
test -f "$tmp/views/manifest.json"
test -f "$tmp/views/view_0035.exr"
test -f "$tmp/views/view_0035.png"
test -f "$tmp/views/contact_sheet.png"
grep -q "rendered 36 views of 36 x 28" "$tmp/render.txt"

# Every component, fp32: exact reconstruction (up to float rounding).
"$eigenpack" bake "$tmp/views" -o "$tmp/full.epk" --k 100000 --max-k 100000 --storage fp32 > /dev/null 2>&1
"$eigenpack" eval "$tmp/full.epk" --views "$tmp/views" --json > "$tmp/full.json" 2>/dev/null
# Every component with alpha dropped: RGB (what PSNR measures) still exact, fewer bytes.
"$eigenpack" bake "$tmp/views" -o "$tmp/rgb.epk" --k 100000 --max-k 100000 --storage fp32 --alpha drop > "$tmp/rgb.txt" 2>&1
grep -q "joint RGB (alpha dropped)" "$tmp/rgb.txt"
"$eigenpack" eval "$tmp/rgb.epk" --views "$tmp/views" --json > "$tmp/rgb.json" 2>/dev/null
# A budgeted fp16 pack: smaller, lower PSNR.
"$eigenpack" bake "$tmp/tiny.json" -o "$tmp/small.epk" --k 2 > /dev/null 2>&1
"$eigenpack" eval "$tmp/small.epk" --views "$tmp/views" --json > "$tmp/small.json" 2>/dev/null
"$eigenpack" info "$tmp/small.epk" --json > "$tmp/info.json"
"$eigenpack" info "$tmp/small.epk" > "$tmp/info.txt"
"$eigenpack" extract "$tmp/small.epk" --view 5 -o "$tmp/v5.png" > /dev/null
"$eigenpack" extract "$tmp/small.epk" --view 5 -o "$tmp/v5.exr" --seams band > /dev/null
test -s "$tmp/v5.png" && test -s "$tmp/v5.exr"

python3 - "$tmp" <<'PY'
import json, os, sys
tmp = sys.argv[1]
full = json.load(open(f"{tmp}/full.json"))
small = json.load(open(f"{tmp}/small.json"))
info = json.load(open(f"{tmp}/info.json"))
rgb = json.load(open(f"{tmp}/rgb.json"))
for key in ("psnr_mean", "psnr_worst", "ssim_mean", "ssim_worst", "pack_bytes", "ms_per_frame"):
    assert key in small, key
# The float renders were stored as half EXR: "exact" means at half precision of the input.
assert full["psnr_worst"] is None or full["psnr_worst"] > 90, full
assert full["ssim_worst"] > 0.9999, full
assert small["pack_bytes"] < full["pack_bytes"], (small["pack_bytes"], full["pack_bytes"])
assert rgb["psnr_worst"] is None or rgb["psnr_worst"] > 90, rgb
assert rgb["pack_bytes"] < full["pack_bytes"], (rgb["pack_bytes"], full["pack_bytes"])
assert small["psnr_mean"] < (full["psnr_mean"] or 1e9)
assert small["pack_bytes"] == os.path.getsize(f"{tmp}/small.epk")
assert info["pack_bytes"] == os.path.getsize(f"{tmp}/small.epk"), info
assert sum(info["bytes_by_section"].values()) <= info["pack_bytes"]
assert "bytes_by_section" in small and small["bytes_by_section"] == info["bytes_by_section"]
print("ok", small["psnr_mean"], small["pack_bytes"], full["pack_bytes"])
PY
