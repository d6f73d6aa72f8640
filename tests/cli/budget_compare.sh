#!/usr/bin/env bash
# Rate-distortion budgets and the comparison, end to end on a tiny phantom:
# bake --bytes N gives a quantised (v2 or later) pack of at most N bytes; bake --target-psnr reaches the PSNR eval
# measures (within half a dB of the prediction); report --compare writes compare.csv with the
# agreed columns and a row per codec and pack point.
set -euo pipefail
source "$(dirname "$0")/lib/common.bash" "$@"

tiny_project "$tmp/tiny.json" 32 12 40 32 '{ "cell_size": 5, "storage": "fp16" }'
"$eigenpack" render "$tmp/tiny.json" -o "$tmp/views" > /dev/null 2>&1

"$eigenpack" bake "$tmp/views" -o "$tmp/b.epk" --bytes 60000 --rd-max-k 16 > "$tmp/b.txt" 2>&1
size=$(stat -c %s "$tmp/b.epk")
[ "$size" -le 60000 ] || { echo "FAIL: --bytes 60000 gave $size bytes"; exit 1; }
"$eigenpack" info "$tmp/b.epk" --json | python3 -c 'import json,sys; assert json.load(sys.stdin)["format_version"] >= 2' || { echo "FAIL: not a quantised (v2 or later) pack"; exit 1; }

"$eigenpack" bake "$tmp/views" -o "$tmp/p.epk" --target-psnr 38 --rd-max-k 16 > "$tmp/p.txt" 2>&1
"$eigenpack" eval "$tmp/p.epk" --views "$tmp/views" --json > "$tmp/p.json" 2>/dev/null
python3 - "$tmp/p.json" <<'PY'
import json, math, sys
j = json.load(open(sys.argv[1]))
overall = j["psnr_overall"]
assert overall > 37.5, f"target 38 dB, measured {overall}"
PY

# Mutually exclusive budgets are refused, naming both flags.
if "$eigenpack" bake "$tmp/views" -o "$tmp/x.epk" --bytes 1000 --target-psnr 30 > "$tmp/x.txt" 2>&1; then
  echo "FAIL: --bytes with --target-psnr accepted"; exit 1
fi
grep -q -- "--bytes and --target-psnr" "$tmp/x.txt" || { echo "FAIL: message"; cat "$tmp/x.txt"; exit 1; }

"$eigenpack" report "$tmp/views" -o "$tmp/cmp" --compare --project "$tmp/tiny.json" --compare-max-k 16 \
  --thesis-cell 10 --thesis-k 2 4 --budgets-mb 0.05 0.1 --novel-views 4 \
  --video av1 hevc --video-gop 1 4 --video-av1-crf 40 --video-hevc-crf 28 > "$tmp/cmp.txt" 2>&1 \
  || { cat "$tmp/cmp.txt"; exit 1; }
head -1 "$tmp/cmp/compare.csv" | grep -qx "method,params,bytes,psnr_db,ssim,player_bytes,access_frames"
for m in astc bc1 jpg webp thesis joint-fp16 rd-v2; do
  grep -q "^$m," "$tmp/cmp/compare.csv" || { echo "FAIL: no $m row"; cat "$tmp/cmp/compare.csv"; exit 1; }
done
# Video rows (ffmpeg on PATH), or one line saying what is missing; every row has 7 fields and a
# player memory; packs, ASTC and all-intra video show a view by decoding one frame.
if command -v ffmpeg > /dev/null; then
  for m in av1-intra av1-gop4 hevc-intra hevc-gop4; do
    grep -q "^$m," "$tmp/cmp/compare.csv" || grep -q "$m.*skipped\|${m%%-*} skipped" "$tmp/cmp.txt" \
      || { echo "FAIL: no $m row and no message"; cat "$tmp/cmp.txt"; exit 1; }
  done
fi
python3 - "$tmp/cmp/compare.csv" <<'PY'
import csv, sys
for r in csv.DictReader(open(sys.argv[1])):
    assert None not in r and len(r) == 7, r
    assert int(r["player_bytes"]) > 0, r
    gop = r["method"].split("-gop")
    assert int(r["access_frames"]) == (int(gop[1]) if len(gop) == 2 else 1), r
PY
test -s "$tmp/cmp/compare_psnr.svg"
test -s "$tmp/cmp/seams_zoom.png"
grep -q "Novel views" "$tmp/cmp/compare.md"
# The packs are RGB only by default, as the codecs are; with alpha kept the same thesis pack
# (per channel, fixed k) has more bytes: its alpha blocks are stored.
grep -q "Packs: RGB only" "$tmp/cmp/compare.md" || { echo "FAIL: no RGB-only note"; exit 1; }
"$eigenpack" report "$tmp/views" -o "$tmp/cmp-rgba" --compare --no-codecs --no-video --project "$tmp/tiny.json" --compare-max-k 16 \
  --thesis-cell 10 --thesis-k 2 --budgets-mb 0.05 --novel-views 0 --compare-alpha keep > "$tmp/cmp-rgba.txt" 2>&1 \
  || { cat "$tmp/cmp-rgba.txt"; exit 1; }
grep -q "Packs: RGBA" "$tmp/cmp-rgba/compare.md" || { echo "FAIL: no RGBA note"; exit 1; }
rgb=$(grep "^thesis,10px per-channel k=2 " "$tmp/cmp/compare.csv" | cut -d, -f3)
rgba=$(grep "^thesis,10px per-channel k=2 " "$tmp/cmp-rgba/compare.csv" | cut -d, -f3)
[ -n "$rgb" ] && [ -n "$rgba" ] && [ "$rgba" -gt "$rgb" ] || { echo "FAIL: thesis bytes RGB $rgb, RGBA $rgba"; exit 1; }
echo ok
