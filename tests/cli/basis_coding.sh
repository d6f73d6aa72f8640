#!/usr/bin/env bash
# bake --basis-coding levels|transform and the project's bake.rate_distortion.basis_coding: the
# flag and the setting give one file, info names the coding, a bad name is a one-line error.
set -euo pipefail
source "$(dirname "$0")/lib/common.bash" "$@"

tiny_project "$tmp/tiny.json" 32 12 36 28 \
  '{ "cell_size": 8, "storage": "fp16", "budget": { "mode": "explained-variance", "explained_variance": 0.99 } }'
python3 - "$tmp/tiny.json" "$tmp/tiny-transform.json" <<'PY'
import json, sys
p = json.load(open(sys.argv[1]))
p["bake"]["rate_distortion"] = {"mode": "bytes", "bytes": 20000, "basis_coding": "transform"}
json.dump(p, open(sys.argv[2], "w"))
PY
"$eigenpack" bake "$tmp/tiny-transform.json" -o "$tmp/project.epk" > /dev/null 2>&1
"$eigenpack" bake "$tmp/tiny.json" -o "$tmp/flag.epk" --bytes 20000 --basis-coding transform > /dev/null 2>&1
"$eigenpack" bake "$tmp/tiny.json" -o "$tmp/levels.epk" --bytes 20000 --basis-coding levels > /dev/null 2>&1
# --bytes keeps the project's coding; the flag overrides it.
"$eigenpack" bake "$tmp/tiny-transform.json" -o "$tmp/bytes.epk" --bytes 20000 > /dev/null 2>&1
"$eigenpack" bake "$tmp/tiny-transform.json" -o "$tmp/override.epk" --basis-coding levels > /dev/null 2>&1
cmp "$tmp/project.epk" "$tmp/flag.epk"
cmp "$tmp/project.epk" "$tmp/bytes.epk"
cmp "$tmp/levels.epk" "$tmp/override.epk"
! cmp -s "$tmp/project.epk" "$tmp/levels.epk"
"$eigenpack" info "$tmp/project.epk" | grep -q "DCT-coded levels"
"$eigenpack" info --json "$tmp/levels.epk" | python3 -c 'import json, sys; j = json.load(sys.stdin); assert j["basis_coding"] == "levels", j["basis_coding"]'
"$eigenpack" info --json "$tmp/project.epk" | python3 -c 'import json, sys; j = json.load(sys.stdin); assert j["basis_coding"] == "transform" and j["score_storage"] == "quantized", j'
for f in project levels; do
  test "$(stat -c %s "$tmp/$f.epk")" -le 20000
done
if "$eigenpack" bake "$tmp/tiny.json" -o "$tmp/x.epk" --bytes 20000 --basis-coding wavelet > "$tmp/err.txt" 2>&1; then
  echo "expected failure"; exit 1
fi
grep -q "basis-coding" "$tmp/err.txt"
test ! -e "$tmp/x.epk"
echo ok
