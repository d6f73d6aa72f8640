#!/usr/bin/env bash
# bake --render-stream: rendering band by band into the streaming bake gives the same pack file,
# byte for byte, as baking the project's renders held in memory (plain and with a global --bytes
# budget, bands of one and of two cell rows), prints the stage times and the peak band memory,
# and rejects an image folder and a bad band height naming the problem.
set -euo pipefail
source "$(dirname "$0")/lib/common.bash" "$@"

tiny_project "$tmp/tiny.json" 32 8 36 28 \
  '{ "cell_size": 5, "storage": "fp16", "budget": { "mode": "explained-variance", "explained_variance": 0.99 } }' \
  '"render": { "jitter": true }'

"$eigenpack" bake "$tmp/tiny.json" -o "$tmp/memory.epk" > /dev/null 2>&1
"$eigenpack" bake "$tmp/tiny.json" --render-stream -o "$tmp/stream.epk" > "$tmp/stream.txt" 2>&1
cmp "$tmp/memory.epk" "$tmp/stream.epk" || { echo "FAIL: the streamed pack differs"; exit 1; }
grep -q "stream   6 bands of 5 rows: render" "$tmp/stream.txt" || { cat "$tmp/stream.txt"; echo "FAIL: no stage line"; exit 1; }
# 2 bands x 24 views x 36 x 5 px x 16 bytes = 138 kB
grep -q "peak band memory 138.24 kB" "$tmp/stream.txt" || { cat "$tmp/stream.txt"; echo "FAIL: no peak band memory"; exit 1; }

"$eigenpack" bake "$tmp/tiny.json" --render-stream --band-cells 2 -o "$tmp/stream2.epk" > /dev/null 2>&1
cmp "$tmp/memory.epk" "$tmp/stream2.epk" || { echo "FAIL: bands of two cell rows differ"; exit 1; }

# A global budget runs on the finished model: the same after a streamed bake.
"$eigenpack" bake "$tmp/tiny.json" --bytes 30000 --rd-max-k 8 -o "$tmp/memory_b.epk" > /dev/null 2>&1
"$eigenpack" bake "$tmp/tiny.json" --render-stream --bytes 30000 --rd-max-k 8 -o "$tmp/stream_b.epk" > "$tmp/b.txt" 2>&1
cmp "$tmp/memory_b.epk" "$tmp/stream_b.epk" || { echo "FAIL: the budgeted streamed pack differs"; exit 1; }
size=$(stat -c %s "$tmp/stream_b.epk")
[ "$size" -le 30000 ] || { echo "FAIL: --bytes 30000 gave $size bytes"; exit 1; }

mkdir -p "$tmp/views"
if "$eigenpack" bake "$tmp/views" --render-stream -o "$tmp/x.epk" > "$tmp/err.txt" 2>&1; then
    echo "FAIL: --render-stream accepted an image folder"; exit 1
fi
grep -q "views: --render-stream renders a project: give its project file" "$tmp/err.txt" || { cat "$tmp/err.txt"; exit 1; }
if "$eigenpack" bake "$tmp/tiny.json" --render-stream --band-cells 0 -o "$tmp/x.epk" > "$tmp/err.txt" 2>&1; then
    echo "FAIL: --band-cells 0 accepted"; exit 1
fi
grep -q "band-cells must be at least 1" "$tmp/err.txt" || { cat "$tmp/err.txt"; exit 1; }
echo ok
