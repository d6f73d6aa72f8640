#!/usr/bin/env bash
# Nothing lost (docs/reliability.md): `bake` (a pack), `render` (an image set) and `import` (an
# image set from a folder of PNGs) are killed with SIGKILL at random moments while they overwrite
# an earlier output; afterwards the output is, byte for byte, either the earlier one or the
# complete new one -- never a mix, a truncation or nothing. The temporary files and staging
# folders the killed writes leave are removed by the next completed write of the same output.
# KILL_TRIES (default 10) kills per command; the moments are spread over one measured run.
set -euo pipefail
source "$(dirname "$0")/lib/common.bash" "$@"
tries=${KILL_TRIES:-10}

tiny_project "$tmp/a.json" 24 8 32 32 '{ "cell_size": 8 }'
tiny_project "$tmp/b.json" 24 12 40 40 '{ "cell_size": 8, "storage": "fp16" }'

# Fingerprint of a file or a folder (names and contents, staging folders beside it ignored).
fingerprint() {
  if [ -d "$1" ]; then
    (cd "$1" && find . -type f -print0 | sort -z | xargs -0 sha256sum) | sha256sum | cut -d' ' -f1
  elif [ -f "$1" ]; then
    sha256sum < "$1" | cut -d' ' -f1
  else
    echo missing
  fi
}

# kill_test NAME OUTPUT OLD_CMD... -- NEW_CMD...: OUTPUT made by OLD_CMD, then NEW_CMD killed at
# random moments while it rewrites OUTPUT.
kill_test() {
  local name=$1 out=$2
  shift 2
  local old=() new=()
  while [ "$1" != "--" ]; do old+=("$1"); shift; done
  shift
  new=("$@")
  # The new output once, for its fingerprint and the run's duration.
  local start end
  start=$(date +%s%N)
  "${new[@]}" > /dev/null 2>&1
  end=$(date +%s%N)
  local duration_ms=$(((end - start) / 1000000))
  local new_print
  new_print=$(fingerprint "$out")
  rm -rf "$out"
  "${old[@]}" > /dev/null 2>&1
  local old_print
  old_print=$(fingerprint "$out")
  [ "$old_print" != "$new_print" ] || { echo "FAIL: $name: old and new outputs are identical"; exit 1; }
  local kept=0 replaced=0
  for ((i = 0; i < tries; i++)); do
    # Moments spread over the run (and a little past it), random within each slot.
    local at_ms=$(((duration_ms * i + RANDOM % (duration_ms + 1)) / tries))
    "${new[@]}" > /dev/null 2>&1 &
    local pid=$!
    sleep "$(printf '0.%03d' $((at_ms % 1000)))"
    sleep $((at_ms / 1000))
    kill -9 "$pid" 2> /dev/null || true
    wait "$pid" 2> /dev/null || true
    local now
    now=$(fingerprint "$out")
    if [ "$now" = "$old_print" ]; then
      kept=$((kept + 1))
    elif [ "$now" = "$new_print" ]; then
      replaced=$((replaced + 1))
      # Back to the old output for the next try.
      rm -rf "$out"
      "${old[@]}" > /dev/null 2>&1
    else
      echo "FAIL: $name: killed after ${at_ms} ms, $out is neither the old nor the new output"
      ls -la "$out" 2> /dev/null || true
      exit 1
    fi
  done
  echo "ok $name: $tries kills over a ${duration_ms} ms run: $kept left the old output, $replaced the new one"
}

kill_test bake "$tmp/p.epk" "$eigenpack" bake "$tmp/a.json" -o "$tmp/p.epk" -- \
  "$eigenpack" bake "$tmp/b.json" -o "$tmp/p.epk"
kill_test render "$tmp/views" "$eigenpack" render "$tmp/a.json" -o "$tmp/views" --sheet 0 -- \
  "$eigenpack" render "$tmp/b.json" -o "$tmp/views" --sheet 0
# `import` writes its image set like `render`: two folders of PNGs (24 views of 32 x 32, 72 of
# 64 x 64) imported over each other.
tiny_project "$tmp/c.json" 24 24 64 64 '{ "cell_size": 8 }'
"$eigenpack" render "$tmp/a.json" -o "$tmp/rendered_a" --sheet 0 --no-exr > /dev/null 2>&1
"$eigenpack" render "$tmp/c.json" -o "$tmp/rendered_c" --sheet 0 --no-exr > /dev/null 2>&1
mkdir "$tmp/shots_a" "$tmp/shots_c"
cp "$tmp"/rendered_a/view_*.png "$tmp/shots_a/"
cp "$tmp"/rendered_c/view_*.png "$tmp/shots_c/"
kill_test import "$tmp/set" "$eigenpack" import "$tmp/shots_a" -o "$tmp/set" --grid 8x3 -- \
  "$eigenpack" import "$tmp/shots_c" -o "$tmp/set" --grid 24x3
# Killed saves leave staging folders (.views.saving-PID) and temporary files
# (.p.epk.tmpPID_N_R); the next completed save of the same output removes those of processes that
# are gone.
"$eigenpack" render "$tmp/a.json" -o "$tmp/views" --sheet 0 > /dev/null 2>&1
"$eigenpack" import "$tmp/shots_a" -o "$tmp/set" --grid 8x3 > /dev/null 2>&1
left=$(find "$tmp" -maxdepth 1 \( -name '.views.saving-*' -o -name '.set.saving-*' \) | wc -l)
[ "$left" -eq 0 ] || { echo "FAIL: $left staging folders left after a completed save"; exit 1; }
# What the killed bakes left, plus one planted for sure: a temporary named after a finished process.
true &
dead=$!
wait "$dead"
echo partial > "$tmp/.p.epk.tmp${dead}_0_0"
before=$(find "$tmp" -maxdepth 1 -name '.p.epk.tmp*' | wc -l)
"$eigenpack" bake "$tmp/a.json" -o "$tmp/p.epk" > /dev/null 2>&1
left=$(find "$tmp" -maxdepth 1 -name '.p.epk.tmp*' | wc -l)
[ "$left" -eq 0 ] || { echo "FAIL: $left temporary files of killed bakes left after a completed bake"; exit 1; }
echo "ok cleanup: $before temporary files of killed bakes before the next bake, none after"
# The pack still reads, and so does the image set (baking it loads every image).
"$eigenpack" info "$tmp/p.epk" > /dev/null
"$eigenpack" bake "$tmp/views" -o "$tmp/check.epk" > /dev/null 2>&1
