#!/usr/bin/env bash
# report --speed-style CUDA column from a cuda_bench --sweep file: fixed-k rows get the fps of
# their (width, height, cell, k) layout, explained-variance rows none; a bad file fails before
# the sweep, naming the file and the line.
set -euo pipefail
source "$(dirname "$0")/lib/common.bash" "$@"

tiny_project "$tmp/tiny.json" 24 8 40 30 '{ "cell_size": 10, "storage": "fp16" }'
"$eigenpack" render "$tmp/tiny.json" -o "$tmp/views" > /dev/null 2>&1

cat > "$tmp/sweep.jsonl" <<'JSON'
{"backend":"cuda-read","bytes":4294967296,"read_bandwidth_gbs":3000.0,"device":"Test GPU"}
{"backend":"cuda","width":40,"height":30,"cell":10,"k":2,"storage":"fp16","output":"rgba8","fps":123456.0}
{"backend":"cuda","width":40,"height":30,"cell":10,"k":4,"storage":"fp16","output":"rgba8","fps":65432.0}
{"backend":"cuda","width":40,"height":30,"cell":5,"k":2,"storage":"fp16","output":"rgba8","fps":99999.0}
JSON
"$eigenpack" report "$tmp/views" -o "$tmp/r" --cells 10 --k 2 4 8 --variance 0.99 --max-k 8 \
  --cuda-fps "$tmp/sweep.jsonl" > "$tmp/r.txt" 2>&1 || { cat "$tmp/r.txt"; exit 1; }
python3 - "$tmp/r/report.csv" <<'PY'
import csv, sys
rows = {r["budget"]: r for r in csv.DictReader(open(sys.argv[1]))}
assert float(rows["k=2"]["fps_cuda"]) == 123456.0, rows["k=2"]
assert float(rows["k=4"]["fps_cuda"]) == 65432.0, rows["k=4"]
assert float(rows["k=8"]["fps_cuda"]) == 0.0, rows["k=8"]      # no such layout in the sweep
assert float(rows["ev=0.99"]["fps_cuda"]) == 0.0, rows["ev=0.99"]
PY
grep -q "FPS CUDA (Test GPU)" "$tmp/r/report.md" || { echo "FAIL: no CUDA column"; exit 1; }
[ -s "$tmp/r/psnr_vs_fps_cuda.svg" ] || { echo "FAIL: no CUDA plot"; exit 1; }

# A broken line: the error names the file and the line, and comes before any baking.
printf '{"backend":"cuda-read"}\n{"backend":"cuda","width":40\n' > "$tmp/bad.jsonl"
if "$eigenpack" report "$tmp/views" -o "$tmp/r2" --cells 10 --k 2 --cuda-fps "$tmp/bad.jsonl" > "$tmp/bad.txt" 2>&1; then
  echo "FAIL: a broken sweep file was accepted"; exit 1
fi
grep -q "bad.jsonl" "$tmp/bad.txt" && grep -q "line 2" "$tmp/bad.txt" || { echo "FAIL: message"; cat "$tmp/bad.txt"; exit 1; }
if grep -q "PCA with up to" "$tmp/bad.txt"; then echo "FAIL: baked before reading the sweep file"; exit 1; fi
echo "PASS"
