#!/usr/bin/env bash
# An octahedral view set end to end: a project with view_set.layout "octahedral" renders N x N
# views, the bake writes the layout into the pack (section VSET, info names it), and
# eval --novel measures held-out directions against the player's barycentric blend. Invariants:
# with every component kept the stored views come back exactly, so the player's blend of the
# pack's views equals the same blend of the exact renders on every held-out direction; a
# hemi-octahedral set renders no view below the horizon.
set -euo pipefail
source "$(dirname "$0")/lib/common.bash" "$@"

cat > "$tmp/oct.json" <<JSON
{ "format": "eigenpack-project", "version": 1, "name": "oct",
  "volume": { "phantom": { "kind": "shepp-logan", "size": 24 } },
  "transfer_function": { "preset": "ct-skin" },
  "view_set": { "layout": "octahedral", "octahedral_size": 5 },
  "image": { "width": 24, "height": 20 },
  "bake": { "cell_size": 8 } }
JSON
"$eigenpack" render "$tmp/oct.json" -o "$tmp/views" > "$tmp/render.txt" 2>&1
grep -q "25 (octahedral 5 x 5)" "$tmp/render.txt"
test -f "$tmp/views/view_0024.exr"
"$eigenpack" bake "$tmp/views" -o "$tmp/oct.epk" --k 100000 --max-k 100000 --storage fp32 > /dev/null 2>&1
"$eigenpack" info "$tmp/oct.epk" > "$tmp/info.txt"
grep -q "25 views, octahedral 5x5" "$tmp/info.txt"
grep -q "VSET" "$tmp/info.txt"
"$eigenpack" eval "$tmp/oct.epk" --views "$tmp/views" --project "$tmp/oct.json" --novel 12 --json \
  > "$tmp/eval.json" 2>/dev/null

sed -e 's/"octahedral"/"hemi-octahedral"/' "$tmp/oct.json" > "$tmp/hemi.json"
"$eigenpack" render "$tmp/hemi.json" -o "$tmp/hemi" > /dev/null 2>&1

python3 - "$tmp" <<'PY'
import json, sys
tmp = sys.argv[1]
e = json.load(open(f"{tmp}/eval.json"))
assert e["view_layout"] == "octahedral", e
assert e["views"] == 25
n = e["novel"]
assert n["directions"] == 12, n
# Every component kept: the stored views come back (near) exactly, so blending the pack's views
# is blending the exact renders.
assert e["psnr"] is None or e["psnr"] > 80, e
assert abs(n["psnr"] - n["psnr_truth_blend"]) < 0.05, n
assert 10 < n["psnr"] < 80, n
hemi = json.load(open(f"{tmp}/hemi/manifest.json"))
assert hemi["view_set"]["layout"] == "hemi-octahedral", hemi["view_set"]
els = [v["elevation_deg"] for v in hemi["views"]]
assert len(els) == 25 and min(els) > -1e-3, els
print("ok", n)
PY
