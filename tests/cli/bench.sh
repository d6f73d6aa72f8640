#!/usr/bin/env bash
# `eigenpack bench`: the --json form prints one object per line with the documented keys for
# every case, the bake line carries its rates, and a bad backend fails naming it.
set -uo pipefail
eigenpack=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0

"$eigenpack" bench --json --width 64 --height 48 --cell 10 --k 3 --views 2 --seconds 0.01 --bandwidth-mib 16 \
  --backends cpu cpu-scalar --storage fp16 fp32 --output rgba8 float --bake --bake-views 20 --bake-cells 4 \
  > "$tmp/out.jsonl" 2> "$tmp/err.txt" || { echo "FAIL: bench exited non-zero: $(cat "$tmp/err.txt")"; exit 1; }
python3 - "$tmp/out.jsonl" <<'PY' || fail=1
import json, sys
lines = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
keys = ["backend", "width", "height", "cell", "k", "storage", "fps", "ms_per_frame", "bytes_per_frame", "bandwidth_fraction"]
cases = [l for l in lines if l["backend"].startswith("cpu-")]
assert len(cases) == 8, f"expected 2 backends x 2 storages x 2 outputs = 8 cases, got {len(cases)}"
for c in cases:
    missing = [k for k in keys if k not in c]
    assert not missing, f"missing {missing} in {c}"
    assert c["width"] == 64 and c["height"] == 48 and c["cell"] == 10 and c["k"] == 3, c
    assert c["fps"] > 0 and abs(c["ms_per_frame"] * c["fps"] - 1000) < 1e-6 * 1000, c
    assert c["bytes_per_frame"] > 64 * 48 * 4 * 4 * (2 if c["storage"] == "fp16" else 4) / 1.01, c
assert {c["storage"] for c in cases} == {"fp16", "fp32"}
assert any(l["backend"] == "memory-read" and l["read_bandwidth_gbs"] > 0 for l in lines)
bake = [l for l in lines if l["backend"] == "bake-cpu"]
assert len(bake) == 1 and bake[0]["gemm_gflops"] > 0 and bake[0]["mean_k"] == 3, bake
PY

if "$eigenpack" bench --backends nope --width 64 --height 48 --seconds 0.01 --bandwidth-mib 16 > "$tmp/bad.txt" 2>&1; then
  echo "FAIL: an unknown backend was accepted"; fail=1
elif ! grep -q "unknown backend 'nope'" "$tmp/bad.txt"; then
  echo "FAIL (message): $(cat "$tmp/bad.txt")"; fail=1
fi
exit $fail
