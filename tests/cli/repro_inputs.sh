#!/usr/bin/env bash
# The fuzzing campaign's inputs (../shared/repro, README.md there) through the CLI as a user runs
# them: each ends in exit status 1 and ONE line naming the file and the problem (no std::bad_alloc,
# no crash, no undefined behaviour), or -- the ray caster's volumes -- a render that succeeds.
# Prints each message (docs/reliability.md quotes them). Skips when ../shared/repro is absent.
set -euo pipefail
source "$(dirname "$0")/lib/common.bash" "$@"
repro=$(cd "$2/.." && pwd)/shared/repro
[ -d "$repro" ] || { echo "skip: $repro is absent"; exit 0; }
# Half the machine's memory at most (a command that still tried to allocate 64 GiB fails fast).
ulimit -v $((8 * 1024 * 1024))

# one_line_error WHAT-MUST-APPEAR command...: exit status 1, one error line containing it.
one_line_error() {
  local want=$1
  shift
  local status=0
  "$@" > "$tmp/out" 2> "$tmp/err" || status=$?
  if [ "$status" -ne 1 ]; then
    echo "FAIL: exit $status (expected 1): $*"; cat "$tmp/err"; exit 1
  fi
  local lines
  lines=$(grep -c "error" "$tmp/err" || true)
  local last
  last=$(tail -n 1 "$tmp/err")
  if [ "$lines" -ne 1 ] || [[ $last != *"$want"* ]] || [[ $last == *bad_alloc* ]]; then
    echo "FAIL: $*: wanted one error line with '$want', got:"; cat "$tmp/err"; exit 1
  fi
  echo "ok: ${last/$repro/../shared/repro}"
}

for p in huge_image_noblocks image_16k qscr_amp_256MiB qmea_amp_256MiB_writer_made; do
  one_line_error "$repro/$p.epk: " "$eigenpack" info "$repro/$p.epk"
  one_line_error "$repro/$p.epk: " "$eigenpack" extract "$repro/$p.epk" --view 0 -o "$tmp/x.png"
done
one_line_error "is a directory" "$eigenpack" info "$tmp"
one_line_error "/dev/stdin: truncated" "$eigenpack" info /dev/stdin < /dev/null
head -c 100 "$repro/image_16k.epk" | one_line_error "/dev/stdin: truncated" "$eigenpack" info /dev/stdin

# Volumes through a project (the project's own path may point anywhere; the sidecars' may not).
volume_project() {
  cat > "$tmp/$1.project.json" <<JSON
{ "format": "eigenpack-project", "version": 1, "name": "$1", "volume": { "path": "$2" },
  "transfer_function": { "preset": "ct-skin" },
  "view_set": { "azimuth_count": 3, "elevation_count": 1 }, "image": { "width": 24, "height": 24 } }
JSON
  echo "$tmp/$1.project.json"
}
for v in nrrd_gzip_claims_4GiB.nrrd mha_zlib_claims_4GiB.mha; do
  one_line_error "$repro/$v: bad " "$eigenpack" render "$(volume_project v "$repro/$v")" -o "$tmp/r"
done
for d in "$repro"/ub_float_to_int_raw_*; do
  "$eigenpack" render "$(volume_project ub "$d/volume.json")" -o "$tmp/ub" --sheet 0 > /dev/null 2>&1 ||
    { echo "FAIL: rendering $d"; exit 1; }
  echo "ok: rendered ${d/$repro/../shared/repro}"
done
# A sidecar naming a data file outside its folder, and the switch that allows it.
mkdir -p "$tmp/side"
cp "$repro/ub_float_to_int_raw_f32_4x3x2/data.raw" "$tmp/outside.raw"
echo '{"dims": [4, 3, 2], "type": "float32", "raw_file": "../outside.raw"}' > "$tmp/side/v.json"
one_line_error "leaves the sidecar's folder" "$eigenpack" render "$(volume_project side "$tmp/side/v.json")" -o "$tmp/r"
EIGENPACK_ALLOW_DATA_OUTSIDE_SIDECAR=1 "$eigenpack" render "$tmp/side.project.json" -o "$tmp/r" --sheet 0 \
  > /dev/null 2>&1 || { echo "FAIL: EIGENPACK_ALLOW_DATA_OUTSIDE_SIDECAR=1 did not allow it"; exit 1; }

# Project files: render and bake both read them.
for p in "$repro"/json/project_*.json; do
  one_line_error "$p: " "$eigenpack" render "$p" -o "$tmp/r"
  one_line_error "$p: " "$eigenpack" bake "$p" -o "$tmp/x.epk"
done
# Image-set manifests, as manifest.json in a folder (bake reads the set).
for m in "$repro"/json/manifest_*.json; do
  rm -rf "$tmp/set" && mkdir -p "$tmp/set" && cp "$m" "$tmp/set/manifest.json"
  one_line_error "$tmp/set/manifest.json: " "$eigenpack" bake "$tmp/set" -o "$tmp/x.epk"
done
