#!/usr/bin/env bash
# Regenerates the golden packs tests/data/golden-v{1,2,3}.epk, then their expectations
# (golden-packs.txt, golden-v*.rgba8) -- on purpose only: the point of golden files is that they
# do not change when the writer does.
#
#   tests/data/make-golden-packs.sh [BUILD_DIR]     (default build; needs git history and g++)
#
# Each version is written by the writer that wrote it, from the same hand-built model
# (golden/GoldenPackWriter.cpp, whose GOLDEN_VERSION macro follows the model's fields):
#   v1: core/ of 851e2a8 (the commit before "Pack format v2"): PackWriter, PackReader, AtomicFile.
#   v2: core/ of 2250b0e (the commit before "pack v3"): the same plus ScoreCoding.
#   v3: today's core, linked from BUILD_DIR (libeigenpack_core.a, libeigenpack_player.a).
# The old sources are taken with `git archive` into a temporary directory; nothing in the tree
# changes except the files under tests/data/.
set -euo pipefail
root=$(git -C "$(dirname "$0")" rev-parse --show-toplevel)
build=${1:-$root/build}
data=$root/tests/data
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

writeWith() { # version commit sources...
    local version=$1 commit=$2
    shift 2
    mkdir -p "$tmp/v$version"
    git -C "$root" archive "$commit" core/include "$@" | tar -x -C "$tmp/v$version"
    g++ -std=c++20 -O1 -DGOLDEN_VERSION="$version" -I"$tmp/v$version/core/include" \
        "$data/golden/GoldenPackWriter.cpp" "${@/#/$tmp/v$version/}" -o "$tmp/writer$version"
    "$tmp/writer$version" "$data/golden-v$version.epk"
}

writeWith 1 851e2a8f98c3a60f429102b8b66a474b62e935e6 core/src/PackWriter.cpp core/src/PackReader.cpp core/src/AtomicFile.cpp
writeWith 2 2250b0e4df2c0de2222aac582734cdd801cc096a core/src/PackWriter.cpp core/src/PackReader.cpp \
    core/src/AtomicFile.cpp core/src/ScoreCoding.cpp

ninja -C "$build" eigenpack_core eigenpack_player player_tests
g++ -std=c++20 -O1 -DGOLDEN_VERSION=3 -I"$root/player/include" -I"$root/core/include" \
    "$data/golden/GoldenPackWriter.cpp" "$build/core/libeigenpack_core.a" "$build/player/libeigenpack_player.a" \
    -o "$tmp/writer3"
"$tmp/writer3" "$data/golden-v3.epk"

cd "$root"
EIGENPACK_UPDATE_GOLDEN=1 "$build/tests/player/player_tests" --gtest_filter='GoldenPack.*'
