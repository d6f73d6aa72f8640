#!/usr/bin/env bash
# bake --cell-sizes: one bake per size, each measured over every view; the kept pack is the one
# `bake --cell N` writes for the size with the best measured PSNR (byte for byte), and that PSNR
# is what `eval` measures of it. Bad combinations are one-line errors that write nothing.
set -euo pipefail
source "$(dirname "$0")/lib/common.bash" "$@"

tiny_project "$tmp/tiny.json" 32 12 36 28 \
  '{ "cell_size": 8, "storage": "fp16", "budget": { "mode": "explained-variance", "explained_variance": 0.99 } }'
"$eigenpack" render "$tmp/tiny.json" -o "$tmp/views" > /dev/null 2>&1
"$eigenpack" bake "$tmp/views" --settings-from "$tmp/tiny.json" --bytes 20000 --cell-sizes 4,8,16 \
  -o "$tmp/best.epk" > "$tmp/best.txt" 2>/dev/null
for c in 4 8 16; do
  grep -q "^cell     $c px: .* measured [0-9.]* dB" "$tmp/best.txt"
done
kept=$(sed -n 's/^cell     kept \([0-9]*\) px.*/\1/p' "$tmp/best.txt")
test -n "$kept"
# The kept size has the highest measured PSNR of the three.
python3 - "$tmp/best.txt" "$kept" <<'PY'
import re, sys
trials = {int(c): float(p) for c, p in re.findall(r"^cell     (\d+) px: .* measured ([0-9.]+) dB", open(sys.argv[1]).read(), re.M)}
assert len(trials) == 3, trials
assert max(trials, key=lambda c: (trials[c], -list(trials).index(c))) == int(sys.argv[2]), (trials, sys.argv[2])
PY
"$eigenpack" bake "$tmp/views" --settings-from "$tmp/tiny.json" --bytes 20000 --cell "$kept" -o "$tmp/one.epk" > /dev/null 2>&1
cmp "$tmp/best.epk" "$tmp/one.epk"
measured=$(sed -n "s/^cell     $kept px: .* measured \([0-9.]*\) dB/\1/p" "$tmp/best.txt")
"$eigenpack" eval "$tmp/best.epk" --views "$tmp/views" --json 2>/dev/null |
  python3 -c 'import json, sys; p = json.load(sys.stdin)["psnr"]; assert abs(p - float(sys.argv[1])) < 0.005, (p, sys.argv[1])' "$measured"
test "$(stat -c %s "$tmp/best.epk")" -le 20000
expect_error() { # message, then the bake's arguments
  local message=$1
  shift
  if "$eigenpack" bake "$@" -o "$tmp/x.epk" > "$tmp/err.txt" 2>&1; then
    echo "expected failure: $*"; exit 1
  fi
  grep -q -- "$message" "$tmp/err.txt" || { cat "$tmp/err.txt"; exit 1; }
  test ! -e "$tmp/x.epk"
}
expect_error "needs a budget\|add --bytes" "$tmp/views" --settings-from "$tmp/tiny.json" --cell-sizes 4,8
expect_error "exclude each other" "$tmp/views" --bytes 20000 --cell 8 --cell-sizes 4,8
expect_error "render-stream" "$tmp/tiny.json" --bytes 20000 --cell-sizes 4,8 --render-stream
expect_error "cell-sizes" "$tmp/views" --bytes 20000 --cell-sizes 4,0
echo ok
