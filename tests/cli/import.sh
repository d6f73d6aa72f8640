#!/usr/bin/env bash
# `eigenpack import`: a folder of PNGs without a manifest (names in natural order, not render
# order) becomes an image set in one command and a pack in a second; the set carries the same
# views as the render it came from, so the pack evaluates against that render. Bad layouts stop
# with one line naming the folder.
set -euo pipefail
source "$(dirname "$0")/lib/common.bash" "$@"

tiny_project "$tmp/tiny.json" 24 8 24 24 '{ "cell_size": 8, "storage": "fp16" }'
"$eigenpack" render "$tmp/tiny.json" -o "$tmp/views" --sheet 0 --no-exr > /dev/null 2>&1
mkdir "$tmp/shots"
for i in $(seq 0 23); do cp "$tmp/views/view_$(printf %04d "$i").png" "$tmp/shots/frame $((i + 1)).png"; done

"$eigenpack" import "$tmp/shots" -o "$tmp/set" --grid 8x3 > "$tmp/import.out" 2>&1 || { cat "$tmp/import.out"; echo "FAIL: import"; exit 1; }
grep -q "imported 24 views of 24 x 24" "$tmp/import.out" || { cat "$tmp/import.out"; echo "FAIL: import summary"; exit 1; }
[ -f "$tmp/set/manifest.json" ] || { echo "FAIL: no manifest.json"; exit 1; }
# The imported views are the rendered ones, image for image, in the same order.
for i in 0 9 23; do
  cmp -s "$tmp/set/view_$(printf %04d "$i").png" "$tmp/views/view_$(printf %04d "$i").png" \
    || { echo "FAIL: view $i is not frame $((i + 1))"; exit 1; }
done
"$eigenpack" bake "$tmp/set" -o "$tmp/p.epk" > /dev/null 2>&1 || { echo "FAIL: bake of the imported set"; exit 1; }
"$eigenpack" eval "$tmp/p.epk" --views "$tmp/views" --json > "$tmp/eval.json" 2>/dev/null \
  || { echo "FAIL: eval against the original render"; exit 1; }
echo "ok import -> bake -> eval"

# Each wrong layout: exit 1, one error line naming the folder or the option.
expect_error() {
  local what=$1 pattern=$2
  shift 2
  local status=0
  "$@" > "$tmp/err.out" 2> "$tmp/err.txt" || status=$?
  [ "$status" -eq 1 ] || { echo "FAIL: $what exited $status"; cat "$tmp/err.txt"; exit 1; }
  [ "$(grep -c "error" "$tmp/err.txt")" -eq 1 ] || { echo "FAIL: $what: not one error line"; cat "$tmp/err.txt"; exit 1; }
  grep -q -- "$pattern" "$tmp/err.txt" || { echo "FAIL: $what: '$pattern' not in:"; cat "$tmp/err.txt"; exit 1; }
  echo "ok $what: $(tail -n 1 "$tmp/err.txt")"
}
expect_error count "has 24 images, but 36 x 1 = 36 views" "$eigenpack" import "$tmp/shots" -o "$tmp/bad" --turntable 36
expect_error grid "must be AZxEL" "$eigenpack" import "$tmp/shots" -o "$tmp/bad" --grid 8by3
expect_error none "exactly one of" "$eigenpack" import "$tmp/shots" -o "$tmp/bad"
expect_error both "exactly one of" "$eigenpack" import "$tmp/shots" -o "$tmp/bad" --turntable 24 --grid 8x3
mkdir "$tmp/empty"
expect_error empty "no .png or .exr images" "$eigenpack" import "$tmp/empty" -o "$tmp/bad" --turntable 4
