#!/usr/bin/env bash
# A view set with one corrupt image (EXR and PNG both truncated): `eval` and `report` stop with
# exit status 1 and ONE line naming the file, whichever worker thread read it (parallelFor
# forwards the worker's error to the command instead of std::terminate).
set -euo pipefail
source "$(dirname "$0")/lib/common.bash" "$@"

tiny_project "$tmp/tiny.json" 24 8 24 24 '{ "cell_size": 8, "storage": "fp16" }'
"$eigenpack" render "$tmp/tiny.json" -o "$tmp/views" --sheet 0 > /dev/null 2>&1
"$eigenpack" bake "$tmp/views" -o "$tmp/p.epk" > /dev/null 2>&1
# Sanity: the intact set evaluates.
"$eigenpack" eval "$tmp/p.epk" --views "$tmp/views" --json > /dev/null 2>&1 || { echo "FAIL: eval of the intact set"; exit 1; }

# View 13 of 24 (a later view, read by whichever thread gets it): cut to its first 40 bytes.
for f in "$tmp/views/view_0013".*; do
  head -c 40 "$f" > "$f.cut" && mv "$f.cut" "$f"
done

# expect_one_line_error NAME command...: exit status exactly 1, one line, naming view_0013.
expect_one_line_error() {
  local name=$1
  shift
  local status=0
  "$@" > "$tmp/$name.out" 2> "$tmp/$name.err" || status=$?
  if [ "$status" -ne 1 ]; then
    echo "FAIL: $name exited $status (expected 1)"; cat "$tmp/$name.err"; exit 1
  fi
  # Progress bars share stderr; the error is one line of its own, the last one.
  local lines
  lines=$(grep -c "error" "$tmp/$name.err" || true)
  if [ "$lines" -ne 1 ]; then
    echo "FAIL: $name printed $lines error lines (expected 1):"; cat "$tmp/$name.err"; exit 1
  fi
  local last
  last=$(tail -n 1 "$tmp/$name.err")
  case "$last" in
    "eigenpack: error: "*view_0013*) ;;
    *) echo "FAIL: $name's last line is not the error naming the file: $last"; exit 1 ;;
  esac
  echo "ok $name: $last"
}

expect_one_line_error eval "$eigenpack" eval "$tmp/p.epk" --views "$tmp/views"
expect_one_line_error report "$eigenpack" report "$tmp/views" -o "$tmp/report" --cells 8 --k 1 --variance 0.9
