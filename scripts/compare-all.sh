#!/usr/bin/env bash
# Regenerates the compression comparison (issue 6, docs/compression.md) for every volume project:
# renders projects/NAME/project.json (900 views of 256^2) into out/compare/NAME/views, runs
# `eigenpack report --compare` on it and copies the results to docs/compression/:
#   NAME_compare.md, NAME_compare.csv, NAME_psnr.svg, NAME_ssim.svg
# and the rendered contact sheet to docs/contact-sheet-NAME.png; hydrogen and ironprot also get
# pack points with 10 px cells
# (NAME_cell10_compare.csv). Ends by printing scripts/compare-summary.py's table.
#   scripts/compare-all.sh                  all six volumes, one after the other
#   scripts/compare-all.sh tooth stent      only these
# Each volume takes 10-25 min on the 2-core development machine (the codecs are most of it).
# Environment: EIGENPACK (the CLI, default build/studio/cli/eigenpack), WORK (default out/compare),
# NICE (default 5; the machine is shared), REUSE_VIEWS=1 (keep an existing render of the views).
set -euo pipefail
bin=${EIGENPACK:-build/studio/cli/eigenpack}
work=${WORK:-out/compare}
nice=${NICE:-5}
all=(engine headsq tooth stent hydrogen ironprot)
names=("$@")
[ ${#names[@]} -eq 0 ] && names=("${all[@]}")

# Components baked per 5 px cell before the budget chooses: 96 for every volume, so the pack is
# not capped below ASTC 4x4's quality.
max_k() { echo 96; }

for name in "${names[@]}"; do
  project=projects/$name/project.json
  [ -f "$project" ] || { echo "compare-all: no project $project" >&2; exit 1; }
  views=$work/$name/views
  out=$work/$name/compare
  if [ "${REUSE_VIEWS:-0}" = 1 ] && [ -f "$views/manifest.json" ]; then
    echo "== $name: reusing the views in $views"
  else
    echo "== $name: render"
    nice -n "$nice" "$bin" render "$project" -o "$views" --no-png
  fi
  echo "== $name: compare"
  nice -n "$nice" "$bin" report "$views" -o "$out" --compare --project "$project" --compare-max-k "$(max_k "$name")"
  cp "$out/compare.md" "docs/compression/${name}_compare.md"
  cp "$out/compare.csv" "docs/compression/${name}_compare.csv"
  cp "$out/compare_psnr.svg" "docs/compression/${name}_psnr.svg"
  cp "$out/compare_ssim.svg" "docs/compression/${name}_ssim.svg"
  cp "$views/contact_sheet.png" "docs/contact-sheet-${name}.png"
  if [ "$name" = hydrogen ] || [ "$name" = ironprot ]; then
    echo "== $name: compare with 10 px cells (pack points only)"
    nice -n "$nice" "$bin" report "$views" -o "$work/$name/compare-cell10" --compare --no-codecs \
      --compare-cell 10 --compare-max-k 96 --budgets-mb 0.8 1 1.25 1.5 2 3 4 5 7 8 9 10 13 18 26.63 --novel-views 0 --thesis-k 4
    cp "$work/$name/compare-cell10/compare.csv" "docs/compression/${name}_cell10_compare.csv"
  fi
done
scripts/compare-summary.py
