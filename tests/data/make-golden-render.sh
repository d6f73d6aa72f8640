#!/usr/bin/env bash
# Regenerates tests/data/golden-render.u16 -- on purpose only: the point of the golden render is
# that it does not change when the ray caster does. It was written by the CPU ray caster of
# bec9278 (before the vectorised march and the quantised volumes, issue 15), compiled as the
# project builds it (g++ -O3 -march=native, GCC 12, x86-64 with FMA); RayCaster_test bounds how
# far today's caster may move from it (RayCaster.MatchesTheGoldenRenderOfTheOldPath).
#
#   tests/data/make-golden-render.sh [COMMIT]     (default bec9278; needs git history and g++)
set -euo pipefail
root=$(git -C "$(dirname "$0")" rev-parse --show-toplevel)
commit=${1:-bec9278}
data=$root/tests/data
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
git -C "$root" archive "$commit" core/include core/src/Camera.cpp core/src/ParallelFor.cpp player/include \
    renderer/include renderer/src/RayCaster.cpp renderer/src/TransferFunction.cpp renderer/src/Volume.cpp |
    tar -x -C "$tmp"
g++ -std=c++20 -O3 -DNDEBUG -march=native -pthread -I"$tmp/core/include" -I"$tmp/player/include" \
    -I"$tmp/renderer/include" "$data/golden/GoldenRenderWriter.cpp" "$tmp/core/src/Camera.cpp" \
    "$tmp/core/src/ParallelFor.cpp" "$tmp/renderer/src/RayCaster.cpp" "$tmp/renderer/src/TransferFunction.cpp" \
    "$tmp/renderer/src/Volume.cpp" -o "$tmp/writer"
"$tmp/writer" "$data/golden-render.u16"
ls -l "$data/golden-render.u16"
